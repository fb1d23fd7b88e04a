//! Figures a person reads at a glance: line and point plots with a title, a
//! caption line of headline numbers, labelled axes with tick values, and a
//! legend naming each series, written as a PNG (plotters' bitmap backend)
//! and an SVG beside it (plotters' SVG backend; text stays text).
//!
//! The text is drawn by plotters' own text path (`ab_glyph`) with DejaVu
//! Sans, embedded in the binary (`host/fonts/`, with its licence): no
//! system font is looked up, so a bare machine and CI draw the same pixels.
//! Colours are the Okabe–Ito palette (safe for the common colour
//! blindnesses), and every series also differs by its line (solid, dashed,
//! dotted) or its marker, so a grey-scale print tells them apart. The same
//! figure always gives the same bytes.
//!
//! A panel with no finite point is drawn as an empty frame with a "no data"
//! note; a series with none is named in the legend with "(no data)".

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::colors::BLACK as INK;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::BackendCoord;
use plotters_backend::DrawingErrorKind;

use crate::HostError;

/// DejaVu Sans, cut down to the characters the figures use (see
/// `host/fonts/README.md`).
const FONT: &[u8] = include_bytes!("../../fonts/DejaVuSans-subset.ttf");
/// The name the font is registered under; the SVG's `font-family`, so a
/// viewer without DejaVu Sans falls back to its own sans-serif.
const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Pixel sizes of the text: readable at 100 % on a laptop screen.
const TITLE_SIZE: f64 = 24.0;
const CAPTION_SIZE: f64 = 17.0;
const AXIS_SIZE: f64 = 18.0;
const TICK_SIZE: f64 = 16.0;
const LEGEND_SIZE: f64 = 16.0;
/// The height of the band above the panels that holds the title and a
/// one-line caption; each further line adds [`TITLE_LINE`] or
/// [`CAPTION_LINE`].
pub const TITLE_BAND: u32 = 64;
/// The height of a caption line.
pub const CAPTION_LINE: u32 = 21;
/// The height of a title line (a long title is broken between words).
pub const TITLE_LINE: u32 = 29;
/// The width of the strip left of each panel that holds the y tick labels
/// and the y axis label.
pub const Y_LABEL_STRIP: u32 = 86;
/// The height of the strip under each panel that holds the x tick labels
/// (and, under the last panel, the x axis label).
pub const X_LABEL_STRIP: u32 = 56;
/// Space around each panel.
const MARGIN: u32 = 12;

/// Black (Okabe–Ito).
pub const BLACK: (u8, u8, u8) = (0, 0, 0);
/// Orange (Okabe–Ito).
pub const ORANGE: (u8, u8, u8) = (230, 159, 0);
/// Sky blue (Okabe–Ito).
pub const SKY_BLUE: (u8, u8, u8) = (86, 180, 233);
/// Bluish green (Okabe–Ito).
pub const GREEN: (u8, u8, u8) = (0, 158, 115);
/// Blue (Okabe–Ito).
pub const BLUE: (u8, u8, u8) = (0, 114, 178);
/// Vermilion (Okabe–Ito).
pub const VERMILION: (u8, u8, u8) = (213, 94, 0);
/// Reddish purple (Okabe–Ito).
pub const PURPLE: (u8, u8, u8) = (204, 121, 167);
/// Mid grey.
pub const GREY: (u8, u8, u8) = (110, 110, 110);

/// How a series' points are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line {
    /// A continuous line.
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes close together.
    Dotted,
    /// Not joined: markers only.
    None,
}

/// The mark drawn on a series' points (on every point of a short series,
/// on about fifteen of a long one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// No mark.
    None,
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle, point up.
    Triangle,
    /// An open diamond.
    Diamond,
    /// A cross.
    Cross,
}

/// How one series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    /// The colour, as RGB.
    pub colour: (u8, u8, u8),
    /// The line.
    pub line: Line,
    /// The marker.
    pub marker: Marker,
    /// Line width in pixels (a marker's size grows with it).
    pub width: u32,
}

impl Style {
    /// A style from its parts.
    pub const fn new(colour: (u8, u8, u8), line: Line, marker: Marker, width: u32) -> Self {
        Style {
            colour,
            line,
            marker,
            width,
        }
    }
}

