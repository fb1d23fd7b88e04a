//! The boot log's words for a motion-table record that was ignored or a
//! slot that was refused, as kinds and numbers (the firmware links no
//! `core::fmt` formatting), and a panic's place, for every board's binary.

#![forbid(unsafe_code)]

use fuzzy_nostd::Behaviour;
use onboard_protocol::{Error, record};

/// Logs why the stored record was ignored, as a kind and two numbers (what
/// the record has, what this build expects), in the words `cargo xtask
/// golden` looks for.
pub fn log_ignored(reason: &Error) {
    let (kind, found, expected) = match *reason {
        Error::RecordMissing { found } => (
            "no record, magic",
            u64::from(found),
            u64::from(u32::from_le_bytes(record::MAGIC)),
        ),
        Error::RecordFormat { found, supported } => {
            ("format version", u64::from(found), u64::from(supported))
        }
        Error::RecordCapacity { found, expected } => {
            ("slots", u64::from(found), u64::from(expected))
        }
        Error::RecordCrc { stored, computed } => ("CRC", u64::from(stored), u64::from(computed)),
        Error::RecordSchema {
            behaviour: Behaviour::Walk,
            stored,
            built,
        } => ("walk schema", stored.0, built.0),
        Error::RecordSchema { stored, built, .. } => ("kick schema", stored.0, built.0),
        Error::RecordTooShort { len, needed } => ("memory", len as u64, needed as u64),
        _ => ("other", 0, 0),
    };
    defmt::info!(
        "table: ignored ({=str}): {=u64:#x} in the record, {=u64:#x} expected; the table \
         starts empty",
        kind,
        found,
        expected
    );
}

/// Logs where a panic happened (its message would need `core::fmt`): each
/// binary's panic handler calls it, then stops its own way.
pub fn log_panic(info: &core::panic::PanicInfo) {
    match info.location() {
        Some(at) => defmt::error!("panicked at {=str}:{=u32}", at.file(), at.line()),
        None => defmt::error!("panicked"),
    }
}

/// Logs the first refused slot of a used record and how many were refused.
pub fn log_refused(reason: &Error, slots: u8) {
    let (slot, code) = match *reason {
        Error::RecordEntry { slot, code } => (slot, code.code()),
        _ => (u8::MAX, u8::MAX),
    };
    defmt::warn!(
        "table: slot {=u8} refused (error code {=u8}); {=u8} slots start empty",
        slot,
        code,
        slots
    );
}
