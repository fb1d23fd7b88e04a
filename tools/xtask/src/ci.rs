//! `cargo xtask ci`: the one list of what CI runs ([`CI`]) and its runner.

use std::io::ErrorKind;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};

use crate::workspace;

/// The robot's target (Cortex-M4F): every `#![no_std]` crate must build for it.
pub const ROBOT_TARGET: &str = "thumbv7em-none-eabihf";

/// One entry of the CI table.
pub enum Step {
    /// Make sure the rustup target [`ROBOT_TARGET`] is installed, adding it if
    /// missing (`RUSTUP_AUTO_INSTALL=0` means nothing else will).
    EnsureRobotTarget,
    /// `cargo` with these arguments.
    Cargo(&'static [&'static str]),
    /// For every workspace package whose library is `#![no_std]`:
    /// `cargo build -p NAME --target ROBOT_TARGET --no-default-features`.
    NoStdBuilds,
    /// `cargo` with these arguments, run inside `firmware/` (its own
    /// workspace, whose `.cargo/config.toml` sets the robot target).
    FirmwareCargo(&'static [&'static str]),
    /// The firmware's golden checks in QEMU (installing QEMU if missing):
    /// what `cargo xtask golden` runs after the golden tests.
    FirmwareGolden,
    /// `cargo xtask fuzzylite`: fuzzylite's example suite (about 15 s;
    /// installs pyfuzzylite under `target/` once, offline after that).
    Fuzzylite,
}

/// Everything CI runs, in this order; `.ci/run` runs `cargo xtask ci`, which
/// runs this table and nothing else. The target check comes first so that a
/// missing target is reported before minutes of building.
pub const CI: &[Step] = &[
    Step::EnsureRobotTarget,
    Step::Cargo(&["fmt", "--all", "--check"]),
    Step::Cargo(&[
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]),
    Step::Cargo(&["test", "--workspace"]),
    Step::Fuzzylite,
    Step::NoStdBuilds,
    Step::FirmwareCargo(&["fmt", "--check"]),
    Step::FirmwareCargo(&["clippy", "--all-targets", "--", "-D", "warnings"]),
    Step::FirmwareCargo(&[
        "clippy",
        "--all-targets",
        "--features",
        "board-stm32f405",
        "--",
        "-D",
        "warnings",
    ]),
    Step::FirmwareCargo(&[
        "build",
        "--profile",
        "release-stm32",
        "--features",
        "board-stm32f405",
        "--bin",
        "stm32f405",
    ]),
    Step::FirmwareGolden,
];

/// A step of [`CI`] made concrete (the no_std builds expanded per package).
enum Action {
    /// See [`Step::EnsureRobotTarget`].
    EnsureRobotTarget,
    /// Run `cargo` with these arguments.
    Cargo(Vec<String>),
    /// Run `cargo` with these arguments inside `firmware/`.
    FirmwareCargo(Vec<String>),
    /// See [`Step::FirmwareGolden`].
    FirmwareGolden,
    /// See [`Step::Fuzzylite`].
    Fuzzylite,
}

/// A concrete step and its one-line name, as printed in the header and summary.
struct Planned {
    /// The header text, e.g. `cargo test --workspace`.
    label: String,
    /// What to do.
    action: Action,
}

/// How a planned step ended.
enum Outcome {
    /// It succeeded, taking this long.
    Passed(Duration),
    /// It failed, after this long.
    Failed(Duration),
    /// It did not run: an earlier step failed.
    NotRun,
}

