//! A region of NOR flash (one sector, say) that keeps one record as an
//! append-only log: each [`FlashLog::write`] programs the record into the
//! next erased entry and reads it back, and only when every entry is used
//! is the region erased and the log started again at entry 0. At start,
//! [`FlashLog::read`] finds the newest entry that the caller's check
//! accepts.
//!
//! Why a log: the motion table's record (`onboard_protocol::record`, about
//! 1.1 KiB) is rewritten on every commit, once per real trial during
//! learning, and a flash sector lasts about 10 000 erases (STM32F4: 10 k
//! cycles guaranteed). With 14 entries in a 16 KiB sector it is erased once
//! per 14 commits, so it wears 14 times slower, and the erase (about 0.4 s
//! during which the MCU stalls) comes once per 14 commits too. And a write
//! cut short by a reset damages only the entry being written: the one before
//! is still there, and [`FlashLog::read`] falls back to it.
//!
//! Entries are written in order from entry 0, so the written ones are a
//! prefix of the region: an entry whose first word is erased (all 0xff) and
//! every one after it are free. (A record's first bytes are its magic, never
//! 0xff.)

use embedded_storage::nor_flash::NorFlash;

use crate::Error;

/// Entries start on multiples of this, and the largest flash write unit the
/// log pads to.
pub const MAX_WRITE_SIZE: usize = 32;

/// The bytes of an erased entry's head that tell it is free.
const HEAD: usize = 4;

/// What [`FlashLog::read`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Found {
    /// Entry `entry` holds a record the check accepted (now in the buffer);
    /// the `skipped` newer entries held none (a write cut short, say).
    Valid {
        /// The entry read.
        entry: u32,
        /// Newer written entries the check refused.
        skipped: u32,
    },
    /// Entries were written but the check refused every one: the buffer
    /// holds the newest, so that the caller can say why.
    Invalid {
        /// The newest written entry.
        newest: u32,
    },
    /// Nothing was ever written (or the region was erased since): the
    /// buffer holds erased bytes (0xff).
    Empty,
}

/// `capacity` bytes of `flash` from `offset` (both multiples of the
/// flash's erase size), as a log of records of up to `record_len` bytes.
#[derive(Debug)]
pub struct FlashLog<F> {
    flash: F,
    offset: u32,
    capacity: u32,
    entry_len: u32,
    next: u32,
}

impl<F: NorFlash> FlashLog<F> {
    /// The log; nothing is read or written until asked. Until
    /// [`FlashLog::read`] found where the log ends, a write starts a new
    /// log (erasing the region).
    pub const fn new(flash: F, offset: u32, capacity: u32, record_len: usize) -> Self {
        let entry_len = record_len.div_ceil(MAX_WRITE_SIZE) * MAX_WRITE_SIZE;
        let entry_len = if entry_len == 0 {
            MAX_WRITE_SIZE as u32
        } else {
            entry_len as u32
        };
        FlashLog {
            flash,
            offset,
            capacity,
            entry_len,
            next: u32::MAX,
        }
    }

    /// How many records the region holds between two erases.
    pub const fn entries(&self) -> u32 {
        self.capacity / self.entry_len
    }

    /// Reads the newest record that `valid` accepts into `bytes`, going back
    /// past newer entries it refuses; see [`Found`] for what `bytes` holds
    /// when none is accepted.
    pub fn read(
        &mut self,
        bytes: &mut [u8],
        valid: impl Fn(&[u8]) -> bool,
    ) -> Result<Found, Error<F::Error>> {
        self.fits(bytes.len())?;
        let mut written = self.entries();
        for entry in 0..self.entries() {
            let mut head = [0u8; HEAD];
            self.flash
                .read(self.at(entry), &mut head)
                .map_err(Error::Io)?;
            if head == [0xff; HEAD] {
                written = entry;
                break;
            }
        }
        self.next = written;
        for entry in (0..written).rev() {
            self.flash.read(self.at(entry), bytes).map_err(Error::Io)?;
            if valid(bytes) {
                return Ok(Found::Valid {
                    entry,
                    skipped: written - 1 - entry,
                });
            }
        }
        match written.checked_sub(1) {
            Some(newest) => {
                self.flash.read(self.at(newest), bytes).map_err(Error::Io)?;
                Ok(Found::Invalid { newest })
            }
            None => {
                bytes.fill(0xff);
                Ok(Found::Empty)
            }
        }
    }

