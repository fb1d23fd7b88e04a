//! `gaitlab experiment one-d [--seeds N] [--first-seed S] [--model M]...
//! [--sigma S] [--h H] [--rounds R] [--real-count K] [--start X] [--out DIR]`
//! and `gaitlab experiment walk|kick [--config FILE] [--real reality:NAME]
//! [--seeds N] [--first-seed S] [--model M]... [--out DIR]`: the paper's
//! experiments, with tables and plots; `gaitlab experiment ceiling|fidelity
//! walk|kick [--config FILE] [--real reality:NAME] [--trials|--gaits N]
//! [--out DIR]`: the yardsticks of the stand-in robot; `gaitlab experiment
//! plot DIR` draws a robot experiment's figures again from its
//! `comparison.json`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fuzzy_nostd::Behaviour;
use gaitlab_host::HostError;
use gaitlab_host::correction::ModelKind;
use gaitlab_host::evaluator::SimEvaluator;
use gaitlab_host::experiment::ceiling::{self, CeilingConfig, Optimiser};
use gaitlab_host::experiment::fidelity::{self, FidelityConfig};
use gaitlab_host::experiment::one_d::{self, OneDConfig};
use gaitlab_host::experiment::robot::{self, CeilingReference, RobotConfig};
use gaitlab_host::interleave::{EvaluationEvent, Observer};
use gaitlab_host::param_file::ParamFile;
use gaitlab_host::run::{RealSpec, RunConfig};
use gaitlab_sim::{Environment, Simulator};
use indicatif::{ProgressBar, ProgressStyle};

use crate::{args, output};

/// Arguments of `gaitlab experiment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which experiment.
    #[command(subcommand)]
    pub experiment: Experiment,
}

/// The experiments.
#[derive(Debug, clap::Subcommand)]
pub enum Experiment {
    /// The paper's 1-D example (Fig. 2 and 3): interleaved learning with each
    /// correction model against a real-only and a sim-only GA, over many seeds.
    OneD(OneDArgs),
    /// The paper's robot experiment (section V, Fig. 7): interleaved
    /// learning of walking against a real-only GA and a sim-only learner
    /// (the config's `search`) with the same 40 real trials, on a reality
    /// profile, over many seeds.
    Walk(RobotArgs),
    /// The same experiment for kicking.
    Kick(RobotArgs),
    /// The ceiling: the best gait a long search (CMA-ES by default) finds
    /// directly on the stand-in robot, re-measured on fresh trials.
    Ceiling(CeilingArgs),
    /// How well the learning simulation predicts the stand-in robot: rank
    /// correlation of F_S and F_R over gaits drawn as the learner's initial
    /// population, the default's and the sim-only optimum's F_R / F_S, and
    /// the trial-to-trial noise.
    Fidelity(FidelityArgs),
    /// Draw the figures of a robot experiment's folder again from its
    /// comparison.json (no trial is run) and rewrite its README.md.
    Plot(PlotArgs),
    /// Join the folders of one robot experiment split by seed
    /// (`--first-seed`/`--seeds`, e.g. one per machine or job) into the
    /// table and figures of a single run over all their seeds.
    Merge(MergeArgs),
}

