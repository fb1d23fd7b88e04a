//! Membership functions ("terms" in fuzzylite's vocabulary).
//!
//! Every formula is fuzzylite's (pyfuzzylite 8.0, `fuzzylite/term.py`),
//! including its edge cases, so that results agree with the field's reference
//! library; `tests/fuzzylite.rs` checks them against values computed with it.
//! A membership is total: it is defined for every `x`, NaN included, and
//! never panics. NaN in gives NaN out, as in fuzzylite; degenerate shapes
//! give what fuzzylite gives (for example a [`Term::Ramp`] whose start equals
//! its end is NaN everywhere).
//!
//! Two terms hold a variable number of values, which a fixed-size, `Copy`
//! term cannot: [`Term::Discrete`] (its points) and [`Term::Linear`] (its
//! coefficients). They name a [`Span`] of the engine's value pool instead, and
//! are evaluated with [`Term::membership_in`] and a [`Context`] that holds the
//! pool (and, for `Linear`, the input values). Every other term needs no
//! context: [`Term::membership`] is `membership_in` with an empty one.
//!
//! fuzzylite's `height` (a factor on every membership) is always 1 here.

use crate::math;

/// A run of values in an engine's value pool: `len` values from `start`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Span {
    /// Index of the first value.
    pub start: u16,
    /// Number of values.
    pub len: u16,
}

impl Span {
    /// The values of this span in `pool`, or `None` if it reaches past the end.
    pub fn of<'a>(&self, pool: &'a [f32]) -> Option<&'a [f32]> {
        let start = usize::from(self.start);
        pool.get(start..start + usize::from(self.len))
    }
}

