//! Trials: the fitness rules, falls, goals, and determinism.

use std::path::Path;

use fuzzy_nostd::{Behaviour, KickParams, WalkParams};
use gaitlab_sim::{
    Environment, FallRule, Gait, Job, STEP_CLEARANCE_M, Settings, SimError, Simulator, Trace,
    fitness,
};
use onboard_protocol::FallDetector;

fn simulator() -> Simulator {
    Simulator::robovie_m().expect("the shipped robot loads")
}

#[test]
fn walking_fitness_is_forward_distance_minus_sideways_drift() {
    let walk = |x, y| fitness(Behaviour::Walk, None, None, x, y, 20.0);
    assert_eq!(
        walk(500.0, 0.0),
        500.0,
        "a straight walk scores its distance"
    );
    assert_eq!(
        walk(500.0, -120.0),
        380.0,
        "drift to the right is subtracted"
    );
    assert_eq!(walk(500.0, 120.0), 380.0, "and so is drift to the left");
    assert_eq!(
        walk(-50.0, 10.0),
        -60.0,
        "walking backwards scores below zero"
    );
    let fallen = fitness(Behaviour::Walk, Some(3.2), None, 500.0, 0.0, 20.0);
    assert_eq!(fallen, 0.0, "a fall scores 0 whatever the distance");
}

#[test]
fn kicking_fitness_rewards_a_fast_goal_and_nothing_else() {
    let kick = |fell, goal| fitness(Behaviour::Kick, fell, goal, 0.0, 0.0, 10.0);
    assert_eq!(kick(None, Some(2.5)), 7500.0, "the time left, in ms");
    assert!(
        kick(None, Some(1.0)) > kick(None, Some(2.0)),
        "faster is better"
    );
    assert_eq!(kick(None, None), 0.0, "no goal");
    assert_eq!(kick(Some(1.5), Some(1.0)), 0.0, "a fall");
}

#[test]
fn the_default_gait_walks_without_falling_and_a_wild_one_falls() {
    let sim = simulator();
    let nominal = Environment::nominal();
    let steady = sim.run(&Gait::Walk(WalkParams::DEFAULT), &nominal, 1);
    assert!(!steady.fell(), "{steady:?}");
    assert_eq!(steady.duration_s, 20.0);
    assert!(
        steady.x_mm > 20.0,
        "the default gait makes some progress: {steady:?}"
    );
    assert_eq!(steady.fitness, steady.x_mm - steady.y_mm.abs());

    let wild = WalkParams {
        amplitude: 0.35,
        frequency: 2.5,
        gain: 40.0,
        swing_hip: 0.6,
        support_hip: -0.4,
        step_torso: 0.6,
        ..WalkParams::DEFAULT
    };
    let fallen = sim.run(&Gait::Walk(wild), &nominal, 1);
    assert!(fallen.fell(), "{fallen:?}");
    assert!(fallen.duration_s < 20.0, "a fall ends the trial");
    assert_eq!(fallen.fitness, 0.0);
}

/// Issue 12's bar for the default walking gait, on every built-in reality
/// profile: over trials 0-9 it never falls, walks at least 100 mm in 20 s
/// on average, and lifts each foot at least `STEP_CLEARANCE_M` in every step
/// cycle (it steps; it does not shuffle on its soles).
#[test]
fn the_default_gait_steps_on_every_built_in_profile() {
    let sim = simulator();
    let gait = Gait::Walk(WalkParams::DEFAULT);
    let frequency = WalkParams::DEFAULT.frequency;
    for (name, _) in gaitlab_sim::profile::BUILT_IN_PROFILES {
        let profile = Environment::named(name).expect("a built-in profile");
        let mut distances = Vec::new();
        for seed in 0..10 {
            let mut trace = Trace::default();
            let trial = sim.run_traced(&gait, &profile, seed, Some(&mut trace));
            assert!(!trial.fell(), "{name} seed {seed}: {trial:?}");
            let lifts = sim.model().cycle_lifts(&trace, frequency);
            // Every whole cycle after the first, both feet (the last may end
            // a tick after the trial).
            let cycles = (trial.duration_s * frequency).floor() as usize - 2;
            assert!(
                lifts.len() >= 2 * cycles,
                "{name} seed {seed}: {} foot-cycles",
                lifts.len()
            );
            let lowest = lifts.iter().copied().fold(f32::INFINITY, f32::min);
            assert!(
                lowest >= STEP_CLEARANCE_M,
                "{name} seed {seed}: a foot rose only {:.1} mm in some step cycle",
                lowest * 1e3
            );
            distances.push(trial.fitness);
        }
        let mean = distances.iter().sum::<f64>() / distances.len() as f64;
        assert!(
            mean >= 100.0,
            "{name}: {mean:.1} mm in 20 s ({distances:?})"
        );
    }
}

