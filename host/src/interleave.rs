//! The learner: Table I of the paper (interleaved simulated and real
//! evaluations with a correction function), and the two baselines it is
//! measured against with the same real budget.
//!
//! One *round* of [`interleaved`] is Table I's loop body:
//! 1. `h` times: score the population with `F_C = F_S + ΔF` (a simulated
//!    trial per individual), record the iteration, breed the next
//!    generation with the [`Ga`] (or CMA-ES: [`Search`], a deviation from
//!    the paper that `search = "cmaes"` chooses);
//! 2. score the new population in simulation, pick its `real_count` best by
//!    `F_C` (individuals that fell in simulation last), evaluate them for
//!    real, and let the [`CorrectionModel`] absorb `(X_k, F_R, F_C)`.
//!
//! Two departures from Table I spend step 2's real trials better on a noisy
//! robot (both off, `distinct_radius = 0` and `repeats = 0`, with `X*` from
//! the final population, [`BestFrom::Population`], is Table I):
//! the picks skip gaits within [`InterleaveConfig::distinct_radius`] of one
//! already picked or measured (a converged population's best ten are ten
//! draws of one gait), and from the second round [`InterleaveConfig::repeats`]
//! of them re-measure the measured gaits with the best mean `F_R`, the
//! round's new gaits included (the repeats run after them: a new gait that
//! measured well is the one whose second trial decides most), one at a
//! time by default ([`RepeatRule::Leader`]: each repeat goes to the gait
//! that leads after the trials before it). The
//! repeats show the measurement noise, which an interpolating correction
//! told [`Noise::Estimated`] smooths with
//! ([`crate::correction::Measured::noise_sd`]).
//!
//! With [`Recentre::BestMeasured`] (a third departure, the default of
//! `gaitlab learn` with [`InterleaveConfig::restart_step`] = 0.1),
//! CMA-ES's mean moves after each real evaluation to the measured gait
//! that would be the result then, once the robot has stood on one, so
//! that the next generations search around the robot's best gait so far
//! rather than wherever `F_C` drew them; a search that has converged
//! restarts wide there.
//!
//! With [`InterleaveConfig::pick_mean`] (a fourth, off by default), each
//! real evaluation's first new pick is CMA-ES's mean, simulated as often as
//! each gait of the population: the point its samples agree on, where each
//! sample's one trial is as much the trial's noise as the gait.
//!
//! Two more keys, off by default, change what the simulated trials share
//! and what the correction knows of them.
//! [`InterleaveConfig::common_random_numbers`] runs each breeding
//! generation's gaits on one robot of the class.
//! [`InterleaveConfig::simulation_noise`] simulates each real evaluation's
//! population once more, and tells the correction the noise of one
//! simulated trial.
//!
//! With [`ModelKind::Grounded`], step 2 ends (in every round but the last)
//! with a fit of the simulation's physics to the real trials so far
//! ([`crate::grounding`]): the next generations run on the fit, the
//! population and every measured gait are simulated on it again, and the
//! correction is rebuilt from the same measurements on the new `F_S`.
//!
//! Step 2's simulated scores are reused by the next round's first step (the
//! population has not changed, only `ΔF` has), so a run of `R` rounds costs
//! `(R h + 1) · population` simulated trials and `R · real_count` real ones;
//! it has `R (h + 1)` iterations in the paper's counting (each simulated
//! generation and each real evaluation is one). After the last round the
//! learner returns `X*`, and the best individual actually measured for
//! real. Table I's `X*` is `argmax F_C` over the final population; by
//! default ([`BestFrom::LowerBound`]) it is the best of the gaits measured
//! for real by a lower confidence bound of their real mean: on a robot that
//! falls, a gait that never touched it is the simulation's guess exactly
//! where the simulation is wrong (heavy-battery, seed 4: an unmeasured `X*`
//! fell in 8 of 10 fresh trials where the best measured gait stood in all
//! 10), and a gait measured once is one draw of the robot's noise.
//!
//! Every evaluation goes through the [`Observer`] before the learner uses it,
//! which is where a journal records (and flushes) it.
//!
//! Seeds ([`crate::seed::trial_seed`]): a simulated trial of individual `k`
//! of generation `g` has `(run, Simulated, g, k)`; the `k`-th real trial of
//! round `r` has `(run, Real, r, k)`; the real-only baseline's trials have
//! `(run, Real, g, k)`, the sim-only baseline's re-simulations of its
//! finalists `(run, Simulated, u64::MAX, k)` (the same `k` robots for each)
//! and its final real trial `(run, Real, u64::MAX, 0)`. The GA's generator
//! for generation `g` is [`generation_rng`]`(run, g)`. Nothing depends on
//! thread or arrival order.

use serde::{Deserialize, Serialize};

use crate::HostError;
use crate::choice::Choice;
use crate::correction::{
    CorrectionModel, Divergence, Health, Measured, ModelKind, Noise, PairedSpread, distance,
};
use crate::evaluator::{Candidate, Evaluation, Evaluator};
use crate::ga::{Ga, GaConfig, Scored, best_index};
use crate::grounding::{Fit, Grounder, GroundingConfig, RealTrial};
use crate::search::{Breeder, Search, Steer};
use crate::seed::{Stream, generation_rng, trial_seed};

/// Table I's real evaluations: rounds of this many real trials (the paper:
/// 4 rounds of the best 10 of 20), as the paper's row and the real-only
/// GA (generations of this many) spend any learner's real budget.
pub const TABLE_I_REAL_COUNT: usize = 10;

/// `(rounds, real_count, h)` that spend the real budget `rounds *
/// real_count` in rounds of [`TABLE_I_REAL_COUNT`] real trials after as
/// many simulated generations in all (`rounds * h`, `h` fewer with
/// `real_first`): Table I's split of whatever budget a learner is given.
/// Unchanged where the budget or the generations do not divide so, or the
/// population is smaller than a round.
pub fn table_i_rounds(
    rounds: usize,
    real_count: usize,
    h: usize,
    real_first: bool,
    population: usize,
) -> (usize, usize, usize) {
    let budget = rounds * real_count;
    let unbred = usize::from(real_first);
    let generations = rounds.saturating_sub(unbred) * h;
    let split = budget / TABLE_I_REAL_COUNT;
    if !budget.is_multiple_of(TABLE_I_REAL_COUNT)
        || split <= unbred
        || !generations.is_multiple_of(split - unbred)
        || population < TABLE_I_REAL_COUNT
    {
        return (rounds, real_count, h);
    }
    (split, TABLE_I_REAL_COUNT, generations / (split - unbred))
}

