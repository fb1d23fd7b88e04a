//! # gaitlab-host — the host side of gaitlab
//!
//! **Side: host.** This crate runs on the development machine, never on the
//! robot; it uses `std` freely. It holds what the host-side tools share:
//!
//! - [`param_file`]: the parameter-file format (a commented TOML file holding
//!   one controller parameter set) that every command reads and writes:
//!   `gaitlab params`, trials, the learner's `best.toml`, robot upload and
//!   download;
//! - [`space`]: the searched parameters and the unit cube `[0, 1]^n` the
//!   learner works in;
//! - [`ga`]: the genetic algorithm of the paper's section IV;
//! - [`cma`]: CMA-ES with ask and tell, the long optimisation of the
//!   ceiling experiment;
//! - [`correction`]: the correction function `ΔF` behind a trait: the
//!   paper's literal kernel sum, a sequential variant, an interpolating
//!   (solved) one, a calibrated (multi-fidelity) one and a cautious one
//!   (a lower confidence bound), with divergence detection;
//! - [`evaluator`]: what scores candidates (simulation or reality profile,
//!   a plain function), behind one trait;
//! - [`grounding`]: the learning simulation's physics fitted to the real
//!   trials' telemetry (the `grounded` model);
//! - [`interleave`]: Table I (interleaved simulated and real learning) and
//!   its baselines, real-only and sim-only;
//! - [`seed`]: how every trial's seed derives from the run seed;
//! - [`journal`]: every evaluation as a JSON line, flushed before use;
//! - [`run`]: a learning run's configuration file, its folder and its
//!   results (`gaitlab learn`), resumable after a kill;
//! - [`operator`]: real trials measured by a person at the keyboard;
//! - [`tracker`]: real trials measured by an external command (a tracker);
//! - [`measure`]: the real-robot loop: a robot over its serial link runs
//!   each trial, an operator or a tracker measures it (`measure`);
//! - [`experiment`]: the paper's experiments (the 1-D example), with tables
//!   and plots;
//! - [`HostError`]: the crate's one error type.
//!
//! The parameter schemas themselves (names, bounds, defaults) come from
//! [`fuzzy_nostd`], the controller crate shared with the robot. The learner
//! shows every evaluation to an [`interleave::Observer`] (the journal is one)
//! before using it. The robot over its serial link is an evaluator of the
//! `gaitlab` command line, where the protocol client is.
//!
//! ```
//! use fuzzy_nostd::Behaviour;
//! use gaitlab_host::param_file::ParamFile;
//!
//! let defaults = ParamFile::defaults(Behaviour::Walk);
//! let text = defaults.to_toml();
//! let read = ParamFile::parse_as(Behaviour::Walk, &text, "walk.toml")?;
//! assert_eq!(read, defaults);
//! # Ok::<(), gaitlab_host::HostError>(())
//! ```

#![forbid(unsafe_code)]

pub mod choice;
pub mod cma;
pub mod correction;
mod error;
pub mod evaluator;
pub mod experiment;
pub mod ga;
pub mod grounding;
pub mod interleave;
pub mod journal;
pub mod measure;
pub mod operator;
pub mod param_file;
pub mod run;
pub mod search;
pub mod seed;
pub mod space;
pub mod tracker;

pub use error::HostError;
pub use param_file::ParamFile;
