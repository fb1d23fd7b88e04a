//! `gaitlab learn walk|kick [--config FILE] [--real reality:NAME|serial:PORT|operator|tracker:COMMAND]
//! [--measure robot|operator|tracker:COMMAND] [--seed N] [--out DIR] [--resume DIR]
//! [--print-config]`: the main job.
//! Learns a gait with Table I (simulated generations interleaved with a few
//! real trials and a correction of the simulated fitness) into a run
//! folder, and resumes a run that was killed.
//!
//! The real trials come from a reality profile (the default:
//! `reality:worn-servos`), a robot over the serial protocol ([`SerialRobot`]
//! here, where the protocol client is), or an operator at the keyboard
//! ([`OperatorEvaluator`]). The library does the rest
//! ([`gaitlab_host::run`]). The real-robot loop composes them: with
//! `--real serial:PORT --measure operator|tracker:COMMAND` gaitlab uploads
//! and starts each trial on the robot, and the operator or the command
//! measures it ([`gaitlab_host::measure`]).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fuzzy_nostd::Behaviour;
use gaitlab_host::HostError;
use gaitlab_host::evaluator::{Candidate, Evaluation, Evaluator, SimEvaluator, TrialRecord};
use gaitlab_host::evaluator::{RobotEnd, RobotReport, Telemetry};
use gaitlab_host::interleave::{EvaluationEvent, Observer, Role};
use gaitlab_host::journal::{Entry, Journal};
use gaitlab_host::measure::{self, MeasureSpec};
use gaitlab_host::operator::{Operator, OperatorEvaluator, write_trial_params};
use gaitlab_host::run::{
    self, ExtraFigure, RealSpec, ResultContext, RunConfig, RunFolder, files, param_file,
};
use gaitlab_host::tracker::{Tracker, TrackerEvaluator, TrackerTrial};
use gaitlab_render::{Animation, Replay};
use gaitlab_sim::{Environment, Gait, Settings, Simulator, Trace};
use indicatif::{ProgressBar, ProgressStyle};
use onboard_protocol::host::Client;
use onboard_protocol::{TrialEnd, TrialReport};
use serialport::SerialPort;

use crate::emulated::robot_fitness;
use crate::{args, output};

