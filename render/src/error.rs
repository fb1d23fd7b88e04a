//! The one error type of this crate.

use std::fmt;
use std::path::PathBuf;

use gaitlab_sim::SimError;

/// What can go wrong when a replay is made: the trace or the robot could not
/// be read, the options make no picture, or a file could not be written.
#[derive(Debug)]
#[non_exhaustive]
pub enum RenderError {
    /// The trace or the robot description was refused (the message names
    /// the file and what is missing).
    Input(SimError),
    /// The trace has no ticks: there is nothing to draw.
    EmptyTrace,
    /// The options make no picture (a zero size, no frames per second).
    Options {
        /// What is wrong.
        message: String,
    },
    /// An image could not be encoded.
    Encode {
        /// The format (GIF or PNG).
        format: &'static str,
        /// The encoder's message.
        message: String,
    },
    /// A file could not be written.
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::Input(e) => write!(f, "{e}"),
            RenderError::EmptyTrace => write!(f, "the trace has no ticks: nothing to draw"),
            RenderError::Options { message } => write!(f, "render options: {message}"),
            RenderError::Encode { format, message } => {
                write!(f, "cannot encode the {format} image: {message}")
            }
            RenderError::Io { path, source } => {
                write!(f, "cannot write {}: {source}", path.display())
            }
        }
    }
}

impl std::error::Error for RenderError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RenderError::Input(e) => Some(e),
            RenderError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<SimError> for RenderError {
    fn from(e: SimError) -> Self {
        RenderError::Input(e)
    }
}
