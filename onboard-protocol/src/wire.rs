//! The messages: [`Request`] from the host, [`Response`] from the robot.
//!
//! Each is serialised with postcard, so a message's kind is its variant
//! index (one byte, the *message id*), integers are varints, `f32` is four
//! little-endian bytes, `bool` and `u8` one byte, `Option` a `0`/`1` tag,
//! and a list is a varint length followed by its items. The exceptions are
//! chosen for size: hashes ([`Hash64`]) are eight fixed little-endian bytes,
//! since a varint of a random 64-bit value takes ten. `docs/protocol.md` has
//! the byte layout of every message.
//!
//! The order of the variants is the wire format: never reorder them, and
//! add new ones only at the end (with a new [`PROTOCOL_VERSION`]).
//!
//! [`PROTOCOL_VERSION`]: crate::PROTOCOL_VERSION

use core::fmt;

use fuzzy_nostd::{Behaviour, JOINT_COUNT};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{MAX_PARAMS, MAX_SLOTS};

/// A parameter set's values in schema order, at most [`MAX_PARAMS`].
pub type Values = heapless::Vec<f32, MAX_PARAMS>;

/// A 64-bit digest (a schema hash or a parameter-set hash), sent as eight
/// fixed little-endian bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Hash64(pub u64);

impl fmt::Display for Hash64 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

impl Serialize for Hash64 {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.0.to_le_bytes().serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Hash64 {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        <[u8; 8]>::deserialize(deserializer).map(|bytes| Hash64(u64::from_le_bytes(bytes)))
    }
}

/// The wire code of a behaviour: `0` walk, `1` kick.
pub const fn behaviour_code(behaviour: Behaviour) -> u8 {
    match behaviour {
        Behaviour::Walk => 0,
        Behaviour::Kick => 1,
    }
}

/// The behaviour with this wire code.
pub const fn behaviour_from_code(code: u8) -> Option<Behaviour> {
    match code {
        0 => Some(Behaviour::Walk),
        1 => Some(Behaviour::Kick),
        _ => None,
    }
}

/// serde for [`Behaviour`] (which `fuzzy-nostd` keeps free of serde): one
/// byte, [`behaviour_code`].
mod behaviour_serde {
    use super::*;
    use serde::de::{Error, Unexpected};

    pub fn serialize<S: Serializer>(b: &Behaviour, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(behaviour_code(*b))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(deserializer: D) -> Result<Behaviour, D::Error> {
        let code = u8::deserialize(deserializer)?;
        behaviour_from_code(code).ok_or_else(|| {
            D::Error::invalid_value(Unexpected::Unsigned(code.into()), &"0 (walk) or 1 (kick)")
        })
    }
}

/// The firmware's own version, reported in the handshake.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct FirmwareVersion {
    /// Incompatible changes.
    pub major: u8,
    /// Compatible additions.
    pub minor: u8,
    /// Fixes.
    pub patch: u8,
}

impl fmt::Display for FirmwareVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}.{}", self.major, self.minor, self.patch)
    }
}

/// One controller the robot was built with: its behaviour and the hash of
/// its parameter schema ([`fuzzy_nostd::Schema::hash`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SchemaInfo {
    /// The behaviour.
    #[serde(with = "behaviour_serde")]
    pub behaviour: Behaviour,
    /// The hash of its parameter schema.
    pub hash: Hash64,
    /// Its number of parameters.
    pub params: u8,
}

impl SchemaInfo {
    /// The schema of `behaviour` as this build of `fuzzy-nostd` has it.
    pub const fn of(behaviour: Behaviour) -> Self {
        let schema = behaviour.schema();
        SchemaInfo {
            behaviour,
            hash: Hash64(schema.hash()),
            params: schema.len() as u8,
        }
    }
}

/// The handshake reply: what the robot is and what it can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Info {
    /// The protocol version the robot speaks (also byte 0 of its frames).
    pub protocol: u8,
    /// The firmware version.
    pub firmware: FirmwareVersion,
    /// The controllers, in [`Behaviour::ALL`] order.
    pub schemas: [SchemaInfo; 2],
    /// Number of motion-table slots.
    pub slots: u8,
    /// The longest frame the robot accepts and sends ([`crate::MAX_FRAME`]).
    pub max_frame: u16,
    /// The control period, in microseconds (one tick).
    pub period_us: u32,
    /// After this long without a valid frame from the host, a running trial
    /// stops in the safe pose, in milliseconds.
    pub watchdog_ms: u32,
    /// The longest trial the robot runs, in milliseconds.
    pub max_trial_ms: u32,
}

