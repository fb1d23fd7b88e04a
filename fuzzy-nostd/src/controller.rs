//! What the walking and kicking controllers share: the [`Controller`]
//! interface, the torso oscillator, and the gain model that turns a rule's
//! firing strength into motion.
//!
//! # The gain model (paper, section IV-A)
//!
//! "The evaluation of the antecedent of the fuzzy rule determines the gain
//! that is applied to the control variable to reach the target value
//! specified in the rule." Precisely, each control variable `u` (one joint
//! angle, or one mirrored pair) follows
//!
//! ```text
//! du/dt = k * s(t) * (T(t) - u)
//! ```
//!
//! where, for the rules `r` that conclude on `u` with firing strengths `mu_r`
//! and targets `tau_r`:
//! - `T = sum(mu_r tau_r) / sum(mu_r)` is the zero-order Takagi-Sugeno
//!   weighted average of the rule targets (where `u` is heading),
//! - `s = max(mu_r)` is the strength of the strongest rule (how hard it pulls),
//! - `k` is a gain parameter in 1/s.
//!
//! Over one control period `dt`, with `s` and `T` held, the exact solution
//! is one step `u <- u + (1 - exp(-k s dt)) (T - u)`. The step factor lies in
//! `[0, 1]`, so `u` never overshoots its target and always stays between its
//! previous value and the rule targets: inside the joint limits whenever the
//! targets are. When no rule fires (`s = 0`), `u` holds. A non-positive or
//! NaN `dt`, or a NaN time, also holds every variable: a bad clock can stop
//! the robot's motion but never throw a joint.

use crate::Error;
use crate::engine::{Defuzzifier, InputVariable, OutputVariable, Weighting};
use crate::joints::{JointSet, JointTargets};
use crate::math;
use crate::norm::SNorm;
use crate::term::Term;

/// A behaviour's controller: a pure step function over its own state.
///
/// Time, the control period and the state come in as arguments; the
/// controller itself is immutable once built from a validated parameter set,
/// so the same parameters, times and initial state always give the same
/// output bits, on the host and on the robot.
pub trait Controller {
    /// Everything that changes from one step to the next.
    type State: Copy;

    /// The joints whose targets this controller changes; every other joint
    /// stays at its standing target for the whole trial.
    const DRIVEN_JOINTS: JointSet;

    /// The state at the start of a trial (the robot standing).
    fn initial_state(&self) -> Self::State;

    /// Advances the state by one control period `dt_s` ending at `time_s`
    /// (seconds since the trial started) and returns the joint targets, each
    /// inside its joint's limits.
    fn step(&self, state: &mut Self::State, time_s: f32, dt_s: f32) -> JointTargets;
}

/// The torso oscillator `J_b(t) = A sin(2 pi omega t)`, the body's left-right
/// swing that the rules react to. Positive is the body to the robot's left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillator {
    /// `A`, in radians.
    pub amplitude: f32,
    /// `omega`, in hertz.
    pub frequency: f32,
}

impl Oscillator {
    /// `J_b(time_s)`. The sine takes its argument in turns and reduces it to
    /// the nearest quarter turn exactly, so precision does not decay over a
    /// long trial. NaN time gives NaN.
    pub fn angle(&self, time_s: f32) -> f32 {
        self.amplitude * math::sin_turns(self.frequency * time_s)
    }
}

/// The gain model over the control variables of one step.
///
/// The variables of a step mostly share their rate `gain * strength * dt`
/// (the walk's eight have two gains and, all their rules reading the same
/// body sets, one strength), so the last rate's `exp(-rate)` is kept and
/// reused while the rate is the same bits: `exp` of the same argument is the
/// same number, and `exp` is most of a step's cost after the rules.
pub(crate) struct Approach {
    /// The last rate passed to `exp` (NaN before the first: equal to none).
    rate: f32,
    /// `exp(-rate)`.
    decay: f32,
}

impl Approach {
    /// No rate seen yet.
    pub(crate) const fn new() -> Self {
        Approach {
            rate: f32::NAN,
            decay: f32::NAN,
        }
    }

    /// One step of the gain model: `current` moved toward `target` by the
    /// factor `1 - exp(-gain * strength * dt)`. Holds when that rate is not
    /// positive or is NaN, or when the target is not finite.
    pub(crate) fn step(
        &mut self,
        current: f32,
        target: f32,
        strength: f32,
        gain: f32,
        dt: f32,
    ) -> f32 {
        let rate = gain * strength * dt;
        if rate.is_nan() || rate <= 0.0 || !target.is_finite() {
            return current;
        }
        if rate.to_bits() != self.rate.to_bits() {
            self.rate = rate;
            self.decay = math::exp(-rate);
        }
        current + (1.0 - self.decay) * (target - current)
    }
}

/// The joint targets of `state`'s control variables over a standing pose.
pub(crate) fn targets_from(
    assignments: impl IntoIterator<Item = (crate::Joint, f32)>,
) -> JointTargets {
    let mut targets = JointTargets::STANDING;
    for (joint, angle) in assignments {
        targets.set(joint, angle);
    }
    targets
}

/// A control variable's output: a zero-order Takagi-Sugeno weighted average
/// of the rule targets (term `i` is the target of the rule on input set `i`),
/// its activation the strongest rule (`Maximum`, the gain model's `s`).
pub(crate) fn target_output(targets: [f32; 3]) -> Result<OutputVariable<3>, Error> {
    let mut output = OutputVariable::new(
        -1.6,
        1.6,
        Defuzzifier::WeightedAverage(Weighting::TakagiSugeno),
    );
    output.aggregation = Some(SNorm::Maximum);
    for value in targets {
        output.add_term(Term::Constant { value })?;
    }
    Ok(output)
}

/// The three sets of a symmetric input over `[-range, range]`, in term order:
/// 0, a triangle of half width `width` around 0 (centred, straight);
/// 1, a right shoulder rising from `start` to `start + ramp` (left, forward);
/// 2, its mirror image on the negative side (right, backward).
pub(crate) fn symmetric_sets(
    range: f32,
    width: f32,
    start: f32,
    ramp: f32,
) -> Result<InputVariable<3>, Error> {
    let mut variable = InputVariable::new(-range, range);
    variable.add_term(Term::Triangle {
        left: -width,
        top: 0.0,
        right: width,
    })?;
    variable.add_term(Term::right_shoulder(start, start + ramp))?;
    variable.add_term(Term::left_shoulder(-start - ramp, -start))?;
    Ok(variable)
}
