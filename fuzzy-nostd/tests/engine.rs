//! The engine's builder refuses what it cannot evaluate, and evaluation never
//! fails on values.

use fuzzy_nostd::Error;
use fuzzy_nostd::engine::{
    Antecedent, Defuzzifier, Engine, Inference, InputVariable, Operators, OutputVariable, Rule,
    Weighting,
};
use fuzzy_nostd::term::Term;
use proptest::prelude::*;

type Small = Engine<1, 1, 2, 2, 4>;

fn small() -> Small {
    let mut engine = Small::new(Operators::default());
    let mut x = InputVariable::new(0.0, 1.0);
    x.add_term(Term::Ramp {
        start: 1.0,
        end: 0.0,
    })
    .unwrap();
    x.add_term(Term::Ramp {
        start: 0.0,
        end: 1.0,
    })
    .unwrap();
    engine.add_input(x).unwrap();
    let mut y = OutputVariable::new(
        0.0,
        1.0,
        Defuzzifier::WeightedAverage(Weighting::TakagiSugeno),
    );
    y.add_term(Term::Constant { value: 0.25 }).unwrap();
    y.add_term(Term::Constant { value: 0.75 }).unwrap();
    engine.add_output(y).unwrap();
    engine
}

#[test]
fn capacities_are_enforced_with_an_error() {
    let mut engine = small();
    assert_eq!(
        engine.add_input(InputVariable::new(0.0, 1.0)),
        Err(Error::CapacityExceeded {
            what: "input variables",
            capacity: 1
        })
    );
    let mut variable = InputVariable::<2>::new(0.0, 1.0);
    variable.add_term(Term::Constant { value: 0.0 }).unwrap();
    variable.add_term(Term::Constant { value: 0.0 }).unwrap();
    assert!(matches!(
        variable.add_term(Term::Constant { value: 0.0 }),
        Err(Error::CapacityExceeded { .. })
    ));
    engine
        .add_rule(Rule::new(Antecedent::is(0, 0), 0, 0))
        .unwrap();
    engine
        .add_rule(Rule::new(Antecedent::is(0, 1), 0, 1))
        .unwrap();
    assert_eq!(
        engine.add_rule(Rule::new(Antecedent::is(0, 1), 0, 1)),
        Err(Error::CapacityExceeded {
            what: "rules",
            capacity: 2
        })
    );
    // Four tokens fit; `a and b and c` needs five.
    let long = Antecedent::is(0, 0)
        .and(Antecedent::is(0, 1))
        .and(Antecedent::is(0, 0));
    assert_eq!(
        small().add_rule(Rule::new(long, 0, 0)),
        Err(Error::CapacityExceeded {
            what: "tokens in an antecedent",
            capacity: 4
        })
    );
}

#[test]
fn dangling_references_are_refused_when_the_rule_is_added() {
    let mut engine = small();
    let cases = [
        (Rule::new(Antecedent::is(1, 0), 0, 0), "input", 1, 1),
        (Rule::new(Antecedent::is(0, 2), 0, 0), "input term", 2, 2),
        (Rule::new(Antecedent::is(0, 0), 3, 0), "output", 3, 1),
        (Rule::new(Antecedent::is(0, 0), 0, 2), "output term", 2, 2),
    ];
    for (rule, what, index, available) in cases {
        assert_eq!(
            engine.add_rule(rule),
            Err(Error::UnknownReference {
                what,
                index,
                available
            })
        );
    }
    assert!(engine.rules().is_empty());
}

#[test]
fn a_centroid_output_needs_an_aggregation() {
    let mut engine = small();
    let centroid = OutputVariable::new(0.0, 1.0, Defuzzifier::Centroid { resolution: 100 });
    assert_eq!(
        engine.add_output(centroid),
        Err(Error::MissingAggregation { output: 1 })
    );
}

#[test]
fn wrong_slice_lengths_are_errors_not_panics() {
    let engine = small();
    let mut out = [Inference::NONE; 1];
    assert_eq!(
        engine.evaluate(&[0.5, 0.5], &mut out),
        Err(Error::WrongLength {
            what: "inputs",
            expected: 1,
            found: 2
        })
    );
    assert_eq!(
        engine.evaluate(&[0.5], &mut []),
        Err(Error::WrongLength {
            what: "outputs",
            expected: 1,
            found: 0
        })
    );
}