/// Where the ceiling and fidelity experiments run: the learner's
/// configuration and the stand-in robot.
#[derive(Debug, clap::Args)]
pub struct StandInArgs {
    /// The behaviour.
    #[arg(value_parser = args::behaviour())]
    pub behaviour: Behaviour,
    /// The learner's constants: a `gaitlab learn` configuration file (GA
    /// operators, seed, simulation). [default: the built-in defaults]
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The reality profile standing in for the robot: reality:NAME
    /// (worn-servos, slippery-floor, heavy-battery or a profile file).
    /// [default: the config's `real`]
    #[arg(long, value_name = "EVALUATOR")]
    pub real: Option<String>,
    /// The folder to write into (created; must be new or empty).
    /// [default: runs/EXPERIMENT-BEHAVIOUR-YYYYMMDD-HHMMSS]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Arguments of `gaitlab experiment ceiling`.
#[derive(Debug, clap::Args)]
pub struct CeilingArgs {
    /// Behaviour, configuration, robot and output folder.
    #[command(flatten)]
    pub on: StandInArgs,
    /// Real trials each search spends (then its 5 finalists, its final mean
    /// and the start x 8, the best 3 of them by mean less one standard
    /// error x 12 more, and 20 final trials of the best of those).
    #[arg(long, default_value_t = CeilingConfig::DEFAULT_TRIALS)]
    pub trials: usize,
    /// The optimiser: CMA-ES, or the paper's GA with every trial real.
    #[arg(long, default_value = "cmaes", value_parser = args::optimiser())]
    pub optimiser: Optimiser,
    /// CMA-ES's initial step size, as a fraction of each parameter's range;
    /// repeatable, one search of --trials each, the ceiling the best of
    /// them. [default: 0.05 and 0.1]
    #[arg(long = "sigma", value_name = "SIGMA")]
    pub sigmas: Vec<f64>,
    /// Start every search from this gait (a parameter file of the
    /// behaviour: a run's `best.toml`, a ceiling's `ceiling.toml`) instead
    /// of the defaults: to climb on from the best gait known when a
    /// learner has walked farther than the ceiling. [default: the defaults]
    #[arg(long, value_name = "FILE")]
    pub from: Option<PathBuf>,
}

/// Arguments of `gaitlab experiment fidelity`.
#[derive(Debug, clap::Args)]
pub struct FidelityArgs {
    /// Behaviour, configuration, robot and output folder.
    #[command(flatten)]
    pub on: StandInArgs,
    /// Gaits drawn, each tried once in simulation and once on the robot.
    #[arg(long, default_value_t = 200)]
    pub gaits: usize,
}

/// Arguments of `gaitlab experiment plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// The folder of `gaitlab experiment walk|kick` (it holds comparison.json).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
}

/// Arguments of `gaitlab experiment merge`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "For example, two machines run `gaitlab experiment walk --first-seed 0 \
    --seeds 5 --out a` and `... --first-seed 5 --seeds 5 --out b`; `gaitlab experiment \
    merge a b --out all` then writes what `--seeds 10` would have. Folders of different \
    experiments (another robot, learner configuration, models or ceiling) or sharing a \
    seed are refused."
)]
pub struct MergeArgs {
    /// The folders of `gaitlab experiment walk|kick` to join.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// The folder to write into (created; must be new or empty).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Arguments of `gaitlab experiment walk|kick`; the defaults are the
/// paper's budget (those of `gaitlab learn`).
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Each seed runs every interleaved model, the real-only GA and the \
    sim-only learner (breeding as the config's `search`: the GA or CMA-ES), then re-measures each run's X* and the default gait on 5 fresh real \
    trials: about 11,600 simulated and 370 real trials per seed with the defaults (and the \
    grounding fits' short ones). The \
    table (best real fitness, X* re-measured, speed-up over real-only, the F_S - F_R gap \
    at the returned individual; with --ceiling, the best model's share of the default \
    gait and of the ceiling), figures and data go to the output folder."
)]
pub struct RobotArgs {
    /// The learner's constants: a `gaitlab learn` configuration file (its
    /// `seed` and `model` are replaced by --first-seed/--seeds and --model).
    /// [default: the built-in defaults]
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The reality profile standing in for the robot: reality:NAME
    /// (worn-servos, slippery-floor, heavy-battery or a profile file).
    /// Overrides the config's `real`. [default: reality:heavy-battery]
    #[arg(long, value_name = "EVALUATOR")]
    pub real: Option<String>,
    /// Number of seeds (runs per method).
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// The first run seed.
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Correction models to compare (repeatable): paper, sequential,
    /// interpolating, calibrated, cautious, grounded (interpolating on a
    /// simulation fitted to the real trials' telemetry). [default: all]
    #[arg(long = "model", value_name = "MODEL", value_parser = model())]
    pub models: Vec<ModelKind>,
    /// The robot's ceiling, the `ceiling.json` of `gaitlab experiment
    /// ceiling` on the same robot and behaviour: the table then shows the
    /// learners' re-measured result as a share of it.
    #[arg(long, value_name = "FILE")]
    pub ceiling: Option<PathBuf>,
    /// The folder to write into (created; must be new or empty).
    /// [default: runs/experiment-BEHAVIOUR-YYYYMMDD-HHMMSS]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Arguments of `gaitlab experiment one-d`; the defaults are the paper's.
