//! Parameter schemas: every tunable of a controller, with its name, unit,
//! bounds, default and mutation step, and the map to and from the
//! normalised cube `[0, 1]^n` in which the learner measures distances.
//!
//! A schema is the contract between the host and the robot: both sides
//! validate every parameter set against it, and its [`Schema::hash`] is
//! exchanged in the protocol handshake so that a host refuses a robot built
//! with another schema. Out-of-bounds values are refused, never clamped.

use crate::{Error, math};

/// One tunable parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Identifier, as written in parameter files (`snake_case`).
    pub name: &'static str,
    /// Physical unit (`rad`, `Hz`, `1/s`).
    pub unit: &'static str,
    /// Smallest allowed value.
    pub min: f32,
    /// Largest allowed value.
    pub max: f32,
    /// The value of the hand-made starting gait.
    pub default: f32,
    /// Typical size of a mutation step.
    pub step: f32,
    /// What the parameter does, in one sentence.
    pub doc: &'static str,
}

impl ParamSpec {
    /// Checks that `value` is finite and inside the bounds.
    pub fn check(&self, value: f32) -> Result<(), Error> {
        if !value.is_finite() {
            Err(Error::ParameterNotFinite { name: self.name })
        } else if value < self.min || value > self.max {
            Err(Error::ParameterOutOfBounds {
                name: self.name,
                value,
                min: self.min,
                max: self.max,
            })
        } else {
            Ok(())
        }
    }

    /// `value` mapped to `[0, 1]` (checked first).
    pub fn to_unit(&self, value: f32) -> Result<f32, Error> {
        self.check(value)?;
        Ok(math::clip(
            (value - self.min) / (self.max - self.min),
            0.0,
            1.0,
        ))
    }

    /// The value at `unit` in `[0, 1]`; rounding never leaves the bounds.
    pub fn from_unit(&self, unit: f32) -> Result<f32, Error> {
        if !(0.0..=1.0).contains(&unit) {
            return Err(Error::UnitValueOutOfRange {
                name: self.name,
                value: unit,
            });
        }
        let value = self.min + unit * (self.max - self.min);
        Ok(math::clip(value, self.min, self.max))
    }
}

/// The parameters of one behaviour's controller, in a fixed order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schema {
    /// The behaviour (`walk`, `kick`).
    pub behaviour: &'static str,
    /// The parameters, in the order of a parameter vector.
    pub params: &'static [ParamSpec],
}

impl Schema {
    /// Number of parameters.
    pub const fn len(&self) -> usize {
        self.params.len()
    }

    /// Whether the schema has no parameter.
    pub const fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// The index and spec of the parameter called `name`.
    pub fn find(&self, name: &str) -> Option<(usize, &'static ParamSpec)> {
        self.params
            .iter()
            .enumerate()
            .find(|(_, spec)| spec.name == name)
    }

    /// Checks a parameter vector: its length and every value, reporting the
    /// first offending parameter by name.
    pub fn validate(&self, values: &[f32]) -> Result<(), Error> {
        self.check_len(values.len())?;
        self.params
            .iter()
            .zip(values)
            .try_for_each(|(spec, &value)| spec.check(value))
    }

    /// Writes the default values into `out`.
    pub fn write_defaults(&self, out: &mut [f32]) -> Result<(), Error> {
        self.check_len(out.len())?;
        for (slot, spec) in out.iter_mut().zip(self.params) {
            *slot = spec.default;
        }
        Ok(())
    }

    /// Maps a parameter vector into the unit cube (validating it).
    pub fn to_unit(&self, values: &[f32], out: &mut [f32]) -> Result<(), Error> {
        self.check_len(values.len())?;
        self.check_len(out.len())?;
        for ((slot, spec), &value) in out.iter_mut().zip(self.params).zip(values) {
            *slot = spec.to_unit(value)?;
        }
        Ok(())
    }

