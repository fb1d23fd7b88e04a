//! Wall milliseconds per 20-s walking trial on one thread, and trials per
//! second on all cores. Run with `cargo xtask bench sim`.
//!
//! The one-thread figure is the best of five trials (the run least disturbed
//! by the machine), in wall time and, on Linux, in the thread's CPU time
//! (what a trial costs when other work shares the cores); the all-core
//! figure is one batch of trials through `Simulator::run_batch`.

use std::time::Instant;

use fuzzy_nostd::{Behaviour, WalkParams};
use gaitlab_sim::{Environment, Gait, Job, Simulator};

/// The CPU time this thread has run for, in ns, where Linux tells it
/// (`/proc/thread-self/schedstat`): on a machine shared with other work the
/// wall time of a trial includes the time the thread waited for a core.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// The best wall time and the best CPU time (if known) of `runs` trials, in ms.
fn best_ms(sim: &Simulator, environment: &Environment, runs: u32) -> (f64, Option<f64>) {
    let gait = Gait::Walk(WalkParams::DEFAULT);
    let mut wall = f64::INFINITY;
    let mut cpu: Option<f64> = None;
    for seed in 0..runs {
        let cpu_start = thread_cpu_ns();
        let start = Instant::now();
        std::hint::black_box(sim.run(&gait, environment, u64::from(seed)));
        wall = wall.min(start.elapsed().as_secs_f64() * 1e3);
        if let (Some(a), Some(b)) = (cpu_start, thread_cpu_ns()) {
            let ms = b.saturating_sub(a) as f64 * 1e-6;
            cpu = Some(cpu.map_or(ms, |best| best.min(ms)));
        }
    }
    (wall, cpu)
}

fn main() {
    let sim = Simulator::robovie_m().expect("the shipped robot loads");
    let s = sim.settings();
    println!(
        "settings: physics {} Hz, control {} Hz, {} solver iteration(s), {} s walking trial, default gait",
        s.physics_hz, s.control_hz, s.solver_iterations, s.walk_seconds
    );
    for name in ["nominal", "worn-servos"] {
        let environment = Environment::named(name).expect("built-in environment");
        let dof = sim.degrees_of_freedom(Behaviour::Walk, &environment);
        let runs = if name == "nominal" { 5 } else { 3 };
        let (ms, cpu) = best_ms(&sim, &environment, runs);
        let cpu = cpu.map_or(String::new(), |cpu| format!(", {cpu:.1} ms of CPU"));
        println!(
            "  {name:<12} {dof:>2} DOF  {ms:7.1} ms per trial on one thread (best of {runs}{cpu})"
        );
    }

    let nominal = Environment::nominal();
    let threads = rayon::current_num_threads();
    let jobs: Vec<Job<'_>> = (0..(8 * threads as u64))
        .map(|seed| Job {
            gait: Gait::Walk(WalkParams::DEFAULT),
            environment: &nominal,
            seed,
        })
        .collect();
    let start = Instant::now();
    std::hint::black_box(sim.run_batch(&jobs));
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "  nominal batch: {} trials on {threads} threads in {seconds:.2} s = {:.1} trials/s",
        jobs.len(),
        jobs.len() as f64 / seconds
    );
}
