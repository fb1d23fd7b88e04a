//! The text of one rule, `if ANTECEDENT then CONSEQUENT [with WEIGHT]`, read
//! into a fuzzy-nostd rule and printed back.
//!
//! The antecedent is infix: propositions `variable is [hedges] term` (or
//! `variable is [hedges] any`) joined by `and` (binding tighter) and `or`,
//! both left-associative, with parentheses; as fuzzylite's
//! `Function.infix_to_postfix` reads it.

use fuzzy_nostd::Real;
use fuzzy_nostd::engine::{Antecedent, CONCLUSION_HEDGES, Conclusion, Rule, Token};
use fuzzy_nostd::hedge::Hedge;

use crate::FllError;
use crate::model::{CONCLUSIONS, HostRule, Names, TOKENS, VariableNames};
use crate::vocabulary::number;

/// Reads the text of a rule (without the `rule:` key) on line `line`.
pub fn parse<R: Real>(text: &str, names: &Names, line: usize) -> Result<HostRule<R>, FllError> {
    let syntax = |message: String| FllError::Syntax { line, message };
    let spaced = text.replace('(', " ( ").replace(')', " ) ");
    let words: Vec<&str> = spaced.split_whitespace().collect();
    if words.first() != Some(&"if") {
        return Err(syntax(format!("a rule starts with `if`: `{text}`")));
    }
    let then = words
        .iter()
        .position(|w| *w == "then")
        .ok_or_else(|| syntax(format!("a rule needs `then`: `{text}`")))?;
    let with = words
        .iter()
        .position(|w| *w == "with")
        .filter(|&w| w > then);
    let antecedent_words = &words[1..then];
    let consequent_words = &words[then + 1..with.unwrap_or(words.len())];
    let weight = match with {
        None => R::ONE,
        Some(w) => match &words[w + 1..] {
            [weight] => crate::vocabulary::parse_number(weight)
                .ok_or_else(|| syntax(format!("the weight `{weight}` is not a number")))?,
            _ => return Err(syntax(format!("`with` takes one number: `{text}`"))),
        },
    };
    if antecedent_words.is_empty() || consequent_words.is_empty() {
        return Err(syntax(format!(
            "a rule needs an antecedent and a consequent: `{text}`"
        )));
    }

    let mut parser = Parser {
        words: antecedent_words,
        position: 0,
        names,
        line,
    };
    let antecedent = parser.disjunction()?;
    if let Some(extra) = parser.peek() {
        return Err(syntax(format!(
            "unexpected `{extra}` in the antecedent of `{text}`"
        )));
    }
    if antecedent.overflowed() {
        return Err(FllError::Engine {
            line,
            source: fuzzy_nostd::Error::CapacityExceeded {
                what: "tokens in an antecedent",
                capacity: TOKENS,
            },
        });
    }
    let conclusions = consequent(consequent_words, names, line)?;
    let rule = Rule::with_conclusions(antecedent, conclusions).ok_or(FllError::Engine {
        line,
        source: fuzzy_nostd::Error::CapacityExceeded {
            what: "conclusions of a rule",
            capacity: CONCLUSIONS,
        },
    })?;
    Ok(rule.with_weight(weight))
}

