//! Arbitrary bytes into the frame decoder and the robot-side handler.
//!
//! The input is a byte stream from the host, cut into chunks of 32 bytes;
//! after each chunk the robot's clock advances by the chunk's first byte in
//! milliseconds and the handler ticks once, so trials, telemetry, falls and
//! the watchdog are reached too. Nothing may panic, and no frame may exceed
//! `MAX_FRAME`. (The fuzzer may well forge a valid CRC: such a frame is a
//! valid request and must be handled like one.)

#![no_main]

use libfuzzer_sys::fuzz_target;
use onboard_protocol::{
    Body, FrameReader, Handler, HandlerConfig, MAX_FRAME, Request, Response, frame,
};

/// A body whose accelerometer reads what the input says.
struct FuzzBody {
    accel: [f32; 2],
}

impl Body for FuzzBody {
    fn accelerometer(&mut self) -> [f32; 2] {
        self.accel
    }

    fn end_position(&mut self) -> Option<[f32; 2]> {
        Some(self.accel)
    }
}

fuzz_target!(|data: &[u8]| {
    // The decoder alone, both directions.
    let mut reader = FrameReader::new();
    for &byte in data {
        if let Some(Ok(raw)) = reader.push(byte) {
            let _ = frame::decode::<Request>(raw);
            let _ = frame::decode::<Response>(raw);
        }
    }

    // The handler, bytes in any chunking, with ticks in between.
    let mut handler: Handler = Handler::new(HandlerConfig::DEFAULT);
    let mut body = FuzzBody { accel: [0.0; 2] };
    let mut out = [0u8; MAX_FRAME];
    let mut now = 0u32;
    for chunk in data.chunks(32) {
        let mut input = chunk;
        while !input.is_empty() {
            let fed = handler.feed(input, now, &mut body, &mut out);
            assert!(fed.reply <= MAX_FRAME);
            assert!(fed.rest.len() < input.len());
            input = fed.rest;
        }
        let first = chunk.first().copied().unwrap_or(0);
        now = now.wrapping_add(u32::from(first));
        body.accel = [f32::from(first) / 16.0, 0.0];
        let tick = handler.tick(now, &mut body, &mut out);
        assert!(tick.frame <= MAX_FRAME);
        if tick.frame > 0 {
            let mut check = FrameReader::new();
            let pushed = check.decode_all::<Response>(&out[..tick.frame]);
            assert!(
                matches!(pushed, Some(Ok(_))),
                "the robot's own frames decode"
            );
        }
    }
});
