//! Real trials measured by an external command: [`TrackerEvaluator`] runs a
//! program of the user's for every real trial (a motion-capture or camera
//! tracker, or a script that drives the robot its own way) and reads what
//! it measured from its standard output, in the operator's words
//! ([`crate::operator::parse_answer`]): `x y` in mm for walking, the goal
//! time in s (or `n`) for kicking, `f` for a fall.
//!
//! The command runs with `sh -c`, its standard input closed, its standard
//! error passed through to the terminal, and these variables set:
//!
//! | variable | value |
//! |---|---|
//! | `GAITLAB_PARAMS` | the trial's parameter file (`trials/trial-NN.toml` in the run folder) |
//! | `GAITLAB_BEHAVIOUR` | `walk` or `kick` |
//! | `GAITLAB_TRIAL` | the trial's number, from 1 |
//! | `GAITLAB_SEED` | the trial's seed |
//! | `GAITLAB_SECONDS` | the trial's length in s |
//!
//! Measuring a robot's trials over the serial link (`--real serial:PORT
//! --measure tracker:COMMAND`), the command runs after the robot has run
//! the trial, with the robot's report in three more variables:
//! `GAITLAB_ROBOT_END` (`completed` or `fell`), `GAITLAB_ROBOT_TICKS` and
//! `GAITLAB_ROBOT_SECONDS` (see [`crate::measure`]).
//!
//! The last non-empty line it prints is the measurement. A command that
//! fails, prints no valid measurement or runs past [`TRACKER_TIMEOUT`] is
//! an error naming it and what it printed: nothing is recorded, and a
//! resumed run asks for the same trial again.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use fuzzy_nostd::Behaviour;
use gaitlab_sim::Settings;

use crate::HostError;
use crate::evaluator::{Candidate, Evaluation, Evaluator};
use crate::operator::{Answer, evaluation, parse_answer, write_trial_params};

/// The longest a tracker command may take for one trial.
pub const TRACKER_TIMEOUT: Duration = Duration::from_secs(600);

/// An external command that measures trials (see the module docs): the
/// running, the time limit and the reading of its answer, shared by
/// [`TrackerEvaluator`] and a robot over the serial link measured by a
/// tracker (`--measure tracker:COMMAND`, see [`crate::measure`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tracker {
    command: String,
    timeout: Duration,
}

/// One trial for a [`Tracker`] to measure: what its variables say.
#[derive(Debug, Clone, Copy)]
pub struct TrackerTrial<'a> {
    /// The behaviour (`GAITLAB_BEHAVIOUR`).
    pub behaviour: Behaviour,
    /// The real trial's number, from 1 (`GAITLAB_TRIAL`).
    pub number: usize,
    /// Its parameter file (`GAITLAB_PARAMS`).
    pub params: &'a Path,
    /// Its seed (`GAITLAB_SEED`).
    pub seed: u64,
    /// Its length in s (`GAITLAB_SECONDS`); it also bounds a goal's time.
    pub seconds: f32,
    /// Further variables (the robot's report after a trial over serial).
    pub env: &'a [(&'a str, String)],
}

impl Tracker {
    /// `command`, run with `sh -c`, at most [`TRACKER_TIMEOUT`] per trial.
    pub fn new(command: &str) -> Self {
        Tracker {
            command: command.to_owned(),
            timeout: TRACKER_TIMEOUT,
        }
    }

    /// The same tracker with another time limit per trial.
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// `tracker:COMMAND`.
    pub fn label(&self) -> String {
        format!("tracker:{}", self.command)
    }

    fn failed(&self, message: String) -> HostError {
        HostError::Evaluator {
            evaluator: self.label(),
            message,
        }
    }

    /// Runs the command for `trial` and reads its measurement (the last
    /// non-empty line of its output, [`parse_answer`]). A failure, a run past
    /// the time limit or no valid measurement is an error naming the trial.
    pub fn measure(&self, trial: &TrackerTrial<'_>) -> Result<Answer, HostError> {
        let number = trial.number;
        let mut command = Command::new("sh");
        command
            .arg("-c")
            .arg(&self.command)
            .env("GAITLAB_PARAMS", trial.params)
            .env("GAITLAB_BEHAVIOUR", trial.behaviour.name())
            .env("GAITLAB_TRIAL", number.to_string())
            .env("GAITLAB_SEED", trial.seed.to_string())
            .env("GAITLAB_SECONDS", trial.seconds.to_string());
        for (name, value) in trial.env {
            command.env(name, value);
        }
        let mut child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| self.failed(format!("cannot start `sh -c`: {e}")))?;
        // Read the output beside the wait, so a chatty command cannot fill
        // the pipe and stall.
        let mut stdout = child.stdout.take().expect("stdout is piped");
        let reader = std::thread::spawn(move || {
            let mut text = Vec::new();
            stdout.read_to_end(&mut text).map(|_| text)
        });
        let start = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) if start.elapsed() > self.timeout => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return Err(self.failed(format!(
                        "trial {number} ran past {} s and was stopped; nothing was recorded",
                        self.timeout.as_secs()
                    )));
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => return Err(self.failed(format!("cannot wait for it: {e}"))),
            }
        };
        let text = reader
            .join()
            .ok()
            .and_then(Result::ok)
            .map(|bytes| String::from_utf8_lossy(&bytes).into_owned())
            .unwrap_or_default();
        if !status.success() {
            return Err(self.failed(format!(
                "trial {number} ({}) failed with {status}; nothing was recorded",
                trial.params.display()
            )));
        }
        let last = text.lines().rev().find(|l| !l.trim().is_empty());
        let Some(last) = last else {
            return Err(self.failed(format!(
                "trial {number} printed no measurement: its last line must be `x y` (mm), \
                 a goal time, `n` or `f`"
            )));
        };
        parse_answer(trial.behaviour, last, trial.seconds)
            .map_err(|problem| self.failed(format!("trial {number} printed `{last}`: {problem}")))
    }
}