/// One curve or set of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The name in the legend (as the tables name it); empty: not listed.
    pub name: String,
    /// The `(x, y)` points, in drawing order (non-finite ones are skipped).
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
}

/// One panel of a figure: its y axis and its series (x is shared).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The y axis label, with its unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

/// A figure: panels stacked vertically under a title and a caption line.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The title.
    pub title: String,
    /// The line under the title: the run's headline numbers.
    pub caption: String,
    /// The x axis label, with its unit (shared by the panels).
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Width and height in pixels.
    pub size: (u32, u32),
}

impl Figure {
    /// A figure of one panel.
    pub fn one_panel(
        (title, caption): (String, String),
        (x_label, y_label): (&str, String),
        series: Vec<Series>,
        size: (u32, u32),
    ) -> Self {
        Figure {
            title,
            caption,
            x_label: x_label.to_owned(),
            panels: vec![Panel { y_label, series }],
            size,
        }
    }
}

/// A drawn figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Drawn {
    /// The PNG file's bytes.
    pub png: Vec<u8>,
    /// The SVG file's text.
    pub svg: String,
}

fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the embedded font is not a usable TrueType font".to_owned())
    }
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

fn colour(rgb: (u8, u8, u8)) -> RGBColor {
    RGBColor(rgb.0, rgb.1, rgb.2)
}

fn finite(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + Clone + '_ {
    points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
}

/// The range of the finite values of `values`, padded; `None` without any.
fn range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return None;
    }
    let span = hi - lo;
    let pad = if span > 1e-9 * hi.abs().max(lo.abs()).max(1.0) {
        span * 0.05
    } else {
        hi.abs().max(1.0) * 0.1
    };
    Some((lo - pad, hi + pad))
}

/// A tick value: at most three decimals, trailing zeros dropped.
fn tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// The corner of the panel where the legend covers the fewest points.
fn legend_corner(panel: &Panel, x: (f64, f64), y: (f64, f64)) -> SeriesLabelPosition {
    let named = panel.series.iter().filter(|s| !s.name.is_empty()).count();
    let height = (0.08 * named as f64 + 0.06).min(0.7);
    let width = 0.5;
    let corners = [
        (SeriesLabelPosition::UpperRight, 1.0 - width, 1.0 - height),
        (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - height),
        (SeriesLabelPosition::LowerRight, 1.0 - width, 0.0),
        (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
    ];
    let mut counts = [0usize; 4];
    for s in &panel.series {
        let pts: Vec<(f64, f64)> = finite(&s.points)
            .map(|p| ((p.0 - x.0) / (x.1 - x.0), (p.1 - y.0) / (y.1 - y.0)))
            .collect();
        // The segments between points count too (a line of two points
        // crosses the whole panel).
        let mut samples = pts.clone();
        if s.style.line != Line::None {
            for w in pts.windows(2) {
                for k in 1..10 {
                    let t = f64::from(k) / 10.0;
                    samples.push((
                        w[0].0 + (w[1].0 - w[0].0) * t,
                        w[0].1 + (w[1].1 - w[0].1) * t,
                    ));
                }
            }
        }
        for (u, v) in samples {
            for (count, &(_, cx, cy)) in counts.iter_mut().zip(&corners) {
                if u >= cx && u <= cx + width && v >= cy && v <= cy + height {
                    *count += 1;
                }
            }
        }
    }
    let best = (0..4).min_by_key(|&k| counts[k]).unwrap_or(0);
    corners[best].0.clone()
}

/// The mark of a style at one point (data or pixel coordinates); with
/// `sample`, the legend's sample instead: a short stretch of the line with
/// the mark on it.
struct Mark<C> {
    at: C,
    style: Style,
    sample: bool,
}

impl<'b, C> PointCollection<'b, C> for &'b Mark<C> {
    type Point = &'b C;
    type IntoIter = std::iter::Once<&'b C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Mark<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let style = &self.style;
        let c = colour(style.colour);
        let (x, y) = if self.sample {
            // A 34-pixel stretch of the line, the mark in its middle.
            let line = c.stroke_width(style.width);
            match (style.line, dashes(style.line, style.width)) {
                (Line::None, _) => {}
                (_, Some((dash, gap))) => {
                    let (dash, gap) = (dash.min(10) as i32, gap.min(6) as i32);
                    let mut from = 0;
                    while from < 34 {
                        let to = (from + dash).min(34);
                        backend.draw_line((x + from, y), (x + to, y), &line)?;
                        from = to + gap;
                    }
                }
                (_, None) => backend.draw_line((x, y), (x + 34, y), &line)?,
            }
            (x + 17, y)
        } else {
            (x, y)
        };
        let r = style.width as i32 + 3;
        let fill = c.filled();
        let stroke = c.stroke_width(2);
        match style.marker {
            Marker::None => Ok(()),
            Marker::Circle => backend.draw_circle((x, y), r as u32, &fill, true),
            Marker::Square => backend.draw_rect((x - r, y - r), (x + r, y + r), &fill, true),
            Marker::Triangle => backend.fill_polygon(
                [(x, y - r - 1), (x + r + 1, y + r), (x - r - 1, y + r)],
                &fill,
            ),
            Marker::Diamond => backend.draw_path(
                [
                    (x, y - r - 1),
                    (x + r + 1, y),
                    (x, y + r + 1),
                    (x - r - 1, y),
                    (x, y - r - 1),
                ],
                &stroke,
            ),
            Marker::Cross => {
                backend.draw_line((x - r, y - r), (x + r, y + r), &stroke)?;
                backend.draw_line((x - r, y + r), (x + r, y - r), &stroke)
            }
        }
    }
}

