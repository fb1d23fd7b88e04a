//! The servos: which PCA9685 channel drives each of the 22 joints, and the
//! pulse width of a joint target.
//!
//! A joint target (radians) is clamped into the joint's limits
//! ([`fuzzy_nostd::Limits`], the same the controllers and the simulation
//! use), then turned into a pulse of `center_us + angle · us_per_rad` µs,
//! clamped again into the servo's own pulse range ([`PULSE_MIN_US`] ..
//! [`PULSE_MAX_US`]): a target never drives a servo past a joint limit or
//! past its end stop, whatever the caller passes (NaN included).
//!
//! [`ServoMap::ROBOVIE`] is the layout of two PCA9685 boards: the first
//! (address 0x40) carries the waist and the legs in joint order on channels
//! 0..=13, the second (0x41) the arms on channels 0..=7. A servo mounted
//! mirrored gets a negative `us_per_rad`; its trim goes into `center_us`.

use fuzzy_nostd::{JOINT_COUNT, Joint, JointTargets};

use crate::pca9685::{CHANNELS, counts_from_us};

/// The shortest pulse a hobby servo takes (its end stop at −90°).
pub const PULSE_MIN_US: u16 = 500;

/// The longest pulse (its end stop at +90°).
pub const PULSE_MAX_US: u16 = 2500;

/// The pulse of a servo at 0 rad (its middle).
pub const PULSE_CENTER_US: u16 = 1500;

/// µs per radian of a 180° servo over [`PULSE_MIN_US`]..[`PULSE_MAX_US`]:
/// 2000 µs / π.
pub const US_PER_RAD: f32 = 2000.0 / core::f32::consts::PI;

/// The PCA9685 boards of the servo map.
pub const DRIVERS: usize = 2;

/// Where one joint's servo is and how it turns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoChannel {
    /// Which PCA9685 (0 or 1: index into the board's drivers).
    pub driver: u8,
    /// Its channel (0..=15).
    pub channel: u8,
    /// The pulse at 0 rad, µs (the servo's trim).
    pub center_us: u16,
    /// µs per radian; negative for a servo mounted mirrored.
    pub us_per_rad: f32,
}

impl ServoChannel {
    /// A servo at `driver`'s `channel`, centred, not reversed.
    pub const fn at(driver: u8, channel: u8) -> Self {
        ServoChannel {
            driver,
            channel,
            center_us: PULSE_CENTER_US,
            us_per_rad: US_PER_RAD,
        }
    }
}

/// The servo of every joint, in [`Joint::ALL`] order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoMap {
    channels: [ServoChannel; JOINT_COUNT],
}

/// The PWM counts of every channel of both drivers (0: no pulse).
pub type DriverCounts = [[u16; CHANNELS]; DRIVERS];

impl ServoMap {
    /// Waist and legs on driver 0, channels 0..=13; arms on driver 1,
    /// channels 0..=7 (joint order).
    pub const ROBOVIE: ServoMap = {
        let mut channels = [ServoChannel::at(0, 0); JOINT_COUNT];
        let mut i = 0;
        while i < JOINT_COUNT {
            channels[i] = if i < 14 {
                ServoChannel::at(0, i as u8)
            } else {
                ServoChannel::at(1, (i - 14) as u8)
            };
            i += 1;
        }
        ServoMap { channels }
    };

    /// A map of these channels; `None` if two joints share a channel or one
    /// names a driver or channel that does not exist.
    pub fn new(channels: [ServoChannel; JOINT_COUNT]) -> Option<Self> {
        let mut used = [0u16; DRIVERS];
        for c in &channels {
            let bit = 1u16.checked_shl(u32::from(c.channel))?;
            let used = used.get_mut(usize::from(c.driver))?;
            if usize::from(c.channel) >= CHANNELS || *used & bit != 0 {
                return None;
            }
            *used |= bit;
        }
        Some(ServoMap { channels })
    }

    /// The servo of `joint`.
    pub fn channel(&self, joint: Joint) -> &ServoChannel {
        &self.channels[joint.index()]
    }

    /// The pulse, µs, that puts `joint` at `angle` rad: clamped into the
    /// joint's limits (NaN: the standing pose, 0), then into the servo's
    /// pulse range.
    pub fn pulse_us(&self, joint: Joint, angle: f32) -> u16 {
        let angle = joint.limits().clamp(angle, 0.0);
        let servo = self.channel(joint);
        let pulse = f32::from(servo.center_us) + angle * servo.us_per_rad;
        let pulse = if pulse.is_nan() {
            f32::from(servo.center_us)
        } else {
            pulse.clamp(f32::from(PULSE_MIN_US), f32::from(PULSE_MAX_US))
        };
        // Inside 500..=2500, so the cast rounds and never saturates.
        (pulse + 0.5) as u16
    }

