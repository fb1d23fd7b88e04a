//! The paper's robot experiment (section V, Fig. 7 and its table): the
//! interleaved learner against a real-only GA and a sim-only GA with the
//! same real budget, on the robot or a reality profile standing in for it,
//! over many seeds.
//!
//! The paper's budget (the defaults of [`RunConfig`]): interleaved, 4
//! rounds of 5 simulated generations of 20 and a real evaluation of the
//! best 10 (40 real trials; the paper counts 24 iterations, 480 simulated
//! trials: each round's real step scores its population in simulation too,
//! so here `(4 · 5 + 1) · 20 = 420` simulated trials are run, the last
//! population's scores being reused); real-only, 4 generations of 10, every
//! trial real; sim-only, 21 simulated generations of 20, its best by `F_S`
//! (the best mean of its last generation simulated again, unless
//! `best_from = "population"`: [`crate::interleave::sim_only`]) then
//! measured once for real.
//!
//! After every run the returned `X*` is measured once more, for real and in
//! simulation (outside the budget, seeds of their own), which gives the
//! overfitting gap `F_S(X*) - F_R(X*)` of every method, not only sim-only.
//! The paper reports one run: 512 mm interleaved, 130 mm real-only
//! (speed-up 3.94), sim-only 668 mm in simulation and 488 mm for real.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fuzzy_nostd::Behaviour;
use gaitlab_sim::Settings;
use serde::{Deserialize, Serialize};

use super::comparison::{self, Afterwards, Method, MethodResult};
use super::plot::{self, Figure, Line, Marker, Series, Style};
use super::write_text;
use crate::HostError;
use crate::correction::ModelKind;
use crate::evaluator::{Candidate, Evaluator};
use crate::interleave::{
    EvaluationEvent, Observer, Outcome, Role, sim_only_resimulations, sim_only_trials,
};
use crate::run::RunConfig;
use crate::search::Search;
use crate::seed::{Stream, trial_seed};
use crate::space::SearchSpace;

/// The seed word of the extra trials that measure a run's gaits after it
/// (counting down from here; the learner's own batches use generation and
/// round numbers, and sim-only's re-simulations and final real trial
/// `u64::MAX`).
const RETURNED: u64 = u64::MAX - 1;

/// How many times the best gait measured within the budget is measured
/// again after the run: a best of 40 noisy trials is an optimistic figure,
/// the mean of fresh trials of the same gait is what a user gets.
pub const REPEATS: u64 = 5;

/// How the robot experiment is run.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// What is learned.
    pub behaviour: Behaviour,
    /// The learner's constants, as `gaitlab learn` reads them; `seed` and
    /// `model` are replaced by each run's.
    pub learner: RunConfig,
    /// The correction models compared (one interleaved row each).
    pub models: Vec<ModelKind>,
    /// The first run seed.
    pub first_seed: u64,
    /// Number of seeds.
    pub seeds: u64,
    /// The ceiling of the same robot (`gaitlab experiment ceiling`), shown
    /// as a reference row.
    pub ceiling: Option<CeilingReference>,
}

/// The ceiling that `gaitlab experiment ceiling` found on the same robot:
/// what a long optimisation directly on it reaches, re-measured on fresh
/// trials, the figure every learner is compared with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CeilingReference {
    /// The `ceiling.json` it was read from.
    pub source: String,
    /// The optimiser that searched (`cmaes`, `ga`).
    pub optimiser: String,
    /// The trials its search spent.
    pub search_trials: usize,
    /// The chosen gait's fresh trials.
    pub fresh: Vec<f64>,
    /// How many of them fell.
    pub falls: usize,
}

impl CeilingReference {
    /// Reads the `ceiling.json` of `gaitlab experiment ceiling`; refuses one
    /// made on another robot than `real` or for another behaviour.
    pub fn read(path: &Path, behaviour: Behaviour, real: &str) -> Result<Self, HostError> {
        #[derive(Deserialize)]
        struct File {
            real: String,
            optimiser: String,
            search_trials: usize,
            chosen: Vec<f64>,
            result: Fresh,
        }
        #[derive(Deserialize)]
        struct Fresh {
            // `real` in the files of gaitlab before the ceiling's trials
            // became `Trials`.
            #[serde(alias = "real")]
            fitness: Vec<f64>,
            falls: usize,
        }
        let refuse = |message: String| HostError::ConfigFile {
            file: path.display().to_string(),
            line: None,
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|source| HostError::Io {
            action: "read the ceiling",
            path: path.to_owned(),
            source,
        })?;
        let file: File = serde_json::from_str(&text).map_err(|e| {
            refuse(format!(
                "is not the ceiling.json of `gaitlab experiment ceiling`: {e}"
            ))
        })?;
        if file.real != real {
            return Err(refuse(format!(
                "is the ceiling of `{}`, not of this experiment's robot `{real}`",
                file.real
            )));
        }
        let dims = behaviour.schema().len();
        if file.chosen.len() != dims || file.result.fitness.is_empty() {
            return Err(refuse(format!(
                "is not a ceiling of {} ({dims} parameters): its gait has {}",
                behaviour.name(),
                file.chosen.len()
            )));
        }
        Ok(CeilingReference {
            source: path.display().to_string(),
            optimiser: file.optimiser,
            search_trials: file.search_trials,
            fresh: file.result.fitness,
            falls: file.result.falls,
        })
    }
}