/// What the robot senses, for one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sensors {
    /// The 2-axis accelerometer, in m/s²: x forward, y to the robot's left.
    /// Standing upright both are near 0 (gravity lies along the missing z).
    pub accel: [f32; 2],
}

/// One occupied slot of the motion table, as [`Response::Table`] lists it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlotSummary {
    /// The slot number.
    pub slot: u8,
    /// The behaviour of the set in it.
    #[serde(with = "behaviour_serde")]
    pub behaviour: Behaviour,
    /// The set's hash ([`crate::params_hash`]).
    pub hash: Hash64,
}

/// Why a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TrialEnd {
    /// It ran for its whole duration.
    Completed,
    /// The accelerometer said the robot fell.
    Fell,
    /// The host sent [`Request::Stop`].
    Stopped,
    /// No valid frame came from the host within the watchdog time.
    Watchdog,
}

/// The result of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrialReport {
    /// The trial's number (from [`Response::TrialStarted`]).
    pub trial: u16,
    /// The slot it ran from.
    pub slot: u8,
    /// Control ticks run: controller steps whose targets went to the servos.
    pub ticks: u32,
    /// Why it ended.
    pub end: TrialEnd,
    /// Where a tracker measured the robot at the end, in metres from the
    /// start (x forward, y to the left); `None` without a tracker.
    pub end_position: Option<[f32; 2]>,
}

impl TrialReport {
    /// Whether the accelerometer detected a fall.
    pub fn fallen(&self) -> bool {
        self.end == TrialEnd::Fell
    }
}

/// One control tick of a running trial, pushed by the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// The trial's number.
    pub trial: u16,
    /// The tick (1 is the first controller step).
    pub tick: u32,
    /// The joint targets of that tick, in [`fuzzy_nostd::Joint`] index order.
    pub targets: [f32; JOINT_COUNT],
    /// The accelerometer reading of that tick.
    pub accel: [f32; 2],
}

/// The robot's link counters since power-up (all wrap around).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Stats {
    /// Frames that passed the CRC check.
    pub frames: u32,
    /// Frames dropped: bad COBS, too short, or a wrong CRC.
    pub corrupt: u32,
    /// Frames dropped: longer than [`crate::MAX_FRAME`].
    pub oversize: u32,
    /// Frames dropped: a message id this side does not know.
    pub unknown: u32,
    /// Frames answered with [`ErrorCode::Malformed`].
    pub malformed: u32,
    /// Frames answered with [`ErrorCode::UnsupportedVersion`].
    pub wrong_version: u32,
    /// Repeated requests answered from the reply cache, not run again.
    pub duplicates: u32,
}

/// Why the robot refused a request (the body of [`Response::Error`]).
/// The variant index is the error code.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ErrorCode {
    /// The frame's protocol version is not the robot's.
    UnsupportedVersion {
        /// The version the robot speaks.
        supported: u8,
    },
    /// The frame passed its CRC but its body does not decode.
    Malformed,
    /// No such slot.
    SlotOutOfRange {
        /// The slot asked for.
        slot: u8,
        /// The number of slots.
        capacity: u8,
    },
    /// The slot holds no committed parameter set.
    SlotEmpty {
        /// The slot.
        slot: u8,
    },
    /// A parameter set has the wrong number of values for its behaviour.
    WrongParameterCount {
        /// The schema's count.
        expected: u8,
        /// The count sent.
        found: u8,
    },
    /// A value is NaN or infinite.
    ParameterNotFinite {
        /// Its index in the schema.
        index: u8,
    },
    /// A value is outside its schema bounds.
    ParameterOutOfBounds {
        /// Its index in the schema.
        index: u8,
        /// The value sent.
        value: f32,
    },
    /// The hash sent with a set (or a commit) is not the hash of the values.
    HashMismatch {
        /// The hash the host sent.
        sent: Hash64,
        /// The hash of what the robot holds.
        computed: Hash64,
    },
    /// A commit for a slot with nothing staged.
    NothingStaged {
        /// The slot.
        slot: u8,
    },
    /// A trial is already running.
    Busy {
        /// Its number.
        trial: u16,
    },
    /// A lockstep step with no lockstep trial running.
    NotRunning,
    /// A trial duration of 0 or longer than the robot allows.
    BadDuration {
        /// The longest trial, in milliseconds.
        max_ms: u32,
    },
}

