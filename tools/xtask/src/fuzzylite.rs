//! `cargo xtask fuzzylite`: fuzzy-nostd against fuzzylite's own example
//! suite, the 61 `.fll` controllers and `.fld` tables of expected outputs
//! that ship in the pyfuzzylite package, in both of the engine's precisions.
//!
//! pyfuzzylite is found in (or installed into) a virtual environment under
//! `target/` ([`VENV`]); after the one install the check runs offline. Each
//! example is read with `gaitlab-fll` in f64 (fuzzylite's precision, the
//! host's FLL tools), evaluated on every row of its table in order, and
//! compared within fuzzylite's tolerance (1e-3, absolute or relative); each
//! is also written back as FLL and read again, which must give the same
//! engine. Every example must pass every row in f64.
//!
//! Beside it, the f32 table: the same example read as the robot would run
//! it (`Function` terms refused with their line), and for each row that
//! parts from fuzzylite the cause class ([`gaitlab_fll::compare::cause`]:
//! a degree rounding to 1 or underflowing in f32). An f32 row that parts
//! for neither reason fails the check: it would be a difference of the
//! engine, not of the number type.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use gaitlab_fll::{FllEngine, FllError, compare, fld};

/// The pyfuzzylite release whose examples are checked.
pub const PYFUZZYLITE: &str = "pyfuzzylite==8.0.6";

/// The virtual environment, relative to the workspace root (rebuildable:
/// delete it and the next run installs again).
pub const VENV: &str = "target/fuzzylite-venv";

/// How one example fared in one precision.
enum Outcome {
    /// Every row within tolerance.
    Pass { rows: usize },
    /// f32 only: some rows part from fuzzylite, each for a known cause
    /// (class and count, in order of first appearance).
    Differs {
        passed: usize,
        rows: usize,
        causes: Vec<(&'static str, usize)>,
    },
    /// f32 only: refused for the robot (a `Function` term).
    Refused { construct: String },
    /// Anything else: a failure of the check.
    Fail { detail: String },
}

impl Outcome {
    /// The rows column and the result column of the table.
    fn columns(&self) -> (String, String) {
        match self {
            Outcome::Pass { rows } => (format!("{rows}/{rows}"), String::new()),
            Outcome::Differs {
                passed,
                rows,
                causes,
            } => {
                let causes: Vec<String> = causes.iter().map(|(c, n)| format!("{n} {c}")).collect();
                (format!("{passed}/{rows}"), causes.join(", "))
            }
            Outcome::Refused { construct } => ("-".into(), format!("refused: {construct}")),
            Outcome::Fail { detail } => ("-".into(), format!("FAIL: {detail}")),
        }
    }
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

    let outcomes = check_all(&files);
    println!(
        "{:<40} {:>10} {:>10}  f32: rows that part from fuzzylite, by cause \
         (every example also round-trips FLL -> engine -> FLL -> engine)",
        "example", "f64 rows", "f32 rows"
    );
    let mut fail = 0;
    let (mut wide_pass, mut narrow_pass, mut differ, mut refused) = (0, 0, 0, 0);
    let mut classes: Vec<(&str, usize)> = Vec::new();
    for (file, (wide, narrow)) in files.iter().zip(&outcomes) {
        let name = relative(&examples, file);
        let (wide_rows, wide_result) = wide.columns();
        let (narrow_rows, narrow_result) = narrow.columns();
        let result = if wide_result.is_empty() {
            narrow_result
        } else {
            format!("f64 {wide_result}")
        };
        println!("{name:<40} {wide_rows:>10} {narrow_rows:>10}  {result}");
        match wide {
            Outcome::Pass { .. } => wide_pass += 1,
            _ => fail += 1,
        }
        match narrow {
            Outcome::Pass { .. } => narrow_pass += 1,
            Outcome::Differs { causes, .. } => {
                differ += 1;
                for &(class, n) in causes {
                    match classes.iter_mut().find(|(c, _)| *c == class) {
                        Some((_, total)) => *total += n,
                        None => classes.push((class, n)),
                    }
                }
            }
            Outcome::Refused { .. } => refused += 1,
            Outcome::Fail { .. } => fail += 1,
        }
    }
    let classes: Vec<String> = classes.iter().map(|(c, n)| format!("{n} {c}")).collect();
    println!(
        "==> f64: {wide_pass} of {} examples pass every row. f32: {narrow_pass} pass every row, \
         {differ} part on some rows ({}), {refused} refused (Function). {fail} failed ({:.1}s)",
        files.len(),
        classes.join(", "),
        start.elapsed().as_secs_f64()
    );
    if fail > 0 {
        bail!("{fail} fuzzylite example check(s) failed");
    }
    Ok(())
}

/// Checks every file in both precisions, on as many threads as the machine
/// has cores.
fn check_all(files: &[PathBuf]) -> Vec<(Outcome, Outcome)> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = files.len().div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = files
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(|f| check(f)).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| {
                h.join().unwrap_or_else(|_| {
                    let fail = || Outcome::Fail {
                        detail: "the check panicked".into(),
                    };
                    vec![(fail(), fail())]
                })
            })
            .collect()
    })
}

