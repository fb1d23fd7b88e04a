//! The host client against the real handler over a simulated serial line
//! (virtual time, deterministic seeds): a clean line, a lossy one, trials,
//! lockstep, and the errors a person sees.

mod support;

use std::collections::HashMap;
use std::time::Duration;

use fuzzy_nostd::{Behaviour, Controller, JointTargets, WalkController, WalkParams};
use onboard_protocol::host::Timeouts;
use onboard_protocol::{Error, Sensors, TrialEnd, params_hash};
use support::examples::{kick, walk};
use support::{Noise, Rng, client};

const QUICK: Timeouts = Timeouts {
    reply: Duration::from_millis(100),
    tries: 5,
    heartbeat: Duration::from_millis(250),
    report_margin: Duration::from_secs(1),
};

/// Every call on a clean line.
#[test]
fn every_call_on_a_clean_line() {
    let (mut c, robot) = client(Noise::NONE, Noise::NONE, 1, QUICK);
    let info = c.info().unwrap();
    assert_eq!((info.protocol, info.slots, info.period_us), (1, 8, 10_000));
    let walk_hash = c.upload(0, Behaviour::Walk, &walk()).unwrap();
    let kick_hash = c.upload(5, Behaviour::Kick, &kick()).unwrap();
    assert_eq!(walk_hash, params_hash(Behaviour::Walk, &walk()));
    let list = c.list().unwrap();
    assert_eq!(
        list.iter().map(|s| (s.slot, s.hash)).collect::<Vec<_>>(),
        [(0, walk_hash), (5, kick_hash)]
    );
    let entry = c.download(5).unwrap();
    assert_eq!(
        (entry.behaviour(), entry.values()),
        (Behaviour::Kick, kick().as_slice())
    );
    c.erase(5).unwrap();
    assert_eq!(c.list().unwrap().len(), 1);
    assert_eq!(c.heartbeat().unwrap(), None);
    assert_eq!(c.stop().unwrap(), None);
    assert_eq!(c.report().unwrap(), None);
    assert!(c.robot_stats().unwrap().frames >= 9);
    assert_eq!(robot.borrow().handler.stats().corrupt, 0);
}

/// A trial over the link: heartbeats keep it alive past the watchdog time,
/// telemetry arrives, and the report carries the tracker position.
#[test]
fn a_trial_over_the_link() {
    let (c, robot) = client(Noise::NONE, Noise::NONE, 2, QUICK);
    let mut c = c.with_telemetry_every(10);
    robot.borrow_mut().body.end_position = Some([0.31, -0.02]);
    c.info().unwrap();
    c.upload(1, Behaviour::Walk, &walk()).unwrap();
    let mut ticks = Vec::new();
    let report = c.run(1, 3.0, |t| ticks.push(t.tick)).unwrap();
    assert_eq!(report.end, TrialEnd::Completed);
    assert_eq!(report.ticks, 300);
    assert_eq!(report.end_position, Some([0.31, -0.02]));
    assert_eq!(ticks, (1..=30).map(|i| i * 10).collect::<Vec<_>>());
    // The robot applied exactly the controller's targets, then the safe pose.
    let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
    let mut state = controller.initial_state();
    let applied = robot.borrow().applied.clone();
    assert_eq!(applied.len(), 301);
    for (tick, targets) in applied[..300].iter().enumerate() {
        let expected = controller.step(&mut state, (tick + 1) as f32 * 0.01, 0.01);
        assert_eq!(*targets, expected);
    }
    assert_eq!(applied[300], JointTargets::STANDING);
}

/// The run request's reply is lost twice: the retries get the cached reply
/// and the trial runs once.
#[test]
fn a_lost_run_ack_does_not_run_the_trial_twice() {
    let (c, robot) = client(Noise::NONE, Noise::NONE, 3, QUICK);
    let mut c = c.with_telemetry_every(0);
    c.upload(0, Behaviour::Kick, &kick()).unwrap();
    robot.borrow_mut().drop_next_replies(2);
    let report = c.run(0, 1.0, |_| {}).unwrap();
    assert_eq!((report.trial, report.ticks), (1, 100));
    assert_eq!(robot.borrow().handler.stats().duplicates, 2);
    assert_eq!(c.link_stats().retries, 2);
    assert_eq!(
        c.report().unwrap().map(|r| r.trial),
        Some(1),
        "no second trial"
    );
}