impl ErrorCode {
    /// The code on the wire (the variant index).
    pub const fn code(&self) -> u8 {
        match self {
            ErrorCode::UnsupportedVersion { .. } => 0,
            ErrorCode::Malformed => 1,
            ErrorCode::SlotOutOfRange { .. } => 2,
            ErrorCode::SlotEmpty { .. } => 3,
            ErrorCode::WrongParameterCount { .. } => 4,
            ErrorCode::ParameterNotFinite { .. } => 5,
            ErrorCode::ParameterOutOfBounds { .. } => 6,
            ErrorCode::HashMismatch { .. } => 7,
            ErrorCode::NothingStaged { .. } => 8,
            ErrorCode::Busy { .. } => 9,
            ErrorCode::NotRunning => 10,
            ErrorCode::BadDuration { .. } => 11,
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ErrorCode::UnsupportedVersion { supported } => {
                write!(
                    f,
                    "unsupported protocol version (the robot speaks {supported})"
                )
            }
            ErrorCode::Malformed => write!(f, "malformed message body"),
            ErrorCode::SlotOutOfRange { slot, capacity } => write!(
                f,
                "slot {slot} does not exist (the table has slots 0 to {})",
                capacity.saturating_sub(1)
            ),
            ErrorCode::SlotEmpty { slot } => write!(f, "slot {slot} is empty"),
            ErrorCode::WrongParameterCount { expected, found } => {
                write!(f, "expected {expected} parameter values, got {found}")
            }
            ErrorCode::ParameterNotFinite { index } => {
                write!(f, "parameter {index} is not a finite number")
            }
            ErrorCode::ParameterOutOfBounds { index, value } => {
                write!(f, "parameter {index} = {value} is out of its schema bounds")
            }
            ErrorCode::HashMismatch { sent, computed } => write!(
                f,
                "parameter-set hash mismatch: sent {sent}, the robot computed {computed}"
            ),
            ErrorCode::NothingStaged { slot } => write!(f, "nothing is staged in slot {slot}"),
            ErrorCode::Busy { trial } => write!(f, "trial {trial} is running"),
            ErrorCode::NotRunning => write!(f, "no lockstep trial is running"),
            ErrorCode::BadDuration { max_ms } => {
                write!(f, "trial duration must be 1 to {max_ms} ms")
            }
        }
    }
}

