//! The walking controller of the paper (section IV-A), with the two
//! additions a small humanoid needs to step rather than shuffle.
//!
//! The torso oscillator `J_b(t) = A sin(2 pi omega t)` drives `waist_roll`,
//! swinging the upper body left and right. Three fuzzy sets on `J_b` say
//! where the body is: `body_right` (a left shoulder on negative angles),
//! `body_center` (a triangle around 0) and `body_left` (a right shoulder on
//! positive angles). Eight control variables follow the rules with the gain
//! model of [`crate::controller`]:
//!
//! | variable | joints                                             |
//! |----------|----------------------------------------------------|
//! | `left_leg`, `right_leg`   | `left_hip_pitch`, `right_hip_pitch` (plus half the knee, deviation 2) |
//! | `left_foot`, `right_foot` | `left_ankle_pitch`, `right_ankle_pitch` (plus half the knee) |
//! | `torso`  | `waist_pitch` (bending ahead)                      |
//! | `arm`    | `left_shoulder_pitch` = `arm`, `right_shoulder_pitch` = `-arm` |
//! | `left_knee`, `right_knee` | `left_knee_pitch`, `right_knee_pitch` (deviation 2) |
//!
//! and 24 rules, one per (body set, variable):
//! - body centred: every variable moves to the standing pose (`stand_*`,
//!   the arm to 0);
//! - body left (weight on the left foot): the right leg swings forward
//!   (`swing_hip`, `swing_ankle`) and lifts (`swing_knee`), the left leg
//!   pushes back (`support_hip`, `support_ankle`) on its standing knee, the
//!   torso bends to `step_torso`, and the left arm swings forward
//!   (`arm = swing_arm`);
//! - body right: the mirror image, `arm = -swing_arm`.
//!
//! # Deviations from the paper, and why
//!
//! The paper's six variables move the legs only in the sagittal plane, so
//! on a robot with a 12 mm gap between its feet the torso swing alone never
//! takes the weight off a foot: the feet stay on the floor and the robot
//! advances only as far as its soles slip (a shuffle, whose distance hangs
//! on servo compliance rather than on steps). A real small humanoid walks by
//! moving its weight over the supporting foot and lifting the other:
//!
//! 1. **Lateral sway** (as the kicking controller has): both legs roll with
//!    the oscillator, `hip_roll = -sway * J_b` and `ankle_roll = +sway * J_b`
//!    on each side, so that when the body is left the pelvis moves over the
//!    left foot with the soles kept flat (a parallelogram in the frontal
//!    plane).
//! 2. **Knee lift**: the swinging leg bends its knee to `swing_knee` (the
//!    supporting one stays at `stand_knee`), and its hip and ankle pitch
//!    each add half the knee's angle. With thigh and shin of equal length
//!    that shortens the leg along the line from hip to ankle and keeps the
//!    sole's pitch (hip - knee + ankle), so the foot rises straight up and
//!    the paper's leg and foot variables keep their meaning: the angle of
//!    the hip-ankle line, and of the sole against it. The knees follow
//!    their rules with a gain of their own, `lift_gain`: a foot must rise
//!    and come down within the half cycle its body set lasts, while the
//!    paper's gain `k` sets how briskly the legs swing (a fast swing on one
//!    foot twists the robot about its supporting sole).
//!
//! Every other joint holds the upright standing pose (0).
//!
//! The defaults were chosen on the simulation alone, never on a reality
//! profile, to step on worn hardware (sim/examples, 2026-12-23):
//! `FULL=1 LAB=2 WORLD=sim/examples/weak-servos.toml,4 ROBUST=3,0.02
//! gait_search 400 13 0.03 swing_knee=1.0`, centred on the previous
//! default with its knee lift raised from 0.81 to 1.0. Its worlds: the
//! learning simulation, the full 22-joint robot, 2 trials of it with a
//! lab's trial noise, and 4 of the full robot with every servo knob one
//! class spread weak (a quarter less torque, +10 ms, +0.015 rad of play,
//! +0.005 rad of deadband); in each, no fall and each foot 5 mm up in every
//! step cycle, also with every parameter moved by 2 % of its range (a hobby
//! servo's zero-offset error). 25 of 400 gaits passed; of its 10 best by
//! worst-case distance, the first to pass again with twice the trials and 8
//! moved copies (`LAB=4 WORLD=...,8 ROBUST=8,0.02`), rounded to 0.01 and
//! checked once more, is this one. It walks 264 mm in the learning
//! simulation, 272 mm on the full robot, 348 ± 41 mm on the weak one, and
//! lifts its feet at least 7.8 mm there.
//!
//! The price, measured: a gait that lifts its foot stands on one leg, and
//! on servos weaker still it falls. With a third less torque and a PWM
//! frame more lag (docs/experiments/held-out/older-servos.toml) it falls in
//! 4 of 10 trials, where the previous default (knee 0.81), which lifted its
//! feet only 2-3 mm on weak servos and slid them, never fell; none of 600
//! gaits around this one both steps on the weak robot and stands on one
//! 1.5 class spreads weak. The previous default walked 452 mm in the
//! learning simulation.

