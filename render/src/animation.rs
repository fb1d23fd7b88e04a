//! The frames of a replay: their times, where the camera looks in each, and
//! drawing one.
//!
//! The camera follows the robot in jumps: it stays put while the pelvis is
//! within a dead zone around the camera's target and re-centres on it when
//! it leaves. Between jumps the ground stands still, so the viewer sees the
//! feet land on it (a camera glued to the robot shows a treadmill), and a
//! GIF frame need only store the pixels that changed.

use tiny_skia::Pixmap;

use crate::camera::Camera;
use crate::geometry::V3;
use crate::painter;
use crate::raster::{self, Damage};
use crate::replay::Replay;
use crate::scene::Scene;
use crate::{Options, RenderError};

/// Height above the ground the camera looks at, in m (the robot's middle).
const TARGET_HEIGHT: f32 = 0.13;
/// Frames between two refreshes of the label (and it is refreshed at the
/// last frame). A label that changes in every frame makes every GIF frame
/// span from its corner to the robot, and the GIF costs half as much again:
/// at 25 frames per second, 10 frames refresh it 2.5 times a second.
const LABEL_FRAMES: usize = 10;
/// The dead zone's radius as a fraction of the image's width.
const DEAD_ZONE: f32 = 0.22;

/// The frames of one replay (and the one it is compared with).
pub struct Animation<'r, 'a> {
    main: &'r Replay<'a>,
    other: Option<&'r Replay<'a>>,
    options: Options,
    times: Vec<f32>,
    targets: Vec<V3>,
    /// The pelvis on the ground (x, y) at each frame's time.
    trail: Vec<[f32; 2]>,
}

impl<'r, 'a> Animation<'r, 'a> {
    /// The frames of `main` (with `other` drawn translucent) at
    /// `options.fps`: frame `k = 1, 2, ...` shows the trial at `k / fps`
    /// seconds, the last one its end.
    pub fn new(
        main: &'r Replay<'a>,
        other: Option<&'r Replay<'a>>,
        options: &Options,
    ) -> Result<Self, RenderError> {
        options.check()?;
        let duration = main.duration();
        let period = 1.0 / options.fps as f32;
        let count = ((duration / period) - 1e-3).ceil().max(1.0) as usize;
        let times: Vec<f32> = (1..=count)
            .map(|k| (k as f32 * period).min(duration))
            .collect();
        let dead_zone = DEAD_ZONE * options.width as f32 / options.pixels_per_metre;
        let mut target = ground_target(main.start());
        let targets = times
            .iter()
            .map(|&t| {
                let pelvis = main.row_at(t).pelvis_position;
                let (dx, dy) = (pelvis[0] - target[0], pelvis[1] - target[1]);
                if dx.hypot(dy) > dead_zone {
                    target = ground_target(pelvis);
                }
                target
            })
            .collect();
        let trail = times
            .iter()
            .map(|&t| {
                let p = main.row_at(t).pelvis_position;
                [p[0], p[1]]
            })
            .collect();
        Ok(Animation {
            main,
            other,
            options: *options,
            times,
            targets,
            trail,
        })
    }

    /// The number of frames.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no frames (never: a trace has at least one tick).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The trial time frame `index` shows, in s.
    pub fn time(&self, index: usize) -> f32 {
        self.times[index.min(self.times.len() - 1)]
    }

    /// The options the frames are drawn with.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// A blank pixmap of the frame size.
    pub(crate) fn pixmap(&self) -> Result<Pixmap, RenderError> {
        Pixmap::new(self.options.width, self.options.height).ok_or_else(|| RenderError::Options {
            message: format!(
                "no image of {} x {} pixels",
                self.options.width, self.options.height
            ),
        })
    }

    /// Draws frame `index` into `pixmap` (of the frame size), from the
    /// following camera.
    pub(crate) fn draw(&self, index: usize, pixmap: &mut Pixmap) {
        let index = index.min(self.times.len() - 1);
        let (camera, scene) = self.view(index, pixmap);
        painter::paint(pixmap, &camera, &scene);
    }

    /// Draws the trial at `time_s` into `pixmap` with the camera centred on
    /// the pelvis, `zoom` times closer than the animation's (a filmstrip's
    /// panel).
    pub(crate) fn draw_centred(&self, time_s: f32, zoom: f32, pixmap: &mut Pixmap) {
        let target = ground_target(self.main.row_at(time_s).pelvis_position);
        let camera = Camera::new(
            target,
            self.options.pixels_per_metre * zoom,
            pixmap.width(),
            pixmap.height(),
        );
        let shown = self.times.partition_point(|&t| t <= time_s);
        let scene = Scene::at(self.main, self.other, time_s, time_s, &self.trail[..shown]);
        painter::paint(pixmap, &camera, &scene);
    }

    /// The camera and the scene of frame `index` (checked).
    fn view(&self, index: usize, pixmap: &Pixmap) -> (Camera, Scene) {
        let step = LABEL_FRAMES;
        let label = if index + 1 == self.times.len() {
            index
        } else {
            index / step * step
        };
        let time = self.times[index];
        let trail = &self.trail[..=index];
        let scene = Scene::at(self.main, self.other, time, self.times[label], trail);
        (self.camera(self.targets[index], pixmap), scene)
    }

    fn camera(&self, target: V3, pixmap: &Pixmap) -> Camera {
        Camera::new(
            target,
            self.options.pixels_per_metre,
            pixmap.width(),
            pixmap.height(),
        )
    }