impl RobotConfig {
    /// The paper's experiment for `behaviour`: its budget, every correction
    /// model, 10 seeds.
    pub fn paper(behaviour: Behaviour) -> Self {
        RobotConfig {
            behaviour,
            learner: RunConfig::default(),
            models: ModelKind::ALL.to_vec(),
            first_seed: 0,
            seeds: 10,
            ceiling: None,
        }
    }

    /// Checks every value, naming the offending key.
    pub fn validate(&self) -> Result<(), HostError> {
        let bad = |key, message: &str| {
            Err(HostError::InvalidConfig {
                key,
                message: message.to_owned(),
            })
        };
        if self.seeds == 0 {
            return bad("seeds", "must be at least 1");
        }
        if self.models.is_empty() {
            return bad("models", "name at least one correction model");
        }
        self.learner.check_identity(self.behaviour)?;
        self.learner.validate()
    }

    /// Trials one seed costs, all methods together: `(simulated, real)`,
    /// counting those that measure each run's gaits after it.
    pub fn trials_per_seed(&self) -> Result<(usize, usize), HostError> {
        let space = SearchSpace::from_schema(&self.behaviour.schema());
        let c = self.learner.interleave_config(&space)?;
        // Interleaved runs and sim-only breed the same generations; the
        // interleaved runs simulate their populations again before their
        // picks (Table I's row does not), sim-only its finalists; the
        // interleaved runs and real-only spend the real budget, sim-only one
        // trial.
        let interleaved: usize = (self.models.iter())
            .map(|&m| match m {
                ModelKind::Paper => c.clone().table_i().simulated_trials(),
                _ => c.simulated_trials(),
            })
            .sum();
        let models = self.models.len();
        let runs = models + 2;
        // A grounded run simulates its population and measured gaits again
        // after each fit (at most every real trial's gait: the bound).
        let regrounded: usize = (1..c.rounds)
            .map(|round| c.ga.population + round * c.real_count)
            .sum();
        let grounded = self.models.iter().filter(|m| m.grounds()).count();
        Ok((
            interleaved + sim_only_trials(&c) + runs + grounded * regrounded,
            // Each run's X* once and REPEATS times, its best measured gait
            // REPEATS times; the default gait REPEATS times.
            (models + 1) * c.real_budget()
                + 1
                + runs * (1 + 2 * REPEATS as usize)
                + REPEATS as usize,
        ))
    }
}

/// The experiment's results (`comparison.json`, which reads back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotComparison {
    /// The behaviour's name.
    pub behaviour: String,
    /// The simulation's label (`sim:nominal`).
    pub simulation: String,
    /// The real evaluator's label (`reality:heavy-battery`).
    pub real: String,
    /// The learner's constants (as a `gaitlab learn` configuration file).
    pub learner: String,
    /// One entry per method: the interleaved models, then real-only, then
    /// sim-only.
    pub methods: Vec<MethodResult>,
    /// The default gait on [`REPEATS`] fresh real trials per seed (their
    /// mean, one per seed); empty in a comparison made before it was.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub default_again: Vec<f64>,
    /// The robot's ceiling, when the experiment was given one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<CeilingReference>,
}

impl RobotComparison {
    /// The paper's table ([`comparison::table`]), fitness in mm per trial,
    /// and, when the comparison has them, the references every learner is
    /// judged against: the default gait and the ceiling, re-measured, and
    /// the best interleaved model's re-measured `X*` as a share of each.
    pub fn table(&self) -> String {
        let mut table = comparison::table(&self.methods, self.unit());
        if self.default_again.is_empty() && self.ceiling.is_none() {
            return table;
        }
        let unit = self.unit();
        let again = |m: &MethodResult| super::mean_sd(&m.returned_again).0;
        let best = self
            .methods
            .iter()
            .filter(|m| matches!(m.method, Method::Interleaved(_)) && !m.returned_again.is_empty())
            .max_by(|a, b| again(a).total_cmp(&again(b)));
        let _ = writeln!(
            table,
            "\n| reference | real trials | re-measured [{unit}] | {} re-measured X* / it |\n\
             |---|---:|---:|---:|",
            best.map_or("the best interleaved".to_owned(), |m| m.name())
        );
        let share = |reference: f64| match best {
            Some(m) if reference > 1e-12 => format!("{:.2}", again(m) / reference),
            _ => "-".to_owned(),
        };
        if !self.default_again.is_empty() {
            let (mean, sd) = super::mean_sd(&self.default_again);
            let _ = writeln!(
                table,
                "| default gait | {REPEATS} per seed | {mean:.2} ± {sd:.2} (seed means) | {} |",
                share(mean)
            );
        }
        if let Some(c) = &self.ceiling {
            let (mean, sd) = super::mean_sd(&c.fresh);
            let _ = writeln!(
                table,
                "| ceiling ({} on the robot, `{}`) | {} + {} fresh | {mean:.2} ± {sd:.2}, {} fell | {} |",
                c.optimiser,
                c.source,
                c.search_trials,
                c.fresh.len(),
                c.falls,
                share(mean)
            );
        }
        table
    }