    /// Appends `bytes` as the newest record (the last write unit padded with
    /// 0xff, the erased value) and reads it back; erases the region first
    /// when no entry is free. If the entry does not take it (it was not
    /// erased, or the write failed), the region is erased and the record
    /// written at entry 0 once more. [`Error::Verify`] names the first byte
    /// that read back differently.
    pub fn write(&mut self, bytes: &[u8]) -> Result<(), Error<F::Error>> {
        self.fits(bytes.len())?;
        let unit = F::WRITE_SIZE.max(1);
        if unit > MAX_WRITE_SIZE || !MAX_WRITE_SIZE.is_multiple_of(unit) {
            return Err(Error::TooLarge {
                len: unit,
                capacity: MAX_WRITE_SIZE,
            });
        }
        if self.next >= self.entries() {
            self.restart()?;
        }
        match self.program(self.next, bytes) {
            Ok(()) => {
                self.next += 1;
                return Ok(());
            }
            Err(error) if self.next == 0 => {
                // The entry is spoilt: the next write erases first.
                self.next = u32::MAX;
                return Err(error);
            }
            Err(_) => self.restart()?,
        }
        match self.program(0, bytes) {
            Ok(()) => {
                self.next = 1;
                Ok(())
            }
            Err(error) => {
                self.next = u32::MAX;
                Err(error)
            }
        }
    }

    /// The flash back.
    pub fn release(self) -> F {
        self.flash
    }

    /// Erases the region; the log starts again at entry 0.
    fn restart(&mut self) -> Result<(), Error<F::Error>> {
        // Until the erase succeeded, the log's end is unknown.
        self.next = u32::MAX;
        self.flash
            .erase(self.offset, self.offset + self.capacity)
            .map_err(Error::Io)?;
        self.next = 0;
        Ok(())
    }

    /// Programs `bytes` into `entry` and reads them back.
    fn program(&mut self, entry: u32, bytes: &[u8]) -> Result<(), Error<F::Error>> {
        let unit = F::WRITE_SIZE.max(1);
        let mut at = self.at(entry);
        for chunk in bytes.chunks(MAX_WRITE_SIZE) {
            let mut padded = [0xffu8; MAX_WRITE_SIZE];
            padded[..chunk.len()].copy_from_slice(chunk);
            let len = chunk.len().div_ceil(unit) * unit;
            self.flash.write(at, &padded[..len]).map_err(Error::Io)?;
            at += len as u32;
        }
        let mut done = 0u32;
        for chunk in bytes.chunks(MAX_WRITE_SIZE) {
            let mut stored = [0u8; MAX_WRITE_SIZE];
            let stored = &mut stored[..chunk.len()];
            self.flash
                .read(self.at(entry) + done, stored)
                .map_err(Error::Io)?;
            if let Some(i) = (0..chunk.len()).find(|&i| stored[i] != chunk[i]) {
                return Err(Error::Verify {
                    offset: self.at(entry) - self.offset + done + i as u32,
                });
            }
            done += chunk.len() as u32;
        }
        Ok(())
    }

    /// Where `entry` starts in the flash.
    fn at(&self, entry: u32) -> u32 {
        self.offset + entry * self.entry_len
    }

