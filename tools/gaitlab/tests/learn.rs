//! `gaitlab learn` end to end, each run its own process as a user runs it,
//! on a tiny configuration (population 4, h = 1, 2 real evaluations of 2:
//! 12 simulated and 4 real trials on the `heavy-battery` reality profile,
//! then `best.toml` on 2 fresh real trials):
//! the run folder and its files, the same seed giving the same run, resume
//! after `kill -9` reaching the uninterrupted result without running a real
//! trial twice, and the refusals (bad configuration keys, a non-empty
//! `--out`, a resume with other options).

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use fuzzy_nostd::Behaviour;
use gaitlab_host::ParamFile;
use gaitlab_host::run::RunConfig;
use support::{GAITLAB, fails, ok, scratch};

/// A tiny run: 2 rounds of 2 real trials, the second one a repeat (so that
/// resuming replays a repeat and the noise estimate too).
const TINY: &str =
    "population = 4\nh = 1\nrounds = 2\nreal_count = 2\nremeasure = 2\nrepeat_share = 0.5\n";

fn write(path: &Path, text: &str) -> PathBuf {
    std::fs::write(path, text).unwrap();
    path.to_owned()
}

/// The journal's lines without their wall-clock time (`unix_ms`).
fn journal(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap()
        .lines()
        .map(|line| {
            let mut value: serde_json::Value = serde_json::from_str(line).unwrap();
            value.as_object_mut().unwrap().remove("unix_ms");
            value
        })
        .collect()
}

fn real_lines(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter(|l| l.starts_with("{\"role\":\"real\""))
        .count()
}

