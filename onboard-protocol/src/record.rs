//! The motion table's stored form (robot side): the record a board keeps in
//! memory that survives a reset (retained RAM on the QEMU board, a flash
//! sector on a real one), so that committed sets are still there after it.
//!
//! A record for `N` slots is [`len`]`(N)` bytes, every number little-endian:
//!
//! ```text
//! offset          size  field
//! 0               4     magic, the bytes "GLMT" (gaitlab motion table)
//! 4               2     format version, FORMAT (1)
//! 6               1     number of slots N
//! 7               1     0
//! 8               8     the walking schema's hash (fuzzy_nostd::Schema::hash)
//! 16              8     the kicking schema's hash
//! 24              N*140 one entry per slot, in slot order
//! 24 + N*140      4     CRC-32C of every byte before it
//!
//! entry:
//! 0               1     0 empty (the whole entry is zero), 1 a committed set
//! 1               1     behaviour code (0 walk, 1 kick)
//! 2               1     number of values n (at most MAX_PARAMS)
//! 3               1     0
//! 4               8     the set's hash (params_hash)
//! 12              4*32  the values' IEEE-754 bits, n used, the rest zero
//! ```
//!
//! [`check`] accepts a record only if its magic, format version, slot count,
//! CRC and both schema hashes are this build's; anything else is reported
//! as an [`Error`] (`Record*`), and the table starts empty. A record that
//! passes still hands out nothing unchecked: [`entry`] rebuilds each set
//! with [`SlotEntry::new`] (values inside the schema, the hash of the
//! values, a controller that builds). Writing ([`format()`], [`store`]) keeps
//! the CRC current, so a record cut short by a reset in the middle of a
//! write fails its CRC rather than being half used.

use fuzzy_nostd::Behaviour;

use crate::frame::crc32c;
use crate::table::SlotEntry;
use crate::wire::{ErrorCode, Hash64, behaviour_code, behaviour_from_code};
use crate::{Error, MAX_PARAMS, MAX_SLOTS};

/// The first four bytes of a record.
pub const MAGIC: [u8; 4] = *b"GLMT";

/// The format version this build writes and reads.
pub const FORMAT: u16 = 1;

/// The bytes before the first entry.
pub const HEADER_LEN: usize = 24;

/// The bytes of one slot's entry.
pub const ENTRY_LEN: usize = 12 + 4 * MAX_PARAMS;

/// The bytes of the CRC at the end.
pub const CRC_LEN: usize = 4;

/// The length of a record for `slots` slots.
pub const fn len(slots: usize) -> usize {
    HEADER_LEN + slots * ENTRY_LEN + CRC_LEN
}

/// Entry byte 0 of a slot holding a committed set.
const OCCUPIED: u8 = 1;

/// Checks that `record` is a complete record of this build for `slots`
/// slots: magic, format version, slot count, CRC, then the schema hashes.
pub fn check(record: &[u8], slots: usize) -> Result<(), Error> {
    let body_len = len(slots) - CRC_LEN;
    let (Some(body), Some(crc)) = (record.get(..body_len), bytes::<4>(record, body_len)) else {
        return Err(Error::RecordTooShort {
            len: record.len(),
            needed: len(slots),
        });
    };
    let magic = bytes::<4>(record, 0).unwrap_or_default();
    if magic != MAGIC {
        return Err(Error::RecordMissing {
            found: u32::from_le_bytes(magic),
        });
    }
    let format = u16::from_le_bytes(bytes(record, 4).unwrap_or_default());
    if format != FORMAT {
        return Err(Error::RecordFormat {
            found: format,
            supported: FORMAT,
        });
    }
    let count = record.get(6).copied().unwrap_or_default();
    if usize::from(count) != slots {
        return Err(Error::RecordCapacity {
            found: count,
            expected: saturate(slots),
        });
    }
    let stored = u32::from_le_bytes(crc);
    let computed = crc32c(body);
    if stored != computed {
        return Err(Error::RecordCrc { stored, computed });
    }
    for (behaviour, at) in Behaviour::ALL.into_iter().zip([8, 16]) {
        let stored = Hash64(u64::from_le_bytes(bytes(record, at).unwrap_or_default()));
        let built = Hash64(behaviour.schema().hash());
        if stored != built {
            return Err(Error::RecordSchema {
                behaviour,
                stored,
                built,
            });
        }
    }
    Ok(())
}

