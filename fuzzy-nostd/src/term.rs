//! Membership functions ("terms" in fuzzylite's vocabulary).
//!
//! Every formula is fuzzylite's (pyfuzzylite 8.0, `fuzzylite/term.py`),
//! including its edge cases, so that results agree with the field's reference
//! library; `tests/fuzzylite.rs` checks them against values computed with it.
//! A membership is total: it is defined for every `x`, NaN included, and
//! never panics. NaN in gives NaN out, as in fuzzylite; degenerate shapes
//! give what fuzzylite gives (for example a [`Term::Ramp`] whose start equals
//! its end is NaN everywhere).

use crate::math;

/// A membership function over one variable.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Term {
    /// 0 outside `[left, right]`, 1 at `top`, linear in between.
    Triangle {
        /// Where the membership starts rising from 0.
        left: f32,
        /// Where the membership is 1.
        top: f32,
        /// Where the membership is back to 0.
        right: f32,
    },
    /// 0 outside `[bottom_left, bottom_right]`, 1 on `[top_left, top_right]`,
    /// linear on the flanks. Infinite bottoms make one-sided shoulders.
    Trapezoid {
        /// Where the rising flank starts.
        bottom_left: f32,
        /// Where the plateau starts.
        top_left: f32,
        /// Where the plateau ends.
        top_right: f32,
        /// Where the falling flank ends.
        bottom_right: f32,
    },
    /// 1 on `[start, end]` (in either order), 0 elsewhere.
    Rectangle {
        /// One edge.
        start: f32,
        /// The other edge.
        end: f32,
    },
    /// A shoulder: 0 before `start`, 1 after `end`, linear in between. With
    /// `start < end` it rises to the right (a right shoulder); with
    /// `start > end` it rises to the left (a left shoulder).
    Ramp {
        /// Where the membership is 0.
        start: f32,
        /// Where the membership reaches 1.
        end: f32,
    },
    /// `exp(-(x - mean)^2 / (2 sd^2))`.
    Gaussian {
        /// Centre.
        mean: f32,
        /// Standard deviation.
        standard_deviation: f32,
    },
    /// Generalised bell `1 / (1 + |(x - center) / width|^(2 slope))`.
    Bell {
        /// Centre.
        center: f32,
        /// Half width at membership 0.5.
        width: f32,
        /// Steepness of the flanks.
        slope: f32,
    },
    /// Logistic `1 / (1 + exp(-slope (x - inflection)))`.
    Sigmoid {
        /// Where the membership is 0.5.
        inflection: f32,
        /// Steepness; negative slopes fall to the right.
        slope: f32,
    },
    /// A sharp peak `exp(-|10 / width (x - center)|)`.
    Spike {
        /// Where the membership is 1.
        center: f32,
        /// Width of the peak.
        width: f32,
    },
    /// The same value whatever `x`: the consequent of zero-order
    /// Takagi-Sugeno rules (a singleton output).
    Constant {
        /// The value.
        value: f32,
    },
}

impl Term {
    /// A left shoulder: 1 up to `full`, falling to 0 at `zero` (`full < zero`).
    pub const fn left_shoulder(full: f32, zero: f32) -> Self {
        Term::Ramp {
            start: zero,
            end: full,
        }
    }

    /// A right shoulder: 0 up to `zero`, rising to 1 at `full` (`zero < full`).
    pub const fn right_shoulder(zero: f32, full: f32) -> Self {
        Term::Ramp {
            start: zero,
            end: full,
        }
    }

    /// The degree of membership of `x`, usually in `[0, 1]`; NaN when `x` is
    /// NaN or the shape is degenerate in the way fuzzylite reports as NaN.
    pub fn membership(&self, x: f32) -> f32 {
        if x.is_nan() && !matches!(self, Term::Constant { .. }) {
            return f32::NAN;
        }
        match *self {
            Term::Triangle { left, top, right } => {
                if x < left || x > right {
                    0.0
                } else if x == top
                    || (left == f32::NEG_INFINITY && x < top)
                    || (right == f32::INFINITY && x > top)
                {
                    1.0
                } else if x < top {
                    (x - left) / (top - left)
                } else {
                    (right - x) / (right - top)
                }
            }
            Term::Trapezoid {
                bottom_left,
                top_left,
                top_right,
                bottom_right,
            } => {
                if x < bottom_left || x > bottom_right {
                    0.0
                } else if (top_left <= x && x <= top_right)
                    || (bottom_left == f32::NEG_INFINITY && x < top_left)
                    || (bottom_right == f32::INFINITY && x > top_right)
                {
                    1.0
                } else if x < top_left {
                    (x - bottom_left) / (top_left - bottom_left)
                } else if x > top_right {
                    (bottom_right - x) / (bottom_right - top_right)
                } else {
                    f32::NAN
                }
            }
            Term::Rectangle { start, end } => {
                let (low, high) = if start <= end {
                    (start, end)
                } else {
                    (end, start)
                };
                if low <= x && x <= high { 1.0 } else { 0.0 }
            }
            Term::Ramp { start, end } => {
                if start == end || start.is_nan() || end.is_nan() {
                    f32::NAN
                } else if start < end {
                    if x > start && x < end {
                        (x - start) / (end - start)
                    } else if x >= end {
                        1.0
                    } else {
                        0.0
                    }
                } else if x < start && x > end {
                    (start - x) / (start - end)
                } else if x <= end {
                    1.0
                } else {
                    0.0
                }
            }
            Term::Gaussian {
                mean,
                standard_deviation,
            } => {
                let d = x - mean;
                math::exp(-(d * d) / (2.0 * (standard_deviation * standard_deviation)))
            }
            Term::Bell {
                center,
                width,
                slope,
            } => 1.0 / (1.0 + math::pow(((x - center) / width).abs(), 2.0 * slope)),
            Term::Sigmoid { inflection, slope } => {
                1.0 / (1.0 + math::exp(-slope * (x - inflection)))
            }
            Term::Spike { center, width } => math::exp(-(10.0 / width * (x - center)).abs()),
            Term::Constant { value } => value,
        }
    }
}
