//! One named example of every message, shared by the pinned-bytes test, the
//! `docs/protocol.md` check and the `wire` bench.

#![allow(dead_code)]

use fuzzy_nostd::{Behaviour, JointTargets, KickParams, WalkParams};
use onboard_protocol::wire::{Message, SlotSummary};
use onboard_protocol::{
    ErrorCode, FirmwareVersion, Hash64, Info, MAX_FRAME, Request, Response, SchemaInfo, Sensors,
    Stats, Telemetry, TrialEnd, TrialReport, Values, frame, params_hash,
};

/// A message of either direction.
#[derive(Debug, Clone, PartialEq)]
pub enum Message2 {
    /// Host to robot.
    Request(Request),
    /// Robot to host.
    Response(Response),
}

/// A named example: its sequence number and message.
#[derive(Debug, Clone)]
pub struct Example {
    /// The name used in `docs/protocol.md` (`request.upload_walk`).
    pub name: &'static str,
    /// The sequence number.
    pub seq: u16,
    /// The message.
    pub message: Message2,
}

impl Example {
    /// The frame on the wire.
    pub fn wire(&self) -> Vec<u8> {
        let mut out = [0u8; MAX_FRAME];
        let len = match &self.message {
            Message2::Request(m) => frame::encode(self.seq, m, &mut out),
            Message2::Response(m) => frame::encode(self.seq, m, &mut out),
        }
        .expect("every example fits a frame");
        out[..len].to_vec()
    }

    /// The raw frame (before COBS).
    pub fn raw(&self) -> Vec<u8> {
        let mut out = [0u8; MAX_FRAME];
        let len = match &self.message {
            Message2::Request(m) => frame::encode_raw(self.seq, m, &mut out),
            Message2::Response(m) => frame::encode_raw(self.seq, m, &mut out),
        }
        .expect("every example fits a frame");
        out[..len].to_vec()
    }

    /// The message id.
    pub fn id(&self) -> u8 {
        match &self.message {
            Message2::Request(m) => m.id(),
            Message2::Response(m) => m.id(),
        }
    }
}

/// Lowercase hex, bytes separated by spaces.
pub fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn values(v: &[f32]) -> Values {
    Values::from_slice(v).unwrap()
}

/// The walking controller's default set (today's schema).
pub fn walk() -> Vec<f32> {
    WalkParams::DEFAULT.to_array().to_vec()
}

/// The kicking controller's default set (today's schema).
pub fn kick() -> Vec<f32> {
    KickParams::DEFAULT.to_array().to_vec()
}

/// A 15-value set for the pinned examples: fixed here, so that the pinned
/// bytes show changes of the wire format, not of `fuzzy-nostd`'s schemas.
pub const EXAMPLE_WALK: [f32; 15] = [
    0.1, 0.8, 0.05, 0.03, 0.05, 6.0, 0.0, 0.0, 0.05, 0.12, -0.04, -0.08, 0.02, 0.08, 0.2,
];

/// A 22-value set for the pinned examples.
pub const EXAMPLE_KICK: [f32; 22] = [
    0.12, 0.5, 0.05, 0.04, 0.05, 8.0, 10.0, 0.1, 0.05, 0.15, -0.2, 0.5, 0.0, 0.5, 0.05, 0.0, -0.2,
    0.0, 0.1, -0.3, 0.0, 0.3,
];

/// The example hashes (illustrative, not tied to today's schema).
pub const EXAMPLE_WALK_HASH: Hash64 = Hash64(0xf5d7_1bc8_ddda_2dee);
/// See [`EXAMPLE_WALK_HASH`].
pub const EXAMPLE_KICK_HASH: Hash64 = Hash64(0x5636_f88a_687f_c21f);

fn report() -> TrialReport {
    TrialReport {
        trial: 1,
        slot: 0,
        ticks: 1000,
        end: TrialEnd::Completed,
        end_position: Some([0.5, -0.02]),
    }
}

fn targets() -> [f32; 22] {
    let mut t = *JointTargets::STANDING.as_array();
    t[0] = 0.1;
    t[4] = 0.12;
    t[10] = -0.04;
    t
}

