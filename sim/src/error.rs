//! The one error type of this crate.

use std::fmt;
use std::path::PathBuf;

/// What can go wrong when loading the robot, its servo profile, a reality
/// profile or a trace, or when a trial cannot be set up. Each names the file and what
/// was expected.
#[derive(Debug)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The URDF file is malformed or does not match the joint map.
    Urdf {
        /// The file.
        path: PathBuf,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A servo or reality profile is malformed.
    Profile {
        /// The file.
        path: PathBuf,
        /// What is wrong (with the line, for TOML syntax errors).
        message: String,
    },
    /// No reality profile has this name.
    UnknownProfile {
        /// The name asked for.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// A trace file is malformed, lacks columns, or is of another robot.
    Trace {
        /// The file.
        path: PathBuf,
        /// What is wrong (the missing or unknown columns, or the bad line).
        message: String,
    },
    /// The trial settings are inconsistent.
    Settings {
        /// What is wrong.
        message: String,
    },
    /// A parameter set was refused by the controller's schema.
    Params(fuzzy_nostd::Error),
    /// The robot of a lockstep trial did not answer as the protocol says.
    #[cfg(feature = "hil")]
    Robot {
        /// What the host was doing.
        action: String,
        /// The protocol's error.
        source: onboard_protocol::Error,
    },
    /// A lockstep trial left lockstep (another clock, another tick, an
    /// early end, or a tick its observer refused).
    #[cfg(feature = "hil")]
    Lockstep {
        /// What happened.
        message: String,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Io { path, source } => write!(f, "cannot read {}: {source}", path.display()),
            SimError::Urdf { path, message } => {
                write!(f, "robot description {}: {message}", path.display())
            }
            SimError::Profile { path, message } => {
                write!(f, "profile {}: {message}", path.display())
            }
            SimError::UnknownProfile { name, known } => write!(
                f,
                "no reality profile called `{name}`: use one of {known}, or the path of a .toml profile"
            ),
            SimError::Trace { path, message } => write!(f, "trace {}: {message}", path.display()),
            SimError::Settings { message } => write!(f, "trial settings: {message}"),
            SimError::Params(e) => write!(f, "parameter set refused: {e}"),
            #[cfg(feature = "hil")]
            SimError::Robot { action, source } => write!(f, "{action}: {source}"),
            #[cfg(feature = "hil")]
            SimError::Lockstep { message } => write!(f, "lockstep trial: {message}"),
        }
    }
}

impl std::error::Error for SimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SimError::Io { source, .. } => Some(source),
            SimError::Params(e) => Some(e),
            #[cfg(feature = "hil")]
            SimError::Robot { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<fuzzy_nostd::Error> for SimError {
    fn from(e: fuzzy_nostd::Error) -> Self {
        SimError::Params(e)
    }
}
