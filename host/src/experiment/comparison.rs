//! What every experiment compares: the learners ([`Method`]), their results
//! over seeds ([`MethodResult`]), and the table that puts them side by side
//! ([`table`]).
//!
//! The columns are the paper's: the best real fitness found within the real
//! budget, the speed-up over the real-only GA (the ratio of those means;
//! the paper's 512 / 130 = 3.94), and the sim-only overfitting gap
//! (`F_S(X*) - F_R(X*)`: the paper's 668 - 488 mm).

use std::fmt::Write as _;

use serde::{Deserialize, Deserializer, Serialize};

use super::mean_sd;
use crate::HostError;
use crate::correction::ModelKind;
use crate::evaluator::Evaluator;
use crate::interleave::{self, InterleaveConfig, Observer, Outcome};
use crate::search::Search;

/// Which learner a row of a comparison is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "model")]
pub enum Method {
    /// Table I with this correction model.
    Interleaved(ModelKind),
    /// The paper's GA on `F_R` alone with the same real budget.
    RealOnly,
    /// The learner's optimiser (its `search`: the GA, or CMA-ES) on `F_S`
    /// alone, its best measured once for real.
    SimOnly,
}

impl Method {
    /// The row's name.
    pub fn name(self) -> String {
        match self {
            Method::Interleaved(m) => format!("interleaved ({})", m.name()),
            Method::RealOnly => "real-only GA".to_owned(),
            Method::SimOnly => "sim-only GA".to_owned(),
        }
    }

    /// The rows of a comparison of `models`: each interleaved model, then
    /// the two baselines.
    pub fn all(models: &[ModelKind]) -> Vec<Method> {
        models
            .iter()
            .map(|&m| Method::Interleaved(m))
            .chain([Method::RealOnly, Method::SimOnly])
            .collect()
    }

    /// Runs this learner with `config` (whose `model` an interleaved
    /// method replaces by its own) from `start`.
    pub fn run(
        self,
        config: &InterleaveConfig,
        start: Vec<f64>,
        sim: &mut dyn Evaluator,
        real: &mut dyn Evaluator,
        observer: &mut dyn Observer,
    ) -> Result<Outcome, HostError> {
        match self {
            Method::Interleaved(model) => {
                let config = InterleaveConfig {
                    model,
                    ..config.clone()
                };
                // The paper's row is Table I in full: its real picks too.
                let config = match model {
                    ModelKind::Paper => config.table_i(),
                    _ => config,
                };
                interleave::interleaved(&config, start, sim, real, observer)
            }
            // The paper's baseline: generations of Table I's ten, whatever
            // split the interleaved learners spend the same budget in.
            Method::RealOnly => {
                interleave::real_only(&config.clone().table_i(), start, real, observer)
            }
            Method::SimOnly => interleave::sim_only(config, start, sim, real, observer),
        }
    }
}

/// What a finished run's gaits measure, outside its budget.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Afterwards {
    /// `F_R` of the returned individual `X*`.
    pub returned_real: f64,
    /// `F_S` of the returned individual `X*`.
    pub returned_sim: f64,
    /// The best gait measured within the budget, measured again (mean of
    /// fresh trials; `NaN` when no real trial stood).
    pub best_real_again: f64,
    /// `X*` re-measured: the mean `F_R` of fresh trials of it, what a user
    /// who uploads `best.toml` gets.
    pub returned_again: f64,
}

