//! Real trials measured by a person: [`OperatorEvaluator`] writes each
//! candidate's parameter file, asks the operator to put it on the robot,
//! place the robot and press Enter, and then reads what was measured: for
//! walking the end position `x y` in mm, for kicking the time of the goal;
//! `f` for a fall. A wrong answer is explained and asked again.
//!
//! The asking is [`Operator`], shared with a robot over the serial link
//! whose trials a person measures (`gaitlab learn --real serial:PORT
//! --measure operator`, see [`crate::measure`]): there gaitlab uploads and
//! starts each trial, and the person only measures it.
//!
//! The input and output are any reader and writer, so that tests (and a
//! terminal) drive it alike.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use fuzzy_nostd::Behaviour;
use gaitlab_sim::{Settings, fitness};

use crate::HostError;
use crate::evaluator::{Candidate, Evaluation, Evaluator, TrialRecord};

/// The largest distance, in mm, that an answer may give (a walk of 20 s
/// covers a few metres at most; more is a typing mistake).
pub const MAX_DISTANCE_MM: f64 = 20_000.0;

/// What the operator measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    /// The robot fell.
    Fell,
    /// A walk ended at `(x, y)` mm (x forward, y to the left of the start).
    Position(f64, f64),
    /// A kick scored after this many seconds.
    Goal(f64),
    /// A kick scored no goal.
    NoGoal,
}

