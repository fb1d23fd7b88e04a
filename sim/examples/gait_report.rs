//! One gait on several worlds: mean and spread of its fitness over fresh
//! trial seeds, falls, and how high each foot lifts in every step cycle.
//!
//! ```text
//! cargo run --release -p gaitlab-sim --example gait_report -- [kick] [seeds=N] [worlds=a,b,file.toml] [NAME=VALUE...]
//! ```
//!
//! Walking (the default) prints mm in 20 s and the lowest per-cycle foot
//! lift; `kick` prints goals, falls and the mean fitness in ms.
//!
//! Used to design the default gaits and to check the stand-in robots; the
//! `gaitlab` command line holds the user-facing trials.

use fuzzy_nostd::Behaviour;
use gaitlab_sim::{Environment, Gait, STEP_CLEARANCE_M, Simulator, Trace};

fn main() {
    let sim = Simulator::robovie_m().expect("the shipped robot loads");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let behaviour = if args.first().map(String::as_str) == Some("kick") {
        Behaviour::Kick
    } else {
        Behaviour::Walk
    };
    let mut values: Vec<f32> = Gait::default_for(behaviour).values();
    let mut seeds = 5u64;
    let mut worlds: Vec<String> = vec![
        "nominal".into(),
        "worn-servos".into(),
        "slippery-floor".into(),
        "heavy-battery".into(),
    ];
    for arg in args.iter().filter(|a| *a != "kick") {
        if let Some(n) = arg.strip_prefix("seeds=") {
            seeds = n.parse().expect("seeds=N");
        } else if let Some(list) = arg.strip_prefix("worlds=") {
            worlds = list.split(',').map(str::to_owned).collect();
        } else if let Some((name, value)) = arg.split_once('=') {
            let schema = behaviour.schema();
            let (index, _) = schema
                .find(name)
                .unwrap_or_else(|| panic!("no {behaviour:?} parameter {name}"));
            values[index] = value.parse().expect("NAME=VALUE");
        }
    }
    let gait = Gait::from_values(behaviour, &values).expect("values inside their bounds");
    for world in &worlds {
        let environment = if world.ends_with(".toml") {
            let text = std::fs::read_to_string(world).expect("profile file");
            Environment::from_toml_str(&text, world.as_ref()).expect("profile")
        } else {
            Environment::named(world).expect("environment")
        };
        let n = if environment.trial_noise == Default::default() {
            1
        } else {
            seeds
        };
        let mut fitness = Vec::new();
        let mut falls = 0;
        let mut goals = 0;
        let mut cycle_lifts: Vec<f32> = Vec::new();
        let start = std::time::Instant::now();
        for seed in 0..n {
            let mut trace = Trace::default();
            let result = sim.run_traced(&gait, &environment, seed, Some(&mut trace));
            fitness.push(result.fitness);
            goals += usize::from(result.fitness > 0.0);
            if let Some(at) = result.fell_at_s {
                falls += 1;
                if std::env::var_os("SHOW_LIFT").is_some() {
                    println!("  seed {seed} fell at {at:.2} s");
                }
            }
            if let Gait::Walk(params) = &gait {
                let lifts = sim.model().cycle_lifts(&trace, params.frequency);
                if std::env::var_os("SHOW_LIFT").is_some() {
                    let highest = (trace.rows.iter())
                        .flat_map(|row| sim.model().sole_heights(row))
                        .fold(0.0, f32::max);
                    println!("  highest lift over the trial: {:.1} mm", highest * 1e3);
                    let low: Vec<String> = (lifts.iter().enumerate())
                        .filter(|(_, l)| **l < STEP_CLEARANCE_M)
                        .map(|(k, l)| {
                            format!("cycle {} foot {}: {:.1} mm", k / 2 + 1, k % 2, l * 1e3)
                        })
                        .collect();
                    println!(
                        "  seed {seed}: {} of {} foot-cycles under 5 mm {low:?}",
                        low.len(),
                        lifts.len()
                    );
                }
                cycle_lifts.extend(lifts);
            }
        }
        let ms = start.elapsed().as_secs_f64() * 1e3 / n as f64;
        let mean = fitness.iter().sum::<f64>() / n as f64;
        let sd = (fitness.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64)
            .sqrt();
        let dof = sim.degrees_of_freedom(behaviour, &environment);
        match behaviour {
            Behaviour::Walk => println!(
                "{world:<16} {mean:8.1} ± {sd:6.1} mm  falls {falls}/{n}  worst cycle lift {:5.1} mm, {} of {} foot-cycles under {:.0} mm  ({ms:.0} ms/trial, {dof} DOF)",
                cycle_lifts.iter().copied().fold(f32::INFINITY, f32::min) * 1e3,
                cycle_lifts
                    .iter()
                    .filter(|l| **l < STEP_CLEARANCE_M)
                    .count(),
                cycle_lifts.len(),
                STEP_CLEARANCE_M * 1e3,
            ),
            Behaviour::Kick => println!(
                "{world:<16} goals {goals}/{n}  falls {falls}/{n}  {mean:7.1} ± {sd:6.1} ms  ({ms:.0} ms/trial, {dof} DOF)"
            ),
        }
    }
}