use crate::Error;
use crate::controller::{
    Approach, Controller, Oscillator, symmetric_sets, target_output, targets_from,
};
use crate::engine::{Antecedent, Engine, Inference, Operators, Rule};
use crate::joints::{Joint, JointSet, JointTargets};
use crate::schema::parameter_set;

parameter_set! {
    /// The tunable parameters of the walking controller.
    pub struct WalkParams for "walk" {
        /// Amplitude A of the torso oscillator
        amplitude: "rad" in [0.02, 0.35], default 0.14, step 0.01;
        /// Frequency omega of the torso oscillator
        frequency: "Hz" in [0.2, 2.5], default 0.89, step 0.05;
        /// Half width of the body_center triangle
        center_width: "rad" in [0.005, 0.3], default 0.05, step 0.01;
        /// Angle where body_left and body_right start rising
        side_start: "rad" in [0.0, 0.25], default 0.01, step 0.01;
        /// Width of the ramp of body_left and body_right
        side_ramp: "rad" in [0.005, 0.3], default 0.08, step 0.01;
        /// Lateral sway of both legs (hip and ankle roll) per radian of J_b (deviation 1)
        sway: "rad/rad" in [0.0, 2.0], default 1.38, step 0.05;
        /// Gain k of the gain model
        gain: "1/s" in [0.5, 40.0], default 4.26, step 0.5;
        /// Hip pitch of the standing pose
        stand_hip: "rad" in [-0.3, 0.3], default -0.07, step 0.01;
        /// Ankle pitch of the standing pose
        stand_ankle: "rad" in [-0.3, 0.3], default -0.05, step 0.01;
        /// Knee pitch of the standing pose and of the supporting leg (deviation 2)
        stand_knee: "rad" in [-0.05, 0.6], default 0.05, step 0.02;
        /// Waist pitch of the standing pose
        stand_torso: "rad" in [-0.2, 0.6], default 0.09, step 0.01;
        /// Hip pitch of the swinging (stepping) leg
        swing_hip: "rad" in [-0.2, 0.6], default 0.25, step 0.01;
        /// Hip pitch of the supporting leg
        support_hip: "rad" in [-0.4, 0.2], default -0.03, step 0.01;
        /// Ankle pitch of the swinging leg
        swing_ankle: "rad" in [-0.4, 0.4], default -0.14, step 0.01;
        /// Ankle pitch of the supporting leg
        support_ankle: "rad" in [-0.4, 0.4], default 0.04, step 0.01;
        /// Knee pitch of the swinging leg, which lifts its foot (deviation 2)
        swing_knee: "rad" in [-0.05, 1.2], default 1.02, step 0.02;
        /// Gain of the knees, which must lift and set down a foot within a step (deviation 2)
        lift_gain: "1/s" in [0.5, 60.0], default 31.81, step 0.5;
        /// Waist pitch while stepping
        step_torso: "rad" in [-0.2, 0.6], default 0.15, step 0.01;
        /// Shoulder pitch of the arm that swings forward
        swing_arm: "rad" in [-0.8, 0.8], default 0.22, step 0.02;
    }
}

/// The control variables, in engine output order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Variable {
    LeftLeg,
    RightLeg,
    LeftFoot,
    RightFoot,
    Torso,
    Arm,
    LeftKnee,
    RightKnee,
}

const VARIABLES: [Variable; 8] = [
    Variable::LeftLeg,
    Variable::RightLeg,
    Variable::LeftFoot,
    Variable::RightFoot,
    Variable::Torso,
    Variable::Arm,
    Variable::LeftKnee,
    Variable::RightKnee,
];

/// The body sets, in term order of the `J_b` input (see
/// [`symmetric_sets`]); output term `i` is the target of the rule on set `i`.
const CENTER: u8 = 0;
const LEFT: u8 = 1;
const RIGHT: u8 = 2;

type WalkEngine = Engine<1, 8, 3, 24>;

/// The state of the walking controller between steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkState {
    /// `waist_roll`: the last finite `J_b`.
    pub waist_roll: f32,
    /// The control variables, in the order of the module table.
    pub variables: [f32; 8],
}

/// The walking controller, built from a validated [`WalkParams`].
#[derive(Debug, Clone)]
pub struct WalkController {
    params: WalkParams,
    oscillator: Oscillator,
    engine: WalkEngine,
}