#[test]
fn no_rule_fired_gives_the_default_value_and_zero_activation() {
    let mut engine = small();
    engine
        .add_rule(Rule::new(Antecedent::is(0, 1), 0, 1))
        .unwrap();
    let mut out = [Inference::NONE];
    engine.evaluate(&[0.0], &mut out).unwrap();
    assert!(out[0].value.is_nan(), "default is NaN, as fuzzylite's");
    assert_eq!(out[0].activation, 0.0);
    engine.evaluate(&[f32::NAN], &mut out).unwrap();
    assert!(out[0].value.is_nan());
    assert_eq!(out[0].activation, 0.0, "a NaN degree does not fire");
    engine.evaluate(&[0.6], &mut out).unwrap();
    assert_eq!(out[0].value, 0.75);
    assert!((out[0].activation - 0.6).abs() < 1e-6);
}

proptest! {
    /// Any input, any engine shape the builder accepts: evaluation returns a
    /// value (maybe NaN, never a panic), and a finite activation.
    #[test]
    fn evaluation_is_total(x in any::<f32>(), rules in proptest::collection::vec((0u8..3, 0u8..3, 0u8..2, any::<bool>()), 0..6)) {
        let mut engine = Engine::<1, 1, 2, 8, 8>::new(Operators::default());
        let mut input = InputVariable::new(0.0, 1.0);
        input.add_term(Term::Triangle { left: 0.0, top: 0.5, right: 1.0 }).unwrap();
        input.add_term(Term::Gaussian { mean: 0.2, standard_deviation: 0.1 }).unwrap();
        engine.add_input(input).unwrap();
        let mut output = OutputVariable::new(0.0, 1.0, Defuzzifier::Centroid { resolution: 50 });
        output.aggregation = Some(fuzzy_nostd::norm::SNorm::Maximum);
        output.add_term(Term::Triangle { left: 0.0, top: 0.3, right: 0.6 }).unwrap();
        output.add_term(Term::Ramp { start: 0.4, end: 1.0 }).unwrap();
        engine.add_output(output).unwrap();
        for (a, b, term, negate) in rules {
            let mut antecedent = Antecedent::is(0, a % 2).or(Antecedent::is(0, b % 2));
            if negate { antecedent = antecedent.not(); }
            // Out-of-range terms are refused; the rest must evaluate.
            let _ = engine.add_rule(Rule::new(antecedent, 0, term));
        }
        let mut out = [Inference::NONE];
        engine.evaluate(&[x], &mut out).unwrap();
        prop_assert!(out[0].activation.is_finite());
        prop_assert!(out[0].value.is_nan() || (0.0..=1.0).contains(&out[0].value));
    }
}

/// An engine over one input on [0, 1] (`low` and `high` ramps) with one
/// Takagi-Sugeno output, in a block with the given operators.
fn sugeno(operators: Operators, lock_previous: bool) -> Engine<1, 1, 2, 4, 8, 2, 2, 8> {
    let mut engine = Engine::new(operators);
    let mut x = InputVariable::new(0.0, 1.0);
    x.add_term(Term::Ramp {
        start: 0.5,
        end: 0.0,
    })
    .unwrap();
    x.add_term(Term::Ramp {
        start: 0.5,
        end: 1.0,
    })
    .unwrap();
    engine.add_input(x).unwrap();
    let coefficients = engine.add_pool_values(&[2.0, 1.0]).unwrap();
    let mut y = OutputVariable::new(0.0, 4.0, Defuzzifier::WeightedAverage(Weighting::Automatic));
    y.lock_previous = lock_previous;
    y.add_term(Term::Constant { value: 0.5 }).unwrap();
    y.add_term(Term::Linear { coefficients }).unwrap();
    engine.add_output(y).unwrap();
    engine
}

#[test]
fn a_rule_needs_the_operators_its_block_lacks() {
    let none = Operators {
        conjunction: None,
        disjunction: None,
        implication: None,
    };
    let mut engine = sugeno(none, false);
    let both = Antecedent::is(0, 0).and(Antecedent::is(0, 1));
    assert_eq!(
        engine.add_rule(Rule::new(both, 0, 0)),
        Err(Error::MissingOperator {
            operator: "conjunction"
        })
    );
    let either = Antecedent::is(0, 0).or(Antecedent::is(0, 1));
    assert_eq!(
        engine.add_rule(Rule::new(either, 0, 0)),
        Err(Error::MissingOperator {
            operator: "disjunction"
        })
    );
    let nothing = Rule::with_conclusions(Antecedent::is(0, 0), []).unwrap();
    assert_eq!(engine.add_rule(nothing), Err(Error::MissingConclusion));
    // A weighted output needs no implication.
    assert_eq!(
        engine.add_rule(Rule::new(Antecedent::is(0, 0), 0, 0)),
        Ok(())
    );
}

