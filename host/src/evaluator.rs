//! Evaluators: what scores a batch of candidate parameter vectors. The
//! learner sees simulated and real evaluators through the one
//! [`Evaluator`] trait and never branches on which one it has.
//!
//! - [`SimEvaluator`]: trials in the Rapier simulation, or on a reality
//!   profile standing in for the robot (same type, another
//!   [`Environment`]), run in parallel;
//! - [`FnEvaluator`]: a fitness function of the parameter values (the 1-D
//!   example, tests, benchmarks).
//!
//! A robot over the serial protocol, an operator at the keyboard and an
//! external tracker are further implementations of the same trait.

use fuzzy_nostd::Behaviour;
use gaitlab_sim::{Environment, Gait, Job, Simulator, TrialResult};
use serde::{Deserialize, Serialize};

use crate::HostError;
use crate::space::SearchSpace;

/// One candidate to evaluate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<'a> {
    /// The point in the unit cube.
    pub x: &'a [f64],
    /// The trial's seed (from [`crate::seed::trial_seed`]): its own in the
    /// run, what the journal knows the trial by.
    pub seed: u64,
    /// The seed the trial's world is drawn from: the robot of the class in
    /// a randomised simulation, a profile's trial noise. It is `seed`,
    /// unless the trials of a generation share one draw (common random
    /// numbers, [`crate::interleave::InterleaveConfig::common_random_numbers`]).
    pub world_seed: u64,
}

impl<'a> Candidate<'a> {
    /// A trial in a world drawn from its own seed.
    pub fn new(x: &'a [f64], seed: u64) -> Self {
        Candidate {
            x,
            seed,
            world_seed: seed,
        }
    }
}

/// What one trial measured, for the journal and the plots.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Forward distance, in mm, when the trial measured one.
    pub x_mm: Option<f64>,
    /// Sideways distance, in mm, when the trial measured one.
    pub y_mm: Option<f64>,
    /// When the robot fell, in s.
    pub fell_at_s: Option<f32>,
    /// When a kick scored, in s.
    pub goal_at_s: Option<f32>,
    /// The trial's length, in s.
    pub duration_s: Option<f32>,
    /// The simulation's final-state digest.
    pub state_digest: Option<u64>,
    /// What the robot itself reported about a trial over its serial link
    /// (how it ended, its ticks), kept beside the measurement when the
    /// trial was measured by an operator or a tracker
    /// ([`crate::measure`]). Left out of the journal when `None`, so
    /// journals without it read and write as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotReport>,
    /// What the robot's own sensors said during a real trial, for
    /// [grounding](crate::grounding) the simulation in it. Left out of the
    /// journal when `None` (simulated trials, and robots that send none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub telemetry: Option<Telemetry>,
}

/// The accelerometer of one trial, one reading per control tick: what a
/// robot streams over its link (the protocol's `Telemetry` frames) and what
/// a reality profile's torso accelerometer reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// Time between readings (the control period), in s.
    pub period_s: f32,
    /// The readings (x forward, y left), in m/s^2, from the first tick on.
    pub accelerometer: Vec<[f32; 2]>,
}

/// How a trial over the serial link ended, as the robot reported it (a
/// trial stopped early or by the watchdog is not a measurement and never
/// reaches a record).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotEnd {
    /// It ran its whole length.
    Completed,
    /// The robot's fall rule (its accelerometer) ended it.
    Fell,
}

/// The robot's own report of a trial over the serial link: what it knows
/// without a tracker, journaled beside what was measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotReport {
    /// How the trial ended.
    pub end: RobotEnd,
    /// Control ticks run.
    pub ticks: u32,
    /// How long it ran, in s (ticks times the robot's control period).
    pub seconds: f32,
    /// The end position in mm from the robot's own tracker, when it has one
    /// (an emulated body does; a robot on the bench does not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_mm: Option<f64>,
    /// The sideways end position in mm from the robot's own tracker.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_mm: Option<f64>,
}

