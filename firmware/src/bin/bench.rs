//! `cargo xtask bench firmware`, the robot's half: counts SysTick cycles per
//! controller tick of the default walk and kick, and of a calibration loop of
//! known length, then prints them over semihosting. Under
//! `qemu -icount shift=0` every instruction takes the same virtual time, so
//! the host turns counts into instructions with the calibration.
//!
//! ```text
//! calibration INSTRUCTIONS COUNTS
//! walk TICKS TOTAL_COUNTS MAX_COUNTS DIGEST
//! kick TICKS TOTAL_COUNTS MAX_COUNTS DIGEST
//! math sinf|expf CALLS COUNTS (what the controllers' maths costs)
//! robot BYTES                 (the size of the main loop's state: handler, table, storage)
//! end
//! ```
//!
//! The digests are those of `fuzzy-nostd/tests/golden/controllers.txt`.

#![no_std]
#![no_main]
#![forbid(unsafe_code)]

use core::hint::black_box;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use fuzzy_nostd::{Controller, KickController, KickParams, WalkController, WalkParams};
use gaitlab_firmware::board::mps2_an386::{self, Mps2An386, SLOTS, Stopwatch};
use gaitlab_firmware::golden::{DT, Fnv1a, TICKS, canonical_bits};
use gaitlab_firmware::robot::Robot;
use panic_semihosting as _;

/// The argument of the calibration loop: `cortex_m::asm::delay(n)` (0.7.10,
/// pinned by `Cargo.lock`) runs `n + 1` iterations of two instructions
/// (`subs`, `bne`). Under `-icount shift=0` the 25 MHz SysTick should count
/// once per 40 instructions; the host checks that the loop agrees.
const CALIBRATION_CYCLES: u32 = 1_000_000;

#[entry]
fn main() -> ! {
    let Some(board) = mps2_an386::take() else {
        panic!("the board was taken twice");
    };
    let stopwatch = board.timer.into_stopwatch();

    let start = stopwatch.now();
    cortex_m::asm::delay(CALIBRATION_CYCLES);
    let counts = Stopwatch::between(start, stopwatch.now());
    let instructions = 2 * (CALIBRATION_CYCLES + 1);
    hprintln!("calibration {} {}", instructions, counts);

    if let Ok(walk) = WalkController::new(&WalkParams::DEFAULT) {
        measure("walk", &walk, &stopwatch);
    }
    if let Ok(kick) = KickController::new(&KickParams::DEFAULT) {
        measure("kick", &kick, &stopwatch);
    }
    math("sinf", libm::sinf, &stopwatch);
    math("expf", |x| libm::expf(-x), &stopwatch);
    type QemuRobot = Robot<
        <Mps2An386 as Parts>::L,
        <Mps2An386 as Parts>::T,
        <Mps2An386 as Parts>::S,
        <Mps2An386 as Parts>::A,
        <Mps2An386 as Parts>::P,
        SLOTS,
    >;
    hprintln!("robot {}", core::mem::size_of::<QemuRobot>());
    hprintln!("end");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

/// The parts of a board type, to name the robot's type.
trait Parts {
    type L;
    type T;
    type S;
    type A;
    type P;
}

impl<L, T, S, A, P> Parts for gaitlab_firmware::board::Board<L, T, S, A, P> {
    type L = L;
    type T = T;
    type S = S;
    type A = A;
    type P = P;
}

/// Times [`MATH_CALLS`] calls of `f` on arguments spread over `[0, 2π)` and
/// prints `math NAME CALLS COUNTS`.
fn math(name: &str, f: impl Fn(f32) -> f32, stopwatch: &Stopwatch) {
    let mut sum = 0.0f32;
    let start = stopwatch.now();
    for i in 0..MATH_CALLS {
        sum += f(black_box(
            i as f32 * (core::f32::consts::TAU / MATH_CALLS as f32),
        ));
    }
    let counts = Stopwatch::between(start, stopwatch.now());
    black_box(sum);
    hprintln!("math {} {} {}", name, MATH_CALLS, counts);
}

/// Calls per function in [`math`].
const MATH_CALLS: u32 = 1000;

/// Times every tick of a trial of `controller` and prints the line.
fn measure<C: Controller>(name: &str, controller: &C, stopwatch: &Stopwatch) {
    let mut state = controller.initial_state();
    let mut digest = Fnv1a::new();
    let (mut total, mut max) = (0u32, 0u32);
    for tick in 1..=TICKS {
        let start = stopwatch.now();
        let targets = controller.step(&mut state, black_box(tick as f32 * DT), DT);
        let counts = Stopwatch::between(start, stopwatch.now());
        total = total.wrapping_add(counts);
        max = max.max(counts);
        for angle in targets.as_array() {
            digest.eat(&canonical_bits(*angle).to_le_bytes());
        }
    }
    let digest = digest.finish();
    hprintln!("{} {} {} {} {:016x}", name, TICKS, total, max, digest);
}