#[test]
fn a_pool_term_outside_the_pool_is_refused() {
    let mut engine = Engine::<1, 1, 2, 2, 4, 1, 1, 4>::new(Operators::default());
    let mut x = InputVariable::new(0.0, 1.0);
    let points = fuzzy_nostd::term::Span { start: 2, len: 4 };
    x.add_term(Term::Discrete { points }).unwrap();
    assert_eq!(
        engine.add_input(x),
        Err(Error::UnknownReference {
            what: "value of the term pool",
            index: 6,
            available: 0
        })
    );
    assert_eq!(
        engine.add_pool_values(&[0.0; 5]),
        Err(Error::CapacityExceeded {
            what: "values in the term pool",
            capacity: 4
        })
    );
}

#[test]
fn linear_terms_read_the_inputs_and_lock_previous_holds_the_last_value() {
    let mut engine = sugeno(Operators::default(), true);
    engine
        .add_rule(Rule::new(Antecedent::is(0, 0), 0, 0))
        .unwrap();
    engine
        .add_rule(Rule::new(Antecedent::is(0, 1), 0, 1))
        .unwrap();
    let mut out = [Inference::NONE];
    engine.evaluate(&[1.0], &mut out).unwrap();
    assert_eq!(out[0].value, 3.0, "2 x + 1 at x = 1");
    // At 0.5 neither ramp fires: NaN, so the previous value holds.
    engine.evaluate(&[0.5], &mut out).unwrap();
    assert_eq!(out[0].value, 3.0);
    engine.evaluate(&[0.0], &mut out).unwrap();
    assert_eq!(out[0].value, 0.5);
}

proptest! {
    /// Every term, with any parameters (NaN and infinities included), at any
    /// point, and pool terms with any span over any pool: a number, never a
    /// panic; likewise every Tsukamoto inverse.
    #[test]
    fn every_membership_is_total(
        p in proptest::array::uniform4(any::<f32>()),
        x in any::<f32>(),
        pool in proptest::collection::vec(any::<f32>(), 0..8),
        inputs in proptest::collection::vec(any::<f32>(), 0..4),
        start in 0u16..10,
        len in 0u16..10,
    ) {
        let [a, b, c, d] = p;
        let span = fuzzy_nostd::term::Span { start, len };
        let terms = [
            Term::Triangle { left: a, top: b, right: c },
            Term::Trapezoid { bottom_left: a, top_left: b, top_right: c, bottom_right: d },
            Term::Rectangle { start: a, end: b },
            Term::Ramp { start: a, end: b },
            Term::Gaussian { mean: a, standard_deviation: b },
            Term::Bell { center: a, width: b, slope: c },
            Term::Sigmoid { inflection: a, slope: b },
            Term::Spike { center: a, width: b },
            Term::Constant { value: a },
            Term::ZShape { start: a, end: b },
            Term::SShape { start: a, end: b },
            Term::PiShape { bottom_left: a, top_left: b, top_right: c, bottom_right: d },
            Term::Cosine { center: a, width: b },
            Term::Concave { inflection: a, end: b },
            Term::SemiEllipse { start: a, end: b },
            Term::Arc { start: a, end: b },
            Term::Binary { start: a, direction: b },
            Term::GaussianProduct { mean_a: a, standard_deviation_a: b, mean_b: c, standard_deviation_b: d },
            Term::SigmoidProduct { left: a, rising: b, falling: c, right: d },
            Term::SigmoidDifference { left: a, rising: b, falling: c, right: d },
            Term::Discrete { points: span },
            Term::Linear { coefficients: span },
            Term::Function { formula: 0 },
        ];
        let context = fuzzy_nostd::term::Context {
            pool: &pool,
            inputs: &inputs,
            functions: fuzzy_nostd::term::NoFunctions,
        };
        for term in terms {
            let _ = term.membership_in(x, &context);
            let _ = term.tsukamoto(x);
        }
    }
}
