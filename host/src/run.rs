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

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fuzzy_nostd::Behaviour;
use serde::Deserialize;

use crate::HostError;
use crate::choice::Choice;
use crate::correction::{ModelKind, Noise};
use crate::evaluator::{Evaluation, Evaluator};
use crate::experiment::mean_sd;
use crate::experiment::plot::{self, Figure, Line, Marker, Panel, Series, Style};
use crate::ga::GaConfig;
use crate::grounding::GroundingConfig;
use crate::interleave::{
    Batch, BestFrom, EvaluationEvent, InterleaveConfig, Observer, Outcome, Recentre, RepeatRule,
    Restart, Role, evaluate_population, interleaved, table_i_rounds,
};
use crate::journal::{Entry, Journal, Replay};
use crate::measure::MeasureSpec;
use crate::param_file::ParamFile;
use crate::search::Search;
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

/// Where the real trials of a run come from (the `real` key, `--real`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RealSpec {
    /// `reality:NAME`: a reality profile (built-in name or profile file)
    /// standing in for the robot.
    Reality(String),
    /// `serial:PORT`: a robot (or `gaitlab robot emulate`) over the serial
    /// protocol.
    Serial(String),
    /// `operator`: a person at the keyboard measures each trial.
    Operator,
    /// `tracker:COMMAND`: an external command measures each trial
    /// ([`crate::tracker`]).
    Tracker(String),
}

impl RealSpec {
    /// Parses `reality:NAME`, `serial:PORT`, `operator` or `tracker:COMMAND`.
    pub fn parse(text: &str) -> Result<RealSpec, String> {
        let nonempty = |rest: &str, what: &str| {
            if rest.is_empty() {
                Err(format!("`{text}` needs a {what} after the colon"))
            } else {
                Ok(rest.to_owned())
            }
        };
        if text == "operator" {
            Ok(RealSpec::Operator)
        } else if let Some(rest) = text.strip_prefix("reality:") {
            nonempty(rest, "profile name").map(RealSpec::Reality)
        } else if let Some(rest) = text.strip_prefix("serial:") {
            nonempty(rest, "port").map(RealSpec::Serial)
        } else if let Some(rest) = text.strip_prefix("tracker:") {
            nonempty(rest, "command").map(RealSpec::Tracker)
        } else {
            Err(format!(
                "`{text}` is not a real evaluator: expected reality:NAME \
                 (worn-servos, slippery-floor, heavy-battery or a profile file), \
                 serial:PORT, operator or tracker:COMMAND"
            ))
        }
    }
}

impl std::fmt::Display for RealSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RealSpec::Reality(name) => write!(f, "reality:{name}"),
            RealSpec::Serial(port) => write!(f, "serial:{port}"),
            RealSpec::Operator => f.write_str("operator"),
            RealSpec::Tracker(command) => write!(f, "tracker:{command}"),
        }
    }
}

/// The configuration of a learning run, as in its TOML file. Every key is
/// optional (the defaults are the paper's robot experiment); see
/// [`RunConfig::to_toml`] for the documented file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// The behaviour the run learns (`walk`, `kick`); when given in a file,
    /// it must be the command's.
    pub behaviour: Option<String>,
    /// The parameter schema's hash (`0x...`); when given, it must be this
    /// build's schema of the behaviour.
    pub schema: Option<String>,
    /// The run seed.
    pub seed: u64,
    /// Individuals per generation.
    pub population: usize,
    /// Simulated generations before each real evaluation.
    pub h: usize,
    /// Real evaluations.
    pub rounds: usize,
    /// Individuals measured for real in each.
    pub real_count: usize,
    /// Kernel width of the correction, in the unit cube.
    pub sigma: f64,
    /// The correction model: `paper`, `sequential`, `interpolating`,
    /// `calibrated`, `cautious` or `grounded`.
    pub model: String,
    /// The simulation's environment (`nominal`, or a profile).
    pub simulation: String,
    /// The real evaluator: `reality:NAME`, `serial:PORT`, `operator` or
    /// `tracker:COMMAND`.
    pub real: String,
    /// How the trials of a robot over `serial:` are measured: `robot` (its
    /// own report), `operator` or `tracker:COMMAND` ([`crate::measure`]).
    pub measure: String,
    /// The robot's motion-table slot that real trials over `serial:` use.
    pub slot: u8,
    /// Fraction of the non-elite places filled by crossover.
    pub crossover_fraction: f64,
    /// Parents have at least this fraction of the best fitness.
    pub eligibility: f64,
    /// The first generation: `defaults` (the defaults and mutations of
    /// them) or `uniform` (uniform in the bounds).
    pub initialisation: String,
    /// What breeds the simulated generations: `ga` (the paper's) or
    /// `cmaes`.
    pub search: String,
    /// Spend the first real evaluation on the initial population.
    pub real_first: bool,
    /// Fresh real trials of `best.toml` after the run, apart from the
    /// learning budget (0: none).
    pub remeasure: usize,
    /// New real picks of a round are at least this far apart in the unit
    /// cube (0: Table I's picks).
    pub distinct_radius: f64,
    /// The share of each round's real trials (after the first) that
    /// re-measure the best measured gaits.
    pub repeat_share: f64,
    /// Which gaits the repeats re-measure: `leader` (each the gait ahead
    /// after the trials before it) or `ranking` (the best means, one each).
    pub repeat_rule: String,
    /// More simulated trials of each gait of the population before a
    /// round's real picks (0: one each, Table I).
    pub pick_resimulations: usize,
    /// Where CMA-ES searches after each real evaluation: `never` moved
    /// (its own mean) or `best-measured` (the gait measured best).
    pub recentre: String,
    /// CMA-ES restarts with this step after a real evaluation when its
    /// widest axis has shrunk below it (0: never).
    pub restart_step: f64,
    /// Measure CMA-ES's mean in every real evaluation, as its first new
    /// pick.
    pub pick_mean: bool,
    /// Every gait of a simulated generation runs on the same robot of the
    /// class, with the same trial noise (common random numbers).
    pub common_random_numbers: bool,
    /// The real trials' noise as the correction knows it: `"estimated"`
    /// (from the repeats), `"ignored"` or a standard deviation.
    pub noise: NoiseKey,
    /// A simulated trial's noise as the correction knows it: `"estimated"`
    /// (from a second trial of each gait before each real evaluation),
    /// `"ignored"` or a standard deviation.
    pub simulation_noise: NoiseKey,
    /// Where `best.toml` is chosen: `measured-lower-bound` or `measured`
    /// (the gaits measured for real, by a lower bound of their mean or by
    /// their smoothed mean) or `population` (Table I's final population).
    pub best_from: String,
    /// Loss evaluations per grounding fit (`model = "grounded"`).
    pub grounding_evaluations: usize,
    /// The span of each real trial a grounding fit reproduces, in s.
    pub grounding_seconds: f32,
    /// Real trials a grounding fit reproduces, the most recent first.
    pub grounding_trials: usize,
    /// How a grounding fit weighs its trials: `assumed` (the loss's noise
    /// scales as they are) or `estimated` (times a factor fitted with the
    /// knobs).
    pub grounding_scales: String,
}

/// The `noise` key's value: a name, or a known standard deviation in the
/// fitness's unit.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum NoiseKey {
    /// `"estimated"` or `"ignored"`.
    Name(String),
    /// A known standard deviation.
    Sd(f64),
}

impl NoiseKey {
    /// The noise this value names; `None` for an unknown name.
    pub fn noise(&self) -> Option<Noise> {
        match self {
            NoiseKey::Name(name) if name == "estimated" => Some(Noise::Estimated),
            NoiseKey::Name(name) if name == "ignored" => Some(Noise::Ignored),
            NoiseKey::Name(_) => None,
            NoiseKey::Sd(sd) => Some(Noise::Known(*sd)),
        }
    }

    /// [`NoiseKey::noise`], or the error naming `key` for an unknown name.
    fn noise_of(&self, key: &'static str) -> Result<Noise, HostError> {
        self.noise().ok_or(HostError::InvalidConfig {
            key,
            message: "expected \"estimated\", \"ignored\" or a standard deviation (a number)"
                .to_owned(),
        })
    }

    fn to_toml(&self) -> String {
        match self {
            NoiseKey::Name(name) => quoted(name),
            NoiseKey::Sd(sd) => float(*sd),
        }
    }
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            behaviour: None,
            schema: None,
            seed: 0,
            population: 20,
            h: H_DEFAULT,
            rounds: 2,
            real_count: 20,
            sigma: 0.4,
            model: ModelKind::default().name().to_owned(),
            simulation: "randomised".to_owned(),
            real: "reality:heavy-battery".to_owned(),
            measure: "robot".to_owned(),
            slot: 0,
            crossover_fraction: 0.7,
            eligibility: 0.5,
            initialisation: "defaults".to_owned(),
            search: Search::Cmaes.name().to_owned(),
            real_first: false,
            remeasure: 5,
            distinct_radius: 0.08,
            repeat_share: 0.2,
            repeat_rule: RepeatRule::default().name().to_owned(),
            pick_resimulations: 0,
            recentre: Recentre::default().name().to_owned(),
            restart_step: RESTART_STEP_DEFAULT,
            pick_mean: false,
            common_random_numbers: false,
            noise: NoiseKey::Name("estimated".to_owned()),
            simulation_noise: NoiseKey::Name("ignored".to_owned()),
            best_from: BestFrom::default().name().to_owned(),
            grounding_evaluations: GroundingConfig::default().evaluations,
            grounding_seconds: GroundingConfig::default().seconds,
            grounding_trials: GroundingConfig::default().trials,
            grounding_scales: GroundingConfig::default().scales.name().to_owned(),
        }
    }
}

/// The default `h`: simulated generations before each of the 2 real
/// evaluations. The paper's 5 leave CMA-ES too few generations to climb the
/// randomised simulation between real evaluations
/// (docs/experiments/learn-defaults/); 2 rounds of 20 walked further than 4
/// of 10 with the same trials (docs/experiments/recentre-and-rounds/); and
/// 60 generations before each walk further than 40, where 100 walk further
/// still but take `learn walk` past 2 minutes on this 2-core machine
/// (docs/experiments/more-generations/).
const H_DEFAULT: usize = 60;

/// The default `restart_step`: CMA-ES restarts with a step of 0.1 of each
/// parameter's range when its widest axis has shrunk below it
/// (docs/experiments/restarts/).
const RESTART_STEP_DEFAULT: f64 = 0.1;

/// The most fresh trials `remeasure` may ask for.
const MAX_REMEASURE: usize = 100;

/// The seed word of the re-measurement's trials, far above any round or
/// generation of the learning itself.
const REMEASURE: u64 = u64::MAX - 1;

/// One key of the file: its name, its value as TOML, and its documentation.
struct Key {
    name: &'static str,
    value: String,
    doc: &'static str,
}

/// The choice a key's value names, or an error naming the key, the value
/// and the choices.
fn choice<C: Choice>(key: &'static str, value: &str) -> Result<C, HostError> {
    C::from_name(value).ok_or_else(|| HostError::InvalidConfig {
        key,
        message: format!("`{value}` is not a choice: expected {}", C::names()),
    })
}

fn quoted(s: &str) -> String {
    // A TOML basic string: serde's JSON escaping is valid TOML for the
    // characters a name or a path holds.
    serde_json::to_string(s).expect("a string serialises")
}

