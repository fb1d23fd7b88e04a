//! A region of NOR flash that keeps one record: read whole at start,
//! erased and programmed whole on [`FlashRegion::write`], then read back and
//! compared, so that a write the flash did not take is an error, never a
//! silent loss.
//!
//! The motion table's record (`onboard_protocol::record`, about 1.1 KiB) is
//! small next to any flash sector; the board reads it into RAM at start and
//! writes the RAM image back after each commit or erase, so the flash sees
//! one erase per change of the table.

use embedded_storage::nor_flash::NorFlash;

use crate::Error;

/// The largest flash write unit [`FlashRegion::write`] pads to.
pub const MAX_WRITE_SIZE: usize = 32;

/// `capacity` bytes of `flash` from `offset` (both multiples of the
/// flash's erase size).
#[derive(Debug)]
pub struct FlashRegion<F> {
    flash: F,
    offset: u32,
    capacity: u32,
}

impl<F: NorFlash> FlashRegion<F> {
    /// The region; nothing is read or written until asked.
    pub const fn new(flash: F, offset: u32, capacity: u32) -> Self {
        FlashRegion {
            flash,
            offset,
            capacity,
        }
    }

    /// The region's size in bytes.
    pub const fn capacity(&self) -> usize {
        self.capacity as usize
    }

    /// The first `bytes.len()` bytes of the region.
    pub fn read(&mut self, bytes: &mut [u8]) -> Result<(), Error<F::Error>> {
        self.fits(bytes.len())?;
        self.flash.read(self.offset, bytes).map_err(Error::Io)
    }

    /// Erases the region and programs `bytes` at its start (the last write
    /// unit padded with 0xff, the erased value), then reads them back:
    /// [`Error::Verify`] names the first byte that differs.
    pub fn write(&mut self, bytes: &[u8]) -> Result<(), Error<F::Error>> {
        self.fits(bytes.len())?;
        let unit = F::WRITE_SIZE.max(1);
        if unit > MAX_WRITE_SIZE || !MAX_WRITE_SIZE.is_multiple_of(unit) {
            return Err(Error::TooLarge {
                len: unit,
                capacity: MAX_WRITE_SIZE,
            });
        }
        self.flash
            .erase(self.offset, self.offset + self.capacity)
            .map_err(Error::Io)?;
        let mut at = self.offset;
        for chunk in bytes.chunks(MAX_WRITE_SIZE) {
            let mut padded = [0xffu8; MAX_WRITE_SIZE];
            padded[..chunk.len()].copy_from_slice(chunk);
            let len = chunk.len().div_ceil(unit) * unit;
            self.flash.write(at, &padded[..len]).map_err(Error::Io)?;
            at += len as u32;
        }
        self.verify(bytes)
    }

    /// The flash back.
    pub fn release(self) -> F {
        self.flash
    }

    fn verify(&mut self, bytes: &[u8]) -> Result<(), Error<F::Error>> {
        let mut at = 0u32;
        for chunk in bytes.chunks(MAX_WRITE_SIZE) {
            let mut stored = [0u8; MAX_WRITE_SIZE];
            let stored = &mut stored[..chunk.len()];
            self.flash
                .read(self.offset + at, stored)
                .map_err(Error::Io)?;
            if let Some(i) = (0..chunk.len()).find(|&i| stored[i] != chunk[i]) {
                return Err(Error::Verify {
                    offset: at + i as u32,
                });
            }
            at += chunk.len() as u32;
        }
        Ok(())
    }

