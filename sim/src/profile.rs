//! The files that parameterise a trial's world: the servo profile beside the
//! URDF, and the reality profiles that stand in for the real robot.
//!
//! A reality profile is the nominal world with the things a simulator
//! typically gets wrong changed (friction, servo strength, lag and backlash,
//! mass distribution, sensor noise), run on the full 22-joint robot, plus
//! trial-to-trial noise drawn from the trial's seed. The learner treats it
//! exactly as it treats a real robot.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fuzzy_nostd::Joint;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::servo::{ServoOverride, ServoSpec};

/// The servo constants of every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoProfile {
    specs: [ServoSpec; fuzzy_nostd::JOINT_COUNT],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoFile {
    servo: ServoSpec,
    #[serde(default)]
    joints: BTreeMap<String, ServoOverride>,
}

impl ServoProfile {
    /// Parses a servo profile; `source` names it in error messages.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self, SimError> {
        let file: ServoFile = parse_toml(text, source)?;
        let invalid = |message: String| SimError::Profile {
            path: source.to_owned(),
            message,
        };
        file.servo
            .check()
            .map_err(|m| invalid(format!("[servo]: {m}")))?;
        let mut specs = [file.servo; fuzzy_nostd::JOINT_COUNT];
        for (name, over) in &file.joints {
            let joint = Joint::from_name(name).ok_or_else(|| {
                invalid(format!(
                    "[joints.{name}]: no such joint in the joint map; expected one of: {}",
                    Joint::ALL.map(Joint::name).join(", ")
                ))
            })?;
            let spec = file.servo.with(over);
            spec.check()
                .map_err(|m| invalid(format!("[joints.{name}]: {m}")))?;
            specs[joint.index()] = spec;
        }
        Ok(ServoProfile { specs })
    }

    /// The constants of `joint`'s servo.
    pub fn spec(&self, joint: Joint) -> ServoSpec {
        self.specs[joint.index()]
    }
}

/// Which joints a world simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelDetail {
    /// Only the joints the controller drives; the others are frozen and
    /// their links merged (the fast learning model).
    Driven,
    /// All 22 joints, each held by its servo (the stand-in for reality).
    Full,
}

/// Everything about a trial's world that is not the robot description: the
/// nominal simulation, or a reality profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// The profile's name (`nominal` for the learning simulation).
    #[serde(default)]
    pub name: String,
    /// What real-world gap the profile imitates.
    #[serde(default)]
    pub description: String,
    /// Which joints are simulated.
    pub model: ModelDetail,
    /// Friction, contact and mass changes.
    #[serde(default)]
    pub body: BodyChanges,
    /// Servo changes.
    #[serde(default)]
    pub servo: ServoChanges,
    /// Sensor and tracker noise.
    #[serde(default)]
    pub sensor: SensorNoise,
    /// Changes drawn anew for every trial from its seed.
    #[serde(default)]
    pub trial_noise: TrialNoise,
}

/// Physical changes to the robot and its contact with the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyChanges {
    /// Friction coefficient of the soles on the floor.
    pub foot_friction: f32,
    /// Mass multipliers by link name.
    pub mass_scale: BTreeMap<String, f32>,
}

impl Default for BodyChanges {
    fn default() -> Self {
        BodyChanges {
            foot_friction: 0.9,
            mass_scale: BTreeMap::new(),
        }
    }
}

/// Changes to every servo of the servo profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ServoChanges {
    /// Multiplies stiffness and torque limit (a weak battery, worn motors).
    pub strength: f32,
    /// Added to the command latency, in s.
    pub extra_latency: f32,
    /// Added to the gear backlash, in rad.
    pub extra_backlash: f32,
    /// Added to the deadband, in rad.
    pub extra_deadband: f32,
}

impl Default for ServoChanges {
    fn default() -> Self {
        ServoChanges {
            strength: 1.0,
            extra_latency: 0.0,
            extra_backlash: 0.0,
            extra_deadband: 0.0,
        }
    }
}

/// Measurement noise.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorNoise {
    /// Standard deviation of each accelerometer reading, in m/s^2.
    pub accelerometer: f32,
    /// Standard deviation of the measured end position, in mm (a tape
    /// measure or an overhead camera).
    pub tracker_mm: f32,
}

/// Standard deviations of the per-trial changes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrialNoise {
    /// Added to the foot friction.
    pub foot_friction: f32,
    /// Added to the servo strength multiplier.
    pub strength: f32,
    /// Heading error of the robot's placement, in rad.
    pub start_yaw: f32,
    /// Position error of the robot's placement, in m.
    pub start_xy: f32,
    /// Added to the servos' command latency, in s (kept at least 0).
    pub extra_latency: f32,
    /// Added to the servos' gear backlash, in rad (kept at least 0).
    pub extra_backlash: f32,
    /// Added to the servos' deadband, in rad (kept at least 0).
    pub extra_deadband: f32,
    /// Added to a link's mass multiplier, by link name (kept at least 0.1).
    pub mass_scale: BTreeMap<String, f32>,
}

impl TrialNoise {
    /// Whether any of the physics changes a trial draws beyond the lab's
    /// own (friction, strength, placement) is on: the learning simulation
    /// randomised over a robot class, rather than one robot's trials.
    pub fn randomises_the_robot(&self) -> bool {
        self.extra_latency > 0.0
            || self.extra_backlash > 0.0
            || self.extra_deadband > 0.0
            || self.mass_scale.values().any(|&sd| sd > 0.0)
    }
}

