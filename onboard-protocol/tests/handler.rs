//! The robot-side handler, driven frame by frame: the motion table, atomic
//! uploads, dedup, trials, the watchdog, falls, lockstep, and bad input.

mod support;

use fuzzy_nostd::{Behaviour, Controller, JointTargets, WalkController, WalkParams};
use onboard_protocol::wire::Message;
use onboard_protocol::{
    ErrorCode, Frame, Handler, HandlerConfig, Hash64, MAX_FRAME, Request, Response, Sensors,
    TrialEnd, Values, frame, params_hash,
};
use support::examples::{kick, walk};
use support::{TestBody, request, responses};

/// A handler, a body and a sequence counter.
struct Bench {
    handler: Handler,
    body: TestBody,
    seq: u16,
    now: u32,
}

impl Bench {
    fn new() -> Self {
        Bench {
            handler: Handler::new(HandlerConfig::DEFAULT),
            body: TestBody::default(),
            seq: 0,
            now: 0,
        }
    }

    /// Feeds raw bytes; returns every reply.
    fn feed(&mut self, bytes: &[u8]) -> Vec<Frame<Response>> {
        let mut out = Vec::new();
        self.handler.receive(bytes, self.now, &mut self.body, |f| {
            out.extend_from_slice(f)
        });
        responses(&out)
    }

    /// Sends one request with a new sequence number; returns its one reply.
    fn ask(&mut self, req: Request) -> Response {
        self.seq += 1;
        let mut replies = self.feed(&request(self.seq, &req));
        assert_eq!(replies.len(), 1, "one reply to {req:?}");
        let reply = replies.remove(0);
        assert_eq!(reply.seq, self.seq, "the reply acknowledges the request");
        reply.message
    }

    /// One tick; returns the targets and the push, if any.
    fn tick(&mut self) -> (Option<JointTargets>, Option<Response>) {
        let mut out = [0u8; MAX_FRAME];
        let tick = self.handler.tick(self.now, &mut self.body, &mut out);
        let push = responses(&out[..tick.frame]).pop().map(|f| f.message);
        (tick.targets, push)
    }
}

fn upload(slot: u8, behaviour: Behaviour, values: &[f32], commit: bool) -> Request {
    Request::Upload {
        slot,
        behaviour,
        values: Values::from_slice(values).unwrap(),
        hash: params_hash(behaviour, values),
        commit,
    }
}

fn error(code: ErrorCode) -> Response {
    Response::Error(code)
}

/// Upload, list, download and erase.
#[test]
fn upload_list_download_erase() {
    let mut b = Bench::new();
    let walk_hash = params_hash(Behaviour::Walk, &walk());
    assert_eq!(
        b.ask(upload(3, Behaviour::Walk, &walk(), true)),
        Response::Uploaded {
            slot: 3,
            hash: walk_hash,
            committed: true
        }
    );
    let Response::Table { capacity, slots } = b.ask(Request::List) else {
        panic!("not a table")
    };
    assert_eq!(capacity, 8);
    assert_eq!(slots.len(), 1);
    assert_eq!((slots[0].slot, slots[0].hash), (3, walk_hash));
    let Response::Params { values, hash, .. } = b.ask(Request::Download { slot: 3 }) else {
        panic!("not params")
    };
    assert_eq!(values.as_slice(), walk().as_slice());
    assert_eq!(hash, walk_hash);
    assert_eq!(
        b.ask(Request::Erase { slot: 3 }),
        Response::Erased { slot: 3 }
    );
    assert_eq!(
        b.ask(Request::Download { slot: 3 }),
        error(ErrorCode::SlotEmpty { slot: 3 })
    );
}

