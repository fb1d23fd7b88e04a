//! # gaitlab-render — see a trial before it runs on the robot
//!
//! **Side: host.** Replays a recorded trial (a [`gaitlab_sim::Trace`]: from
//! `gaitlab trial --trace`, or a hardware-in-the-loop run with the firmware
//! or the emulated robot) as an animated GIF or a PNG filmstrip, drawn on
//! the CPU with tiny-skia: no GPU, no window system, no font files.
//!
//! Each frame shows the robot's links as shaded boxes placed by forward
//! kinematics from the trace's measured joint angles and pelvis pose
//! ([`gaitlab_sim::RobotModel::boxes_at`]), their shadows, the ground grid,
//! the start line, the ball and goal of a kick, the pelvis's trail, and the
//! elapsed time and fitness so far in the top-left corner. A second trace
//! (`--compare`) is drawn over it, translucent. The same trace always gives
//! the same bytes: a fixed palette, no clock, no hash-ordered iteration.
//!
//! ```no_run
//! # fn main() -> Result<(), gaitlab_render::RenderError> {
//! let model = gaitlab_sim::Simulator::robovie_m()?.model().clone();
//! let trace = gaitlab_sim::Trace::read_csv_file("walk.csv".as_ref())?;
//! let settings = gaitlab_sim::Settings::default();
//! let replay = gaitlab_render::Replay::new(&model, trace, &settings)?;
//! let animation = gaitlab_render::Animation::new(&replay, None, &Default::default())?;
//! std::fs::write("walk.gif", gaitlab_render::gif(&animation)?).unwrap();
//! # Ok(()) }
//! ```

mod animation;
mod camera;
mod error;
mod filmstrip;
mod font;
mod geometry;
mod gif_out;
mod painter;
mod palette;
mod raster;
mod replay;
mod scene;

pub use animation::Animation;
pub use error::RenderError;
pub use filmstrip::{filmstrip, filmstrip_rows};
pub use gif_out::{gif, gif_on_threads};
pub use replay::{Ending, Replay, Status};

/// How a replay is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Frame width, in pixels.
    pub width: u32,
    /// Frame height, in pixels.
    pub height: u32,
    /// Frames per second of trial time (a GIF counts delays in hundredths
    /// of a second, so 25 plays at the trial's own pace).
    pub fps: u32,
    /// Scale, in pixels per metre: the standing robot (about 0.32 m to the
    /// top of its torso) is about 140 pixels tall at the default, and a
    /// filmstrip's panels are 1.5 times closer.
    pub pixels_per_metre: f32,
    /// Panels in a filmstrip.
    pub filmstrip_frames: u32,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            width: 320,
            height: 240,
            fps: 25,
            pixels_per_metre: 440.0,
            filmstrip_frames: 8,
        }
    }
}

impl Options {
    /// Checks that the options make a picture.
    pub fn check(&self) -> Result<(), RenderError> {
        let problem = if self.width == 0 || self.height == 0 {
            Some(format!(
                "a frame of {} x {} pixels",
                self.width, self.height
            ))
        } else if self.width > 4096 || self.height > 4096 {
            Some(format!(
                "a frame of {} x {} pixels is larger than 4096 x 4096",
                self.width, self.height
            ))
        } else if !(1..=100).contains(&self.fps) {
            Some(format!(
                "{} frames per second (expected 1 to 100)",
                self.fps
            ))
        } else if !(self.pixels_per_metre.is_finite() && self.pixels_per_metre > 0.0) {
            Some(format!(
                "a scale of {} pixels per metre",
                self.pixels_per_metre
            ))
        } else if !(1..=64).contains(&self.filmstrip_frames) {
            Some(format!(
                "{} filmstrip panels (expected 1 to 64)",
                self.filmstrip_frames
            ))
        } else {
            None
        };
        problem.map_or(Ok(()), |message| Err(RenderError::Options { message }))
    }
}
