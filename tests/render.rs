//! `gaitlab trial --render/--filmstrip` and `gaitlab render` end to end: the
//! files, byte-identical re-renders, `--compare`, and refused traces.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gaitlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab-under-test"))
        .args(args)
        .output()
        .expect("the gaitlab binary runs")
}

fn succeeds(output: &Output) {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitlab-render-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The first `ticks` ticks of a kicking trial's trace, as CSV.
fn short_trace(dir: &Path, ticks: usize) -> (PathBuf, String) {
    let full = dir.join("full.csv");
    succeeds(&gaitlab(&["trial", "kick", "--trace", path(&full)]));
    let text = std::fs::read_to_string(&full).unwrap();
    let short: Vec<&str> = text.lines().take(ticks + 1).collect();
    let file = dir.join("short.csv");
    std::fs::write(&file, short.join("\n") + "\n").unwrap();
    (file, text)
}

#[test]
fn a_trial_writes_its_animation_and_filmstrip() {
    let dir = scratch("trial");
    let (gif, png) = (dir.join("kick.gif"), dir.join("kick.png"));
    let output = gaitlab(&[
        "trial",
        "kick",
        "--render",
        path(&gif),
        "--filmstrip",
        path(&png),
    ]);
    succeeds(&output);
    assert!(String::from_utf8_lossy(&output.stdout).starts_with("kick on nominal"));
    assert_eq!(&std::fs::read(&gif).unwrap()[..6], b"GIF89a");
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_trace_renders_to_the_same_bytes_twice_and_compares_with_another() {
    let dir = scratch("twice");
    let (trace, _) = short_trace(&dir, 60);
    let (a, b) = (dir.join("a.gif"), dir.join("b.gif"));
    succeeds(&gaitlab(&["render", path(&trace), "--out", path(&a)]));
    succeeds(&gaitlab(&["render", path(&trace), "--out", path(&b)]));
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());

    // Without --out, the GIF goes next to the trace.
    succeeds(&gaitlab(&["render", path(&trace)]));
    assert!(trace.with_extension("gif").exists());

    let strip = dir.join("compare.png");
    succeeds(&gaitlab(&[
        "render",
        path(&trace),
        "--compare",
        path(&trace),
        "--filmstrip",
        path(&strip),
    ]));
    assert!(strip.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

fn refused(trace: &Path) -> String {
    let output = gaitlab(&["render", path(trace)]);
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(stderr.starts_with("error: trace "), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr
}

#[test]
fn traces_with_missing_columns_or_of_another_robot_are_refused_by_name() {
    let dir = scratch("bad");
    let (_, text) = short_trace(&dir, 5);
    let (header, body) = text.split_once('\n').unwrap();

    let without: Vec<&str> = header.split(',').filter(|c| *c != "pelvis_qw").collect();
    let body_without: Vec<String> = body
        .lines()
        .take(5)
        .map(|line| {
            let index = header.split(',').position(|c| c == "pelvis_qw").unwrap();
            let mut fields: Vec<&str> = line.split(',').collect();
            fields.remove(index);
            fields.join(",")
        })
        .collect();
    let missing = dir.join("missing.csv");
    std::fs::write(
        &missing,
        format!("{}\n{}\n", without.join(","), body_without.join("\n")),
    )
    .unwrap();
    let error = refused(&missing);
    assert!(error.contains("missing the column(s) pelvis_qw"), "{error}");

    let other = dir.join("other-robot.csv");
    std::fs::write(&other, text.replace("right_knee_pitch", "right_knee")).unwrap();
    let error = refused(&other);
    assert!(
        error.contains("right_knee_pitch, measured_right_knee_pitch"),
        "{error}"
    );
    assert!(error.contains("right_knee, measured_right_knee"), "{error}");

    let output = gaitlab(&["render", "no/such/trace.csv"]);
    assert!(!output.status.success());
    assert!(
        String::from_utf8_lossy(&output.stderr).starts_with("error: cannot read no/such/trace.csv")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
