//! FLL text to an [`FllEngine`].
//!
//! FLL is line based: a section starts with `Engine:`, `InputVariable:`,
//! `OutputVariable:` or `RuleBlock:` and holds `key: value` lines; `#`
//! starts a comment. Sections are built inputs first, then outputs, then
//! rule blocks (each in file order), so that rules and `Linear` terms may
//! refer to any variable.

use fuzzy_nostd::Real;
use fuzzy_nostd::engine::{Defuzzifier, InputVariable, Operators, OutputVariable, Weighting};
use fuzzy_nostd::term::Term;

use crate::formula::Formula;
use crate::model::{BlockNames, FllEngine, HostEngine, Names, VariableNames};
use crate::vocabulary::{self as words, DEFAULT_RESOLUTION, parse_number};
use crate::{FllError, rule_text};

/// One `key: value` line.
#[derive(Debug, Clone, Copy)]
struct Line<'a> {
    number: usize,
    key: &'a str,
    value: &'a str,
}

/// A section: its header line and the lines under it.
struct Section<'a> {
    header: Line<'a>,
    lines: Vec<Line<'a>>,
}

const SECTIONS: [&str; 4] = ["Engine", "InputVariable", "OutputVariable", "RuleBlock"];

/// Reads an engine from FLL text, in `f64`: fuzzylite's precision, what
/// the host's FLL tools compute in.
pub fn read(text: &str) -> Result<FllEngine<f64>, FllError> {
    read_as::<f64>(text)
}

/// Reads an engine from FLL text, computing in `R`: `f32` is what the robot
/// would compute for the same controller, and refuses `Function` terms
/// ([`FllError::NotOnRobot`]): the robot's engine has no formula evaluator.
pub fn read_as<R: Real>(text: &str) -> Result<FllEngine<R>, FllError> {
    let sections = sections(text)?;
    let mut engine = Box::new(HostEngine::<R>::without_blocks());
    let mut names = Names::default();
    let mut formulas = Vec::new();
    let of = |kind: &'static str| sections.iter().filter(move |s| s.header.key == kind);
    // Every variable's name, for formulas that name variables read later.
    let variable_names = |kind| {
        of(kind)
            .map(|s| VariableNames {
                name: s.header.value.to_owned(),
                ..VariableNames::default()
            })
            .collect()
    };
    let all = Names {
        inputs: variable_names("InputVariable"),
        outputs: variable_names("OutputVariable"),
        ..Names::default()
    };
    let mut terms = Terms {
        engine: &mut engine,
        formulas: &mut formulas,
        names: &all,
    };

    for section in of("Engine") {
        names.engine = section.header.value.to_owned();
        for line in &section.lines {
            match line.key {
                "description" => names.description = Some(line.value.to_owned()),
                _ => return Err(invalid_key(line, "Engine", &["description"])),
            }
        }
    }
    for section in of("InputVariable") {
        let (variable, variable_names) = input(section, &mut terms)?;
        terms
            .engine
            .add_input(variable)
            .map_err(at(section.header))?;
        names.inputs.push(variable_names);
    }
    for section in of("OutputVariable") {
        let (variable, variable_names) = output(section, &mut terms)?;
        terms
            .engine
            .add_output(variable)
            .map_err(at(section.header))?;
        names.outputs.push(variable_names);
    }
    for section in of("RuleBlock") {
        let (operators, block_names, rules) = block(section)?;
        engine.add_block(operators).map_err(at(section.header))?;
        names.blocks.push(block_names);
        for line in rules {
            let rule = rule_text::parse(line.value, &names, line.number)?;
            engine.add_rule(rule).map_err(at(line))?;
        }
    }
    Ok(FllEngine {
        engine,
        names,
        formulas,
    })
}

/// What a `term:` line adds to besides its variable: the engine's pool, the
/// formulas; and every variable's name (for `Linear` and `Function`).
struct Terms<'a, R> {
    engine: &'a mut HostEngine<R>,
    formulas: &'a mut Vec<Formula>,
    names: &'a Names,
}

