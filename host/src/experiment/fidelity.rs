//! How well the learning simulation predicts the robot (`gaitlab experiment
//! fidelity`): gaits drawn the way the learner draws its initial population,
//! each tried once in simulation (`F_S`) and once on the robot (`F_R`).
//!
//! Reported, as the stand-in robot issue asks:
//! - the Spearman rank correlation of `F_S` and `F_R` over the drawn gaits
//!   (does the simulation order gaits as the robot does?);
//! - `F_R / F_S` of the default gait and of the sim-only optimum (the best
//!   gait of the learner's search, GA or CMA-ES, run on the simulation
//!   alone with the learner's budget, its finalists simulated again as
//!   [`crate::interleave::sim_only`] does):
//!   how much of what the simulation promises the robot delivers, and how
//!   much a simulation-only learner overfits;
//! - the re-measurement coefficient of variation (sd / mean of repeated
//!   fresh trials of one gait) of the default, the sim-only optimum and a
//!   few drawn gaits: how much of a single real trial is noise.
//!
//! Every `F_R` here is the mean of fresh trials of the gait (their seeds
//! derive from the experiment seed), never a best-of.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fuzzy_nostd::Behaviour;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{mean_sd, write_text};
use crate::HostError;
use crate::evaluator::{Candidate, Evaluation, Evaluator};
use crate::interleave::{NoObserver, sim_only, sim_only_resimulations, sim_only_trials};
use crate::run::{RunConfig, param_file};
use crate::search::Breeder;
use crate::seed::{Stream, mix, trial_seed};
use crate::space::SearchSpace;

/// What `gaitlab experiment fidelity` measures.
#[derive(Debug, Clone, PartialEq)]
pub struct FidelityConfig {
    /// The learner whose initial population and budget are used (its
    /// `seed` seeds the draw).
    pub learner: RunConfig,
    /// How many gaits are drawn (each tried once in each world).
    pub gaits: usize,
    /// Fresh real trials per re-measured gait.
    pub repeats: usize,
    /// How many of the drawn gaits are re-measured for the coefficient of
    /// variation (besides the default and the sim-only optimum).
    pub remeasured: usize,
}

impl FidelityConfig {
    /// The defaults: 200 gaits, 10 repeats of the default, the sim-only
    /// optimum and 10 drawn gaits.
    pub fn new(learner: RunConfig) -> Self {
        FidelityConfig {
            learner,
            gaits: 200,
            repeats: 10,
            remeasured: 10,
        }
    }

    /// Checks the counts, naming the offending one.
    pub fn validate(&self) -> Result<(), HostError> {
        let bad = |key, message: &str| {
            Err(HostError::InvalidConfig {
                key,
                message: message.to_owned(),
            })
        };
        if self.gaits < 3 {
            return bad(
                "gaits",
                "must be at least 3 (a rank correlation needs them)",
            );
        }
        if self.repeats < 2 {
            return bad("repeats", "must be at least 2 (a spread needs them)");
        }
        if self.remeasured > self.gaits {
            return bad("remeasured", "cannot exceed `gaits`");
        }
        self.learner.validate()
    }

    /// Simulated and real trials the experiment spends.
    pub fn trials(&self, space: &SearchSpace) -> Result<(usize, usize), HostError> {
        let c = self.learner.interleave_config(space)?;
        let sim_only = sim_only_trials(&c);
        // The default, the sim-only optimum and the sampled gaits each get
        // `repeats` simulated and `repeats` real trials; sim-only measures
        // its optimum once for real itself.
        let remeasured = 2 + self.remeasured;
        Ok((
            self.gaits + sim_only + remeasured * self.repeats,
            self.gaits + 1 + remeasured * self.repeats,
        ))
    }
}

/// The seed word of the re-measured gaits' simulated trials (`+ which`):
/// far above every generation of the sim-only run, whose trials share the
/// run seed.
const REMEASURED_SIM: u64 = u64::MAX / 2;

/// A gait's fresh trials in one world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trials {
    /// Each trial's fitness (a fall scores as the evaluator scores it: 0
    /// for walking).
    pub fitness: Vec<f64>,
    /// How many of them fell.
    pub falls: usize,
}

