//! The wire format: pinned bytes of every message, the layout seeds,
//! proptest round trips, and the size bound.

mod support;

use fuzzy_nostd::{Behaviour, JOINT_COUNT};
use onboard_protocol::wire::{Message, REQUEST_LAYOUTS, RESPONSE_LAYOUTS, SlotSummary};
use onboard_protocol::{
    ErrorCode, Frame, FrameReader, Hash64, MAX_FRAME, MAX_PARAMS, MAX_SLOTS, Request, Response,
    Sensors, Stats, Telemetry, TrialEnd, TrialReport, Values, frame,
};
use proptest::prelude::*;
use support::examples::{self, Message2, hex};

/// The exact frame bytes of every example. Any change to the wire format
/// shows here: if it is intended, bump `PROTOCOL_VERSION`, update the layout
/// text of the changed message, these bytes and `docs/protocol.md`.
const PINNED: &[(&str, &str)] = &[
    ("request.hello", "03 01 01 01 05 23 79 d8 16 00"),
    (
        "request.upload_walk",
        "03 01 02 02 01 01 16 0f cd cc cc 3d cd cc 4c 3f cd cc 4c 3d 8f c2 f5 3c cd cc 4c 3d 01 03 c0 40 01 01 01 01 01 01 01 2a cd cc 4c 3d 8f c2 f5 3d 0a d7 23 bd 0a d7 a3 bd 0a d7 a3 3c 0a d7 a3 3d cd cc 4c 3e ee 2d da dd c8 1b d7 f5 01 a0 72 60 d2 00",
    ),
    (
        "request.upload_kick",
        "03 01 03 09 01 01 01 16 8f c2 f5 3d 01 01 0e 3f cd cc 4c 3d 0a d7 23 3d cd cc 4c 3d 01 01 02 41 01 13 20 41 cd cc cc 3d cd cc 4c 3d 9a 99 19 3e cd cc 4c be 01 01 02 3f 01 01 01 01 01 01 06 3f cd cc 4c 3d 01 01 01 05 cd cc 4c be 01 01 01 09 cd cc cc 3d 9a 99 99 be 01 01 01 0d 9a 99 99 3e 1f c2 7f 68 8a f8 36 56 05 65 54 37 c9 00",
    ),
    (
        "request.commit",
        "03 01 04 0f 02 01 1f c2 7f 68 8a f8 36 56 e4 74 41 1b 00",
    ),
    ("request.download", "03 01 05 02 03 05 18 45 95 d3 00"),
    ("request.erase", "03 01 06 07 04 02 88 8b 21 d2 00"),
    ("request.list", "03 01 07 06 05 2d 9c d0 ed 00"),
    (
        "request.run",
        "03 01 08 02 06 04 90 4e 0a 05 f8 a5 ae 11 00",
    ),
    ("request.stop", "03 01 09 06 07 07 65 02 77 00"),
    ("request.heartbeat", "03 01 0a 06 08 ae 46 92 9b 00"),
    (
        "request.hil_step",
        "03 01 0b 02 09 01 01 02 3f 01 07 80 be c0 a7 28 6e 00",
    ),
    ("request.report", "03 01 0c 06 0a fd 19 c3 48 00"),
    ("request.stats", "03 01 0d 06 0b af 0b 18 e0 00"),
    (
        "response.info",
        "03 01 01 01 02 01 02 01 01 22 ef cd ab 89 67 45 23 01 0f 01 10 32 54 76 98 ba dc fe 16 08 80 02 90 4e e8 07 c0 a9 07 1c 05 59 54 00",
    ),
    (
        "response.uploaded",
        "03 01 02 02 01 0e ee 2d da dd c8 1b d7 f5 01 b5 66 6a fe 00",
    ),
    (
        "response.params",
        "03 01 05 02 02 01 16 0f cd cc cc 3d cd cc 4c 3f cd cc 4c 3d 8f c2 f5 3c cd cc 4c 3d 01 03 c0 40 01 01 01 01 01 01 01 29 cd cc 4c 3d 8f c2 f5 3d 0a d7 23 bd 0a d7 a3 bd 0a d7 a3 3c 0a d7 a3 3d cd cc 4c 3e ee 2d da dd c8 1b d7 f5 ff f8 6c c9 00",
    ),
    ("response.erased", "03 01 06 07 03 02 dc 3c 87 9b 00"),
    (
        "response.table",
        "03 01 07 04 04 08 02 01 17 ee 2d da dd c8 1b d7 f5 01 01 1f c2 7f 68 8a f8 36 56 bd ec 7f fa 00",
    ),
    (
        "response.trial_started",
        "03 01 08 09 05 01 e8 07 01 48 1c 35 00",
    ),
    ("response.stopped", "03 01 09 08 06 01 01 b6 ae 1c 0f 00"),
    (
        "response.alive",
        "03 01 0a 0a 07 01 01 a4 03 fc c9 91 06 00",
    ),
    (
        "response.targets",
        "03 01 0b 07 08 01 cd cc cc 3d 01 01 01 01 01 01 01 01 01 01 01 05 8f c2 f5 3d 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 05 0a d7 23 bd 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 06 01 86 7c 58 b9 00",
    ),
    (
        "response.report",
        "03 01 0c 04 09 01 01 03 e8 07 02 01 01 01 0a 3f 0a d7 a3 bc c6 d0 f6 81 00",
    ),
    (
        "response.stats",
        "03 01 0d 06 0a d2 09 05 01 01 01 06 03 fe 0d 01 b2 00",
    ),
    (
        "response.error",
        "03 01 02 04 0b 06 05 01 07 c6 42 ad 2b 81 56 00",
    ),
    (
        "response.telemetry",
        "03 01 01 08 0c 01 0a cd cc cc 3d 01 01 01 01 01 01 01 01 01 01 01 05 8f c2 f5 3d 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 05 0a d7 23 bd 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 01 03 80 3e 01 01 06 bf 48 18 f1 43 00",
    ),
    (
        "response.finished",
        "03 01 02 03 0d 01 03 e8 07 02 01 01 01 0a 3f 0a d7 a3 bc 0d d0 cc 35 00",
    ),
];

