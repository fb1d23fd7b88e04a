//! The hobby-servo model: position control with a torque limit, a speed
//! limit, a deadband, gear backlash and command latency.
//!
//! A servo is an implicit spring-damper on its joint (Rapier's multibody
//! joint spring, integrated implicitly, plus joint damping and rotor
//! armature), driven by an internal motor reference:
//!
//! 1. a command reaches the servo `latency` seconds after it is sent
//!    (rounded to whole physics steps, so the delay never drifts);
//! 2. the servo's electronics compare the command with the output shaft's
//!    angle (its potentiometer sits on the output): while the error exceeds
//!    `deadband` the motor, the reference, moves toward the command at most
//!    `speed_limit` rad/s; inside the deadband the motor is not driven and
//!    stands still;
//! 3. the gears have `backlash`: the spring pulls the joint only to the near
//!    edge of the play, `backlash / 2` around the motor's position, in and
//!    out of the deadband (a motor standing still is braked, and a hobby
//!    servo's gear train of ~150:1 and more cannot be turned back through
//!    it: the joint is free only within the play);
//! 4. the spring's stiffness is `stiffness`, and its rest point is kept within
//!    `torque_limit / stiffness` of the joint's current angle, so the spring
//!    torque never exceeds `torque_limit`, while the motor drives the joint
//!    toward its reference;
//! 5. while a load drives the joint away from the reference (it turns the
//!    gear train backwards), the gears' friction is on the motor's side:
//!    a train that passes `gear_efficiency` (η) of the motor's torque to the
//!    output resists a back-driving load with the motor's torque divided by
//!    η, so the servo holds `1 / η²` times the stiffness and torque it drives
//!    with. This is why a hobby servo holds a load it could not lift.
//!
//! Honest limits of the model: the damping torque (`damping` times the
//! joint speed) is not clamped, the torque limit holds at the start of a
//! physics step (the implicit spring sees the angle at its end), and
//! friction is Coulomb friction folded into the stiffness, chosen by the
//! sign of the joint's motion at the start of the step (no stiction band).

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
    /// Share of the motor's torque the gear train passes to the output
    /// (0 < η <= 1); a back-driving load meets `1 / η²` times the servo's
    /// driving stiffness and torque.
    pub gear_efficiency: f32,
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
    /// See [`ServoSpec::gear_efficiency`].
    pub gear_efficiency: Option<f32>,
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
            gear_efficiency: over.gear_efficiency.unwrap_or(self.gear_efficiency),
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
        if !(self.gear_efficiency > 0.0 && self.gear_efficiency <= 1.0) {
            return Err(format!(
                "`gear_efficiency` must be above 0 and at most 1, found {}",
                self.gear_efficiency
            ));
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
    /// spring for a joint now at `angle` turning at `velocity` (rad/s): its
    /// stiffness and rest angle (see the module docs).
    pub fn spring(&mut self, step: u64, angle: f32, velocity: f32) -> Spring {
        while let Some(&(arrival, target)) = self.in_flight.front() {
            if arrival > step {
                break;
            }
            self.command = target;
            self.in_flight.pop_front();
        }
        if (self.command - angle).abs() > self.spec.deadband {
            let travel = self.command - self.reference;
            self.reference += travel.clamp(-self.max_step, self.max_step);
        }
        let half_play = 0.5 * self.spec.backlash;
        let engaged = angle.clamp(self.reference - half_play, self.reference + half_play);
        let pull = engaged - angle;
        // The load back-drives the gears when the joint moves against the pull.
        let back_driven = pull * velocity < 0.0;
        let holding = if back_driven {
            1.0 / (self.spec.gear_efficiency * self.spec.gear_efficiency)
        } else {
            1.0
        };
        let stiffness = self.spec.stiffness * holding;
        let reach = self.spec.torque_limit / self.spec.stiffness;
        Spring {
            stiffness,
            rest: angle + pull.clamp(-reach, reach),
        }
    }
}

/// A servo's pull on its joint for one physics step: an implicit spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// In N m/rad.
    pub stiffness: f32,
    /// The angle the spring pulls toward, in rad.
    pub rest: f32,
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
        gear_efficiency: 0.7,
    };

    const DT: f32 = 0.005;

    #[test]
    fn commands_arrive_after_the_latency_and_the_motor_obeys_the_speed_limit() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        servo.command(0, 1.0);
        // 10 ms of latency is two 5-ms steps: after one step nothing pulls.
        assert_eq!(servo.spring(1, 0.0, 0.0).rest, 0.0);
        // Then the motor moves 6 rad/s * 5 ms = 0.03 rad per step and the
        // spring pulls from the near end of the gear play.
        let rest = servo.spring(2, 0.0, 0.0).rest;
        assert!((rest - (0.03 - 0.005)).abs() < 1e-6, "{rest}");
    }

    #[test]
    fn the_spring_torque_never_exceeds_the_torque_limit_while_driving() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        servo.reference = 1.0;
        servo.command = 1.0;
        let spring = servo.spring(1, 0.0, 0.5);
        assert_eq!(spring.stiffness, SPEC.stiffness);
        assert!((spring.stiffness * spring.rest - SPEC.torque_limit).abs() < 1e-6);
    }

    #[test]
    fn a_back_driving_load_meets_the_gear_friction() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        // The joint is pushed to -0.05 rad and still moving away from 0.
        let spring = servo.spring(1, -0.05, -0.2);
        let holding = 1.0 / (0.7 * 0.7);
        assert!((spring.stiffness - SPEC.stiffness * holding).abs() < 1e-4);
        let torque = spring.stiffness * (spring.rest - -0.05);
        assert!(
            (torque - SPEC.stiffness * 0.045 * holding).abs() < 1e-4,
            "{torque}"
        );
        // Pushed beyond the torque limit's reach, it holds 1/η² of the limit.
        let spring = servo.spring(2, -0.5, -0.2);
        let torque = spring.stiffness * (spring.rest - -0.5);
        assert!(
            (torque - SPEC.torque_limit * holding).abs() < 1e-4,
            "{torque}"
        );
    }

    #[test]
    fn inside_the_deadband_the_motor_stands_still_and_the_gears_hold() {
        let mut servo = Servo::new(SPEC, 0.0, DT);
        servo.command(0, 0.004);
        let spring = servo.spring(4, 0.0, 0.0);
        assert_eq!(servo.reference, 0.0, "0.004 rad is inside the deadband");
        assert_eq!(spring.rest, 0.0, "the joint is held where the motor is");
        // Within the deadband but beyond the play, the gears pull it back.
        let rest = servo.spring(5, 0.008, 0.0).rest;
        assert!((rest - 0.005).abs() < 1e-7, "{rest}");
        assert_eq!(servo.reference, 0.0, "0.004 rad from the command: no drive");
        // Pushed out of the deadband, the motor turns to the command.
        let rest = servo.spring(6, 0.02, 0.0).rest;
        assert_eq!(servo.reference, 0.004);
        assert!((rest - 0.009).abs() < 1e-7, "{rest}");
    }

    #[test]
    fn inside_the_gear_play_the_joint_is_free() {
        let spec = ServoSpec {
            deadband: 0.0,
            ..SPEC
        };
        let mut servo = Servo::new(spec, 0.0, DT);
        assert_eq!(
            servo.spring(1, 0.004, 0.0).rest,
            0.004,
            "within backlash / 2"
        );
        let rest = servo.spring(2, 0.02, 0.0).rest;
        assert!(
            (rest - 0.005).abs() < 1e-7,
            "pulled back to the edge of the play: {rest}"
        );
    }
}
