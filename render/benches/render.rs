//! Milliseconds per rendered frame of a 20-s walking trial at 25 frames per
//! second (500 frames into one GIF), against the time the same trial takes
//! to simulate. Run with `cargo xtask bench render`.
//!
//! Each figure is the best of a few runs (the run least disturbed by the
//! machine). The simulation and the verdict are on one thread; the GIF is
//! timed on one thread and on all cores (same bytes). Drawing each frame
//! from scratch, as a filmstrip does, is timed too.

use std::time::Instant;

use fuzzy_nostd::WalkParams;
use gaitlab_render::{Animation, Options, Replay, gif_on_threads};
use gaitlab_sim::{Environment, Gait, Simulator, Trace};

fn best_ms<T>(runs: u32, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..runs {
        let start = Instant::now();
        let value = std::hint::black_box(f());
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
        last = Some(value);
    }
    (best, last.expect("at least one run"))
}

fn main() {
    let sim = Simulator::robovie_m().expect("the shipped robot loads");
    let settings = sim.settings();
    let gait = Gait::Walk(WalkParams::DEFAULT);
    let environment = Environment::nominal();
    let (simulate_ms, _) = best_ms(5, || sim.run(&gait, &environment, 0));
    let (traced_ms, trace) = best_ms(3, || {
        let mut trace = Trace::default();
        sim.run_traced(&gait, &environment, 0, Some(&mut trace));
        trace
    });

    let options = Options::default();
    let replay = Replay::new(sim.model(), trace, &settings).expect("a trace with ticks");
    let animation = Animation::new(&replay, None, &options).expect("default options");
    let frames = animation.len();
    let (draw_ms, _) = best_ms(3, || {
        (0..frames)
            .map(|i| animation.frame_rgba(i).map(|f| f.len()).unwrap_or(0))
            .sum::<usize>()
    });
    let (gif_ms, bytes) = best_ms(3, || {
        gif_on_threads(&animation, 1).expect("the GIF encodes")
    });
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (parallel_ms, parallel) = best_ms(3, || {
        gif_on_threads(&animation, threads).expect("the GIF encodes")
    });
    assert!(
        parallel == bytes,
        "the GIF depends on the number of threads"
    );

    println!(
        "replay of a {} s walking trial (default gait, nominal): {frames} frames of {} x {} at {} fps",
        settings.walk_seconds, options.width, options.height, options.fps
    );
    println!(
        "  simulate the trial:        {simulate_ms:8.1} ms  ({traced_ms:.1} ms with its trace)"
    );
    println!(
        "  render the GIF:            {gif_ms:8.1} ms  = {:.3} ms per frame on one thread, {} kB",
        gif_ms / frames as f64,
        bytes.len() / 1024
    );
    println!(
        "  render the GIF:            {parallel_ms:8.1} ms  = {:.3} ms per frame on {threads} threads",
        parallel_ms / frames as f64,
    );
    println!(
        "  draw frames one by one:    {draw_ms:8.1} ms  = {:.3} ms per frame (no background kept)",
        draw_ms / frames as f64
    );
    let verdict = if gif_ms < simulate_ms {
        "faster than"
    } else {
        "SLOWER than"
    };
    println!(
        "  rendering on one thread is {verdict} simulating ({:.2}x the trial's time)",
        gif_ms / simulate_ms
    );
}
