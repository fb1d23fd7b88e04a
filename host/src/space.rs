//! The search space: per parameter its bounds, its starting value and its
//! mutation step, and the map between parameter values and the normalised
//! cube `[0, 1]^n` in which the learner works and measures distances.

use fuzzy_nostd::Schema;

use crate::HostError;

/// One searched parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimension {
    /// The parameter's name.
    pub name: &'static str,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// The starting value (the hand-made gait's).
    pub default: f64,
    /// The standard deviation of a mutation, in the parameter's own unit.
    pub step: f64,
}

impl Dimension {
    /// The width `max - min`.
    pub fn width(&self) -> f64 {
        self.max - self.min
    }
}

/// The parameters a learner searches, in vector order.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSpace {
    dims: Vec<Dimension>,
}

impl SearchSpace {
    /// A space from its dimensions; refuses an empty list, a non-finite
    /// number, `min >= max`, a default outside the bounds or a step `<= 0`.
    pub fn new(dims: Vec<Dimension>) -> Result<Self, HostError> {
        if dims.is_empty() {
            return Err(HostError::InvalidSpace {
                message: "a search space needs at least one dimension".to_owned(),
            });
        }
        for d in &dims {
            let finite = [d.min, d.max, d.default, d.step]
                .iter()
                .all(|v| v.is_finite());
            let problem = if !finite {
                Some("has a non-finite bound, default or step")
            } else if d.min >= d.max {
                Some("needs min < max")
            } else if !(d.min..=d.max).contains(&d.default) {
                Some("has its default outside [min, max]")
            } else if d.step <= 0.0 {
                Some("needs a step > 0")
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(HostError::InvalidSpace {
                    message: format!(
                        "dimension `{}` {problem} (min {}, max {}, default {}, step {})",
                        d.name, d.min, d.max, d.default, d.step
                    ),
                });
            }
        }
        Ok(SearchSpace { dims })
    }

    /// The space of a controller's parameter schema (its bounds, defaults
    /// and steps).
    pub fn from_schema(schema: &Schema) -> Self {
        let dims = schema
            .params
            .iter()
            .map(|p| Dimension {
                name: p.name,
                min: f64::from(p.min),
                max: f64::from(p.max),
                default: f64::from(p.default),
                step: f64::from(p.step),
            })
            .collect();
        // A schema is validated by fuzzy-nostd's own tests (min < max,
        // default inside, step > 0), so this cannot fail for a real schema.
        SearchSpace { dims }
    }

    /// A one-dimensional interval `[min, max]` named `x`.
    pub fn interval(min: f64, max: f64, default: f64, step: f64) -> Result<Self, HostError> {
        SearchSpace::new(vec![Dimension {
            name: "x",
            min,
            max,
            default,
            step,
        }])
    }

    /// The dimensions.
    pub fn dims(&self) -> &[Dimension] {
        &self.dims
    }

    /// Number of dimensions.
    pub fn len(&self) -> usize {
        self.dims.len()
    }

    /// Always false: a space has at least one dimension.
    pub fn is_empty(&self) -> bool {
        self.dims.is_empty()
    }

    /// The defaults, in the unit cube.
    pub fn default_unit(&self) -> Vec<f64> {
        self.dims
            .iter()
            .map(|d| (d.default - d.min) / d.width())
            .collect()
    }

    /// The mutation steps, in the unit cube (`step / (max - min)`).
    pub fn step_unit(&self) -> Vec<f64> {
        self.dims.iter().map(|d| d.step / d.width()).collect()
    }

    /// Parameter values of a point of the unit cube (each coordinate
    /// clipped to `[0, 1]` first).
    pub fn to_values(&self, unit: &[f64]) -> Vec<f64> {
        self.dims
            .iter()
            .zip(unit)
            .map(|(d, &u)| (d.min + u.clamp(0.0, 1.0) * d.width()).clamp(d.min, d.max))
            .collect()
    }

    /// The point of the unit cube of parameter values (clipped to the bounds).
    pub fn to_unit(&self, values: &[f64]) -> Vec<f64> {
        self.dims
            .iter()
            .zip(values)
            .map(|(d, &v)| ((v - d.min) / d.width()).clamp(0.0, 1.0))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use fuzzy_nostd::Behaviour;

    use super::*;

    #[test]
    fn schema_space_round_trips_defaults() {
        let schema = Behaviour::Walk.schema();
        let space = SearchSpace::from_schema(&schema);
        assert_eq!(space.len(), schema.len());
        let values = space.to_values(&space.default_unit());
        for (v, p) in values.iter().zip(schema.params) {
            assert!((v - f64::from(p.default)).abs() < 1e-6, "{}", p.name);
        }
    }

    #[test]
    fn bad_dimensions_are_refused() {
        assert!(SearchSpace::interval(1.0, 1.0, 1.0, 0.1).is_err());
        assert!(SearchSpace::interval(0.0, 1.0, 2.0, 0.1).is_err());
        assert!(SearchSpace::interval(0.0, 1.0, 0.5, 0.0).is_err());
        assert!(SearchSpace::interval(0.0, f64::NAN, 0.5, 0.1).is_err());
        let space = SearchSpace::interval(-20.0, 20.0, 0.0, 0.2).unwrap();
        assert_eq!(space.step_unit(), vec![0.005]);
        assert_eq!(space.to_values(&[0.75]), vec![10.0]);
    }
}