/// Runs the CI table from the workspace `root`, stopping at the first failure,
/// then prints a summary with the wall time of each step.
pub fn run(root: &Path) -> Result<()> {
    let plan = plan(root)?;
    let mut outcomes = Vec::with_capacity(plan.len());
    let mut failure = None;
    for (number, step) in (1..).zip(&plan) {
        if failure.is_some() {
            outcomes.push(Outcome::NotRun);
            continue;
        }
        println!("==> {}", step.label);
        let start = Instant::now();
        let result = execute(root, step);
        let elapsed = start.elapsed();
        match result {
            Ok(()) => outcomes.push(Outcome::Passed(elapsed)),
            Err(error) => {
                outcomes.push(Outcome::Failed(elapsed));
                let total = plan.len();
                failure = Some(anyhow!("CI failed at step {number} of {total}: {error:#}"));
            }
        }
    }

    println!("==> summary");
    for (step, outcome) in plan.iter().zip(&outcomes) {
        let (status, time) = match outcome {
            Outcome::Passed(t) => ("ok", format!("{:.1}s", t.as_secs_f64())),
            Outcome::Failed(t) => ("FAILED", format!("{:.1}s", t.as_secs_f64())),
            Outcome::NotRun => ("not run", String::new()),
        };
        println!("    {status:<8}{time:>8}  {}", step.label);
    }
    match failure {
        Some(error) => Err(error),
        None => {
            println!("==> ci passed ({} steps)", plan.len());
            Ok(())
        }
    }
}

/// Expands [`CI`] into concrete steps; finds the `#![no_std]` packages.
fn plan(root: &Path) -> Result<Vec<Planned>> {
    let mut plan = Vec::new();
    for step in CI {
        match step {
            Step::EnsureRobotTarget => plan.push(Planned {
                label: format!("rustup target {ROBOT_TARGET} (added if missing)"),
                action: Action::EnsureRobotTarget,
            }),
            Step::Cargo(args) => plan.push(cargo_step(args.iter().map(|a| a.to_string()))),
            Step::NoStdBuilds => {
                let no_std = no_std_packages(root)?;
                if no_std.is_empty() {
                    bail!(
                        "found no `#![no_std]` package in the workspace: the robot build \
                         step would check nothing (is `#![no_std]` missing from fuzzy-nostd?)"
                    );
                }
                for name in no_std {
                    plan.push(cargo_step(no_std_build_args(&name)));
                }
            }
            Step::FirmwareCargo(args) => plan.push(Planned {
                label: format!(
                    "(cd {} && cargo {})",
                    crate::firmware::FIRMWARE_DIR,
                    args.join(" ")
                ),
                action: Action::FirmwareCargo(args.iter().map(|a| a.to_string()).collect()),
            }),
            Step::FirmwareGolden => plan.push(Planned {
                label: "firmware golden checks in QEMU mps2-an386 and netduinoplus2".to_string(),
                action: Action::FirmwareGolden,
            }),
            Step::Fuzzylite => plan.push(Planned {
                label: "fuzzylite's example suite (cargo xtask fuzzylite)".to_string(),
                action: Action::Fuzzylite,
            }),
        }
    }
    Ok(plan)
}

/// The arguments that build package `name` for the robot.
fn no_std_build_args(name: &str) -> impl Iterator<Item = String> {
    [
        "build",
        "-p",
        name,
        "--target",
        ROBOT_TARGET,
        "--no-default-features",
    ]
    .into_iter()
    .map(str::to_owned)
}

/// A planned `cargo` step with these arguments.
fn cargo_step(args: impl Iterator<Item = String>) -> Planned {
    let args: Vec<String> = args.collect();
    Planned {
        label: format!("cargo {}", args.join(" ")),
        action: Action::Cargo(args),
    }
}

/// The names of the workspace packages whose library is `#![no_std]`.
fn no_std_packages(root: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for package in workspace::packages(root)? {
        if package.is_no_std()? {
            names.push(package.name);
        }
    }
    Ok(names)
}

/// Runs one concrete step.
fn execute(root: &Path, step: &Planned) -> Result<()> {
    match &step.action {
        Action::EnsureRobotTarget => ensure_robot_target(root),
        Action::Cargo(args) => {
            let mut command = crate::cargo(root);
            // CI checks golden files; it never rewrites them.
            command.args(args).env_remove(crate::BLESS_ENV);
            crate::run(command, &step.label)
        }
        Action::FirmwareCargo(args) => {
            let mut command = crate::cargo(&root.join(crate::firmware::FIRMWARE_DIR));
            command.args(args);
            crate::run(command, &step.label)
        }
        Action::FirmwareGolden => crate::firmware::golden(root, crate::firmware::Scale::Ci),
        Action::Fuzzylite => crate::fuzzylite::run(root),
    }
}

