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
use crate::replay::Replay;
use crate::scene::Scene;
use crate::{Options, RenderError};

/// Height above the ground the camera looks at, in m (the robot's middle).
const TARGET_HEIGHT: f32 = 0.13;
/// The dead zone's radius as a fraction of the image's width.
const DEAD_ZONE: f32 = 0.22;

/// The frames of one replay (and the one it is compared with).
pub struct Animation<'r, 'a> {
    main: &'r Replay<'a>,
    other: Option<&'r Replay<'a>>,
    options: Options,
    times: Vec<f32>,
    targets: Vec<V3>,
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
        Ok(Animation {
            main,
            other,
            options: *options,
            times,
            targets,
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
        self.draw_at(self.times[index], self.targets[index], pixmap);
    }

    /// Draws the trial at `time_s` into `pixmap` with the camera centred on
    /// the pelvis (a filmstrip's panel).
    pub(crate) fn draw_centred(&self, time_s: f32, pixmap: &mut Pixmap) {
        let target = ground_target(self.main.row_at(time_s).pelvis_position);
        self.draw_at(time_s, target, pixmap);
    }

    fn draw_at(&self, time_s: f32, target: V3, pixmap: &mut Pixmap) {
        let camera = Camera::new(
            target,
            self.options.pixels_per_metre,
            pixmap.width(),
            pixmap.height(),
        );
        let scene = Scene::at(self.main, self.other, time_s, &self.times);
        painter::paint(pixmap, &camera, &scene);
    }

    /// Frame `index` as RGBA bytes, row by row (for tests and other encoders).
    pub fn frame_rgba(&self, index: usize) -> Result<Vec<u8>, RenderError> {
        let mut pixmap = self.pixmap()?;
        self.draw(index, &mut pixmap);
        Ok(pixmap.take())
    }
}

/// The camera's target over a point on the ground.
fn ground_target(p: [f32; 3]) -> V3 {
    [p[0], p[1], TARGET_HEIGHT]
}
