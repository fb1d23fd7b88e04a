//! The only door to transcendental functions in this crate.
//!
//! Every call goes to the pure-Rust `libm` crate built with soft floats, or,
//! for the oscillator's sine and the cosine term, to the f32-only
//! [`sin_turns`] below (libm's
//! `sinf` works in f64, which the Cortex-M4F emulates), so that the host and
//! the Cortex-M4F compute the same bits. Never use the
//! `f32` inherent methods (`sin`, `exp`, ...) here: with `std` they resolve to
//! the platform's maths library. Never use fused multiply-add: fused and unfused
//! results differ between targets.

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

/// `cos(2 pi turns)`, as [`sin_turns`] a quarter turn later: f32 only, and
/// about 5 KiB less flash than `libm::cosf` (which works in f64).
#[inline]
pub(crate) fn cos_turns(turns: f32) -> f32 {
    sin_turns(turns + 0.25)
}

/// The natural logarithm (Tsukamoto's inverse sigmoid).
#[inline]
pub(crate) fn ln(x: f32) -> f32 {
    libm::logf(x)
}

/// The square root (ellipse and arc terms, some hedges); NaN below 0.
#[inline]
pub(crate) fn sqrt(x: f32) -> f32 {
    libm::sqrtf(x)
}

/// Largest integer not greater than `x`.
#[inline]
pub(crate) fn floor(x: f32) -> f32 {
    libm::floorf(x)
}

/// `x` raised to the power `y`.
#[inline]
pub(crate) fn pow(x: f32, y: f32) -> f32 {
    libm::powf(x, y)
}

/// `core`'s `f32::min` returns the other operand when one is NaN; fuzzylite's
/// norms (numpy's `minimum`) propagate NaN. This is numpy's `minimum`.
#[inline]
pub(crate) fn nan_min(a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        f32::NAN
    } else if a < b {
        a
    } else {
        b
    }
}

/// NaN-propagating maximum, as numpy's `maximum`.
#[inline]
pub(crate) fn nan_max(a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        f32::NAN
    } else if a > b {
        a
    } else {
        b
    }
}

/// numpy's `clip`: NaN stays NaN, and unlike `f32::clamp` it never panics
/// (with `minimum > maximum` the result is `maximum`, as in numpy).
#[inline]
pub(crate) fn clip(x: f32, minimum: f32, maximum: f32) -> f32 {
    let raised = if x < minimum { minimum } else { x };
    if raised > maximum { maximum } else { raised }
}
