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
fn an_unknown_term_kind_is_refused_with_its_line_and_the_supported_terms() {
    let error = read_with("  term: f Polynomial 1 2 3\n");
    let FllError::Unsupported {
        line,
        construct,
        supported,
    } = &error
    else {
        panic!("{error:?}")
    };
    assert_eq!((*line, construct.as_str()), (9, "Polynomial"));
    for kind in [
        "Triangle",
        "Discrete",
        "Linear",
        "SigmoidDifference",
        "Arc",
        "Function",
    ] {
        assert!(supported.contains(kind), "{supported}");
    }
    assert!(
        error
            .to_string()
            .starts_with("line 9: `Polynomial` is not supported; supported: Arc, Bell")
    );
}

/// A `Function` term is read in f64 (the host's FLL tools) and refused in
/// f32, the robot's precision, with its line and why; a formula that does
/// not parse, or names what is not a variable, is refused with its line.
#[test]
fn a_function_term_is_refused_for_the_robot_and_checked_on_the_host() {
    let text = format!("{HEAD}  term: f Function 2 * y + 1\n");
    assert!(gaitlab_fll::read(&text).is_ok());
    let error = gaitlab_fll::read_as::<f32>(&text).unwrap_err();
    assert!(
        matches!(error, FllError::NotOnRobot { line: 9, .. }),
        "{error:?}"
    );
    assert!(
        error.to_string().starts_with(
            "line 9: term `f` (Function) cannot run on the robot (f32): a formula needs"
        ),
        "{error}"
    );
    let error = read_with("  term: f Function 2 * (x +\n");
    assert!(
        matches!(error, FllError::Syntax { line: 9, .. }),
        "{error:?}"
    );
    let error = read_with("  term: f Function 2 * z\n");
    assert_eq!(
        error.to_string(),
        "line 9: the formula `2 * z` names `z`, which is neither `x` nor a variable"
    );
    let error = read_with("  term: f Function 2 * x\n");
    assert!(
        error
            .to_string()
            .contains("names `x`, the term's own value"),
        "{error}"
    );
    let error = read_with("  term: f Function max(y, y, 1)\n");
    assert!(
        error.to_string().contains("`max` takes two arguments"),
        "{error}"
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