#[derive(Debug, clap::Args)]
pub struct OneDArgs {
    /// Number of seeds (runs per method).
    #[arg(long, default_value_t = 20)]
    pub seeds: u64,
    /// The first run seed.
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Correction models to compare (repeatable): paper, sequential,
    /// interpolating, calibrated, cautious (`grounded` fits a simulation's
    /// physics, which the 1-D example has not). [default: all of these; the
    /// figures use interpolating when it is compared, else the first]
    #[arg(long = "model", value_name = "MODEL", value_parser = model())]
    pub models: Vec<ModelKind>,
    /// Kernel width σ in x units.
    #[arg(long, default_value_t = 0.6, allow_negative_numbers = true)]
    pub sigma: f64,
    /// Mutation step in x units.
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    pub step: f64,
    /// Simulated generations per real evaluation.
    #[arg(long, default_value_t = 10)]
    pub h: usize,
    /// Number of real evaluations.
    #[arg(long, default_value_t = 25)]
    pub rounds: usize,
    /// Individuals measured for real per evaluation.
    #[arg(long, default_value_t = 10)]
    pub real_count: usize,
    /// Individuals per generation.
    #[arg(long, default_value_t = 10)]
    pub population: usize,
    /// Start every GA around this x (mutation noise) instead of uniformly
    /// over [-20, 20].
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub start: Option<f64>,
    /// Spend the first real evaluation on the initial population, before any
    /// simulated generation (a variant; the paper simulates h generations first).
    #[arg(long)]
    pub real_first: bool,
    /// The folder to write into (created; must be new or empty).
    /// [default: runs/one-d-YYYYMMDD-HHMMSS]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

fn model() -> impl clap::builder::TypedValueParser<Value = ModelKind> {
    use clap::builder::{PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(ModelKind::ALL.map(ModelKind::name)).try_map(|name: String| {
        ModelKind::from_name(&name).ok_or_else(|| format!("unknown model `{name}`"))
    })
}

/// Runs `gaitlab experiment`.
pub fn run(args: &Args) -> Result<()> {
    match &args.experiment {
        Experiment::OneD(a) => one_d(a),
        Experiment::Walk(a) => robot_experiment(Behaviour::Walk, a),
        Experiment::Kick(a) => robot_experiment(Behaviour::Kick, a),
        Experiment::Ceiling(a) => ceiling_experiment(a),
        Experiment::Fidelity(a) => fidelity_experiment(a),
        Experiment::Merge(a) => merge(a),
        Experiment::Plot(a) => {
            let command = format!("gaitlab experiment plot {}", a.dir.display());
            let files = robot::replot(&a.dir, &command)?;
            let list: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
            output::stdout(&format!("{}\n", list.join("\n")))
                .context("cannot write to standard output")
        }
    }
}

/// The stand-in robot `learner.real` names, refused before any trial unless
/// it is a reality profile: `trials` real trials (per seed) are far too many
/// for a robot on a bench or an operator.
fn stand_in(learner: &RunConfig, simulator: &Simulator, trials: usize) -> Result<Environment> {
    let profile = match learner.real_spec()? {
        RealSpec::Reality(name) => Environment::named(&name)
            .with_context(|| format!("the real evaluator `reality:{name}`"))?,
        other => bail!(
            "`{other}`: the experiment runs about {trials} real trials (per seed), so it takes a \
             reality profile (--real reality:NAME); learn on the robot with `gaitlab learn`"
        ),
    };
    simulator.check(&profile)?;
    Ok(profile)
}

/// The learner's configuration with `--real` applied, checked for `behaviour`.
fn learner_config(behaviour: Behaviour, args: &StandInArgs) -> Result<RunConfig> {
    let mut learner = match &args.config {
        Some(path) => RunConfig::read(path)?,
        None => RunConfig::default(),
    };
    if let Some(real) = &args.real {
        learner.real = real.clone();
    }
    learner.check_identity(behaviour)?;
    learner.validate()?;
    // `measure` is for a robot over serial, which an experiment refuses.
    learner.measure_spec()?;
    Ok(learner)
}

fn progress(total: u64, prefix: String) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} trials, {elapsed} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(prefix);
    bar
}

/// The learning simulation the learner's config names, checked.
fn learning_simulation(learner: &RunConfig, simulator: &Simulator) -> Result<Environment> {
    let environment = Environment::named(&learner.simulation)
        .with_context(|| format!("the config's `simulation` = {:?}", learner.simulation))?;
    simulator.check(&environment)?;
    Ok(environment)
}

