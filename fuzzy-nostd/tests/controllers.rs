//! Properties of the walking and kicking controllers and of their schemas.

use fuzzy_nostd::{
    Behaviour, Controller, Error, Joint, JointTargets, KickController, KickParams, Schema,
    WalkController, WalkParams,
};
use proptest::prelude::*;

/// A parameter vector anywhere inside the bounds of `schema`, bounds included.
fn in_bounds(schema: Schema) -> impl Strategy<Value = Vec<f32>> {
    let corner = prop_oneof![Just(0.0f32), Just(1.0f32), 0.0f32..=1.0];
    proptest::collection::vec(corner, schema.len()).prop_map(move |unit| {
        let mut values = vec![0.0; schema.len()];
        schema.from_unit(&unit, &mut values).unwrap();
        values
    })
}

/// Any f32 at all, with the awkward ones made likely.
fn any_time() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0f32),
        Just(-0.0f32),
        Just(f32::MAX),
        Just(f32::MIN_POSITIVE),
        -1.0e3f32..1.0e3,
        0.0f32..0.1,
        any::<f32>(),
    ]
}

fn assert_inside_limits(targets: &JointTargets) -> Result<(), TestCaseError> {
    for joint in Joint::ALL {
        let angle = targets.get(joint);
        prop_assert!(angle.is_finite(), "{} is {angle}", joint.name());
        prop_assert!(
            joint.limits().contains(angle),
            "{} = {angle} leaves {:?}",
            joint.name(),
            joint.limits()
        );
    }
    Ok(())
}

fn run_random_steps<C: Controller>(
    controller: &C,
    steps: &[(f32, f32)],
) -> Result<(), TestCaseError> {
    let mut state = controller.initial_state();
    for &(time, dt) in steps {
        assert_inside_limits(&controller.step(&mut state, time, dt))?;
    }
    Ok(())
}

fn run_trial<C: Controller>(controller: &C, dt: f32, ticks: u32) -> Result<(), TestCaseError> {
    let mut state = controller.initial_state();
    for tick in 1..=ticks {
        assert_inside_limits(&controller.step(&mut state, tick as f32 * dt, dt))?;
    }
    Ok(())
}

proptest! {
    #[test]
    fn walk_outputs_stay_finite_and_inside_limits(
        values in in_bounds(WalkParams::SCHEMA),
        steps in proptest::collection::vec((any_time(), any_time()), 1..64),
        dt in 0.0005f32..0.1,
    ) {
        let controller = WalkController::new(&WalkParams::from_slice(&values).unwrap()).unwrap();
        run_random_steps(&controller, &steps)?;
        run_trial(&controller, dt, 300)?;
    }

    #[test]
    fn kick_outputs_stay_finite_and_inside_limits(
        values in in_bounds(KickParams::SCHEMA),
        steps in proptest::collection::vec((any_time(), any_time()), 1..64),
        dt in 0.0005f32..0.1,
    ) {
        let controller = KickController::new(&KickParams::from_slice(&values).unwrap()).unwrap();
        run_random_steps(&controller, &steps)?;
        run_trial(&controller, dt, 300)?;
    }

    #[test]
    fn out_of_bound_parameters_are_rejected_by_name(
        behaviour in prop_oneof![Just(Behaviour::Walk), Just(Behaviour::Kick)],
        index in any::<prop::sample::Index>(),
        excess in prop_oneof![
            Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY),
            1.0e-3f32..1.0e3, -1.0e3f32..-1.0e-3,
        ],
    ) {
        let schema = behaviour.schema();
        let mut values = vec![0.0; schema.len()];
        schema.write_defaults(&mut values).unwrap();
        let i = index.index(schema.len());
        let spec = schema.params[i];
        values[i] = if excess > 0.0 { spec.max + excess } else if excess < 0.0 { spec.min + excess } else { excess };
        let result = match behaviour {
            Behaviour::Walk => WalkParams::from_slice(&values).map(|_| ()),
            Behaviour::Kick => KickParams::from_slice(&values).map(|_| ()),
        };
        match result {
            Err(Error::ParameterOutOfBounds { name, value, min, max }) => {
                prop_assert_eq!(name, spec.name);
                prop_assert_eq!(value.to_bits(), values[i].to_bits());
                prop_assert_eq!((min, max), (spec.min, spec.max));
            }
            Err(Error::ParameterNotFinite { name }) => {
                prop_assert!(!values[i].is_finite());
                prop_assert_eq!(name, spec.name);
            }
            other => prop_assert!(false, "{} = {} was not rejected: {:?}", spec.name, values[i], other),
        }
    }

    #[test]
    fn unit_cube_round_trip_stays_in_bounds(
        behaviour in prop_oneof![Just(Behaviour::Walk), Just(Behaviour::Kick)],
        seed in proptest::collection::vec(0.0f32..=1.0, 32),
    ) {
        let schema = behaviour.schema();
        let unit = &seed[..schema.len()];
        let mut values = vec![0.0; schema.len()];
        schema.from_unit(unit, &mut values).unwrap();
        schema.validate(&values).unwrap();
        let mut back = vec![0.0; schema.len()];
        schema.to_unit(&values, &mut back).unwrap();
        for (u, b) in unit.iter().zip(&back) {
            prop_assert!((u - b).abs() < 1e-5, "{u} came back as {b}");
        }
    }
}

