//! The host's checks of what the robot says, against a scripted robot:
//! wrong protocol version, wrong schema, a wrong acknowledgement.

use std::cell::Cell;
use std::io::{self, Read, Write};
use std::rc::Rc;
use std::time::Duration;

use fuzzy_nostd::Behaviour;
use onboard_protocol::host::{Client, Clock, Timeouts};
use onboard_protocol::{
    Error, ErrorCode, FirmwareVersion, FrameReader, Hash64, Info, MAX_FRAME, Request, Response,
    SchemaInfo, frame,
};

/// A robot that answers each request with what `reply` makes of it (the
/// reply's protocol version and message), on a clock that advances 1 ms a
/// read.
struct Scripted<F> {
    reply: F,
    reader: FrameReader,
    pending: Vec<u8>,
    time: Rc<Cell<u64>>,
}

impl<F: FnMut(&Request) -> Option<(u8, Response)>> Write for Scripted<F> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        for &b in buf {
            if let Some(Ok(raw)) = self.reader.push(b) {
                let request = frame::decode::<Request>(raw).unwrap();
                if let Some((version, response)) = (self.reply)(&request.message) {
                    let mut raw = [0u8; MAX_FRAME];
                    let len = frame::encode_raw_version(version, request.seq, &response, &mut raw)
                        .unwrap();
                    let mut wire = [0u8; MAX_FRAME];
                    let n = frame::stuff(&raw[..len], &mut wire).unwrap();
                    self.pending.extend_from_slice(&wire[..n]);
                }
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl<F> Read for Scripted<F> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.time.set(self.time.get() + 1);
        let n = self.pending.len().min(buf.len());
        buf[..n].copy_from_slice(&self.pending[..n]);
        self.pending.drain(..n);
        Ok(n)
    }
}

struct TestClock(Rc<Cell<u64>>);

impl Clock for TestClock {
    fn now(&self) -> Duration {
        Duration::from_millis(self.0.get())
    }
}

fn scripted<F: FnMut(&Request) -> Option<(u8, Response)>>(
    reply: F,
) -> Client<Scripted<F>, TestClock> {
    let time = Rc::new(Cell::new(0));
    let io = Scripted {
        reply,
        reader: FrameReader::new(),
        pending: Vec::new(),
        time: time.clone(),
    };
    Client::with_clock(io, TestClock(time)).with_timeouts(Timeouts {
        reply: Duration::from_millis(20),
        tries: 3,
        ..Timeouts::DEFAULT
    })
}

fn info(schemas: [SchemaInfo; 2]) -> Response {
    Response::Info(Info {
        protocol: 1,
        firmware: FirmwareVersion::default(),
        schemas,
        slots: 8,
        max_frame: 256,
        period_us: 10_000,
        watchdog_ms: 1000,
        max_trial_ms: 120_000,
    })
}

#[test]
fn a_robot_with_another_schema_is_refused() {
    let mut robot_schemas = Behaviour::ALL.map(SchemaInfo::of);
    robot_schemas[1].hash = Hash64(0x1234);
    let mut c = scripted(move |_| Some((1, info(robot_schemas))));
    let e = c.info().unwrap_err();
    let host = SchemaInfo::of(Behaviour::Kick).hash;
    assert!(matches!(
        e,
        Error::SchemaMismatch {
            behaviour: Behaviour::Kick,
            robot: Hash64(0x1234),
            ..
        }
    ));
    assert_eq!(
        e.to_string(),
        format!(
            "kick parameter schema mismatch: host {host}, robot 0000000000001234 \
             (the firmware was built with another fuzzy-nostd)"
        )
    );
    assert!(c.robot().is_none());
}

#[test]
fn a_robot_of_another_protocol_version_is_refused() {
    // Its Info frame carries version 2 in the header: readable, since the
    // handshake's layout and seed are frozen.
    let mut c = scripted(|_| Some((2, info(Behaviour::ALL.map(SchemaInfo::of)))));
    let e = c.info().unwrap_err();
    assert!(matches!(e, Error::VersionMismatch { host: 1, robot: 2 }));
    assert_eq!(
        e.to_string(),
        "protocol version mismatch: the host speaks 1, the robot speaks 2 \
         (update the firmware or the host)"
    );
    // A robot that refuses the version of a request says the same.
    let mut c = scripted(|_| {
        Some((
            1,
            Response::Error(ErrorCode::UnsupportedVersion { supported: 3 }),
        ))
    });
    assert!(matches!(
        c.list(),
        Err(Error::VersionMismatch { host: 1, robot: 3 })
    ));
}

#[test]
fn a_wrong_acknowledgement_is_caught() {
    let mut c = scripted(|request| match request {
        Request::Upload { slot, .. } => Some((
            1,
            Response::Uploaded {
                slot: *slot,
                hash: Hash64(7),
                committed: true,
            },
        )),
        _ => Some((1, Response::Erased { slot: 0 })),
    });
    let values = fuzzy_nostd::WalkParams::DEFAULT.to_array();
    let e = c.upload(2, Behaviour::Walk, &values).unwrap_err();
    assert!(
        matches!(
            e,
            Error::HashMismatch {
                slot: 2,
                robot: Hash64(7),
                ..
            }
        ),
        "{e}"
    );
    let e = c.list().unwrap_err();
    assert_eq!(e.to_string(), "the robot answered `list` with `erased`");
}

#[test]
fn a_silent_robot_is_reported_after_the_retries() {
    let mut sent = 0;
    let mut c = scripted(|_| {
        sent += 1;
        None
    });
    let e = c.heartbeat().unwrap_err();
    assert!(matches!(
        e,
        Error::NoReply {
            request: "heartbeat",
            tries: 3,
            timeout_ms: 20
        }
    ));
    assert_eq!(c.link_stats().retries, 2);
}
