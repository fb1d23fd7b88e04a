//! `cargo xtask`: the gaitlab workspace's developer tasks (HOST side only).
//!
//! - `cargo xtask ci` runs exactly what CI runs (`.ci/run` calls nothing else);
//!   the list of steps is the table [`ci::CI`].
//! - `cargo xtask golden [--bless]` runs the golden-file tests, and with
//!   `--bless` lets them rewrite their files; then the firmware's golden
//!   checks in QEMU ([`firmware`]; only those with `--firmware`; with
//!   `--soak`, the link robustness checks at the protocol tests' full counts).
//! - `cargo xtask bench firmware`: the firmware's flash, RAM and
//!   instructions per tick in QEMU.
//! - `cargo xtask bench [NAME]` runs one benchmark of [`BENCHES`], or lists them;
//!   `cargo xtask bench sim --vs-mujoco` also runs the same trials in MuJoCo
//!   ([`mujoco`]), installing it under `target/` if missing.
//! - `cargo xtask qemu ELF`: a firmware ELF in QEMU with its defmt log
//!   decoded (`cargo run` in `firmware/` runs this).
//! - `cargo xtask fuzzylite`: fuzzy-nostd against fuzzylite's example suite
//!   ([`fuzzylite`]), installing pyfuzzylite under `target/` if missing.
//!
//! Everything is driven through `std::process::Command`; every command runs
//! from the workspace root, whatever the caller's directory.

#![forbid(unsafe_code)]

mod ci;
mod firmware;
mod fuzzylite;
mod mujoco;
mod workspace;

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};

/// Environment variable that lets golden tests rewrite their committed files
/// (when set to `1`); every golden test in the workspace reads this name.
pub const BLESS_ENV: &str = "GAITLAB_BLESS";

/// The substring that names a golden test: `cargo test` runs the tests whose
/// names contain it.
const GOLDEN_FILTER: &str = "golden";

/// The simulation's benchmark, the one `--vs-mujoco` extends.
const SIM_BENCH: &str = "sim";

/// A benchmark that `cargo xtask bench NAME` can run.
struct Bench {
    /// The name given on the command line.
    name: &'static str,
    /// The workspace package that holds the bench target.
    package: &'static str,
    /// The bench target (`benches/TARGET.rs`) inside that package.
    target: &'static str,
}

/// The benchmarks `cargo xtask bench` knows, in the order it lists them.
const BENCHES: &[Bench] = &[
    Bench {
        name: "fuzzy",
        package: "fuzzy-nostd",
        target: "fuzzy",
    },
    Bench {
        name: "learner",
        package: "gaitlab-host",
        target: "learner",
    },
    Bench {
        name: "render",
        package: "gaitlab-render",
        target: "render",
    },
    Bench {
        name: SIM_BENCH,
        package: "gaitlab-sim",
        target: "sim",
    },
    Bench {
        name: "wire",
        package: "onboard-protocol",
        target: "wire",
    },
];

/// Developer tasks for the gaitlab workspace.
#[derive(Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask", version)]
struct Cli {
    /// The task to run.
    #[command(subcommand)]
    task: Task,
}