#[test]
fn every_message_has_pinned_bytes() {
    let all = examples::all();
    for example in &all {
        let pinned = PINNED
            .iter()
            .find(|(name, _)| *name == example.name)
            .unwrap_or_else(|| panic!("no pinned bytes for {}", example.name));
        assert_eq!(hex(&example.wire()), pinned.1, "{}", example.name);
    }
    assert_eq!(PINNED.len(), all.len());
    // Every message kind of both directions has an example.
    for id in 0..REQUEST_LAYOUTS.len() as u8 {
        assert!(
            all.iter()
                .any(|e| matches!(e.message, Message2::Request(_)) && e.id() == id),
            "request {id} has no example"
        );
    }
    for id in 0..RESPONSE_LAYOUTS.len() as u8 {
        assert!(
            all.iter()
                .any(|e| matches!(e.message, Message2::Response(_)) && e.id() == id),
            "response {id} has no example"
        );
    }
}

/// The message id is the first body byte (postcard's variant index), and
/// `id()` agrees with it.
#[test]
fn the_message_id_is_the_first_body_byte() {
    for example in examples::all() {
        let raw = example.raw();
        assert_eq!(raw[frame::HEADER_LEN], example.id(), "{}", example.name);
        assert_eq!(raw[0], onboard_protocol::PROTOCOL_VERSION);
        assert_eq!(u16::from_le_bytes([raw[1], raw[2]]), example.seq);
    }
}

/// The CRC seeds of the layouts. `hello` and `info` are frozen: a host and a
/// robot of different versions must still read each other's handshake.
#[test]
fn layout_seeds_are_pinned() {
    assert_eq!(Request::SEEDS[0], frame::seed("hello"));
    assert_eq!(Response::SEEDS[0], frame::seed("info"));
    let seeds: Vec<String> = Request::SEEDS
        .iter()
        .chain(Response::SEEDS)
        .map(|s| format!("{s:08x}"))
        .collect();
    assert_eq!(
        seeds.join(" "),
        "9a71bb4c 8662f86d 2f7637ec 2ae6bb76 5fb11715 3f0f3ac4 d371097c 6182e104 4005fbcf e460372e e28e53bf 50244858 06a2a198 7ad7fb5a 07d155fa e1dac4f5 1bbced0f 3d82c0b3 74471068 d5903793 0d1c028b ea50b589 d8157e26 73be1342 24cc98ba 7403f244"
    );
    // CRC-32C itself: the catalogue check value.
    assert_eq!(frame::crc32c(b"123456789"), 0xe306_9283);
}

