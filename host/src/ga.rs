//! The genetic algorithm of the paper's section IV, over points of the
//! normalised cube `[0, 1]^n`.
//!
//! One generation from the scored previous one:
//! 1. **elitism**: the best individual is copied unchanged;
//! 2. of the remaining `population - 1` places, `round(0.7 * (population - 1))`
//!    are filled by **crossover** (each gene taken from one of two parents
//!    with probability 1/2) and the rest by **mutation** (every gene plus a
//!    Gaussian step with the dimension's mutation step as standard deviation,
//!    clipped to the bounds);
//! 3. every parent is drawn by [`Selection`]: with probability proportional
//!    to fitness among the individuals whose fitness is at least 50 % of the
//!    best, never a fallen one.
//!
//! The first generation is [`Initialisation::AroundDefaults`] (the paper:
//! "randomizing an initial set of parameters that allows for a stable, but
//! not very effective behaviour") or [`Initialisation::Uniform`] (the 1-D
//! example: "individuals uniformly selected in the interval").
//!
//! The algorithm is a pure function of the scored population and a
//! generator; [`crate::seed::generation_rng`] gives each generation its own,
//! so a run can be replayed from any generation.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::HostError;
use crate::choice::Choice;

/// One individual with its score.
#[derive(Debug, Clone, PartialEq)]
pub struct Scored {
    /// The point in the unit cube.
    pub x: Vec<f64>,
    /// Its fitness (the paper's fallen individuals score 0).
    pub fitness: f64,
    /// Whether the trial fell: a fallen individual is never a parent.
    pub fell: bool,
}

/// How the first generation is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Initialisation {
    /// Individual 0 is the defaults exactly (so the elitist GA never ends
    /// worse than the hand-made start); every other one is the defaults plus
    /// one mutation (a Gaussian of the dimension's step, clipped), i.e. the
    /// defaults "randomised" by the GA's own operator.
    AroundDefaults,
    /// Every coordinate uniform in `[0, 1]`.
    Uniform,
}

impl Choice for Initialisation {
    const ALL: &'static [(&'static str, Initialisation)] = &[
        ("defaults", Initialisation::AroundDefaults),
        ("uniform", Initialisation::Uniform),
    ];
}

/// The GA's constants (the paper's by [`GaConfig::paper`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GaConfig {
    /// Individuals per generation (paper: 20).
    pub population: usize,
    /// Fraction of the non-elite places filled by crossover (paper: 0.7).
    pub crossover_fraction: f64,
    /// Parents must have at least this fraction of the best fitness (paper: 0.5).
    pub eligibility: f64,
    /// Mutation standard deviation per dimension, in the unit cube.
    pub mutation_sigma: Vec<f64>,
    /// How generation 0 is made.
    pub initialisation: Initialisation,
}

impl GaConfig {
    /// The paper's GA (20 individuals, elitism, 70 % crossover, parents at or
    /// above 50 % of the best) with the given unit-cube mutation steps.
    pub fn paper(mutation_sigma: Vec<f64>) -> Self {
        GaConfig {
            population: 20,
            crossover_fraction: 0.7,
            eligibility: 0.5,
            mutation_sigma,
            initialisation: Initialisation::AroundDefaults,
        }
    }

    /// Checks the constants, naming the offending one.
    pub fn validate(&self) -> Result<(), HostError> {
        let bad =
            |key: &'static str, message: String| Err(HostError::InvalidConfig { key, message });
        if self.population < 2 {
            return bad(
                "population",
                format!("must be at least 2, found {}", self.population),
            );
        }
        if !(0.0..=1.0).contains(&self.crossover_fraction) {
            return bad(
                "crossover_fraction",
                format!("must be in [0, 1], found {}", self.crossover_fraction),
            );
        }
        if !(0.0..=1.0).contains(&self.eligibility) {
            return bad(
                "eligibility",
                format!("must be in [0, 1], found {}", self.eligibility),
            );
        }
        if self.mutation_sigma.is_empty()
            || self
                .mutation_sigma
                .iter()
                .any(|s| !s.is_finite() || *s <= 0.0)
        {
            return bad(
                "mutation_sigma",
                "needs one finite step > 0 per dimension".to_owned(),
            );
        }
        Ok(())
    }

    /// How many of the non-elite places crossover fills.
    pub fn crossover_count(&self) -> usize {
        let rest = self.population.saturating_sub(1);
        ((self.crossover_fraction * rest as f64).round() as usize).min(rest)
    }
}

