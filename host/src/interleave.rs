//! The learner: Table I of the paper (interleaved simulated and real
//! evaluations with a correction function), and the two baselines it is
//! measured against with the same real budget.
//!
//! One *round* of [`interleaved`] is Table I's loop body:
//! 1. `h` times: score the population with `F_C = F_S + ΔF` (a simulated
//!    trial per individual), record the iteration, breed the next
//!    generation with the [`Ga`];
//! 2. score the new population in simulation, pick its `real_count` best by
//!    `F_C` (individuals that fell in simulation last), evaluate them for
//!    real, and let the [`CorrectionModel`] absorb `(X_k, F_R, F_C)`.
//!
//! Step 2's simulated scores are reused by the next round's first step (the
//! population has not changed, only `ΔF` has), so a run of `R` rounds costs
//! `(R h + 1) · population` simulated trials and `R · real_count` real ones;
//! it has `R (h + 1)` iterations in the paper's counting (each simulated
//! generation and each real evaluation is one). After the last round the
//! learner returns `X* = argmax F_C` over the final population with the
//! final correction, and the best individual actually measured for real.
//!
//! Every evaluation goes through the [`Observer`] before the learner uses it,
//! which is where a journal records (and flushes) it.
//!
//! Seeds ([`crate::seed::trial_seed`]): a simulated trial of individual `k`
//! of generation `g` has `(run, Simulated, g, k)`; the `k`-th real trial of
//! round `r` has `(run, Real, r, k)`; the real-only baseline's trials have
//! `(run, Real, g, k)` and the sim-only baseline's final real trial
//! `(run, Real, u64::MAX, 0)`. The GA's generator for generation `g` is
//! [`generation_rng`]`(run, g)`. Nothing depends on thread or arrival order.

use serde::{Deserialize, Serialize};

use crate::HostError;
use crate::correction::{CorrectionModel, Divergence, Health, ModelKind};
use crate::evaluator::{Candidate, Evaluation, Evaluator};
use crate::ga::{Ga, GaConfig, Scored, best_index};
use crate::seed::{Stream, generation_rng, trial_seed};

/// The interleaving algorithm's constants.
#[derive(Debug, Clone, PartialEq)]
pub struct InterleaveConfig {
    /// The genetic algorithm (population, operators, initialisation).
    pub ga: GaConfig,
    /// Simulated generations before each real evaluation (Table I's `h`).
    pub h: usize,
    /// Number of real evaluations (rounds).
    pub rounds: usize,
    /// Individuals evaluated for real in each (the paper: the best 10 of 20).
    pub real_count: usize,
    /// Kernel width `σ` of the correction, for distances in the unit cube.
    pub sigma: f64,
    /// The correction model.
    pub model: ModelKind,
    /// The run seed: every trial's seed and every GA draw derive from it.
    pub seed: u64,
    /// Spend the first real evaluation on the initial population, before
    /// any simulated generation (a variant, not Table I, which simulates
    /// `h` generations first): the correction then starts from a spread-out
    /// sample instead of a population the simulator has already converged.
    pub real_first: bool,
}

impl InterleaveConfig {
    /// Checks every constant, naming the offending key.
    pub fn validate(&self) -> Result<(), HostError> {
        self.ga.validate()?;
        let bad =
            |key: &'static str, message: String| Err(HostError::InvalidConfig { key, message });
        if self.h == 0 {
            return bad(
                "h",
                "must be at least 1 simulated generation per round".to_owned(),
            );
        }
        if self.rounds == 0 {
            return bad("rounds", "must be at least 1".to_owned());
        }
        if self.real_count == 0 || self.real_count > self.ga.population {
            return bad(
                "real_count",
                format!(
                    "must be in 1..={} (the population), found {}",
                    self.ga.population, self.real_count
                ),
            );
        }
        if !self.sigma.is_finite() || self.sigma <= 0.0 {
            return bad(
                "sigma",
                format!("must be a finite number > 0, found {}", self.sigma),
            );
        }
        Ok(())
    }

    /// Real trials a run spends: `rounds * real_count`.
    pub fn real_budget(&self) -> usize {
        self.rounds * self.real_count
    }

