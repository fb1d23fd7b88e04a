//! An [`FllEngine`] to FLL text, in the layout of fuzzylite's `FllExporter`.

use std::fmt::Write as _;

use fuzzy_nostd::Real;
use fuzzy_nostd::engine::{Defuzzifier, Weighting};
use fuzzy_nostd::term::Term;

use crate::model::{FllEngine, VariableNames};
use crate::vocabulary::{self as words, DEFAULT_RESOLUTION, TermParts, number};
use crate::{FllError, rule_text};

/// Prints an engine as FLL; [`crate::read`] reads it back to an engine with
/// the same outputs bit for bit (numbers are written exactly).
pub fn write<R: Real>(fll: &FllEngine<R>) -> Result<String, FllError> {
    let engine = &fll.engine;
    let names = &fll.names;
    let mut out = String::new();
    line(&mut out, 0, "Engine", &names.engine);
    description(&mut out, names.description.as_deref());
    for (variable, variable_names) in engine.inputs().iter().zip(&names.inputs) {
        let bounds = (variable.minimum, variable.maximum, variable.lock_range);
        variable_header(&mut out, "InputVariable", variable_names, bounds);
        terms(&mut out, &variable.terms, variable_names, fll)?;
    }
    for (variable, variable_names) in engine.outputs().iter().zip(&names.outputs) {
        let bounds = (variable.minimum, variable.maximum, variable.lock_range);
        variable_header(&mut out, "OutputVariable", variable_names, bounds);
        let aggregation = variable
            .aggregation
            .map_or(Some("none"), |s| words::name_of(words::SNORMS, s));
        line(
            &mut out,
            2,
            "aggregation",
            known(aggregation, "aggregation")?,
        );
        line(
            &mut out,
            2,
            "defuzzifier",
            &defuzzifier(variable.defuzzifier)?,
        );
        line(&mut out, 2, "default", &number(variable.default_value));
        line(
            &mut out,
            2,
            "lock-previous",
            &variable.lock_previous.to_string(),
        );
        terms(&mut out, &variable.terms, variable_names, fll)?;
    }
    for (index, block) in engine.blocks().iter().enumerate() {
        let block_names = names.blocks.get(index);
        line(
            &mut out,
            0,
            "RuleBlock",
            block_names.map_or("", |b| b.name.as_str()),
        );
        description(&mut out, block_names.and_then(|b| b.description.as_deref()));
        line(&mut out, 2, "enabled", "true");
        let operators = block.operators;
        let tnorm = |t: Option<_>| t.map_or(Some("none"), |t| words::name_of(words::TNORMS, t));
        let snorm = |s: Option<_>| s.map_or(Some("none"), |s| words::name_of(words::SNORMS, s));
        line(
            &mut out,
            2,
            "conjunction",
            known(tnorm(operators.conjunction), "T-norm")?,
        );
        line(
            &mut out,
            2,
            "disjunction",
            known(snorm(operators.disjunction), "S-norm")?,
        );
        line(
            &mut out,
            2,
            "implication",
            known(tnorm(operators.implication), "T-norm")?,
        );
        line(&mut out, 2, "activation", "General");
        for rule in engine.block_rules(index) {
            line(&mut out, 2, "rule", &rule_text::print(rule, names)?);
        }
    }
    Ok(out)
}

/// A variable's first lines: its kind and name, description, `enabled`,
/// `range` and `lock-range` (`bounds` = minimum, maximum, lock-range).
fn variable_header<R: Real>(
    out: &mut String,
    kind: &str,
    names: &VariableNames,
    (minimum, maximum, lock_range): (R, R, bool),
) {
    line(out, 0, kind, &names.name);
    description(out, names.description.as_deref());
    line(out, 2, "enabled", "true");
    line(out, 2, "range", &range(minimum, maximum));
    line(out, 2, "lock-range", &lock_range.to_string());
}

fn line(out: &mut String, indent: usize, key: &str, value: &str) {
    let value = if value.is_empty() {
        String::new()
    } else {
        format!(" {value}")
    };
    let _ = writeln!(out, "{:indent$}{key}:{value}", "");
}

fn description(out: &mut String, description: Option<&str>) {
    if let Some(text) = description {
        line(out, 2, "description", text);
    }
}

fn range<R: Real>(minimum: R, maximum: R) -> String {
    format!("{} {}", number(minimum), number(maximum))
}

fn known<'a>(name: Option<&'a str>, what: &str) -> Result<&'a str, FllError> {
    name.ok_or_else(|| FllError::NotExpressible {
        what: format!("a {what} FLL has no name for"),
    })
}

fn defuzzifier(defuzzifier: Defuzzifier) -> Result<String, FllError> {
    if let Some(resolution) = defuzzifier.resolution() {
        let name = words::INTEGRAL_DEFUZZIFIERS
            .iter()
            .find(|(_, build)| build(resolution) == defuzzifier)
            .map(|(name, _)| *name);
        let name = known(name, "defuzzifier")?;
        return Ok(if resolution == DEFAULT_RESOLUTION {
            name.to_owned()
        } else {
            format!("{name} {resolution}")
        });
    }
    let found = words::WEIGHTED_DEFUZZIFIERS
        .iter()
        .find_map(|(name, build)| {
            words::WEIGHTINGS
                .iter()
                .find(|(_, w)| build(*w) == defuzzifier)
                .map(|(_, w)| (*name, *w))
        });
    let (name, weighting) = found.ok_or_else(|| FllError::NotExpressible {
        what: "a defuzzifier FLL has no name for".into(),
    })?;
    Ok(match weighting {
        Weighting::Automatic => name.to_owned(),
        _ => format!(
            "{name} {}",
            known(words::name_of(words::WEIGHTINGS, weighting), "weighting")?
        ),
    })
}

/// A variable's `term:` lines; pool terms and formulas are read from `fll`.
fn terms<R: Real>(
    out: &mut String,
    terms: &[Term<R>],
    names: &VariableNames,
    fll: &FllEngine<R>,
) -> Result<(), FllError> {
    let (pool, formulas) = (fll.engine.pool(), &fll.formulas);
    for (index, term) in terms.iter().enumerate() {
        let name = names
            .terms
            .get(index)
            .ok_or_else(|| FllError::NotExpressible {
                what: format!("term {index} of `{}` has no name", names.name),
            })?;
        let (kind, values): (&str, Vec<R>) = match words::term_parts(term) {
            Some(TermParts::Fixed(kind, values)) => (kind, values),
            Some(TermParts::Pool(kind, span)) => {
                let values = span.of(pool).ok_or_else(|| FllError::NotExpressible {
                    what: format!("term `{name}` refers outside the pool"),
                })?;
                (kind, values.to_vec())
            }
            Some(TermParts::Function(index)) => {
                let formula =
                    formulas
                        .get(usize::from(index))
                        .ok_or_else(|| FllError::NotExpressible {
                            what: format!(
                                "term `{name}` refers to formula {index}, which is missing"
                            ),
                        })?;
                let text = format!("{name} {} {}", words::FUNCTION, formula.text());
                line(out, 2, "term", &text);
                continue;
            }
            None => {
                return Err(FllError::NotExpressible {
                    what: format!("term `{name}`: {term:?}"),
                });
            }
        };
        let mut text = format!("{name} {kind}");
        for value in values {
            text.push(' ');
            text.push_str(&number(value));
        }
        line(out, 2, "term", &text);
    }
    Ok(())
}