/// The largest messages still fit a frame.
#[test]
fn the_largest_messages_fit() {
    let full_table = Response::Table {
        capacity: 16,
        slots: (0..MAX_SLOTS as u8)
            .map(|slot| SlotSummary {
                slot,
                behaviour: Behaviour::Kick,
                hash: Hash64(u64::MAX),
            })
            .collect(),
    };
    let full_upload = Request::Upload {
        slot: 255,
        behaviour: Behaviour::Kick,
        values: Values::from_slice(&[f32::MAX; MAX_PARAMS]).unwrap(),
        hash: Hash64(u64::MAX),
        commit: true,
    };
    let full_params = Response::Params {
        slot: 255,
        behaviour: Behaviour::Kick,
        values: Values::from_slice(&[f32::MAX; MAX_PARAMS]).unwrap(),
        hash: Hash64(u64::MAX),
    };
    let full_stats = Response::Stats(Stats {
        frames: u32::MAX,
        corrupt: u32::MAX,
        oversize: u32::MAX,
        unknown: u32::MAX,
        malformed: u32::MAX,
        wrong_version: u32::MAX,
        duplicates: u32::MAX,
    });
    let telemetry = Response::Telemetry(Telemetry {
        trial: u16::MAX,
        tick: u32::MAX,
        targets: [f32::MAX; JOINT_COUNT],
        accel: [f32::MAX; 2],
    });
    for len in [
        frame::wire_len(&full_table),
        frame::wire_len(&full_upload),
        frame::wire_len(&full_params),
        frame::wire_len(&full_stats),
        frame::wire_len(&telemetry),
    ] {
        assert!(len.unwrap() <= MAX_FRAME);
    }
    // The one-frame goal: an upload of today's kick set (the largest) is at
    // most 160 bytes on the wire, the host's leading delimiter included.
    let kick = Request::Upload {
        slot: 0,
        behaviour: Behaviour::Kick,
        values: Values::from_slice(&examples::kick()).unwrap(),
        hash: Hash64(u64::MAX),
        commit: true,
    };
    assert!(frame::wire_len(&kick).unwrap() < 160);
    // An upload of n values is 22 + 4n bytes on the wire (docs/protocol.md).
    for n in 0..=MAX_PARAMS {
        let upload = Request::Upload {
            slot: 7,
            behaviour: Behaviour::Walk,
            values: Values::from_slice(&vec![0.25; n]).unwrap(),
            hash: Hash64(0x0101_0101_0101_0101),
            commit: true,
        };
        assert_eq!(frame::wire_len(&upload).unwrap(), 22 + 4 * n, "{n} values");
    }
}

/// A frame of another version is refused by `decode`, but readable raw.
#[test]
fn other_versions_are_recognised() {
    let mut raw = [0u8; MAX_FRAME];
    let len = frame::encode_raw_version(2, 9, &Request::List, &mut raw).unwrap();
    assert!(matches!(
        frame::decode::<Request>(&raw[..len]),
        Err(onboard_protocol::Error::UnsupportedVersion { found: 2 })
    ));
    let parsed = onboard_protocol::RawFrame::parse::<Request>(&raw[..len]).unwrap();
    assert_eq!((parsed.version, parsed.seq), (2, 9));
}

/// A request frame does not decode as a response of the same id (the
/// seeds differ per direction).
#[test]
fn directions_do_not_mix() {
    let wire = examples::get("request.erase").wire();
    let mut reader = FrameReader::new();
    let raw = wire
        .iter()
        .find_map(|&b| reader.push(b).map(|r| r.unwrap().to_vec()))
        .unwrap();
    assert!(frame::decode::<Response>(&raw).is_err());
    assert!(frame::decode::<Request>(&raw).is_ok());
}

fn finite() -> std::ops::Range<f32> {
    -1.0e6f32..1.0e6
}

fn hash() -> impl Strategy<Value = Hash64> {
    any::<u64>().prop_map(Hash64)
}

fn behaviour() -> impl Strategy<Value = Behaviour> {
    prop_oneof![Just(Behaviour::Walk), Just(Behaviour::Kick)]
}

fn values() -> impl Strategy<Value = Values> {
    prop::collection::vec(finite(), 0..=MAX_PARAMS).prop_map(|v| Values::from_slice(&v).unwrap())
}

fn report() -> impl Strategy<Value = TrialReport> {
    (
        any::<u16>(),
        any::<u8>(),
        any::<u32>(),
        prop_oneof![
            Just(TrialEnd::Completed),
            Just(TrialEnd::Fell),
            Just(TrialEnd::Stopped),
            Just(TrialEnd::Watchdog)
        ],
        prop::option::of([finite(), finite()]),
    )
        .prop_map(|(trial, slot, ticks, end, end_position)| TrialReport {
            trial,
            slot,
            ticks,
            end,
            end_position,
        })
}