/// Splits the text into sections of `key: value` lines.
fn sections(text: &str) -> Result<Vec<Section<'_>>, FllError> {
    let mut sections: Vec<Section<'_>> = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let number = index + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let Some((key, value)) = content.split_once(':') else {
            return Err(FllError::Syntax {
                line: number,
                message: format!("expected `key: value`, found `{content}`"),
            });
        };
        let line = Line {
            number,
            key: key.trim(),
            value: value.trim(),
        };
        if SECTIONS.contains(&line.key) {
            sections.push(Section {
                header: line,
                lines: Vec::new(),
            });
        } else if let Some(section) = sections.last_mut() {
            section.lines.push(line);
        } else {
            return Err(FllError::Syntax {
                line: number,
                message: format!(
                    "`{}` outside a section; a section starts with one of {}",
                    line.key,
                    SECTIONS.join(", ")
                ),
            });
        }
    }
    Ok(sections)
}

/// The input variable of a section and its names.
fn input<R: Real>(
    section: &Section<'_>,
    terms: &mut Terms<'_, R>,
) -> Result<(InputVariable<64, R>, VariableNames), FllError> {
    let mut names = VariableNames {
        name: section.header.value.to_owned(),
        ..VariableNames::default()
    };
    let mut variable = InputVariable::new(R::NEG_INFINITY, R::INFINITY);
    for line in &section.lines {
        match line.key {
            "description" => names.description = Some(line.value.to_owned()),
            "enabled" => enabled(line)?,
            "range" => (variable.minimum, variable.maximum) = range(line)?,
            "lock-range" => variable.lock_range = boolean(line)?,
            "term" => {
                let (name, term) = term(line, terms)?;
                variable.add_term(term).map_err(at(*line))?;
                names.terms.push(name);
            }
            _ => {
                return Err(invalid_key(
                    line,
                    "InputVariable",
                    &["description", "enabled", "range", "lock-range", "term"],
                ));
            }
        }
    }
    Ok((variable, names))
}

/// The output variable of a section and its names.
fn output<R: Real>(
    section: &Section<'_>,
    terms: &mut Terms<'_, R>,
) -> Result<(OutputVariable<64, R>, VariableNames), FllError> {
    let mut names = VariableNames {
        name: section.header.value.to_owned(),
        ..VariableNames::default()
    };
    let mut variable = OutputVariable::new(
        R::NEG_INFINITY,
        R::INFINITY,
        Defuzzifier::WeightedAverage(Weighting::Automatic),
    );
    let mut has_defuzzifier = false;
    for line in &section.lines {
        match line.key {
            "description" => names.description = Some(line.value.to_owned()),
            "enabled" => enabled(line)?,
            "range" => (variable.minimum, variable.maximum) = range(line)?,
            "lock-range" => variable.lock_range = boolean(line)?,
            "lock-previous" => variable.lock_previous = boolean(line)?,
            "default" => variable.default_value = number(line, line.value)?,
            "aggregation" => {
                variable.aggregation = match line.value {
                    "none" => None,
                    name => Some(words::find(words::SNORMS, name).ok_or_else(|| {
                        unsupported(line, name, format!("none, {}", words::names(words::SNORMS)))
                    })?),
                }
            }
            "defuzzifier" => {
                variable.defuzzifier = defuzzifier(line)?;
                has_defuzzifier = true;
            }
            "term" => {
                let (name, term) = term(line, terms)?;
                variable.add_term(term).map_err(at(*line))?;
                names.terms.push(name);
            }
            _ => {
                return Err(invalid_key(
                    line,
                    "OutputVariable",
                    &[
                        "description",
                        "enabled",
                        "range",
                        "lock-range",
                        "aggregation",
                        "defuzzifier",
                        "default",
                        "lock-previous",
                        "term",
                    ],
                ));
            }
        }
    }
    if !has_defuzzifier {
        return Err(FllError::Syntax {
            line: section.header.number,
            message: format!("output variable `{}` has no defuzzifier", names.name),
        });
    }
    Ok((variable, names))
}

