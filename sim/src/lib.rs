//! # gaitlab-sim — the robot in Rapier3d
//!
//! **Side: host.** A Rapier3d world with the Robovie-M loaded from its URDF
//! file, hobby-servo models, a torso accelerometer, and the walking and
//! kicking trials of the paper, scored with its fitness functions. The
//! controller that runs here is fuzzy-nostd, the very crate the firmware
//! links.
//!
//! Two kinds of world share this code:
//! - the *nominal* simulation the learner uses: only the joints the
//!   controller drives are simulated, the others are frozen and their links
//!   merged, with no noise — fast and deterministic;
//! - *reality profiles* (`robots/reality/*.toml`), which stand in for the
//!   real robot when none is attached: the full 22-joint robot, the physical
//!   changes a simulator typically misses, and trial-to-trial noise.
//!
//! The gap between them is a modelling gap, as between USARSim and the real
//! robot in the paper.

mod batch;
mod error;
#[cfg(feature = "hil")]
pub mod hil;
pub mod pitch;
pub mod profile;
pub mod robot;
pub mod servo;
mod session;
pub mod trace;
pub mod trial;

pub use batch::Job;
pub use error::SimError;
pub use onboard_protocol::FallRule;
pub use profile::{Environment, ModelDetail, ServoProfile};
pub use robot::{PlacedBox, RobotModel, STEP_CLEARANCE_M};
pub use session::Session;
pub use trace::{Trace, TraceRow};
pub use trial::{Gait, Settings, Simulator, TrialResult, fitness};
