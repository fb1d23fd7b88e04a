//! The real-robot loop: a robot over the serial link runs each trial (the
//! host uploads and starts it), and the measurement comes from elsewhere:
//! the robot's own report (`measure = "robot"`, which needs a robot with a
//! tracker, as the emulated bodies are), a person at the keyboard
//! (`"operator"`, [`crate::operator::Operator`]) or a command of yours
//! (`"tracker:COMMAND"`, [`crate::tracker::Tracker`]). The `measure` key (and
//! `gaitlab learn --measure`) picks it; it is valid only with
//! `real = "serial:PORT"`.
//!
//! **The fall rule.** The robot reports how a trial ended (completed, or
//! ended by its fall rule) and the measurement says what was seen. A trial
//! fell if either says so: a robot-reported fall with a typed position
//! scores 0 (the paper's fitness after a fall), and so does an `f` for a
//! trial the robot ran to its end (a fall its accelerometer missed).
//! Neither is dropped: the record keeps the measurement (`x_mm`, `y_mm`,
//! `goal_at_s`) and the robot's report (`robot`) side by side, and
//! `fell_at_s` is the robot's time of the fall when it reported one.

use fuzzy_nostd::Behaviour;

use crate::evaluator::{Evaluation, RobotReport};
use crate::operator::{Answer, evaluation};

/// How the trials of a robot over the serial link are measured (the
/// `measure` key, `--measure`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MeasureSpec {
    /// `robot`: the robot's own report (its tracker's end position).
    Robot,
    /// `operator`: a person types what was measured after each trial.
    Operator,
    /// `tracker:COMMAND`: a command of yours prints what it measured after
    /// each trial ([`crate::tracker`]).
    Tracker(String),
}

impl MeasureSpec {
    /// The values, as error messages list them.
    pub const EXPECTED: &'static str = "robot (the robot's own report), operator (you type \
        each measurement) or tracker:COMMAND (a command of yours prints it)";

    /// Parses `robot`, `operator` or `tracker:COMMAND`; the error names
    /// the expected values.
    pub fn parse(text: &str) -> Result<MeasureSpec, String> {
        match text {
            "robot" => Ok(MeasureSpec::Robot),
            "operator" => Ok(MeasureSpec::Operator),
            _ => match text.strip_prefix("tracker:") {
                Some("") => Err(format!("`{text}` needs a command after the colon")),
                Some(command) => Ok(MeasureSpec::Tracker(command.to_owned())),
                None => Err(format!(
                    "`{text}` is not a way to measure: expected {}",
                    Self::EXPECTED
                )),
            },
        }
    }
}

impl std::fmt::Display for MeasureSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeasureSpec::Robot => f.write_str("robot"),
            MeasureSpec::Operator => f.write_str("operator"),
            MeasureSpec::Tracker(command) => write!(f, "tracker:{command}"),
        }
    }
}

/// The evaluation of a trial the robot ran (`report`) and someone measured
/// (`answer`), by the fall rule of the module docs: the trial fell if the
/// robot or the measurement says so; both are kept in the record.
pub fn combine(
    behaviour: Behaviour,
    answer: Answer,
    report: RobotReport,
    trial_seconds: f32,
) -> Evaluation {
    let mut measured = evaluation(behaviour, answer, trial_seconds);
    if report.fell() {
        measured.fell = true;
        measured.fitness = 0.0;
        measured.record.fell_at_s = Some(report.seconds);
    }
    measured.record.duration_s = Some(report.seconds);
    measured.record.robot = Some(report);
    measured
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluator::RobotEnd;

    #[test]
    fn measure_values_parse_and_print_back() {
        for text in ["robot", "operator", "tracker:./measure.sh --cam 0"] {
            assert_eq!(MeasureSpec::parse(text).unwrap().to_string(), text);
        }
        assert_eq!(
            MeasureSpec::parse("tracker:echo 1 2"),
            Ok(MeasureSpec::Tracker("echo 1 2".into()))
        );
        let error = MeasureSpec::parse("bogus").unwrap_err();
        assert!(
            error.contains("`bogus`") && error.contains("robot") && error.contains("operator"),
            "{error}"
        );
        assert!(
            MeasureSpec::parse("tracker:")
                .unwrap_err()
                .contains("command")
        );
        assert!(MeasureSpec::parse("Operator").is_err());
    }

    fn report(end: RobotEnd, seconds: f32) -> RobotReport {
        RobotReport {
            end,
            ticks: (seconds * 80.0) as u32,
            seconds,
            x_mm: None,
            y_mm: None,
        }
    }

    #[test]
    fn a_fall_reported_by_either_side_is_a_fall_and_both_are_kept() {
        let walk = Behaviour::Walk;
        // Completed and measured: the measurement's fitness.
        let ran = report(RobotEnd::Completed, 20.0);
        let e = combine(walk, Answer::Position(412.0, -35.0), ran, 20.0);
        assert_eq!((e.fitness, e.fell), (377.0, false));
        assert_eq!(e.record.robot, Some(ran));
        assert_eq!((e.record.x_mm, e.record.fell_at_s), (Some(412.0), None));
        // The robot fell, the operator typed a position: a fall, the
        // position kept beside the robot's report.
        let fell = report(RobotEnd::Fell, 3.21);
        let e = combine(walk, Answer::Position(120.0, 4.0), fell, 20.0);
        assert_eq!((e.fitness, e.fell), (0.0, true));
        assert_eq!((e.record.x_mm, e.record.y_mm), (Some(120.0), Some(4.0)));
        assert_eq!(e.record.fell_at_s, Some(3.21));
        assert_eq!(e.record.robot, Some(fell));
        // The operator saw a fall the robot's rule missed: a fall.
        let e = combine(walk, Answer::Fell, ran, 20.0);
        assert_eq!((e.fitness, e.fell), (0.0, true));
        assert_eq!(e.record.robot.map(|r| r.end), Some(RobotEnd::Completed));
        // A kick: the goal time is the measurement's.
        let kick = report(RobotEnd::Completed, 10.0);
        let e = combine(Behaviour::Kick, Answer::Goal(4.0), kick, 10.0);
        assert_eq!((e.fitness, e.record.goal_at_s), (6000.0, Some(4.0)));
        let e = combine(Behaviour::Kick, Answer::Goal(4.0), fell, 10.0);
        assert_eq!(
            (e.fitness, e.fell, e.record.goal_at_s),
            (0.0, true, Some(4.0))
        );
    }

    #[test]
    fn the_report_in_words() {
        assert_eq!(
            report(RobotEnd::Completed, 20.0).describe(),
            "completed 1600 ticks (20.00 s)"
        );
        assert_eq!(
            report(RobotEnd::Fell, 3.21).describe(),
            "reports a fall at 3.21 s (256 ticks)"
        );
    }
}