impl WalkController {
    /// Validates `params` against the schema and builds the rule base.
    pub fn new(params: &WalkParams) -> Result<Self, Error> {
        params.validate()?;
        let p = params;
        let mut engine = WalkEngine::new(Operators::default());
        engine.add_input(symmetric_sets(
            0.6,
            p.center_width,
            p.side_start,
            p.side_ramp,
        )?)?;
        for variable in VARIABLES {
            engine.add_output(target_output(rule_targets(p, variable))?)?;
        }
        for set in [CENTER, LEFT, RIGHT] {
            for variable in VARIABLES {
                engine.add_rule(Rule::new(Antecedent::is(0, set), variable as u8, set))?;
            }
        }
        Ok(WalkController {
            params: *params,
            oscillator: Oscillator {
                amplitude: p.amplitude,
                frequency: p.frequency,
            },
            engine,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> &WalkParams {
        &self.params
    }

    /// The rule base, for inspection.
    pub fn engine(&self) -> &WalkEngine {
        &self.engine
    }

    fn joint_targets(&self, state: &WalkState) -> JointTargets {
        let [
            left_leg,
            right_leg,
            left_foot,
            right_foot,
            torso,
            arm,
            left_knee,
            right_knee,
        ] = state.variables;
        let sway = self.params.sway * state.waist_roll;
        targets_from([
            (Joint::WaistRoll, state.waist_roll),
            (Joint::WaistPitch, torso),
            (Joint::LeftHipRoll, -sway),
            (Joint::RightHipRoll, -sway),
            (Joint::LeftAnkleRoll, sway),
            (Joint::RightAnkleRoll, sway),
            (Joint::LeftHipPitch, left_leg + 0.5 * left_knee),
            (Joint::RightHipPitch, right_leg + 0.5 * right_knee),
            (Joint::LeftKneePitch, left_knee),
            (Joint::RightKneePitch, right_knee),
            (Joint::LeftAnklePitch, left_foot + 0.5 * left_knee),
            (Joint::RightAnklePitch, right_foot + 0.5 * right_knee),
            (Joint::LeftShoulderPitch, arm),
            (Joint::RightShoulderPitch, -arm),
        ])
    }
}

/// The targets of `variable` under body centred, body left and body right.
fn rule_targets(p: &WalkParams, variable: Variable) -> [f32; 3] {
    match variable {
        Variable::LeftLeg => [p.stand_hip, p.support_hip, p.swing_hip],
        Variable::RightLeg => [p.stand_hip, p.swing_hip, p.support_hip],
        Variable::LeftFoot => [p.stand_ankle, p.support_ankle, p.swing_ankle],
        Variable::RightFoot => [p.stand_ankle, p.swing_ankle, p.support_ankle],
        Variable::Torso => [p.stand_torso, p.step_torso, p.step_torso],
        Variable::Arm => [0.0, p.swing_arm, -p.swing_arm],
        Variable::LeftKnee => [p.stand_knee, p.stand_knee, p.swing_knee],
        Variable::RightKnee => [p.stand_knee, p.swing_knee, p.stand_knee],
    }
}

impl Controller for WalkController {
    type State = WalkState;

    const DRIVEN_JOINTS: JointSet = JointSet::of(&[
        Joint::WaistRoll,
        Joint::WaistPitch,
        Joint::LeftHipRoll,
        Joint::RightHipRoll,
        Joint::LeftAnkleRoll,
        Joint::RightAnkleRoll,
        Joint::LeftHipPitch,
        Joint::RightHipPitch,
        Joint::LeftKneePitch,
        Joint::RightKneePitch,
        Joint::LeftAnklePitch,
        Joint::RightAnklePitch,
        Joint::LeftShoulderPitch,
        Joint::RightShoulderPitch,
    ]);

    fn initial_state(&self) -> WalkState {
        let mut variables = [0.0; 8];
        for (value, variable) in variables.iter_mut().zip(VARIABLES) {
            *value = rule_targets(&self.params, variable)[usize::from(CENTER)];
        }
        WalkState {
            waist_roll: 0.0,
            variables,
        }
    }

    fn step(&self, state: &mut WalkState, time_s: f32, dt_s: f32) -> JointTargets {
        let body = self.oscillator.angle(time_s);
        if body.is_finite() {
            state.waist_roll = body;
        }
        let mut inferences = [Inference::NONE; 8];
        if self.engine.evaluate(&[body], &mut inferences).is_ok() {
            let mut approach = Approach::new();
            for ((value, inference), variable) in
                state.variables.iter_mut().zip(inferences).zip(VARIABLES)
            {
                let gain = match variable {
                    Variable::LeftKnee | Variable::RightKnee => self.params.lift_gain,
                    _ => self.params.gain,
                };
                *value = approach.step(*value, inference.value, inference.activation, gain, dt_s);
            }
        }
        self.joint_targets(state)
    }
}
