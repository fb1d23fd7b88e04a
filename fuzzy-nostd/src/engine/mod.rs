//! A fixed-capacity fuzzy inference engine with fuzzylite's semantics:
//! Mamdani, Takagi-Sugeno (zero and first order), Tsukamoto, and hybrids of
//! them (one engine, one defuzzifier per output).
//!
//! An [`Engine`] holds input variables, output variables, one or more blocks
//! of rules (each with its own [`Operators`]) and a pool of values for the
//! terms that need a variable number of them ([`crate::term::Span`]).
//! Capacities are const generics, as in `heapless`: nothing allocates, and
//! adding past a capacity returns [`Error::CapacityExceeded`]. Every
//! reference in a rule is checked when the rule is added, so
//! [`Engine::evaluate`] cannot meet a dangling index.
//!
//! # How one evaluation goes (fuzzylite's `Engine.process`)
//!
//! 1. Each input value is clipped to its range if the variable locks it.
//! 2. The rules fire in order, block after block. A rule's degree is
//!    `weight * antecedent`, where a proposition `input is term` is the
//!    term's membership of the input value, `output is term` the degree to
//!    which the rules before activated that term, hedges apply right to left,
//!    `AND` is the block's conjunction and `OR` its disjunction. Each
//!    conclusion applies its hedges to that degree (carrying over to the next
//!    conclusion, as fuzzylite does) and activates its term with it, NaN and
//!    -inf read as 0 and +inf as 1 (fuzzylite's `Activated.degree`).
//! 3. Each output is defuzzified from the terms its rules activated:
//!    - integral defuzzifiers ([`Defuzzifier::Centroid`] and the maxima, see
//!      [`Defuzzifier`]) sample the fuzzy output
//!      `mu(x) = S_r implication_r(degree_r, term_r(x))` (S = the output's
//!      aggregation, starting from 0; each rule's implication is its block's)
//!      at the midpoints of `resolution` equal divisions of the output range;
//!    - the weighted ones ([`Defuzzifier::WeightedAverage`],
//!      [`Defuzzifier::WeightedSum`]) first aggregate the degrees of the
//!      rules concluding on the same term (with the output's aggregation, or
//!      a plain sum when it has none), then form `sum(w z) / sum(w)` or
//!      `sum(w z)`, where `z` is the term's value at `w` (Takagi-Sugeno) or
//!      its inverse at `w` (Tsukamoto), see [`Weighting`].
//! 4. A result that is NaN becomes the previous value if the output locks it,
//!    then (if still NaN) the output's `default_value` (which may itself be
//!    NaN, fuzzylite's default), then is clipped to the range if the output
//!    locks it.
//!
//! # NaN and "no rule fires"
//!
//! A NaN input makes the propositions on it NaN, and a rule whose degree is
//! NaN does not fire. When no rule fires (all degrees 0) the centroid and the
//! weighted average are `0 / 0`, NaN, and the output takes its default value;
//! so does an output that no rule concludes on. This is what fuzzylite
//! returns in each case, and `tests/fuzzylite.rs` checks it.

mod antecedent;
mod defuzzify;
mod rule;
mod variable;

use heapless::Vec;

pub use antecedent::{Antecedent, DEFAULT_ANTECEDENT_TOKENS, Token};
pub use rule::{CONCLUSION_HEDGES, Conclusion, Rule};
pub use variable::{Defuzzifier, InputVariable, OutputVariable, Weighting};

use crate::Error;
use crate::math::{Real, clip};
use crate::norm::{SNorm, TNorm};
use crate::term::{Context, Functions, NoFunctions, Span, Term};

/// The operators of a rule block; `None` is FLL's `none` (the block's rules
/// may then not use the operator: [`Engine::add_rule`] refuses them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Operators {
    /// AND.
    pub conjunction: Option<TNorm>,
    /// OR.
    pub disjunction: Option<SNorm>,
    /// How a rule's degree shapes its term for integral defuzzifiers.
    pub implication: Option<TNorm>,
}