/// A request from the host. Every request gets exactly one reply with the
/// request's sequence number (its acknowledgement).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// The handshake; the reply is [`Response::Info`]. Also clears the
    /// robot's reply cache (a new host session). Frozen across versions.
    Hello,
    /// Stage a parameter set in a slot and, with `commit`, make it the
    /// slot's set. The robot checks the values against the behaviour's
    /// schema and that `hash` is [`crate::params_hash`] of them before
    /// anything changes; the reply is [`Response::Uploaded`].
    Upload {
        /// The slot.
        slot: u8,
        /// The behaviour the set is for.
        #[serde(with = "behaviour_serde")]
        behaviour: Behaviour,
        /// The values, in schema order.
        values: Values,
        /// [`crate::params_hash`] of (behaviour, values), as the host computed it.
        hash: Hash64,
        /// Commit at once (the usual case: one frame, one round trip).
        commit: bool,
    },
    /// Commit the set staged in `slot`, if its hash is `hash`; the reply is
    /// [`Response::Uploaded`].
    Commit {
        /// The slot.
        slot: u8,
        /// The hash of the staged set the host means.
        hash: Hash64,
    },
    /// Read a slot's committed set back; the reply is [`Response::Params`].
    Download {
        /// The slot.
        slot: u8,
    },
    /// Empty a slot (its committed and staged sets); the reply is
    /// [`Response::Erased`].
    Erase {
        /// The slot.
        slot: u8,
    },
    /// List the occupied slots; the reply is [`Response::Table`].
    List,
    /// Start a trial from a slot; the reply is [`Response::TrialStarted`],
    /// then [`Response::Telemetry`] pushes and one [`Response::Finished`].
    Run {
        /// The slot.
        slot: u8,
        /// How long, in milliseconds.
        duration_ms: u32,
        /// Push telemetry every this many ticks (0: none).
        telemetry_every: u16,
        /// Hardware in the loop: the controller steps once per
        /// [`Request::HilStep`] instead of on the robot's own clock.
        lockstep: bool,
    },
    /// Stop any trial now and go to the safe pose; the reply is
    /// [`Response::Stopped`].
    Stop,
    /// Keep a running trial's watchdog fed; the reply is [`Response::Alive`].
    Heartbeat,
    /// One lockstep control tick: the sensors in, the reply
    /// [`Response::Targets`] with the controller's joint targets out.
    HilStep(Sensors),
    /// The last finished trial's report; the reply is [`Response::Report`].
    Report,
    /// The robot's link counters; the reply is [`Response::Stats`].
    Stats,
}

/// A frame from the robot: a reply (its sequence number is the request's)
/// or, for [`Response::Telemetry`] and [`Response::Finished`], a push (its
/// sequence number counts the robot's pushes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Response {
    /// The handshake reply. Frozen across versions.
    Info(Info),
    /// A set was staged (and with `committed`, is now the slot's set).
    Uploaded {
        /// The slot.
        slot: u8,
        /// The hash of the set, as the robot computed it.
        hash: Hash64,
        /// Whether it is now the slot's committed set.
        committed: bool,
    },
    /// A slot's committed set.
    Params {
        /// The slot.
        slot: u8,
        /// The behaviour.
        #[serde(with = "behaviour_serde")]
        behaviour: Behaviour,
        /// The values, in schema order.
        values: Values,
        /// Their hash.
        hash: Hash64,
    },
    /// The slot is empty now.
    Erased {
        /// The slot.
        slot: u8,
    },
    /// The occupied slots, in slot order.
    Table {
        /// The number of slots.
        capacity: u8,
        /// The occupied ones.
        slots: heapless::Vec<SlotSummary, MAX_SLOTS>,
    },
    /// A trial started.
    TrialStarted {
        /// Its number (in its telemetry and report).
        trial: u16,
        /// How many control ticks it will run at most.
        ticks: u32,
    },
    /// The robot is in the safe pose.
    Stopped {
        /// The trial that this stopped, if one was running.
        trial: Option<u16>,
    },
    /// The heartbeat reply.
    Alive {
        /// The running trial, if any.
        trial: Option<u16>,
        /// Its ticks run so far (0 without a trial).
        tick: u32,
    },
    /// The lockstep reply: one controller step.
    Targets {
        /// The tick (1 is the first step).
        tick: u32,
        /// The joint targets, in [`fuzzy_nostd::Joint`] index order.
        targets: [f32; JOINT_COUNT],
        /// Whether the trial goes on (false: this step ended it).
        running: bool,
    },
    /// The last finished trial, if any.
    Report(Option<TrialReport>),
    /// The link counters.
    Stats(Stats),
    /// The request was refused; nothing changed.
    Error(ErrorCode),
    /// Push: one tick of a running trial.
    Telemetry(Telemetry),
    /// Push: a trial ended.
    Finished(TrialReport),
}

impl Response {
    /// Whether this is a push rather than the reply to a request.
    pub const fn is_push(&self) -> bool {
        matches!(self, Response::Telemetry(_) | Response::Finished(_))
    }
}

