//! Random search, on the learning simulation only, for walking gaits that
//! step (every step cycle lifts each foot clear of the floor, and the robot
//! never falls) or kicks that score. A design aid for the default gaits (the
//! paper's "stable, but not very effective" starting point); it never looks
//! at a reality profile.
//!
//! ```text
//! cargo run --release -p gaitlab-sim --example gait_search -- [kick] [samples] [seed] [spread] [NAME=VALUE...]
//!
//! Each parameter is drawn uniformly within `spread` (a fraction of its
//! range, default 1: anywhere) of the default, or of `NAME=VALUE`.
//! ```

use fuzzy_nostd::Behaviour;
use gaitlab_sim::{Environment, Gait, STEP_CLEARANCE_M, Simulator, Trace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

fn main() {
    let sim = Simulator::robovie_m().expect("the shipped robot loads");
    let mut args = std::env::args().skip(1).peekable();
    let behaviour = if args.next_if_eq("kick").is_some() {
        Behaviour::Kick
    } else {
        Behaviour::Walk
    };
    let schema = behaviour.schema();
    let samples: usize = args.next().map_or(64, |a| a.parse().expect("samples"));
    let seed: u64 = args.next().map_or(0, |a| a.parse().expect("seed"));
    let spread: f32 = args.next().map_or(1.0, |a| a.parse().expect("spread"));
    let mut centre: Vec<f32> = Gait::default_for(behaviour).values();
    for arg in args {
        let (name, value) = arg.split_once('=').expect("NAME=VALUE");
        let (index, _) = schema.find(name).expect("a parameter of the behaviour");
        centre[index] = value.parse().expect("a number");
    }
    let nominal = Environment::nominal();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let jittered = |centre: &[f32], rng: &mut ChaCha8Rng, spread: f32| -> Gait {
        let mut values = centre.to_vec();
        for (value, spec) in values.iter_mut().zip(schema.params) {
            let unit: f32 = rng.random_range(-1.0..1.0);
            *value = (*value + unit * spread * (spec.max - spec.min)).clamp(spec.min, spec.max);
        }
        Gait::from_values(behaviour, &values).expect("inside the bounds")
    };
    let candidates: Vec<Gait> = (0..samples)
        .map(|_| jittered(&centre, &mut rng, spread))
        .collect();
    // ROBUST=N,R: also try N copies of each candidate with every parameter
    // moved by up to R of its range, and score the worst of them: a default
    // must keep stepping when the robot is not quite the model.
    let (copies, jitter) = std::env::var("ROBUST").ok().map_or((0, 0.0), |v| {
        let (n, r) = v.split_once(',').expect("ROBUST=N,R");
        (n.parse().expect("N"), r.parse().expect("R"))
    });
    // FULL=1: score on the simulation's full 22-joint model (no profile, no
    // noise) as well, and keep the worse of the two. LAB=N: also on N trials
    // of the full model with a lab's trial-to-trial noise (servo strength
    // with the battery's charge, placement by hand, dust on the floor), the
    // same noise every reality profile draws, without any profile's
    // systematic change. Each world: (environment, trial seed, whether the
    // gait must step there or only stand).
    let mut worlds = vec![(nominal, 0, true)];
    if std::env::var_os("FULL").is_some() {
        let full = Environment::from_toml_str("model = \"full\"", "full".as_ref())
            .expect("the full model");
        worlds.push((full, 0, true));
    }
    let lab_trials: u64 = std::env::var("LAB").map_or(0, |n| n.parse().expect("LAB=N"));
    let lab = Environment::from_toml_str(
        "model = \"full\"\n[trial_noise]\nstrength = 0.05\nstart_yaw = 0.02\n\
         start_xy = 0.003\nfoot_friction = 0.08\n",
        "lab".as_ref(),
    )
    .expect("the lab's noise");
    worlds.extend((0..lab_trials).map(|seed| (lab.clone(), seed, true)));
    // WORLD=FILE,N: also on N seeded trials of the world a profile file
    // describes (e.g. sim/examples/weak-servos.toml, a robot of the class
    // whose servos are worn: a default must still step on it). STAND=FILE,N:
    // the same, counting only falls (a robot too weak to step must at least
    // not fall).
    let file_worlds = |var: &str, must_step: bool| -> Vec<(Environment, u64, bool)> {
        let Ok(spec) = std::env::var(var) else {
            return Vec::new();
        };
        let (path, n) = spec.rsplit_once(',').expect("FILE,N");
        let text = std::fs::read_to_string(path).expect("a profile file");
        let world = Environment::from_toml_str(&text, path.as_ref()).expect("a profile");
        let n: u64 = n.parse().expect("FILE,N");
        (0..n)
            .map(|seed| (world.clone(), seed, must_step))
            .collect()
    };
    worlds.extend(file_worlds("WORLD", true));
    // The stand-only worlds first: a fall there ends a candidate soonest.
    worlds.splice(0..0, file_worlds("STAND", false));
    // LIFT=MM: the clearance a stepping gait needs in every cycle (default:
    // the library's STEP_CLEARANCE_M, 5 mm).
    let min_lift: f32 = std::env::var("LIFT").map_or(STEP_CLEARANCE_M, |v| {
        v.parse::<f32>().expect("LIFT=MM") * 1e-3
    });
    let score = |gait: &Gait| {
        let mut worst = (f64::INFINITY, f32::INFINITY);
        for (world, seed, must_step) in &worlds {
            let mut trace = Trace::default();
            let result = sim.run_traced(gait, world, *seed, Some(&mut trace));
            let lift = match gait {
                Gait::Walk(params) if *must_step => {
                    let lifts = sim.model().cycle_lifts(&trace, params.frequency);
                    // A trial too short for a whole cycle never stepped.
                    lifts.into_iter().reduce(f32::min).unwrap_or(0.0)
                }
                _ => f32::INFINITY,
            };
            let missed = matches!(gait, Gait::Kick(_)) && result.fitness <= 0.0;
            let fitness = if result.fell() || missed {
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
    let mut scored: Vec<(f64, f32, Gait)> = candidates
        .par_iter()
        .enumerate()
        .map(|(i, gait)| {
            let (mut fitness, mut lift) = score(gait);
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + i as u64);
            for _ in 0..copies {
                if !fitness.is_finite() || lift < min_lift {
                    break;
                }
                let (f, l) = score(&jittered(&gait.values(), &mut rng, jitter));
                fitness = fitness.min(f);
                lift = lift.min(l);
            }
            (fitness, lift, *gait)
        })
        .collect();
    // Gaits that step come first (a walking default must lift its feet),
    // then by the worst fitness. RANK=lift,MIN: gaits whose worst fitness is
    // at least MIN come first, then by the worst lift (a default's clearance
    // is its margin against a floor or a servo that is not quite the model).
    let by_lift: Option<f64> = std::env::var("RANK").ok().map(|v| {
        let min = v.strip_prefix("lift,").expect("RANK=lift,MIN");
        min.parse().expect("MIN")
    });
    let steps = |s: &(f64, f32, Gait)| s.1 >= min_lift && s.0.is_finite();
    scored.sort_by(|a, b| match by_lift {
        Some(min) => (b.0 >= min).cmp(&(a.0 >= min)).then(b.1.total_cmp(&a.1)),
        None => steps(b).cmp(&steps(a)).then(b.0.total_cmp(&a.0)),
    });
    for (fitness, lift, gait) in scored.iter().take(10) {
        println!(
            "{fitness:8.1}  lift {:5.1} mm  {:?}",
            lift * 1e3,
            gait.values()
        );
    }
    let stepping = scored.iter().filter(|s| steps(s)).count();
    let standing = scored.iter().filter(|s| s.0.is_finite()).count();
    match behaviour {
        Behaviour::Walk => {
            println!("{stepping} of {samples} step without falling; {standing} do not fall")
        }
        Behaviour::Kick => println!("{standing} of {samples} score without falling"),
    }
}