/// Real trials measured by an external command (see the module docs).
pub struct TrackerEvaluator {
    behaviour: Behaviour,
    tracker: Tracker,
    dir: PathBuf,
    done: usize,
}

impl TrackerEvaluator {
    /// Runs `command` for each trial; parameter files go into `dir`,
    /// numbered from `done + 1` (the trials already done).
    pub fn new(behaviour: Behaviour, command: &str, dir: &Path, done: usize) -> Self {
        TrackerEvaluator {
            behaviour,
            tracker: Tracker::new(command),
            dir: dir.to_owned(),
            done,
        }
    }

    /// The same evaluator with another time limit per trial.
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.tracker = self.tracker.with_timeout(timeout);
        self
    }

    fn one(&mut self, candidate: &Candidate<'_>) -> Result<Evaluation, HostError> {
        let number = self.done + 1;
        let path = write_trial_params(self.behaviour, &self.dir, number, candidate.x)?;
        let seconds = Settings::default().trial_seconds(self.behaviour);
        let answer = self.tracker.measure(&TrackerTrial {
            behaviour: self.behaviour,
            number,
            params: &path,
            seed: candidate.seed,
            seconds,
            env: &[],
        })?;
        self.done = number;
        Ok(evaluation(self.behaviour, answer, seconds))
    }
}

impl Evaluator for TrackerEvaluator {
    fn label(&self) -> String {
        self.tracker.label()
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        batch.iter().map(|c| self.one(c)).collect()
    }

    /// One trial at a time: each is journaled as soon as it is measured.
    fn batch_limit(&self) -> Option<usize> {
        Some(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("gaitlab-tracker-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn point() -> Vec<f64> {
        vec![0.5; Behaviour::Walk.schema().len()]
    }

    #[test]
    fn the_last_line_is_the_measurement_and_the_command_sees_the_trial() {
        let dir = scratch("ok");
        // Echo the variables, then measure: the position depends on the seed.
        let command = "echo \"params $GAITLAB_PARAMS trial $GAITLAB_TRIAL\"; \
                       test -f \"$GAITLAB_PARAMS\" || exit 3; \
                       echo \"$GAITLAB_SEED -20\"";
        let mut tracker = TrackerEvaluator::new(Behaviour::Walk, command, &dir, 4);
        let x = point();
        let got = tracker
            .evaluate(&[Candidate::new(&x, 300), Candidate::new(&x, 7)])
            .unwrap();
        assert_eq!(got[0].fitness, 300.0 - 20.0);
        assert_eq!(got[1].record.x_mm, Some(7.0));
        assert!(dir.join("trial-05.toml").is_file() && dir.join("trial-06.toml").is_file());
        assert_eq!(tracker.label(), format!("tracker:{command}"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_fall_is_a_fall() {
        let dir = scratch("fall");
        let mut tracker = TrackerEvaluator::new(Behaviour::Walk, "echo f", &dir, 0);
        let x = point();
        let got = tracker.evaluate(&[Candidate::new(&x, 1)]).unwrap();
        assert!(got[0].fell && got[0].fitness == 0.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failures_name_the_trial_and_record_nothing() {
        let dir = scratch("bad");
        let x = point();
        let candidate = [Candidate::new(&x, 1)];
        for (command, expected) in [
            ("exit 2", "failed with exit status: 2"),
            ("true", "printed no measurement"),
            ("echo 12", "printed `12`: type the end position"),
            ("echo '1e9 0'", "farther than"),
        ] {
            let mut tracker = TrackerEvaluator::new(Behaviour::Walk, command, &dir, 0);
            let error = tracker.evaluate(&candidate).unwrap_err().to_string();
            assert!(error.contains(expected), "{command}: {error}");
            assert!(error.contains("trial 1"), "{command}: {error}");
        }
        let mut slow = TrackerEvaluator::new(Behaviour::Walk, "sleep 5; echo 1 1", &dir, 0)
            .with_timeout(Duration::from_millis(200));
        let start = Instant::now();
        let error = slow.evaluate(&candidate).unwrap_err().to_string();
        assert!(error.contains("ran past"), "{error}");
        assert!(start.elapsed() < Duration::from_secs(3));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