/// Checks one example against its table: in f64, then in f32.
fn check(file: &Path) -> (Outcome, Outcome) {
    let fail = |detail: String| Outcome::Fail { detail };
    let (fll, table) = match (
        std::fs::read_to_string(file),
        std::fs::read_to_string(file.with_extension("fld")),
    ) {
        (Ok(fll), Ok(table)) => (fll, table),
        (Err(e), _) | (_, Err(e)) => {
            let detail = format!("cannot read the example: {e}");
            return (fail(detail.clone()), fail(detail));
        }
    };
    let wide = match gaitlab_fll::read(&fll) {
        Ok(engine) => engine,
        Err(e) => return (fail(format!("not read: {e}")), fail("f64 not read".into())),
    };
    let wide_outcome = check_wide(&wide, &table);
    let narrow_outcome = match gaitlab_fll::read_as::<f32>(&fll) {
        Ok(narrow) => check_narrow(&wide, &narrow, &table),
        Err(FllError::NotOnRobot {
            line, construct, ..
        }) => Outcome::Refused {
            construct: format!("{construct}, line {line}"),
        },
        Err(e) => fail(format!("not read in f32: {e}")),
    };
    (wide_outcome, narrow_outcome)
}

/// The f64 engine against the table: every row must pass.
fn check_wide(engine: &FllEngine<f64>, table: &str) -> Outcome {
    if let Err(detail) = round_trip(engine) {
        return Outcome::Fail { detail };
    }
    let report = match fld::check(engine, table) {
        Ok(report) => report,
        Err(e) => {
            return Outcome::Fail {
                detail: format!("the .fld table: {e}"),
            };
        }
    };
    if report.passed == report.rows {
        return Outcome::Pass { rows: report.rows };
    }
    let detail = report.first_mismatch.map_or(String::new(), |m| {
        format!(
            "{}/{} rows; first at .fld line {}: {} = {}, fuzzylite {}",
            report.passed, report.rows, m.line, m.output, m.got, m.expected
        )
    });
    Outcome::Fail { detail }
}

/// The f32 engine against the table, each row that parts from fuzzylite
/// with its cause; a row without a known cause fails. (Evaluated through
/// `gaitlab_fll::compare`, which is compiled optimised in gaitlab-fll.)
fn check_narrow(wide: &FllEngine<f64>, narrow: &FllEngine<f32>, table: &str) -> Outcome {
    if let Err(detail) = round_trip(narrow) {
        return Outcome::Fail { detail };
    }
    let inputs = narrow.engine.inputs().len();
    let mut lines = Vec::new();
    let mut rows = Vec::new();
    for (index, line) in table.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let Some(values) = fld::parse_row(line).filter(|v| v.len() > inputs) else {
            return Outcome::Fail {
                detail: format!(".fld line {}: not a row", index + 1),
            };
        };
        lines.push(index + 1);
        rows.push(values);
    }
    let given: Vec<Vec<f64>> = rows.iter().map(|r| r[..inputs].to_vec()).collect();
    let compared = match compare::compare(wide, narrow, &given) {
        Ok(compared) => compared,
        Err(e) => {
            return Outcome::Fail {
                detail: e.to_string(),
            };
        }
    };
    let mut passed = 0;
    let mut causes: Vec<(&'static str, usize)> = Vec::new();
    for ((row, values), line) in compared.iter().zip(&rows).zip(&lines) {
        let agrees = row
            .narrow
            .iter()
            .zip(&values[inputs..])
            .all(|(&g, &e)| fld::close(f64::from(g), e));
        if agrees {
            passed += 1;
            continue;
        }
        let cause = compare::cause(wide, narrow, &values[..inputs]);
        if cause == compare::Cause::Other {
            return Outcome::Fail {
                detail: format!(
                    "f32 parts from fuzzylite at .fld line {line} for no known cause \
                     (no degree rounds to 1 or underflows)"
                ),
            };
        }
        match causes.iter_mut().find(|(c, _)| *c == cause.class()) {
            Some((_, n)) => *n += 1,
            None => causes.push((cause.class(), 1)),
        }
    }
    if passed == rows.len() {
        Outcome::Pass { rows: passed }
    } else {
        Outcome::Differs {
            passed,
            rows: rows.len(),
            causes,
        }
    }
}

/// FLL -> engine -> FLL -> engine: the second engine must be the first,
/// field for field (compared through `Debug`, which prints every number so
/// that it reads back to the same bits, NaN included), so it gives the same
/// outputs on every input.
fn round_trip<R: fuzzy_nostd::Real>(engine: &FllEngine<R>) -> Result<(), String> {
    let text = gaitlab_fll::write(engine).map_err(|e| format!("not written back: {e}"))?;
    let again =
        gaitlab_fll::read_as::<R>(&text).map_err(|e| format!("written back, not read: {e}"))?;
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
    crate::install_venv(root, VENV, PYFUZZYLITE, "the fuzzylite check")?;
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
