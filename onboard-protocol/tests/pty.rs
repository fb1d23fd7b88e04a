//! The host client over a real pseudo-terminal, opened by path with
//! `serialport` (default features off), against the handler serving the
//! other end in real time: what `gaitlab robot emulate` will do.

#![cfg(unix)]

mod support;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use fuzzy_nostd::Behaviour;
use onboard_protocol::{Handler, HandlerConfig, TrialEnd};
use serialport::{SerialPort, TTYPort};
use support::TestBody;
use support::examples::{kick, walk};

/// Serves `port` with a handler until `stop` is set.
fn serve(mut port: TTYPort, stop: Arc<AtomicBool>) -> usize {
    port.set_timeout(Duration::from_millis(2)).unwrap();
    let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
    let mut body = TestBody {
        accel: [0.1, 0.0],
        end_position: Some([0.25, 0.0]),
    };
    let mut driven = 0;
    onboard_protocol::host::serve(
        &mut port,
        &mut handler,
        &mut body,
        |_, targets| driven += usize::from(targets.is_some()),
        || !stop.load(Ordering::Relaxed),
    )
    .unwrap();
    driven
}

#[test]
fn upload_read_back_and_run_over_a_pseudo_terminal() {
    let (robot_end, host_end) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = host_end.name().expect("the pty has a path");
    let stop = Arc::new(AtomicBool::new(false));
    let robot = {
        let stop = stop.clone();
        std::thread::spawn(move || serve(robot_end, stop))
    };

    let mut client = onboard_protocol::host::open(&path, 115_200).expect("open the pty by path");
    let info = client.info().unwrap();
    assert_eq!(info.slots, 8);
    let hash = client.upload(4, Behaviour::Kick, &kick()).unwrap();
    client.upload(0, Behaviour::Walk, &walk()).unwrap();
    let back = client.download(4).unwrap();
    assert_eq!(
        (back.behaviour(), back.values(), back.hash()),
        (Behaviour::Kick, kick().as_slice(), hash)
    );
    let mut telemetry = 0;
    let report = client.run(4, 0.3, |_| telemetry += 1).unwrap();
    assert_eq!((report.end, report.ticks), (TrialEnd::Completed, 30));
    assert_eq!(report.end_position, Some([0.25, 0.0]));
    assert_eq!(telemetry, 3);
    assert_eq!(client.list().unwrap().len(), 2);

    stop.store(true, Ordering::Relaxed);
    assert_eq!(
        robot.join().unwrap(),
        31,
        "30 controller ticks and the safe pose"
    );
    drop(host_end);
}

/// `Pace::Fast` runs a trial's ticks as fast as the body allows: a 5-s
/// trial ends well before 5 s, with every tick, every telemetry frame, and
/// the robot still answering between batches.
#[test]
fn a_fast_paced_robot_runs_a_trial_quickly() {
    let (mut robot_end, host_end) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = host_end.name().expect("the pty has a path");
    let stop = Arc::new(AtomicBool::new(false));
    let robot = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            robot_end.set_timeout(Duration::from_millis(2)).unwrap();
            let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
            let mut body = TestBody::default();
            let mut driven = 0;
            onboard_protocol::host::serve_paced(
                &mut robot_end,
                &mut handler,
                &mut body,
                onboard_protocol::host::Pace::Fast,
                |_, targets| driven += usize::from(targets.is_some()),
                || !stop.load(Ordering::Relaxed),
            )
            .unwrap();
            driven
        })
    };

    let mut client = onboard_protocol::host::open(&path, 115_200).unwrap();
    client.info().unwrap();
    client.upload(1, Behaviour::Walk, &walk()).unwrap();
    let started = std::time::Instant::now();
    let mut telemetry = 0;
    let report = client.run(1, 5.0, |_| telemetry += 1).unwrap();
    let elapsed = started.elapsed();
    assert_eq!((report.end, report.ticks), (TrialEnd::Completed, 500));
    assert_eq!(telemetry, 50);
    assert!(elapsed < Duration::from_secs(2), "took {elapsed:?}");
    // Idle again: no backlog of ticks, and it answers at once.
    assert_eq!(client.heartbeat().unwrap(), None);

    stop.store(true, Ordering::Relaxed);
    assert_eq!(robot.join().unwrap(), 501, "500 ticks and the safe pose");
    drop(host_end);
}

/// A port another program holds is reported as busy (with what to check),
/// not as missing; a path with nothing there is missing.
#[test]
fn a_port_in_use_is_busy_not_missing() {
    let (_robot_end, host_end) = TTYPort::pair().expect("a pseudo-terminal pair");
    let path = host_end.name().expect("the pty has a path");
    let _first = onboard_protocol::host::open(&path, 115_200).expect("the first open");
    let Err(busy) = onboard_protocol::host::open(&path, 115_200) else {
        panic!("a second open of {path} succeeded");
    };
    assert!(
        matches!(busy, onboard_protocol::Error::OpenPort { .. }),
        "{busy}"
    );
    assert!(
        busy.to_string().contains("no other program holds it"),
        "{busy}"
    );
    let Err(missing) = onboard_protocol::host::open("/nonexistent/tty", 115_200) else {
        panic!("opened a port that does not exist");
    };
    assert!(
        matches!(missing, onboard_protocol::Error::NoSuchPort { .. }),
        "{missing}"
    );
}
