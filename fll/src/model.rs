//! An engine read from FLL: the fuzzy-nostd engine and the names FLL gives
//! its parts, which the engine itself (indices only) does not keep.

use fuzzy_nostd::Real;
use fuzzy_nostd::engine::{Engine, Inference, Rule};

use crate::FllError;
use crate::formula::{Bindings, Formula};

/// The capacity of an FLL engine: 16 inputs, 16 outputs, 64 terms per
/// variable, 256 rules in 8 blocks, 8192 pool values; fuzzylite's example
/// suite needs at most 7 inputs, 4 outputs, 49 terms, 49 rules and 202
/// values for one discrete term. Boxed, as it is large. In `f64` unless
/// named: fuzzylite's precision (`f32` is the robot's).
pub type HostEngine<R = f64> = Engine<16, 16, 64, 256, TOKENS, CONCLUSIONS, 8, 8192, R>;

/// Tokens per antecedent of a [`HostEngine`] rule.
pub const TOKENS: usize = 64;

/// Conclusions per [`HostEngine`] rule.
pub const CONCLUSIONS: usize = 8;

/// A rule of a [`HostEngine`].
pub type HostRule<R = f64> = Rule<TOKENS, CONCLUSIONS, R>;

/// The names and descriptions of one variable and its terms.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct VariableNames {
    /// The variable's name.
    pub name: String,
    /// Its description, if the file gives one.
    pub description: Option<String>,
    /// Its terms' names, in term order.
    pub terms: Vec<String>,
}

/// The name and description of one rule block.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BlockNames {
    /// The block's name (may be empty).
    pub name: String,
    /// Its description, if the file gives one.
    pub description: Option<String>,
}

/// Every name of an FLL engine, by index as in the engine.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Names {
    /// The engine's name.
    pub engine: String,
    /// Its description, if the file gives one.
    pub description: Option<String>,
    /// The input variables.
    pub inputs: Vec<VariableNames>,
    /// The output variables.
    pub outputs: Vec<VariableNames>,
    /// The rule blocks.
    pub blocks: Vec<BlockNames>,
}

/// A fuzzy-nostd engine with its FLL names: what [`crate::read`] builds and
/// [`crate::write`] prints, in `f64` (fuzzylite's precision) unless named.
#[derive(Debug, Clone, PartialEq)]
pub struct FllEngine<R = f64> {
    /// The engine.
    pub engine: Box<HostEngine<R>>,
    /// The names of its parts.
    pub names: Names,
    /// The formulas of its `Function` terms, by
    /// [`Term::Function`](fuzzy_nostd::term::Term::Function) index (none in
    /// an `f32` engine: the robot has no formulas).
    pub formulas: Vec<Formula>,
}

/// Evaluates an FLL engine row after row, carrying the previous outputs from
/// one row to the next (for outputs with `lock-previous: true`), as
/// fuzzylite does over a data set.
#[derive(Debug, Clone)]
pub struct Evaluator<'a, R = f64> {
    engine: &'a FllEngine<R>,
    outputs: Vec<Inference<R>>,
}

impl<'a, R: Real> Evaluator<'a, R> {
    /// An evaluator at the start of a data set (previous outputs NaN).
    pub fn new(engine: &'a FllEngine<R>) -> Self {
        Evaluator {
            engine,
            outputs: vec![Inference::NONE; engine.engine.outputs().len()],
        }
    }

    /// The output values for one row of input values.
    pub fn evaluate(&mut self, inputs: &[R]) -> Result<Vec<R>, FllError> {
        let engine = &self.engine.engine;
        if self.engine.formulas.is_empty() {
            engine.evaluate(inputs, &mut self.outputs)
        } else {
            let bindings = Bindings::new(&self.engine.formulas, &self.outputs);
            engine.evaluate_with(inputs, &mut self.outputs, &bindings)
        }
        .map_err(FllError::Evaluate)?;
        Ok(self.outputs.iter().map(|o| o.value).collect())
    }
}