/// Every example, requests first; each message kind appears at least once.
pub fn all() -> Vec<Example> {
    use Message2::{Request as Q, Response as R};
    let walk_hash = EXAMPLE_WALK_HASH;
    let kick_hash = EXAMPLE_KICK_HASH;
    let ex = |name, seq, message| Example { name, seq, message };
    vec![
        ex("request.hello", 1, Q(Request::Hello)),
        ex(
            "request.upload_walk",
            2,
            Q(Request::Upload {
                slot: 0,
                behaviour: Behaviour::Walk,
                values: values(&EXAMPLE_WALK),
                hash: walk_hash,
                commit: true,
            }),
        ),
        ex(
            "request.upload_kick",
            3,
            Q(Request::Upload {
                slot: 1,
                behaviour: Behaviour::Kick,
                values: values(&EXAMPLE_KICK),
                hash: kick_hash,
                commit: false,
            }),
        ),
        ex(
            "request.commit",
            4,
            Q(Request::Commit {
                slot: 1,
                hash: kick_hash,
            }),
        ),
        ex("request.download", 5, Q(Request::Download { slot: 0 })),
        ex("request.erase", 6, Q(Request::Erase { slot: 2 })),
        ex("request.list", 7, Q(Request::List)),
        ex(
            "request.run",
            8,
            Q(Request::Run {
                slot: 0,
                duration_ms: 10_000,
                telemetry_every: 10,
                lockstep: false,
            }),
        ),
        ex("request.stop", 9, Q(Request::Stop)),
        ex("request.heartbeat", 10, Q(Request::Heartbeat)),
        ex(
            "request.hil_step",
            11,
            Q(Request::HilStep(Sensors {
                accel: [0.5, -0.25],
            })),
        ),
        ex("request.report", 12, Q(Request::Report)),
        ex("request.stats", 13, Q(Request::Stats)),
        ex(
            "response.info",
            1,
            R(Response::Info(Info {
                protocol: 1,
                firmware: FirmwareVersion {
                    major: 0,
                    minor: 1,
                    patch: 0,
                },
                schemas: [
                    SchemaInfo {
                        behaviour: Behaviour::Walk,
                        hash: Hash64(0x0123_4567_89ab_cdef),
                        params: 15,
                    },
                    SchemaInfo {
                        behaviour: Behaviour::Kick,
                        hash: Hash64(0xfedc_ba98_7654_3210),
                        params: 22,
                    },
                ],
                slots: 8,
                max_frame: 256,
                period_us: 10_000,
                watchdog_ms: 1_000,
                max_trial_ms: 120_000,
            })),
        ),
        ex(
            "response.uploaded",
            2,
            R(Response::Uploaded {
                slot: 0,
                hash: walk_hash,
                committed: true,
            }),
        ),
        ex(
            "response.params",
            5,
            R(Response::Params {
                slot: 0,
                behaviour: Behaviour::Walk,
                values: values(&EXAMPLE_WALK),
                hash: walk_hash,
            }),
        ),
        ex("response.erased", 6, R(Response::Erased { slot: 2 })),
        ex(
            "response.table",
            7,
            R(Response::Table {
                capacity: 8,
                slots: [
                    SlotSummary {
                        slot: 0,
                        behaviour: Behaviour::Walk,
                        hash: walk_hash,
                    },
                    SlotSummary {
                        slot: 1,
                        behaviour: Behaviour::Kick,
                        hash: kick_hash,
                    },
                ]
                .into_iter()
                .collect(),
            }),
        ),
        ex(
            "response.trial_started",
            8,
            R(Response::TrialStarted {
                trial: 1,
                ticks: 1000,
            }),
        ),
        ex(
            "response.stopped",
            9,
            R(Response::Stopped { trial: Some(1) }),
        ),
        ex(
            "response.alive",
            10,
            R(Response::Alive {
                trial: Some(1),
                tick: 420,
            }),
        ),
        ex(
            "response.targets",
            11,
            R(Response::Targets {
                tick: 1,
                targets: targets(),
                running: true,
            }),
        ),
        ex("response.report", 12, R(Response::Report(Some(report())))),
        ex(
            "response.stats",
            13,
            R(Response::Stats(Stats {
                frames: 1234,
                corrupt: 5,
                oversize: 1,
                unknown: 0,
                malformed: 0,
                wrong_version: 0,
                duplicates: 3,
            })),
        ),
        ex(
            "response.error",
            2,
            R(Response::Error(ErrorCode::ParameterOutOfBounds {
                index: 5,
                value: 99.0,
            })),
        ),
        ex(
            "response.telemetry",
            1,
            R(Response::Telemetry(Telemetry {
                trial: 1,
                tick: 10,
                targets: targets(),
                accel: [0.25, -0.5],
            })),
        ),
        ex("response.finished", 2, R(Response::Finished(report()))),
    ]
}

/// The example called `name`.
pub fn get(name: &str) -> Example {
    all()
        .into_iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("no example {name}"))
}

/// A hash for tests.
pub fn hash_of(behaviour: Behaviour, values: &[f32]) -> Hash64 {
    params_hash(behaviour, values)
}