/// Dash and gap lengths in pixels of a line style.
fn dashes(line: Line, width: u32) -> Option<(u32, u32)> {
    match line {
        Line::Dashed => Some((12 + 2 * width, 7 + width)),
        Line::Dotted => Some((width + 2, width + 4)),
        Line::Solid | Line::None => None,
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x_range: (f64, f64),
    x_label: Option<&str>,
) -> DrawResult<DB> {
    let y_data = range(
        panel
            .series
            .iter()
            .flat_map(|s| finite(&s.points).map(|p| p.1)),
    );
    let (y_lo, y_hi) = y_data.unwrap_or((0.0, 1.0));
    let (x_lo, x_hi) = x_range;
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN * 2)
        .x_label_area_size(if x_label.is_some() {
            X_LABEL_STRIP
        } else {
            X_LABEL_STRIP - 22
        })
        .y_label_area_size(Y_LABEL_STRIP)
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?;
    let format = |v: &f64| tick(*v);
    // Whole-number x values (iterations, trials) get whole-number ticks.
    let whole = panel
        .series
        .iter()
        .flat_map(|s| finite(&s.points))
        .all(|p| p.0.fract() == 0.0);
    let x_ticks = if whole {
        ((x_hi - x_lo).floor() as usize + 1).clamp(2, 10)
    } else {
        10
    };
    chart
        .configure_mesh()
        .x_labels(x_ticks)
        .y_labels(8)
        .x_label_formatter(&format)
        .y_label_formatter(&format)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(AXIS_SIZE))
        .x_desc(x_label.unwrap_or(""))
        .y_desc(panel.y_label.as_str())
        .bold_line_style(INK.mix(0.12))
        .light_line_style(TRANSPARENT)
        .axis_style(INK.mix(0.8))
        .draw()?;
    if y_lo < 0.0 && y_hi > 0.0 {
        chart.draw_series(LineSeries::new(
            [(x_lo, 0.0), (x_hi, 0.0)],
            INK.mix(0.45).stroke_width(1),
        ))?;
    }
    if y_data.is_none() {
        chart.draw_series(std::iter::once(Text::new(
            "no data",
            ((x_lo + x_hi) / 2.0, (y_lo + y_hi) / 2.0),
            font(AXIS_SIZE)
                .color(&RGBColor(90, 90, 90))
                .pos(Pos::new(HPos::Center, VPos::Center)),
        )))?;
    }
    let count = panel.series.len().max(1);
    for (k, s) in panel.series.iter().enumerate() {
        let style = s.style;
        let c = colour(style.colour);
        let line = c.stroke_width(style.width);
        let points: Vec<(f64, f64)> = finite(&s.points).collect();
        let anno = match (style.line, dashes(style.line, style.width)) {
            (Line::None, _) => chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?,
            (_, Some((dash, gap))) => chart.draw_series(DashedLineSeries::new(
                points.iter().copied(),
                dash,
                gap,
                line,
            ))?,
            (_, None) => chart.draw_series(LineSeries::new(points.iter().copied(), line))?,
        };
        if !s.name.is_empty() {
            let name = if points.is_empty() {
                format!("{} (no data)", s.name)
            } else {
                s.name.clone()
            };
            anno.label(name).legend(move |at| Mark {
                at,
                style,
                sample: true,
            });
        }
        if style.marker != Marker::None {
            // Every point of a short series; about fifteen of a long one,
            // each series shifted so that their marks do not pile up.
            let step = if style.line == Line::None {
                1
            } else {
                (points.len() / 15).max(1)
            };
            let first = if step > 1 { k * step / count } else { 0 };
            chart.draw_series(points.iter().skip(first).step_by(step).map(|&p| Mark {
                at: p,
                style,
                sample: false,
            }))?;
        }
    }
    if panel.series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .position(legend_corner(panel, x_range, (y_lo, y_hi)))
            .margin(10)
            .legend_area_size(44)
            .background_style(WHITE.mix(0.92))
            .border_style(INK.mix(0.5))
            .label_font(font(LEGEND_SIZE))
            .draw()?;
    }
    Ok(())
}

