//! A fixed-capacity fuzzy inference engine: Mamdani and zero-order
//! Takagi-Sugeno, with fuzzylite's semantics.
//!
//! An [`Engine`] holds input variables, output variables and one block of
//! rules. Capacities are const generics, as in `heapless`: nothing allocates,
//! and adding past a capacity returns [`Error::CapacityExceeded`]. Every
//! reference in a rule is checked when the rule is added, so
//! [`Engine::evaluate`] cannot meet a dangling index.
//!
//! # How one evaluation goes (fuzzylite's `Engine.process`)
//!
//! 1. Each input value is clipped to its range if the variable locks it.
//! 2. Each rule's degree is `weight * antecedent`, where a proposition
//!    `input is term` is the term's membership of the input value, `AND` is the
//!    conjunction T-norm, `OR` the disjunction S-norm and `NOT d` is `1 - d`.
//! 3. Each output is defuzzified from the rules that conclude on it:
//!    - [`Defuzzifier::Centroid`]: the fuzzy output
//!      `mu(x) = S_r implication(degree_r, term_r(x))` (S = the output's
//!      aggregation, starting from 0) is sampled at the midpoints of
//!      `resolution` equal divisions of the output range, and the result is
//!      `sum(x mu(x)) / sum(mu(x))`;
//!    - [`Defuzzifier::WeightedAverage`] / [`Defuzzifier::WeightedSum`]
//!      (Takagi-Sugeno): the degrees of rules concluding on the same term are
//!      aggregated (with the output's aggregation, or a plain sum when it has
//!      none, as fuzzylite 8 does), then `sum(w z) / sum(w)` or `sum(w z)`,
//!      where `z` is the term's value at `w` (a [`Term::Constant`]'s value).
//! 4. A result that is NaN is replaced by the output's `default_value` (which
//!    may itself be NaN, fuzzylite's default), then clipped to the range if
//!    the output locks it.
//!
//! # NaN and "no rule fires"
//!
//! A NaN input makes the propositions on it NaN, and a rule whose degree is
//! NaN does not fire: like fuzzylite, the degree with which a rule activates
//! its term is the antecedent's degree with NaN and -inf read as 0 and +inf
//! read as 1. When no rule fires (all degrees 0) the centroid and the weighted average
//! are `0 / 0`, NaN, and the output takes its default value; so does an
//! output that no rule concludes on. This is what fuzzylite returns in each
//! case, and `tests/fuzzylite.rs` checks it.

use heapless::Vec;

use crate::Error;
use crate::math::clip;
use crate::norm::{SNorm, TNorm};
use crate::term::Term;

/// The default capacity of a rule's antecedent, in tokens (one per
/// proposition and one per operator): enough for four propositions.
pub const DEFAULT_ANTECEDENT_TOKENS: usize = 8;

/// One token of an antecedent in postfix (reverse Polish) order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Token {
    /// `input is term`: pushes the term's membership of the input's value.
    Is {
        /// Index of the input variable.
        input: u8,
        /// Index of the term within that variable.
        term: u8,
    },
    /// `NOT`: replaces the top degree `d` by `1 - d`.
    Not,
    /// `AND`: combines the two top degrees with the conjunction T-norm.
    And,
    /// `OR`: combines the two top degrees with the disjunction S-norm.
    Or,
}

/// A rule's condition, an expression over propositions kept in postfix order
/// so that it evaluates with a fixed stack and no recursion.
///
/// Build it with [`Antecedent::is`] and the combinators; a combination that
/// would exceed the capacity `N` marks the antecedent as overflowed, and
/// [`Engine::add_rule`] then refuses it.
#[derive(Debug, Clone, PartialEq)]
pub struct Antecedent<const N: usize = DEFAULT_ANTECEDENT_TOKENS> {
    tokens: Vec<Token, N>,
    overflowed: bool,
}

impl<const N: usize> Antecedent<N> {
    /// The proposition `input is term`.
    pub fn is(input: u8, term: u8) -> Self {
        let mut tokens = Vec::new();
        let overflowed = tokens.push(Token::Is { input, term }).is_err();
        Antecedent { tokens, overflowed }
    }

