//! A trace made ready to be drawn: the robot that made it, the frame at any
//! time, and what the trial had scored by then.

use crate::RenderError;
use fuzzy_nostd::Behaviour;
use gaitlab_sim::{PlacedBox, RobotModel, Settings, Trace, TraceRow, fitness, pitch};

/// How a trial ended, as far as its trace tells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ending {
    /// The trace covers the whole trial.
    Completed,
    /// The trace stops early with the ball in the goal: a goal at this time (s).
    Goal(f32),
    /// The trace stops early otherwise: the robot fell at this time (s).
    Fell(f32),
}

/// A recorded trial and the robot description it is drawn with.
///
/// The behaviour is told by the trace: a trace with ball columns is a kick,
/// one without is a walk. A trace that stops before the trial's full length
/// (from the [`Settings`] it ran with) stopped because the ball went in (the
/// ball is then past the goal line) or because the robot fell, as a
/// simulated trial does.
#[derive(Debug, Clone)]
pub struct Replay<'a> {
    model: &'a RobotModel,
    trace: Trace,
    behaviour: Behaviour,
    trial_seconds: f32,
    goal_line: Option<f32>,
    ending: Ending,
}

/// What a trial had reached at one moment, for the label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    /// Elapsed time, in s.
    pub time_s: f32,
    /// The paper's fitness if the trial ended here (mm walking, ms kicking).
    pub fitness: f64,
    /// The trial's ending, once it has happened.
    pub ended: Option<Ending>,
}

impl<'a> Replay<'a> {
    /// A replay of `trace`, a trial run with `settings`, drawn with `model`;
    /// a trace without a single tick is refused.
    pub fn new(
        model: &'a RobotModel,
        trace: Trace,
        settings: &Settings,
    ) -> Result<Self, RenderError> {
        if trace.rows.is_empty() {
            return Err(RenderError::EmptyTrace);
        }
        let behaviour = if trace.has_ball() {
            Behaviour::Kick
        } else {
            Behaviour::Walk
        };
        let trial_seconds = settings.trial_seconds(behaviour);
        // The ball has not moved by the first tick: the goal line lies
        // where the simulation put it, beyond the ball's start.
        let goal_line = trace
            .rows
            .first()
            .and_then(|row| row.ball)
            .map(|ball| ball[0] + pitch::BALL_TO_GOAL_LINE);
        let last = trace.rows.last();
        let duration = last.map_or(0.0, |row| row.time_s);
        let early = duration + 1e-3 < trial_seconds;
        let ending = match (early, last.and_then(|row| row.ball), goal_line) {
            (false, _, _) => Ending::Completed,
            (true, Some(ball), Some(line)) if pitch::is_goal(ball, line) => Ending::Goal(duration),
            (true, _, _) => Ending::Fell(duration),
        };
        Ok(Replay {
            model,
            trace,
            behaviour,
            trial_seconds,
            goal_line,
            ending,
        })
    }

    /// The behaviour the trace is of.
    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    /// How the trial ended.
    pub fn ending(&self) -> Ending {
        self.ending
    }

    /// The time of the last tick, in s.
    pub fn duration(&self) -> f32 {
        self.trace.rows.last().map_or(0.0, |row| row.time_s)
    }

    /// The x of the goal line, in a kicking trial.
    pub(crate) fn goal_line(&self) -> Option<f32> {
        self.goal_line
    }

    /// Where the pelvis was at the first tick (x, y, z).
    pub(crate) fn start(&self) -> [f32; 3] {
        self.first().pelvis_position
    }

    fn first(&self) -> &TraceRow {
        &self.trace.rows[0]
    }

    /// The last tick at or before `time_s` (the first tick before it).
    pub(crate) fn row_at(&self, time_s: f32) -> &TraceRow {
        let after = self.trace.rows.partition_point(|row| row.time_s <= time_s);
        &self.trace.rows[after.saturating_sub(1)]
    }

    /// The robot's boxes at `time_s`, and the link names to colour them by.
    pub(crate) fn boxes_at(&self, time_s: f32) -> Vec<(PlacedBox, &str)> {
        let row = self.row_at(time_s);
        self.model
            .boxes_at(&row.measured, row.pelvis_position, row.pelvis_orientation)
            .into_iter()
            .map(|b| (b, self.model.link_name(b.link)))
            .collect()
    }

    /// What the trial had reached at `time_s`.
    pub fn status_at(&self, time_s: f32) -> Status {
        let row = self.row_at(time_s);
        let ended = match self.ending {
            Ending::Goal(at) | Ending::Fell(at) if row.time_s >= at => Some(self.ending),
            _ => None,
        };
        let start = self.start();
        let x_mm = f64::from(row.pelvis_position[0] - start[0]) * 1000.0;
        let y_mm = f64::from(row.pelvis_position[1] - start[1]) * 1000.0;
        let (fell_at, goal_at) = match ended {
            Some(Ending::Fell(at)) => (Some(at), None),
            Some(Ending::Goal(at)) => (None, Some(at)),
            _ => (None, None),
        };
        Status {
            time_s: row.time_s,
            fitness: fitness(
                self.behaviour,
                fell_at,
                goal_at,
                x_mm,
                y_mm,
                self.trial_seconds,
            ),
            ended,
        }
    }

    /// The fitness unit of the behaviour.
    pub(crate) fn unit(&self) -> &'static str {
        match self.behaviour {
            Behaviour::Walk => "MM",
            Behaviour::Kick => "MS",
        }
    }
}
