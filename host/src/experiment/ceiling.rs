//! The ceiling (`gaitlab experiment ceiling`): the best gait a long search
//! finds directly on the stand-in robot, judged by its mean over fresh
//! trials. Every learner is compared with it: a learner that reaches 60 % of
//! the ceiling with 40 real trials has done well; one that beats the
//! default by 3x on a robot whose ceiling is 30x has not.
//!
//! The search spends `trials` real trials with one of two optimisers, both
//! started at the defaults or at a gait given ([`CeilingConfig::start`],
//! `--from FILE`: a ceiling is only as high as the hill it climbs, and a
//! learner that walks farther than the ceiling has found a higher one):
//! - [`Optimiser::Cmaes`] (the default): CMA-ES ([`crate::cma`]) in the unit
//!   cube, samples folded into it at the bounds, ranked with fallen trials
//!   last (those that stood longer first);
//! - [`Optimiser::Ga`]: the paper's GA with every trial real (the real-only
//!   baseline's operators), a weaker optimiser kept for comparison.
//!
//! CMA-ES runs one search per initial step in [`CeilingConfig::sigmas`]
//! (by default two, 0.05 and 0.1 of each range), each with samples and
//! trial seeds of its own: how far one search climbs on a chaotic robot is
//! much its luck (heavy-battery's searches at step 0.05 with seeds 0, 1 and
//! 2 ended at 6717, 3652 and 4377 mm; two at step 0.1 on slippery-floor at
//! 5352 and at a best finalist of 2618, docs/experiments/ceiling-searches).
//! The ceiling is the best of them, as a ceiling should be.
//!
//! A search's best single measurement on a noisy robot is the top of many
//! draws of noise, so the searches end by judging means: the best
//! `finalists` distinct gaits measured during each search (and, for CMA-ES,
//! its final mean, the strategy's own estimate of the optimum) and the
//! start itself (so that no gait is chosen that measured worse than where
//! the searches began) are measured `finalist_trials` more times each, the
//! best `contenders` of them by their mean less one standard error (the
//! learner's rule for `best.toml`, so that a gait that falls in one trial
//! of eight is not the ceiling for its seven lucky ones) `contender_trials`
//! more, the one best by the same rule over all its trials is chosen, and
//! that gait is measured on `final_trials` fresh trials, which are the
//! ceiling reported (mean ± sd, falls, coefficient of variation).
//!
//! The second round is there because a stand-in robot's gait may be
//! bimodal: it walks far in most trials and stays put, standing, in the
//! others, as its trial noise decides. Of a dozen finalists, the one whose
//! 8 trials missed its bad mode wins them. On waxed-floor, climbing from a
//! learner's gait, a finalist measured 6447.5 ± 310.3 mm on 8 trials and
//! 5330.4 ± 2586.8 mm (coefficient of variation 0.49) on the 20 fresh
//! trials after it was chosen (one round, 8 trials each). A gait that stays
//! put one trial in five shows no bad trial in 8 about one time in six
//! (0.8⁸), in 20 about one time in a hundred (0.8²⁰).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fuzzy_nostd::Behaviour;
use serde::Serialize;

use super::fidelity::Trials;
use super::plot::{self, Figure, Line, Marker, Panel, Series, Style};
use super::write_text;
use crate::HostError;
use crate::cma::{CmaEs, fold_into_unit};
use crate::evaluator::{Candidate, Evaluation, Evaluator};
use crate::interleave::{Batch, Observer, Role, evaluate_population, real_only, refs};
use crate::run::{RunConfig, param_file};
use crate::search::best_first;
use crate::seed::{Stream, generation_rng, trial_seed};
use crate::space::SearchSpace;

/// Fresh trials take generation numbers far above the search's own:
/// finalist `k` the number `FRESH + k`, the chosen gait `FRESH + FINAL`.
const FRESH: u64 = u64::MAX - 16;
const FINAL: u64 = 15;
/// The most finalists of all searches together, final means and the start
/// included: each has a generation number of its own below `FINAL`.
const MAX_FINALISTS: usize = FINAL as usize - 1;

/// The optimiser of the ceiling's search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Optimiser {
    /// CMA-ES from the start.
    Cmaes,
    /// The paper's GA from the start, every trial real.
    Ga,
}

impl Optimiser {
    /// Every optimiser, for help texts.
    pub const ALL: [Optimiser; 2] = [Optimiser::Cmaes, Optimiser::Ga];

    /// The name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Optimiser::Cmaes => "cmaes",
            Optimiser::Ga => "ga",
        }
    }

    /// The optimiser called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == name)
    }

    fn title(self) -> &'static str {
        match self {
            Optimiser::Cmaes => "CMA-ES",
            Optimiser::Ga => "GA",
        }
    }
}

/// A gait the searches start from, other than the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// Where it came from, for the table (a file's path).
    pub name: String,
    /// The gait, in the unit cube.
    pub x: Vec<f64>,
}

