//! The same controller in `f64` (fuzzylite's precision, the host's) and in
//! `f32` (the robot's), row by row: where the two part, and why.
//!
//! A row *differs* when some output is not within fuzzylite's tolerance
//! ([`fld::close`]) of the other precision's. Its [`Cause`] is read from the
//! input terms' memberships at the row's inputs, in both precisions: a
//! degree so near 1 that `f32` rounds it to 1 or loses `1 - d` beyond
//! fuzzylite's tolerance (so `not term` is 0 or a few bits, and an inverse
//! such as Tsukamoto's `ln(1/w - 1)` is infinite or far off), or a positive
//! degree below `f32`'s smallest normal number (it underflows, so a rule
//! that should fire does not). Rows that differ for neither reason are
//! [`Cause::Other`].

use std::fmt;

use fuzzy_nostd::Real;
use fuzzy_nostd::term::{Context, NoFunctions};

use crate::{Evaluator, FllEngine, FllError, fld};

/// Why a row's `f32` outputs part from its `f64` outputs.
#[derive(Debug, Clone, PartialEq)]
pub enum Cause {
    /// A degree so near 1 that `f32` loses `1 - d`: it is 1 in `f32`, or
    /// `1 - d` is off by more than fuzzylite's tolerance (relative), as
    /// within a few units of f32's epsilon (2^-23) of 1.
    RoundingToOne {
        /// The proposition, `input is term`.
        proposition: String,
        /// Its degree in `f64`.
        degree: f64,
    },
    /// A positive degree below `f32`'s smallest normal number.
    Underflow {
        /// The proposition, `input is term`.
        proposition: String,
        /// Its degree in `f64`.
        degree: f64,
    },
    /// Neither: rounding elsewhere in the inference.
    Other,
}

impl Cause {
    /// The class of the cause: `rounding to 1`, `underflow` or `other`.
    pub fn class(&self) -> &'static str {
        match self {
            Cause::RoundingToOne { .. } => "rounding to 1",
            Cause::Underflow { .. } => "underflow",
            Cause::Other => "other",
        }
    }
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::RoundingToOne {
                proposition,
                degree,
            }
            | Cause::Underflow {
                proposition,
                degree,
            } => write!(f, "{} ({proposition}: {degree:e} in f64)", self.class()),
            Cause::Other => f.write_str(self.class()),
        }
    }
}

/// One row in both precisions.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The outputs in `f64`.
    pub wide: Vec<f64>,
    /// The outputs in `f32`.
    pub narrow: Vec<f32>,
    /// Why they part; `None` when every output agrees within tolerance.
    pub cause: Option<Cause>,
}

/// Evaluates `wide` (`f64`) and `narrow` (`f32`, the same controller read
/// with [`crate::read_as`]) on `rows` of input values, in order (previous
/// values carry over as in fuzzylite), and compares them row by row.
pub fn compare(
    wide: &FllEngine<f64>,
    narrow: &FllEngine<f32>,
    rows: &[Vec<f64>],
) -> Result<Vec<Row>, FllError> {
    let mut wide_evaluator = Evaluator::new(wide);
    let mut narrow_evaluator = Evaluator::new(narrow);
    rows.iter()
        .map(|inputs| {
            let narrow_inputs: Vec<f32> = inputs.iter().map(|&x| f32::from_f64(x)).collect();
            let wide_outputs = wide_evaluator.evaluate(inputs)?;
            let narrow_outputs = narrow_evaluator.evaluate(&narrow_inputs)?;
            let differs = wide_outputs
                .iter()
                .zip(&narrow_outputs)
                .any(|(&w, &n)| !fld::close(f64::from(n), w));
            Ok(Row {
                cause: differs.then(|| cause(wide, narrow, inputs)),
                wide: wide_outputs,
                narrow: narrow_outputs,
            })
        })
        .collect()
}

/// The first input term (in the order of the variables and their terms)
/// whose degree at `inputs` is below 1 in `f64` and whose `1 - d` f32
/// does not hold to fuzzylite's tolerance ([`Cause::RoundingToOne`]), or
/// positive in `f64` but below `f32`'s
/// smallest normal number there and in `f32` ([`Cause::Underflow`]); else
/// [`Cause::Other`]. `wide` and `narrow` are the same controller in `f64` and
/// in `f32`.
pub fn cause(wide: &FllEngine<f64>, narrow: &FllEngine<f32>, inputs: &[f64]) -> Cause {
    let narrow_inputs: Vec<f32> = inputs.iter().map(|&x| f32::from_f64(x)).collect();
    let wide_values = read_values(wide, inputs);
    let narrow_values = read_values(narrow, &narrow_inputs);
    let wide_context = Context {
        pool: wide.engine.pool(),
        inputs: &wide_values,
        functions: NoFunctions,
    };
    let narrow_context = Context {
        pool: narrow.engine.pool(),
        inputs: &narrow_values,
        functions: NoFunctions,
    };
    let variables = wide
        .engine
        .inputs()
        .iter()
        .zip(narrow.engine.inputs())
        .zip(wide_values.iter().zip(&narrow_values))
        .zip(&wide.names.inputs);
    let smallest = f64::from(f32::MIN_POSITIVE);
    for (((wide_variable, narrow_variable), (&x, &narrow_x)), names) in variables {
        let terms = wide_variable.terms.iter().zip(&narrow_variable.terms);
        for ((wide_term, narrow_term), term_name) in terms.zip(&names.terms) {
            let degree = wide_term.membership_in(x, &wide_context);
            let held = f64::from(narrow_term.membership_in(narrow_x, &narrow_context));
            let proposition = || format!("{} is {term_name}", names.name);
            let complement_error = ((1.0 - held) - (1.0 - degree)).abs();
            if degree < 1.0 && complement_error > fld::TOLERANCE * (1.0 - degree) {
                return Cause::RoundingToOne {
                    proposition: proposition(),
                    degree,
                };
            }
            if degree > 0.0 && degree < smallest && held < smallest {
                return Cause::Underflow {
                    proposition: proposition(),
                    degree,
                };
            }
        }
    }
    Cause::Other
}

/// The input values as `engine` reads them (clipped where locked).
fn read_values<R: Real>(engine: &FllEngine<R>, inputs: &[R]) -> Vec<R> {
    engine
        .engine
        .inputs()
        .iter()
        .zip(inputs)
        .map(|(v, &x)| v.value_of(x))
        .collect()
}