/// A recursive-descent reader of the antecedent's words.
struct Parser<'a> {
    words: &'a [&'a str],
    position: usize,
    names: &'a Names,
    line: usize,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<&'a str> {
        self.words.get(self.position).copied()
    }

    fn next(&mut self) -> Result<&'a str, FllError> {
        let word = self
            .peek()
            .ok_or_else(|| self.error("the antecedent ends too early".into()))?;
        self.position += 1;
        Ok(word)
    }

    fn error(&self, message: String) -> FllError {
        FllError::Syntax {
            line: self.line,
            message,
        }
    }

    /// `conjunction (or conjunction)*`.
    fn disjunction(&mut self) -> Result<Antecedent<TOKENS>, FllError> {
        let mut left = self.conjunction()?;
        while self.peek() == Some("or") {
            self.position += 1;
            left = left.or(self.conjunction()?);
        }
        Ok(left)
    }

    /// `operand (and operand)*`.
    fn conjunction(&mut self) -> Result<Antecedent<TOKENS>, FllError> {
        let mut left = self.operand()?;
        while self.peek() == Some("and") {
            self.position += 1;
            left = left.and(self.operand()?);
        }
        Ok(left)
    }

    /// `( disjunction )` or a proposition.
    fn operand(&mut self) -> Result<Antecedent<TOKENS>, FllError> {
        if self.peek() == Some("(") {
            self.position += 1;
            let inner = self.disjunction()?;
            if self.next()? != ")" {
                return Err(self.error("expected `)`".into()));
            }
            return Ok(inner);
        }
        self.proposition()
    }

    /// `variable is [hedges] (term | any)`.
    fn proposition(&mut self) -> Result<Antecedent<TOKENS>, FllError> {
        let name = self.next()?;
        let (variable, index, output) = find_variable(self.names, name)
            .ok_or_else(|| self.error(format!("`{name}` is not a variable")))?;
        if self.next()? != "is" {
            return Err(self.error(format!("expected `is` after `{name}`")));
        }
        let mut hedges = Vec::new();
        let proposition = loop {
            let word = self.next()?;
            match Hedge::from_name(word) {
                Some(Hedge::Any) if output => {
                    return Err(FllError::Unsupported {
                        line: self.line,
                        construct: format!("{name} is any (on an output variable)"),
                        supported: "`any` on input variables".into(),
                    });
                }
                Some(Hedge::Any) => break Token::Any { input: index },
                Some(hedge) => hedges.push(hedge),
                None => {
                    let term = term_index(variable, word).ok_or_else(|| {
                        self.error(format!(
                            "`{word}` is neither a hedge nor a term of `{name}`"
                        ))
                    })?;
                    break if output {
                        Token::OutputIs {
                            output: index,
                            term,
                        }
                    } else {
                        Token::Is { input: index, term }
                    };
                }
            }
        };
        Ok(hedges
            .into_iter()
            .rev()
            .fold(Antecedent::token(proposition), Antecedent::hedge))
    }
}

/// `output is [hedges] term (and output is [hedges] term)*`.
fn consequent(words: &[&str], names: &Names, line: usize) -> Result<Vec<Conclusion>, FllError> {
    let error = |message: String| FllError::Syntax { line, message };
    let mut conclusions = Vec::new();
    for part in words.split(|w| *w == "and") {
        let [name, "is", rest @ .., term] = part else {
            return Err(error(format!(
                "expected `output is [hedges] term` in the consequent, found `{}`",
                part.join(" ")
            )));
        };
        let Some((variable, output)) = last_named(&names.outputs, name) else {
            return Err(error(format!("`{name}` is not an output variable")));
        };
        let term = term_index(variable, term)
            .ok_or_else(|| error(format!("`{term}` is not a term of `{name}`")))?;
        let mut conclusion = Conclusion::new(output, term);
        for word in rest {
            let hedge = Hedge::from_name(word)
                .filter(|h| *h != Hedge::Any)
                .ok_or_else(|| error(format!("`{word}` is not a hedge of the consequent")))?;
            conclusion
                .hedges
                .push(hedge)
                .map_err(|_| FllError::Engine {
                    line,
                    source: fuzzy_nostd::Error::CapacityExceeded {
                        what: "hedges of a conclusion",
                        capacity: CONCLUSION_HEDGES,
                    },
                })?;
        }
        conclusions.push(conclusion);
    }
    Ok(conclusions)
}

/// The variable called `name` and its index, and whether it is an output.
/// As in fuzzylite (a dictionary over inputs then outputs), the last
/// variable of that name wins, outputs after inputs.
fn find_variable<'a>(names: &'a Names, name: &str) -> Option<(&'a VariableNames, u8, bool)> {
    last_named(&names.outputs, name)
        .map(|(v, i)| (v, i, true))
        .or_else(|| last_named(&names.inputs, name).map(|(v, i)| (v, i, false)))
}

/// The last variable called `name` in `list`, and its index.
fn last_named<'a>(list: &'a [VariableNames], name: &str) -> Option<(&'a VariableNames, u8)> {
    let index = list.iter().rposition(|v| v.name == name)?;
    Some((&list[index], index as u8))
}

/// The index of the term called `name`: the last of that name, as fuzzylite
/// resolves duplicates (its examples have some, e.g. `juggler.fll`).
fn term_index(variable: &VariableNames, name: &str) -> Option<u8> {
    variable
        .terms
        .iter()
        .rposition(|t| t == name)
        .map(|i| i as u8)
}