impl Trials {
    /// The fitness and falls of `evaluations`.
    pub fn of(evaluations: &[Evaluation]) -> Self {
        Trials {
            fitness: evaluations.iter().map(|e| e.fitness).collect(),
            falls: evaluations.iter().filter(|e| e.fell).count(),
        }
    }

    /// Mean and sample standard deviation of the fitness.
    pub fn mean_sd(&self) -> (f64, f64) {
        mean_sd(&self.fitness)
    }

    /// Coefficient of variation, sd / |mean|; NaN when the mean is 0
    /// (every trial fell).
    pub fn cv(&self) -> f64 {
        let (mean, sd) = self.mean_sd();
        if mean == 0.0 {
            f64::NAN
        } else {
            sd / mean.abs()
        }
    }
}

/// One gait re-measured on as many fresh trials in each world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreshTrials {
    /// The simulated trials, `F_S` their mean. All alike in a deterministic
    /// simulation; in a randomised one each is another robot of the class,
    /// and its falls say how much of the class the gait stands on (a gait
    /// that falls on part of the class promises less than it walks on a
    /// robot that stands it, hence `F_R / F_S` above 1).
    pub sim: Trials,
    /// The real trials, `F_R` their mean.
    pub real: Trials,
}

impl FreshTrials {
    /// `F_R / F_S` (mean real over mean simulated); NaN when `F_S` is not
    /// positive.
    pub fn ratio(&self) -> f64 {
        let f_s = self.sim.mean_sd().0;
        if f_s > 0.0 {
            self.real.mean_sd().0 / f_s
        } else {
            f64::NAN
        }
    }
}

/// The measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fidelity {
    /// The simulation's label.
    pub simulation: String,
    /// The robot's label.
    pub real: String,
    /// `(F_S, F_R)` of every drawn gait, one trial each.
    pub drawn: Vec<(f64, f64)>,
    /// The default gait.
    pub default: FreshTrials,
    /// The sim-only optimum.
    pub sim_only: FreshTrials,
    /// The sim-only optimum's gait (in the unit cube), so that what it does
    /// on the robot can be watched and traced.
    pub sim_only_x: Vec<f64>,
    /// The simulated trials each sim-only finalist was given before it was
    /// chosen ([`crate::interleave::sim_only`]; 0: by one trial each).
    pub sim_only_resimulations: usize,
    /// The first `remeasured` drawn gaits, re-measured.
    pub sampled: Vec<FreshTrials>,
}

impl Fidelity {
    /// Spearman's rank correlation of `F_S` and `F_R` over the drawn gaits.
    pub fn spearman(&self) -> f64 {
        let (s, r): (Vec<f64>, Vec<f64>) = self.drawn.iter().copied().unzip();
        spearman(&s, &r)
    }

