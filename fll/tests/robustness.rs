//! The reader and the engine it builds never panic: on every truncation of
//! the fixtures, on words swapped for others, and on any input values.

use proptest::prelude::*;

const FIXTURES: &[&str] = &[
    include_str!("fixtures/hybrid.fll"),
    include_str!("fixtures/chained.fll"),
    include_str!("fixtures/tsukamoto.fll"),
    include_str!("fixtures/lock_previous.fll"),
    include_str!("fixtures/random0.fll"),
    include_str!("fixtures/function.fll"),
];

/// Reads `text` in f64 and in f32; if it builds an engine, evaluates it on
/// `inputs` (padded or cut to the engine's input count) and writes it back.
fn exercise(text: &str, inputs: &[f32]) {
    exercise_as::<f64>(text, inputs);
    exercise_as::<f32>(text, inputs);
}

fn exercise_as<R: fuzzy_nostd::Real>(text: &str, inputs: &[f32]) {
    if let Ok(engine) = gaitlab_fll::read_as::<R>(text) {
        let count = engine.engine.inputs().len();
        let row: Vec<R> = inputs
            .iter()
            .map(|&x| R::from_f64(f64::from(x)))
            .cycle()
            .take(count)
            .collect();
        let mut evaluator = gaitlab_fll::Evaluator::new(&engine);
        if count == 0 || !row.is_empty() {
            let _ = evaluator.evaluate(&row);
        }
        let _ = gaitlab_fll::write(&engine);
    }
}

#[test]
fn every_truncation_of_every_fixture_is_read_or_refused() {
    for fixture in FIXTURES {
        let lines: Vec<&str> = fixture.lines().collect();
        for end in 0..=lines.len() {
            exercise(&lines[..end].join("\n"), &[0.5, 2.0]);
        }
    }
}

proptest! {
    /// One word of a fixture replaced by another word, a number or junk.
    #[test]
    fn a_changed_word_is_read_or_refused(
        fixture in 0..FIXTURES.len(),
        position in any::<prop::sample::Index>(),
        replacement in prop_oneof![
            Just("and".to_owned()), Just("or".to_owned()), Just("is".to_owned()),
            Just("with".to_owned()), Just("(".to_owned()), Just(")".to_owned()),
            Just("nan".to_owned()), Just("-inf".to_owned()), Just("Function".to_owned()),
            Just("Discrete".to_owned()), Just("Linear".to_owned()), Just("any".to_owned()),
            Just(":".to_owned()), Just("#".to_owned()), "[a-z]{1,6}", "-?[0-9]{1,4}\\.[0-9]{0,3}",
        ],
        inputs in proptest::collection::vec(any::<f32>(), 1..4),
    ) {
        let text = FIXTURES[fixture];
        let words: Vec<&str> = text.split(' ').collect();
        let at = position.index(words.len());
        let mut changed: Vec<&str> = words.clone();
        changed[at] = &replacement;
        exercise(&changed.join(" "), &inputs);
    }

    /// Any text at all.
    #[test]
    fn any_text_is_read_or_refused(text in "(\\PC{0,40}\n){0,12}") {
        exercise(&text, &[0.25]);
    }
}