/// A restored set (a board's table from storage) is a committed set like an
/// uploaded one: listed, downloadable, runnable; a slot past the table is
/// refused.
#[test]
fn restored_sets_are_committed_sets() {
    let mut b = Bench::new();
    let hash = params_hash(Behaviour::Walk, &walk());
    let entry = onboard_protocol::SlotEntry::new(Behaviour::Walk, &walk(), hash).unwrap();
    assert_eq!(b.handler.restore(6, entry.clone()), Ok(()));
    assert_eq!(
        b.handler.restore(8, entry),
        Err(ErrorCode::SlotOutOfRange {
            slot: 8,
            capacity: 8
        })
    );
    let Response::Params {
        values, hash: h, ..
    } = b.ask(Request::Download { slot: 6 })
    else {
        panic!("not params")
    };
    assert_eq!((values.as_slice(), h), (walk().as_slice(), hash));
    assert!(matches!(
        b.ask(Request::Run {
            slot: 6,
            duration_ms: 100,
            telemetry_every: 0,
            lockstep: false
        }),
        Response::TrialStarted { .. }
    ));
}

/// A staged set is not runnable until committed, and a commit with another
/// hash leaves the slot as it was.
#[test]
fn staged_sets_change_nothing_until_committed() {
    let mut b = Bench::new();
    b.ask(upload(0, Behaviour::Walk, &walk(), true));
    let kick_hash = params_hash(Behaviour::Kick, &kick());
    assert_eq!(
        b.ask(upload(0, Behaviour::Kick, &kick(), false)),
        Response::Uploaded {
            slot: 0,
            hash: kick_hash,
            committed: false
        }
    );
    assert_eq!(
        b.handler.table().get(0).unwrap().unwrap().behaviour(),
        Behaviour::Walk
    );
    assert_eq!(
        b.ask(Request::Commit {
            slot: 0,
            hash: Hash64(1)
        }),
        error(ErrorCode::HashMismatch {
            sent: Hash64(1),
            computed: kick_hash
        })
    );
    assert_eq!(
        b.handler.table().get(0).unwrap().unwrap().behaviour(),
        Behaviour::Walk
    );
    assert!(matches!(
        b.ask(Request::Commit {
            slot: 0,
            hash: kick_hash
        }),
        Response::Uploaded {
            committed: true,
            ..
        }
    ));
    assert_eq!(
        b.handler.table().get(0).unwrap().unwrap().behaviour(),
        Behaviour::Kick
    );
    assert_eq!(
        b.ask(Request::Commit {
            slot: 0,
            hash: kick_hash
        }),
        error(ErrorCode::NothingStaged { slot: 0 })
    );
}

/// Refused uploads name what is wrong and leave the slot as it was.
#[test]
fn refused_uploads_leave_the_slot_alone() {
    let mut b = Bench::new();
    b.ask(upload(1, Behaviour::Walk, &walk(), true));
    let before = b.handler.table().get(1).unwrap().cloned();

    let mut bad = walk();
    let (gain, _) = fuzzy_nostd::WalkParams::SCHEMA.find("gain").unwrap();
    bad[gain] = 99.0; // [0.5, 40]
    assert_eq!(
        b.ask(upload(1, Behaviour::Walk, &bad, true)),
        error(ErrorCode::ParameterOutOfBounds {
            index: gain as u8,
            value: 99.0
        })
    );
    bad[gain] = f32::NAN;
    assert_eq!(
        b.ask(upload(1, Behaviour::Walk, &bad, true)),
        error(ErrorCode::ParameterNotFinite { index: gain as u8 })
    );
    assert_eq!(
        b.ask(upload(1, Behaviour::Walk, &kick(), true)),
        error(ErrorCode::WrongParameterCount {
            expected: fuzzy_nostd::WalkParams::LEN as u8,
            found: kick().len() as u8
        })
    );
    let mut wrong_hash = upload(1, Behaviour::Walk, &walk(), true);
    if let Request::Upload { hash, values, .. } = &mut wrong_hash {
        values[0] = 0.11; // damaged after the host hashed it
        *hash = params_hash(Behaviour::Walk, &walk());
    }
    assert!(matches!(
        b.ask(wrong_hash),
        Response::Error(ErrorCode::HashMismatch { .. })
    ));
    assert_eq!(
        b.ask(upload(8, Behaviour::Walk, &walk(), true)),
        error(ErrorCode::SlotOutOfRange {
            slot: 8,
            capacity: 8
        })
    );
    assert_eq!(b.handler.table().get(1).unwrap().cloned(), before);
}

