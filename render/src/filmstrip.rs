//! A filmstrip: evenly spaced moments of a trial side by side in one PNG,
//! each panel centred on the robot and closer than the animation, read left
//! to right, top to bottom.

use tiny_skia::{Color, Pixmap, PixmapPaint, Transform};

use crate::RenderError;
use crate::animation::Animation;

/// Panels per row.
const COLUMNS: u32 = 4;
/// Pixels between panels.
const GAP: u32 = 3;
/// How much closer a panel is than the animation: a panel follows the
/// robot exactly, so it can fill more of the frame and show the legs.
const ZOOM: f32 = 1.5;

/// The PNG file's bytes: `options.filmstrip_frames` panels at the times
/// `k / n` of the trial, `k = 1 ..= n` (the last one its end).
pub fn filmstrip(animation: &Animation) -> Result<Vec<u8>, RenderError> {
    let options = animation.options();
    let n = options.filmstrip_frames;
    let columns = COLUMNS.min(n);
    let rows = n.div_ceil(columns);
    let (w, h) = (options.width, options.height);
    let size = (
        columns * w + (columns - 1) * GAP,
        rows * h + (rows - 1) * GAP,
    );
    let mut strip = Pixmap::new(size.0, size.1).ok_or_else(|| RenderError::Options {
        message: format!("no filmstrip of {} x {} pixels", size.0, size.1),
    })?;
    strip.fill(Color::from_rgba8(20, 20, 20, 255));
    let mut panel = animation.pixmap()?;
    let duration = animation.time(animation.len() - 1);
    for k in 0..n {
        let time = duration * (k + 1) as f32 / n as f32;
        animation.draw_centred(time, ZOOM, &mut panel);
        let (x, y) = ((k % columns) * (w + GAP), (k / columns) * (h + GAP));
        strip.draw_pixmap(
            x as i32,
            y as i32,
            panel.as_ref(),
            &PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }
    strip.encode_png().map_err(|e| RenderError::Encode {
        format: "PNG",
        message: e.to_string(),
    })
}