    /// `self AND other`.
    pub fn and(self, other: Self) -> Self {
        self.combine(other, Token::And)
    }

    /// `self OR other`.
    pub fn or(self, other: Self) -> Self {
        self.combine(other, Token::Or)
    }

    /// `NOT self`.
    #[allow(clippy::should_implement_trait)] // `!` on a rule reads worse than `.not()`
    pub fn not(mut self) -> Self {
        self.overflowed |= self.tokens.push(Token::Not).is_err();
        self
    }

    /// The tokens, in postfix order.
    pub fn tokens(&self) -> &[Token] {
        &self.tokens
    }

    fn combine(mut self, other: Self, operator: Token) -> Self {
        self.overflowed |= other.overflowed;
        self.overflowed |= self.tokens.extend_from_slice(&other.tokens).is_err();
        self.overflowed |= self.tokens.push(operator).is_err();
        self
    }

    /// Whether the tokens form exactly one expression.
    fn is_well_formed(&self) -> bool {
        let mut depth: usize = 0;
        for token in &self.tokens {
            depth = match token {
                Token::Is { .. } => depth + 1,
                Token::Not if depth >= 1 => depth,
                Token::And | Token::Or if depth >= 2 => depth - 1,
                _ => return false,
            };
        }
        !self.overflowed && depth == 1
    }
}

/// A rule: `if antecedent then output is term`, with a weight.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule<const N: usize = DEFAULT_ANTECEDENT_TOKENS> {
    /// The condition.
    pub antecedent: Antecedent<N>,
    /// Index of the output variable the rule concludes on.
    pub output: u8,
    /// Index of the term of that output.
    pub term: u8,
    /// Multiplies the antecedent's degree (fuzzylite's `with w`); usually 1.
    pub weight: f32,
}

impl<const N: usize> Rule<N> {
    /// `if antecedent then output is term`, with weight 1.
    pub fn new(antecedent: Antecedent<N>, output: u8, term: u8) -> Self {
        Rule {
            antecedent,
            output,
            term,
            weight: 1.0,
        }
    }

    /// The same rule with another weight.
    pub fn with_weight(mut self, weight: f32) -> Self {
        self.weight = weight;
        self
    }
}

/// An input variable: a range and the terms that describe it.
#[derive(Debug, Clone, PartialEq)]
pub struct InputVariable<const T: usize> {
    /// Lower end of the range.
    pub minimum: f32,
    /// Upper end of the range.
    pub maximum: f32,
    /// Clip input values to the range before fuzzifying them.
    pub lock_range: bool,
    /// The terms, referred to by index in rules.
    pub terms: Vec<Term, T>,
}

impl<const T: usize> InputVariable<T> {
    /// A variable over `[minimum, maximum]` without terms and without range lock.
    pub const fn new(minimum: f32, maximum: f32) -> Self {
        InputVariable {
            minimum,
            maximum,
            lock_range: false,
            terms: Vec::new(),
        }
    }

    /// Adds a term and returns its index.
    pub fn add_term(&mut self, term: Term) -> Result<u8, Error> {
        push_indexed(&mut self.terms, term, "terms of a variable")
    }
}

/// How an output's fuzzy result becomes one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Defuzzifier {
    /// The centroid of the aggregated fuzzy set, sampled at `resolution`
    /// midpoints of the output range (fuzzylite's default resolution is 1000).
    Centroid {
        /// Number of divisions of the range.
        resolution: u16,
    },
    /// Takagi-Sugeno: `sum(w z) / sum(w)`.
    WeightedAverage,
    /// Takagi-Sugeno: `sum(w z)`.
    WeightedSum,
}