/// A JSON `null` (how serde_json writes `NaN`) read back as `NaN`.
fn nan_or<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let values: Vec<Option<f64>> = Deserialize::deserialize(d)?;
    Ok(values.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// [`nan_or`] for a vector of curves.
fn nan_or_curves<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
    let curves: Vec<Vec<Option<f64>>> = Deserialize::deserialize(d)?;
    Ok(curves
        .into_iter()
        .map(|c| c.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
        .collect())
}

/// One method's results over every seed (each vector has one entry per
/// seed, in seed order). Its JSON (`comparison.json`) reads back with
/// `NaN` for `null`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodResult {
    /// The method.
    pub method: Method,
    /// The seeds run.
    pub seeds: Vec<u64>,
    /// The best `F_R` measured within the real budget (`NaN` when every
    /// real trial fell).
    #[serde(deserialize_with = "nan_or")]
    pub best_real: Vec<f64>,
    /// `F_R` of the returned individual `X*`.
    #[serde(deserialize_with = "nan_or")]
    pub returned_real: Vec<f64>,
    /// `F_S` of the returned individual `X*`.
    #[serde(deserialize_with = "nan_or")]
    pub returned_sim: Vec<f64>,
    /// The best gait measured, measured again ([`Afterwards::best_real_again`]).
    #[serde(deserialize_with = "nan_or")]
    pub best_real_again: Vec<f64>,
    /// `X*` re-measured ([`Afterwards::returned_again`]); empty in a
    /// comparison made before it was.
    #[serde(
        default,
        deserialize_with = "nan_or",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub returned_again: Vec<f64>,
    /// The best `F_R` measured so far after each real trial, in the order
    /// the trials ran.
    #[serde(deserialize_with = "nan_or_curves")]
    pub real_curves: Vec<Vec<f64>>,
    /// The best fitness the learner saw at each iteration (`F_C`, `F_R` or
    /// `F_S`: see [`crate::interleave::IterationRecord::best`]).
    #[serde(deserialize_with = "nan_or_curves")]
    pub learner_curves: Vec<Vec<f64>>,
    /// Seeds whose correction diverged.
    pub diverged: usize,
    /// Real trials per run.
    pub real_trials: usize,
    /// Simulated trials per run.
    pub sim_trials: usize,
    /// What bred the sim-only row, when not the GA (the learner's
    /// `search`); absent in a comparison made before it could be another.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimiser: Option<Search>,
    /// The simulated trials each of a sim-only row's finalists was given
    /// before it chose ([`interleave::sim_only`]); 0 when it chose by one
    /// trial each, as Table I and every comparison made before 2026-12-20's
    /// re-simulation did.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub resimulations: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl MethodResult {
    /// An empty result of `method`.
    pub fn new(method: Method) -> Self {
        MethodResult {
            method,
            seeds: Vec::new(),
            best_real: Vec::new(),
            returned_real: Vec::new(),
            returned_sim: Vec::new(),
            best_real_again: Vec::new(),
            returned_again: Vec::new(),
            real_curves: Vec::new(),
            learner_curves: Vec::new(),
            diverged: 0,
            real_trials: 0,
            sim_trials: 0,
            optimiser: None,
            resimulations: 0,
        }
    }

    /// The row's name: the method's, with the optimiser that bred a
    /// sim-only row.
    pub fn name(&self) -> String {
        match (self.method, self.optimiser) {
            (Method::SimOnly, Some(Search::Cmaes)) => "sim-only CMA-ES".to_owned(),
            _ => self.method.name(),
        }
    }

    /// Adds the run of `seed`, whose gaits measured `after` once it was over.
    pub fn push(&mut self, seed: u64, outcome: &Outcome, after: Afterwards) {
        self.seeds.push(seed);
        self.best_real
            .push(outcome.best_real.as_ref().map_or(f64::NAN, |b| b.fitness));
        self.returned_real.push(after.returned_real);
        self.returned_sim.push(after.returned_sim);
        self.best_real_again.push(after.best_real_again);
        self.returned_again.push(after.returned_again);
        self.real_curves.push(real_curve(outcome));
        self.learner_curves
            .push(outcome.history.iter().map(|r| r.best.fitness).collect());
        self.diverged += usize::from(outcome.divergence.is_some());
        self.real_trials = outcome.real_trials;
        self.sim_trials = outcome.sim_trials;
    }

    /// Appends the seeds of `other`, a result of the same method and budget
    /// (the parts of an experiment split by seed).
    pub fn append(&mut self, other: MethodResult) {
        self.seeds.extend(other.seeds);
        self.best_real.extend(other.best_real);
        self.returned_real.extend(other.returned_real);
        self.returned_sim.extend(other.returned_sim);
        self.best_real_again.extend(other.best_real_again);
        self.returned_again.extend(other.returned_again);
        self.real_curves.extend(other.real_curves);
        self.learner_curves.extend(other.learner_curves);
        self.diverged += other.diverged;
    }

    /// The mean over seeds of [`MethodResult::real_curves`]: the best real
    /// fitness found after `k + 1` real trials (a fall counts as its
    /// fitness, 0).
    pub fn mean_real_curve(&self) -> Vec<f64> {
        mean_curve(&self.real_curves)
    }

    /// The mean over seeds of [`MethodResult::learner_curves`].
    pub fn mean_learner_curve(&self) -> Vec<f64> {
        mean_curve(&self.learner_curves)
    }
}

/// The best real fitness so far after each real trial of a run. A sim-only
/// run's one real trial is its `best_real`.
fn real_curve(outcome: &Outcome) -> Vec<f64> {
    let measured: Vec<f64> = outcome
        .history
        .iter()
        .flat_map(|r| r.real.iter().map(|p| p.real))
        .chain(
            outcome
                .best_real
                .iter()
                .filter(|_| outcome.history.iter().all(|r| r.real.is_empty()))
                .map(|b| b.fitness),
        )
        .collect();
    measured
        .iter()
        .scan(f64::NEG_INFINITY, |best, &v| {
            *best = best.max(v);
            Some(*best)
        })
        .collect()
}