/// The trial-finished push is lost: the client asks for the report.
#[test]
fn a_lost_report_is_asked_for() {
    let (c, robot) = client(Noise::NONE, Noise::NONE, 4, QUICK);
    let mut c = c.with_telemetry_every(0);
    c.upload(0, Behaviour::Walk, &walk()).unwrap();
    robot.borrow_mut().drop_pushes = true;
    let report = c.run(0, 0.5, |_| {}).unwrap();
    assert_eq!(
        (report.trial, report.ticks, report.end),
        (1, 50, TrialEnd::Completed)
    );
    assert!(robot.borrow().now_ms >= 1500, "waited for the margin first");
}

/// Lockstep over the link: one controller step per exchange.
#[test]
fn lockstep_over_the_link() {
    let (mut c, _robot) = client(Noise::NONE, Noise::NONE, 5, QUICK);
    c.upload(2, Behaviour::Walk, &walk()).unwrap();
    let (_, ticks) = c.hil_begin(2, 0.1).unwrap();
    assert_eq!(ticks, 10);
    let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
    let mut state = controller.initial_state();
    for tick in 1..=10 {
        let step = c.hil_step(Sensors::default()).unwrap();
        assert_eq!(step.tick, tick);
        assert_eq!(
            step.targets,
            controller.step(&mut state, tick as f32 * 0.01, 0.01)
        );
        assert_eq!(step.running, tick < 10);
    }
    let report = c.report().unwrap().unwrap();
    assert_eq!((report.ticks, report.end), (10, TrialEnd::Completed));
}

/// What a person sees when things go wrong.
#[test]
fn errors_say_what_happened() {
    let (mut c, robot) = client(Noise::NONE, Noise::NONE, 6, QUICK);
    let mut bad = walk();
    let (gain, _) = fuzzy_nostd::WalkParams::SCHEMA.find("gain").unwrap();
    bad[gain] = 99.0;
    let e = c.upload(0, Behaviour::Walk, &bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "walk parameter `gain` = 99 is out of bounds: allowed range is [0.5, 40]"
    );
    let e = c.upload(0, Behaviour::Walk, &kick()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "a walk parameter set has {} values, got {}",
            fuzzy_nostd::WalkParams::LEN,
            kick().len()
        )
    );
    let e = c.upload(9, Behaviour::Walk, &walk()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the robot refused `upload`: slot 9 does not exist (the table has slots 0 to 7)"
    );
    let e = c.download(3).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the robot refused `download`: slot 3 is empty"
    );
    let e = c.run(3, 1.0, |_| {}).unwrap_err();
    assert_eq!(e.to_string(), "the robot refused `run`: slot 3 is empty");

    // The line goes dead.
    robot.borrow_mut().drop_next_replies(usize::MAX / 2);
    let e = c.list().unwrap_err();
    assert_eq!(
        e.to_string(),
        "no answer from the robot to `list` after 5 tries of 100 ms \
         (is the robot on, on this port, at this baud rate?)"
    );
}

/// A port that does not exist is named, with what to check.
#[test]
fn a_missing_port_is_named() {
    let e = onboard_protocol::host::open("/dev/ttyNOPE-gaitlab", 115_200).unwrap_err();
    assert!(matches!(e, Error::NoSuchPort { .. }));
    let text = e.to_string();
    assert!(
        text.starts_with("no serial port `/dev/ttyNOPE-gaitlab`"),
        "{text}"
    );
    assert!(text.contains("check the path"), "{text}");
}

/// Random parameter sets inside the schema bounds.
fn random_set(rng: &mut Rng) -> (Behaviour, Vec<f32>) {
    let behaviour = if rng.chance(0.5) {
        Behaviour::Walk
    } else {
        Behaviour::Kick
    };
    let values = behaviour
        .schema()
        .params
        .iter()
        .map(|p| (p.min + rng.unit() as f32 * (p.max - p.min)).clamp(p.min, p.max))
        .collect();
    (behaviour, values)
}

