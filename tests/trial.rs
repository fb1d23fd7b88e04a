//! `gaitlab trial` end to end: the printed result, JSON, traces, bad input.

use std::process::{Command, Output};

fn gaitlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab-under-test"))
        .args(args)
        .output()
        .expect("the gaitlab binary runs")
}

fn stdout(output: &Output) -> String {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout.clone()).unwrap()
}

#[test]
fn equal_trials_print_equal_json_with_the_documented_fields() {
    let first = stdout(&gaitlab(&["trial", "walk", "--json", "--seed", "4"]));
    let second = stdout(&gaitlab(&["trial", "walk", "--json", "--seed", "4"]));
    assert_eq!(first, second);
    let value: serde_json::Value = serde_json::from_str(&first).unwrap();
    for key in ["fitness", "fell", "x_mm", "y_mm"] {
        assert!(value.get(key).is_some(), "missing `{key}` in {first}");
    }
    assert_eq!(value["fell"], false);
    let fitness = value["fitness"].as_f64().unwrap();
    let (x, y) = (
        value["x_mm"].as_f64().unwrap(),
        value["y_mm"].as_f64().unwrap(),
    );
    assert!((fitness - (x - y.abs())).abs() < 1e-9);
}

#[test]
fn a_trace_has_one_row_per_control_tick() {
    let dir = std::env::temp_dir().join(format!("gaitlab-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("kick.csv");
    let text = stdout(&gaitlab(&[
        "trial",
        "kick",
        "--trace",
        path.to_str().unwrap(),
    ]));
    assert!(
        text.starts_with("kick on nominal (seed 0): fitness"),
        "{text}"
    );
    let csv = std::fs::read_to_string(&path).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("time_s,waist_roll,waist_pitch,"),
        "{header}"
    );
    assert!(
        header.contains(",pelvis_qw,accel_x,accel_y,measured_waist_roll,"),
        "{header}"
    );
    assert!(header.ends_with(",ball_x,ball_y,ball_z"), "{header}");
    let columns = header.split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|row| row.split(',').count() == columns));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_gets_one_clear_error_line() {
    let output = gaitlab(&["trial", "walk", "--profile", "moon"]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.starts_with("error: no reality profile called `moon`"),
        "{stderr}"
    );
    assert!(!stderr.contains("backtrace"), "{stderr}");

    let output = gaitlab(&["trial", "walk", "--params", "no/such/file.toml"]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("no/such/file.toml"));
}