/// The set stored for `slot` in a record that passed [`check`], rebuilt
/// through [`SlotEntry::new`]: `None` for an empty slot, an error (with the
/// reason) for an entry that does not decode or that the schema refuses.
pub fn entry(record: &[u8], slot: u8) -> Result<Option<SlotEntry>, Error> {
    let refused = |code| Error::RecordEntry { slot, code };
    let slots = slots_of(record);
    let Some(entry) = record
        .get(entry_range(slot))
        .filter(|_| usize::from(slot) < slots)
    else {
        return Err(refused(ErrorCode::SlotOutOfRange {
            slot,
            capacity: saturate(slots),
        }));
    };
    let [state, code, count, reserved, ..] = *entry else {
        return Err(refused(ErrorCode::Malformed));
    };
    if state != OCCUPIED {
        return if entry.iter().all(|&b| b == 0) {
            Ok(None)
        } else {
            Err(refused(ErrorCode::Malformed))
        };
    }
    let behaviour = behaviour_from_code(code).ok_or(refused(ErrorCode::Malformed))?;
    if reserved != 0 || usize::from(count) > MAX_PARAMS {
        return Err(refused(ErrorCode::Malformed));
    }
    let hash = Hash64(u64::from_le_bytes(bytes(entry, 4).unwrap_or_default()));
    let mut values = [0f32; MAX_PARAMS];
    for (i, value) in values.iter_mut().enumerate().take(usize::from(count)) {
        *value = f32::from_bits(u32::from_le_bytes(
            bytes(entry, 12 + 4 * i).unwrap_or_default(),
        ));
    }
    let values = values.get(..usize::from(count)).unwrap_or_default();
    SlotEntry::new(behaviour, values, hash)
        .map(Some)
        .map_err(refused)
}

/// Writes an empty record for `slots` slots (at most [`MAX_SLOTS`]) at the
/// start of `record`, sealed with its CRC.
pub fn format(record: &mut [u8], slots: usize) -> Result<(), Error> {
    let needed = len(slots);
    let Some(record) = record.get_mut(..needed).filter(|_| slots <= MAX_SLOTS) else {
        return Err(Error::RecordTooShort {
            len: record.len(),
            needed,
        });
    };
    record.fill(0);
    put(record, 0, &MAGIC);
    put(record, 4, &FORMAT.to_le_bytes());
    put(record, 6, &[saturate(slots)]);
    for (behaviour, at) in Behaviour::ALL.into_iter().zip([8, 16]) {
        put(record, at, &behaviour.schema().hash().to_le_bytes());
    }
    seal(record, slots);
    Ok(())
}

/// Writes `entry` as `slot`'s set (`None`: empty) into a record that
/// [`format()`] made, and seals it again with its CRC.
pub fn store(record: &mut [u8], slot: u8, entry: Option<&SlotEntry>) -> Result<(), Error> {
    let slots = slots_of(record);
    let Some(bytes) = record
        .get_mut(entry_range(slot))
        .filter(|_| usize::from(slot) < slots)
    else {
        return Err(Error::RecordEntry {
            slot,
            code: ErrorCode::SlotOutOfRange {
                slot,
                capacity: saturate(slots),
            },
        });
    };
    bytes.fill(0);
    if let Some(entry) = entry {
        let values = entry.values();
        put(bytes, 0, &[OCCUPIED, behaviour_code(entry.behaviour())]);
        put(bytes, 2, &[saturate(values.len())]);
        put(bytes, 4, &entry.hash().0.to_le_bytes());
        for (i, value) in values.iter().enumerate() {
            put(bytes, 12 + 4 * i, &value.to_bits().to_le_bytes());
        }
    }
    seal(record, slots);
    Ok(())
}

/// The slot count in a record's header (0 when it is too short to have one).
fn slots_of(record: &[u8]) -> usize {
    usize::from(record.get(6).copied().unwrap_or_default())
}

/// The bytes of `slot`'s entry.
fn entry_range(slot: u8) -> core::ops::Range<usize> {
    let start = HEADER_LEN + usize::from(slot) * ENTRY_LEN;
    start..start + ENTRY_LEN
}

/// Writes the CRC of a record for `slots` slots.
fn seal(record: &mut [u8], slots: usize) {
    let body_len = len(slots) - CRC_LEN;
    let crc = crc32c(record.get(..body_len).unwrap_or_default());
    put(record, body_len, &crc.to_le_bytes());
}

/// `N` bytes of `from` at `at`, if there are that many.
fn bytes<const N: usize>(from: &[u8], at: usize) -> Option<[u8; N]> {
    from.get(at..at.checked_add(N)?)?.try_into().ok()
}