/// `text` broken between words into lines at most `width` pixels wide (a
/// word wider than that gets a line of its own).
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    width: u32,
) -> Result<Vec<String>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_owned()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || area.estimate_text_size(&candidate, style)?.0 <= width {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_owned()));
        }
    }
    lines.push(line);
    Ok(lines)
}

fn draw_on<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, figure: &Figure) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let (width, _) = root.dim_in_pixel();
    let caption_style = font(CAPTION_SIZE).color(&RGBColor(60, 60, 60));
    let title_style = font(TITLE_SIZE);
    let room = width.saturating_sub(40);
    let titles = wrap(root, &figure.title, &title_style, room)?;
    let captions = wrap(root, &figure.caption, &caption_style, room)?;
    let band = TITLE_BAND
        + TITLE_LINE * (titles.len().max(1) as u32 - 1)
        + CAPTION_LINE * (captions.len().max(1) as u32 - 1);
    let (top, body) = root.split_vertically(band);
    let centre = width as i32 / 2;
    let mut y = 8;
    for (lines, style, step) in [
        (&titles, &title_style, TITLE_LINE),
        (&captions, &caption_style, CAPTION_LINE),
    ] {
        for line in lines {
            top.draw(&Text::new(
                line.as_str(),
                (centre, y),
                style.pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
            y += step as i32;
        }
        // The caption starts just under the title's last line.
        y -= TITLE_LINE as i32 - (TITLE_SIZE as i32 + 4);
    }
    let x_range = range(
        figure
            .panels
            .iter()
            .flat_map(|p| &p.series)
            .flat_map(|s| finite(&s.points).map(|p| p.0)),
    )
    .unwrap_or((0.0, 1.0));
    let empty = [Panel {
        y_label: String::new(),
        series: Vec::new(),
    }];
    let panels = if figure.panels.is_empty() {
        &empty[..]
    } else {
        &figure.panels[..]
    };
    let areas = body.split_evenly((panels.len(), 1));
    for (k, (area, panel)) in areas.iter().zip(panels).enumerate() {
        let last = k + 1 == panels.len();
        draw_panel(
            area,
            panel,
            x_range,
            last.then_some(figure.x_label.as_str()),
        )?;
    }
    root.present()
}

/// Draws `figure` as a PNG and an SVG; `name` names it in errors.
pub fn render(figure: &Figure, name: &str) -> Result<Drawn, HostError> {
    let error = |message: String| HostError::Plot {
        path: PathBuf::from(name),
        message,
    };
    let (w, h) = figure.size;
    if !(200..=8192).contains(&w) || !(150..=8192).contains(&h) {
        return Err(error(format!(
            "a figure of {w} x {h} pixels (expected 200..8192 x 150..8192)"
        )));
    }
    register_font().map_err(error)?;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_on(&root, figure).map_err(|e| error(e.to_string()))?;
    }
    let mut png = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Best);
        let mut writer = encoder.write_header().map_err(|e| error(e.to_string()))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| error(e.to_string()))?;
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw_on(&root, figure).map_err(|e| error(e.to_string()))?;
    }
    Ok(Drawn { png, svg })
}

