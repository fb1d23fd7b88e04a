//! `gaitlab fuzzy eval FILE.fll` and `gaitlab fuzzy export FILE.fll`: fuzzylite
//! controllers (FLL) run on fuzzy-nostd's engine.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use gaitlab_fll::{Evaluator, FllEngine, fld};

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
    },
    /// Print an FLL controller back as FLL, as fuzzy-nostd's engine holds it.
    Export {
        /// The controller, in fuzzylite's FLL format.
        #[arg(value_name = "FILE.fll")]
        file: PathBuf,
    },
}

/// Runs `gaitlab fuzzy`.
pub fn run(args: &Args) -> Result<()> {
    match &args.command {
        Command::Eval { file } => {
            let engine = load(file)?;
            let table = eval(&engine, std::io::stdin().lock())?;
            output::stdout(&table).context("cannot write to standard output")
        }
        Command::Export { file } => {
            let engine = load(file)?;
            let text = gaitlab_fll::write(&engine)
                .with_context(|| format!("cannot write `{}` back as FLL", file.display()))?;
            output::stdout(&text).context("cannot write to standard output")
        }
    }
}

/// Reads and builds the FLL engine in `path`.
fn load(path: &Path) -> Result<FllEngine> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the FLL file `{}`", path.display()))?;
    gaitlab_fll::read(&text).with_context(|| format!("`{}`", path.display()))
}

/// The FLD table of `engine` over the rows of `input`.
fn eval(engine: &FllEngine, input: impl BufRead) -> Result<String> {
    let inputs = &engine.names.inputs;
    let mut evaluator = Evaluator::new(engine);
    let mut table = fld::header(engine);
    table.push('\n');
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
        let given: Vec<f32> = values.iter().map(|&x| x as f32).collect();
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
        let row: Vec<f32> = read.chain(outputs).collect();
        table.push_str(&fld::row(&row));
        table.push('\n');
    }
    Ok(table)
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

    #[test]
    fn a_missing_file_is_named() {
        let error = load(Path::new("/nonexistent/x.fll")).unwrap_err();
        assert!(format!("{error:#}").contains("cannot read the FLL file `/nonexistent/x.fll`"));
    }
}
