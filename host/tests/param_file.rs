//! The parameter-file format: round trips (bit-exact), every kind of bad
//! input, files on disk, and golden copies of the default files.

use std::path::{Path, PathBuf};

use fuzzy_nostd::{Behaviour, ParamSpec};
use gaitlab_host::HostError;
use gaitlab_host::param_file::ParamFile;
use proptest::prelude::*;

/// The default file of `behaviour` with the line starting with `key =`
/// replaced by `replacement` (or removed when it is `None`), and the 1-based
/// number of that line.
fn edit(behaviour: Behaviour, key: &str, replacement: Option<&str>) -> (String, usize) {
    let text = ParamFile::defaults(behaviour).to_toml();
    let prefix = format!("{key} =");
    let mut line_number = None;
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        if line.starts_with(&prefix) {
            line_number = Some(i + 1);
            if let Some(replacement) = replacement {
                out.push_str(replacement);
                out.push('\n');
            }
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    (out, line_number.expect("the key is in the default file"))
}

/// Parses `text` as `bad.toml`, expecting an error, and checks that the
/// message contains each of `needles`.
fn parse_error(text: &str, needles: &[&str]) -> HostError {
    let error = ParamFile::parse(text, "bad.toml").expect_err("the file must be refused");
    let message = error.to_string();
    for needle in needles {
        assert!(
            message.contains(needle),
            "message {message:?} lacks {needle:?}"
        );
    }
    error
}

fn spec(behaviour: Behaviour, name: &str) -> &'static ParamSpec {
    behaviour.schema().find(name).expect("a schema parameter").1
}

fn assert_bits_equal(a: &[f32], b: &[f32]) {
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a), bits(b));
}

// ---- round trips -------------------------------------------------------

#[test]
fn defaults_round_trip_bit_exactly() {
    for behaviour in Behaviour::ALL {
        let defaults = ParamFile::defaults(behaviour);
        let read = ParamFile::parse(&defaults.to_toml(), "defaults.toml").unwrap();
        assert_eq!(read.behaviour(), behaviour);
        assert_bits_equal(read.values(), defaults.values());
        let specs = behaviour.schema().params;
        let expected: Vec<f32> = specs.iter().map(|p| p.default).collect();
        assert_bits_equal(defaults.values(), &expected);
    }
}

#[test]
fn default_file_has_header_behaviour_and_one_commented_key_per_parameter() {
    let text = ParamFile::defaults(Behaviour::Walk).to_toml();
    let schema = Behaviour::Walk.schema();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        format!(
            "# gaitlab parameter set: walk controller, schema 0x{:016x}",
            schema.hash()
        )
    );
    assert_eq!(
        lines.next().unwrap(),
        "# Each value must stay inside its bounds; `gaitlab params walk` lists them."
    );
    assert_eq!(lines.next().unwrap(), "behaviour = \"walk\"");
    let amplitude = schema.find("amplitude").unwrap().1;
    assert!(text.contains(&format!(
        "\n# Amplitude A of the torso oscillator [rad] in [0.02, 0.35], step 0.01\namplitude = {}\n",
        amplitude.default
    )));
    // Keys in schema order, each right after its comment.
    let keys: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty() && !l.starts_with("behaviour"))
        .map(|l| l.split(" = ").next().unwrap())
        .collect();
    let names: Vec<&str> = schema.params.iter().map(|p| p.name).collect();
    assert_eq!(keys, names);
    for spec in schema.params {
        let comment = format!(
            "# {} [{}] in [{}, {}], step {}\n{} = ",
            spec.doc.trim(),
            spec.unit,
            spec.min,
            spec.max,
            spec.step,
            spec.name
        );
        assert!(text.contains(&comment), "missing {comment:?}");
    }
}

#[test]
fn key_order_and_comments_do_not_matter_and_integers_are_numbers() {
    let text = "gain = 8\n# a comment\nbehaviour = \"walk\"\n";
    let mut full = String::from(text);
    for spec in Behaviour::Walk.schema().params {
        if spec.name != "gain" {
            full.push_str(&format!("{} = {:?}\n", spec.name, spec.max));
        }
    }
    let read = ParamFile::parse(&full, "reordered.toml").unwrap();
    assert_eq!(read.get("gain"), Some(8.0));
    assert_eq!(read.get("amplitude"), Some(0.35));
    assert_eq!(read.get("no_such"), None);
}

