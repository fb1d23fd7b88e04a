//! The one error type of this crate.

use core::fmt;

use fuzzy_nostd::Behaviour;

use crate::wire::{ErrorCode, Hash64};

/// Everything that can go wrong on either side of the link.
///
/// The first group (framing and decoding) is what a receiver reports for
/// bytes it drops; the robot counts them in [`crate::Stats`]. The second
/// group is what the host's `host::Client` reports; each
/// variant carries what a person needs to act on it.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A message does not fit into a frame or the output buffer.
    BufferTooSmall,
    /// A frame longer than [`crate::MAX_FRAME`] (dropped up to the next delimiter).
    Oversize,
    /// The bytes between two delimiters are not valid COBS.
    Cobs,
    /// A frame shorter than header, message id and CRC.
    TooShort {
        /// Its length after COBS decoding.
        len: usize,
    },
    /// The CRC does not match: the frame was damaged (or its sender uses
    /// another layout of this message kind).
    Crc {
        /// The CRC of the bytes received.
        expected: u32,
        /// The CRC the frame carries.
        found: u32,
    },
    /// A message id this side does not know.
    UnknownMessage {
        /// The id.
        id: u8,
    },
    /// The frame passed its CRC but the body does not decode as its message.
    Malformed {
        /// The message id.
        id: u8,
    },
    /// A frame of another protocol version.
    UnsupportedVersion {
        /// The version in the frame.
        found: u8,
    },
    /// The robot refused a request (and changed nothing).
    Refused {
        /// The request's name.
        request: &'static str,
        /// The robot's reason.
        code: ErrorCode,
    },
    /// A parameter is outside its schema bounds (refused before sending, or
    /// by the robot).
    ParameterOutOfBounds {
        /// The behaviour.
        behaviour: Behaviour,
        /// The parameter's name in the schema.
        name: &'static str,
        /// The value.
        value: f32,
        /// Its smallest allowed value.
        min: f32,
        /// Its largest allowed value.
        max: f32,
    },
    /// A parameter is NaN or infinite.
    ParameterNotFinite {
        /// The behaviour.
        behaviour: Behaviour,
        /// The parameter's name in the schema.
        name: &'static str,
    },
    /// A parameter set has the wrong number of values.
    WrongParameterCount {
        /// The behaviour.
        behaviour: Behaviour,
        /// The schema's count.
        expected: usize,
        /// The count given.
        found: usize,
    },
    /// No valid reply after every try.
    NoReply {
        /// The request's name.
        request: &'static str,
        /// How many times it was sent (with the same sequence number).
        tries: u32,
        /// How long each try waited, in milliseconds.
        timeout_ms: u64,
    },
    /// The robot speaks another protocol version.
    VersionMismatch {
        /// The host's version.
        host: u8,
        /// The robot's version.
        robot: u8,
    },
    /// The robot's controller has another parameter schema than the host's.
    SchemaMismatch {
        /// The behaviour.
        behaviour: Behaviour,
        /// The host's schema hash.
        host: Hash64,
        /// The robot's schema hash.
        robot: Hash64,
    },
    /// The robot acknowledged another parameter set than the one sent, or
    /// sent one whose hash does not match its values.
    HashMismatch {
        /// The slot.
        slot: u8,
        /// The hash the host expected.
        expected: Hash64,
        /// The hash the robot reported.
        robot: Hash64,
    },
    /// The robot answered with a reply that does not fit the request.
    Unexpected {
        /// The request's name.
        request: &'static str,
        /// The reply's name.
        reply: &'static str,
    },
    /// A trial ended but its report could not be obtained.
    NoReport {
        /// The trial's number.
        trial: u16,
    },
    /// A stored motion-table record ([`crate::record`]) is not there: its
    /// first bytes are not the magic number (a first start, or memory that
    /// lost power).
    RecordMissing {
        /// The first four bytes, little-endian.
        found: u32,
    },
    /// A stored record of another format version.
    RecordFormat {
        /// The record's version.
        found: u16,
        /// The version this build reads.
        supported: u16,
    },
    /// A stored record for another number of slots.
    RecordCapacity {
        /// The record's slot count.
        found: u8,
        /// This table's.
        expected: u8,
    },
    /// A stored record whose CRC does not match: damaged, or cut short by
    /// a reset while it was being written.
    RecordCrc {
        /// The CRC the record carries.
        stored: u32,
        /// The CRC of its bytes.
        computed: u32,
    },
    /// A stored record written by a build with another parameter schema.
    RecordSchema {
        /// The behaviour whose schema differs.
        behaviour: Behaviour,
        /// The schema hash in the record.
        stored: Hash64,
        /// This build's schema hash.
        built: Hash64,
    },
    /// The memory given for a record is shorter than a record.
    RecordTooShort {
        /// Its length.
        len: usize,
        /// A record's length.
        needed: usize,
    },
    /// One slot's entry of a stored record does not decode, or its set is
    /// refused by the schema (the other slots are unaffected).
    RecordEntry {
        /// The slot.
        slot: u8,
        /// Why.
        code: ErrorCode,
    },
    /// Reading from or writing to the link failed.
    #[cfg(feature = "std")]
    Io(std::io::Error),
    /// The serial port does not exist.
    #[cfg(feature = "std")]
    NoSuchPort {
        /// The path given.
        path: std::string::String,
        /// What the system said.
        reason: std::string::String,
    },
    /// The serial port exists but could not be opened.
    #[cfg(feature = "std")]
    OpenPort {
        /// The path given.
        path: std::string::String,
        /// What the system said.
        reason: std::string::String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::BufferTooSmall => write!(f, "the message does not fit into a frame"),
            Error::Oversize => write!(f, "frame longer than {} bytes dropped", crate::MAX_FRAME),
            Error::Cobs => write!(f, "frame dropped: invalid COBS encoding"),
            Error::TooShort { len } => write!(f, "frame dropped: only {len} bytes"),
            Error::Crc { expected, found } => {
                write!(f, "frame dropped: CRC {found:08x}, expected {expected:08x}")
            }
            Error::UnknownMessage { id } => write!(f, "frame dropped: unknown message id {id}"),
            Error::Malformed { id } => write!(f, "message {id} has a malformed body"),
            Error::UnsupportedVersion { found } => write!(
                f,
                "frame of protocol version {found}; this side speaks {}",
                crate::PROTOCOL_VERSION
            ),
            Error::Refused { request, code } => write!(f, "the robot refused `{request}`: {code}"),
            Error::ParameterOutOfBounds {
                behaviour,
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "{} parameter `{name}` = {value} is out of bounds: allowed range is [{min}, {max}]",
                behaviour.name()
            ),
            Error::ParameterNotFinite { behaviour, name } => write!(
                f,
                "{} parameter `{name}` is not a finite number",
                behaviour.name()
            ),
            Error::WrongParameterCount {
                behaviour,
                expected,
                found,
            } => write!(
                f,
                "a {} parameter set has {expected} values, got {found}",
                behaviour.name()
            ),
            Error::NoReply {
                request,
                tries,
                timeout_ms,
            } => write!(
                f,
                "no answer from the robot to `{request}` after {tries} tries of {timeout_ms} ms \
                 (is the robot on, on this port, at this baud rate?)"
            ),
            Error::VersionMismatch { host, robot } => write!(
                f,
                "protocol version mismatch: the host speaks {host}, the robot speaks {robot} \
                 (update the firmware or the host)"
            ),
            Error::SchemaMismatch {
                behaviour,
                host,
                robot,
            } => write!(
                f,
                "{} parameter schema mismatch: host {host}, robot {robot} \
                 (the firmware was built with another fuzzy-nostd)",
                behaviour.name()
            ),
            Error::HashMismatch {
                slot,
                expected,
                robot,
            } => write!(
                f,
                "slot {slot}: the robot reported parameter-set hash {robot}, expected {expected}"
            ),
            Error::Unexpected { request, reply } => {
                write!(f, "the robot answered `{request}` with `{reply}`")
            }
            Error::NoReport { trial } => {
                write!(f, "trial {trial} ended but its report never arrived")
            }
            Error::RecordMissing { found } => write!(
                f,
                "no stored motion table (first bytes {found:#010x}, not the magic \"GLMT\")"
            ),
            Error::RecordFormat { found, supported } => write!(
                f,
                "stored motion table of format version {found}; this build reads {supported}"
            ),
            Error::RecordCapacity { found, expected } => write!(
                f,
                "stored motion table of {found} slots; this table has {expected}"
            ),
            Error::RecordCrc { stored, computed } => write!(
                f,
                "stored motion table damaged: CRC {computed:#010x}, the record says {stored:#010x}"
            ),
            Error::RecordSchema {
                behaviour,
                stored,
                built,
            } => write!(
                f,
                "stored motion table written for another {} parameter schema \
                 ({stored}, this build has {built})",
                behaviour.name()
            ),
            Error::RecordTooShort { len, needed } => write!(
                f,
                "{len} bytes of memory for the motion table record, which needs {needed}"
            ),
            Error::RecordEntry { slot, code } => {
                write!(f, "slot {slot} of the stored motion table refused: {code}")
            }
            #[cfg(feature = "std")]
            Error::Io(error) => write!(f, "serial link: {error}"),
            #[cfg(feature = "std")]
            Error::NoSuchPort { path, reason } => write!(
                f,
                "no serial port `{path}` ({reason}): check the path (ls /dev/tty*) and that \
                 the robot or `gaitlab robot emulate` is running"
            ),
            #[cfg(feature = "std")]
            Error::OpenPort { path, reason } => write!(
                f,
                "could not open serial port `{path}` ({reason}): check its permissions \
                 (the dialout group) and that no other program holds it"
            ),
        }
    }
}

