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
use gaitlab_firmware::board::mps2_an386::{self, SLOTS};
use gaitlab_firmware::boot;
use gaitlab_firmware::robot::Robot;
use onboard_protocol::{HandlerConfig, PROTOCOL_VERSION};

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
        Some(reason) => boot::log_ignored(reason),
        None => defmt::info!(
            "table: restored {=usize} committed sets from the retained record",
            robot.handler().table().iter().count()
        ),
    }
    if let Some((reason, slots)) = storage.refused() {
        boot::log_refused(reason, slots);
    }
    robot.run()
}

/// A panic: its place in the log (the message would need `core::fmt`), then
/// QEMU exits with a failure (on a probe, the debugger sees the exit call).
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    boot::log_panic(info);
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
