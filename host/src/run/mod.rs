//! A learning run as `gaitlab learn` makes it: its configuration file
//! ([`RunConfig`]), its folder ([`RunFolder`]: `config.toml`,
//! `journal.jsonl`, and at the end `best.toml`, `best-real.toml`,
//! `curve.png`, `curve.svg`, `curve.csv`, `real.csv`, the pictures the
//! command adds (`best-filmstrip.png`), `summary.md`), and [`execute`],
//! which runs Table I with a journal and resumes a killed run from it.
//!
//! **The configuration.** Every key has a default; the defaults are the
//! paper's robot experiment (population 20, 40 real trials) with
//! departures that measurements chose: CMA-ES breeds (`search`), the
//! simulated trials run on robots drawn from the class (`simulation =
//! "randomised"`; both `docs/experiments/learn-defaults/`), and the 40 real
//! trials come in 2 real evaluations of 20, each after 60 simulated
//! generations (`rounds`, `real_count`, `h`), where the paper has 4 of the
//! best 10 after 5: a late real trial sees a gait the simulated search has
//! climbed further (`docs/experiments/recentre-and-rounds/`,
//! `docs/experiments/more-generations/`); after the first, CMA-ES moves to
//! the gait the robot measured best and, if it has converged, restarts
//! wide there (`recentre`, `restart_step`; `docs/experiments/restarts/`).
//! `search = "ga"`, `simulation = "nominal"`, `rounds = 4`, `real_count =
//! 10` and `h = 5` are the paper's (a file choosing the GA has `recentre`
//! and `restart_step` off unless it gives them, and is refused if it
//! does). [`RunConfig::to_toml`]
//! writes every key with its documentation; `gaitlab learn walk
//! --print-config` prints it. Unknown keys are refused, and so are wrong
//! types and impossible values, naming the key and its line.
//!
//! **The folder.** Nothing in it is ever overwritten: a new run needs a new
//! or empty folder; a resumed run appends to the journal (cutting a line a
//! kill left half-written) and writes each result file only if it is not
//! there yet, or is there with the same bytes (a run killed while writing
//! its results). Files are written under a `.partial-` name and renamed, so
//! a kill never leaves a truncated result. `summary.md` is written last: a
//! folder with one is a finished run.
//!
//! **Resuming.** A run is a pure function of its configuration and the
//! evaluations it receives; [`execute`] with the journal's entries answers
//! every journaled trial from the journal ([`Replay`]) and runs only the
//! others. A folder made with another configuration, behaviour or parameter
//! schema is refused by [`RunConfig::mismatch`] and [`RunConfig::check_identity`].

mod config;
mod folder;
mod report;

pub use config::{NoiseKey, RealSpec, RunConfig, schema_id};
pub use folder::RunFolder;
pub use report::{ExtraFigure, Headline, Remeasured, ResultContext, write_results};

use fuzzy_nostd::Behaviour;

use crate::HostError;
use crate::evaluator::{Evaluation, Evaluator};
use crate::interleave::{
    Batch, EvaluationEvent, Observer, Outcome, Role, evaluate_population, interleaved,
};
use crate::journal::{Entry, Journal, Replay};
use crate::param_file::ParamFile;
use crate::space::SearchSpace;

/// The file names of a run folder.
pub mod files {
    /// The effective configuration.
    pub const CONFIG: &str = "config.toml";
    /// Every evaluation, one JSON line each.
    pub const JOURNAL: &str = "journal.jsonl";
    /// `X*`: the learner's best gait, among the gaits `best_from` names.
    pub const BEST: &str = "best.toml";
    /// The best parameter set measured for real.
    pub const BEST_REAL: &str = "best-real.toml";
    /// The learning curve (the paper's Fig. 7).
    pub const CURVE_PNG: &str = "curve.png";
    /// The learning curve as SVG (text stays text).
    pub const CURVE_SVG: &str = "curve.svg";
    /// `best.toml` in the learning simulation and on the robot's reality
    /// profile, as filmstrips (drawn by `gaitlab learn`).
    pub const BEST_FILMSTRIP: &str = "best-filmstrip.png";
    /// The learning curve's data, one row per iteration.
    pub const CURVE_CSV: &str = "curve.csv";
    /// Every real measurement.
    pub const REAL_CSV: &str = "real.csv";
    /// The learning simulation as grounded in the real trials (a reality
    /// profile; `model = "grounded"` only).
    pub const GROUNDED: &str = "grounded.toml";
    /// The summary, written last.
    pub const SUMMARY: &str = "summary.md";
}