/// Draws `figure` into `dir/STEM.png` and `dir/STEM.svg`; returns both paths.
pub fn write(figure: &Figure, dir: &Path, stem: &str) -> Result<Vec<PathBuf>, HostError> {
    let drawn = render(figure, &format!("{stem}.png"))?;
    Ok(vec![
        super::write_text(dir, &format!("{stem}.png"), &drawn.png)?,
        super::write_text(dir, &format!("{stem}.svg"), &drawn.svg)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZE: (u32, u32) = (1000, 600);

    fn figure() -> Figure {
        let curve: Vec<(f64, f64)> = (0..=24)
            .map(|i| (f64::from(i), 40.0 * (1.0 - (-f64::from(i) / 6.0).exp())))
            .collect();
        let dots: Vec<(f64, f64)> = (1..=4)
            .map(|k| (f64::from(5 * k), 10.0 * f64::from(k)))
            .collect();
        Figure {
            title: "Learning curve of seed 7".to_owned(),
            caption: "best F_R 41.5 mm; 420 simulated, 40 real trials".to_owned(),
            x_label: "iteration".to_owned(),
            panels: vec![Panel {
                y_label: "fitness [mm]".to_owned(),
                series: vec![
                    Series {
                        name: "best F_C".to_owned(),
                        points: curve,
                        style: Style::new(VERMILION, Line::Solid, Marker::None, 3),
                    },
                    Series {
                        name: "F_R measured".to_owned(),
                        points: dots,
                        style: Style::new(GREEN, Line::None, Marker::Circle, 2),
                    },
                    Series {
                        name: "no such thing".to_owned(),
                        points: vec![(1.0, f64::NAN)],
                        style: Style::new(BLUE, Line::Dashed, Marker::Square, 2),
                    },
                ],
            }],
            size: SIZE,
        }
    }

    /// The PNG's pixels as RGB rows, and its size.
    fn pixels(png: &[u8]) -> (Vec<u8>, u32, u32) {
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (buf, info.width, info.height)
    }

    /// Pixels darker than the grid lines in `x0..x1` by `y0..y1`: glyphs
    /// (text is black; grid lines and the background are light).
    fn dark(rgb: &[u8], width: u32, (x0, x1): (u32, u32), (y0, y1): (u32, u32)) -> usize {
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = (y * width + x) as usize * 3;
                if rgb[i] < 110 && rgb[i + 1] < 110 && rgb[i + 2] < 110 {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn text_is_drawn_in_the_title_band_and_the_tick_label_strips() {
        let drawn = render(&figure(), "test.png").unwrap();
        let (rgb, w, h) = pixels(&drawn.png);
        assert_eq!((w, h), SIZE);
        let title = dark(&rgb, w, (w / 4, 3 * w / 4), (0, TITLE_BAND));
        assert!(title > 300, "{title} dark pixels in the title band");
        // Under the plotting area, past the tick marks: the x tick labels.
        let axis_y = h - MARGIN - X_LABEL_STRIP;
        let x_ticks = dark(
            &rgb,
            w,
            (MARGIN + Y_LABEL_STRIP, w - 2 * MARGIN),
            (axis_y + 7, axis_y + 26),
        );
        assert!(x_ticks > 100, "{x_ticks} dark pixels in the x tick strip");
        // Left of the plotting area, past the tick marks: the y tick labels.
        let axis_x = MARGIN + Y_LABEL_STRIP;
        let y_ticks = dark(
            &rgb,
            w,
            (axis_x - 48, axis_x - 7),
            (TITLE_BAND + MARGIN, axis_y),
        );
        assert!(y_ticks > 100, "{y_ticks} dark pixels in the y tick strip");
        // The count is of glyphs, not of the picture: the bottom margin has
        // none, and neither has the title band of a figure without a title.
        let blank = dark(&rgb, w, (0, w), (h - 4, h));
        assert_eq!(blank, 0, "the bottom margin is empty");
        let untitled = Figure {
            title: String::new(),
            caption: String::new(),
            ..figure()
        };
        let (rgb, w, _) = pixels(&render(&untitled, "untitled.png").unwrap().png);
        assert_eq!(dark(&rgb, w, (0, w), (0, TITLE_BAND)), 0);
    }

    /// The contents of the SVG's `<text>` elements, trimmed.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..];
                Some(body[..body.find("</text>")?].trim().to_owned())
            })
            .collect()
    }

    #[test]
    fn the_svg_holds_titles_labels_ticks_and_legend_as_text() {
        let svg = render(&figure(), "test.svg").unwrap().svg;
        let texts = texts(&svg);
        for text in [
            "Learning curve of seed 7",
            "best F_R 41.5 mm; 420 simulated, 40 real trials",
            "iteration",
            "fitness [mm]",
            "best F_C",
            "F_R measured",
            "no such thing (no data)",
            "20",
        ] {
            assert!(
                texts.iter().any(|t| t == text),
                "the SVG lacks {text}: {texts:?}"
            );
        }
        assert!(svg.contains("font-family=\"DejaVu Sans, sans-serif\""));
    }

    #[test]
    fn the_same_figure_gives_the_same_bytes() {
        let a = render(&figure(), "a").unwrap();
        let b = render(&figure(), "b").unwrap();
        assert_eq!(a, b);
        let mut other = figure();
        other.panels[0].series[1].points[0].1 += 1.0;
        assert_ne!(render(&other, "c").unwrap().png, a.png);
    }

    fn with_empty_panel() -> Figure {
        let mut fig = figure();
        fig.panels.push(Panel {
            y_label: "ΔF [mm]".to_owned(),
            series: vec![Series {
                name: "ΔF".to_owned(),
                points: vec![(f64::NAN, 1.0), (2.0, f64::INFINITY)],
                style: Style::new(PURPLE, Line::Dotted, Marker::Diamond, 2),
            }],
        });
        fig.size = (1000, 800);
        fig
    }

    #[test]
    fn a_panel_without_finite_points_says_no_data() {
        let drawn = render(&with_empty_panel(), "empty.png").unwrap();
        let all = texts(&drawn.svg);
        assert!(all.iter().any(|t| t == "no data"), "{all:?}");
        assert!(all.iter().any(|t| t == "ΔF (no data)"), "{all:?}");
        let (rgb, w, h) = pixels(&drawn.png);
        // The lower panel's middle holds the note.
        let note = dark(
            &rgb,
            w,
            (w / 2 - 60, w / 2 + 60),
            (h * 3 / 4 - 40, h * 3 / 4 + 20),
        );
        assert!(note > 50, "{note}");
        // Nothing at all, and no panels: still a figure, never a panic.
        let nothing = Figure {
            panels: Vec::new(),
            ..figure()
        };
        let svg = render(&nothing, "nothing").unwrap().svg;
        assert!(texts(&svg).iter().any(|t| t == "no data"));
        let tiny = Figure {
            size: (0, 0),
            ..figure()
        };
        assert!(render(&tiny, "tiny").is_err());
    }

    #[test]
    fn ticks_are_short_and_legends_avoid_the_data() {
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(-0.0001), "0");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(-12.125), "-12.125");
        // A curve rising to the upper right: the legend goes elsewhere.
        let panel = Panel {
            y_label: String::new(),
            series: vec![Series {
                name: "rising".to_owned(),
                points: (0..=10).map(|i| (f64::from(i), f64::from(i))).collect(),
                style: Style::new(BLACK, Line::Solid, Marker::None, 1),
            }],
        };
        let corner = legend_corner(&panel, (0.0, 10.0), (0.0, 10.0));
        assert!(
            matches!(
                corner,
                SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerRight
            ),
            "{corner:?}"
        );
    }

    /// Writes the test figure where a person can look at it:
    /// `cargo test -p gaitlab-host plot::tests::look -- --ignored`.
    #[test]
    #[ignore]
    fn look() {
        let dir = std::env::temp_dir().join("gaitlab-plot-look");
        std::fs::create_dir_all(&dir).unwrap();
        write(&figure(), &dir, "figure").unwrap();
        write(&with_empty_panel(), &dir, "empty").unwrap();
    }
}
