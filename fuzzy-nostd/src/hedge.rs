//! Hedges: words that modify a proposition's degree (`x is very cold`).
//!
//! Formulas are fuzzylite's (pyfuzzylite 8.0, `fuzzylite/hedge.py`). In a
//! proposition `x is h1 h2 term` the hedges apply right to left, the one
//! nearest the term first: `h1(h2(term(x)))`.

use crate::math::Real;

/// A hedge, fuzzylite's six.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Hedge {
    /// `any`: 1 whatever the degree (`x is any` holds always).
    Any,
    /// `extremely`: `2 d^2` up to 0.5, `1 - 2 (1 - d)^2` above.
    Extremely,
    /// `not`: `1 - d`.
    Not,
    /// `seldom`: `sqrt(d / 2)` up to 0.5, `1 - sqrt((1 - d) / 2)` above.
    Seldom,
    /// `somewhat`: `sqrt(d)`.
    Somewhat,
    /// `very`: `d^2`.
    Very,
}

impl Hedge {
    /// Every hedge, in the order of [`Hedge::name`]'s alphabet.
    pub const ALL: [Hedge; 6] = [
        Hedge::Any,
        Hedge::Extremely,
        Hedge::Not,
        Hedge::Seldom,
        Hedge::Somewhat,
        Hedge::Very,
    ];

    /// The hedge applied to a degree `d`. NaN stays NaN except under `any`.
    pub fn apply<R: Real>(self, d: R) -> R {
        match self {
            Hedge::Any => R::ONE,
            Hedge::Extremely => {
                if d <= R::HALF {
                    R::TWO * (d * d)
                } else {
                    let c = R::ONE - d;
                    R::ONE - R::TWO * (c * c)
                }
            }
            Hedge::Not => R::ONE - d,
            Hedge::Seldom => {
                if d <= R::HALF {
                    (R::HALF * d).sqrt()
                } else {
                    R::ONE - (R::HALF * (R::ONE - d)).sqrt()
                }
            }
            Hedge::Somewhat => d.sqrt(),
            Hedge::Very => d * d,
        }
    }

    /// The hedge's word in rules (`very`, `not`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Hedge::Any => "any",
            Hedge::Extremely => "extremely",
            Hedge::Not => "not",
            Hedge::Seldom => "seldom",
            Hedge::Somewhat => "somewhat",
            Hedge::Very => "very",
        }
    }

    /// The hedge whose word is `name`.
    pub fn from_name(name: &str) -> Option<Hedge> {
        Hedge::ALL.into_iter().find(|h| h.name() == name)
    }
}
