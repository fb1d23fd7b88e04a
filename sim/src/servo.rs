//! The hobby-servo model: position control with a torque limit, a speed
//! limit, a deadband, gear backlash and command latency.
//!
//! A servo is an implicit spring-damper on its joint (Rapier's multibody
//! joint spring, integrated implicitly, plus joint damping and rotor
//! armature), driven by an internal motor reference:
//!
//! 1. a command reaches the servo `latency` seconds after it is sent
//!    (rounded to whole physics steps, so the delay never drifts);
//! 2. the motor reference moves toward the latest command at most
//!    `speed_limit` rad/s;
//! 3. the servo's electronics ignore a position error (reference minus
//!    joint angle) within `deadband`: no pull at all;
//! 4. the gears have `backlash`: outside the deadband the spring pulls the
//!    joint only to the near edge of the play, `backlash / 2` around the
//!    reference;
//! 5. the spring's stiffness is `stiffness`, and its rest point is kept within
//!    `torque_limit / stiffness` of the joint's current angle, so the spring
//!    torque never exceeds `torque_limit`.
//!
//! Honest limits of the model: the damping torque (`damping` times the
//! joint speed) is not clamped, and the torque limit holds at the start of a
//! physics step (the implicit spring sees the angle at its end).

use std::collections::VecDeque;

use serde::Deserialize;

/// The constants of one servo, as in `robots/robovie-m.servos.toml`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSpec {
    /// Proportional gain, in N m/rad.
    pub stiffness: f32,
    /// Joint damping, in N m s/rad.
    pub damping: f32,
    /// Largest spring torque, in N m.
    pub torque_limit: f32,
    /// Largest speed of the motor reference, in rad/s.
    pub speed_limit: f32,
    /// Errors smaller than this do not move the motor, in rad.
    pub deadband: f32,
    /// Total play of the gears, in rad.
    pub backlash: f32,
    /// Delay between a command and its arrival at the servo, in s.
    pub latency: f32,
    /// Rotor inertia reflected at the output, in kg m^2.
    pub armature: f32,
}

/// Per-joint overrides of [`ServoSpec`] fields.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoOverride {
    /// See [`ServoSpec::stiffness`].
    pub stiffness: Option<f32>,
    /// See [`ServoSpec::damping`].
    pub damping: Option<f32>,
    /// See [`ServoSpec::torque_limit`].
    pub torque_limit: Option<f32>,
    /// See [`ServoSpec::speed_limit`].
    pub speed_limit: Option<f32>,
    /// See [`ServoSpec::deadband`].
    pub deadband: Option<f32>,
    /// See [`ServoSpec::backlash`].
    pub backlash: Option<f32>,
    /// See [`ServoSpec::latency`].
    pub latency: Option<f32>,
    /// See [`ServoSpec::armature`].
    pub armature: Option<f32>,
}

impl ServoSpec {
    /// This spec with the fields `over` sets replaced.
    pub fn with(self, over: &ServoOverride) -> ServoSpec {
        ServoSpec {
            stiffness: over.stiffness.unwrap_or(self.stiffness),
            damping: over.damping.unwrap_or(self.damping),
            torque_limit: over.torque_limit.unwrap_or(self.torque_limit),
            speed_limit: over.speed_limit.unwrap_or(self.speed_limit),
            deadband: over.deadband.unwrap_or(self.deadband),
            backlash: over.backlash.unwrap_or(self.backlash),
            latency: over.latency.unwrap_or(self.latency),
            armature: over.armature.unwrap_or(self.armature),
        }
    }

    /// The fields that must be positive, and those that must not be negative.
    pub(crate) fn check(&self) -> Result<(), String> {
        let positive = [
            ("stiffness", self.stiffness),
            ("torque_limit", self.torque_limit),
            ("speed_limit", self.speed_limit),
        ];
        let non_negative = [
            ("damping", self.damping),
            ("deadband", self.deadband),
            ("backlash", self.backlash),
            ("latency", self.latency),
            ("armature", self.armature),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!("`{name}` must be a positive number, found {value}"));
            }
        }
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("`{name}` must be zero or more, found {value}"));
            }
        }
        Ok(())
    }
}

