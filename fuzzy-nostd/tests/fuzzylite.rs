//! Agreement with fuzzylite, the field's reference library.
//!
//! `fixtures/fuzzylite_reference.txt` holds values computed with pyfuzzylite
//! 8.0 by `fixtures/fuzzylite_reference.py` (its docstring says how to
//! regenerate it). Each test rebuilds the same term, norm or engine here and
//! checks every row: equal within `tolerance` of the float64 reference (this
//! crate computes in f32), and NaN exactly where fuzzylite gives NaN.

use fuzzy_nostd::Real;
use fuzzy_nostd::engine::{
    Antecedent, Defuzzifier, Engine, Inference, InputVariable, Operators, OutputVariable, Rule,
    Weighting,
};
use fuzzy_nostd::hedge::Hedge;
use fuzzy_nostd::norm::{SNorm, TNorm};
use fuzzy_nostd::term::Term;

const FIXTURE: &str = include_str!("fixtures/fuzzylite_reference.txt");

/// One fixture line: its kind, the words before `=`, and the values after.
struct Row<'a> {
    line: usize,
    kind: &'a str,
    args: Vec<&'a str>,
    expected: Vec<f32>,
    /// The text after `=`.
    rhs: &'a str,
}

fn rows(kind: &str) -> Vec<Row<'_>> {
    let rows: Vec<Row<'_>> = FIXTURE
        .lines()
        .enumerate()
        .filter_map(|(i, line)| {
            let (lhs, rhs) = line.split_once(" = ")?;
            let mut words = lhs.split_whitespace();
            (words.next()? == kind).then(|| Row {
                line: i + 1,
                kind,
                args: words.collect(),
                expected: rhs.split_whitespace().map(number).collect(),
                rhs,
            })
        })
        .collect();
    assert!(!rows.is_empty(), "no `{kind}` rows in the fixture");
    rows
}

fn number(word: &str) -> f32 {
    word.parse::<f64>()
        .unwrap_or_else(|_| panic!("not a number in the fixture: {word}")) as f32
}

fn assert_close(row: &Row<'_>, got: f32, expected: f32, tolerance: f32) {
    let ok = if expected.is_nan() {
        got.is_nan()
    } else {
        (got - expected).abs() <= tolerance * (1.0 + expected.abs())
    };
    assert!(
        ok,
        "fixture line {} ({} {:?}): got {got}, fuzzylite says {expected}",
        row.line, row.kind, row.args
    );
}

fn term<R: Real>(kind: &str, p: &[R]) -> Term<R> {
    match (kind, p) {
        ("Triangle", &[left, top, right]) => Term::Triangle { left, top, right },
        ("Trapezoid", &[a, b, c, d]) => Term::Trapezoid {
            bottom_left: a,
            top_left: b,
            top_right: c,
            bottom_right: d,
        },
        ("Rectangle", &[start, end]) => Term::Rectangle { start, end },
        ("Ramp", &[start, end]) => Term::Ramp { start, end },
        ("Gaussian", &[mean, standard_deviation]) => Term::Gaussian {
            mean,
            standard_deviation,
        },
        ("Bell", &[center, width, slope]) => Term::Bell {
            center,
            width,
            slope,
        },
        ("Sigmoid", &[inflection, slope]) => Term::Sigmoid { inflection, slope },
        ("Spike", &[center, width]) => Term::Spike { center, width },
        ("Constant", &[value]) => Term::Constant { value },
        ("ZShape", &[start, end]) => Term::ZShape { start, end },
        ("SShape", &[start, end]) => Term::SShape { start, end },
        ("PiShape", &[a, b, c, d]) => Term::PiShape {
            bottom_left: a,
            top_left: b,
            top_right: c,
            bottom_right: d,
        },
        ("Cosine", &[center, width]) => Term::Cosine { center, width },
        ("Concave", &[inflection, end]) => Term::Concave { inflection, end },
        ("SemiEllipse", &[start, end]) => Term::SemiEllipse { start, end },
        ("Arc", &[start, end]) => Term::Arc { start, end },
        ("Binary", &[start, direction]) => Term::Binary { start, direction },
        ("GaussianProduct", &[mean_a, standard_deviation_a, mean_b, standard_deviation_b]) => {
            Term::GaussianProduct {
                mean_a,
                standard_deviation_a,
                mean_b,
                standard_deviation_b,
            }
        }
        ("SigmoidProduct", &[left, rising, falling, right]) => Term::SigmoidProduct {
            left,
            rising,
            falling,
            right,
        },
        ("SigmoidDifference", &[left, rising, falling, right]) => Term::SigmoidDifference {
            left,
            rising,
            falling,
            right,
        },
        _ => panic!("the test does not know the term {kind} {p:?}"),
    }
}