#[test]
fn a_run_writes_its_folder_and_the_same_seed_gives_the_same_run() {
    let root = scratch("same");
    let config = write(&root.join("tiny.toml"), TINY);
    let (a, b) = (root.join("a"), root.join("b"));
    let run = |dir: &Path| {
        let start = Instant::now();
        let out = ok(&[
            "learn".as_ref(),
            "walk".as_ref(),
            "--config".as_ref(),
            config.as_os_str(),
            "--seed".as_ref(),
            "3".as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
        ]);
        eprintln!("tiny run: {:.1} s", start.elapsed().as_secs_f64());
        out
    };
    let out = run(&a);
    assert!(out.contains("best corrected fitness F_C"), "{out}");
    assert!(
        out.contains("upload: gaitlab robot --port PORT upload --slot 0"),
        "{out}"
    );
    for file in [
        "config.toml",
        "journal.jsonl",
        "best.toml",
        "best-real.toml",
        "summary.md",
        "curve.png",
        "curve.svg",
        "curve.csv",
        "real.csv",
        "best-filmstrip.png",
    ] {
        let len = std::fs::metadata(a.join(file)).map_or(0, |m| m.len());
        assert!(len > 50, "{file}: {len} bytes");
    }
    ParamFile::read_as(Behaviour::Walk, &a.join("best.toml")).unwrap();
    ParamFile::read_as(Behaviour::Walk, &a.join("best-real.toml")).unwrap();
    let effective = RunConfig::read(&a.join("config.toml")).unwrap();
    assert_eq!((effective.population, effective.seed), (4, 3));
    assert_eq!(effective.real, "reality:heavy-battery");
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    assert!(summary.contains("best real fitness F_R"), "{summary}");
    assert!(
        summary.contains(&format!(
            "gaitlab robot --port PORT upload --slot 0 {}/best.toml",
            a.display()
        )),
        "{summary}"
    );
    // The report shows its figures; the curve's text is text in its SVG
    // (the font is built in: no system font is looked up).
    for embedded in ["![learning curve](curve.png)", "(best-filmstrip.png)"] {
        assert!(summary.contains(embedded), "{summary}");
    }
    assert!(
        summary.contains("learning simulation `nominal`")
            && summary.contains("reality profile `heavy-battery`"),
        "{summary}"
    );
    let svg = std::fs::read_to_string(a.join("curve.svg")).unwrap();
    for text in [
        "gaitlab learn walk: learning curve (seed 3",
        "4 real trials",
        "fitness [mm]",
        "best F_C per iteration",
        "best F_R so far",
    ] {
        assert!(svg.contains(text), "curve.svg lacks {text}");
    }
    let lines = journal(&a);
    assert_eq!(lines.len(), 12 + 4 + 2, "every evaluation is journaled");
    // After the learning, best.toml on 2 fresh real trials (their own seeds),
    // reported apart from the 4 of the learning budget.
    let best = ParamFile::read_as(Behaviour::Walk, &a.join("best.toml")).unwrap();
    let fresh = &lines[16..];
    assert!(
        fresh
            .iter()
            .all(|l| l["role"] == "real" && l["x"] == fresh[0]["x"])
    );
    assert_ne!(fresh[0]["seed"], fresh[1]["seed"]);
    let x: Vec<f64> = serde_json::from_value(fresh[0]["x"].clone()).unwrap();
    let again = gaitlab_host::run::param_file(Behaviour::Walk, &x).unwrap();
    assert_eq!(again, best, "the re-measured gait is best.toml");
    assert!(out.contains("best.toml re-measured: "), "{out}");
    assert!(
        summary.contains("re-measured** after the run, apart from the 4 real trials")
            && summary.contains("over 2 fresh real trials"),
        "{summary}"
    );

    run(&b);
    assert_eq!(
        std::fs::read(a.join("best.toml")).unwrap(),
        std::fs::read(b.join("best.toml")).unwrap()
    );
    assert_eq!(
        lines,
        journal(&b),
        "the same journal, wall-clock times aside"
    );
    for same in ["curve.png", "curve.svg", "best-filmstrip.png", "summary.md"] {
        let read = |dir: &Path| {
            let text = std::fs::read(dir.join(same)).unwrap();
            // The summary names its folder.
            String::from_utf8_lossy(&text).replace(&dir.display().to_string(), "DIR")
        };
        assert!(read(&a) == read(&b), "{same} differs between the two runs");
    }

    // A finished run is not run again, and nothing in it changes.
    let before = std::fs::read(a.join("journal.jsonl")).unwrap();
    let out = ok(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--resume".as_ref(),
        a.as_os_str(),
    ]);
    assert!(out.contains("is finished"), "{out}");
    assert_eq!(std::fs::read(a.join("journal.jsonl")).unwrap(), before);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_result() {
    let root = scratch("resume");
    let config = write(&root.join("tiny.toml"), TINY);
    let (whole, killed) = (root.join("whole"), root.join("killed"));
    let args = |dir: &Path| -> Vec<std::ffi::OsString> {
        vec![
            "learn".into(),
            "walk".into(),
            "--config".into(),
            config.clone().into(),
            "--out".into(),
            dir.into(),
        ]
    };
    ok(&args(&whole));

    // Killed (SIGKILL: no cleanup) as soon as the first real results are
    // on disk, with the second real evaluation still to come.
    let mut child = Command::new(GAITLAB)
        .args(args(&killed))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while real_lines(&killed) == 0 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(60), "no real trial");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let journaled = real_lines(&killed);
    assert!((1..6).contains(&journaled), "{journaled} real lines");
    assert!(!killed.join("summary.md").exists());

    // Resuming with another seed or configuration is refused, naming it.
    let error = fails(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--resume".as_ref(),
        killed.as_os_str(),
        "--seed".as_ref(),
        "9".as_ref(),
    ]);
    assert!(error.contains("`seed`"), "{error}");
    let other = write(&root.join("other.toml"), &format!("{TINY}sigma = 0.5\n"));
    let error = fails(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--resume".as_ref(),
        killed.as_os_str(),
        "--config".as_ref(),
        other.as_os_str(),
    ]);
    assert!(error.contains("`sigma`"), "{error}");
    let error = fails(&[
        "learn".as_ref(),
        "kick".as_ref(),
        "--resume".as_ref(),
        killed.as_os_str(),
    ]);
    assert!(error.contains("`behaviour`"), "{error}");

    // The behaviour may be left out: the run folder records it.
    let out = ok(&["learn".as_ref(), "--resume".as_ref(), killed.as_os_str()]);
    assert!(
        out.contains(&format!("{journaled} real from the journal")),
        "{out}"
    );
    assert_eq!(
        std::fs::read_to_string(whole.join("best.toml")).unwrap(),
        std::fs::read_to_string(killed.join("best.toml")).unwrap()
    );
    let lines = journal(&killed);
    let reals: Vec<u64> = lines
        .iter()
        .filter(|l| l["role"] == "real")
        .map(|l| l["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(reals.len(), 4 + 2, "every real trial once");
    assert_eq!(
        reals.iter().collect::<HashSet<_>>().len(),
        4 + 2,
        "no real trial twice"
    );
    assert_eq!(
        lines,
        journal(&whole),
        "the same evaluations, in the same order"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn bad_configurations_are_refused_naming_the_key() {
    let root = scratch("bad");
    for (name, text, key) in [
        ("unknown", "population = 4\nhh = 2\n", "hh"),
        ("type", "h = \"five\"\n", "h"),
        ("h", "h = 0\n", "h"),
        ("sigma", "sigma = 0.0\n", "sigma"),
        ("negative-sigma", "sigma = -0.4\n", "sigma"),
        (
            "real-count",
            "population = 4\nreal_count = 5\n",
            "real_count",
        ),
        ("model", "model = \"gp\"\n", "model"),
    ] {
        let file = write(&root.join(format!("{name}.toml")), text);
        let out = root.join(format!("run-{name}"));
        let error = fails(&[
            "learn".as_ref(),
            "walk".as_ref(),
            "--config".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert!(error.contains(&format!("`{key}`")), "{name}: {error}");
        assert!(error.contains(&format!("{name}.toml:")), "{name}: {error}");
        assert!(!out.exists(), "{name}: nothing is created");
    }
    let error = fails(&["learn", "walk", "--real", "robot"]);
    assert!(error.contains("--real"), "{error}");
    let error = fails(&["learn", "kick", "--real", "serial:/dev/null"]);
    assert!(error.contains("goal"), "{error}");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_non_empty_out_folder_is_refused_and_kept() {
    let root = scratch("nonempty");
    let config = write(&root.join("tiny.toml"), TINY);
    let out = root.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    write(&out.join("notes.txt"), "mine");
    let error = fails(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--config".as_ref(),
        config.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(error.contains("not empty"), "{error}");
    let left: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(left.len(), 1);
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn the_default_configuration_is_printed_documented() {
    let text = ok(&["learn", "walk", "--print-config"]);
    let config = RunConfig::parse(&text, "printed").unwrap();
    assert_eq!(
        (
            config.population,
            config.h,
            config.rounds,
            config.real_count
        ),
        (20, 5, 4, 10)
    );
    assert!(text.contains("# Kernel width"), "{text}");
    let help = ok(&["learn", "--help"]);
    assert!(help.contains("reality:heavy-battery"), "{help}");
}

/// A running `gaitlab robot emulate --fast`; killed when dropped.
#[cfg(unix)]
struct Emulator(std::process::Child);

#[cfg(unix)]
impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Learning on a robot over the serial protocol: `gaitlab robot emulate`
/// (the simulated body, trials run fast) behind a pseudo-terminal.
#[cfg(unix)]
#[test]
fn learning_on_a_robot_over_serial() {
    let root = scratch("serial");
    let config = write(&root.join("tiny.toml"), TINY);
    let link = root.join("robot");
    let emulator = Emulator(
        Command::new(GAITLAB)
            .args(["robot", "emulate", "--fast", "--link"])
            .arg(&link)
            // A pipe kept open: the emulator ends when it closes.
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let start = Instant::now();
    while std::fs::read_link(&link).is_err() {
        assert!(start.elapsed() < Duration::from_secs(20), "no emulator");
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = root.join("run");
    let real = format!("serial:{}", link.display());
    let printed = ok(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--config".as_ref(),
        config.as_os_str(),
        "--real".as_ref(),
        real.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    drop(emulator);
    assert!(printed.contains("best real fitness F_R"), "{printed}");
    let reals: Vec<serde_json::Value> = journal(&out)
        .into_iter()
        .filter(|l| l["role"] == "real")
        .collect();
    assert_eq!(reals.len(), 4 + 2);
    for line in &reals {
        assert_eq!(line["evaluator"], real.as_str());
        assert!(line["fitness"].as_f64().unwrap().is_finite(), "{line}");
        assert!(line["record"]["x_mm"].as_f64().is_some(), "{line}");
    }
    ParamFile::read_as(Behaviour::Walk, &out.join("best.toml")).unwrap();
    std::fs::remove_dir_all(&root).unwrap();
}

/// `--real tracker:COMMAND`: a command measures each real trial; what it
/// prints last is journaled, and its parameter files are kept.
#[test]
fn learning_with_an_external_tracker() {
    let root = scratch("tracker");
    let config = write(&root.join("tiny.toml"), TINY);
    let out = root.join("run");
    let real = "tracker:test -f \"$GAITLAB_PARAMS\" && echo \"$((GAITLAB_TRIAL * 10)) -5\"";
    let printed = ok(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--config".as_ref(),
        config.as_os_str(),
        "--real".as_ref(),
        real.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        printed.contains("best real fitness F_R 35.0 mm"),
        "{printed}"
    );
    let reals: Vec<serde_json::Value> = journal(&out)
        .into_iter()
        .filter(|l| l["role"] == "real")
        .collect();
    let measured: Vec<f64> = reals
        .iter()
        .map(|l| l["fitness"].as_f64().unwrap())
        .collect();
    assert_eq!(measured, [5.0, 15.0, 25.0, 35.0, 45.0, 55.0]);
    assert!(
        printed.contains("best.toml re-measured: 50.0 ± 7.1 mm over 2 fresh real trials (0 fell)"),
        "the last two trials are the re-measurement, apart from the best: {printed}"
    );
    assert!(reals.iter().all(|l| l["evaluator"] == real));
    for n in 1..=6 {
        let file = out.join("trials").join(format!("trial-{n:02}.toml"));
        ParamFile::read_as(Behaviour::Walk, &file).unwrap();
    }
    std::fs::remove_dir_all(&root).unwrap();
}