/// Arguments of `gaitlab learn`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = format!(
        "With no options: the built-in defaults (the paper's robot experiment, {}) with \
        --real reality:heavy-battery, into runs/learn-BEHAVIOUR-TIMESTAMP. `--print-config` \
        prints every configuration key with its documentation. A run killed at any moment \
        (Ctrl-C, kill -9) continues with `--resume DIR`.",
        RunConfig::defaults_in_words()
    )
)]
pub struct Args {
    /// The behaviour: walk or kick (with --resume it may be left out: the
    /// run folder records it).
    #[arg(value_parser = args::behaviour(), required_unless_present = "resume")]
    pub behaviour: Option<Behaviour>,
    /// A run configuration (TOML; every key optional, unknown keys refused).
    /// [default: the built-in defaults, see --print-config]
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Where the real trials run: reality:NAME (a reality profile standing
    /// in for the robot: worn-servos, slippery-floor, heavy-battery or a
    /// profile file), serial:PORT (a robot, or `gaitlab robot emulate`, over
    /// the serial link, measured as --measure says), operator (you put each
    /// parameter set on the robot, run the trial and type what you
    /// measured) or tracker:COMMAND (a command of yours runs or measures
    /// each trial and prints `x y` in mm, or `f`; see `gaitlab learn
    /// --print-config`). Overrides the config's `real`.
    /// [default: reality:heavy-battery]
    #[arg(long, value_name = "EVALUATOR")]
    pub real: Option<String>,
    /// How the trials of --real serial:PORT are measured: robot (the
    /// robot's own report; it needs a tracker on the robot, as `gaitlab
    /// robot emulate` has), operator (gaitlab uploads and starts each
    /// trial, you type the end position or the goal time) or
    /// tracker:COMMAND (the command measures each trial after the robot ran
    /// it). Needed to learn kicking over serial. Overrides the config's
    /// `measure`. [default: robot]
    #[arg(long, value_name = "HOW")]
    pub measure: Option<String>,
    /// The run seed (overrides the config's `seed`). [default: 0]
    #[arg(long)]
    pub seed: Option<u64>,
    /// The run folder to create (new or empty; nothing is overwritten).
    /// [default: runs/learn-BEHAVIOUR-YYYYMMDD-HHMMSS]
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the killed run in DIR: trials in its journal are not run
    /// again, and the result is the one an uninterrupted run gives. Options
    /// given with it must agree with the run's config.toml (a serial port
    /// may change).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Print the effective configuration, every key documented, and exit.
    #[arg(long)]
    pub print_config: bool,
}

/// Runs `gaitlab learn`.
pub fn run(args: &Args) -> Result<()> {
    // The run folder of --resume, opened once: its config.toml records the
    // behaviour and the options the run was started with.
    let resumed = args.resume.as_deref().map(RunFolder::open).transpose()?;
    let recorded = resumed.as_ref().map(|(_, config)| config);
    let behaviour = behaviour(args, recorded)?;
    let requested = requested_config(args, behaviour, recorded)?;
    if args.print_config {
        return output::stdout(&requested.to_toml()).context("cannot write to standard output");
    }
    let command = command_line();
    match resumed {
        None => {
            let real = requested.real_spec()?;
            let measure = requested.measure_spec()?;
            refuse_unsupported(behaviour, &real, &measure)?;
            let dir = match &args.out {
                Some(dir) => dir.clone(),
                None => Path::new("runs").join(format!(
                    "learn-{}-{}",
                    behaviour.name(),
                    super::experiment::timestamp()
                )),
            };
            // Everything is checked (and a robot reached) before the
            // folder is created.
            let mut evaluators =
                Evaluators::build(&requested, behaviour, (&real, &measure), &dir, 0)?;
            let (folder, mut journal) = RunFolder::create(&dir, &requested)?;
            learn(
                &folder,
                &requested,
                behaviour,
                &mut evaluators,
                &mut journal,
                &[],
                &command,
            )
        }
        Some((folder, recorded)) => {
            let dir = folder.dir();
            recorded.check_identity(behaviour)?;
            let mut session = recorded.clone();
            let refused = |(key, recorded, requested): (&'static str, String, String)| {
                HostError::RunMismatch {
                    key,
                    recorded,
                    requested,
                    hint: format!(
                        "resume with the options of the run (its {}), or start a new run with \
                         --out",
                        files::CONFIG
                    ),
                }
            };
            if let Some(mismatch) = recorded.mismatch(&requested) {
                let port_only = mismatch.0 == "real"
                    && matches!(
                        (recorded.real_spec()?, requested.real_spec()?),
                        (RealSpec::Serial(_), RealSpec::Serial(_))
                    );
                if !port_only {
                    return Err(refused(mismatch).into());
                }
                session.real = requested.real.clone();
                // Another port, and nothing else: the keys after `real`
                // (`measure`, `slot`, ...) must still agree.
                if let Some(mismatch) = session.mismatch(&requested) {
                    return Err(refused(mismatch).into());
                }
            }
            if folder.is_finished() {
                let text = format!(
                    "the run in {} is finished: see {}\n",
                    dir.display(),
                    folder.path(files::SUMMARY).display()
                );
                return output::stdout(&text).context("cannot write to standard output");
            }
            let real = session.real_spec()?;
            let measure = session.measure_spec()?;
            refuse_unsupported(behaviour, &real, &measure)?;
            let journal_path = folder.path(files::JOURNAL);
            let (mut journal, entries) = if journal_path.exists() {
                Journal::resume(&journal_path)?
            } else {
                // Killed between writing config.toml and creating the journal.
                (Journal::create(&journal_path)?, Vec::new())
            };
            let done = entries.iter().filter(|e| e.role == Role::Real).count();
            let mut evaluators =
                Evaluators::build(&session, behaviour, (&real, &measure), dir, done)?;
            eprintln!(
                "resuming {}: {} journaled trials ({done} real) are not run again",
                dir.display(),
                entries.len()
            );
            learn(
                &folder,
                &recorded,
                behaviour,
                &mut evaluators,
                &mut journal,
                &entries,
                &command,
            )
        }
    }
}

/// The behaviour named on the command line, or else the one `recorded` (the
/// configuration of the `--resume` run folder) records; clap requires one
/// of the two.
fn behaviour(args: &Args, recorded: Option<&RunConfig>) -> Result<Behaviour> {
    if let Some(behaviour) = args.behaviour {
        return Ok(behaviour);
    }
    let (Some(dir), Some(recorded)) = (&args.resume, recorded) else {
        bail!("name the behaviour: gaitlab learn walk|kick");
    };
    match recorded.behaviour.as_deref().map(Behaviour::from_name) {
        Some(Some(behaviour)) => Ok(behaviour),
        Some(None) | None => bail!(
            "the run in {} records no behaviour this build knows (its {} says {:?}); resume it \
             as `gaitlab learn walk|kick --resume {}`",
            dir.display(),
            files::CONFIG,
            recorded.behaviour.as_deref().unwrap_or("nothing"),
            dir.display()
        ),
    }
}

/// The configuration the options ask for: the file's (or the defaults),
/// with `--seed` and `--real` applied, for the behaviour. Resuming without
/// `--config` asks for the run's own configuration, `recorded`.
fn requested_config(
    args: &Args,
    behaviour: Behaviour,
    recorded: Option<&RunConfig>,
) -> Result<RunConfig> {
    let mut config = match (&args.config, recorded) {
        (Some(path), _) => {
            let (config, changed) = RunConfig::read(path)?.as_run();
            if !changed.is_empty() {
                let keys: Vec<String> = changed
                    .iter()
                    .map(|(key, value)| format!("{key} = {value}"))
                    .collect();
                eprintln!(
                    "{}: model = \"paper\" is Table I in full: it runs with {}, whatever the \
                     file or the defaults say",
                    path.display(),
                    keys.join(", ")
                );
            }
            config
        }
        // A recorded run resumes as it was made.
        (None, Some(recorded)) => recorded.clone(),
        (None, None) => RunConfig::default(),
    };
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    if let Some(real) = &args.real {
        RealSpec::parse(real).map_err(|message| anyhow::anyhow!("--real: {message}"))?;
        config.real = real.clone();
    }
    if let Some(measure) = &args.measure {
        MeasureSpec::parse(measure)
            .map_err(|message| anyhow::anyhow!("--measure (the config's `measure`): {message}"))?;
        config.measure = measure.clone();
    }
    Ok(config.for_behaviour(behaviour)?)
}

/// Refuses what the real evaluator cannot measure: a kick over serial from
/// the robot's own report (it does not report the goal).
fn refuse_unsupported(behaviour: Behaviour, real: &RealSpec, measure: &MeasureSpec) -> Result<()> {
    if behaviour == Behaviour::Kick
        && matches!(real, RealSpec::Serial(_))
        && *measure == MeasureSpec::Robot
    {
        bail!(
            "cannot learn kicking from the robot's own report over serial: a kick's fitness \
             needs the time of the goal, which the robot does not report; add --measure \
             operator (gaitlab starts each kick, you type the time) or --measure \
             tracker:COMMAND, or use --real reality:NAME"
        );
    }
    Ok(())
}

fn command_line() -> String {
    let mut words: Vec<String> = std::env::args().skip(1).collect();
    words.insert(0, "gaitlab".to_owned());
    words.join(" ")
}

/// The simulation and the real evaluator of a run, and the progress bar
/// they report to.
struct Evaluators {
    sim: SimEvaluator,
    real: Box<dyn Evaluator>,
    bar: ProgressBar,
}

impl Evaluators {
    /// Builds them; `done` real trials are already in the journal.
    fn build(
        config: &RunConfig,
        behaviour: Behaviour,
        (real, measure): (&RealSpec, &MeasureSpec),
        dir: &Path,
        done: usize,
    ) -> Result<Evaluators> {
        let simulator = Simulator::robovie_m()?;
        let environment = Environment::named(&config.simulation)
            .with_context(|| format!("the config's `simulation` = {:?}", config.simulation))?;
        simulator.check(&environment)?;
        let real_total = config.rounds * config.real_count + config.remeasure;
        let total = (config.rounds * config.h + 1) * config.population + real_total;
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} trials, {elapsed} (eta {eta}) {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(format!("learn {}", behaviour.name()));
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let real: Box<dyn Evaluator> = match real {
            RealSpec::Reality(name) => {
                let profile = Environment::named(name)
                    .with_context(|| format!("the real evaluator `reality:{name}`"))?;
                simulator.check(&profile)?;
                // A few trials at a time (one per core), each few journaled
                // as they finish, as a robot's would be one by one.
                // Its accelerometer is journaled for a grounded simulation,
                // as a robot's telemetry would be.
                Box::new(
                    SimEvaluator::new(simulator.clone(), profile, behaviour)
                        .with_batch_limit(Some(cores))
                        .with_telemetry(config.model_kind().grounds()),
                )
            }
            RealSpec::Serial(port) => {
                let measurer = match measure {
                    MeasureSpec::Robot => Measurer::Robot,
                    MeasureSpec::Operator => {
                        if !std::io::stdin().is_terminal() {
                            eprintln!(
                                "note: --measure operator reads the measurements from standard \
                                 input"
                            );
                        }
                        Measurer::Operator(Operator::new(
                            std::io::stdin().lock(),
                            std::io::stderr(),
                        ))
                    }
                    MeasureSpec::Tracker(command) => Measurer::Tracker(Tracker::new(command)),
                };
                let trials = Trials {
                    dir: dir.join("trials"),
                    done,
                    total: real_total,
                };
                Box::new(SerialRobot::open(
                    port,
                    behaviour,
                    config.slot,
                    bar.clone(),
                    measurer,
                    trials,
                    config
                        .model_kind()
                        .grounds()
                        .then_some(GROUNDING_TELEMETRY_EVERY),
                )?)
            }
            RealSpec::Operator => {
                if !std::io::stdin().is_terminal() {
                    eprintln!("note: --real operator reads the measurements from standard input");
                }
                Box::new(Suspended {
                    inner: OperatorEvaluator::new(
                        behaviour,
                        std::io::stdin().lock(),
                        std::io::stderr(),
                        &dir.join("trials"),
                        done,
                        real_total,
                    ),
                    bar: bar.clone(),
                })
            }
            RealSpec::Tracker(command) => Box::new(Suspended {
                inner: TrackerEvaluator::new(behaviour, command, &dir.join("trials"), done),
                bar: bar.clone(),
            }),
        };
        Ok(Evaluators {
            sim: SimEvaluator::new(simulator, environment, behaviour),
            real,
            bar,
        })
    }
}

/// Runs the learner, then writes the results and prints the headline.
fn learn(
    folder: &RunFolder,
    config: &RunConfig,
    behaviour: Behaviour,
    evaluators: &mut Evaluators,
    journal: &mut Journal,
    entries: &[Entry],
    command: &str,
) -> Result<()> {
    let start = Instant::now();
    let labels = (evaluators.sim.label(), evaluators.real.label());
    eprintln!(
        "learning {} into {}: simulation {}, real trials on {} (Ctrl-C or a kill can be \
         resumed with --resume {})",
        behaviour.name(),
        folder.dir().display(),
        labels.0,
        labels.1,
        folder.dir().display()
    );
    let mut progress = Progress::new(evaluators.bar.clone(), config.rounds);
    let result = run::execute(
        config,
        behaviour,
        &mut evaluators.sim,
        evaluators.real.as_mut(),
        journal,
        entries,
        &mut progress,
    );
    evaluators.bar.finish_and_clear();
    let learned = result?;
    let (outcome, replayed) = (&learned.outcome, learned.replayed);
    let figure_start = Instant::now();
    let learning_seconds = figure_start.duration_since(start).as_secs_f64();
    let filmstrip = best_filmstrip(config, behaviour, folder, &outcome.returned.x)?;
    let context = ResultContext {
        behaviour,
        config,
        evaluators: labels,
        command,
        learning_seconds,
        figures: vec![filmstrip],
    };
    let headline = run::write_results(folder, &learned, &context)?;
    let unit = behaviour.fitness_unit();
    let dir = folder.dir().display();
    let best_real = match headline.best_real {
        Some(_) => format!(" ({dir}/{})", files::BEST_REAL),
        None => String::new(),
    };
    let mut text = format!(
        "best corrected fitness F_C {:.1} {unit} ({dir}/{}; its real fitness: {})\n\
         best real fitness F_R {}{best_real}\n",
        headline.best_corrected,
        files::BEST,
        headline.describe_returned(unit, "not measured"),
        headline.describe_best_real(unit),
    );
    if let Some(fresh) = &headline.remeasured {
        text += &format!("best.toml re-measured: {}\n", fresh.describe(unit));
    }
    if let Some(advice) = headline.advice() {
        text += &format!("note: {advice}\n");
    }
    if let Some((round, _)) = outcome.divergence {
        text += &format!(
            "warning: the correction diverged after real evaluation {} (see summary.md)\n",
            round + 1
        );
    }
    if let Some(last) = outcome.grounding.last() {
        let seconds: f64 = outcome.grounding.iter().map(|f| f.seconds).sum();
        let unidentified = last.unidentified_in_words();
        text += &format!(
            "grounding: {} fits in {seconds:.1} s of the learning's {:.1} s; the simulation as \
             fitted: {dir}/{}; not identified by the data {unidentified}\n",
            outcome.grounding.len(),
            learning_seconds,
            files::GROUNDED,
        );
    }
    text += &format!(
        "results and figures: {:.1} s (the filmstrip's two trials included)\n",
        figure_start.elapsed().as_secs_f64()
    );
    text += &format!(
        "{} simulated and {} real trials in {:.1} s{}\n\
         upload: gaitlab robot --port PORT upload --slot 0 {dir}/{}\n\
         summary: {dir}/{}\n",
        outcome.sim_trials,
        outcome.real_trials,
        start.elapsed().as_secs_f64(),
        if replayed.simulated + replayed.real > 0 {
            format!(
                " ({} simulated and {} real from the journal)",
                replayed.simulated, replayed.real
            )
        } else {
            String::new()
        },
        files::BEST,
        files::SUMMARY
    );
    output::stdout(&text).context("cannot write to standard output")
}

/// The filmstrip of `best.toml` (`x`): one trial in the learning
/// simulation and, when the real trials ran on a reality profile, one on
/// it (the robot the gait was learned for), one row each at the same
/// moments, with the caption that says what it shows.
fn best_filmstrip(
    config: &RunConfig,
    behaviour: Behaviour,
    folder: &RunFolder,
    x: &[f64],
) -> Result<ExtraFigure> {
    const SEED: u64 = 0;
    let values = param_file(behaviour, x)?.into_values();
    let gait = Gait::from_values(behaviour, &values)?;
    let simulator = Simulator::robovie_m()?;
    let settings = simulator.settings();
    let unit = behaviour.fitness_unit();
    let mut places = vec![(
        "the learning simulation",
        Environment::named(&config.simulation)?,
    )];
    if let RealSpec::Reality(name) = config.real_spec()? {
        places.push((
            "the robot, as the reality profile",
            Environment::named(&name)?,
        ));
    }
    let mut replays = Vec::new();
    let mut sentences = Vec::new();
    for (what, environment) in &places {
        let mut trace = Trace::default();
        let result = simulator.run_traced(&gait, environment, SEED, Some(&mut trace));
        let fall = result
            .fell_at_s
            .map_or(String::new(), |t| format!(", fell at {t:.1} s"));
        let title = format!(
            "{what} {}: {:.1} {unit}{fall}",
            environment.name, result.fitness
        );
        sentences.push(format!(
            "{what} `{}` ({:.1} {unit}{fall})",
            environment.name, result.fitness
        ));
        replays.push((title, Replay::new(simulator.model(), trace, &settings)?));
    }
    let options = gaitlab_render::Options {
        width: 256,
        height: 200,
        filmstrip_frames: 5,
        ..gaitlab_render::Options::default()
    };
    let animations = replays
        .iter()
        .map(|(_, r)| Animation::new(r, None, &options))
        .collect::<Result<Vec<_>, _>>()?;
    let rows: Vec<(&str, &Animation)> = replays
        .iter()
        .zip(&animations)
        .map(|((title, _), a)| (title.as_str(), a))
        .collect();
    let bytes = gaitlab_render::filmstrip_rows(&rows)?;
    let again = places
        .last()
        .map_or("nominal".to_owned(), |(_, e)| e.name.clone());
    let robot = if places.len() > 1 {
        String::new()
    } else {
        " The real trials did not run on a reality profile, so there is no simulated robot to \
         show the gait on; the journal has the robot's measurements."
            .to_owned()
    };
    Ok(ExtraFigure {
        title: format!("How {} moves", files::BEST),
        file: files::BEST_FILMSTRIP.to_owned(),
        bytes,
        caption: format!(
            "`{file}`: `{best}` (X*) in {places}, one row each, five moments of a {secs:.0}-s \
             trial (seed {SEED}) at the same times in each column; the corner of each panel \
             has the time and the fitness so far, the yellow line is the torso's trail.{robot} \
             The same trial as an animation: `gaitlab trial {name} --params {dir}/{best} \
             --profile {again} --seed {SEED} --render best.gif`.",
            file = files::BEST_FILMSTRIP,
            best = files::BEST,
            places = sentences.join(" and on "),
            secs = settings.trial_seconds(behaviour),
            name = behaviour.name(),
            dir = folder.dir().display(),
        ),
    })
}

/// The progress bar as an observer: one step per trial, the best real
/// fitness so far as its message, and a line per real evaluation.
struct Progress {
    bar: ProgressBar,
    rounds: usize,
    round: usize,
    best_sim: f64,
    best_real: f64,
    last_real_iteration: Option<usize>,
}

impl Progress {
    fn new(bar: ProgressBar, rounds: usize) -> Self {
        Progress {
            bar,
            rounds,
            round: 0,
            best_sim: f64::NEG_INFINITY,
            best_real: f64::NEG_INFINITY,
            last_real_iteration: None,
        }
    }