    fn unit(&self) -> &'static str {
        Behaviour::from_name(&self.behaviour).map_or("mm", Behaviour::fitness_unit)
    }

    /// What the fitness measures, for the README (the trial lengths are the
    /// simulator's, which the experiment ran with).
    fn fitness_meaning(&self) -> String {
        let behaviour = Behaviour::from_name(&self.behaviour).unwrap_or(Behaviour::Walk);
        let seconds = Settings::default().trial_seconds(behaviour);
        match behaviour {
            Behaviour::Walk => {
                format!("walking: forward minus sideways distance in a {seconds} s trial")
            }
            Behaviour::Kick => {
                format!("kicking: the time left in the {seconds} s trial when the goal was scored")
            }
        }
    }
}

/// Measures `x` `times` times with `evaluator` (seeds of their own: seed
/// words `RETURNED - first ..`), showing the trials to `observer` as the
/// learner's are; returns each fitness.
fn measure(
    evaluator: &mut dyn Evaluator,
    role: Role,
    run: u64,
    x: &[f64],
    (first, times): (u64, u64),
    observer: &mut dyn Observer,
) -> Result<Vec<f64>, HostError> {
    let stream = match role {
        Role::Simulated => Stream::Simulated,
        Role::Real => Stream::Real,
    };
    let batch: Vec<Candidate<'_>> = (first..first + times)
        .map(|k| Candidate::new(x, trial_seed(run, stream, RETURNED - k, 0)))
        .collect();
    let label = evaluator.label();
    let got = evaluator.evaluate(&batch)?;
    if got.len() != batch.len() {
        return Err(HostError::Evaluator {
            evaluator: label,
            message: format!(
                "returned {} results for {} candidates",
                got.len(),
                batch.len()
            ),
        });
    }
    let events: Vec<EvaluationEvent<'_>> = batch
        .iter()
        .zip(&got)
        .enumerate()
        .map(|(k, (c, evaluation))| EvaluationEvent {
            role,
            evaluator: &label,
            iteration: usize::MAX,
            generation: usize::MAX,
            individual: k,
            x,
            seed: c.seed,
            world_seed: c.world_seed,
            evaluation,
        })
        .collect();
    observer.evaluated(&events)?;
    Ok(got.iter().map(|e| e.fitness).collect())
}

/// What a finished run's gaits measure: its `X*` once each way and
/// [`REPEATS`] more times for real, its best measured gait [`REPEATS`] more
/// times for real.
fn afterwards(
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    run: u64,
    outcome: &Outcome,
    observer: &mut dyn Observer,
) -> Result<Afterwards, HostError> {
    let x = &outcome.returned.x;
    let returned_real = measure(real, Role::Real, run, x, (0, 1), observer)?[0];
    // F_S in the simulation the run ended on: a grounded run's own fit.
    let nominal = match (outcome.grounded(), sim.simulation()) {
        (Some(grounded), Some(simulation)) => {
            let nominal = simulation.environment().clone();
            simulation.set_environment(grounded);
            Some(nominal)
        }
        _ => None,
    };
    let returned_sim = measure(sim, Role::Simulated, run, x, (0, 1), observer);
    if let (Some(nominal), Some(simulation)) = (nominal, sim.simulation()) {
        simulation.set_environment(nominal);
    }
    let returned_sim = returned_sim?[0];
    let best_real_again = match &outcome.best_real {
        Some(best) => {
            let again = measure(real, Role::Real, run, &best.x, (1, REPEATS), observer)?;
            super::mean_sd(&again).0
        }
        None => f64::NAN,
    };
    let again = measure(real, Role::Real, run, x, (1 + REPEATS, REPEATS), observer)?;
    Ok(Afterwards {
        returned_real,
        returned_sim,
        best_real_again,
        returned_again: super::mean_sd(&again).0,
    })
}