/// The seed word of the re-measurement's trials, far above any round or
/// generation of the learning itself.
const REMEASURE: u64 = u64::MAX - 1;

/// Shows every evaluation to the journal first (which flushes it to disk),
/// then to another observer (progress).
struct JournalFirst<'a> {
    journal: &'a mut Journal,
    then: &'a mut dyn Observer,
}

impl Observer for JournalFirst<'_> {
    fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
        self.journal.evaluated(events)?;
        self.then.evaluated(events)
    }
}

/// How many trials of a run came from the journal and how many ran.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Replayed {
    /// Simulated trials answered from the journal.
    pub simulated: usize,
    /// Real trials answered from the journal.
    pub real: usize,
    /// Real trials run in this process.
    pub real_ran: usize,
}

/// A finished learning run.
#[derive(Debug)]
pub struct Learned {
    /// What the learner returned and how it got there.
    pub outcome: Outcome,
    /// `best.toml` (the returned `X*`) on `remeasure` fresh real trials.
    pub remeasured: Vec<Evaluation>,
    /// Trials answered from the journal.
    pub replayed: Replayed,
}

/// Runs Table I for `behaviour` with `config`, then measures the returned
/// `X*` on `config.remeasure` fresh real trials; journals every evaluation
/// in `journal` before it is used, and answers from `entries` (the
/// journal's lines when resuming; empty for a new run) every trial already
/// journaled. `observer` sees each evaluation after the journal has it.
pub fn execute(
    config: &RunConfig,
    behaviour: Behaviour,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    journal: &mut Journal,
    entries: &[Entry],
    observer: &mut dyn Observer,
) -> Result<Learned, HostError> {
    let space = SearchSpace::from_schema(&behaviour.schema());
    let learner = config.interleave_config(&space)?;
    let path = journal.path().to_owned();
    let mut sim = Replay::new(sim, Role::Simulated, entries, &path);
    let mut real = Replay::new(real, Role::Real, entries, &path);
    let mut observer = JournalFirst {
        journal,
        then: observer,
    };
    let outcome = interleaved(
        &learner,
        space.default_unit(),
        &mut sim,
        &mut real,
        &mut observer,
    )?;
    let fresh = vec![outcome.returned.x.as_slice(); config.remeasure];
    let at = outcome.history.len();
    let batch = Batch {
        role: Role::Real,
        run_seed: config.seed,
        iteration: at,
        generation: at,
        seed_index: REMEASURE,
        common: false,
    };
    let remeasured = evaluate_population(&mut real, &mut observer, batch, &fresh)?;
    Ok(Learned {
        outcome,
        remeasured,
        replayed: Replayed {
            simulated: sim.replayed(),
            real: real.replayed(),
            real_ran: real.ran(),
        },
    })
}

/// The parameter file of a point of the unit cube (as the simulation runs
/// it: each value rounded to `f32` and kept in its bounds).
pub fn param_file(behaviour: Behaviour, x: &[f64]) -> Result<ParamFile, HostError> {
    let space = SearchSpace::from_schema(&behaviour.schema());
    let values = space
        .to_values(x)
        .iter()
        .zip(space.dims())
        .map(|(&v, d)| (v as f32).clamp(d.min as f32, d.max as f32))
        .collect();
    ParamFile::new(behaviour, values)
}
