//! The defuzzifiers' arithmetic, fuzzylite's (`fuzzylite/defuzzifier.py`).
//!
//! The integral ones sample a fuzzy set `mu` at the midpoints of
//! `resolution` equal divisions of the output range; they take `mu` as a
//! function and call it again for each pass they need, so nothing is stored.

use super::variable::Defuzzifier;
use crate::math::nan_max;

/// The `i`-th of `resolution` midpoints of `[minimum, maximum]`.
fn midpoint(minimum: f32, dx: f32, i: u16) -> f32 {
    minimum + (f32::from(i) + 0.5) * dx
}

/// The fuzzy set an integral defuzzifier samples. A trait object, so that
/// one copy of the defuzzifiers serves every engine type (flash on the robot).
type FuzzySet<'a> = &'a dyn Fn(f32) -> f32;

/// The samples `(x, mu(x))` of an integral defuzzifier.
fn samples<'a>(
    mu: FuzzySet<'a>,
    minimum: f32,
    maximum: f32,
    resolution: u16,
) -> impl Iterator<Item = (f32, f32)> + 'a {
    let dx = (maximum - minimum) / f32::from(resolution);
    (0..resolution).map(move |i| {
        let x = midpoint(minimum, dx, i);
        (x, mu(x))
    })
}

/// An integral defuzzifier of the fuzzy set `mu` over `[minimum, maximum]`;
/// NaN for a weighted defuzzifier (those are not integrals).
#[inline(never)]
pub(crate) fn integral(
    defuzzifier: Defuzzifier,
    mu: FuzzySet<'_>,
    minimum: f32,
    maximum: f32,
) -> f32 {
    match defuzzifier {
        Defuzzifier::Centroid { resolution } => {
            let mut area = 0.0f32;
            let mut moment = 0.0f32;
            for (x, y) in samples(mu, minimum, maximum, resolution) {
                area += y;
                moment += x * y;
            }
            moment / area
        }
        Defuzzifier::Bisector { resolution } => bisector(mu, minimum, maximum, resolution),
        Defuzzifier::MeanOfMaximum { resolution } => {
            let (sum, count) = maxima(mu, minimum, maximum, resolution)
                .fold((0.0f32, 0u16), |(sum, count), x| (sum + x, count + 1));
            sum / f32::from(count)
        }
        Defuzzifier::SmallestOfMaximum { resolution } => maxima(mu, minimum, maximum, resolution)
            .next()
            .unwrap_or(f32::NAN),
        Defuzzifier::LargestOfMaximum { resolution } => maxima(mu, minimum, maximum, resolution)
            .last()
            .unwrap_or(f32::NAN),
        Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => f32::NAN,
    }
}

/// How far below the highest sample a sample still counts as a maximum:
/// fuzzylite's C++ `Op::isEq` tolerance (`macheps`). pyfuzzylite compares
/// exactly in f64; in f32, samples that are equal in exact arithmetic (the
/// two midpoints either side of a symmetric peak) come out a few units in
/// the last place apart, and exact comparison would keep only one of them.
const MAXIMUM_TOLERANCE: f32 = 1e-6;

/// The samples `x` (ascending) where `mu` is highest (within
/// [`MAXIMUM_TOLERANCE`]) and above 0; none when some sample is NaN
/// (numpy's `max` is NaN then, and nothing equals it).
fn maxima<'a>(
    mu: FuzzySet<'a>,
    minimum: f32,
    maximum: f32,
    resolution: u16,
) -> impl Iterator<Item = f32> + 'a {
    let highest = samples(mu, minimum, maximum, resolution)
        .fold(f32::NEG_INFINITY, |m, (_, y)| nan_max(m, y));
    samples(mu, minimum, maximum, resolution)
        .filter(move |&(_, y)| y > 0.0 && highest - y < MAXIMUM_TOLERANCE)
        .map(|(x, _)| x)
}

/// fuzzylite's Bisector: the mean of the samples where the cumulative area
/// (NaN counted as 0) is nearest to half the total.
fn bisector(mu: FuzzySet<'_>, minimum: f32, maximum: f32, resolution: u16) -> f32 {
    let finite = |y: f32| if y.is_nan() { 0.0 } else { y };
    let total = samples(mu, minimum, maximum, resolution).fold(0.0f32, |a, (_, y)| a + finite(y));
    let distances = || {
        samples(mu, minimum, maximum, resolution).scan(0.0f32, move |area, (x, y)| {
            *area += finite(y);
            Some((x, (*area / total - 0.5).abs()))
        })
    };
    let nearest = distances().fold(
        f32::INFINITY,
        |m, (_, d)| if d < m || d.is_nan() { d } else { m },
    );
    let (sum, count) = distances()
        .filter(|&(_, d)| d == nearest)
        .fold((0.0f32, 0u16), |(sum, count), (x, _)| (sum + x, count + 1));
    sum / f32::from(count)
}
