//! The subcommands, one module each: an `Args` struct and a `run` function.

pub mod params;
pub mod trial;