/// The changing state of one servo during a trial. Time is counted in
/// physics steps.
#[derive(Debug, Clone)]
pub struct Servo {
    spec: ServoSpec,
    /// The latency in whole physics steps.
    latency_steps: u64,
    /// The largest motion of the motor reference in one physics step.
    max_step: f32,
    /// Commands on their way: (physics step at which they arrive, target).
    in_flight: VecDeque<(u64, f32)>,
    /// The latest command that has arrived.
    command: f32,
    /// Where the motor is.
    reference: f32,
}

impl Servo {
    /// A servo holding `angle`, in a world stepping every `physics_dt` seconds.
    pub fn new(spec: ServoSpec, angle: f32, physics_dt: f32) -> Self {
        Servo {
            spec,
            latency_steps: (spec.latency / physics_dt).round() as u64,
            max_step: spec.speed_limit * physics_dt,
            in_flight: VecDeque::new(),
            command: angle,
            reference: angle,
        }
    }

    /// The servo's constants.
    pub fn spec(&self) -> &ServoSpec {
        &self.spec
    }

    /// Sends a target after `step` physics steps; it arrives `latency` later.
    pub fn command(&mut self, step: u64, target: f32) {
        self.in_flight
            .push_back((step + self.latency_steps, target));
    }

    /// Advances the motor through physics step number `step` and returns the
    /// spring's rest angle for a joint now at `angle` (see the module docs).
    pub fn rest_angle(&mut self, step: u64, angle: f32) -> f32 {
        while let Some(&(arrival, target)) = self.in_flight.front() {
            if arrival > step {
                break;
            }
            self.command = target;
            self.in_flight.pop_front();
        }
        let travel = self.command - self.reference;
        self.reference += travel.clamp(-self.max_step, self.max_step);
        if (self.reference - angle).abs() <= self.spec.deadband {
            return angle;
        }
        let half_play = 0.5 * self.spec.backlash;
        let engaged = angle.clamp(self.reference - half_play, self.reference + half_play);
        let reach = self.spec.torque_limit / self.spec.stiffness;
        angle + (engaged - angle).clamp(-reach, reach)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: ServoSpec = ServoSpec {
        stiffness: 10.0,
        damping: 0.1,
        torque_limit: 1.0,
        speed_limit: 6.0,
        deadband: 0.005,
        backlash: 0.01,
        latency: 0.01,
        armature: 2e-4,
    };

    const DT: f32 = 0.005;

    #[test]
    fn commands_arrive_after_the_latency_and_the_motor_obeys_the_speed_limit() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        servo.command(0, 1.0);
        // 10 ms of latency is two 5-ms steps: after one step nothing pulls.
        assert_eq!(servo.rest_angle(1, 0.0), 0.0);
        // Then the motor moves 6 rad/s * 5 ms = 0.03 rad per step and the
        // spring pulls from the near end of the gear play.
        let rest = servo.rest_angle(2, 0.0);
        assert!((rest - (0.03 - 0.005)).abs() < 1e-6, "{rest}");
    }

    #[test]
    fn the_spring_torque_never_exceeds_the_torque_limit() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        servo.reference = 1.0;
        servo.command = 1.0;
        let rest = servo.rest_angle(1, 0.0);
        assert!((SPEC.stiffness * rest - SPEC.torque_limit).abs() < 1e-6);
    }

    #[test]
    fn an_error_inside_the_deadband_does_not_pull() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        servo.command(0, 0.004);
        assert_eq!(
            servo.rest_angle(4, 0.0),
            0.0,
            "0.004 rad is inside the deadband"
        );
        assert_eq!(servo.reference, 0.004, "the motor itself still moved");
    }

    #[test]
    fn inside_the_gear_play_the_joint_is_free() {
        let spec = ServoSpec {
            deadband: 0.0,
            ..SPEC
        };
        let mut servo = Servo::new(spec, 0.0, DT);
        assert_eq!(servo.rest_angle(1, 0.004), 0.004, "within backlash / 2");
        let rest = servo.rest_angle(2, 0.02);
        assert!(
            (rest - 0.005).abs() < 1e-7,
            "pulled back to the edge of the play: {rest}"
        );
    }
}