impl Default for Operators {
    /// Zadeh's operators: minimum, maximum, minimum.
    fn default() -> Self {
        Operators {
            conjunction: Some(TNorm::Minimum),
            disjunction: Some(SNorm::Maximum),
            implication: Some(TNorm::Minimum),
        }
    }
}

/// A block of consecutive rules sharing one set of operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RuleBlock {
    /// The block's operators.
    pub operators: Operators,
    /// Index of the block's first rule; it runs to the next block's first.
    pub first_rule: u16,
}

/// What the engine concluded for one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inference<R = f32> {
    /// The defuzzified value (after previous-value lock, default and range lock).
    pub value: R,
    /// How strongly the output's rules fired: their activation degrees
    /// combined with the output's aggregation (a plain sum when it has none);
    /// 0 when none fired.
    pub activation: R,
}

impl<R: Real> Inference<R> {
    /// An empty result, for initialising output buffers.
    pub const NONE: Inference<R> = Inference {
        value: R::NAN,
        activation: R::ZERO,
    };
}

/// A fuzzy inference engine with at most `IN` inputs, `OUT` outputs, `TERMS`
/// terms per variable, `RULES` rules, `TOKENS` tokens per antecedent,
/// `CONCLUSIONS` conclusions per rule, `BLOCKS` rule blocks and `POOL` values
/// in the pool of [`Term::Discrete`] and [`Term::Linear`], computing in `R`
/// (`f32`, the robot's, unless named; `f64` on the host, see [`Real`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Engine<
    const IN: usize,
    const OUT: usize,
    const TERMS: usize,
    const RULES: usize,
    const TOKENS: usize = DEFAULT_ANTECEDENT_TOKENS,
    const CONCLUSIONS: usize = 1,
    const BLOCKS: usize = 1,
    const POOL: usize = 0,
    R = f32,
> {
    inputs: Vec<InputVariable<TERMS, R>, IN>,
    outputs: Vec<OutputVariable<TERMS, R>, OUT>,
    rules: Vec<Rule<TOKENS, CONCLUSIONS, R>, RULES>,
    blocks: Vec<RuleBlock, BLOCKS>,
    pool: Vec<R, POOL>,
}

/// The running state of one evaluation: per output, the activation so far
/// and the aggregated degree of each term (`None`: no rule concluded on it).
struct Activations<const OUT: usize, const TERMS: usize, R> {
    activation: [R; OUT],
    groups: [[Option<R>; TERMS]; OUT],
}

impl<
    const IN: usize,
    const OUT: usize,
    const TERMS: usize,
    const RULES: usize,
    const TOKENS: usize,
    const CONCLUSIONS: usize,
    const BLOCKS: usize,
    const POOL: usize,
    R: Real,