    /// Simulated generations a run breeds: `rounds * h` (`h` fewer with
    /// [`InterleaveConfig::real_first`]).
    pub fn simulated_generations(&self) -> usize {
        self.rounds * self.h - if self.real_first { self.h } else { 0 }
    }
}

/// Which evaluator produced an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The simulation (`F_S`).
    Simulated,
    /// The real robot or its stand-in (`F_R`).
    Real,
}

/// One evaluation, as the observer sees it before the learner uses it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvaluationEvent<'a> {
    /// Which evaluator.
    pub role: Role,
    /// The evaluator's label.
    pub evaluator: &'a str,
    /// Table I's iteration `i`.
    pub iteration: usize,
    /// The generation (population index) the individual belongs to.
    pub generation: usize,
    /// The individual's index in its population.
    pub individual: usize,
    /// The point in the unit cube.
    pub x: &'a [f64],
    /// The trial's seed.
    pub seed: u64,
    /// What the evaluator returned.
    pub evaluation: &'a Evaluation,
}

/// Sees every batch of evaluations before the learner uses it (a journal).
pub trait Observer {
    /// Called once per evaluated batch; an error stops the run.
    fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError>;
}

/// An observer that records nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn evaluated(&mut self, _: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
        Ok(())
    }
}

/// An individual and a fitness.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Best {
    /// The point in the unit cube.
    pub x: Vec<f64>,
    /// Its fitness (corrected, real or simulated: see where it comes from).
    pub fitness: f64,
}

/// One real measurement of a round.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealPoint {
    /// The point in the unit cube.
    pub x: Vec<f64>,
    /// `F_C` before the correction absorbed this round.
    pub corrected: f64,
    /// `F_R`.
    pub real: f64,
    /// Whether the real trial fell.
    pub fell: bool,
}

/// One iteration of a run, for plots and reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Table I's `i` (for a baseline GA: the generation).
    pub iteration: usize,
    /// The population's index.
    pub generation: usize,
    /// The best fitness the learner sees (`F_C`; `F_R` for real-only;
    /// `F_S` for sim-only), and where.
    pub best: Best,
    /// The real measurements of this iteration (empty in a simulated one).
    pub real: Vec<RealPoint>,
    /// The correction's health after absorbing them.
    pub health: Option<Health>,
}

/// The result of a learning run.
pub struct Outcome {
    /// What the run returns: `argmax` of the learner's fitness over the final
    /// population (`X*` of Table I; for sim-only, by `F_S`).
    pub returned: Best,
    /// The best individual measured for real during the run (for sim-only:
    /// the returned one, measured once at the end).
    pub best_real: Option<Best>,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
    /// Simulated trials run.
    pub sim_trials: usize,
    /// Real trials run.
    pub real_trials: usize,
    /// The first divergence the correction showed, and the round (0-based).
    pub divergence: Option<(usize, Divergence)>,
    /// The final correction (`ΔF = 0` for the baselines).
    pub correction: Box<dyn CorrectionModel>,
}

impl std::fmt::Debug for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Outcome")
            .field("returned", &self.returned)
            .field("best_real", &self.best_real)
            .field("iterations", &self.history.len())
            .field("sim_trials", &self.sim_trials)
            .field("real_trials", &self.real_trials)
            .field("divergence", &self.divergence)
            .field("correction", &self.correction.name())
            .finish()
    }
}

/// Where a batch of trials sits in a run: what its seeds and its events
/// are derived from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Batch {
    pub(crate) role: Role,
    pub(crate) run_seed: u64,
    pub(crate) iteration: usize,
    pub(crate) generation: usize,
    /// The seed's "generation" word: the generation for simulated trials and
    /// baselines, the round for the real evaluations of [`interleaved`].
    pub(crate) seed_index: u64,
}

