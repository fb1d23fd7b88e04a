//! Frames: how one message travels over a byte stream.
//!
//! ```text
//! raw frame   = version:u8  seq:u16le  body  crc:u32le
//! body        = postcard(message)          (its first byte is the message id)
//! crc         = CRC-32C(version seq body  seed:u32le)
//! seed        = CRC-32C(layout text of the message id)   (not sent)
//! on the wire = COBS(raw frame)  0x00
//! ```
//!
//! - **COBS** removes every `0x00` from the frame, so `0x00` marks frame
//!   boundaries: a receiver that lost bytes resynchronises at the next one.
//! - **CRC-32C** (Castagnoli, the iSCSI CRC) has Hamming distance 6 up to
//!   5243 bits, far longer than our longest frame (254 raw bytes = 2032
//!   bits): every error of up to 5 flipped bits in a frame is detected, and
//!   anything else passes with probability about 2^-32. CRC-16/CCITT would
//!   save two bytes a frame but let one corrupted frame in 65536 through;
//!   CRC-32 (IEEE) has only HD 4 at these lengths. Table-driven it costs
//!   1 KiB of flash on the robot.
//! - The **seed** is the CRC of the message kind's layout text
//!   ([`crate::wire::Message::LAYOUTS`]), folded into the CRC like MAVLink's
//!   CRC_EXTRA: two builds that disagree about a message's fields reject
//!   each other's frames instead of misreading them.
//! - **Size**: a raw frame has at most [`MAX_RAW`] bytes, so a frame on the
//!   wire has at most [`MAX_FRAME`] (COBS adds one byte per 254, plus the
//!   delimiter).

use crate::wire::Message;
use crate::{Error, MAX_FRAME, PROTOCOL_VERSION};

/// Bytes before the body: the protocol version and the sequence number.
pub const HEADER_LEN: usize = 3;

/// Bytes of the CRC at the end of a raw frame.
pub const CRC_LEN: usize = 4;

/// The longest raw frame (before COBS): [`MAX_FRAME`] less the COBS code
/// byte and the delimiter.
pub const MAX_RAW: usize = MAX_FRAME - 2;

/// The shortest raw frame: header, message id, CRC.
pub const MIN_RAW: usize = HEADER_LEN + 1 + CRC_LEN;

// COBS adds at most one byte per 254 (and one for an empty frame).
const _: () = assert!(MAX_RAW + MAX_RAW.div_ceil(254) < MAX_FRAME);

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISCSI);

/// CRC-32C of `bytes` (the frame CRC without a seed).
pub const fn crc32c(bytes: &[u8]) -> u32 {
    CRC.checksum(bytes)
}

/// The CRC seed of a message layout: CRC-32C of its text.
pub const fn seed(layout: &str) -> u32 {
    crc32c(layout.as_bytes())
}

/// The seeds of a list of layouts.
pub(crate) const fn seeds<const N: usize>(layouts: [&str; N]) -> [u32; N] {
    let mut out = [0; N];
    let mut i = 0;
    while i < N {
        out[i] = seed(layouts[i]);
        i += 1;
    }
    out
}

/// The CRC of a raw frame's `covered` bytes (everything before the CRC),
/// seeded with `seed`.
pub fn frame_crc(covered: &[u8], seed: u32) -> u32 {
    let mut digest = CRC.digest();
    digest.update(covered);
    digest.update(&seed.to_le_bytes());
    digest.finalize()
}

/// A raw frame whose length and CRC are checked, its body not yet decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RawFrame<'a> {
    /// The sender's protocol version.
    pub version: u8,
    /// The sequence number.
    pub seq: u16,
    /// The message id (the first body byte).
    pub id: u8,
    /// The frame's CRC (with the sequence number, it identifies a request).
    pub crc: u32,
    body: &'a [u8],
}

impl<'a> RawFrame<'a> {
    /// Checks a COBS-decoded frame of message type `M`: its length, that
    /// its message id is one `M` has, and its CRC.
    pub fn parse<M: Message>(raw: &'a [u8]) -> Result<Self, Error> {
        if raw.len() < MIN_RAW {
            return Err(Error::TooShort { len: raw.len() });
        }
        if raw.len() > MAX_RAW {
            return Err(Error::Oversize);
        }
        let too_short = Error::TooShort { len: raw.len() };
        let (covered, crc) = raw
            .split_at_checked(raw.len().saturating_sub(CRC_LEN))
            .ok_or(Error::TooShort { len: raw.len() })?;
        let (header, body) = covered.split_at_checked(HEADER_LEN).ok_or(too_short)?;
        let (&[version, seq_lo, seq_hi], &[id, ..], &[c0, c1, c2, c3]) = (header, body, crc) else {
            return Err(Error::TooShort { len: raw.len() });
        };
        let Some(&seed) = M::SEEDS.get(usize::from(id)) else {
            return Err(Error::UnknownMessage { id });
        };
        let found = u32::from_le_bytes([c0, c1, c2, c3]);
        let expected = frame_crc(covered, seed);
        if found != expected {
            return Err(Error::Crc { expected, found });
        }
        Ok(RawFrame {
            version,
            seq: u16::from_le_bytes([seq_lo, seq_hi]),
            id,
            crc: found,
            body,
        })
    }

    /// The postcard body (the message id first).
    pub fn body(&self) -> &'a [u8] {
        self.body
    }

    /// Decodes the body; every byte must belong to the message.
    pub fn message<M: Message>(&self) -> Result<M, Error> {
        match postcard::take_from_bytes::<M>(self.body) {
            Ok((message, [])) => Ok(message),
            _ => Err(Error::Malformed { id: self.id }),
        }
    }
}

