//! The one error type of this crate.

use std::fmt;
use std::io;
use std::path::PathBuf;

use fuzzy_nostd::Behaviour;

/// Everything that can go wrong on the host side.
///
/// Every variant about a parameter file names the file (`file`, as given to
/// [`ParamFile::parse`](crate::param_file::ParamFile::parse)), and where it
/// can, the 1-based line and the parameter, and says what would have been
/// allowed.
#[derive(Debug)]
#[non_exhaustive]
pub enum HostError {
    /// Reading or writing a file failed.
    Io {
        /// What was being done, e.g. `"read parameter file"`.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
    /// A parameter file is not valid TOML.
    TomlSyntax {
        /// The file.
        file: String,
        /// The 1-based line of the error, when toml reports where it is.
        line: Option<usize>,
        /// The 1-based column (in characters), when toml reports where it is.
        column: Option<usize>,
        /// toml's own description of the error.
        message: String,
    },
    /// A parameter file has no `behaviour` key.
    MissingBehaviour {
        /// The file.
        file: String,
    },
    /// A parameter file's `behaviour` is not the name of a behaviour.
    UnknownBehaviour {
        /// The file.
        file: String,
        /// The 1-based line of the value.
        line: usize,
        /// What was found, e.g. `"run"` or `an integer`.
        found: String,
    },
    /// A parameter file is for another behaviour than the one needed.
    WrongBehaviour {
        /// The file.
        file: String,
        /// The 1-based line of the `behaviour` value.
        line: usize,
        /// The behaviour that was needed.
        expected: Behaviour,
        /// The behaviour the file is for.
        found: Behaviour,
    },
    /// A parameter file has a key that is not a parameter of its behaviour.
    UnknownParameter {
        /// The file.
        file: String,
        /// The 1-based line of the key.
        line: usize,
        /// The behaviour whose schema was used.
        behaviour: Behaviour,
        /// The key as written.
        name: String,
        /// The nearest valid name, when one is close.
        suggestion: Option<&'static str>,
    },
    /// A parameter file lacks a parameter of its behaviour.
    MissingParameter {
        /// The file.
        file: String,
        /// The behaviour whose schema was used.
        behaviour: Behaviour,
        /// The parameter.
        name: &'static str,
        /// Its smallest allowed value.
        min: f32,
        /// Its largest allowed value.
        max: f32,
    },
    /// A parameter's value is not a number (integers count as numbers).
    NotANumber {
        /// The file.
        file: String,
        /// The 1-based line of the value.
        line: usize,
        /// The parameter.
        name: &'static str,
        /// The TOML type found, with an article (`a string`, `a table`).
        found: &'static str,
        /// The parameter's smallest allowed value.
        min: f32,
        /// The parameter's largest allowed value.
        max: f32,
    },
    /// A parameter's value is NaN or infinite.
    NotFinite {
        /// The file.
        file: String,
        /// The 1-based line of the value.
        line: usize,
        /// The parameter.
        name: &'static str,
        /// The value as written (`nan`, `-inf`).
        found: String,
        /// The parameter's smallest allowed value.
        min: f32,
        /// The parameter's largest allowed value.
        max: f32,
    },
    /// A parameter's value lies outside its bounds (it is refused, never clamped).
    OutOfBounds {
        /// The file.
        file: String,
        /// The 1-based line of the value.
        line: usize,
        /// The parameter.
        name: &'static str,
        /// The value as written in the file (`0.36`, `1e300`, `0x10`).
        found: String,
        /// The value as read from the file.
        value: f64,
        /// The parameter's smallest allowed value.
        min: f32,
        /// The parameter's largest allowed value.
        max: f32,
    },
    /// A search space's dimension is unusable (bounds, default or step).
    InvalidSpace {
        /// What is wrong, naming the dimension.
        message: String,
    },
    /// A learner's or experiment's configuration value is impossible.
    InvalidConfig {
        /// The key, as in configuration files (`h`, `sigma`, `real_count`).
        key: &'static str,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// The simulation refused a trial.
    Simulation {
        /// The simulation's error.
        source: gaitlab_sim::SimError,
    },
    /// An evaluator misbehaved (e.g. returned the wrong number of results).
    Evaluator {
        /// The evaluator's label.
        evaluator: String,
        /// What went wrong.
        message: String,
    },
    /// A run journal cannot be used: a line is not a journal entry, or a
    /// recorded trial does not match the one the resumed run asks for.
    Journal {
        /// The journal file.
        path: PathBuf,
        /// The 1-based line, when one line is at fault.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// Drawing or writing a plot failed.
    Plot {
        /// The image file.
        path: PathBuf,
        /// The plotting library's description.
        message: String,
    },
    /// A run configuration file is unusable: not TOML, an unknown key, a
    /// wrong type or an impossible value.
    ConfigFile {
        /// The file.
        file: String,
        /// The 1-based line, when known.
        line: Option<usize>,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A run folder does not belong to the run asked for: another
    /// behaviour, parameter schema or configuration value.
    RunMismatch {
        /// The configuration key that differs (`behaviour`, `schema`, `sigma`).
        key: &'static str,
        /// Its value in the run folder.
        recorded: String,
        /// The value asked for.
        requested: String,
        /// What to do.
        hint: String,
    },
    /// A run folder cannot be used as asked (not empty, not a run, a file
    /// that would be overwritten).
    RunFolder {
        /// The folder.
        dir: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A parameter vector does not fit its behaviour's schema.
    InvalidParameters {
        /// The behaviour whose schema was used.
        behaviour: Behaviour,
        /// What the schema check reported.
        source: fuzzy_nostd::Error,
    },
}

impl fmt::Display for HostError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HostError::Io { action, path, .. } => {
                write!(f, "cannot {action} `{}`", path.display())
            }
            HostError::TomlSyntax {
                file,
                line,
                column,
                message,
            } => {
                match (line, column) {
                    (Some(line), Some(column)) => write!(f, "{file}:{line}:{column}: ")?,
                    (Some(line), None) => write!(f, "{file}:{line}: ")?,
                    _ => write!(f, "{file}: ")?,
                }
                write!(f, "invalid TOML: {message}")
            }
            HostError::MissingBehaviour { file } => write!(
                f,
                "{file}: missing `behaviour`: a parameter file starts with \
                 `behaviour = \"NAME\"`, NAME one of {}",
                behaviour_names()
            ),
            HostError::UnknownBehaviour { file, line, found } => write!(
                f,
                "{file}:{line}: unknown behaviour {found}: expected one of {}",
                behaviour_names()
            ),
            HostError::WrongBehaviour {
                file,
                line,
                expected,
                found,
            } => write!(
                f,
                "{file}:{line}: this is a {} parameter file, but {} parameters are needed here",
                found.name(),
                expected.name()
            ),
            HostError::UnknownParameter {
                file,
                line,
                behaviour,
                name,
                suggestion,
            } => {
                write!(
                    f,
                    "{file}:{line}: unknown {} parameter `{name}`",
                    behaviour.name()
                )?;
                match suggestion {
                    Some(nearest) => write!(f, "; did you mean `{nearest}`?"),
                    None => write!(
                        f,
                        "; the {} parameters are: {}",
                        behaviour.name(),
                        parameter_names(*behaviour)
                    ),
                }
            }
            HostError::MissingParameter {
                file,
                behaviour,
                name,
                min,
                max,
            } => write!(
                f,
                "{file}: missing {} parameter `{name}` (allowed range [{min}, {max}])",
                behaviour.name()
            ),
            HostError::NotANumber {
                file,
                line,
                name,
                found,
                min,
                max,
            } => write!(
                f,
                "{file}:{line}: parameter `{name}` must be a number in [{min}, {max}], \
                 found {found}"
            ),
            HostError::NotFinite {
                file,
                line,
                name,
                found,
                min,
                max,
            } => write!(
                f,
                "{file}:{line}: parameter `{name}` = {found} is not a finite number: \
                 allowed range is [{min}, {max}]"
            ),
            HostError::OutOfBounds {
                file,
                line,
                name,
                found,
                min,
                max,
                ..
            } => write!(
                f,
                "{file}:{line}: parameter `{name}` = {found} is out of bounds: \
                 allowed range is [{min}, {max}] (values are refused, never clamped)"
            ),
            HostError::InvalidSpace { message } => write!(f, "invalid search space: {message}"),
            HostError::InvalidConfig { key, message } => write!(f, "invalid `{key}`: {message}"),
            HostError::Simulation { .. } => write!(f, "the simulation refused a trial"),
            HostError::Evaluator { evaluator, message } => {
                write!(f, "evaluator `{evaluator}`: {message}")
            }
            HostError::Journal {
                path,
                line,
                message,
            } => match line {
                Some(line) => write!(f, "{}:{line}: {message}", path.display()),
                None => write!(f, "{}: {message}", path.display()),
            },
            HostError::Plot { path, message } => {
                write!(f, "cannot draw the plot `{}`: {message}", path.display())
            }
            HostError::ConfigFile {
                file,
                line,
                message,
            } => match line {
                Some(line) => write!(f, "{file}:{line}: {message}"),
                None => write!(f, "{file}: {message}"),
            },
            HostError::RunMismatch {
                key,
                recorded,
                requested,
                hint,
            } => write!(
                f,
                "the run folder was made with `{key}` = {recorded}, not {requested}: {hint}"
            ),
            HostError::RunFolder { dir, message } => {
                write!(f, "the run folder `{}` {message}", dir.display())
            }
            HostError::InvalidParameters { behaviour, .. } => {
                write!(f, "invalid {} parameter set", behaviour.name())
            }
        }
    }
}

impl std::error::Error for HostError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            HostError::Io { source, .. } => Some(source),
            HostError::InvalidParameters { source, .. } => Some(source),
            HostError::Simulation { source } => Some(source),
            _ => None,
        }
    }
}

/// `walk, kick`.
fn behaviour_names() -> String {
    Behaviour::ALL.map(Behaviour::name).join(", ")
}

/// The behaviour's parameter names in schema order, comma-separated.
fn parameter_names(behaviour: Behaviour) -> String {
    let names: Vec<&str> = behaviour.schema().params.iter().map(|p| p.name).collect();
    names.join(", ")
}
