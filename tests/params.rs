//! `gaitlab params`, run as a built binary.

use std::path::Path;
use std::process::{Command, Output};

use fuzzy_nostd::Behaviour;
use gaitlab_host::param_file::ParamFile;

fn gaitlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab-under-test"))
        .args(args)
        .output()
        .expect("the gaitlab binary runs")
}

fn stdout_of(args: &[&str]) -> String {
    let output = gaitlab(args);
    assert!(
        output.status.success(),
        "gaitlab {args:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout).expect("UTF-8 output")
}

#[test]
fn params_walk_lists_every_schema_parameter() {
    let text = stdout_of(&["params", "walk"]);
    let schema = Behaviour::Walk.schema();
    let first = text.lines().next().unwrap();
    assert!(first.contains("walk"), "{first}");
    assert!(
        first.contains(&format!("{:#018x}", schema.hash())),
        "{first}"
    );
    for spec in schema.params {
        let row = text
            .lines()
            .find(|line| line.split_whitespace().next() == Some(spec.name))
            .unwrap_or_else(|| panic!("no row for {}:\n{text}", spec.name));
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells[1], spec.unit, "{row}");
        assert_eq!(cells[2].parse::<f32>().unwrap(), spec.min, "{row}");
        assert_eq!(cells[3].parse::<f32>().unwrap(), spec.max, "{row}");
        assert_eq!(cells[4].parse::<f32>().unwrap(), spec.default, "{row}");
        assert_eq!(cells[5].parse::<f32>().unwrap(), spec.step, "{row}");
        assert!(row.ends_with(spec.doc.trim()), "{row}");
    }
    // `--format table` is the default.
    assert_eq!(stdout_of(&["params", "walk", "--format", "table"]), text);
}

#[test]
fn params_kick_toml_parses_back_into_the_defaults() {
    let text = stdout_of(&["params", "kick", "--format", "toml"]);
    let read = ParamFile::parse_as(Behaviour::Kick, &text, "stdout").unwrap();
    assert_eq!(read, ParamFile::defaults(Behaviour::Kick));
    assert_eq!(text, ParamFile::defaults(Behaviour::Kick).to_toml());
}

#[test]
fn params_output_writes_the_parameter_file() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("gaitlab_params_output");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("walk.toml");
    let path_arg = path.to_str().unwrap();

    // `--output` alone writes the TOML file, not the table.
    let output = gaitlab(&["params", "walk", "--output", path_arg]);
    assert!(output.status.success(), "{output:?}");
    assert!(output.stdout.is_empty());
    assert_eq!(
        ParamFile::read_as(Behaviour::Walk, &path).unwrap(),
        ParamFile::defaults(Behaviour::Walk)
    );

    let output = gaitlab(&["params", "kick", "--format", "toml", "-o", path_arg]);
    assert!(output.status.success(), "{output:?}");
    assert_eq!(
        ParamFile::read(&path).unwrap(),
        ParamFile::defaults(Behaviour::Kick)
    );
}

#[test]
fn bad_behaviour_fails_with_the_possible_values() {
    let output = gaitlab(&["params", "run"]);
    assert!(!output.status.success());
    assert!(output.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&output.stderr);
    for needle in ["run", "walk", "kick"] {
        assert!(stderr.contains(needle), "{stderr}");
    }
}

#[test]
fn unwritable_output_fails_with_the_path() {
    let output = gaitlab(&[
        "params",
        "walk",
        "--output",
        "/nonexistent-gaitlab-dir/walk.toml",
    ]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("/nonexistent-gaitlab-dir/walk.toml"),
        "{stderr}"
    );
}