/// The parent-selection rule, built once per generation from the scores.
///
/// - Fallen individuals (and non-finite fitness values) are never eligible.
/// - When the best fitness `b` of the others is positive (the paper's case),
///   the eligible ones are those with `fitness >= eligibility * b`, drawn
///   with probability proportional to fitness (all eligible ones are > 0).
/// - When `b <= 0` (walking fitness `x - |y|` can be negative: no one walked
///   forward), "50 % of the best" has no meaning and neither has a
///   probability proportional to a non-positive value. The eligible ones are
///   then those within `eligibility * |b|` of the best (`fitness >= b -
///   eligibility * |b|`, which is the same threshold expressed as a distance
///   from the best), drawn with equal probability. With `b == 0` exactly this
///   keeps those at 0.
/// - When no individual is eligible (all fell), there is no parent:
///   [`Ga::next_generation`] then starts afresh with the initialisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Indices of the eligible individuals.
    eligible: Vec<usize>,
    /// Cumulative weights, same length; the last is the total.
    cumulative: Vec<f64>,
}

impl Selection {
    /// The rule for a scored population.
    pub fn new(scored: &[Scored], eligibility: f64) -> Self {
        let usable = |s: &Scored| !s.fell && s.fitness.is_finite();
        let best = scored
            .iter()
            .filter(|s| usable(s))
            .map(|s| s.fitness)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut eligible = Vec::new();
        let mut cumulative = Vec::new();
        if best.is_finite() {
            let proportional = best > 0.0;
            let threshold = if proportional {
                eligibility * best
            } else {
                best - eligibility * best.abs()
            };
            let mut total = 0.0;
            for (i, s) in scored.iter().enumerate() {
                if usable(s) && s.fitness >= threshold {
                    total += if proportional { s.fitness } else { 1.0 };
                    eligible.push(i);
                    cumulative.push(total);
                }
            }
        }
        Selection {
            eligible,
            cumulative,
        }
    }

    /// The indices that can be drawn.
    pub fn eligible(&self) -> &[usize] {
        &self.eligible
    }

    /// Draws one parent's index, or `None` when no one is eligible.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> Option<usize> {
        let total = *self.cumulative.last()?;
        let r = rng.random::<f64>() * total;
        let k = self.cumulative.partition_point(|&c| c <= r);
        Some(self.eligible[k.min(self.eligible.len() - 1)])
    }
}

/// The genetic algorithm: its constants and operators.
#[derive(Debug, Clone, PartialEq)]
pub struct Ga {
    config: GaConfig,
    start: Vec<f64>,
    noise: Vec<Normal<f64>>,
}

impl Ga {
    /// A GA that starts from `start` (the defaults, in the unit cube).
    pub fn new(config: GaConfig, start: Vec<f64>) -> Result<Self, HostError> {
        config.validate()?;
        if start.len() != config.mutation_sigma.len() {
            return Err(HostError::InvalidConfig {
                key: "mutation_sigma",
                message: format!(
                    "has {} steps for a space of {} dimensions",
                    config.mutation_sigma.len(),
                    start.len()
                ),
            });
        }
        let noise = config
            .mutation_sigma
            .iter()
            .map(|&s| Normal::new(0.0, s).expect("validated: finite and > 0"))
            .collect();
        Ok(Ga {
            config,
            start,
            noise,
        })
    }

    /// The constants.
    pub fn config(&self) -> &GaConfig {
        &self.config
    }

    /// Generation 0.
    pub fn initial(&self, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        (0..self.config.population)
            .map(|i| match self.config.initialisation {
                Initialisation::AroundDefaults if i == 0 => self.start.clone(),
                Initialisation::AroundDefaults => self.mutate(&self.start, rng),
                Initialisation::Uniform => {
                    (0..self.start.len()).map(|_| rng.random::<f64>()).collect()
                }
            })
            .collect()
    }