#[test]
fn a_directly_built_out_of_bound_parameter_set_is_refused_by_the_controller() {
    let params = WalkParams {
        gain: 1000.0,
        ..WalkParams::DEFAULT
    };
    let err = WalkController::new(&params).unwrap_err();
    assert_eq!(
        err.to_string(),
        "parameter `gain` = 1000 is out of bounds: allowed range is [0.5, 40]"
    );
    let params = KickParams {
        hip_kick: f32::NAN,
        ..KickParams::DEFAULT
    };
    assert!(matches!(
        KickController::new(&params),
        Err(Error::ParameterNotFinite { name: "hip_kick" })
    ));
}

#[test]
fn schemas_are_well_formed() {
    for behaviour in Behaviour::ALL {
        let schema = behaviour.schema();
        assert_eq!(schema.behaviour, behaviour.name());
        let mut defaults = vec![0.0; schema.len()];
        schema.write_defaults(&mut defaults).unwrap();
        schema.validate(&defaults).unwrap();
        for (i, spec) in schema.params.iter().enumerate() {
            assert!(spec.min < spec.max, "{}", spec.name);
            assert!(
                spec.step > 0.0 && spec.step < spec.max - spec.min,
                "{}",
                spec.name
            );
            assert!(
                !spec.doc.is_empty() && !spec.unit.is_empty(),
                "{}",
                spec.name
            );
            assert_eq!(
                schema.find(spec.name).map(|(j, _)| j),
                Some(i),
                "duplicate {}",
                spec.name
            );
        }
    }
    assert_ne!(WalkParams::SCHEMA.hash(), KickParams::SCHEMA.hash());
    assert_eq!(WalkParams::LEN, WalkParams::DEFAULT.to_array().len());
}

#[test]
fn the_schema_hash_changes_with_a_bound_and_not_with_a_doc() {
    let mut params = WalkParams::SCHEMA.params.to_vec();
    let original = WalkParams::SCHEMA.hash();
    params[0].doc = "another sentence";
    let leaked: &'static [_] = Box::leak(params.clone().into_boxed_slice());
    let reworded = Schema {
        params: leaked,
        ..WalkParams::SCHEMA
    };
    assert_eq!(reworded.hash(), original);
    params[0].max += 0.01;
    let leaked: &'static [_] = Box::leak(params.into_boxed_slice());
    let widened = Schema {
        params: leaked,
        ..WalkParams::SCHEMA
    };
    assert_ne!(widened.hash(), original);
}

