//! The one fixed 256-colour palette every GIF frame uses: a 6 x 6 x 6 colour
//! cube, a ramp of greys for the ground and the robot's grey links, and one
//! transparent entry for the pixels a frame leaves as they were. Fixed, so
//! quantisation is arithmetic (no search, no per-frame palette) and the same
//! picture always gives the same bytes.

use std::sync::OnceLock;

/// Levels per channel in the colour cube.
const LEVELS: u32 = 6;
/// Entries of the colour cube.
const CUBE: u32 = LEVELS * LEVELS * LEVELS;
/// Grey levels after the cube.
const GREYS: u32 = 39;
/// The transparent entry: "keep the previous frame's pixel".
pub(crate) const TRANSPARENT: u8 = (CUBE + GREYS) as u8;
/// How far apart the channels of a pixel may be for it to count as grey.
const GREY_SPREAD: u8 = 10;

/// The palette as GIF wants it: 256 RGB triples.
pub(crate) fn rgb_table() -> Vec<u8> {
    let mut table = Vec::with_capacity(3 * 256);
    for i in 0..CUBE {
        let level = |n: u32| (n * 255 / (LEVELS - 1)) as u8;
        table.extend([
            level(i / (LEVELS * LEVELS)),
            level(i / LEVELS % LEVELS),
            level(i % LEVELS),
        ]);
    }
    for g in 0..GREYS {
        let v = (g * 255 / (GREYS - 1)) as u8;
        table.extend([v, v, v]);
    }
    table.resize(3 * 256, 0);
    table
}

/// The palette entry of an opaque RGB colour, looked up by its top five
/// bits per channel in a table of [`nearest`] entries made once.
#[cfg(test)]
pub(crate) fn index(r: u8, g: u8, b: u8) -> u8 {
    lookup(table(), r, g, b)
}

/// [`index`] with the table at hand (for a loop over many pixels).
#[inline]
pub(crate) fn lookup(table: &[u8], r: u8, g: u8, b: u8) -> u8 {
    let key = (usize::from(r >> 3) << 10) | (usize::from(g >> 3) << 5) | usize::from(b >> 3);
    table[key]
}

/// The table behind [`index`]: an entry for every 15-bit colour.
pub(crate) fn table() -> &'static [u8] {
    static TABLE: OnceLock<Vec<u8>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..1u32 << 15)
            .map(|i| {
                let level = |bits: u32| ((bits & 31) * 8 + 4) as u8;
                nearest(level(i >> 10), level(i >> 5), level(i))
            })
            .collect()
    })
}

/// The palette entry closest to an opaque RGB colour (near-greys map to the
/// grey ramp, everything else to the cube).
fn nearest(r: u8, g: u8, b: u8) -> u8 {
    let (lo, hi) = (r.min(g).min(b), r.max(g).max(b));
    if hi - lo <= GREY_SPREAD {
        let mean = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        return (CUBE + (mean * (GREYS - 1) + 127) / 255) as u8;
    }
    let q = |v: u8| (u32::from(v) * (LEVELS - 1) + 127) / 255;
    (q(r) * LEVELS * LEVELS + q(g) * LEVELS + q(b)) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_point_at_close_colours() {
        let table = rgb_table();
        for (r, g, b) in [
            (0, 0, 0),
            (255, 255, 255),
            (220, 60, 50),
            (70, 98, 70),
            (128, 130, 127),
        ] {
            let i = usize::from(index(r, g, b));
            assert!(i < usize::from(TRANSPARENT));
            let error = (0..3)
                .map(|k| (i32::from(table[3 * i + k]) - i32::from([r, g, b][k])).abs())
                .max()
                .unwrap();
            assert!(error <= 26, "({r}, {g}, {b}) -> {i}: off by {error}");
        }
    }
}