/// Prints an experiment's table and where its folder is.
fn print_table(table: String, dir: &Path) -> Result<()> {
    output::stdout(&format!("{table}\nwrote {}\n", dir.display()))
        .context("cannot write to standard output")
}

fn output_dir(out: &Option<PathBuf>, name: &str, behaviour: Behaviour) -> Result<PathBuf> {
    let dir = match out {
        Some(dir) => dir.clone(),
        None => Path::new("runs").join(format!("{name}-{}-{}", behaviour.name(), timestamp())),
    };
    prepare(&dir)?;
    Ok(dir)
}

fn ceiling_experiment(args: &CeilingArgs) -> Result<()> {
    let behaviour = args.on.behaviour;
    let space = gaitlab_host::space::SearchSpace::from_schema(&behaviour.schema());
    let config = CeilingConfig {
        trials: args.trials,
        optimiser: args.optimiser,
        sigmas: if args.sigmas.is_empty() {
            CeilingConfig::DEFAULT_SIGMAS.to_vec()
        } else {
            args.sigmas.clone()
        },
        start: match &args.from {
            Some(path) => {
                let gait = ParamFile::read_as(behaviour, path)?;
                let values: Vec<f64> = gait.values().iter().map(|&v| f64::from(v)).collect();
                Some(ceiling::Start {
                    name: path.display().to_string(),
                    x: space.to_unit(&values),
                })
            }
            None => None,
        },
        ..CeilingConfig::new(learner_config(behaviour, &args.on)?)
    };
    config.validate()?;
    let simulator = Simulator::robovie_m()?;
    let profile = stand_in(&config.learner, &simulator, config.real_trials())?;
    let dir = output_dir(&args.on.out, "ceiling", behaviour)?;
    let bar = progress(
        config.real_trials() as u64,
        format!("ceiling {}", behaviour.name()),
    );
    let mut real = SimEvaluator::new(simulator, profile, behaviour);
    let found = ceiling::search(
        &config,
        &space,
        &mut real,
        &mut Counter { bar: bar.clone() },
    )?;
    bar.finish_and_clear();
    let command: Vec<String> = std::env::args().collect();
    ceiling::write(&found, behaviour, &dir, &command.join(" "))?;
    print_table(found.table(behaviour.fitness_unit()), &dir)
}

fn fidelity_experiment(args: &FidelityArgs) -> Result<()> {
    let behaviour = args.on.behaviour;
    let config = FidelityConfig {
        gaits: args.gaits,
        ..FidelityConfig::new(learner_config(behaviour, &args.on)?)
    };
    config.validate()?;
    let space = gaitlab_host::space::SearchSpace::from_schema(&behaviour.schema());
    let (sim_trials, real_trials) = config.trials(&space)?;
    let simulator = Simulator::robovie_m()?;
    let profile = stand_in(&config.learner, &simulator, real_trials)?;
    let environment = learning_simulation(&config.learner, &simulator)?;
    let dir = output_dir(&args.on.out, "fidelity", behaviour)?;
    eprintln!(
        "fidelity {}: {sim_trials} simulated and {real_trials} real trials",
        behaviour.name()
    );
    let mut sim = SimEvaluator::new(simulator.clone(), environment, behaviour);
    let mut real = SimEvaluator::new(simulator, profile, behaviour);
    let measured = fidelity::measure(&config, &space, &mut sim, &mut real)?;
    let command: Vec<String> = std::env::args().collect();
    fidelity::write(&measured, behaviour, &dir, &command.join(" "))?;
    print_table(measured.table(behaviour.fitness_unit()), &dir)
}