    fn message(&self) -> String {
        let show = |v: f64| {
            if v.is_finite() {
                format!("{v:.0}")
            } else {
                "-".to_owned()
            }
        };
        format!(
            "real evaluations {}/{}, best F_S {}, best F_R {}",
            self.round,
            self.rounds,
            show(self.best_sim),
            show(self.best_real)
        )
    }
}

impl Observer for Progress {
    fn evaluated(&mut self, events: &[EvaluationEvent<'_>]) -> Result<(), HostError> {
        for e in events {
            let f = e.evaluation.fitness;
            match e.role {
                Role::Simulated if !e.evaluation.fell => self.best_sim = self.best_sim.max(f),
                Role::Real => {
                    if self.last_real_iteration != Some(e.iteration) {
                        self.last_real_iteration = Some(e.iteration);
                        self.round += 1;
                    }
                    if !e.evaluation.fell {
                        self.best_real = self.best_real.max(f);
                    }
                }
                Role::Simulated => {}
            }
        }
        self.bar.inc(events.len() as u64);
        self.bar.set_message(self.message());
        Ok(())
    }
}

/// An evaluator that talks to the terminal: the progress bar is hidden
/// while it runs.
struct Suspended<E> {
    inner: E,
    bar: ProgressBar,
}

impl<E: Evaluator> Evaluator for Suspended<E> {
    fn label(&self) -> String {
        self.inner.label()
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        let Suspended { inner, bar } = self;
        bar.suspend(|| inner.evaluate(batch))
    }