impl core::error::Error for Error {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            #[cfg(feature = "std")]
            Error::Io(error) => Some(error),
            _ => None,
        }
    }
}

#[cfg(feature = "std")]
impl From<std::io::Error> for Error {
    fn from(error: std::io::Error) -> Self {
        Error::Io(error)
    }
}

impl Error {
    /// The error for a parameter the robot refused with `code`, named with
    /// the host's schema of `behaviour` (the handshake proved both equal).
    pub fn from_code(request: &'static str, behaviour: Behaviour, code: ErrorCode) -> Self {
        let schema = behaviour.schema();
        let spec = |index: u8| schema.params.get(usize::from(index));
        match code {
            ErrorCode::ParameterOutOfBounds { index, value } => match spec(index) {
                Some(p) => Error::ParameterOutOfBounds {
                    behaviour,
                    name: p.name,
                    value,
                    min: p.min,
                    max: p.max,
                },
                None => Error::Refused { request, code },
            },
            ErrorCode::ParameterNotFinite { index } => match spec(index) {
                Some(p) => Error::ParameterNotFinite {
                    behaviour,
                    name: p.name,
                },
                None => Error::Refused { request, code },
            },
            ErrorCode::WrongParameterCount { expected, found } => Error::WrongParameterCount {
                behaviour,
                expected: expected.into(),
                found: found.into(),
            },
            code => Error::Refused { request, code },
        }
    }
}
