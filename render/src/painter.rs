//! Draws a [`Scene`] through a [`Camera`] into a pixmap, back to front
//! (painter's algorithm): the ground and its grid, lines and trail (with
//! tiny-skia, anti-aliased), the robots' shadows, then every visible box
//! face and the ball sorted by depth, then the label (with [`raster`]).

use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::camera::Camera;
use crate::font;
use crate::geometry::{V3, centroid, convex_hull, dot, normalize, sub};
use crate::raster::{self, Damage};
use crate::scene::Scene;

const GROUND: [u8; 3] = [62, 92, 66];
const GRID: [u8; 3] = [84, 118, 88];
const GROUND_LINE: [u8; 3] = [225, 225, 225];
const TRAIL: [u8; 3] = [250, 220, 60];
const TRAIL_WIDTH: f32 = 2.0;
const BALL: [u8; 3] = [255, 140, 20];
const LABEL_BACKGROUND: [u8; 4] = [24, 28, 26, 255];
const SHADOW: [u8; 4] = [0, 0, 0, 90];
/// Grid spacing and how far the grid reaches from the camera's target, in m.
const GRID_STEP: f32 = 0.1;
const GRID_REACH: f32 = 3.0;
/// Where the light comes from (the camera's side, above).
const LIGHT: V3 = [0.35, -0.55, 0.75];

/// The faces of a box, as corner numbers (see `PlacedBox::corners`), each
/// going round the face.
const FACES: [[usize; 4]; 6] = [
    [0, 2, 6, 4],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 3, 7, 6],
    [0, 1, 3, 2],
    [4, 5, 7, 6],
];

/// Something drawn in depth order.
enum Item {
    Face {
        points: [(f32, f32); 4],
        rgba: [u8; 4],
    },
    Ball {
        centre: (f32, f32),
        radius: f32,
    },
}

/// Draws `scene` seen by `camera` into `pixmap`: [`background`], the whole
/// [`trail`], then [`foreground`].
pub(crate) fn paint(pixmap: &mut Pixmap, camera: &Camera, scene: &Scene) {
    background(pixmap, camera, scene);
    trail(pixmap, camera, &scene.trail, 0);
    let label = label(&scene.label, pixmap.width());
    foreground(pixmap, camera, scene, &label);
}

/// What stays put while the camera does: the ground, its grid and the start
/// and goal lines. `pixmap` is cleared first.
pub(crate) fn background(pixmap: &mut Pixmap, camera: &Camera, scene: &Scene) {
    let target = camera.target();
    pixmap.fill(color([GROUND[0], GROUND[1], GROUND[2], 255]));
    grid(pixmap, camera, target);
    for &x in &scene.ground_lines {
        let line = [
            [x, target[1] - GRID_REACH, 0.0],
            [x, target[1] + GRID_REACH, 0.0],
        ];
        stroke(pixmap, camera, &line, GROUND_LINE, 2.0);
    }
}

/// The pelvis's trail on the ground: the segments that end at the points
/// `from + 1 ..` (each drawn on its own, so that a trail drawn piece by
/// piece, frame after frame, has the same pixels as one drawn at once);
/// returns the pixels they may have changed.
pub(crate) fn trail(
    pixmap: &mut Pixmap,
    camera: &Camera,
    points: &[[f32; 2]],
    from: usize,
) -> Damage {
    let mut damage = Damage::NONE;
    for pair in points.windows(2).skip(from) {
        let segment = pair.iter().map(|p| [p[0], p[1], 0.0]).collect::<Vec<V3>>();
        stroke(pixmap, camera, &segment, TRAIL, TRAIL_WIDTH);
        let ends: Vec<(f32, f32)> = segment
            .iter()
            .map(|&p| {
                let (x, y, _) = camera.project(p);
                (x, y)
            })
            .collect();
        let area = Damage::around(&ends, TRAIL_WIDTH + 2.0, pixmap.width(), pixmap.height());
        damage = damage.union(area);
    }
    damage
}

