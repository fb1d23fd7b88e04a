//! The board for QEMU's `mps2-an386` machine (an ARM MPS2 FPGA board with
//! the AN386 Cortex-M4 image): what CI runs the firmware on.
//!
//! | capability | here |
//! |---|---|
//! | [`SerialLink`] | [`CmsdkUart`]: UART0, an ARM CMSDK APB UART at `0x4000_4000` (`-serial pty` or `-chardev` on the host) |
//! | [`TickTimer`] | [`SysTickTimer`]: the core's SysTick on the 25 MHz system clock |
//! | [`ServoOutputs`] | [`TelemetryServos`]: no servos; keeps the targets, which reach the host in the protocol's telemetry frames |
//! | [`Accelerometer`] | [`StillAccelerometer`]: the robot upright and still |
//! | [`TableStorage`](super::TableStorage) | [`RecordStorage`] on [`RECORD_LEN`] bytes of RAM in `.uninit` (retained across a reset) |
//!
//! This is the only module with `unsafe`: the UART's registers are memory
//! mapped, the retained record is a `static mut`, and the semihosting
//! command line is a call into the debugger.
//!
//! The table record lives in cortex-m-rt's `.uninit` section, which the
//! runtime neither zeroes nor initialises, so a reset (QEMU's
//! `system_reset`, or SYSRESETREQ) leaves it as the firmware wrote it; QEMU
//! starts with it zeroed, which [`RecordStorage::open`] reads as "no
//! record". Its address moves when the firmware's `.bss` changes size, so a
//! new firmware build finds no valid record there and starts empty.
//! `cargo xtask golden` resets the guest and reads the table back.

#![allow(unsafe_code)]

use core::mem::MaybeUninit;
use core::ptr;

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use fuzzy_nostd::JointTargets;

use super::{Accelerometer, Board, RecordStorage, SerialLink, ServoOutputs, TickTimer};

/// The system clock of the MPS2 FPGA images, which also clocks SysTick.
pub const CORE_HZ: u32 = 25_000_000;

/// UART0's register block.
const UART0_BASE: usize = 0x4000_4000;

/// The board's motion table capacity.
pub const SLOTS: usize = onboard_protocol::DEFAULT_SLOTS;

/// The bytes of the retained motion-table record ([`onboard_protocol::record`]).
pub const RECORD_LEN: usize = onboard_protocol::record::len(SLOTS);

/// The record in 32-bit words (the section is word-aligned).
const RECORD_WORDS: usize = RECORD_LEN.div_ceil(4);

/// The retained record: in `.uninit`, which cortex-m-rt neither zeroes nor
/// initialises (see the module documentation). Only [`retained_record`]
/// touches it.
#[unsafe(link_section = ".uninit.gaitlab_table")]
static mut TABLE_RECORD: MaybeUninit<[u32; RECORD_WORDS]> = MaybeUninit::uninit();

/// The complete QEMU board.
pub type Mps2An386 =
    Board<CmsdkUart, SysTickTimer, TelemetryServos, StillAccelerometer, RecordStorage<'static>>;

/// Takes the board: `None` if it was already taken (the core peripherals
/// can be taken once, and the UART and the retained record are handed out
/// with them).
pub fn take() -> Option<Mps2An386> {
    let core = cortex_m::Peripherals::take()?;
    Some(Board {
        link: CmsdkUart::uart0(115_200),
        timer: SysTickTimer::new(core.SYST),
        servos: TelemetryServos::default(),
        accelerometer: StillAccelerometer,
        storage: RecordStorage::open(retained_record(), SLOTS),
    })
}

/// The retained record's bytes, as they survived the last reset. Called
/// once, from [`take`] after `Peripherals::take` succeeded.
fn retained_record() -> &'static mut [u8] {
    let words = (&raw mut TABLE_RECORD).cast::<u32>();
    for i in 0..RECORD_WORDS {
        // SAFETY: `i < RECORD_WORDS`, so `words + i` is an aligned word of
        // `TABLE_RECORD`, and no reference to it exists yet. Reading what the
        // last run (or the power-up) left there and writing it back gives
        // every byte a value written by this program before any reference
        // to the bytes is made.
        unsafe {
            let word = words.add(i);
            word.write_volatile(word.read_volatile());
        }
    }
    // SAFETY: the bytes are initialised (above), `RECORD_LEN <= 4 *
    // RECORD_WORDS`, and `take` calls this at most once (it returns before
    // this on a second call), so this is the only reference to the record
    // for the rest of the program.
    unsafe { core::slice::from_raw_parts_mut(words.cast::<u8>(), RECORD_LEN) }
}

/// An ARM CMSDK APB UART (data, state, control and baud-divider registers).
#[derive(Debug)]
pub struct CmsdkUart {
    base: usize,
}

/// Register offsets and bits of the CMSDK APB UART.
mod reg {
    pub const DATA: usize = 0x00;
    pub const STATE: usize = 0x04;
    pub const CTRL: usize = 0x08;
    pub const BAUDDIV: usize = 0x10;
    /// STATE: the transmit buffer is full.
    pub const TX_FULL: u32 = 1 << 0;
    /// STATE: the receive buffer holds a byte.
    pub const RX_FULL: u32 = 1 << 1;
    /// CTRL: transmitter and receiver enabled.
    pub const TX_RX_ENABLE: u32 = 0b11;
}

