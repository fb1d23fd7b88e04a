//! `gaitlab fuzzy eval FILE.fll`, `gaitlab fuzzy compare FILE.fll` and
//! `gaitlab fuzzy export FILE.fll`: fuzzylite controllers (FLL) run on
//! fuzzy-nostd's engine, in f64 (fuzzylite's numbers) or in f32 (the
//! robot's), or both side by side.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fuzzy_nostd::Real;
use gaitlab_fll::{Evaluator, FllEngine, compare, fld};

use crate::output;

/// Arguments of `gaitlab fuzzy`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// What to do with the FLL file.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands of `gaitlab fuzzy`.
#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Evaluate an FLL controller on rows of input values read from standard
    /// input (whitespace separated, one column per input variable in the
    /// file's order; blank lines and lines starting with `#` skipped), and
    /// print fuzzylite's FLD table: a header of variable names, then each
    /// row's inputs (as the engine read them: clipped where the variable
    /// locks its range) followed by its outputs.
    Eval {
        /// The controller, in fuzzylite's FLL format.
        #[arg(value_name = "FILE.fll")]
        file: PathBuf,
        /// The engine's number type: f64 gives fuzzylite's numbers; f32 is
        /// what the robot would compute (and refuses `Function` terms).
        #[arg(long, value_enum, default_value_t = Precision::F64)]
        precision: Precision,
    },
    /// Evaluate an FLL controller in f64 and in f32 on rows of input values
    /// read from standard input (as `eval`), and print each row's inputs,
    /// its f64 outputs and its f32 outputs; a row where the two differ
    /// beyond fuzzylite's tolerance ends in `# ` and the cause (a degree
    /// rounding to 1, or underflowing, in f32), and a last `#` line counts
    /// them.
    Compare {
        /// The controller, in fuzzylite's FLL format.
        #[arg(value_name = "FILE.fll")]
        file: PathBuf,
    },
    /// Print an FLL controller back as FLL, as fuzzy-nostd's engine holds it.
    Export {
        /// The controller, in fuzzylite's FLL format.
        #[arg(value_name = "FILE.fll")]
        file: PathBuf,
    },
}

/// The number type an FLL engine computes in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    /// Single precision: the robot's engine.
    F32,
    /// Double precision: fuzzylite's.
    F64,
}

/// Runs `gaitlab fuzzy`.
pub fn run(args: &Args) -> Result<()> {
    let stdin = || std::io::stdin().lock();
    let table = match &args.command {
        Command::Eval {
            file,
            precision: Precision::F64,
        } => eval(&load::<f64>(file)?, stdin())?,
        Command::Eval {
            file,
            precision: Precision::F32,
        } => eval(&load::<f32>(file)?, stdin())?,
        Command::Compare { file } => side_by_side(&load(file)?, &load(file)?, stdin())?,
        Command::Export { file } => {
            let engine = load::<f64>(file)?;
            gaitlab_fll::write(&engine)
                .with_context(|| format!("cannot write `{}` back as FLL", file.display()))?
        }
    };
    output::stdout(&table).context("cannot write to standard output")
}

/// Reads and builds the FLL engine in `path`, computing in `R`.
fn load<R: Real>(path: &Path) -> Result<FllEngine<R>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the FLL file `{}`", path.display()))?;
    gaitlab_fll::read_as::<R>(&text).with_context(|| format!("`{}`", path.display()))
}

/// The FLD table of `engine` over the rows of `input`.
fn eval<R: Real>(engine: &FllEngine<R>, input: impl BufRead) -> Result<String> {
    let mut evaluator = Evaluator::new(engine);
    let mut table = fld::header(engine);
    table.push('\n');
    for (number, values) in rows(engine, input)? {
        let given: Vec<R> = values.iter().map(|&x| R::from_f64(x)).collect();
        let outputs = evaluator
            .evaluate(&given)
            .with_context(|| format!("standard input, line {number}"))?;
        // fuzzylite prints the values its engine read: clipped where locked.
        let read = engine
            .engine
            .inputs()
            .iter()
            .zip(&given)
            .map(|(v, &x)| v.value_of(x));
        let row: Vec<R> = read.chain(outputs).collect();
        table.push_str(&fld::row(&row));
        table.push('\n');
    }
    Ok(table)
}

/// `gaitlab fuzzy compare`: each row's inputs, f64 outputs and f32 outputs,
/// with the cause where they differ.
fn side_by_side(
    wide: &FllEngine<f64>,
    narrow: &FllEngine<f32>,
    input: impl BufRead,
) -> Result<String> {
    let numbered = rows(wide, input)?;
    let inputs: Vec<Vec<f64>> = numbered.into_iter().map(|(_, values)| values).collect();
    let compared = compare::compare(wide, narrow, &inputs).context("evaluating the rows")?;
    let narrow_names = wide.names.outputs.iter().map(|v| format!("{}:f32", v.name));
    let mut table = fld::header(wide);
    for name in narrow_names {
        table.push(' ');
        table.push_str(&name);
    }
    table.push('\n');
    let mut classes: Vec<(&str, usize)> = Vec::new();
    for (values, row) in inputs.iter().zip(&compared) {
        let read = wide
            .engine
            .inputs()
            .iter()
            .zip(values)
            .map(|(v, &x)| v.value_of(x));
        let wide_row: Vec<f64> = read.chain(row.wide.iter().copied()).collect();
        table.push_str(&fld::row(&wide_row));
        table.push(' ');
        table.push_str(&fld::row(&row.narrow));
        if let Some(cause) = &row.cause {
            table.push_str(&format!("  # {cause}"));
            match classes.iter_mut().find(|(c, _)| *c == cause.class()) {
                Some((_, n)) => *n += 1,
                None => classes.push((cause.class(), 1)),
            }
        }
        table.push('\n');
    }
    let differing: usize = classes.iter().map(|(_, n)| n).sum();
    let counts: Vec<String> = classes.iter().map(|(c, n)| format!("{n} {c}")).collect();
    table.push_str(&format!(
        "# {differing} of {} rows differ between f64 and f32{}{}\n",
        compared.len(),
        if counts.is_empty() { "" } else { ": " },
        counts.join(", ")
    ));
    Ok(table)
}