fn float(v: f64) -> String {
    // `{:?}` prints the shortest text that reads back to the same f64, and
    // always with a `.` or an exponent, so TOML reads a float.
    format!("{v:?}")
}

impl RunConfig {
    /// Parses a configuration file's text; `source` names it in errors.
    /// Unknown keys, wrong types and impossible values are refused, naming
    /// the key (and its line when the file has it).
    pub fn parse(text: &str, source: &str) -> Result<RunConfig, HostError> {
        let (mut config, table) = RunConfig::deserialise(text, source)?;
        if config.search() == Some(Search::Ga) {
            // The defaults of `recentre` and `restart_step` act on CMA-ES's
            // mean and step, which the GA has none of: a file that chooses
            // the GA and leaves them unset has them off. Given, they are
            // refused by `validate` with the reason.
            if !table.contains_key("recentre") {
                config.recentre = Recentre::Never.name().to_owned();
            }
            if !table.contains_key("restart_step") {
                config.restart_step = 0.0;
            }
        }
        config.validated(text, source)
    }

    /// The file's keys into a configuration, every missing one at its
    /// default, not yet validated; and the keys the file gives.
    fn deserialise(text: &str, source: &str) -> Result<(RunConfig, toml::Table), HostError> {
        let refuse = |e: toml::de::Error| {
            let line = e.span().map(|span| line_of(text, span.start));
            let key = line.and_then(|l| key_on_line(text, l));
            // toml's message is one line; its `Display` adds a snippet.
            let message = e.message().trim().to_owned();
            let message = match key {
                Some(key) if !message.contains(&format!("`{key}`")) => {
                    format!("`{key}`: {message}")
                }
                _ => message,
            };
            HostError::ConfigFile {
                file: source.to_owned(),
                line,
                message,
            }
        };
        let config: RunConfig = toml::from_str(text).map_err(refuse)?;
        let table: toml::Table = toml::from_str(text).map_err(refuse)?;
        Ok((config, table))
    }

    /// `self` if every value is possible; else the error naming the key and
    /// its line in `text`, or saying that the key's default is what the
    /// file's other keys rule out.
    fn validated(self, text: &str, source: &str) -> Result<RunConfig, HostError> {
        self.validate().map_err(|e| match e {
            HostError::InvalidConfig { key, message } => {
                let line = text
                    .lines()
                    .position(|l| l.split('=').next().is_some_and(|k| k.trim() == key))
                    .map(|i| i + 1);
                // A default that the file's other keys made impossible: say
                // so, or the user looks for a value they never wrote.
                let unwritten = if line.is_none() {
                    format!(" (its default; the file's other keys rule it out: give `{key}`)")
                } else {
                    String::new()
                };
                HostError::ConfigFile {
                    file: source.to_owned(),
                    line,
                    message: format!("invalid `{key}`: {message}{unwritten}"),
                }
            }
            other => other,
        })?;
        Ok(self)
    }

    /// Parses a configuration that a run recorded (a run folder's
    /// `config.toml`, an experiment's learner): a key it lacks takes the
    /// value it had before the key existed, so that an old run resumes, and
    /// compares, as it was made. The values are checked after that, so a
    /// default of today that the recorded keys rule out does not refuse a
    /// run that never had it.
    pub fn parse_recorded(text: &str, source: &str) -> Result<RunConfig, HostError> {
        let (mut config, table) = RunConfig::deserialise(text, source)?;
        let recorded = |key: &str| table.contains_key(key);
        if !recorded("remeasure") {
            // Made before runs re-measured their result: without the fresh
            // trials.
            config.remeasure = 0;
        }
        if !recorded("search") {
            // Made before CMA-ES could breed: the paper's GA bred it.
            config.search = Search::Ga.name().to_owned();
        }
        if !recorded("noise") {
            // Made before the real budget was spread and noise-aware: Table
            // I's picks.
            config.distinct_radius = 0.0;
            config.repeat_share = 0.0;
            config.noise = NoiseKey::Name("ignored".to_owned());
        }
        // Made before the repeats raced and the result was chosen among
        // the measured gaits.
        if !recorded("repeat_rule") {
            config.repeat_rule = RepeatRule::Ranking.name().to_owned();
        }
        if !recorded("best_from") {
            config.best_from = BestFrom::Population.name().to_owned();
        }
        if !recorded("pick_resimulations") {
            // Made before a round's picks could be simulated again.
            config.pick_resimulations = 0;
        }
        if !recorded("recentre") {
            // Made before CMA-ES could be moved to the best measured gait.
            config.recentre = Recentre::Never.name().to_owned();
        }
        if !recorded("restart_step") {
            // Made before CMA-ES could restart.
            config.restart_step = 0.0;
        }
        if !recorded("pick_mean") {
            // Made before CMA-ES's mean could be measured.
            config.pick_mean = false;
        }
        if !recorded("common_random_numbers") {
            // Made before a generation could share its simulated world.
            config.common_random_numbers = false;
        }
        if !recorded("simulation_noise") {
            // Made before the correction knew a simulated trial's noise.
            config.simulation_noise = NoiseKey::Name("ignored".to_owned());
        }
        config.validated(text, source)
    }

    /// Reads and parses a configuration file.
    pub fn read(path: &Path) -> Result<RunConfig, HostError> {
        let text = std::fs::read_to_string(path).map_err(|source| HostError::Io {
            action: "read run configuration",
            path: path.to_owned(),
            source,
        })?;
        RunConfig::parse(&text, &path.display().to_string())
    }

    /// Checks every value, naming the offending key.
    pub fn validate(&self) -> Result<(), HostError> {
        let bad =
            |key: &'static str, message: String| Err(HostError::InvalidConfig { key, message });
        if let Some(name) = &self.behaviour
            && Behaviour::from_name(name).is_none()
        {
            return bad(
                "behaviour",
                format!("`{name}` is not a behaviour: expected walk or kick"),
            );
        }
        if ModelKind::from_name(&self.model).is_none() {
            return bad(
                "model",
                format!(
                    "`{}` is not a correction model: expected one of {}",
                    self.model,
                    ModelKind::ALL.map(ModelKind::name).join(", ")
                ),
            );
        }
        if let Err(message) = RealSpec::parse(&self.real) {
            return bad("real", message);
        }
        if let Err(message) = MeasureSpec::parse(&self.measure) {
            return bad("measure", message);
        }
        if self.simulation.is_empty() {
            return bad(
                "simulation",
                "needs an environment: nominal or a profile".to_owned(),
            );
        }
        if self.remeasure > MAX_REMEASURE {
            return bad(
                "remeasure",
                format!("must be at most {MAX_REMEASURE}, found {}", self.remeasure),
            );
        }
        if !(0.0..1.0).contains(&self.repeat_share) {
            return bad(
                "repeat_share",
                format!(
                    "must be in [0, 1) (each round keeps a slot for a new gait), found {}",
                    self.repeat_share
                ),
            );
        }
        // The learner's own checks name the same keys as this file.
        self.interleave_config(&SearchSpace::from_schema(&Behaviour::Walk.schema()))?
            .validate()
    }