/// 1000 uploads over a line that loses 1% of the bytes, flips 0.1% of the
/// bits, duplicates 0.1% of the bytes and delays 0.5% (up to 20 ms), each
/// way: a kick upload frame (114 bytes) arrives intact only 13% of the
/// time. Each
/// upload ends verified or with a clear error, and after each one the table
/// holds only sets that the host sent in full.
#[test]
fn a_thousand_uploads_over_a_lossy_line() {
    let noise = Noise {
        drop: 0.01,
        duplicate: 0.001,
        flip: 0.001,
        delay: 0.005,
        max_delay_ms: 20,
    };
    let timeouts = Timeouts {
        reply: Duration::from_millis(60),
        tries: 32,
        ..Timeouts::DEFAULT
    };
    let (mut c, robot) = client(noise, noise, 0x5eed_0001, timeouts);
    let mut rng = Rng::new(42);
    let mut sent: HashMap<u8, Vec<(Behaviour, Vec<u32>)>> = HashMap::new();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (mut verified, mut failed) = (0, 0);
    for _ in 0..1000 {
        let slot = rng.below(8) as u8;
        let (behaviour, values) = random_set(&mut rng);
        sent.entry(slot)
            .or_default()
            .push((behaviour, bits(&values)));
        match c.upload(slot, behaviour, &values) {
            Ok(hash) => {
                verified += 1;
                assert_eq!(hash, params_hash(behaviour, &values));
                let robot = robot.borrow();
                let entry = robot.handler.table().get(slot).unwrap().unwrap();
                assert_eq!(entry.behaviour(), behaviour);
                assert_eq!(bits(entry.values()), bits(&values));
            }
            Err(e) => {
                failed += 1;
                assert!(matches!(e, Error::NoReply { tries: 32, .. }), "{e}");
            }
        }
        let robot = robot.borrow();
        for (slot, entry) in robot.handler.table().iter() {
            let held = (entry.behaviour(), bits(entry.values()));
            assert!(
                sent.get(&slot).is_some_and(|s| s.contains(&held)),
                "slot {slot} holds a set the host never sent"
            );
        }
    }
    let robot_stats = robot.borrow().handler.stats();
    let link = c.link_stats();
    println!(
        "lossy line: {verified} verified, {failed} no answer; robot {robot_stats:?}; host {link:?}"
    );
    assert_eq!(verified + failed, 1000);
    assert!(verified >= 900, "{verified} verified");
    assert!(robot_stats.corrupt > 100 && robot_stats.duplicates > 10);
}

/// Trials over the lossy line: each `run` ends with a report or a clear
/// error, no trial is started twice by a retry, and heartbeats keep the
/// watchdog quiet.
#[test]
fn trials_over_a_lossy_line() {
    let noise = Noise {
        drop: 0.01,
        duplicate: 0.001,
        flip: 0.001,
        delay: 0.005,
        max_delay_ms: 20,
    };
    let timeouts = Timeouts {
        reply: Duration::from_millis(60),
        tries: 32,
        ..Timeouts::DEFAULT
    };
    let (c, robot) = client(noise, noise, 0x5eed_0002, timeouts);
    let mut c = c.with_telemetry_every(5);
    while c.upload(3, Behaviour::Walk, &walk()).is_err() {}
    let mut reports = Vec::new();
    let mut telemetry = 0;
    for _ in 0..20 {
        match c.run(3, 0.5, |_| telemetry += 1) {
            Ok(report) => reports.push(report),
            Err(e) => assert!(matches!(e, Error::NoReply { .. }), "{e}"),
        }
    }
    println!(
        "lossy trials: {} reports, {telemetry} telemetry frames; robot {:?}",
        reports.len(),
        robot.borrow().handler.stats()
    );
    assert!(reports.len() >= 18, "{} reports", reports.len());
    let mut trials: Vec<u16> = reports.iter().map(|r| r.trial).collect();
    trials.dedup();
    assert_eq!(trials.len(), reports.len(), "a report came twice");
    for report in &reports {
        assert_eq!((report.end, report.ticks), (TrialEnd::Completed, 50));
    }
    let last = robot.borrow().handler.last_report().unwrap().trial;
    assert!(usize::from(last) <= 20, "{last} trials started by 20 runs");
    // A 108-byte telemetry frame survives this line about 14% of the time.
    assert!(telemetry > 10, "{telemetry} telemetry frames");
}