/// Runs every method on every seed with `sim` (`F_S`) and `real` (`F_R`);
/// `observer` sees every evaluation (progress).
pub fn compare(
    config: &RobotConfig,
    sim: &mut dyn Evaluator,
    real: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<RobotComparison, HostError> {
    config.validate()?;
    let space = SearchSpace::from_schema(&config.behaviour.schema());
    let methods = Method::all(&config.models);
    let search = config.learner.search().unwrap_or(Search::Ga);
    let resimulations = sim_only_resimulations(&config.learner.interleave_config(&space)?);
    let mut results: Vec<MethodResult> = methods
        .iter()
        .map(|&m| match m {
            Method::SimOnly => MethodResult {
                optimiser: (search != Search::Ga).then_some(search),
                resimulations,
                ..MethodResult::new(m)
            },
            _ => MethodResult::new(m),
        })
        .collect();
    let mut default_again = Vec::new();
    for seed in config.first_seed..config.first_seed + config.seeds {
        // Seed words past those of `afterwards`.
        let first = 1 + 2 * REPEATS;
        let default = measure(
            real,
            Role::Real,
            seed,
            &space.default_unit(),
            (first, REPEATS),
            observer,
        )?;
        default_again.push(super::mean_sd(&default).0);
        let learner = RunConfig {
            seed,
            ..config.learner.clone()
        }
        .interleave_config(&space)?;
        for (method, result) in methods.iter().zip(&mut results) {
            let out = method.run(&learner, space.default_unit(), sim, real, observer)?;
            let after = afterwards(sim, real, seed, &out, observer)?;
            result.push(seed, &out, after);
        }
    }
    Ok(RobotComparison {
        behaviour: config.behaviour.name().to_owned(),
        simulation: sim.label(),
        real: real.label(),
        // With its behaviour and schema: a part made with another default
        // gait or other bounds is another experiment, and merge says so.
        learner: (config.learner.clone().for_behaviour(config.behaviour)?).to_toml(),
        methods: results,
        default_again,
        ceiling: config.ceiling.clone(),
    })
}

/// Each method's line: a colour, and a line and marker of its own, so that
/// a grey-scale print still tells them apart.
pub fn style(method: Method) -> Style {
    let (colour, line, marker) = match method {
        Method::Interleaved(ModelKind::Interpolating) => {
            (plot::VERMILION, Line::Solid, Marker::Circle)
        }
        Method::Interleaved(ModelKind::Sequential) => {
            (plot::ORANGE, Line::Dashed, Marker::Triangle)
        }
        Method::Interleaved(ModelKind::Paper) => (plot::PURPLE, Line::Dotted, Marker::Diamond),
        Method::Interleaved(ModelKind::Calibrated) => (plot::BLACK, Line::Dashed, Marker::Cross),
        Method::Interleaved(ModelKind::Cautious) => (plot::SKY_BLUE, Line::Dotted, Marker::Square),
        // Interpolating's colour: the same correction, on a grounded simulation.
        Method::Interleaved(ModelKind::Grounded) => (plot::VERMILION, Line::Dashed, Marker::Square),
        Method::RealOnly => (plot::BLUE, Line::Solid, Marker::None),
        Method::SimOnly => (plot::GREEN, Line::Dashed, Marker::None),
    };
    let width = if method == Method::Interleaved(ModelKind::default()) || method == Method::RealOnly
    {
        3
    } else {
        2
    };
    Style::new(colour, line, marker, width)
}

impl RobotComparison {
    /// The line under each figure's title: where the trials ran, the
    /// budget, and the headline: each method's best gait measured again.
    fn caption(&self) -> String {
        let seeds = self.methods.first().map_or(0, |m| m.seeds.len());
        let budget = self
            .methods
            .iter()
            .map(|m| (m.real_trials, m.sim_trials))
            .max()
            .unwrap_or((0, 0));
        let unit = self.unit();
        let again: Vec<String> = self
            .methods
            .iter()
            .filter(|m| {
                m.method == Method::Interleaved(ModelKind::default())
                    || m.method == Method::RealOnly
            })
            .map(|m| {
                let (best, _) = super::mean_sd(&m.best_real_again);
                let (returned, _) = super::mean_sd(&m.returned_again);
                format!(
                    "{} {returned:.1} {unit} (its best measured gait: {best:.1} {unit})",
                    m.name()
                )
            })
            .collect();
        format!(
            "F_S on {}, F_R on {}; {seeds} seeds of {} real and {} simulated trials; X* \
             re-measured ({REPEATS} fresh trials): {}",
            self.simulation,
            self.real,
            budget.0,
            budget.1,
            again.join(", ")
        )
    }
}

/// Writes the figures of `comparison` into `dir`: `fig7.png` (best real
/// fitness found against real trials spent, mean over seeds) and
/// `learning.png` (the learners' own best fitness per iteration), each with
/// an SVG and its CSV.
fn write_figures(comparison: &RobotComparison, dir: &Path) -> Result<Vec<PathBuf>, HostError> {
    const SIZE: (u32, u32) = (1100, 640);
    let mut files = Vec::new();
    let budget = comparison
        .methods
        .iter()
        .map(|m| m.real_trials)
        .max()
        .unwrap_or(1);
    let unit = comparison.unit();
    let seeds = comparison.methods.first().map_or(0, |m| m.seeds.len());
    let caption = comparison.caption();

    let mut csv = String::from("method,real_trials,best_real_so_far_mean\n");
    let mut series = Vec::new();
    for m in &comparison.methods {
        let curve = m.mean_real_curve();
        for (k, v) in curve.iter().enumerate() {
            let _ = writeln!(csv, "{},{},{v}", m.name(), k + 1);
        }
        // Sim-only spends one real trial: drawn as a level across the budget.
        let (name, points) = if m.method == Method::SimOnly {
            let level = curve.first().copied().unwrap_or(f64::NAN);
            (
                format!("{} (its one real trial)", m.name()),
                vec![(1.0, level), (budget as f64, level)],
            )
        } else {
            (
                m.name(),
                curve
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| ((k + 1) as f64, v))
                    .collect(),
            )
        };
        series.push(Series {
            name,
            points,
            style: style(m.method),
        });
    }
    files.push(write_text(dir, "fig7.csv", &csv)?);
    let title = format!(
        "Fig. 7, {}: best real fitness found so far vs real trials (mean of {seeds} seeds)",
        comparison.behaviour
    );
    let figure = Figure::one_panel(
        (title, caption.clone()),
        ("real trials spent", format!("best F_R so far [{unit}]")),
        series,
        SIZE,
    );
    files.extend(plot::write(&figure, dir, "fig7")?);

    let mut csv = String::from("method,iteration,best_learner_fitness_mean\n");
    let mut series = Vec::new();
    for m in comparison
        .methods
        .iter()
        .filter(|m| matches!(m.method, Method::Interleaved(_)))
    {
        let curve = m.mean_learner_curve();
        for (i, v) in curve.iter().enumerate() {
            let _ = writeln!(csv, "{},{i},{v}", m.name());
        }
        series.push(Series {
            name: m.name(),
            points: curve
                .iter()
                .enumerate()
                .map(|(i, &v)| (i as f64, v))
                .collect(),
            style: style(m.method),
        });
    }
    files.push(write_text(dir, "learning.csv", &csv)?);
    let title = format!(
        "{}: the interleaved learner's best F_C per iteration (mean of {seeds} seeds)",
        comparison.behaviour
    );
    let figure = Figure::one_panel(
        (title, caption),
        ("iteration", format!("best F_C [{unit}]")),
        series,
        SIZE,
    );
    files.extend(plot::write(&figure, dir, "learning")?);
    Ok(files)
}

