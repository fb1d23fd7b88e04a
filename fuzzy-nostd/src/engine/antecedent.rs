//! A rule's condition, kept in postfix order so that it evaluates with a
//! fixed stack and no recursion.

use heapless::Vec;

use crate::hedge::Hedge;

/// The default capacity of a rule's antecedent, in tokens (one per
/// proposition, hedge and operator): enough for four propositions.
pub const DEFAULT_ANTECEDENT_TOKENS: usize = 8;

/// One token of an antecedent in postfix (reverse Polish) order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Token {
    /// `input is term`: pushes the term's membership of the input's value.
    Is {
        /// Index of the input variable.
        input: u8,
        /// Index of the term within that variable.
        term: u8,
    },
    /// `output is term` (a chained engine): pushes the degree to which the
    /// rules evaluated so far activated that term of the output (fuzzylite's
    /// `Aggregated.activation_degree`), 0 if none did.
    OutputIs {
        /// Index of the output variable.
        output: u8,
        /// Index of the term within that variable.
        term: u8,
    },
    /// `input is any`: pushes 1.
    Any {
        /// Index of the input variable (kept for printing the rule).
        input: u8,
    },
    /// A hedge (`not`, `very`, ...): replaces the top degree `d` by `hedge(d)`.
    Hedge(Hedge),
    /// `AND`: combines the two top degrees with the conjunction T-norm.
    And,
    /// `OR`: combines the two top degrees with the disjunction S-norm.
    Or,
}

/// A rule's condition, an expression over propositions in postfix order.
///
/// Build it with [`Antecedent::is`] and the combinators; a combination that
/// would exceed the capacity `N` marks the antecedent as overflowed, and
/// [`super::Engine::add_rule`] then refuses it.
#[derive(Debug, Clone, PartialEq)]
pub struct Antecedent<const N: usize = DEFAULT_ANTECEDENT_TOKENS> {
    tokens: Vec<Token, N>,
    overflowed: bool,
}

impl<const N: usize> Antecedent<N> {
    /// The proposition `input is term`.
    pub fn is(input: u8, term: u8) -> Self {
        Self::token(Token::Is { input, term })
    }

    /// An antecedent of one token (a proposition: `Is`, `OutputIs`, `Any`).
    pub fn token(token: Token) -> Self {
        let mut tokens = Vec::new();
        let overflowed = tokens.push(token).is_err();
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

    /// `NOT self`: the `not` hedge, `1 - d`.
    #[allow(clippy::should_implement_trait)] // `!` on a rule reads worse than `.not()`
    pub fn not(self) -> Self {
        self.hedge(Hedge::Not)
    }

    /// `hedge self`.
    pub fn hedge(mut self, hedge: Hedge) -> Self {
        self.overflowed |= self.tokens.push(Token::Hedge(hedge)).is_err();
        self
    }

    /// The tokens, in postfix order.
    pub fn tokens(&self) -> &[Token] {
        &self.tokens
    }

    /// Whether a combination ran past the capacity `N`.
    pub fn overflowed(&self) -> bool {
        self.overflowed
    }

    fn combine(mut self, other: Self, operator: Token) -> Self {
        self.overflowed |= other.overflowed;
        self.overflowed |= self.tokens.extend_from_slice(&other.tokens).is_err();
        self.overflowed |= self.tokens.push(operator).is_err();
        self
    }

    /// Whether the tokens form exactly one expression.
    pub(crate) fn is_well_formed(&self) -> bool {
        let mut depth: usize = 0;
        for token in &self.tokens {
            depth = match token {
                Token::Is { .. } | Token::OutputIs { .. } | Token::Any { .. } => depth + 1,
                Token::Hedge(_) if depth >= 1 => depth,
                Token::And | Token::Or if depth >= 2 => depth - 1,
                _ => return false,
            };
        }
        !self.overflowed && depth == 1
    }
}