    /// This configuration as it runs: with `model = "paper"`, Table I in
    /// full (the real budget in rounds of 10 where it divides so, the GA,
    /// the best `real_count` by `F_C` as picks, no repeats, every
    /// measurement exact, `X*` from the final population), as
    /// [`InterleaveConfig::table_i`] makes the learner's; any other model
    /// unchanged. The second value lists the keys it changed, with their
    /// new TOML values, for the user to be told.
    pub fn as_run(self) -> (RunConfig, Vec<(&'static str, String)>) {
        if self.model_kind() != ModelKind::Paper {
            return (self, Vec::new());
        }
        let (rounds, real_count, h) = table_i_rounds(
            self.rounds,
            self.real_count,
            self.h,
            self.real_first,
            self.population,
        );
        let table_i = RunConfig {
            rounds,
            real_count,
            h,
            search: Search::Ga.name().to_owned(),
            distinct_radius: 0.0,
            repeat_share: 0.0,
            pick_resimulations: 0,
            recentre: Recentre::Never.name().to_owned(),
            restart_step: 0.0,
            pick_mean: false,
            common_random_numbers: false,
            noise: NoiseKey::Name("ignored".to_owned()),
            simulation_noise: NoiseKey::Name("ignored".to_owned()),
            best_from: BestFrom::Population.name().to_owned(),
            ..self.clone()
        };
        let changed = self
            .keys()
            .into_iter()
            .zip(table_i.keys())
            .filter(|(a, b)| a.value != b.value)
            .map(|(_, b)| (b.name, b.value))
            .collect();
        (table_i, changed)
    }

    /// The optimiser `search` names.
    pub fn search(&self) -> Option<Search> {
        Search::from_name(&self.search)
    }

    /// Repeats per round: `repeat_share` of `real_count`, rounded down,
    /// leaving at least one slot for a new gait.
    pub fn repeats(&self) -> usize {
        let share = (self.repeat_share * self.real_count as f64 + 1e-9).floor() as usize;
        share.min(self.real_count.saturating_sub(1))
    }

    /// The correction model.
    pub fn model_kind(&self) -> ModelKind {
        ModelKind::from_name(&self.model).unwrap_or_default()
    }

    /// The real evaluator.
    pub fn real_spec(&self) -> Result<RealSpec, HostError> {
        RealSpec::parse(&self.real).map_err(|message| HostError::InvalidConfig {
            key: "real",
            message,
        })
    }

    /// How the real trials are measured. Anything but `robot` needs a robot
    /// over the serial link (`real = "serial:PORT"`): the other real
    /// evaluators measure their own trials, so it is refused with them,
    /// naming `measure`. (A file is checked here, not when it is read, so
    /// that `--real` may still supply the serial link.)
    pub fn measure_spec(&self) -> Result<MeasureSpec, HostError> {
        let measure =
            MeasureSpec::parse(&self.measure).map_err(|message| HostError::InvalidConfig {
                key: "measure",
                message,
            })?;
        let real = self.real_spec()?;
        if measure != MeasureSpec::Robot && !matches!(real, RealSpec::Serial(_)) {
            return Err(HostError::InvalidConfig {
                key: "measure",
                message: format!(
                    "`{measure}` measures the trials of a robot over the serial link, but \
                     `real` = \"{real}\" measures its own: give `real` = \"serial:PORT\" \
                     (--real serial:PORT), or leave `measure` (--measure) out"
                ),
            });
        }
        Ok(measure)
    }

    /// The learner's constants over `space` (the mutation steps are the
    /// schema's).
    pub fn interleave_config(&self, space: &SearchSpace) -> Result<InterleaveConfig, HostError> {
        let mut ga = GaConfig::paper(space.step_unit());
        ga.population = self.population;
        ga.crossover_fraction = self.crossover_fraction;
        ga.eligibility = self.eligibility;
        ga.initialisation = choice("initialisation", &self.initialisation)?;
        Ok(InterleaveConfig {
            ga,
            search: choice("search", &self.search)?,
            h: self.h,
            rounds: self.rounds,
            real_count: self.real_count,
            sigma: self.sigma,
            model: self.model_kind(),
            seed: self.seed,
            real_first: self.real_first,
            distinct_radius: self.distinct_radius,
            repeats: self.repeats(),
            repeat_rule: choice("repeat_rule", &self.repeat_rule)?,
            pick_resimulations: self.pick_resimulations,
            recentre: choice("recentre", &self.recentre)?,
            restart_step: self.restart_step,
            pick_mean: self.pick_mean,
            common_random_numbers: self.common_random_numbers,
            noise: self.noise.noise_of("noise")?,
            simulation_noise: self.simulation_noise.noise_of("simulation_noise")?,
            best_from: choice("best_from", &self.best_from)?,
            grounding: GroundingConfig {
                evaluations: self.grounding_evaluations,
                seconds: self.grounding_seconds,
                trials: self.grounding_trials,
                scales: choice("grounding_scales", &self.grounding_scales)?,
            },
        })
    }

    /// This configuration for `behaviour`, with its identity (`behaviour`
    /// and `schema`) filled in; refuses a file made for another behaviour
    /// or schema.
    pub fn for_behaviour(mut self, behaviour: Behaviour) -> Result<RunConfig, HostError> {
        self.check_identity(behaviour)?;
        self.behaviour = Some(behaviour.name().to_owned());
        self.schema = Some(schema_id(behaviour));
        Ok(self)
    }

    /// Refuses a configuration whose `behaviour` or `schema` (when given)
    /// are not `behaviour` and this build's schema of it.
    pub fn check_identity(&self, behaviour: Behaviour) -> Result<(), HostError> {
        if let Some(name) = &self.behaviour
            && name != behaviour.name()
        {
            return Err(HostError::RunMismatch {
                key: "behaviour",
                recorded: name.clone(),
                requested: behaviour.name().to_owned(),
                hint: "learn the behaviour the configuration is for".to_owned(),
            });
        }
        let current = schema_id(behaviour);
        if let Some(schema) = &self.schema
            && *schema != current
        {
            return Err(HostError::RunMismatch {
                key: "schema",
                recorded: schema.clone(),
                requested: current,
                hint: format!(
                    "the {} controller's parameters changed since (see `gaitlab params {}`); \
                     start a new run",
                    behaviour.name(),
                    behaviour.name()
                ),
            });
        }
        Ok(())
    }

    /// The first key (in file order) whose value differs between a run's
    /// recorded configuration `self` and `requested`, with both values (an
    /// optional key one of them lacks reads `(not recorded)`).
    pub fn mismatch(&self, requested: &RunConfig) -> Option<(&'static str, String, String)> {
        let shown = |value: String| {
            if value.is_empty() {
                "(not recorded)".to_owned()
            } else {
                value
            }
        };
        self.keys()
            .into_iter()
            .zip(requested.keys())
            .find(|(a, b)| a.value != b.value)
            .map(|(a, b)| (a.name, shown(a.value), shown(b.value)))
    }

    fn keys(&self) -> Vec<Key> {
        let opt = |v: &Option<String>| v.as_deref().map_or(String::new(), quoted);
        vec![
            Key {
                name: "behaviour",
                value: opt(&self.behaviour),
                doc: "The behaviour the run learns (walk, kick). Optional in a file you write; \
                      when given, it must be the command's.",
            },
            Key {
                name: "schema",
                value: opt(&self.schema),
                doc: "The hash of the behaviour's parameter schema (`gaitlab params walk` \
                      prints it). Optional; when given, it must be this build's.",
            },
            Key {
                name: "seed",
                value: self.seed.to_string(),
                doc: "The run seed: every trial's seed and every GA draw derive from it, so \
                      the same seed gives the same run (`--seed` overrides it).",
            },
            Key {
                name: "population",
                value: self.population.to_string(),
                doc: "Individuals per generation (paper: 20). At least 2.",
            },
            Key {
                name: "h",
                value: self.h.to_string(),
                doc: "Simulated generations before each real evaluation (Table I's h; \
                      paper: 5, which leaves CMA-ES too few generations to climb the \
                      randomised simulation). At least 1. The default 60 walked 1.04x, \
                      1.29x and 1.36x as far as 40 on heavy-battery, slippery-floor and \
                      worn-servos (10 seeds each, t = 2.24 over the 30; \
                      docs/experiments/more-generations/); \
                      100 walks further on heavy-battery and takes `learn walk` past 2 \
                      minutes on a 2-core machine.",
            },
            Key {
                name: "rounds",
                value: self.rounds.to_string(),
                doc: "Real evaluations (paper: 4). A run has rounds * (h + 1) iterations, \
                      (rounds * h + 1) * population simulated trials and \
                      rounds * real_count real ones. The default 2 rounds of 20 (after 40 \
                      generations each, the default h of then) walked 1.21x, 1.09x and \
                      1.00x as far as 4 of 10 after 20 on heavy-battery, slippery-floor \
                      and worn-servos with the same trials (10 seeds each, t = 1.1 over \
                      the 30: not established; \
                      docs/experiments/recentre-and-rounds/): a late real trial sees a \
                      gait the simulated search has climbed further. model = \"paper\" and \
                      the real-only GA spend the budget in Table I's rounds of 10.",
            },
            Key {
                name: "real_count",
                value: self.real_count.to_string(),
                doc: "Individuals measured for real in each real evaluation, the best by \
                      corrected fitness (paper: the best 10 of 20). 1 to population.",
            },
            Key {
                name: "sigma",
                value: float(self.sigma),
                doc: "Kernel width of the correction exp(-|X - X_k| / sigma^2), distances \
                      in the unit cube of the parameters' bounds; > 0. The default 0.4 \
                      (sigma^2 = 0.16) is about twice the length of one mutation step of \
                      the walking schema, the paper's ratio (step 0.2, sigma 0.6 in 1-D).",
            },
            Key {
                name: "model",
                value: quoted(&self.model),
                doc: "The correction model: \"interpolating\" (the stable default: F_C = F_R \
                      at every measured point), \"calibrated\" (the same, on top of a fit \
                      F_R = rho F_S + b that carries the measured gap to gaits not measured), \
                      \"cautious\" (interpolating, lowered by one posterior standard deviation \
                      where nothing was measured), \"grounded\" (interpolating, on a \
                      simulation whose physics are fitted to the real trials' telemetry after \
                      each real evaluation: see grounding_evaluations), \
                      \"sequential\" (the paper's kernels added one at a time) or \"paper\" \
                      (Table I literally: its GA, real picks and result, so search, \
                      distinct_radius, repeat_share, pick_resimulations, recentre, \
                      restart_step, pick_mean, common_random_numbers, noise, simulation_noise \
                      and best_from are Table I's whatever this file says; diverges \
                      on a converged population, which the summary reports).",
            },
            Key {
                name: "simulation",
                value: quoted(&self.simulation),
                doc: "Where simulated trials run: \"randomised\" (the learning simulation, \
                      each trial another robot of the class: robots/simulation/randomised.toml; \
                      a gait must walk on most of them), \"nominal\" (one robot, no noise, as \
                      the paper; its long-search optimum falls on every stand-in robot) or a \
                      reality profile name or file.",
            },
            Key {
                name: "real",
                value: quoted(&self.real),
                doc: "Where real trials run (`--real` overrides it): \"reality:NAME\" (a \
                      reality profile standing in for the robot: worn-servos, \
                      slippery-floor, heavy-battery or a profile file), \"serial:PORT\" (a \
                      robot or `gaitlab robot emulate` over the serial protocol, its trials \
                      measured as `measure` says), \"operator\" (you put each parameter set \
                      on the robot, run the trial and type the result) or \
                      \"tracker:COMMAND\" (`sh -c COMMAND` per trial, with GAITLAB_PARAMS \
                      the trial's parameter file and GAITLAB_BEHAVIOUR, GAITLAB_TRIAL, \
                      GAITLAB_SEED, GAITLAB_SECONDS set; its last output line is the \
                      measurement: `x y` in mm, a goal time in s or `n`, or `f`).",
            },
            Key {
                name: "measure",
                value: quoted(&self.measure),
                doc: "How the trials of a robot over the serial link (real = \"serial:PORT\") \
                      are measured (`--measure` overrides it): \"robot\" (its own report: \
                      the end position from its tracker, which the emulated robot has and a \
                      robot on the bench does not; walking only), \"operator\" (gaitlab \
                      uploads and starts each trial, you type what you measured) or \
                      \"tracker:COMMAND\" (the same, measured by `sh -c COMMAND` after each \
                      trial, as for real = \"tracker:...\", with GAITLAB_ROBOT_END, \
                      GAITLAB_ROBOT_TICKS and GAITLAB_ROBOT_SECONDS set too). A trial fell if \
                      the robot or the measurement says so; the journal keeps both. Only \
                      \"robot\" with another `real`.",
            },
            Key {
                name: "slot",
                value: self.slot.to_string(),
                doc: "The robot's motion-table slot that serial trials upload into (its \
                      content is replaced).",
            },
            Key {
                name: "crossover_fraction",
                value: float(self.crossover_fraction),
                doc: "Fraction of the non-elite places filled by crossover, the rest by \
                      mutation (paper: 0.7). In [0, 1].",
            },
            Key {
                name: "eligibility",
                value: float(self.eligibility),
                doc: "Parents are drawn among individuals with at least this fraction of the \
                      best fitness (paper: 0.5). In [0, 1].",
            },
            Key {
                name: "initialisation",
                value: quoted(&self.initialisation),
                doc: "The first generation: \"defaults\" (the hand-made parameters and \
                      mutations of them, as the paper) or \"uniform\" (uniform in the bounds).",
            },
            Key {
                name: "search",
                value: quoted(&self.search),
                doc: "What breeds the simulated generations: \"cmaes\" (CMA-ES from the \
                      defaults, population samples a generation ranked by F_C: it climbs the \
                      randomised simulation, where the GA's best stays where it was) or \"ga\" \
                      (the paper's genetic algorithm, with the operators above; it stays the \
                      real-only baseline and `model = \"paper\"`'s).",
            },
            Key {
                name: "real_first",
                value: self.real_first.to_string(),
                doc: "Spend the first real evaluation on the initial population, before any \
                      simulated generation (a variant; Table I simulates h generations first).",
            },
            Key {
                name: "distinct_radius",
                value: float(self.distinct_radius),
                doc: "A round's new real picks (the best by corrected fitness) are at least \
                      this far apart, in the unit cube, from each other and from every gait \
                      measured before. The default 0.08 is a little under the length of one \
                      mutation (0.095 for walking, 0.11 for kicking): a gait closer than that \
                      to one measured is a mutation of it, whose measurement mostly tells the \
                      correction the same thing again (the default kernel is 0.61 there). \
                      0: Table I's picks (on a converged population, near copies of one gait).",
            },
            Key {
                name: "repeat_share",
                value: float(self.repeat_share),
                doc: "The share of each round's real trials, after the first round, that \
                      re-measure the measured gaits with the best mean real fitness on fresh \
                      trials, after the round's new gaits and with them among the candidates \
                      (rounded down: the default 0.2 of 10 is 2): they estimate the \
                      noise and average it where it decides the result. Slots the distinct \
                      picks leave empty are repeats too. In [0, 1).",
            },
            Key {
                name: "repeat_rule",
                value: quoted(&self.repeat_rule),
                doc: "Which measured gaits the repeats re-measure: \"leader\" (one at a \
                      time, each the gait with the best mean real fitness after the trials \
                      before it, so that a gait ahead is confirmed or, when it falls, \
                      hands the next repeat on; racing, as best-arm identification does) \
                      or \"ranking\" (the best means in order, one repeat each, chosen \
                      together).",
            },
            Key {
                name: "pick_resimulations",
                value: self.pick_resimulations.to_string(),
                doc: "More simulated trials of every gait of the population before each \
                      round's real picks, each gait's F_S then the mean of its trials (a fall \
                      scoring 0). In a randomised simulation one trial is one robot of the \
                      class: picked by it, the real trials go to the gaits that drew a kind \
                      robot, and the correction learns F_R - F_S from a noisy F_S. Costs \
                      rounds x population x this many simulated trials. 0 (the default): one \
                      trial each, as Table I; 4 made best.toml walk 0.80-0.84 as far on the \
                      three stand-ins (docs/experiments/pick-resimulations/): picked by the \
                      class's mean, the real trials go to gaits no robot dislikes, which walk \
                      less far on the robot at hand. At most 50.",
            },
            Key {
                name: "recentre",
                value: quoted(&self.recentre),
                doc: "Where CMA-ES searches after each real evaluation: \"never\" (around \
                      its own mean, wherever F_C drew it; the real trials act through the \
                      correction alone) or \"best-measured\" (the default: once some real \
                      trial has stood, its mean moves to the gait that best_from's lower \
                      bound ranks first among those measured, its shape and step kept: the \
                      next generations refine the robot's best gait so far, as a trust \
                      region is centred on the best observation). Needs search = \"cmaes\"; \
                      a file choosing the GA has \"never\" unless it gives this key. Alone it \
                      walked 0.83x, 1.34x and 0.91x as far on heavy-battery, slippery-floor \
                      and worn-servos (docs/experiments/recentre-and-rounds/, 3-5 seeds); \
                      with restart_step = 0.1 (the pair of defaults) see restart_step.",
            },
            Key {
                name: "restart_step",
                value: float(self.restart_step),
                doc: "After each real evaluation but the last, CMA-ES restarts from its mean \
                      (or the recentred one) with this step, a fraction of each parameter's \
                      range, its shape back to a sphere, when the widest axis of its \
                      distribution has shrunk below it: a search that converged in the first \
                      round would breed the second around the gaits just measured, whose \
                      near copies the distinct radius turns into repeats (IPOP-CMA-ES \
                      restarts on such a stall). Needs search = \"cmaes\"; a file choosing \
                      the GA has 0 unless it gives this key. In [0, 1); 0: never; 0.1 (the \
                      default). With recentre = \"best-measured\", against both off \
                      (docs/experiments/restarts/): on fresh seeds 10-19 1.27x, 1.01x and \
                      1.28x as far on heavy-battery, slippery-floor and worn-servos (30 runs, \
                      t = 2.40), and over 78 runs on those and three held-out robots +370 mm \
                      (t = 3.25). 0.1 without the recentre walked 1.12-1.32x as far on the \
                      built-in robots but 0.72x on a held-out one (round 2 searched away from \
                      round 1's leader); 0.05 restarted 3 seeds of 10 (t = 1.56).",
            },
            Key {
                name: "pick_mean",
                value: self.pick_mean.to_string(),
                doc: "Measure CMA-ES's mean in every real evaluation, as its first new pick \
                      (simulated for its F_S as often as each gait of the population: once, \
                      and pick_resimulations more). A sample's one trial in a noisy world is \
                      as much luck as gait; the mean \
                      is where the samples agree, and a long search's final mean re-measures \
                      with the least spread of its finalists (docs/experiments/ceiling-*). \
                      Needs search = \"cmaes\". false (the default): the picks come from the \
                      population alone, as Table I's. Measured at the defaults \
                      (docs/experiments/pick-mean/, 10 seeds a robot): true walked 0.99x, 0.96x \
                      and 0.86x as far on heavy-battery, slippery-floor and worn-servos (better \
                      on 14 of 30 seeds), with a narrower spread on heavy-battery.",
            },
            Key {
                name: "common_random_numbers",
                value: self.common_random_numbers.to_string(),
                doc: "Run every gait of a simulated generation (the learner's and the \
                      sim-only baseline's) in the same world: in a randomised simulation the \
                      same robot of the class with the same trial noise, drawn again each \
                      generation. The search then ranks gaits against each other, not the \
                      luck of their draws, and still sees the whole class across \
                      generations (common random numbers: PEGASUS, Ng and Jordan 2000; \
                      CMA-ES policy search, Heidrich-Meisner and Igel 2009). The generation \
                      a real evaluation picks from keeps a robot per trial, so that a shared \
                      draw's luck does not shift every F_R - F_S the correction learns. \
                      false (the default): each trial its own robot, as Table I. Measured at \
                      the defaults (docs/experiments/common-random-numbers/, 10 seeds a \
                      robot): true walked 0.98x, 0.96x and 0.91x as far on heavy-battery, \
                      slippery-floor and worn-servos (better on 14 of 30 seeds, t = -0.54).",
            },
            Key {
                name: "noise",
                value: self.noise.to_toml(),
                doc: "The real trials' noise as the correction knows it: \"estimated\" (the \
                      pooled spread of the repeated gaits; the interpolating models then \
                      smooth each gait's mean by it, and best_from's bound and smoothed \
                      mean use it), \"ignored\" (every trial exact, \
                      as Table I) or a known standard deviation in the fitness's unit. The \
                      kernel sums (paper, sequential) always ignore it.",
            },
            Key {
                name: "simulation_noise",
                value: self.simulation_noise.to_toml(),
                doc: "A simulated trial's noise as the correction knows it, which every \
                      residual F_R - F_S carries beside the real trial's: in a randomised \
                      simulation a trial is one robot of the class, and a gait that fell on \
                      it scores 0 where it walks on most. \"estimated\": before each real \
                      evaluation the population is simulated once more (population trials a \
                      round), and the pooled spread of the pairs is the noise; the picks and \
                      their F_S stay the first trials'. The interpolating models add its \
                      variance to each measured gait's, so that one unlucky simulated trial \
                      does not raise a bump of F_C that holds the search. \"ignored\" (the \
                      default: F_S exact, as Table I) or a known standard deviation in the \
                      fitness's unit. Measured at the defaults (docs/experiments/\
                      simulation-noise/, 14 runs): \"estimated\" walked 0.98x, 0.58x and \
                      0.56x as far on heavy-battery, slippery-floor and worn-servos (t = \
                      -2.63): smoothed, the correction no longer holds the search where the \
                      robot has walked.",
            },
            Key {
                name: "best_from",
                value: quoted(&self.best_from),
                doc: "Where best.toml (the learner's X*) is chosen: \
                      \"measured-lower-bound\" (the gait measured for real whose mean less \
                      one standard error, mean - sd / sqrt(trials) with sd the noise, is \
                      highest: the gait you upload has walked on the robot, and one lucky \
                      trial does not make it), \"measured\" (the measured gait with the best \
                      real mean, smoothed by the correction when the noise is known, which \
                      leans on the simulation for a gait measured once) or \
                      \"population\" (Table I: the final population's best by \
                      corrected fitness, with the measured gaits when the noise is known; a \
                      gait never tried on the robot may then win on the simulation's word).",
            },
            Key {
                name: "grounding_evaluations",
                value: self.grounding_evaluations.to_string(),
                doc: "With model = \"grounded\": loss evaluations of each fit of the \
                      simulation's physics (sole friction, servo strength, latency, backlash, \
                      deadband, torso and pelvis mass) to the real trials' telemetry, after \
                      every real evaluation but the last; CMA-ES, 8 per generation, \
                      warm-started from the last fit. Each evaluation simulates \
                      grounding_trials trials of grounding_seconds. At least 8.",
            },
            Key {
                name: "grounding_seconds",
                value: float(f64::from(self.grounding_seconds)),
                doc: "With model = \"grounded\": the span of each real trial, from its \
                      start, that the fitted simulation must reproduce (when the robot fell, \
                      its accelerometer's spread and its mean in each eighth of the gait \
                      cycle, and where it ended when the span reaches the trial's end), in s. \
                      The default, the whole 20-s walk, fits the end position, the fitness \
                      itself; 5 s fits four times faster and learned worse (857 against \
                      1009 mm on heavy-battery). At least 1.",
            },
            Key {
                name: "grounding_trials",
                value: self.grounding_trials.to_string(),
                doc: "With model = \"grounded\": the real trials each fit reproduces, the \
                      most recent first (trials without telemetry, or with missing or \
                      non-finite samples, are left out and counted). At least 1.",
            },
            Key {
                name: "grounding_scales",
                value: quoted(&self.grounding_scales),
                doc: "With model = \"grounded\": how a fit weighs its trials against the \
                      knobs' priors. \"assumed\": by the loss's scales, the noise of a \
                      repeated trial (1 s of standing time, 0.3 m/s² of accelerometer, 50 mm \
                      of end position). \"estimated\": by those scales times one factor \
                      fitted with the knobs from how well the simulation reproduces the \
                      trials (at least 1), so that a fit that cannot reproduce them leans on \
                      the priors instead of chasing the misfit.",
            },
            Key {
                name: "remeasure",
                value: self.remeasure.to_string(),
                doc: "Fresh real trials of best.toml after the run, reported as mean ± sd apart \
                      from the learning budget: on a noisy robot a gait is worth its mean, not \
                      its luckiest trial. 0: none; at most 100.",
            },
        ]
    }

    /// The built-in defaults' loop and budget in one sentence, derived from
    /// [`RunConfig::default`] so that `gaitlab learn --help` cannot drift
    /// from what a run does.
    pub fn defaults_in_words() -> String {
        let d = RunConfig::default();
        let (simulated, real) = d.bred_and_real_trials();
        format!(
            "population {} and {real} real trials, in {} real evaluations of {}, bred by \
             CMA-ES on the randomised simulation with h = {}: {simulated} simulated and \
             {real} real trials",
            d.population, d.rounds, d.real_count, d.h,
        )
    }

    /// The simulated trials of the generations bred (and the final
    /// population) and the real trials of a run with these keys: the whole
    /// budget of the defaults, which simulate no gait again.
    fn bred_and_real_trials(&self) -> (usize, usize) {
        (
            (self.rounds * self.h + 1) * self.population,
            self.rounds * self.real_count,
        )
    }

    /// The configuration as a TOML file with every key documented (keys
    /// without a value, the unset identity keys, are left out).
    pub fn to_toml(&self) -> String {
        let d = RunConfig::default();
        let (simulated, real) = d.bred_and_real_trials();
        let mut text = format!(
            "# gaitlab learn: a run configuration. Every key is optional. The defaults are\n\
             # the paper's robot experiment (population {}) with {} real evaluations of {},\n\
             # each after h = {} generations bred by CMA-ES on the randomised simulation:\n\
             # {simulated} simulated and {real} real trials. search = \"ga\", simulation = \"nominal\",\n\
             # rounds = 4, real_count = 10 and h = 5 are the paper's.\n",
            d.population, d.rounds, d.real_count, d.h,
        );
        for key in self.keys() {
            if key.value.is_empty() {
                continue;
            }
            text.push('\n');
            let mut line = String::from("#");
            for word in key.doc.split_whitespace() {
                if line.len() + word.len() + 1 > 78 {
                    let _ = writeln!(text, "{line}");
                    line = String::from("#");
                }
                line.push(' ');
                line.push_str(word);
            }
            let _ = writeln!(text, "{line}");
            let _ = writeln!(text, "{} = {}", key.name, key.value);
        }
        text
    }
}

/// The schema identity written in a run's configuration: `0x` and the
/// schema hash in 16 hex digits.
pub fn schema_id(behaviour: Behaviour) -> String {
    format!("{:#018x}", behaviour.schema().hash())
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

fn key_on_line(text: &str, line: usize) -> Option<String> {
    let l = text.lines().nth(line - 1)?;
    let (key, _) = l.split_once('=')?;
    let key = key.trim().trim_matches('"');
    (!key.is_empty() && !key.starts_with('#') && !key.starts_with('[')).then(|| key.to_owned())
}

fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> HostError {
    let path = path.to_owned();
    move |source| HostError::Io {
        action,
        path,
        source,
    }
}

/// A run folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// Creates the folder of a new run (refusing one that holds anything)
    /// with its `config.toml` and an empty journal.
    pub fn create(dir: &Path, config: &RunConfig) -> Result<(RunFolder, Journal), HostError> {
        if dir.exists() {
            let mut entries = std::fs::read_dir(dir).map_err(io("read run folder", dir))?;
            if entries.next().is_some() {
                return Err(HostError::RunFolder {
                    dir: dir.to_owned(),
                    message: "is not empty; nothing in it is overwritten: give a new folder \
                              with --out, or continue the run in it with --resume"
                        .to_owned(),
                });
            }
        }
        std::fs::create_dir_all(dir).map_err(io("create run folder", dir))?;
        let folder = RunFolder {
            dir: dir.to_owned(),
        };
        folder.write_new(files::CONFIG, config.to_toml().as_bytes())?;
        let journal = Journal::create(&folder.path(files::JOURNAL))?;
        Ok((folder, journal))
    }

    /// Opens an existing run folder: its recorded configuration.
    pub fn open(dir: &Path) -> Result<(RunFolder, RunConfig), HostError> {
        let config_path = dir.join(files::CONFIG);
        if !config_path.is_file() {
            return Err(HostError::RunFolder {
                dir: dir.to_owned(),
                message: format!(
                    "is not a gaitlab learn run folder (it has no {})",
                    files::CONFIG
                ),
            });
        }
        let text = std::fs::read_to_string(&config_path)
            .map_err(io("read run configuration", &config_path))?;
        let config = RunConfig::parse_recorded(&text, &config_path.display().to_string())?;
        Ok((
            RunFolder {
                dir: dir.to_owned(),
            },
            config,
        ))
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A file of the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether the run finished (its summary exists).
    pub fn is_finished(&self) -> bool {
        self.path(files::SUMMARY).exists()
    }

    /// Writes `name` unless it exists: through a `.partial-NAME` file and a
    /// rename, so that a kill never leaves half a file under its name. A
    /// file already there with the same bytes is kept (a resumed run
    /// writing what the killed one had written); with other bytes it is
    /// refused, never overwritten.
    pub fn write_new(&self, name: &str, bytes: &[u8]) -> Result<PathBuf, HostError> {
        let path = self.path(name);
        if path.exists() {
            let old = std::fs::read(&path).map_err(io("read run file", &path))?;
            if old == bytes {
                return Ok(path);
            }
            return Err(HostError::RunFolder {
                dir: self.dir.clone(),
                message: format!("already has a different `{name}`, which is not overwritten"),
            });
        }
        let partial = self.path(&format!(".partial-{name}"));
        std::fs::write(&partial, bytes).map_err(io("write run file", &partial))?;
        std::fs::rename(&partial, &path).map_err(io("write run file", &path))?;
        Ok(path)
    }
}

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

/// What [`write_results`] needs besides the outcome.
#[derive(Debug, Clone)]
pub struct ResultContext<'a> {
    /// The behaviour learned.
    pub behaviour: Behaviour,
    /// The effective configuration.
    pub config: &'a RunConfig,
    /// The simulation's label and the real evaluator's.
    pub evaluators: (String, String),
    /// The command line that made (or resumed) the run.
    pub command: &'a str,
    /// Wall time of this session's learning (its trials and fits, not the
    /// results), in s: what the grounding's share is reported against.
    pub learning_seconds: f64,
    /// Pictures made outside this crate (the filmstrip of `best.toml`),
    /// written into the folder and shown in the summary after the curve.
    pub figures: Vec<ExtraFigure>,
}

/// A picture for the run folder and its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraFigure {
    /// The heading it goes under in the summary.
    pub title: String,
    /// Its file name in the folder.
    pub file: String,
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// What it shows (Markdown, one paragraph).
    pub caption: String,
}