    fn fits(&self, len: usize) -> Result<(), Error<F::Error>> {
        if len > self.entry_len as usize || self.entries() == 0 || len < HEAD {
            return Err(Error::TooLarge {
                len,
                capacity: (self.entry_len.min(self.capacity)) as usize,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use embedded_storage::nor_flash::{ErrorType, NorFlashErrorKind, ReadNorFlash};
    use std::{vec, vec::Vec};

    /// NOR flash in RAM: an erase sets bytes to 0xff, programming can only
    /// clear bits (as the STM32F4's does). With `rom`, writes and erases
    /// are ignored and the flash reads 0, as QEMU's netduinoplus2 does.
    struct RamFlash {
        bytes: Vec<u8>,
        erases: u32,
        rom: bool,
    }

    impl RamFlash {
        fn erased(len: usize) -> Self {
            RamFlash {
                bytes: vec![0xff; len],
                erases: 0,
                rom: false,
            }
        }

        fn rom(len: usize) -> Self {
            RamFlash {
                bytes: vec![0; len],
                erases: 0,
                rom: true,
            }
        }
    }

    impl ErrorType for RamFlash {
        type Error = NorFlashErrorKind;
    }

    impl ReadNorFlash for RamFlash {
        const READ_SIZE: usize = 1;
        fn read(&mut self, offset: u32, bytes: &mut [u8]) -> Result<(), Self::Error> {
            let at = offset as usize;
            let from = self
                .bytes
                .get(at..at + bytes.len())
                .ok_or(NorFlashErrorKind::OutOfBounds)?;
            bytes.copy_from_slice(from);
            Ok(())
        }
        fn capacity(&self) -> usize {
            self.bytes.len()
        }
    }

    impl NorFlash for RamFlash {
        const WRITE_SIZE: usize = 4;
        const ERASE_SIZE: usize = 1024;
        fn erase(&mut self, from: u32, to: u32) -> Result<(), Self::Error> {
            if !(from as usize).is_multiple_of(Self::ERASE_SIZE)
                || !(to as usize).is_multiple_of(Self::ERASE_SIZE)
            {
                return Err(NorFlashErrorKind::NotAligned);
            }
            self.erases += 1;
            if !self.rom {
                self.bytes[from as usize..to as usize].fill(0xff);
            }
            Ok(())
        }
        fn write(&mut self, offset: u32, bytes: &[u8]) -> Result<(), Self::Error> {
            if !(offset as usize).is_multiple_of(Self::WRITE_SIZE)
                || !bytes.len().is_multiple_of(Self::WRITE_SIZE)
            {
                return Err(NorFlashErrorKind::NotAligned);
            }
            if !self.rom {
                for (cell, &b) in self.bytes[offset as usize..].iter_mut().zip(bytes) {
                    *cell &= b;
                }
            }
            Ok(())
        }
    }

    /// A record of 100 bytes numbered `n` (first byte never 0xff).
    fn record(n: u8) -> Vec<u8> {
        (0..100u8)
            .map(|i| i.wrapping_mul(3) ^ n)
            .map(|b| b & 0x7f)
            .collect()
    }

    /// A record is "valid" if it is one of ours: its bytes follow `record`.
    fn ours(bytes: &[u8]) -> bool {
        (0..=255u8).any(|n| record(n) == bytes)
    }

    /// 1024 / 128 = 8 entries: eight writes append, the ninth erases and
    /// starts again at entry 0; the newest is read, also after a "reset".
    #[test]
    fn records_are_appended_and_the_region_erased_when_full() {
        let mut log = FlashLog::new(RamFlash::erased(4096), 1024, 1024, 100);
        assert_eq!(log.entries(), 8);
        let mut back = vec![0u8; 100];
        assert_eq!(log.read(&mut back, ours), Ok(Found::Empty));
        assert!(back.iter().all(|&b| b == 0xff));
        for n in 0..8 {
            log.write(&record(n)).unwrap();
        }
        assert_eq!(
            log.read(&mut back, ours),
            Ok(Found::Valid {
                entry: 7,
                skipped: 0
            })
        );
        assert_eq!(back, record(7));
        let flash = log.release();
        assert_eq!(flash.erases, 0);

        let mut log = FlashLog::new(flash, 1024, 1024, 100);
        log.read(&mut back, ours).unwrap();
        log.write(&record(8)).unwrap();
        log.write(&record(9)).unwrap();
        assert_eq!(
            log.read(&mut back, ours),
            Ok(Found::Valid {
                entry: 1,
                skipped: 0
            })
        );
        assert_eq!(back, record(9));
        let flash = log.release();
        assert_eq!(flash.erases, 1);
        // Outside the region: untouched.
        assert!(flash.bytes[..1024].iter().all(|&b| b == 0xff));
        assert!(flash.bytes[2048..].iter().all(|&b| b == 0xff));
    }

    /// A write cut short (the newest entry's head programmed, the rest not)
    /// is skipped for the one before, and the next write goes after it.
    #[test]
    fn a_write_cut_short_falls_back_to_the_one_before() {
        let mut log = FlashLog::new(RamFlash::erased(2048), 0, 1024, 100);
        log.write(&record(1)).unwrap();
        log.write(&record(2)).unwrap();
        let mut flash = log.release();
        flash.bytes[256..266].copy_from_slice(&record(3)[..10]);

        let mut log = FlashLog::new(flash, 0, 1024, 100);
        let mut back = vec![0u8; 100];
        assert_eq!(
            log.read(&mut back, ours),
            Ok(Found::Valid {
                entry: 1,
                skipped: 1
            })
        );
        assert_eq!(back, record(2));
        log.write(&record(4)).unwrap();
        assert_eq!(
            log.read(&mut back, ours),
            Ok(Found::Valid {
                entry: 3,
                skipped: 0
            })
        );
        assert_eq!(back, record(4));
    }

    /// Nothing valid: the newest written entry is handed back for its
    /// reason.
    #[test]
    fn without_a_valid_record_the_newest_is_read() {
        let mut log = FlashLog::new(RamFlash::erased(1024), 0, 1024, 100);
        log.write(&[1u8; 100]).unwrap();
        log.write(&[2u8; 100]).unwrap();
        let mut back = vec![0u8; 100];
        assert_eq!(log.read(&mut back, ours), Ok(Found::Invalid { newest: 1 }));
        assert_eq!(back, [2u8; 100]);
    }

    /// An entry that was not erased (flash damaged past the log's end) does
    /// not take the record: the region is erased and it goes to entry 0.
    #[test]
    fn an_entry_that_is_not_erased_restarts_the_log() {
        let mut flash = RamFlash::erased(1024);
        flash.bytes[128 + 50] = 0x00;
        let mut log = FlashLog::new(flash, 0, 1024, 100);
        let mut back = vec![0u8; 100];
        assert_eq!(log.read(&mut back, ours), Ok(Found::Empty));
        log.write(&record(1)).unwrap();
        log.write(&record(2)).unwrap();
        assert_eq!(
            log.read(&mut back, ours),
            Ok(Found::Valid {
                entry: 0,
                skipped: 0
            })
        );
        assert_eq!(back, record(2));
        assert_eq!(log.release().erases, 1);
    }

    /// Flash that ignores writes (QEMU's ROM, reading 0) is found out, and
    /// its zeros are no record.
    #[test]
    fn a_write_the_flash_did_not_take_is_an_error() {
        let mut log = FlashLog::new(RamFlash::rom(2048), 0, 1024, 100);
        let mut back = vec![0u8; 100];
        assert_eq!(log.read(&mut back, ours), Ok(Found::Invalid { newest: 7 }));
        assert_eq!(log.write(&record(1)), Err(Error::Verify { offset: 0 }));
    }

    /// Too many bytes are refused before anything is erased.
    #[test]
    fn a_record_larger_than_an_entry_is_refused() {
        let mut log = FlashLog::new(RamFlash::erased(2048), 0, 1024, 100);
        assert_eq!(
            log.write(&[0u8; 129]),
            Err(Error::TooLarge {
                len: 129,
                capacity: 128
            })
        );
        let mut log = FlashLog::new(log.release(), 0, 64, 100);
        assert_eq!(log.entries(), 0);
        assert!(log.write(&[0u8; 100]).is_err());
        assert_eq!(log.release().erases, 0);
    }

    /// The motion table's record through the log: a stored set survives a
    /// "reset" and passes the record's checks; a flipped bit in the newest
    /// entry is caught by its CRC and the entry before is used; erased flash
    /// holds no record.
    #[test]
    fn the_motion_table_record_survives_in_flash() {
        use fuzzy_nostd::Behaviour;
        use onboard_protocol::{SlotEntry, params_hash, record};
        const SLOTS: usize = onboard_protocol::DEFAULT_SLOTS;
        const LEN: usize = record::len(SLOTS);
        let check = |bytes: &[u8]| record::check(bytes, SLOTS).is_ok();
        let mut image = vec![0u8; LEN];
        record::format(&mut image, SLOTS).unwrap();
        let values = fuzzy_nostd::WalkParams::DEFAULT.to_array();
        let hash = params_hash(Behaviour::Walk, &values);
        let entry = SlotEntry::new(Behaviour::Walk, &values, hash).unwrap();
        let mut log = FlashLog::new(RamFlash::erased(16 * 1024), 0, 16 * 1024, LEN);
        assert_eq!(log.entries(), 14);
        log.write(&image).unwrap();
        record::store(&mut image, 3, Some(&entry)).unwrap();
        log.write(&image).unwrap();

        let mut log = FlashLog::new(log.release(), 0, 16 * 1024, LEN);
        let mut back = vec![0u8; LEN];
        assert!(matches!(
            log.read(&mut back, check),
            Ok(Found::Valid { entry: 1, .. })
        ));
        record::check(&back, SLOTS).unwrap();
        assert_eq!(record::entry(&back, 3).unwrap().unwrap().hash(), hash);

        let mut flash = log.release();
        flash.bytes[1152 + 100] ^= 0x04;
        let mut log = FlashLog::new(flash, 0, 16 * 1024, LEN);
        assert_eq!(
            log.read(&mut back, check),
            Ok(Found::Valid {
                entry: 0,
                skipped: 1
            })
        );
        assert_eq!(record::entry(&back, 3).unwrap(), None);

        let mut log = FlashLog::new(RamFlash::erased(16 * 1024), 0, 16 * 1024, LEN);
        assert_eq!(log.read(&mut back, check), Ok(Found::Empty));
        assert!(matches!(
            record::check(&back, SLOTS),
            Err(onboard_protocol::Error::RecordMissing { found: 0xffff_ffff })
        ));
    }
}
