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

use crate::math::Real;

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
    pub fn of<'a, R>(&self, pool: &'a [R]) -> Option<&'a [R]> {
        let start = usize::from(self.start);
        pool.get(start..start + usize::from(self.len))
    }
}

/// What the pool terms ([`Term::Discrete`], [`Term::Linear`]) read besides `x`.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a, R = f32, F = NoFunctions> {
    /// The engine's value pool, which [`Span`]s index.
    pub pool: &'a [R],
    /// The engine's input values (after range locking), for [`Term::Linear`]
    /// and [`Term::Function`].
    pub inputs: &'a [R],
    /// What evaluates [`Term::Function`]'s formulas ([`NoFunctions`] on the
    /// robot: a zero-sized type, so the robot's engine carries nothing).
    pub functions: F,
}

impl<R> Default for Context<'_, R, NoFunctions> {
    /// An empty pool, no inputs, no formulas.
    fn default() -> Self {
        Context {
            pool: &[],
            inputs: &[],
            functions: NoFunctions,
        }
    }
}

/// What evaluates the formulas of [`Term::Function`] terms, which the engine
/// holds by index only: formulas need a parser and an allocator, which this
/// crate does not have. The host's FLL tools implement it (`gaitlab-fll`);
/// the robot's engines use [`NoFunctions`].
pub trait Functions<R> {
    /// The value of formula `formula` at `x`, given the engine's input values
    /// (after range locking); NaN for a formula that does not exist.
    fn membership(&self, formula: u16, x: R, inputs: &[R]) -> R;

    /// Called by [`crate::engine::Engine::evaluate_with`] as soon as output
    /// `output` has its value for this evaluation, so that formulas that name
    /// outputs read it (fuzzylite's outputs are defuzzified in order, each
    /// formula seeing the values set so far).
    fn defuzzified(&self, output: usize, value: R) {
        let _ = (output, value);
    }
}

impl<R, T: Functions<R> + ?Sized> Functions<R> for &T {
    #[inline]
    fn membership(&self, formula: u16, x: R, inputs: &[R]) -> R {
        (**self).membership(formula, x, inputs)
    }

    #[inline]
    fn defuzzified(&self, output: usize, value: R) {
        (**self).defuzzified(output, value);
    }
}

/// No formulas: every [`Term::Function`] is NaN. The robot's engines use it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoFunctions;

impl<R: Real> Functions<R> for NoFunctions {
    #[inline(always)]
    fn membership(&self, _: u16, _: R, _: &[R]) -> R {
        no_formula()
    }

    #[inline(always)]
    fn defuzzified(&self, _: usize, _: R) {}
}

