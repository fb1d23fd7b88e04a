//! The one error type of this crate.

use core::fmt;

/// Everything that can go wrong when building an engine or a controller, or
/// when a parameter set is checked against its schema.
///
/// Nothing in this crate panics on bad input: each of these comes back
/// instead. Each variant carries what a person needs to fix the input.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// A fixed-capacity container is full (`what` names it, `capacity` is its size).
    CapacityExceeded {
        /// Which container.
        what: &'static str,
        /// Its capacity.
        capacity: usize,
    },
    /// A rule refers to an input, output or term that does not exist.
    UnknownReference {
        /// What kind of thing (`"input"`, `"output"`, `"input term"`, `"output term"`).
        what: &'static str,
        /// The index used.
        index: usize,
        /// How many exist.
        available: usize,
    },
    /// A rule's antecedent is not a well-formed expression.
    MalformedAntecedent,
    /// An output uses a defuzzifier that needs an aggregation operator and has none.
    MissingAggregation {
        /// The output's index.
        output: usize,
    },
    /// A rule uses an operator its rule block does not have (FLL's `none`):
    /// `AND` without conjunction, `OR` without disjunction, or a conclusion
    /// on an output with an integral defuzzifier without implication.
    MissingOperator {
        /// Which operator (`"conjunction"`, `"disjunction"`, `"implication"`).
        operator: &'static str,
    },
    /// A rule concludes nothing.
    MissingConclusion,
    /// `evaluate` was given a slice of the wrong length.
    WrongLength {
        /// Which slice (`"inputs"` or `"outputs"`).
        what: &'static str,
        /// The length the engine has.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A parameter set has the wrong number of values.
    WrongParameterCount {
        /// The schema's parameter count.
        expected: usize,
        /// The number of values given.
        found: usize,
    },
    /// A parameter is NaN or infinite.
    ParameterNotFinite {
        /// The parameter's name in the schema.
        name: &'static str,
    },
    /// A parameter lies outside the bounds of its schema.
    ParameterOutOfBounds {
        /// The parameter's name in the schema.
        name: &'static str,
        /// The value given.
        value: f32,
        /// The smallest allowed value.
        min: f32,
        /// The largest allowed value.
        max: f32,
    },
    /// A point of the normalised parameter cube lies outside `[0, 1]`.
    UnitValueOutOfRange {
        /// The parameter's name in the schema.
        name: &'static str,
        /// The value given.
        value: f32,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::CapacityExceeded { what, capacity } => {
                write!(f, "too many {what}: the capacity is {capacity}")
            }
            Error::UnknownReference {
                what,
                index,
                available,
            } => write!(
                f,
                "unknown {what} {index}: there are {available} (indices 0 to {available} - 1)"
            ),
            Error::MalformedAntecedent => {
                write!(
                    f,
                    "malformed rule antecedent: not one well-formed expression"
                )
            }
            Error::MissingAggregation { output } => write!(
                f,
                "output {output} has an integral defuzzifier but no aggregation operator"
            ),
            Error::MissingOperator { operator } => write!(
                f,
                "a rule needs a {operator} operator and its rule block has none"
            ),
            Error::MissingConclusion => write!(f, "a rule concludes nothing"),
            Error::WrongLength {
                what,
                expected,
                found,
            } => write!(f, "{what}: expected {expected} values, found {found}"),
            Error::WrongParameterCount { expected, found } => write!(
                f,
                "wrong number of parameters: the schema has {expected}, found {found}"
            ),
            Error::ParameterNotFinite { name } => {
                write!(f, "parameter `{name}` is not a finite number")
            }
            Error::ParameterOutOfBounds {
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "parameter `{name}` = {value} is out of bounds: allowed range is [{min}, {max}]"
            ),
            Error::UnitValueOutOfRange { name, value } => write!(
                f,
                "normalised parameter `{name}` = {value} is outside [0, 1]"
            ),
        }
    }
}

impl core::error::Error for Error {}