/// An output variable: a range, the terms rules conclude with, and how the
/// result is formed.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputVariable<const T: usize> {
    /// Lower end of the range (the centroid integrates from here).
    pub minimum: f32,
    /// Upper end of the range (the centroid integrates to here).
    pub maximum: f32,
    /// Clip the result to the range.
    pub lock_range: bool,
    /// The value when the result is NaN (no rule fired, or a NaN input); NaN
    /// keeps the NaN, as fuzzylite's default does.
    pub default_value: f32,
    /// How the result is formed.
    pub defuzzifier: Defuzzifier,
    /// How activated terms combine (required by [`Defuzzifier::Centroid`];
    /// for the weighted defuzzifiers `None` means a plain sum).
    pub aggregation: Option<SNorm>,
    /// The terms, referred to by index in rules.
    pub terms: Vec<Term, T>,
}

impl<const T: usize> OutputVariable<T> {
    /// An output over `[minimum, maximum]` with the given defuzzifier, no
    /// terms, NaN default, no aggregation and no range lock.
    pub const fn new(minimum: f32, maximum: f32, defuzzifier: Defuzzifier) -> Self {
        OutputVariable {
            minimum,
            maximum,
            lock_range: false,
            default_value: f32::NAN,
            defuzzifier,
            aggregation: None,
            terms: Vec::new(),
        }
    }

    /// Adds a term and returns its index.
    pub fn add_term(&mut self, term: Term) -> Result<u8, Error> {
        push_indexed(&mut self.terms, term, "terms of a variable")
    }
}

/// The operators of the rule block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Operators {
    /// AND.
    pub conjunction: TNorm,
    /// OR.
    pub disjunction: SNorm,
    /// How a rule's degree shapes its term in Mamdani inference.
    pub implication: TNorm,
}

impl Default for Operators {
    /// Zadeh's operators: minimum, maximum, minimum.
    fn default() -> Self {
        Operators {
            conjunction: TNorm::Minimum,
            disjunction: SNorm::Maximum,
            implication: TNorm::Minimum,
        }
    }
}

/// What the engine concluded for one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inference {
    /// The defuzzified value (after default and range lock).
    pub value: f32,
    /// How strongly the output's rules fired: their activation degrees
    /// combined with the output's aggregation (a plain sum when it has none);
    /// 0 when none fired.
    pub activation: f32,
}

impl Inference {
    /// An empty result, for initialising output buffers.
    pub const NONE: Inference = Inference {
        value: f32::NAN,
        activation: 0.0,
    };
}

/// A fuzzy inference engine with at most `IN` inputs, `OUT` outputs, `TERMS`
/// terms per variable, `RULES` rules and `TOKENS` tokens per antecedent.
#[derive(Debug, Clone, PartialEq)]
pub struct Engine<
    const IN: usize,
    const OUT: usize,
    const TERMS: usize,
    const RULES: usize,
    const TOKENS: usize = DEFAULT_ANTECEDENT_TOKENS,
> {
    inputs: Vec<InputVariable<TERMS>, IN>,
    outputs: Vec<OutputVariable<TERMS>, OUT>,
    rules: Vec<Rule<TOKENS>, RULES>,
    operators: Operators,
}

