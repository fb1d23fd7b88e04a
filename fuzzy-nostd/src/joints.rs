//! The fixed map of the robot's 22 servo joints (Robovie-M: six per leg,
//! four per arm, two in the trunk), their limits, and the joint targets a
//! controller outputs.
//!
//! The names are the joint names of `robots/robovie-m.urdf`. Angles are in
//! radians, 0 is the upright standing pose with arms hanging, and the sign
//! conventions are the same on both sides of the body:
//!
//! | joint          | positive direction                         |
//! |----------------|--------------------------------------------|
//! | `waist_roll`   | the upper body leans to the robot's left   |
//! | `waist_pitch`  | the upper body bends forward               |
//! | `*_hip_yaw`    | the toes turn to the robot's left          |
//! | `*_hip_roll`   | the leg swings out to the robot's left     |
//! | `*_hip_pitch`  | the leg swings forward                     |
//! | `*_knee_pitch` | the knee bends (the shin swings back)      |
//! | `*_ankle_pitch`| the toes rise                              |
//! | `*_ankle_roll` | the sole tilts its left edge up            |
//! | `*_shoulder_pitch` | the arm swings forward                 |
//! | `*_shoulder_roll`  | the arm swings out to the robot's left |
//! | `*_shoulder_yaw`   | the upper arm turns to the robot's left |
//! | `*_elbow_pitch`    | the elbow bends (the forearm rises)    |
//!
//! A hobby servo turns about +-90 degrees; joints whose travel the body
//! itself blocks earlier (hip and ankle roll, the waist) have narrower limits.

use core::f32::consts::FRAC_PI_2;

/// Number of servo joints.
pub const JOINT_COUNT: usize = 22;

/// One servo joint of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
#[allow(missing_docs)] // the names say it; see the module table for directions
pub enum Joint {
    WaistRoll,
    WaistPitch,
    LeftHipYaw,
    LeftHipRoll,
    LeftHipPitch,
    LeftKneePitch,
    LeftAnklePitch,
    LeftAnkleRoll,
    RightHipYaw,
    RightHipRoll,
    RightHipPitch,
    RightKneePitch,
    RightAnklePitch,
    RightAnkleRoll,
    LeftShoulderPitch,
    LeftShoulderRoll,
    LeftShoulderYaw,
    LeftElbowPitch,
    RightShoulderPitch,
    RightShoulderRoll,
    RightShoulderYaw,
    RightElbowPitch,
}

/// Lower and upper limit of a joint, in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Smallest allowed angle.
    pub lower: f32,
    /// Largest allowed angle.
    pub upper: f32,
}

impl Limits {
    const fn new(lower: f32, upper: f32) -> Self {
        Limits { lower, upper }
    }

    /// Whether `angle` is inside the limits (NaN is not).
    pub fn contains(&self, angle: f32) -> bool {
        self.lower <= angle && angle <= self.upper
    }

    /// `angle` clipped into the limits; NaN gives `fallback` clipped, and a
    /// NaN fallback gives the middle of the range.
    pub fn clamp(&self, angle: f32, fallback: f32) -> f32 {
        let angle = if angle.is_nan() { fallback } else { angle };
        if angle.is_nan() {
            0.5 * self.lower + 0.5 * self.upper
        } else {
            crate::math::clip(angle, self.lower, self.upper)
        }
    }
}

const SERVO: Limits = Limits::new(-FRAC_PI_2, FRAC_PI_2);
const WAIST_ROLL: Limits = Limits::new(-0.6, 0.6);
const WAIST_PITCH: Limits = Limits::new(-0.3, 1.0);
const HIP_YAW: Limits = Limits::new(-0.6, 0.6);
const HIP_ROLL: Limits = Limits::new(-0.5, 0.5);
const KNEE: Limits = Limits::new(-0.05, FRAC_PI_2);
const ANKLE_ROLL: Limits = Limits::new(-0.5, 0.5);
const ELBOW: Limits = Limits::new(-0.05, FRAC_PI_2);

impl Joint {
    /// Every joint, in index order.
    pub const ALL: [Joint; JOINT_COUNT] = [
        Joint::WaistRoll,
        Joint::WaistPitch,
        Joint::LeftHipYaw,
        Joint::LeftHipRoll,
        Joint::LeftHipPitch,
        Joint::LeftKneePitch,
        Joint::LeftAnklePitch,
        Joint::LeftAnkleRoll,
        Joint::RightHipYaw,
        Joint::RightHipRoll,
        Joint::RightHipPitch,
        Joint::RightKneePitch,
        Joint::RightAnklePitch,
        Joint::RightAnkleRoll,
        Joint::LeftShoulderPitch,
        Joint::LeftShoulderRoll,
        Joint::LeftShoulderYaw,
        Joint::LeftElbowPitch,
        Joint::RightShoulderPitch,
        Joint::RightShoulderRoll,
        Joint::RightShoulderYaw,
        Joint::RightElbowPitch,
    ];

    /// The joint's index in [`Joint::ALL`] and in [`JointTargets`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The joint with this index, if there is one.
    pub const fn from_index(index: usize) -> Option<Joint> {
        if index < JOINT_COUNT {
            Some(Joint::ALL[index])
        } else {
            None
        }
    }

