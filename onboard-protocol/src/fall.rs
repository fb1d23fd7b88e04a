//! The robot's fall rule, one source for both sides: the handler ends a
//! trial with it ([`TrialEnd::Fell`](crate::TrialEnd::Fell)), and the
//! simulation's in-process trial applies it to the same accelerometer
//! reading each control tick, so that a trial run with the firmware in the
//! loop and one run in-process end on the same tick.
//!
//! Physical meaning. A robot at rest tilted by θ from upright feels gravity's
//! reaction, whose component in its horizontal (x, y) plane is g · sin θ.
//! The default limit 6.9 m/s² is g · sin 45° (9.81 · 0.707): held, it means
//! the torso leans past 45°, and the robot is going over. Walking shakes the reading too (a foot strike, a
//! push-off), but for a tick or two; it must last
//! [`FallRule::ticks`] consecutive control ticks, 5 by default: 62.5 ms at
//! the robot's 80 Hz (12.5 ms period), long enough to pass over such
//! spikes and short enough to put the servos into the safe pose before the
//! robot lands. The count is in ticks, so that time scales with the control
//! period.

/// When the accelerometer says the robot has tipped over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallRule {
    /// The horizontal acceleration that means the robot is tilting over, in
    /// m/s² (the magnitude of the x, y reading).
    pub accel: f32,
    /// For how many consecutive control ticks it must last (0 counts as 1).
    pub ticks: u16,
}

impl FallRule {
    /// 6.9 m/s² (g · sin 45°) for 5 ticks (62.5 ms at 80 Hz control).
    pub const DEFAULT: FallRule = FallRule {
        accel: 6.9,
        ticks: 5,
    };

    /// Whether one reading (x forward, y left, in m/s²) is over the limit.
    /// A non-finite reading counts as over: a broken sensor cannot vouch
    /// that the robot is upright.
    pub fn is_tilted(&self, accel: [f32; 2]) -> bool {
        let [x, y] = accel;
        let magnitude2 = x * x + y * y;
        !magnitude2.is_finite() || magnitude2 > self.accel * self.accel
    }
}

impl Default for FallRule {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A [`FallRule`] applied tick by tick: counts the consecutive tilted
/// readings of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FallDetector {
    rule: FallRule,
    tilted: u16,
}

impl FallDetector {
    /// A detector at the start of a trial (no tilted reading yet).
    pub const fn new(rule: FallRule) -> Self {
        FallDetector { rule, tilted: 0 }
    }

    /// The rule it applies.
    pub fn rule(&self) -> FallRule {
        self.rule
    }

    /// Takes one control tick's reading; whether the robot has now fallen
    /// (the reading was over the limit for [`FallRule::ticks`] ticks in a
    /// row, this one included).
    pub fn update(&mut self, accel: [f32; 2]) -> bool {
        self.tilted = if self.rule.is_tilted(accel) {
            self.tilted.saturating_add(1)
        } else {
            0
        };
        self.tilted >= self.rule.ticks.max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fall_is_five_tilted_readings_in_a_row() {
        let mut detector = FallDetector::new(FallRule::DEFAULT);
        let over = [5.0, -5.0]; // 7.07 m/s², just over 6.9
        let under = [6.8, 1.0]; // 6.87 m/s²
        for _ in 0..4 {
            assert!(!detector.update(over));
        }
        assert!(!detector.update(under), "a reading under the limit resets");
        for _ in 0..4 {
            assert!(!detector.update(over));
        }
        assert!(detector.update(over));
        assert!(detector.update(over), "it stays fallen while tilted");
    }

    #[test]
    fn a_non_finite_reading_counts_as_tilted() {
        let rule = FallRule {
            accel: 6.9,
            ticks: 0,
        };
        let mut detector = FallDetector::new(rule);
        assert!(detector.update([f32::NAN, 0.0]), "0 ticks counts as 1");
        assert!(rule.is_tilted([0.0, f32::INFINITY]));
        assert!(!rule.is_tilted([0.0, 0.0]));
    }

    #[test]
    fn the_limit_is_g_sin_45_degrees() {
        // At rest tilted by 44° and by 45°: 9.81 · sin θ.
        assert!(!FallRule::DEFAULT.is_tilted([6.815, 0.0]));
        assert!(FallRule::DEFAULT.is_tilted([0.0, -6.937]));
    }
}
