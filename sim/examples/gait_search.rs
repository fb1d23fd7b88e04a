//! Random search, on the learning simulation only, for walking gaits that
//! step: every step cycle lifts each foot clear of the floor, and the robot
//! never falls. A design aid for the default gait (the paper's "stable, but
//! not very effective" starting point); it never looks at a reality profile.
//!
//! ```text
//! cargo run --release -p gaitlab-sim --example gait_search -- [samples] [seed] [spread] [NAME=VALUE...]
//!
//! Each parameter is drawn uniformly within `spread` (a fraction of its
//! range, default 1: anywhere) of the default, or of `NAME=VALUE`.
//! ```

use fuzzy_nostd::WalkParams;
use gaitlab_sim::{Environment, Gait, Simulator, Trace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

fn main() {
    let sim = Simulator::robovie_m().expect("the shipped robot loads");
    let mut args = std::env::args().skip(1);
    let samples: usize = args.next().map_or(64, |a| a.parse().expect("samples"));
    let seed: u64 = args.next().map_or(0, |a| a.parse().expect("seed"));
    let spread: f32 = args.next().map_or(1.0, |a| a.parse().expect("spread"));
    let mut centre = WalkParams::DEFAULT.to_array();
    for arg in args {
        let (name, value) = arg.split_once('=').expect("NAME=VALUE");
        let (index, _) = WalkParams::SCHEMA.find(name).expect("a walking parameter");
        centre[index] = value.parse().expect("a number");
    }
    let nominal = Environment::nominal();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let candidates: Vec<WalkParams> = (0..samples)
        .map(|_| {
            let mut values = centre;
            for (value, spec) in values.iter_mut().zip(WalkParams::SCHEMA.params) {
                let unit: f32 = rng.random_range(-1.0..1.0);
                *value = (*value + unit * spread * (spec.max - spec.min)).clamp(spec.min, spec.max);
            }
            WalkParams::from_slice(&values).expect("inside the bounds")
        })
        .collect();
    // ROBUST=N,R: also try N copies of each candidate with every parameter
    // moved by up to R of its range, and score the worst of them: a default
    // must keep stepping when the robot is not quite the model.
    let (copies, jitter) = std::env::var("ROBUST").ok().map_or((0, 0.0), |v| {
        let (n, r) = v.split_once(',').expect("ROBUST=N,R");
        (n.parse().expect("N"), r.parse().expect("R"))
    });
    // FULL=1: score on the simulation's full 22-joint model (no profile, no
    // noise) as well, and keep the worse of the two.
    let mut worlds = vec![nominal];
    if std::env::var_os("FULL").is_some() {
        let full = Environment::from_toml_str("model = \"full\"", "full".as_ref())
            .expect("the full model");
        worlds.push(full);
    }
    let score = |params: &WalkParams| {
        let mut worst = (f64::INFINITY, f32::INFINITY);
        for world in &worlds {
            let mut trace = Trace::default();
            let result = sim.run_traced(&Gait::Walk(*params), world, 0, Some(&mut trace));
            let lift = lowest_cycle_lift(&sim, &trace, params.frequency);
            let fitness = if result.fell() {
                f64::NEG_INFINITY
            } else {
                result.fitness
            };
            worst = (worst.0.min(fitness), worst.1.min(lift));
            if !fitness.is_finite() {
                break;
            }
        }
        worst
    };
    let mut scored: Vec<(f64, f32, WalkParams)> = candidates
        .par_iter()
        .enumerate()
        .map(|(i, params)| {
            let (mut fitness, mut lift) = score(params);
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + i as u64);
            for _ in 0..copies {
                if !fitness.is_finite() || lift < 0.005 {
                    break;
                }
                let mut values = params.to_array();
                for (value, spec) in values.iter_mut().zip(WalkParams::SCHEMA.params) {
                    let unit: f32 = rng.random_range(-1.0..1.0);
                    *value =
                        (*value + unit * jitter * (spec.max - spec.min)).clamp(spec.min, spec.max);
                }
                let (f, l) = score(&WalkParams::from_slice(&values).expect("inside the bounds"));
                fitness = fitness.min(f);
                lift = lift.min(l);
            }
            (fitness, lift, *params)
        })
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (fitness, lift, params) in scored.iter().take(10) {
        println!(
            "{fitness:8.1} mm  lift {:5.1} mm  {:?}",
            lift * 1e3,
            params.to_array()
        );
    }
    let stepping = scored
        .iter()
        .filter(|s| s.1 >= 0.005 && s.0.is_finite())
        .count();
    let standing = scored.iter().filter(|s| s.0.is_finite()).count();
    println!("{stepping} of {samples} step without falling; {standing} do not fall");
}

/// The smallest, over both feet and every whole step cycle after the first,
/// of the highest lift of that foot's lowest corner within the cycle, in m.
fn lowest_cycle_lift(sim: &Simulator, trace: &Trace, frequency: f32) -> f32 {
    let period = 1.0 / frequency;
    let end = trace.rows.last().map_or(0.0, |row| row.time_s);
    let mut worst = f32::INFINITY;
    let mut cycle = 1;
    while (cycle + 1) as f32 * period <= end {
        let (from, to) = (cycle as f32 * period, (cycle + 1) as f32 * period);
        let mut best = [f32::NEG_INFINITY; 2];
        for row in trace
            .rows
            .iter()
            .filter(|r| r.time_s >= from && r.time_s < to)
        {
            let heights = sim.model().sole_heights(row);
            best[0] = best[0].max(heights[0]);
            best[1] = best[1].max(heights[1]);
        }
        worst = worst.min(best[0].min(best[1]));
        cycle += 1;
    }
    if worst.is_finite() { worst } else { 0.0 }
}