/// An antecedent being printed: a proposition still open to hedges, or a
/// compound expression with the precedence of its operator.
enum Printed {
    Proposition {
        variable: String,
        hedges: Vec<&'static str>,
        term: String,
    },
    Compound {
        text: String,
        /// 1 for `or`, 2 for `and`.
        precedence: u8,
    },
}

impl Printed {
    fn text(self, parent: u8, right: bool) -> String {
        match self {
            Printed::Proposition {
                variable,
                hedges,
                term,
            } => {
                let mut words = vec![variable, "is".to_owned()];
                words.extend(hedges.iter().map(|h| (*h).to_owned()));
                if !term.is_empty() {
                    words.push(term);
                }
                words.join(" ")
            }
            Printed::Compound { text, precedence } => {
                if precedence < parent || (right && precedence == parent) {
                    format!("({text})")
                } else {
                    text
                }
            }
        }
    }
}

/// Prints a rule as FLL (without the `rule:` key).
pub fn print<R: Real>(rule: &HostRule<R>, names: &Names) -> Result<String, FllError> {
    let missing = |what: &str| FllError::NotExpressible {
        what: format!("a rule refers to a {what} that has no name"),
    };
    let input = |i: u8| {
        names
            .inputs
            .get(usize::from(i))
            .ok_or_else(|| missing("input"))
    };
    let output = |i: u8| {
        names
            .outputs
            .get(usize::from(i))
            .ok_or_else(|| missing("output"))
    };
    let term = |v: &VariableNames, t: u8| {
        v.terms
            .get(usize::from(t))
            .cloned()
            .ok_or_else(|| missing("term"))
    };

    let mut stack: Vec<Printed> = Vec::new();
    for token in rule.antecedent.tokens() {
        match *token {
            Token::Is { input: i, term: t } => {
                let v = input(i)?;
                stack.push(Printed::Proposition {
                    variable: v.name.clone(),
                    hedges: Vec::new(),
                    term: term(v, t)?,
                });
            }
            Token::OutputIs { output: o, term: t } => {
                let v = output(o)?;
                stack.push(Printed::Proposition {
                    variable: v.name.clone(),
                    hedges: Vec::new(),
                    term: term(v, t)?,
                });
            }
            Token::Any { input: i } => stack.push(Printed::Proposition {
                variable: input(i)?.name.clone(),
                hedges: vec!["any"],
                term: String::new(),
            }),
            Token::Hedge(hedge) => match stack.last_mut() {
                Some(Printed::Proposition { hedges, .. }) => hedges.insert(0, hedge.name()),
                _ => {
                    return Err(FllError::NotExpressible {
                        what: format!("the hedge `{}` over a compound expression", hedge.name()),
                    });
                }
            },
            Token::And | Token::Or => {
                let (word, precedence) = if *token == Token::And {
                    ("and", 2)
                } else {
                    ("or", 1)
                };
                let (Some(b), Some(a)) = (stack.pop(), stack.pop()) else {
                    return Err(FllError::NotExpressible {
                        what: "a malformed antecedent".into(),
                    });
                };
                let text = format!(
                    "{} {word} {}",
                    a.text(precedence, false),
                    b.text(precedence, true)
                );
                stack.push(Printed::Compound { text, precedence });
            }
            _ => {
                return Err(FllError::NotExpressible {
                    what: format!("the antecedent token {token:?}"),
                });
            }
        }
    }
    let antecedent = match (stack.pop(), stack.is_empty()) {
        (Some(top), true) => top.text(0, false),
        _ => {
            return Err(FllError::NotExpressible {
                what: "a malformed antecedent".into(),
            });
        }
    };

    let mut consequent = Vec::new();
    for conclusion in &rule.conclusions {
        let v = output(conclusion.output)?;
        let mut words = vec![v.name.clone(), "is".to_owned()];
        words.extend(conclusion.hedges.iter().map(|h| h.name().to_owned()));
        words.push(term(v, conclusion.term)?);
        consequent.push(words.join(" "));
    }
    let mut text = format!("if {antecedent} then {}", consequent.join(" and "));
    if rule.weight != R::ONE {
        text.push_str(&format!(" with {}", number(rule.weight)));
    }
    Ok(text)
}
