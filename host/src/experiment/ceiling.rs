//! The ceiling (`gaitlab experiment ceiling`): the best gait a long search
//! finds directly on the stand-in robot, judged by its mean over fresh
//! trials. Every learner is compared with it: a learner that reaches 60 % of
//! the ceiling with 40 real trials has done well; one that beats the
//! default by 3x on a robot whose ceiling is 30x has not.
//!
//! The search is the paper's GA with every trial real (the real-only
//! baseline's operators), `trials` in all. A GA's best single measurement
//! on a noisy robot is the top of many draws of noise, so the search ends by
//! judging means: the best `finalists` distinct gaits measured during the
//! search are measured `finalist_trials` more times each, the one with the
//! best mean is chosen, and that gait is measured on `final_trials` fresh
//! trials, which are the ceiling reported (mean ± sd, falls, coefficient of
//! variation).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fuzzy_nostd::Behaviour;
use serde::Serialize;

use super::fidelity::Remeasured;
use super::write_text;
use crate::HostError;
use crate::evaluator::{Candidate, Evaluator};
use crate::interleave::{Observer, real_only};
use crate::run::{RunConfig, param_file};
use crate::seed::{Stream, trial_seed};
use crate::space::SearchSpace;

/// Fresh trials take generation numbers far above the search's own:
/// finalist `k` the number `FRESH + k`, the chosen gait `FRESH + FINAL`.
const FRESH: u64 = u64::MAX - 16;
const FINAL: u64 = 15;
/// The finalists that have a generation number of their own below `FINAL`.
const MAX_FINALISTS: usize = FINAL as usize;

/// How the ceiling is searched.
#[derive(Debug, Clone, PartialEq)]
pub struct CeilingConfig {
    /// The GA's operators and the run seed (as `gaitlab learn` reads them).
    pub learner: RunConfig,
    /// Real trials the search spends (generations of `population`).
    pub trials: usize,
    /// Individuals per generation.
    pub population: usize,
    /// Distinct gaits re-measured at the end of the search.
    pub finalists: usize,
    /// Fresh trials per finalist.
    pub finalist_trials: usize,
    /// Fresh trials of the chosen gait: the reported ceiling.
    pub final_trials: usize,
}

impl CeilingConfig {
    /// The defaults: 2000 trials in generations of 20, the best 5 measured 4
    /// more times each, the chosen one 20 times.
    pub fn new(learner: RunConfig) -> Self {
        CeilingConfig {
            learner,
            trials: 2000,
            population: 20,
            finalists: 5,
            finalist_trials: 4,
            final_trials: 20,
        }
    }

    /// Checks the counts, naming the offending one.
    pub fn validate(&self) -> Result<(), HostError> {
        let bad = |key, message: String| Err(HostError::InvalidConfig { key, message });
        if self.population < 2 {
            return bad(
                "population",
                format!("must be at least 2, found {}", self.population),
            );
        }
        if self.trials < self.population {
            return bad(
                "trials",
                format!(
                    "must be at least one generation ({}), found {}",
                    self.population, self.trials
                ),
            );
        }
        if self.finalists == 0 || self.finalist_trials == 0 {
            return bad(
                "finalists",
                "finalists and their trials must be at least 1".to_owned(),
            );
        }
        if self.finalists > MAX_FINALISTS {
            return bad(
                "finalists",
                format!("must be at most {MAX_FINALISTS}, found {}", self.finalists),
            );
        }
        if self.final_trials < 2 {
            return bad(
                "final_trials",
                format!("must be at least 2, found {}", self.final_trials),
            );
        }
        self.learner.validate()
    }

    /// Real trials the whole experiment spends.
    pub fn real_trials(&self) -> usize {
        self.generations() * self.population
            + self.finalists * self.finalist_trials
            + self.final_trials
    }

    fn generations(&self) -> usize {
        self.trials / self.population
    }
}

/// The ceiling found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ceiling {
    /// The robot's label.
    pub real: String,
    /// Trials spent by the search itself.
    pub search_trials: usize,
    /// The finalists: (point, best single measurement in the search, mean of
    /// its fresh trials).
    pub finalists: Vec<(Vec<f64>, f64, f64)>,
    /// The chosen gait (in the unit cube).
    pub chosen: Vec<f64>,
    /// The chosen gait on its final fresh trials (`sim` is its best single
    /// measurement in the search: this experiment has no simulation).
    pub result: Remeasured,
}

impl Ceiling {
    /// The table, as Markdown.
    pub fn table(&self, unit: &str) -> String {
        let (mean, sd) = self.result.real_mean_sd();
        let mut t = String::new();
        let _ = writeln!(
            t,
            "robot `{}`; GA search of {} real trials, then the best {} gaits re-measured\n",
            self.real,
            self.search_trials,
            self.finalists.len()
        );
        let _ = writeln!(t, "| measure | value |\n|---|---:|");
        let _ = writeln!(
            t,
            "| ceiling: mean ± sd of {} fresh trials [{unit}] | {mean:.1} ± {sd:.1} |",
            self.result.real.len()
        );
        let _ = writeln!(t, "| falls in those trials | {} |", self.result.falls);
        let cv = self.result.cv();
        let _ = writeln!(
            t,
            "| coefficient of variation | {} |",
            if cv.is_finite() {
                format!("{cv:.2}")
            } else {
                "-".into()
            }
        );
        let _ = writeln!(
            t,
            "| its best single trial during the search [{unit}] | {:.1} |",
            self.result.sim
        );
        for (k, (_, best, fresh)) in self.finalists.iter().enumerate() {
            let _ = writeln!(
                t,
                "| finalist {}: best single trial / mean of fresh trials [{unit}] | {best:.1} / {fresh:.1} |",
                k + 1
            );
        }
        t
    }
}