impl RobotReport {
    /// Whether the robot reported a fall.
    pub fn fell(&self) -> bool {
        self.end == RobotEnd::Fell
    }

    /// The report in words, for the operator's prompt: `completed 1600
    /// ticks (20.00 s)` or `reports a fall at 3.21 s (257 ticks)`.
    pub fn describe(&self) -> String {
        match self.end {
            RobotEnd::Completed => {
                format!("completed {} ticks ({:.2} s)", self.ticks, self.seconds)
            }
            RobotEnd::Fell => format!(
                "reports a fall at {:.2} s ({} ticks)",
                self.seconds, self.ticks
            ),
        }
    }
}

impl From<&TrialResult> for TrialRecord {
    fn from(r: &TrialResult) -> Self {
        TrialRecord {
            x_mm: Some(r.x_mm),
            y_mm: Some(r.y_mm),
            fell_at_s: r.fell_at_s,
            goal_at_s: r.goal_at_s,
            duration_s: Some(r.duration_s),
            state_digest: Some(r.state_digest),
            robot: None,
            telemetry: None,
        }
    }
}

/// The score of one candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The fitness (0 after a fall, as in the paper).
    pub fitness: f64,
    /// Whether the trial fell.
    pub fell: bool,
    /// What was measured.
    pub record: TrialRecord,
}

/// Scores batches of candidates.
pub trait Evaluator {
    /// A short description for journals and tables (`sim:nominal`,
    /// `reality:worn-servos`, `fn:F_R`).
    fn label(&self) -> String;

    /// Evaluates every candidate; the result has one entry per candidate,
    /// in order. An implementation may run the batch in parallel, but each
    /// result may depend only on its candidate (point and seed).
    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError>;

    /// The most candidates the learner should pass in one call, if limited.
    /// A robot that runs trials one after another says `Some(1)`, so that
    /// each result is journaled as soon as it exists and a kill loses at
    /// most the running trial; a simulation takes whole batches (`None`) to
    /// run them in parallel.
    fn batch_limit(&self) -> Option<usize> {
        None
    }

    /// The simulation behind the evaluator, for a learner that grounds its
    /// physics in real trials ([`crate::grounding`]); `None` for what has
    /// no physics to change (a robot, a function).
    fn simulation(&mut self) -> Option<&mut SimEvaluator> {
        None
    }
}

impl<E: Evaluator + ?Sized> Evaluator for &mut E {
    fn label(&self) -> String {
        (**self).label()
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        (**self).evaluate(batch)
    }

    fn batch_limit(&self) -> Option<usize> {
        (**self).batch_limit()
    }

    fn simulation(&mut self) -> Option<&mut SimEvaluator> {
        (**self).simulation()
    }
}

/// A fitness function of the parameter values (not the unit point): never
/// falls, measures nothing else.
pub struct FnEvaluator<F> {
    label: String,
    space: SearchSpace,
    f: F,
}

impl<F: FnMut(&[f64]) -> f64> FnEvaluator<F> {
    /// An evaluator of `f` over `space`, described as `label`.
    pub fn new(label: impl Into<String>, space: SearchSpace, f: F) -> Self {
        FnEvaluator {
            label: label.into(),
            space,
            f,
        }
    }
}

impl<F: FnMut(&[f64]) -> f64> Evaluator for FnEvaluator<F> {
    fn label(&self) -> String {
        self.label.clone()
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        Ok(batch
            .iter()
            .map(|c| Evaluation {
                fitness: (self.f)(&self.space.to_values(c.x)),
                fell: false,
                record: TrialRecord::default(),
            })
            .collect())
    }
}

/// Trials of a behaviour in the simulation or on a reality profile, run in
/// parallel on every core ([`Simulator::run_batch`]), deterministic.
pub struct SimEvaluator {
    simulator: Simulator,
    environment: Environment,
    behaviour: Behaviour,
    space: SearchSpace,
    batch_limit: Option<usize>,
    telemetry: bool,
}

