//! The board layer: what the firmware needs from the hardware, one small
//! trait per capability, so that a board is a module that implements them.
//!
//! [`mps2_an386`] is the board for QEMU; a real robot's board (an STM32F4
//! with PWM servo outputs, an I2C accelerometer and a flash page for the
//! table, say) implements the same traits in a module of its own, and
//! [`crate::robot::Robot`] runs unchanged on it.

// No `#![forbid(unsafe_code)]` here: it would bind the board modules below,
// and `mps2_an386` needs MMIO. The crate denies `unsafe` everywhere else.

#[cfg(target_arch = "arm")]
pub mod mps2_an386;
#[cfg(feature = "board-stm32f405")]
pub mod stm32f405;

use fuzzy_nostd::JointTargets;
use onboard_protocol::{Error, SlotEntry, record};

/// The serial link to the host (RS-232 on the Robovie-M, a UART here).
pub trait SerialLink {
    /// The next received byte, if one is waiting; never blocks.
    fn read_byte(&mut self) -> Option<u8>;

    /// Sends `bytes`, waiting while the transmitter is busy.
    fn write(&mut self, bytes: &[u8]);
}

/// The control tick: a periodic timer the main loop polls.
pub trait TickTimer {
    /// Starts (or restarts) ticking every `period_us` microseconds.
    fn start(&mut self, period_us: u32);

    /// Whether a period ended since the last call; each end is reported
    /// once (periods missed by a slow loop are not queued).
    fn tick_elapsed(&mut self) -> bool;
}

/// The servo outputs: where joint targets go.
pub trait ServoOutputs {
    /// Drives every joint toward `targets` (radians, inside the limits).
    fn apply(&mut self, targets: &JointTargets);
}

/// The body's 2-axis accelerometer.
pub trait Accelerometer {
    /// The acceleration now, in m/s²: x forward, y to the robot's left.
    fn read(&mut self) -> [f32; 2];
}

/// Storage that keeps the motion table's committed sets across resets.
///
/// [`crate::robot::Robot`] calls [`TableStorage::load`] once per slot at
/// start and [`TableStorage::store`] only when a slot's committed set
/// changed (a commit, or an erase of a committed set), never for a staged
/// upload.
pub trait TableStorage {
    /// The set stored for `slot`, if any.
    fn load(&mut self, slot: u8) -> Option<SlotEntry>;

    /// Stores `entry` as `slot`'s set (`None`: the slot is empty).
    fn store(&mut self, slot: u8, entry: Option<&SlotEntry>);
}

/// A board: one of each capability.
#[derive(Debug)]
pub struct Board<L, T, S, A, P> {
    /// The link to the host.
    pub link: L,
    /// The control tick.
    pub timer: T,
    /// The servo outputs.
    pub servos: S,
    /// The accelerometer.
    pub accelerometer: A,
    /// The motion table's storage.
    pub storage: P,
}

/// Storage in an [`onboard_protocol::record`] kept in memory that survives a
/// reset (retained RAM, or a RAM image of a flash sector): versioned, tied
/// to this build's parameter schemas, checksummed.
///
/// [`RecordStorage::open`] checks the record it finds; one that is not a
/// valid record of this build (no magic, another format version or slot
/// count, a CRC mismatch, another schema) is ignored with its reason kept
/// for the boot log ([`RecordStorage::ignored`]) and replaced by an empty
/// record, so the table starts empty. A valid record's sets are rebuilt
/// through [`SlotEntry::new`] on [`TableStorage::load`]; a set the schema
/// refuses is never handed out, its slot is emptied and the reason kept
/// ([`RecordStorage::refused`]). Every [`TableStorage::store`] rewrites
/// one entry and the CRC.
#[derive(Debug)]
pub struct RecordStorage<'m> {
    record: &'m mut [u8],
    ignored: Option<Error>,
    refused: Option<Error>,
    refused_slots: u8,
}

impl<'m> RecordStorage<'m> {
    /// The record for `slots` slots at the start of `memory`, checked (see
    /// the type's documentation).
    pub fn open(memory: &'m mut [u8], slots: usize) -> Self {
        let ignored = record::check(memory, slots).err();
        if ignored.is_some() {
            // Nothing is lost: an invalid record is never read. Should the
            // memory be too short, every store fails too, and `ignored`
            // says why.
            let _ = record::format(memory, slots);
        }
        RecordStorage {
            record: memory,
            ignored,
            refused: None,
            refused_slots: 0,
        }
    }

    /// Why the record found at start was ignored (and the table started
    /// empty); `None` if it was used.
    pub fn ignored(&self) -> Option<&Error> {
        self.ignored.as_ref()
    }

    /// Why the first refused slot of a used record was refused, and how many
    /// slots were (each starts empty).
    pub fn refused(&self) -> Option<(&Error, u8)> {
        self.refused.as_ref().map(|e| (e, self.refused_slots))
    }

    /// The record's bytes.
    pub fn bytes(&self) -> &[u8] {
        self.record
    }
}

impl TableStorage for RecordStorage<'_> {
    fn load(&mut self, slot: u8) -> Option<SlotEntry> {
        if self.ignored.is_some() {
            // Formatted empty at `open`.
            return None;
        }
        match record::entry(self.record, slot) {
            Ok(entry) => entry,
            Err(error) => {
                self.refused_slots = self.refused_slots.saturating_add(1);
                self.refused.get_or_insert(error);
                // The table and the record agree again: the slot is empty.
                let _ = record::store(self.record, slot, None);
                None
            }
        }
    }

    fn store(&mut self, slot: u8, entry: Option<&SlotEntry>) {
        // A slot past the record's capacity cannot be kept; the table itself
        // has no such slot, so this does not happen.
        let _ = record::store(self.record, slot, entry);
    }
}