/// How the ceiling is searched.
#[derive(Debug, Clone, PartialEq)]
pub struct CeilingConfig {
    /// The run seed, and the GA's operators (as `gaitlab learn` reads them).
    pub learner: RunConfig,
    /// The optimiser.
    pub optimiser: Optimiser,
    /// The gait every search starts from (`None`: the behaviour's defaults).
    pub start: Option<Start>,
    /// Real trials the search spends (generations of `population`).
    pub trials: usize,
    /// Individuals per generation.
    pub population: usize,
    /// CMA-ES's initial step sizes, in the unit cube (a parameter's whole
    /// range is 1): one search of `trials` each (the GA runs one search).
    pub sigmas: Vec<f64>,
    /// Distinct gaits re-measured at the end of the search.
    pub finalists: usize,
    /// Fresh trials per finalist.
    pub finalist_trials: usize,
    /// Finalists, the best by their mean less one standard error, measured
    /// again before the choice.
    pub contenders: usize,
    /// Fresh trials more per contender.
    pub contender_trials: usize,
    /// Fresh trials of the chosen gait: the reported ceiling.
    pub final_trials: usize,
}

impl CeilingConfig {
    /// Real trials of the search by default.
    pub const DEFAULT_TRIALS: usize = 2000;
    /// CMA-ES's initial steps by default (see [`CeilingConfig::new`]).
    pub const DEFAULT_SIGMAS: [f64; 2] = [0.05, 0.1];

    /// The defaults: CMA-ES, two searches of 2000 trials in generations of
    /// 20 (Hansen's default for 19 parameters is 12; more samples average
    /// the trial noise), from initial steps of 0.05 and 0.1 of each range,
    /// the best 5 of each, each final mean and the start measured 8 more
    /// times, the best 3 of them 12 times more, the chosen one 20 times.
    ///
    /// The steps: a stand-in robot's gaits that stand are a narrow region
    /// around the default (of 800 gaits drawn within 15 % of each range of
    /// it, 50 did not fall in the learning simulation). On worn-servos,
    /// 2000 trials from the default reached 1371 ± 27 mm at sigma 0.2 (58 %
    /// of the search's trials fell and its mean ended among falls),
    /// 3172 ± 893 mm at 0.08 (47 % fell) and 4631 ± 472 mm at 0.05 (40 %).
    /// A search's luck weighs as much as its step (the module's doc), so a
    /// second search pays either way; at 0.1 it ranges wider.
    pub fn new(learner: RunConfig) -> Self {
        CeilingConfig {
            learner,
            optimiser: Optimiser::Cmaes,
            start: None,
            trials: Self::DEFAULT_TRIALS,
            population: 20,
            sigmas: Self::DEFAULT_SIGMAS.to_vec(),
            finalists: 5,
            finalist_trials: 8,
            contenders: 3,
            contender_trials: 12,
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
        if self.sigmas.is_empty() {
            return bad("sigma", "needs at least one step size".to_owned());
        }
        if let Some(s) = self
            .sigmas
            .iter()
            .find(|s| !(s.is_finite() && **s > 0.0 && **s <= 1.0))
        {
            return bad("sigma", format!("must be in (0, 1], found {s}"));
        }
        if self.finalists == 0 || self.finalist_trials == 0 {
            return bad(
                "finalists",
                "finalists and their trials must be at least 1".to_owned(),
            );
        }
        if self.contenders == 0 {
            return bad("contenders", "must be at least 1, found 0".to_owned());
        }
        // Each search's finalists, and the start.
        let per_search = self.finalists_per_search();
        if per_search + 1 > MAX_FINALISTS {
            return bad(
                "finalists",
                format!(
                    "must be at most {}, found {}",
                    MAX_FINALISTS - 1 - (per_search - self.finalists),
                    self.finalists
                ),
            );
        }
        if self.searches() * per_search + 1 > MAX_FINALISTS {
            return bad(
                "sigma",
                format!(
                    "{} steps, {} searches of {per_search} finalists each and the start, are \
                     more than the {MAX_FINALISTS} finalists a ceiling measures: give at most \
                     {} steps",
                    self.searches(),
                    self.searches(),
                    (MAX_FINALISTS - 1) / per_search
                ),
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

    /// Real trials the whole experiment spends (at most: a finalist that is
    /// also the final mean is measured once).
    pub fn real_trials(&self) -> usize {
        self.searches()
            * (self.generations() * self.population
                + self.finalists_per_search() * self.finalist_trials)
            + self.finalist_trials
            + self.contenders * self.contender_trials
            + self.final_trials
    }

    /// The gait the searches start from, in the unit cube, and its name.
    pub fn start<'a>(&'a self, space: &SearchSpace) -> (Vec<f64>, &'a str) {
        match &self.start {
            Some(start) => (start.x.clone(), start.name.as_str()),
            None => (space.default_unit(), "the defaults"),
        }
    }

    /// The finalists each search hands to the fresh trials: its best
    /// distinct gaits, and CMA-ES's final mean.
    fn finalists_per_search(&self) -> usize {
        self.finalists + usize::from(self.optimiser == Optimiser::Cmaes)
    }

    /// Generations of one search.
    fn generations(&self) -> usize {
        self.trials / self.population
    }

    /// The searches run: one per step for CMA-ES, one for the GA.
    fn searches(&self) -> usize {
        match self.optimiser {
            Optimiser::Cmaes => self.sigmas.len(),
            Optimiser::Ga => 1,
        }
    }
}

/// Where a finalist came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Origin {
    /// One of the best gaits search `k` measured (an index into
    /// [`Ceiling::searches`]).
    Measured(usize),
    /// CMA-ES's final mean of search `k`.
    Centre(usize),
    /// The gait the searches started from.
    Start,
}

/// One finalist: where it came from and what it measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Finalist {
    /// The point in the unit cube.
    pub x: Vec<f64>,
    /// Its best single trial in the search (NaN for a final mean or the
    /// start, which the search never measured).
    pub best_single: f64,
    /// Its fresh trials' fitness (empty until measured).
    pub fresh: Vec<f64>,
    /// Where it came from.
    pub origin: Origin,
}

impl Finalist {
    /// Mean and sample standard deviation of its fresh trials.
    pub fn fresh_mean_sd(&self) -> (f64, f64) {
        super::mean_sd(&self.fresh)
    }

