//! The walking controller of the paper (section IV-A).
//!
//! The torso oscillator `J_b(t) = A sin(2 pi omega t)` drives `waist_roll`,
//! swinging the upper body left and right. Three fuzzy sets on `J_b` say
//! where the body is: `body_right` (a left shoulder on negative angles),
//! `body_center` (a triangle around 0) and `body_left` (a right shoulder on
//! positive angles). Six control variables follow the rules with the gain
//! model of [`crate::controller`]:
//!
//! | variable | joints                                             |
//! |----------|----------------------------------------------------|
//! | `left_leg`, `right_leg`   | `left_hip_pitch`, `right_hip_pitch` |
//! | `left_foot`, `right_foot` | `left_ankle_pitch`, `right_ankle_pitch` |
//! | `torso`  | `waist_pitch` (bending ahead)                      |
//! | `arm`    | `left_shoulder_pitch` = `arm`, `right_shoulder_pitch` = `-arm` |
//!
//! and 18 rules, one per (body set, variable):
//! - body centred: every variable moves to the standing pose (`stand_*`,
//!   the arm to 0);
//! - body left (weight on the left foot): the right leg swings forward
//!   (`swing_hip`, `swing_ankle`), the left leg pushes back (`support_hip`,
//!   `support_ankle`), the torso bends to `step_torso`, and the left arm
//!   swings forward (`arm = swing_arm`);
//! - body right: the mirror image, `arm = -swing_arm`.
//!
//! Every other joint holds the upright standing pose (0).

use crate::Error;
use crate::controller::{
    Controller, Oscillator, approach, symmetric_sets, target_output, targets_from,
};
use crate::engine::{Antecedent, Engine, Inference, Operators, Rule};
use crate::joints::{Joint, JointSet, JointTargets};
use crate::schema::parameter_set;

parameter_set! {
    /// The tunable parameters of the walking controller.
    pub struct WalkParams for "walk" {
        /// Amplitude A of the torso oscillator
        amplitude: "rad" in [0.02, 0.35], default 0.12, step 0.01;
        /// Frequency omega of the torso oscillator
        frequency: "Hz" in [0.2, 2.5], default 0.8, step 0.05;
        /// Half width of the body_center triangle
        center_width: "rad" in [0.005, 0.3], default 0.05, step 0.01;
        /// Angle where body_left and body_right start rising
        side_start: "rad" in [0.0, 0.25], default 0.03, step 0.01;
        /// Width of the ramp of body_left and body_right
        side_ramp: "rad" in [0.005, 0.3], default 0.05, step 0.01;
        /// Gain k of the gain model
        gain: "1/s" in [0.5, 40.0], default 6.0, step 0.5;
        /// Hip pitch of the standing pose
        stand_hip: "rad" in [-0.3, 0.3], default 0.0, step 0.01;
        /// Ankle pitch of the standing pose
        stand_ankle: "rad" in [-0.3, 0.3], default 0.0, step 0.01;
        /// Waist pitch of the standing pose
        stand_torso: "rad" in [-0.2, 0.6], default 0.05, step 0.01;
        /// Hip pitch of the swinging (stepping) leg
        swing_hip: "rad" in [-0.2, 0.6], default 0.16, step 0.01;
        /// Hip pitch of the supporting leg
        support_hip: "rad" in [-0.4, 0.2], default -0.04, step 0.01;
        /// Ankle pitch of the swinging leg
        swing_ankle: "rad" in [-0.4, 0.4], default -0.08, step 0.01;
        /// Ankle pitch of the supporting leg
        support_ankle: "rad" in [-0.4, 0.4], default 0.02, step 0.01;
        /// Waist pitch while stepping
        step_torso: "rad" in [-0.2, 0.6], default 0.08, step 0.01;
        /// Shoulder pitch of the arm that swings forward
        swing_arm: "rad" in [-0.8, 0.8], default 0.2, step 0.02;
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
}

const VARIABLES: [Variable; 6] = [
    Variable::LeftLeg,
    Variable::RightLeg,
    Variable::LeftFoot,
    Variable::RightFoot,
    Variable::Torso,
    Variable::Arm,
];

/// The body sets, in term order of the `J_b` input (see
/// [`symmetric_sets`]); output term `i` is the target of the rule on set `i`.
const CENTER: u8 = 0;
const LEFT: u8 = 1;
const RIGHT: u8 = 2;

type WalkEngine = Engine<1, 6, 3, 18>;

/// The state of the walking controller between steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkState {
    /// `waist_roll`: the last finite `J_b`.
    pub waist_roll: f32,
    /// The control variables, in the order of the module table.
    pub variables: [f32; 6],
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

    fn joint_targets(state: &WalkState) -> JointTargets {
        let [left_leg, right_leg, left_foot, right_foot, torso, arm] = state.variables;
        targets_from([
            (Joint::WaistRoll, state.waist_roll),
            (Joint::WaistPitch, torso),
            (Joint::LeftHipPitch, left_leg),
            (Joint::RightHipPitch, right_leg),
            (Joint::LeftAnklePitch, left_foot),
            (Joint::RightAnklePitch, right_foot),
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
    }
}

impl Controller for WalkController {
    type State = WalkState;

    const DRIVEN_JOINTS: JointSet = JointSet::of(&[
        Joint::WaistRoll,
        Joint::WaistPitch,
        Joint::LeftHipPitch,
        Joint::RightHipPitch,
        Joint::LeftAnklePitch,
        Joint::RightAnklePitch,
        Joint::LeftShoulderPitch,
        Joint::RightShoulderPitch,
    ]);

    fn initial_state(&self) -> WalkState {
        let mut variables = [0.0; 6];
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
        let mut inferences = [Inference::NONE; 6];
        if self.engine.evaluate(&[body], &mut inferences).is_ok() {
            for (value, inference) in state.variables.iter_mut().zip(inferences) {
                *value = approach(
                    *value,
                    inference.value,
                    inference.activation,
                    self.params.gain,
                    dt_s,
                );
            }
        }
        Self::joint_targets(state)
    }
}