    /// The next generation from a scored one: the elite, then the crossover
    /// children, then the mutants.
    pub fn next_generation(&self, scored: &[Scored], rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
        let selection = Selection::new(scored, self.config.eligibility);
        let Some(elite) = best_index(scored) else {
            return self.initial(rng);
        };
        if selection.eligible().is_empty() {
            return self.initial(rng);
        }
        let mut next = Vec::with_capacity(self.config.population);
        next.push(scored[elite].x.clone());
        let crossovers = self.config.crossover_count();
        let draw = |rng: &mut ChaCha8Rng| {
            let i = selection.draw(rng).expect("someone is eligible");
            &scored[i].x
        };
        for _ in 0..crossovers {
            let a = draw(rng);
            let b = draw(rng);
            next.push(self.crossover(a, b, rng));
        }
        while next.len() < self.config.population {
            let parent = draw(rng);
            next.push(self.mutate(parent, rng));
        }
        next
    }

    /// Uniform crossover: each gene from `a` or `b` with probability 1/2.
    pub fn crossover(&self, a: &[f64], b: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(&ga, &gb)| if rng.random::<bool>() { ga } else { gb })
            .collect()
    }

    /// Every gene plus a Gaussian step, clipped to `[0, 1]`.
    pub fn mutate(&self, parent: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
        parent
            .iter()
            .zip(&self.noise)
            .map(|(&g, noise)| (g + noise.sample(rng)).clamp(0.0, 1.0))
            .collect()
    }
}