fn robot_experiment(behaviour: Behaviour, args: &RobotArgs) -> Result<()> {
    let mut learner = match &args.config {
        Some(path) => RunConfig::read(path)?,
        None => RunConfig::default(),
    };
    if let Some(real) = &args.real {
        learner.real = real.clone();
    }
    // `measure` is for a robot over serial, which an experiment refuses.
    learner.measure_spec()?;
    let ceiling = match &args.ceiling {
        Some(path) => Some(CeilingReference::read(path, behaviour, &learner.real)?),
        None => None,
    };
    let config = RobotConfig {
        behaviour,
        learner,
        models: if args.models.is_empty() {
            ModelKind::ALL.to_vec()
        } else {
            args.models.clone()
        },
        first_seed: args.first_seed,
        seeds: args.seeds,
        ceiling,
    };
    // Check everything before creating anything.
    config.validate()?;
    let simulator = Simulator::robovie_m()?;
    let profile = stand_in(&config.learner, &simulator, config.trials_per_seed()?.1)?;
    let environment = learning_simulation(&config.learner, &simulator)?;
    let dir = output_dir(&args.out, "experiment", behaviour)?;

    let (sim_trials, real_trials) = config.trials_per_seed()?;
    let total = (sim_trials + real_trials) as u64 * config.seeds;
    let bar = progress(total, format!("experiment {}", behaviour.name()));
    let mut sim = SimEvaluator::new(simulator.clone(), environment, behaviour);
    let grounds = config.models.iter().any(|m| m.grounds());
    let mut real = SimEvaluator::new(simulator, profile, behaviour).with_telemetry(grounds);
    let comparison = robot::compare(
        &config,
        &mut sim,
        &mut real,
        &mut Counter { bar: bar.clone() },
    )?;
    bar.finish_and_clear();
    let command: Vec<String> = std::env::args().collect();
    robot::write(&comparison, &dir, &command.join(" "))?;
    print_table(comparison.table(), &dir)
}

fn merge(args: &MergeArgs) -> Result<()> {
    let parts = args
        .dirs
        .iter()
        .map(|dir| robot::read(dir).with_context(|| format!("the part `{}`", dir.display())))
        .collect::<Result<Vec<_>>>()?;
    let merged = robot::merge(parts)?;
    prepare(&args.out)?;
    let command: Vec<String> = std::env::args().collect();
    robot::write(&merged, &args.out, &command.join(" "))?;
    print_table(merged.table(), &args.out)
}

/// Counts the experiment's trials on a progress bar.
struct Counter {
    bar: ProgressBar,
}

impl Observer for Counter {
    fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
        self.bar.inc(events.len() as u64);
        Ok(())
    }
}

fn one_d(args: &OneDArgs) -> Result<()> {
    let config = OneDConfig {
        population: args.population,
        step: args.step,
        sigma: args.sigma,
        h: args.h,
        rounds: args.rounds,
        real_count: args.real_count,
        start: args.start,
        real_first: args.real_first,
        models: if args.models.is_empty() {
            OneDConfig::all_models()
        } else {
            args.models.clone()
        },
        first_seed: args.first_seed,
        seeds: args.seeds,
    };
    // Check the configuration before creating anything.
    config.validate()?;
    let dir = match &args.out {
        Some(dir) => dir.clone(),
        None => Path::new("runs").join(format!("one-d-{}", timestamp())),
    };
    prepare(&dir)?;
    let command: Vec<String> = std::env::args().collect();
    let report = one_d::run(&config, &dir, &command.join(" "))?;
    print_table(report.comparison.table(), &dir)
}

/// Creates `dir`, refusing one that holds anything (nothing is overwritten).
fn prepare(dir: &Path) -> Result<()> {
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read the output folder `{}`", dir.display()))?;
        if entries.next().is_some() {
            bail!(
                "the output folder `{}` is not empty; give a new one with --out",
                dir.display()
            );
        }
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the output folder `{}`", dir.display()))
}

/// The current UTC time as `YYYYMMDD-HHMMSS`.
pub(crate) fn timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    // Howard Hinnant's civil-from-days.
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_compact_utc() {
        let t = timestamp();
        assert_eq!(t.len(), "20261213-205800".len(), "{t}");
        assert!(t.starts_with("20"), "{t}");
        assert_eq!(&t[8..9], "-");
    }

    #[test]
    fn a_non_empty_output_folder_is_refused() {
        let dir = std::env::temp_dir().join(format!("gaitlab-exp-{}", std::process::id()));
        prepare(&dir).unwrap();
        prepare(&dir).unwrap(); // empty: fine
        std::fs::write(dir.join("keep.txt"), "mine").unwrap();
        let error = prepare(&dir).unwrap_err().to_string();
        assert!(error.contains("not empty"), "{error}");
        assert_eq!(
            std::fs::read_to_string(dir.join("keep.txt")).unwrap(),
            "mine"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