/// The best fitness values of a finished run, as the summary states them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Headline {
    /// `F_C(X*)`.
    pub best_corrected: f64,
    /// `X*`'s real trials during the run, when it was measured for real.
    pub returned: Option<Remeasured>,
    /// The best `F_R` of a real trial that stood (`None`: every one fell,
    /// and the run wrote no `best-real.toml`).
    pub best_real: Option<f64>,
    /// `X*` on fresh real trials after the run.
    pub remeasured: Option<Remeasured>,
}

/// A gait's real trials (fresh ones after the run, or its trials during
/// it): what it walks on average.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remeasured {
    /// Trials.
    pub trials: usize,
    /// Mean fitness (a fall scores 0).
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    /// Trials that fell.
    pub falls: usize,
}

impl Remeasured {
    /// The figures of `trials`; `None` when there are none.
    pub fn of(trials: &[Evaluation]) -> Option<Self> {
        Self::of_outcomes(trials.iter().map(|e| (e.fitness, e.fell)))
    }

    /// The figures of trials given as `(fitness, fell)`; `None` when there
    /// are none.
    pub fn of_outcomes(trials: impl Iterator<Item = (f64, bool)>) -> Option<Self> {
        let (fitness, fell): (Vec<f64>, Vec<bool>) = trials.unzip();
        if fitness.is_empty() {
            return None;
        }
        let (mean, sd) = mean_sd(&fitness);
        Some(Remeasured {
            trials: fitness.len(),
            mean,
            sd,
            falls: fell.iter().filter(|&&f| f).count(),
        })
    }