/// The tasks `cargo xtask` can run.
#[derive(Subcommand)]
enum Task {
    /// Run exactly what CI runs, in order, stopping at the first failure.
    ///
    /// Ensures the rustup target thumbv7em-none-eabihf, then runs
    /// `cargo fmt --all --check`, `cargo clippy --workspace --all-targets -- -D warnings`,
    /// `cargo test --workspace`, `cargo xtask fuzzylite` (fuzzylite's example
    /// suite), builds every `#![no_std]` workspace package for
    /// thumbv7em-none-eabihf with `--no-default-features`, then checks firmware/
    /// (`cargo fmt --check`, `cargo clippy`) and runs its golden checks in QEMU.
    Ci,
    /// Run the golden-file tests (`cargo test --workspace golden`), then the
    /// firmware's golden checks in QEMU (installing qemu-system-arm if missing).
    Golden {
        /// Let the tests rewrite their golden files (sets GAITLAB_BLESS=1), then show `git diff --stat`.
        #[arg(long)]
        bless: bool,
        /// Only the firmware's golden checks in QEMU, not the workspace's golden tests.
        #[arg(long, conflicts_with = "bless")]
        firmware: bool,
        /// Try the firmware's UART with the protocol's full lossy-link and
        /// damaged-frame counts (minutes) instead of CI's short run.
        #[arg(long)]
        soak: bool,
    },
    /// Run a benchmark with `cargo bench`; without a name, list the benchmarks.
    Bench {
        /// The benchmark to run (see `cargo xtask bench` for the list).
        name: Option<String>,
        /// `sim` only: also run the same trials in MuJoCo's mirror of the
        /// robot (installed into target/mujoco-venv if missing) and print
        /// both engines' time per trial and the ratio.
        #[arg(long)]
        vs_mujoco: bool,
        /// Extra arguments passed to the bench harness (after `--`).
        #[arg(last = true)]
        harness_args: Vec<String>,
    },
    /// Check fuzzy-nostd against fuzzylite's own examples: every row of the
    /// 61 `.fll`/`.fld` pairs shipped in pyfuzzylite (installed into
    /// target/fuzzylite-venv if missing), within 1e-3 absolute or relative;
    /// prints a table per example and fails if a supported example fails.
    Fuzzylite,
    /// Run a firmware ELF in QEMU's mps2-an386, as `cargo run` in firmware/
    /// does (its runner): UART0 on a pseudo-terminal (QEMU prints its path),
    /// the firmware's defmt log decoded to standard output.
    Qemu {
        /// The firmware ELF (built with defmt).
        elf: PathBuf,
    },
}

