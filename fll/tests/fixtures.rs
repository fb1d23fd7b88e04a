//! gaitlab's own FLL fixtures (`fixtures/*.fll`) against the outputs
//! fuzzylite computes for them (`fixtures/*.fld`, see `fixtures/generate.py`),
//! in f64 (and, where f32 parts from them, why), and the round trip FLL ->
//! engine -> FLL -> engine.

use gaitlab_fll::compare::{self, Cause};
use gaitlab_fll::{Evaluator, FllEngine, fld};

const FIXTURES: &[(&str, &str, &str)] = &[
    (
        "hybrid",
        include_str!("fixtures/hybrid.fll"),
        include_str!("fixtures/hybrid.fld"),
    ),
    (
        "chained",
        include_str!("fixtures/chained.fll"),
        include_str!("fixtures/chained.fld"),
    ),
    (
        "tsukamoto",
        include_str!("fixtures/tsukamoto.fll"),
        include_str!("fixtures/tsukamoto.fld"),
    ),
    (
        "lock_previous",
        include_str!("fixtures/lock_previous.fll"),
        include_str!("fixtures/lock_previous.fld"),
    ),
    (
        "random0",
        include_str!("fixtures/random0.fll"),
        include_str!("fixtures/random0.fld"),
    ),
    (
        "function",
        include_str!("fixtures/function.fll"),
        include_str!("fixtures/function.fld"),
    ),
];

/// The input columns of every row of an FLD table.
fn input_rows<R: fuzzy_nostd::Real>(engine: &FllEngine<R>, table: &str) -> Vec<Vec<f64>> {
    let inputs = engine.engine.inputs().len();
    table
        .lines()
        .skip(1)
        .map(|line| {
            let row = fld::parse_row(line).expect("a row of numbers");
            row[..inputs].to_vec()
        })
        .collect()
}

/// The outputs of `engine` over `rows`, evaluated in order, as bits.
fn output_bits(engine: &FllEngine, rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    let mut evaluator = Evaluator::new(engine);
    rows.iter()
        .map(|row| {
            let outputs = evaluator.evaluate(row).expect("one value per input");
            outputs.iter().map(|x| x.to_bits()).collect()
        })
        .collect()
}

#[test]
fn every_fixture_matches_fuzzylite_on_every_row() {
    for (name, fll, table) in FIXTURES {
        let engine = gaitlab_fll::read(fll).unwrap_or_else(|e| panic!("{name}: {e}"));
        let report = fld::check(&engine, table).unwrap();
        assert!(report.rows > 100, "{name}: only {} rows", report.rows);
        assert_eq!(
            report.passed, report.rows,
            "{name}: first mismatch {:?}",
            report.first_mismatch
        );
    }
}

/// Issue 17's engine drawn at random: for `in0` from 3.56 to 3.91, f32
/// printed `nan` where fuzzylite gives 0.5660, because `t1` (a Bell) is
/// 0.99999995 in f64 and exactly 1 in f32 (so `not t1` is 0) and `t2` (a
/// Gaussian) is 4e-58, below f32's range (so `somewhat t2` is 0): no rule
/// fires. In f64 every row is fuzzylite's (the test above); in f32 exactly
/// those 26 rows part, each named for its cause: rounding to 1 in `t1`, or
/// where `t1` is 1 in f64 as well, the underflow of `t2`.
#[test]
fn the_random_engine_parts_in_f32_on_26_rows_for_known_causes() {
    let (_, fll, table) = FIXTURES[4];
    let wide = gaitlab_fll::read(fll).unwrap();
    let narrow = gaitlab_fll::read_as::<f32>(fll).unwrap();
    let rows = input_rows(&wide, table);
    assert_eq!(rows.len(), 401);
    let compared = compare::compare(&wide, &narrow, &rows).unwrap();
    let differing: Vec<(f64, &compare::Row)> = rows
        .iter()
        .zip(&compared)
        .filter(|(_, row)| row.cause.is_some())
        .map(|(inputs, row)| (inputs[0], row))
        .collect();
    assert_eq!(differing.len(), 26);
    let mut rounding = 0;
    for (x, row) in differing {
        assert!((3.56..=3.91).contains(&x), "in0 = {x}");
        assert!(
            row.narrow[0].is_nan() && !row.wide[0].is_nan(),
            "in0 = {x}: {row:?}"
        );
        match &row.cause {
            // `not t1` is 0 in f32; in f64 it fires with 5e-8.
            Some(Cause::RoundingToOne {
                proposition,
                degree,
            }) if proposition == "in0 is t1" && 1.0 - degree < 1e-6 => rounding += 1,
            // Where t1 is 1 in f64 too (at its centre), `somewhat t2` still
            // fires in f64 (its square root is 1e-31), not in f32.
            Some(Cause::Underflow {
                proposition,
                degree,
            }) if proposition == "in0 is t2" && *degree < 1e-38 => {}
            cause => panic!("in0 = {x}: {cause:?}"),
        }
    }
    assert!(rounding >= 20, "{rounding} of 26 rows for rounding to 1");
}

/// f32 is what the robot computes: a controller with a `Function` term is
/// refused for it, with the term's line and why.
#[test]
fn a_function_term_is_refused_in_f32_with_its_line() {
    let fll = FIXTURES[0].1.replace(
        "  term: poor Gaussian 0.000 1.500\n",
        "  term: poor Function 1 - x / 10\n",
    );
    assert!(gaitlab_fll::read(&fll).is_ok());
    let error = gaitlab_fll::read_as::<f32>(&fll).unwrap_err();
    let gaitlab_fll::FllError::NotOnRobot { line, .. } = &error else {
        panic!("{error}");
    };
    assert_eq!(
        fll.lines().nth(*line - 1),
        Some("  term: poor Function 1 - x / 10")
    );
    assert!(
        error.to_string().contains("cannot run on the robot (f32)"),
        "{error}"
    );
}

#[test]
fn fll_to_engine_to_fll_to_engine_gives_identical_outputs() {
    for (name, fll, table) in FIXTURES {
        let first = gaitlab_fll::read(fll).unwrap();
        let text = gaitlab_fll::write(&first).unwrap();
        let second = gaitlab_fll::read(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert_eq!(gaitlab_fll::write(&second).unwrap(), text, "{name}");
        let rows = input_rows(&first, table);
        assert_eq!(
            output_bits(&first, &rows),
            output_bits(&second, &rows),
            "{name}"
        );
    }
}

#[test]
fn written_fll_reads_in_the_same_layout_fuzzylite_writes() {
    let (_, fll, _) = FIXTURES[0];
    let text = gaitlab_fll::write(&gaitlab_fll::read(fll).unwrap()).unwrap();
    let expected_start = "\
Engine: hybrid
  description: two blocks, two kinds of output
InputVariable: service
  description: quality of service
  enabled: true
  range: 0.000 10.000
  lock-range: true
  term: poor Gaussian 0.000 1.500
";
    assert!(text.starts_with(expected_start), "{text}");
    assert!(text.contains(
        "  rule: if service is somewhat good and (food is not rancid or food is extremely delicious) then tip is average\n"
    ));
    assert!(text.contains("  rule: if service is any then tip is average with 0.100\n"));
    assert!(text.contains("  defuzzifier: WeightedAverage TakagiSugeno\n"));
    assert!(text.contains("  defuzzifier: Centroid 300\n"));
    assert!(text.contains("  implication: none\n"));
}