/// Copies `what` into `into` at `at`, as far as it fits.
fn put(into: &mut [u8], at: usize, what: &[u8]) {
    let end = at.saturating_add(what.len()).min(into.len());
    if let (Some(to), Some(from)) = (into.get_mut(at..end), what.get(..end.saturating_sub(at))) {
        to.copy_from_slice(from);
    }
}

fn saturate(n: usize) -> u8 {
    u8::try_from(n).unwrap_or(u8::MAX)
}

#[cfg(test)]
mod tests {
    use fuzzy_nostd::{KickParams, WalkParams};

    use super::*;
    use crate::params_hash;

    const SLOTS: usize = 8;

    fn walk() -> SlotEntry {
        let values = WalkParams::DEFAULT.to_array();
        SlotEntry::new(
            Behaviour::Walk,
            &values,
            params_hash(Behaviour::Walk, &values),
        )
        .expect("the default walk is valid")
    }

    fn kick() -> SlotEntry {
        let values = KickParams::DEFAULT.to_array();
        SlotEntry::new(
            Behaviour::Kick,
            &values,
            params_hash(Behaviour::Kick, &values),
        )
        .expect("the default kick is valid")
    }

    /// A record with the default walk in slot 2 and the default kick in 5.
    fn record() -> [u8; len(SLOTS)] {
        let mut record = [0u8; len(SLOTS)];
        format(&mut record, SLOTS).expect("fits");
        store(&mut record, 2, Some(&walk())).expect("slot 2 exists");
        store(&mut record, 5, Some(&kick())).expect("slot 5 exists");
        record
    }

    /// Rewrites the CRC after a test changed the header.
    fn reseal(record: &mut [u8]) {
        seal(record, SLOTS);
    }

    #[test]
    fn the_layout_is_pinned() {
        assert_eq!(ENTRY_LEN, 140);
        assert_eq!(len(SLOTS), 1148);
        let record = record();
        assert_eq!(&record[..8], b"GLMT\x01\x00\x08\x00");
        assert_eq!(record[8..16], Behaviour::Walk.schema().hash().to_le_bytes());
        assert_eq!(
            record[16..24],
            Behaviour::Kick.schema().hash().to_le_bytes()
        );
        let slot2 = &record[HEADER_LEN + 2 * ENTRY_LEN..][..ENTRY_LEN];
        let walk = walk();
        assert_eq!(slot2[..4], [1, 0, walk.values().len() as u8, 0]);
        assert_eq!(slot2[4..12], walk.hash().0.to_le_bytes());
        assert_eq!(slot2[12..16], walk.values()[0].to_bits().to_le_bytes());
        assert!(
            slot2[12 + 4 * walk.values().len()..]
                .iter()
                .all(|&b| b == 0)
        );
        let body = len(SLOTS) - CRC_LEN;
        assert_eq!(record[body..], crc32c(&record[..body]).to_le_bytes());
    }

    #[test]
    fn a_record_reads_back_what_was_stored() {
        let record = record();
        check(&record, SLOTS).expect("a fresh record is valid");
        for slot in 0..SLOTS as u8 {
            let expected = match slot {
                2 => Some(walk()),
                5 => Some(kick()),
                _ => None,
            };
            assert_eq!(entry(&record, slot).expect("valid entry"), expected);
        }
        assert!(matches!(
            entry(&record, SLOTS as u8),
            Err(Error::RecordEntry {
                slot: 8,
                code: ErrorCode::SlotOutOfRange { .. }
            })
        ));
    }

    #[test]
    fn storing_none_empties_a_slot() {
        let mut record = record();
        store(&mut record, 2, None).expect("slot 2 exists");
        check(&record, SLOTS).expect("still valid");
        assert_eq!(entry(&record, 2).expect("valid"), None);
        assert_eq!(entry(&record, 5).expect("valid"), Some(kick()));
        assert!(store(&mut record, 8, None).is_err());
    }

    #[test]
    fn zeroed_memory_is_no_record() {
        let zero = [0u8; len(SLOTS)];
        assert!(matches!(
            check(&zero, SLOTS),
            Err(Error::RecordMissing { found: 0 })
        ));
    }

    #[test]
    fn a_short_buffer_is_refused_without_panicking() {
        let record = record();
        for cut in [0, 3, 7, HEADER_LEN, len(SLOTS) - 1] {
            assert!(matches!(
                check(&record[..cut], SLOTS),
                Err(Error::RecordTooShort { needed: 1148, .. })
            ));
        }
        let mut short = [0u8; 100];
        assert!(format(&mut short, SLOTS).is_err());
        assert!(store(&mut short, 0, None).is_err());
        assert!(entry(&short, 0).is_err());
        let mut big = [0u8; len(MAX_SLOTS + 1)];
        assert!(format(&mut big, MAX_SLOTS + 1).is_err());
    }