/// Steps the walking controller at 100 Hz and returns the targets at `until`.
fn walk_until(params: &WalkParams, until: f32) -> JointTargets {
    let controller = WalkController::new(params).unwrap();
    let mut state = controller.initial_state();
    let dt = 0.01;
    let mut targets = JointTargets::STANDING;
    let mut tick = 1;
    while tick as f32 * dt <= until {
        targets = controller.step(&mut state, tick as f32 * dt, dt);
        tick += 1;
    }
    targets
}

#[test]
fn walking_steps_right_when_the_body_is_left_and_left_when_it_is_right() {
    let p = WalkParams {
        frequency: 0.5,
        gain: 40.0,
        ..WalkParams::DEFAULT
    };
    // At t = 0.5 s the body is at its leftmost (J_b = A): right step forward,
    // the right knee lifting (its hip and ankle add half the knee's angle)
    // and both legs swayed so that the pelvis is over the left foot. At
    // t = 1.5 s it is at its rightmost: the mirror image.
    let left = walk_until(&p, 0.5);
    let right = walk_until(&p, 1.5);
    let near = |joint: Joint, targets: &JointTargets, expected: f32| {
        let value = targets.get(joint);
        assert!(
            (value - expected).abs() < 0.02,
            "{}: {value} != {expected}",
            joint.name()
        );
    };
    // (hip pitch, knee, ankle pitch) of each leg.
    let left_leg = [
        Joint::LeftHipPitch,
        Joint::LeftKneePitch,
        Joint::LeftAnklePitch,
    ];
    let right_leg = [
        Joint::RightHipPitch,
        Joint::RightKneePitch,
        Joint::RightAnklePitch,
    ];
    // (targets, body side +1 left / -1 right, swinging leg, supporting leg)
    for (
        targets,
        side,
        [swing_hip, swing_knee, swing_ankle],
        [support_hip, support_knee, support_ankle],
    ) in [
        (&left, 1.0, right_leg, left_leg),
        (&right, -1.0, left_leg, right_leg),
    ] {
        assert!((targets.get(Joint::WaistRoll) - side * p.amplitude).abs() < 1e-4);
        near(swing_knee, targets, p.swing_knee);
        near(support_knee, targets, p.stand_knee);
        near(swing_hip, targets, p.swing_hip + 0.5 * p.swing_knee);
        near(support_hip, targets, p.support_hip + 0.5 * p.stand_knee);
        near(swing_ankle, targets, p.swing_ankle + 0.5 * p.swing_knee);
        near(support_ankle, targets, p.support_ankle + 0.5 * p.stand_knee);
        near(Joint::LeftShoulderPitch, targets, side * p.swing_arm);
        near(Joint::RightShoulderPitch, targets, -side * p.swing_arm);
        let sway = side * p.sway * p.amplitude;
        for (hip, ankle) in [
            (Joint::LeftHipRoll, Joint::LeftAnkleRoll),
            (Joint::RightHipRoll, Joint::RightAnkleRoll),
        ] {
            assert!(
                (targets.get(hip) + sway).abs() < 1e-4,
                "the legs lean away from the side the body is on"
            );
            assert!(
                (targets.get(ankle) - sway).abs() < 1e-4,
                "the soles stay flat"
            );
        }
    }
    // Joints the controller does not drive stay in the standing pose.
    for joint in Joint::ALL {
        if !WalkController::DRIVEN_JOINTS.contains(joint) {
            assert_eq!(left.get(joint), 0.0, "{}", joint.name());
            assert_eq!(right.get(joint), 0.0, "{}", joint.name());
        }
    }
}

