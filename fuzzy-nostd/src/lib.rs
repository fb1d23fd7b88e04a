//! # fuzzy-nostd — the controller that runs both in simulation and on the robot
//!
//! **Side: robot and host.** This crate is linked unchanged by the Rapier
//! simulation on the host and by the firmware on the robot's Cortex-M4F, so
//! that a gait scored in simulation is, bit for bit, the gait the robot runs.
//! To keep that promise it is `#![no_std]` with no allocation and no `std`
//! feature, reads no clock (time is an argument), never panics on input, and
//! does all transcendental maths through one soft-float library (see
//! `math.rs`).
//!
//! It holds:
//! - [`engine`]: a fixed-capacity fuzzy inference engine (Mamdani,
//!   Takagi-Sugeno, Tsukamoto and hybrids) with fuzzylite's semantics and its
//!   [`term`]s, [`norm`]s and [`hedge`]s, enough to run fuzzylite's example
//!   controllers (read from FLL on the host by the `gaitlab-fll` crate),
//!   computing in the [`Real`] type of the build: `f32` on the robot (every
//!   type's default, so the controllers below are f32 engines), `f64` in the
//!   host's FLL tools, fuzzylite's precision;
//! - [`walk`] and [`kick`]: the paper's walking and kicking controllers,
//!   rule bases on that engine, behind the [`Controller`] trait;
//! - [`schema`]: each controller's tunable parameters with bounds, defaults
//!   and mutation steps, and the normalised cube the learner searches;
//! - [`joints`]: the robot's 22 joints, their names and limits.
//!
//! ```
//! use fuzzy_nostd::{Controller, WalkController, WalkParams};
//!
//! let controller = WalkController::new(&WalkParams::DEFAULT)?;
//! let mut state = controller.initial_state();
//! let dt = 0.01;
//! for tick in 1..=100 {
//!     let targets = controller.step(&mut state, tick as f32 * dt, dt);
//!     for joint in fuzzy_nostd::Joint::ALL {
//!         assert!(joint.limits().contains(targets.get(joint)));
//!     }
//! }
//! # Ok::<(), fuzzy_nostd::Error>(())
//! ```

#![no_std]
#![forbid(unsafe_code)]

pub mod controller;
pub mod engine;
mod error;
pub mod hedge;
pub mod joints;
pub mod kick;
mod math;
pub mod norm;
pub mod schema;
pub mod term;
pub mod walk;

pub use controller::{Controller, Oscillator};
pub use error::Error;
pub use joints::{JOINT_COUNT, Joint, JointSet, JointTargets, Limits};
pub use kick::{KickController, KickParams, KickState};
pub use math::Real;
pub use schema::{ParamSpec, Schema};
pub use walk::{WalkController, WalkParams, WalkState};

/// The behaviours gaitlab learns, each with its controller's schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Behaviour {
    /// Walking forward (paper, section IV-A).
    Walk,
    /// Kicking a ball into a goal (paper, section IV-B).
    Kick,
}

impl Behaviour {
    /// Every behaviour.
    pub const ALL: [Behaviour; 2] = [Behaviour::Walk, Behaviour::Kick];

    /// The behaviour's name (`walk`, `kick`), as in its schema.
    pub const fn name(self) -> &'static str {
        self.schema().behaviour
    }

    /// The behaviour called `name`.
    pub fn from_name(name: &str) -> Option<Behaviour> {
        Behaviour::ALL.into_iter().find(|b| b.name() == name)
    }

    /// The unit of the behaviour's fitness: mm walked in a walking trial,
    /// ms left when the ball crosses the goal line in a kicking trial.
    pub const fn fitness_unit(self) -> &'static str {
        match self {
            Behaviour::Walk => "mm",
            Behaviour::Kick => "ms",
        }
    }

    /// The parameter schema of the behaviour's controller.
    pub const fn schema(self) -> Schema {
        match self {
            Behaviour::Walk => WalkParams::SCHEMA,
            Behaviour::Kick => KickParams::SCHEMA,
        }
    }
}