    /// What it is chosen by: the mean of its fresh trials less one standard
    /// error (NaN before they are measured).
    pub fn lower_bound(&self) -> f64 {
        let (mean, sd) = self.fresh_mean_sd();
        mean - sd / (self.fresh.len() as f64).sqrt()
    }
}

/// One generation of the search, for judging how it went (did the step
/// size shrink, did the falls stop).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Generation {
    /// Its trials that fell.
    pub falls: usize,
    /// Its best fitness among the trials that stood (NaN if all fell).
    pub best: f64,
    /// Its median fitness over every trial (falls score 0).
    pub median: f64,
    /// CMA-ES's step size after the generation (the GA has none).
    pub sigma: Option<f64>,
}

/// One search of the ceiling, generation by generation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchRun {
    /// CMA-ES's initial step (the GA has none).
    pub sigma: Option<f64>,
    /// Its trials that fell.
    pub falls: usize,
    /// Its generations.
    pub generations: Vec<Generation>,
}

impl SearchRun {
    /// Where the search started, for legends: `from step 0.05` (`None` for
    /// the GA).
    fn start(&self) -> Option<String> {
        self.sigma.map(|s| format!("from step {s}"))
    }
}

/// The ceiling found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ceiling {
    /// The robot's label.
    pub real: String,
    /// The optimiser that searched.
    pub optimiser: Optimiser,
    /// Where the searches started: `the defaults`, or a file's path.
    pub start: String,
    /// Trials spent by the searches themselves.
    pub search_trials: usize,
    /// The searches' trials that fell.
    pub search_falls: usize,
    /// Each search (one per CMA-ES step).
    pub searches: Vec<SearchRun>,
    /// The finalists, in the order they were measured.
    pub finalists: Vec<Finalist>,
    /// The chosen gait (in the unit cube).
    pub chosen: Vec<f64>,
    /// The chosen gait on its final fresh trials.
    pub result: Trials,
}

impl Ceiling {
    /// The chosen gait's best single trial in the search (NaN when it is a
    /// search's final mean or the start, which the search never measured).
    pub fn chosen_best_single(&self) -> f64 {
        (self.finalists.iter())
            .find(|f| f.x == self.chosen)
            .map_or(f64::NAN, |f| f.best_single)
    }

    /// The table, as Markdown.
    pub fn table(&self, unit: &str) -> String {
        let (mean, sd) = self.result.mean_sd();
        let mut t = String::new();
        let steps: Vec<String> = (self.searches.iter())
            .filter_map(|s| s.sigma)
            .map(|s| s.to_string())
            .collect();
        let several = self.searches.len() > 1;
        let _ = writeln!(
            t,
            "robot `{}`; {} {} of {} real trials{} ({} fell) from {}{}, then {} gaits \
             re-measured\n",
            self.real,
            self.optimiser.title(),
            if several { "searches" } else { "search" },
            self.search_trials,
            if several { " in all" } else { "" },
            self.search_falls,
            self.start,
            match steps.len() {
                0 => String::new(),
                1 => format!(" at initial step {}", steps[0]),
                _ => format!(" at initial steps {}", steps.join(" and ")),
            },
            self.finalists.len()
        );
        let _ = writeln!(t, "| measure | value |\n|---|---:|");
        let _ = writeln!(
            t,
            "| ceiling: mean ± sd of {} fresh trials [{unit}] | {mean:.1} ± {sd:.1} |",
            self.result.fitness.len()
        );
        let _ = writeln!(t, "| falls in those trials | {} |", self.result.falls);
        let cv = self.result.cv();
        let _ = writeln!(t, "| coefficient of variation | {} |", number(cv, 2));
        let _ = writeln!(
            t,
            "| its best single trial during the search [{unit}] | {} |",
            number(self.chosen_best_single(), 1)
        );
        for (k, f) in self.finalists.iter().enumerate() {
            let from = |search: usize| match self.searches.get(search).and_then(|s| s.sigma) {
                Some(step) if self.searches.len() > 1 => format!(" (step {step})"),
                _ => String::new(),
            };
            let what = match f.origin {
                Origin::Measured(search) => format!("finalist {}{}", k + 1, from(search)),
                Origin::Centre(search) => format!("the search's final mean{}", from(search)),
                Origin::Start => format!("the start, {}", self.start),
            };
            let (mean, sd) = f.fresh_mean_sd();
            let _ = writeln!(
                t,
                "| {what}: best single trial / mean ± sd of {} fresh trials (less one standard error) [{unit}] | {} / {mean:.1} ± {sd:.1} ({:.1}) |",
                f.fresh.len(),
                number(f.best_single, 1),
                f.lower_bound()
            );
        }
        t
    }
}