    /// The counts of every channel for `targets`; channels without a joint
    /// stay 0 (no pulse).
    pub fn counts(&self, targets: &JointTargets) -> DriverCounts {
        let mut counts = [[0u16; CHANNELS]; DRIVERS];
        for joint in Joint::ALL {
            let servo = self.channel(joint);
            let pulse = self.pulse_us(joint, targets.get(joint));
            if let Some(slot) = counts
                .get_mut(usize::from(servo.driver))
                .and_then(|d| d.get_mut(usize::from(servo.channel)))
            {
                *slot = counts_from_us(pulse);
            }
        }
        counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default layout is a valid map: 22 distinct channels.
    #[test]
    fn the_default_layout_is_valid() {
        let map = ServoMap::ROBOVIE;
        assert_eq!(ServoMap::new(map.channels), Some(map));
        assert_eq!(*map.channel(Joint::WaistRoll), ServoChannel::at(0, 0));
        assert_eq!(*map.channel(Joint::RightAnkleRoll), ServoChannel::at(0, 13));
        assert_eq!(
            *map.channel(Joint::LeftShoulderPitch),
            ServoChannel::at(1, 0)
        );
        assert_eq!(*map.channel(Joint::RightElbowPitch), ServoChannel::at(1, 7));
    }

    /// Shared or missing channels are refused.
    #[test]
    fn bad_maps_are_refused() {
        let mut channels = ServoMap::ROBOVIE.channels;
        channels[1] = channels[0];
        assert_eq!(ServoMap::new(channels), None);
        let mut channels = ServoMap::ROBOVIE.channels;
        channels[0].driver = 2;
        assert_eq!(ServoMap::new(channels), None);
        channels[0].driver = 1;
        channels[0].channel = 16;
        assert_eq!(ServoMap::new(channels), None);
    }

    /// 0 rad is the middle; ±π/2 the end stops.
    #[test]
    fn angles_become_pulses() {
        let map = ServoMap::ROBOVIE;
        let pitch = Joint::LeftHipPitch;
        assert_eq!(map.pulse_us(pitch, 0.0), 1500);
        assert_eq!(map.pulse_us(pitch, core::f32::consts::FRAC_PI_2), 2500);
        assert_eq!(map.pulse_us(pitch, -core::f32::consts::FRAC_PI_2), 500);
        assert_eq!(map.pulse_us(pitch, 0.5), 1818);
    }

    /// Targets past a joint's limits, infinite or NaN never leave them.
    #[test]
    fn pulses_never_leave_the_joint_limits() {
        let map = ServoMap::ROBOVIE;
        for joint in Joint::ALL {
            let limits = joint.limits();
            let low = map.pulse_us(joint, limits.lower);
            let high = map.pulse_us(joint, limits.upper);
            for angle in [-10.0, -1.0, -0.1, 0.0, 0.3, 1.0, 10.0, f32::INFINITY] {
                let pulse = map.pulse_us(joint, angle);
                assert!(
                    (low..=high).contains(&pulse),
                    "{joint:?} at {angle}: {pulse}"
                );
            }
            assert_eq!(map.pulse_us(joint, f32::NEG_INFINITY), low);
            assert_eq!(map.pulse_us(joint, f32::NAN), 1500);
        }
        // The waist's roll is limited to ±0.6 rad: 1118..1882 µs.
        assert_eq!(map.pulse_us(Joint::WaistRoll, 3.0), 1882);
    }

    /// A reversed servo with a trim stays inside its pulse range.
    #[test]
    fn reversed_servos_turn_the_other_way() {
        let mut channels = ServoMap::ROBOVIE.channels;
        channels[Joint::LeftHipPitch.index()].us_per_rad = -US_PER_RAD;
        channels[Joint::LeftHipPitch.index()].center_us = 1600;
        let map = ServoMap::new(channels).unwrap();
        assert_eq!(map.pulse_us(Joint::LeftHipPitch, 0.5), 1282);
        assert_eq!(map.pulse_us(Joint::LeftHipPitch, -1.5), PULSE_MAX_US);
    }

    /// Standing: every joint's channel at 1500 µs (307 counts), the rest
    /// without a pulse.
    #[test]
    fn standing_counts() {
        let counts = ServoMap::ROBOVIE.counts(&JointTargets::STANDING);
        assert_eq!(counts[0][..14], [307; 14]);
        assert_eq!(counts[0][14..], [0; 2]);
        assert_eq!(counts[1][..8], [307; 8]);
        assert_eq!(counts[1][8..], [0; 8]);
    }
}
