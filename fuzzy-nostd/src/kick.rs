//! The kicking controller of the paper (section IV-B), kicking with the
//! right leg.
//!
//! The same torso oscillator as walking drives `waist_roll` and the same
//! three body sets (`body_center`, `body_left`, `body_right`) say where the
//! body is. Three more sets on the kicking leg's hip angle say where the leg
//! is: `leg_backward` (a left shoulder on negative angles), `leg_straight`
//! (a triangle around 0) and `leg_forward` (a right shoulder). The leg's
//! angle is the controller's own commanded `right_hip_pitch`, the state it
//! carries from the previous step.
//!
//! Four control variables follow the gain model of [`crate::controller`]:
//! - `hip` (`right_hip_pitch`, gain `hip_gain`), from the body's position:
//!   body centred -> `hip_windup` (draw the leg back), body left, so the
//!   weight is on the left foot -> `hip_kick` (swing the leg through), body
//!   right -> `hip_stand`;
//! - `knee` (`right_knee_pitch`), `ankle` (`right_ankle_pitch`) and `arm`
//!   (`left_shoulder_pitch` = `arm`, `right_shoulder_pitch` = `-arm`, the arms
//!   counter-swinging), all with gain `leg_gain`, from the leg's position:
//!   leg backward -> `*_back`, leg straight -> `*_straight`, leg forward ->
//!   `*_forward`.
//!
//! To stand on one foot the robot must also move its weight over it, which
//! the torso swing alone does not do: both legs sway with the oscillator,
//! `hip_roll = -sway * J_b` and `ankle_roll = +sway * J_b` on each side, so
//! that when the body is left the pelvis moves over the left foot with the
//! soles kept flat.
//!
//! Every other joint holds the upright standing pose (0).
//!
//! The defaults are a quick kick (a 2 Hz swing, goal in about 0.6 s) chosen
//! on the simulation alone: `FULL=1 LAB=8 ROBUST=4,0.02 gait_search kick
//! 1000 3 0.25` (sim/examples as of e885246, centred on the kicking
//! defaults of 2aaf9a1) kept the candidates that score, without falling, in
//! the learning simulation, on the full 22-joint robot, on 8 trials of the
//! full robot with a lab's trial-to-trial noise, and with every parameter
//! moved by up to 2 % of its range. The paper's slower kick (1.58 Hz,
//! wind-up and sway) scored in the learning simulation but fell on the full
//! robot, whose undriven joints give under the kick's reaction instead of
//! being rigid.

use crate::Error;
use crate::controller::{
    Approach, Controller, Oscillator, symmetric_sets, target_output, targets_from,
};
use crate::engine::{Antecedent, Engine, Inference, Operators, Rule};
use crate::joints::{Joint, JointSet, JointTargets};
use crate::schema::parameter_set;

parameter_set! {
    /// The tunable parameters of the kicking controller.
    pub struct KickParams for "kick" {
        /// Amplitude A of the torso oscillator
        amplitude: "rad" in [0.02, 0.35], default 0.32, step 0.01;
        /// Frequency omega of the torso oscillator
        frequency: "Hz" in [0.1, 2.0], default 2.0, step 0.05;
        /// Half width of the body_center triangle
        center_width: "rad" in [0.005, 0.3], default 0.15, step 0.01;
        /// Angle where body_left and body_right start rising
        side_start: "rad" in [0.0, 0.25], default 0.12, step 0.01;
        /// Width of the ramp of body_left and body_right
        side_ramp: "rad" in [0.005, 0.3], default 0.12, step 0.01;
        /// Lateral sway of both legs (hip and ankle roll) per radian of J_b
        sway: "rad/rad" in [0.0, 1.5], default 0.01, step 0.05;
        /// Gain of the kicking hip
        hip_gain: "1/s" in [0.5, 60.0], default 21.5, step 0.5;
        /// Gain of the knee, ankle and arms
        leg_gain: "1/s" in [0.5, 60.0], default 40.5, step 0.5;
        /// Half width of the leg_straight triangle
        leg_center_width: "rad" in [0.01, 0.5], default 0.46, step 0.01;
        /// Hip angle where leg_forward and leg_backward start rising
        leg_side_start: "rad" in [0.0, 0.4], default 0.33, step 0.01;
        /// Width of the ramp of leg_forward and leg_backward
        leg_side_ramp: "rad" in [0.01, 0.5], default 0.35, step 0.01;
        /// Hip pitch while the body is centred (wind-up)
        hip_windup: "rad" in [-0.8, 0.2], default -0.07, step 0.02;
        /// Hip pitch while the body is left (the kick)
        hip_kick: "rad" in [0.0, 1.2], default 0.75, step 0.02;
        /// Hip pitch while the body is right
        hip_stand: "rad" in [-0.3, 0.3], default 0.18, step 0.01;
        /// Knee pitch while the leg is back
        knee_back: "rad" in [0.0, 1.4], default 0.99, step 0.02;
        /// Knee pitch while the leg is straight
        knee_straight: "rad" in [-0.05, 0.8], default 0.09, step 0.02;
        /// Knee pitch while the leg is forward
        knee_forward: "rad" in [-0.05, 0.8], default 0.23, step 0.02;
        /// Ankle pitch while the leg is back
        ankle_back: "rad" in [-0.6, 0.6], default -0.53, step 0.02;
        /// Ankle pitch while the leg is straight
        ankle_straight: "rad" in [-0.4, 0.4], default -0.01, step 0.02;
        /// Ankle pitch while the leg is forward
        ankle_forward: "rad" in [-0.6, 0.6], default -0.12, step 0.02;
        /// Shoulder pitch of the left arm while the leg is back
        arm_back: "rad" in [-1.0, 1.0], default 0.68, step 0.02;
        /// Shoulder pitch of the left arm while the leg is straight
        arm_straight: "rad" in [-0.5, 0.5], default -0.3, step 0.02;
        /// Shoulder pitch of the left arm while the leg is forward
        arm_forward: "rad" in [-1.0, 1.0], default 0.86, step 0.02;
    }
}