> Engine<IN, OUT, TERMS, RULES, TOKENS, CONCLUSIONS, BLOCKS, POOL, R>
{
    /// An empty engine whose first rule block has the given operators
    /// (with `BLOCKS = 0` it has no block, and refuses every rule).
    pub fn new(operators: Operators) -> Self {
        let mut engine = Self::without_blocks();
        let _ = engine.add_block(operators);
        engine
    }

    /// An empty engine without rule blocks: [`Engine::add_block`] starts
    /// the first (for readers that meet the operators after the variables).
    pub const fn without_blocks() -> Self {
        Engine {
            inputs: Vec::new(),
            outputs: Vec::new(),
            rules: Vec::new(),
            blocks: Vec::new(),
            pool: Vec::new(),
        }
    }

    /// Starts another rule block: the rules added from now on belong to it.
    /// Returns its index.
    pub fn add_block(&mut self, operators: Operators) -> Result<u8, Error> {
        let first_rule = u16::try_from(self.rules.len()).map_err(|_| Error::CapacityExceeded {
            what: "rules before a rule block",
            capacity: usize::from(u16::MAX),
        })?;
        push_indexed(
            &mut self.blocks,
            RuleBlock {
                operators,
                first_rule,
            },
            "rule blocks",
        )
    }

    /// Appends values to the pool and returns their span, for a
    /// [`Term::Discrete`] (pairs `x y`) or a [`Term::Linear`] (coefficients).
    pub fn add_pool_values(&mut self, values: &[R]) -> Result<Span, Error> {
        let full = Error::CapacityExceeded {
            what: "values in the term pool",
            capacity: POOL,
        };
        let start = u16::try_from(self.pool.len()).map_err(|_| full)?;
        let len = u16::try_from(values.len()).map_err(|_| full)?;
        self.pool.extend_from_slice(values).map_err(|_| full)?;
        Ok(Span { start, len })
    }

    /// Adds an input variable and returns its index; refuses a pool term
    /// whose span is not in the pool.
    pub fn add_input(&mut self, variable: InputVariable<TERMS, R>) -> Result<u8, Error> {
        self.check_spans(&variable.terms)?;
        push_indexed(&mut self.inputs, variable, "input variables")
    }

    /// Adds an output variable and returns its index; refuses an integral
    /// defuzzifier without aggregation, and a pool term outside the pool.
    pub fn add_output(&mut self, variable: OutputVariable<TERMS, R>) -> Result<u8, Error> {
        if variable.defuzzifier.resolution().is_some() && variable.aggregation.is_none() {
            return Err(Error::MissingAggregation {
                output: self.outputs.len(),
            });
        }
        self.check_spans(&variable.terms)?;
        push_indexed(&mut self.outputs, variable, "output variables")
    }

    /// Adds a rule to the last block after checking that its antecedent is
    /// well formed, that every input, output and term it names exists, that
    /// the block has the operators the rule needs (a conjunction for `AND`,
    /// a disjunction for `OR`, an implication for a conclusion on an output
    /// with an integral defuzzifier), and that it concludes something.
    pub fn add_rule(&mut self, rule: Rule<TOKENS, CONCLUSIONS, R>) -> Result<(), Error> {
        let Some(block) = self.blocks.last() else {
            return Err(Error::CapacityExceeded {
                what: "rule blocks",
                capacity: BLOCKS,
            });
        };
        let operators = block.operators;
        if !rule.antecedent.is_well_formed() {
            return Err(if rule.antecedent.overflowed() {
                Error::CapacityExceeded {
                    what: "tokens in an antecedent",
                    capacity: TOKENS,
                }
            } else {
                Error::MalformedAntecedent
            });
        }
        for token in rule.antecedent.tokens() {
            match *token {
                Token::Is { input, term } => {
                    let variable = checked(&self.inputs, input, "input")?;
                    checked(&variable.terms, term, "input term")?;
                }
                Token::OutputIs { output, term } => {
                    let variable = checked(&self.outputs, output, "output")?;
                    checked(&variable.terms, term, "output term")?;
                }
                Token::Any { input } => {
                    checked(&self.inputs, input, "input")?;
                }
                Token::And if operators.conjunction.is_none() => {
                    return Err(Error::MissingOperator {
                        operator: "conjunction",
                    });
                }
                Token::Or if operators.disjunction.is_none() => {
                    return Err(Error::MissingOperator {
                        operator: "disjunction",
                    });
                }
                Token::Hedge(_) | Token::And | Token::Or => {}
            }
        }
        if rule.conclusions.is_empty() {
            return Err(Error::MissingConclusion);
        }
        for conclusion in &rule.conclusions {
            let output = checked(&self.outputs, conclusion.output, "output")?;
            checked(&output.terms, conclusion.term, "output term")?;
            if output.defuzzifier.resolution().is_some() && operators.implication.is_none() {
                return Err(Error::MissingOperator {
                    operator: "implication",
                });
            }
        }
        self.rules.push(rule).map_err(|_| Error::CapacityExceeded {
            what: "rules",
            capacity: RULES,
        })
    }

    /// The input variables.
    pub fn inputs(&self) -> &[InputVariable<TERMS, R>] {
        &self.inputs
    }

    /// The output variables.
    pub fn outputs(&self) -> &[OutputVariable<TERMS, R>] {
        &self.outputs
    }

    /// The rules, all blocks in order.
    pub fn rules(&self) -> &[Rule<TOKENS, CONCLUSIONS, R>] {
        &self.rules
    }

    /// The rule blocks.
    pub fn blocks(&self) -> &[RuleBlock] {
        &self.blocks
    }

    /// The rules of block `index` (empty for a block that does not exist).
    pub fn block_rules(&self, index: usize) -> &[Rule<TOKENS, CONCLUSIONS, R>] {
        let start = self
            .blocks
            .get(index)
            .map_or(0, |b| usize::from(b.first_rule));
        let end = self
            .blocks
            .get(index + 1)
            .map_or(self.rules.len(), |b| usize::from(b.first_rule));
        self.rules.get(start..end).unwrap_or(&[])
    }

    /// The operators of the first rule block (Zadeh's if there is none).
    pub fn operators(&self) -> Operators {
        self.blocks
            .first()
            .map_or_else(Operators::default, |b| b.operators)
    }

    /// The pool of [`Term::Discrete`] points and [`Term::Linear`] coefficients.
    pub fn pool(&self) -> &[R] {
        &self.pool
    }

    /// Evaluates the engine: `inputs` holds one value per input variable,
    /// `outputs` one [`Inference`] per output variable; on entry their values
    /// are the previous ones (read by outputs that lock the previous value;
    /// start from [`Inference::NONE`]), on return the new ones. The only
    /// error is a slice of the wrong length; every value, NaN and infinities
    /// included, gives a defined result (see the module docs). A
    /// [`Term::Function`] is NaN here (see [`Engine::evaluate_with`]).
    pub fn evaluate(&self, inputs: &[R], outputs: &mut [Inference<R>]) -> Result<(), Error> {
        self.evaluate_with(inputs, outputs, NoFunctions)
    }

    /// [`Engine::evaluate`] with `functions` evaluating the formulas of the
    /// [`Term::Function`] terms, and told each output's value as soon as it
    /// is set ([`Functions::defuzzified`]).
    pub fn evaluate_with<F: Functions<R>>(
        &self,
        inputs: &[R],
        outputs: &mut [Inference<R>],
        functions: F,
    ) -> Result<(), Error> {
        check_length("inputs", self.inputs.len(), inputs.len())?;
        check_length("outputs", self.outputs.len(), outputs.len())?;

        let mut values = [R::ZERO; IN];
        for ((value, &given), variable) in values.iter_mut().zip(inputs).zip(&self.inputs) {
            *value = variable.value_of(given);
        }
        let values = &values[..self.inputs.len()];
        let context = Context {
            pool: &self.pool,
            inputs: values,
            functions,
        };
        // Each input term's membership of its input's value, once: a term's
        // membership is the same number every time a rule reads it within
        // one evaluation (formulas see the previous evaluation's outputs
        // until the defuzzification below), and the rules of a controller
        // share their propositions (a one-input engine's rules all read the
        // same few terms).
        let mut memberships = [[R::NAN; TERMS]; IN];
        for ((row, variable), &x) in memberships.iter_mut().zip(&self.inputs).zip(values) {
            for (membership, term) in row.iter_mut().zip(&variable.terms) {
                *membership = term.membership_in(x, &context);
            }
        }

        // The rules fire in order; each conclusion's degree is kept for the
        // integral defuzzifiers, and each output's activation and term
        // groups are updated as fuzzylite's fuzzy output would be.
        // How each output's activations combine, looked up once.
        let mut groupings = [SNorm::UnboundedSum; OUT];
        for (grouping, variable) in groupings.iter_mut().zip(&self.outputs) {
            *grouping = variable.aggregation.unwrap_or(SNorm::UnboundedSum);
        }
        let mut degrees = [[R::ZERO; CONCLUSIONS]; RULES];
        let mut state = Activations {
            activation: [R::ZERO; OUT],
            groups: [[None::<R>; TERMS]; OUT],
        };
        for (block_index, block) in self.blocks.iter().enumerate() {
            let rules = self.block_rules(block_index);
            // A sub-slice, not `.skip()`: zipped slices compile to plain
            // indexing (`skip` cost 17 instructions a rule on the robot).
            let block_degrees = degrees.get_mut(usize::from(block.first_rule)..);
            for (rule, degrees) in rules.iter().zip(block_degrees.unwrap_or(&mut [])) {
                let antecedent = Self::antecedent_degree(
                    &rule.antecedent,
                    &memberships,
                    &state,
                    block.operators,
                );
                let mut raw = rule.weight * antecedent;
                for (conclusion, degree) in rule.conclusions.iter().zip(degrees.iter_mut()) {
                    raw = conclusion.hedges.iter().rev().fold(raw, |d, h| h.apply(d));
                    *degree = activation_degree(raw);
                    Self::activate(&mut state, &groupings, conclusion, *degree);
                }
            }
        }

        for (index, (variable, out)) in self.outputs.iter().zip(outputs.iter_mut()).enumerate() {
            let raw = self.defuzzify(index, variable, &degrees, &state, &context);
            let value = if raw.is_nan() && variable.lock_previous {
                out.value
            } else {
                raw
            };
            let value = if value.is_nan() {
                variable.default_value
            } else {
                value
            };
            let value = if variable.lock_range {
                clip(value, variable.minimum, variable.maximum)
            } else {
                value
            };
            let activation = state.activation.get(index).copied().unwrap_or(R::ZERO);
            *out = Inference { value, activation };
            context.functions.defuzzified(index, value);
        }
        Ok(())
    }

    /// Records that `conclusion` activated its term with `degree`.
    fn activate(
        state: &mut Activations<OUT, TERMS, R>,
        groupings: &[SNorm; OUT],
        conclusion: &Conclusion,
        degree: R,
    ) {
        let output = usize::from(conclusion.output);
        let grouping = groupings
            .get(output)
            .copied()
            .unwrap_or(SNorm::UnboundedSum);
        if let Some(activation) = state.activation.get_mut(output) {
            *activation = grouping.compute(*activation, degree);
        }
        let group = state
            .groups
            .get_mut(output)
            .and_then(|terms| terms.get_mut(usize::from(conclusion.term)));
        if let Some(group) = group {
            *group = Some(match *group {
                None => degree,
                Some(sum) => activation_degree(grouping.compute(sum, degree)),
            });
        }
    }

    /// The degree of `antecedent`, reading each proposition `input is term`
    /// from `memberships` (by input, then term; NaN where none is).
    fn antecedent_degree(
        antecedent: &Antecedent<TOKENS>,
        memberships: &[[R; TERMS]; IN],
        state: &Activations<OUT, TERMS, R>,
        operators: Operators,
    ) -> R {
        let membership = |input: u8, term: u8| {
            memberships
                .get(usize::from(input))
                .and_then(|terms| terms.get(usize::from(term)))
                .copied()
                .unwrap_or(R::NAN)
        };
        // One proposition (every rule of the robot's controllers): its
        // membership, which is what the stack below would leave.
        if let [Token::Is { input, term }] = *antecedent.tokens() {
            return membership(input, term);
        }
        let mut stack = [R::ZERO; TOKENS];
        let mut depth = 0usize;
        for token in antecedent.tokens() {
            let pushed = match *token {
                Token::Is { input, term } => Some(membership(input, term)),
                Token::OutputIs { output, term } => Some(
                    state
                        .groups
                        .get(usize::from(output))
                        .and_then(|terms| terms.get(usize::from(term)))
                        .map_or(R::ZERO, |group| group.unwrap_or(R::ZERO)),
                ),
                Token::Any { .. } => Some(R::ONE),
                Token::Hedge(hedge) => {
                    if let Some(top) = depth.checked_sub(1).and_then(|i| stack.get_mut(i)) {
                        *top = hedge.apply(*top);
                    }
                    None
                }
                Token::And | Token::Or => {
                    // add_rule checked the shape, so both operands exist.
                    let Some([a, b]) = depth
                        .checked_sub(2)
                        .and_then(|i| stack.get_mut(i..depth))
                        .and_then(|pair| <&mut [R; 2]>::try_from(pair).ok())
                    else {
                        return R::NAN;
                    };
                    *a = if *token == Token::And {
                        operators.conjunction.map_or(R::NAN, |t| t.compute(*a, *b))
                    } else {
                        operators.disjunction.map_or(R::NAN, |s| s.compute(*a, *b))
                    };
                    depth -= 1;
                    None
                }
            };
            if let Some(degree) = pushed {
                if let Some(slot) = stack.get_mut(depth) {
                    *slot = degree;
                }
                depth += 1;
            }
        }
        match depth {
            1 => stack.first().copied().unwrap_or(R::NAN),
            _ => R::NAN,
        }
    }

    /// One output's raw result (before previous value, default and range lock).
    fn defuzzify<F: Functions<R>>(
        &self,
        index: usize,
        variable: &OutputVariable<TERMS, R>,
        degrees: &[[R; CONCLUSIONS]; RULES],
        state: &Activations<OUT, TERMS, R>,
        context: &Context<'_, R, F>,
    ) -> R {
        let Some(groups) = state.groups.get(index) else {
            return R::NAN;
        };
        match variable.defuzzifier {
            Defuzzifier::WeightedAverage(weighting) | Defuzzifier::WeightedSum(weighting) => {
                let sum = matches!(variable.defuzzifier, Defuzzifier::WeightedSum(_));
                defuzzify::weighted(&variable.terms, groups, weighting, sum, context)
            }
            integral => {
                let grouping = variable.aggregation.unwrap_or(SNorm::UnboundedSum);
                let mu = |x: R| {
                    let mut y = R::ZERO;
                    for (block_index, block) in self.blocks.iter().enumerate() {
                        let implication = block.operators.implication;
                        let rules = self.block_rules(block_index);
                        let block_degrees = degrees.get(usize::from(block.first_rule)..);
                        for (rule, degrees) in rules.iter().zip(block_degrees.unwrap_or(&[])) {
                            for (conclusion, &degree) in rule.conclusions.iter().zip(degrees) {
                                if usize::from(conclusion.output) != index {
                                    continue;
                                }
                                let term = variable.terms.get(usize::from(conclusion.term));
                                let mu = term.map_or(R::NAN, |t| t.membership_in(x, context));
                                let activated =
                                    implication.map_or(R::NAN, |t| t.compute(degree, mu));
                                y = grouping.compute(y, activated);
                            }
                        }
                    }
                    y
                };
                defuzzify::integral(integral, &mu, variable.minimum, variable.maximum)
            }
        }
    }

    fn check_spans(&self, terms: &[Term<R>]) -> Result<(), Error> {
        for span in terms.iter().filter_map(Term::span) {
            if span.of(&self.pool).is_none() {
                return Err(Error::UnknownReference {
                    what: "value of the term pool",
                    index: usize::from(span.start) + usize::from(span.len),
                    available: self.pool.len(),
                });
            }
        }
        Ok(())
    }
}

