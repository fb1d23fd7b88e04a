//! Bytes on the wire and line time at 115 200 baud for every message, a
//! full upload of today's walking and kicking parameter sets, and the host
//! cost of encoding and handling frames.
//!
//! Run with `cargo xtask bench wire` (or `cargo bench -p onboard-protocol
//! --bench wire`).

#[path = "../tests/support/mod.rs"]
mod support;

use std::hint::black_box;
use std::time::Instant;

use fuzzy_nostd::Behaviour;
use onboard_protocol::{
    FrameReader, Handler, HandlerConfig, MAX_FRAME, Request, Response, Values, frame, params_hash,
};
use support::examples::{self, Message2};

/// The serial line: 115 200 baud, 8N1 (a start bit, 8 data bits, a stop bit).
const BAUD: f64 = 115_200.0;
const BITS_PER_BYTE: f64 = 10.0;

fn line_ms(bytes: usize) -> f64 {
    bytes as f64 * BITS_PER_BYTE / BAUD * 1000.0
}

fn upload(behaviour: Behaviour, values: &[f32]) -> Request {
    Request::Upload {
        slot: 0,
        behaviour,
        values: Values::from_slice(values).expect("at most MAX_PARAMS values"),
        hash: params_hash(behaviour, values),
        commit: true,
    }
}

fn time_per_op(iterations: u32, mut op: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..iterations {
        op();
    }
    start.elapsed().as_nanos() as f64 / f64::from(iterations)
}

fn main() {
    println!("onboard-protocol wire sizes at {BAUD} baud, 8N1 ({BITS_PER_BYTE} bits a byte)");
    println!();
    println!("{:<26} {:>6} {:>9}", "message", "bytes", "line ms");
    for example in examples::all() {
        let wire = example.wire();
        let push = matches!(&example.message, Message2::Response(r) if r.is_push());
        let name = if push {
            format!("{} (push)", example.name)
        } else {
            example.name.to_owned()
        };
        println!("{name:<26} {:>6} {:>9.2}", wire.len(), line_ms(wire.len()));
    }

    println!();
    println!("full parameter-set uploads (today's defaults; one frame, one round trip):");
    let reply_len = frame::wire_len(&Response::Uploaded {
        slot: 0,
        hash: params_hash(Behaviour::Walk, &examples::walk()),
        committed: true,
    })
    .expect("fits");
    for (behaviour, values) in [
        (Behaviour::Walk, examples::walk()),
        (Behaviour::Kick, examples::kick()),
    ] {
        let request = frame::wire_len(&upload(behaviour, &values)).expect("fits") + 1;
        println!(
            "  {:<4} {:>2} values: request {request} bytes (with the leading delimiter), reply {reply_len} bytes, \
             round trip {} bytes = {:.2} ms of line time; goal <= 160 bytes: {}",
            behaviour.name(),
            values.len(),
            request + reply_len,
            line_ms(request + reply_len),
            if request <= 160 { "met" } else { "MISSED" },
        );
    }

    println!();
    println!("host cost (this machine, release build):");
    let kick = upload(Behaviour::Kick, &examples::kick());
    let mut out = [0u8; MAX_FRAME];
    let encode_ns = time_per_op(100_000, || {
        black_box(frame::encode(7, black_box(&kick), &mut out).expect("fits"));
    });
    let len = frame::encode(7, &kick, &mut out).expect("fits");
    let wire = out[..len].to_vec();
    let decode_ns = time_per_op(100_000, || {
        let decoded = FrameReader::new().decode_all::<Request>(black_box(&wire));
        black_box(decoded.is_some());
    });
    let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
    let mut body = support::TestBody::default();
    let mut seq = 0u16;
    let mut frames = Vec::new();
    for _ in 0..64 {
        seq = seq.wrapping_add(1);
        frames.push(support::request(seq, &kick));
    }
    let mut i = 0;
    let handle_ns = time_per_op(20_000, || {
        let fed = handler.feed(&frames[i % frames.len()], 0, &mut body, &mut out);
        black_box(fed.reply);
        i += 1;
    });
    println!("  encode kick upload frame  {encode_ns:>8.0} ns");
    println!("  decode kick upload frame  {decode_ns:>8.0} ns");
    println!(
        "  handle kick upload        {handle_ns:>8.0} ns (validate, hash, build controller, commit, reply)"
    );
}