    /// The joint's name in the URDF.
    pub const fn name(self) -> &'static str {
        match self {
            Joint::WaistRoll => "waist_roll",
            Joint::WaistPitch => "waist_pitch",
            Joint::LeftHipYaw => "left_hip_yaw",
            Joint::LeftHipRoll => "left_hip_roll",
            Joint::LeftHipPitch => "left_hip_pitch",
            Joint::LeftKneePitch => "left_knee_pitch",
            Joint::LeftAnklePitch => "left_ankle_pitch",
            Joint::LeftAnkleRoll => "left_ankle_roll",
            Joint::RightHipYaw => "right_hip_yaw",
            Joint::RightHipRoll => "right_hip_roll",
            Joint::RightHipPitch => "right_hip_pitch",
            Joint::RightKneePitch => "right_knee_pitch",
            Joint::RightAnklePitch => "right_ankle_pitch",
            Joint::RightAnkleRoll => "right_ankle_roll",
            Joint::LeftShoulderPitch => "left_shoulder_pitch",
            Joint::LeftShoulderRoll => "left_shoulder_roll",
            Joint::LeftShoulderYaw => "left_shoulder_yaw",
            Joint::LeftElbowPitch => "left_elbow_pitch",
            Joint::RightShoulderPitch => "right_shoulder_pitch",
            Joint::RightShoulderRoll => "right_shoulder_roll",
            Joint::RightShoulderYaw => "right_shoulder_yaw",
            Joint::RightElbowPitch => "right_elbow_pitch",
        }
    }

    /// The joint with this URDF name, if there is one.
    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.into_iter().find(|joint| joint.name() == name)
    }

    /// The joint's limits.
    pub const fn limits(self) -> Limits {
        match self {
            Joint::WaistRoll => WAIST_ROLL,
            Joint::WaistPitch => WAIST_PITCH,
            Joint::LeftHipYaw | Joint::RightHipYaw => HIP_YAW,
            Joint::LeftHipRoll | Joint::RightHipRoll => HIP_ROLL,
            Joint::LeftKneePitch | Joint::RightKneePitch => KNEE,
            Joint::LeftAnkleRoll | Joint::RightAnkleRoll => ANKLE_ROLL,
            Joint::LeftElbowPitch | Joint::RightElbowPitch => ELBOW,
            Joint::LeftHipPitch
            | Joint::RightHipPitch
            | Joint::LeftAnklePitch
            | Joint::RightAnklePitch
            | Joint::LeftShoulderPitch
            | Joint::LeftShoulderRoll
            | Joint::LeftShoulderYaw
            | Joint::RightShoulderPitch
            | Joint::RightShoulderRoll
            | Joint::RightShoulderYaw => SERVO,
        }
    }
}

/// A set of joints, for example the joints a controller drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct JointSet(u32);

impl JointSet {
    /// No joint.
    pub const EMPTY: JointSet = JointSet(0);

    /// The set of the given joints.
    pub const fn of(joints: &[Joint]) -> JointSet {
        let mut bits = 0u32;
        let mut i = 0;
        while i < joints.len() {
            bits |= 1 << joints[i] as u32;
            i += 1;
        }
        JointSet(bits)
    }

    /// Whether `joint` is in the set.
    pub const fn contains(self, joint: Joint) -> bool {
        self.0 & (1 << joint as u32) != 0
    }

    /// Number of joints in the set.
    pub const fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The joints in the set, in index order.
    pub fn iter(self) -> impl Iterator<Item = Joint> {
        Joint::ALL
            .into_iter()
            .filter(move |&joint| self.contains(joint))
    }
}

/// One target angle per joint, in radians, always inside the joint's limits:
/// the only way to set a target clips it, and NaN keeps the previous target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointTargets([f32; JOINT_COUNT]);

impl JointTargets {
    /// Every joint at 0 (the upright standing pose), which every limit contains.
    pub const STANDING: JointTargets = JointTargets([0.0; JOINT_COUNT]);

    /// The target of `joint`.
    pub const fn get(&self, joint: Joint) -> f32 {
        self.0[joint.index()]
    }

    /// Sets the target of `joint`, clipped into its limits; a NaN target
    /// leaves the previous one in place.
    pub fn set(&mut self, joint: Joint, angle: f32) {
        let slot = &mut self.0[joint.index()];
        *slot = joint.limits().clamp(angle, *slot);
    }

    /// The targets in joint index order.
    pub const fn as_array(&self) -> &[f32; JOINT_COUNT] {
        &self.0
    }

    /// Targets from angles in joint index order, each clipped into its
    /// joint's limits (NaN becomes the standing pose).
    pub fn from_array(angles: [f32; JOINT_COUNT]) -> Self {
        let mut targets = JointTargets::STANDING;
        for (joint, angle) in Joint::ALL.into_iter().zip(angles) {
            targets.set(joint, angle);
        }
        targets
    }
}

impl Default for JointTargets {
    fn default() -> Self {
        JointTargets::STANDING
    }
}