/// A repeated request (same seq, same bytes) is answered from the cache:
/// the trial is not started twice; the same seq with other bytes is new.
#[test]
fn repeated_requests_run_once() {
    let mut b = Bench::new();
    b.ask(upload(0, Behaviour::Walk, &walk(), true));
    let run = request(
        50,
        &Request::Run {
            slot: 0,
            duration_ms: 1000,
            telemetry_every: 0,
            lockstep: false,
        },
    );
    let first = b.feed(&run);
    b.tick();
    b.tick();
    let again = b.feed(&run);
    assert_eq!(first, again);
    assert!(matches!(
        first[0].message,
        Response::TrialStarted {
            trial: 1,
            ticks: 100
        }
    ));
    assert_eq!(
        b.handler.trial(),
        Some((1, 2)),
        "still the first trial, not restarted"
    );
    assert_eq!(b.handler.stats().duplicates, 1);

    // The same sequence number with another request is not a repeat.
    let other = b.feed(&request(50, &Request::Heartbeat));
    assert_eq!(
        other[0].message,
        Response::Alive {
            trial: Some(1),
            tick: 2
        }
    );
    // Hello clears the cache: a new session may reuse numbers.
    b.feed(&request(1, &Request::Hello));
}

/// Walking trial: the targets are the controller's own, telemetry arrives,
/// the report counts the ticks and carries the tracker position.
#[test]
fn a_trial_runs_the_controller_of_its_slot() {
    let mut b = Bench::new();
    b.body.end_position = Some([0.4, 0.01]);
    b.ask(upload(2, Behaviour::Walk, &walk(), true));
    assert_eq!(
        b.ask(Request::Run {
            slot: 2,
            duration_ms: 200,
            telemetry_every: 5,
            lockstep: false
        }),
        Response::TrialStarted {
            trial: 1,
            ticks: 20
        }
    );
    let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
    let mut state = controller.initial_state();
    let mut telemetry = 0;
    for tick in 1..=20 {
        b.now += 10;
        let (targets, push) = b.tick();
        let expected = controller.step(&mut state, tick as f32 * 0.01, 0.01);
        assert_eq!(targets, Some(expected), "tick {tick}");
        if let Some(Response::Telemetry(t)) = push {
            assert_eq!(t.tick, tick);
            assert_eq!(&t.targets, expected.as_array());
            telemetry += 1;
        }
    }
    assert_eq!(telemetry, 4);
    b.now += 10;
    let (targets, push) = b.tick();
    assert_eq!(targets, Some(JointTargets::STANDING));
    let Some(Response::Finished(report)) = push else {
        panic!("no report: {push:?}")
    };
    assert_eq!(report.ticks, 20);
    assert_eq!(report.end, TrialEnd::Completed);
    assert_eq!(report.end_position, Some([0.4, 0.01]));
    assert_eq!(b.ask(Request::Report), Response::Report(Some(report)));
    assert_eq!(b.tick(), (None, None), "idle afterwards");
}

