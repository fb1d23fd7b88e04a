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

/// The real trials journaled in `dir`: whole lines only (a real line with
/// its telemetry is tens of kilobytes, written in several pieces; a kill
/// between them leaves a half line, which a resume cuts and runs again).
fn real_lines(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("journal.jsonl"))
        .unwrap_or_default()
        .split_inclusive('\n')
        .filter(|l| l.ends_with('\n') && l.starts_with("{\"role\":\"real\""))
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
    // best-real.toml is the best real trial that stood; when every one
    // fell there is none, and the summary and the command say so.
    let stood = (std::fs::read_to_string(a.join("real.csv")).unwrap().lines())
        .skip(1)
        .any(|row| row.ends_with(",false"));
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    let none = "none: every real trial fell (no `best-real.toml` written)";
    if stood {
        ParamFile::read_as(Behaviour::Walk, &a.join("best-real.toml")).unwrap();
        assert!(summary.contains("`best-real.toml` (the best measured for real)"));
    } else {
        assert!(!a.join("best-real.toml").exists());
        assert!(
            summary.contains(none) && out.contains(none),
            "{summary}\n{out}"
        );
        assert!(
            !summary.contains("`best-real.toml` (the best measured"),
            "{summary}"
        );
    }
    let effective = RunConfig::read(&a.join("config.toml")).unwrap();
    assert_eq!((effective.population, effective.seed), (4, 3));
    assert_eq!(effective.real, "reality:heavy-battery");
    assert!(summary.contains("best real fitness F_R"), "{summary}");
    assert!(
        summary.contains(
            "`best.toml` (X*) is the measured gait whose real mean less one standard \
             error of the noise is highest (`best_from = \"measured-lower-bound\"`)"
        ),
        "{summary}"
    );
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
        summary.contains("learning simulation `randomised`")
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

/// `learn walk --config CONFIG --out DIR`.
fn learn_walk(config: &Path, dir: &Path) -> Vec<std::ffi::OsString> {
    vec![
        "learn".into(),
        "walk".into(),
        "--config".into(),
        config.into(),
        "--out".into(),
        dir.into(),
    ]
}

/// `learn walk --config CONFIG --real REAL --out DIR`.
fn learn_walk_on(config: &Path, real: &std::ffi::OsStr, dir: &Path) -> Vec<std::ffi::OsString> {
    let mut args = learn_walk(config, dir);
    args.extend(["--real".into(), real.to_owned()]);
    args
}

/// Runs `gaitlab ARGS` (a run into `dir`) and kills it (SIGKILL: no
/// cleanup) as soon as its first real results are on disk, with the second
/// real evaluation still to come; returns the real lines journaled.
fn killed_after_the_first_real_trials(args: &[std::ffi::OsString], dir: &Path) -> usize {
    let mut child = Command::new(GAITLAB)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while real_lines(dir) == 0 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(60), "no real trial");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let journaled = real_lines(dir);
    assert!((1..6).contains(&journaled), "{journaled} real lines");
    assert!(!dir.join("summary.md").exists());
    journaled
}

/// [`TINY`] with its simulation grounded after the first real evaluation:
/// a fit of 8 loss evaluations to the 2 real trials' first 2 s.
const TINY_GROUNDED: &str = "population = 4\nh = 1\nrounds = 2\nreal_count = 2\nremeasure = 2\n\
     repeat_share = 0.5\nmodel = \"grounded\"\ngrounding_evaluations = 8\n\
     grounding_trials = 2\ngrounding_seconds = 2.0\n";