/// What moves: the shadows, every visible box face and the ball in depth
/// order, and `label` (from [`label`]) in the top-left corner; returns the
/// pixels drawn on, the scene's and the label's apart (they lie far from
/// each other, and what lies between them has not changed).
pub(crate) fn foreground(
    pixmap: &mut Pixmap,
    camera: &Camera,
    scene: &Scene,
    label: &Pixmap,
) -> [Damage; 2] {
    let mut damage = shadows(pixmap, camera, scene);
    let mut items: Vec<(f32, Item)> = Vec::new();
    let light = normalize(LIGHT);
    for solid in &scene.solids {
        let centre = centroid(&solid.corners);
        for face in FACES {
            let corners = face.map(|i| solid.corners[i]);
            let normal = normalize(sub(centroid(&corners), centre));
            if dot(normal, camera.forward()) >= 0.0 {
                continue;
            }
            let shade = 0.45 + 0.55 * dot(normal, light).max(0.0);
            let rgb = solid
                .rgb
                .map(|c| (f32::from(c) * shade).round().min(255.0) as u8);
            let projected = corners.map(|p| camera.project(p));
            let depth = projected.iter().map(|p| p.2).sum::<f32>() / 4.0;
            items.push((
                depth,
                Item::Face {
                    points: projected.map(|p| (p.0, p.1)),
                    rgba: [rgb[0], rgb[1], rgb[2], solid.alpha],
                },
            ));
        }
    }
    if let Some(ball) = scene.ball {
        let (x, y, depth) = camera.project(ball);
        let radius = gaitlab_sim::pitch::BALL_RADIUS * camera.scale();
        items.push((
            depth,
            Item::Ball {
                centre: (x, y),
                radius,
            },
        ));
    }
    // Far first; a stable sort keeps equal depths in scene order, so the
    // same scene always paints the same pixels.
    items.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, item) in &items {
        let drawn = match item {
            Item::Face { points, rgba } => raster::fill_convex(pixmap, points, *rgba),
            Item::Ball { centre, radius } => ball(pixmap, *centre, *radius),
        };
        damage = damage.union(drawn);
    }
    [damage, raster::blit(label, pixmap)]
}

fn color(rgba: [u8; 4]) -> Color {
    Color::from_rgba8(rgba[0], rgba[1], rgba[2], rgba[3])
}

fn paint_of(rgba: [u8; 4]) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color(color(rgba));
    paint.anti_alias = true;
    paint
}

