//! gaitlab's own FLL fixtures (`fixtures/*.fll`) against the outputs
//! fuzzylite computes for them (`fixtures/*.fld`, see `fixtures/generate.py`),
//! and the round trip FLL -> engine -> FLL -> engine.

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
];

/// The input columns of every row of an FLD table.
fn input_rows(engine: &FllEngine, table: &str) -> Vec<Vec<f32>> {
    let inputs = engine.engine.inputs().len();
    table
        .lines()
        .skip(1)
        .map(|line| {
            let row = fld::parse_row(line).expect("a row of numbers");
            row[..inputs].iter().map(|&x| x as f32).collect()
        })
        .collect()
}

/// The outputs of `engine` over `rows`, evaluated in order, as bits.
fn output_bits(engine: &FllEngine, rows: &[Vec<f32>]) -> Vec<Vec<u32>> {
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
