//! T-norms (fuzzy AND, implication) and S-norms (fuzzy OR, aggregation).
//!
//! Formulas are fuzzylite's (pyfuzzylite 8.0, `fuzzylite/norm.py`), NaN
//! behaviour included: `min`, `max` and arithmetic propagate NaN as numpy's
//! do, while a norm that compares first (drastic, nilpotent) gives what the
//! comparison gives, e.g. `DrasticSum(NaN, 0.5) = 1`.

use crate::math::{Real, nan_max, nan_min};

/// A triangular norm: how the degrees of two propositions combine under AND,
/// and how a rule's degree shapes its consequent under Mamdani implication.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TNorm {
    /// `min(a, b)`.
    Minimum,
    /// `a * b`.
    AlgebraicProduct,
    /// `max(0, a + b - 1)` (Lukasiewicz).
    BoundedDifference,
    /// `min(a, b)` if `max(a, b) = 1`, else 0.
    DrasticProduct,
    /// `a b / (2 - (a + b - a b))`.
    EinsteinProduct,
    /// `a b / (a + b - a b)`, 0 when `a + b = 0`.
    HamacherProduct,
    /// `min(a, b)` if `a + b > 1`, else 0.
    NilpotentMinimum,
}

impl TNorm {
    /// Combines two degrees.
    pub fn compute<R: Real>(self, a: R, b: R) -> R {
        match self {
            TNorm::Minimum => nan_min(a, b),
            TNorm::AlgebraicProduct => a * b,
            TNorm::BoundedDifference => nan_max(R::ZERO, a + b - R::ONE),
            TNorm::DrasticProduct => {
                if nan_max(a, b) == R::ONE {
                    nan_min(a, b)
                } else {
                    R::ZERO
                }
            }
            TNorm::EinsteinProduct => (a * b) / (R::TWO - (a + b - a * b)),
            TNorm::HamacherProduct => {
                if a + b != R::ZERO {
                    (a * b) / (a + b - a * b)
                } else {
                    R::ZERO
                }
            }
            TNorm::NilpotentMinimum => {
                if a + b > R::ONE {
                    nan_min(a, b)
                } else {
                    R::ZERO
                }
            }
        }
    }
}

/// A triangular conorm: how the degrees of two propositions combine under OR,
/// and how the activated terms of an output are aggregated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SNorm {
    /// `max(a, b)`.
    Maximum,
    /// `a + b - a b` (probabilistic sum).
    AlgebraicSum,
    /// `min(1, a + b)`.
    BoundedSum,
    /// `max(a, b)` if `min(a, b) = 0`, else 1.
    DrasticSum,
    /// `(a + b) / (1 + a b)`.
    EinsteinSum,
    /// `(a + b - 2 a b) / (1 - a b)`, 1 when `a b = 1`.
    HamacherSum,
    /// `max(a, b)` if `a + b < 1`, else 1.
    NilpotentMaximum,
    /// `(a + b) / max(1, a + b)`.
    NormalizedSum,
    /// `a + b`.
    UnboundedSum,
}

impl SNorm {
    /// Combines two degrees.
    pub fn compute<R: Real>(self, a: R, b: R) -> R {
        match self {
            SNorm::Maximum => nan_max(a, b),
            SNorm::AlgebraicSum => a + b - (a * b),
            SNorm::BoundedSum => nan_min(R::ONE, a + b),
            SNorm::DrasticSum => {
                if nan_min(a, b) == R::ZERO {
                    nan_max(a, b)
                } else {
                    R::ONE
                }
            }
            SNorm::EinsteinSum => (a + b) / (R::ONE + a * b),
            SNorm::HamacherSum => {
                if a * b != R::ONE {
                    (a + b - R::TWO * a * b) / (R::ONE - a * b)
                } else {
                    R::ONE
                }
            }
            SNorm::NilpotentMaximum => {
                if a + b < R::ONE {
                    nan_max(a, b)
                } else {
                    R::ONE
                }
            }
            SNorm::NormalizedSum => (a + b) / nan_max(R::ONE, a + b),
            SNorm::UnboundedSum => a + b,
        }
    }
}
