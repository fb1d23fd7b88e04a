//! # gaitlab-host — the host side of gaitlab
//!
//! **Side: host.** This crate runs on the development machine, never on the
//! robot; it uses `std` freely. It holds what the host-side tools share:
//!
//! - [`param_file`]: the parameter-file format (a commented TOML file holding
//!   one controller parameter set) that every command reads and writes:
//!   `gaitlab params`, trials, the learner's `best.toml`, robot upload and
//!   download;
//! - [`HostError`]: the crate's one error type.
//!
//! The parameter schemas themselves (names, bounds, defaults) come from
//! [`fuzzy_nostd`], the controller crate shared with the robot. The learner
//! (the genetic algorithm, the interleaving of simulated and real trials and
//! its correction models), the evaluators (simulation, reality profile,
//! robot over serial, operator) and the run journal come later.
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

mod error;
pub mod param_file;

pub use error::HostError;
pub use param_file::ParamFile;
