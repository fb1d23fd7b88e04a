//! The one error type of this crate.

use std::fmt;

/// Everything that can go wrong reading, writing or evaluating an FLL engine.
///
/// Each variant says where (the line of the FLL text, counted from 1) and
/// what, so that a person can fix the file.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FllError {
    /// The text is not well-formed FLL.
    Syntax {
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Valid FLL that fuzzy-nostd does not implement; nothing is approximated.
    Unsupported {
        /// The line, from 1.
        line: usize,
        /// The construct, as written (`Function`, `enabled: false`, ...).
        construct: String,
        /// What is supported in its place.
        supported: String,
    },
    /// Valid FLL that runs on the host but not on the robot (in `f32`): a
    /// `Function` term.
    NotOnRobot {
        /// The line, from 1.
        line: usize,
        /// The construct (the term and its kind).
        construct: String,
        /// Why the robot cannot run it.
        why: String,
    },
    /// The engine refused what the line builds (a capacity, a reference, an
    /// operator the rule block lacks).
    Engine {
        /// The line, from 1.
        line: usize,
        /// What the engine said.
        source: fuzzy_nostd::Error,
    },
    /// The engine holds something FLL cannot express (for example `NOT`
    /// over a compound expression, built with the Rust API).
    NotExpressible {
        /// What cannot be written.
        what: String,
    },
    /// Evaluating the engine failed (a wrong number of inputs).
    Evaluate(fuzzy_nostd::Error),
}

impl fmt::Display for FllError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FllError::Syntax { line, message } => write!(f, "line {line}: {message}"),
            FllError::Unsupported {
                line,
                construct,
                supported,
            } => write!(
                f,
                "line {line}: `{construct}` is not supported; supported: {supported}"
            ),
            FllError::NotOnRobot {
                line,
                construct,
                why,
            } => write!(
                f,
                "line {line}: {construct} cannot run on the robot (f32): {why}"
            ),
            FllError::Engine { line, source } => write!(f, "line {line}: {source}"),
            FllError::NotExpressible { what } => write!(f, "cannot be written as FLL: {what}"),
            FllError::Evaluate(source) => write!(f, "evaluation failed: {source}"),
        }
    }
}

impl std::error::Error for FllError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            FllError::Engine { source, .. } | FllError::Evaluate(source) => Some(source),
            _ => None,
        }
    }
}