/// The rows of input values in `input`, each with its line number, checked
/// against `engine`'s input count; blank lines and `#` comments skipped.
fn rows<R>(engine: &FllEngine<R>, input: impl BufRead) -> Result<Vec<(usize, Vec<f64>)>> {
    let inputs = &engine.names.inputs;
    let mut rows = Vec::new();
    for (index, line) in input.lines().enumerate() {
        let number = index + 1;
        let line = line.with_context(|| format!("cannot read line {number} of standard input"))?;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let Some(values) = fld::parse_row(line) else {
            bail!("standard input, line {number}: not a row of numbers: `{line}`");
        };
        if values.len() != inputs.len() {
            let names: Vec<&str> = inputs.iter().map(|v| v.name.as_str()).collect();
            bail!(
                "standard input, line {number}: expected {} values (one per input variable: {}), found {}",
                inputs.len(),
                names.join(" "),
                values.len()
            );
        }
        rows.push((number, values));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DIMMER: &str = "\
Engine: dimmer
InputVariable: ambient
  range: 0.000 1.000
  term: dark Ramp 0.500 0.000
  term: bright Ramp 0.500 1.000
OutputVariable: power
  range: 0.000 1.000
  aggregation: none
  defuzzifier: WeightedAverage
  term: low Constant 0.250
  term: high Constant 0.750
RuleBlock:
  rule: if ambient is dark then power is high
  rule: if ambient is bright then power is low
";

    #[test]
    fn eval_prints_the_fld_layout_and_skips_comments() {
        let engine = gaitlab_fll::read(DIMMER).unwrap();
        let table = eval(&engine, "# ambient\n\n0.25\n0.5\n".as_bytes()).unwrap();
        assert_eq!(
            table,
            "ambient power\n0.250000000 0.750000000\n0.500000000 nan\n"
        );
    }

    #[test]
    fn inputs_print_as_the_engine_read_them() {
        let locked = DIMMER.replace(
            "  range: 0.000 1.000\n  term: dark",
            "  range: 0.000 1.000\n  lock-range: true\n  term: dark",
        );
        let engine = gaitlab_fll::read(&locked).unwrap();
        let table = eval(&engine, "1.5\nnan\n".as_bytes()).unwrap();
        assert_eq!(table, "ambient power\n1.000000000 0.250000000\nnan nan\n");
    }

    #[test]
    fn a_wrong_column_count_names_the_line_and_the_variables() {
        let engine = gaitlab_fll::read(DIMMER).unwrap();
        let error = eval(&engine, "0.1\n0.2 0.3\n".as_bytes()).unwrap_err();
        assert_eq!(
            error.to_string(),
            "standard input, line 2: expected 1 values (one per input variable: ambient), found 2"
        );
        let error = eval(&engine, "zero\n".as_bytes()).unwrap_err();
        assert!(error.to_string().contains("line 1: not a row of numbers"));
    }

    /// Issue 17's engine: `t1` (a Bell) is 0.99999995 at 3.7 in f64 and
    /// exactly 1 in f32, and `t2` underflows, so f32 fires no rule there.
    const RANDOM0: &str = include_str!("../../../../fll/tests/fixtures/random0.fll");

    #[test]
    fn eval_is_fuzzylite_in_f64_and_the_robot_in_f32() {
        let wide = eval(&gaitlab_fll::read(RANDOM0).unwrap(), "3.7\n".as_bytes()).unwrap();
        assert_eq!(wide, "in0 out\n3.700000000 0.565970270\n");
        let narrow = gaitlab_fll::read_as::<f32>(RANDOM0).unwrap();
        let narrow = eval(&narrow, "3.7\n".as_bytes()).unwrap();
        // The robot reads 3.7 as the nearest f32.
        assert_eq!(narrow, "in0 out\n3.700000048 nan\n");
    }

    #[test]
    fn compare_marks_the_rows_that_differ_with_their_cause() {
        let wide = gaitlab_fll::read(RANDOM0).unwrap();
        let narrow = gaitlab_fll::read_as::<f32>(RANDOM0).unwrap();
        let table = side_by_side(&wide, &narrow, "0.0\n3.7\n".as_bytes()).unwrap();
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines[0], "in0 out out:f32");
        assert!(!lines[1].contains('#'), "{table}");
        assert!(
            lines[2].starts_with("3.700000000 0.565970270 nan  # rounding to 1 (in0 is t1: 9.9999"),
            "{table}"
        );
        assert_eq!(
            lines[3],
            "# 1 of 2 rows differ between f64 and f32: 1 rounding to 1"
        );
    }

    #[test]
    fn a_missing_file_is_named() {
        let error = load::<f64>(Path::new("/nonexistent/x.fll")).unwrap_err();
        assert!(format!("{error:#}").contains("cannot read the FLL file `/nonexistent/x.fll`"));
    }
}