/// The firmware's golden generator (seeded random parameter sets), from
/// its one source.
#[path = "../../firmware/src/golden.rs"]
#[allow(dead_code)]
mod golden;

/// Check 1's random kick set `index` (`cargo xtask golden`): the firmware's
/// own generator, so these tests follow it if it changes.
fn golden_kick(index: u32) -> Vec<f32> {
    let mut out = [0.0; golden::MAX_PARAMS];
    let n = golden::params(Behaviour::Kick, index, &mut out);
    out[..n].to_vec()
}

/// Check 1's random kick set 9 (`cargo xtask golden`; SplitMix64 through
/// the schema's bounds) throws the robot over on `nominal`: the trial ends
/// on the tick the robot's own accelerometer rule fires on the readings the
/// trial records (the ones a robot in the loop is sent), 0.2125 s in, where
/// the simulation's pose rule alone would end it at 0.35 s. The in-process
/// trial is the one the firmware ends.
#[test]
fn a_fall_ends_when_the_robots_accelerometer_rule_fires() {
    let values = golden_kick(9);
    let gait = Gait::Kick(KickParams::from_slice(&values).unwrap());
    let nominal = Environment::nominal();
    let sim = simulator();
    let mut trace = Trace::default();
    let fallen = sim.run_traced(&gait, &nominal, 9, Some(&mut trace));

    let mut detector = FallDetector::new(sim.settings().fall);
    let fired = trace
        .rows
        .iter()
        .position(|row| detector.update(row.accelerometer))
        .expect("the accelerometer rule fires");
    assert_eq!(fired + 1, trace.rows.len(), "the trial ends on that tick");
    assert_eq!(fallen.fell_at_s, Some(trace.rows[fired].time_s));
    assert_eq!(fallen.fell_at_s, Some(0.2125));
    assert_eq!(fallen.fitness, 0.0);

    let pose_only = Settings {
        fall: FallRule {
            accel: f32::INFINITY,
            ticks: u16::MAX,
        },
        ..sim.settings()
    };
    let later = sim
        .with_settings(pose_only)
        .unwrap()
        .run(&gait, &nominal, 9);
    assert_eq!(later.fell_at_s, Some(0.35), "{later:?}");
}

#[test]
fn a_kick_that_never_reaches_the_ball_scores_nothing() {
    // The kicking leg barely moves: no fall, no goal, fitness 0.
    let timid = KickParams {
        amplitude: 0.02,
        hip_gain: 0.5,
        leg_gain: 0.5,
        hip_kick: 0.0,
        hip_windup: 0.0,
        ..KickParams::DEFAULT
    };
    let result = simulator().run(&Gait::Kick(timid), &Environment::nominal(), 1);
    assert_eq!(result.goal_at_s, None, "{result:?}");
    assert!(!result.fell(), "{result:?}");
    assert_eq!(result.fitness, 0.0);
    assert_eq!(result.duration_s, 10.0);
}