/// Without heartbeats the trial stops in the safe pose.
#[test]
fn the_watchdog_stops_a_trial_without_heartbeats() {
    let mut b = Bench::new();
    b.ask(upload(0, Behaviour::Kick, &kick(), true));
    b.ask(Request::Run {
        slot: 0,
        duration_ms: 10_000,
        telemetry_every: 0,
        lockstep: false,
    });
    for _ in 0..50 {
        b.now += 10;
        assert!(b.tick().0.is_some());
    }
    b.ask(Request::Heartbeat); // at 500 ms
    let mut stopped_at = None;
    for _ in 0..200 {
        b.now += 10;
        if let (Some(t), Some(Response::Finished(report))) = b.tick() {
            assert_eq!(t, JointTargets::STANDING);
            assert_eq!(report.end, TrialEnd::Watchdog);
            stopped_at = Some(b.now);
            break;
        }
    }
    assert_eq!(stopped_at, Some(1510), "1 s after the last heartbeat");
    assert_eq!(b.handler.trial(), None);
}

/// A sustained tilt ends the trial as a fall; a short one does not.
#[test]
fn a_fall_ends_the_trial() {
    let mut b = Bench::new();
    b.ask(upload(0, Behaviour::Walk, &walk(), true));
    b.ask(Request::Run {
        slot: 0,
        duration_ms: 1000,
        telemetry_every: 0,
        lockstep: false,
    });
    b.body.accel = [9.0, 0.0];
    for _ in 0..4 {
        assert_ne!(b.tick().0, Some(JointTargets::STANDING));
    }
    b.body.accel = [0.0, 0.0];
    b.tick();
    b.body.accel = [0.0, -8.0];
    for _ in 0..4 {
        b.tick();
    }
    let (targets, push) = b.tick();
    assert_eq!(targets, Some(JointTargets::STANDING));
    let Some(Response::Finished(report)) = push else {
        panic!("no report")
    };
    assert!(report.fallen());
    assert_eq!(report.ticks, 9);
}

/// Stop: the safe pose at once, and the report follows.
#[test]
fn stop_goes_to_the_safe_pose_at_once() {
    let mut b = Bench::new();
    b.ask(upload(0, Behaviour::Walk, &walk(), true));
    b.ask(Request::Run {
        slot: 0,
        duration_ms: 1000,
        telemetry_every: 0,
        lockstep: false,
    });
    b.tick();
    b.seq += 1;
    let mut out = [0u8; MAX_FRAME];
    let stop = request(b.seq, &Request::Stop);
    let fed = b.handler.feed(&stop, 0, &mut b.body, &mut out);
    assert_eq!(fed.targets, Some(JointTargets::STANDING));
    assert_eq!(
        responses(&out[..fed.reply])[0].message,
        Response::Stopped { trial: Some(1) }
    );
    let (targets, push) = b.tick();
    assert_eq!(targets, None);
    assert!(matches!(
        push,
        Some(Response::Finished(r)) if r.end == TrialEnd::Stopped && r.ticks == 1
    ));
    assert_eq!(b.ask(Request::Stop), Response::Stopped { trial: None });
}

/// Lockstep: one controller step per exchange, the same targets as the
/// controller itself, and a retried step is not stepped twice.
#[test]
fn lockstep_steps_once_per_exchange() {
    let mut b = Bench::new();
    b.ask(upload(0, Behaviour::Walk, &walk(), true));
    assert_eq!(
        b.ask(Request::HilStep(Sensors::default())),
        error(ErrorCode::NotRunning)
    );
    assert_eq!(
        b.ask(Request::Run {
            slot: 0,
            duration_ms: 50,
            telemetry_every: 0,
            lockstep: true
        }),
        Response::TrialStarted { trial: 1, ticks: 5 }
    );
    let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
    let mut state = controller.initial_state();
    for tick in 1..=5u32 {
        // Ticks of the robot's own clock do not step a lockstep trial.
        assert_eq!(b.tick(), (None, None));
        b.seq += 1;
        let frame = request(b.seq, &Request::HilStep(Sensors::default()));
        let first = b.feed(&frame);
        let retry = b.feed(&frame);
        assert_eq!(first, retry);
        let expected = controller.step(&mut state, tick as f32 * 0.01, 0.01);
        assert_eq!(
            first[0].message,
            Response::Targets {
                tick,
                targets: *expected.as_array(),
                running: tick < 5
            }
        );
    }
    assert_eq!(
        b.ask(Request::HilStep(Sensors::default())),
        error(ErrorCode::NotRunning)
    );
    let Response::Report(Some(report)) = b.ask(Request::Report) else {
        panic!("no report")
    };
    assert_eq!((report.ticks, report.end), (5, TrialEnd::Completed));
}