/// The degree with which a rule activates its term: fuzzylite's
/// `Activated.degree`, which reads NaN and -inf as 0 and +inf as 1.
fn activation_degree<R: Real>(degree: R) -> R {
    if degree.is_nan() || degree == R::NEG_INFINITY {
        R::ZERO
    } else if degree == R::INFINITY {
        R::ONE
    } else {
        degree
    }
}

fn check_length(what: &'static str, expected: usize, found: usize) -> Result<(), Error> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::WrongLength {
            what,
            expected,
            found,
        })
    }
}

fn checked<'a, T>(items: &'a [T], index: u8, what: &'static str) -> Result<&'a T, Error> {
    items
        .get(usize::from(index))
        .ok_or(Error::UnknownReference {
            what,
            index: usize::from(index),
            available: items.len(),
        })
}

/// Pushes onto a fixed-capacity vector and returns the new item's index,
/// which always fits a `u8` (capacities above 256 are refused).
fn push_indexed<T, const N: usize>(
    items: &mut Vec<T, N>,
    item: T,
    what: &'static str,
) -> Result<u8, Error> {
    let full = Error::CapacityExceeded {
        what,
        capacity: N.min(256),
    };
    let index = u8::try_from(items.len()).map_err(|_| full)?;
    items.push(item).map_err(|_| full)?;
    Ok(index)
}