/// The element-wise mean of curves, as long as the shortest.
fn mean_curve(curves: &[Vec<f64>]) -> Vec<f64> {
    let len = curves.iter().map(Vec::len).min().unwrap_or(0);
    (0..len)
        .map(|k| {
            let column: Vec<f64> = curves.iter().map(|c| c[k]).collect();
            mean_sd(&column).0
        })
        .collect()
}

/// The results as a Markdown table: per method the real and simulated
/// trials of one run; the best `F_R` measured within the budget, the same
/// gait measured again, `F_R` and
/// `F_S` of the returned `X*` and the gap `F_S(X*) - F_R(X*)` (mean ± sd
/// over seeds); the ratio of the best-measured means to sim-only's and to
/// real-only's (the speed-up); the seeds on which it did at least as well
/// as real-only; and runs whose correction diverged. `unit` follows each
/// fitness (`mm` for walking, empty for the 1-D example).
pub fn table(methods: &[MethodResult], unit: &str) -> String {
    let find = |method| methods.iter().find(|m| m.method == method);
    let sim_only = find(Method::SimOnly).map(|m| mean_sd(&m.best_real).0);
    let real_only = find(Method::RealOnly);
    // A comparison made before X* was re-measured has no such columns.
    let remeasured = methods.iter().any(|m| !m.returned_again.is_empty());
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" [{unit}]")
    };
    let cell = |values: &[f64]| {
        if values.is_empty() {
            return "-".to_owned();
        }
        let (mean, sd) = mean_sd(values);
        format!("{mean:.2} ± {sd:.2}")
    };
    // A ratio to a baseline that did not walk forwards means nothing.
    let ratio = |value: f64, base: Option<f64>| match base {
        Some(base) if base > 1e-12 && value.is_finite() => format!("{:.2}x", value / base),
        _ => "-".to_owned(),
    };
    let mut header: Vec<String> = [
        "method",
        "real trials",
        "sim trials",
        &format!("best F_R measured{unit}"),
        &format!("best again{unit}"),
        &format!("F_R(X*){unit}"),
    ]
    .map(str::to_owned)
    .to_vec();
    if remeasured {
        header.push(format!("X* re-measured{unit}"));
    }
    header.extend(
        [
            &format!("F_S(X*){unit}"),
            &format!("gap F_S - F_R at X*{unit}"),
            "vs sim-only",
            "vs real-only",
        ]
        .map(str::to_owned),
    );
    if remeasured {
        header.push("X* re-measured vs real-only".to_owned());
    }
    header.extend(["seeds >= real-only", "diverged"].map(str::to_owned));
    let mut out = format!("| {} |\n|---|", header.join(" | "));
    out.push_str(&"---:|".repeat(header.len() - 1));
    out.push('\n');
    for m in methods {
        let best = mean_sd(&m.best_real).0;
        let wins = real_only.map_or("-".to_owned(), |ro| {
            let n = m
                .best_real
                .iter()
                .zip(&ro.best_real)
                .filter(|&(a, b)| *a >= *b - 1e-9)
                .count();
            format!("{n}/{}", m.best_real.len())
        });
        let gap: Vec<f64> = m
            .returned_sim
            .iter()
            .zip(&m.returned_real)
            .map(|(s, r)| s - r)
            .collect();
        let mut row = vec![
            m.name(),
            m.real_trials.to_string(),
            m.sim_trials.to_string(),
            cell(&m.best_real),
            cell(&m.best_real_again),
            cell(&m.returned_real),
        ];
        if remeasured {
            row.push(cell(&m.returned_again));
        }
        row.extend([
            cell(&m.returned_sim),
            cell(&gap),
            ratio(best, sim_only),
            ratio(best, real_only.map(|m| mean_sd(&m.best_real).0)),
        ]);
        if remeasured {
            let again = mean_sd(&m.returned_again).0;
            row.push(ratio(
                again,
                real_only.map(|m| mean_sd(&m.returned_again).0),
            ));
        }
        row.extend([wins, m.diverged.to_string()]);
        let _ = writeln!(out, "| {} |", row.join(" | "));
    }
    out
}

