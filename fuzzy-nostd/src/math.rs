//! The only door to transcendental functions in this crate, and the number
//! type the engine computes in ([`Real`]).
//!
//! Every call goes to the pure-Rust `libm` crate built with soft floats, or,
//! for the oscillator's sine and the f32 cosine term, to the f32-only
//! [`sin_turns`] below (libm's
//! `sinf` works in f64, which the Cortex-M4F emulates), so that the host and
//! the Cortex-M4F compute the same bits. Never use the
//! `f32` inherent methods (`sin`, `exp`, ...) here: with `std` they resolve to
//! the platform's maths library. Never use fused multiply-add: fused and unfused
//! results differ between targets.

use core::fmt::{Debug, Display};
use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};
use core::str::FromStr;

mod sealed {
    /// Only this crate implements [`super::Real`].
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// The number type of an engine: `f32` (the robot's, and every type's
/// default) or `f64` (the host's FLL tools, fuzzylite's precision).
///
/// Sealed: implemented for `f32` and `f64` only. Every transcendental
/// function goes through `libm` (soft floats), so a type computes the same
/// bits on the host and on the robot; for `f32` each method is exactly the
/// operation the engine used before it was generic (the golden digests pin
/// this), for `f64` it is libm's double-precision function.
pub trait Real:
    sealed::Sealed
    + Copy
    + Default
    + PartialEq
    + PartialOrd
    + Debug
    + Display
    + FromStr
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + 'static
{
    /// Bits of the type (32 or 64).
    const BITS: u32;
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 0.5.
    const HALF: Self;
    /// 2.
    const TWO: Self;
    /// 10.
    const TEN: Self;
    /// Not a number.
    const NAN: Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// Negative infinity.
    const NEG_INFINITY: Self;
    /// How far below the highest sample a sample still counts as a maximum
    /// (integral defuzzifiers; see `engine/defuzzify.rs`).
    const MAXIMUM_TOLERANCE: Self;

    /// `n`, exactly.
    fn from_u16(n: u16) -> Self;
    /// `x` rounded to the nearest value of the type (exact for `f64`).
    fn from_f64(x: f64) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// Whether the value is NaN.
    fn is_nan(self) -> bool;
    /// Whether the value is neither NaN nor infinite.
    fn is_finite(self) -> bool;
    /// `|x|`.
    fn abs(self) -> Self;
    /// `e^x`.
    fn exp(self) -> Self;
    /// The natural logarithm (Tsukamoto's inverse sigmoid).
    fn ln(self) -> Self;
    /// The square root; NaN below 0.
    fn sqrt(self) -> Self;
    /// `self` raised to the power `y`.
    fn pow(self, y: Self) -> Self;
    /// Largest integer not greater than the value.
    fn floor(self) -> Self;
    /// `cos(2 pi turns)` (the cosine term).
    fn cos_turns(self) -> Self;
}

impl Real for f32 {
    const BITS: u32 = 32;
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    const HALF: f32 = 0.5;
    const TWO: f32 = 2.0;
    const TEN: f32 = 10.0;
    const NAN: f32 = f32::NAN;
    const INFINITY: f32 = f32::INFINITY;
    const NEG_INFINITY: f32 = f32::NEG_INFINITY;
    /// fuzzylite's C++ `Op::isEq` tolerance (`macheps`): in f32, samples
    /// that are equal in exact arithmetic (the two midpoints either side of
    /// a symmetric peak) come out a few units in the last place apart.
    const MAXIMUM_TOLERANCE: f32 = 1e-6;

    #[inline]
    fn from_u16(n: u16) -> f32 {
        f32::from(n)
    }
    #[inline]
    fn from_f64(x: f64) -> f32 {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline]
    fn abs(self) -> f32 {
        f32::abs(self)
    }
    #[inline]
    fn exp(self) -> f32 {
        exp(self)
    }
    #[inline]
    fn ln(self) -> f32 {
        libm::logf(self)
    }
    #[inline]
    fn sqrt(self) -> f32 {
        libm::sqrtf(self)
    }
    #[inline]
    fn pow(self, y: f32) -> f32 {
        libm::powf(self, y)
    }
    #[inline]
    fn floor(self) -> f32 {
        floor(self)
    }
    /// [`sin_turns`] a quarter turn later: f32 only, and about 5 KiB less
    /// flash than `libm::cosf` (which works in f64).
    #[inline]
    fn cos_turns(self) -> f32 {
        sin_turns(self + 0.25)
    }
}

impl Real for f64 {
    const BITS: u32 = 64;
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    const HALF: f64 = 0.5;
    const TWO: f64 = 2.0;
    const TEN: f64 = 10.0;
    const NAN: f64 = f64::NAN;
    const INFINITY: f64 = f64::INFINITY;
    const NEG_INFINITY: f64 = f64::NEG_INFINITY;
    /// pyfuzzylite compares the samples exactly in f64; this allows the last
    /// few bits of rounding where its arithmetic and ours are ordered
    /// differently, far below any difference a sample's position makes.
    const MAXIMUM_TOLERANCE: f64 = 1e-12;