#[test]
fn bounds_are_inclusive() {
    let amplitude = spec(Behaviour::Walk, "amplitude");
    for value in [amplitude.min, amplitude.max] {
        let (text, _) = edit(
            Behaviour::Walk,
            "amplitude",
            Some(&format!("amplitude = {value}")),
        );
        let read = ParamFile::parse(&text, "edge.toml").unwrap();
        assert_eq!(read.get("amplitude"), Some(value));
    }
}

/// Values drawn uniformly from the bounds, the bounds themselves, their
/// neighbours, and values a few ulps from a uniform draw.
fn in_bounds(spec: &'static ParamSpec) -> BoxedStrategy<f32> {
    let (min, max) = (spec.min, spec.max);
    let nudged = (min..=max, -64i32..=64).prop_map(move |(x, ulps)| {
        let y = f32::from_bits(x.to_bits().wrapping_add_signed(ulps));
        if y.is_finite() && (min..=max).contains(&y) {
            y
        } else {
            x
        }
    });
    prop_oneof![
        4 => min..=max,
        4 => nudged,
        1 => Just(min),
        1 => Just(max),
        1 => Just(min.next_up()),
        1 => Just(max.next_down()),
    ]
    .boxed()
}

fn any_param_file() -> impl Strategy<Value = ParamFile> {
    prop_oneof![Just(Behaviour::Walk), Just(Behaviour::Kick)].prop_flat_map(|behaviour| {
        let values: Vec<BoxedStrategy<f32>> =
            behaviour.schema().params.iter().map(in_bounds).collect();
        values.prop_map(move |values| ParamFile::new(behaviour, values).unwrap())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_in_bounds_sets_round_trip_bit_exactly(file in any_param_file()) {
        let read = ParamFile::parse_as(file.behaviour(), &file.to_toml(), "random.toml").unwrap();
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(read.values()), bits(file.values()));
    }
}

// ---- bad input ---------------------------------------------------------

#[test]
fn toml_syntax_error_names_file_and_line() {
    let (text, line) = edit(Behaviour::Walk, "gain", Some("gain = = 6"));
    let error = parse_error(&text, &["bad.toml", &format!(":{line}:"), "invalid TOML"]);
    assert!(
        matches!(error, HostError::TomlSyntax { line: Some(l), .. } if l == line),
        "{error:?}"
    );
}

#[test]
fn duplicate_key_is_a_syntax_error() {
    let text = format!(
        "{}gain = 7.0\n",
        ParamFile::defaults(Behaviour::Walk).to_toml()
    );
    let error = parse_error(&text, &["bad.toml", "duplicate key"]);
    assert!(matches!(error, HostError::TomlSyntax { .. }), "{error:?}");
}

#[test]
fn missing_behaviour() {
    let (text, _) = edit(Behaviour::Walk, "behaviour", None);
    let error = parse_error(&text, &["bad.toml", "behaviour", "walk, kick"]);
    assert!(
        matches!(error, HostError::MissingBehaviour { .. }),
        "{error:?}"
    );
}

#[test]
fn unknown_behaviour() {
    let (text, line) = edit(Behaviour::Walk, "behaviour", Some("behaviour = \"run\""));
    let error = parse_error(
        &text,
        &["bad.toml", &format!(":{line}:"), "\"run\"", "walk, kick"],
    );
    assert!(
        matches!(error, HostError::UnknownBehaviour { .. }),
        "{error:?}"
    );

    let (text, _) = edit(Behaviour::Walk, "behaviour", Some("behaviour = 3"));
    let error = parse_error(&text, &["bad.toml", "an integer", "walk, kick"]);
    assert!(
        matches!(error, HostError::UnknownBehaviour { .. }),
        "{error:?}"
    );
}

#[test]
fn unknown_parameter_suggests_the_nearest_name() {
    let (text, line) = edit(Behaviour::Walk, "amplitude", Some("amplitud = 0.1"));
    let error = parse_error(
        &text,
        &[
            "bad.toml",
            &format!(":{line}:"),
            "`amplitud`",
            "did you mean `amplitude`",
        ],
    );
    assert!(
        matches!(
            error,
            HostError::UnknownParameter {
                suggestion: Some("amplitude"),
                ..
            }
        ),
        "{error:?}"
    );
}

#[test]
fn unknown_parameter_far_from_every_name_lists_them() {
    let text = format!(
        "{}wobble_factor = 1.0\n",
        ParamFile::defaults(Behaviour::Walk).to_toml()
    );
    let line = text.lines().count();
    let names: Vec<&str> = Behaviour::Walk
        .schema()
        .params
        .iter()
        .map(|p| p.name)
        .collect();
    let error = parse_error(
        &text,
        &[
            "bad.toml",
            &format!(":{line}:"),
            "`wobble_factor`",
            &names.join(", "),
        ],
    );
    assert!(
        matches!(
            error,
            HostError::UnknownParameter {
                suggestion: None,
                ..
            }
        ),
        "{error:?}"
    );
}

#[test]
fn missing_parameter_names_it_and_its_range() {
    let (text, _) = edit(Behaviour::Walk, "gain", None);
    let error = parse_error(&text, &["bad.toml", "`gain`", "[0.5, 40]"]);
    assert!(
        matches!(error, HostError::MissingParameter { name: "gain", .. }),
        "{error:?}"
    );
}

#[test]
fn not_a_number_names_the_type_found() {
    for (value, found) in [
        ("\"fast\"", "a string"),
        ("true", "a boolean"),
        ("[1.0]", "an array"),
        ("{ x = 1.0 }", "a table"),
        ("1979-05-27", "a datetime"),
    ] {
        let (text, line) = edit(Behaviour::Walk, "gain", Some(&format!("gain = {value}")));
        let error = parse_error(
            &text,
            &[
                "bad.toml",
                &format!(":{line}:"),
                "`gain`",
                found,
                "[0.5, 40]",
            ],
        );
        assert!(
            matches!(error, HostError::NotANumber { name: "gain", .. }),
            "{error:?}"
        );
    }
}

#[test]
fn not_finite_is_refused() {
    for value in ["nan", "inf", "-inf", "+nan"] {
        let (text, line) = edit(Behaviour::Walk, "gain", Some(&format!("gain = {value}")));
        let error = parse_error(
            &text,
            &[
                "bad.toml",
                &format!(":{line}:"),
                "`gain`",
                value,
                "[0.5, 40]",
            ],
        );
        assert!(
            matches!(error, HostError::NotFinite { name: "gain", .. }),
            "{error:?}"
        );
    }
}

#[test]
fn out_of_bounds_is_refused_not_clamped() {
    for (written, read) in [
        ("0.36", 0.36),
        ("0.01", 0.01),
        ("-1", -1.0),
        ("1e300", 1e300),
        ("0x10", 16.0),
    ] {
        let (text, line) = edit(
            Behaviour::Walk,
            "amplitude",
            Some(&format!("amplitude = {written}")),
        );
        let error = parse_error(
            &text,
            &[
                "bad.toml",
                &format!(":{line}:"),
                &format!("`amplitude` = {written} is out of bounds"),
                "[0.02, 0.35]",
            ],
        );
        assert!(
            matches!(
                error,
                HostError::OutOfBounds {
                    name: "amplitude",
                    value,
                    ..
                } if value == read
            ),
            "{written}: {error:?}"
        );
    }
}

#[test]
fn kick_file_read_as_walk_fails_clearly() {
    let kick = ParamFile::defaults(Behaviour::Kick).to_toml();
    let error = ParamFile::parse_as(Behaviour::Walk, &kick, "kick.toml").unwrap_err();
    assert!(
        matches!(
            error,
            HostError::WrongBehaviour {
                expected: Behaviour::Walk,
                found: Behaviour::Kick,
                line: 3,
                ..
            }
        ),
        "{error:?}"
    );
    assert_eq!(
        error.to_string(),
        "kick.toml:3: this is a kick parameter file, but walk parameters are needed here"
    );
    // Without an expected behaviour it is simply a kick file.
    assert_eq!(
        ParamFile::parse(&kick, "kick.toml").unwrap().behaviour(),
        Behaviour::Kick
    );
}

#[test]
fn kick_parameters_under_a_walk_behaviour_are_unknown() {
    let kick = ParamFile::defaults(Behaviour::Kick)
        .to_toml()
        .replace("behaviour = \"kick\"", "behaviour = \"walk\"");
    let error = parse_error(&kick, &["bad.toml", "unknown walk parameter"]);
    assert!(
        matches!(error, HostError::UnknownParameter { .. }),
        "{error:?}"
    );
}

#[test]
fn new_validates() {
    let schema = Behaviour::Walk.schema();
    let mut values = ParamFile::defaults(Behaviour::Walk).into_values();
    assert!(ParamFile::new(Behaviour::Walk, values.clone()).is_ok());
    assert!(matches!(
        ParamFile::new(Behaviour::Kick, values.clone()),
        Err(HostError::InvalidParameters {
            behaviour: Behaviour::Kick,
            source: fuzzy_nostd::Error::WrongParameterCount { .. }
        })
    ));
    values[0] = schema.params[0].max * 2.0;
    let error = ParamFile::new(Behaviour::Walk, values.clone()).unwrap_err();
    assert!(matches!(
        error,
        HostError::InvalidParameters {
            source: fuzzy_nostd::Error::ParameterOutOfBounds {
                name: "amplitude",
                ..
            },
            ..
        }
    ));
    let source = std::error::Error::source(&error).expect("a source");
    assert!(source.to_string().contains("amplitude"));
    values[0] = f32::NAN;
    assert!(ParamFile::new(Behaviour::Walk, values).is_err());
}

// ---- files -------------------------------------------------------------

/// A fresh, empty directory for one test.
fn scratch_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn write_then_read_round_trips_and_leaves_no_temporary_file() {
    let dir = scratch_dir("param_file_write_read");
    let path = dir.join("best.toml");
    let kick = ParamFile::defaults(Behaviour::Kick);
    kick.write(&path).unwrap();
    assert_eq!(ParamFile::read(&path).unwrap(), kick);
    // Overwriting is allowed.
    let walk = ParamFile::defaults(Behaviour::Walk);
    walk.write(&path).unwrap();
    assert_eq!(ParamFile::read_as(Behaviour::Walk, &path).unwrap(), walk);
    let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(entries.len(), 1, "{entries:?}");
}

#[test]
fn read_errors_name_the_path() {
    let dir = scratch_dir("param_file_read_errors");
    let missing = dir.join("missing.toml");
    let error = ParamFile::read(&missing).unwrap_err();
    assert!(matches!(error, HostError::Io { .. }), "{error:?}");
    assert!(error.to_string().contains("missing.toml"));
    assert!(std::error::Error::source(&error).is_some());

    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "behaviour = \"walk\"\namplitude = 9\n").unwrap();
    let message = ParamFile::read(&bad).unwrap_err().to_string();
    assert!(message.contains(&bad.display().to_string()), "{message}");
    assert!(message.contains(":2:"), "{message}");
}