/// A message kind's *layout*: its name and field types as text. The CRC of
/// each frame is seeded with the CRC of its kind's layout (as MAVLink seeds
/// with CRC_EXTRA), so two builds that disagree on a message's fields
/// reject each other's frames instead of misreading them. Change the
/// layout text whenever the message changes.
pub trait Message: Serialize + for<'de> Deserialize<'de> {
    /// The layouts, indexed by message id.
    const LAYOUTS: &'static [&'static str];
    /// The CRC seeds, indexed by message id ([`crate::frame::seed`] of each layout).
    const SEEDS: &'static [u32];

    /// The message id (the postcard variant index).
    fn id(&self) -> u8;

    /// The name of a message id, for errors and logs.
    fn name_of(id: u8) -> &'static str {
        Self::LAYOUTS
            .get(usize::from(id))
            .and_then(|layout| layout.split('{').next())
            .unwrap_or("unknown")
    }
}

/// [`Request`] layouts. Index 0 (`hello`) is frozen across versions.
pub const REQUEST_LAYOUTS: [&str; 12] = [
    "hello",
    "upload{slot:u8,behaviour:u8,values:[f32;..32],hash:u64le,commit:bool}",
    "commit{slot:u8,hash:u64le}",
    "download{slot:u8}",
    "erase{slot:u8}",
    "list",
    "run{slot:u8,duration_ms:u32,telemetry_every:u16,lockstep:bool}",
    "stop",
    "heartbeat",
    "hil_step{accel:[f32;2]}",
    "report",
    "stats",
];

/// [`Response`] layouts. Index 0 (`info`) is frozen across versions.
pub const RESPONSE_LAYOUTS: [&str; 14] = [
    "info",
    "uploaded{slot:u8,hash:u64le,committed:bool}",
    "params{slot:u8,behaviour:u8,values:[f32;..32],hash:u64le}",
    "erased{slot:u8}",
    "table{capacity:u8,slots:[{slot:u8,behaviour:u8,hash:u64le};..16]}",
    "trial_started{trial:u16,ticks:u32}",
    "stopped{trial:option<u16>}",
    "alive{trial:option<u16>,tick:u32}",
    "targets{tick:u32,targets:[f32;22],running:bool}",
    "report{option<{trial:u16,slot:u8,ticks:u32,end:u8,end_position:option<[f32;2]>}>}",
    "stats{frames:u32,corrupt:u32,oversize:u32,unknown:u32,malformed:u32,wrong_version:u32,duplicates:u32}",
    "error{code:enum}",
    "telemetry{trial:u16,tick:u32,targets:[f32;22],accel:[f32;2]}",
    "finished{trial:u16,slot:u8,ticks:u32,end:u8,end_position:option<[f32;2]>}",
];

const REQUEST_SEEDS: [u32; REQUEST_LAYOUTS.len()] = crate::frame::seeds(REQUEST_LAYOUTS);
const RESPONSE_SEEDS: [u32; RESPONSE_LAYOUTS.len()] = crate::frame::seeds(RESPONSE_LAYOUTS);

impl Message for Request {
    const LAYOUTS: &'static [&'static str] = &REQUEST_LAYOUTS;
    const SEEDS: &'static [u32] = &REQUEST_SEEDS;

    fn id(&self) -> u8 {
        match self {
            Request::Hello => 0,
            Request::Upload { .. } => 1,
            Request::Commit { .. } => 2,
            Request::Download { .. } => 3,
            Request::Erase { .. } => 4,
            Request::List => 5,
            Request::Run { .. } => 6,
            Request::Stop => 7,
            Request::Heartbeat => 8,
            Request::HilStep(_) => 9,
            Request::Report => 10,
            Request::Stats => 11,
        }
    }
}

impl Message for Response {
    const LAYOUTS: &'static [&'static str] = &RESPONSE_LAYOUTS;
    const SEEDS: &'static [u32] = &RESPONSE_SEEDS;

    fn id(&self) -> u8 {
        match self {
            Response::Info(_) => 0,
            Response::Uploaded { .. } => 1,
            Response::Params { .. } => 2,
            Response::Erased { .. } => 3,
            Response::Table { .. } => 4,
            Response::TrialStarted { .. } => 5,
            Response::Stopped { .. } => 6,
            Response::Alive { .. } => 7,
            Response::Targets { .. } => 8,
            Response::Report(_) => 9,
            Response::Stats(_) => 10,
            Response::Error(_) => 11,
            Response::Telemetry(_) => 12,
            Response::Finished(_) => 13,
        }
    }
}