/// Writes `comparison` into `dir` (which must exist): `table.md`,
/// `comparison.json`, the figures, and a `README.md` with the tables, the
/// legend, the paper's figures beside ours, and `command`, the command line
/// that made them. Returns the files written.
pub fn write(
    comparison: &RobotComparison,
    dir: &Path,
    command: &str,
) -> Result<Vec<PathBuf>, HostError> {
    write_folder(comparison, dir, command, None)
}

/// The line of a folder's `README.md` that names the command that made it.
const MADE_BY: &str = "Made by `";

/// Reads the `comparison.json` of the experiment folder `dir`.
pub fn read(dir: &Path) -> Result<RobotComparison, HostError> {
    let path = dir.join("comparison.json");
    let json = std::fs::read_to_string(&path).map_err(|source| HostError::Io {
        action: "read experiment file",
        path: path.clone(),
        source,
    })?;
    serde_json::from_str(&json).map_err(|e| HostError::Plot {
        path,
        message: format!("it is not a robot experiment's comparison.json: {e}"),
    })
}

/// One comparison from `parts` run on disjoint seeds of the same
/// experiment (as `--first-seed`/`--seeds` split it over machines): every
/// per-seed vector joined in seed order, so that the result equals the
/// comparison of one run over all their seeds. Parts that differ in what
/// they ran (behaviour, robot, simulation, learner, methods, ceiling) or
/// share a seed are refused, naming the difference.
pub fn merge(mut parts: Vec<RobotComparison>) -> Result<RobotComparison, HostError> {
    let seeds_of = |c: &RobotComparison| c.methods.first().map_or(Vec::new(), |m| m.seeds.clone());
    parts.sort_by_key(|c| seeds_of(c).first().copied());
    let mut parts = parts.into_iter();
    let Some(mut merged) = parts.next() else {
        return Err(HostError::InvalidConfig {
            key: "merge",
            message: "give at least one experiment folder".to_owned(),
        });
    };
    for part in parts {
        let differs = |key: &'static str, a: String, b: String| {
            (a != b).then(|| HostError::RunMismatch {
                key,
                recorded: a,
                requested: b,
                hint: "merge only the parts of one experiment, split by --first-seed/--seeds"
                    .to_owned(),
            })
        };
        // A sim-only row that re-simulated its finalists is another method
        // than one that chose by single trials.
        let methods = |c: &RobotComparison| {
            let names: Vec<String> = (c.methods.iter())
                .map(|m| match m.resimulations {
                    0 => m.name(),
                    n => format!("{} (finalists simulated {n} more times)", m.name()),
                })
                .collect();
            names.join(", ")
        };
        // The learners compared key by key (a key's documentation may have
        // been reworded between the parts, and a part made before a key
        // existed ran on its old value).
        let learner = |c: &RobotComparison| RunConfig::parse_recorded(&c.learner, "the learner");
        if let Some((key, recorded, requested)) = learner(&merged)?.mismatch(&learner(&part)?) {
            return Err(HostError::RunMismatch {
                key,
                recorded,
                requested,
                hint: "merge only the parts of one experiment, split by --first-seed/--seeds"
                    .to_owned(),
            });
        }
        let ceiling = |c: &RobotComparison| format!("{:?}", c.ceiling);
        let remeasured = |c: &RobotComparison| (!c.default_again.is_empty()).to_string();
        if let Some(error) = [
            differs(
                "behaviour",
                merged.behaviour.clone(),
                part.behaviour.clone(),
            ),
            differs("real", merged.real.clone(), part.real.clone()),
            differs(
                "simulation",
                merged.simulation.clone(),
                part.simulation.clone(),
            ),
            differs("methods", methods(&merged), methods(&part)),
            differs("ceiling", ceiling(&merged), ceiling(&part)),
            differs("default_again", remeasured(&merged), remeasured(&part)),
        ]
        .into_iter()
        .flatten()
        .next()
        {
            return Err(error);
        }
        let (have, new) = (seeds_of(&merged), seeds_of(&part));
        if let Some(seed) = new.iter().find(|s| have.contains(s)) {
            return Err(HostError::InvalidConfig {
                key: "seeds",
                message: format!(
                    "seed {seed} is in two of the folders: each part must run seeds of its own"
                ),
            });
        }
        merged.default_again.extend(part.default_again);
        for (into, from) in merged.methods.iter_mut().zip(part.methods) {
            into.append(from);
        }
    }
    Ok(merged)
}

