//! fuzzylite's FLD data layout: a header of variable names, then one row of
//! whitespace-separated numbers per evaluation, inputs then outputs; and the
//! check of an engine against such a table within fuzzylite's tolerance.

use fuzzy_nostd::Real;

use crate::{Evaluator, FllEngine, FllError};

/// fuzzylite's tolerance when its tests compare against an FLD table:
/// `1e-3`, here absolute or relative (the larger allowance wins).
pub const TOLERANCE: f64 = 1e-3;

/// The header line of an engine's FLD table: input names, then output names.
pub fn header<R>(engine: &FllEngine<R>) -> String {
    let names = &engine.names;
    let all: Vec<&str> = names
        .inputs
        .iter()
        .chain(&names.outputs)
        .map(|v| v.name.as_str())
        .collect();
    all.join(" ")
}

/// One FLD row: each value with nine decimals, `nan`, `inf` or `-inf`.
pub fn row<R: Real>(values: &[R]) -> String {
    let words: Vec<String> = values
        .iter()
        .map(|&x| {
            if x.is_nan() {
                "nan".to_owned()
            } else if !x.is_finite() {
                if x > R::ZERO { "inf" } else { "-inf" }.to_owned()
            } else {
                format!("{x:.9}")
            }
        })
        .collect();
    words.join(" ")
}

/// Reads the numbers of one row (`nan`, `inf` included); `None` if a word
/// is not a number.
pub fn parse_row(line: &str) -> Option<Vec<f64>> {
    line.split_whitespace()
        .map(|w| match w {
            "nan" | "NaN" => Some(f64::NAN),
            "inf" | "+inf" => Some(f64::INFINITY),
            "-inf" => Some(f64::NEG_INFINITY),
            _ => w.parse::<f64>().ok(),
        })
        .collect()
}

/// Whether `got` equals fuzzylite's `expected` within [`TOLERANCE`]: NaN
/// only where NaN is expected, infinities exactly.
pub fn close(got: f64, expected: f64) -> bool {
    if expected.is_nan() || got.is_nan() {
        return expected.is_nan() && got.is_nan();
    }
    if expected.is_infinite() || got.is_infinite() {
        return got == expected;
    }
    let error = (got - expected).abs();
    error <= TOLERANCE || error <= TOLERANCE * expected.abs()
}

/// The first row where an engine disagrees with its FLD table.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// The row's line in the FLD text, from 1.
    pub line: usize,
    /// The output's name.
    pub output: String,
    /// What the engine gave.
    pub got: f64,
    /// What fuzzylite gave.
    pub expected: f64,
}

/// How an engine fared against an FLD table.
#[derive(Debug, Clone, PartialEq)]
pub struct Conformance {
    /// Rows checked.
    pub rows: usize,
    /// Rows where every output was within tolerance.
    pub passed: usize,
    /// The first disagreement, if any.
    pub first_mismatch: Option<Mismatch>,
}

/// Evaluates `engine` on every row of the FLD table `fld` (in order, so
/// that previous values carry over as in fuzzylite) and compares.
/// In `f64`, fuzzylite's precision (compiled here, optimised, whoever calls
/// it; [`crate::compare`] holds the `f32` side).
pub fn check(engine: &FllEngine<f64>, fld: &str) -> Result<Conformance, FllError> {
    let inputs = engine.engine.inputs().len();
    let outputs = engine.engine.outputs().len();
    let mut evaluator = Evaluator::new(engine);
    let mut report = Conformance {
        rows: 0,
        passed: 0,
        first_mismatch: None,
    };
    let mut lines = fld.lines().enumerate();
    lines.next(); // the header
    for (index, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let syntax = |message: String| FllError::Syntax {
            line: index + 1,
            message,
        };
        let values = parse_row(line).ok_or_else(|| syntax("not a row of numbers".into()))?;
        if values.len() != inputs + outputs {
            return Err(syntax(format!(
                "expected {} values ({inputs} inputs, {outputs} outputs), found {}",
                inputs + outputs,
                values.len()
            )));
        }
        let given = &values[..inputs];
        let got = evaluator.evaluate(given)?;
        report.rows += 1;
        let mismatch = got
            .iter()
            .zip(&values[inputs..])
            .zip(&engine.names.outputs)
            .find(|((g, e), _)| !close(**g, **e));
        match mismatch {
            None => report.passed += 1,
            Some(((&got, &expected), output)) => {
                report.first_mismatch.get_or_insert(Mismatch {
                    line: index + 1,
                    output: output.name.clone(),
                    got,
                    expected,
                });
            }
        }
    }
    Ok(report)
}
