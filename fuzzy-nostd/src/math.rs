//! The only door to transcendental functions in this crate.
//!
//! Every call goes to the pure-Rust `libm` crate built with soft floats, so
//! that the host and the Cortex-M4F compute the same bits. Never use the
//! `f32` inherent methods (`sin`, `exp`, ...) here: with `std` they resolve to
//! the platform's maths library. Never use `mul_add`: fused and unfused
//! results differ between targets.

/// Sine of `x` in radians.
#[inline]
pub(crate) fn sin(x: f32) -> f32 {
    libm::sinf(x)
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
