//! What breeds the learner's simulated generations: the paper's genetic
//! algorithm, or CMA-ES ranking each generation by `F_C`.
//!
//! Both take a scored generation and give the next one, so the
//! interleaving around them (the real evaluations, the correction, the
//! grounding) is the same whichever breeds. The GA is the paper's; CMA-ES
//! is the stronger optimiser of the field for a few dozen continuous
//! parameters: on the stand-in robots its long searches set the ceilings
//! (`gaitlab experiment ceiling`), and on a simulation randomised over the
//! robot class the same 2000 trials of it find gaits that walk 3.6 m on
//! `heavy-battery` where the GA's find 1.3 m (docs/experiments/README.md).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::HostError;
use crate::choice::Choice;
use crate::cma::{CmaEs, fold_into_unit};
use crate::evaluator::Evaluation;
use crate::experiment::ceiling::CeilingConfig;
use crate::ga::{Ga, GaConfig, Initialisation, Scored};

/// Which optimiser breeds the simulated generations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Search {
    /// The paper's genetic algorithm ([`Ga`]): elitism, uniform crossover
    /// and Gaussian mutation of the fittest half.
    Ga,
    /// CMA-ES ([`crate::cma`]), `population` samples per generation, ranked
    /// by `F_C` (those that fell in simulation last, by how long they
    /// stood), from the defaults with a step of [`CMA_SIGMA`] of each
    /// parameter's range.
    Cmaes,
}

impl Choice for Search {
    const ALL: &'static [(&'static str, Search)] = &[("ga", Search::Ga), ("cmaes", Search::Cmaes)];
}

/// CMA-ES's initial step from the defaults, as a fraction of each
/// parameter's range: the ceiling's first ([`CeilingConfig::DEFAULT_SIGMAS`],
/// which documents the steps tried), since the gaits that stand are a
/// narrow region around the default.
pub const CMA_SIGMA: f64 = CeilingConfig::DEFAULT_SIGMAS[0];

/// CMA-ES's start with `initialisation = "uniform"`: the centre of the cube
/// and a step as wide as the uniform draw's spread (`1/√12`).
const UNIFORM_SIGMA: f64 = 0.29;

/// A running optimiser: the GA, or CMA-ES's distribution.
#[derive(Debug, Clone)]
pub enum Breeder {
    /// The GA (stateless between generations).
    Ga(Ga),
    /// CMA-ES.
    Cmaes(Box<CmaEs>),
}

impl Breeder {
    /// The optimiser `search` with the GA's constants (population and
    /// initialisation hold for both), from `start` (the defaults, in the
    /// unit cube).
    pub fn new(search: Search, config: GaConfig, start: Vec<f64>) -> Result<Self, HostError> {
        match search {
            Search::Ga => Ok(Breeder::Ga(Ga::new(config, start)?)),
            Search::Cmaes => {
                config.validate()?;
                let (mean, sigma) = match config.initialisation {
                    Initialisation::AroundDefaults => (start, CMA_SIGMA),
                    Initialisation::Uniform => (vec![0.5; start.len()], UNIFORM_SIGMA),
                };
                Ok(Breeder::Cmaes(Box::new(CmaEs::new(
                    mean,
                    sigma,
                    config.population,
                )?)))
            }
        }
    }

    /// Generation 0.
    pub fn initial(&mut self, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        match self {
            Breeder::Ga(ga) => ga.initial(rng),
            Breeder::Cmaes(cma) => ask(cma, rng),
        }
    }

