//! A small rasteriser for what a frame is mostly made of: convex polygons
//! (box faces, shadows, the ball) filled without anti-aliasing straight
//! into the pixmap's bytes, and solid rectangles (the label's font pixels).
//!
//! tiny-skia draws the same shapes, but sets up a pipeline for every path:
//! at about a hundred small faces per frame that cost most of a frame's
//! time. A pixel is covered when its centre lies inside the polygon, so the
//! same polygon always covers the same pixels.

use tiny_skia::{Pixmap, PremultipliedColorU8};

/// A rectangle of pixels that may have changed: columns `x0..x1`, rows
/// `y0..y1` (empty when either range is).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Damage {
    pub(crate) x0: usize,
    pub(crate) y0: usize,
    pub(crate) x1: usize,
    pub(crate) y1: usize,
}

impl Damage {
    /// Nothing changed.
    pub(crate) const NONE: Damage = Damage {
        x0: usize::MAX,
        y0: usize::MAX,
        x1: 0,
        y1: 0,
    };

    /// The whole of a `width` x `height` image.
    pub(crate) fn all(width: u32, height: u32) -> Self {
        Damage {
            x0: 0,
            y0: 0,
            x1: width as usize,
            y1: height as usize,
        }
    }

    /// Whether no pixel is in it.
    pub(crate) fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// The smallest rectangle holding both.
    pub(crate) fn union(self, other: Damage) -> Damage {
        if self.is_empty() {
            return other;
        }
        if other.is_empty() {
            return self;
        }
        Damage {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }

    /// The rectangle around points, `margin` pixels wider on every side,
    /// clipped to a `width` x `height` image.
    pub(crate) fn around(points: &[(f32, f32)], margin: f32, width: u32, height: u32) -> Self {
        let finite = points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut x0, mut y0, mut x1, mut y1) = (
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        );
        for p in finite {
            x0 = x0.min(p.0);
            y0 = y0.min(p.1);
            x1 = x1.max(p.0);
            y1 = y1.max(p.1);
        }
        if x0 > x1 {
            return Damage::NONE;
        }
        let clip = |v: f32, max: u32| v.clamp(0.0, max as f32) as usize;
        Damage {
            x0: clip((x0 - margin).floor(), width),
            y0: clip((y0 - margin).floor(), height),
            x1: clip((x1 + margin).ceil() + 1.0, width),
            y1: clip((y1 + margin).ceil() + 1.0, height),
        }
    }

    fn span(&mut self, y: usize, x0: usize, x1: usize) {
        *self = self.union(Damage {
            x0,
            y0: y,
            x1,
            y1: y + 1,
        });
    }
}

/// Calls `span(y, x0, x1)` for every row `y` of pixels whose centres lie
/// inside the convex polygon `points`, with the covered pixels `x0..x1`,
/// clipped to a `width` x `height` image.
pub(crate) fn convex_spans(
    points: &[(f32, f32)],
    width: u32,
    height: u32,
    mut span: impl FnMut(usize, usize, usize),
) {
    if points.len() < 3 || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
        return;
    }
    let (lo, hi) = points
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let first_row = ceil(lo - 0.5).max(0.0) as usize;
    let end_row = (ceil(hi - 0.5).max(0.0) as usize).min(height as usize);
    for y in first_row..end_row {
        let centre = y as f32 + 0.5;
        let (mut left, mut right) = (f32::INFINITY, f32::NEG_INFINITY);
        for (i, &a) in points.iter().enumerate() {
            let b = points[(i + 1) % points.len()];
            if (a.1 <= centre) != (b.1 <= centre) {
                let x = a.0 + (centre - a.1) / (b.1 - a.1) * (b.0 - a.0);
                left = left.min(x);
                right = right.max(x);
            }
        }
        if left < right {
            let x0 = ceil(left - 0.5).max(0.0) as usize;
            let x1 = (ceil(right - 0.5).max(0.0) as usize).min(width as usize);
            if x0 < x1 {
                span(y, x0, x1);
            }
        }
    }
}

/// `v.ceil()` for the finite values a pixel position can take, without the
/// library call `f32::ceil` makes on a CPU baseline without SSE 4.1 (it was
/// a tenth of the polygon filling); beyond the `i32` range it saturates,
/// which the callers clip away anyway.
fn ceil(v: f32) -> f32 {
    let t = v as i32 as f32;
    if t < v { t + 1.0 } else { t }
}

/// Fills the convex polygon `points` with `rgba` (straight alpha) over an
/// opaque pixmap; returns the pixels it covered.
pub(crate) fn fill_convex(pixmap: &mut Pixmap, points: &[(f32, f32)], rgba: [u8; 4]) -> Damage {
    let (width, height) = (pixmap.width(), pixmap.height());
    let pixels = pixmap.pixels_mut();
    let mut damage = Damage::NONE;
    convex_spans(points, width, height, |y, x0, x1| {
        let row = y * width as usize;
        blend(&mut pixels[row + x0..row + x1], rgba);
        damage.span(y, x0, x1);
    });
    damage
}

