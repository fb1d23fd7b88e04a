//! FLL's words for fuzzy-nostd's norms, defuzzifiers and terms, in one place
//! for the reader and the writer.

use fuzzy_nostd::Real;
use fuzzy_nostd::engine::{Defuzzifier, Weighting};
use fuzzy_nostd::norm::{SNorm, TNorm};
use fuzzy_nostd::term::{Span, Term};

/// fuzzylite's resolution of integral defuzzifiers when none is written.
pub const DEFAULT_RESOLUTION: u16 = 1000;

/// The T-norms by FLL name.
pub const TNORMS: &[(&str, TNorm)] = &[
    ("AlgebraicProduct", TNorm::AlgebraicProduct),
    ("BoundedDifference", TNorm::BoundedDifference),
    ("DrasticProduct", TNorm::DrasticProduct),
    ("EinsteinProduct", TNorm::EinsteinProduct),
    ("HamacherProduct", TNorm::HamacherProduct),
    ("Minimum", TNorm::Minimum),
    ("NilpotentMinimum", TNorm::NilpotentMinimum),
];

/// The S-norms by FLL name.
pub const SNORMS: &[(&str, SNorm)] = &[
    ("AlgebraicSum", SNorm::AlgebraicSum),
    ("BoundedSum", SNorm::BoundedSum),
    ("DrasticSum", SNorm::DrasticSum),
    ("EinsteinSum", SNorm::EinsteinSum),
    ("HamacherSum", SNorm::HamacherSum),
    ("Maximum", SNorm::Maximum),
    ("NilpotentMaximum", SNorm::NilpotentMaximum),
    ("NormalizedSum", SNorm::NormalizedSum),
    ("UnboundedSum", SNorm::UnboundedSum),
];

/// An integral defuzzifier from its resolution.
pub type IntegralBuilder = fn(u16) -> Defuzzifier;

/// A weighted defuzzifier from its weighting.
pub type WeightedBuilder = fn(Weighting) -> Defuzzifier;

/// The integral defuzzifiers by FLL name, each from its resolution.
pub const INTEGRAL_DEFUZZIFIERS: &[(&str, IntegralBuilder)] = &[
    ("Bisector", |resolution| Defuzzifier::Bisector {
        resolution,
    }),
    ("Centroid", |resolution| Defuzzifier::Centroid {
        resolution,
    }),
    ("LargestOfMaximum", |resolution| {
        Defuzzifier::LargestOfMaximum { resolution }
    }),
    ("MeanOfMaximum", |resolution| Defuzzifier::MeanOfMaximum {
        resolution,
    }),
    ("SmallestOfMaximum", |resolution| {
        Defuzzifier::SmallestOfMaximum { resolution }
    }),
];

/// The weighted defuzzifiers by FLL name, each from its weighting.
pub const WEIGHTED_DEFUZZIFIERS: &[(&str, WeightedBuilder)] = &[
    ("WeightedAverage", Defuzzifier::WeightedAverage),
    ("WeightedSum", Defuzzifier::WeightedSum),
];

/// The weightings by FLL name (`Automatic` is written as nothing).
pub const WEIGHTINGS: &[(&str, Weighting)] = &[
    ("Automatic", Weighting::Automatic),
    ("TakagiSugeno", Weighting::TakagiSugeno),
    ("Tsukamoto", Weighting::Tsukamoto),
];

/// The activation methods supported (fuzzylite has more).
pub const ACTIVATIONS: &[&str] = &["General"];

/// The term kinds with a fixed number of parameters, by FLL name.
pub const FIXED_TERMS: &[(&str, usize)] = &[
    ("Arc", 2),
    ("Bell", 3),
    ("Binary", 2),
    ("Concave", 2),
    ("Constant", 1),
    ("Cosine", 2),
    ("Gaussian", 2),
    ("GaussianProduct", 4),
    ("PiShape", 4),
    ("Ramp", 2),
    ("Rectangle", 2),
    ("SShape", 2),
    ("SemiEllipse", 2),
    ("Sigmoid", 2),
    ("SigmoidDifference", 4),
    ("SigmoidProduct", 4),
    ("Spike", 2),
    ("Trapezoid", 4),
    ("Triangle", 3),
    ("ZShape", 2),
];

/// The term kinds whose values live in the engine's pool.
pub const POOL_TERMS: &[&str] = &["Discrete", "Linear"];

/// The term kind of a formula (host only, see [`crate::formula`]).
pub const FUNCTION: &str = "Function";