#[test]
fn a_good_kick_scores_a_goal() {
    // Found by a random search of the kick schema on a reality profile; it
    // scores in every world.
    let values = [
        0.27, 1.58, 0.11, 0.07, 0.06, 0.26, 19.7, 36.4, 0.41, 0.29, 0.26, -0.15, 1.118, 0.03, 0.71,
        -0.04, 0.43, -0.31, 0.02, 0.15, 0.76, -0.28, 0.83,
    ];
    let gait = Gait::Kick(KickParams::from_slice(&values).unwrap());
    let result = simulator().run(&gait, &Environment::nominal(), 1);
    let goal = result.goal_at_s.expect("a goal");
    assert!(goal < 2.0, "{result:?}");
    assert!((result.fitness - f64::from(10.0 - goal) * 1000.0).abs() < 1e-9);
}

#[test]
fn equal_inputs_give_bit_identical_trials_on_any_thread() {
    let sim = simulator();
    let nominal = Environment::nominal();
    let profile = Environment::named("slippery-floor").unwrap();
    let gait = Gait::Walk(WalkParams::DEFAULT);
    let first = sim.run(&gait, &nominal, 7);
    assert_eq!(sim.run(&gait, &nominal, 7), first, "same thread, twice");
    let other = std::thread::scope(|s| s.spawn(|| sim.run(&gait, &nominal, 7)).join().unwrap());
    assert_eq!(other, first, "another thread");

    // A batch gives the same results whatever the number of threads.
    let jobs: Vec<Job<'_>> = (0..4)
        .map(|i| Job {
            gait,
            environment: if i % 2 == 0 { &nominal } else { &profile },
            seed: 100 + i,
        })
        .collect();
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sim.run_batch(&jobs))
    };
    let one = on(1);
    assert_eq!(on(2), one);
    assert_eq!(
        one[0],
        sim.run(&gait, &nominal, 100),
        "a batch trial is a plain trial"
    );
    // The reality profile's noise depends on the seed, the nominal world has none.
    assert_ne!(one[1].state_digest, one[3].state_digest);
    assert_eq!(
        sim.run(&gait, &nominal, 101).state_digest,
        first.state_digest
    );
}

