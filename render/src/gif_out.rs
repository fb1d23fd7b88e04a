//! An [`Animation`] as an animated GIF: the fixed palette, the first frame
//! whole, then each frame as the rectangle of pixels that changed (the rest
//! transparent, kept from the frame before), looping for ever.

use std::borrow::Cow;

use gif::{DisposalMethod, Encoder, Frame, Repeat};

use crate::RenderError;
use crate::animation::{Animation, Frames};
use crate::palette::{self, TRANSPARENT};
use crate::raster::{self, Damage};

fn encode_error(e: impl std::fmt::Display) -> RenderError {
    RenderError::Encode {
        format: "GIF",
        message: e.to_string(),
    }
}

/// The GIF file's bytes, drawn and compressed on every core (the bytes do
/// not depend on how many there are).
pub fn gif(animation: &Animation) -> Result<Vec<u8>, RenderError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    gif_on_threads(animation, threads)
}

/// The GIF file's bytes, drawn and compressed on `threads` threads: each
/// takes an equal run of consecutive frames. The same bytes for any number.
pub fn gif_on_threads(animation: &Animation, threads: usize) -> Result<Vec<u8>, RenderError> {
    let options = animation.options();
    let (width, height) = (options.width as u16, options.height as u16);
    let count = animation.len();
    let threads = threads.clamp(1, count.max(1));
    let per_thread = count.div_ceil(threads);
    let runs: Vec<std::ops::Range<usize>> = (0..threads)
        .map(|t| t * per_thread..((t + 1) * per_thread).min(count))
        .filter(|run| !run.is_empty())
        .collect();
    let encoded: Vec<Result<Vec<Frame<'static>>, RenderError>> = std::thread::scope(|scope| {
        let workers: Vec<_> = runs
            .iter()
            .map(|run| scope.spawn(|| encode_run(animation, run.clone())))
            .collect();
        workers
            .into_iter()
            .map(|worker| {
                worker
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })
            .collect()
    });

    let mut out = Vec::new();
    let mut encoder =
        Encoder::new(&mut out, width, height, &palette::rgb_table()).map_err(encode_error)?;
    encoder.set_repeat(Repeat::Infinite).map_err(encode_error)?;
    for run in encoded {
        for frame in run? {
            encoder
                .write_lzw_pre_encoded_frame(&frame)
                .map_err(encode_error)?;
        }
    }
    encoder.into_inner().map_err(encode_error)?;
    Ok(out)
}

/// Draws the frames of `run` and compresses each as the rectangle that
/// changed from the frame before (the first frame of the GIF whole).
fn encode_run(
    animation: &Animation,
    run: std::ops::Range<usize>,
) -> Result<Vec<Frame<'static>>, RenderError> {
    let options = animation.options();
    let (width, height) = (options.width as u16, options.height as u16);
    let delay = (100 / options.fps).max(1) as u16;
    let table = palette::table();
    let mut frames = Frames::new(animation)?;
    let mut previous = animation.pixmap()?;
    if run.start > 0 {
        let (before, _) = frames.draw(run.start - 1);
        previous.data_mut().copy_from_slice(before.data());
    }
    let mut encoded = Vec::with_capacity(run.len());
    for index in run {
        let (pixmap, damage) = frames.draw(index);
        let first = index == 0;
        if first {
            previous.data_mut().copy_from_slice(pixmap.data());
        }
        let (now, before) = (pixmap.pixels(), previous.pixels());
        let rect = if first {
            Some((0, 0, width, height))
        } else {
            changed(before, now, width, &damage)
        };
        // An unchanged frame is still a frame (one pixel, transparent), so
        // that the GIF keeps the trial's clock.
        let (left, top, w, h) = rect.unwrap_or((0, 0, 1, 1));
        let mut buffer = Vec::with_capacity(usize::from(w) * usize::from(h));
        for y in top..top + h {
            let row = usize::from(y) * usize::from(width);
            let span = row + usize::from(left)..row + usize::from(left + w);
            for (p, q) in now[span.clone()].iter().zip(&before[span]) {
                buffer.push(if !first && p == q {
                    TRANSPARENT
                } else {
                    palette::lookup(table, p.red(), p.green(), p.blue())
                });
            }
        }
        let mut frame = Frame {
            delay,
            dispose: DisposalMethod::Keep,
            transparent: (!first).then_some(TRANSPARENT),
            left,
            top,
            width: w,
            height: h,
            buffer: Cow::Owned(buffer),
            ..Frame::default()
        };
        frame.make_lzw_pre_encoded();
        encoded.push(frame);
        for area in damage {
            raster::copy_area(pixmap, &mut previous, area);
        }
    }
    Ok(encoded)
}

/// The smallest rectangle (left, top, width, height) holding every pixel
/// that differs, if any does, looked for inside the `damage` areas only
/// (outside them the frames are equal).
fn changed<P: PartialEq>(
    a: &[P],
    b: &[P],
    width: u16,
    damage: &[Damage],
) -> Option<(u16, u16, u16, u16)> {
    let w = usize::from(width);
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for area in damage.iter().filter(|d| !d.is_empty()) {
        for y in area.y0..area.y1 {
            let span = y * w + area.x0..y * w + area.x1;
            let (ra, rb) = (&a[span.clone()], &b[span]);
            if ra == rb {
                continue;
            }
            let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
            let last = ra.len()
                - 1
                - ra.iter()
                    .rev()
                    .zip(rb.iter().rev())
                    .position(|(p, q)| p != q)
                    .unwrap_or(0);
            x0 = x0.min(area.x0 + first);
            x1 = x1.max(area.x0 + last);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    (x0 != usize::MAX).then(|| {
        let c = |v: usize| v as u16;
        (c(x0), c(y0), c(x1 - x0 + 1), c(y1 - y0 + 1))
    })
}
