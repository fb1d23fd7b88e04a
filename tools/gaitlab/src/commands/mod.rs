//! The subcommands, one module each: an `Args` struct and a `run` function.

pub mod experiment;
pub mod fuzzy;
pub mod learn;
pub mod params;
pub mod render;
pub mod robot;
pub mod trial;