    fn batch_limit(&self) -> Option<usize> {
        self.inner.batch_limit()
    }

    fn simulation(&mut self) -> Option<&mut gaitlab_host::evaluator::SimEvaluator> {
        self.inner.simulation()
    }
}

/// How [`SerialRobot`] measures its trials (the `measure` key).
enum Measurer {
    /// The robot's own report: its tracker's end position.
    Robot,
    /// A person at the keyboard types each measurement.
    Operator(Operator<std::io::StdinLock<'static>, std::io::Stderr>),
    /// A command measures each trial after the robot ran it.
    Tracker(Tracker),
}

/// Where [`SerialRobot`] writes each trial's parameter file (for the
/// operator and the tracker) and how it numbers them.
struct Trials {
    /// `trials/` in the run folder.
    dir: PathBuf,
    /// Real trials already journaled (the next is `done + 1`).
    done: usize,
    /// Real trials in the run.
    total: usize,
}

/// A robot over the serial protocol as a real evaluator: each candidate is
/// uploaded into one motion-table slot and run there for a trial's length
/// (20 s of walking, 10 s of kicking). Measured by the robot itself, its
/// fitness is `x_e - |y_e|` in mm from the robot's tracker (0 after a fall);
/// measured by an operator or a tracker command (`measure`), it is their
/// measurement's, with the robot's report kept beside it in the record and
/// a fall reported by either side a fall ([`measure::combine`]). One trial
/// at a time, each journaled as soon as it is measured, before the next
/// starts. If this process dies during a trial or before its measurement
/// is given, nothing of it is recorded (the robot's watchdog stops a
/// running trial), and `--resume` runs that trial again.
pub struct SerialRobot {
    port: String,
    client: Client<Box<dyn SerialPort>>,
    behaviour: Behaviour,
    slot: u8,
    wire_seconds: f32,
    bar: ProgressBar,
    measurer: Measurer,
    trials: Trials,
    /// Ticks between the accelerometer readings the robot pushes, when the
    /// learner grounds its simulation in them (`None`: the protocol's
    /// default rate, not journaled).
    telemetry_every: Option<u16>,
}

/// The robot pushes its accelerometer every this many ticks for a grounded
/// simulation: the most the 115 200-baud line carries at 100 Hz
/// (docs/protocol.md).
const GROUNDING_TELEMETRY_EVERY: u16 = 2;

/// The accelerometer readings of one trial as its telemetry frames arrive,
/// each in the place of its tick; a frame that never arrived (a corrupt
/// one is dropped by the link) leaves a NaN, which the grounding fit
/// counts and leaves out, never fits to.
struct Readings {
    every: u16,
    accelerometer: Vec<[f32; 2]>,
}

impl Readings {
    fn push(&mut self, tick: u32, accel: [f32; 2]) {
        let every = u32::from(self.every.max(1));
        if tick == 0 || !tick.is_multiple_of(every) {
            return;
        }
        let index = (tick / every - 1) as usize;
        if index >= self.accelerometer.len() {
            self.accelerometer.resize(index + 1, [f32::NAN; 2]);
        }
        self.accelerometer[index] = accel;
    }