/// The interleaving algorithm's constants.
#[derive(Debug, Clone, PartialEq)]
pub struct InterleaveConfig {
    /// The genetic algorithm (population, operators, initialisation).
    pub ga: GaConfig,
    /// What breeds the simulated generations: the GA, or CMA-ES with the
    /// GA's population and initialisation.
    pub search: Search,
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
    /// A round's new real picks are at least this far apart (Euclidean, in
    /// the unit cube) from each other and from every gait measured before:
    /// on a converged population, the best `real_count` by `F_C` are
    /// near-copies of one gait, and ten draws of one gait teach the
    /// correction one thing. 0: Table I's picks (the best by `F_C`, copies
    /// and all).
    pub distinct_radius: f64,
    /// Real trials of each round after the first that re-measure the
    /// measured gaits with the best mean `F_R` (the candidates for the
    /// result), on fresh trials, after the round's new gaits (which compete
    /// for them), as [`InterleaveConfig::repeat_rule`] says: they show the
    /// noise and average it out where it decides. Slots that the distinct
    /// picks leave empty go to repeats too.
    pub repeats: usize,
    /// Which measured gaits a round's repeats re-measure.
    pub repeat_rule: RepeatRule,
    /// More simulated trials of every gait of the population before a
    /// round's real picks, whose `F_S` is then the mean of all its trials
    /// (falls scoring 0). In a randomised simulation one trial is one robot
    /// of the class: picked by it, the real trials go to the gaits that
    /// drew a kind robot, and the correction learns `F_R − F_S` from an
    /// `F_S` as noisy as the robot. 0: one trial each (Table I, and the
    /// default: with 4, `best.toml` walked 0.80–0.84 as far on the
    /// stand-ins, docs/experiments/pick-resimulations/; the one trial's
    /// spread sends real trials to gaits some robot of the class likes,
    /// among which the real trials find the robot's).
    pub pick_resimulations: usize,
    /// Where CMA-ES searches after each real evaluation: around its own
    /// mean, or around the gait the robot has shown best.
    pub recentre: Recentre,
    /// After each real evaluation but the last, CMA-ES restarts from its
    /// mean with this step (a fraction of each parameter's range, its shape
    /// back to a sphere) when its widest axis has shrunk below it
    /// ([`crate::cma::CmaEs::restart`]); with `recentre` the centre then
    /// moves as usual. A search that converged in the first round breeds
    /// its second around the gaits the robot just measured, whose real
    /// picks the distinct radius then rejects as near copies: in 10 of 21
    /// runs at the defaults the last real evaluation found at most 4 new
    /// gaits, and those runs walked about 0.6x as far
    /// (`docs/experiments/search-or-selection/`). A restart breeds the
    /// second round as widely as the first, from where the first ended,
    /// with `F_C` now carrying the robot's measurements (IPOP-CMA-ES,
    /// Auger and Hansen 2005, restarts on such a stall). 0: never. Alone,
    /// 0.1 walked 1.12-1.32x as far on the three stand-ins but 0.72x on a
    /// held-out robot; with [`Recentre::BestMeasured`] (0.1 and it are
    /// `gaitlab learn`'s defaults) 1.01-1.28x on fresh seeds (30 runs, t =
    /// 2.40) and +370 mm over 78 runs with the held-out robots (t = 3.25)
    /// (`docs/experiments/restarts/`).
    pub restart_step: f64,
    /// Measure CMA-ES's mean in every real evaluation, as its first new
    /// pick (simulated for its `F_S` as often as each gait of the
    /// population: once, and [`InterleaveConfig::pick_resimulations`]
    /// more). In a noisy world a sample's one trial ranks it by its luck
    /// as much as by its gait; the mean is where the samples agree, and in
    /// the ceiling's searches on the stand-ins it re-measured at or near
    /// the best finalist with the least spread (`docs/experiments/
    /// ceiling-*`: "the search's final mean"). Off (the default): Table I's
    /// picks, from the population alone; on, the learner walked 0.86-0.99x
    /// as far on the three stand-ins, 10 seeds each
    /// (`docs/experiments/pick-mean/`): the mean of a search in the
    /// randomised simulation is the class's gait, not the robot's.
    pub pick_mean: bool,
    /// Every gait of a simulated generation (interleaved and sim-only) runs
    /// in the same world: in a randomised simulation, the same robot of the
    /// class with the same trial noise, drawn again each generation. The
    /// search then ranks gaits against each other rather than their draws'
    /// luck (common random numbers, as in PEGASUS, Ng and Jordan 2000, and
    /// CMA-ES policy search, Heidrich-Meisner and Igel 2009); across
    /// generations it still sees the whole class. The generation a real
    /// evaluation picks from keeps a world per trial: the correction sets
    /// each gait's `F_R` against its `F_S`, and a draw shared by every
    /// measured gait would shift them all by its luck. Off (the default):
    /// each trial its own robot (Table I); on, the learner walked 0.91-0.98x
    /// as far (`docs/experiments/common-random-numbers/`, 10 seeds a robot,
    /// t = -0.54).
    pub common_random_numbers: bool,
    /// What the correction knows of the real trials' noise (the
    /// interpolating models smooth with it; the kernel sums ignore it).
    pub noise: Noise,
    /// What the correction knows of the noise of a simulated trial, which
    /// each residual `F_R - F_S` carries too: in a randomised simulation
    /// one trial is one robot of the class, and a gait that fell on it
    /// scores 0 where it walks on most. [`Noise::Estimated`]: before each
    /// real evaluation the population is simulated once more, in worlds
    /// of their own, and the pooled spread of the pairs so far is the
    /// noise (the picks and their `F_S` stay the first trials'). The
    /// interpolating models add its variance to each point's, so that one
    /// unlucky simulated trial does not raise a bump that holds the search.
    /// [`Noise::Ignored`] (the default): `F_S` is exact, as Table I; with
    /// `Estimated` the learner walked 0.56-0.98x as far
    /// (`docs/experiments/simulation-noise/`), no longer held where the
    /// robot has walked.
    pub simulation_noise: Noise,
    /// Where the run's result `X*` is chosen.
    pub best_from: BestFrom,
    /// What a fit of the simulation's physics may spend (the `grounded`
    /// model only).
    pub grounding: GroundingConfig,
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
        if !self.distinct_radius.is_finite() || self.distinct_radius < 0.0 {
            return bad(
                "distinct_radius",
                format!(
                    "must be a finite distance >= 0 in the unit cube, found {}",
                    self.distinct_radius
                ),
            );
        }
        if self.pick_resimulations > MAX_PICK_RESIMULATIONS {
            return bad(
                "pick_resimulations",
                format!(
                    "must be at most {MAX_PICK_RESIMULATIONS} more simulated trials per gait, found {}",
                    self.pick_resimulations
                ),
            );
        }
        if self.repeats >= self.real_count {
            return bad(
                "repeats",
                format!(
                    "must be at most {} (real_count - 1): each round keeps a slot for a new gait, found {}",
                    self.real_count - 1,
                    self.repeats
                ),
            );
        }
        if self.recentre != Recentre::Never && self.search != Search::Cmaes {
            return bad(
                "recentre",
                format!(
                    "`{}` moves CMA-ES's mean, and the GA has none: give search = \"cmaes\" or recentre = \"never\"",
                    self.recentre.name()
                ),
            );
        }
        if !(self.restart_step.is_finite() && (0.0..1.0).contains(&self.restart_step)) {
            return bad(
                "restart_step",
                format!(
                    "must be a fraction of each range in [0, 1), found {}",
                    self.restart_step
                ),
            );
        }
        if self.restart_step > 0.0 && self.search != Search::Cmaes {
            return bad(
                "restart_step",
                "restarts CMA-ES, and the GA has no step to widen: give search = \"cmaes\" or restart_step = 0"
                    .to_owned(),
            );
        }
        if self.pick_mean && self.search != Search::Cmaes {
            return bad(
                "pick_mean",
                "measures CMA-ES's mean, and the GA has none: give search = \"cmaes\" or pick_mean = false"
                    .to_owned(),
            );
        }
        // Checked whatever the model: a key out of its range is refused
        // even where it would go unused.
        self.grounding.validate()?;
        for (key, noise) in [
            ("noise", self.noise),
            ("simulation_noise", self.simulation_noise),
        ] {
            if let Noise::Known(sd) = noise
                && (!sd.is_finite() || sd < 0.0)
            {
                return bad(
                    key,
                    format!("a known noise must be a finite standard deviation >= 0, found {sd}"),
                );
            }
        }
        Ok(())
    }

    /// These constants with Table I's GA, real picks and result: the best
    /// `real_count` by `F_C`, no repeats, every measurement taken as exact,
    /// `X*` from the final population; the real budget spent in Table I's
    /// rounds of [`TABLE_I_REAL_COUNT`] where it divides into them (see
    /// [`table_i_rounds`]).
    pub fn table_i(self) -> Self {
        let (rounds, real_count, h) = table_i_rounds(
            self.rounds,
            self.real_count,
            self.h,
            self.real_first,
            self.ga.population,
        );
        InterleaveConfig {
            rounds,
            real_count,
            h,
            search: Search::Ga,
            distinct_radius: 0.0,
            repeats: 0,
            pick_resimulations: 0,
            recentre: Recentre::Never,
            restart_step: 0.0,
            pick_mean: false,
            common_random_numbers: false,
            noise: Noise::Ignored,
            simulation_noise: Noise::Ignored,
            best_from: BestFrom::Population,
            ..self
        }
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

    /// Simulated trials an interleaved run spends: one per individual of
    /// each generation bred and of the final population, and
    /// [`InterleaveConfig::pick_resimulations`] more of every individual
    /// before each round's picks (one more with an estimated
    /// [`InterleaveConfig::simulation_noise`]), and CMA-ES's mean as often again each
    /// round with [`InterleaveConfig::pick_mean`] (a grounded run simulates
    /// more: its fits, and its population again after each).
    pub fn simulated_trials(&self) -> usize {
        let estimated = self.simulation_noise == Noise::Estimated;
        let per_round = self.ga.population * (self.pick_resimulations + usize::from(estimated))
            + usize::from(self.pick_mean) * (1 + self.pick_resimulations);
        self.bred_trials() + self.rounds * per_round
    }

    /// Simulated trials of the generations bred and of the final
    /// population, one per individual: what the interleaved runs and the
    /// sim-only baseline share.
    fn bred_trials(&self) -> usize {
        (self.simulated_generations() + 1) * self.ga.population
    }
}

/// The most [`InterleaveConfig::pick_resimulations`] may ask for.
pub const MAX_PICK_RESIMULATIONS: usize = 50;

/// The seed word of round `r`'s re-simulations before its picks is
/// `PICK_SEEDS - r`: far from every generation's and grounding's, and each
/// trial of the round's batch has a seed of its own (a journaled `learn`
/// replays a trial by its seed).
const PICK_SEEDS: u64 = u64::MAX / 4;

/// The seed word of round `r`'s simulated trial of CMA-ES's mean
/// ([`InterleaveConfig::pick_mean`]) is `MEAN_SEEDS - r`, as far from the
/// others.
const MEAN_SEEDS: u64 = u64::MAX / 8;

/// The seed word of round `r`'s second simulated trial of every gait, for
/// the simulation's noise ([`InterleaveConfig::simulation_noise`]), is
/// `NOISE_SEEDS - r`, as far from the others.
const NOISE_SEEDS: u64 = u64::MAX / 16;

/// Which measured gaits a round's repeats re-measure
/// ([`InterleaveConfig::repeats`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RepeatRule {
    /// Each repeat, in turn, re-measures the gait with the best mean `F_R`
    /// after every trial before it (among equal means, the one measured
    /// fewer times), as racing algorithms for best-arm identification do:
    /// a leader that stays ahead is confirmed trial by trial, and one whose
    /// luck runs out (a fall) hands the next repeat to the gait behind it.
    #[default]
    Leader,
    /// The best means, one repeat each in their order, chosen before any
    /// of the repeats runs.
    Ranking,
}

impl Choice for RepeatRule {
    const ALL: &'static [(&'static str, RepeatRule)] = &[
        ("leader", RepeatRule::Leader),
        ("ranking", RepeatRule::Ranking),
    ];
}

/// Where CMA-ES searches after a real evaluation
/// ([`InterleaveConfig::recentre`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Recentre {
    /// Around its own mean, wherever `F_C` drew it (Table I's GA has no
    /// centre at all): the real trials act only through `ΔF`.
    Never,
    /// Around the measured gait the result would be now (the best lower
    /// bound of its real mean, [`BestFrom::LowerBound`]'s rule), keeping the
    /// distribution's shape and step: the next generations refine the
    /// robot's best gait so far, as a trust region is centred on the best
    /// observation (TuRBO, Eriksson et al. 2019), rather than the
    /// simulation's optimum, whose `ΔF` is only as good as the kernels
    /// reach. The default (docs/experiments/restarts/).
    #[default]
    BestMeasured,
}

impl Choice for Recentre {
    const ALL: &'static [(&'static str, Recentre)] = &[
        ("never", Recentre::Never),
        ("best-measured", Recentre::BestMeasured),
    ];
}

/// Where a run's result `X*` (what `best.toml` holds) is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BestFrom {
    /// The gaits measured on the robot, by a lower confidence bound of
    /// their real mean: `mean − sd / √n` over a gait's `n` trials, `sd` the
    /// noise the correction knows ([`CorrectionModel::noise_sd`]; the plain
    /// mean when it takes trials as exact). A gait measured once must beat
    /// one measured three
    /// times by a standard error, so a single lucky trial does not decide,
    /// and the simulation has no say. The smoothed mean of
    /// [`BestFrom::Measured`] leans on `F_S` for a gait measured once: on
    /// 30 runs on the stand-ins it chose such a gait 6 times, and the lower
    /// bound's choices walk 2–5 % further on average, with 7 re-measure
    /// falls in 150 trials where it had 13 (docs/experiments/lower-bound/).
    #[default]
    LowerBound,
    /// The gaits measured on the robot, by their real mean: smoothed by the
    /// noise (their `F_C`) when the correction knows it, the plain mean of
    /// their trials when it takes trials as exact. The gait a user uploads
    /// has walked on the robot; an unmeasured gait's `F_C` is the
    /// simulation's word, corrected by its neighbours, and on a robot that
    /// falls the simulation is wrong exactly where it matters.
    Measured,
    /// Table I: the final population by `F_C` (and the measured gaits too
    /// when the correction smooths noise, whose `F_C` is then their
    /// smoothed mean).
    Population,
}

impl Choice for BestFrom {
    const ALL: &'static [(&'static str, BestFrom)] = &[
        ("measured-lower-bound", BestFrom::LowerBound),
        ("measured", BestFrom::Measured),
        ("population", BestFrom::Population),
    ];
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
    /// The seed its world was drawn from ([`Candidate::world_seed`]).
    pub world_seed: u64,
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

/// A restart of CMA-ES after a real evaluation
/// ([`InterleaveConfig::restart_step`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Restart {
    /// The real evaluations before it (1: after the first).
    pub after_evaluation: usize,
    /// The step along the distribution's widest axis it had shrunk to, as
    /// a fraction of each range.
    pub widest_step: f64,
}

