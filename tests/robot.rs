//! `gaitlab robot` end to end: the commands against `gaitlab robot emulate`
//! over a real pseudo-terminal, each command its own process, as a user
//! runs them: upload, read back byte-equal, list, a trial with telemetry,
//! erase, and the errors that say what to do.

#![cfg(unix)]

use std::io::Read;
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use fuzzy_nostd::Behaviour;
use gaitlab_host::ParamFile;
use onboard_protocol::params_hash;
use support::{GAITLAB, fails, gaitlab, ok, scratch, text};

/// The firmware's golden generator (seeded random parameter sets), from
/// its one source.
#[path = "../firmware/src/golden.rs"]
#[allow(dead_code)]
mod golden;

/// Check 1's random kick set `index` (`cargo xtask golden`): the firmware's
/// own generator, so these tests follow it if it changes.
fn golden_kick(index: u32) -> Vec<f32> {
    let mut out = [0.0; golden::MAX_PARAMS];
    let n = golden::params(Behaviour::Kick, index, &mut out);
    out[..n].to_vec()
}

/// A running `gaitlab robot emulate`; killed when dropped (a failing test
/// leaves no emulator behind).
struct Emulator {
    child: Child,
    stdin: Option<ChildStdin>,
}

impl Emulator {
    /// Starts an emulator linked from `link` (with `options`) and waits
    /// for the link.
    fn start(link: &Path, options: &[&str]) -> Emulator {
        let child = Command::new(GAITLAB)
            .args(["robot", "emulate", "--link"])
            .arg(link)
            .args(options)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start gaitlab robot emulate");
        let mut emulator = Emulator { stdin: None, child };
        emulator.stdin = emulator.child.stdin.take();
        let start = Instant::now();
        while std::fs::read_link(link).is_err() {
            if let Ok(Some(status)) = emulator.child.try_wait() {
                panic!("the emulator exited early ({status})");
            }
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "no link after 20 s"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        emulator
    }

    /// Closes its standard input, which stops it; returns what it printed.
    fn stop(mut self) -> (String, String) {
        drop(self.stdin.take());
        let start = Instant::now();
        while self.child.try_wait().expect("wait").is_none() {
            assert!(
                start.elapsed() < Duration::from_secs(5),
                "the emulator did not stop when its standard input closed"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        let mut stdout = String::new();
        let mut stderr = String::new();
        if let Some(out) = self.child.stdout.as_mut() {
            out.read_to_string(&mut stdout).expect("read stdout");
        }
        if let Some(err) = self.child.stderr.as_mut() {
            err.read_to_string(&mut stderr).expect("read stderr");
        }
        (stdout, stderr)
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

#[test]
fn robot_commands_against_the_emulator() {
    let started = Instant::now();
    let dir = scratch("robot-e2e");
    let link = dir.join("robot");
    let emulator = Emulator::start(&link, &[]);
    let port = link.to_str().expect("a UTF-8 path");
    let robot = |args: &[&str]| -> Vec<String> {
        ["robot", "--port", port]
            .iter()
            .chain(args)
            .map(|a| a.to_string())
            .collect()
    };

    // The handshake: versions, both schemas matching, 8 slots, 80 Hz.
    let info = ok(&robot(&["info"]));
    assert_eq!(info.matches(": match)").count(), 3, "{info}");
    assert!(info.contains("motion table      8 slots"), "{info}");
    assert!(info.contains("80.00 Hz (12500 µs)"), "{info}");

    // Upload the default walk file; read it back byte for byte.
    let file = dir.join("walk.toml");
    let file_arg = file.to_str().unwrap();
    ok(&["params", "walk", "--format", "toml", "-o", file_arg]);
    ok(&robot(&["upload", "--slot", "2", file_arg]));
    let back = ok(&robot(&["download", "--slot", "2"]));
    assert_eq!(back.as_bytes(), std::fs::read(&file).unwrap().as_slice());
    // ... and again from the downloaded copy, into another slot, with the
    // behaviour named (GAITLAB_PORT instead of --port).
    let copy = dir.join("copy.toml");
    std::fs::write(&copy, &back).unwrap();
    let out = Command::new(GAITLAB)
        .args(["robot", "upload", "--slot", "5", "--behaviour", "walk"])
        .arg(&copy)
        .env("GAITLAB_PORT", port)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));

    let hash = params_hash(
        Behaviour::Walk,
        ParamFile::defaults(Behaviour::Walk).values(),
    );
    let list = ok(&robot(&["list"]));
    assert!(
        list.contains(&format!("   2  walk       {hash}\n")),
        "{list}"
    );
    assert!(
        list.contains(&format!("   5  walk       {hash}\n")),
        "{list}"
    );
    assert!(list.contains("   0  -\n"), "{list}");

    // A short trial: exactly 160 ticks of 1/80 s, telemetry every 10 ticks,
    // and the simulated tracker's end position.
    let run = ok(&robot(&["run", "--slot", "2", "--seconds", "2", "--json"]));
    let report: serde_json::Value = serde_json::from_str(&run).expect("one JSON object");
    assert_eq!(report["ticks"], 160, "{run}");
    assert_eq!(report["end"], "completed", "{run}");
    assert_eq!(report["telemetry"], 16, "{run}");
    assert!(
        report["x_mm"].is_f64() && report["fitness"].is_f64(),
        "{run}"
    );
    let sentence = ok(&robot(&["run", "--slot", "5", "--seconds", "0.2"]));
    assert!(
        sentence.starts_with("trial 2 from slot 5 (walk): completed after 16 ticks"),
        "{sentence}"
    );
    assert!(
        sentence.contains("end position (tracker): x_e "),
        "{sentence}"
    );
    assert!(sentence.contains("telemetry: 1 frame\n"), "{sentence}");

    // Erase; the slot is empty and says how to fill it.
    ok(&robot(&["erase", "--slot", "2"]));
    assert!(ok(&robot(&["list"])).contains("   2  -\n"));
    let empty = fails(&robot(&["download", "--slot", "2"]));
    assert!(empty.contains("slot 2 is empty"), "{empty}");
    assert!(empty.contains("gaitlab robot upload --slot 2"), "{empty}");
    let stop = ok(&robot(&["stop"]));
    assert_eq!(
        stop,
        "no trial was running; the robot is in its safe pose\n"
    );

    // Errors that say what to do.
    let wrong = fails(&robot(&[
        "upload",
        "--slot",
        "1",
        "--behaviour",
        "kick",
        file_arg,
    ]));
    assert!(wrong.contains("kick") && wrong.contains("walk"), "{wrong}");
    let range = fails(&robot(&["erase", "--slot", "8"]));
    assert!(range.contains("slots 0 to 7"), "{range}");
    let nope = dir.join("nope");
    let no_port = fails(&["robot", "--port", nope.to_str().unwrap(), "info"]);
    assert!(no_port.contains("no serial port"), "{no_port}");
    assert!(no_port.contains(nope.to_str().unwrap()), "{no_port}");
    assert!(no_port.contains("gaitlab robot emulate"), "{no_port}");
    let unset = fails(&["robot", "list"]);
    assert!(unset.contains("--port PATH or set GAITLAB_PORT"), "{unset}");

    // The emulator stops when its standard input closes, and removes its
    // link; it logged both trials as the simulation measured them.
    let (stdout, stderr) = emulator.stop();
    assert!(stdout.starts_with("/dev/"), "{stdout}");
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "the link is removed"
    );
    assert!(
        stderr.contains("trial: walk (seed 0): 160 ticks"),
        "{stderr}"
    );
    assert!(
        stderr.contains("trial: walk (seed 1): 16 ticks"),
        "{stderr}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "took {:?}",
        started.elapsed()
    );
}

/// `--fast`: a whole 20-s walking trial (the default length) in a fraction
/// of its time, on a reality profile, with every tick and the same report
/// as in real time.
#[test]
fn a_fast_emulator_runs_whole_trials_quickly() {
    let dir = scratch("robot-fast");
    let link = dir.join("robot");
    let emulator = Emulator::start(
        &link,
        &["--fast", "--profile", "worn-servos", "--seed", "7"],
    );
    let port = link.to_str().unwrap();
    let file = dir.join("walk.toml");
    ok(&["params", "walk", "-o", file.to_str().unwrap()]);
    ok(&[
        "robot",
        "--port",
        port,
        "upload",
        "--slot",
        "0",
        file.to_str().unwrap(),
    ]);
    let started = Instant::now();
    let run = ok(&["robot", "--port", port, "run", "--slot", "0", "--json"]);
    let elapsed = started.elapsed();
    let report: serde_json::Value = serde_json::from_str(&run).expect("one JSON object");
    assert!(elapsed < Duration::from_secs(12), "took {elapsed:?}");
    assert!(
        report["end"] == "completed" || report["end"] == "fell",
        "{run}"
    );
    if report["end"] == "completed" {
        assert_eq!(report["ticks"], 1600, "{run}");
        assert_eq!(report["telemetry"], 160, "{run}");
    }
    // Over the serial link, the robot-side handler and the simulated body
    // run exactly the trial `gaitlab trial` runs in process. The tracker's
    // reading crosses the link as f32 metres, so positions agree to f32
    // precision (a few nm), not to the f64 bit.
    let trial = ok(&[
        "trial",
        "walk",
        "--profile",
        "worn-servos",
        "--seed",
        "7",
        "--json",
    ]);
    let trial: serde_json::Value = serde_json::from_str(&trial).unwrap();
    assert_eq!(
        report["fell"], trial["fell"],
        "robot {run} vs trial {trial}"
    );
    for key in ["x_mm", "y_mm", "fitness"] {
        let robot = report[key].as_f64().unwrap();
        let simulated = trial[key].as_f64().unwrap();
        assert!(
            (robot - simulated).abs() < 1e-3,
            "{key}: robot {run} vs trial {trial}"
        );
    }
    let (_, stderr) = emulator.stop();
    assert!(
        stderr.contains("worn-servos body at 80 Hz (trials run fast)"),
        "{stderr}"
    );
    assert!(stderr.contains("trial: walk (seed 7): "), "{stderr}");
}

/// A port where nobody answers, and a robot built with another walking
/// schema: the errors name what happened and show both sides.
#[test]
fn a_silent_or_mismatched_robot_gets_a_clear_error() {
    use onboard_protocol::{
        FirmwareVersion, FrameReader, Hash64, Info, PROTOCOL_VERSION, RawFrame, Request, Response,
        SchemaInfo, frame,
    };
    use serialport::{SerialPort, TTYPort};

    // Nobody reads the other end.
    let (_silent_robot, silent_host) = TTYPort::pair().expect("a pseudo-terminal pair");
    let silent = silent_host.name().unwrap();
    let no_answer = fails(&["robot", "--port", &silent, "list"]);
    assert!(
        no_answer.contains("no answer from the robot to `hello` after 5 tries"),
        "{no_answer}"
    );

    // A robot whose walking schema differs: it answers every request with
    // its handshake.
    let (mut robot, host) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = host.name().unwrap();
    let mut schemas = Behaviour::ALL.map(SchemaInfo::of);
    schemas[0].hash = Hash64(0x0123_4567_89ab_cdef);
    let info = Info {
        protocol: PROTOCOL_VERSION,
        firmware: FirmwareVersion {
            major: 9,
            minor: 9,
            patch: 9,
        },
        schemas,
        slots: 8,
        max_frame: 256,
        period_us: 10_000,
        watchdog_ms: 1000,
        max_trial_ms: 120_000,
    };
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let server = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            robot.set_timeout(Duration::from_millis(5)).unwrap();
            let mut reader = FrameReader::new();
            let mut buf = [0u8; 256];
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let n = robot.read(&mut buf).unwrap_or(0);
                for &byte in &buf[..n] {
                    let Some(Ok(raw)) = reader.push(byte) else {
                        continue;
                    };
                    let Ok(request) = RawFrame::parse::<Request>(raw) else {
                        continue;
                    };
                    let mut out = [0u8; 256];
                    let len = frame::encode(request.seq, &Response::Info(info), &mut out).unwrap();
                    std::io::Write::write_all(&mut robot, &out[..len]).unwrap();
                }
            }
        })
    };
    let out = gaitlab(&["robot", "--port", &path, "info"]);
    let stdout = text(&out.stdout);
    let stderr = text(&out.stderr);
    assert!(!out.status.success());
    assert!(stdout.contains("firmware version  9.9.9"), "{stdout}");
    assert!(
        stdout.contains("walk schema       0x0123456789abcdef") && stdout.contains(": MISMATCH)"),
        "{stdout}"
    );
    assert!(
        stderr.contains("parameter schema mismatch (walk)"),
        "{stderr}"
    );
    let list = fails(&["robot", "--port", &path, "list"]);
    assert!(
        list.contains("walk parameter schema mismatch: host ")
            && list.contains("robot 0123456789abcdef"),
        "{list}"
    );
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    server.join().unwrap();
}