    /// Maps a point of the unit cube back to a parameter vector.
    pub fn from_unit(&self, unit: &[f32], out: &mut [f32]) -> Result<(), Error> {
        self.check_len(unit.len())?;
        self.check_len(out.len())?;
        for ((slot, spec), &u) in out.iter_mut().zip(self.params).zip(unit) {
            *slot = spec.from_unit(u)?;
        }
        Ok(())
    }

    /// A 64-bit FNV-1a digest of everything in the schema that changes what
    /// a parameter vector means: the behaviour, and each parameter's name,
    /// unit, bounds, default and step. Docs do not count.
    pub const fn hash(&self) -> u64 {
        let mut h = Fnv1a::new();
        h = h.str(self.behaviour);
        let mut i = 0;
        while i < self.params.len() {
            let p = &self.params[i];
            h = h.str(p.name).str(p.unit);
            h = h.f32(p.min).f32(p.max).f32(p.default).f32(p.step);
            i += 1;
        }
        h.finish()
    }

    fn check_len(&self, found: usize) -> Result<(), Error> {
        if found == self.params.len() {
            Ok(())
        } else {
            Err(Error::WrongParameterCount {
                expected: self.params.len(),
                found,
            })
        }
    }
}

/// 64-bit FNV-1a, usable in `const` contexts.
#[derive(Clone, Copy)]
struct Fnv1a(u64);

impl Fnv1a {
    const fn new() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }

    const fn bytes(mut self, bytes: &[u8]) -> Self {
        let mut i = 0;
        while i < bytes.len() {
            self.0 ^= bytes[i] as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
            i += 1;
        }
        self
    }

    /// A string, length-prefixed so that `("ab", "c")` and `("a", "bc")` differ.
    const fn str(self, s: &str) -> Self {
        self.bytes(&(s.len() as u32).to_le_bytes())
            .bytes(s.as_bytes())
    }

    const fn f32(self, x: f32) -> Self {
        self.bytes(&x.to_bits().to_le_bytes())
    }

    const fn finish(self) -> u64 {
        self.0
    }
}

/// Defines a controller's parameter struct and its [`Schema`] from one list,
/// so that field order, names and bounds are written once.
macro_rules! parameter_set {
    (
        $(#[$meta:meta])*
        pub struct $name:ident for $behaviour:literal {
            $(
                #[doc = $doc:literal]
                $field:ident: $unit:literal in [$min:expr, $max:expr], default $default:expr, step $step:expr;
            )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            $(
                #[doc = concat!($doc, ", in ", $unit, ".")]
                pub $field: f32,
            )+
        }

        impl $name {
            /// The parameter schema: names, units, bounds, defaults and steps.
            pub const SCHEMA: $crate::schema::Schema = $crate::schema::Schema {
                behaviour: $behaviour,
                params: &[$(
                    $crate::schema::ParamSpec {
                        name: stringify!($field),
                        unit: $unit,
                        min: $min,
                        max: $max,
                        default: $default,
                        step: $step,
                        doc: $doc.trim_ascii_start(),
                    },
                )+],
            };

            /// Number of parameters.
            pub const LEN: usize = Self::SCHEMA.len();

            /// The hand-made starting point: stable, but not very effective.
            pub const DEFAULT: Self = Self { $($field: $default,)+ };

            /// The values in schema order.
            pub const fn to_array(&self) -> [f32; Self::LEN] {
                [$(self.$field,)+]
            }

            /// A parameter set from values in schema order, validated.
            pub fn from_slice(values: &[f32]) -> Result<Self, $crate::Error> {
                Self::SCHEMA.validate(values)?;
                let mut values = values.iter().copied();
                Ok(Self { $($field: values.next().unwrap_or(f32::NAN),)+ })
            }

            /// Checks every value against the schema.
            pub fn validate(&self) -> Result<(), $crate::Error> {
                Self::SCHEMA.validate(&self.to_array())
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::DEFAULT
            }
        }
    };
}

pub(crate) use parameter_set;