/// A `term` or `tsukamoto` row: the term and the point after `@`.
fn term_at(row: &Row<'_>) -> (Term, f32) {
    let (kind, rest) = row.args.split_first().expect("term kind");
    let at = rest.iter().position(|w| *w == "@").expect("`@ x`");
    let params: Vec<f32> = rest[..at].iter().map(|w| number(w)).collect();
    (term(kind, &params), number(rest[at + 1]))
}

#[test]
fn every_term_matches_fuzzylite() {
    let rows = rows("term");
    for row in &rows {
        let (term, x) = term_at(row);
        // The cosine is the f32 polynomial of `sin_turns` (error below 3e-7).
        assert_close(row, term.membership(x), row.expected[0], 2e-6);
    }
    // 34 shapes, 23 points each, in the fixture.
    assert_eq!(rows.len(), 34 * 23);
}

/// In f64, fuzzylite's precision, each term is fuzzylite's to the last few
/// bits (the fixture prints 17 significant digits): 1e-12, where f32 needs
/// 2e-6.
#[test]
fn every_term_matches_fuzzylite_to_1e_12_in_f64() {
    for row in &rows("term") {
        let (kind, rest) = row.args.split_first().expect("term kind");
        let at = rest.iter().position(|w| *w == "@").expect("`@ x`");
        let wide = |w: &&str| w.parse::<f64>().expect("a number");
        let params: Vec<f64> = rest[..at].iter().map(wide).collect();
        let x = wide(&rest[at + 1]);
        let got = term(kind, &params).membership(x);
        let expected = wide(&row.rhs);
        let ok = if expected.is_nan() {
            got.is_nan()
        } else {
            (got - expected).abs() <= 1e-12 * (1.0 + expected.abs())
        };
        assert!(
            ok,
            "fixture line {} ({:?}): got {got}, fuzzylite says {expected}",
            row.line, row.args
        );
    }
}

#[test]
fn every_tsukamoto_inverse_matches_fuzzylite() {
    let rows = rows("tsukamoto");
    for row in &rows {
        let (term, y) = term_at(row);
        let expected = row.expected[0];
        let got = term.tsukamoto(y);
        if expected.is_infinite() {
            assert_eq!(got, expected, "fixture line {}", row.line);
        } else {
            assert_close(row, got, expected, 2e-6);
        }
    }
    assert_eq!(rows.len(), 8 * 8);
}

#[test]
fn every_hedge_matches_fuzzylite() {
    for row in &rows("hedge") {
        let [name, x] = row.args[..] else {
            panic!("bad row {}", row.line)
        };
        let hedge = Hedge::ALL
            .into_iter()
            .find(|h| h.name() == name.to_lowercase())
            .expect("a hedge of the fixture");
        assert_close(row, hedge.apply(number(x)), row.expected[0], 1e-6);
    }
}

fn tnorm(name: &str) -> TNorm {
    match name {
        "Minimum" => TNorm::Minimum,
        "AlgebraicProduct" => TNorm::AlgebraicProduct,
        "BoundedDifference" => TNorm::BoundedDifference,
        "DrasticProduct" => TNorm::DrasticProduct,
        "EinsteinProduct" => TNorm::EinsteinProduct,
        "HamacherProduct" => TNorm::HamacherProduct,
        "NilpotentMinimum" => TNorm::NilpotentMinimum,
        _ => panic!("unknown T-norm {name}"),
    }
}

