//! Input and output variables, and how an output's result is formed.

use heapless::Vec;

use crate::Error;
use crate::math::{Real, clip};
use crate::norm::SNorm;
use crate::term::Term;

/// An input variable: a range and the terms that describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct InputVariable<const T: usize, R = f32> {
    /// Lower end of the range.
    pub minimum: R,
    /// Upper end of the range.
    pub maximum: R,
    /// Clip input values to the range before fuzzifying them.
    pub lock_range: bool,
    /// The terms, referred to by index in rules.
    pub terms: Vec<Term<R>, T>,
}

impl<const T: usize, R: Real> InputVariable<T, R> {
    /// A variable over `[minimum, maximum]` without terms and without range lock.
    pub const fn new(minimum: R, maximum: R) -> Self {
        InputVariable {
            minimum,
            maximum,
            lock_range: false,
            terms: Vec::new(),
        }
    }

    /// Adds a term and returns its index.
    pub fn add_term(&mut self, term: Term<R>) -> Result<u8, Error> {
        super::push_indexed(&mut self.terms, term, "terms of a variable")
    }

    /// The value the engine reads for the input value `given`: clipped to
    /// the range if the variable locks it (NaN stays NaN), else `given`.
    pub fn value_of(&self, given: R) -> R {
        if self.lock_range {
            clip(given, self.minimum, self.maximum)
        } else {
            given
        }
    }
}

/// Which membership a weighted defuzzifier reads at a term's degree `w`
/// (fuzzylite's `WeightedDefuzzifier.Type`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// Decided at each evaluation from the terms the rules conclude with:
    /// Takagi-Sugeno if all are [`Term::is_takagi_sugeno`], Tsukamoto if all
    /// are [`Term::is_monotonic`], the plain membership if none is either;
    /// a mix of kinds gives NaN (fuzzylite raises an error).
    Automatic,
    /// `z = term(w)`: the term's value ([`Term::Constant`], [`Term::Linear`]).
    TakagiSugeno,
    /// `z = term.tsukamoto(w)`: the `x` where the monotonic term reaches `w`.
    Tsukamoto,
}

/// How an output's fuzzy result becomes one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Defuzzifier {
    /// The centroid of the aggregated fuzzy set, sampled at `resolution`
    /// midpoints of the output range (fuzzylite's default resolution is 1000).
    Centroid {
        /// Number of divisions of the range.
        resolution: u16,
    },
    /// The sample that splits the area of the fuzzy set in halves (the mean
    /// of the samples nearest to it).
    Bisector {
        /// Number of divisions of the range.
        resolution: u16,
    },
    /// The mean of the samples where the fuzzy set is highest (and above 0).
    MeanOfMaximum {
        /// Number of divisions of the range.
        resolution: u16,
    },
    /// The smallest sample where the fuzzy set is highest (and above 0).
    SmallestOfMaximum {
        /// Number of divisions of the range.
        resolution: u16,
    },
    /// The largest sample where the fuzzy set is highest (and above 0).
    LargestOfMaximum {
        /// Number of divisions of the range.
        resolution: u16,
    },
    /// Takagi-Sugeno / Tsukamoto: `sum(w z) / sum(w)`.
    WeightedAverage(Weighting),
    /// Takagi-Sugeno / Tsukamoto: `sum(w z)` (NaN when `sum(w) = 0`, as
    /// fuzzylite computes it as `(sum(w z) / sum(w)) sum(w)`).
    WeightedSum(Weighting),
}

impl Defuzzifier {
    /// The resolution of an integral defuzzifier (one that samples the fuzzy
    /// set over the range); `None` for the weighted ones.
    pub const fn resolution(self) -> Option<u16> {
        match self {
            Defuzzifier::Centroid { resolution }
            | Defuzzifier::Bisector { resolution }
            | Defuzzifier::MeanOfMaximum { resolution }
            | Defuzzifier::SmallestOfMaximum { resolution }
            | Defuzzifier::LargestOfMaximum { resolution } => Some(resolution),
            Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => None,
        }
    }
}

/// An output variable: a range, the terms rules conclude with, and how the
/// result is formed.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputVariable<const T: usize, R = f32> {
    /// Lower end of the range (integral defuzzifiers sample from here).
    pub minimum: R,
    /// Upper end of the range (integral defuzzifiers sample to here).
    pub maximum: R,
    /// Clip the result to the range.
    pub lock_range: bool,
    /// When the result is NaN, keep the value of the previous evaluation
    /// (the `value` of the output's [`super::Inference`] passed in).
    pub lock_previous: bool,
    /// The value when the result is (still) NaN (no rule fired, or a NaN
    /// input); NaN keeps the NaN, as fuzzylite's default does.
    pub default_value: R,
    /// How the result is formed.
    pub defuzzifier: Defuzzifier,
    /// How activated terms combine (required by the integral defuzzifiers;
    /// for the weighted ones `None` means a plain sum).
    pub aggregation: Option<SNorm>,
    /// The terms, referred to by index in rules.
    pub terms: Vec<Term<R>, T>,
}

impl<const T: usize, R: Real> OutputVariable<T, R> {
    /// An output over `[minimum, maximum]` with the given defuzzifier, no
    /// terms, NaN default, no aggregation, no range lock, no previous lock.
    pub const fn new(minimum: R, maximum: R, defuzzifier: Defuzzifier) -> Self {
        OutputVariable {
            minimum,
            maximum,
            lock_range: false,
            lock_previous: false,
            default_value: R::NAN,
            defuzzifier,
            aggregation: None,
            terms: Vec::new(),
        }
    }

    /// Adds a term and returns its index.
    pub fn add_term(&mut self, term: Term<R>) -> Result<u8, Error> {
        super::push_indexed(&mut self.terms, term, "terms of a variable")
    }
}