/// Parses the operator's answer for `behaviour`; the error says what is
/// expected. `trial_seconds` bounds the time of a goal.
pub fn parse_answer(
    behaviour: Behaviour,
    line: &str,
    trial_seconds: f32,
) -> Result<Answer, String> {
    let line = line.trim();
    if matches!(line.to_ascii_lowercase().as_str(), "f" | "fell") {
        return Ok(Answer::Fell);
    }
    let number = |s: &str| -> Result<f64, String> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{s}` is not a number"))
    };
    match behaviour {
        Behaviour::Walk => {
            let parts: Vec<&str> = line
                .split(|c: char| c.is_whitespace() || c == ',')
                .filter(|s| !s.is_empty())
                .collect();
            let [x, y] = parts[..] else {
                return Err("type the end position as two numbers `x y` in mm \
                            (for example `412 -35`), or `f` if it fell"
                    .to_owned());
            };
            let (x, y) = (number(x)?, number(y)?);
            if x.abs() > MAX_DISTANCE_MM || y.abs() > MAX_DISTANCE_MM {
                return Err(format!(
                    "{x} {y} mm is farther than {MAX_DISTANCE_MM} mm: positions are in mm"
                ));
            }
            Ok(Answer::Position(x, y))
        }
        Behaviour::Kick => {
            if matches!(line.to_ascii_lowercase().as_str(), "n" | "no" | "none") {
                return Ok(Answer::NoGoal);
            }
            let t = number(line).map_err(|e| {
                format!("{e}: type the time of the goal in s, `n` for no goal, or `f` if it fell")
            })?;
            if !(0.0..=f64::from(trial_seconds)).contains(&t) {
                return Err(format!(
                    "a goal comes between 0 and {trial_seconds} s after the start, not {t}"
                ));
            }
            Ok(Answer::Goal(t))
        }
    }
}

/// The evaluation of an answer (the paper's fitness: `x - |y|` in mm for
/// walking, the time left in ms after a goal for kicking, 0 after a fall).
pub fn evaluation(behaviour: Behaviour, answer: Answer, trial_seconds: f32) -> Evaluation {
    let (fell, x, y, goal) = match answer {
        Answer::Fell => (true, None, None, None),
        Answer::Position(x, y) => (false, Some(x), Some(y), None),
        Answer::Goal(t) => (false, None, None, Some(t as f32)),
        Answer::NoGoal => (false, None, None, None),
    };
    Evaluation {
        fitness: fitness(
            behaviour,
            fell.then_some(0.0),
            goal,
            x.unwrap_or(0.0),
            y.unwrap_or(0.0),
            trial_seconds,
        ),
        fell,
        record: TrialRecord {
            x_mm: x,
            y_mm: y,
            goal_at_s: goal,
            duration_s: Some(trial_seconds),
            ..TrialRecord::default()
        },
    }
}

/// Writes the parameter file of real trial `number` (point `x`) into `dir`
/// as `trial-NN.toml` (kept if it is already there with the same bytes, as
/// after a resume) and returns its path.
pub fn write_trial_params(
    behaviour: Behaviour,
    dir: &Path,
    number: usize,
    x: &[f64],
) -> Result<PathBuf, HostError> {
    let params = crate::run::param_file(behaviour, x)?;
    std::fs::create_dir_all(dir).map_err(|source| HostError::Io {
        action: "create trial folder",
        path: dir.to_owned(),
        source,
    })?;
    let path = dir.join(format!("trial-{number:02}.toml"));
    let text = params.to_toml();
    if std::fs::read_to_string(&path).is_ok_and(|old| old == text) {
        return Ok(path);
    }
    params.write(&path)?;
    Ok(path)
}

/// A person at the keyboard who answers for trials: the prompt and the
/// answer loop that [`OperatorEvaluator`] and a robot over the serial link
/// measured by hand (`--measure operator`) share. A wrong answer is
/// explained and asked again; the end of the input is an error that says
/// the trial is not recorded and runs again on `--resume`.
pub struct Operator<R, W> {
    input: R,
    output: W,
}

impl<R: BufRead, W: Write> Operator<R, W> {
    /// An operator answering on `input`, prompted on `output`.
    pub fn new(input: R, output: W) -> Self {
        Operator { input, output }
    }

    fn failed(message: String) -> HostError {
        HostError::Evaluator {
            evaluator: "operator".to_owned(),
            message,
        }
    }

    /// Writes `text` (a prompt or a note) and flushes it.
    pub fn say(&mut self, text: &str) -> Result<(), HostError> {
        self.output
            .write_all(text.as_bytes())
            .and_then(|()| self.output.flush())
            .map_err(|e| Self::failed(format!("cannot write the prompt: {e}")))
    }

    /// Reads one line (an answer, or Enter) for real trial `number`. The
    /// end of the input, or `q` (quit), is an error: the run stops, and the
    /// trial, not recorded, runs again on `--resume`.
    pub fn read_line(&mut self, number: usize) -> Result<String, HostError> {
        let mut line = String::new();
        let n = self
            .input
            .read_line(&mut line)
            .map_err(|e| Self::failed(format!("cannot read the answer: {e}")))?;
        if n == 0 {
            return Err(Self::failed(format!(
                "the input ended before real trial {number} was measured: nothing of it is \
                 recorded, and resuming the run (--resume) runs that trial again"
            )));
        }
        if matches!(line.trim().to_ascii_lowercase().as_str(), "q" | "quit") {
            return Err(Self::failed(format!(
                "you quit before real trial {number} was measured: nothing of it is \
                 recorded, and resuming the run (--resume) runs that trial again"
            )));
        }
        Ok(line)
    }

    /// Asks what real trial `number` of `behaviour` measured until the
    /// answer is valid ([`parse_answer`]; `trial_seconds` bounds a goal's
    /// time), and returns it.
    pub fn measure(
        &mut self,
        behaviour: Behaviour,
        number: usize,
        trial_seconds: f32,
    ) -> Result<Answer, HostError> {
        let question = match behaviour {
            Behaviour::Walk => {
                "  when it has stopped: its end position `x y` in mm (x forward, y to the \
                 left of the start), or `f` if it fell\n> "
            }
            Behaviour::Kick => {
                "  when it has stopped: the time of the goal in s after the start, `n` for \
                 no goal, or `f` if it fell\n> "
            }
        };
        loop {
            self.say(question)?;
            let line = self.read_line(number)?;
            match parse_answer(behaviour, &line, trial_seconds) {
                Ok(answer) => return Ok(answer),
                Err(problem) => self.say(&format!("  {problem}; again:\n"))?,
            }
        }
    }
}

/// Real trials run and measured by a person at the keyboard.
pub struct OperatorEvaluator<R, W> {
    behaviour: Behaviour,
    operator: Operator<R, W>,
    dir: PathBuf,
    done: usize,
    total: usize,
    trial_seconds: f32,
}

impl<R: BufRead, W: Write> OperatorEvaluator<R, W> {
    /// An operator answering on `input`, prompted on `output`. Each
    /// candidate's parameter file is written into `dir` as
    /// `trial-NN.toml`, NN counting from `done + 1` (trials already done)
    /// up to `total`.
    pub fn new(
        behaviour: Behaviour,
        input: R,
        output: W,
        dir: &Path,
        done: usize,
        total: usize,
    ) -> Self {
        OperatorEvaluator {
            behaviour,
            operator: Operator::new(input, output),
            dir: dir.to_owned(),
            done,
            total,
            trial_seconds: Settings::default().trial_seconds(behaviour),
        }
    }

    fn one(&mut self, candidate: &Candidate<'_>) -> Result<Evaluation, HostError> {
        let number = self.done + 1;
        let path = write_trial_params(self.behaviour, &self.dir, number, candidate.x)?;
        self.operator.say(&format!(
            "\nreal trial {number} of {}: parameter set {}\n  put it on the robot (gaitlab \
             robot --port PORT upload --slot 0 {}), place the robot on the start mark \
             facing +x, and press Enter; then run the trial (`q` or the end of the input \
             stops the run: nothing of this trial is recorded, and --resume asks for it \
             again)\n> ",
            self.total,
            path.display(),
            path.display()
        ))?;
        self.operator.read_line(number)?;
        let answer = self
            .operator
            .measure(self.behaviour, number, self.trial_seconds)?;
        let evaluation = evaluation(self.behaviour, answer, self.trial_seconds);
        self.operator
            .say(&format!("  recorded: fitness {:.1}\n", evaluation.fitness))?;
        self.done = number;
        Ok(evaluation)
    }
}

impl<R: BufRead, W: Write> Evaluator for OperatorEvaluator<R, W> {
    fn label(&self) -> String {
        "operator".to_owned()
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        batch.iter().map(|c| self.one(c)).collect()
    }

    fn batch_limit(&self) -> Option<usize> {
        Some(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_are_validated() {
        let walk = |s| parse_answer(Behaviour::Walk, s, 20.0);
        assert_eq!(walk("412 -35\n"), Ok(Answer::Position(412.0, -35.0)));
        assert_eq!(walk(" 12.5, 3 "), Ok(Answer::Position(12.5, 3.0)));
        assert_eq!(walk("F"), Ok(Answer::Fell));
        for bad in ["", "412", "1 2 3", "x y", "nan 3", "1e9 0", "inf 0"] {
            assert!(walk(bad).is_err(), "{bad}");
        }
        let kick = |s| parse_answer(Behaviour::Kick, s, 10.0);
        assert_eq!(kick("4.5"), Ok(Answer::Goal(4.5)));
        assert_eq!(kick("n"), Ok(Answer::NoGoal));
        assert_eq!(kick("f"), Ok(Answer::Fell));
        assert!(kick("11").is_err() && kick("-1").is_err() && kick("soon").is_err());
    }

    #[test]
    fn q_quits_and_says_how_to_go_on() {
        let mut operator = Operator::new(b"\n412\n Q \n".as_slice(), Vec::new());
        // Two wrong answers are asked again; `Q` quits.
        let error = operator.measure(Behaviour::Walk, 4, 20.0).unwrap_err();
        let error = error.to_string();
        assert!(
            error.contains("you quit before real trial 4") && error.contains("--resume"),
            "{error}"
        );
    }

    #[test]
    fn the_operator_is_asked_again_until_the_answer_is_valid() {
        let dir = std::env::temp_dir().join(format!("gaitlab-operator-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let input = b"\n412\n412 -35\n\nf\n".as_slice();
        let mut output = Vec::new();
        let mut operator = OperatorEvaluator::new(Behaviour::Walk, input, &mut output, &dir, 0, 2);
        let x = vec![0.5; Behaviour::Walk.schema().len()];
        let batch = [Candidate::new(&x, 1), Candidate::new(&x, 2)];
        let got = operator.evaluate(&batch).unwrap();
        assert_eq!(got[0].fitness, 412.0 - 35.0);
        assert!(!got[0].fell);
        assert_eq!(got[0].record.y_mm, Some(-35.0));
        assert!(got[1].fell && got[1].fitness == 0.0);
        let error = operator.evaluate(&batch[..1]).unwrap_err().to_string();
        assert!(error.contains("input ended"), "{error}");
        assert!(
            error.contains("real trial 3") && error.contains("--resume"),
            "{error}"
        );
        drop(operator);
        let prompts = String::from_utf8(output).unwrap();
        assert!(prompts.contains("real trial 1 of 2"), "{prompts}");
        assert!(prompts.contains("again"), "{prompts}");
        assert!(dir.join("trial-01.toml").is_file() && dir.join("trial-02.toml").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
