//! The paper's experiments, as library functions that the `gaitlab
//! experiment` command (and tests, with small budgets) run.
//!
//! - [`comparison`]: the learners compared and the paper's table (best
//!   real fitness, speed-up over real-only, sim-only overfitting gap);
//! - [`one_d`]: the 1-D example of section III (Fig. 2 and 3): interleaved
//!   learning with each correction model against the real-only and sim-only
//!   baselines over many seeds.
//! - [`robot`]: the robot experiment of section V (Fig. 7 and its table)
//!   on a reality profile, over many seeds;
//! - [`fidelity`]: how well the learning simulation predicts the robot
//!   (rank correlation, overfitting of the sim-only optimum, trial noise);
//! - [`ceiling`]: the best gait a long search finds on the robot itself,
//!   re-measured, the yardstick of every learner;
//! - [`plot`]: the figures, as PNG and SVG, with titles, labelled axes
//!   and legends in a font built into the binary; each comes with a CSV of
//!   its data.

pub mod ceiling;
pub mod comparison;
pub mod fidelity;
pub mod one_d;
pub mod plot;
pub mod robot;

use std::path::{Path, PathBuf};

use crate::HostError;

/// Writes `text` (or any bytes) as `dir/name`; returns the path.
fn write_text(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> Result<PathBuf, HostError> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|source| HostError::Io {
        action: "write experiment file",
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Mean and sample standard deviation (0 for fewer than two values).
pub fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() < 2 {
        0.0
    } else {
        values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    };
    (mean, var.sqrt())
}
