//! What the fuzz target checks, as proptests that run in CI: arbitrary
//! bytes and damaged frames never panic the decoder or the handler, never
//! pass as a frame, and never stop the robot answering.

mod support;

use fuzzy_nostd::Behaviour;
use onboard_protocol::{
    FrameReader, Handler, HandlerConfig, MAX_FRAME, RawFrame, Request, Response, Values, frame,
    params_hash,
};
use proptest::prelude::*;
use support::examples::{self, Message2, kick, walk};
use support::{TestBody, request, responses};

/// Feeds `bytes` to a fresh handler with a tick every 16 bytes; returns the
/// handler and every frame it sent.
fn run_handler(bytes: &[u8]) -> (Handler, Vec<u8>) {
    let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
    let mut body = TestBody::default();
    let mut sent = Vec::new();
    for (i, chunk) in bytes.chunks(16).enumerate() {
        let now = i as u32 * 10;
        handler.receive(chunk, now, &mut body, |f| sent.extend_from_slice(f));
        let mut out = [0u8; MAX_FRAME];
        let tick = handler.tick(now, &mut body, &mut out);
        sent.extend_from_slice(&out[..tick.frame]);
    }
    (handler, sent)
}

/// After anything, a delimiter and a `Hello` get the handshake. (The
/// delimiter may complete a frame that lost its own; that one is answered
/// first.)
fn still_answers(handler: &mut Handler) {
    let mut body = TestBody::default();
    let mut sent = Vec::new();
    let mut hello = vec![0u8];
    hello.extend(request(4242, &Request::Hello));
    handler.receive(&hello, 0, &mut body, |f| sent.extend_from_slice(f));
    let replies = responses(&sent);
    assert!(matches!(replies.len(), 1 | 2), "{replies:?}");
    let last = replies.last().unwrap();
    assert_eq!(last.seq, 4242);
    assert!(matches!(last.message, Response::Info(_)));
}

/// The valid raw frames of every example request.
fn request_frames() -> Vec<Vec<u8>> {
    examples::all()
        .into_iter()
        .filter(|e| matches!(e.message, Message2::Request(_)))
        .map(|e| e.raw())
        .collect()
}

/// Every raw frame in `wire` that passes the CRC check.
fn accepted(wire: &[u8]) -> Vec<Vec<u8>> {
    let mut reader = FrameReader::new();
    let mut out = Vec::new();
    for &b in wire {
        if let Some(Ok(raw)) = reader.push(b) {
            if RawFrame::parse::<Request>(raw).is_ok() {
                out.push(raw.to_vec());
            }
            // Decoding as either direction must not panic either.
            let _ = frame::decode::<Response>(raw);
        }
    }
    out
}

fn stuffed(raw: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; raw.len() + raw.len() / 254 + 2];
    let n = frame::stuff(raw, &mut out).unwrap();
    out.truncate(n);
    out
}