/// Checks `rustup target list --installed` for [`ROBOT_TARGET`] and runs
/// `rustup target add` if it is missing; on any failure, says which command the
/// user must run.
pub fn ensure_robot_target(root: &Path) -> Result<()> {
    let fix = format!("rustup target add {ROBOT_TARGET}");
    let rustup = |args: &[&str]| {
        let mut command = Command::new("rustup");
        command.current_dir(root).args(args);
        command
    };

    let listed = match rustup(&["target", "list", "--installed"]).output() {
        Ok(output) => output,
        Err(e) if e.kind() == ErrorKind::NotFound => bail!(
            "`rustup` is not on PATH, so the target {ROBOT_TARGET} cannot be checked or \
             added; install rustup, then run: {fix}"
        ),
        Err(e) => {
            return Err(e).context(format!(
                "could not run `rustup target list --installed`; run: {fix}"
            ));
        }
    };
    if !listed.status.success() {
        bail!(
            "`rustup target list --installed` failed ({}): {}\nrun: {fix}",
            listed.status,
            String::from_utf8_lossy(&listed.stderr).trim_end()
        );
    }
    if is_listed(&String::from_utf8_lossy(&listed.stdout)) {
        println!("    {ROBOT_TARGET} is installed");
        return Ok(());
    }

    println!("    {ROBOT_TARGET} is missing: running `{fix}`");
    let status = rustup(&["target", "add", ROBOT_TARGET])
        .status()
        .map_err(|e| anyhow!("could not run `{fix}` ({e}); run it yourself"))?;
    if !status.success() {
        bail!("`{fix}` failed ({status}); run it yourself, then run `cargo xtask ci` again");
    }
    Ok(())
}

/// Whether `rustup target list --installed` output lists [`ROBOT_TARGET`].
fn is_listed(installed: &str) -> bool {
    installed.lines().any(|line| line.trim() == ROBOT_TARGET)
}

/// Checks of the CI table and the target check.
#[cfg(test)]
mod tests {
    use super::*;

    /// The `cargo` argument lists of the table, in order.
    fn cargo_steps() -> Vec<String> {
        CI.iter()
            .filter_map(|s| match s {
                Step::Cargo(args) => Some(args.join(" ")),
                _ => None,
            })
            .collect()
    }

    /// The table holds the CI steps in the order CI runs them.
    #[test]
    fn table_is_what_ci_runs() {
        assert_eq!(
            cargo_steps(),
            [
                "fmt --all --check",
                "clippy --workspace --all-targets -- -D warnings",
                "test --workspace",
            ]
        );
        assert!(matches!(CI.first(), Some(Step::EnsureRobotTarget)));
        assert!(CI.iter().any(|s| matches!(s, Step::Fuzzylite)));
        assert!(matches!(CI.last(), Some(Step::FirmwareGolden)));
    }

    /// The robot build is one debug build without default features.
    #[test]
    fn no_std_build_is_one_debug_build_without_default_features() {
        let step = cargo_step(no_std_build_args("fuzzy-nostd"));
        assert_eq!(
            step.label,
            "cargo build -p fuzzy-nostd --target thumbv7em-none-eabihf --no-default-features"
        );
    }

    /// Only the exact target name counts as installed.
    #[test]
    fn target_listing_is_matched_by_whole_line() {
        assert!(is_listed(
            "x86_64-unknown-linux-gnu\nthumbv7em-none-eabihf\n"
        ));
        assert!(!is_listed(
            "x86_64-unknown-linux-gnu\nthumbv7em-none-eabi\n"
        ));
        assert!(!is_listed(""));
    }
}