/// Runs `evaluator` on `points` (in chunks of its
/// [`Evaluator::batch_limit`]), shows each chunk's results to `observer`
/// before going on, and returns them. Trial `k` of the batch has the seed
/// `trial_seed(run_seed, stream of role, seed_index, k)`.
pub(crate) fn evaluate_population(
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn Observer,
    batch_at: Batch,
    points: &[&[f64]],
) -> Result<Vec<Evaluation>, HostError> {
    let Batch {
        role,
        run_seed,
        iteration,
        generation,
        seed_index: seed_generation,
    } = batch_at;
    let stream = match role {
        Role::Simulated => Stream::Simulated,
        Role::Real => Stream::Real,
    };
    let seeds: Vec<u64> = (0..points.len())
        .map(|k| trial_seed(run_seed, stream, seed_generation, k as u64))
        .collect();
    let batch: Vec<Candidate<'_>> = points
        .iter()
        .zip(&seeds)
        .map(|(&x, &seed)| Candidate { x, seed })
        .collect();
    let label = evaluator.label();
    let chunk = evaluator.batch_limit().unwrap_or(batch.len()).max(1);
    let mut results = Vec::with_capacity(batch.len());
    for (part_index, part) in batch.chunks(chunk).enumerate() {
        let got = evaluator.evaluate(part)?;
        if got.len() != part.len() {
            return Err(HostError::Evaluator {
                evaluator: label,
                message: format!(
                    "returned {} results for {} candidates",
                    got.len(),
                    part.len()
                ),
            });
        }
        let events: Vec<EvaluationEvent<'_>> = part
            .iter()
            .zip(&got)
            .enumerate()
            .map(|(k, (candidate, evaluation))| EvaluationEvent {
                role,
                evaluator: &label,
                iteration,
                generation,
                individual: part_index * chunk + k,
                x: candidate.x,
                seed: candidate.seed,
                evaluation,
            })
            .collect();
        observer.evaluated(&events)?;
        results.extend(got);
    }
    Ok(results)
}

pub(crate) fn refs(population: &[Vec<f64>]) -> Vec<&[f64]> {
    population.iter().map(Vec::as_slice).collect()
}

/// Scores with `F_C = F_S + ΔF`; a fall in simulation keeps its flag.
fn corrected(
    population: &[Vec<f64>],
    sim: &[Evaluation],
    model: &dyn CorrectionModel,
) -> Vec<Scored> {
    population
        .iter()
        .zip(sim)
        .map(|(x, e)| Scored {
            x: x.clone(),
            fitness: model.corrected(x, e.fitness),
            fell: e.fell,
        })
        .collect()
}

fn best_of(scored: &[Scored]) -> Best {
    let i = best_index(scored).expect("a population is never empty");
    Best {
        x: scored[i].x.clone(),
        fitness: scored[i].fitness,
    }
}

fn improve(best: &mut Option<Best>, x: &[f64], fitness: f64) {
    if best.as_ref().is_none_or(|b| fitness > b.fitness) {
        *best = Some(Best {
            x: x.to_vec(),
            fitness,
        });
    }
}