/// What the pool terms ([`Term::Discrete`], [`Term::Linear`]) read besides `x`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Context<'a> {
    /// The engine's value pool, which [`Span`]s index.
    pub pool: &'a [f32],
    /// The engine's input values (after range locking), for [`Term::Linear`].
    pub inputs: &'a [f32],
}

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
    /// Smooth step down: 1 up to `start`, 0 from `end`, two parabolas between.
    ZShape {
        /// Where the membership starts falling from 1.
        start: f32,
        /// Where it reaches 0.
        end: f32,
    },
    /// Smooth step up: 0 up to `start`, 1 from `end`, two parabolas between.
    SShape {
        /// Where the membership starts rising from 0.
        start: f32,
        /// Where it reaches 1.
        end: f32,
    },
    /// A smooth trapezoid: an [`Term::SShape`] from `bottom_left` to
    /// `top_left` times a [`Term::ZShape`] from `top_right` to `bottom_right`.
    PiShape {
        /// Where the rise starts.
        bottom_left: f32,
        /// Where the rise ends.
        top_left: f32,
        /// Where the fall starts.
        top_right: f32,
        /// Where the fall ends.
        bottom_right: f32,
    },
    /// One period of a raised cosine, `0.5 (1 + cos(2 pi (x - center) / width))`
    /// on `[center - width / 2, center + width / 2]`, 0 elsewhere.
    Cosine {
        /// Where the membership is 1.
        center: f32,
        /// Width of the support.
        width: f32,
    },
    /// A concave shoulder: 0.5 at `inflection`, 1 from `end` on (rising when
    /// `inflection <= end`, falling otherwise).
    Concave {
        /// Where the membership is 0.5.
        inflection: f32,
        /// Where it reaches 1.
        end: f32,
    },
    /// The upper half of an ellipse over `[start, end]` (in either order).
    SemiEllipse {
        /// One end of the support.
        start: f32,
        /// The other end.
        end: f32,
    },
    /// A quarter circle from 0 at `start` to 1 at `end`, then 1.
    Arc {
        /// Where the membership is 0.
        start: f32,
        /// Where it reaches 1.
        end: f32,
    },
    /// 1 from `start` on in the direction of `direction`, 0 on the other side.
    Binary {
        /// The edge.
        start: f32,
        /// A point on the side that is 1.
        direction: f32,
    },
    /// Two half Gaussians with a plateau of 1 between their means.
    GaussianProduct {
        /// Mean of the rising half.
        mean_a: f32,
        /// Standard deviation of the rising half.
        standard_deviation_a: f32,
        /// Mean of the falling half.
        mean_b: f32,
        /// Standard deviation of the falling half.
        standard_deviation_b: f32,
    },
    /// The product of two sigmoids.
    SigmoidProduct {
        /// Inflection of the first sigmoid.
        left: f32,
        /// Slope of the first sigmoid.
        rising: f32,
        /// Slope of the second sigmoid.
        falling: f32,
        /// Inflection of the second sigmoid.
        right: f32,
    },
    /// The absolute difference of two sigmoids.
    SigmoidDifference {
        /// Inflection of the first sigmoid.
        left: f32,
        /// Slope of the first sigmoid.
        rising: f32,
        /// Slope of the second sigmoid.
        falling: f32,
        /// Inflection of the second sigmoid.
        right: f32,
    },
    /// Straight lines through the points `x0 y0 x1 y1 ...` (a span of the
    /// pool, `x` ascending), constant beyond the first and last (numpy's
    /// `interp`).
    Discrete {
        /// The points, as pairs, in the pool.
        points: Span,
    },
    /// First-order Takagi-Sugeno consequent `c0 v0 + c1 v1 + ... [+ k]`
    /// over the engine's input values `v`, whatever `x`: one coefficient per
    /// input and an optional constant (a span of the pool).
    Linear {
        /// The coefficients in the pool.
        coefficients: Span,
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
    /// [`Term::Discrete`] and [`Term::Linear`] need the engine's pool: here
    /// they are NaN (see [`Term::membership_in`]).
    pub fn membership(&self, x: f32) -> f32 {
        self.membership_in(x, &Context::default())
    }

    /// The degree of membership of `x`, reading pool terms from `context`;
    /// NaN for a span outside the pool, or a `Linear` whose coefficient
    /// count is neither the input count nor one more.
    pub fn membership_in(&self, x: f32, context: &Context<'_>) -> f32 {
        if x.is_nan() && !matches!(self, Term::Constant { .. } | Term::Linear { .. }) {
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
                let (low, high) = ordered(start, end);
                indicator(low <= x && x <= high)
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
            } => gaussian(x, mean, standard_deviation),
            Term::Bell {
                center,
                width,
                slope,
            } => 1.0 / (1.0 + math::pow(((x - center) / width).abs(), 2.0 * slope)),
            Term::Sigmoid { inflection, slope } => sigmoid(x, inflection, slope),
            Term::Spike { center, width } => math::exp(-(10.0 / width * (x - center)).abs()),
            Term::Constant { value } => value,
            Term::ZShape { start, end } => z_shape(x, start, end),
            Term::SShape { start, end } => s_shape(x, start, end),
            Term::PiShape {
                bottom_left,
                top_left,
                top_right,
                bottom_right,
            } => s_shape(x, bottom_left, top_left) * z_shape(x, top_right, bottom_right),
            Term::Cosine { center, width } => {
                let within = x >= center - 0.5 * width && x <= center + 0.5 * width;
                if x.is_finite() && within {
                    // fuzzylite: 0.5 (1 + cos(2 / width * pi * (x - center))).
                    0.5 * (1.0 + math::cos_turns((x - center) / width))
                } else {
                    0.0
                }
            }
            Term::Concave { inflection, end } => {
                if inflection <= end && x < end {
                    (end - inflection) / (2.0 * end - inflection - x)
                } else if inflection >= end && x > end {
                    (inflection - end) / (inflection - 2.0 * end + x)
                } else {
                    1.0
                }
            }
            Term::SemiEllipse { start, end } => {
                let (low, high) = ordered(start, end);
                let radius = (high - low) / 2.0;
                let center = low + radius;
                if x >= low && x <= high {
                    let d = x - center;
                    math::sqrt(radius * radius - d * d) / radius
                } else {
                    0.0
                }
            }
            Term::Arc { start, end } => {
                let radius = end - start;
                let center = start + radius;
                let falling = start > end;
                let rising = start < end;
                if (falling && center <= x && x <= start) || (rising && start <= x && x <= center) {
                    let d = x - center;
                    math::sqrt(radius * radius - d * d) / radius.abs()
                } else {
                    indicator((falling && x < end) || (rising && x > end))
                }
            }
            Term::Binary { start, direction } => {
                indicator((direction > start && x >= start) || (direction < start && x <= start))
            }
            Term::GaussianProduct {
                mean_a,
                standard_deviation_a,
                mean_b,
                standard_deviation_b,
            } => {
                let a = if x < mean_a {
                    gaussian(x, mean_a, standard_deviation_a)
                } else {
                    1.0
                };
                let b = if x > mean_b {
                    gaussian(x, mean_b, standard_deviation_b)
                } else {
                    1.0
                };
                a * b
            }
            Term::SigmoidProduct {
                left,
                rising,
                falling,
                right,
            } => sigmoid(x, left, rising) * sigmoid(x, right, falling),
            Term::SigmoidDifference {
                left,
                rising,
                falling,
                right,
            } => (sigmoid(x, left, rising) - sigmoid(x, right, falling)).abs(),
            Term::Discrete { points } => points
                .of(context.pool)
                .map_or(f32::NAN, |points| interpolate(x, points)),
            Term::Linear { coefficients } => coefficients
                .of(context.pool)
                .map_or(f32::NAN, |c| linear(c, context.inputs)),
        }
    }

    /// Whether fuzzylite counts the term as monotonic, so that a Tsukamoto
    /// defuzzifier can invert it ([`Term::tsukamoto`]).
    pub fn is_monotonic(&self) -> bool {
        matches!(
            self,
            Term::Arc { .. }
                | Term::Concave { .. }
                | Term::Ramp { .. }
                | Term::Sigmoid { .. }
                | Term::SShape { .. }
                | Term::ZShape { .. }
        )
    }

    /// Whether the term is a Takagi-Sugeno consequent ([`Term::Constant`],
    /// [`Term::Linear`]), whose value does not depend on `x`.
    pub fn is_takagi_sugeno(&self) -> bool {
        matches!(self, Term::Constant { .. } | Term::Linear { .. })
    }

    /// Tsukamoto's inverse: the `x` whose membership is `y`, for the monotonic
    /// terms (fuzzylite's `Term.tsukamoto`); NaN for every other term.
    pub fn tsukamoto(&self, y: f32) -> f32 {
        match *self {
            Term::Arc { start, end } => {
                let radius = end - start;
                let center = start + radius;
                let sign = if start < end { -1.0 } else { 1.0 };
                let d = y * radius;
                center + sign * math::sqrt(radius * radius - d * d)
            }
            Term::Concave { inflection, end } => (inflection - end) / y + 2.0 * end - inflection,
            Term::Ramp { start, end } => start + (end - start) * y,
            Term::Sigmoid { inflection, slope } => inflection + math::ln(1.0 / y - 1.0) / -slope,
            Term::SShape { start, end } => {
                if y <= 0.5 {
                    start + (end - start) * math::sqrt(y / 2.0)
                } else {
                    end - (end - start) * math::sqrt((1.0 - y) / 2.0)
                }
            }
            Term::ZShape { start, end } => {
                if y <= 0.5 {
                    end - (end - start) * math::sqrt(y / 2.0)
                } else {
                    start + (end - start) * math::sqrt((1.0 - y) / 2.0)
                }
            }
            _ => f32::NAN,
        }
    }

    /// The pool span the term reads, if it is a pool term.
    pub fn span(&self) -> Option<Span> {
        match *self {
            Term::Discrete { points } => Some(points),
            Term::Linear { coefficients } => Some(coefficients),
            _ => None,
        }
    }
}