    /// `mean ± sd UNIT over N fresh real trials (F fell)`.
    pub fn describe(&self, unit: &str) -> String {
        format!(
            "{:.1} ± {:.1} {unit} over {} fresh real trials ({} fell)",
            self.mean, self.sd, self.trials, self.falls
        )
    }
}

impl Headline {
    /// A warning when the measured best beats `X*` for real (or `X*` fell
    /// there): `X*` is then not the set to put on the robot.
    pub fn advice(&self) -> Option<String> {
        let best = self.best_real?;
        if let Some(fresh) = &self.remeasured {
            // One trial of another gait against a mean of fresh ones is
            // noise against a measurement: only falls speak.
            return (2 * fresh.falls > fresh.trials).then(|| {
                format!(
                    "X* (`{}`) fell in {} of its {} fresh real trials; the best real trial \
                     (`{}`) scored {best:.1} once: try that one, and measure it again",
                    files::BEST,
                    fresh.falls,
                    fresh.trials,
                    files::BEST_REAL
                )
            });
        }
        let returned = self.returned?;
        let r = returned.mean;
        if returned.trials > 1 {
            // Its mean against another gait's best trial: only falls speak.
            return (returned.falls > 0).then(|| {
                format!(
                    "X* (`{}`) fell in {} of its {} real trials; the best real trial \
                     (`{}`) scored {best:.1} once: try that one, and measure it again",
                    files::BEST,
                    returned.falls,
                    returned.trials,
                    files::BEST_REAL
                )
            });
        }
        if returned.falls > 0 {
            Some(format!(
                "X* (`{}`) fell when it was measured for real; the best real trial \
                 (`{}`) scored {best:.1}: prefer that one",
                files::BEST,
                files::BEST_REAL
            ))
        } else if r < best {
            Some(format!(
                "X* (`{}`) measured {r:.1} for real, less than the best real trial \
                 (`{}`, {best:.1}): prefer that one",
                files::BEST,
                files::BEST_REAL
            ))
        } else {
            None
        }
    }

    /// The best real trial that stood, as the summary and `learn` state
    /// it: its fitness, or that every real trial fell.
    pub fn describe_best_real(&self, unit: &str) -> String {
        match self.best_real {
            Some(best) => format!("{best:.1} {unit}"),
            None => format!(
                "none: every real trial fell (no `{}` written)",
                files::BEST_REAL
            ),
        }
    }

    /// `X*`'s real fitness during the run, as the summary states it:
    /// `missing` when it was not measured, `1771.6 mm` for one trial,
    /// `1654.8 mm (mean of 3 trials, 1 fell)` for more.
    pub fn describe_returned(&self, unit: &str, missing: &str) -> String {
        match self.returned {
            None => missing.to_owned(),
            Some(r) if r.trials == 1 => format!("{:.1} {unit}", r.mean),
            Some(r) => format!(
                "{:.1} {unit} (mean of {} trials, {} fell)",
                r.mean, r.trials, r.falls
            ),
        }
    }
}

/// The learning curve as the paper's Fig. 7, its series named as
/// `curve.csv`'s columns and the summary's table name them.
fn curve_figure(
    outcome: &Outcome,
    context: &ResultContext<'_>,
    headline: &Headline,
    unit: &str,
    reals: &[(usize, &crate::interleave::RealPoint)],
    so_far: Vec<(f64, f64)>,
) -> Figure {
    let opt = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.1} {unit}"));
    let real_points = |fell: bool| -> Vec<(f64, f64)> {
        reals
            .iter()
            .filter(|(_, p)| p.fell == fell)
            .map(|(i, p)| (*i as f64, p.real))
            .collect()
    };
    let mut series = vec![
        Series {
            name: "best F_C per iteration".to_owned(),
            points: outcome
                .history
                .iter()
                .map(|r| (r.iteration as f64, r.best.fitness))
                .collect(),
            style: Style::new(plot::VERMILION, Line::Solid, Marker::None, 3),
        },
        Series {
            name: "best F_R so far".to_owned(),
            points: so_far,
            style: Style::new(plot::BLUE, Line::Dashed, Marker::Square, 2),
        },
        Series {
            name: "F_R of a real trial".to_owned(),
            points: real_points(false),
            style: Style::new(plot::GREEN, Line::None, Marker::Circle, 2),
        },
    ];
    let fell = real_points(true);
    if !fell.is_empty() {
        series.push(Series {
            name: "real trial that fell".to_owned(),
            points: fell,
            style: Style::new(plot::BLACK, Line::None, Marker::Cross, 2),
        });
    }
    Figure {
        title: format!(
            "gaitlab learn {}: learning curve (seed {}, {} on {})",
            context.behaviour.name(),
            context.config.seed,
            context.evaluators.0,
            context.evaluators.1
        ),
        caption: format!(
            "X* F_C {:.1} {unit}, F_R {}; best F_R measured {}; {} simulated and {} real trials",
            headline.best_corrected,
            headline.describe_returned(unit, "-"),
            opt(headline.best_real),
            outcome.sim_trials,
            outcome.real_trials
        ),
        x_label: "iteration (one simulated generation each)".to_owned(),
        panels: vec![Panel {
            y_label: format!("fitness [{unit}]"),
            series,
        }],
        size: (1000, 600),
    }
}

