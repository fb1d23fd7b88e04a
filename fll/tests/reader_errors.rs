//! The reader refuses what fuzzy-nostd does not implement, and malformed
//! FLL, naming the line and the construct.

use gaitlab_fll::FllError;

const HEAD: &str = "\
Engine: e
InputVariable: x
  range: 0.000 1.000
  term: low Ramp 1.000 0.000
OutputVariable: y
  range: 0.000 1.000
  aggregation: Maximum
  defuzzifier: Centroid
";

fn read_with(tail: &str) -> FllError {
    gaitlab_fll::read(&format!("{HEAD}{tail}")).unwrap_err()
}

#[test]
fn a_function_term_is_refused_with_its_line_and_the_supported_terms() {
    let error = read_with("  term: f Function x * 2\n");
    let FllError::Unsupported {
        line,
        construct,
        supported,
    } = &error
    else {
        panic!("{error:?}")
    };
    assert_eq!((*line, construct.as_str()), (9, "Function"));
    for kind in ["Triangle", "Discrete", "Linear", "SigmoidDifference", "Arc"] {
        assert!(supported.contains(kind), "{supported}");
    }
    assert!(
        error
            .to_string()
            .starts_with("line 9: `Function` is not supported; supported: Arc, Bell")
    );
}

#[test]
fn a_term_height_other_than_one_is_refused() {
    let error = read_with("  term: t Triangle 0.000 0.500 1.000 0.500\n");
    assert!(
        matches!(&error, FllError::Unsupported { line: 9, construct, .. } if construct == "term height 0.5"),
        "{error:?}"
    );
    // Height 1 is what fuzzy-nostd has, so it is accepted.
    let text = format!("{HEAD}  term: t Triangle 0.000 0.500 1.000 1.000\n");
    assert!(gaitlab_fll::read(&text).is_ok());
}

#[test]
fn other_activations_and_disabled_parts_are_refused() {
    let error = read_with("RuleBlock:\n  activation: Highest 2\n");
    assert!(
        matches!(&error, FllError::Unsupported { line: 10, construct, supported } if construct == "activation: Highest 2" && supported == "General"),
        "{error:?}"
    );
    let error = read_with("  enabled: false\n");
    assert!(
        matches!(&error, FllError::Unsupported { line: 9, construct, .. } if construct == "enabled: false"),
        "{error:?}"
    );
    let error = read_with("RuleBlock:\n  conjunction: LambdaNorm\n");
    assert!(
        matches!(&error, FllError::Unsupported { line: 10, construct, .. } if construct == "LambdaNorm"),
        "{error:?}"
    );
}

#[test]
fn rule_errors_name_their_line() {
    let block = "  term: t Triangle 0.000 0.500 1.000\nRuleBlock:\n  implication: Minimum\n";
    let error = read_with(&format!("{block}  rule: if z is low then y is t\n"));
    assert_eq!(error.to_string(), "line 12: `z` is not a variable");
    let error = read_with(&format!("{block}  rule: if x is lower then y is t\n"));
    assert_eq!(
        error.to_string(),
        "line 12: `lower` is neither a hedge nor a term of `x`"
    );
    // `and` in a block whose conjunction is `none`.
    let error = read_with(&format!(
        "{block}  rule: if x is low and x is low then y is t\n"
    ));
    assert_eq!(
        error.to_string(),
        "line 12: a rule needs a conjunction operator and its rule block has none"
    );
}

#[test]
fn malformed_lines_are_syntax_errors() {
    assert_eq!(
        read_with("  range 0 1\n").to_string(),
        "line 9: expected `key: value`, found `range 0 1`"
    );
    assert_eq!(
        read_with("  term: t Triangle 0.000 0.500\n").to_string(),
        "line 9: term `t`: Triangle takes 3 parameters, found 2 values"
    );
    assert!(matches!(
        read_with("  colour: red\n"),
        FllError::Syntax { line: 9, .. }
    ));
    let error = gaitlab_fll::read("Engine: e\nOutputVariable: y\n  range: 0 1\n").unwrap_err();
    assert_eq!(
        error.to_string(),
        "line 2: output variable `y` has no defuzzifier"
    );
}
