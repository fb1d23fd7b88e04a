//! A filmstrip: evenly spaced moments of a trial side by side in one PNG,
//! each panel centred on the robot and closer than the animation, read left
//! to right, top to bottom.

use tiny_skia::{Color, Pixmap, PixmapPaint, Transform};

use crate::RenderError;
use crate::animation::Animation;
use crate::font;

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
        let at = ((k % columns) * (w + GAP), (k / columns) * (h + GAP));
        place(&mut strip, animation, time, &mut panel, at);
    }
    encode(&strip)
}

/// Draws `animation` at `time` into `panel` and the panel into `strip` with
/// its top-left corner at `(x, y)`.
fn place(
    strip: &mut Pixmap,
    animation: &Animation,
    time: f32,
    panel: &mut Pixmap,
    (x, y): (u32, u32),
) {
    animation.draw_centred(time, ZOOM, panel);
    strip.draw_pixmap(
        x as i32,
        y as i32,
        panel.as_ref(),
        &PixmapPaint::default(),
        Transform::identity(),
        None,
    );
}

fn encode(strip: &Pixmap) -> Result<Vec<u8>, RenderError> {
    strip.encode_png().map_err(|e| RenderError::Encode {
        format: "PNG",
        message: e.to_string(),
    })
}

/// The PNG file's bytes of several trials' filmstrips, one row each under
/// its title (drawn with the built-in font, so capitals): every row shows
/// the first animation's `filmstrip_frames` panels at the same times, `k /
/// n` of the longest trial, so a column compares the trials at one moment
/// (a trial that ended early, by a fall, holds its last moment). The
/// animations must share their frame size and panel count.
pub fn filmstrip_rows(rows: &[(&str, &Animation)]) -> Result<Vec<u8>, RenderError> {
    let Some((_, first)) = rows.first() else {
        return Err(RenderError::Options {
            message: "a filmstrip of no trial".to_owned(),
        });
    };
    let options = *first.options();
    for (title, a) in rows {
        let o = a.options();
        if (o.width, o.height, o.filmstrip_frames)
            != (options.width, options.height, options.filmstrip_frames)
        {
            return Err(RenderError::Options {
                message: format!(
                    "the row `{title}` has {} panels of {} x {} pixels, the first {} of {} x {}",
                    o.filmstrip_frames,
                    o.width,
                    o.height,
                    options.filmstrip_frames,
                    options.width,
                    options.height
                ),
            });
        }
    }
    let n = options.filmstrip_frames;
    let (w, h) = (options.width, options.height);
    let scale = 2;
    let title_height = font::line_height(scale) + 4 * scale;
    let row_height = title_height + h + GAP;
    let size = (n * w + (n - 1) * GAP, rows.len() as u32 * row_height);
    let mut strip = Pixmap::new(size.0, size.1).ok_or_else(|| RenderError::Options {
        message: format!("no filmstrip of {} x {} pixels", size.0, size.1),
    })?;
    strip.fill(Color::from_rgba8(20, 20, 20, 255));
    let duration = rows
        .iter()
        .map(|(_, a)| a.time(a.len() - 1))
        .fold(0.0f32, f32::max);
    let mut panel = first.pixmap()?;
    for (r, (title, animation)) in rows.iter().enumerate() {
        let top = r as u32 * row_height;
        font::draw_text(
            &mut strip,
            2 * scale,
            top + 2 * scale,
            scale,
            title,
            [235, 235, 235, 255],
        );
        let end = animation.time(animation.len() - 1);
        for k in 0..n {
            let time = (duration * (k + 1) as f32 / n as f32).min(end);
            let at = (k * (w + GAP), top + title_height);
            place(&mut strip, animation, time, &mut panel, at);
        }
    }
    encode(&strip)
}