/// A membership function over one variable.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Term<R = f32> {
    /// 0 outside `[left, right]`, 1 at `top`, linear in between.
    Triangle {
        /// Where the membership starts rising from 0.
        left: R,
        /// Where the membership is 1.
        top: R,
        /// Where the membership is back to 0.
        right: R,
    },
    /// 0 outside `[bottom_left, bottom_right]`, 1 on `[top_left, top_right]`,
    /// linear on the flanks. Infinite bottoms make one-sided shoulders.
    Trapezoid {
        /// Where the rising flank starts.
        bottom_left: R,
        /// Where the plateau starts.
        top_left: R,
        /// Where the plateau ends.
        top_right: R,
        /// Where the falling flank ends.
        bottom_right: R,
    },
    /// 1 on `[start, end]` (in either order), 0 elsewhere.
    Rectangle {
        /// One edge.
        start: R,
        /// The other edge.
        end: R,
    },
    /// A shoulder: 0 before `start`, 1 after `end`, linear in between. With
    /// `start < end` it rises to the right (a right shoulder); with
    /// `start > end` it rises to the left (a left shoulder).
    Ramp {
        /// Where the membership is 0.
        start: R,
        /// Where the membership reaches 1.
        end: R,
    },
    /// `exp(-(x - mean)^2 / (2 sd^2))`.
    Gaussian {
        /// Centre.
        mean: R,
        /// Standard deviation.
        standard_deviation: R,
    },
    /// Generalised bell `1 / (1 + |(x - center) / width|^(2 slope))`.
    Bell {
        /// Centre.
        center: R,
        /// Half width at membership 0.5.
        width: R,
        /// Steepness of the flanks.
        slope: R,
    },
    /// Logistic `1 / (1 + exp(-slope (x - inflection)))`.
    Sigmoid {
        /// Where the membership is 0.5.
        inflection: R,
        /// Steepness; negative slopes fall to the right.
        slope: R,
    },
    /// A sharp peak `exp(-|10 / width (x - center)|)`.
    Spike {
        /// Where the membership is 1.
        center: R,
        /// Width of the peak.
        width: R,
    },
    /// The same value whatever `x`: the consequent of zero-order
    /// Takagi-Sugeno rules (a singleton output).
    Constant {
        /// The value.
        value: R,
    },
    /// Smooth step down: 1 up to `start`, 0 from `end`, two parabolas between.
    ZShape {
        /// Where the membership starts falling from 1.
        start: R,
        /// Where it reaches 0.
        end: R,
    },
    /// Smooth step up: 0 up to `start`, 1 from `end`, two parabolas between.
    SShape {
        /// Where the membership starts rising from 0.
        start: R,
        /// Where it reaches 1.
        end: R,
    },
    /// A smooth trapezoid: an [`Term::SShape`] from `bottom_left` to
    /// `top_left` times a [`Term::ZShape`] from `top_right` to `bottom_right`.
    PiShape {
        /// Where the rise starts.
        bottom_left: R,
        /// Where the rise ends.
        top_left: R,
        /// Where the fall starts.
        top_right: R,
        /// Where the fall ends.
        bottom_right: R,
    },
    /// One period of a raised cosine, `0.5 (1 + cos(2 pi (x - center) / width))`
    /// on `[center - width / 2, center + width / 2]`, 0 elsewhere.
    Cosine {
        /// Where the membership is 1.
        center: R,
        /// Width of the support.
        width: R,
    },
    /// A concave shoulder: 0.5 at `inflection`, 1 from `end` on (rising when
    /// `inflection <= end`, falling otherwise).
    Concave {
        /// Where the membership is 0.5.
        inflection: R,
        /// Where it reaches 1.
        end: R,
    },
    /// The upper half of an ellipse over `[start, end]` (in either order).
    SemiEllipse {
        /// One end of the support.
        start: R,
        /// The other end.
        end: R,
    },
    /// A quarter circle from 0 at `start` to 1 at `end`, then 1.
    Arc {
        /// Where the membership is 0.
        start: R,
        /// Where it reaches 1.
        end: R,
    },
    /// 1 from `start` on in the direction of `direction`, 0 on the other side.
    Binary {
        /// The edge.
        start: R,
        /// A point on the side that is 1.
        direction: R,
    },
    /// Two half Gaussians with a plateau of 1 between their means.
    GaussianProduct {
        /// Mean of the rising half.
        mean_a: R,
        /// Standard deviation of the rising half.
        standard_deviation_a: R,
        /// Mean of the falling half.
        mean_b: R,
        /// Standard deviation of the falling half.
        standard_deviation_b: R,
    },
    /// The product of two sigmoids.
    SigmoidProduct {
        /// Inflection of the first sigmoid.
        left: R,
        /// Slope of the first sigmoid.
        rising: R,
        /// Slope of the second sigmoid.
        falling: R,
        /// Inflection of the second sigmoid.
        right: R,
    },
    /// The absolute difference of two sigmoids.
    SigmoidDifference {
        /// Inflection of the first sigmoid.
        left: R,
        /// Slope of the first sigmoid.
        rising: R,
        /// Slope of the second sigmoid.
        falling: R,
        /// Inflection of the second sigmoid.
        right: R,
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
    /// A formula of `x` and the engine's variables, evaluated by the
    /// [`Functions`] of the [`Context`] (host only: NaN with
    /// [`NoFunctions`]); a Takagi-Sugeno consequent like [`Term::Linear`].
    Function {
        /// Which formula of the [`Functions`].
        formula: u16,
    },
}

impl<R: Real> Term<R> {
    /// A left shoulder: 1 up to `full`, falling to 0 at `zero` (`full < zero`).
    pub const fn left_shoulder(full: R, zero: R) -> Self {
        Term::Ramp {
            start: zero,
            end: full,
        }
    }

    /// A right shoulder: 0 up to `zero`, rising to 1 at `full` (`zero < full`).
    pub const fn right_shoulder(zero: R, full: R) -> Self {
        Term::Ramp {
            start: zero,
            end: full,
        }
    }

