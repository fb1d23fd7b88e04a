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
