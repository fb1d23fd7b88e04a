//! # gaitlab-fll — fuzzylite's FLL format for fuzzy-nostd engines
//!
//! **Side: host.** FLL is the text format of fuzzylite, the reference
//! fuzzy-logic library; many controllers are written in it, and fuzzylite's
//! examples ship with expected outputs. This crate reads FLL into a
//! fuzzy-nostd engine ([`read`]), prints an engine back as FLL ([`write`]),
//! and evaluates it over rows of inputs as fuzzylite does ([`Evaluator`]).
//!
//! An engine computes in `f64` unless asked otherwise: fuzzylite's
//! precision, so that the host gives fuzzylite's numbers. [`read_as`] with
//! `f32` builds what the robot would compute for the same controller, and
//! [`compare`] evaluates both and names the cause of each row where they
//! part. `Function` terms (formulas, [`formula`]) are evaluated on the host
//! with the `exmex` crate; in `f32` they are refused with the term's line and
//! why ([`FllError::NotOnRobot`]).
//!
//! What fuzzy-nostd does not implement is refused with the line, the
//! construct and what is supported instead ([`FllError::Unsupported`]):
//! term heights other than 1, activation methods other than `General`,
//! disabled variables or blocks. Nothing is approximated.
//!
//! ```
//! let fll = "\
//! Engine: dimmer
//! InputVariable: ambient
//!   range: 0.000 1.000
//!   term: dark Triangle 0.000 0.250 0.500
//!   term: bright Triangle 0.500 0.750 1.000
//! OutputVariable: power
//!   range: 0.000 1.000
//!   aggregation: Maximum
//!   defuzzifier: Centroid 200
//!   term: low Triangle 0.000 0.250 0.500
//!   term: high Triangle 0.500 0.750 1.000
//! RuleBlock:
//!   implication: Minimum
//!   rule: if ambient is dark then power is high
//!   rule: if ambient is bright then power is low
//! ";
//! let engine = gaitlab_fll::read(fll)?;
//! let power = gaitlab_fll::Evaluator::new(&engine).evaluate(&[0.25])?;
//! assert!((power[0] - 0.75).abs() < 1e-3);
//! // Written back and read again, the engine is the same (NaN defaults make
//! // `==` on engines false, so compare the text).
//! let text = gaitlab_fll::write(&engine)?;
//! assert_eq!(gaitlab_fll::write(&gaitlab_fll::read(&text)?)?, text);
//! # Ok::<(), gaitlab_fll::FllError>(())
//! ```

#![forbid(unsafe_code)]

pub mod compare;
mod error;
pub mod fld;
pub mod formula;
mod model;
mod reader;
mod rule_text;
mod vocabulary;
mod writer;

pub use error::FllError;
pub use model::{
    BlockNames, CONCLUSIONS, Evaluator, FllEngine, HostEngine, HostRule, Names, TOKENS,
    VariableNames,
};
pub use reader::{read, read_as};
pub use vocabulary::number;
pub use writer::write;