/// `gaitlab trial --hil`: the controller on the robot side of the serial
/// link, in lockstep with the simulated body, gives the in-process trial bit
/// for bit (the JSON includes the final-state digest).
#[test]
fn a_hardware_in_the_loop_trial_is_the_in_process_trial() {
    let dir = scratch("robot-hil");
    let link = dir.join("robot");
    let emulator = Emulator::start(&link, &[]);
    let port = link.to_str().unwrap();
    for (behaviour, profile, seed) in [("walk", "heavy-battery", "2"), ("kick", "nominal", "0")] {
        let options = [
            "trial",
            behaviour,
            "--profile",
            profile,
            "--seed",
            seed,
            "--json",
        ];
        let in_process = ok(&options);
        let mut hil = options.to_vec();
        hil.extend(["--hil", port]);
        assert_eq!(ok(&hil), in_process, "{behaviour} on {profile}");
    }
    // Two kicks that tip over. Check 1's random kick set 9 (`cargo xtask
    // golden`) on nominal: the robot's accelerometer rule ends it after 17
    // ticks, 0.2125 s, where the simulation's pose rule alone would at
    // 0.35 s. The paper-shaped kick that was the default until 2026-12-18 on
    // worn servos: the pose rule ends it first. Either way the emulated
    // robot in the loop ends on the same tick, and the two trials are the
    // same to the bit (digest, fitness, fall time).
    let random_kick_9 = golden_kick(9);
    let paper_kick = vec![
        0.27, 1.58, 0.11, 0.07, 0.06, 0.26, 12.0, 36.4, 0.41, 0.29, 0.26, -0.15, 0.6, 0.03, 0.71,
        -0.04, 0.43, -0.31, 0.02, 0.15, 0.76, -0.28, 0.83,
    ];
    for (name, values, profile, seed, fell_at_s) in [
        (
            "random-kick-9",
            random_kick_9,
            "nominal",
            "9",
            Some(0.2125f32),
        ),
        ("paper-kick", paper_kick, "worn-servos", "0", None),
    ] {
        let file = dir.join(format!("{name}.toml"));
        let params = ParamFile::new(Behaviour::Kick, values).unwrap();
        std::fs::write(&file, params.to_toml()).unwrap();
        let options = [
            "trial",
            "kick",
            "--params",
            file.to_str().unwrap(),
            "--profile",
            profile,
            "--seed",
            seed,
            "--json",
        ];
        let in_process = ok(&options);
        let value: serde_json::Value = serde_json::from_str(&in_process).unwrap();
        assert_eq!(value["fell"], true, "{name}: {in_process}");
        if let Some(at) = fell_at_s {
            let fell = value["fell_at_s"].as_f64().map(|t| t as f32);
            assert_eq!(fell, Some(at), "{name}: {in_process}");
        }
        let mut hil = options.to_vec();
        hil.extend(["--hil", port]);
        assert_eq!(ok(&hil), in_process, "{name}");
    }
    drop(emulator);
}