/// A handler is a fixed-size value: no allocation anywhere (the crate has no
/// `alloc`), and this is all the memory it will ever use.
#[test]
fn the_handler_has_a_fixed_size() {
    let size = std::mem::size_of::<Handler>();
    println!("Handler<8>: {size} bytes");
    assert!(size < 16 * 1024, "{size} bytes");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Arbitrary bytes: no panic, nothing accepted that was not sent, and
    /// the robot answers the next request.
    #[test]
    fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..1200)) {
        let (mut handler, _) = run_handler(&bytes);
        prop_assert_eq!(handler.table().iter().count(), 0);
        prop_assert!(accepted(&bytes).is_empty());
        still_answers(&mut handler);
    }

    /// Arbitrary bytes with delimiters and COBS-looking runs mixed in.
    #[test]
    fn arbitrary_frames(frames in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..300), 0..8)) {
        let mut bytes = Vec::new();
        for f in &frames {
            bytes.extend(stuffed(f));
        }
        let (mut handler, _) = run_handler(&bytes);
        prop_assert_eq!(handler.table().iter().count(), 0);
        still_answers(&mut handler);
    }

    /// Up to five flipped bits in a valid frame are always detected
    /// (CRC-32C has Hamming distance 6 at these lengths).
    #[test]
    fn flipped_bits_are_always_detected(
        which in any::<prop::sample::Index>(),
        flips in prop::collection::vec(any::<prop::sample::Index>(), 1..=5),
    ) {
        let frames = request_frames();
        let raw = which.get(&frames);
        let mut damaged = raw.clone();
        let bits = raw.len() * 8;
        let positions: std::collections::BTreeSet<usize> = flips.iter().map(|i| i.index(bits)).collect();
        for &bit in &positions {
            damaged[bit / 8] ^= 1 << (bit % 8);
        }
        prop_assume!(&damaged != raw);
        prop_assert!(accepted(&stuffed(&damaged)).is_empty());
        let (mut handler, sent) = run_handler(&stuffed(&damaged));
        prop_assert!(sent.is_empty());
        prop_assert_eq!(handler.stats().frames, 0);
        still_answers(&mut handler);
    }

    /// Valid frames with bytes replaced, inserted or removed on the wire:
    /// whatever passes the CRC is a frame that was sent, unchanged.
    #[test]
    fn damaged_streams_pass_only_intact_frames(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..6),
    ) {
        let originals = request_frames();
        let mut wire: Vec<u8> = originals.iter().flat_map(|raw| stuffed(raw)).collect();
        for (at, byte, kind) in &edits {
            let i = at.index(wire.len());
            match kind {
                0 => wire[i] = *byte,
                1 => wire.insert(i, *byte),
                _ => { wire.remove(i); }
            }
        }
        for raw in accepted(&wire) {
            prop_assert!(originals.contains(&raw), "a damaged frame passed: {:02x?}", raw);
        }
        let (mut handler, _) = run_handler(&wire);
        still_answers(&mut handler);
    }

    /// Random valid requests in any order, with ticks in between: every
    /// request gets exactly one reply and nothing panics.
    #[test]
    fn random_request_sequences(steps in prop::collection::vec((0u8..12, any::<u8>(), any::<u32>(), 0u8..4), 1..60)) {
        let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
        let mut body = TestBody::default();
        let mut now = 0u32;
        for (seq, (kind, slot, number, ticks)) in steps.into_iter().enumerate() {
            let slot = slot % 10;
            let (behaviour, values) = if number % 2 == 0 { (Behaviour::Walk, walk()) } else { (Behaviour::Kick, kick()) };
            let req = match kind {
                0 => Request::Hello,
                1 => Request::Upload {
                    slot,
                    behaviour,
                    values: Values::from_slice(&values).unwrap(),
                    hash: params_hash(behaviour, &values),
                    commit: number % 3 != 0,
                },
                2 => Request::Commit { slot, hash: params_hash(behaviour, &values) },
                3 => Request::Download { slot },
                4 => Request::Erase { slot },
                5 => Request::List,
                6 => Request::Run { slot, duration_ms: number % 2000, telemetry_every: (number % 4) as u16, lockstep: number % 5 == 0 },
                7 => Request::Stop,
                8 => Request::Heartbeat,
                9 => Request::HilStep(onboard_protocol::Sensors { accel: [(number % 13) as f32, 0.0] }),
                10 => Request::Report,
                _ => Request::Stats,
            };
            let mut sent = Vec::new();
            handler.receive(&request(seq as u16 + 1, &req), now, &mut body, |f| sent.extend_from_slice(f));
            let replies = responses(&sent);
            prop_assert_eq!(replies.len(), 1, "{:?}", req);
            prop_assert_eq!(replies[0].seq, seq as u16 + 1);
            for _ in 0..ticks {
                now += 10;
                let mut out = [0u8; MAX_FRAME];
                let tick = handler.tick(now, &mut body, &mut out);
                prop_assert_eq!(responses(&out[..tick.frame]).len(), usize::from(tick.frame > 0));
            }
        }
    }
}