    fn fits(&self, len: usize) -> Result<(), Error<F::Error>> {
        if len > self.capacity() {
            return Err(Error::TooLarge {
                len,
                capacity: self.capacity(),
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
    /// clear bits (as the STM32F4's does), and writes outside the erased
    /// state are an error. With `rom`, writes are ignored, as QEMU's
    /// netduinoplus2 ignores writes to its flash.
    struct RamFlash {
        bytes: Vec<u8>,
        erases: u32,
        rom: bool,
    }

    impl RamFlash {
        fn new(len: usize) -> Self {
            RamFlash {
                bytes: vec![0u8; len],
                erases: 0,
                rom: false,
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
            if self.rom {
                return Ok(());
            }
            for (cell, &b) in self.bytes[offset as usize..].iter_mut().zip(bytes) {
                if *cell != 0xff {
                    return Err(NorFlashErrorKind::Other);
                }
                *cell &= b;
            }
            Ok(())
        }
    }

    /// A record written is read back; one erase per write, the tail padded.
    #[test]
    fn a_record_is_written_and_read_back() {
        let mut region = FlashRegion::new(RamFlash::new(4096), 1024, 2048);
        let record: Vec<u8> = (0..1147u32).map(|i| (i * 7) as u8).collect();
        region.write(&record).unwrap();
        region.write(&record).unwrap();
        let mut back = vec![0u8; record.len()];
        region.read(&mut back).unwrap();
        assert_eq!(back, record);
        let flash = region.release();
        assert_eq!(flash.erases, 2);
        // The padding of the last unit and the rest of the region: erased.
        assert!(flash.bytes[1024 + 1147..3072].iter().all(|&b| b == 0xff));
        // Outside the region: untouched.
        assert!(flash.bytes[..1024].iter().all(|&b| b == 0));
        assert!(flash.bytes[3072..].iter().all(|&b| b == 0));
    }

    /// Flash that ignores writes (an emulator's ROM) is found out.
    #[test]
    fn a_write_the_flash_did_not_take_is_an_error() {
        let mut flash = RamFlash::new(2048);
        flash.rom = true;
        let mut region = FlashRegion::new(flash, 0, 1024);
        assert_eq!(region.write(&[1, 2, 3]), Err(Error::Verify { offset: 0 }));
    }

    /// Too many bytes are refused before anything is erased.
    #[test]
    fn a_record_larger_than_the_region_is_refused() {
        let mut region = FlashRegion::new(RamFlash::new(2048), 0, 1024);
        assert_eq!(
            region.write(&[0u8; 1025]),
            Err(Error::TooLarge {
                len: 1025,
                capacity: 1024
            })
        );
        assert_eq!(region.release().erases, 0);
    }

    /// The motion table's record through the region: a stored set survives
    /// a "reset" (a new region on the same flash) and passes the record's
    /// checks; a flipped bit in flash is caught by its CRC.
    #[test]
    fn the_motion_table_record_survives_in_flash() {
        use fuzzy_nostd::Behaviour;
        use onboard_protocol::{SlotEntry, params_hash, record};
        const SLOTS: usize = onboard_protocol::DEFAULT_SLOTS;
        let mut image = vec![0u8; record::len(SLOTS)];
        record::format(&mut image, SLOTS).unwrap();
        let values = fuzzy_nostd::WalkParams::DEFAULT.to_array();
        let hash = params_hash(Behaviour::Walk, &values);
        let entry = SlotEntry::new(Behaviour::Walk, &values, hash).unwrap();
        record::store(&mut image, 3, Some(&entry)).unwrap();
        let mut region = FlashRegion::new(RamFlash::new(4096), 0, 2048);
        region.write(&image).unwrap();

        let mut region = FlashRegion::new(region.release(), 0, 2048);
        let mut back = vec![0u8; record::len(SLOTS)];
        region.read(&mut back).unwrap();
        record::check(&back, SLOTS).unwrap();
        let restored = record::entry(&back, 3).unwrap().unwrap();
        assert_eq!(restored.hash(), hash);
        assert_eq!(record::entry(&back, 0).unwrap(), None);

        let mut flash = region.release();
        flash.bytes[100] ^= 0x04;
        let mut region = FlashRegion::new(flash, 0, 2048);
        region.read(&mut back).unwrap();
        assert!(matches!(
            record::check(&back, SLOTS),
            Err(onboard_protocol::Error::RecordCrc { .. })
        ));
        // Erased flash (a new board) holds no record.
        let mut region = FlashRegion::new(RamFlash::new(4096), 0, 2048);
        region.write(&[]).unwrap();
        region.read(&mut back).unwrap();
        assert!(matches!(
            record::check(&back, SLOTS),
            Err(onboard_protocol::Error::RecordMissing { .. })
        ));
    }
}
