//! The run's configuration file: [`RunConfig`], its keys with their
//! defaults and documentation, and [`RealSpec`], where its real trials come
//! from. Why each default is what it is: the [`super`] module's documentation
//! and each key's own text.

use std::fmt::Write as _;
use std::path::Path;

use fuzzy_nostd::Behaviour;
use serde::Deserialize;

use crate::HostError;
use crate::choice::Choice;
use crate::correction::{ModelKind, Noise};
use crate::ga::GaConfig;
use crate::grounding::GroundingConfig;
use crate::interleave::{BestFrom, InterleaveConfig, Recentre, RepeatRule, table_i_rounds};
use crate::measure::MeasureSpec;
use crate::search::Search;
use crate::space::SearchSpace;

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
    /// Simulated trials per real trial at each point of a grounding fit.
    pub grounding_replicates: usize,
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
            grounding_replicates: GroundingConfig::default().replicates,
        }
    }
}

/// The default `h`: simulated generations before each of the 2 real
/// evaluations. The paper's 5 leave CMA-ES too few generations to climb the
/// randomised simulation between real evaluations
/// (docs/experiments/learn-defaults/); 2 rounds of 20 walked further than 4
/// of 10 with the same trials (docs/experiments/recentre-and-rounds/); and
/// 60 generations before each walk further than 40. 100 walked further
/// still before the restart and the recentre were the defaults; on top of
/// them they walk 1.04x / 1.14x / 0.93x as far (t = 0.54) for twice the
/// time, past 2 minutes on this 2-core machine
/// (docs/experiments/more-generations/).
const H_DEFAULT: usize = 60;

/// The default `restart_step`: CMA-ES restarts with a step of 0.1 of each
/// parameter's range when its widest axis has shrunk below it
/// (docs/experiments/restarts/).
const RESTART_STEP_DEFAULT: f64 = 0.1;

/// The most fresh trials `remeasure` may ask for.
const MAX_REMEASURE: usize = 100;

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
                replicates: self.grounding_replicates,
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
                      100, with the restart and the recentre of the defaults, walked \
                      1.04x / 1.14x / 0.93x as far as 60 (t = 0.54) and takes `learn walk` \
                      past 2 minutes on a 2-core machine.",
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
                      The default, the first 2 s, misses the end position and is smooth \
                      enough to identify knobs: the whole 20-s walk fits the fitness itself, \
                      but a walk is chaotic and its loss so rough that its fit identified \
                      none on the recovery stand-in, where 2 s named servo strength or torso \
                      mass within 20 % on 11 seeds of 20 (docs/experiments/grounding-recovery). \
                      At least 1.",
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
                name: "grounding_replicates",
                value: self.grounding_replicates.to_string(),
                doc: "With model = \"grounded\": simulated trials per real trial at each \
                      point of a fit. 1: one trial of the knobs without trial-to-trial \
                      changes. More: each placed by hand as the learning simulation places \
                      its robots, and the real trial judged by their mean and spread (a \
                      synthetic likelihood): a walk is chaotic, so one trial's fall time and \
                      sway move by a step with a hair's change of a knob, and the loss of \
                      one simulated trial is rough. Each multiplies the fit's cost. 1 to 16.",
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
            ("grounding_replicates = 0\n", "grounding_replicates"),
            ("grounding_replicates = 17\n", "grounding_replicates"),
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