impl Ceiling {
    /// The search, generation by generation: best and median fitness, the
    /// falls, and CMA-ES's step size.
    pub fn figure(&self, unit: &str) -> Figure {
        // Each search a line style; the names say which when there are more.
        let lines = [Line::Solid, Line::Dashed, Line::Dotted];
        let all = |name: &str, colour, value: &dyn Fn(&Generation) -> Option<f64>| {
            (self.searches.iter().enumerate())
                .map(|(k, search)| Series {
                    name: match search.start() {
                        Some(from) if self.searches.len() > 1 => format!("{name}, {from}"),
                        _ => name.to_owned(),
                    },
                    points: (search.generations.iter().enumerate())
                        .filter_map(|(g, generation)| Some((g as f64, value(generation)?)))
                        .collect(),
                    style: Style::new(colour, lines[k % lines.len()], Marker::None, 2),
                })
                .collect::<Vec<_>>()
        };
        let mut fitness = all("best that stood", plot::BLUE, &|g| Some(g.best));
        fitness.extend(all("median (falls score 0)", plot::VERMILION, &|g| {
            Some(g.median)
        }));
        let mut panels = vec![
            Panel {
                y_label: format!("fitness [{unit}]"),
                series: fitness,
            },
            Panel {
                y_label: "falls [trials]".to_owned(),
                series: all("falls", plot::BLACK, &|g| Some(g.falls as f64)),
            },
        ];
        if self.searches.iter().any(|s| s.sigma.is_some()) {
            panels.push(Panel {
                y_label: "step size [fraction of range]".to_owned(),
                series: all("CMA-ES sigma", plot::GREEN, &|g| g.sigma),
            });
        }
        let (mean, sd) = self.result.mean_sd();
        Figure {
            title: format!(
                "Ceiling {} on {} ({})",
                if self.searches.len() > 1 {
                    "searches"
                } else {
                    "search"
                },
                self.real,
                self.optimiser.title()
            ),
            caption: format!(
                "ceiling {mean:.1} ± {sd:.1} {unit} over {} fresh trials; {} of {} search trials fell",
                self.result.fitness.len(),
                self.search_falls,
                self.search_trials
            ),
            x_label: "generation".to_owned(),
            panels,
            size: (1000, 900),
        }
    }

    /// The generations of every search as CSV, each row with its search's
    /// initial step (empty for the GA).
    pub fn generations_csv(&self) -> String {
        let optional = |v: Option<f64>| v.map_or(String::new(), |s| s.to_string());
        let mut csv = String::from("initial_sigma,generation,falls,best,median,sigma\n");
        for search in &self.searches {
            for (g, r) in search.generations.iter().enumerate() {
                let _ = writeln!(
                    csv,
                    "{},{g},{},{},{},{}",
                    optional(search.sigma),
                    r.falls,
                    r.best,
                    r.median,
                    optional(r.sigma)
                );
            }
        }
        csv
    }
}

fn number(value: f64, decimals: usize) -> String {
    if value.is_finite() {
        format!("{value:.decimals$}")
    } else {
        "-".into()
    }
}