/// Runs the task; prints an error as one plain line (no backtrace, even with
/// `RUST_BACKTRACE` set) and exits with status 1.
fn main() -> ExitCode {
    let root = workspace_root();
    let result = match Cli::parse().task {
        Task::Ci => ci::run(&root),
        Task::Golden {
            bless,
            firmware,
            soak,
        } => golden(&root, bless, firmware, soak),
        Task::Bench {
            name,
            vs_mujoco,
            harness_args,
        } => bench(&root, name.as_deref(), vs_mujoco, &harness_args),
        Task::Fuzzylite => fuzzylite::run(&root),
        Task::Qemu { elf } => firmware::runner::run(&elf),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root: two levels above this crate's manifest (`tools/xtask`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("tools/xtask lies two levels below the workspace root")
        .to_path_buf()
}

/// A `cargo` command run from `root`: the cargo that runs this xtask (`$CARGO`),
/// or `cargo` from `PATH`.
fn cargo(root: &Path) -> Command {
    let program = std::env::var_os("CARGO").unwrap_or_else(|| OsString::from("cargo"));
    let mut command = Command::new(program);
    command.current_dir(root);
    command
}

/// Runs `command` with inherited stdio; fails unless it exits successfully.
/// `shown` is how the command is named in the error.
fn run(mut command: Command, shown: &str) -> Result<()> {
    let status = command
        .status()
        .with_context(|| format!("could not start `{shown}`"))?;
    if !status.success() {
        bail!("`{shown}` failed ({status})");
    }
    Ok(())
}

/// Creates the Python virtual environment `venv` (relative to `root`) and
/// pip-installs `package` into it, for `purpose` (named in the errors). The
/// network is needed once; the checks that use the venv run offline after.
fn install_venv(root: &Path, venv: &str, package: &str, purpose: &str) -> Result<()> {
    println!("==> installing {package} into {venv}");
    let path = root.join(venv);
    let mut create = Command::new("python3");
    create.args(["-m", "venv"]).arg(&path);
    run(create, &format!("python3 -m venv {venv}"))
        .with_context(|| format!("{purpose} needs python3 with the venv module"))?;
    let mut install = Command::new(path.join("bin").join("pip"));
    install.args(["install", "--quiet", package]);
    run(install, &format!("{venv}/bin/pip install {package}")).with_context(|| {
        format!(
            "could not install {package} for {purpose} (it needs the network once; after that it \
             runs offline)"
        )
    })
}

/// `cargo xtask golden [--bless | --firmware] [--soak]`.
fn golden(root: &Path, bless: bool, firmware_only: bool, soak: bool) -> Result<()> {
    let scale = if soak {
        firmware::Scale::Soak
    } else {
        firmware::Scale::Ci
    };
    if firmware_only {
        return firmware::golden(root, scale);
    }
    let mut test = cargo(root);
    test.args(["test", "--workspace", GOLDEN_FILTER]);
    let shown = if bless {
        test.env(BLESS_ENV, "1");
        format!("{BLESS_ENV}=1 cargo test --workspace {GOLDEN_FILTER}")
    } else {
        // A GAITLAB_BLESS left in the shell must not turn a check into a rewrite.
        test.env_remove(BLESS_ENV);
        format!("cargo test --workspace {GOLDEN_FILTER}")
    };
    println!("==> {shown}");
    run(test, &shown)?;

    if bless {
        println!("==> git diff --stat");
        let mut diff = Command::new("git");
        diff.current_dir(root).args(["diff", "--stat"]);
        run(diff, "git diff --stat")?;
        println!(
            "The golden tests ran with {BLESS_ENV}=1 and may have rewritten their files: \
             read this diff before committing (new golden files are untracked: see `git status`)."
        );
    }
    firmware::golden(root, scale)
}

/// `cargo xtask bench [NAME] [--vs-mujoco] [-- ARGS]`.
fn bench(root: &Path, name: Option<&str>, vs_mujoco: bool, harness_args: &[String]) -> Result<()> {
    if vs_mujoco && name != Some(SIM_BENCH) {
        bail!(
            "--vs-mujoco compares the simulation only: `cargo xtask bench {SIM_BENCH} --vs-mujoco`"
        );
    }
    let Some(name) = name else {
        println!("Benchmarks (run one with `cargo xtask bench NAME`):");
        for b in BENCHES {
            println!(
                "  {:<10} cargo bench -p {} --bench {}",
                b.name, b.package, b.target
            );
        }
        println!(
            "  {:<10} flash, static RAM and instructions per tick of firmware/ in QEMU",
            firmware::BENCH_NAME
        );
        return Ok(());
    };
    if name == firmware::BENCH_NAME {
        return firmware::bench(root);
    }
    let Some(b) = BENCHES.iter().find(|b| b.name == name) else {
        let known: Vec<_> = BENCHES.iter().map(|b| b.name).collect();
        bail!("unknown benchmark `{name}`; known: {}", known.join(", "));
    };

    let packages = workspace::packages(root)?;
    let package = packages
        .iter()
        .find(|p| p.name == b.package)
        .with_context(|| format!("benchmark `{name}`: no workspace package `{}`", b.package))?;
    if !package.has_target("bench", b.target) {
        bail!(
            "benchmark `{name}`: package `{}` has no bench target `{}` yet \
             (expected `benches/{}.rs` in that package)",
            b.package,
            b.target,
            b.target
        );
    }

    let mut harness_args = harness_args.to_vec();
    if vs_mujoco {
        let python = mujoco::python(root)?;
        harness_args.push("--vs-mujoco".into());
        harness_args.push(python.display().to_string());
    }
    let mut command = cargo(root);
    command.args(["bench", "-p", b.package, "--bench", b.target]);
    let mut shown = format!("cargo bench -p {} --bench {}", b.package, b.target);
    if !harness_args.is_empty() {
        command.arg("--").args(&harness_args);
        shown = format!("{shown} -- {}", harness_args.join(" "));
    }
    println!("==> {shown}");
    run(command, &shown)
}

/// Checks of the command line and the bench table.
#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// clap accepts the derived command line.
    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
    }

    /// No benchmark name is listed twice (the firmware's included).
    #[test]
    fn bench_names_are_unique() {
        assert!(BENCHES.iter().all(|b| b.name != firmware::BENCH_NAME));
        for (i, a) in BENCHES.iter().enumerate() {
            assert!(
                BENCHES[i + 1..].iter().all(|b| b.name != a.name),
                "bench `{}` is listed twice",
                a.name
            );
        }
    }

    /// The computed root is the workspace root.
    #[test]
    fn workspace_root_holds_the_workspace_manifest() {
        let manifest = std::fs::read_to_string(workspace_root().join("Cargo.toml")).unwrap();
        assert!(manifest.contains("[workspace]"));
    }
}
