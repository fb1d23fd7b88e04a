//! The robot firmware on QEMU's `mps2-an386`: the protocol on UART0, the
//! controller on SysTick. `cargo run` (from `firmware/`) starts it with UART0
//! on a pseudo-terminal; `gaitlab robot --port /dev/pts/N` talks to it.

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use gaitlab_firmware::board::mps2_an386::{self, SLOTS};
use gaitlab_firmware::robot::Robot;
use onboard_protocol::{HandlerConfig, PROTOCOL_VERSION};
use panic_semihosting as _;

/// The control period: 80 Hz, the simulation's control rate
/// (`gaitlab_sim::Settings::default()`), so that a parameter set runs on the
/// robot at the rate it was scored at, and the hardware-in-the-loop trial
/// steps the controller on the simulation's clock (`cargo xtask golden`
/// checks that the two agree).
const CONTROL_PERIOD_US: u32 = 12_500;

#[entry]
fn main() -> ! {
    let Some(board) = mps2_an386::take() else {
        panic!("the board was taken twice");
    };
    let config = HandlerConfig {
        period_us: CONTROL_PERIOD_US,
        ..HandlerConfig::DEFAULT
    };
    let robot: Robot<_, _, _, _, _, SLOTS> = Robot::new(board, config);
    hprintln!(
        "gaitlab-firmware {}: protocol {} on UART0, {} slots, tick every {} us",
        env!("CARGO_PKG_VERSION"),
        PROTOCOL_VERSION,
        SLOTS,
        config.period_us,
    );
    robot.run()
}