impl SimEvaluator {
    /// Trials of `behaviour` in `environment`; the search space is the
    /// behaviour's schema.
    pub fn new(simulator: Simulator, environment: Environment, behaviour: Behaviour) -> Self {
        SimEvaluator {
            simulator,
            environment,
            behaviour,
            space: SearchSpace::from_schema(&behaviour.schema()),
            batch_limit: None,
            telemetry: false,
        }
    }

    /// The same evaluator, recording each trial's accelerometer into its
    /// record's [`Telemetry`], as a robot streams it: a reality profile
    /// standing in for the robot does, so that the learner can ground its
    /// simulation in the real trials.
    pub fn with_telemetry(mut self, on: bool) -> Self {
        self.telemetry = on;
        self
    }

    /// The trials' world.
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    /// Runs the next trials in `environment` instead (a grounded
    /// simulation); the label keeps naming the evaluator's role.
    pub fn set_environment(&mut self, environment: Environment) {
        self.environment = environment;
    }

    /// The simulator that runs the trials.
    pub fn simulator(&self) -> &Simulator {
        &self.simulator
    }

    /// The behaviour tried.
    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    /// The same evaluator, handing out at most `limit` trials per call
    /// ([`Evaluator::batch_limit`]): a reality profile standing in for the
    /// robot is given the number of cores, so that its trials are journaled
    /// as each few finish and a kill loses only the ones running.
    pub fn with_batch_limit(mut self, limit: Option<usize>) -> Self {
        self.batch_limit = limit;
        self
    }

    /// The parameter values (schema order, `f32`) of a unit point.
    pub fn values(&self, x: &[f64]) -> Vec<f32> {
        values_at(&self.space, x)
    }
}

/// The parameter values (schema order, `f32`) of a unit point of `space`.
fn values_at(space: &SearchSpace, x: &[f64]) -> Vec<f32> {
    // Rounding to f32 can step a hair past a bound: clip again.
    space
        .to_values(x)
        .iter()
        .zip(space.dims())
        .map(|(&v, d)| (v as f32).clamp(d.min as f32, d.max as f32))
        .collect()
}

/// The gait of `behaviour` at a unit point of its search space `space`.
pub(crate) fn gait_at(
    behaviour: Behaviour,
    space: &SearchSpace,
    x: &[f64],
) -> Result<Gait, HostError> {
    Gait::from_values(behaviour, &values_at(space, x))
        .map_err(|source| HostError::Simulation { source })
}

impl Evaluator for SimEvaluator {
    fn label(&self) -> String {
        let kind = if self.environment.name == "nominal" {
            "sim"
        } else {
            "reality"
        };
        format!("{kind}:{}", self.environment.name)
    }

    fn batch_limit(&self) -> Option<usize> {
        self.batch_limit
    }

    fn simulation(&mut self) -> Option<&mut SimEvaluator> {
        Some(self)
    }

    fn evaluate(&mut self, batch: &[Candidate<'_>]) -> Result<Vec<Evaluation>, HostError> {
        let jobs = batch
            .iter()
            .map(|c| {
                let gait = gait_at(self.behaviour, &self.space, c.x)?;
                Ok(Job {
                    gait,
                    environment: &self.environment,
                    seed: c.world_seed,
                })
            })
            .collect::<Result<Vec<_>, HostError>>()?;
        let evaluation = |r: &TrialResult, telemetry: Option<Telemetry>| Evaluation {
            fitness: r.fitness,
            fell: r.fell(),
            record: TrialRecord {
                telemetry,
                ..TrialRecord::from(r)
            },
        };
        if !self.telemetry {
            return Ok(self
                .simulator
                .run_batch(&jobs)
                .iter()
                .map(|r| evaluation(r, None))
                .collect());
        }
        let period_s = self.simulator.settings().control_period_s();
        Ok(self
            .simulator
            .run_batch_traced(&jobs)
            .iter()
            .map(|(r, trace)| {
                let telemetry = Telemetry {
                    period_s,
                    accelerometer: trace.rows.iter().map(|row| row.accelerometer).collect(),
                };
                evaluation(r, Some(telemetry))
            })
            .collect())
    }
}