#[test]
fn a_grounded_run_writes_its_fitted_simulation_and_resumes_exactly() {
    let root = scratch("grounded");
    let config = write(&root.join("tiny.toml"), TINY_GROUNDED);
    let (whole, killed) = (root.join("whole"), root.join("killed"));
    let args = |dir: &Path| learn_walk(&config, dir);
    let printed = ok(&args(&whole));
    assert!(printed.contains("grounding: 1 fits in"), "{printed}");

    // The fitted simulation is a reality profile of the learning model,
    // moved off nominal, that a later run can use as its simulation.
    let fitted = whole.join("grounded.toml");
    let profile = gaitlab_sim::Environment::named(fitted.to_str().unwrap()).unwrap();
    assert_eq!(profile.model, gaitlab_sim::ModelDetail::Driven);
    assert_ne!(
        (profile.body.clone(), profile.servo.clone()),
        (
            gaitlab_sim::Environment::nominal().body,
            gaitlab_sim::Environment::nominal().servo
        )
    );
    let summary = std::fs::read_to_string(whole.join("summary.md")).unwrap();
    for needle in [
        "## Grounding",
        "`servo.strength`",
        "`body.mass_scale.torso`",
        "the data term's reduced χ² at the misfit's mean",
        "The trials' misfit about the fit, at 8 points scattered 0.02 prior sd",
    ] {
        assert!(summary.contains(needle), "{needle} in\n{summary}");
    }
    // The stand-in's own knobs checked on the fit's trials, from the fit's
    // own loss (the same as the fits' line says).
    let (_, checked) = summary
        .split_once("on the 2 trials of the last fit: loss ")
        .unwrap_or_else(|| panic!("the check against the stand-in's knobs in\n{summary}"));
    let at_fit = checked.split(' ').next().unwrap();
    assert!(
        summary.contains(&format!(" → {at_fit} (2 trials)")),
        "the fit's loss {at_fit} in\n{summary}"
    );
    // What the fits cost, as a share of the learning's wall time.
    let (before, _) = summary
        .split_once(" % of the learning's ")
        .unwrap_or_else(|| panic!("the grounding's share of the wall time in\n{summary}"));
    let share: f64 = before.rsplit(' ').next().unwrap().parse().unwrap();
    assert!((0.0..=100.0).contains(&share), "{share} %");
    let lines = journal(&whole);
    for real in lines.iter().filter(|l| l["role"] == "real") {
        let telemetry = &real["record"]["telemetry"];
        // A reading per control tick of the 20-s trial (or until the fall).
        let readings = telemetry["accelerometer"].as_array().unwrap().len();
        let stood = real["record"]["duration_s"].as_f64().unwrap();
        assert_eq!(readings as f64, (stood * 80.0).round(), "{telemetry}");
    }
    // 12 trials of the generations, then the population (4) and the 2
    // measured gaits again on the grounded simulation.
    let simulated = lines.iter().filter(|l| l["role"] == "simulated").count();
    assert_eq!(simulated, 12 + 4 + 2);

    let journaled = killed_after_the_first_real_trials(&args(&killed), &killed);
    let out = ok(&["learn".as_ref(), "--resume".as_ref(), killed.as_os_str()]);
    assert!(
        out.contains(&format!("{journaled} real from the journal")),
        "{out}"
    );
    assert_eq!(
        journal(&killed),
        lines,
        "the same evaluations, in the same order"
    );
    assert_eq!(
        std::fs::read_to_string(whole.join("best.toml")).unwrap(),
        std::fs::read_to_string(killed.join("best.toml")).unwrap(),
    );
    // The same fit (its comment names its own folder).
    let resumed = killed.join("grounded.toml");
    assert_eq!(
        gaitlab_sim::Environment::named(resumed.to_str().unwrap()).unwrap(),
        profile
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_result() {
    let root = scratch("resume");
    // Its picks simulated again too: those trials are replayed from the
    // journal as well.
    let tiny = format!("{TINY}pick_resimulations = 2\n");
    let config = write(&root.join("tiny.toml"), &tiny);
    let (whole, killed) = (root.join("whole"), root.join("killed"));
    let args = |dir: &Path| learn_walk(&config, dir);
    ok(&args(&whole));

    let journaled = killed_after_the_first_real_trials(&args(&killed), &killed);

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
    let other = write(&root.join("other.toml"), &format!("{tiny}sigma = 0.5\n"));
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
        (
            "grounding",
            "grounding_evaluations = 3\n",
            "grounding_evaluations",
        ),
        (
            "grounding-span",
            "model = \"grounded\"\ngrounding_seconds = 0.5\n",
            "grounding_seconds",
        ),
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
    assert!(
        error.contains("goal") && error.contains("--measure"),
        "{error}"
    );
    // With a measure, a kick over serial is not refused: the port is tried.
    let nowhere = root.join("no-robot");
    let real = format!("serial:{}", nowhere.display());
    let error = fails(&["learn", "kick", "--real", &real, "--measure", "operator"]);
    assert!(
        !error.contains("goal") && error.contains("no-robot"),
        "{error}"
    );
    // --measure is for a robot over serial, and has three forms.
    let out = root.join("run-measure");
    let error = fails(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--real".as_ref(),
        "reality:worn-servos".as_ref(),
        "--measure".as_ref(),
        "operator".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(
        error.contains("`measure`") && error.contains("reality:worn-servos"),
        "{error}"
    );
    assert!(!out.exists(), "nothing is created");
    let error = fails(&["learn", "walk", "--measure", "bogus"]);
    assert!(
        error.contains("`measure`")
            && error.contains("`bogus`")
            && error.contains("robot")
            && error.contains("operator")
            && error.contains("tracker:COMMAND"),
        "{error}"
    );
    let file = write(&root.join("measure.toml"), "measure = \"bogus\"\n");
    let error = fails(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--config".as_ref(),
        file.as_os_str(),
    ]);
    assert!(error.contains("`measure`"), "{error}");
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
fn model_paper_runs_table_i_in_full_and_says_so() {
    let root = scratch("paper");
    let config = write(
        &root.join("tiny.toml"),
        &format!("{TINY}model = \"paper\"\nsearch = \"cmaes\"\n"),
    );
    let dir = root.join("run");
    let out = support::gaitlab(&learn_walk(&config, &dir));
    assert!(out.status.success(), "{}", support::text(&out.stderr));
    let told = support::text(&out.stderr);
    assert!(
        told.contains(
            "model = \"paper\" is Table I in full: it runs with search = \"ga\", \
                       distinct_radius = 0.0, repeat_share = 0.0, recentre = \"never\", \
                       restart_step = 0.0, noise = \"ignored\""
        ),
        "{told}"
    );
    // The run folder records what ran, so that it resumes as it ran.
    let recorded = RunConfig::read(&dir.join("config.toml")).unwrap();
    assert_eq!(
        (
            recorded.search.as_str(),
            recorded.distinct_radius,
            recorded.repeat_share
        ),
        ("ga", 0.0, 0.0)
    );
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(summary.contains("the paper's GA breeding"), "{summary}");
    assert!(
        summary.contains("the best by corrected fitness, as Table I; 0 repeats per round"),
        "{summary}"
    );
    assert!(
        summary
            .contains("the final population's best by corrected fitness, as Table I (`best_from"),
        "{summary}"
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
        (20, 60, 2, 20)
    );
    assert_eq!(
        (config.search.as_str(), config.simulation.as_str()),
        ("cmaes", "randomised")
    );
    assert!(text.contains("2420 simulated"), "{text}");
    assert!(text.contains("# Kernel width"), "{text}");
    let help = ok(&["learn", "--help"]);
    assert!(help.contains("reality:heavy-battery"), "{help}");
    assert!(
        help.contains("h = 60: 2420 simulated and 40 real"),
        "{help}"
    );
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

#[cfg(unix)]
impl Emulator {
    /// Starts `gaitlab robot emulate --fast` linked from `link` and waits
    /// for the link.
    fn start(link: &Path) -> Emulator {
        let emulator = Emulator(
            Command::new(GAITLAB)
                .args(["robot", "emulate", "--fast", "--link"])
                .arg(link)
                // A pipe kept open: the emulator ends when it closes.
                .stdin(Stdio::piped())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        );
        let start = Instant::now();
        while std::fs::read_link(link).is_err() {
            assert!(start.elapsed() < Duration::from_secs(20), "no emulator");
            std::thread::sleep(Duration::from_millis(20));
        }
        emulator
    }
}

/// `gaitlab learn walk` with the configuration `config` on `gaitlab robot
/// emulate` over a pseudo-terminal in `root`: the run folder, the real
/// evaluator's label and what the run printed.
#[cfg(unix)]
fn learned_over_serial(root: &Path, config: &str) -> (PathBuf, String, String) {
    let config = write(&root.join("tiny.toml"), config);
    let link = root.join("robot");
    let emulator = Emulator::start(&link);
    let out = root.join("run");
    let real = format!("serial:{}", link.display());
    let printed = ok(&learn_walk_on(&config, real.as_ref(), &out));
    drop(emulator);
    (out, real, printed)
}

/// Learning on a robot over the serial protocol: `gaitlab robot emulate`
/// (the simulated body, trials run fast) behind a pseudo-terminal.
#[cfg(unix)]
#[test]
fn learning_on_a_robot_over_serial() {
    let root = scratch("serial");
    let (out, real, printed) = learned_over_serial(&root, TINY);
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
        // The robot's own report is kept in the record.
        let end = &line["record"]["robot"]["end"];
        assert!(end == "completed" || end == "fell", "{line}");
        assert_eq!(line["fell"], *end == "fell", "{line}");
    }
    ParamFile::read_as(Behaviour::Walk, &out.join("best.toml")).unwrap();
    std::fs::remove_dir_all(&root).unwrap();
}

/// A robot over serial grounds the simulation with the accelerometer it
/// streams (every 2 ticks of its 12.5-ms period), not with anything the
/// host simulates itself.
#[cfg(unix)]
#[test]
fn grounding_from_a_robot_over_serial_fits_its_telemetry() {
    let root = scratch("serial-grounded");
    let (out, _, printed) = learned_over_serial(&root, TINY_GROUNDED);
    assert!(printed.contains("grounding: 1 fits in"), "{printed}");
    for line in journal(&out).iter().filter(|l| l["role"] == "real") {
        let telemetry = &line["record"]["telemetry"];
        assert_eq!(telemetry["period_s"].as_f64(), Some(0.025), "{line}");
        let ticks = line["record"]["robot"]["ticks"].as_u64().unwrap();
        let readings = telemetry["accelerometer"].as_array().unwrap();
        assert_eq!(readings.len() as u64, ticks / 2, "{line}");
        let finite = |v: &serde_json::Value| v.as_f64().is_some_and(f64::is_finite);
        assert!(
            readings
                .iter()
                .all(|r| r.as_array().unwrap().iter().all(finite))
        );
    }
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("0 real trial(s) were left out"),
        "{summary}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

/// `gaitlab learn ARGS` with `answers` on its standard input (what an
/// operator types); returns its exit status, standard output and error.
fn learn_typing(args: &[std::ffi::OsString], answers: &str) -> (bool, String, String) {
    use std::io::Write;
    let mut child = Command::new(GAITLAB)
        .arg("learn")
        .args(args)
        .env_remove("GAITLAB_PORT")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A thread writes, so a full pipe cannot stall the test.
    let mut stdin = child.stdin.take().unwrap();
    let answers = answers.to_owned();
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(answers.as_bytes());
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The journal's real lines.
fn reals(dir: &Path) -> Vec<serde_json::Value> {
    journal(dir)
        .into_iter()
        .filter(|l| l["role"] == "real")
        .collect()
}

/// The real-robot loop with a tracker: the (emulated) robot runs each
/// trial over serial, the command measures it after (knowing the robot's
/// report), and the journal keeps the command's numbers with the robot's
/// report beside them; a fall the robot reports is a fall.
#[cfg(unix)]
#[test]
fn a_robot_over_serial_measured_by_a_tracker() {
    let root = scratch("serial-tracker");
    // The paper's GA, whose first generation holds the defaults and their
    // mutants: gaits that walk, so that the tracker's numbers become the
    // fitness (CMA-ES's first samples are further out, and fall).
    let config = write(&root.join("tiny.toml"), &format!("{TINY}search = \"ga\"\n"));
    let link = root.join("robot");
    let emulator = Emulator::start(&link);
    let out = root.join("run");
    let real = format!("serial:{}", link.display());
    let measure = "tracker:test -f \"$GAITLAB_PARAMS\" && test \"$GAITLAB_ROBOT_TICKS\" -gt 0 && \
                   echo \"robot: $GAITLAB_ROBOT_END\" && echo \"$((GAITLAB_TRIAL * 10)) -5\"";
    ok(&[
        "learn".as_ref(),
        "walk".as_ref(),
        "--config".as_ref(),
        config.as_os_str(),
        "--real".as_ref(),
        real.as_ref(),
        "--measure".as_ref(),
        measure.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    drop(emulator);
    let effective = RunConfig::read(&out.join("config.toml")).unwrap();
    assert_eq!(effective.measure, measure, "--measure is recorded");
    let lines = reals(&out);
    assert_eq!(lines.len(), 4 + 2);
    for (n, line) in (1..).zip(&lines) {
        let record = &line["record"];
        assert_eq!(
            line["evaluator"],
            format!("{real} measured by {measure}"),
            "{line}"
        );
        assert_eq!(record["x_mm"].as_f64(), Some(f64::from(n * 10)), "{line}");
        assert_eq!(record["y_mm"].as_f64(), Some(-5.0), "{line}");
        let robot = &record["robot"];
        assert!(robot["ticks"].as_u64().unwrap() > 0, "{line}");
        // The emulated body has a tracker of its own: kept, not used.
        assert!(robot["x_mm"].is_f64(), "{line}");
        let fell = robot["end"] == "fell";
        assert!(fell || robot["end"] == "completed", "{line}");
        assert_eq!(line["fell"], fell, "{line}");
        let expected = if fell { 0.0 } else { f64::from(n * 10 - 5) };
        assert_eq!(line["fitness"].as_f64(), Some(expected), "{line}");
        let file = out.join("trials").join(format!("trial-{n:02}.toml"));
        ParamFile::read_as(Behaviour::Walk, &file).unwrap();
    }
    assert!(
        lines
            .iter()
            .any(|l| l["record"]["robot"]["end"] == "completed"),
        "gaits near the defaults walk: the tracker's numbers are the fitness"
    );
    std::fs::remove_dir_all(&root).unwrap();
}

/// The real-robot loop with an operator: gaitlab uploads and starts each
/// trial (walking, then kicking, which over serial needs a measure), the
/// operator presses Enter and types the measurement; the prompt says what
/// the robot reported. An input that ends mid-run stops it with every
/// answer given journaled, and the resumed run asks only for the rest.
#[cfg(unix)]
#[test]
fn a_robot_over_serial_measured_by_an_operator() {
    let root = scratch("serial-operator");
    let config = write(&root.join("tiny.toml"), TINY);
    let link = root.join("robot");
    let emulator = Emulator::start(&link);
    let real = format!("serial:{}", link.display());
    // Kicks drawn uniformly: most fall, and the robot reports it.
    let uniform = write(
        &root.join("uniform.toml"),
        &format!("{TINY}initialisation = \"uniform\"\n"),
    );
    let args = |behaviour: &str, dir: &Path| -> Vec<std::ffi::OsString> {
        let config = if behaviour == "kick" {
            &uniform
        } else {
            &config
        };
        vec![
            behaviour.into(),
            "--config".into(),
            config.clone().into(),
            "--real".into(),
            real.clone().into(),
            "--measure".into(),
            "operator".into(),
            "--out".into(),
            dir.into(),
        ]
    };

    // Walking: Enter, then `x y` (the first answer wrong once).
    let walk = root.join("walk");
    let answers = format!("\n412\n412 -35\n{}", "\n300 10\n".repeat(5));
    let (success, stdout, stderr) = learn_typing(&args("walk", &walk), &answers);
    assert!(success, "{stderr}");
    assert!(stdout.contains("best real fitness F_R"), "{stdout}");
    assert!(
        stderr.contains("real trial 1 of 6: parameter set ")
            && stderr.contains("press Enter to start the trial"),
        "{stderr}"
    );
    assert!(
        stderr.contains("type the end position"),
        "asked again: {stderr}"
    );
    assert!(
        stderr.contains("trial 1 ran on the robot: completed ")
            || stderr.contains("trial 1 ran on the robot: reports a fall at "),
        "{stderr}"
    );
    let lines = reals(&walk);
    assert_eq!(lines.len(), 6);
    for (n, line) in (1..).zip(&lines) {
        let (x, y) = if n == 1 {
            (412.0, -35.0)
        } else {
            (300.0, 10.0)
        };
        let record = &line["record"];
        assert_eq!(
            (record["x_mm"].as_f64(), record["y_mm"].as_f64()),
            (Some(x), Some(y))
        );
        let fell = record["robot"]["end"] == "fell";
        assert_eq!(line["fell"], fell, "{line}");
        let expected = if fell { 0.0 } else { x - y.abs() };
        assert_eq!(line["fitness"].as_f64(), Some(expected), "{line}");
        assert_eq!(line["evaluator"], format!("{real} measured by operator"));
    }

    // Kicking: the goal's time (or `n`); the input ends after 2 trials.
    let kick = root.join("kick");
    let (success, _, stderr) = learn_typing(&args("kick", &kick), "\n4.5\n\nn\n\n");
    assert!(!success, "the input ended: {stderr}");
    assert!(
        stderr.contains("the input ended before real trial 3 was measured")
            && stderr.contains("--resume"),
        "{stderr}"
    );
    let lines = reals(&kick);
    assert_eq!(lines.len(), 2, "both answers given are journaled");
    let fell = lines[0]["record"]["robot"]["end"] == "fell";
    assert_eq!(lines[0]["record"]["goal_at_s"].as_f64(), Some(4.5));
    let expected = if fell { 0.0 } else { 5500.0 };
    assert_eq!(lines[0]["fitness"].as_f64(), Some(expected), "{}", lines[0]);
    assert_eq!(lines[1]["fitness"].as_f64(), Some(0.0));
    assert!(lines[1]["record"]["goal_at_s"].is_null());
    // Another port may be given on resume, another measure not.
    let elsewhere = format!("serial:{}", root.join("other-port").display());
    let error = fails(&[
        "learn".as_ref(),
        "--resume".as_ref(),
        kick.as_os_str(),
        "--real".as_ref(),
        elsewhere.as_ref(),
        "--measure".as_ref(),
        "tracker:echo 5".as_ref(),
    ]);
    assert!(error.contains("`measure`"), "{error}");
    let resume: Vec<std::ffi::OsString> = vec!["--resume".into(), kick.clone().into()];
    let (success, stdout, stderr) = learn_typing(&resume, &"\n6\n".repeat(4));
    assert!(success, "{stderr}");
    assert!(stdout.contains("2 real from the journal"), "{stdout}");
    assert!(stderr.contains("real trial 3 of 6"), "{stderr}");
    assert!(!stderr.contains("real trial 2 of 6"), "{stderr}");
    let lines = reals(&kick);
    assert_eq!(lines.len(), 6);
    let seeds: HashSet<u64> = lines.iter().map(|l| l["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds.len(), 6, "no real trial twice");
    assert!(lines[2..].iter().all(|l| l["record"]["goal_at_s"] == 6.0));
    // The fall rule: a fall the robot reports is a fall, the typed goal
    // time kept beside the robot's report.
    let typed = [Some(4.5), None, Some(6.0), Some(6.0), Some(6.0), Some(6.0)];
    let mut falls = 0;
    for (line, typed) in lines.iter().zip(typed) {
        let record = &line["record"];
        assert_eq!(record["goal_at_s"].as_f64(), typed, "kept: {line}");
        if record["robot"]["end"] == "fell" {
            falls += 1;
            assert_eq!(line["fell"], true, "{line}");
            assert_eq!(line["fitness"].as_f64(), Some(0.0), "{line}");
            assert_eq!(record["fell_at_s"], record["robot"]["seconds"], "{line}");
        }
    }
    assert!(falls > 0, "a drawn kick falls: {lines:?}");
    assert!(
        stderr.contains("ran on the robot: reports a fall at ")
            && stderr.contains("the trial counts as fallen"),
        "{stderr}"
    );
    ParamFile::read_as(Behaviour::Kick, &kick.join("best.toml")).unwrap();
    drop(emulator);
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
    let printed = ok(&learn_walk_on(&config, real.as_ref(), &out));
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