/// A decoded frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame<M> {
    /// The sender's protocol version (always [`PROTOCOL_VERSION`] from
    /// [`decode`]).
    pub version: u8,
    /// The sequence number.
    pub seq: u16,
    /// The message.
    pub message: M,
}

/// Decodes a COBS-decoded raw frame of this protocol version.
pub fn decode<M: Message>(raw: &[u8]) -> Result<Frame<M>, Error> {
    let frame = RawFrame::parse::<M>(raw)?;
    if frame.version != PROTOCOL_VERSION {
        return Err(Error::UnsupportedVersion {
            found: frame.version,
        });
    }
    Ok(Frame {
        version: frame.version,
        seq: frame.seq,
        message: frame.message()?,
    })
}

/// Writes the raw frame of `message` (before COBS) into `out`; returns its
/// length.
pub fn encode_raw<M: Message>(seq: u16, message: &M, out: &mut [u8]) -> Result<usize, Error> {
    encode_raw_version(PROTOCOL_VERSION, seq, message, out)
}

/// [`encode_raw`] with another protocol version in the header (for tests
/// of version handling).
pub fn encode_raw_version<M: Message>(
    version: u8,
    seq: u16,
    message: &M,
    out: &mut [u8],
) -> Result<usize, Error> {
    let limit = out.len().min(MAX_RAW);
    let room = out.get_mut(..limit).ok_or(Error::BufferTooSmall)?;
    let (header, rest) = room
        .split_first_chunk_mut::<HEADER_LEN>()
        .ok_or(Error::BufferTooSmall)?;
    let [v, s0, s1] = header;
    let [seq_lo, seq_hi] = seq.to_le_bytes();
    (*v, *s0, *s1) = (version, seq_lo, seq_hi);
    let body_room = rest
        .len()
        .checked_sub(CRC_LEN)
        .ok_or(Error::BufferTooSmall)?;
    let body_len = postcard::to_slice(message, rest.get_mut(..body_room).unwrap_or_default())
        .map_err(|_| Error::BufferTooSmall)?
        .len();
    let id = *rest.first().ok_or(Error::BufferTooSmall)?;
    let seed = *M::SEEDS
        .get(usize::from(id))
        .ok_or(Error::UnknownMessage { id })?;
    let covered_len = HEADER_LEN + body_len;
    let crc = frame_crc(room.get(..covered_len).unwrap_or_default(), seed);
    room.get_mut(covered_len..covered_len + CRC_LEN)
        .ok_or(Error::BufferTooSmall)?
        .copy_from_slice(&crc.to_le_bytes());
    Ok(covered_len + CRC_LEN)
}

/// Writes the frame of `message` as it goes on the wire (COBS and the
/// `0x00` delimiter) into `out`; returns its length, at most [`MAX_FRAME`].
pub fn encode<M: Message>(seq: u16, message: &M, out: &mut [u8]) -> Result<usize, Error> {
    let mut raw = [0u8; MAX_RAW];
    let len = encode_raw(seq, message, &mut raw)?;
    stuff(raw.get(..len).unwrap_or_default(), out)
}

/// COBS-encodes a raw frame into `out` and appends the delimiter.
pub fn stuff(raw: &[u8], out: &mut [u8]) -> Result<usize, Error> {
    let len = cobs::try_encode(raw, out).map_err(|_| Error::BufferTooSmall)?;
    *out.get_mut(len).ok_or(Error::BufferTooSmall)? = 0;
    Ok(len + 1)
}

/// Splits a byte stream into frames: collects bytes up to each `0x00`,
/// COBS-decodes them in place, and hands out the raw frame. Holds at most
/// one frame ([`MAX_FRAME`] bytes); anything longer is dropped up to the
/// next delimiter.
#[derive(Debug, Clone)]
pub struct FrameReader {
    buf: [u8; MAX_FRAME - 1],
    len: usize,
    overflow: bool,
}

impl Default for FrameReader {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameReader {
    /// An empty reader.
    pub const fn new() -> Self {
        FrameReader {
            buf: [0; MAX_FRAME - 1],
            len: 0,
            overflow: false,
        }
    }

    /// Whether a frame is partly received.
    pub fn is_mid_frame(&self) -> bool {
        self.len > 0 || self.overflow
    }

    /// Takes one byte. At a delimiter that ends a non-empty frame, returns
    /// the COBS-decoded raw frame (not yet checked: see [`RawFrame::parse`])
    /// or why it was dropped.
    pub fn push(&mut self, byte: u8) -> Option<Result<&[u8], Error>> {
        if byte != 0 {
            match self.buf.get_mut(self.len) {
                Some(slot) if !self.overflow => {
                    *slot = byte;
                    self.len += 1;
                }
                _ => self.overflow = true,
            }
            return None;
        }
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.overflow) {
            return Some(Err(Error::Oversize));
        }
        if len == 0 {
            return None;
        }
        let encoded = self.buf.get_mut(..len)?;
        Some(match cobs::decode_in_place(encoded) {
            Ok(n) => encoded.get(..n).ok_or(Error::Cobs),
            Err(_) => Err(Error::Cobs),
        })
    }

    /// Feeds `bytes` and decodes the first complete frame of type `M`
    /// (bytes after it are dropped): a convenience for tests and examples.
    pub fn decode_all<M: Message>(&mut self, bytes: &[u8]) -> Option<Result<Frame<M>, Error>> {
        for &byte in bytes {
            if let Some(raw) = self.push(byte) {
                return Some(raw.and_then(decode::<M>));
            }
        }
        None
    }
}

/// The size of `message`'s frame on the wire.
pub fn wire_len<M: Message>(message: &M) -> Result<usize, Error> {
    encode(0, message, &mut [0u8; MAX_FRAME])
}