    /// The median coefficient of variation of the re-measured drawn gaits
    /// (those with a non-zero mean).
    pub fn median_sampled_cv(&self) -> f64 {
        let mut cvs: Vec<f64> = self
            .sampled
            .iter()
            .map(|m| m.real.cv())
            .filter(|c| c.is_finite())
            .collect();
        cvs.sort_by(f64::total_cmp);
        match cvs.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => cvs[n / 2],
            n => 0.5 * (cvs[n / 2 - 1] + cvs[n / 2]),
        }
    }

    /// The table, as Markdown.
    pub fn table(&self, unit: &str) -> String {
        let mut t = String::new();
        let _ = writeln!(
            t,
            "simulation `{}`, robot `{}`; {} gaits drawn as the learner's initial population\n",
            self.simulation,
            self.real,
            self.drawn.len()
        );
        let _ = writeln!(t, "| measure | value |\n|---|---:|");
        let falls = self.drawn.iter().filter(|(_, r)| *r == 0.0).count();
        let _ = writeln!(
            t,
            "| Spearman ρ(F_S, F_R), one trial each | {:.2} |",
            self.spearman()
        );
        let _ = writeln!(
            t,
            "| drawn gaits at F_R = 0 (fell, or exactly 0) | {falls} of {} |",
            self.drawn.len()
        );
        for (name, m) in [
            ("default gait", &self.default),
            ("sim-only optimum", &self.sim_only),
        ] {
            let (f_s, _) = m.sim.mean_sd();
            let (f_r, sd) = m.real.mean_sd();
            let _ = writeln!(
                t,
                "| {name}: F_S, its falls / F_R ± sd, its falls (means of {} fresh trials in each world) [{unit}] | {f_s:.1}, {} fell / {f_r:.1} ± {sd:.1}, {} fell |",
                m.real.fitness.len(),
                m.sim.falls,
                m.real.falls
            );
            let _ = writeln!(t, "| {name}: F_R / F_S | {} |", fmt_ratio(m.ratio()));
            let _ = writeln!(
                t,
                "| {name}: re-measurement CV | {} |",
                fmt_ratio(m.real.cv())
            );
        }
        let _ = writeln!(
            t,
            "| sim-only optimum: chosen by | {} |",
            match self.sim_only_resimulations {
                0 => "its best single simulated trial".to_owned(),
                n => format!("the best mean of its finalists over {n} more simulated trials"),
            }
        );
        let _ = writeln!(
            t,
            "| median re-measurement CV of {} drawn gaits | {} |",
            self.sampled.len(),
            fmt_ratio(self.median_sampled_cv())
        );
        t
    }
}

fn fmt_ratio(value: f64) -> String {
    if value.is_finite() {
        format!("{value:.2}")
    } else {
        "-".to_owned()
    }
}

/// Spearman's rank correlation (Pearson's correlation of the ranks, ties
/// given their average rank); NaN for fewer than two points or no spread.
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let (ra, rb) = (ranks(&a[..n]), ranks(&b[..n]));
    let (ma, mb) = (mean_sd(&ra).0, mean_sd(&rb).0);
    let (mut cov, mut va, mut vb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        cov += (x - ma) * (y - mb);
        va += (x - ma) * (x - ma);
        vb += (y - mb) * (y - mb);
    }
    cov / (va * vb).sqrt()
}

/// The rank of each value (1-based), ties given their average rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let mut ranks = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        let average = (start + end + 1) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = average;
        }
        start = end;
    }
    ranks
}

/// Runs the experiment.
pub fn measure(
    config: &FidelityConfig,
    space: &SearchSpace,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
) -> Result<Fidelity, HostError> {
    config.validate()?;
    let learner = config.learner.interleave_config(space)?;
    let seed = learner.seed;
    let mut breeder = Breeder::new(learner.search, learner.ga.clone(), space.default_unit())?;
    let mut drawn: Vec<Vec<f64>> = Vec::with_capacity(config.gaits);
    let mut draw = 0;
    while drawn.len() < config.gaits {
        let mut rng = ChaCha8Rng::seed_from_u64(mix(&[seed, 0x6669_6465_6c69_7479, draw]));
        drawn.extend(breeder.initial(&mut rng));
        draw += 1;
    }
    drawn.truncate(config.gaits);

    let once = |evaluator: &mut dyn Evaluator, stream: Stream, points: &[Vec<f64>]| {
        let batch: Vec<Candidate<'_>> = points
            .iter()
            .enumerate()
            .map(|(i, x)| Candidate::new(x, trial_seed(seed, stream, 0, i as u64)))
            .collect();
        evaluator.evaluate(&batch)
    };
    let f_s = once(sim, Stream::Simulated, &drawn)?;
    let f_r = once(real, Stream::Real, &drawn)?;

    let optimum = sim_only(&learner, space.default_unit(), sim, real, &mut NoObserver)?;
    let mut remeasure = |x: &[f64], which: u64| -> Result<FreshTrials, HostError> {
        // `repeats` fresh trials of `x`, their seeds on `(stream, word)`.
        let fresh = |stream, word| -> Vec<Candidate<'_>> {
            (0..config.repeats as u64)
                .map(|k| Candidate::new(x, trial_seed(seed, stream, word, k)))
                .collect()
        };
        let simulated = sim.evaluate(&fresh(Stream::Simulated, REMEASURED_SIM + which))?;
        let trials = real.evaluate(&fresh(Stream::Real, 1 + which))?;
        Ok(FreshTrials {
            sim: Trials::of(&simulated),
            real: Trials::of(&trials),
        })
    };
    let default = remeasure(&space.default_unit(), 0)?;
    let sim_only = remeasure(&optimum.returned.x, 1)?;
    let mut sampled = Vec::with_capacity(config.remeasured);
    for (i, x) in drawn.iter().take(config.remeasured).enumerate() {
        sampled.push(remeasure(x, 2 + i as u64)?);
    }
    Ok(Fidelity {
        simulation: sim.label(),
        real: real.label(),
        drawn: f_s
            .iter()
            .zip(&f_r)
            .map(|(s, r)| (s.fitness, r.fitness))
            .collect(),
        default,
        sim_only,
        sim_only_x: optimum.returned.x,
        sim_only_resimulations: sim_only_resimulations(&learner),
        sampled,
    })
}