    /// The telemetry of a trial of `ticks` ticks of `period_us`.
    fn finish(mut self, ticks: u32, period_us: u32) -> Telemetry {
        let expected = (ticks / u32::from(self.every.max(1))) as usize;
        self.accelerometer.resize(expected, [f32::NAN; 2]);
        Telemetry {
            period_s: (f64::from(self.every) * f64::from(period_us) * 1e-6) as f32,
            accelerometer: self.accelerometer,
        }
    }
}

impl SerialRobot {
    /// Opens `port` (115200 baud), checks the handshake (protocol version
    /// and schemas) and that `slot` exists, and stops any running trial.
    fn open(
        port: &str,
        behaviour: Behaviour,
        slot: u8,
        bar: ProgressBar,
        measurer: Measurer,
        trials: Trials,
        telemetry_every: Option<u16>,
    ) -> Result<Self> {
        let mut client = onboard_protocol::host::open(port, 115_200)
            .with_context(|| format!("the real evaluator `serial:{port}`"))?;
        if let Some(every) = telemetry_every {
            client = client.with_telemetry_every(every);
        }
        let info = client
            .info()
            .with_context(|| format!("the robot on {port} refused the handshake"))?;
        if slot >= info.slots {
            bail!(
                "the config's `slot` = {slot} does not exist: the robot on {port} has slots 0 to {}",
                info.slots.saturating_sub(1)
            );
        }
        // A trial left running by a killed run (until the robot's watchdog
        // ends it) would refuse the first upload: stop it.
        client
            .stop()
            .with_context(|| format!("cannot stop the robot on {port}"))?;
        let seconds = Settings::default().trial_seconds(behaviour);
        let (_, wire_seconds) = super::robot::trial_length(seconds, &info)?;
        Ok(SerialRobot {
            port: port.to_owned(),
            client,
            behaviour,
            slot,
            wire_seconds,
            bar,
            measurer,
            trials,
            telemetry_every,
        })
    }