fn request() -> impl Strategy<Value = Request> {
    prop_oneof![
        Just(Request::Hello),
        (any::<u8>(), behaviour(), values(), hash(), any::<bool>()).prop_map(
            |(slot, behaviour, values, hash, commit)| Request::Upload {
                slot,
                behaviour,
                values,
                hash,
                commit
            }
        ),
        (any::<u8>(), hash()).prop_map(|(slot, hash)| Request::Commit { slot, hash }),
        any::<u8>().prop_map(|slot| Request::Download { slot }),
        any::<u8>().prop_map(|slot| Request::Erase { slot }),
        Just(Request::List),
        (any::<u8>(), any::<u32>(), any::<u16>(), any::<bool>()).prop_map(
            |(slot, duration_ms, telemetry_every, lockstep)| Request::Run {
                slot,
                duration_ms,
                telemetry_every,
                lockstep
            }
        ),
        Just(Request::Stop),
        Just(Request::Heartbeat),
        [finite(), finite()].prop_map(|accel| Request::HilStep(Sensors { accel })),
        Just(Request::Report),
        Just(Request::Stats),
    ]
}

fn error_code() -> impl Strategy<Value = ErrorCode> {
    prop_oneof![
        any::<u8>().prop_map(|supported| ErrorCode::UnsupportedVersion { supported }),
        Just(ErrorCode::Malformed),
        (any::<u8>(), any::<u8>())
            .prop_map(|(slot, capacity)| ErrorCode::SlotOutOfRange { slot, capacity }),
        any::<u8>().prop_map(|slot| ErrorCode::SlotEmpty { slot }),
        (any::<u8>(), any::<u8>())
            .prop_map(|(expected, found)| ErrorCode::WrongParameterCount { expected, found }),
        any::<u8>().prop_map(|index| ErrorCode::ParameterNotFinite { index }),
        (any::<u8>(), finite())
            .prop_map(|(index, value)| ErrorCode::ParameterOutOfBounds { index, value }),
        (hash(), hash()).prop_map(|(sent, computed)| ErrorCode::HashMismatch { sent, computed }),
        any::<u8>().prop_map(|slot| ErrorCode::NothingStaged { slot }),
        any::<u16>().prop_map(|trial| ErrorCode::Busy { trial }),
        Just(ErrorCode::NotRunning),
        any::<u32>().prop_map(|max_ms| ErrorCode::BadDuration { max_ms }),
    ]
}

fn response() -> impl Strategy<Value = Response> {
    let targets = prop::array::uniform22(finite());
    prop_oneof![
        (any::<u8>(), hash(), any::<bool>()).prop_map(|(slot, hash, committed)| {
            Response::Uploaded {
                slot,
                hash,
                committed,
            }
        }),
        (any::<u8>(), behaviour(), values(), hash()).prop_map(|(slot, behaviour, values, hash)| {
            Response::Params {
                slot,
                behaviour,
                values,
                hash,
            }
        }),
        any::<u8>().prop_map(|slot| Response::Erased { slot }),
        (
            any::<u8>(),
            prop::collection::vec((any::<u8>(), behaviour(), hash()), 0..=MAX_SLOTS)
        )
            .prop_map(|(capacity, slots)| Response::Table {
                capacity,
                slots: slots
                    .into_iter()
                    .map(|(slot, behaviour, hash)| SlotSummary {
                        slot,
                        behaviour,
                        hash
                    })
                    .collect(),
            }),
        (any::<u16>(), any::<u32>())
            .prop_map(|(trial, ticks)| Response::TrialStarted { trial, ticks }),
        prop::option::of(any::<u16>()).prop_map(|trial| Response::Stopped { trial }),
        (prop::option::of(any::<u16>()), any::<u32>())
            .prop_map(|(trial, tick)| Response::Alive { trial, tick }),
        (any::<u32>(), targets.clone(), any::<bool>()).prop_map(|(tick, targets, running)| {
            Response::Targets {
                tick,
                targets,
                running,
            }
        }),
        prop::option::of(report()).prop_map(Response::Report),
        prop::array::uniform7(any::<u32>()).prop_map(|c| Response::Stats(Stats {
            frames: c[0],
            corrupt: c[1],
            oversize: c[2],
            unknown: c[3],
            malformed: c[4],
            wrong_version: c[5],
            duplicates: c[6],
        })),
        error_code().prop_map(Response::Error),
        (any::<u16>(), any::<u32>(), targets, [finite(), finite()]).prop_map(
            |(trial, tick, targets, accel)| Response::Telemetry(Telemetry {
                trial,
                tick,
                targets,
                accel
            })
        ),
        report().prop_map(Response::Finished),
    ]
}