impl<const IN: usize, const OUT: usize, const TERMS: usize, const RULES: usize, const TOKENS: usize>
    Engine<IN, OUT, TERMS, RULES, TOKENS>
{
    /// An empty engine with the given operators.
    pub const fn new(operators: Operators) -> Self {
        Engine {
            inputs: Vec::new(),
            outputs: Vec::new(),
            rules: Vec::new(),
            operators,
        }
    }

    /// Adds an input variable and returns its index.
    pub fn add_input(&mut self, variable: InputVariable<TERMS>) -> Result<u8, Error> {
        push_indexed(&mut self.inputs, variable, "input variables")
    }

    /// Adds an output variable and returns its index; refuses a centroid
    /// output without aggregation.
    pub fn add_output(&mut self, variable: OutputVariable<TERMS>) -> Result<u8, Error> {
        if matches!(variable.defuzzifier, Defuzzifier::Centroid { .. })
            && variable.aggregation.is_none()
        {
            return Err(Error::MissingAggregation {
                output: self.outputs.len(),
            });
        }
        push_indexed(&mut self.outputs, variable, "output variables")
    }

    /// Adds a rule after checking that its antecedent is well formed and that
    /// every input, output and term it names exists.
    pub fn add_rule(&mut self, rule: Rule<TOKENS>) -> Result<(), Error> {
        if !rule.antecedent.is_well_formed() {
            return Err(if rule.antecedent.overflowed {
                Error::CapacityExceeded {
                    what: "tokens in an antecedent",
                    capacity: TOKENS,
                }
            } else {
                Error::MalformedAntecedent
            });
        }
        for token in rule.antecedent.tokens() {
            if let Token::Is { input, term } = *token {
                let variable = checked(&self.inputs, input, "input")?;
                checked(&variable.terms, term, "input term")?;
            }
        }
        let output = checked(&self.outputs, rule.output, "output")?;
        checked(&output.terms, rule.term, "output term")?;
        self.rules.push(rule).map_err(|_| Error::CapacityExceeded {
            what: "rules",
            capacity: RULES,
        })
    }

    /// The input variables.
    pub fn inputs(&self) -> &[InputVariable<TERMS>] {
        &self.inputs
    }

    /// The output variables.
    pub fn outputs(&self) -> &[OutputVariable<TERMS>] {
        &self.outputs
    }

    /// The rules.
    pub fn rules(&self) -> &[Rule<TOKENS>] {
        &self.rules
    }

    /// The operators of the rule block.
    pub fn operators(&self) -> Operators {
        self.operators
    }

    /// Evaluates the engine: `inputs` holds one value per input variable,
    /// `outputs` receives one [`Inference`] per output variable. The only
    /// error is a slice of the wrong length; every value, NaN and infinities
    /// included, gives a defined result (see the module docs).
    pub fn evaluate(&self, inputs: &[f32], outputs: &mut [Inference]) -> Result<(), Error> {
        check_length("inputs", self.inputs.len(), inputs.len())?;
        check_length("outputs", self.outputs.len(), outputs.len())?;

        let mut values = [0.0f32; IN];
        for ((value, &given), variable) in values.iter_mut().zip(inputs).zip(&self.inputs) {
            *value = if variable.lock_range {
                clip(given, variable.minimum, variable.maximum)
            } else {
                given
            };
        }

        let mut degrees = [0.0f32; RULES];
        for (degree, rule) in degrees.iter_mut().zip(&self.rules) {
            *degree =
                activation_degree(rule.weight * self.antecedent_degree(&rule.antecedent, &values));
        }
        let degrees = &degrees[..self.rules.len()];

        // One pass over the rules: each output's activation, and the degree of
        // each of its terms, aggregated in rule order (fuzzylite's grouping).
        let mut activations = [0.0f32; OUT];
        let mut groups = [[None::<f32>; TERMS]; OUT];
        for (rule, &degree) in self.rules.iter().zip(degrees) {
            let output = usize::from(rule.output);
            let grouping = self
                .outputs
                .get(output)
                .and_then(|variable| variable.aggregation)
                .unwrap_or(SNorm::UnboundedSum);
            if let Some(activation) = activations.get_mut(output) {
                *activation = grouping.compute(*activation, degree);
            }
            let group = groups
                .get_mut(output)
                .and_then(|terms| terms.get_mut(usize::from(rule.term)));
            if let Some(group) = group {
                *group = Some(match *group {
                    None => degree,
                    Some(sum) => activation_degree(grouping.compute(sum, degree)),
                });
            }
        }

        let per_output = self.outputs.iter().zip(activations).zip(&groups);
        for (index, (((variable, activation), groups), out)) in
            per_output.zip(outputs.iter_mut()).enumerate()
        {
            *out = self.defuzzify(index as u8, variable, degrees, activation, groups);
        }
        Ok(())
    }

    fn antecedent_degree(&self, antecedent: &Antecedent<TOKENS>, values: &[f32; IN]) -> f32 {
        let mut stack = [0.0f32; TOKENS];
        let mut depth = 0usize;
        for token in antecedent.tokens() {
            match *token {
                Token::Is { input, term } => {
                    let degree = self
                        .inputs
                        .get(usize::from(input))
                        .and_then(|variable| variable.terms.get(usize::from(term)))
                        .zip(values.get(usize::from(input)))
                        .map_or(f32::NAN, |(term, &x)| term.membership(x));
                    if let Some(slot) = stack.get_mut(depth) {
                        *slot = degree;
                    }
                    depth += 1;
                }
                Token::Not => {
                    if let Some(top) = depth.checked_sub(1).and_then(|i| stack.get_mut(i)) {
                        *top = 1.0 - *top;
                    }
                }
                Token::And | Token::Or => {
                    // add_rule checked the shape, so both operands exist.
                    let Some([a, b]) = depth
                        .checked_sub(2)
                        .and_then(|i| stack.get_mut(i..depth))
                        .and_then(|pair| <&mut [f32; 2]>::try_from(pair).ok())
                    else {
                        return f32::NAN;
                    };
                    *a = if *token == Token::And {
                        self.operators.conjunction.compute(*a, *b)
                    } else {
                        self.operators.disjunction.compute(*a, *b)
                    };
                    depth -= 1;
                }
            }
        }
        match depth {
            1 => stack.first().copied().unwrap_or(f32::NAN),
            _ => f32::NAN,
        }
    }

    /// One output's result from the rule degrees, its activation and the
    /// aggregated degree of each of its terms (`None`: no rule concludes on it).
    fn defuzzify(
        &self,
        index: u8,
        variable: &OutputVariable<TERMS>,
        degrees: &[f32],
        activation: f32,
        groups: &[Option<f32>; TERMS],
    ) -> Inference {
        let grouping = variable.aggregation.unwrap_or(SNorm::UnboundedSum);

        let raw = match variable.defuzzifier {
            Defuzzifier::Centroid { resolution } => {
                let implication = self.operators.implication;
                let concluding = self.rules.iter().zip(degrees);
                let concluding = concluding.filter(|(rule, _)| rule.output == index);
                let membership = |x: f32| {
                    concluding.clone().fold(0.0, |y, (rule, &degree)| {
                        let term = variable.terms.get(usize::from(rule.term));
                        let mu = term.map_or(f32::NAN, |term| term.membership(x));
                        grouping.compute(y, implication.compute(degree, mu))
                    })
                };
                centroid(membership, variable.minimum, variable.maximum, resolution)
            }
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum => {
                // fuzzylite: 0 when some rule concludes here, NaN when none does.
                let mut weighted_sum = if groups.iter().any(Option::is_some) {
                    0.0
                } else {
                    f32::NAN
                };
                let mut weights = 0.0f32;
                for (term, group) in variable.terms.iter().zip(groups) {
                    if let Some(w) = *group {
                        weighted_sum += w * term.membership(w);
                        weights += w;
                    }
                }
                if variable.defuzzifier == Defuzzifier::WeightedAverage {
                    weighted_sum / weights
                } else {
                    weighted_sum
                }
            }
        };

        let value = if raw.is_nan() {
            variable.default_value
        } else {
            raw
        };
        let value = if variable.lock_range {
            clip(value, variable.minimum, variable.maximum)
        } else {
            value
        };
        Inference { value, activation }
    }
}

/// The degree with which a rule activates its term: fuzzylite's
/// `Activated.degree`, which reads NaN and -inf as 0 and +inf as 1.
fn activation_degree(degree: f32) -> f32 {
    if degree.is_nan() || degree == f32::NEG_INFINITY {
        0.0
    } else if degree == f32::INFINITY {
        1.0
    } else {
        degree
    }
}

/// fuzzylite's `Centroid`: the midpoint rule over `resolution` divisions.
fn centroid(membership: impl Fn(f32) -> f32, minimum: f32, maximum: f32, resolution: u16) -> f32 {
    let dx = (maximum - minimum) / f32::from(resolution);
    let mut area = 0.0f32;
    let mut moment = 0.0f32;
    for i in 0..resolution {
        let x = minimum + (f32::from(i) + 0.5) * dx;
        let y = membership(x);
        area += y;
        moment += x * y;
    }
    moment / area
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