/// The result of a learning run.
pub struct Outcome {
    /// What the run returns, with its `F_C`: the gait
    /// [`InterleaveConfig::best_from`] chooses (`X*` of Table I; for
    /// sim-only, by `F_S` over its final population, re-simulated
    /// ([`sim_only`]); for real-only, by `F_R` over its last generation).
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
    /// The fits of the simulation's physics, one per real evaluation but
    /// the last (the `grounded` model; empty otherwise).
    pub grounding: Vec<Fit>,
    /// The grounder holding the last fit, when the simulation was
    /// grounded ([`Outcome::grounded`] is the simulation it made).
    pub grounder: Option<Grounder>,
    /// CMA-ES's restarts (`restart_step`; empty otherwise).
    pub restarts: Vec<Restart>,
}

impl Outcome {
    /// The simulation the last generations ran on, when it was grounded.
    pub fn grounded(&self) -> Option<gaitlab_sim::Environment> {
        self.grounder.as_ref().map(Grounder::environment)
    }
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
            .field("grounding", &self.grounding.len())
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
    /// Every trial of the batch runs in the world of its first trial (the
    /// same robot of the class, the same trial noise) while keeping its own
    /// seed: common random numbers
    /// ([`InterleaveConfig::common_random_numbers`]).
    pub(crate) common: bool,
}

/// Runs `evaluator` on `points` (in chunks of its
/// [`Evaluator::batch_limit`]), shows each chunk's results to `observer`
/// before going on, and returns them. Trial `k` of the batch has the seed
/// `trial_seed(run_seed, stream of role, seed_index, k)`, and its world is
/// drawn from that seed, or from trial 0's in a [`Batch::common`] batch.
pub(crate) fn evaluate_population(
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn Observer,
    batch_at: Batch,
    points: &[&[f64]],
) -> Result<Vec<Evaluation>, HostError> {
    evaluate_from(evaluator, observer, batch_at, 0, points)
}

