//! `cargo xtask fuzzylite`: fuzzy-nostd against fuzzylite's own example
//! suite, the 61 `.fll` controllers and `.fld` tables of expected outputs
//! that ship in the pyfuzzylite package.
//!
//! pyfuzzylite is found in (or installed into) a virtual environment under
//! `target/` ([`VENV`]); after the one install the check runs offline. Each
//! example is read with `gaitlab-fll`, evaluated on every row of its table
//! in order, and compared within fuzzylite's tolerance (1e-3, absolute or
//! relative); each is also written back as FLL and read again, which must
//! give the same engine. An example that uses a construct fuzzy-nostd does not
//! implement (`Function`) is refused and reported as unsupported; every
//! other example must pass every row, except the [`KNOWN`] ones, which must
//! pass at least their pinned number of rows.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use gaitlab_fll::{FllError, fld};

/// The pyfuzzylite release whose examples are checked.
pub const PYFUZZYLITE: &str = "pyfuzzylite==8.0.6";

/// The virtual environment, relative to the workspace root (rebuildable:
/// delete it and the next run installs again).
pub const VENV: &str = "target/fuzzylite-venv";

/// An example that cannot pass every row, why, and the rows it must pass.
struct Known {
    /// Path below the examples folder.
    example: &'static str,
    /// Rows that must still pass (of the table's rows).
    min_passed: usize,
    /// Why the others cannot.
    why: &'static str,
}

/// The examples that are supported but cannot pass every row.
const KNOWN: &[Known] = &[Known {
    example: "tsukamoto/tsukamoto.fll",
    min_passed: 930,
    why: "f32: a Bell degree within 3e-8 of 1 rounds to 1, where the Sigmoid's \
          Tsukamoto inverse ln(1/w - 1) is infinite (fuzzylite's f64 keeps it finite)",
}];

/// How one example fared.
enum Outcome {
    /// Every row within tolerance.
    Pass { rows: usize },
    /// Refused for a construct fuzzy-nostd does not implement.
    Unsupported { construct: String },
    /// A [`KNOWN`] example that passed at least its pinned rows.
    Known {
        passed: usize,
        rows: usize,
        why: &'static str,
    },
    /// Anything else: a failure of the check.
    Fail { detail: String },
}

/// Runs the check from the workspace `root`; fails if any example fails.
pub fn run(root: &Path) -> Result<()> {
    let start = Instant::now();
    let examples = examples_folder(root)?;
    let mut files = Vec::new();
    collect_fll(&examples, &mut files)?;
    files.sort();
    if files.is_empty() {
        bail!("no .fll examples under {}", examples.display());
    }

    let outcomes = check_all(&examples, &files);
    println!(
        "{:<46} {:>11}  result (every read example also round-trips FLL -> engine -> FLL -> engine)",
        "example", "rows passed"
    );
    let (mut pass, mut unsupported, mut known, mut fail) = (0, 0, 0, 0);
    for (file, outcome) in files.iter().zip(&outcomes) {
        let name = relative(&examples, file);
        let (rows, result) = match outcome {
            Outcome::Pass { rows } => {
                pass += 1;
                (format!("{rows}/{rows}"), "pass".to_owned())
            }
            Outcome::Unsupported { construct } => {
                unsupported += 1;
                ("-".to_owned(), format!("unsupported: {construct}"))
            }
            Outcome::Known { passed, rows, why } => {
                known += 1;
                (format!("{passed}/{rows}"), format!("known: {why}"))
            }
            Outcome::Fail { detail } => {
                fail += 1;
                ("-".to_owned(), format!("FAIL: {detail}"))
            }
        };
        println!("{name:<46} {rows:>11}  {result}");
    }
    println!(
        "==> {pass} of {} examples pass every row; {unsupported} unsupported, {known} known \
         f32 limits, {fail} failed ({:.1}s)",
        files.len(),
        start.elapsed().as_secs_f64()
    );
    if fail > 0 {
        bail!("{fail} supported fuzzylite example(s) failed");
    }
    Ok(())
}

/// Checks every file, on as many threads as the machine has cores.
fn check_all(examples: &Path, files: &[PathBuf]) -> Vec<Outcome> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = files.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = files
            .chunks(chunk)
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|file| check(&relative(examples, file), file))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| {
                h.join().unwrap_or_else(|_| {
                    vec![Outcome::Fail {
                        detail: "the check panicked".into(),
                    }]
                })
            })
            .collect()
    })
}