/// The index of the best individual: the highest finite fitness among those
/// that did not fall, else among all; ties go to the lowest index. `None`
/// for an empty population.
pub fn best_index(scored: &[Scored]) -> Option<usize> {
    let key = |s: &Scored| {
        let f = if s.fitness.is_finite() {
            s.fitness
        } else {
            f64::NEG_INFINITY
        };
        (!s.fell, f)
    };
    let mut best: Option<usize> = None;
    for (i, s) in scored.iter().enumerate() {
        match best {
            Some(b) if key(&scored[b]) >= key(s) => {}
            _ => best = Some(i),
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    fn scored(fitness: &[f64]) -> Vec<Scored> {
        fitness
            .iter()
            .enumerate()
            .map(|(i, &f)| Scored {
                x: vec![i as f64 / 10.0, 0.5],
                fitness: f,
                fell: false,
            })
            .collect()
    }

    fn ga(population: usize, sigma: f64) -> Ga {
        let mut config = GaConfig::paper(vec![sigma, sigma]);
        config.population = population;
        Ga::new(config, vec![0.5, 0.5]).unwrap()
    }

    fn frequencies(selection: &Selection, n: usize, draws: usize) -> Vec<f64> {
        let mut rng = rng(1);
        let mut counts = vec![0usize; n];
        for _ in 0..draws {
            counts[selection.draw(&mut rng).unwrap()] += 1;
        }
        counts.iter().map(|&c| c as f64 / draws as f64).collect()
    }

    #[test]
    fn selection_is_proportional_among_the_eligible() {
        // Best 10: eligible are 10, 8, 5 (>= 5); 4.9, 1, 0 and -3 are not.
        let pop = scored(&[10.0, 4.9, 8.0, 1.0, 5.0, 0.0, -3.0]);
        let selection = Selection::new(&pop, 0.5);
        assert_eq!(selection.eligible(), &[0, 2, 4]);
        let f = frequencies(&selection, pop.len(), 200_000);
        for (i, expected) in [(0, 10.0 / 23.0), (2, 8.0 / 23.0), (4, 5.0 / 23.0)] {
            assert!(
                (f[i] - expected).abs() < 0.005,
                "{i}: {} vs {expected}",
                f[i]
            );
        }
        for i in [1, 3, 5, 6] {
            assert_eq!(f[i], 0.0, "ineligible {i} was drawn");
        }
    }

    #[test]
    fn fallen_individuals_are_never_selected() {
        let mut pop = scored(&[100.0, 60.0, 70.0]);
        pop[0].fell = true; // a fall scored high is still no parent
        let selection = Selection::new(&pop, 0.5);
        assert_eq!(selection.eligible(), &[1, 2]);
        let f = frequencies(&selection, 3, 100_000);
        assert_eq!(f[0], 0.0);
        assert!((f[1] - 60.0 / 130.0).abs() < 0.006);
        assert_eq!(best_index(&pop), Some(2));
    }

    #[test]
    fn non_positive_best_selects_uniformly_near_the_best() {
        // Best -10: threshold -15; -10, -12, -15 eligible, equally likely.
        let pop = scored(&[-12.0, -10.0, -30.0, -15.0, -15.1]);
        let selection = Selection::new(&pop, 0.5);
        assert_eq!(selection.eligible(), &[0, 1, 3]);
        let f = frequencies(&selection, pop.len(), 90_000);
        for i in [0, 1, 3] {
            assert!((f[i] - 1.0 / 3.0).abs() < 0.01, "{i}: {}", f[i]);
        }
        // Best exactly 0: only those at 0.
        let zero = Selection::new(&scored(&[0.0, -1.0, 0.0]), 0.5);
        assert_eq!(zero.eligible(), &[0, 2]);
        // Everyone fell: no one.
        let mut fallen = scored(&[1.0, 2.0]);
        fallen.iter_mut().for_each(|s| s.fell = true);
        assert!(Selection::new(&fallen, 0.5).draw(&mut rng(0)).is_none());
    }

    #[test]
    fn crossover_takes_each_gene_from_a_parent_half_the_time() {
        let ga = ga(20, 0.01);
        let a = vec![0.0, 0.0];
        let b = vec![1.0, 1.0];
        let mut rng = rng(2);
        let mut from_a = [0usize; 2];
        let mut both_a = 0;
        let n = 100_000;
        for _ in 0..n {
            let child = ga.crossover(&a, &b, &mut rng);
            for (k, &g) in child.iter().enumerate() {
                assert!(g == 0.0 || g == 1.0, "a gene not from a parent");
                from_a[k] += usize::from(g == 0.0);
            }
            both_a += usize::from(child == a);
        }
        for count in from_a {
            assert!((count as f64 / n as f64 - 0.5).abs() < 0.005);
        }
        // Genes are independent: P(both from a) = 1/4.
        assert!((both_a as f64 / n as f64 - 0.25).abs() < 0.005);
    }

    #[test]
    fn mutation_adds_a_gaussian_of_the_step_and_clips() {
        let ga = ga(20, 0.02);
        let mut rng = rng(3);
        let n = 100_000;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let d = ga.mutate(&[0.5, 0.5], &mut rng)[0] - 0.5;
            sum += d;
            sum2 += d * d;
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!(mean.abs() < 3e-4, "mean {mean}");
        assert!((sd - 0.02).abs() < 3e-4, "sd {sd}");
        for _ in 0..1000 {
            let child = ga.mutate(&[0.0, 1.0], &mut rng);
            assert!(child.iter().all(|g| (0.0..=1.0).contains(g)));
        }
    }

    #[test]
    fn a_generation_has_the_elite_then_70_percent_crossover() {
        let ga = ga(20, 0.05);
        assert_eq!(ga.config().crossover_count(), 13); // round(0.7 * 19)
        let pop = scored(&[3.0, 9.0, 4.0, 8.0, 1.0]);
        let mut rng = rng(4);
        for _ in 0..200 {
            let next = ga.next_generation(&pop, &mut rng);
            assert_eq!(next.len(), 20);
            assert_eq!(next[0], pop[1].x, "the elite is copied unchanged");
            // Crossover children only hold genes of eligible parents (1 and 3).
            for child in &next[1..14] {
                assert!(child[0] == 0.1 || child[0] == 0.3, "{child:?}");
            }
        }
    }

    #[test]
    fn all_fallen_starts_afresh_and_initialisation_is_documented() {
        let ga = ga(6, 0.05);
        let mut rng1 = rng(5);
        let initial = ga.initial(&mut rng1);
        assert_eq!(initial[0], vec![0.5, 0.5], "individual 0 is the defaults");
        assert!(initial[1..].iter().all(|x| x != &initial[0]));
        let mut fallen = scored(&[1.0, 2.0]);
        fallen.iter_mut().for_each(|s| s.fell = true);
        let next = ga.next_generation(&fallen, &mut rng(5));
        assert_eq!(next, initial);
    }

    #[test]
    fn same_generator_same_generation() {
        let ga = ga(20, 0.05);
        let pop = scored(&[3.0, 9.0, 4.0, 8.0, 1.0]);
        let a = ga.next_generation(&pop, &mut rng(6));
        let b = ga.next_generation(&pop, &mut rng(6));
        assert_eq!(a, b);
    }

    #[test]
    fn impossible_constants_are_refused_by_name() {
        let mut config = GaConfig::paper(vec![0.1]);
        config.population = 1;
        let error = Ga::new(config, vec![0.5]).unwrap_err();
        assert!(error.to_string().contains("population"), "{error}");
        let error = Ga::new(GaConfig::paper(vec![0.0]), vec![0.5]).unwrap_err();
        assert!(error.to_string().contains("mutation_sigma"), "{error}");
    }
}