/// What this protects: the exact physics of the learning simulation. Every
/// learned parameter set and every recorded F_S is only comparable under the
/// same model, settings and Rapier version; a change of any of them (a
/// dependency bump included) shows up here first, and must be blessed on
/// purpose with `cargo xtask golden --bless`.
#[test]
fn golden_final_state_digests() {
    let sim = simulator();
    let nominal = Environment::nominal();
    let profile = Environment::named("worn-servos").unwrap();
    let walk = sim.run(&Gait::Walk(WalkParams::DEFAULT), &nominal, 0);
    let kick = sim.run(&Gait::Kick(KickParams::DEFAULT), &nominal, 0);
    let real = sim.run(&Gait::Walk(WalkParams::DEFAULT), &profile, 3);
    let actual = format!(
        "# Final-state digests of default trials (see tests/trials.rs).\n\
         # Regenerate only with `cargo xtask golden --bless`, and read the diff.\n\
         walk nominal seed 0: {:#018x} fitness {:.3}\n\
         kick nominal seed 0: {:#018x} fitness {:.3}\n\
         walk worn-servos seed 3: {:#018x} fitness {:.3}\n",
        walk.state_digest,
        walk.fitness,
        kick.state_digest,
        kick.fitness,
        real.state_digest,
        real.fitness,
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/digests.txt");
    if std::env::var("GAITLAB_BLESS").as_deref() == Ok("1") {
        std::fs::write(&path, &actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        expected == actual,
        "trial digests differ from {}.\nIf intended, run `cargo xtask golden --bless` and read the diff.\n\
         --- expected\n{expected}--- actual\n{actual}",
        path.display()
    );
}

#[test]
fn built_in_profiles_load_and_bad_ones_are_refused_clearly() {
    for name in ["worn-servos", "slippery-floor", "heavy-battery"] {
        let profile = Environment::named(name).unwrap();
        assert_eq!(profile.name, name);
        assert!(!profile.description.is_empty());
    }
    let err = Environment::named("moon").unwrap_err();
    assert!(matches!(err, SimError::UnknownProfile { .. }));
    assert!(err.to_string().contains("worn-servos"), "{err}");

    let source = Path::new("bad.toml");
    let unknown_key = "model = \"full\"\n[body]\nfoot_friktion = 0.5\n";
    let m = Environment::from_toml_str(unknown_key, source)
        .unwrap_err()
        .to_string();
    assert!(
        m.starts_with("profile bad.toml:") && m.contains("foot_friktion"),
        "{m}"
    );
    let negative = "model = \"full\"\n[servo]\nstrength = -1.0\n";
    let m = Environment::from_toml_str(negative, source)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("`servo.strength` = -1: expected a finite number above 0"),
        "{m}"
    );
    let unknown_link = "model = \"full\"\n[body.mass_scale]\nhead = 1.2\n";
    let profile = Environment::from_toml_str(unknown_link, source).unwrap();
    let m = simulator().check(&profile).unwrap_err().to_string();
    assert!(
        m.starts_with("profile bad: `body.mass_scale.head`") && m.contains("has no link `head`"),
        "{m}"
    );
    let no_model = "name = \"mine\"\n[body]\nfoot_friction = 0.5\n";
    let m = Environment::from_toml_str(no_model, source)
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("missing field `model`") && m.contains("model = \"full\""),
        "{m}"
    );
    let wrong_type = "model = \"full\"\n[sensor]\ntracker_mm = \"five\"\n";
    let m = Environment::from_toml_str(wrong_type, source)
        .unwrap_err()
        .to_string();
    assert!(m.contains("line 3"), "toml names the line: {m}");
}

#[test]
fn a_profile_written_as_toml_reads_back_equal() {
    for name in ["worn-servos", "slippery-floor", "heavy-battery"] {
        let profile = Environment::named(name).unwrap();
        let text = profile.to_toml("fitted by a test\nsecond line");
        assert!(
            text.starts_with("# fitted by a test\n# second line\n"),
            "{text}"
        );
        let back = Environment::from_toml_str(&text, Path::new("back.toml")).unwrap();
        assert_eq!(back, profile, "{text}");
    }
}

#[test]
fn a_session_driven_from_outside_is_the_same_trial_as_run() {
    // The emulated robot and the firmware in the loop drive a Session with
    // targets computed elsewhere; with the same controller the trial must be
    // bit for bit the in-process one.
    use fuzzy_nostd::{Controller, WalkController};
    let sim = simulator();
    let profile = Environment::named("heavy-battery").unwrap();
    let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
    let mut session = sim.start(Behaviour::Walk, &profile, 9);
    let mut state = controller.initial_state();
    let dt = session.control_period();
    let mut ticks = 0;
    while !session.is_over() {
        let targets = controller.step(&mut state, session.next_tick() as f32 * dt, dt);
        let row = session.apply(&targets);
        assert_eq!(row.time_s, session.time());
        ticks += 1;
    }
    let outside = session.finish();
    assert_eq!(
        outside,
        sim.run(&Gait::Walk(WalkParams::DEFAULT), &profile, 9)
    );
    assert_eq!(ticks, (outside.duration_s / dt).round() as u32);
}