/// Runs that cannot start say why.
#[test]
fn run_refusals() {
    let mut b = Bench::new();
    let run = |slot, duration_ms| Request::Run {
        slot,
        duration_ms,
        telemetry_every: 0,
        lockstep: false,
    };
    assert_eq!(b.ask(run(0, 1000)), error(ErrorCode::SlotEmpty { slot: 0 }));
    assert_eq!(
        b.ask(run(9, 1000)),
        error(ErrorCode::SlotOutOfRange {
            slot: 9,
            capacity: 8
        })
    );
    b.ask(upload(0, Behaviour::Walk, &walk(), true));
    assert_eq!(
        b.ask(run(0, 0)),
        error(ErrorCode::BadDuration { max_ms: 120_000 })
    );
    assert_eq!(
        b.ask(run(0, 120_001)),
        error(ErrorCode::BadDuration { max_ms: 120_000 })
    );
    assert!(matches!(b.ask(run(0, 1000)), Response::TrialStarted { .. }));
    assert_eq!(b.ask(run(0, 1000)), error(ErrorCode::Busy { trial: 1 }));
}

/// Garbage, truncated frames, wrong CRCs, unknown messages, oversize
/// frames, malformed bodies and other versions: each is dropped and counted
/// or answered with an error, and the next request is answered.
#[test]
fn bad_input_is_dropped_or_refused_and_the_robot_answers_on() {
    let mut b = Bench::new();
    let hello = request(1, &Request::Hello);

    // Garbage, then a delimiter.
    assert!(b.feed(&[0x55, 0x13, 0x99, 0xff, 0x00]).is_empty());
    // A truncated frame (the end of a frame missing), ended by the next one's delimiter.
    let upload_frame = request(2, &upload(0, Behaviour::Walk, &walk(), true));
    assert!(b.feed(&upload_frame[..40]).is_empty());
    assert!(b.feed(&[0x00]).is_empty());
    // A wrong CRC.
    let mut raw = [0u8; MAX_FRAME];
    let len = frame::encode_raw(3, &Request::List, &mut raw).unwrap();
    raw[len - 1] ^= 0x40;
    let mut wire = [0u8; MAX_FRAME];
    let n = frame::stuff(&raw[..len], &mut wire).unwrap();
    assert!(b.feed(&wire[..n]).is_empty());
    // An unknown message id (with a CRC that would be right for seed 0).
    let unknown = [1u8, 4, 0, 99];
    let crc = frame::frame_crc(&unknown, 0).to_le_bytes();
    let raw: Vec<u8> = unknown.iter().chain(&crc).copied().collect();
    let n = frame::stuff(&raw, &mut wire).unwrap();
    assert!(b.feed(&wire[..n]).is_empty());
    // An oversize frame.
    assert!(b.feed(&[0x42; 600]).is_empty());
    assert!(b.feed(&[0x00]).is_empty());
    assert_eq!(b.feed(&hello).len(), 1, "answers after an oversize frame");

    // A malformed body with a valid CRC: trailing bytes after a `list`.
    let body = [1u8, 5, 0, Request::List.id(), 0x07];
    let crc = frame::frame_crc(&body, Request::SEEDS[5]).to_le_bytes();
    let raw: Vec<u8> = body.iter().chain(&crc).copied().collect();
    let n = frame::stuff(&raw, &mut wire).unwrap();
    assert_eq!(b.feed(&wire[..n])[0].message, error(ErrorCode::Malformed));
    // Another protocol version.
    let len = frame::encode_raw_version(9, 6, &Request::List, &mut raw_buf()).unwrap();
    let mut raw = raw_buf();
    frame::encode_raw_version(9, 6, &Request::List, &mut raw).unwrap();
    let n = frame::stuff(&raw[..len], &mut wire).unwrap();
    assert_eq!(
        b.feed(&wire[..n])[0].message,
        error(ErrorCode::UnsupportedVersion { supported: 1 })
    );
    // ... but Hello of another version is answered with Info.
    let len = frame::encode_raw_version(9, 7, &Request::Hello, &mut raw).unwrap();
    let n = frame::stuff(&raw[..len], &mut wire).unwrap();
    assert!(matches!(b.feed(&wire[..n])[0].message, Response::Info(_)));

    let stats = b.handler.stats();
    assert_eq!(stats.corrupt, 3, "garbage, truncated, wrong CRC: {stats:?}");
    assert_eq!(stats.unknown, 1);
    assert_eq!(stats.oversize, 1);
    assert_eq!(stats.malformed, 1);
    assert_eq!(stats.wrong_version, 1);
    assert!(matches!(b.ask(Request::List), Response::Table { .. }));
}