/// 1 when `condition` holds, else 0.
fn indicator(condition: bool) -> f32 {
    if condition { 1.0 } else { 0.0 }
}

/// `(min, max)` of two edges, as fuzzylite's Rectangle and SemiEllipse take them.
fn ordered(a: f32, b: f32) -> (f32, f32) {
    if a <= b { (a, b) } else { (b, a) }
}

fn gaussian(x: f32, mean: f32, standard_deviation: f32) -> f32 {
    let d = x - mean;
    math::exp(-(d * d) / (2.0 * (standard_deviation * standard_deviation)))
}

fn sigmoid(x: f32, inflection: f32, slope: f32) -> f32 {
    1.0 / (1.0 + math::exp(-slope * (x - inflection)))
}

/// `2 (d / span)^2`, the parabola both S- and Z-shapes are made of.
fn parabola(d: f32, span: f32) -> f32 {
    let q = d / span;
    2.0 * (q * q)
}

/// fuzzylite's SShape: 0 up to `start`, 1 from `end`.
fn s_shape(x: f32, start: f32, end: f32) -> f32 {
    if x <= start {
        0.0
    } else if x <= 0.5 * (start + end) {
        parabola(x - start, end - start)
    } else if x < end {
        1.0 - parabola(x - end, end - start)
    } else {
        1.0
    }
}

/// fuzzylite's ZShape: 1 up to `start`, 0 from `end`.
fn z_shape(x: f32, start: f32, end: f32) -> f32 {
    if x <= start {
        1.0
    } else if x < 0.5 * (start + end) {
        1.0 - parabola(x - start, end - start)
    } else if x < end {
        parabola(x - end, end - start)
    } else {
        0.0
    }
}

/// numpy's `interp(x, xs, ys)` over the pairs `x0 y0 x1 y1 ...`.
fn interpolate(x: f32, points: &[f32]) -> f32 {
    let mut pairs = points.chunks_exact(2).map(|p| (p[0], p[1]));
    let Some((mut x0, mut y0)) = pairs.next() else {
        return f32::NAN;
    };
    if x <= x0 {
        return y0;
    }
    for (x1, y1) in pairs {
        if x < x1 {
            return y0 + (x - x0) * ((y1 - y0) / (x1 - x0));
        }
        (x0, y0) = (x1, y1);
    }
    y0
}

/// `sum(c_i v_i) (+ constant)`; NaN unless there are `v.len()` or
/// `v.len() + 1` coefficients.
fn linear(coefficients: &[f32], inputs: &[f32]) -> f32 {
    let constant = match coefficients.len().checked_sub(inputs.len()) {
        Some(0) => 0.0,
        Some(1) => coefficients.last().copied().unwrap_or(f32::NAN),
        _ => return f32::NAN,
    };
    let sum = coefficients
        .iter()
        .zip(inputs)
        .fold(0.0f32, |sum, (c, v)| sum + c * v);
    sum + constant
}