    /// The next generation from the last one, `scored` by `F_C` (in the
    /// order it was bred) with its simulated trials `simulated`.
    pub fn next(
        &mut self,
        scored: &[Scored],
        simulated: &[Evaluation],
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Vec<f64>>, HostError> {
        Ok(self
            .next_steered(scored, simulated, &Steer::default(), rng)?
            .population)
    }

    /// [`Breeder::next`], after what a real evaluation asks (`steer`):
    /// CMA-ES learns from `scored` as usual, restarts when it has stalled
    /// ([`Steer::restart_below`]), then moves its mean to the given centre
    /// ([`CmaEs::recentre`]) before it samples. The GA keeps no
    /// distribution to move or widen and refuses both (keys `recentre` and
    /// `restart_step`).
    pub fn next_steered(
        &mut self,
        scored: &[Scored],
        simulated: &[Evaluation],
        steer: &Steer,
        rng: &mut ChaCha8Rng,
    ) -> Result<Steered, HostError> {
        let refused = |key, what| {
            Err(HostError::InvalidConfig {
                key,
                message: format!("the GA has no {what}: {key} needs search = \"cmaes\""),
            })
        };
        match self {
            Breeder::Ga(_) if steer.centre.is_some() => refused("recentre", "centre to move"),
            Breeder::Ga(_) if steer.restart_below > 0.0 => refused("restart_step", "step to widen"),
            Breeder::Ga(ga) => Ok(Steered {
                population: ga.next_generation(scored, rng),
                restarted_from: None,
            }),
            Breeder::Cmaes(cma) => {
                // Ranked by F_C; a fall's time is its simulated trial's.
                cma.tell(&best_first(scored.len(), |i| {
                    let fell_at_s = simulated.get(i).and_then(|e| e.record.fell_at_s);
                    (scored[i].fitness, scored[i].fell, fell_at_s)
                }))?;
                let widest = cma.widest_step();
                let restarted_from = (widest < steer.restart_below).then_some(widest);
                if restarted_from.is_some() {
                    cma.restart(steer.restart_below)?;
                }
                if let Some(centre) = &steer.centre {
                    cma.recentre(centre)?;
                }
                Ok(Steered {
                    population: ask(cma, rng),
                    restarted_from,
                })
            }
        }
    }

    /// Where the optimiser believes the optimum is, in the unit cube:
    /// CMA-ES's mean (the centre its latest generation was drawn around);
    /// the GA keeps no such point.
    pub fn centre(&self) -> Option<Vec<f64>> {
        match self {
            Breeder::Ga(_) => None,
            Breeder::Cmaes(cma) => Some(fold_into_unit(&cma.mean())),
        }
    }
}

/// What a real evaluation asks of the search before its next generation
/// ([`Breeder::next_steered`]); the default asks nothing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Steer {
    /// Draw around this point of the unit cube (`recentre`).
    pub centre: Option<Vec<f64>>,
    /// Restart CMA-ES from its mean with this step, as a fraction of each
    /// range, when its widest axis ([`CmaEs::widest_step`]) has shrunk
    /// below it (`restart_step`; 0: never).
    pub restart_below: f64,
}

/// A generation bred by [`Breeder::next_steered`].
#[derive(Debug, Clone, PartialEq)]
pub struct Steered {
    /// The new generation, in the unit cube.
    pub population: Vec<Vec<f64>>,
    /// When CMA-ES restarted before drawing it: the widest step it had
    /// shrunk to.
    pub restarted_from: Option<f64>,
}

fn ask(cma: &mut CmaEs, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    cma.ask(rng).iter().map(|x| fold_into_unit(x)).collect()
}

/// The indices of `count` trials, best first, `outcome(i)` giving the
/// score, whether it fell and when of trial `i`: those that stood by score,
/// then those that fell by how long they stood (a gait that falls later is
/// nearer one that does not), non-finite scores last. CMA-ES only sees this
/// order, so the learner and the ceiling's search rank alike.
pub fn best_first(count: usize, outcome: impl Fn(usize) -> (f64, bool, Option<f32>)) -> Vec<usize> {
    let key = |i: usize| -> (u8, f64) {
        let (score, fell, fell_at_s) = outcome(i);
        match (fell, score.is_finite()) {
            (false, true) => (0, score),
            (true, _) => (1, fell_at_s.map_or(0.0, f64::from)),
            (false, false) => (2, 0.0),
        }
    };
    let mut order: Vec<usize> = (0..count).collect();
    order.sort_by(|&a, &b| {
        let (ga, va) = key(a);
        let (gb, vb) = key(b);
        ga.cmp(&gb).then(vb.total_cmp(&va))
    });
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed::generation_rng;

    fn scored(fitness: &[(f64, bool)]) -> Vec<Scored> {
        fitness
            .iter()
            .map(|&(fitness, fell)| Scored {
                x: vec![0.5],
                fitness,
                fell,
            })
            .collect()
    }

    #[test]
    fn a_generation_ranks_standing_gaits_by_fitness_then_falls_then_nan() {
        let s = scored(&[(1.0, false), (f64::NAN, false), (9.0, true), (5.0, false)]);
        let order = best_first(s.len(), |i| (s[i].fitness, s[i].fell, None));
        assert_eq!(order, vec![3, 0, 2, 1]);
    }

    #[test]
    fn cma_es_breeding_by_f_c_climbs_a_hill_the_ga_config_describes() {
        // F_C = -(x - 0.8)^2 in one dimension, from the default 0.2.
        let mut config = GaConfig::paper(vec![0.1]);
        config.population = 8;
        let mut breeder = Breeder::new(Search::Cmaes, config, vec![0.2]).unwrap();
        let mut population = breeder.initial(&mut generation_rng(1, 0));
        assert_eq!(population.len(), 8);
        for generation in 1..60 {
            let scores: Vec<Scored> = population
                .iter()
                .map(|x| Scored {
                    x: x.clone(),
                    fitness: -(x[0] - 0.8).powi(2),
                    fell: false,
                })
                .collect();
            population = breeder
                .next(&scores, &[], &mut generation_rng(1, generation))
                .unwrap();
            assert!(population.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
        }
        let Breeder::Cmaes(cma) = &breeder else {
            unreachable!("built as CMA-ES")
        };
        assert!((cma.mean()[0] - 0.8).abs() < 0.02, "{:?}", cma.mean());
    }
}