fn snorm(name: &str) -> SNorm {
    match name {
        "Maximum" => SNorm::Maximum,
        "AlgebraicSum" => SNorm::AlgebraicSum,
        "BoundedSum" => SNorm::BoundedSum,
        "DrasticSum" => SNorm::DrasticSum,
        "EinsteinSum" => SNorm::EinsteinSum,
        "HamacherSum" => SNorm::HamacherSum,
        "NilpotentMaximum" => SNorm::NilpotentMaximum,
        "NormalizedSum" => SNorm::NormalizedSum,
        "UnboundedSum" => SNorm::UnboundedSum,
        _ => panic!("unknown S-norm {name}"),
    }
}

#[test]
fn every_tnorm_matches_fuzzylite() {
    for row in &rows("tnorm") {
        let [name, a, b] = row.args[..] else {
            panic!("bad row {}", row.line)
        };
        let got = tnorm(name).compute(number(a), number(b));
        assert_close(row, got, row.expected[0], 1e-6);
    }
}

#[test]
fn every_snorm_matches_fuzzylite() {
    for row in &rows("snorm") {
        let [name, a, b] = row.args[..] else {
            panic!("bad row {}", row.line)
        };
        let got = snorm(name).compute(number(a), number(b));
        assert_close(row, got, row.expected[0], 1e-6);
    }
}

type TestEngine = Engine<2, 1, 3, 4>;

/// The inputs `x` (low, mid, high) and `y` (small, big) of every fixture engine.
fn with_common_inputs(operators: Operators) -> TestEngine {
    let mut engine = TestEngine::new(operators);
    let mut x = InputVariable::new(-1.0, 1.0);
    x.add_term(Term::Ramp {
        start: 0.0,
        end: -1.0,
    })
    .unwrap();
    x.add_term(Term::Triangle {
        left: -0.5,
        top: 0.0,
        right: 0.5,
    })
    .unwrap();
    x.add_term(Term::Ramp {
        start: 0.0,
        end: 1.0,
    })
    .unwrap();
    let mut y = InputVariable::new(0.0, 1.0);
    y.lock_range = true;
    y.add_term(Term::Trapezoid {
        bottom_left: 0.0,
        top_left: 0.0,
        top_right: 0.2,
        bottom_right: 0.6,
    })
    .unwrap();
    y.add_term(Term::Gaussian {
        mean: 1.0,
        standard_deviation: 0.3,
    })
    .unwrap();
    engine.add_input(x).unwrap();
    engine.add_input(y).unwrap();
    engine
}

const X: u8 = 0;
const Y: u8 = 1;
const LOW: u8 = 0;
const MID: u8 = 1;
const HIGH: u8 = 2;
const SMALL: u8 = 0;
const BIG: u8 = 1;

fn is(input: u8, term: u8) -> Antecedent {
    Antecedent::is(input, term)
}

fn output(
    minimum: f32,
    maximum: f32,
    defuzzifier: Defuzzifier,
    terms: &[Term],
) -> OutputVariable<3> {
    let mut output = OutputVariable::new(minimum, maximum, defuzzifier);
    for &term in terms {
        output.add_term(term).unwrap();
    }
    output
}

fn constants(values: &[f32]) -> Vec<Term> {
    values
        .iter()
        .map(|&value| Term::Constant { value })
        .collect()
}