/// [`evaluate_population`] for the trials `first..` of a batch whose
/// trials `..first` ran before: trial `k` of `points` is the batch's trial
/// `first + k`, in its seed and in its event.
fn evaluate_from(
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn Observer,
    batch_at: Batch,
    first: usize,
    points: &[&[f64]],
) -> Result<Vec<Evaluation>, HostError> {
    let Batch {
        role,
        run_seed,
        iteration,
        generation,
        seed_index: seed_generation,
        common,
    } = batch_at;
    let stream = match role {
        Role::Simulated => Stream::Simulated,
        Role::Real => Stream::Real,
    };
    let seed = |k: usize| trial_seed(run_seed, stream, seed_generation, k as u64);
    let batch: Vec<Candidate<'_>> = (points.iter().enumerate())
        .map(|(i, &x)| Candidate {
            x,
            seed: seed(first + i),
            world_seed: seed(if common { 0 } else { first + i }),
        })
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
                individual: first + part_index * chunk + k,
                x: candidate.x,
                seed: candidate.seed,
                world_seed: candidate.world_seed,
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
///
/// With the `grounded` model the simulation's physics change during the
/// run ([`crate::grounding`]); `sim` runs in its own environment again when
/// the run returns, so that the next run on it starts from the same world.
pub fn interleaved(
    config: &InterleaveConfig,
    start: Vec<f64>,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Outcome, HostError> {
    let original = sim.simulation().map(|s| s.environment().clone());
    let outcome = interleaved_in(config, start, sim, real, observer);
    if let (Some(simulation), Some(original)) = (sim.simulation(), original) {
        simulation.set_environment(original);
    }
    outcome
}

fn interleaved_in(
    config: &InterleaveConfig,
    start: Vec<f64>,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Outcome, HostError> {
    config.validate()?;
    let mut breeder = Breeder::new(config.search, config.ga.clone(), start)?;
    let mut model = config.model.build(config.sigma, config.noise);
    let seed = config.seed;
    let mut grounder = if config.model.grounds() {
        let Some(simulation) = sim.simulation() else {
            return Err(HostError::InvalidConfig {
                key: "model",
                message: format!(
                    "`grounded` fits the physics of a simulation, and `{}` has none to fit",
                    sim.label()
                ),
            });
        };
        Some(Grounder::new(
            simulation.simulator(),
            simulation.environment(),
            simulation.behaviour(),
            config.grounding,
            seed,
        )?)
    } else {
        None
    };
    // Every real trial so far, and each round's absorbed measurements, for
    // the grounding fits and the correction rebuilt on a grounded F_S.
    let mut real_log: Vec<(Vec<f64>, Evaluation)> = Vec::new();
    let mut absorbed: Vec<(Vec<Vec<f64>>, Vec<f64>)> = Vec::new();
    let mut fits = Vec::new();
    let mut population = breeder.initial(&mut generation_rng(seed, 0));
    let mut generation = 0usize;
    let mut iteration = 0usize;
    let mut cached: Option<Vec<Evaluation>> = None;
    // What the last real evaluation asks of the next generation.
    let mut steer = Steer::default();
    let mut restarts = Vec::new();
    let mut history = Vec::new();
    let mut best_real: Option<Best> = None;
    let mut divergence = None;
    let (mut sim_trials, mut real_trials) = (0, 0);
    // Two simulated trials of each gait, for the simulation's noise.
    let mut simulated_pairs = PairedSpread::default();

    // With common random numbers, a generation that only breeds runs in
    // one world; the one a real evaluation picks from runs each trial in
    // its own (`common` false), so that the F_S the correction sets against
    // each F_R is one robot of the class, not one draw's luck shared by
    // every measured gait.
    let simulate = |sim: &mut dyn Evaluator,
                    population: &[Vec<f64>],
                    (generation, iteration, common): (usize, usize, bool),
                    sim_trials: &mut usize,
                    observer: &mut dyn Observer| {
        *sim_trials += population.len();
        let at = Batch {
            role: Role::Simulated,
            run_seed: seed,
            iteration,
            generation,
            seed_index: generation as u64,
            common,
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
                    sim,
                    &population,
                    (generation, iteration, config.common_random_numbers),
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
            let steered = breeder.next_steered(
                &scored,
                &fs,
                &std::mem::take(&mut steer),
                &mut generation_rng(seed, generation as u64),
            )?;
            if let Some(widest_step) = steered.restarted_from {
                restarts.push(Restart {
                    after_evaluation: round,
                    widest_step,
                });
            }
            population = steered.population;
            iteration += 1;
        }

        // The real evaluation of the new population's best by F_C.
        let mut fs = simulate(
            sim,
            &population,
            (generation, iteration, false),
            &mut sim_trials,
            observer,
        )?;
        // This round's batches differ in their role and seed word alone.
        let batch = |role, seed_index| Batch {
            role,
            run_seed: seed,
            iteration,
            generation,
            seed_index,
            common: false,
        };
        if config.simulation_noise == Noise::Estimated {
            let at = batch(Role::Simulated, NOISE_SEEDS - round as u64);
            let again = evaluate_population(sim, observer, at, &refs(&population))?;
            sim_trials += again.len();
            for (first, again) in fs.iter().zip(&again) {
                simulated_pairs.add(first.fitness, again.fitness);
            }
        }
        tell_simulated_noise(config, &simulated_pairs, model.as_mut());
        if config.pick_resimulations > 0 {
            let at = batch(Role::Simulated, PICK_SEEDS - round as u64);
            let more = config.pick_resimulations;
            let copies: Vec<&[f64]> = (population.iter())
                .flat_map(|x| std::iter::repeat_n(x.as_slice(), more))
                .collect();
            let again = evaluate_population(sim, observer, at, &copies)?;
            sim_trials += again.len();
            for (first, again) in fs.iter_mut().zip(again.chunks(more)) {
                *first = mean_of(first, again);
            }
        }
        let scored = corrected(&population, &fs, model.as_ref());
        let mean = match breeder.centre() {
            Some(mean) if config.pick_mean => {
                // Simulated as often as the population it is ranked with.
                let at = batch(Role::Simulated, MEAN_SEEDS - round as u64);
                let copies = vec![mean.as_slice(); 1 + config.pick_resimulations];
                let trials = evaluate_population(sim, observer, at, &copies)?;
                sim_trials += trials.len();
                let simulated = mean_of(&trials[0], &trials[1..]).fitness;
                Some(Pick {
                    corrected: model.corrected(&mean, simulated),
                    x: mean,
                    simulated,
                })
            }
            _ => None,
        };
        let at = batch(Role::Real, round as u64);
        // New gaits first, then the repeats, chosen with the new gaits'
        // results in hand: a gait that measured well this round is the one
        // whose second trial decides most.
        let mut picks = pick_new(config, mean, &scored, &fs, model.as_ref());
        let chosen: Vec<&[f64]> = picks.iter().map(|p| p.x.as_slice()).collect();
        let mut fr = evaluate_population(real, observer, at, &chosen)?;
        let slots = config.real_count - picks.len();
        let batches = match config.repeat_rule {
            RepeatRule::Leader => vec![1; slots],
            RepeatRule::Ranking => vec![slots],
        };
        for batch in batches {
            let repeats = pick_repeats(batch, &picks, &fr, model.as_ref());
            let chosen: Vec<&[f64]> = repeats.iter().map(|p| p.x.as_slice()).collect();
            fr.extend(evaluate_from(real, observer, at, picks.len(), &chosen)?);
            picks.extend(repeats);
        }
        real_trials += fr.len();
        let real_values: Vec<f64> = fr.iter().map(|e| e.fitness).collect();
        for (pick, e) in picks.iter().zip(&fr) {
            if !e.fell {
                improve(&mut best_real, &pick.x, e.fitness);
            }
        }
        let simulated_values: Vec<f64> = picks.iter().map(|p| p.simulated).collect();
        let corrected_values: Vec<f64> = picks.iter().map(|p| p.corrected).collect();
        let points: Vec<Vec<f64>> = picks.into_iter().map(|p| p.x).collect();
        model.absorb(&points, &real_values, &simulated_values)?;
        real_log.extend(points.iter().cloned().zip(fr.iter().cloned()));
        absorbed.push((points.clone(), real_values.clone()));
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
        let fs = match grounder.as_mut() {
            // After the last real evaluation no generation runs any more.
            Some(grounder) if round + 1 < config.rounds => {
                let trials: Vec<RealTrial<'_>> =
                    real_log.iter().map(|(x, e)| RealTrial::of(x, e)).collect();
                // What the data identify is reported of the last fit.
                let last_fit = round + 2 == config.rounds;
                fits.push(grounder.fit(&trials, last_fit)?);
                if let Some(simulation) = sim.simulation() {
                    simulation.set_environment(grounder.environment());
                }
                let (population_fs, rebuilt) = resimulate(
                    config,
                    &population,
                    &absorbed,
                    model.measured(),
                    (sim, observer),
                    (iteration, generation, round),
                    &mut sim_trials,
                )?;
                model = rebuilt;
                tell_simulated_noise(config, &simulated_pairs, model.as_mut());
                population_fs
            }
            _ => fs,
        };
        steer = Steer {
            centre: match config.recentre {
                // Only once the robot has stood on some gait: a fall says
                // where not to search, and the surest of falls alone is the
                // first one measured.
                Recentre::BestMeasured if best_real.is_some() => {
                    surest(model.as_ref()).map(|i| model.measured().points[i].clone())
                }
                Recentre::BestMeasured | Recentre::Never => None,
            },
            restart_below: config.restart_step,
        };
        iteration += 1;
        cached = Some(fs);
    }

    let fs = cached.expect("at least one round ran");
    let returned = result(config.best_from, &population, &fs, model.as_ref());
    Ok(Outcome {
        returned,
        best_real,
        history,
        sim_trials,
        real_trials,
        divergence,
        correction: model,
        grounder,
        restarts,
        grounding: fits,
    })
}

/// Tells `model` the variance of a pick's `F_S` under `config`'s
/// `simulation_noise` (estimated from `pairs`): one trial's over the
/// trials it is the mean of. (A grounded run's rebuilt correction holds
/// one trial of each measured gait; with pick_resimulations its variance
/// is taken as the picks' all the same.)
fn tell_simulated_noise(
    config: &InterleaveConfig,
    pairs: &PairedSpread,
    model: &mut dyn CorrectionModel,
) {
    if let Some(sd) = config.simulation_noise.sd_given(pairs.sd()) {
        model.set_simulated_variance(sd * sd / (1 + config.pick_resimulations) as f64);
    }
}

/// The run's result `X*` as `best_from` chooses it, from the final
/// `population` (simulated as `fs`) and the gaits `model` has measured;
/// returned with its `F_C`.
fn result(
    best_from: BestFrom,
    population: &[Vec<f64>],
    fs: &[Evaluation],
    model: &dyn CorrectionModel,
) -> Best {
    // A measured gait's worth: its smoothed real mean (its `F_C`) when the
    // correction knows the noise, else the plain mean of its trials (its
    // `F_C` is then its latest, often luckiest, trial).
    let measured = model.measured();
    let noise_sd = model.noise_sd();
    let worth = |i: usize| Scored {
        x: measured.points[i].clone(),
        fitness: if noise_sd.is_some() {
            model.corrected(&measured.points[i], measured.simulated[i])
        } else {
            measured.repeats[i].mean
        },
        fell: false,
    };
    let measured_gaits = (0..measured.points.len()).map(worth);
    match best_from {
        BestFrom::LowerBound => {
            let surest = surest(model).expect("every round measures a gait");
            best_of(&[worth(surest)])
        }
        BestFrom::Measured => best_of(&measured_gaits.collect::<Vec<_>>()),
        BestFrom::Population => {
            let mut candidates = corrected(population, fs, model);
            // With noise accounted for the measured gaits compete too.
            if noise_sd.is_some() {
                candidates.extend(measured_gaits);
            }
            best_of(&candidates)
        }
    }
}

/// The measured gait (its index in [`CorrectionModel::measured`]) whose
/// real mean less one standard error of the noise the correction knows is
/// highest; `None` before anything was measured.
fn surest(model: &dyn CorrectionModel) -> Option<usize> {
    let measured = model.measured();
    let noise_sd = model.noise_sd().unwrap_or(0.0);
    let bounds: Vec<Scored> = (0..measured.points.len())
        .map(|i| Scored {
            x: measured.points[i].clone(),
            fitness: measured.repeats[i].lower_bound(noise_sd),
            fell: false,
        })
        .collect();
    best_index(&bounds)
}

/// The seed index ([`Batch::seed_index`]) of the trials re-simulated after
/// round `r`'s grounding fit is `GROUNDED_SEEDS - r`: far from every
/// generation's, so that no two journaled simulated trials share a seed.
const GROUNDED_SEEDS: u64 = u64::MAX - 1;

/// After a grounding fit: the population and every measured gait simulated
/// again on the grounded simulation, and the correction rebuilt from the
/// same real measurements (`absorbed`, round by round) with the new `F_S`.
/// Returns the population's new scores and the rebuilt correction.
fn resimulate(
    config: &InterleaveConfig,
    population: &[Vec<f64>],
    absorbed: &[(Vec<Vec<f64>>, Vec<f64>)],
    measured: &Measured,
    (sim, observer): (&mut dyn Evaluator, &mut dyn Observer),
    (iteration, generation, round): (usize, usize, usize),
    sim_trials: &mut usize,
) -> Result<(Vec<Evaluation>, Box<dyn CorrectionModel>), HostError> {
    let mut points: Vec<&[f64]> = refs(population);
    points.extend(measured.points.iter().map(Vec::as_slice));
    let at = Batch {
        role: Role::Simulated,
        run_seed: config.seed,
        iteration,
        generation,
        seed_index: GROUNDED_SEEDS - round as u64,
        common: false,
    };
    let mut again = evaluate_population(sim, observer, at, &points)?;
    *sim_trials += points.len();
    let measured_fs = again.split_off(population.len());
    let mut model = config.model.build(config.sigma, config.noise);
    for (round_points, real) in absorbed {
        let simulated: Vec<f64> = round_points
            .iter()
            .map(|x| {
                let i = measured
                    .points
                    .iter()
                    .position(|p| p == x)
                    .expect("every absorbed point is a measured point");
                measured_fs[i].fitness
            })
            .collect();
        model.absorb(round_points, real, &simulated)?;
    }
    Ok((again, model))
}

/// A gait chosen for a real trial, with the `F_S` and `F_C` it is scored
/// with.
struct Pick {
    x: Vec<f64>,
    simulated: f64,
    corrected: f64,
}

/// A round's new real picks: `first` when given (CMA-ES's mean), then the
/// population's best by `F_C` (gaits that fell in simulation last),
/// skipping any within [`InterleaveConfig::distinct_radius`] of one picked
/// or measured before, leaving [`InterleaveConfig::repeats`] slots (and any
/// the distinct gaits do not fill) to [`pick_repeats`]. Before anything is
/// measured there is nothing to repeat, and the crowded gaits fill the
/// round, best first.
fn pick_new(
    config: &InterleaveConfig,
    first: Option<Pick>,
    scored: &[Scored],
    fs: &[Evaluation],
    model: &dyn CorrectionModel,
) -> Vec<Pick> {
    let mut order: Vec<usize> = (0..scored.len()).collect();
    order.sort_by(|&a, &b| {
        let key = |s: &Scored| (!s.fell, s.fitness);
        key(&scored[b])
            .partial_cmp(&key(&scored[a]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let measured = model.measured();
    let repeat_slots = if measured.points.is_empty() {
        0
    } else {
        config.repeats
    };
    let near = |a: &[f64], b: &[f64]| distance(a, b) < config.distinct_radius;
    let fixed = usize::from(first.is_some());
    let mut taken: Vec<usize> = Vec::with_capacity(config.real_count);
    for &k in &order {
        if fixed + taken.len() + repeat_slots == config.real_count {
            break;
        }
        let x = &scored[k].x;
        let crowded = taken.iter().any(|&t| near(x, &scored[t].x))
            || first.iter().any(|p| near(x, &p.x))
            || measured.points.iter().any(|p| near(x, p));
        if !crowded {
            taken.push(k);
        }
    }
    if measured.points.is_empty() {
        for &k in &order {
            if fixed + taken.len() == config.real_count {
                break;
            }
            if !taken.contains(&k) {
                taken.push(k);
            }
        }
    }
    first
        .into_iter()
        .chain(taken.into_iter().map(|k| Pick {
            x: scored[k].x.clone(),
            simulated: fs[k].fitness,
            corrected: scored[k].fitness,
        }))
        .collect()
}

/// `slots` re-measurements of the measured gaits with the best mean `F_R`,
/// this round's trials so far (`picks`, measured as `fr`: new gaits and
/// earlier repeats) among them; among equal means, the gait measured fewer
/// times. More slots than gaits go round the ranking again. One slot is
/// [`RepeatRule::Leader`]'s next repeat.
fn pick_repeats(
    slots: usize,
    picks: &[Pick],
    fr: &[Evaluation],
    model: &dyn CorrectionModel,
) -> Vec<Pick> {
    let mut so_far = model.measured().clone();
    for (pick, e) in picks.iter().zip(fr) {
        so_far.record(&pick.x, e.fitness, pick.simulated);
    }
    let mut ranked: Vec<usize> = (0..so_far.points.len()).collect();
    ranked.sort_by(|&a, &b| {
        let (ra, rb) = (&so_far.repeats[a], &so_far.repeats[b]);
        rb.mean
            .partial_cmp(&ra.mean)
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(ra.count.cmp(&rb.count))
    });
    ranked
        .iter()
        .cycle()
        .take(slots)
        .map(|&i| {
            let (x, simulated) = (&so_far.points[i], so_far.simulated[i]);
            Pick {
                x: x.clone(),
                simulated,
                corrected: model.corrected(x, simulated),
            }
        })
        .collect()
}

/// A plain search (GA or CMA-ES) on one evaluator for `generations`
/// generations, each in one world when `common` ([`Batch::common`]);
/// returns the history and the last scored generation.
fn evolve(
    breeder: &mut Breeder,
    generations: usize,
    seed: u64,
    evaluator: &mut dyn Evaluator,
    (role, common): (Role, bool),
    observer: &mut dyn Observer,
) -> Result<(Vec<IterationRecord>, Vec<Scored>), HostError> {
    let mut population = breeder.initial(&mut generation_rng(seed, 0));
    let mut history = Vec::with_capacity(generations);
    let mut last = Vec::new();
    for generation in 0..generations {
        let at = Batch {
            role,
            run_seed: seed,
            iteration: generation,
            generation,
            seed_index: generation as u64,
            common,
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
            population = breeder.next(
                &scored,
                &results,
                &mut generation_rng(seed, generation as u64 + 1),
            )?;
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
    // The paper's baseline, whatever breeds the interleaved run: a few
    // generations of ten are the GA's regime, not CMA-ES's.
    let mut breeder = Breeder::Ga(Ga::new(ga_config, start)?);
    let (history, last) = evolve(
        &mut breeder,
        config.rounds,
        config.seed,
        real,
        (Role::Real, false),
        observer,
    )?;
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
        correction: config.model.build(config.sigma, Noise::Ignored),
        grounding: Vec::new(),
        grounder: None,
        restarts: Vec::new(),
    })
}

/// How many more simulated trials each finalist of the sim-only baseline
/// gets before it chooses (unless `best_from = "population"`). In a
/// randomised simulation every trial is another robot of the class, so the
/// best single `F_S` of a generation is its luckiest draw (the sim-only
/// optimum of docs/experiments/fidelity-walk-P-randomised/, chosen so, fell
/// on 10 of 10 heavy-battery trials): a user without a robot would simulate
/// the candidates again and take the best mean, and so does this baseline.
/// Ten trials put a gait's mean within about a third of the class's spread
/// (its standard error).
pub const SIM_ONLY_RESIMULATIONS: usize = 10;

/// The seed word of the sim-only finalists' re-simulations: every finalist
/// runs on the same [`SIM_ONLY_RESIMULATIONS`] robots (common random
/// numbers), so that their means differ by the gaits, not by the draws.
/// These are the only simulated trials that share seeds on purpose; the
/// sim-only baseline runs in experiments, never in a journaled `learn`
/// (whose replay finds a trial by its seed).
const SIM_ONLY_FINALS: u64 = u64::MAX;

/// The trials each sim-only finalist is simulated again under `config`
/// ([`SIM_ONLY_RESIMULATIONS`], or none under Table I's
/// `best_from = "population"`).
pub fn sim_only_resimulations(config: &InterleaveConfig) -> usize {
    match config.best_from {
        BestFrom::Population => 0,
        BestFrom::Measured | BestFrom::LowerBound => SIM_ONLY_RESIMULATIONS,
    }
}

/// The simulated trials [`sim_only`] runs under `config`: its generations,
/// then its finalists' re-simulations.
pub fn sim_only_trials(config: &InterleaveConfig) -> usize {
    let finalists = config.ga.population + usize::from(config.search == Search::Cmaes);
    config.bred_trials() + finalists * sim_only_resimulations(config)
}

/// The sim-only baseline: the same optimiser for as many generations as the
/// interleaved run breeds (`rounds * h + 1` evaluated), on the simulation
/// alone. It returns its final generation's best by `F_S` under Table I's
/// `best_from = "population"`; otherwise its final generation and CMA-ES's
/// mean are each simulated [`SIM_ONLY_RESIMULATIONS`] more times and the
/// best mean is returned, as [`BestFrom`] chooses among repeated real
/// trials. The returned gait is then measured once for real.
pub fn sim_only(
    config: &InterleaveConfig,
    start: Vec<f64>,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Outcome, HostError> {
    config.validate()?;
    let mut breeder = Breeder::new(config.search, config.ga.clone(), start)?;
    let generations = config.simulated_generations() + 1;
    let (history, last) = evolve(
        &mut breeder,
        generations,
        config.seed,
        sim,
        (Role::Simulated, config.common_random_numbers),
        observer,
    )?;
    let resimulations = sim_only_resimulations(config);
    let mut sim_trials = generations * config.ga.population;
    let returned = if resimulations == 0 {
        best_of(&last)
    } else {
        let mut finalists: Vec<Vec<f64>> = last.into_iter().map(|s| s.x).collect();
        finalists.extend(breeder.centre());
        let at = Batch {
            role: Role::Simulated,
            run_seed: config.seed,
            iteration: generations,
            generation: generations,
            seed_index: SIM_ONLY_FINALS,
            common: false,
        };
        sim_trials += finalists.len() * resimulations;
        best_mean(&finalists, resimulations, at, sim, observer)?
    };
    let at = Batch {
        role: Role::Real,
        run_seed: config.seed,
        iteration: generations,
        generation: generations - 1,
        seed_index: u64::MAX,
        common: false,
    };
    let measured = evaluate_population(real, observer, at, &[returned.x.as_slice()])?;
    let best_real = Some(Best {
        x: returned.x.clone(),
        fitness: measured[0].fitness,
    });
    Ok(Outcome {
        returned,
        best_real,
        sim_trials,
        real_trials: 1,
        history,
        divergence: None,
        correction: config.model.build(config.sigma, Noise::Ignored),
        grounding: Vec::new(),
        grounder: None,
        restarts: Vec::new(),
    })
}

/// One evaluation standing for `first` and `again`, trials of one gait:
/// their mean fitness (a fall scores 0), fallen only if every one fell,
/// and `first`'s record (the telemetry of one trial; a mean has none).
fn mean_of(first: &Evaluation, again: &[Evaluation]) -> Evaluation {
    let trials = 1 + again.len();
    let total = first.fitness + again.iter().map(|e| e.fitness).sum::<f64>();
    Evaluation {
        fitness: total / trials as f64,
        fell: first.fell && again.iter().all(|e| e.fell),
        record: first.record.clone(),
    }
}

/// Of `finalists`, the one with the best mean over `trials` trials each,
/// with that mean (a fall scores 0, as in every mean of repeated trials;
/// a non-finite mean ranks last; the first among equals). Every finalist's
/// trials are one batch at `at`, so trial `k` has the same seed for each of
/// them.
fn best_mean(
    finalists: &[Vec<f64>],
    trials: usize,
    at: Batch,
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Best, HostError> {
    let mut best: Option<Best> = None;
    for x in finalists {
        let copies = vec![x.as_slice(); trials];
        let results = evaluate_population(evaluator, observer, at, &copies)?;
        let mean = results.iter().map(|e| e.fitness).sum::<f64>() / trials as f64;
        let score = if mean.is_finite() {
            mean
        } else {
            f64::NEG_INFINITY
        };
        improve(&mut best, x, score);
    }
    Ok(best.expect("a generation is never empty"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::{Candidate, FnEvaluator};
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
            search: Search::Ga,
            h: 4,
            rounds: 5,
            real_count: 5,
            sigma: 0.1,
            model,
            seed: 7,
            real_first: false,
            distinct_radius: 0.0,
            repeats: 0,
            repeat_rule: RepeatRule::Leader,
            pick_resimulations: 0,
            recentre: Recentre::Never,
            restart_step: 0.0,
            pick_mean: false,
            common_random_numbers: false,
            noise: Noise::Ignored,
            simulation_noise: Noise::Ignored,
            best_from: BestFrom::Population,
            grounding: Default::default(),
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
    fn grounding_needs_a_simulation_and_gives_it_back_as_it_was() {
        let c = config(ModelKind::Grounded);
        let mut sim = FnEvaluator::new("F_S", space(), f_s);
        let mut real = FnEvaluator::new("F_R", space(), f_r);
        let start = space().default_unit();
        match interleaved(&c, start, &mut sim, &mut real, &mut NoObserver) {
            Err(HostError::InvalidConfig {
                key: "model",
                message,
            }) => {
                assert!(message.contains("`F_S` has none"), "{message}");
            }
            other => panic!("{other:?}"),
        }

        // On the walking robot with 1-s trials: 2 rounds of 2 real trials on
        // a stand-in, one fit between them.
        use fuzzy_nostd::Behaviour;
        use gaitlab_sim::Environment;
        let simulator = crate::grounding::tests::walking_simulator(1.0);
        let walk = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let nominal = Environment::nominal();
        let mut sim = crate::evaluator::SimEvaluator::new(
            simulator.clone(),
            nominal.clone(),
            Behaviour::Walk,
        );
        let mut real = crate::evaluator::SimEvaluator::new(
            simulator,
            Environment::named("heavy-battery").unwrap(),
            Behaviour::Walk,
        )
        .with_telemetry(true);
        let mut c = InterleaveConfig {
            ga: GaConfig::paper(walk.step_unit()),
            search: Search::Ga,
            h: 1,
            rounds: 2,
            real_count: 2,
            grounding: GroundingConfig {
                evaluations: 8,
                seconds: 1.0,
                trials: 2,
                ..GroundingConfig::default()
            },
            ..c
        };
        c.ga.population = 4;
        let out = interleaved(
            &c,
            walk.default_unit(),
            &mut sim,
            &mut real,
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(
            out.grounding.len(),
            1,
            "a fit after each round but the last"
        );
        let fit = &out.grounding[0];
        assert_eq!(fit.trials, 2);
        assert!(
            fit.simulated >= (1 + 8) * 2 && fit.loss <= fit.start_loss,
            "{fit:?}"
        );
        let grounded = out.grounded().expect("the run grounded its simulation");
        assert_eq!(
            (grounded.name.as_str(), grounded.model),
            ("grounded", nominal.model)
        );
        // The population and the distinct gaits measured before the fit
        // (round 0's two picks, one if they were copies) were simulated again.
        let round_0 = &out
            .history
            .iter()
            .find(|r| !r.real.is_empty())
            .unwrap()
            .real;
        let mut measured: Vec<&[f64]> = round_0.iter().map(|p| p.x.as_slice()).collect();
        measured.dedup();
        assert_eq!(
            out.sim_trials,
            (c.rounds * c.h + 1) * 4 + 4 + measured.len()
        );
        assert_eq!(
            sim.environment(),
            &nominal,
            "the simulation is given back unchanged"
        );
    }

    #[test]
    fn interleaved_spends_the_documented_budget_and_sees_everything() {
        for search in Search::values() {
            spends_the_documented_budget(search);
        }
    }

    fn spends_the_documented_budget(search: Search) {
        let c = InterleaveConfig {
            search,
            ..config(ModelKind::Sequential)
        };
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
        let run = |seed, search| {
            let mut c = config(ModelKind::Interpolating);
            c.seed = seed;
            c.search = search;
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
        for search in Search::values() {
            let (a, b, c) = (run(1, search), run(1, search), run(2, search));
            assert_eq!(a.history, b.history, "{search:?}");
            assert_eq!(a.returned, b.returned, "{search:?}");
            assert_ne!(a.history, c.history, "{search:?}");
        }
        assert_ne!(run(1, Search::Ga).history, run(1, Search::Cmaes).history);
    }

    #[test]
    fn the_correction_pulls_the_learner_to_the_real_optimum() {
        // F_S peaks at -5, F_R at +5: with a correction, the returned X*
        // moves towards +5 and F_C there matches F_R.
        for search in Search::values() {
            pulls_the_learner_to_the_real_optimum(search);
        }
    }

    fn pulls_the_learner_to_the_real_optimum(search: Search) {
        let space = SearchSpace::interval(-20.0, 20.0, 0.0, 1.0).unwrap();
        let mut c = config(ModelKind::Interpolating);
        c.search = search;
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
        // F_R is 0 at the simulation's optimum and 7.5 at +3.4 (84 % of the
        // way to the real one).
        let best = out.best_real.unwrap();
        assert!(best.fitness > 7.5, "{search:?}: {best:?}");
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

    /// Every batch an observer saw: its role, points and fitness values.
    #[derive(Default)]
    struct Batches(Vec<(Role, Vec<Vec<f64>>, Vec<f64>)>);

    impl Observer for Batches {
        fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
            self.0.push((
                events[0].role,
                events.iter().map(|e| e.x.to_vec()).collect(),
                events.iter().map(|e| e.evaluation.fitness).collect(),
            ));
            Ok(())
        }
    }

    /// Both observers see every batch.
    impl Observer for (&mut Batches, &mut Count) {
        fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
            self.0.evaluated(events)?;
            self.1.evaluated(events)
        }
    }

    /// An interpolating learner breeding `population` by CMA-ES from the
    /// defaults, its first real evaluation before any generation.
    fn cmaes_from_the_defaults(population: usize) -> InterleaveConfig {
        let mut c = config(ModelKind::Interpolating);
        c.search = Search::Cmaes;
        c.ga.population = population;
        c.ga.initialisation = Initialisation::AroundDefaults;
        c.real_first = true;
        c
    }

    #[test]
    fn each_real_evaluation_measures_the_search_mean_first() {
        let mut c = cmaes_from_the_defaults(20);
        c.real_count = 5;
        c.distinct_radius = 0.01;
        c.pick_mean = true;
        let mut seen = Batches::default();
        let mut count = Count::default();
        let mut both = (&mut seen, &mut count);
        let mut sim = FnEvaluator::new("F_S", space(), f_s);
        let mut real = FnEvaluator::new("F_R", space(), f_r);
        let start = space().default_unit();
        let out = interleaved(&c, start.clone(), &mut sim, &mut real, &mut both).unwrap();

        assert_eq!(out.sim_trials, c.simulated_trials());
        assert_eq!(
            out.sim_trials,
            (c.simulated_generations() + 1) * 20 + c.rounds
        );
        assert_eq!((count.sim, count.real), (out.sim_trials, c.real_budget()));
        let mut seeds = count.seeds.clone();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(
            seeds.len(),
            count.seeds.len(),
            "a trial seed was used twice"
        );

        // Each real evaluation: the population, the mean alone, then the
        // real trials, the mean's first.
        let mut rounds = 0;
        for (k, (role, points, _)) in seen.0.iter().enumerate() {
            if *role != Role::Real {
                continue;
            }
            let (_, population, _) = &seen.0[k - 2];
            let (mean_role, mean, _) = &seen.0[k - 1];
            assert_eq!((*mean_role, mean.len()), (Role::Simulated, 1));
            assert_eq!(
                points[0], mean[0],
                "round {rounds}: the mean is measured first"
            );
            assert!(!population.contains(&mean[0]), "the mean is no sample");
            assert!(points[1..].iter().all(|x| population.contains(x)));
            if rounds == 0 {
                // Before any generation, the mean is where the search starts.
                assert_eq!(mean[0], start);
            } else {
                let xs = population.iter().map(|x| x[0]);
                let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x), h.max(x)));
                assert!((lo..=hi).contains(&mean[0][0]), "{lo} {} {hi}", mean[0][0]);
            }
            rounds += 1;
        }
        assert_eq!(rounds, c.rounds);

        // Re-simulated picks in a noisy simulation: the mean is simulated
        // as often as each gait of the population, and its F_S is the mean
        // of those trials (ΔF = 0 before anything is measured, so the first
        // real point's F_C is that F_S).
        c.pick_resimulations = 2;
        let mut seen = Batches::default();
        let mut noisy = Noisy::sim();
        let out = interleaved(&c, start.clone(), &mut noisy, &mut real, &mut seen).unwrap();
        assert_eq!(out.sim_trials, c.simulated_trials());
        let bred = (c.simulated_generations() + 1) * 20;
        assert_eq!(out.sim_trials, bred + c.rounds * (20 * 2 + 3));
        let first_real = seen.0.iter().position(|b| b.0 == Role::Real).unwrap();
        let (role, mean, f_s) = &seen.0[first_real - 1];
        assert_eq!((*role, mean.len()), (Role::Simulated, 3));
        assert!(mean.iter().all(|x| *x == start));
        assert!(f_s[0] != f_s[1], "each trial draws its own noise");
        let first = &out
            .history
            .iter()
            .find(|r| !r.real.is_empty())
            .unwrap()
            .real[0];
        assert_eq!(first.x, start);
        assert!((first.corrected - f_s.iter().sum::<f64>() / 3.0).abs() < 1e-9);
    }

    #[test]
    fn a_recentred_search_breeds_around_the_best_measured_gait() {
        // The first population measured (its best 5 by F_S), then one
        // generation bred. Two robots, each scoring every gait far below
        // any F_S: the measured gaits rank last by F_C either way, so CMA-ES
        // learns the same from both; only which measured gait is best
        // differs (the rightmost on one robot, the leftmost on the other).
        let bred = |recentre, f_r: fn(&[f64]) -> f64| {
            let mut c = cmaes_from_the_defaults(40);
            c.h = 1;
            c.rounds = 2;
            c.recentre = recentre;
            let mut seen = Batches::default();
            let mut sim = FnEvaluator::new("F_S", space(), f_s);
            let mut real = FnEvaluator::new("F_R", space(), f_r);
            let start = space().default_unit();
            interleaved(&c, start, &mut sim, &mut real, &mut seen).unwrap();
            let first_real = seen.0.iter().position(|b| b.0 == Role::Real).unwrap();
            let (_, picks, fr) = &seen.0[first_real];
            let best = (0..fr.len())
                .max_by(|&a, &b| fr[a].total_cmp(&fr[b]))
                .unwrap();
            // The picks' scores are reused: the next batch is the generation
            // bred after the real evaluation.
            let (role, bred, _) = &seen.0[first_real + 1];
            assert_eq!(*role, Role::Simulated);
            let bred: Vec<f64> = bred.iter().map(|x| x[0]).collect();
            (bred, picks[best][0])
        };
        fn right_robot(v: &[f64]) -> f64 {
            v[0] - 1e3
        }
        fn left_robot(v: &[f64]) -> f64 {
            -v[0] - 1e3
        }

        let (own_a, _) = bred(Recentre::Never, right_robot);
        let (own_b, _) = bred(Recentre::Never, left_robot);
        assert_eq!(
            own_a, own_b,
            "left alone, the search cannot tell the robots apart"
        );

        let (a, rightmost) = bred(Recentre::BestMeasured, right_robot);
        let (b, leftmost) = bred(Recentre::BestMeasured, left_robot);
        assert!(rightmost > leftmost + 0.01, "{rightmost} {leftmost}");
        // The same draws from the same shape, displaced by exactly the
        // distance between the two best measured gaits.
        for (x_a, x_b) in a.iter().zip(&b) {
            assert!(
                ((x_a - x_b) - (rightmost - leftmost)).abs() < 1e-9,
                "{x_a} - {x_b} against {rightmost} - {leftmost}"
            );
        }
        assert_ne!(a, own_a, "recentred, the generation moved");
    }

    #[test]
    fn a_search_is_not_recentred_on_falls() {
        // A robot that falls in every trial: the surest measured gait is
        // then only the first one measured, and the search stays where
        // `F_C` drew it.
        struct FallsAlways;
        impl Evaluator for FallsAlways {
            fn label(&self) -> String {
                "falls".to_owned()
            }
            fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
                let fall = || Evaluation {
                    fitness: 0.0,
                    fell: true,
                    record: Default::default(),
                };
                Ok(batch.iter().map(|_| fall()).collect())
            }
        }
        let bred_after_the_first_real_evaluation = |recentre| {
            let mut c = cmaes_from_the_defaults(40);
            (c.h, c.rounds, c.recentre) = (1, 2, recentre);
            let mut seen = Batches::default();
            let mut sim = FnEvaluator::new("F_S", space(), f_s);
            let start = space().default_unit();
            interleaved(&c, start, &mut sim, &mut FallsAlways, &mut seen).unwrap();
            let first_real = seen.0.iter().position(|b| b.0 == Role::Real).unwrap();
            seen.0[first_real + 1].1.clone()
        };
        assert_eq!(
            bred_after_the_first_real_evaluation(Recentre::BestMeasured),
            bred_after_the_first_real_evaluation(Recentre::Never)
        );
    }

    #[test]
    fn a_stalled_search_restarts_wide_after_a_real_evaluation_and_a_wide_one_does_not() {
        // 40 generations climb F_S's peak and shrink CMA-ES's step far
        // below the 0.05 it started with; the generation bred after the
        // real evaluation shows the step it was drawn with.
        let run = |restart_step| {
            let mut c = cmaes_from_the_defaults(10);
            c.real_first = false;
            c.h = 40;
            c.rounds = 2;
            c.restart_step = restart_step;
            let mut seen = Batches::default();
            let mut sim = FnEvaluator::new("F_S", space(), f_s);
            let mut real = FnEvaluator::new("F_R", space(), f_r);
            let outcome =
                interleaved(&c, space().default_unit(), &mut sim, &mut real, &mut seen).unwrap();
            let first_real = seen.0.iter().position(|b| b.0 == Role::Real).unwrap();
            let (_, bred, _) = &seen.0[first_real + 1];
            let xs: Vec<f64> = bred.iter().map(|x| x[0]).collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            let sd = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt();
            (seen.0, mean, sd, outcome.restarts)
        };
        let (alone, mean_alone, sd_alone, none) = run(0.0);
        let (restarted, mean_restarted, sd_restarted, restarts) = run(0.2);
        assert!(none.is_empty());
        // Once, after the first of the two real evaluations, from a step
        // far below the one it restarted with.
        assert_eq!(restarts.len(), 1, "{restarts:?}");
        assert_eq!(restarts[0].after_evaluation, 1);
        assert!(restarts[0].widest_step < 0.05, "{restarts:?}");
        assert!(
            sd_restarted > 5.0 * sd_alone,
            "restarted {sd_restarted}, alone {sd_alone}"
        );
        // From where the first round ended, not from the defaults.
        assert!(
            (mean_restarted - mean_alone).abs() < 2.0 * sd_restarted,
            "{mean_restarted} against {mean_alone}"
        );
        // Identical up to and with the first real evaluation.
        let first_real = alone.iter().position(|b| b.0 == Role::Real).unwrap();
        assert_eq!(alone[..=first_real], restarted[..=first_real]);
        // A step the search still reaches past is left as it is: the run
        // is the one without restarts, batch for batch.
        let (wide, _, _, restarts) = run(1e-12);
        assert_eq!(wide, alone);
        assert!(restarts.is_empty());
    }

    #[test]
    fn sim_only_returns_the_best_mean_of_its_finalists_on_common_robots() {
        for search in [Search::Ga, Search::Cmaes] {
            let mut c = config(ModelKind::Interpolating);
            c.search = search;
            c.best_from = BestFrom::LowerBound;
            let mut real = FnEvaluator::new("F_R", space(), f_r);
            let mut trials = Trials::default();
            let start = space().default_unit();
            let out = sim_only(&c, start, &mut Noisy::sim(), &mut real, &mut trials).unwrap();
            let simulated = trials.simulated();
            assert_eq!(out.sim_trials, sim_only_trials(&c), "{search:?}");
            assert_eq!(simulated.len(), out.sim_trials, "{search:?}");
            // The finalists: the last generation, and CMA-ES's mean.
            let finalists = c.ga.population + usize::from(search == Search::Cmaes);
            let bred = simulated.len() - finalists * SIM_ONLY_RESIMULATIONS;
            let groups: Vec<_> = simulated[bred..].chunks(SIM_ONLY_RESIMULATIONS).collect();
            assert_eq!(groups.len(), finalists);
            let seeds = |g: &[&Trial]| g.iter().map(|t| t.seed).collect::<Vec<_>>();
            let mean = |g: &[&Trial]| {
                g.iter().map(|t| t.fitness).sum::<f64>() / SIM_ONLY_RESIMULATIONS as f64
            };
            for g in &groups {
                assert!(g.iter().all(|t| t.x == g[0].x), "one finalist per group");
                assert_eq!(
                    seeds(g),
                    seeds(groups[0]),
                    "the same robots for each finalist"
                );
            }
            let best = groups
                .iter()
                .max_by(|a, b| mean(a).total_cmp(&mean(b)))
                .unwrap();
            assert_eq!(out.returned.x, best[0].x, "{search:?}");
            assert_eq!(out.returned.fitness, mean(best), "{search:?}");

            // Table I's rule: the luckiest trial of the last generation.
            c.best_from = BestFrom::Population;
            let mut trials = Trials::default();
            let start = space().default_unit();
            let out = sim_only(&c, start, &mut Noisy::sim(), &mut real, &mut trials).unwrap();
            let simulated = trials.simulated();
            assert_eq!(
                simulated.len(),
                (c.simulated_generations() + 1) * c.ga.population
            );
            let last = &simulated[simulated.len() - c.ga.population..];
            let luckiest = (last.iter().map(|t| t.fitness)).fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(out.returned.fitness, luckiest, "{search:?}");
        }
    }

    /// One trial a run showed its observer.
    struct Trial {
        role: Role,
        generation: usize,
        x: Vec<f64>,
        seed: u64,
        world_seed: u64,
        fitness: f64,
    }

    /// Every trial a run showed its observer, in order.
    #[derive(Default)]
    struct Trials(Vec<Trial>);

    impl Trials {
        fn simulated(&self) -> Vec<&Trial> {
            self.0
                .iter()
                .filter(|t| t.role == Role::Simulated)
                .collect()
        }
    }

    impl Observer for Trials {
        fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
            self.0.extend(events.iter().map(|e| Trial {
                role: e.role,
                generation: e.generation,
                x: e.x.to_vec(),
                seed: e.seed,
                world_seed: e.world_seed,
                fitness: e.evaluation.fitness,
            }));
            Ok(())
        }
    }

    #[test]
    fn resimulated_picks_are_the_best_means_and_every_trial_has_its_own_seed() {
        let mut c = config(ModelKind::Interpolating);
        c.search = Search::Cmaes;
        c.pick_resimulations = 3;
        let mut real = FnEvaluator::new("F_R", space(), f_r);
        let mut trials = Trials::default();
        let start = space().default_unit();
        let out = interleaved(&c, start, &mut Noisy::sim(), &mut real, &mut trials).unwrap();
        let simulated = trials.simulated();
        assert_eq!(out.sim_trials, c.simulated_trials());
        assert_eq!(simulated.len(), c.simulated_trials());
        let mut seeds: Vec<u64> = simulated.iter().map(|t| t.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(
            seeds.len(),
            simulated.len(),
            "a journal finds a trial by its seed"
        );

        // Round 0 measures nothing before its picks (ΔF = 0): they are the
        // best real_count of generation h by the mean of its 1 + 3 trials.
        let mut means: Vec<(Vec<f64>, f64)> = Vec::new();
        for t in simulated.iter().filter(|t| t.generation == c.h) {
            match means.iter_mut().find(|(x, _)| *x == t.x) {
                Some((_, total)) => *total += t.fitness,
                None => means.push((t.x.clone(), t.fitness)),
            }
        }
        assert_eq!(means.len(), c.ga.population);
        means.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut best: Vec<Vec<f64>> = means.into_iter().take(c.real_count).map(|m| m.0).collect();
        let mut picked: Vec<Vec<f64>> = (trials.0.iter())
            .filter(|t| t.role == Role::Real)
            .take(c.real_count)
            .map(|t| t.x.clone())
            .collect();
        best.sort_by(|a, b| a[0].total_cmp(&b[0]));
        picked.sort_by(|a, b| a[0].total_cmp(&b[0]));
        assert_eq!(picked, best);

        // Table I's row simulates each gait once.
        let c = c.table_i();
        let mut trials = Trials::default();
        let start = space().default_unit();
        let out = interleaved(&c, start, &mut Noisy::sim(), &mut real, &mut trials).unwrap();
        assert_eq!(
            out.sim_trials,
            (c.simulated_generations() + 1) * c.ga.population
        );
    }

    #[test]
    fn common_random_numbers_run_each_generation_in_one_world() {
        let mut c = config(ModelKind::Interpolating);
        c.search = Search::Cmaes;
        c.common_random_numbers = true;
        let start = space().default_unit();
        // The trials' luck: what the noisy simulation added to f_s.
        let luck = |t: &Trial| t.fitness - f_s(&space().to_values(&t.x));
        for learner in ["interleaved", "sim-only"] {
            let mut trials = Trials::default();
            let (mut sim, mut real) = (Noisy::sim(), Noisy::real());
            match learner {
                "interleaved" => interleaved(&c, start.clone(), &mut sim, &mut real, &mut trials),
                _ => sim_only(&c, start.clone(), &mut sim, &mut real, &mut trials),
            }
            .unwrap();
            let simulated = trials.simulated();
            let mut seeds: Vec<u64> = simulated.iter().map(|t| t.seed).collect();
            seeds.sort_unstable();
            seeds.dedup();
            assert_eq!(seeds.len(), simulated.len(), "{learner}: a seed per trial");
            let mut worlds = Vec::new();
            for g in 0..=c.simulated_generations() {
                let generation: Vec<&&Trial> =
                    simulated.iter().filter(|t| t.generation == g).collect();
                assert_eq!(
                    generation.len(),
                    c.ga.population,
                    "{learner}, generation {g}"
                );
                // The generation a real evaluation picks from: a world per
                // trial, so that its F_S are the class's, not one draw's.
                let picked_from = learner == "interleaved" && g > 0 && g % c.h == 0;
                let first = generation[0];
                for t in &generation[1..] {
                    let one_world = t.world_seed == first.world_seed;
                    let same_luck = (luck(t) - luck(first)).abs() < 1e-9;
                    assert_eq!(one_world, !picked_from, "{learner}, generation {g}");
                    assert_eq!(same_luck, !picked_from, "{learner}, generation {g}");
                }
                if !picked_from {
                    worlds.push(first.world_seed);
                }
            }
            let bred = worlds.len();
            worlds.dedup();
            assert_eq!(worlds.len(), bred, "{learner}: a world per generation");
            // The real trials, and the sim-only finalists' fresh trials (one
            // batch each), keep a world of their own seed.
            for t in trials.0.iter().filter(|t| t.role == Role::Real) {
                assert_eq!(t.world_seed, t.seed, "{learner}");
            }
        }

        // Off, every trial is its own world (Table I's).
        c.common_random_numbers = false;
        let mut trials = Trials::default();
        interleaved(
            &c,
            start,
            &mut Noisy::sim(),
            &mut Noisy::real(),
            &mut trials,
        )
        .unwrap();
        assert!(trials.0.iter().all(|t| t.world_seed == t.seed));
        let lucks: Vec<f64> = trials
            .simulated()
            .iter()
            .take(c.ga.population)
            .map(|t| luck(t))
            .collect();
        assert!(lucks.iter().any(|&l| (l - lucks[0]).abs() > 1e-6));
    }

    #[test]
    fn an_estimated_simulation_noise_simulates_each_pick_generation_again() {
        let mut c = config(ModelKind::Interpolating);
        c.search = Search::Cmaes;
        c.simulation_noise = Noise::Estimated;
        let start = space().default_unit();
        let mut trials = Trials::default();
        let run = |c: &InterleaveConfig, trials: &mut Trials| {
            interleaved(
                c,
                start.clone(),
                &mut Noisy::sim(),
                &mut Noisy::real(),
                trials,
            )
            .unwrap()
        };
        let out = run(&c, &mut trials);
        let simulated = trials.simulated();
        let population = c.ga.population;
        assert_eq!(out.sim_trials, c.simulated_trials());
        assert_eq!(simulated.len(), c.simulated_trials());
        assert_eq!(
            c.simulated_trials(),
            (c.simulated_generations() + 1 + c.rounds) * population
        );
        let mut seeds: Vec<u64> = simulated.iter().map(|t| t.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), simulated.len(), "a seed per trial");
        // Before each real evaluation, its generation once more, in order.
        for round in 0..c.rounds {
            let g = (round + 1) * c.h;
            let trials: Vec<&&Trial> = simulated.iter().filter(|t| t.generation == g).collect();
            assert_eq!(trials.len(), 2 * population, "generation {g}");
            let (first, again) = trials.split_at(population);
            for (a, b) in first.iter().zip(again) {
                assert_eq!(a.x, b.x);
                assert_ne!(a.world_seed, b.world_seed);
            }
        }
        // The correction knew a simulated trial's noise: the run went
        // elsewhere than one that takes each F_S as exact.
        c.simulation_noise = Noise::Ignored;
        let exact = run(&c, &mut Trials::default());
        assert_ne!(exact.history, out.history);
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
    fn table_i_spends_any_budget_in_rounds_of_ten_with_as_many_generations() {
        // Two rounds of 20 after 40 generations each: four of 10 after 20.
        assert_eq!(table_i_rounds(2, 20, 40, false, 20), (4, 10, 20));
        assert_eq!(table_i_rounds(4, 10, 20, false, 20), (4, 10, 20));
        assert_eq!(table_i_rounds(1, 30, 9, false, 20), (3, 10, 3));
        // The first round before any generation: 3 rounds after 30
        // generations bred in 3 rounds of 10 after 15 in 1 of 15.
        assert_eq!(table_i_rounds(2, 20, 15, true, 20), (4, 10, 5));
        // What does not divide so runs as written: 9 real trials, 7
        // generations for 2 rounds (or 40 for 3 bred), a population
        // smaller than a round.
        assert_eq!(table_i_rounds(3, 3, 5, false, 20), (3, 3, 5));
        assert_eq!(table_i_rounds(1, 20, 7, false, 20), (1, 20, 7));
        assert_eq!(table_i_rounds(2, 20, 40, true, 20), (2, 20, 40));
        assert_eq!(table_i_rounds(2, 10, 5, false, 8), (2, 10, 5));

        let mut c = config(ModelKind::Sequential);
        c.ga.population = 20;
        (c.rounds, c.real_count, c.h) = (2, 20, 6);
        for real_first in [false, true] {
            c.real_first = real_first;
            let table_i = c.clone().table_i();
            assert_eq!((table_i.rounds, table_i.real_count), (4, 10));
            assert_eq!(table_i.real_budget(), c.real_budget());
            assert_eq!(table_i.simulated_generations(), c.simulated_generations());
        }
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
            // The GA (this config's search) has no centre to move.
            ("recentre", |c| c.recentre = Recentre::BestMeasured),
            // Nor a mean to measure.
            ("pick_mean", |c| c.pick_mean = true),
            // Nor a step to widen.
            ("restart_step", |c| c.restart_step = 0.05),
            ("restart_step", |c| {
                c.search = Search::Cmaes;
                c.restart_step = f64::INFINITY;
            }),
        ] {
            let mut c = config(ModelKind::Paper);
            change(&mut c);
            let error = c.validate().unwrap_err().to_string();
            assert!(error.contains(key), "{key}: {error}");
        }
    }

    /// `f` plus a noise of ±`amplitude` drawn from the trial's seed: a
    /// repeated gait measures differently, as on a robot (or, in a
    /// randomised simulation, on another robot of the class).
    struct Noisy {
        f: fn(&[f64]) -> f64,
        amplitude: f64,
    }

    impl Noisy {
        /// `f_r` on a robot whose trials differ by up to ±1.
        fn real() -> Self {
            Noisy {
                f: f_r,
                amplitude: 1.0,
            }
        }

        /// `f_s` in a simulation whose every trial is another robot, ±15.
        fn sim() -> Self {
            Noisy {
                f: f_s,
                amplitude: 15.0,
            }
        }
    }

    impl Evaluator for Noisy {
        fn label(&self) -> String {
            format!("noisy (±{})", self.amplitude)
        }

        fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
            Ok(batch
                .iter()
                .map(|c| {
                    let draw = (c.world_seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 11) as f64;
                    let noise = 2.0 * draw / (1u64 << 53) as f64 - 1.0;
                    Evaluation {
                        fitness: (self.f)(&space().to_values(c.x)) + self.amplitude * noise,
                        fell: false,
                        record: Default::default(),
                    }
                })
                .collect())
        }
    }

    #[test]
    fn real_trials_go_to_distinct_gaits_and_repeat_the_best_measured() {
        for rule in RepeatRule::values() {
            spread_and_repeated(rule);
        }
    }

    /// The gaits of `state` (each with its real trials) by mean, best
    /// first; among equal means, the one measured fewer times.
    fn ranked(state: &[(Vec<f64>, Vec<f64>)]) -> Vec<Vec<f64>> {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let mut order: Vec<&(Vec<f64>, Vec<f64>)> = state.iter().collect();
        order.sort_by(|a, b| {
            mean(&b.1)
                .total_cmp(&mean(&a.1))
                .then(a.1.len().cmp(&b.1.len()))
        });
        order.into_iter().map(|(x, _)| x.clone()).collect()
    }

    fn add_trial(state: &mut Vec<(Vec<f64>, Vec<f64>)>, p: &RealPoint) {
        match state.iter_mut().find(|(x, _)| *x == p.x) {
            Some((_, values)) => values.push(p.real),
            None => state.push((p.x.clone(), vec![p.real])),
        }
    }

    fn spread_and_repeated(rule: RepeatRule) {
        let mut c = config(ModelKind::Interpolating);
        c.distinct_radius = 0.05;
        c.repeats = 3;
        c.repeat_rule = rule;
        c.noise = Noise::Estimated;
        let mut sim = FnEvaluator::new("F_S", space(), f_s);
        let out = interleaved(
            &c,
            space().default_unit(),
            &mut sim,
            &mut Noisy::real(),
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(out.real_trials, c.real_budget());
        // Every gait measured before, with its measurements.
        let mut earlier: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        // Whether the two rules would have chosen another repeat somewhere
        // (else this run could not tell them apart).
        let mut rules_differ = false;
        let rounds = out.history.iter().filter(|r| !r.real.is_empty());
        for (round, record) in rounds.enumerate() {
            assert_eq!(record.real.len(), c.real_count, "round {round}");
            // The new gaits come first, then the repeats (none in the first
            // round, whose fill-up may pick copies of a gait).
            let seen = |i: usize| {
                let x = &record.real[i].x;
                earlier.iter().any(|(e, _)| e == x) || record.real[..i].iter().any(|p| p.x == *x)
            };
            let new_count = match round {
                0 => c.real_count,
                _ => (0..c.real_count).take_while(|&i| !seen(i)).count(),
            };
            let (new, repeated) = record.real.split_at(new_count);
            assert!((new_count..c.real_count).all(seen), "round {round}");
            if round == 0 {
                assert!(repeated.is_empty());
            } else {
                assert!(repeated.len() >= c.repeats, "round {round}");
                // The round's new gaits (one trial each) are candidates
                // too. A leader is chosen after every trial before it; a
                // ranking once, after the new gaits.
                let mut state = earlier.clone();
                for p in new {
                    add_trial(&mut state, p);
                }
                let ranking = ranked(&state);
                for (i, p) in repeated.iter().enumerate() {
                    let leader = ranked(&state)[0].clone();
                    let next_ranked = ranking[i % ranking.len()].clone();
                    rules_differ |= leader != next_ranked;
                    let expected = match rule {
                        RepeatRule::Leader => leader,
                        RepeatRule::Ranking => next_ranked,
                    };
                    assert_eq!(p.x, expected, "{rule:?}, round {round}, repeat {i}");
                    add_trial(&mut state, p);
                }
            }
            // Each new gait is apart from those before it, except for the
            // first round's fill-up (nothing to repeat yet) once the
            // population has no distinct gait left.
            let crowded: Vec<bool> = (0..new.len())
                .map(|i| {
                    let mut others = new[..i]
                        .iter()
                        .map(|p| &p.x)
                        .chain(earlier.iter().map(|e| &e.0));
                    others.any(|b| distance(&new[i].x, b) < c.distinct_radius)
                })
                .collect();
            let apart = crowded.iter().take_while(|&&c| !c).count();
            if round > 0 {
                assert_eq!(apart, new.len(), "round {round}");
            } else {
                assert!(apart >= 1 && crowded[apart..].iter().all(|&c| c));
            }
            for p in &record.real {
                add_trial(&mut earlier, p);
            }
        }
        assert!(rules_differ, "{rule:?}");
        // The repeats showed the noise (uniform ±1: sd 0.58).
        let sd = out.correction.noise_sd().expect("noise is estimated");
        assert!(sd > 0.1 && sd < 1.5, "{sd}");
    }

    #[test]
    fn a_new_gait_that_measured_best_is_the_first_repeated() {
        let mut model = ModelKind::Interpolating.build(0.2, Noise::Estimated);
        let (old, new) = (vec![0.2, 0.2], vec![0.8, 0.8]);
        model
            .absorb(&[old.clone(), old.clone()], &[5.0, 7.0], &[4.0, 4.0])
            .unwrap();
        let measured = |fitness| Evaluation {
            fitness,
            fell: false,
            record: Default::default(),
        };
        let pick = |x: &Vec<f64>| Pick {
            x: x.clone(),
            simulated: 3.0,
            corrected: 3.0,
        };
        // The new gait's one trial (6.5) beats the old gait's mean (6): it
        // goes first, then the old one, then round again.
        let repeats = pick_repeats(3, &[pick(&new)], &[measured(6.5)], model.as_ref());
        let order: Vec<&Vec<f64>> = repeats.iter().map(|p| &p.x).collect();
        assert_eq!(order, [&new, &old, &new]);
        assert_eq!(repeats[0].simulated, 3.0);
        // Measured below the old gait's mean, it waits its turn.
        let repeats = pick_repeats(1, &[pick(&new)], &[measured(5.5)], model.as_ref());
        assert_eq!(repeats[0].x, old);
        assert_eq!(repeats[0].simulated, 4.0);
    }

    #[test]
    fn the_result_is_a_gait_that_stood_on_the_robot() {
        // The simulation climbs towards x = 20; the robot falls (0) from
        // x = 1 on, as a fast gait on a top-heavy robot does. The gaits the
        // learner has not measured keep their simulated promise: it climbs
        // from the default (0) in mutation steps, measuring 2 of its 10
        // gaits a round.
        let f_s = |v: &[f64]| v[0];
        let f_r = |v: &[f64]| if v[0] < 1.0 { v[0] } else { 0.0 };
        let run = |best_from: BestFrom| {
            let mut c = InterleaveConfig {
                best_from,
                real_count: 2,
                distinct_radius: 0.02,
                ..config(ModelKind::Interpolating)
            };
            c.ga.initialisation = Initialisation::AroundDefaults;
            let mut sim = FnEvaluator::new("F_S", space(), f_s);
            let mut real = FnEvaluator::new("F_R", space(), f_r);
            let out = interleaved(
                &c,
                space().default_unit(),
                &mut sim,
                &mut real,
                &mut NoObserver,
            )
            .unwrap();
            let was_measured = out.correction.measured().points.contains(&out.returned.x);
            (was_measured, out)
        };
        let (was_measured, out) = run(BestFrom::Measured);
        let best = &out.returned;
        assert!(was_measured, "{best:?}");
        let value = space().to_values(&best.x)[0];
        assert!(value < 1.0 && f_r(&[value]) > 0.0, "{value}");
        // It is the measured gait with the best mean of its trials (the
        // noise ignored: its latest trial alone would be its F_C), and
        // that mean is what it is returned with.
        let mut trials: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        for p in out.history.iter().flat_map(|r| &r.real) {
            add_trial(&mut trials, p);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert_eq!(ranked(&trials)[0], best.x);
        let own = trials.iter().find(|(x, _)| *x == best.x).unwrap();
        // (Welford's running mean against a plain sum: equal to rounding.)
        assert!((best.fitness - mean(&own.1)).abs() < 1e-12, "{best:?}");
        // Table I's choice here is a gait of the population that the robot
        // never ran. (On this smooth toy it walks further than the measured
        // one, 0.61 against 0.20: whether the simulation's word is worth
        // more than a measurement is the stand-in robots' question, measured
        // in docs/experiments/best-from/.)
        let (was_measured, table_i) = run(BestFrom::Population);
        assert!(!was_measured, "{:?}", table_i.returned);
    }

    #[test]
    fn the_lower_bound_prefers_a_gait_measured_thrice_to_one_lucky_trial() {
        // Gait a walked 6, 14 and 10 where the simulation said 10; gait b
        // walked 11 once where it said 30. The noise from a's trials: sd 4.
        let (a, b) = (vec![0.2], vec![0.8]);
        let mut model = ModelKind::Interpolating.build(0.05, Noise::Estimated);
        let points = [a.clone(), a.clone(), a.clone(), b.clone()];
        model
            .absorb(&points, &[6.0, 14.0, 10.0, 11.0], &[10.0, 10.0, 10.0, 30.0])
            .unwrap();
        assert!((model.noise_sd().unwrap() - 4.0).abs() < 1e-12);
        // The smoothed mean leans on b's simulation...
        let smoothed = result(BestFrom::Measured, &[], &[], model.as_ref());
        assert_eq!(smoothed.x, b);
        assert!(smoothed.fitness > 11.0, "{smoothed:?}");
        // ...the bound does not: 10 - 4/√3 = 7.7 against 11 - 4 = 7. X* is
        // returned with its F_C, as under the other rules.
        let surest = result(BestFrom::LowerBound, &[], &[], model.as_ref());
        assert_eq!(surest.x, a);
        assert_eq!(surest.fitness, model.corrected(&a, 10.0));
        // Told the trials are exact, it is the best plain mean: b's 11.
        let mut exact = ModelKind::Interpolating.build(0.05, Noise::Ignored);
        exact
            .absorb(&points, &[6.0, 14.0, 10.0, 11.0], &[10.0, 10.0, 10.0, 30.0])
            .unwrap();
        assert_eq!(result(BestFrom::LowerBound, &[], &[], exact.as_ref()).x, b);
    }

    #[test]
    fn table_i_picks_the_best_by_corrected_fitness_copies_and_all() {
        // Radius 0 and no repeats: the round's best `real_count` by F_C.
        let c = config(ModelKind::Interpolating);
        let mut sim = FnEvaluator::new("F_S", space(), f_s);
        let mut real = FnEvaluator::new("F_R", space(), f_r);
        let out = interleaved(
            &c,
            space().default_unit(),
            &mut sim,
            &mut real,
            &mut NoObserver,
        )
        .unwrap();
        for record in out.history.iter().filter(|r| !r.real.is_empty()) {
            let corrected: Vec<f64> = record.real.iter().map(|p| p.corrected).collect();
            assert!(corrected.windows(2).all(|w| w[0] >= w[1]), "{corrected:?}");
        }
    }
}
