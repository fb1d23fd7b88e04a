//! `gaitlab`: the command line of gaitlab (HOST side), as a library whose
//! [`main`] the `gaitlab` binary (`src/main.rs`) calls, so that the
//! workspace's end-to-end tests (the top-level `tests/` crate) build the
//! same command line as a binary of their own.
//!
//! One subcommand per file in `commands/`; each has an `Args` struct (its
//! clap arguments) and a `run` function. Only the command line uses `anyhow`; the
//! libraries return their own error types.
//!
//! - `gaitlab learn <walk|kick> [--config FILE] [--real EVALUATOR] [--seed N]
//!   [--out DIR] [--resume DIR]`: the main job, interleaved simulated and
//!   real learning into a run folder.
//! - `gaitlab params <walk|kick> [--format table|toml] [--output FILE]`:
//!   a controller's parameter schema, or its default parameter file.
//! - `gaitlab trial <walk|kick> [--params FILE] [--profile NAME] [--seed N]
//!   [--trace FILE] [--render FILE.gif] [--filmstrip FILE.png] [--json]
//!   [--hil PORT]`: one trial, optionally recorded and replayed as pictures.
//! - `gaitlab render TRACE.csv [--out FILE.gif] [--filmstrip FILE.png]
//!   [--compare OTHER.csv]`: a recorded trial replayed as pictures.
//! - `gaitlab experiment one-d [--seeds N] [--out DIR] ...`: the paper's
//!   1-D example, with a table and plots.
//! - `gaitlab robot --port PATH info | list | upload | download | erase |
//!   run | stop`: the robot's motion table over the serial link;
//!   `gaitlab robot emulate`: a simulated robot behind a pseudo-terminal.
//! - `gaitlab fuzzy eval FILE.fll` / `gaitlab fuzzy compare FILE.fll` /
//!   `gaitlab fuzzy export FILE.fll`: a fuzzylite (FLL) controller on
//!   fuzzy-nostd's engine, evaluated over rows from standard input in f64
//!   (or `--precision f32`, the robot's), in both side by side, or printed
//!   back as FLL.

#![forbid(unsafe_code)]

mod args;
mod commands;
mod emulated;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Learns walking and kicking gaits for a small humanoid robot.
#[derive(Debug, Parser)]
#[command(name = "gaitlab", version, about)]
struct Cli {
    /// What to do.
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Learn a walking or kicking gait: simulated generations interleaved
    /// with a few real trials (Table I of the paper), into a run folder
    /// with the best parameter file, a summary and the learning curve.
    Learn(commands::learn::Args),
    /// Show a controller's parameters (name, unit, bounds, default, step), or
    /// write its default parameter file.
    Params(commands::params::Args),
    /// Run one walking or kicking trial in the simulation or on a reality
    /// profile, and print its fitness, fall and end position.
    Trial(commands::trial::Args),
    /// Replay a recorded trial (a `trial --trace` CSV) as an animated GIF
    /// or a PNG filmstrip, optionally with a second trace drawn translucent.
    Render(commands::render::Args),
    /// Run one of the paper's experiments and write its table and plots.
    Experiment(commands::experiment::Args),
    /// Talk to a robot over its serial link (info, list, upload, download,
    /// erase, run, stop), or emulate one on a pseudo-terminal.
    Robot(commands::robot::Args),
    /// Run a fuzzylite (FLL) controller on fuzzy-nostd's engine: evaluate it
    /// on rows of inputs from standard input (in f64 or f32, or both side by
    /// side), or print it back as FLL.
    Fuzzy(commands::fuzzy::Args),
}

/// Runs the command; an error is printed as one `error: ...` line with its
/// causes (never a backtrace: the message says what to do) and exit code 1.
pub fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Learn(args) => commands::learn::run(&args),
        Command::Params(args) => commands::params::run(&args),
        Command::Trial(args) => commands::trial::run(&args),
        Command::Render(args) => commands::render::run(&args),
        Command::Experiment(args) => commands::experiment::run(&args),
        Command::Robot(args) => commands::robot::run(&args),
        Command::Fuzzy(args) => commands::fuzzy::run(&args),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::Cli;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
