//! # onboard-protocol — how parameter sets reach the robot
//!
//! **Side: robot and host.** Everything that crosses the serial link between
//! the gaitlab host and the robot is a type of this crate, and both ends link
//! the same code. Without its `std` feature the crate is `#![no_std]`, does
//! not allocate, reads no clock (time comes in as an argument) and never
//! panics on input: that is what the firmware links. With `std` (the default)
//! it adds the host side: a `host::Client` over any `Read + Write`
//! transport and an opener for serial ports.
//!
//! It holds:
//! - [`wire`]: the messages, [`Request`] (host to robot) and [`Response`]
//!   (robot to host), serialised with postcard;
//! - [`frame`]: frames around them — protocol version, sequence number, a
//!   CRC-32C seeded per message kind, COBS, and a bounded size
//!   ([`MAX_FRAME`]); the specification is `docs/protocol.md`;
//! - [`table`]: the robot's motion table of validated parameter sets, with
//!   per-slot staging so that a slot changes only by an explicit, checked
//!   commit;
//! - [`record`]: the table's stored form, for memory that survives a reset:
//!   versioned, tied to the schemas it was written with, checksummed;
//! - [`handler`]: the robot side, board-agnostic: bytes in, reply frames out,
//!   controller ticks from a slot, watchdog, counters; a board plugs in
//!   through the small [`Body`] trait;
//! - `host` (feature `std`): the client with timeouts, bounded retries and
//!   errors that say what happened, an opener for serial ports (`serialport`
//!   without default features: no system library needed), and `serve`, the
//!   real-time loop of an emulated robot (`serve_paced` also runs trials as
//!   fast as the body allows).
//!
//! ```
//! use fuzzy_nostd::{Behaviour, WalkParams};
//! use onboard_protocol::{Handler, HandlerConfig, MAX_FRAME, Request, Response, frame, params_hash};
//!
//! struct Still;
//! impl onboard_protocol::Body for Still {
//!     fn accelerometer(&mut self) -> [f32; 2] {
//!         [0.0, 0.0]
//!     }
//! }
//!
//! let mut robot: Handler = Handler::new(HandlerConfig::DEFAULT);
//! let values = WalkParams::DEFAULT.to_array();
//! let upload = Request::Upload {
//!     slot: 0,
//!     behaviour: Behaviour::Walk,
//!     values: onboard_protocol::Values::from_slice(&values).unwrap(),
//!     hash: params_hash(Behaviour::Walk, &values),
//!     commit: true,
//! };
//! let mut wire = [0u8; MAX_FRAME];
//! let len = frame::encode(7, &upload, &mut wire)?;
//!
//! let mut out = [0u8; MAX_FRAME];
//! let fed = robot.feed(&wire[..len], 0, &mut Still, &mut out);
//! let reply = frame::FrameReader::new().decode_all::<Response>(&out[..fed.reply]);
//! assert!(matches!(reply, Some(Ok(f)) if f.seq == 7
//!     && matches!(f.message, Response::Uploaded { committed: true, .. })));
//! # Ok::<(), onboard_protocol::Error>(())
//! ```

#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

mod error;
pub mod fall;
pub mod frame;
pub mod handler;
#[cfg(feature = "std")]
pub mod host;
pub mod record;
pub mod table;
pub mod wire;

pub use error::Error;
pub use fall::{FallDetector, FallRule};
pub use frame::{Frame, FrameReader, RawFrame};
pub use handler::{Body, Fed, Handler, HandlerConfig, Tick, period_seconds};
pub use table::{MotionTable, SlotEntry, params_hash};
pub use wire::{
    ErrorCode, FirmwareVersion, Hash64, Info, Request, Response, SchemaInfo, Sensors, SlotSummary,
    Stats, Telemetry, TrialEnd, TrialReport, Values,
};

/// The protocol version this crate speaks, byte 0 of every frame.
///
/// Bump it whenever the bytes of any message change (the pinned-bytes tests
/// and `docs/protocol.md` fail until you do). A robot answers a `Hello` of
/// any version with its own [`Info`], so a host can always tell what it has.
pub const PROTOCOL_VERSION: u8 = 1;

/// The longest frame on the wire, in bytes: COBS encoding and the `0x00`
/// delimiter included. A receiver drops (and counts) anything longer.
pub const MAX_FRAME: usize = 256;

/// The most values a parameter set can have on the wire (the walking
/// controller has 15, the kicking controller 22).
pub const MAX_PARAMS: usize = 32;

/// The most motion-table slots a robot can report (a [`Table`](Response::Table)
/// reply lists at most this many).
pub const MAX_SLOTS: usize = 16;

/// How many slots a [`Handler`] has unless told otherwise.
pub const DEFAULT_SLOTS: usize = 8;