    #[inline]
    fn from_u16(n: u16) -> f64 {
        f64::from(n)
    }
    #[inline]
    fn from_f64(x: f64) -> f64 {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline]
    fn exp(self) -> f64 {
        libm::exp(self)
    }
    #[inline]
    fn ln(self) -> f64 {
        libm::log(self)
    }
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    #[inline]
    fn pow(self, y: f64) -> f64 {
        libm::pow(self, y)
    }
    #[inline]
    fn floor(self) -> f64 {
        libm::floor(self)
    }
    /// libm's double-precision cosine of `2 pi turns`.
    #[inline]
    fn cos_turns(self) -> f64 {
        libm::cos(core::f64::consts::TAU * self)
    }
}

/// `sin(2 pi turns)`, in f32 arithmetic only.
///
/// `libm::sinf` works in f64, which the Cortex-M4F emulates in software
/// (1278 instructions a call there); this is about 30. The argument is
/// reduced to the nearest quarter turn by exact f32 subtractions, and the
/// sine on `[-pi/2, pi/2]` is its Taylor polynomial to degree 11 (truncation
/// error below 6e-8), evaluated by Horner's rule with plain multiplies and
/// adds. `tests/controllers.rs` checks it against libm to 3e-7. NaN and
/// infinities give NaN.
pub(crate) fn sin_turns(turns: f32) -> f32 {
    // r in [-0.5, 0.5] turns; then fold into [-0.25, 0.25] by the symmetry
    // sin(pi - a) = sin(a). Each subtraction is exact (Sterbenz).
    let r = turns - floor(turns + 0.5);
    let r = if r > 0.25 {
        0.5 - r
    } else if r < -0.25 {
        -0.5 - r
    } else {
        r
    };
    let x = core::f32::consts::TAU * r;
    let x2 = x * x;
    const C3: f32 = -1.0 / 6.0;
    const C5: f32 = 1.0 / 120.0;
    const C7: f32 = -1.0 / 5040.0;
    const C9: f32 = 1.0 / 362_880.0;
    const C11: f32 = -1.0 / 39_916_800.0;
    let p = C9 + x2 * C11;
    let p = C7 + x2 * p;
    let p = C5 + x2 * p;
    let p = C3 + x2 * p;
    x + x * (x2 * p)
}

/// `e^x`.
#[inline]
pub(crate) fn exp(x: f32) -> f32 {
    libm::expf(x)
}

/// Largest integer not greater than `x`.
#[inline]
pub(crate) fn floor(x: f32) -> f32 {
    libm::floorf(x)
}

/// `core`'s `f32::min` returns the other operand when one is NaN; fuzzylite's
/// norms (numpy's `minimum`) propagate NaN. This is numpy's `minimum`.
#[inline]
pub(crate) fn nan_min<R: Real>(a: R, b: R) -> R {
    if a.is_nan() || b.is_nan() {
        R::NAN
    } else if a < b {
        a
    } else {
        b
    }
}

/// NaN-propagating maximum, as numpy's `maximum`.
#[inline]
pub(crate) fn nan_max<R: Real>(a: R, b: R) -> R {
    if a.is_nan() || b.is_nan() {
        R::NAN
    } else if a > b {
        a
    } else {
        b
    }
}

/// numpy's `clip`: NaN stays NaN, and unlike `f32::clamp` it never panics
/// (with `minimum > maximum` the result is `maximum`, as in numpy).
#[inline]
pub(crate) fn clip<R: Real>(x: R, minimum: R, maximum: R) -> R {
    let raised = if x < minimum { minimum } else { x };
    if raised > maximum { maximum } else { raised }
}
