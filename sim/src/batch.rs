//! Many trials at once, on every core, with results that do not depend on
//! the number of threads: each trial's randomness comes from its own seed,
//! never from the order in which threads pick trials up.

use rayon::prelude::*;

use crate::profile::Environment;
use crate::trace::Trace;
use crate::trial::{Gait, Simulator, TrialResult};

/// One trial to run.
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    /// The parameter set.
    pub gait: Gait,
    /// Where to run it.
    pub environment: &'a Environment,
    /// The trial's seed (derive it from run seed, generation and individual).
    pub seed: u64,
}

impl Simulator {
    /// Runs every job in parallel; results come back in job order.
    pub fn run_batch(&self, jobs: &[Job<'_>]) -> Vec<TrialResult> {
        jobs.par_iter()
            .map(|job| self.run(&job.gait, job.environment, job.seed))
            .collect()
    }

    /// Runs every job in parallel with its trace (every control tick);
    /// results come back in job order.
    pub fn run_batch_traced(&self, jobs: &[Job<'_>]) -> Vec<(TrialResult, Trace)> {
        jobs.par_iter()
            .map(|job| {
                let mut trace = Trace::default();
                let result =
                    self.run_traced(&job.gait, job.environment, job.seed, Some(&mut trace));
                (result, trace)
            })
            .collect()
    }
}