/// Runs the searches on `real`.
pub fn search(
    config: &CeilingConfig,
    space: &SearchSpace,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Ceiling, HostError> {
    config.validate()?;
    let (start, start_name) = config.start(space);
    if start.len() != space.len() || !start.iter().all(|x| (0.0..=1.0).contains(x)) {
        return Err(HostError::InvalidConfig {
            key: "from",
            message: format!(
                "{start_name} is not a gait of this search space ({} parameters in the unit cube)",
                space.len()
            ),
        });
    }
    let seed = config.learner.seed;
    let mut searches = Vec::new();
    let mut finalists: Vec<Finalist> = Vec::new();
    let mut search_trials = 0;
    for k in 0..config.searches() {
        let Searched {
            measured,
            centre,
            sigmas,
        } = match config.optimiser {
            Optimiser::Cmaes => cma_search(config, k, &start, real, observer)?,
            Optimiser::Ga => Searched {
                measured: ga_search(config, space, &start, real, observer)?,
                centre: None,
                sigmas: Vec::new(),
            },
        };
        search_trials += measured.len();
        finalists.extend(finalists_of(&measured, centre, config.finalists, k, &start));
        searches.push(SearchRun {
            sigma: (config.optimiser == Optimiser::Cmaes).then(|| config.sigmas[k]),
            falls: measured.iter().filter(|(_, e)| e.fell).count(),
            generations: measured
                .chunks(config.population)
                .enumerate()
                .map(|(g, trials)| summarise(trials, sigmas.get(g).copied()))
                .collect(),
        });
    }
    // Last, so that the finalists of a search from the defaults keep the
    // trial seeds they had before the start was one.
    finalists.push(Finalist {
        x: start,
        best_single: f64::NAN,
        fresh: Vec::new(),
        origin: Origin::Start,
    });

    // Fresh trials `trials` of `x` in generation `FRESH + which`: finalist
    // `k`'s are numbers 0, 1, ... of `FRESH + k` (a contender's second
    // round goes on counting), the chosen gait's of `FRESH + FINAL`.
    let mut fresh = |x: &[f64], which: u64, trials: std::ops::Range<u64>| {
        let batch: Vec<Candidate<'_>> = trials
            .map(|i| Candidate::new(x, trial_seed(seed, Stream::Real, FRESH + which, i)))
            .collect();
        real.evaluate(&batch)
    };
    let chosen = race(&mut finalists, config, |finalist, k, count| {
        let first = finalist.fresh.len() as u64;
        let trials = fresh(&finalist.x, k as u64, first..first + count as u64)?;
        finalist.fresh.extend(trials.iter().map(|e| e.fitness));
        Ok(())
    })?;
    let chosen = &finalists[chosen];
    let trials = fresh(&chosen.x, FINAL, 0..config.final_trials as u64)?;
    Ok(Ceiling {
        real: real.label(),
        optimiser: config.optimiser,
        start: start_name.to_owned(),
        search_trials,
        search_falls: searches.iter().map(|s| s.falls).sum(),
        searches,
        result: Trials::of(&trials),
        chosen: chosen.x.clone(),
        finalists,
    })
}

/// Measures every finalist `config.finalist_trials` times and the best
/// `config.contenders` of them `config.contender_trials` times more, with
/// `measure(finalist, k, count)`; returns the index of the one whose mean
/// less one standard error is then highest.
fn race(
    finalists: &mut [Finalist],
    config: &CeilingConfig,
    mut measure: impl FnMut(&mut Finalist, usize, usize) -> Result<(), HostError>,
) -> Result<usize, HostError> {
    for (k, finalist) in finalists.iter_mut().enumerate() {
        measure(finalist, k, config.finalist_trials)?;
    }
    let rank_by_bound = |finalists: &[Finalist], order: &mut Vec<usize>| {
        order.sort_by(|a, b| (finalists[*b].lower_bound()).total_cmp(&finalists[*a].lower_bound()))
    };
    let mut order: Vec<usize> = (0..finalists.len()).collect();
    rank_by_bound(finalists, &mut order);
    order.truncate(config.contenders);
    for &k in &order {
        measure(&mut finalists[k], k, config.contender_trials)?;
    }
    rank_by_bound(finalists, &mut order);
    Ok(order[0])
}

/// A search's finalists: its best `count` distinct gaits that stood, by
/// their best single trial, and its final mean (`centre`) unless it is one
/// of them; never the start, which is a finalist of its own.
fn finalists_of(
    measured: &Measured,
    centre: Option<Vec<f64>>,
    count: usize,
    search: usize,
    start: &[f64],
) -> Vec<Finalist> {
    let mut candidates: Vec<(Vec<f64>, f64)> = Vec::new();
    for (x, e) in measured.iter().filter(|(x, e)| !e.fell && x != start) {
        match candidates.iter_mut().find(|(c, _)| c == x) {
            Some(entry) => entry.1 = entry.1.max(e.fitness),
            None => candidates.push((x.clone(), e.fitness)),
        }
    }
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1));
    candidates.truncate(count);
    let mut finalists: Vec<Finalist> = candidates
        .into_iter()
        .map(|(x, best_single)| Finalist {
            x,
            best_single,
            fresh: Vec::new(),
            origin: Origin::Measured(search),
        })
        .collect();
    if let Some(x) = centre.filter(|x| x != start && !finalists.iter().any(|f| f.x == *x)) {
        finalists.push(Finalist {
            x,
            best_single: f64::NAN,
            fresh: Vec::new(),
            origin: Origin::Centre(search),
        });
    }
    finalists
}

/// Every trial of the search, with its point.
type Measured = Vec<(Vec<f64>, Evaluation)>;

/// What a search leaves behind.
struct Searched {
    /// Every trial, in generation order.
    measured: Measured,
    /// CMA-ES's final mean (in the unit cube).
    centre: Option<Vec<f64>>,
    /// CMA-ES's step size after each generation.
    sigmas: Vec<f64>,
}