/// Writes `fidelity` into `dir` (which must exist): `table.md`,
/// `fidelity.json`, `drawn.csv` (every drawn gait's `F_S`, `F_R`),
/// `sim-only.toml` (the sim-only optimum, ready for `gaitlab trial
/// --params`) and a `README.md` naming `command`. Returns the files
/// written.
pub fn write(
    fidelity: &Fidelity,
    behaviour: Behaviour,
    dir: &Path,
    command: &str,
) -> Result<Vec<PathBuf>, HostError> {
    let unit = behaviour.fitness_unit();
    let table = fidelity.table(unit);
    let mut csv = format!("gait,f_s_{unit},f_r_{unit}\n");
    for (i, (s, r)) in fidelity.drawn.iter().enumerate() {
        let _ = writeln!(csv, "{i},{s},{r}");
    }
    // Plain structs and numbers (NaN becomes null): cannot fail.
    let json = serde_json::to_string_pretty(fidelity).expect("the results serialise");
    let gait = param_file(behaviour, &fidelity.sim_only_x)?.to_toml();
    let readme = format!(
        "# Simulation fidelity\n\nMade by `{command}`.\n\n{table}\n\
         Every F_R of a re-measured gait is the mean of fresh trials; the drawn gaits \
         are tried once in each world (`drawn.csv`); the sim-only optimum is \
         `sim-only.toml`. See host/src/experiment/fidelity.rs for what each line means.\n"
    );
    Ok(vec![
        write_text(dir, "table.md", &table)?,
        write_text(dir, "drawn.csv", &csv)?,
        write_text(dir, "fidelity.json", &json)?,
        write_text(dir, "sim-only.toml", &gait)?,
        write_text(dir, "README.md", &readme)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::FnEvaluator;
    use crate::param_file::ParamFile;
    use fuzzy_nostd::Behaviour;

    /// Counts the trials an evaluator is asked for.
    struct Counting<E> {
        inner: E,
        trials: usize,
    }

    impl<E: Evaluator> Evaluator for Counting<E> {
        fn label(&self) -> String {
            self.inner.label()
        }

        fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
            self.trials += batch.len();
            self.inner.evaluate(batch)
        }
    }

    #[test]
    fn spearman_is_one_for_any_increasing_map_and_averages_ties() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [10.0, 200.0, 300.0, 4000.0, 50000.0];
        assert!((spearman(&a, &b) - 1.0).abs() < 1e-12);
        let reversed: Vec<f64> = b.iter().rev().copied().collect();
        assert!((spearman(&a, &reversed) + 1.0).abs() < 1e-12);
        assert_eq!(ranks(&[0.0, 5.0, 0.0, 0.0]), vec![2.0, 4.0, 2.0, 2.0]);
        assert!(spearman(&[1.0, 1.0], &[2.0, 3.0]).is_nan(), "no spread");
    }

    #[test]
    fn a_simulation_that_is_the_robot_has_full_rank_agreement() {
        let schema = Behaviour::Walk.schema();
        let space = SearchSpace::from_schema(&schema);
        let f = |v: &[f64]| v.iter().sum::<f64>();
        let mut sim = Counting {
            inner: FnEvaluator::new("fn:sim", space.clone(), f),
            trials: 0,
        };
        let mut real = Counting {
            inner: FnEvaluator::new("fn:real", space.clone(), move |v: &[f64]| 0.5 * f(v)),
            trials: 0,
        };
        let mut config = FidelityConfig::new(RunConfig::default());
        config.gaits = 30;
        config.repeats = 2;
        config.remeasured = 3;
        let fidelity = measure(&config, &space, &mut sim, &mut real).unwrap();
        assert_eq!(fidelity.drawn.len(), 30);
        assert!((fidelity.spearman() - 1.0).abs() < 1e-12);
        assert!((fidelity.default.ratio() - 0.5).abs() < 1e-12);
        assert!((fidelity.sim_only.ratio() - 0.5).abs() < 1e-12);
        assert_eq!(fidelity.default.real.cv(), 0.0, "a noiseless robot");
        assert_eq!(fidelity.sampled.len(), 3);
        let (sim_trials, real_trials) = config.trials(&space).unwrap();
        assert_eq!((sim.trials, real.trials), (sim_trials, real_trials));
        let table = fidelity.table("mm");
        assert!(
            table.contains("| Spearman ρ(F_S, F_R), one trial each | 1.00 |"),
            "{table}"
        );
        // The folder keeps the sim-only optimum's gait, as the robot runs it.
        let dir = std::env::temp_dir().join(format!("gaitlab-fidelity-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        write(&fidelity, Behaviour::Walk, &dir, "test").unwrap();
        let gait = ParamFile::read_as(Behaviour::Walk, &dir.join("sim-only.toml")).unwrap();
        let optimum = param_file(Behaviour::Walk, &fidelity.sim_only_x).unwrap();
        assert_eq!(gait.values(), optimum.values());
        assert_ne!(fidelity.sim_only_x, space.default_unit(), "it searched");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A simulation whose robot falls (fitness 0) on trials with an odd
    /// seed: one trial of a gait is all or nothing, as on a randomised
    /// robot class.
    struct FallsOnOddSeeds;

    impl Evaluator for FallsOnOddSeeds {
        fn label(&self) -> String {
            "odd seeds fall".to_owned()
        }

        fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
            Ok(batch
                .iter()
                .map(|c| {
                    let fell = c.seed % 2 == 1;
                    Evaluation {
                        fitness: if fell { 0.0 } else { 1.0 },
                        fell,
                        record: Default::default(),
                    }
                })
                .collect())
        }
    }

    #[test]
    fn a_re_measured_gait_is_simulated_as_often_as_it_is_run() {
        let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let mut real = FnEvaluator::new("fn:real", space.clone(), |_: &[f64]| 1.0);
        let mut config = FidelityConfig::new(RunConfig::default());
        config.gaits = 5;
        config.remeasured = 0;
        config.learner.rounds = 1;
        config.learner.h = 1;
        let fidelity = measure(&config, &space, &mut FallsOnOddSeeds, &mut real).unwrap();
        // The mean of 10 all-or-nothing trials: neither one trial's 0 nor
        // its 1, and the falls among them counted.
        for m in [&fidelity.default, &fidelity.sim_only] {
            let (f_s, _) = m.sim.mean_sd();
            assert!(f_s > 0.0 && f_s < 1.0, "{m:?}");
            assert_eq!(m.sim.fitness.len(), config.repeats);
            let zeros = m.sim.fitness.iter().filter(|&&f| f == 0.0).count();
            assert_eq!(m.sim.falls, zeros, "{m:?}");
            assert_eq!(m.real.falls, 0, "{m:?}");
        }
        let table = fidelity.table("mm");
        let falls = fidelity.default.sim.falls;
        assert!(
            table.contains(&format!(", {falls} fell / 1.0 ± 0.0, 0 fell |")),
            "{table}"
        );
    }

    #[test]
    fn bad_counts_are_refused_by_name() {
        let mut config = FidelityConfig::new(RunConfig::default());
        config.gaits = 2;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("gaits"), "{err}");
        config.gaits = 5;
        config.remeasured = 6;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("remeasured"), "{err}");
    }
}