/// What this protects: the Rapier patches of vendor/README.md (1-3, and 4
/// with Rapier's default, semi-implicit velocity forces) compute exactly
/// what the published rapier3d 0.36.1 computes. These digests are the
/// golden trials of `tests/golden/digests.txt` as the unpatched crate ran
/// them with semi-implicit velocity forces (commit 2aaf9a1, before the
/// patches), with that commit's default gaits, written out here so that a
/// new default does not touch this test; they change only if the robot, its
/// servos or the trial set-up change, and must then be made again with the
/// `[patch.crates-io]` entry of the root Cargo.toml commented out.
#[test]
fn the_patched_rapier_with_its_own_defaults_is_bit_identical_to_the_published_one() {
    let settings = gaitlab_sim::Settings {
        semi_implicit_velocity_forces: true,
        ..gaitlab_sim::Settings::default()
    };
    let sim = simulator().with_settings(settings).unwrap();
    let nominal = Environment::nominal();
    let profile = Environment::named("worn-servos").unwrap();
    let walking = Gait::Walk(
        WalkParams::from_slice(&[
            0.13, 1.05, 0.05, 0.03, 0.06, 1.2, 7.0, 0.0, 0.0, 0.0, 0.08, 0.18, -0.02, -0.06, 0.04,
            0.9, 30.0, 0.09, 0.18,
        ])
        .unwrap(),
    );
    let kicking = Gait::Kick(
        KickParams::from_slice(&[
            0.27, 1.58, 0.11, 0.07, 0.06, 0.26, 12.0, 36.4, 0.41, 0.29, 0.26, -0.15, 0.6, 0.03,
            0.71, -0.04, 0.43, -0.31, 0.02, 0.15, 0.76, -0.28, 0.83,
        ])
        .unwrap(),
    );
    let walk = sim.run(&walking, &nominal, 0);
    let kick = sim.run(&kicking, &nominal, 0);
    let real = sim.run(&walking, &profile, 3);
    assert_eq!(
        walk.state_digest, 0x8d13_f316_1ed3_4ef8,
        "walk nominal seed 0"
    );
    assert_eq!(
        kick.state_digest, 0xe178_55d0_e165_9020,
        "kick nominal seed 0"
    );
    assert_eq!(
        real.state_digest, 0x72f4_a2b1_3b98_b578,
        "walk worn-servos seed 3"
    );
}

#[test]
fn a_profile_randomised_over_the_robot_class_draws_its_servos_and_masses_per_trial() {
    let sim = simulator();
    let source = Path::new("class.toml");
    let class = "model = \"driven\"\n[trial_noise]\nextra_latency = 0.01\n\
                 extra_backlash = 0.015\n[trial_noise.mass_scale]\ntorso = 0.2\n";
    let class = Environment::from_toml_str(class, source).unwrap();
    assert!(class.trial_noise.randomises_the_robot());
    assert!(
        !Environment::named("worn-servos")
            .unwrap()
            .trial_noise
            .randomises_the_robot()
    );
    sim.check(&class).unwrap();

    let gait = Gait::Walk(WalkParams::DEFAULT);
    let digests: Vec<u64> = (0..3)
        .map(|seed| sim.run(&gait, &class, seed).state_digest)
        .collect();
    assert_eq!(
        digests[0],
        sim.run(&gait, &class, 0).state_digest,
        "a seed gives its robot again"
    );
    assert!(
        digests[0] != digests[1] && digests[1] != digests[2],
        "each seed draws another robot: {digests:x?}"
    );
    // The nominal world has no noise at all: every seed is the same trial.
    // Randomising only the servos and masses must still change it.
    let nominal = sim.run(&gait, &Environment::nominal(), 0).state_digest;
    assert!(digests.iter().all(|&d| d != nominal));

    let negative = "model = \"driven\"\n[trial_noise]\nextra_deadband = -0.001\n";
    let m = Environment::from_toml_str(negative, source)
        .unwrap_err()
        .to_string();
    assert!(m.contains("`trial_noise.extra_deadband` = -0.001"), "{m}");
    let unknown_link = "model = \"driven\"\n[trial_noise.mass_scale]\nhead = 0.1\n";
    let profile = Environment::from_toml_str(unknown_link, source).unwrap();
    let m = sim.check(&profile).unwrap_err().to_string();
    assert!(
        m.contains("`trial_noise.mass_scale.head`") && m.contains("has no link `head`"),
        "{m}"
    );
}