/// Table I: learns with `sim` (`F_S`) and a few evaluations of `real`
/// (`F_R`); `start` is the GA's starting point (the defaults) in the unit
/// cube.
pub fn interleaved(
    config: &InterleaveConfig,
    start: Vec<f64>,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Outcome, HostError> {
    config.validate()?;
    let ga = Ga::new(config.ga.clone(), start)?;
    let mut model = config.model.build(config.sigma);
    let seed = config.seed;
    let mut population = ga.initial(&mut generation_rng(seed, 0));
    let mut generation = 0usize;
    let mut iteration = 0usize;
    let mut cached: Option<Vec<Evaluation>> = None;
    let mut history = Vec::new();
    let mut best_real: Option<Best> = None;
    let mut divergence = None;
    let (mut sim_trials, mut real_trials) = (0, 0);

    let mut simulate = |population: &[Vec<f64>],
                        generation: usize,
                        iteration: usize,
                        sim_trials: &mut usize,
                        observer: &mut dyn Observer| {
        *sim_trials += population.len();
        let at = Batch {
            role: Role::Simulated,
            run_seed: seed,
            iteration,
            generation,
            seed_index: generation as u64,
        };
        evaluate_population(sim, observer, at, &refs(population))
    };

    for round in 0..config.rounds {
        let steps = if round == 0 && config.real_first {
            0
        } else {
            config.h
        };
        for _ in 0..steps {
            let fs = match cached.take() {
                Some(fs) => fs,
                None => simulate(
                    &population,
                    generation,
                    iteration,
                    &mut sim_trials,
                    observer,
                )?,
            };
            let scored = corrected(&population, &fs, model.as_ref());
            history.push(IterationRecord {
                iteration,
                generation,
                best: best_of(&scored),
                real: Vec::new(),
                health: None,
            });
            generation += 1;
            population = ga.next_generation(&scored, &mut generation_rng(seed, generation as u64));
            iteration += 1;
        }

        // The real evaluation of the new population's best by F_C.
        let fs = simulate(
            &population,
            generation,
            iteration,
            &mut sim_trials,
            observer,
        )?;
        let scored = corrected(&population, &fs, model.as_ref());
        let mut order: Vec<usize> = (0..scored.len()).collect();
        order.sort_by(|&a, &b| {
            let key = |s: &Scored| (!s.fell, s.fitness);
            key(&scored[b])
                .partial_cmp(&key(&scored[a]))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        order.truncate(config.real_count);
        let chosen: Vec<&[f64]> = order.iter().map(|&k| scored[k].x.as_slice()).collect();
        let at = Batch {
            role: Role::Real,
            run_seed: seed,
            iteration,
            generation,
            seed_index: round as u64,
        };
        let fr = evaluate_population(real, observer, at, &chosen)?;
        real_trials += fr.len();
        let points: Vec<Vec<f64>> = chosen.iter().map(|x| x.to_vec()).collect();
        let real_values: Vec<f64> = fr.iter().map(|e| e.fitness).collect();
        let corrected_values: Vec<f64> = order.iter().map(|&k| scored[k].fitness).collect();
        for (x, e) in points.iter().zip(&fr) {
            if !e.fell {
                improve(&mut best_real, x, e.fitness);
            }
        }
        let simulated_values: Vec<f64> = order.iter().map(|&k| fs[k].fitness).collect();
        model.absorb(&points, &real_values, &simulated_values)?;
        let health = model.health();
        if divergence.is_none() {
            divergence = health.divergence.map(|d| (round, d));
        }
        history.push(IterationRecord {
            iteration,
            generation,
            best: best_of(&scored),
            real: points
                .into_iter()
                .zip(&fr)
                .zip(&corrected_values)
                .map(|((x, e), &c)| RealPoint {
                    x,
                    corrected: c,
                    real: e.fitness,
                    fell: e.fell,
                })
                .collect(),
            health: Some(health),
        });
        iteration += 1;
        cached = Some(fs);
    }

    let fs = cached.expect("at least one round ran");
    let returned = best_of(&corrected(&population, &fs, model.as_ref()));
    Ok(Outcome {
        returned,
        best_real,
        history,
        sim_trials,
        real_trials,
        divergence,
        correction: model,
    })
}

/// A plain GA on one evaluator for `generations` generations; returns the
/// history and the last scored generation.
fn evolve(
    ga: &Ga,
    generations: usize,
    seed: u64,
    evaluator: &mut dyn Evaluator,
    role: Role,
    observer: &mut dyn Observer,
) -> Result<(Vec<IterationRecord>, Vec<Scored>), HostError> {
    let mut population = ga.initial(&mut generation_rng(seed, 0));
    let mut history = Vec::with_capacity(generations);
    let mut last = Vec::new();
    for generation in 0..generations {
        let at = Batch {
            role,
            run_seed: seed,
            iteration: generation,
            generation,
            seed_index: generation as u64,
        };
        let results = evaluate_population(evaluator, observer, at, &refs(&population))?;
        let scored: Vec<Scored> = population
            .iter()
            .zip(&results)
            .map(|(x, e)| Scored {
                x: x.clone(),
                fitness: e.fitness,
                fell: e.fell,
            })
            .collect();
        history.push(IterationRecord {
            iteration: generation,
            generation,
            best: best_of(&scored),
            real: match role {
                Role::Real => scored
                    .iter()
                    .map(|s| RealPoint {
                        x: s.x.clone(),
                        corrected: s.fitness,
                        real: s.fitness,
                        fell: s.fell,
                    })
                    .collect(),
                Role::Simulated => Vec::new(),
            },
            health: None,
        });
        if generation + 1 < generations {
            population =
                ga.next_generation(&scored, &mut generation_rng(seed, generation as u64 + 1));
        }
        last = scored;
    }
    Ok((history, last))
}

/// The real-only baseline with the interleaved run's real budget: a GA of
/// `real_count` individuals for `rounds` generations, every trial real (the
/// paper: 4 generations of 10).
pub fn real_only(
    config: &InterleaveConfig,
    start: Vec<f64>,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Outcome, HostError> {
    config.validate()?;
    let mut ga_config = config.ga.clone();
    ga_config.population = config.real_count.max(2);
    let ga = Ga::new(ga_config, start)?;
    let (history, last) = evolve(&ga, config.rounds, config.seed, real, Role::Real, observer)?;
    let mut best_real = None;
    for record in &history {
        for p in record.real.iter().filter(|p| !p.fell) {
            improve(&mut best_real, &p.x, p.real);
        }
    }
    Ok(Outcome {
        returned: best_of(&last),
        best_real,
        real_trials: history.iter().map(|r| r.real.len()).sum(),
        history,
        sim_trials: 0,
        divergence: None,
        correction: config.model.build(config.sigma),
    })
}

/// The sim-only baseline: the same GA for as many generations as the
/// interleaved run breeds (`rounds * h + 1` evaluated), on the simulation
/// alone; its best by `F_S` is then measured once for real.
pub fn sim_only(
    config: &InterleaveConfig,
    start: Vec<f64>,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Outcome, HostError> {
    config.validate()?;
    let ga = Ga::new(config.ga.clone(), start)?;
    let generations = config.simulated_generations() + 1;
    let (history, last) = evolve(
        &ga,
        generations,
        config.seed,
        sim,
        Role::Simulated,
        observer,
    )?;
    let returned = best_of(&last);
    let at = Batch {
        role: Role::Real,
        run_seed: config.seed,
        iteration: generations,
        generation: generations - 1,
        seed_index: u64::MAX,
    };
    let measured = evaluate_population(real, observer, at, &[returned.x.as_slice()])?;
    let best_real = Some(Best {
        x: returned.x.clone(),
        fitness: measured[0].fitness,
    });
    Ok(Outcome {
        returned,
        best_real,
        sim_trials: generations * config.ga.population,
        real_trials: 1,
        history,
        divergence: None,
        correction: config.model.build(config.sigma),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::FnEvaluator;
    use crate::ga::Initialisation;
    use crate::space::SearchSpace;

    fn space() -> SearchSpace {
        SearchSpace::interval(-20.0, 20.0, 0.0, 0.2).unwrap()
    }

    fn config(model: ModelKind) -> InterleaveConfig {
        let mut ga = GaConfig::paper(space().step_unit());
        ga.population = 10;
        ga.initialisation = Initialisation::Uniform;
        InterleaveConfig {
            ga,
            h: 4,
            rounds: 5,
            real_count: 5,
            sigma: 0.1,
            model,
            seed: 7,
            real_first: false,
        }
    }

    fn f_s(v: &[f64]) -> f64 {
        10.0 - (v[0] + 5.0).powi(2) / 10.0
    }
    fn f_r(v: &[f64]) -> f64 {
        10.0 - (v[0] - 5.0).powi(2) / 10.0
    }

    #[derive(Default)]
    struct Count {
        sim: usize,
        real: usize,
        seeds: Vec<u64>,
    }

    impl Observer for Count {
        fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
            for e in events {
                match e.role {
                    Role::Simulated => self.sim += 1,
                    Role::Real => self.real += 1,
                }
                self.seeds.push(e.seed);
            }
            Ok(())
        }
    }

    #[test]
    fn interleaved_spends_the_documented_budget_and_sees_everything() {
        let c = config(ModelKind::Sequential);
        let mut sim = FnEvaluator::new("F_S", space(), f_s);
        let mut real = FnEvaluator::new("F_R", space(), f_r);
        let mut count = Count::default();
        let out = interleaved(&c, space().default_unit(), &mut sim, &mut real, &mut count).unwrap();
        assert_eq!(out.real_trials, c.real_budget());
        assert_eq!(out.sim_trials, (c.rounds * c.h + 1) * c.ga.population);
        assert_eq!((count.sim, count.real), (out.sim_trials, out.real_trials));
        assert_eq!(out.history.len(), c.rounds * (c.h + 1));
        let reals: usize = out.history.iter().map(|r| r.real.len()).sum();
        assert_eq!(reals, c.real_budget());
        let best = out.best_real.expect("something was measured");
        let measured_max = out
            .history
            .iter()
            .flat_map(|r| &r.real)
            .map(|p| p.real)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(best.fitness, measured_max);
        // Real seeds never collide with simulated ones.
        let mut seeds = count.seeds.clone();
        seeds.sort_unstable();
        let n = seeds.len();
        seeds.dedup();
        assert_eq!(seeds.len(), n, "a trial seed was used twice");
    }

    #[test]
    fn runs_are_deterministic_and_seeded() {
        let run = |seed| {
            let mut c = config(ModelKind::Interpolating);
            c.seed = seed;
            let mut sim = FnEvaluator::new("F_S", space(), f_s);
            let mut real = FnEvaluator::new("F_R", space(), f_r);
            interleaved(
                &c,
                space().default_unit(),
                &mut sim,
                &mut real,
                &mut NoObserver,
            )
            .unwrap()
        };
        let (a, b, c) = (run(1), run(1), run(2));
        assert_eq!(a.history, b.history);
        assert_eq!(a.returned, b.returned);
        assert_ne!(a.history, c.history);
    }

    #[test]
    fn the_correction_pulls_the_learner_to_the_real_optimum() {
        // F_S peaks at -5, F_R at +5: with a correction, the returned X*
        // moves towards +5 and F_C there matches F_R.
        let space = SearchSpace::interval(-20.0, 20.0, 0.0, 1.0).unwrap();
        let mut c = config(ModelKind::Interpolating);
        c.ga.mutation_sigma = space.step_unit();
        c.rounds = 10;
        c.sigma = 0.3;
        let mut sim = FnEvaluator::new("F_S", space.clone(), f_s);
        let mut real = FnEvaluator::new("F_R", space.clone(), f_r);
        let out = interleaved(
            &c,
            space.default_unit(),
            &mut sim,
            &mut real,
            &mut NoObserver,
        )
        .unwrap();
        let best = out.best_real.unwrap();
        assert!(best.fitness > 8.0, "{best:?}");
        let mut only = FnEvaluator::new("F_S", space.clone(), f_s);
        let mut real = FnEvaluator::new("F_R", space.clone(), f_r);
        let s = sim_only(
            &c,
            space.default_unit(),
            &mut only,
            &mut real,
            &mut NoObserver,
        )
        .unwrap();
        assert!(s.best_real.unwrap().fitness < best.fitness);
        assert_eq!(s.real_trials, 1);
    }

    #[test]
    fn real_only_uses_the_same_real_budget() {
        let c = config(ModelKind::Sequential);
        let mut real = FnEvaluator::new("F_R", space(), f_r);
        let mut count = Count::default();
        let out = real_only(&c, space().default_unit(), &mut real, &mut count).unwrap();
        assert_eq!(out.real_trials, c.real_budget());
        assert_eq!(count.real, c.real_budget());
        assert_eq!(out.sim_trials, 0);
    }

    #[test]
    fn impossible_configs_name_their_key() {
        for (key, change) in [
            (
                "h",
                (|c: &mut InterleaveConfig| c.h = 0) as fn(&mut InterleaveConfig),
            ),
            ("sigma", |c| c.sigma = 0.0),
            ("real_count", |c| c.real_count = 11),
            ("rounds", |c| c.rounds = 0),
        ] {
            let mut c = config(ModelKind::Paper);
            change(&mut c);
            let error = c.validate().unwrap_err().to_string();
            assert!(error.contains(key), "{key}: {error}");
        }
    }
}
