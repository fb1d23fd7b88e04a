//! `gaitlab trial walk|kick [--params FILE] [--profile NAME] [--seed N]
//! [--trace FILE] [--render FILE.gif] [--filmstrip FILE.png] [--json]
//! [--hil PORT]`: one trial in the simulation or on a reality profile; with
//! `--hil`, the controller runs on the robot's firmware (or an emulated
//! robot) in lockstep with the simulated body. `--render` and `--filmstrip`
//! replay the trial as pictures (see `gaitlab render`).

use std::io::BufWriter;
use std::ops::ControlFlow;
use std::path::PathBuf;

use anyhow::{Context, Result};
use fuzzy_nostd::Behaviour;
use gaitlab_host::ParamFile;
use gaitlab_sim::{Environment, Gait, Simulator, Trace, TrialResult};

use crate::commands::render;
use crate::{args, output};

/// Arguments of `gaitlab trial`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The behaviour: walk or kick.
    #[arg(value_parser = args::behaviour())]
    pub behaviour: Behaviour,
    /// A parameter file (`gaitlab params walk --format toml` writes one);
    /// without it, the default parameters.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Where to run: `nominal` (the learning simulation), `randomised` (the
    /// same, each seed another robot of the class), a built-in reality
    /// profile (worn-servos, slippery-floor, heavy-battery), or a profile file.
    #[arg(long, value_name = "NAME", default_value = "nominal")]
    pub profile: String,
    /// The trial's seed (a reality profile draws its trial noise from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write every control tick (joint targets, pelvis pose, accelerometer,
    /// measured joint angles, ball) as CSV.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Write an animated GIF replay of the trial (25 frames per second).
    #[arg(long, value_name = "FILE.gif")]
    pub render: Option<PathBuf>,
    /// Write a PNG filmstrip: eight evenly spaced moments of the trial.
    #[arg(long, value_name = "FILE.png")]
    pub filmstrip: Option<PathBuf>,
    /// Print one JSON object instead of a sentence.
    #[arg(long)]
    pub json: bool,
    /// Hardware in the loop: the controller runs on the robot at PORT (the
    /// firmware, in QEMU or on a board, or `gaitlab robot emulate`); each
    /// control tick the simulation sends the accelerometer reading and
    /// applies the joint targets that come back. The result equals the
    /// in-process trial's bit for bit when the robot computes what the host does.
    #[arg(long, value_name = "PORT")]
    pub hil: Option<String>,
}

/// Runs `gaitlab trial`.
pub fn run(args: &Args) -> Result<()> {
    let values = match &args.params {
        Some(path) => ParamFile::read_as(args.behaviour, path)?.into_values(),
        None => ParamFile::defaults(args.behaviour).into_values(),
    };
    let gait = Gait::from_values(args.behaviour, &values)?;
    let environment = Environment::named(&args.profile)?;
    let simulator = Simulator::robovie_m()?;
    simulator.check(&environment)?;

    let replayed = args.render.is_some() || args.filmstrip.is_some();
    let mut trace = (args.trace.is_some() || replayed).then(Trace::default);
    let result = match &args.hil {
        Some(port) => hil_trial(
            port,
            &simulator,
            &environment,
            args,
            &values,
            trace.as_mut(),
        )?,
        None => simulator.run_traced(&gait, &environment, args.seed, trace.as_mut()),
    };
    if let (Some(path), Some(trace)) = (&args.trace, &trace) {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create the trace file `{}`", path.display()))?;
        trace
            .write_csv(BufWriter::new(file))
            .with_context(|| format!("cannot write the trace file `{}`", path.display()))?;
    }
    if let (true, Some(trace)) = (replayed, trace) {
        render::write_trace(
            &simulator,
            &simulator.settings(),
            trace,
            args.render.as_deref(),
            args.filmstrip.as_deref(),
        )?;
    }

    let text = if args.json {
        json(&result, &environment, args.seed)
    } else {
        sentence(&result, &environment, args.seed)
    };
    output::stdout(&text).context("cannot write to standard output")?;
    Ok(())
}

/// A trial with the controller on the robot at `port`, in lockstep with the
/// simulated body ([`gaitlab_sim::hil`]).
fn hil_trial(
    port: &str,
    simulator: &Simulator,
    environment: &Environment,
    args: &Args,
    values: &[f32],
    mut trace: Option<&mut Trace>,
) -> Result<TrialResult> {
    let mut client = onboard_protocol::host::open(port, 115_200)?;
    let result = gaitlab_sim::hil::lockstep_trial(
        &mut client,
        simulator,
        environment,
        args.behaviour,
        values,
        args.seed,
        |_, row| {
            if let Some(trace) = trace.as_deref_mut() {
                trace.rows.push(*row);
            }
            ControlFlow::Continue(())
        },
    )
    .with_context(|| format!("the hardware-in-the-loop trial on {port}"))?;
    Ok(result)
}

/// One JSON object; no wall-clock time, so equal trials print equal objects.
fn json(result: &TrialResult, environment: &Environment, seed: u64) -> String {
    let value = serde_json::json!({
        "behaviour": result.behaviour.name(),
        "profile": environment.name,
        "seed": seed,
        "fitness": result.fitness,
        "fell": result.fell(),
        "fell_at_s": result.fell_at_s,
        "x_mm": result.x_mm,
        "y_mm": result.y_mm,
        "goal_at_s": result.goal_at_s,
        "duration_s": result.duration_s,
        "state_digest": format!("{:#018x}", result.state_digest),
    });
    format!("{value}\n")
}

fn sentence(result: &TrialResult, environment: &Environment, seed: u64) -> String {
    let unit = result.behaviour.fitness_unit();
    let fall = match result.fell_at_s {
        Some(t) => format!("fell at {t:.2} s"),
        None => "did not fall".to_owned(),
    };
    let goal = match (result.behaviour, result.goal_at_s) {
        (Behaviour::Kick, Some(t)) => format!(", goal at {t:.2} s"),
        (Behaviour::Kick, None) => ", no goal".to_owned(),
        (Behaviour::Walk, _) => String::new(),
    };
    format!(
        "{} on {} (seed {seed}): fitness {:.1} {unit}, {fall}{goal}; x_e {:.1} mm, y_e {:.1} mm after {:.2} s\n",
        result.behaviour.name(),
        environment.name,
        result.fitness,
        result.x_mm,
        result.y_mm,
        result.duration_s,
    )
}