    #[test]
    fn every_flipped_bit_is_caught() {
        let good = record();
        for byte in 0..good.len() {
            for bit in 0..8 {
                let mut bad = good;
                bad[byte] ^= 1 << bit;
                assert!(
                    check(&bad, SLOTS).is_err(),
                    "bit {bit} of byte {byte} flipped went unnoticed"
                );
            }
        }
    }

    #[test]
    fn each_header_fault_has_its_reason() {
        let mut other_format = record();
        other_format[4] = 2;
        assert!(matches!(
            check(&other_format, SLOTS),
            Err(Error::RecordFormat {
                found: 2,
                supported: 1
            })
        ));

        let mut other_capacity = record();
        other_capacity[6] = 4;
        assert!(matches!(
            check(&other_capacity, SLOTS),
            Err(Error::RecordCapacity {
                found: 4,
                expected: 8
            })
        ));

        let mut damaged = record();
        damaged[HEADER_LEN + 2 * ENTRY_LEN + 12] ^= 0x40;
        assert!(matches!(
            check(&damaged, SLOTS),
            Err(Error::RecordCrc { .. })
        ));

        // Another build of the kicking controller, the CRC made to match.
        let mut other_schema = record();
        other_schema[16] ^= 1;
        reseal(&mut other_schema);
        let built = Hash64(Behaviour::Kick.schema().hash());
        assert!(matches!(
            check(&other_schema, SLOTS),
            Err(Error::RecordSchema { behaviour: Behaviour::Kick, stored, built: b })
                if b == built && stored != built
        ));
    }

    #[test]
    fn an_entry_the_schema_refuses_is_never_handed_out() {
        let values = WalkParams::DEFAULT.to_array();
        let at = HEADER_LEN + 2 * ENTRY_LEN;

        // A value far out of bounds, with a hash and CRC that match it: a
        // record written by a buggy writer still yields no set.
        let mut out_of_bounds = record();
        let mut bad = values;
        bad[0] = 1.0e30;
        let hash = params_hash(Behaviour::Walk, &bad);
        out_of_bounds[at + 4..at + 12].copy_from_slice(&hash.0.to_le_bytes());
        out_of_bounds[at + 12..at + 16].copy_from_slice(&bad[0].to_bits().to_le_bytes());
        reseal(&mut out_of_bounds);
        check(&out_of_bounds, SLOTS).expect("the header and CRC are fine");
        assert!(matches!(
            entry(&out_of_bounds, 2),
            Err(Error::RecordEntry {
                slot: 2,
                code: ErrorCode::ParameterOutOfBounds { index: 0, .. }
            })
        ));

        // A NaN, a wrong count, an unknown behaviour, a hash that is not the
        // values', a stray byte in an empty entry.
        type Expected = fn(&ErrorCode) -> bool;
        let cases: [(usize, &[u8], Expected); 5] = [
            (at + 12, &f32::NAN.to_bits().to_le_bytes(), |c| {
                matches!(c, ErrorCode::ParameterNotFinite { index: 0 })
            }),
            (at + 2, &[3], |c| {
                matches!(c, ErrorCode::WrongParameterCount { found: 3, .. })
            }),
            (at + 1, &[7], |c| matches!(c, ErrorCode::Malformed)),
            (at + 4, &[0xff], |c| {
                matches!(c, ErrorCode::HashMismatch { .. })
            }),
            (HEADER_LEN + 3 * ENTRY_LEN + 50, &[1], |c| {
                matches!(c, ErrorCode::Malformed)
            }),
        ];
        for (offset, patch, expected) in cases {
            let mut record = record();
            record[offset..offset + patch.len()].copy_from_slice(patch);
            reseal(&mut record);
            let slot = ((offset - HEADER_LEN) / ENTRY_LEN) as u8;
            match entry(&record, slot) {
                Err(Error::RecordEntry { slot: s, code }) if s == slot && expected(&code) => {}
                other => panic!("patch at {offset}: {other:?}"),
            }
            // The other slots still read.
            assert_eq!(entry(&record, 5).expect("valid"), Some(kick()));
        }
        // A count over MAX_PARAMS.
        let mut record = record();
        record[at + 2] = MAX_PARAMS as u8 + 1;
        assert!(matches!(
            entry(&record, 2),
            Err(Error::RecordEntry {
                code: ErrorCode::Malformed,
                ..
            })
        ));
    }
}