/// The paper's GA, every trial real, from `start`.
fn ga_search(
    config: &CeilingConfig,
    space: &SearchSpace,
    start: &[f64],
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Measured, HostError> {
    let mut learner = config.learner.interleave_config(space)?;
    learner.ga.population = config.population;
    learner.real_count = config.population;
    learner.rounds = config.generations();
    let outcome = real_only(&learner, start.to_vec(), real, observer)?;
    Ok(outcome
        .history
        .iter()
        .flat_map(|r| &r.real)
        .map(|p| {
            let evaluation = Evaluation {
                fitness: p.real,
                fell: p.fell,
                record: Default::default(),
            };
            (p.x.clone(), evaluation)
        })
        .collect())
}

/// One generation's figures.
fn summarise(trials: &[(Vec<f64>, Evaluation)], sigma: Option<f64>) -> Generation {
    let mut fitness: Vec<f64> = trials.iter().map(|(_, e)| e.fitness).collect();
    fitness.sort_by(f64::total_cmp);
    let stood = trials.iter().filter(|(_, e)| !e.fell);
    Generation {
        falls: trials.len() - stood.clone().count(),
        best: stood.map(|(_, e)| e.fitness).fold(f64::NAN, f64::max),
        median: fitness.get(fitness.len() / 2).copied().unwrap_or(f64::NAN),
        sigma,
    }
}

/// CMA-ES from `start` with step `config.sigmas[k]`; also returns its
/// final mean and its step size after each generation. Search `k` numbers
/// its generations from `k` times a search's (its samples and trial seeds
/// are its own; the first search is the single search of before).
fn cma_search(
    config: &CeilingConfig,
    k: usize,
    start: &[f64],
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<Searched, HostError> {
    let seed = config.learner.seed;
    let mut cma = CmaEs::new(start.to_vec(), config.sigmas[k], config.population)?;
    let mut measured = Vec::with_capacity(config.trials);
    let mut sigmas = Vec::with_capacity(config.generations());
    let first = k * config.generations();
    for generation in first..first + config.generations() {
        let points: Vec<Vec<f64>> = cma
            .ask(&mut generation_rng(seed, generation as u64))
            .iter()
            .map(|x| fold_into_unit(x))
            .collect();
        let batch = Batch {
            role: Role::Real,
            run_seed: seed,
            iteration: generation,
            generation,
            seed_index: generation as u64,
            common: false,
        };
        let evaluations = evaluate_population(real, observer, batch, &refs(&points))?;
        cma.tell(&ranking(&evaluations))?;
        sigmas.push(cma.sigma());
        measured.extend(points.into_iter().zip(evaluations));
    }
    Ok(Searched {
        measured,
        centre: Some(fold_into_unit(&cma.mean())),
        sigmas,
    })
}

/// The indices of `evaluations`, best first ([`best_first`]).
fn ranking(evaluations: &[Evaluation]) -> Vec<usize> {
    best_first(evaluations.len(), |i| {
        let e = &evaluations[i];
        (e.fitness, e.fell, e.record.fell_at_s)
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
         The chosen gait is `ceiling.toml`; each search generation by generation is in \
         `search.png` (data: `search.csv`). See host/src/experiment/ceiling.rs for \
         how the search and the re-measurement work.\n"
    );
    let mut written = vec![
        write_text(dir, "table.md", &table)?,
        write_text(dir, "ceiling.json", &json)?,
        write_text(dir, "ceiling.toml", &gait)?,
        write_text(dir, "search.csv", ceiling.generations_csv())?,
        write_text(dir, "README.md", &readme)?,
    ];
    written.extend(plot::write(
        &ceiling.figure(behaviour.fitness_unit()),
        dir,
        "search",
    )?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::FnEvaluator;
    use crate::interleave::NoObserver;
    use fuzzy_nostd::Behaviour;

    /// A bowl in the unit cube with its top (100) at 0.7 in every
    /// coordinate, counting its trials.
    fn bowl(space: &SearchSpace, count: std::rc::Rc<std::cell::Cell<usize>>) -> impl Evaluator {
        let s = space.clone();
        FnEvaluator::new("fn:real", space.clone(), move |v: &[f64]| {
            count.set(count.get() + 1);
            100.0 - s.to_unit(v).iter().map(|x| (x - 0.7).powi(2)).sum::<f64>() * 10.0
        })
    }

    #[test]
    fn both_optimisers_climb_a_bowl_and_report_fresh_trials() {
        let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let default: f64 = 100.0
            - space
                .default_unit()
                .iter()
                .map(|x| (x - 0.7).powi(2))
                .sum::<f64>()
                * 10.0;
        let mut found = Vec::new();
        for optimiser in Optimiser::ALL {
            let count = std::rc::Rc::new(std::cell::Cell::new(0));
            let mut real = bowl(&space, count.clone());
            let mut config = CeilingConfig::new(RunConfig::default());
            config.optimiser = optimiser;
            config.trials = 400;
            config.population = 10;
            config.final_trials = 3;
            let ceiling = search(&config, &space, &mut real, &mut NoObserver).unwrap();
            assert_eq!(ceiling.result.fitness.len(), 3);
            assert_eq!(count.get(), config.real_trials(), "{optimiser:?}");
            // CMA-ES searches from each of its two steps, the GA once;
            // each search brings its 5 finalists and (CMA-ES) its mean,
            // and the start (the defaults) is measured last.
            let cmaes = optimiser == Optimiser::Cmaes;
            let searches = if cmaes { 2 } else { 1 };
            assert_eq!(ceiling.searches.len(), searches);
            assert_eq!(ceiling.search_trials, 400 * searches);
            let centres = (ceiling.finalists.iter())
                .filter(|f| matches!(f.origin, Origin::Centre(_)))
                .count();
            assert_eq!(centres, usize::from(cmaes) * searches);
            assert_eq!(ceiling.finalists.len(), searches * 5 + centres + 1);
            let start = ceiling.finalists.last().unwrap();
            assert_eq!(start.origin, Origin::Start);
            assert_eq!(start.x, space.default_unit());
            assert_eq!(start.fresh, vec![default; config.finalist_trials]);
            assert_eq!(ceiling.start, "the defaults");
            for (k, search) in ceiling.searches.iter().enumerate() {
                let from = (ceiling.finalists.iter())
                    .filter(
                        |f| matches!(f.origin, Origin::Measured(s) | Origin::Centre(s) if s == k),
                    )
                    .count();
                assert_eq!(from, 5 + usize::from(cmaes), "search {k}");
                assert_eq!(search.sigma, cmaes.then(|| config.sigmas[k]));
                assert_eq!(search.generations.len(), 40);
            }
            // The chosen gait is the finalist with the best fresh mean less
            // one standard error, whichever search found it; the best 3
            // were measured 12 times more.
            let best = ceiling
                .finalists
                .iter()
                .max_by(|a, b| a.lower_bound().total_cmp(&b.lower_bound()))
                .unwrap();
            let trials = |n: usize| {
                ceiling
                    .finalists
                    .iter()
                    .filter(|f| f.fresh.len() == n)
                    .count()
            };
            assert_eq!(trials(8 + 12), 3);
            assert_eq!(trials(8), ceiling.finalists.len() - 3);
            assert_eq!(best.fresh.len(), 20);
            assert_eq!(ceiling.chosen, best.x);
            let (mean, _) = ceiling.result.mean_sd();
            assert!(
                mean > default,
                "{optimiser:?} improves: {mean} vs {default}"
            );
            let table = ceiling.table("mm");
            assert!(
                table.contains("ceiling: mean ± sd of 3 fresh trials"),
                "{table}"
            );
            assert!(table.contains(optimiser.title()), "{table}");
            let single = ceiling.chosen_best_single();
            assert_eq!(
                single.is_nan(),
                best.origin != Origin::Measured(0) && best.origin != Origin::Measured(1),
                "only a final mean or the start has none"
            );
            // What `experiment walk --ceiling` reads back from its folder.
            let dir = std::env::temp_dir().join(format!(
                "gaitlab-ceiling-{}-{optimiser:?}",
                std::process::id()
            ));
            std::fs::create_dir_all(&dir).unwrap();
            write(&ceiling, Behaviour::Walk, &dir, "test").unwrap();
            let reference = crate::experiment::robot::CeilingReference::read(
                &dir.join("ceiling.json"),
                Behaviour::Walk,
                "fn:real",
            )
            .unwrap();
            assert_eq!(reference.fresh, ceiling.result.fitness);
            assert_eq!(reference.falls, ceiling.result.falls);
            std::fs::remove_dir_all(&dir).unwrap();
            let figure = ceiling.figure("mm");
            assert_eq!(
                figure.panels.len(),
                2 + usize::from(cmaes),
                "sigma only for CMA-ES"
            );
            assert_eq!(figure.panels[1].series.len(), searches, "a line each");
            plot::render(&figure, "search.png").unwrap();
            assert_eq!(ceiling.generations_csv().lines().count(), 1 + 40 * searches);
            found.push(mean);
        }
        // 19 dimensions, 400 trials: CMA-ES closes 96 % of the gap from the
        // default to the top, the GA 44 %.
        let closed = |mean: f64| (mean - default) / (100.0 - default);
        assert!(closed(found[0]) > 0.9, "CMA-ES reached {}", found[0]);
        assert!(
            found[0] > found[1],
            "CMA-ES {} vs GA {}",
            found[0],
            found[1]
        );
    }

    #[test]
    fn a_search_from_a_given_gait_climbs_from_it_and_cannot_end_below_it() {
        let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let mut config = CeilingConfig::new(RunConfig::default());
        config.trials = 40;
        config.population = 10;
        config.final_trials = 3;
        // Started at the bowl's top, nothing the searches find is as high:
        // the start itself is the ceiling, and the table says where it was.
        let top = vec![0.7; space.len()];
        config.start = Some(Start {
            name: "top.toml".to_owned(),
            x: top.clone(),
        });
        for optimiser in Optimiser::ALL {
            config.optimiser = optimiser;
            let count = std::rc::Rc::new(std::cell::Cell::new(0));
            let ceiling =
                search(&config, &space, &mut bowl(&space, count), &mut NoObserver).unwrap();
            assert_eq!(ceiling.chosen, top, "{optimiser:?}");
            let (mean, _) = ceiling.result.mean_sd();
            assert!((mean - 100.0).abs() < 1e-9, "{optimiser:?}: {mean}");
            let start = ceiling.finalists.last().unwrap();
            assert_eq!(start.origin, Origin::Start);
            let table = ceiling.table("mm");
            assert!(table.contains("from top.toml"), "{table}");
            assert!(table.contains("| the start, top.toml:"), "{table}");
        }
        // A start from another space, or outside the cube, is refused by
        // name before any trial.
        for bad in [vec![0.5; 3], vec![1.5; space.len()]] {
            config.start = Some(Start {
                name: "bad.toml".to_owned(),
                x: bad,
            });
            let count = std::rc::Rc::new(std::cell::Cell::new(0));
            let err = search(
                &config,
                &space,
                &mut bowl(&space, count.clone()),
                &mut NoObserver,
            )
            .unwrap_err()
            .to_string();
            assert!(err.contains("`from`") && err.contains("bad.toml"), "{err}");
            assert_eq!(count.get(), 0);
        }
    }

    #[test]
    fn a_second_round_unmasks_a_gait_whose_first_trials_were_lucky() {
        // Finalist 0 walks 120 but stays put (0) on its 10th, 15th and 20th
        // trials; finalist 1 walks 100 every time, finalist 2 90 and 3 80.
        let walk = |k: usize, i: usize| match k {
            0 if i % 5 == 4 && i > 8 => 0.0,
            0 => 120.0,
            _ => 110.0 - 10.0 * k as f64,
        };
        let raced = |config: &CeilingConfig| {
            let mut finalists: Vec<Finalist> = (0..4)
                .map(|k| Finalist {
                    x: vec![k as f64],
                    best_single: f64::NAN,
                    fresh: Vec::new(),
                    origin: Origin::Measured(0),
                })
                .collect();
            let chosen = race(&mut finalists, config, |f, k, count| {
                let first = f.fresh.len();
                f.fresh.extend((first..first + count).map(|i| walk(k, i)));
                Ok(())
            })
            .unwrap();
            (chosen, finalists)
        };
        let mut config = CeilingConfig::new(RunConfig::default());
        config.contenders = 2;
        let (chosen, finalists) = raced(&config);
        // After 8 trials finalist 0 leads (120 against 100); after 20 its
        // mean is 102 less a standard error of 9.8, and the steady one wins.
        assert_eq!(chosen, 1);
        let counts: Vec<usize> = finalists.iter().map(|f| f.fresh.len()).collect();
        assert_eq!(counts, vec![20, 20, 8, 8]);
        let lucky = finalists[0].lower_bound();
        assert!((lucky - (102.0 - 9.83)).abs() < 0.01, "{lucky}");
        // With one round only, the lucky one would have been chosen.
        config.contender_trials = 0;
        assert_eq!(raced(&config).0, 0);
    }

    #[test]
    fn a_finalist_that_falls_once_loses_to_a_steadier_one_with_a_lower_mean() {
        let finalist = |fresh: Vec<f64>| Finalist {
            x: vec![0.5],
            best_single: 120.0,
            fresh,
            origin: Origin::Measured(0),
        };
        // Seven trials of 100 mm and a fall (0): mean 87.5, sd 35.4, less
        // its standard error 75.0. Eight of 79-81: mean 80, less 0.4.
        let lucky = finalist([vec![100.0; 7], vec![0.0]].concat());
        let steady = finalist(vec![79.0, 81.0, 80.0, 80.0, 79.0, 81.0, 80.0, 80.0]);
        assert!(lucky.fresh_mean_sd().0 > steady.fresh_mean_sd().0);
        assert!(
            (lucky.lower_bound() - 75.0).abs() < 1e-9,
            "{}",
            lucky.lower_bound()
        );
        assert!(steady.lower_bound() > lucky.lower_bound());
        // One trial has no spread to subtract.
        assert_eq!(finalist(vec![42.0]).lower_bound(), 42.0);
    }

    #[test]
    fn fallen_trials_rank_last_by_how_long_they_stood() {
        let trial = |fitness: f64, fell_at_s: Option<f32>| Evaluation {
            fitness,
            fell: fell_at_s.is_some(),
            record: crate::evaluator::TrialRecord {
                fell_at_s,
                ..Default::default()
            },
        };
        let evaluations = [
            trial(0.0, Some(2.0)),
            trial(-30.0, None),
            trial(f64::NAN, None),
            trial(0.0, Some(9.0)),
            trial(120.0, None),
        ];
        assert_eq!(ranking(&evaluations), vec![4, 1, 3, 0, 2]);
    }

    #[test]
    fn bad_counts_are_refused_by_name() {
        let mut config = CeilingConfig::new(RunConfig::default());
        config.trials = 5;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("trials"), "{err}");
        config.trials = 2000;
        config.finalists = MAX_FINALISTS;
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("`finalists`: must be at most 12"), "{err}");
        // Three searches of 5 finalists and a final mean, and the start:
        // 19, 14 at most.
        config.finalists = 5;
        config.sigmas = vec![0.05, 0.05, 0.05];
        let err = config.validate().unwrap_err().to_string();
        assert!(
            err.contains("sigma") && err.contains("at most 2 steps"),
            "{err}"
        );
        config.sigmas = vec![0.05, 0.0];
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("sigma") && err.contains("found 0"), "{err}");
        config.sigmas.clear();
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains("sigma"), "{err}");
    }
}