/// Inputs, in engine order.
const BODY: u8 = 0;
const LEG: u8 = 1;

/// Terms of both inputs, in order: centred/straight, left/forward,
/// right/backward. Output term `i` is the target of the rule on set `i`.
const MIDDLE: u8 = 0;
const POSITIVE: u8 = 1;
const NEGATIVE: u8 = 2;

/// Outputs, in engine order (and in [`KickState::variables`] order).
const HIP: usize = 0;
const KNEE: usize = 1;
const ANKLE: usize = 2;
const ARM: usize = 3;

type KickEngine = Engine<2, 4, 3, 12>;

/// The state of the kicking controller between steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KickState {
    /// `waist_roll`: the last finite `J_b`.
    pub waist_roll: f32,
    /// `hip`, `knee`, `ankle`, `arm`.
    pub variables: [f32; 4],
}

/// The kicking controller, built from a validated [`KickParams`].
#[derive(Debug, Clone)]
pub struct KickController {
    params: KickParams,
    oscillator: Oscillator,
    engine: KickEngine,
}

impl KickController {
    /// Validates `params` against the schema and builds the rule base.
    pub fn new(params: &KickParams) -> Result<Self, Error> {
        params.validate()?;
        let p = params;
        let mut engine = KickEngine::new(Operators::default());
        engine.add_input(symmetric_sets(
            0.6,
            p.center_width,
            p.side_start,
            p.side_ramp,
        )?)?;
        engine.add_input(symmetric_sets(
            1.6,
            p.leg_center_width,
            p.leg_side_start,
            p.leg_side_ramp,
        )?)?;
        let targets = [
            [p.hip_windup, p.hip_kick, p.hip_stand],
            [p.knee_straight, p.knee_forward, p.knee_back],
            [p.ankle_straight, p.ankle_forward, p.ankle_back],
            [p.arm_straight, p.arm_forward, p.arm_back],
        ];
        for terms in targets {
            engine.add_output(target_output(terms)?)?;
        }
        for set in [MIDDLE, POSITIVE, NEGATIVE] {
            engine.add_rule(Rule::new(Antecedent::is(BODY, set), HIP as u8, set))?;
            for output in [KNEE, ANKLE, ARM] {
                engine.add_rule(Rule::new(Antecedent::is(LEG, set), output as u8, set))?;
            }
        }
        Ok(KickController {
            params: *params,
            oscillator: Oscillator {
                amplitude: p.amplitude,
                frequency: p.frequency,
            },
            engine,
        })
    }

    /// The parameters the controller was built from.
    pub fn params(&self) -> &KickParams {
        &self.params
    }

    /// The rule base, for inspection.
    pub fn engine(&self) -> &KickEngine {
        &self.engine
    }
}

impl Controller for KickController {
    type State = KickState;

    const DRIVEN_JOINTS: JointSet = JointSet::of(&[
        Joint::WaistRoll,
        Joint::LeftHipRoll,
        Joint::RightHipRoll,
        Joint::LeftAnkleRoll,
        Joint::RightAnkleRoll,
        Joint::RightHipPitch,
        Joint::RightKneePitch,
        Joint::RightAnklePitch,
        Joint::LeftShoulderPitch,
        Joint::RightShoulderPitch,
    ]);

    fn initial_state(&self) -> KickState {
        let p = &self.params;
        KickState {
            waist_roll: 0.0,
            variables: [
                p.hip_stand,
                p.knee_straight,
                p.ankle_straight,
                p.arm_straight,
            ],
        }
    }

    fn step(&self, state: &mut KickState, time_s: f32, dt_s: f32) -> JointTargets {
        let body = self.oscillator.angle(time_s);
        if body.is_finite() {
            state.waist_roll = body;
        }
        let mut inferences = [Inference::NONE; 4];
        let inputs = [body, state.variables[HIP]];
        if self.engine.evaluate(&inputs, &mut inferences).is_ok() {
            let mut approach = Approach::new();
            for (index, (value, inference)) in
                state.variables.iter_mut().zip(inferences).enumerate()
            {
                let gain = if index == HIP {
                    self.params.hip_gain
                } else {
                    self.params.leg_gain
                };
                *value = approach.step(*value, inference.value, inference.activation, gain, dt_s);
            }
        }
        let [hip, knee, ankle, arm] = state.variables;
        let sway = self.params.sway * state.waist_roll;
        targets_from([
            (Joint::WaistRoll, state.waist_roll),
            (Joint::LeftHipRoll, -sway),
            (Joint::RightHipRoll, -sway),
            (Joint::LeftAnkleRoll, sway),
            (Joint::RightAnkleRoll, sway),
            (Joint::RightHipPitch, hip),
            (Joint::RightKneePitch, knee),
            (Joint::RightAnklePitch, ankle),
            (Joint::LeftShoulderPitch, arm),
            (Joint::RightShoulderPitch, -arm),
        ])
    }
}