/// Encodes, splits at delimiters and decodes a stream of messages.
fn round_trip<M: Message + Clone + PartialEq + std::fmt::Debug>(messages: &[(u16, M)]) {
    let mut stream = Vec::new();
    for (seq, m) in messages {
        let mut out = [0u8; MAX_FRAME];
        let len = frame::encode(*seq, m, &mut out).unwrap();
        assert!(len <= MAX_FRAME);
        assert_eq!(out[..len].iter().filter(|&&b| b == 0).count(), 1);
        stream.extend_from_slice(&out[..len]);
    }
    let mut reader = FrameReader::new();
    let mut decoded = Vec::new();
    for b in stream {
        if let Some(raw) = reader.push(b) {
            decoded.push(frame::decode::<M>(raw.unwrap()).unwrap());
        }
    }
    let expected: Vec<Frame<M>> = messages
        .iter()
        .map(|(seq, message)| Frame {
            version: onboard_protocol::PROTOCOL_VERSION,
            seq: *seq,
            message: message.clone(),
        })
        .collect();
    assert_eq!(decoded, expected);
}

proptest! {
    /// Requests survive encode, framing and decode.
    #[test]
    fn requests_round_trip(messages in prop::collection::vec((any::<u16>(), request()), 1..8)) {
        round_trip(&messages);
    }

    /// Responses survive encode, framing and decode.
    #[test]
    fn responses_round_trip(messages in prop::collection::vec((any::<u16>(), response()), 1..8)) {
        round_trip(&messages);
    }

    /// Any f32 bits (NaN payloads included) travel unchanged.
    #[test]
    fn value_bits_travel_unchanged(bits in prop::collection::vec(any::<u32>(), 0..=MAX_PARAMS)) {
        let floats: Vec<f32> = bits.iter().map(|&b| f32::from_bits(b)).collect();
        let request = Request::Upload {
            slot: 0,
            behaviour: Behaviour::Walk,
            values: Values::from_slice(&floats).unwrap(),
            hash: Hash64(0),
            commit: true,
        };
        let mut out = [0u8; MAX_FRAME];
        let len = frame::encode(1, &request, &mut out).unwrap();
        let Some(Ok(Frame { message: Request::Upload { values, .. }, .. })) =
            FrameReader::new().decode_all::<Request>(&out[..len]) else { panic!("no frame") };
        let back: Vec<u32> = values.iter().map(|v| v.to_bits()).collect();
        prop_assert_eq!(back, bits);
    }
}

/// The reader takes frames up to exactly `MAX_FRAME` bytes on the wire and
/// drops longer ones, then goes on.
#[test]
fn the_frame_size_bound_is_exact() {
    let stuff = |raw: &[u8]| {
        let mut out = vec![0u8; raw.len() + 4];
        let n = frame::stuff(raw, &mut out).unwrap();
        out.truncate(n);
        out
    };
    let longest = stuff(&[0x11; frame::MAX_RAW]);
    assert_eq!(longest.len(), MAX_FRAME);
    let mut reader = FrameReader::new();
    let got = longest
        .iter()
        .find_map(|&b| reader.push(b).map(|r| r.map(|raw| raw.len())));
    assert!(matches!(got, Some(Ok(len)) if len == frame::MAX_RAW));

    let too_long = stuff(&[0x11; frame::MAX_RAW + 1]);
    let got = too_long
        .iter()
        .find_map(|&b| reader.push(b).map(|r| r.map(|raw| raw.len())));
    assert!(matches!(got, Some(Err(onboard_protocol::Error::Oversize))));
    let next = examples::get("request.list").wire();
    assert!(matches!(reader.decode_all::<Request>(&next), Some(Ok(_))));
    // A raw frame of MAX_RAW + 1 bytes is refused by the parser too.
    assert!(matches!(
        onboard_protocol::RawFrame::parse::<Request>(&[1; frame::MAX_RAW + 1]),
        Err(onboard_protocol::Error::Oversize)
    ));
}