/// Checks one example against its table.
fn check(name: &str, file: &Path) -> Outcome {
    let fail = |detail: String| Outcome::Fail { detail };
    let (fll, table) = match (
        std::fs::read_to_string(file),
        std::fs::read_to_string(file.with_extension("fld")),
    ) {
        (Ok(fll), Ok(table)) => (fll, table),
        (Err(e), _) | (_, Err(e)) => return fail(format!("cannot read the example: {e}")),
    };
    let engine = match gaitlab_fll::read(&fll) {
        Ok(engine) => engine,
        Err(FllError::Unsupported {
            line, construct, ..
        }) => {
            return Outcome::Unsupported {
                construct: format!("{construct} (line {line})"),
            };
        }
        Err(e) => return fail(format!("not read: {e}")),
    };
    if let Err(detail) = round_trip(&engine) {
        return fail(detail);
    }
    let report = match fld::check(&engine, &table) {
        Ok(report) => report,
        Err(e) => return fail(format!("the .fld table: {e}")),
    };
    if report.passed == report.rows {
        return Outcome::Pass { rows: report.rows };
    }
    if let Some(known) = KNOWN
        .iter()
        .find(|k| k.example == name && report.passed >= k.min_passed)
    {
        return Outcome::Known {
            passed: report.passed,
            rows: report.rows,
            why: known.why,
        };
    }
    let detail = report.first_mismatch.map_or(String::new(), |m| {
        format!(
            "{}/{} rows; first at .fld line {}: {} = {}, fuzzylite {}",
            report.passed, report.rows, m.line, m.output, m.got, m.expected
        )
    });
    fail(detail)
}

/// FLL -> engine -> FLL -> engine: the second engine must be the first,
/// field for field (compared through `Debug`, which prints every `f32` so
/// that it reads back to the same bits, NaN included), so it gives the same
/// outputs on every input.
fn round_trip(engine: &gaitlab_fll::FllEngine) -> Result<(), String> {
    let text = gaitlab_fll::write(engine).map_err(|e| format!("not written back: {e}"))?;
    let again = gaitlab_fll::read(&text).map_err(|e| format!("written back, not read: {e}"))?;
    if format!("{again:?}") != format!("{engine:?}") {
        return Err("FLL -> engine -> FLL -> engine changed the engine".into());
    }
    Ok(())
}

/// The examples folder of pyfuzzylite in [`VENV`], installing it if needed.
fn examples_folder(root: &Path) -> Result<PathBuf> {
    let venv = root.join(VENV);
    let python = venv.join("bin").join("python");
    if let Some(folder) = installed_examples(&python) {
        return Ok(folder);
    }
    println!("==> installing {PYFUZZYLITE} into {VENV}");
    let mut create = Command::new("python3");
    create.args(["-m", "venv"]).arg(&venv);
    crate::run(create, &format!("python3 -m venv {VENV}"))
        .context("pyfuzzylite needs python3 with the venv module")?;
    let mut install = Command::new(venv.join("bin").join("pip"));
    install.args(["install", "--quiet", PYFUZZYLITE]);
    crate::run(install, &format!("{VENV}/bin/pip install {PYFUZZYLITE}")).context(
        "could not install pyfuzzylite (it needs the network once; after that the check runs offline)",
    )?;
    installed_examples(&python).with_context(|| {
        format!("{PYFUZZYLITE} is installed in {VENV} but its examples folder was not found")
    })
}

/// The examples folder of the pyfuzzylite that `python` imports, if any.
fn installed_examples(python: &Path) -> Option<PathBuf> {
    let output = Command::new(python)
        .args([
            "-c",
            "import fuzzylite, os; print(os.path.join(os.path.dirname(fuzzylite.__file__), 'examples'))",
        ])
        .output()
        .ok()?;
    if !output.status.success() {
        return None;
    }
    let folder = PathBuf::from(String::from_utf8_lossy(&output.stdout).trim());
    folder.is_dir().then_some(folder)
}

/// Every `.fll` file below `folder`.
fn collect_fll(folder: &Path, files: &mut Vec<PathBuf>) -> Result<()> {
    let entries =
        std::fs::read_dir(folder).with_context(|| format!("cannot list {}", folder.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.is_dir() {
            collect_fll(&path, files)?;
        } else if path.extension().is_some_and(|e| e == "fll") {
            files.push(path);
        }
    }
    Ok(())
}

/// `file` below `folder`, with `/` separators.
fn relative(folder: &Path, file: &Path) -> String {
    let path = file.strip_prefix(folder).unwrap_or(file);
    let parts: Vec<_> = path.iter().map(|p| p.to_string_lossy()).collect();
    parts.join("/")
}