/// The name of `value` in a `(name, value)` table.
pub fn name_of<T: PartialEq + Copy>(table: &[(&'static str, T)], value: T) -> Option<&'static str> {
    table.iter().find(|(_, v)| *v == value).map(|(n, _)| *n)
}

/// The value named `name` in a `(name, value)` table.
pub fn find<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

/// The names of a table, comma separated, for error messages.
pub fn names<T>(table: &[(&str, T)]) -> String {
    table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Every term kind the reader accepts, comma separated.
pub fn term_kinds() -> String {
    let mut all: Vec<&str> = FIXED_TERMS.iter().map(|(n, _)| *n).collect();
    all.extend(POOL_TERMS);
    all.push(FUNCTION);
    all.sort_unstable();
    all.join(", ")
}

/// The fixed-parameter term `kind` with parameters `p` (their count checked
/// against [`FIXED_TERMS`] by the caller).
pub fn fixed_term<R: Real>(kind: &str, p: &[R]) -> Option<Term<R>> {
    Some(match (kind, p) {
        ("Arc", &[start, end]) => Term::Arc { start, end },
        ("Bell", &[center, width, slope]) => Term::Bell {
            center,
            width,
            slope,
        },
        ("Binary", &[start, direction]) => Term::Binary { start, direction },
        ("Concave", &[inflection, end]) => Term::Concave { inflection, end },
        ("Constant", &[value]) => Term::Constant { value },
        ("Cosine", &[center, width]) => Term::Cosine { center, width },
        ("Gaussian", &[mean, standard_deviation]) => Term::Gaussian {
            mean,
            standard_deviation,
        },
        ("GaussianProduct", &[mean_a, standard_deviation_a, mean_b, standard_deviation_b]) => {
            Term::GaussianProduct {
                mean_a,
                standard_deviation_a,
                mean_b,
                standard_deviation_b,
            }
        }
        ("PiShape", &[bottom_left, top_left, top_right, bottom_right]) => Term::PiShape {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        },
        ("Ramp", &[start, end]) => Term::Ramp { start, end },
        ("Rectangle", &[start, end]) => Term::Rectangle { start, end },
        ("SShape", &[start, end]) => Term::SShape { start, end },
        ("SemiEllipse", &[start, end]) => Term::SemiEllipse { start, end },
        ("Sigmoid", &[inflection, slope]) => Term::Sigmoid { inflection, slope },
        ("SigmoidDifference", &[left, rising, falling, right]) => Term::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        },
        ("SigmoidProduct", &[left, rising, falling, right]) => Term::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        },
        ("Spike", &[center, width]) => Term::Spike { center, width },
        ("Trapezoid", &[bottom_left, top_left, top_right, bottom_right]) => Term::Trapezoid {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        },
        ("Triangle", &[left, top, right]) => Term::Triangle { left, top, right },
        ("ZShape", &[start, end]) => Term::ZShape { start, end },
        _ => return None,
    })
}

/// What the writer prints for a term: its kind and its parameters, or for a
/// pool term its kind and its span of the pool.
pub enum TermParts<R> {
    /// A fixed-parameter term.
    Fixed(&'static str, Vec<R>),
    /// A pool term.
    Pool(&'static str, Span),
    /// A `Function` term: its index among the engine's formulas.
    Function(u16),
}

/// A term's FLL kind and parameters; `None` for a kind FLL has no word for.
pub fn term_parts<R: Real>(term: &Term<R>) -> Option<TermParts<R>> {
    use TermParts::{Fixed, Pool};
    Some(match *term {
        Term::Arc { start, end } => Fixed("Arc", vec![start, end]),
        Term::Bell {
            center,
            width,
            slope,
        } => Fixed("Bell", vec![center, width, slope]),
        Term::Binary { start, direction } => Fixed("Binary", vec![start, direction]),
        Term::Concave { inflection, end } => Fixed("Concave", vec![inflection, end]),
        Term::Constant { value } => Fixed("Constant", vec![value]),
        Term::Cosine { center, width } => Fixed("Cosine", vec![center, width]),
        Term::Gaussian {
            mean,
            standard_deviation,
        } => Fixed("Gaussian", vec![mean, standard_deviation]),
        Term::GaussianProduct {
            mean_a,
            standard_deviation_a,
            mean_b,
            standard_deviation_b,
        } => Fixed(
            "GaussianProduct",
            vec![mean_a, standard_deviation_a, mean_b, standard_deviation_b],
        ),
        Term::PiShape {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        } => Fixed(
            "PiShape",
            vec![bottom_left, top_left, top_right, bottom_right],
        ),
        Term::Ramp { start, end } => Fixed("Ramp", vec![start, end]),
        Term::Rectangle { start, end } => Fixed("Rectangle", vec![start, end]),
        Term::SShape { start, end } => Fixed("SShape", vec![start, end]),
        Term::SemiEllipse { start, end } => Fixed("SemiEllipse", vec![start, end]),
        Term::Sigmoid { inflection, slope } => Fixed("Sigmoid", vec![inflection, slope]),
        Term::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        } => Fixed("SigmoidDifference", vec![left, rising, falling, right]),
        Term::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        } => Fixed("SigmoidProduct", vec![left, rising, falling, right]),
        Term::Spike { center, width } => Fixed("Spike", vec![center, width]),
        Term::Trapezoid {
            bottom_left,
            top_left,
            top_right,
            bottom_right,
        } => Fixed(
            "Trapezoid",
            vec![bottom_left, top_left, top_right, bottom_right],
        ),
        Term::Triangle { left, top, right } => Fixed("Triangle", vec![left, top, right]),
        Term::ZShape { start, end } => Fixed("ZShape", vec![start, end]),
        Term::Discrete { points } => Pool("Discrete", points),
        Term::Linear { coefficients } => Pool("Linear", coefficients),
        Term::Function { formula } => TermParts::Function(formula),
        _ => return None,
    })
}

/// A number as FLL writes it: `nan`, `inf`, `-inf`, or the shortest decimal
/// that reads back as the same value (`f32` or `f64`), with at least three
/// decimals as fuzzylite prints them (`0.500`).
pub fn number<R: Real>(x: R) -> String {
    if x.is_nan() {
        return "nan".to_owned();
    }
    if !x.is_finite() {
        return if x > R::ZERO { "inf" } else { "-inf" }.to_owned();
    }
    let shortest = format!("{x}");
    if shortest.contains('e') {
        return shortest;
    }
    let decimals = shortest.split_once('.').map_or(0, |(_, d)| d.len());
    if decimals >= 3 {
        shortest
    } else {
        format!("{x:.3}")
    }
}

/// Reads an FLL number (`nan`, `inf`, `-inf` included).
pub fn parse_number<R: Real>(word: &str) -> Option<R> {
    match word {
        "nan" | "NaN" => Some(R::NAN),
        "inf" | "+inf" => Some(R::INFINITY),
        "-inf" => Some(R::NEG_INFINITY),
        _ => word.parse().ok().filter(|x: &R| !x.is_nan()),
    }
}
