//! Host nanoseconds per controller step, for both behaviours.
//!
//! Run with `cargo xtask bench fuzzy`. Each figure is the best of several
//! runs of a 20-s trial at 100 Hz with default parameters, divided by its
//! 2000 steps: the best run is the one least disturbed by the machine.

use std::hint::black_box;
use std::time::Instant;

use fuzzy_nostd::{Controller, KickController, KickParams, WalkController, WalkParams};

const TICKS: u32 = 2000;
const DT: f32 = 0.01;
const RUNS: u32 = 200;

fn nanoseconds_per_step<C: Controller>(controller: &C) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..RUNS {
        let mut state = controller.initial_state();
        let start = Instant::now();
        for tick in 1..=TICKS {
            black_box(controller.step(&mut state, black_box(tick as f32 * DT), DT));
        }
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / f64::from(TICKS));
    }
    best
}

fn main() {
    let walk = WalkController::new(&WalkParams::DEFAULT).expect("default walk parameters");
    let kick = KickController::new(&KickParams::DEFAULT).expect("default kick parameters");
    println!("fuzzy-nostd controller step, host, best of {RUNS} x {TICKS} steps:");
    println!(
        "  walk  {:8.1} ns/step  (1 input, 6 outputs, 18 rules)",
        nanoseconds_per_step(&walk)
    );
    println!(
        "  kick  {:8.1} ns/step  (2 inputs, 4 outputs, 12 rules)",
        nanoseconds_per_step(&kick)
    );
}