/// A rule block's operators, names, and its rule lines.
fn block<'a>(section: &Section<'a>) -> Result<(Operators, BlockNames, Vec<Line<'a>>), FllError> {
    let mut names = BlockNames {
        name: section.header.value.to_owned(),
        description: None,
    };
    let mut operators = Operators {
        conjunction: None,
        disjunction: None,
        implication: None,
    };
    let mut rules = Vec::new();
    let tnorm = |line: &Line<'_>| match line.value {
        "none" => Ok(None),
        name => words::find(words::TNORMS, name).map(Some).ok_or_else(|| {
            unsupported(line, name, format!("none, {}", words::names(words::TNORMS)))
        }),
    };
    for line in &section.lines {
        match line.key {
            "description" => names.description = Some(line.value.to_owned()),
            "enabled" => enabled(line)?,
            "conjunction" => operators.conjunction = tnorm(line)?,
            "implication" => operators.implication = tnorm(line)?,
            "disjunction" => {
                operators.disjunction = match line.value {
                    "none" => None,
                    name => Some(words::find(words::SNORMS, name).ok_or_else(|| {
                        unsupported(line, name, format!("none, {}", words::names(words::SNORMS)))
                    })?),
                }
            }
            "activation" => {
                if !words::ACTIVATIONS.contains(&line.value) {
                    return Err(unsupported(
                        line,
                        &format!("activation: {}", line.value),
                        words::ACTIVATIONS.join(", "),
                    ));
                }
            }
            "rule" => rules.push(*line),
            _ => {
                return Err(invalid_key(
                    line,
                    "RuleBlock",
                    &[
                        "description",
                        "enabled",
                        "conjunction",
                        "disjunction",
                        "implication",
                        "activation",
                        "rule",
                    ],
                ));
            }
        }
    }
    Ok((operators, names, rules))
}

/// `term: NAME KIND PARAMETERS...`: the term's name and the term, its pool
/// values (if any) appended to the engine's pool.
fn term<R: Real>(line: &Line<'_>, terms: &mut Terms<'_, R>) -> Result<(String, Term<R>), FllError> {
    let mut parts = line.value.split_whitespace();
    let (Some(name), Some(kind)) = (parts.next(), parts.next()) else {
        return Err(FllError::Syntax {
            line: line.number,
            message: format!(
                "expected `term: NAME KIND PARAMETERS`, found `{}`",
                line.value
            ),
        });
    };
    let parameters: Vec<&str> = parts.collect();
    if kind == words::FUNCTION {
        return function(line, name, terms);
    }
    let known =
        words::POOL_TERMS.contains(&kind) || words::find(words::FIXED_TERMS, kind).is_some();
    if !known {
        return Err(unsupported(line, kind, words::term_kinds()));
    }
    let input_count = terms.names.inputs.len();
    let engine = &mut *terms.engine;
    let mut values = parameters
        .iter()
        .map(|w| number(line, w))
        .collect::<Result<Vec<R>, _>>()?;
    let parameter_error = |expected: String| FllError::Syntax {
        line: line.number,
        message: format!(
            "term `{name}`: {kind} takes {expected}, found {} values",
            parameters.len()
        ),
    };
    let term = match kind {
        "Linear" => {
            if values.len() != input_count && values.len() != input_count + 1 {
                return Err(parameter_error(format!(
                    "one coefficient per input variable ({input_count}) and an optional constant"
                )));
            }
            let coefficients = engine.add_pool_values(&values).map_err(at(*line))?;
            Term::Linear { coefficients }
        }
        "Discrete" => {
            if values.len() % 2 == 1 {
                strip_height(line, &mut values)?;
            }
            if values.is_empty() {
                return Err(parameter_error("pairs `x y`".into()));
            }
            let points = engine.add_pool_values(&values).map_err(at(*line))?;
            Term::Discrete { points }
        }
        _ => {
            let count = words::find(words::FIXED_TERMS, kind).unwrap_or(0);
            if values.len() == count + 1 && kind != "Constant" {
                strip_height(line, &mut values)?;
            }
            if values.len() != count {
                return Err(parameter_error(format!("{count} parameters")));
            }
            words::fixed_term(kind, &values)
                .ok_or_else(|| parameter_error(format!("{count} parameters")))?
        }
    };
    Ok((name.to_owned(), term))
}

/// `term: NAME Function FORMULA`: refused in `f32` (the robot's precision),
/// else the formula parsed and kept in the engine's formulas.
fn function<R: Real>(
    line: &Line<'_>,
    name: &str,
    terms: &mut Terms<'_, R>,
) -> Result<(String, Term<R>), FllError> {
    if R::BITS == 32 {
        return Err(FllError::NotOnRobot {
            line: line.number,
            construct: format!("term `{name}` (Function)"),
            why: "a formula needs an expression parser and an allocator, which the robot's \
                  no_std engine does not have; it runs on the host, in f64"
                .into(),
        });
    }
    let text = line
        .value
        .trim_start()
        .strip_prefix(name)
        .map(str::trim_start)
        .and_then(|rest| rest.strip_prefix(words::FUNCTION))
        .map(str::trim)
        .unwrap_or("");
    if text.is_empty() {
        return Err(FllError::Syntax {
            line: line.number,
            message: format!("term `{name}`: Function takes a formula"),
        });
    }
    let formula = u16::try_from(terms.formulas.len()).map_err(|_| FllError::Syntax {
        line: line.number,
        message: "more Function terms than an engine holds (65536)".into(),
    })?;
    terms
        .formulas
        .push(Formula::parse(text, terms.names, line.number)?);
    Ok((name.to_owned(), Term::Function { formula }))
}