/// Writes the result files of a finished run (the summary last) and
/// returns the headline numbers.
pub fn write_results(
    folder: &RunFolder,
    learned: &Learned,
    context: &ResultContext<'_>,
) -> Result<Headline, HostError> {
    let outcome = &learned.outcome;
    let behaviour = context.behaviour;
    let unit = behaviour.fitness_unit();
    let reals: Vec<(usize, &crate::interleave::RealPoint)> = outcome
        .history
        .iter()
        .flat_map(|r| r.real.iter().map(move |p| (r.iteration, p)))
        .collect();
    let returned = Remeasured::of_outcomes(
        reals
            .iter()
            .filter(|(_, p)| p.x == outcome.returned.x)
            .map(|(_, p)| (p.real, p.fell)),
    );

    let best = param_file(behaviour, &outcome.returned.x)?;
    folder.write_new(files::BEST, best.to_toml().as_bytes())?;
    if let Some(b) = &outcome.best_real {
        folder.write_new(
            files::BEST_REAL,
            param_file(behaviour, &b.x)?.to_toml().as_bytes(),
        )?;
    }

    // The learning curve: best F_C per iteration, the real measurements,
    // the best real so far.
    let mut curve = String::from(
        "iteration,generation,best_corrected,best_real_this_iteration,best_real_so_far\n",
    );
    let mut so_far = f64::NEG_INFINITY;
    let mut so_far_points = Vec::new();
    for record in &outcome.history {
        let here = record
            .real
            .iter()
            .filter(|p| !p.fell)
            .map(|p| p.real)
            .fold(f64::NEG_INFINITY, f64::max);
        so_far = so_far.max(here);
        let cell = |v: f64| {
            if v.is_finite() {
                v.to_string()
            } else {
                String::new()
            }
        };
        if so_far.is_finite() {
            so_far_points.push((record.iteration as f64, so_far));
        }
        let _ = writeln!(
            curve,
            "{},{},{},{},{}",
            record.iteration,
            record.generation,
            record.best.fitness,
            cell(here),
            cell(so_far)
        );
    }
    folder.write_new(files::CURVE_CSV, curve.as_bytes())?;
    let mut real_csv = String::from("iteration,corrected_before,real,fell\n");
    for (iteration, p) in &reals {
        let _ = writeln!(
            real_csv,
            "{iteration},{},{},{}",
            p.corrected, p.real, p.fell
        );
    }
    folder.write_new(files::REAL_CSV, real_csv.as_bytes())?;
    let headline = Headline {
        best_corrected: outcome.returned.fitness,
        returned,
        best_real: outcome.best_real.as_ref().map(|b| b.fitness),
        remeasured: Remeasured::of(&learned.remeasured),
    };
    let figure = curve_figure(outcome, context, &headline, unit, &reals, so_far_points);
    let drawn = plot::render(&figure, files::CURVE_PNG)?;
    folder.write_new(files::CURVE_PNG, &drawn.png)?;
    folder.write_new(files::CURVE_SVG, drawn.svg.as_bytes())?;
    for extra in &context.figures {
        folder.write_new(&extra.file, &extra.bytes)?;
    }
    if let Some(grounded) = &outcome.grounded {
        let header = grounded_header(outcome, folder);
        folder.write_new(files::GROUNDED, grounded.to_toml(&header).as_bytes())?;
    }

    let summary = summary(folder, learned, context, &headline, unit);
    folder.write_new(files::SUMMARY, summary.as_bytes())?;
    Ok(headline)
}

/// The comment atop `grounded.toml`: what it is and how to reuse it.
fn grounded_header(outcome: &Outcome, folder: &RunFolder) -> String {
    let last = outcome.grounding.last();
    let unidentified = last
        .map(|f| f.unidentified().join(", "))
        .unwrap_or_default();
    format!(
        "The learning simulation grounded in this run's real trials: {} fit(s), the last\n\
         to {} trial(s). Knobs the data could not identify (near their prior): {}.\n\
         Reuse it as the learning simulation: simulation = \"{}\"",
        outcome.grounding.len(),
        last.map_or(0, |f| f.trials),
        if unidentified.is_empty() {
            "none"
        } else {
            &unidentified
        },
        folder.path(files::GROUNDED).display()
    )
}

/// The summary's grounding section: each knob's fits, the last one's
/// spread, what the data identify, and what the fits cost.
fn grounding_section(
    outcome: &Outcome,
    span_s: f32,
    truth: Option<&gaitlab_sim::Environment>,
    learning_seconds: f64,
) -> String {
    let fits = &outcome.grounding;
    let mut s = String::from("\n## Grounding\n\n");
    let Some(last) = fits.last() else {
        return s + "No fit ran (a single real evaluation leaves no generation to ground).\n";
    };
    if fits.iter().all(|f| f.trials == 0) {
        let _ = writeln!(
            s,
            "No fit had a real trial to reproduce: none of the {} had complete telemetry (an \
             operator or a tracker measures only where the robot ended, which the fitted span \
             does not reach), so the simulation stayed as it was and only `ΔF` corrected it.",
            last.dropped
        );
        return s;
    }
    let _ = writeln!(
        s,
        "After each real evaluation but the last, the simulation's physics were fitted to the \
         real trials' telemetry (when the robot fell; its accelerometer's spread and its mean in \
         each eighth of the gait cycle: `gaitlab_host::grounding`), and the next generations ran on the fit. The fitted \
         simulation is `{}`.\n",
        files::GROUNDED
    );
    let mut header = String::from("| knob | prior |");
    let mut rule = String::from("|---|---|");
    for k in 1..=fits.len() {
        let _ = write!(header, " fit {k} |");
        rule.push_str("---:|");
    }
    let _ = write!(
        s,
        "{header} last fit's sd | identified | most correlated with |"
    );
    if let Some(truth) = truth {
        let model = match truth.model {
            gaitlab_sim::ModelDetail::Driven => "driven joints",
            gaitlab_sim::ModelDetail::Full => "all 22 joints",
        };
        let _ = write!(s, " the stand-in `{}` ({model}) |", truth.name);
    }
    let _ = writeln!(
        s,
        "\n{rule}---:|---|---|{}",
        if truth.is_some() { "---:|" } else { "" }
    );
    for (i, estimate) in last.estimates.iter().enumerate() {
        let p = estimate.prior;
        let _ = write!(
            s,
            "| `{}` | {} ± {} in [{}, {}] |",
            estimate.knob.key(),
            p.centre,
            p.sd,
            p.min,
            p.max
        );
        for fit in fits {
            let _ = write!(s, " {:.4} |", fit.estimates[i].value);
        }
        let _ = match estimate.identification {
            Some(i) => write!(
                s,
                " {:.4} | {} | {} |",
                i.posterior_sd,
                match (i.identified, i.identified_alone) {
                    (true, _) => "yes",
                    (false, true) => "alone only",
                    (false, false) => "no",
                },
                i.trades_with
                    .map_or("-".to_owned(), |(knob, correlation)| format!(
                        "`{}` ({correlation:+.2})",
                        knob.key()
                    ))
            ),
            None => write!(s, " - | not probed | - |"),
        };
        match truth {
            Some(truth) => {
                let _ = writeln!(s, " {:.4} |", estimate.knob.get(truth));
            }
            None => s.push('\n'),
        }
    }
    if let Some(ratio) = last.misfit_ratio {
        let _ = writeln!(
            s,
            "\nA knob is identified when its trials reject it a prior sd from the fit, moved \
             alone on every side and with the other knobs following as far as their priors let \
             them (\"alone only\": pinned alone, free along a ridge with another knob); the sd \
             is its posterior with the others free, and the correlation names the knob it trades \
             against most (two knobs seen only in combination correlate near ±1)."
        );
        let _ = writeln!(
            s,
            "\nThe last fit reproduces its trials {ratio:.1} times worse than the noise of a \
             repeated trial would explain (its data term's reduced χ², at least 1): the sd and \
             identification above are widened by it."
        );
    }
    let seconds: f64 = fits.iter().map(|f| f.seconds).sum();
    let simulated: usize = fits.iter().map(|f| f.simulated).sum();
    // Each fit looks at every real trial so far: the last one's count is
    // the run's.
    let dropped = last.dropped;
    let _ = writeln!(
        s,
        "\nLoss per fit (start → fitted): {}. The fits simulated {simulated} trials of at most \
         {span_s} s in {seconds:.1} s of wall time, {:.0} % of the learning's {learning_seconds:.1} \
         s; {dropped} real trial(s) were left out for missing or non-finite telemetry.",
        fits.iter()
            .map(|f| format!("{:.2} → {:.2} ({} trials)", f.start_loss, f.loss, f.trials))
            .collect::<Vec<_>>()
            .join(", "),
        100.0 * seconds / learning_seconds.max(f64::MIN_POSITIVE),
    );
    s
}

/// The summary's sentence on CMA-ES's restarts (`restart_step`).
fn restarts_in_words(restarts: &[Restart], step: f64) -> String {
    if restarts.is_empty() {
        return format!(
            "CMA-ES did not restart: its widest step stayed at or above restart_step = {step}."
        );
    }
    let each: Vec<String> = restarts
        .iter()
        .map(|r| {
            format!(
                "after real evaluation {} (its widest step had shrunk to {:.3})",
                r.after_evaluation, r.widest_step
            )
        })
        .collect();
    format!(
        "CMA-ES restarted with a step of {step} {}.",
        each.join(" and ")
    )
}