/// The per-seed best real fitness of every method, as a Markdown table
/// (one row per seed), to show the spread behind the means.
pub fn per_seed_table(methods: &[MethodResult]) -> String {
    let mut out = String::from("| seed |");
    for m in methods {
        let _ = write!(out, " {} |", m.name());
    }
    out.push_str("\n|---:|");
    out.push_str(&"---:|".repeat(methods.len()));
    out.push('\n');
    let seeds = methods.first().map_or(&[][..], |m| &m.seeds[..]);
    for (k, seed) in seeds.iter().enumerate() {
        let _ = write!(out, "| {seed} |");
        for m in methods {
            let _ = write!(
                out,
                " {:.1} |",
                m.best_real.get(k).copied().unwrap_or(f64::NAN)
            );
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interleave::{Best, IterationRecord, RealPoint};

    fn outcome(real: &[&[f64]]) -> Outcome {
        let history = real
            .iter()
            .enumerate()
            .map(|(i, values)| IterationRecord {
                iteration: i,
                generation: i,
                best: Best {
                    x: vec![0.5],
                    fitness: i as f64,
                },
                real: values
                    .iter()
                    .map(|&v| RealPoint {
                        x: vec![0.5],
                        corrected: v,
                        real: v,
                        fell: v == 0.0,
                    })
                    .collect(),
                health: None,
            })
            .collect();
        Outcome {
            returned: Best {
                x: vec![0.5],
                fitness: 1.0,
            },
            best_real: Some(Best {
                x: vec![0.5],
                fitness: 9.0,
            }),
            history,
            sim_trials: 0,
            real_trials: real.iter().map(|r| r.len()).sum(),
            divergence: None,
            correction: ModelKind::Paper.build(0.5, crate::correction::Noise::Ignored),
            grounding: Vec::new(),
            grounder: None,
            restarts: Vec::new(),
        }
    }

    #[test]
    fn the_real_only_ga_spends_any_split_of_the_budget_in_generations_of_ten() {
        use crate::evaluator::FnEvaluator;
        use crate::run::RunConfig;
        use crate::space::SearchSpace;

        let space = SearchSpace::interval(-20.0, 20.0, 0.0, 0.2).unwrap();
        let two_rounds = RunConfig {
            rounds: 2,
            real_count: 20,
            h: 4,
            ..RunConfig::default()
        };
        let config = two_rounds.interleave_config(&space).unwrap();
        let mut real = FnEvaluator::new("F_R", space.clone(), |v| -v[0].abs());
        let mut sim = FnEvaluator::new("F_S", space.clone(), |v| -v[0].abs());
        let out = Method::RealOnly
            .run(
                &config,
                space.default_unit(),
                &mut sim,
                &mut real,
                &mut crate::interleave::NoObserver,
            )
            .unwrap();
        let generations: Vec<usize> = out.history.iter().map(|r| r.real.len()).collect();
        assert_eq!(generations, [10, 10, 10, 10]);
        assert_eq!(out.real_trials, config.real_budget());
    }

    #[test]
    fn the_real_curve_is_the_best_so_far_in_trial_order() {
        let out = outcome(&[&[3.0, 0.0], &[], &[2.0, 7.0]]);
        assert_eq!(real_curve(&out), vec![3.0, 3.0, 3.0, 7.0]);
        // A run with no real trial in its history (sim-only): its one
        // measurement.
        let sim_only = outcome(&[&[], &[]]);
        assert_eq!(real_curve(&sim_only), vec![9.0]);
    }

    #[test]
    fn the_table_shows_speed_up_and_gap() {
        let mut interleaved = MethodResult::new(Method::Interleaved(ModelKind::Interpolating));
        let mut real_only = MethodResult::new(Method::RealOnly);
        let mut sim_only = MethodResult::new(Method::SimOnly);
        for seed in 0..2 {
            let mut out = outcome(&[&[100.0]]);
            out.best_real.as_mut().unwrap().fitness = 400.0;
            let after = |returned_real: f64, returned_sim| Afterwards {
                returned_real,
                returned_sim,
                best_real_again: 90.0,
                returned_again: returned_real - 30.0,
            };
            interleaved.push(seed, &out, after(380.0, 420.0));
            out.best_real.as_mut().unwrap().fitness = 100.0;
            real_only.push(seed, &out, after(100.0, 150.0));
            out.best_real.as_mut().unwrap().fitness = 200.0;
            sim_only.push(seed, &out, after(200.0, 650.0));
        }
        let methods = [interleaved, real_only, sim_only];
        let text = table(&methods, "mm");
        let row = |name: &str| {
            let start = format!("| {name}");
            text.lines()
                .find(|l| l.starts_with(&start))
                .unwrap()
                .to_owned()
        };
        assert!(row("interleaved").contains("| 4.00x |"), "{text}");
        // X* re-measured: 350 against real-only's 70.
        assert!(row("interleaved").contains("| 350.00 ± 0.00 |"), "{text}");
        assert!(row("interleaved").contains("| 5.00x |"), "{text}");
        assert!(row("interleaved").contains("| 2/2 |"), "{text}");
        assert!(row("sim-only GA").contains("| 450.00 ± 0.00 |"), "{text}");
        assert!(text.contains("best F_R measured [mm]"), "{text}");
        let seeds = per_seed_table(&methods);
        assert_eq!(seeds.lines().count(), 4, "{seeds}");
        assert!(seeds.contains("| 1 | 400.0 | 100.0 | 200.0 |"), "{seeds}");
    }
}