/// Draws the figures of the experiment folder `dir` again from its
/// `comparison.json` (no trial is run) and rewrites its `README.md`,
/// keeping the command that made the results and naming `command`, the
/// one that drew the figures. Returns the files written.
pub fn replot(dir: &Path, command: &str) -> Result<Vec<PathBuf>, HostError> {
    let comparison = read(dir)?;
    let made_by = std::fs::read_to_string(dir.join("README.md"))
        .ok()
        .and_then(|readme| {
            let line = readme.lines().find(|l| l.starts_with(MADE_BY))?;
            let rest = &line[MADE_BY.len()..];
            Some(rest[..rest.find('`')?].to_owned())
        })
        .unwrap_or_else(|| "(not recorded)".to_owned());
    write_folder(&comparison, dir, &made_by, Some(command))
}

fn write_folder(
    comparison: &RobotComparison,
    dir: &Path,
    command: &str,
    drawn_by: Option<&str>,
) -> Result<Vec<PathBuf>, HostError> {
    let mut files = write_figures(comparison, dir)?;
    let table = comparison.table();
    let per_seed = comparison::per_seed_table(&comparison.methods);
    files.push(write_text(dir, "table.md", &table)?);
    // Plain structs, enums and numbers (NaN becomes null): cannot fail.
    let json = serde_json::to_string_pretty(comparison).expect("a comparison serialises");
    files.push(write_text(dir, "comparison.json", &json)?);
    let seeds = comparison.methods.first().map_or(0, |m| m.seeds.len());
    let drawn_by = drawn_by.map_or(String::new(), |c| format!(" Figures drawn by `{c}`."));
    let sim_only_choice = match comparison
        .methods
        .iter()
        .find(|m| m.method == Method::SimOnly)
    {
        Some(m) if m.resimulations > 0 => format!(
            " and returns, of its last generation{}, the gait with the best mean over {} more \
             simulated trials on the same robots, not its luckiest trial",
            if m.optimiser == Some(Search::Cmaes) {
                " and CMA-ES's mean"
            } else {
                ""
            },
            m.resimulations
        ),
        _ => String::new(),
    };
    let readme = format!(
        "# Robot experiment (paper, section V): {behaviour}\n\n\
         {MADE_BY}{command}`.{drawn_by}\n\n\
         Simulation `{sim}`, real trials on `{real}`, {seeds} seeds; fitness in {unit} per trial \
         ({fitness}; 0 after a fall). \
         F_R(X*) and F_S(X*) measure each run's returned individual once more after the run \
         (F_S in the simulation the run ended on: a grounded run's fit); \
         \"best again\" is the mean of {repeats} fresh real trials of the best gait measured \
         within the budget (the one `gaitlab learn` writes as best-real.toml): a best of many noisy \
         trials flatters, this is what the gait gives.\n\n\
         {table}\n\
         The real-only row is the paper's GA (generations of 10) and the paper row Table I \
         (rounds of 10), on the same real budget whatever split the other learners spend it \
         in; the sim-only row breeds as the interleaved learners do (their `search`: the GA, \
         or CMA-ES as its name says){sim_only_choice}.\n\n\
         The paper (one run): interleaved 512 mm, real-only 130 mm (speed-up 3.94), \
         sim-only 668 mm in simulation and 488 mm for real (gap 180 mm).\n\n\
         Best F_R measured within the budget, per seed:\n\n{per_seed}\n\
         ![Fig. 7](fig7.png)\n\n\
         `fig7.png` (and `fig7.svg`; the paper's Fig. 7): the best real fitness found so far \
         against real trials spent, mean over seeds, one line per row of the table; sim-only's \
         one real trial is drawn as a level. Data: `fig7.csv`.\n\n\
         ![learning](learning.png)\n\n\
         `learning.png` (and `learning.svg`): the interleaved learners' own best F_C per \
         iteration, mean over seeds. Data: `learning.csv`.\n\n\
         The learner's constants (a `gaitlab learn --config` file; seed and model vary):\n\n\
         ```toml\n{learner}```\n",
        behaviour = comparison.behaviour,
        sim = comparison.simulation,
        real = comparison.real,
        unit = comparison.unit(),
        fitness = comparison.fitness_meaning(),
        learner = comparison.learner,
        repeats = REPEATS,
    );
    files.push(write_text(dir, "README.md", &readme)?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::FnEvaluator;
    use crate::interleave::{NoObserver, SIM_ONLY_RESIMULATIONS};

    /// A small experiment on plain functions of the walking parameters:
    /// reality prefers the defaults shifted, the simulation the opposite.
    fn small() -> (RobotConfig, impl Evaluator, impl Evaluator) {
        let mut config = RobotConfig::paper(Behaviour::Walk);
        config.learner.h = 2;
        config.learner.rounds = 2;
        config.learner.population = 8;
        config.learner.real_count = 4;
        config.seeds = 2;
        config.models = vec![ModelKind::Interpolating];
        // Two bowls on either side of the default gait: the simulation's
        // optimum 0.1 of every range below it, the real one 0.1 above.
        let schema = Behaviour::Walk.schema();
        let space = SearchSpace::from_schema(&schema);
        let defaults: Vec<f64> = schema.params.iter().map(|p| f64::from(p.default)).collect();
        let centre = space.to_unit(&defaults);
        let bowl = move |offset: f64| {
            let (space, centre) = (space.clone(), centre.clone());
            move |v: &[f64]| {
                let u = space.to_unit(v);
                let distance: f64 = u
                    .iter()
                    .zip(&centre)
                    .map(|(x, c)| (x - c - offset).powi(2))
                    .sum();
                100.0 - distance * 100.0
            }
        };
        let space = SearchSpace::from_schema(&schema);
        let sim = FnEvaluator::new("fn:sim", space.clone(), bowl(-0.1));
        let real = FnEvaluator::new("fn:real", space, bowl(0.1));
        (config, sim, real)
    }

    #[test]
    fn every_method_runs_every_seed_within_the_budget() {
        /// Counts the trials of each role it is shown.
        #[derive(Default)]
        struct Spent(usize, usize);
        impl Observer for Spent {
            fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
                for e in events {
                    match e.role {
                        Role::Simulated => self.0 += 1,
                        Role::Real => self.1 += 1,
                    }
                }
                Ok(())
            }
        }
        let (config, mut sim, mut real) = small();
        let mut spent = Spent::default();
        let comparison = compare(&config, &mut sim, &mut real, &mut spent).unwrap();
        assert_eq!(comparison.methods.len(), 3);
        let (sim_trials, real_trials) = config.trials_per_seed().unwrap();
        let seeds = config.seeds as usize;
        assert_eq!(
            (spent.0, spent.1),
            (seeds * sim_trials, seeds * real_trials)
        );
        for m in &comparison.methods {
            assert_eq!(m.seeds, vec![0, 1]);
            assert!(m.best_real.iter().all(|v| v.is_finite()), "{m:?}");
        }
        // Interleaved and real-only spend 2 rounds of 4 real trials.
        assert_eq!(comparison.methods[0].real_trials, 4 * 2);
        assert_eq!(comparison.methods[1].real_trials, 4 * 2);
        assert_eq!(comparison.methods[2].real_trials, 1);
        assert_eq!(comparison.methods[0].mean_real_curve().len(), 8);
        let table = comparison.table();
        assert!(table.contains("interleaved (interpolating)"), "{table}");
        assert!(table.contains("[mm]"), "{table}");
        // The default gait, re-measured, as the reference the share is of.
        assert_eq!(comparison.default_again.len(), 2);
        let default = table.lines().find(|l| l.starts_with("| default gait |"));
        assert!(
            default.is_some_and(|l| l.contains(" per seed |")),
            "{table}"
        );
    }

    #[test]
    fn sim_only_overfits_where_the_simulation_is_wrong() {
        let (config, mut sim, mut real) = small();
        let comparison = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap();
        let sim_only = &comparison.methods[2];
        for (s, r) in sim_only.returned_sim.iter().zip(&sim_only.returned_real) {
            assert!(s > r, "F_S(X*) = {s} should exceed F_R(X*) = {r}");
        }
    }

    #[test]
    fn bad_configs_name_their_key() {
        let (mut config, mut sim, mut real) = small();
        config.seeds = 0;
        let error = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap_err();
        assert!(error.to_string().contains("seeds"), "{error}");
        config.seeds = 1;
        config.learner.h = 0;
        let error = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap_err();
        assert!(error.to_string().contains("`h`"), "{error}");
        config.learner.h = 2;
        config.learner.behaviour = Some("kick".to_owned());
        let error = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap_err();
        assert!(error.to_string().contains("kick"), "{error}");
    }

    #[test]
    fn results_and_figures_are_written() {
        let (config, mut sim, mut real) = small();
        let comparison = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap();
        let dir = std::env::temp_dir().join(format!("gaitlab-robot-exp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = write(&comparison, &dir, "gaitlab experiment walk").unwrap();
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 50, "{}", f.display());
        }
        let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
        assert!(readme.contains("gaitlab experiment walk") && readme.contains("| seed |"));
        assert!(
            readme.contains("![Fig. 7](fig7.png)") && readme.contains("![learning](learning.png)")
        );
        // The legend names each method as the table does.
        let svg = std::fs::read_to_string(dir.join("fig7.svg")).unwrap();
        for m in &comparison.methods {
            assert!(svg.contains(&m.name()), "fig7.svg lacks {}", m.name());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_folder_is_replotted_from_its_json_to_the_same_files() {
        let (config, mut sim, mut real) = small();
        let comparison = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap();
        let dir = std::env::temp_dir().join(format!("gaitlab-robot-replot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = write(&comparison, &dir, "gaitlab experiment walk --seeds 2").unwrap();
        let before: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
        let again = replot(&dir, "gaitlab experiment plot DIR").unwrap();
        assert_eq!(again, files);
        for (f, old) in files.iter().zip(&before) {
            let new = std::fs::read(f).unwrap();
            if f.ends_with("README.md") {
                let text = String::from_utf8(new).unwrap();
                assert!(
                    text.contains(
                        "Made by `gaitlab experiment walk --seeds 2`. Figures drawn by \
                                   `gaitlab experiment plot DIR`."
                    ),
                    "{text}"
                );
            } else {
                assert!(&new == old, "{} changed", f.display());
            }
        }
        // A folder without a robot experiment's JSON is refused by name.
        std::fs::write(dir.join("comparison.json"), "{\"config\": {}}").unwrap();
        let error = replot(&dir, "x").unwrap_err().to_string();
        assert!(error.contains("comparison.json"), "{error}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_ceiling_is_read_for_its_own_robot_and_behaviour_only() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../docs/experiments/ceiling-walk-worn-servos/ceiling.json");
        let ceiling =
            CeilingReference::read(&path, Behaviour::Walk, "reality:worn-servos").unwrap();
        assert_eq!(ceiling.fresh.len(), 20);
        assert_eq!(ceiling.search_trials, 2000);
        for (behaviour, real, says) in [
            (
                Behaviour::Walk,
                "reality:heavy-battery",
                "`reality:worn-servos`",
            ),
            (
                Behaviour::Kick,
                "reality:worn-servos",
                "not a ceiling of kick",
            ),
        ] {
            let error = CeilingReference::read(&path, behaviour, real)
                .unwrap_err()
                .to_string();
            assert!(error.contains(says), "{error}");
        }
        let table = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../docs/experiments/ceiling-walk-worn-servos/table.md");
        let error = CeilingReference::read(&table, Behaviour::Walk, "reality:worn-servos")
            .unwrap_err()
            .to_string();
        assert!(error.contains("is not the ceiling.json"), "{error}");

        // In a comparison's table: the share of it the best interleaved
        // model's re-measured X* reaches.
        let (config, mut sim, mut real) = small();
        let mut comparison = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap();
        comparison.ceiling = Some(ceiling);
        let table = comparison.table();
        let row = table
            .lines()
            .find(|l| l.starts_with("| ceiling (cmaes on the robot"));
        assert!(
            row.is_some_and(|l| l.contains("| 2000 + 20 fresh |")),
            "{table}"
        );
    }

    #[test]
    fn parts_split_by_seed_merge_into_the_single_run() {
        let (config, mut sim, mut real) = small();
        let whole = compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap();
        let part = |first_seed| {
            let config = RobotConfig {
                first_seed,
                seeds: 1,
                ..config.clone()
            };
            let (_, mut sim, mut real) = small();
            compare(&config, &mut sim, &mut real, &mut NoObserver).unwrap()
        };
        let (first, second) = (part(0), part(1));
        // In any order.
        let merged = merge(vec![second.clone(), first.clone()]).unwrap();
        assert_eq!(merged, whole);
        assert_eq!(merged.table(), whole.table());

        let error = merge(vec![first.clone(), first.clone()])
            .unwrap_err()
            .to_string();
        assert!(error.contains("seed 0 is in two"), "{error}");
        // The learners are compared by their keys: reworded documentation
        // merges, another value is refused by its key, and a key a part
        // lacks has the value it had before it existed.
        let mut reworded = second.clone();
        assert!(reworded.learner.contains("\n# "));
        reworded.learner = reworded.learner.replace("\n# ", "\n# (reworded) ");
        assert_eq!(merge(vec![first.clone(), reworded]).unwrap(), whole);
        let mut other = second.clone();
        other.learner = other.learner.replace("\nh = 2\n", "\nh = 3\n");
        let error = merge(vec![first.clone(), other]).unwrap_err().to_string();
        assert!(error.contains("`h` = 2, not 3"), "{error}");
        let today = "\nbest_from = \"measured-lower-bound\"\n";
        let mut smoothed = second.clone();
        smoothed.learner = smoothed
            .learner
            .replace(today, "\nbest_from = \"measured\"\n");
        let error = merge(vec![first.clone(), smoothed])
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("`best_from` = \"measured-lower-bound\", not \"measured\""),
            "{error}"
        );
        // A part whose sim-only row chose by single trials (made before its
        // finalists were simulated again) is refused.
        let mut single_trials = second.clone();
        let sim_only = single_trials.methods.last_mut().unwrap();
        assert_eq!(sim_only.method, Method::SimOnly);
        assert_eq!(sim_only.resimulations, SIM_ONLY_RESIMULATIONS);
        sim_only.resimulations = 0;
        let error = merge(vec![first.clone(), single_trials])
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("methods") && error.contains("simulated 10 more times"),
            "{error}"
        );
        // A part made with another parameter schema (another default gait,
        // other bounds), or before the schema was recorded, is refused.
        let schema = format!(
            "\nschema = \"{}\"\n",
            crate::run::schema_id(Behaviour::Walk)
        );
        assert!(second.learner.contains(&schema), "{}", second.learner);
        for (recorded, shown) in [
            (
                "\nschema = \"0x0000000000000001\"\n",
                "\"0x0000000000000001\"",
            ),
            ("\n", "(not recorded)"),
        ] {
            let mut other_gait = second.clone();
            other_gait.learner = other_gait.learner.replace(&schema, recorded);
            let error = merge(vec![first.clone(), other_gait])
                .unwrap_err()
                .to_string();
            assert!(
                error.contains("`schema` = \"0x") && error.ends_with(&format!(
                    "not {shown}: merge only the parts of one experiment, split by --first-seed/--seeds"
                )),
                "{error}"
            );
        }
        let mut older = second;
        assert!(older.learner.contains(today));
        older.learner = older.learner.replace(today, "\n");
        let error = merge(vec![first, older]).unwrap_err().to_string();
        assert!(
            error.contains("`best_from` = \"measured-lower-bound\", not \"population\""),
            "{error}"
        );
        assert!(merge(Vec::new()).is_err());
    }
}
