//! `gaitlab`: the command line of gaitlab (HOST side).
//!
//! One subcommand per file in [`commands`]; each has an `Args` struct (its
//! clap arguments) and a `run` function. Only this binary uses `anyhow`; the
//! libraries return their own error types.
//!
//! - `gaitlab params <walk|kick> [--format table|toml] [--output FILE]`:
//!   a controller's parameter schema, or its default parameter file.

#![forbid(unsafe_code)]

mod args;
mod commands;
mod output;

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
    /// Show a controller's parameters (name, unit, bounds, default, step), or
    /// write its default parameter file.
    Params(commands::params::Args),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Params(args) => commands::params::run(&args),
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
