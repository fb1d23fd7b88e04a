//! fuzzylite's `Function` terms on the host: a formula of `x` and the
//! engine's variables, parsed and evaluated in f64 with the `exmex` crate.
//!
//! fuzzy-nostd's engine holds a `Function` term as an index only
//! ([`Term::Function`](fuzzy_nostd::term::Term::Function)); the formulas
//! live in the [`FllEngine`](crate::FllEngine) and are evaluated through
//! the engine's [`Functions`] hook. The vocabulary is fuzzylite's
//! (pyfuzzylite 8.0, `FunctionFactory`): `+ - * / % ^ **`, `and`, `or`,
//! `!`, `~`; `gt ge eq neq le lt min max pow atan2 fmod` written as
//! functions of two arguments (`lt(x, 0.333)`); `acos asin atan ceil cos
//! cosh exp abs fabs floor log log10 round sin sinh sqrt tan tanh log1p
//! acosh asinh atanh`; the constants `pi` and `e`. One difference from
//! fuzzylite: a unary operator binds before `^` (`-x^2` is `(-x)^2`), as
//! in exmex; write `-(x^2)`. Comparisons give 1 or 0, as fuzzylite's.
//!
//! As in fuzzylite, a formula reads the input variables' values, and the
//! output variables' values as far as this evaluation has set them (outputs
//! are defuzzified in order; the others keep the previous evaluation's).

use std::cell::RefCell;
use std::fmt;

use exmex::prelude::*;
use exmex::{BinOp, MakeOperators, Operator};
use fuzzy_nostd::Real;
use fuzzy_nostd::engine::Inference;
use fuzzy_nostd::term::Functions;

use crate::FllError;
use crate::model::Names;

/// fuzzylite's operators and functions for exmex.
#[derive(Clone, Debug)]
pub struct FllOperators;

/// 1 or 0 for a comparison, as fuzzylite's `Op.gt` and the others give it.
fn truth(holds: bool) -> f64 {
    if holds { 1.0 } else { 0.0 }
}

/// A binary operator of priority `prio` (higher binds first).
fn binary<'a>(repr: &'a str, prio: i64, apply: fn(f64, f64) -> f64) -> Operator<'a, f64> {
    Operator::make_bin(
        repr,
        BinOp {
            apply,
            prio,
            is_commutative: false,
        },
    )
}

impl MakeOperators<f64> for FllOperators {
    fn make<'a>() -> Vec<Operator<'a, f64>> {
        vec![
            binary("^", 4, f64::powf),
            binary("**", 4, f64::powf),
            binary("*", 2, |a, b| a * b),
            binary("/", 3, |a, b| a / b),
            binary("%", 3, |a, b| a % b),
            binary("+", 0, |a, b| a + b),
            Operator::make_bin_unary(
                "-",
                BinOp {
                    apply: |a, b| a - b,
                    prio: 1,
                    is_commutative: false,
                },
                |a| -a,
            ),
            binary("and", -2, |a, b| truth(a != 0.0 && b != 0.0)),
            binary("or", -3, |a, b| truth(a != 0.0 || b != 0.0)),
            binary("gt", -1, |a, b| truth(a > b)),
            binary("ge", -1, |a, b| truth(a >= b)),
            binary("eq", -1, |a, b| truth(a == b)),
            binary("neq", -1, |a, b| truth(a != b)),
            binary("le", -1, |a, b| truth(a <= b)),
            binary("lt", -1, |a, b| truth(a < b)),
            binary("min", -1, f64::min),
            binary("max", -1, f64::max),
            binary("pow", -1, f64::powf),
            binary("atan2", -1, f64::atan2),
            binary("fmod", -1, |a, b| a % b),
            Operator::make_unary("!", |a| truth(a == 0.0)),
            Operator::make_unary("~", |a| -a),
            Operator::make_unary("acos", f64::acos),
            Operator::make_unary("asin", f64::asin),
            Operator::make_unary("atan", f64::atan),
            Operator::make_unary("ceil", f64::ceil),
            Operator::make_unary("cos", f64::cos),
            Operator::make_unary("cosh", f64::cosh),
            Operator::make_unary("exp", f64::exp),
            Operator::make_unary("abs", f64::abs),
            Operator::make_unary("fabs", f64::abs),
            Operator::make_unary("floor", f64::floor),
            Operator::make_unary("log", f64::ln),
            Operator::make_unary("log10", f64::log10),
            // numpy's round: half to even.
            Operator::make_unary("round", f64::round_ties_even),
            Operator::make_unary("sin", f64::sin),
            Operator::make_unary("sinh", f64::sinh),
            Operator::make_unary("sqrt", f64::sqrt),
            Operator::make_unary("tan", f64::tan),
            Operator::make_unary("tanh", f64::tanh),
            Operator::make_unary("log1p", f64::ln_1p),
            Operator::make_unary("acosh", f64::acosh),
            Operator::make_unary("asinh", f64::asinh),
            Operator::make_unary("atanh", f64::atanh),
            Operator::make_constant("pi", std::f64::consts::PI),
            Operator::make_constant("e", std::f64::consts::E),
        ]
    }
}

/// fuzzylite's functions of two arguments, which exmex reads as infix
/// operators (`(a) max (b)`); its own `max(a, b)` form does not nest.
const BINARY_FUNCTIONS: &[&str] = &[
    "gt", "ge", "eq", "neq", "le", "lt", "min", "max", "pow", "atan2", "fmod",
];

