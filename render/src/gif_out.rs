//! An [`Animation`] as an animated GIF: the fixed palette, the first frame
//! whole, then each frame as the rectangle of pixels that changed (the rest
//! transparent, kept from the frame before), looping for ever.

use std::borrow::Cow;

use gif::{DisposalMethod, Encoder, Frame, Repeat};

use crate::RenderError;
use crate::animation::Animation;
use crate::palette::{self, TRANSPARENT};

fn encode_error(e: impl std::fmt::Display) -> RenderError {
    RenderError::Encode {
        format: "GIF",
        message: e.to_string(),
    }
}

/// The GIF file's bytes.
pub fn gif(animation: &Animation) -> Result<Vec<u8>, RenderError> {
    let options = animation.options();
    let (width, height) = (options.width as u16, options.height as u16);
    let mut out = Vec::new();
    let mut encoder =
        Encoder::new(&mut out, width, height, &palette::rgb_table()).map_err(encode_error)?;
    encoder.set_repeat(Repeat::Infinite).map_err(encode_error)?;
    let delay = (100 / options.fps).max(1) as u16;

    let mut pixmap = animation.pixmap()?;
    let mut previous: Vec<u8> = Vec::new();
    let mut current = Vec::new();
    for index in 0..animation.len() {
        animation.draw(index, &mut pixmap);
        palette::quantise(pixmap.data(), &mut current);
        let rect = if previous.is_empty() {
            Some((0, 0, width, height))
        } else {
            changed(&previous, &current, width, height)
        };
        // An unchanged frame is still a frame (one pixel, transparent), so
        // that the GIF keeps the trial's clock.
        let (left, top, w, h) = rect.unwrap_or((0, 0, 1, 1));
        let mut buffer = Vec::with_capacity(usize::from(w) * usize::from(h));
        for y in top..top + h {
            let row = usize::from(y) * usize::from(width);
            for x in left..left + w {
                let i = row + usize::from(x);
                let keep = !previous.is_empty() && previous[i] == current[i];
                buffer.push(if keep { TRANSPARENT } else { current[i] });
            }
        }
        let frame = Frame {
            delay,
            dispose: DisposalMethod::Keep,
            transparent: (!previous.is_empty()).then_some(TRANSPARENT),
            left,
            top,
            width: w,
            height: h,
            buffer: Cow::Owned(buffer),
            ..Frame::default()
        };
        encoder.write_frame(&frame).map_err(encode_error)?;
        std::mem::swap(&mut previous, &mut current);
    }
    encoder.into_inner().map_err(encode_error)?;
    Ok(out)
}

/// The smallest rectangle (left, top, width, height) holding every pixel
/// that differs, if any does.
fn changed(a: &[u8], b: &[u8], width: u16, height: u16) -> Option<(u16, u16, u16, u16)> {
    let w = usize::from(width);
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..usize::from(height) {
        let (ra, rb) = (&a[y * w..(y + 1) * w], &b[y * w..(y + 1) * w]);
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = w
            - 1
            - ra.iter()
                .rev()
                .zip(rb.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y;
    }
    (x0 != usize::MAX).then(|| {
        let c = |v: usize| v as u16;
        (c(x0), c(y0), c(x1 - x0 + 1), c(y1 - y0 + 1))
    })
}
