//! The robot firmware on an STM32F405 board ([`stm32f405`]): the protocol
//! on USART1, the controller on SysTick, the servos and the accelerometer
//! on I2C1, the motion table in flash sector 1, the log through defmt
//! (semihosting, or RTT with the `rtt` feature). Built with
//! `cargo build --profile release-stm32 --features board-stm32f405 --bin
//! stm32f405` (from `firmware/`); `cargo xtask golden` runs it in QEMU's
//! `netduinoplus2`, where no I²C device exists, so it comes up with its
//! outputs disabled and refuses trials.

#![no_std]
#![no_main]
// `deny`, not `forbid`: `cortex_m::singleton!` allows the `unsafe` inside
// it (a `static mut` taken once); this file has none of its own.
#![deny(unsafe_code)]

use cortex_m_rt::entry;
#[cfg(feature = "rtt")]
use defmt_rtt as _;
#[cfg(not(feature = "rtt"))]
use defmt_semihosting as _;
use gaitlab_firmware::board::stm32f405::{
    self, FlashTable, Found, ImuAccelerometer, PwmServos, SERVO_ADDRESSES, SLOTS, SysTickTimer,
    UsartLink,
};
use gaitlab_firmware::boot;
use gaitlab_firmware::robot::Robot;
use onboard_protocol::{HandlerConfig, PROTOCOL_VERSION};

/// The control period: 80 Hz, the simulation's control rate (as on the
/// mps2-an386 board).
const CONTROL_PERIOD_US: u32 = 12_500;

/// The robot on this board.
type Stm32Robot = Robot<UsartLink, SysTickTimer, PwmServos, ImuAccelerometer, FlashTable, SLOTS>;

#[entry]
fn main() -> ! {
    let Some((board, presence)) = stm32f405::take() else {
        defmt::panic!("the board was taken twice, or USART1 refused its configuration");
    };
    // No trial without every servo driver and the accelerometer: a Run (or
    // a lockstep trial) is refused with `BadDuration { max_ms: 0 }`, and
    // the handshake reports `max_trial_ms` 0.
    let config = HandlerConfig {
        period_us: CONTROL_PERIOD_US,
        max_trial_ms: if presence.complete() {
            HandlerConfig::DEFAULT.max_trial_ms
        } else {
            0
        },
        ..HandlerConfig::DEFAULT
    };
    let robot: Stm32Robot = Robot::new(board, config);
    // The robot's state in `.bss`, where the flash and RAM report counts it.
    let Some(robot) = cortex_m::singleton!(: Stm32Robot = robot) else {
        defmt::panic!("the robot was made twice");
    };
    defmt::info!(
        "gaitlab-firmware {=str}: protocol {=u8} on USART1 (STM32F405), {=usize} slots, tick \
         every {=u32} us",
        env!("CARGO_PKG_VERSION"),
        PROTOCOL_VERSION,
        SLOTS,
        config.period_us,
    );
    if !presence.i2c {
        defmt::warn!(
            "I2C1: no controller answers (QEMU emulates none): no servo driver, no accelerometer"
        );
    } else {
        for (address, present) in SERVO_ADDRESSES.into_iter().zip(presence.servo_drivers) {
            if !present {
                defmt::warn!("servos: no PCA9685 answers at {=u8:#x}", address);
            }
        }
        if !presence.accelerometer {
            defmt::warn!("accelerometer: no MPU-6050 answers at 0x68");
        }
    }
    if !presence.complete() {
        defmt::warn!("outputs disabled: every trial is refused (max_trial_ms 0)");
    }
    let storage = robot.board().storage.record();
    match storage.ignored() {
        Some(reason) => boot::log_ignored(reason),
        None => defmt::info!(
            "table: restored {=usize} committed sets from flash sector {=u8}",
            robot.handler().table().iter().count(),
            stm32f405::TABLE_SECTOR
        ),
    }
    if let Found::Valid { entry, skipped } = robot.board().storage.found()
        && skipped > 0
    {
        defmt::warn!(
            "table: the newest {=u32} entries of the flash log hold no valid record (a write \
             cut short?); entry {=u32} of {=u32} used",
            skipped,
            entry,
            robot.board().storage.entries()
        );
    }
    if let Some((reason, slots)) = storage.refused() {
        boot::log_refused(reason, slots);
    }
    loop {
        robot.poll();
    }
}

/// A panic: its place in the log, then [`stop`].
#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    boot::log_panic(info);
    stop()
}

/// `defmt::panic!` (its message is logged already): as a panic.
#[defmt::panic_handler]
fn defmt_panic() -> ! {
    stop()
}

/// Under QEMU (semihosting): exits with status 1.
#[cfg(not(feature = "rtt"))]
fn stop() -> ! {
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

/// On a robot (RTT): resets the MCU, whose start turns every PCA9685
/// channel off before anything else (a PCA9685 keeps its pulses across an
/// MCU reset, so halting here would hold the servos wherever they were).
#[cfg(feature = "rtt")]
fn stop() -> ! {
    cortex_m::peripheral::SCB::sys_reset()
}