/// The reality profiles that ship with gaitlab, by name.
pub const BUILT_IN_PROFILES: [(&str, &str); 3] = [
    (
        "worn-servos",
        include_str!("../../robots/reality/worn-servos.toml"),
    ),
    (
        "slippery-floor",
        include_str!("../../robots/reality/slippery-floor.toml"),
    ),
    (
        "heavy-battery",
        include_str!("../../robots/reality/heavy-battery.toml"),
    ),
];

/// The learning simulations that ship with gaitlab besides `nominal`, by
/// name.
pub const BUILT_IN_SIMULATIONS: [(&str, &str); 1] = [(
    "randomised",
    include_str!("../../robots/simulation/randomised.toml"),
)];

impl Environment {
    /// The learning simulation: the driven joints only, nothing changed, no noise.
    pub fn nominal() -> Self {
        Environment {
            name: "nominal".into(),
            description: "the learning simulation: the nominal model, no noise".into(),
            model: ModelDetail::Driven,
            body: BodyChanges::default(),
            servo: ServoChanges::default(),
            sensor: SensorNoise::default(),
            trial_noise: TrialNoise::default(),
        }
    }

    /// A built-in profile by name, or a profile file by path.
    pub fn named(name: &str) -> Result<Self, SimError> {
        if name == "nominal" {
            return Ok(Self::nominal());
        }
        if let Some((_, text)) = BUILT_IN_PROFILES.iter().find(|(n, _)| *n == name) {
            let source = PathBuf::from(format!("robots/reality/{name}.toml"));
            return Self::from_toml_str(text, &source);
        }
        if let Some((_, text)) = BUILT_IN_SIMULATIONS.iter().find(|(n, _)| *n == name) {
            let source = PathBuf::from(format!("robots/simulation/{name}.toml"));
            return Self::from_toml_str(text, &source);
        }
        let path = Path::new(name);
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
                path: path.to_owned(),
                source,
            })?;
            return Self::from_toml_str(&text, path);
        }
        Err(SimError::UnknownProfile {
            name: name.to_owned(),
            known: std::iter::once("nominal")
                .chain(BUILT_IN_SIMULATIONS.iter().map(|(n, _)| *n))
                .chain(BUILT_IN_PROFILES.iter().map(|(n, _)| *n))
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Parses a reality profile; `source` names it in error messages.
    pub fn from_toml_str(text: &str, source: &Path) -> Result<Self, SimError> {
        let mut environment: Environment = parse_toml(text, source).map_err(|e| match e {
            SimError::Profile { path, message } if message.contains("missing field `model`") => {
                SimError::Profile {
                    path,
                    message: format!(
                        "{message}\na profile names the body it simulates: model = \"full\" \
                         (all 22 joints, each held by its servo: a stand-in robot) or \
                         model = \"driven\" (the learning simulation's)"
                    ),
                }
            }
            other => other,
        })?;
        if environment.name.is_empty() {
            environment.name = source
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        let invalid = |message: String| SimError::Profile {
            path: source.to_owned(),
            message,
        };
        let e = &environment;
        let checks = [
            ("body.foot_friction", e.body.foot_friction, 0.0),
            ("servo.strength", e.servo.strength, f32::MIN_POSITIVE),
            ("servo.extra_latency", e.servo.extra_latency, 0.0),
            ("servo.extra_backlash", e.servo.extra_backlash, 0.0),
            ("servo.extra_deadband", e.servo.extra_deadband, 0.0),
            ("sensor.accelerometer", e.sensor.accelerometer, 0.0),
            ("sensor.tracker_mm", e.sensor.tracker_mm, 0.0),
            (
                "trial_noise.foot_friction",
                e.trial_noise.foot_friction,
                0.0,
            ),
            ("trial_noise.strength", e.trial_noise.strength, 0.0),
            ("trial_noise.start_yaw", e.trial_noise.start_yaw, 0.0),
            ("trial_noise.start_xy", e.trial_noise.start_xy, 0.0),
            (
                "trial_noise.extra_latency",
                e.trial_noise.extra_latency,
                0.0,
            ),
            (
                "trial_noise.extra_backlash",
                e.trial_noise.extra_backlash,
                0.0,
            ),
            (
                "trial_noise.extra_deadband",
                e.trial_noise.extra_deadband,
                0.0,
            ),
        ];
        for (field, value, minimum) in checks {
            if !(value.is_finite() && value >= minimum) {
                let expected = if minimum > 0.0 {
                    "a finite number above 0"
                } else {
                    "a finite number of at least 0"
                };
                return Err(invalid(format!("`{field}` = {value}: expected {expected}")));
            }
        }
        for (link, scale) in &e.body.mass_scale {
            if !(scale.is_finite() && *scale > 0.0) {
                return Err(invalid(format!(
                    "`body.mass_scale.{link}` = {scale}: expected a positive number"
                )));
            }
        }
        for (link, sd) in &e.trial_noise.mass_scale {
            if !(sd.is_finite() && *sd >= 0.0) {
                return Err(invalid(format!(
                    "`trial_noise.mass_scale.{link}` = {sd}: expected a finite number of at least 0"
                )));
            }
        }
        Ok(environment)
    }
}

impl Environment {
    /// The profile as a reality-profile file (what [`Environment::named`]
    /// reads back to an equal profile), after a `# ` comment made of
    /// `header`'s lines: how a fitted profile reaches the user.
    pub fn to_toml(&self, header: &str) -> String {
        let mut text: String = header.lines().map(|l| format!("# {l}\n")).collect();
        // Every field is a number, a string or a table of numbers, which
        // TOML always represents.
        text.push_str(&toml::to_string(self).expect("a profile is representable in TOML"));
        text
    }
}

fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, source: &Path) -> Result<T, SimError> {
    toml::from_str(text).map_err(|e| SimError::Profile {
        path: source.to_owned(),
        message: e.to_string(),
    })
}