/// Fills the rectangle at (`x`, `y`) of `w` x `h` pixels with `rgba`
/// (straight alpha), clipped to the pixmap; returns the pixels it covered.
pub(crate) fn fill_rect(
    pixmap: &mut Pixmap,
    x: u32,
    y: u32,
    w: u32,
    h: u32,
    rgba: [u8; 4],
) -> Damage {
    let (width, height) = (pixmap.width(), pixmap.height());
    let (x1, y1) = ((x + w).min(width) as usize, (y + h).min(height) as usize);
    let pixels = pixmap.pixels_mut();
    for row in (y as usize)..y1 {
        let start = row * width as usize;
        if (x as usize) < x1 {
            blend(&mut pixels[start + x as usize..start + x1], rgba);
        }
    }
    Damage {
        x0: x as usize,
        y0: y as usize,
        x1,
        y1,
    }
}

/// Copies `image` into the top-left corner of `pixmap` (clipped); returns
/// the pixels it covered.
pub(crate) fn blit(image: &Pixmap, pixmap: &mut Pixmap) -> Damage {
    let w = image.width().min(pixmap.width()) as usize;
    let h = image.height().min(pixmap.height()) as usize;
    let (from, to) = (image.width() as usize, pixmap.width() as usize);
    let (src, dst) = (image.data(), pixmap.data_mut());
    for y in 0..h {
        dst[4 * y * to..4 * (y * to + w)].copy_from_slice(&src[4 * y * from..4 * (y * from + w)]);
    }
    Damage {
        x0: 0,
        y0: 0,
        x1: w,
        y1: h,
    }
}

/// Copies the pixels of `area` from `from` to `to` (both of one size).
pub(crate) fn copy_area(from: &Pixmap, to: &mut Pixmap, area: Damage) {
    if area.is_empty() {
        return;
    }
    let width = from.width() as usize;
    let (src, dst) = (from.data(), to.data_mut());
    for y in area.y0..area.y1 {
        let (a, b) = (4 * (y * width + area.x0), 4 * (y * width + area.x1));
        dst[a..b].copy_from_slice(&src[a..b]);
    }
}

/// Blends `rgba` (straight alpha) over opaque pixels.
fn blend(pixels: &mut [PremultipliedColorU8], rgba: [u8; 4]) {
    let a = u32::from(rgba[3]);
    let [r, g, b, _] = rgba;
    if a == 255 {
        if let Some(color) = PremultipliedColorU8::from_rgba(r, g, b, 255) {
            pixels.fill(color);
        }
        return;
    }
    let mix =
        |src: u8, dst: u8| ((u32::from(src) * a + u32::from(dst) * (255 - a) + 127) / 255) as u8;
    for p in pixels {
        let mixed = (mix(r, p.red()), mix(g, p.green()), mix(b, p.blue()));
        if let Some(color) = PremultipliedColorU8::from_rgba(mixed.0, mixed.1, mixed.2, 255) {
            *p = color;
        }
    }
}

/// The vertices of a circle as a polygon fine enough for its size.
pub(crate) fn circle(centre: (f32, f32), radius: f32) -> Vec<(f32, f32)> {
    let n = ((radius * 1.5) as usize).clamp(8, 48);
    (0..n)
        .map(|i| {
            let a = i as f32 / n as f32 * std::f32::consts::TAU;
            (centre.0 + radius * a.cos(), centre.1 + radius * a.sin())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ceil_is_the_ceiling() {
        for v in [-2.5f32, -1.0, -0.5, -0.0, 0.0, 0.25, 1.0, 1.5, 319.5, 1e9] {
            assert_eq!(ceil(v), v.ceil(), "{v}");
        }
    }

    #[test]
    fn a_square_covers_the_pixels_whose_centres_it_holds() {
        let mut pixmap = Pixmap::new(8, 8).unwrap();
        pixmap.fill(tiny_skia::Color::BLACK);
        fill_convex(
            &mut pixmap,
            &[(1.0, 1.0), (4.0, 1.0), (4.0, 3.0), (1.0, 3.0)],
            [255, 0, 0, 255],
        );
        let red = pixmap
            .data()
            .chunks_exact(4)
            .filter(|p| p[0] == 255)
            .count();
        assert_eq!(red, 3 * 2);
        fill_convex(
            &mut pixmap,
            &[(0.0, 0.0), (8.0, 0.0), (8.0, 8.0), (0.0, 8.0)],
            [0, 0, 255, 128],
        );
        let p = &pixmap.data()[..4];
        assert_eq!(p, [0, 0, 128, 255]);
    }
}