fn raw_buf() -> [u8; MAX_FRAME] {
    [0; MAX_FRAME]
}

/// Replies come out one per frame however the input is chunked.
#[test]
fn any_chunking_gives_the_same_replies() {
    let mut stream = Vec::new();
    for (seq, req) in [
        Request::Hello,
        upload(0, Behaviour::Walk, &walk(), true),
        Request::List,
        Request::Download { slot: 0 },
    ]
    .iter()
    .enumerate()
    {
        stream.extend(request(seq as u16 + 1, req));
    }
    let whole = Bench::new().feed(&stream);
    assert_eq!(whole.len(), 4);
    for chunk in [1, 2, 7, 64] {
        let mut b = Bench::new();
        let mut replies = Vec::new();
        for piece in stream.chunks(chunk) {
            replies.extend(b.feed(piece));
        }
        assert_eq!(replies, whole, "chunks of {chunk}");
    }
}

/// A body that records which trials it was told about.
#[derive(Debug, Default)]
struct StartBody {
    started: Vec<Behaviour>,
}

impl onboard_protocol::Body for StartBody {
    fn accelerometer(&mut self) -> [f32; 2] {
        [0.0, 0.0]
    }

    fn trial_started(&mut self, behaviour: Behaviour) {
        self.started.push(behaviour);
    }
}

/// The body hears of every trial on the robot's clock before its first
/// tick, with the slot's behaviour; not of lockstep trials, refused runs or
/// repeated requests.
#[test]
fn the_body_is_told_when_a_trial_starts() {
    let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
    let mut body = StartBody::default();
    let mut out = Vec::new();
    let mut send = |seq: u16, req: &Request, body: &mut StartBody| {
        let frame = request(seq, req);
        handler.receive(&frame, 0, body, |f| out.extend_from_slice(f));
        let mut out = [0u8; MAX_FRAME];
        handler.tick(0, body, &mut out);
    };
    send(1, &upload(0, Behaviour::Walk, &walk(), true), &mut body);
    send(2, &upload(1, Behaviour::Kick, &kick(), true), &mut body);
    let run = |slot, lockstep| Request::Run {
        slot,
        duration_ms: 10,
        telemetry_every: 0,
        lockstep,
    };
    send(3, &run(1, false), &mut body);
    assert_eq!(body.started, [Behaviour::Kick]);
    send(3, &run(1, false), &mut body);
    assert_eq!(body.started, [Behaviour::Kick], "a retry starts nothing");
    send(4, &run(5, false), &mut body);
    send(5, &run(0, true), &mut body);
    send(6, &Request::Stop, &mut body);
    send(7, &run(0, false), &mut body);
    assert_eq!(body.started, [Behaviour::Kick, Behaviour::Walk]);
}
