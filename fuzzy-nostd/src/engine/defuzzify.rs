//! The defuzzifiers' arithmetic, fuzzylite's (`fuzzylite/defuzzifier.py`).
//!
//! The integral ones sample a fuzzy set `mu` at the midpoints of
//! `resolution` equal divisions of the output range; they take `mu` as a
//! function and call it again for each pass they need, so nothing is stored.
//! The weighted ones read the aggregated degree of each concluded term.

use super::variable::{Defuzzifier, Weighting};
use crate::math::nan_max;
use crate::term::{Context, Term};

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

/// A weighted defuzzifier over the aggregated degree of each term (`None`:
/// no rule concludes on it), in the terms' order: `sum(w z) / sum(w)`, or
/// with `sum`, fuzzylite's `(sum(w z) / sum(w)) sum(w)`. Inlined: it is
/// the robot controllers' defuzzifier, once per output per tick.
#[inline]
pub(crate) fn weighted(
    terms: &[Term],
    groups: &[Option<f32>],
    weighting: Weighting,
    sum: bool,
    context: &Context<'_>,
) -> f32 {
    let tsukamoto = match weighting {
        Weighting::TakagiSugeno => false,
        Weighting::Tsukamoto => true,
        Weighting::Automatic => match inferred_tsukamoto(terms, groups) {
            Some(tsukamoto) => tsukamoto,
            None => return f32::NAN,
        },
    };
    // fuzzylite: 0 when some rule concludes here, NaN when none does.
    let mut weighted_sum = if groups.iter().any(Option::is_some) {
        0.0
    } else {
        f32::NAN
    };
    let mut weights = 0.0f32;
    for (term, group) in terms.iter().zip(groups) {
        if let Some(w) = *group {
            let z = if tsukamoto {
                term.tsukamoto(w)
            } else {
                term.membership_in(w, context)
            };
            weighted_sum += w * z;
            weights += w;
        }
    }
    let average = weighted_sum / weights;
    if sum { average * weights } else { average }
}

/// [`Weighting::Automatic`]: whether the concluded terms (those with a
/// group) call for Tsukamoto's inverse; fuzzylite infers one kind from them:
/// all Takagi-Sugeno (no), all monotonic (yes) or all neither (no). `None`
/// for a mix, where fuzzylite raises an error. Out of line: the robot's
/// controllers name their weighting and never come here.
#[inline(never)]
fn inferred_tsukamoto(terms: &[Term], groups: &[Option<f32>]) -> Option<bool> {
    let concluded = || {
        terms
            .iter()
            .zip(groups)
            .filter_map(|(term, group)| group.map(|_| term))
    };
    let all = concluded().count();
    let takagi_sugeno = concluded().filter(|t| t.is_takagi_sugeno()).count();
    let monotonic = concluded().filter(|t| t.is_monotonic()).count();
    let neither = all.saturating_sub(takagi_sugeno + monotonic);
    let kinds = [takagi_sugeno, monotonic, neither];
    (kinds.iter().filter(|&&n| n > 0).count() <= 1).then_some(monotonic > 0)
}