fn fixture_engine(name: &str) -> TestEngine {
    let zadeh = Operators::default();
    let product = Operators {
        conjunction: Some(TNorm::AlgebraicProduct),
        disjunction: Some(SNorm::AlgebraicSum),
        implication: Some(TNorm::AlgebraicProduct),
    };
    match name {
        "ts_minmax" => {
            let mut e = with_common_inputs(zadeh);
            let z = output(
                -1.0,
                2.0,
                Defuzzifier::WeightedAverage(Weighting::TakagiSugeno),
                &constants(&[-1.0, 0.5, 2.0]),
            );
            e.add_output(z).unwrap();
            e.add_rule(Rule::new(is(X, LOW).and(is(Y, SMALL)), 0, 0))
                .unwrap();
            e.add_rule(Rule::new(is(X, MID).or(is(Y, BIG)), 0, 1))
                .unwrap();
            e.add_rule(Rule::new(is(X, HIGH).not(), 0, 2)).unwrap();
            let weighted = Rule::new(is(X, HIGH).and(is(Y, SMALL).not()), 0, 0).with_weight(0.5);
            e.add_rule(weighted).unwrap();
            e
        }
        "ts_product" => {
            let mut e = with_common_inputs(product);
            let mut z = output(
                -1.0,
                2.0,
                Defuzzifier::WeightedSum(Weighting::TakagiSugeno),
                &constants(&[-1.0, 0.5]),
            );
            z.aggregation = Some(SNorm::Maximum);
            z.default_value = 0.0;
            e.add_output(z).unwrap();
            e.add_rule(Rule::new(is(X, LOW).and(is(Y, SMALL)), 0, 0))
                .unwrap();
            e.add_rule(Rule::new(is(X, MID).or(is(Y, BIG)), 0, 1))
                .unwrap();
            e.add_rule(Rule::new(is(X, HIGH), 0, 1)).unwrap();
            e.add_rule(Rule::new(is(X, HIGH).and(is(Y, BIG)), 0, 0))
                .unwrap();
            e
        }
        "mamdani_min" => {
            let mut e = with_common_inputs(zadeh);
            let terms = [
                Term::Triangle {
                    left: 0.0,
                    top: 2.5,
                    right: 5.0,
                },
                Term::Trapezoid {
                    bottom_left: 2.0,
                    top_left: 4.0,
                    top_right: 6.0,
                    bottom_right: 8.0,
                },
                Term::Gaussian {
                    mean: 7.5,
                    standard_deviation: 1.0,
                },
            ];
            let mut m = output(
                0.0,
                10.0,
                Defuzzifier::Centroid { resolution: 1000 },
                &terms,
            );
            m.aggregation = Some(SNorm::Maximum);
            e.add_output(m).unwrap();
            for (set, term) in [(LOW, 0), (MID, 1), (HIGH, 2)] {
                e.add_rule(Rule::new(is(X, set), 0, term)).unwrap();
            }
            e
        }
        "mamdani_prod" => {
            let mut e = with_common_inputs(product);
            let terms = [
                Term::Triangle {
                    left: 0.0,
                    top: 2.5,
                    right: 5.0,
                },
                Term::Bell {
                    center: 5.0,
                    width: 1.5,
                    slope: 2.0,
                },
                Term::Sigmoid {
                    inflection: 7.0,
                    slope: 2.0,
                },
            ];
            let mut m = output(0.0, 10.0, Defuzzifier::Centroid { resolution: 200 }, &terms);
            m.aggregation = Some(SNorm::AlgebraicSum);
            m.default_value = 5.0;
            m.lock_range = true;
            e.add_output(m).unwrap();
            e.add_rule(Rule::new(is(X, LOW).and(is(Y, SMALL)), 0, 0))
                .unwrap();
            e.add_rule(Rule::new(is(X, MID).or(is(Y, SMALL)), 0, 1))
                .unwrap();
            e.add_rule(Rule::new(is(X, HIGH).and(is(Y, SMALL).not()), 0, 2))
                .unwrap();
            e
        }
        _ => panic!("unknown fixture engine {name}"),
    }
}

fn check_engine(name: &str, tolerance: f32) {
    let engine = fixture_engine(name);
    let rows: Vec<_> = rows("engine")
        .into_iter()
        .filter(|r| r.args[0] == name)
        .collect();
    assert!(rows.len() > 100, "too few rows for {name}");
    for row in &rows {
        let inputs: Vec<f32> = row.args[1..].iter().map(|w| number(w)).collect();
        let mut outputs = [Inference::NONE];
        engine.evaluate(&inputs, &mut outputs).unwrap();
        assert_close(row, outputs[0].value, row.expected[0], tolerance);
    }
}

#[test]
fn takagi_sugeno_weighted_average_with_zadeh_operators_matches_fuzzylite() {
    check_engine("ts_minmax", 1e-6);
}

#[test]
fn takagi_sugeno_weighted_sum_with_product_operators_matches_fuzzylite() {
    check_engine("ts_product", 1e-6);
}

#[test]
fn mamdani_centroid_with_min_max_matches_fuzzylite() {
    // 1000 f32 samples summed: the error of the sums dominates.
    check_engine("mamdani_min", 2e-5);
}

#[test]
fn mamdani_centroid_with_product_and_probabilistic_sum_matches_fuzzylite() {
    check_engine("mamdani_prod", 2e-5);
}