    /// The degree of membership of `x`, usually in `[0, 1]`; NaN when `x` is
    /// NaN or the shape is degenerate in the way fuzzylite reports as NaN.
    /// [`Term::Discrete`] and [`Term::Linear`] need the engine's pool: here
    /// they are NaN (see [`Term::membership_in`]).
    pub fn membership(&self, x: R) -> R {
        self.membership_in(x, &Context::default())
    }

    /// The degree of membership of `x`, reading pool terms from `context`;
    /// NaN for a span outside the pool, or a `Linear` whose coefficient
    /// count is neither the input count nor one more.
    pub fn membership_in<F: Functions<R>>(&self, x: R, context: &Context<'_, R, F>) -> R {
        // Exactly the check of the robot's f32 build (not `is_takagi_sugeno`,
        // one comparison more per proposition there): a `Function` is NaN at
        // a NaN `x` too, where fuzzylite would still evaluate a formula that
        // ignores `x`.
        if x.is_nan() && !matches!(self, Term::Constant { .. } | Term::Linear { .. }) {
            return R::NAN;
        }
        match *self {
            Term::Triangle { left, top, right } => {
                if x < left || x > right {
                    R::ZERO
                } else if x == top
                    || (left == R::NEG_INFINITY && x < top)
                    || (right == R::INFINITY && x > top)
                {
                    R::ONE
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
                    R::ZERO
                } else if (top_left <= x && x <= top_right)
                    || (bottom_left == R::NEG_INFINITY && x < top_left)
                    || (bottom_right == R::INFINITY && x > top_right)
                {
                    R::ONE
                } else if x < top_left {
                    (x - bottom_left) / (top_left - bottom_left)
                } else if x > top_right {
                    (bottom_right - x) / (bottom_right - top_right)
                } else {
                    R::NAN
                }
            }
            Term::Rectangle { start, end } => {
                let (low, high) = ordered(start, end);
                indicator(low <= x && x <= high)
            }
            Term::Ramp { start, end } => {
                if start == end || start.is_nan() || end.is_nan() {
                    R::NAN
                } else if start < end {
                    if x > start && x < end {
                        (x - start) / (end - start)
                    } else if x >= end {
                        R::ONE
                    } else {
                        R::ZERO
                    }
                } else if x < start && x > end {
                    (start - x) / (start - end)
                } else if x <= end {
                    R::ONE
                } else {
                    R::ZERO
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
            } => R::ONE / (R::ONE + ((x - center) / width).abs().pow(R::TWO * slope)),
            Term::Sigmoid { inflection, slope } => sigmoid(x, inflection, slope),
            Term::Spike { center, width } => (-(R::TEN / width * (x - center)).abs()).exp(),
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
                let within = x >= center - R::HALF * width && x <= center + R::HALF * width;
                if x.is_finite() && within {
                    // fuzzylite: R::HALF (1 + cos(2 / width * pi * (x - center))).
                    R::HALF * (R::ONE + ((x - center) / width).cos_turns())
                } else {
                    R::ZERO
                }
            }
            Term::Concave { inflection, end } => {
                if inflection <= end && x < end {
                    (end - inflection) / (R::TWO * end - inflection - x)
                } else if inflection >= end && x > end {
                    (inflection - end) / (inflection - R::TWO * end + x)
                } else {
                    R::ONE
                }
            }
            Term::SemiEllipse { start, end } => {
                let (low, high) = ordered(start, end);
                let radius = (high - low) / R::TWO;
                let center = low + radius;
                if x >= low && x <= high {
                    let d = x - center;
                    (radius * radius - d * d).sqrt() / radius
                } else {
                    R::ZERO
                }
            }
            Term::Arc { start, end } => {
                let radius = end - start;
                let center = start + radius;
                let falling = start > end;
                let rising = start < end;
                if (falling && center <= x && x <= start) || (rising && start <= x && x <= center) {
                    let d = x - center;
                    (radius * radius - d * d).sqrt() / radius.abs()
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
                    R::ONE
                };
                let b = if x > mean_b {
                    gaussian(x, mean_b, standard_deviation_b)
                } else {
                    R::ONE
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
                .map_or(R::NAN, |points| interpolate(x, points)),
            Term::Linear { coefficients } => coefficients
                .of(context.pool)
                .map_or(R::NAN, |c| linear(c, context.inputs)),
            Term::Function { formula } => context.functions.membership(formula, x, context.inputs),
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
    /// [`Term::Linear`], [`Term::Function`], as fuzzylite counts them), whose
    /// value is read at the rule's degree.
    pub fn is_takagi_sugeno(&self) -> bool {
        matches!(
            self,
            Term::Constant { .. } | Term::Linear { .. } | Term::Function { .. }
        )
    }

    /// Tsukamoto's inverse: the `x` whose membership is `y`, for the monotonic
    /// terms (fuzzylite's `Term.tsukamoto`); NaN for every other term.
    pub fn tsukamoto(&self, y: R) -> R {
        match *self {
            Term::Arc { start, end } => {
                let radius = end - start;
                let center = start + radius;
                let sign = if start < end { -R::ONE } else { R::ONE };
                let d = y * radius;
                center + sign * (radius * radius - d * d).sqrt()
            }
            Term::Concave { inflection, end } => (inflection - end) / y + R::TWO * end - inflection,
            Term::Ramp { start, end } => start + (end - start) * y,
            Term::Sigmoid { inflection, slope } => inflection + (R::ONE / y - R::ONE).ln() / -slope,
            Term::SShape { start, end } => {
                if y <= R::HALF {
                    start + (end - start) * (y / R::TWO).sqrt()
                } else {
                    end - (end - start) * ((R::ONE - y) / R::TWO).sqrt()
                }
            }
            Term::ZShape { start, end } => {
                if y <= R::HALF {
                    end - (end - start) * (y / R::TWO).sqrt()
                } else {
                    start + (end - start) * ((R::ONE - y) / R::TWO).sqrt()
                }
            }
            _ => R::NAN,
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

/// NaN, from a cold function the optimiser cannot see through: a
/// [`Term::Function`] arm with a plain NaN (an arm without code of its own)
/// had that NaN materialised before the membership's `match`, two
/// instructions on every proposition of the robot's controllers, whose
/// engines hold no formula.
#[cold]
#[inline(never)]
fn no_formula<R: Real>() -> R {
    core::hint::black_box(R::NAN)
}

/// 1 when `condition` holds, else 0.
fn indicator<R: Real>(condition: bool) -> R {
    if condition { R::ONE } else { R::ZERO }
}

/// `(min, max)` of two edges, as fuzzylite's Rectangle and SemiEllipse take them.
fn ordered<R: Real>(a: R, b: R) -> (R, R) {
    if a <= b { (a, b) } else { (b, a) }
}

fn gaussian<R: Real>(x: R, mean: R, standard_deviation: R) -> R {
    let d = x - mean;
    (-(d * d) / (R::TWO * (standard_deviation * standard_deviation))).exp()
}

fn sigmoid<R: Real>(x: R, inflection: R, slope: R) -> R {
    R::ONE / (R::ONE + (-slope * (x - inflection)).exp())
}

/// `2 (d / span)^2`, the parabola both S- and Z-shapes are made of.
fn parabola<R: Real>(d: R, span: R) -> R {
    let q = d / span;
    R::TWO * (q * q)
}

/// fuzzylite's SShape: 0 up to `start`, 1 from `end`.
fn s_shape<R: Real>(x: R, start: R, end: R) -> R {
    if x <= start {
        R::ZERO
    } else if x <= R::HALF * (start + end) {
        parabola(x - start, end - start)
    } else if x < end {
        R::ONE - parabola(x - end, end - start)
    } else {
        R::ONE
    }
}

/// fuzzylite's ZShape: 1 up to `start`, 0 from `end`.
fn z_shape<R: Real>(x: R, start: R, end: R) -> R {
    if x <= start {
        R::ONE
    } else if x < R::HALF * (start + end) {
        R::ONE - parabola(x - start, end - start)
    } else if x < end {
        parabola(x - end, end - start)
    } else {
        R::ZERO
    }
}

/// numpy's `interp(x, xs, ys)` over the pairs `x0 y0 x1 y1 ...`.
fn interpolate<R: Real>(x: R, points: &[R]) -> R {
    let mut pairs = points.chunks_exact(2).map(|p| (p[0], p[1]));
    let Some((mut x0, mut y0)) = pairs.next() else {
        return R::NAN;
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
fn linear<R: Real>(coefficients: &[R], inputs: &[R]) -> R {
    let constant = match coefficients.len().checked_sub(inputs.len()) {
        Some(0) => R::ZERO,
        Some(1) => coefficients.last().copied().unwrap_or(R::NAN),
        _ => return R::NAN,
    };
    let sum = coefficients
        .iter()
        .zip(inputs)
        .fold(R::ZERO, |sum, (&c, &v)| sum + c * v);
    sum + constant
}
