//! Line plots as PNG files, drawn with `plotters`' bitmap backend and no
//! text at all (the build ships no font and fetches none): axes are the
//! frame, a zero line is drawn when zero is in range, and every figure's
//! legend and data are written beside it by the experiment.

use std::path::Path;

use plotters::prelude::*;

use crate::HostError;

/// The experiments' colours, as RGB (each figure's legend names them).
pub const RED: (u8, u8, u8) = (220, 30, 30);
/// Green.
pub const GREEN: (u8, u8, u8) = (20, 160, 40);
/// Blue.
pub const BLUE: (u8, u8, u8) = (30, 60, 220);
/// Magenta.
pub const MAGENTA: (u8, u8, u8) = (170, 40, 170);
/// Orange.
pub const ORANGE: (u8, u8, u8) = (240, 140, 0);
/// Cyan.
pub const CYAN: (u8, u8, u8) = (0, 170, 190);
/// Grey (points).
pub const GREY: (u8, u8, u8) = (40, 40, 40);
/// Near black.
pub const BLACK: (u8, u8, u8) = (20, 20, 20);

/// One curve or set of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The `(x, y)` points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// The colour, as RGB.
    pub colour: (u8, u8, u8),
    /// Line width in pixels (points are drawn as dots when `dots`).
    pub width: u32,
    /// Draw dots instead of a line.
    pub dots: bool,
}

/// One panel of a figure: its series and its y range (x is shared).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

fn range(panels: &[Panel], axis: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in panels
        .iter()
        .flat_map(|p| &p.series)
        .flat_map(|s| &s.points)
    {
        let v = axis(p);
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Draws `panels` stacked vertically (each panel's own y range, a shared x
/// range) into a `width x height` PNG at `path`.
pub fn draw(path: &Path, width: u32, height: u32, panels: &[Panel]) -> Result<(), HostError> {
    let error = |e: &dyn std::fmt::Display| HostError::Plot {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| error(&e))?;
    let (x_lo, x_hi) = range(panels, |p| p.0);
    for (area, panel) in root
        .split_evenly((panels.len().max(1), 1))
        .iter()
        .zip(panels)
    {
        let (y_lo, y_hi) = range(std::slice::from_ref(panel), |p| p.1);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(|e| error(&e))?;
        chart
            .plotting_area()
            .draw(&Rectangle::new(
                [(x_lo, y_lo), (x_hi, y_hi)],
                ShapeStyle::from(&plotters::style::colors::BLACK.mix(0.6)).stroke_width(1),
            ))
            .map_err(|e| error(&e))?;
        if y_lo < 0.0 && y_hi > 0.0 {
            chart
                .draw_series(LineSeries::new(
                    [(x_lo, 0.0), (x_hi, 0.0)],
                    plotters::style::colors::BLACK.mix(0.3),
                ))
                .map_err(|e| error(&e))?;
        }
        for s in &panel.series {
            let colour = RGBColor(s.colour.0, s.colour.1, s.colour.2);
            let finite = s.points.iter().copied().filter(|p| p.1.is_finite());
            if s.dots {
                chart
                    .draw_series(
                        finite.map(|p| Circle::new(p, s.width as i32 + 1, colour.filled())),
                    )
                    .map_err(|e| error(&e))?;
            } else {
                chart
                    .draw_series(LineSeries::new(
                        finite,
                        ShapeStyle::from(&colour).stroke_width(s.width),
                    ))
                    .map_err(|e| error(&e))?;
            }
        }
    }
    root.present().map_err(|e| error(&e))?;
    Ok(())
}
