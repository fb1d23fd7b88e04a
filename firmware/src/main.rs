//! The robot firmware on QEMU's `mps2-an386`: the protocol on UART0, the
//! controller on SysTick, the log through defmt over semihosting. `cargo run`
//! (from `firmware/`) starts it with UART0 on a pseudo-terminal and the log
//! decoded (`cargo xtask qemu`); `gaitlab robot --port /dev/pts/N` talks to
//! it.

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use defmt_semihosting as _;
use fuzzy_nostd::Behaviour;
use gaitlab_firmware::board::mps2_an386::{self, SLOTS};
use gaitlab_firmware::robot::Robot;
use onboard_protocol::{Error, HandlerConfig, PROTOCOL_VERSION, record};

/// The control period: 80 Hz, the simulation's control rate
/// (`gaitlab_sim::Settings::default()`), so that a parameter set runs on the
/// robot at the rate it was scored at, and the hardware-in-the-loop trial
/// steps the controller on the simulation's clock (`cargo xtask golden`
/// checks that the two agree).
const CONTROL_PERIOD_US: u32 = 12_500;

#[entry]
fn main() -> ! {
    let Some(board) = mps2_an386::take() else {
        defmt::panic!("the board was taken twice");
    };
    let config = HandlerConfig {
        period_us: CONTROL_PERIOD_US,
        ..HandlerConfig::DEFAULT
    };
    let robot: Robot<_, _, _, _, _, SLOTS> = Robot::new(board, config);
    defmt::info!(
        "gaitlab-firmware {=str}: protocol {=u8} on UART0, {=usize} slots, tick every {=u32} us",
        env!("CARGO_PKG_VERSION"),
        PROTOCOL_VERSION,
        SLOTS,
        config.period_us,
    );
    let storage = &robot.board().storage;
    match storage.ignored() {
        Some(reason) => log_ignored(reason),
        None => defmt::info!(
            "table: restored {=usize} committed sets from the retained record",
            robot.handler().table().iter().count()
        ),
    }
    if let Some((reason, slots)) = storage.refused() {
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
    robot.run()
}

/// Logs why the retained record was ignored, as a kind and two numbers
/// (what the record has, what this build expects), in the words `cargo
/// xtask golden` check 4 looks for. (`Error`'s `Display` formats floats for
/// other variants; the firmware links no `core::fmt` formatting at all.)
fn log_ignored(reason: &Error) {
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

/// A panic: its place in the log (the message would need `core::fmt`), then
/// QEMU exits with a failure (on a probe, the debugger sees the exit call).
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    match info.location() {
        Some(at) => defmt::error!("panicked at {=str}:{=u32}", at.file(), at.line()),
        None => defmt::error!("panicked"),
    }
    exit_failure()
}

/// `defmt::panic!` (its message is logged already): exits as a panic does.
#[defmt::panic_handler]
fn defmt_panic() -> ! {
    exit_failure()
}

/// Ends the run with a failure status (QEMU's exit code 1).
fn exit_failure() -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