    /// Frame `index` as RGBA bytes, row by row (for tests and other encoders).
    pub fn frame_rgba(&self, index: usize) -> Result<Vec<u8>, RenderError> {
        let mut pixmap = self.pixmap()?;
        self.draw(index, &mut pixmap);
        Ok(pixmap.take())
    }
}

/// Draws an animation's frames in order on one canvas, keeping the
/// background (ground, grid, lines, the trail so far) while the camera
/// stays put and repainting only where the last frame drew: a frame costs
/// only what moves. Each frame has the same pixels as [`Animation::draw`]
/// gives it.
pub(crate) struct Frames<'x, 'r, 'a> {
    animation: &'x Animation<'r, 'a>,
    background: Pixmap,
    canvas: Pixmap,
    target: Option<V3>,
    /// Trail segments already on the background.
    trail_drawn: usize,
    /// Where the last frame's foreground drew: the scene, the label.
    foreground: [Damage; 2],
    /// The last label's lines and pixels.
    label: (Vec<(String, [u8; 3])>, Pixmap),
}

impl<'x, 'r, 'a> Frames<'x, 'r, 'a> {
    /// Ready to draw the frames of `animation`, first to last.
    pub(crate) fn new(animation: &'x Animation<'r, 'a>) -> Result<Self, RenderError> {
        Ok(Frames {
            animation,
            background: animation.pixmap()?,
            canvas: animation.pixmap()?,
            target: None,
            trail_drawn: 0,
            foreground: [Damage::NONE; 2],
            label: (Vec::new(), painter::label(&[], animation.options.width)),
        })
    }

    /// Draws frame `index` (the one after the last drawn, for the
    /// background to be reused); returns it and the areas outside which it
    /// equals the frame drawn before.
    pub(crate) fn draw(&mut self, index: usize) -> (&Pixmap, [Damage; 2]) {
        let animation = self.animation;
        let index = index.min(animation.times.len() - 1);
        let target = animation.targets[index];
        let (camera, scene) = animation.view(index, &self.canvas);
        let (width, height) = (self.canvas.width(), self.canvas.height());
        let mut damage = if self.target != Some(target) {
            painter::background(&mut self.background, &camera, &scene);
            self.target = Some(target);
            self.trail_drawn = 0;
            [Damage::all(width, height), Damage::NONE]
        } else {
            self.foreground
        };
        damage[0] = damage[0].union(painter::trail(
            &mut self.background,
            &camera,
            &scene.trail,
            self.trail_drawn,
        ));
        self.trail_drawn = self.trail_drawn.max(scene.trail.len().saturating_sub(1));
        for area in damage {
            raster::copy_area(&self.background, &mut self.canvas, area);
        }
        if self.label.0 != scene.label {
            self.label = (scene.label.clone(), painter::label(&scene.label, width));
        }
        self.foreground = painter::foreground(&mut self.canvas, &camera, &scene, &self.label.1);
        let [scene_drawn, label_drawn] = self.foreground;
        (
            &self.canvas,
            [damage[0].union(scene_drawn), damage[1].union(label_drawn)],
        )
    }
}

/// The camera's target over a point on the ground.
fn ground_target(p: [f32; 3]) -> V3 {
    [p[0], p[1], TARGET_HEIGHT]
}

#[cfg(test)]
mod tests {
    use fuzzy_nostd::WalkParams;
    use gaitlab_sim::{Environment, Gait, Settings, Simulator, Trace};

    use super::*;

    /// Frames drawn in order on a kept background are the frames drawn
    /// one by one from scratch, across a camera jump.
    #[test]
    fn frames_drawn_in_order_equal_frames_drawn_alone() {
        let settings = Settings {
            walk_seconds: 1.0,
            ..Settings::default()
        };
        let sim = Simulator::robovie_m()
            .unwrap()
            .with_settings(settings)
            .unwrap();
        let mut trace = Trace::default();
        let gait = Gait::Walk(WalkParams::DEFAULT);
        sim.run_traced(&gait, &Environment::nominal(), 0, Some(&mut trace));
        let replay = Replay::new(sim.model(), trace, &settings).unwrap();
        // A small image, so that the camera has to jump.
        let options = Options {
            width: 40,
            height: 60,
            pixels_per_metre: 2000.0,
            ..Options::default()
        };
        let animation = Animation::new(&replay, None, &options).unwrap();
        assert!(
            animation.targets.windows(2).any(|t| t[0] != t[1]),
            "no jump"
        );
        let mut frames = Frames::new(&animation).unwrap();
        let mut previous = animation.frame_rgba(0).unwrap();
        let width = options.width as usize;
        for index in 0..animation.len() {
            let (pixmap, damage) = frames.draw(index);
            let alone = animation.frame_rgba(index).unwrap();
            assert!(pixmap.data() == alone, "frame {index}");
            // Outside the damage, nothing changed since the frame before.
            for (i, (a, b)) in alone
                .chunks_exact(4)
                .zip(previous.chunks_exact(4))
                .enumerate()
            {
                let (x, y) = (i % width, i / width);
                let inside = damage
                    .iter()
                    .any(|d| (d.x0..d.x1).contains(&x) && (d.y0..d.y1).contains(&y));
                assert!(
                    inside || a == b,
                    "frame {index}: ({x}, {y}) changed outside {damage:?}"
                );
            }
            previous = alone;
        }
    }
}