fn summary(
    folder: &RunFolder,
    learned: &Learned,
    context: &ResultContext<'_>,
    headline: &Headline,
    unit: &str,
) -> String {
    let outcome = &learned.outcome;
    let c = context.config;
    let name = context.behaviour.name();
    let dir = folder.dir().display();
    let mut s = format!("# gaitlab learn {name}: results\n\n");
    let _ = writeln!(s, "Made by `{}`.\n", context.command);
    let _ = writeln!(
        s,
        "Simulation `{}`, real trials on `{}`; seed {}, {}, population {}, h = {}, {} real \
         evaluations of the best {}, correction `{}` with sigma = {}. {} iterations, {} \
         simulated and {} real trials.",
        context.evaluators.0,
        context.evaluators.1,
        c.seed,
        match (c.search(), Recentre::from_name(&c.recentre)) {
            (Some(Search::Cmaes), recentre) => format!(
                "CMA-ES breeding{}{}",
                if recentre == Some(Recentre::BestMeasured) {
                    ", moved to the best measured gait after each real evaluation"
                } else {
                    ""
                },
                if c.pick_mean {
                    ", its mean measured in each real evaluation"
                } else {
                    ""
                }
            ),
            _ => "the paper's GA breeding".to_owned(),
        },
        c.population,
        c.h,
        c.rounds,
        c.real_count,
        c.model,
        c.sigma,
        outcome.history.len(),
        outcome.sim_trials,
        outcome.real_trials
    );
    let measured = outcome.correction.measured();
    let twice = measured.repeats.iter().filter(|r| r.count > 1).count();
    let noise = match outcome.correction.noise_sd() {
        Some(sd) if twice > 0 => {
            format!("the noise estimated from them, sd {sd:.1} {unit}, smoothed by the correction")
        }
        Some(sd) => format!("noise sd {sd:.1} {unit} smoothed by the correction"),
        None => "every trial taken as exact".to_owned(),
    };
    let picks = if c.distinct_radius > 0.0 {
        format!(
            "new picks at least {} apart in the unit cube",
            c.distinct_radius
        )
    } else {
        "the best by corrected fitness, as Table I".to_owned()
    };
    let _ = writeln!(
        s,
        "\nThe real trials measured {} distinct gaits ({picks}; {} repeats per round after the \
         first); {} measured more than once; {}.",
        measured.points.len(),
        c.repeats(),
        twice,
        noise
    );
    if c.restart_step > 0.0 {
        let _ = writeln!(
            s,
            "\n{}",
            restarts_in_words(&outcome.restarts, c.restart_step)
        );
    }
    let chosen = match BestFrom::from_name(&c.best_from) {
        Some(BestFrom::LowerBound) => {
            "the measured gait whose real mean less one standard error of the noise is highest"
        }
        Some(BestFrom::Measured) if outcome.correction.noise_sd().is_some() => {
            "the measured gait with the best real mean as the correction smooths it"
        }
        Some(BestFrom::Measured) => "the measured gait with the best mean of its trials",
        _ if outcome.correction.noise_sd().is_some() => {
            "the best by corrected fitness of the final population and the measured gaits"
        }
        _ => "the final population's best by corrected fitness, as Table I",
    };
    let _ = writeln!(
        s,
        "\n`best.toml` (X*) is {chosen} (`best_from = \"{}\"`).",
        c.best_from
    );
    let r = learned.replayed;
    if r.simulated + r.real > 0 {
        let _ = writeln!(
            s,
            "\nResumed: {} simulated and {} real trials came from the journal; {} real \
             trials ran after the resume.",
            r.simulated, r.real, r.real_ran
        );
    }
    let _ = writeln!(s, "\n| result | fitness |\n|---|---|");
    let _ = writeln!(
        s,
        "| best corrected fitness F_C of X* (`best.toml`) | {:.1} {unit} |",
        headline.best_corrected
    );
    let _ = writeln!(
        s,
        "| real fitness F_R of X* (during the run) | {} |",
        headline.describe_returned(unit, "not measured")
    );
    if let Some(fresh) = &headline.remeasured {
        let _ = writeln!(
            s,
            "| **X* re-measured** after the run, apart from the {} real trials of learning | \
             {} |",
            outcome.real_trials,
            fresh.describe(unit)
        );
    }
    let _ = writeln!(
        s,
        "| best real fitness F_R measured (`best-real.toml`) | {} |",
        headline.describe_best_real(unit)
    );
    if let Some(advice) = headline.advice() {
        let _ = writeln!(s, "\n**Note:** {advice}.");
    }
    let health = outcome.history.iter().rev().find_map(|r| r.health);
    if let Some(h) = health {
        let _ = writeln!(
            s,
            "\nCorrection at the measured points: max |ΔF| = {:.1}, max |F_R - F_S| = {:.1}.",
            h.max_correction, h.max_residual
        );
    }
    match &outcome.divergence {
        Some((round, d)) => {
            let _ = writeln!(
                s,
                "\n**The correction diverged** after real evaluation {} ({d:?}): F_C is not \
                 to be trusted; use `best-real.toml`, or run again with `model = \
                 \"interpolating\"`.",
                round + 1
            );
        }
        None => {
            let _ = writeln!(s, "\nThe correction stayed bounded (no divergence).");
        }
    }
    if context.config.model_kind().grounds() {
        // A stand-in's knobs, for the reader to diff the fit against (the
        // learner never saw them).
        let truth = match c.real_spec() {
            Ok(RealSpec::Reality(name)) => gaitlab_sim::Environment::named(&name).ok(),
            _ => None,
        };
        s.push_str(&grounding_section(
            outcome,
            c.grounding_seconds,
            truth.as_ref(),
            context.learning_seconds,
        ));
    }
    let _ = writeln!(
        s,
        "\n## The learning curve\n\n![learning curve]({png})\n\n`{png}` (and `{svg}`): the \
         paper's Fig. 7; x = iteration, y = fitness in {unit}: the best corrected fitness F_C of \
         each iteration (solid), every real trial's F_R (circles; a cross when it fell), the \
         best F_R so far (dashed, squares). Data: `{csv}` and `{real}`.",
        png = files::CURVE_PNG,
        svg = files::CURVE_SVG,
        csv = files::CURVE_CSV,
        real = files::REAL_CSV,
    );
    for figure in &context.figures {
        let _ = writeln!(
            s,
            "\n## {title}\n\n![{file}]({file})\n\n{caption}",
            title = figure.title,
            file = figure.file,
            caption = figure.caption
        );
    }
    let _ = writeln!(
        s,
        "\nPut the result on the robot:\n\n```sh\ngaitlab robot --port PORT upload --slot 0 \
         {dir}/{}\n```",
        files::BEST
    );
    let best_real = match headline.best_real {
        Some(_) => format!(" `{}` (the best measured for real),", files::BEST_REAL),
        None => String::new(),
    };
    let _ = writeln!(
        s,
        "\nFiles: `{}` (X*),{best_real} `{}` (the effective configuration; `--resume` reads \
         it), `{}` (every evaluation), `{}` and `{}` (data), `{}` and `{}` (the learning curve).",
        files::BEST,
        files::CONFIG,
        files::JOURNAL,
        files::CURVE_CSV,
        files::REAL_CSV,
        files::CURVE_PNG,
        files::CURVE_SVG,
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_robot_experiment_and_round_trip() {
        let c = RunConfig::default();
        assert_eq!((c.population, c.rounds, c.real_count), (20, 2, 20));
        assert_eq!(
            (c.h, c.search(), c.simulation.as_str()),
            (H_DEFAULT, Some(Search::Cmaes), "randomised")
        );
        assert_eq!(c.real, "reality:heavy-battery");
        let full = c.clone().for_behaviour(Behaviour::Walk).unwrap();
        let back = RunConfig::parse(&full.to_toml(), "config.toml").unwrap();
        assert_eq!(back, full);
        assert_eq!(RunConfig::parse("", "empty.toml").unwrap(), c);
        let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let l = c.interleave_config(&space).unwrap();
        assert_eq!((l.rounds * l.h + 1) * l.ga.population, 40 * H_DEFAULT + 20);
        assert_eq!(l.real_budget(), 40);
        assert!(
            full.to_toml()
                .contains(&format!("{} simulated and 40 real", 40 * H_DEFAULT + 20))
        );
    }

    #[test]
    fn the_headline_reads_x_star_by_all_its_trials() {
        let trials = |trials, mean, falls| {
            Some(Remeasured {
                trials,
                mean,
                sd: 0.0,
                falls,
            })
        };
        let headline = |returned| Headline {
            best_corrected: 1500.0,
            returned,
            best_real: Some(1800.0),
            remeasured: None,
        };
        let fell_once = headline(trials(3, 1200.0, 1));
        assert_eq!(
            fell_once.describe_returned("mm", "-"),
            "1200.0 mm (mean of 3 trials, 1 fell)"
        );
        let advice = fell_once.advice().unwrap();
        assert!(
            advice.contains("fell in 1 of its 3 real trials"),
            "{advice}"
        );
        // A mean below another gait's luckiest trial is no reason to prefer
        // that gait.
        assert_eq!(headline(trials(3, 1200.0, 0)).advice(), None);
        let once = headline(trials(1, 1900.0, 0));
        assert_eq!(once.describe_returned("mm", "-"), "1900.0 mm");
        assert_eq!(once.advice(), None);
        let advice = headline(trials(1, 1000.0, 0)).advice().unwrap();
        assert!(advice.contains("measured 1000.0 for real"), "{advice}");
        let never = headline(None);
        assert_eq!(
            never.describe_returned("mm", "not measured"),
            "not measured"
        );
        assert_eq!(never.advice(), None);
    }

    #[test]
    fn model_paper_runs_table_i_in_full_and_other_models_run_as_written() {
        let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let paper = RunConfig {
            model: "paper".to_owned(),
            ..RunConfig::default()
        };
        // The defaults' 2 rounds of 20 after 60 generations run as Table
        // I's 4 of 10 after 30: the same real and simulated budget.
        let (run, changed) = paper.clone().as_run();
        assert_eq!((run.rounds, run.real_count, run.h), (4, 10, 30));
        assert_eq!(
            run.interleave_config(&space).unwrap(),
            paper.interleave_config(&space).unwrap().table_i()
        );
        let names: Vec<&str> = changed.iter().map(|(name, _)| *name).collect();
        let table_i_keys = [
            "search",
            "distinct_radius",
            "repeat_share",
            "recentre",
            "restart_step",
            "noise",
            "best_from",
        ];
        assert_eq!(names[..3], ["h", "rounds", "real_count"]);
        assert_eq!(names[3..], table_i_keys);
        // Already Table I: nothing to tell.
        assert_eq!(run.clone().as_run(), (run, Vec::new()));
        // Already in rounds of 10: only the picks and the result change.
        let four_rounds = RunConfig {
            rounds: 4,
            real_count: 10,
            h: 20,
            ..paper.clone()
        };
        let (run, changed) = four_rounds.as_run();
        assert_eq!((run.rounds, run.real_count, run.h), (4, 10, 20));
        let names: Vec<&str> = changed.iter().map(|(name, _)| *name).collect();
        assert_eq!(names, table_i_keys);
        let interpolating = RunConfig::default();
        assert_eq!(interpolating.clone().as_run(), (interpolating, Vec::new()));
    }

    #[test]
    fn a_recorded_config_without_a_newer_key_runs_as_it_was_made() {
        // An empty record: a run made before every optional key.
        let old = RunConfig::parse_recorded("", "config.toml").unwrap();
        assert_eq!(old.remeasure, 0);
        assert_eq!(old.search, "ga");
        assert_eq!((old.distinct_radius, old.repeat_share), (0.0, 0.0));
        assert_eq!(old.noise, NoiseKey::Name("ignored".to_owned()));
        assert_eq!(old.repeat_rule, "ranking");
        assert_eq!(old.best_from, "population");
        assert_eq!(old.pick_resimulations, 0);
        assert_eq!(old.recentre, "never");
        assert_eq!(old.restart_step, 0.0);
        assert!(!old.pick_mean);
        assert!(!old.common_random_numbers);
        assert_eq!(old.simulation_noise, NoiseKey::Name("ignored".to_owned()));
        // A key it recorded is read as written.
        let recorded = "search = \"cmaes\"\nrecentre = \"best-measured\"\npick_mean = true\n\
                        common_random_numbers = true\nrestart_step = 0.05\n";
        let new = RunConfig::parse_recorded(recorded, "config.toml").unwrap();
        assert_eq!(new.recentre, "best-measured");
        assert!(new.pick_mean);
        assert!(new.common_random_numbers);
        assert_eq!(new.restart_step, 0.05);
        assert_eq!(
            new.pick_resimulations,
            RunConfig::default().pick_resimulations
        );
    }

    #[test]
    fn the_summary_says_when_and_from_what_cma_es_restarted() {
        let none = restarts_in_words(&[], 0.05);
        assert_eq!(
            none,
            "CMA-ES did not restart: its widest step stayed at or above restart_step = 0.05."
        );
        let restarts = [
            Restart {
                after_evaluation: 1,
                widest_step: 0.0312,
            },
            Restart {
                after_evaluation: 2,
                widest_step: 0.04,
            },
        ];
        assert_eq!(
            restarts_in_words(&restarts, 0.05),
            "CMA-ES restarted with a step of 0.05 after real evaluation 1 (its widest step had \
             shrunk to 0.031) and after real evaluation 2 (its widest step had shrunk to 0.040)."
        );
    }

    #[test]
    fn bad_files_name_the_key() {
        for (text, key) in [
            ("hh = 3\n", "hh"),
            ("population = 20\nh = \"five\"\n", "h"),
            ("h = 0\n", "h"),
            ("sigma = 0.0\n", "sigma"),
            ("sigma = -1.0\n", "sigma"),
            ("real_count = 21\n", "real_count"),
            ("model = \"gp\"\n", "model"),
            ("real = \"robot\"\n", "real"),
            ("behaviour = \"run\"\n", "behaviour"),
            ("initialisation = \"random\"\n", "initialisation"),
            ("search = \"pso\"\n", "search"),
            ("remeasure = 101\n", "remeasure"),
            ("repeat_share = 1.0\n", "repeat_share"),
            ("distinct_radius = -0.1\n", "distinct_radius"),
            ("pick_resimulations = 51\n", "pick_resimulations"),
            ("pick_resimulations = -1\n", "pick_resimulations"),
            ("noise = \"loud\"\n", "noise"),
            ("repeat_rule = \"random\"\n", "repeat_rule"),
            ("best_from = \"luckiest\"\n", "best_from"),
            ("recentre = \"sometimes\"\n", "recentre"),
            (
                "search = \"ga\"\nrecentre = \"best-measured\"\n",
                "recentre",
            ),
            ("search = \"ga\"\npick_mean = true\n", "pick_mean"),
            ("restart_step = 1.0\n", "restart_step"),
            ("restart_step = -0.05\n", "restart_step"),
            ("restart_step = nan\n", "restart_step"),
            ("search = \"ga\"\nrestart_step = 0.05\n", "restart_step"),
            ("pick_mean = 1\n", "pick_mean"),
            ("grounding_scales = \"loud\"\n", "grounding_scales"),
            ("noise = -3.0\n", "noise"),
            ("simulation_noise = -3.0\n", "simulation_noise"),
            ("simulation_noise = \"loud\"\n", "simulation_noise"),
            ("measure = \"bogus\"\n", "measure"),
            ("measure = \"tracker:\"\n", "measure"),
        ] {
            let error = RunConfig::parse(text, "my.toml").unwrap_err().to_string();
            assert!(error.contains(&format!("`{key}`")), "{text}: {error}");
            assert!(error.starts_with("my.toml:"), "{text}: {error}");
        }
        // `recentre` and `restart_step` act on CMA-ES: a file that chooses
        // the GA and leaves them unset has them off (given, they are
        // refused above).
        let cmaes = RunConfig::parse("", "my.toml").unwrap();
        let moves = |c: &RunConfig| (c.recentre.clone(), c.restart_step);
        assert_eq!(moves(&cmaes), ("best-measured".to_owned(), 0.1));
        let ga = RunConfig::parse("search = \"ga\"\n", "my.toml").unwrap();
        assert_eq!(moves(&ga), ("never".to_owned(), 0.0));
        let known = RunConfig::parse("noise = 12\n", "my.toml").unwrap();
        assert_eq!(known.noise.noise(), Some(Noise::Known(12.0)));
        let error = RunConfig::parse("seed = 1\nh = 0\n", "my.toml")
            .unwrap_err()
            .to_string();
        assert!(error.starts_with("my.toml:2:"), "{error}");
        assert!(!error.contains("its default"), "{error}");
        // A smaller population rules out the default real_count (20): the
        // message says the value is the default, not the user's.
        let error = RunConfig::parse("population = 10\n", "my.toml")
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("invalid `real_count`: must be in 1..=10")
                && error.contains("found 20 (its default;")
                && error.contains("give `real_count`"),
            "{error}"
        );
    }

    #[test]
    fn identity_and_mismatches_are_named() {
        let walk = RunConfig::default().for_behaviour(Behaviour::Walk).unwrap();
        let error = walk
            .check_identity(Behaviour::Kick)
            .unwrap_err()
            .to_string();
        assert!(error.contains("behaviour"), "{error}");
        let mut old = walk.clone();
        old.schema = Some("0x0000000000000001".to_owned());
        let error = old.check_identity(Behaviour::Walk).unwrap_err().to_string();
        assert!(error.contains("schema"), "{error}");
        let mut other = walk.clone();
        other.sigma = 0.5;
        let (key, a, b) = walk.mismatch(&other).unwrap();
        assert_eq!((key, a.as_str(), b.as_str()), ("sigma", "0.4", "0.5"));
        assert_eq!(walk.mismatch(&walk.clone()), None);
    }

    #[test]
    fn run_folders_never_overwrite() {
        let dir = std::env::temp_dir().join(format!("gaitlab-run-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let config = RunConfig::default().for_behaviour(Behaviour::Walk).unwrap();
        let (folder, journal) = RunFolder::create(&dir, &config).unwrap();
        drop(journal);
        let error = RunFolder::create(&dir, &config).unwrap_err().to_string();
        assert!(error.contains("not empty"), "{error}");
        folder.write_new("a.txt", b"one").unwrap();
        folder.write_new("a.txt", b"one").unwrap(); // the same bytes: kept
        let error = folder.write_new("a.txt", b"two").unwrap_err().to_string();
        assert!(error.contains("`a.txt`"), "{error}");
        assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"one");
        let (_, recorded) = RunFolder::open(&dir).unwrap();
        assert_eq!(recorded, config);
        assert_eq!(recorded.remeasure, 5);
        assert!(!folder.is_finished());
        // The folder's config.toml as a gaitlab before `keys` wrote it: the
        // configuration it resumes with.
        let path = dir.join(files::CONFIG);
        let open_without = |keys: &[&str]| {
            let text = std::fs::read_to_string(&path).unwrap();
            let old: String = text
                .lines()
                .filter(|l| !keys.iter().any(|k| l.starts_with(k)))
                .map(|l| format!("{l}\n"))
                .collect();
            std::fs::write(&path, old).unwrap();
            RunFolder::open(&dir).unwrap().1
        };
        // Made before runs re-measured their result: resumed as it was
        // made, without the fresh trials.
        let recorded = open_without(&["remeasure"]);
        assert_eq!(recorded.remeasure, 0);
        assert_eq!((recorded.distinct_radius, recorded.repeats()), (0.08, 4));
        let choices = |c: &RunConfig| {
            (
                BestFrom::from_name(&c.best_from),
                RepeatRule::from_name(&c.repeat_rule),
            )
        };
        assert_eq!(
            choices(&recorded),
            (Some(BestFrom::LowerBound), Some(RepeatRule::Leader))
        );
        // Made when the measured gaits competed by their smoothed mean: it
        // says so, and resumes so.
        let text = std::fs::read_to_string(&path).unwrap();
        let smoothed = text.replace(
            "\nbest_from = \"measured-lower-bound\"\n",
            "\nbest_from = \"measured\"\n",
        );
        assert_ne!(smoothed, text);
        std::fs::write(&path, smoothed).unwrap();
        let recorded = RunFolder::open(&dir).unwrap().1;
        assert_eq!(choices(&recorded).0, Some(BestFrom::Measured));
        // Made before the result was taken from the measured gaits and the
        // repeats raced: Table I's result, the repeats by their ranking.
        let recorded = open_without(&["best_from", "repeat_rule"]);
        assert_eq!(
            choices(&recorded),
            (Some(BestFrom::Population), Some(RepeatRule::Ranking))
        );
        // Made before distinct picks, repeats and the noise estimate:
        // Table I's picks, measurements taken as exact.
        let recorded = open_without(&["distinct_radius", "repeat_share", "noise"]);
        assert_eq!((recorded.distinct_radius, recorded.repeats()), (0.0, 0));
        assert_eq!(recorded.noise.noise(), Some(Noise::Ignored));
        // Made before `measure`: its robot's own report, as then, and the
        // same configuration as a run asking for the default.
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\nmeasure = \"robot\"\n"), "{text}");
        let without = open_without(&["measure"]);
        assert_eq!(without.measure, "robot");
        assert_eq!(without, recorded);
        // Made before `search` (and so before the keys that move CMA-ES's
        // mean and step): bred by the paper's GA, as then (the default is
        // CMA-ES now), with neither.
        assert_eq!(recorded.search(), Some(Search::Cmaes));
        let ga = open_without(&["search", "recentre", "restart_step"]);
        assert_eq!(ga.search(), Some(Search::Ga));
        assert_eq!((ga.recentre.as_str(), ga.restart_step), ("never", 0.0));
        std::fs::remove_dir_all(&dir).unwrap();
        let error = RunFolder::open(&dir).unwrap_err().to_string();
        assert!(error.contains("not a gaitlab learn run folder"), "{error}");
    }

    #[test]
    fn measure_is_for_a_robot_over_serial_only() {
        let default = RunConfig::default();
        assert_eq!(default.measure, "robot");
        assert_eq!(default.measure_spec().unwrap(), MeasureSpec::Robot);
        let serial = |measure: &str| RunConfig {
            real: "serial:/dev/ttyUSB0".to_owned(),
            measure: measure.to_owned(),
            ..RunConfig::default()
        };
        assert_eq!(
            serial("operator").measure_spec().unwrap(),
            MeasureSpec::Operator
        );
        assert_eq!(
            serial("tracker:./cam").measure_spec().unwrap(),
            MeasureSpec::Tracker("./cam".into())
        );
        let error = serial("bogus").measure_spec().unwrap_err().to_string();
        assert!(
            error.contains("`measure`") && error.contains("tracker:COMMAND"),
            "{error}"
        );
        for real in ["reality:worn-servos", "operator", "tracker:./cam"] {
            let config = RunConfig {
                real: real.to_owned(),
                measure: "operator".to_owned(),
                ..RunConfig::default()
            };
            let error = config.measure_spec().unwrap_err().to_string();
            assert!(
                error.contains("`measure`") && error.contains(real) && error.contains("serial"),
                "{error}"
            );
        }
        // A file may name the measure without the link: `--real` gives it.
        let file = RunConfig::parse("measure = \"operator\"\n", "my.toml").unwrap();
        assert!(file.measure_spec().is_err());
        // Recorded like every key, so a resume with another is refused.
        let full = serial("tracker:./cam")
            .for_behaviour(Behaviour::Walk)
            .unwrap();
        assert_eq!(RunConfig::parse(&full.to_toml(), "c").unwrap(), full);
        let other = serial("operator").for_behaviour(Behaviour::Walk).unwrap();
        let (key, _, _) = full.mismatch(&other).unwrap();
        assert_eq!(key, "measure");
    }

    #[test]
    fn real_specs_parse() {
        assert_eq!(
            RealSpec::parse("reality:worn-servos"),
            Ok(RealSpec::Reality("worn-servos".into()))
        );
        assert_eq!(
            RealSpec::parse("serial:/dev/ttyUSB0"),
            Ok(RealSpec::Serial("/dev/ttyUSB0".into()))
        );
        assert_eq!(RealSpec::parse("operator"), Ok(RealSpec::Operator));
        assert!(RealSpec::parse("serial:").is_err());
        assert!(RealSpec::parse("robot").is_err());
        assert_eq!(RealSpec::Serial("/p".into()).to_string(), "serial:/p");
    }
}