/// `text` with every call of a [`BINARY_FUNCTIONS`] function, `f(a, b)`,
/// written as `((a) f (b))`, nested calls included.
fn infix(text: &str) -> Result<String, String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len() + 16);
    let mut i = 0;
    while let Some(&c) = chars.get(i) {
        if !(c.is_alphabetic() || c == '_') {
            out.push(c);
            i += 1;
            continue;
        }
        let start = i;
        while chars
            .get(i)
            .is_some_and(|c| c.is_alphanumeric() || *c == '_')
        {
            i += 1;
        }
        let name: String = chars[start..i].iter().collect();
        let mut open = i;
        while chars.get(open).is_some_and(|c| c.is_whitespace()) {
            open += 1;
        }
        if !BINARY_FUNCTIONS.contains(&name.as_str()) || chars.get(open) != Some(&'(') {
            out.push_str(&name);
            continue;
        }
        // The arguments: up to the matching parenthesis, split at the
        // commas outside inner parentheses.
        let (mut depth, mut end, mut commas) = (0usize, None, Vec::new());
        for (j, &c) in chars.iter().enumerate().skip(open) {
            match c {
                '(' => depth += 1,
                ')' => {
                    depth -= 1;
                    if depth == 0 {
                        end = Some(j);
                        break;
                    }
                }
                ',' if depth == 1 => commas.push(j),
                _ => {}
            }
        }
        let end = end.ok_or_else(|| format!("`{name}(` is not closed"))?;
        let [comma] = commas[..] else {
            return Err(format!("`{name}` takes two arguments"));
        };
        let first: String = chars[open + 1..comma].iter().collect();
        let second: String = chars[comma + 1..end].iter().collect();
        out.push_str(&format!(
            "(({}) {name} ({}))",
            infix(&first)?,
            infix(&second)?
        ));
        i = end + 1;
    }
    Ok(out)
}

/// Where a formula's variable takes its value from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Source {
    /// The term's `x`.
    X,
    /// An input variable's value.
    Input(usize),
    /// An output variable's value.
    Output(usize),
}

/// One `Function` term's formula, parsed.
#[derive(Clone)]
pub struct Formula {
    text: String,
    expression: FlatEx<f64, FllOperators>,
    /// The source of each of the expression's variables, in exmex's
    /// (alphabetical) order.
    sources: Vec<Source>,
}

impl Formula {
    /// Parses `text`, whose names are `x` and the variables of `names`
    /// (inputs and outputs: all are known when terms are read, as the
    /// reader collects every variable's name first); `line` for errors.
    pub fn parse(text: &str, names: &Names, line: usize) -> Result<Formula, FllError> {
        let syntax = |message: String| FllError::Syntax { line, message };
        let not_parsed = |e: String| syntax(format!("the formula `{text}` does not parse: {e}"));
        let infix = infix(text).map_err(not_parsed)?;
        let expression =
            FlatEx::<f64, FllOperators>::parse(&infix).map_err(|e| not_parsed(e.to_string()))?;
        let sources = expression
            .var_names()
            .iter()
            .map(|name| {
                let find = |variables: &[crate::VariableNames]| {
                    variables.iter().position(|v| &v.name == name)
                };
                let variable = find(&names.inputs).is_some() || find(&names.outputs).is_some();
                if name == "x" && variable {
                    // fuzzylite refuses it too (`x` is reserved).
                    Err(syntax(format!(
                        "the formula `{text}` names `x`, the term's own value, which a variable \
                         of this engine is also called"
                    )))
                } else if name == "x" {
                    Ok(Source::X)
                } else if let Some(index) = find(&names.inputs) {
                    Ok(Source::Input(index))
                } else if let Some(index) = find(&names.outputs) {
                    Ok(Source::Output(index))
                } else {
                    Err(syntax(format!(
                        "the formula `{text}` names `{name}`, which is neither `x` nor a variable"
                    )))
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Formula {
            text: text.to_owned(),
            expression,
            sources,
        })
    }

    /// The formula as written.
    pub fn text(&self) -> &str {
        &self.text
    }
}

impl fmt::Debug for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Formula")
            .field("text", &self.text)
            .field("sources", &self.sources)
            .finish()
    }
}

impl PartialEq for Formula {
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text && self.sources == other.sources
    }
}

/// The formulas of one engine during one evaluation: what the engine's
/// [`Functions`] hook calls, with the output values set so far.
pub(crate) struct Bindings<'a> {
    formulas: &'a [Formula],
    outputs: RefCell<Vec<f64>>,
    values: RefCell<Vec<f64>>,
}

impl<'a> Bindings<'a> {
    /// The formulas with the previous evaluation's outputs.
    pub(crate) fn new<R: Real>(formulas: &'a [Formula], previous: &[Inference<R>]) -> Self {
        Bindings {
            formulas,
            outputs: RefCell::new(previous.iter().map(|o| o.value.to_f64()).collect()),
            values: RefCell::new(Vec::new()),
        }
    }
}

impl<R: Real> Functions<R> for Bindings<'_> {
    fn membership(&self, formula: u16, x: R, inputs: &[R]) -> R {
        let Some(formula) = self.formulas.get(usize::from(formula)) else {
            return R::NAN;
        };
        let outputs = self.outputs.borrow();
        let mut values = self.values.borrow_mut();
        values.clear();
        values.extend(formula.sources.iter().map(|source| match *source {
            Source::X => x.to_f64(),
            Source::Input(i) => inputs.get(i).map_or(f64::NAN, |v| v.to_f64()),
            Source::Output(o) => outputs.get(o).copied().unwrap_or(f64::NAN),
        }));
        R::from_f64(formula.expression.eval(&values).unwrap_or(f64::NAN))
    }

    fn defuzzified(&self, output: usize, value: R) {
        if let Some(slot) = self.outputs.borrow_mut().get_mut(output) {
            *slot = value.to_f64();
        }
    }
}