/// A polyline through world points.
fn stroke(pixmap: &mut Pixmap, camera: &Camera, points: &[V3], rgb: [u8; 3], width: f32) {
    let projected: Vec<(f32, f32)> = points
        .iter()
        .map(|&p| {
            let (x, y, _) = camera.project(p);
            (x, y)
        })
        .collect();
    let Some((first, rest)) = projected.split_first() else {
        return;
    };
    let mut builder = PathBuilder::new();
    builder.move_to(first.0, first.1);
    for p in rest {
        builder.line_to(p.0, p.1);
    }
    if let Some(path) = builder.finish() {
        let stroke = Stroke {
            width,
            ..Stroke::default()
        };
        let paint = paint_of([rgb[0], rgb[1], rgb[2], 255]);
        pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
}

/// Ground grid lines every [`GRID_STEP`] around `target`, on whole
/// multiples of the step so that the grid stays put when the camera moves.
fn grid(pixmap: &mut Pixmap, camera: &Camera, target: V3) {
    let mut builder = PathBuilder::new();
    let steps = (GRID_REACH / GRID_STEP) as i32;
    let base = [
        (target[0] / GRID_STEP).round() as i32,
        (target[1] / GRID_STEP).round() as i32,
    ];
    for k in -steps..=steps {
        for axis in 0..2 {
            let at = (base[axis] + k) as f32 * GRID_STEP;
            let other = 1 - axis;
            let mut a = [0.0; 3];
            let mut b = [0.0; 3];
            a[axis] = at;
            b[axis] = at;
            a[other] = target[other] - GRID_REACH;
            b[other] = target[other] + GRID_REACH;
            let (pa, pb) = (camera.project(a), camera.project(b));
            builder.move_to(pa.0, pa.1);
            builder.line_to(pb.0, pb.1);
        }
    }
    if let Some(path) = builder.finish() {
        let mut paint = paint_of([GRID[0], GRID[1], GRID[2], 255]);
        paint.anti_alias = false;
        pixmap.stroke_path(
            &path,
            &paint,
            &Stroke::default(),
            Transform::identity(),
            None,
        );
    }
}

/// Each shadow-casting box's outline straight down on the ground, darkened
/// once where outlines overlap (the union of the outlines).
fn shadows(pixmap: &mut Pixmap, camera: &Camera, scene: &Scene) -> Damage {
    let (width, height) = (pixmap.width(), pixmap.height());
    let mut spans: Vec<(usize, usize, usize)> = Vec::new();
    for solid in scene.solids.iter().filter(|s| s.shadow) {
        let mut points = solid.corners.map(|p| {
            let (x, y, _) = camera.project([p[0], p[1], 0.0]);
            (x, y)
        });
        let hull = convex_hull(&mut points);
        raster::convex_spans(&hull, width, height, |y, x0, x1| spans.push((y, x0, x1)));
    }
    spans.sort_unstable();
    let mut merged: Vec<(usize, usize, usize)> = Vec::with_capacity(spans.len());
    for (y, x0, x1) in spans {
        match merged.last_mut() {
            Some(last) if last.0 == y && x0 <= last.2 => last.2 = last.2.max(x1),
            _ => merged.push((y, x0, x1)),
        }
    }
    let mut damage = Damage::NONE;
    for (y, x0, x1) in merged {
        let drawn = raster::fill_rect(pixmap, x0 as u32, y as u32, (x1 - x0) as u32, 1, SHADOW);
        damage = damage.union(drawn);
    }
    damage
}

fn ball(pixmap: &mut Pixmap, centre: (f32, f32), radius: f32) -> Damage {
    let radius = radius.max(1.0);
    let drawn = raster::fill_convex(
        pixmap,
        &raster::circle(centre, radius),
        [BALL[0], BALL[1], BALL[2], 255],
    );
    let highlight = (centre.0 - 0.35 * radius, centre.1 - 0.35 * radius);
    raster::fill_convex(
        pixmap,
        &raster::circle(highlight, 0.35 * radius),
        [255, 210, 150, 255],
    );
    drawn
}

/// The label's lines on an opaque dark box, for an image `width` pixels
/// wide: the same lines always give the same pixels, wherever the camera
/// is, so a sequence of frames draws it once per change.
pub(crate) fn label(lines: &[(String, [u8; 3])], width: u32) -> Pixmap {
    let scale = font_scale(width);
    let margin = 2 * scale;
    let line = font::line_height(scale) + 3 * scale;
    let text_width = lines
        .iter()
        .map(|(text, _)| font::text_width(text, scale))
        .max()
        .unwrap_or(0);
    let size = (text_width + 2 * margin, line * lines.len() as u32 + margin);
    let mut pixmap = Pixmap::new(size.0.max(1), size.1.max(1))
        .unwrap_or_else(|| Pixmap::new(1, 1).expect("a one-pixel pixmap is always possible"));
    pixmap.fill(color(LABEL_BACKGROUND));
    for (i, (text, rgb)) in lines.iter().enumerate() {
        let y = margin + i as u32 * line;
        font::draw_text(
            &mut pixmap,
            margin,
            y,
            scale,
            text,
            [rgb[0], rgb[1], rgb[2], 255],
        );
    }
    pixmap
}

/// Pixels per font pixel: 1 up to 480 pixels wide, then larger.
fn font_scale(width: u32) -> u32 {
    (width / 480 + 1).min(4)
}
