//! The defuzzifiers' arithmetic, fuzzylite's (`fuzzylite/defuzzifier.py`).
//!
//! The integral ones sample a fuzzy set `mu` at the midpoints of
//! `resolution` equal divisions of the output range; they take `mu` as a
//! function and call it again for each pass they need, so nothing is stored.
//! The weighted ones read the aggregated degree of each concluded term.

use super::variable::{Defuzzifier, Weighting};
use crate::math::{Real, nan_max};
use crate::term::{Context, Functions, Term};

/// The `i`-th of `resolution` midpoints of `[minimum, maximum]`.
fn midpoint<R: Real>(minimum: R, dx: R, i: u16) -> R {
    minimum + (R::from_u16(i) + R::HALF) * dx
}

/// The fuzzy set an integral defuzzifier samples. A trait object, so that
/// one copy of the defuzzifiers serves every engine type (flash on the robot).
type FuzzySet<'a, R> = &'a dyn Fn(R) -> R;

/// The samples `(x, mu(x))` of an integral defuzzifier.
fn samples<'a, R: Real>(
    mu: FuzzySet<'a, R>,
    minimum: R,
    maximum: R,
    resolution: u16,
) -> impl Iterator<Item = (R, R)> + 'a {
    let dx = (maximum - minimum) / R::from_u16(resolution);
    (0..resolution).map(move |i| {
        let x = midpoint(minimum, dx, i);
        (x, mu(x))
    })
}

/// An integral defuzzifier of the fuzzy set `mu` over `[minimum, maximum]`;
/// NaN for a weighted defuzzifier (those are not integrals).
#[inline(never)]
pub(crate) fn integral<R: Real>(
    defuzzifier: Defuzzifier,
    mu: FuzzySet<'_, R>,
    minimum: R,
    maximum: R,
) -> R {
    match defuzzifier {
        Defuzzifier::Centroid { resolution } => {
            let mut area = R::ZERO;
            let mut moment = R::ZERO;
            for (x, y) in samples(mu, minimum, maximum, resolution) {
                area += y;
                moment += x * y;
            }
            moment / area
        }
        Defuzzifier::Bisector { resolution } => bisector(mu, minimum, maximum, resolution),
        Defuzzifier::MeanOfMaximum { resolution } => {
            let (sum, count) = maxima(mu, minimum, maximum, resolution)
                .fold((R::ZERO, 0u16), |(sum, count), x| (sum + x, count + 1));
            sum / R::from_u16(count)
        }
        Defuzzifier::SmallestOfMaximum { resolution } => maxima(mu, minimum, maximum, resolution)
            .next()
            .unwrap_or(R::NAN),
        Defuzzifier::LargestOfMaximum { resolution } => maxima(mu, minimum, maximum, resolution)
            .last()
            .unwrap_or(R::NAN),
        Defuzzifier::WeightedAverage(_) | Defuzzifier::WeightedSum(_) => R::NAN,
    }
}

/// The samples `x` (ascending) where `mu` is highest (within
/// [`Real::MAXIMUM_TOLERANCE`]: in f32, samples that are equal in exact
/// arithmetic, the two midpoints either side of a symmetric peak, come out
/// a few units in the last place apart, and exact comparison would keep
/// only one of them) and above 0; none when some sample is NaN (numpy's
/// `max` is NaN then, and nothing equals it).
fn maxima<'a, R: Real>(
    mu: FuzzySet<'a, R>,
    minimum: R,
    maximum: R,
    resolution: u16,
) -> impl Iterator<Item = R> + 'a {
    let highest =
        samples(mu, minimum, maximum, resolution).fold(R::NEG_INFINITY, |m, (_, y)| nan_max(m, y));
    samples(mu, minimum, maximum, resolution)
        .filter(move |&(_, y)| y > R::ZERO && highest - y < R::MAXIMUM_TOLERANCE)
        .map(|(x, _)| x)
}

/// fuzzylite's Bisector: the mean of the samples where the cumulative area
/// (NaN counted as 0) is nearest to half the total.
fn bisector<R: Real>(mu: FuzzySet<'_, R>, minimum: R, maximum: R, resolution: u16) -> R {
    let finite = |y: R| if y.is_nan() { R::ZERO } else { y };
    let total = samples(mu, minimum, maximum, resolution).fold(R::ZERO, |a, (_, y)| a + finite(y));
    let distances = || {
        samples(mu, minimum, maximum, resolution).scan(R::ZERO, move |area, (x, y)| {
            *area += finite(y);
            Some((x, (*area / total - R::HALF).abs()))
        })
    };
    let nearest = distances().fold(
        R::INFINITY,
        |m, (_, d)| if d < m || d.is_nan() { d } else { m },
    );
    let (sum, count) = distances()
        .filter(|&(_, d)| d == nearest)
        .fold((R::ZERO, 0u16), |(sum, count), (x, _)| (sum + x, count + 1));
    sum / R::from_u16(count)
}

/// A weighted defuzzifier over the aggregated degree of each term (`None`:
/// no rule concludes on it), in the terms' order: `sum(w z) / sum(w)`, or
/// with `sum`, fuzzylite's `(sum(w z) / sum(w)) sum(w)`. Inlined: it is
/// the robot controllers' defuzzifier, once per output per tick.
#[inline]
pub(crate) fn weighted<R: Real, F: Functions<R>>(
    terms: &[Term<R>],
    groups: &[Option<R>],
    weighting: Weighting,
    sum: bool,
    context: &Context<'_, R, F>,
) -> R {
    let tsukamoto = match weighting {
        Weighting::TakagiSugeno => false,
        Weighting::Tsukamoto => true,
        Weighting::Automatic => match inferred_tsukamoto(terms, groups) {
            Some(tsukamoto) => tsukamoto,
            None => return R::NAN,
        },
    };
    // fuzzylite: 0 when some rule concludes here, NaN when none does.
    let mut weighted_sum = if groups.iter().any(Option::is_some) {
        R::ZERO
    } else {
        R::NAN
    };
    let mut weights = R::ZERO;
    for (term, group) in terms.iter().zip(groups) {
        if let Some(w) = *group {
            let z = match *term {
                _ if tsukamoto => inverse(term, w),
                // `membership_in`'s own answer for a constant, at any `w`
                // (NaN included), without the call: the robot controllers'
                // terms are all constants.
                Term::Constant { value } => value,
                _ => term.membership_in(w, context),
            };
            weighted_sum += w * z;
            weights += w;
        }
    }
    let average = weighted_sum / weights;
    if sum { average * weights } else { average }
}

/// [`Term::tsukamoto`], out of line: the inverses inlined made
/// [`weighted`] too large to inline (and saved eight floating-point
/// registers on every call), and the robot's controllers never invert.
#[inline(never)]
fn inverse<R: Real>(term: &Term<R>, w: R) -> R {
    term.tsukamoto(w)
}

/// [`Weighting::Automatic`]: whether the concluded terms (those with a
/// group) call for Tsukamoto's inverse; fuzzylite infers one kind from them:
/// all Takagi-Sugeno (no), all monotonic (yes) or all neither (no). `None`
/// for a mix, where fuzzylite raises an error. Out of line: the robot's
/// controllers name their weighting and never come here.
#[inline(never)]
fn inferred_tsukamoto<R: Real>(terms: &[Term<R>], groups: &[Option<R>]) -> Option<bool> {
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