impl CmsdkUart {
    /// UART0, enabled at `baud` (QEMU ignores the rate but refuses a
    /// divider under 16).
    fn uart0(baud: u32) -> Self {
        let uart = CmsdkUart { base: UART0_BASE };
        uart.write_reg(reg::BAUDDIV, (CORE_HZ / baud.max(1)).max(16));
        uart.write_reg(reg::CTRL, reg::TX_RX_ENABLE);
        uart
    }

    fn read_reg(&self, offset: usize) -> u32 {
        // SAFETY: `base + offset` is one of the UART's 32-bit registers
        // (aligned, always mapped on this machine); a volatile read of it has
        // no effect on memory Rust knows about.
        unsafe { ptr::read_volatile((self.base + offset) as *const u32) }
    }

    fn write_reg(&self, offset: usize, value: u32) {
        // SAFETY: as in `read_reg`; writing a UART register changes only the
        // device's state. Only the one `CmsdkUart` from `take()` exists.
        unsafe { ptr::write_volatile((self.base + offset) as *mut u32, value) }
    }
}

impl SerialLink for CmsdkUart {
    fn read_byte(&mut self) -> Option<u8> {
        if self.read_reg(reg::STATE) & reg::RX_FULL == 0 {
            return None;
        }
        Some((self.read_reg(reg::DATA) & 0xff) as u8)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            while self.read_reg(reg::STATE) & reg::TX_FULL != 0 {}
            self.write_reg(reg::DATA, u32::from(byte));
        }
    }
}

/// SysTick as the control tick (polled: no interrupt).
pub struct SysTickTimer {
    syst: SYST,
}

impl SysTickTimer {
    /// The timer, stopped.
    pub fn new(mut syst: SYST) -> Self {
        syst.disable_counter();
        syst.disable_interrupt();
        SysTickTimer { syst }
    }

    /// Turns the timer into a free-running stopwatch (for benchmarks).
    pub fn into_stopwatch(mut self) -> Stopwatch {
        self.syst.set_clock_source(SystClkSource::Core);
        self.syst.set_reload(Stopwatch::MASK);
        self.syst.clear_current();
        self.syst.enable_counter();
        Stopwatch { _syst: self.syst }
    }
}

impl TickTimer for SysTickTimer {
    fn start(&mut self, period_us: u32) {
        let ticks = u64::from(CORE_HZ) * u64::from(period_us.max(1)) / 1_000_000;
        let reload = u32::try_from(ticks.saturating_sub(1))
            .unwrap_or(Stopwatch::MASK)
            .clamp(1, Stopwatch::MASK);
        self.syst.disable_counter();
        self.syst.set_clock_source(SystClkSource::Core);
        self.syst.set_reload(reload);
        self.syst.clear_current();
        self.syst.enable_counter();
    }

    fn tick_elapsed(&mut self) -> bool {
        self.syst.has_wrapped()
    }
}

/// SysTick counting down freely over its 24 bits, one count per core clock
/// cycle (under `qemu -icount shift=0`, a fixed number of instructions).
pub struct Stopwatch {
    _syst: SYST,
}

impl Stopwatch {
    /// The counter's 24 bits.
    pub const MASK: u32 = 0x00ff_ffff;

    /// The counter now (it counts down).
    pub fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// Counts from `start` to `end` (both from [`Stopwatch::now`]), correct
    /// over at most one wrap.
    pub fn between(start: u32, end: u32) -> u32 {
        start.wrapping_sub(end) & Self::MASK
    }
}

/// Servo outputs of a board without servos: the last targets are kept, and
/// reach the host in the protocol's `Telemetry` frames.
#[derive(Debug, Clone, Default)]
pub struct TelemetryServos {
    last: Option<JointTargets>,
    applied: u32,
}

impl TelemetryServos {
    /// The targets applied last.
    pub fn last(&self) -> Option<&JointTargets> {
        self.last.as_ref()
    }

    /// How many times targets were applied.
    pub fn applied(&self) -> u32 {
        self.applied
    }
}

impl ServoOutputs for TelemetryServos {
    fn apply(&mut self, targets: &JointTargets) {
        self.last = Some(*targets);
        self.applied = self.applied.wrapping_add(1);
    }
}

/// The accelerometer of a robot that stands still and upright.
#[derive(Debug, Clone, Copy, Default)]
pub struct StillAccelerometer;

impl Accelerometer for StillAccelerometer {
    fn read(&mut self) -> [f32; 2] {
        [0.0, 0.0]
    }
}

/// The semihosting command line (QEMU's `-semihosting-config arg=...`,
/// joined by spaces) read into `buffer`; `None` if the debugger has none.
pub fn command_line(buffer: &mut [u8]) -> Option<&str> {
    /// SYS_GET_CMDLINE.
    const GET_CMDLINE: usize = 0x15;
    let mut block = [buffer.as_mut_ptr() as usize, buffer.len()];
    // SAFETY: SYS_GET_CMDLINE writes at most `block[1]` bytes to `block[0]`,
    // which is `buffer`, and the length it wrote to `block[1]`; both stay
    // alive and exclusively borrowed for the call.
    let status =
        unsafe { cortex_m_semihosting::syscall1(GET_CMDLINE, block.as_mut_ptr() as usize) };
    if status != 0 {
        return None;
    }
    let len = block[1].min(buffer.len());
    core::str::from_utf8(buffer.get(..len)?).ok()
}