#[test]
fn the_gain_model_is_the_exact_exponential_step() {
    // Held in body_left (amplitude far beyond the ramp, frequency tiny), the
    // right leg follows u <- u + (1 - exp(-k dt)) (T - u) with strength 1.
    let p = WalkParams {
        amplitude: 0.35,
        frequency: 0.2,
        side_start: 0.0,
        side_ramp: 0.005,
        ..WalkParams::DEFAULT
    };
    let controller = WalkController::new(&p).unwrap();
    let mut state = controller.initial_state();
    let dt = 0.01;
    // Reach body_left fully (J_b >= 0.005 needs t >= 0.0114 s), then measure.
    for tick in 1..=10 {
        controller.step(&mut state, 1.0 + tick as f32 * dt, dt);
    }
    let before = state.variables[1];
    controller.step(&mut state, 1.11, dt);
    let expected = before + (1.0 - (-p.gain * dt).exp()) * (p.swing_hip - before);
    assert!((state.variables[1] - expected).abs() < 1e-6);
}

#[test]
fn a_bad_clock_holds_every_joint() {
    let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
    let mut state = controller.initial_state();
    let mut last = JointTargets::STANDING;
    for tick in 1..=37 {
        last = controller.step(&mut state, tick as f32 * 0.01, 0.01);
    }
    for (time, dt) in [(f32::NAN, 0.01), (0.5, f32::NAN), (0.5, -0.01), (0.5, 0.0)] {
        let mut held = state;
        let targets = controller.step(&mut held, time, dt);
        // The torso and the legs' sway follow the oscillator itself, which
        // a bad period does not stop; a bad time holds them too.
        let follows_oscillator = |joint: Joint| {
            matches!(
                joint,
                Joint::WaistRoll
                    | Joint::LeftHipRoll
                    | Joint::RightHipRoll
                    | Joint::LeftAnkleRoll
                    | Joint::RightAnkleRoll
            )
        };
        for joint in Joint::ALL {
            if !follows_oscillator(joint) || time.is_nan() {
                assert_eq!(
                    targets.get(joint),
                    last.get(joint),
                    "{} at ({time}, {dt})",
                    joint.name()
                );
            }
        }
    }
}

#[test]
fn kicking_swings_the_leg_through_when_the_body_is_left() {
    let p = KickParams {
        frequency: 0.5,
        hip_gain: 60.0,
        leg_gain: 60.0,
        hip_windup: -0.3,
        hip_kick: 0.5,
        leg_side_start: 0.05,
        leg_side_ramp: 0.1,
        knee_back: 0.5,
        ..KickParams::DEFAULT
    };
    let controller = KickController::new(&p).unwrap();
    let mut state = controller.initial_state();
    let dt = 0.005;
    let period = 1.0 / p.frequency;
    let mut max_hip = f32::MIN;
    let mut min_hip = f32::MAX;
    let mut knee_when_back = 0.0;
    for tick in 1..=(period / dt) as u32 {
        let t = controller.step(&mut state, tick as f32 * dt, dt);
        let hip = t.get(Joint::RightHipPitch);
        max_hip = max_hip.max(hip);
        if hip < min_hip {
            min_hip = hip;
            knee_when_back = t.get(Joint::RightKneePitch);
        }
    }
    // The leg winds up behind, kicks through in front, and bends its knee
    // while it is back.
    assert!(max_hip > 0.9 * p.hip_kick, "max hip {max_hip}");
    assert!(min_hip < 0.5 * p.hip_windup, "min hip {min_hip}");
    assert!(knee_when_back > 0.1, "knee {knee_when_back}");
}

#[test]
fn the_oscillator_is_a_sine_to_f32_precision() {
    // J_b(t) = A sin(2 pi omega t), against f64 maths, over many periods.
    let oscillator = fuzzy_nostd::Oscillator {
        amplitude: 1.0,
        frequency: 1.0,
    };
    let mut worst = 0.0f64;
    for i in 0..=200_000 {
        let t = i as f32 * 1.0e-4 - 7.3;
        let exact = (std::f64::consts::TAU * f64::from(t)).sin();
        worst = worst.max((f64::from(oscillator.angle(t)) - exact).abs());
    }
    assert!(worst < 3e-7, "largest error {worst:e}");
    assert!(oscillator.angle(f32::NAN).is_nan());
    assert!(oscillator.angle(f32::INFINITY).is_nan());
}