/// Removes a trailing height, which must be 1 (fuzzy-nostd has no heights).
fn strip_height<R: Real>(line: &Line<'_>, values: &mut Vec<R>) -> Result<(), FllError> {
    match values.pop() {
        Some(height) if height == R::ONE => Ok(()),
        Some(height) => Err(unsupported(
            line,
            &format!("term height {height}"),
            "height 1 (or none written)".into(),
        )),
        None => Ok(()),
    }
}

/// `defuzzifier: NAME [PARAMETER]`.
fn defuzzifier(line: &Line<'_>) -> Result<Defuzzifier, FllError> {
    let mut parts = line.value.split_whitespace();
    let name = parts.next().unwrap_or("");
    let parameter = parts.next();
    let all = format!(
        "{}, {}",
        words::names(words::INTEGRAL_DEFUZZIFIERS),
        words::names(words::WEIGHTED_DEFUZZIFIERS)
    );
    if parts.next().is_some() {
        return Err(FllError::Syntax {
            line: line.number,
            message: format!(
                "a defuzzifier takes at most one parameter: `{}`",
                line.value
            ),
        });
    }
    if let Some(build) = words::find(words::INTEGRAL_DEFUZZIFIERS, name) {
        let resolution = match parameter {
            None => DEFAULT_RESOLUTION,
            Some(p) => {
                p.parse::<u16>()
                    .ok()
                    .filter(|&r| r > 0)
                    .ok_or_else(|| FllError::Syntax {
                        line: line.number,
                        message: format!("the resolution `{p}` is not an integer in 1..=65535"),
                    })?
            }
        };
        return Ok(build(resolution));
    }
    if let Some(build) = words::find(words::WEIGHTED_DEFUZZIFIERS, name) {
        let weighting = match parameter {
            None => Weighting::Automatic,
            Some(p) => words::find(words::WEIGHTINGS, p)
                .ok_or_else(|| unsupported(line, p, words::names(words::WEIGHTINGS)))?,
        };
        return Ok(build(weighting));
    }
    Err(unsupported(line, name, all))
}

fn enabled(line: &Line<'_>) -> Result<(), FllError> {
    if boolean(line)? {
        Ok(())
    } else {
        Err(unsupported(line, "enabled: false", "enabled: true".into()))
    }
}

fn boolean(line: &Line<'_>) -> Result<bool, FllError> {
    match line.value {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(FllError::Syntax {
            line: line.number,
            message: format!("`{}` takes true or false, found `{other}`", line.key),
        }),
    }
}

fn range<R: Real>(line: &Line<'_>) -> Result<(R, R), FllError> {
    let parts: Vec<&str> = line.value.split_whitespace().collect();
    match parts[..] {
        [minimum, maximum] => Ok((number(line, minimum)?, number(line, maximum)?)),
        _ => Err(FllError::Syntax {
            line: line.number,
            message: format!("`range` takes two numbers, found `{}`", line.value),
        }),
    }
}

fn number<R: Real>(line: &Line<'_>, word: &str) -> Result<R, FllError> {
    parse_number(word).ok_or_else(|| FllError::Syntax {
        line: line.number,
        message: format!("`{word}` is not a number"),
    })
}

fn unsupported(line: &Line<'_>, construct: &str, supported: String) -> FllError {
    FllError::Unsupported {
        line: line.number,
        construct: construct.to_owned(),
        supported,
    }
}

fn invalid_key(line: &Line<'_>, section: &str, keys: &[&str]) -> FllError {
    FllError::Syntax {
        line: line.number,
        message: format!(
            "`{}` is not a key of {section}; its keys are {}",
            line.key,
            keys.join(", ")
        ),
    }
}

/// Attaches a line number to an engine error.
fn at(line: Line<'_>) -> impl Fn(fuzzy_nostd::Error) -> FllError {
    move |source| FllError::Engine {
        line: line.number,
        source,
    }
}
