//! Rules: `if antecedent then output is term [and ...] [with weight]`.

use heapless::Vec;

use super::antecedent::{Antecedent, DEFAULT_ANTECEDENT_TOKENS};
use crate::hedge::Hedge;
use crate::math::Real;

/// How many hedges one conclusion may carry (`then y is very high`).
pub const CONCLUSION_HEDGES: usize = 2;

/// One conclusion of a rule: `output is [hedges] term`.
#[derive(Debug, Clone, PartialEq)]
pub struct Conclusion {
    /// Index of the output variable.
    pub output: u8,
    /// Index of the term of that output.
    pub term: u8,
    /// Hedges on the rule's degree, in the order written. As in fuzzylite,
    /// they apply right to left and their effect carries over to the
    /// conclusions after this one in the same rule.
    pub hedges: Vec<Hedge, CONCLUSION_HEDGES>,
}

impl Conclusion {
    /// `output is term`, without hedges.
    pub const fn new(output: u8, term: u8) -> Self {
        Conclusion {
            output,
            term,
            hedges: Vec::new(),
        }
    }
}

/// A rule with at most `C` conclusions, usually one.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule<const N: usize = DEFAULT_ANTECEDENT_TOKENS, const C: usize = 1, R = f32> {
    /// The condition.
    pub antecedent: Antecedent<N>,
    /// What the rule concludes, in order.
    pub conclusions: Vec<Conclusion, C>,
    /// Multiplies the antecedent's degree (fuzzylite's `with w`); usually 1.
    pub weight: R,
}

impl<const N: usize, const C: usize, R: Real> Rule<N, C, R> {
    /// `if antecedent then output is term`, with weight 1 (with `C = 0`,
    /// a rule without conclusion, which the engine refuses).
    pub fn new(antecedent: Antecedent<N>, output: u8, term: u8) -> Self {
        let mut conclusions = Vec::new();
        let _ = conclusions.push(Conclusion::new(output, term));
        Rule {
            antecedent,
            conclusions,
            weight: R::ONE,
        }
    }

    /// `if antecedent then` the given conclusions; `None` if there are more
    /// than `C`.
    pub fn with_conclusions(
        antecedent: Antecedent<N>,
        conclusions: impl IntoIterator<Item = Conclusion>,
    ) -> Option<Self> {
        let mut list = Vec::new();
        for conclusion in conclusions {
            list.push(conclusion).ok()?;
        }
        Some(Rule {
            antecedent,
            conclusions: list,
            weight: R::ONE,
        })
    }

    /// The same rule with another weight.
    pub fn with_weight(mut self, weight: R) -> Self {
        self.weight = weight;
        self
    }
}