#[test]
fn write_into_a_missing_directory_fails_with_the_path() {
    let dir = scratch_dir("param_file_write_errors");
    let path = dir.join("no_such_dir").join("best.toml");
    let error = ParamFile::defaults(Behaviour::Walk)
        .write(&path)
        .unwrap_err();
    assert!(matches!(error, HostError::Io { .. }), "{error:?}");
    assert!(error.to_string().contains("best.toml"));
}

// ---- golden files ------------------------------------------------------

/// The default parameter files are pinned in `tests/golden/`: a change to the
/// file format, or to a schema in `fuzzy-nostd` (which changes the hash in
/// the header), shows up here. Rewrite them with `cargo xtask golden --bless`.
#[test]
fn golden_default_parameter_files() {
    let bless = std::env::var("GAITLAB_BLESS").is_ok_and(|v| v == "1");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    for behaviour in Behaviour::ALL {
        let path = dir.join(format!("{}.toml", behaviour.name()));
        let text = ParamFile::defaults(behaviour).to_toml();
        if bless {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &text).unwrap();
        } else {
            let golden = std::fs::read_to_string(&path).unwrap_or_else(|e| {
                panic!("{}: {e} (run `cargo xtask golden --bless`)", path.display())
            });
            assert_eq!(
                text,
                golden,
                "{} is stale: check the change, then `cargo xtask golden --bless`",
                path.display()
            );
        }
    }
}