/// Runs the search on `real`.
pub fn search(
    config: &CeilingConfig,
    space: &SearchSpace,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Ceiling, HostError> {
    config.validate()?;
    let mut learner = config.learner.interleave_config(space)?;
    learner.ga.population = config.population;
    learner.real_count = config.population;
    learner.rounds = config.generations();
    let seed = learner.seed;
    let outcome = real_only(&learner, space.default_unit(), real, observer)?;

    // Every distinct gait measured, best single trial first.
    let mut measured: Vec<(Vec<f64>, f64)> = Vec::new();
    for point in outcome.history.iter().flat_map(|r| &r.real) {
        if point.fell {
            continue;
        }
        match measured.iter_mut().find(|(x, _)| *x == point.x) {
            Some(entry) => entry.1 = entry.1.max(point.real),
            None => measured.push((point.x.clone(), point.real)),
        }
    }
    measured.sort_by(|a, b| b.1.total_cmp(&a.1));
    measured.truncate(config.finalists);
    if measured.is_empty() {
        measured.push((space.default_unit(), f64::NAN));
    }

    let mut fresh = |x: &[f64], which: u64, count: usize| -> Result<Vec<_>, HostError> {
        let batch: Vec<Candidate<'_>> = (0..count as u64)
            .map(|k| Candidate {
                x,
                seed: trial_seed(seed, Stream::Real, FRESH + which, k),
            })
            .collect();
        real.evaluate(&batch)
    };
    let mut finalists = Vec::new();
    for (k, (x, best)) in measured.into_iter().enumerate() {
        let trials = fresh(&x, k as u64, config.finalist_trials)?;
        let mean = trials.iter().map(|e| e.fitness).sum::<f64>() / trials.len() as f64;
        finalists.push((x, best, mean));
    }
    let chosen = finalists
        .iter()
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .map(|f| (f.0.clone(), f.1))
        .unwrap_or_else(|| (space.default_unit(), f64::NAN));
    let trials = fresh(&chosen.0, FINAL, config.final_trials)?;
    Ok(Ceiling {
        real: real.label(),
        search_trials: outcome.real_trials,
        finalists,
        result: Remeasured {
            sim: chosen.1,
            real: trials.iter().map(|e| e.fitness).collect(),
            falls: trials.iter().filter(|e| e.fell).count(),
        },
        chosen: chosen.0,
    })
}

/// Writes `ceiling` into `dir` (which must exist): `table.md`,
/// `ceiling.json`, `ceiling.toml` (the chosen gait, ready for `gaitlab
/// trial --params` or `gaitlab robot upload`) and a `README.md` naming
/// `command`. Returns the files written.
pub fn write(
    ceiling: &Ceiling,
    behaviour: Behaviour,
    dir: &Path,
    command: &str,
) -> Result<Vec<PathBuf>, HostError> {
    let table = ceiling.table(behaviour.fitness_unit());
    // Plain structs and numbers (NaN becomes null): cannot fail.
    let json = serde_json::to_string_pretty(ceiling).expect("the results serialise");
    let gait = param_file(behaviour, &ceiling.chosen)?.to_toml();
    let readme = format!(
        "# Ceiling\n\nMade by `{command}`.\n\n{table}\n\
         The chosen gait is `ceiling.toml`. See host/src/experiment/ceiling.rs for \
         how the search and the re-measurement work.\n"
    );
    Ok(vec![
        write_text(dir, "table.md", &table)?,
        write_text(dir, "ceiling.json", &json)?,
        write_text(dir, "ceiling.toml", &gait)?,
        write_text(dir, "README.md", &readme)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::FnEvaluator;
    use crate::interleave::NoObserver;
    use fuzzy_nostd::Behaviour;

    #[test]
    fn the_ceiling_climbs_a_bowl_and_reports_fresh_trials() {
        let schema = Behaviour::Walk.schema();
        let space = SearchSpace::from_schema(&schema);
        let s = space.clone();
        let mut real = FnEvaluator::new("fn:real", space.clone(), move |v: &[f64]| {
            let u = s.to_unit(v);
            100.0 - u.iter().map(|x| (x - 0.7).powi(2)).sum::<f64>() * 10.0
        });
        let mut config = CeilingConfig::new(RunConfig::default());
        config.trials = 200;
        config.population = 10;
        config.final_trials = 3;
        let ceiling = search(&config, &space, &mut real, &mut NoObserver).unwrap();
        assert_eq!(ceiling.search_trials, 200);
        assert_eq!(ceiling.result.real.len(), 3);
        assert_eq!(ceiling.finalists.len(), 5);
        let default = {
            let u = space.default_unit();
            100.0 - u.iter().map(|x| (x - 0.7).powi(2)).sum::<f64>() * 10.0
        };
        let (mean, _) = ceiling.result.real_mean_sd();
        assert!(
            mean > default,
            "the search improves on the default: {mean} vs {default}"
        );
        assert!(
            ceiling
                .table("mm")
                .contains("ceiling: mean ± sd of 3 fresh trials")
        );
        assert_eq!(config.real_trials(), 200 + 5 * 4 + 3);
    }

    #[test]
    fn bad_counts_are_refused_by_name() {
        let mut config = CeilingConfig::new(RunConfig::default());
        config.trials = 5;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("trials"), "{err}");
        config.trials = 2000;
        config.finalists = MAX_FINALISTS + 1;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("finalists"), "{err}");
    }
}
