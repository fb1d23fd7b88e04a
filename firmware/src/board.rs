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

use fuzzy_nostd::JointTargets;
use onboard_protocol::SlotEntry;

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

/// Storage in RAM: survives nothing but is what a board without
/// non-volatile memory (QEMU) has.
#[derive(Debug, Clone)]
pub struct RamStorage<const SLOTS: usize> {
    slots: [Option<SlotEntry>; SLOTS],
}

impl<const SLOTS: usize> RamStorage<SLOTS> {
    /// Empty storage.
    pub const fn new() -> Self {
        RamStorage {
            slots: [const { None }; SLOTS],
        }
    }
}

impl<const SLOTS: usize> Default for RamStorage<SLOTS> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const SLOTS: usize> TableStorage for RamStorage<SLOTS> {
    fn load(&mut self, slot: u8) -> Option<SlotEntry> {
        self.slots.get(usize::from(slot))?.clone()
    }

    fn store(&mut self, slot: u8, entry: Option<&SlotEntry>) {
        if let Some(stored) = self.slots.get_mut(usize::from(slot)) {
            *stored = entry.cloned();
        }
    }
}