    fn failed(&self, message: String) -> HostError {
        HostError::Evaluator {
            evaluator: self.label(),
            message,
        }
    }

    fn one(&mut self, candidate: &Candidate<'_>) -> Result<Evaluation, HostError> {
        let number = self.trials.done + 1;
        let params = param_file(self.behaviour, candidate.x)?;
        // The operator and the tracker get the trial's parameter file, as
        // with --real operator and --real tracker:COMMAND.
        let path = match self.measurer {
            Measurer::Robot => None,
            Measurer::Operator(_) | Measurer::Tracker(_) => Some(write_trial_params(
                self.behaviour,
                &self.trials.dir,
                number,
                candidate.x,
            )?),
        };
        self.client
            .upload(self.slot, self.behaviour, params.values())
            .map_err(|e| self.failed(format!("upload into slot {}: {e}", self.slot)))?;
        if let Measurer::Operator(operator) = &mut self.measurer {
            let text = format!(
                "\nreal trial {number} of {}: parameter set {} is on the robot ({}, slot {})\n  \
                 place the robot on the start mark facing +x and press Enter to start the \
                 trial (`q` or the end of the input before you have measured it stops the \
                 run: nothing of this trial is recorded, and --resume runs it again)\n> ",
                self.trials.total,
                path.as_deref().unwrap_or(Path::new("?")).display(),
                self.port,
                self.slot
            );
            self.bar.suspend(|| {
                operator.say(&text)?;
                operator.read_line(number).map(drop)
            })?;
        }
        let bar = self.bar.clone();
        let mut readings = self.telemetry_every.map(|every| Readings {
            every,
            accelerometer: Vec::new(),
        });
        let report: TrialReport = self
            .client
            .run(self.slot, self.wire_seconds, |t| {
                bar.set_message(format!("robot: tick {}", t.tick));
                if let Some(readings) = readings.as_mut() {
                    readings.push(t.tick, t.accel);
                }
            })
            .map_err(|e| self.failed(format!("trial from slot {}: {e}", self.slot)))?;
        let end = match report.end {
            TrialEnd::Completed => RobotEnd::Completed,
            TrialEnd::Fell => RobotEnd::Fell,
            TrialEnd::Stopped | TrialEnd::Watchdog => {
                return Err(self.failed(format!(
                    "trial {} was stopped before its end ({:?}); the run can be resumed with \
                     --resume",
                    report.trial, report.end
                )));
            }
        };
        let seconds = (f64::from(report.ticks) * f64::from(self.period_us()) * 1e-6) as f32;
        let own = report
            .end_position
            .map(|p| p.map(|v| f64::from(v) * 1000.0));
        let robot = RobotReport {
            end,
            ticks: report.ticks,
            seconds,
            x_mm: own.map(|[x, _]| x),
            y_mm: own.map(|[_, y]| y),
        };
        let trial_seconds = Settings::default().trial_seconds(self.behaviour);
        let behaviour = self.behaviour;
        let mut evaluation = match &mut self.measurer {
            Measurer::Robot => {
                let fell = robot.fell();
                let Some(fitness) = robot_fitness(behaviour, fell, report.end_position) else {
                    return Err(self.failed(
                        "the robot reported no end position (it has no tracker): measure the \
                         trials with --measure operator (gaitlab still runs each trial, you \
                         type the result) or --measure tracker:COMMAND"
                            .to_owned(),
                    ));
                };
                let [x, y] = own.unwrap_or_default();
                Evaluation {
                    fitness,
                    fell,
                    record: TrialRecord {
                        x_mm: Some(x),
                        y_mm: Some(y),
                        fell_at_s: fell.then_some(seconds),
                        duration_s: Some(seconds),
                        robot: Some(robot),
                        ..TrialRecord::default()
                    },
                }
            }
            Measurer::Operator(operator) => self.bar.suspend(|| {
                operator.say(&format!(
                    "  trial {number} ran on the robot: {}\n",
                    robot.describe()
                ))?;
                let answer = operator.measure(behaviour, number, trial_seconds)?;
                let evaluation = measure::combine(behaviour, answer, robot, trial_seconds);
                let rule = if robot.fell() {
                    " (the robot reported a fall: the trial counts as fallen; what you typed \
                     is kept beside it)"
                } else {
                    ""
                };
                operator.say(&format!(
                    "  recorded: fitness {:.1}{rule}\n",
                    evaluation.fitness
                ))?;
                Ok::<_, HostError>(evaluation)
            })?,
            Measurer::Tracker(tracker) => {
                let env = [
                    (
                        "GAITLAB_ROBOT_END",
                        match end {
                            RobotEnd::Completed => "completed",
                            RobotEnd::Fell => "fell",
                        }
                        .to_owned(),
                    ),
                    ("GAITLAB_ROBOT_TICKS", report.ticks.to_string()),
                    ("GAITLAB_ROBOT_SECONDS", seconds.to_string()),
                ];
                let params = path.as_deref().unwrap_or(Path::new(""));
                let trial = TrackerTrial {
                    behaviour,
                    number,
                    params,
                    seed: candidate.seed,
                    seconds: trial_seconds,
                    env: &env,
                };
                let answer = self.bar.suspend(|| tracker.measure(&trial))?;
                measure::combine(behaviour, answer, robot, trial_seconds)
            }
        };
        evaluation.record.telemetry = readings.map(|r| r.finish(report.ticks, self.period_us()));
        self.trials.done = number;
        Ok(evaluation)
    }

    /// The robot's control period (from the handshake).
    fn period_us(&self) -> u32 {
        self.client.robot().map_or(10_000, |i| i.period_us)
    }
}

impl Evaluator for SerialRobot {
    fn label(&self) -> String {
        match &self.measurer {
            Measurer::Robot => format!("serial:{}", self.port),
            Measurer::Operator(_) => format!("serial:{} measured by operator", self.port),
            Measurer::Tracker(tracker) => {
                format!("serial:{} measured by {}", self.port, tracker.label())
            }
        }
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        batch.iter().map(|c| self.one(c)).collect()
    }

    fn batch_limit(&self) -> Option<usize> {
        Some(1)
    }
}
