//! Grounding: the learning simulation's physics fitted to what the real
//! trials did.
//!
//! The correction `ΔF` patches fitness values near the gaits already tried;
//! it cannot tell the simulator why it was wrong, so every new region of the
//! parameter space starts uncorrected. Grounded simulation learning (Farchy
//! et al. 2013) and SimOpt (Chebotar et al. 2019) adjust the simulation
//! itself. Here, after a real evaluation, the physical knobs a reality
//! profile has ([`Knob`]: sole friction, servo strength, latency, backlash,
//! deadband, torso and pelvis mass) are fitted so that simulated trials of
//! the measured gaits reproduce their real telemetry; the next simulated
//! generations run on the fitted simulation, with `ΔF` on top of it.
//!
//! # The loss
//!
//! For knob values `θ`, each fitted real trial `j` is simulated (its gait,
//! the first [`GroundingConfig::seconds`] of it, by default 2 s) in the
//! learning simulation with `θ` applied, and compared with
//! the real trial over the same span:
//!
//! ```text
//! L(θ) = ½ Σ_j [ ((t_s − t_r) / S_FALL)²
//!               + |p_s − p_r|² / S_POSITION²
//!               + Σ_axis (d_s − d_r)² / S_ACCEL²
//!               + (1/8) Σ_phase Σ_axis (c_s − c_r)² / S_ACCEL² ]
//!      + ½ Σ_i ((θ_i − c_i) / s_i)²
//! ```
//!
//! - `t`: how long the robot stood within the span (a fall ends it), in s;
//! - `p`: where the trial ended (forward and sideways, in mm), when the
//!   span reaches the real trial's end: the fitness itself;
//! - `d`: the standard deviation of one accelerometer axis while it stood;
//! - `c`: the axis's mean reading in each eighth of the gait's cycle
//!   (readings folded by the oscillator's period: the limit cycle, which
//!   repeats from trial to trial where the trajectory itself is chaotic;
//!   see [`PHASE_BINS`]), when both stood a whole cycle;
//! - `c_i`, `s_i`: knob `i`'s prior ([`Knob::prior`]), its nominal value
//!   and the spread plausible for hardware of this class.
//!
//! It is the negative log posterior of the knobs under Gaussian errors;
//! CMA-ES ([`crate::cma`]) minimises it, warm-started from the previous
//! fit. The scales are the noise of a repeated trial; with
//! [`MisfitScales::Estimated`] (`grounding_scales = "estimated"`) they are
//! multiplied by one factor fitted with the knobs (the profile likelihood:
//! the data term becomes `N/2 (ln(D/N) + 1)` for a misfit `D` above its
//! expectation `N`), so that a simulation that cannot reproduce its trials
//! leans on the priors rather than chasing the misfit.
//!
//! # Which span
//!
//! A span shorter than the trial is cheaper but does not reach the end
//! position. The whole trial fits the fitness itself, and its loss is the
//! roughest: a walk is chaotic, and a fiftieth of a prior sd from a fit to
//! 4 whole trials, the trials' misfit is 1.9 to 5 times the fit's on 7
//! seeds of 10. Such a fit is the luckiest of its draws, and identifies
//! nothing once its probes must beat that jitter. The first 2 s of 20
//! trials (the default) give a loss smooth enough near the fit (its jitter
//! 3-23 % of the misfit, where the whole trials' is 10-98 %) that the
//! knobs it names are right: servo strength on 8 seeds of 20 and torso mass on 3, all
//! within 20 % of the stand-in's (`docs/experiments/grounding-recovery`).
//! Both learn alike on the built-in robots (+4 mm, t = 0.02, 15 paired
//! runs), and neither better than the interpolating learner (0.84x /
//! 1.01x / 0.86x with 2 s, 10 seeds): the learning model merges their 22
//! joints, and what grounds the knobs does not ground that.
//!
//! # What the data identify
//!
//! After the run's last fit (the earlier ones only move the simulation;
//! probing them too would double each fit's cost and was never read),
//! each knob is moved by one prior standard deviation each way (inside its
//! bounds; a side with less than half a sd of room is left to its bound),
//! and each pair of knobs together (a `ProbeDesign`). Read as a
//! quadratic, the probes give the data term's curvature in every
//! direction; with the priors', its inverse is the knobs' posterior. A knob
//! is *identified* when the data term rises by more than the 95 %
//! likelihood-ratio bound (1.92) a prior sd away, both moved alone on
//! every side and with the other knobs following it as far as their priors
//! let them (the profile), and its 95 % posterior interval is within
//! [`IDENTIFIED_WITHIN`] (a fifth) of its fitted value; a knob rejected so
//! but known more loosely is *coarse* ([`Verdict`]). Moved alone, a knob
//! that trades against another along a ridge of the loss looks pinned;
//! followed, it is not, and the strongest posterior correlation names its
//! partner. The run's summary names the knobs not identified. A sd-wide
//! rejection alone called a knob identified that the fit had 70 % off
//! (an added latency of 17.0 ± 3.3 ms, ± 38 % at 95 %, where the
//! stand-in's is 10 ms; `docs/experiments/grounding-recovery`). A
//! chaotic robot's loss is rough at small scales; a probe narrower than
//! the prior's spread would read the roughness as certainty.
//!
//! For the same reason the rises are first divided by the fit's misfit
//! ratio, the data term's reduced χ² ([`Fit::misfit_ratio`]): on the
//! stand-in robots, whose 22 joints the learning model merges, a fit may
//! reproduce its trials many times worse than the scales expect (a fast
//! gait's end position spreads by hundreds of mm, not 50), and read at
//! face value every knob was "identified" with a posterior sd of a few per
//! cent of its prior's: slippery-floor's sole friction at 1.35 ± 0.006
//! where the floor's is 0.45 (`gaitlab learn walk` with `model =
//! "grounded"`, seed 2; misfit ratio 36.8). Widened it reads 1.35 ± 0.034
//! and two knobs of seven fewer are "identified": better, and still far
//! from the truth, because a probe a prior sd away meets the loss's
//! roughness too.
//!
//! So the probes also measure that roughness ([`Roughness`]): the trials'
//! misfit at a few points scattered [`JITTER_SD`] prior sds about the fit,
//! where a smooth loss would not move and a chaotic walk's does. The fit,
//! the best of its many evaluations, sits below their mean by luck; the
//! rises are read from the mean, and a knob's own rises at their one-sided
//! 95 % lower bound given the jitter.

use std::time::Instant;

use fuzzy_nostd::Behaviour;
use gaitlab_sim::{Environment, Gait, Job, Settings, Simulator};
use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Serialize;

use crate::HostError;
use crate::choice::Choice;
use crate::cma::{CmaEs, fold_into_unit};
use crate::evaluator::{Evaluation, Telemetry};
use crate::experiment::mean_sd;
use crate::seed::mix;
use crate::space::SearchSpace;

/// The scale of a standing-time difference, in s: a fall a second earlier
/// or later costs as much as the whole cycle a full `S_ACCEL` off.
const S_FALL: f64 = 1.0;

/// The scale of an accelerometer statistic's difference, in m/s^2: the
/// trial-to-trial spread of a phase's mean reading on a repeated gait
/// (placement, battery charge), several times the sensor noise averaged
/// over a phase (0.2–0.3 m/s² per reading, a few dozen readings).
const S_ACCEL: f64 = 0.3;

/// The shortest span a fit may compare, in s: a cycle of a slow gait.
const MIN_SPAN_S: f32 = 1.0;

/// The scale of an end-position difference, in mm: the spread of a
/// repeated gait's end position on a robot of this class (placement,
/// battery; 15–50 mm over 20 s on the stand-ins, a tape measure's 5 mm
/// besides).
const S_POSITION: f64 = 50.0;

/// How much the data term of the loss must rise for a knob moved off its
/// fit for the data to reject the move: half the 95 % point of χ² with one
/// degree of freedom (the loss is half a sum of squares).
const LIKELIHOOD_RATIO_95: f64 = 0.5 * 3.841;

/// The rise a probe whose simulation failed is read as: far beyond any
/// bound, and finite for the algebra.
const FAILED_RISE: f64 = 1e6;

/// The shortest step an identification probe takes, in prior sds: a side
/// of a knob with less room before its bound is not probed. A step `d`
/// reads the loss's curvature as `2 rise / d²`, so a short step magnifies
/// what the rise owes to a rough loss (a trial's chaotic outcome moves
/// with every physical constant) by `1 / d²`; at half a prior sd that is
/// 4x, at the 0.04 sd a fit at its bound once had, 625x. Such a side says
/// only what the bound already does.
const MIN_PROBE_STEP: f64 = 0.5;

/// CMA-ES samples per generation of a fit.
const LAMBDA: usize = 8;

/// The most simulated trials a fit runs per real trial and point
/// ([`GroundingConfig::replicates`]): each multiplies the fit's cost.
pub const MAX_REPLICATES: usize = 16;

/// A physical constant of the simulation that grounding fits: the knobs a
/// reality profile has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Knob {
    /// The soles' friction coefficient on the floor.
    FootFriction,
    /// The multiplier of every servo's stiffness and torque limit.
    ServoStrength,
    /// Command latency added to every servo, in s.
    ServoLatency,
    /// Gear backlash added to every servo, in rad.
    ServoBacklash,
    /// Deadband added to every servo, in rad.
    ServoDeadband,
    /// The torso's mass multiplier (battery, cables).
    TorsoMass,
    /// The pelvis's mass multiplier (brackets, the waist servo).
    PelvisMass,
}

/// What is believed of a knob before any real trial: a Gaussian around
/// `centre` with standard deviation `sd`, cut to `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prior {
    /// The nominal value (the learning simulation's).
    pub centre: f64,
    /// The spread plausible for hardware of this class.
    pub sd: f64,
    /// The smallest value physically possible here.
    pub min: f64,
    /// The largest.
    pub max: f64,
}

impl Knob {
    /// Every knob, in the order of fits and reports.
    pub const ALL: [Knob; 7] = [
        Knob::FootFriction,
        Knob::ServoStrength,
        Knob::ServoLatency,
        Knob::ServoBacklash,
        Knob::ServoDeadband,
        Knob::TorsoMass,
        Knob::PelvisMass,
    ];

    /// The knob's key in a reality-profile file.
    pub const fn key(self) -> &'static str {
        match self {
            Knob::FootFriction => "body.foot_friction",
            Knob::ServoStrength => "servo.strength",
            Knob::ServoLatency => "servo.extra_latency",
            Knob::ServoBacklash => "servo.extra_backlash",
            Knob::ServoDeadband => "servo.extra_deadband",
            Knob::TorsoMass => "body.mass_scale.torso",
            Knob::PelvisMass => "body.mass_scale.pelvis",
        }
    }

    /// The knob's prior, from what hardware of the Robovie-M class does:
    ///
    /// - sole friction 0.9 ± 0.3 in [0.2, 1.5]: rubber soles on carpet grip
    ///   (about 1), on a polished or dusty floor slip (0.3–0.5);
    /// - servo strength 1 ± 0.25 in [0.3, 1.5]: a hobby servo's torque
    ///   follows its supply voltage, which sags by a quarter on a tired
    ///   battery, and worn gears lose more;
    /// - added latency 0 + 10 ms in [0, 50 ms]: a few control periods of a
    ///   slow bus or a busy servo;
    /// - added backlash 0 + 0.015 rad in [0, 0.06]: worn spur gears reach
    ///   1–3°;
    /// - added deadband 0 + 0.005 rad in [0, 0.02]: a servo's deadband is
    ///   a few microseconds of pulse width, a fraction of a degree;
    /// - torso and pelvis mass 1 ± 0.2 in [0.5, 2]: batteries, cables and
    ///   brackets a URDF leaves out.
    pub const fn prior(self) -> Prior {
        let (centre, sd, min, max) = match self {
            Knob::FootFriction => (0.9, 0.3, 0.2, 1.5),
            Knob::ServoStrength => (1.0, 0.25, 0.3, 1.5),
            Knob::ServoLatency => (0.0, 0.01, 0.0, 0.05),
            Knob::ServoBacklash => (0.0, 0.015, 0.0, 0.06),
            Knob::ServoDeadband => (0.0, 0.005, 0.0, 0.02),
            Knob::TorsoMass | Knob::PelvisMass => (1.0, 0.2, 0.5, 2.0),
        };
        Prior {
            centre,
            sd,
            min,
            max,
        }
    }

    /// The knob's value in `environment`.
    pub fn get(self, environment: &Environment) -> f64 {
        let mass = |link: &str| {
            environment
                .body
                .mass_scale
                .get(link)
                .map_or(1.0, |&s| f64::from(s))
        };
        match self {
            Knob::FootFriction => f64::from(environment.body.foot_friction),
            Knob::ServoStrength => f64::from(environment.servo.strength),
            Knob::ServoLatency => f64::from(environment.servo.extra_latency),
            Knob::ServoBacklash => f64::from(environment.servo.extra_backlash),
            Knob::ServoDeadband => f64::from(environment.servo.extra_deadband),
            Knob::TorsoMass => mass("torso"),
            Knob::PelvisMass => mass("pelvis"),
        }
    }

    /// How much `environment` varies the knob from trial to trial (its
    /// `trial_noise` standard deviation; 0 where it does not).
    pub fn spread(self, environment: &Environment) -> f64 {
        let noise = &environment.trial_noise;
        let mass = |link: &str| noise.mass_scale.get(link).map_or(0.0, |&s| f64::from(s));
        match self {
            Knob::FootFriction => f64::from(noise.foot_friction),
            Knob::ServoStrength => f64::from(noise.strength),
            Knob::ServoLatency => f64::from(noise.extra_latency),
            Knob::ServoBacklash => f64::from(noise.extra_backlash),
            Knob::ServoDeadband => f64::from(noise.extra_deadband),
            Knob::TorsoMass => mass("torso"),
            Knob::PelvisMass => mass("pelvis"),
        }
    }

    /// Sets the knob in `environment` to `value`.
    pub fn set(self, environment: &mut Environment, value: f64) {
        let v = value as f32;
        match self {
            Knob::FootFriction => environment.body.foot_friction = v,
            Knob::ServoStrength => environment.servo.strength = v,
            Knob::ServoLatency => environment.servo.extra_latency = v,
            Knob::ServoBacklash => environment.servo.extra_backlash = v,
            Knob::ServoDeadband => environment.servo.extra_deadband = v,
            Knob::TorsoMass => {
                environment.body.mass_scale.insert("torso".into(), v);
            }
            Knob::PelvisMass => {
                environment.body.mass_scale.insert("pelvis".into(), v);
            }
        }
    }
}

/// How a fit weighs its trials' misfit against the knobs' priors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MisfitScales {
    /// The loss's scales as they are (`S_FALL`, `S_ACCEL`, `S_POSITION`):
    /// the noise of a repeated trial. A fit that cannot reproduce its
    /// trials that closely is pulled by them as hard as one that can.
    #[default]
    Assumed,
    /// The scales times one common factor, estimated with the knobs from
    /// the fit's own misfit (at least 1): the profile likelihood of an
    /// unknown noise level, `N/2 (ln(D/N) + 1)` for a misfit `D` of
    /// expectation `N` when `D > N`, `D/2` below. A fit whose trials the
    /// simulation cannot reproduce leans on the priors in proportion.
    Estimated,
}

impl Choice for MisfitScales {
    const ALL: &'static [(&'static str, MisfitScales)] = &[
        ("assumed", MisfitScales::Assumed),
        ("estimated", MisfitScales::Estimated),
    ];
}

impl MisfitScales {
    /// Twice the data term of the loss for a misfit `misfit` (the sum of
    /// the trials' [`Features::misfit`]) whose expectation is `expected`.
    fn data_term(self, misfit: f64, expected: f64) -> f64 {
        match self {
            MisfitScales::Estimated if misfit > expected && expected > 0.0 => {
                expected * ((misfit / expected).ln() + 1.0)
            }
            _ => misfit,
        }
    }
}

/// How much a fit may spend, and how it weighs its trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundingConfig {
    /// Loss evaluations per fit (each simulates every fitted trial,
    /// [`GroundingConfig::replicates`] times).
    pub evaluations: usize,
    /// The span of each trial that is fitted, in s (the first seconds).
    pub seconds: f32,
    /// Real trials fitted, the most recent first.
    pub trials: usize,
    /// The misfit's scales: assumed, or estimated with the knobs.
    pub scales: MisfitScales,
    /// Simulated trials per real trial at each point of a fit: 1, one
    /// trial without trial-to-trial changes; more, each placed by hand as
    /// the learning simulation places its robots, the real trial judged
    /// by their mean and spread (a synthetic likelihood). The misfit ratio
    /// and [`MisfitScales::Estimated`] assume one trial's χ² (1 per
    /// residual), so with replicates they are approximate.
    pub replicates: usize,
}

impl Default for GroundingConfig {
    /// The first 2 s of the 20 most recent trials (a real evaluation's
    /// worth), 128 evaluations: a fit simulates 129 × 40 s, about 260
    /// whole trials' worth, and the last fit's identification 43 × 40 s
    /// more. On the recovery stand-in every knob this fit calls identified
    /// was within 20 % of the truth (11 of 11 over 20 seeds, 10 of them
    /// run only after it was chosen), where 4 whole trials with their end
    /// position in 32 evaluations (the default until 2026-12-25)
    /// identified none once read with their loss's roughness; it learns as
    /// they did on the built-in robots, in 12-22 % of a run
    /// (`docs/experiments/grounding-recovery`).
    fn default() -> Self {
        GroundingConfig {
            evaluations: 128,
            seconds: 2.0,
            trials: 20,
            scales: MisfitScales::Assumed,
            replicates: 1,
        }
    }
}

impl GroundingConfig {
    /// Checks every constant, naming its configuration key.
    pub fn validate(&self) -> Result<(), HostError> {
        let bad =
            |key: &'static str, message: String| Err(HostError::InvalidConfig { key, message });
        if self.evaluations < LAMBDA {
            return bad(
                "grounding_evaluations",
                format!(
                    "must be at least {LAMBDA} (one CMA-ES generation), found {}",
                    self.evaluations
                ),
            );
        }
        if !(self.seconds.is_finite() && self.seconds >= MIN_SPAN_S) {
            return bad(
                "grounding_seconds",
                format!(
                    "must be a span of at least {MIN_SPAN_S} s (a slow gait's cycle), found {}",
                    self.seconds
                ),
            );
        }
        if self.trials == 0 {
            return bad(
                "grounding_trials",
                "must be at least 1 real trial".to_owned(),
            );
        }
        if !(1..=MAX_REPLICATES).contains(&self.replicates) {
            return bad(
                "grounding_replicates",
                format!(
                    "must be 1 to {MAX_REPLICATES} simulated trials per real trial, found {}",
                    self.replicates
                ),
            );
        }
        Ok(())
    }
}

/// A real trial as the fit sees it: the gait and what the robot's sensors
/// recorded.
#[derive(Debug, Clone, Copy)]
pub struct RealTrial<'a> {
    /// The gait, in the unit cube.
    pub x: &'a [f64],
    /// When the robot fell, in s.
    pub fell_at_s: Option<f32>,
    /// How long the trial ran, in s (a kick ends at its goal), when known.
    pub duration_s: Option<f32>,
    /// Where it ended (forward, left), in mm, when measured: compared when
    /// the fitted span reaches the trial's end.
    pub end_mm: Option<[f64; 2]>,
    /// The robot's telemetry, if it sent any.
    pub telemetry: Option<&'a Telemetry>,
}

impl<'a> RealTrial<'a> {
    /// The real trial of gait `x` that `evaluation` records.
    pub fn of(x: &'a [f64], evaluation: &'a Evaluation) -> Self {
        let record = &evaluation.record;
        RealTrial {
            x,
            fell_at_s: record.fell_at_s,
            duration_s: record.duration_s,
            end_mm: record.x_mm.zip(record.y_mm).map(|(x, y)| [x, y]),
            telemetry: record.telemetry.as_ref(),
        }
    }
}

/// A fitted knob.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnobEstimate {
    /// Which knob.
    pub knob: Knob,
    /// The fitted value.
    pub value: f64,
    /// Its prior.
    pub prior: Prior,
    /// What the data say of it, when the fit probed it (the run's last fit
    /// does; the earlier ones only move the simulation).
    pub identification: Option<Identification>,
}

impl KnobEstimate {
    /// The half width of the knob's 95 % posterior interval as a fraction
    /// of its fitted value (infinite at a value of 0): how finely the fit
    /// knows it. `None` when the fit did not probe it.
    pub fn relative_half_width(&self) -> Option<f64> {
        self.identification
            .map(|i| Z_95 * i.posterior_sd / self.value.abs())
    }

    /// What the data say of the knob, in one word of the summary.
    pub fn verdict(&self) -> Verdict {
        let Some(identification) = self.identification else {
            return Verdict::NotProbed;
        };
        let fine = self
            .relative_half_width()
            .is_some_and(|w| w <= IDENTIFIED_WITHIN);
        match (identification.pinned, identification.identified_alone) {
            (true, _) if fine => Verdict::Identified,
            (true, _) => Verdict::Coarse,
            (false, true) => Verdict::AloneOnly,
            (false, false) => Verdict::Unidentified,
        }
    }
}

/// The finest a knob's 95 % posterior interval must be, as a fraction of
/// its value, for a fit to call the knob identified: a servo known to be
/// 0.8 ± 0.16 of nominal strength tells a user which servo is worn; one
/// known to ± 50 %, or a latency of 2 ms ± 5, does not, however firmly the
/// trials reject a move a whole prior sd away.
pub const IDENTIFIED_WITHIN: f64 = 0.2;

/// The 95 % point of the standard normal: a posterior interval's half
/// width in sds.
const Z_95: f64 = 1.959_964;

/// What a fit's trials say of one knob ([`KnobEstimate::verdict`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// Pinned (rejected a prior sd away, alone and with the others
    /// following) and known within [`IDENTIFIED_WITHIN`] of its value.
    Identified,
    /// Pinned, but its 95 % interval is wider than [`IDENTIFIED_WITHIN`]
    /// of its value: the data bound it, not finely.
    Coarse,
    /// Rejected a prior sd away only when moved alone: free along a ridge
    /// with another knob.
    AloneOnly,
    /// Not rejected a prior sd away: the prior, not the data, holds it.
    Unidentified,
    /// The fit did not probe it (only the run's last fit does).
    NotProbed,
}

impl Verdict {
    /// The verdict as the summary's table writes it.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Identified => "yes",
            Verdict::Coarse => "coarsely",
            Verdict::AloneOnly => "alone only",
            Verdict::Unidentified => "no",
            Verdict::NotProbed => "not probed",
        }
    }
}

/// What the fitted trials say of one knob.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Identification {
    /// The posterior standard deviation of the knob, every other knob free
    /// (the marginal of the loss's curvature a prior sd about the fit, with
    /// the priors').
    pub posterior_sd: f64,
    /// Whether the trials reject the knob a prior sd away moved alone, on
    /// every side.
    pub identified_alone: bool,
    /// Whether they also reject it with the others following it as far as
    /// their priors let them: the data pin it (how finely is the posterior
    /// sd's to say, [`KnobEstimate::verdict`]).
    pub pinned: bool,
    /// The knob whose posterior is most correlated with this one's, and the
    /// correlation: a pair the data tell apart only in combination (a later
    /// servo and a grippier sole both change a step's slide) correlates
    /// strongly.
    pub trades_with: Option<(Knob, f64)>,
}

/// Where a fit's identification probes the loss, in prior standard
/// deviations about the fit: each knob alone a prior sd each way (or up to
/// its bound, when nearer; not at all on a side with less than
/// [`MIN_PROBE_STEP`] of room), and each pair of knobs together, each on its
/// wider side. One diagonal of each pair is probed; the other is what the
/// quadratic through the probes says of it.
#[derive(Debug, Clone, PartialEq)]
struct ProbeDesign {
    /// Each probe's displacement from the fit, knob by knob, in prior sds.
    displacements: Vec<Vec<f64>>,
    /// For each knob, its own probes (indices into `displacements`).
    axial: Vec<Vec<usize>>,
    /// The pairs of knobs probed together.
    pairs: Vec<PairProbe>,
}

/// Two knobs probed together, each by as much as one of its own probes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PairProbe {
    /// The two knobs.
    knobs: (usize, usize),
    /// The pair's probe.
    probe: usize,
    /// Each knob's own probe along the same displacement.
    alone: (usize, usize),
}

impl ProbeDesign {
    /// The probes about a fit for knobs that have, on each side, `room`
    /// prior sds before their bounds (`[below, above]`); a side is probed
    /// one sd away, or up to its bound when that is nearer, and not when
    /// its bound is nearer than [`MIN_PROBE_STEP`].
    fn about(room: &[[f64; 2]]) -> ProbeDesign {
        let n = room.len();
        let mut design = ProbeDesign {
            displacements: Vec::new(),
            axial: vec![Vec::new(); n],
            pairs: Vec::new(),
        };
        let mut wider = vec![None; n];
        for (i, &[below, above]) in room.iter().enumerate() {
            for step in [-below.min(1.0), above.min(1.0)] {
                if step.abs() >= MIN_PROBE_STEP {
                    let mut d = vec![0.0; n];
                    d[i] = step;
                    design.axial[i].push(design.displacements.len());
                    design.displacements.push(d);
                }
            }
            wider[i] = design.axial[i].iter().copied().max_by(|&a, &b| {
                let step = |p: usize| design.displacements[p][i].abs();
                step(a).total_cmp(&step(b))
            });
        }
        for i in 0..n {
            for j in i + 1..n {
                if let (Some(a), Some(b)) = (wider[i], wider[j]) {
                    let mut d = vec![0.0; n];
                    d[i] = design.displacements[a][i];
                    d[j] = design.displacements[b][j];
                    design.pairs.push(PairProbe {
                        knobs: (i, j),
                        probe: design.displacements.len(),
                        alone: (a, b),
                    });
                    design.displacements.push(d);
                }
            }
        }
        design
    }

    /// What the data term's rise at each probe (`rises`, in the order of
    /// `displacements`, already divided by the fit's misfit ratio) says of
    /// each knob, knob `i` being `knobs[i]`.
    ///
    /// The rises are read as a quadratic, `g·d + ½ dᵀ H d` in prior sds
    /// (the fit need not sit at the loss's minimum, so the slope `g` is
    /// read too): a knob probed `a` above and `b` below has the curvature
    /// `H_ii = 2 (r₊/a + r₋/b) / (a + b)`, which the slope does not bias
    /// however unequal the steps (with one side, `2 r / d²`; a curvature
    /// below 0 counts 0), and a pair's `H_ij` is what the pair's rise has
    /// beyond its two knobs' own, over `d_i d_j`.
    /// `H`, made positive semi-definite (a rough loss can give it negative
    /// eigenvalues), plus the priors' identity is the posterior precision;
    /// its inverse's diagonal gives each knob's marginal posterior, whose
    /// precision beyond the prior's is the curvature of the data term with
    /// the other knobs following (the profile). A knob is pinned when both
    /// rise by more than the 95 % likelihood-ratio bound a prior sd away:
    /// alone on every side, and followed. With no pair interacting, the two
    /// agree.
    ///
    /// `allowance` is what the loss's roughness alone may add to a rise
    /// ([`Roughness::rise_allowance`]): a knob's own rises are read at
    /// their one-sided 95 % lower bound, `r - allowance`, in its curvature
    /// and its rejection, so that a rough loss's jitter is not read as
    /// certainty (a pair's cross term, a difference of rises, is read as
    /// measured).
    fn read(&self, rises: &[f64], allowance: f64, knobs: &[Knob]) -> Vec<Identification> {
        let n = self.axial.len();
        // A probe whose simulation failed has an infinite (or NaN) misfit:
        // on the diagonal, a rise far beyond any bound; across a pair, no
        // evidence (a cap's difference would invent a ridge).
        let rise = |p: usize| {
            if rises[p].is_nan() {
                FAILED_RISE
            } else {
                rises[p].min(FAILED_RISE)
            }
        };
        let own_rise = |p: usize| rise(p) - allowance;
        let step = |p: usize, i: usize| self.displacements[p][i];
        let mut h = DMatrix::<f64>::zeros(n, n);
        for (i, probes) in self.axial.iter().enumerate() {
            let (slopes, span) = probes.iter().fold((0.0, 0.0), |(slopes, span), &p| {
                let d = step(p, i).abs();
                (slopes + own_rise(p) / d, span + d)
            });
            if span > 0.0 {
                h[(i, i)] = (2.0 * slopes / span).max(0.0);
            }
        }
        for pair in &self.pairs {
            let ((i, j), (a, b), p) = (pair.knobs, pair.alone, pair.probe);
            if [p, a, b].iter().any(|&q| !rises[q].is_finite()) {
                continue;
            }
            let cross = (rise(p) - rise(a) - rise(b)) / (step(p, i) * step(p, j));
            h[(i, j)] = cross;
            h[(j, i)] = cross;
        }
        let eigen = SymmetricEigen::new(h);
        let posterior_variances = eigen.eigenvalues.map(|l| (l.max(0.0) + 1.0).recip());
        let covariance = &eigen.eigenvectors
            * DMatrix::from_diagonal(&posterior_variances)
            * eigen.eigenvectors.transpose();
        (0..n)
            .map(|i| {
                let variance = covariance[(i, i)];
                let alone = !self.axial[i].is_empty()
                    && self.axial[i]
                        .iter()
                        .all(|&p| own_rise(p) > LIKELIHOOD_RATIO_95);
                let followed = 0.5 * (variance.recip() - 1.0) > LIKELIHOOD_RATIO_95;
                let trades_with = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| {
                        let c = covariance[(i, j)] / (variance * covariance[(j, j)]).sqrt();
                        (knobs[j], c)
                    })
                    .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
                Identification {
                    posterior_sd: knobs[i].prior().sd * variance.sqrt(),
                    identified_alone: alone,
                    pinned: alone && followed,
                    trades_with,
                }
            })
            .collect()
    }
}

/// The data term's rise at each probe of misfit `misfits` over the
/// misfit `level` about the fit, read `ratio` (the fit's misfit ratio)
/// times weaker: half the misfit is the data term.
fn data_term_rises(misfits: &[f64], level: f64, ratio: f64) -> Vec<f64> {
    misfits.iter().map(|m| 0.5 * (m - level) / ratio).collect()
}

/// The loss's jitter about a fit: the trials' misfit at [`JITTER_POINTS`]
/// points scattered [`JITTER_SD`] prior sds about it, where a smooth loss
/// would not move. A chaotic walk's misfit moves there by a fall's second
/// or a sway's phase, and the fit itself, the best of many such draws, sits
/// below their mean by luck; its probes' rises are read from the mean, and
/// a knob's own rises at their one-sided 95 % lower bound given the
/// jitter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Roughness {
    /// The misfit's mean over the scattered points.
    pub level: f64,
    /// Its standard deviation over them.
    pub sd: f64,
    /// How many of them reproduced the trials at all.
    pub points: usize,
}

impl Roughness {
    /// The jitter of `misfits` (the scattered points'), or the fit's own
    /// `fitted` with none when fewer than two of them are finite.
    fn of(misfits: &[f64], fitted: f64) -> Roughness {
        let finite: Vec<f64> = misfits.iter().copied().filter(|m| m.is_finite()).collect();
        let (level, sd) = match finite.len() {
            0 | 1 => (fitted, 0.0),
            _ => mean_sd(&finite),
        };
        Roughness {
            level,
            sd,
            points: finite.len(),
        }
    }

    /// The one-sided 95 % bound of a probe's rise (data term, `ratio`
    /// times weaker) owed to the jitter alone: the probe's own draw and the
    /// level's, `sd √(1 + 1/n)`, with Student's t for the sd's `n - 1`
    /// degrees of freedom, as `sd` is measured on the `n` points.
    fn rise_allowance(&self, ratio: f64) -> f64 {
        if self.points < 2 {
            return 0.0;
        }
        // Beyond the table (more points than JITTER_POINTS), its last
        // entry: a bound a little wider than the exact one.
        let t = T_ONE_SIDED_95[(self.points - 2).min(T_ONE_SIDED_95.len() - 1)];
        t * 0.5 * self.sd * (1.0 + 1.0 / self.points as f64).sqrt() / ratio
    }
}

/// Points of a fit's [`Roughness`]: one CMA-ES generation's worth.
pub const JITTER_POINTS: usize = LAMBDA;

/// How far a [`Roughness`] point is scattered about the fit, in prior sds
/// per knob (a normal draw's sd): far enough to draw the chaotic trials
/// anew, near enough that a bowl whose data term rises by 50 a sd away
/// along every knob moves the misfit by 0.3 on average (7 knobs × 100 ×
/// 0.02²), where the whole trials' jitter is tens to hundreds.
pub const JITTER_SD: f64 = 0.02;

/// The one-sided 95 % points of Student's t with 1, 2, ... degrees of
/// freedom, as many as a [`Roughness`] can have (its points less one).
const T_ONE_SIDED_95: [f64; JITTER_POINTS - 1] = [
    6.313_752, 2.919_986, 2.353_363, 2.131_847, 2.015_048, 1.943_180, 1.894_579,
];

/// What one fit did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    /// Every knob's estimate, in [`Knob::ALL`] order.
    pub estimates: Vec<KnobEstimate>,
    /// The loss at the fit's start (the previous fit, or the nominal world).
    pub start_loss: f64,
    /// The loss at the fitted knobs.
    pub loss: f64,
    /// Real trials fitted.
    pub trials: usize,
    /// Real trials so far left out: no telemetry, or missing or non-finite
    /// samples.
    pub dropped: usize,
    /// Trials simulated by the fit (each [`GroundingConfig::seconds`] long).
    pub simulated: usize,
    /// With the identification: how many times larger than the loss's
    /// scales assume the fitted trials' misfit about the fit is
    /// ([`Roughness::level`]; the data term's reduced
    /// χ², at least 1). The probes' rises and curvatures are divided by it,
    /// so a fit that reproduces its trials no better than this is not read
    /// as certain.
    pub misfit_ratio: Option<f64>,
    /// With the identification: the loss's jitter about the fit, from
    /// which (not the fit's own, luckiest, misfit) the probes' rises are
    /// read, and which they must exceed.
    pub roughness: Option<Roughness>,
    /// Wall time of the fit, in s.
    pub seconds: f64,
}

impl Fit {
    /// The knobs the data could not identify within [`IDENTIFIED_WITHIN`]
    /// (or that this fit did not probe), by key.
    pub fn unidentified(&self) -> Vec<&'static str> {
        self.estimates
            .iter()
            .filter(|e| e.verdict() != Verdict::Identified)
            .map(|e| e.knob.key())
            .collect()
    }

    /// The knobs not identified, in words: "within 20 %: a, b" or "within
    /// 20 %: none".
    pub fn unidentified_in_words(&self) -> String {
        let knobs = self.unidentified();
        format!(
            "within {:.0} %: {}",
            100.0 * IDENTIFIED_WITHIN,
            if knobs.is_empty() {
                "none".to_owned()
            } else {
                knobs.join(", ")
            }
        )
    }
}

/// A fit's loss at a point, and the part of it the trials make.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LossAt {
    /// The loss the fit minimises: `0.5 (data term + prior term)`.
    pub loss: f64,
    /// The trials' misfit alone (the data term before [`MisfitScales`]
    /// weighs it), summed over the trials.
    pub misfit: f64,
}

/// The last fit of a run against the stand-in's own knob values
/// ([`Grounder::against`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthCheck {
    /// Trials of the last fit, on which every loss here is measured.
    pub trials: usize,
    /// The loss at each of [`TruthCheck::PATH`]'s steps from the fit (0)
    /// to the truth (1), straight in the knobs' unit cube: the first is the
    /// fit's own loss, the last the truth's.
    pub path: Vec<LossAt>,
    /// The loss at the fit with one knob moved to its true value.
    pub one_at_a_time: Vec<(Knob, LossAt)>,
    /// Knobs whose true value is outside the fit's bounds (taken at the
    /// bound).
    pub outside: Vec<Knob>,
}

impl TruthCheck {
    /// The steps of [`TruthCheck::path`], from the fit to the truth.
    pub const PATH: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

    /// The loss at the fit.
    pub fn at_fit(&self) -> LossAt {
        self.path[0]
    }

    /// The loss at the truth's knob values.
    pub fn at_truth(&self) -> LossAt {
        self.path[self.path.len() - 1]
    }

    /// The highest loss strictly between the fit and the truth on the
    /// straight line, when it is above both ends: a rise between them (a
    /// search need not go that way, but a rough or two-basin loss shows
    /// here).
    pub fn barrier(&self) -> Option<LossAt> {
        let ends = self.at_fit().loss.max(self.at_truth().loss);
        self.path[1..self.path.len() - 1]
            .iter()
            .copied()
            .filter(|l| l.loss > ends)
            .max_by(|a, b| a.loss.total_cmp(&b.loss))
    }
}

/// Phase bins of a gait cycle in the accelerometer signature a fit compares.
pub const PHASE_BINS: usize = 8;

/// A trial's features: how long it stood within the span, and its
/// accelerometer's signature while it stood: the mean reading in each
/// eighth of the gait's cycle (the oscillator's period), and the spread
/// of the readings.
///
/// A stand-in robot is chaotic: a hair's change of mass or strength moves
/// a trial's trajectory by a step within seconds, so readings compared
/// instant by instant (or window by window) differ as much between two
/// trials of one gait as between two robots. Averaged over the cycles of
/// the gait, the readings are the gait's limit cycle: how far the torso
/// sways and leans in each phase of the step, which is what mass,
/// strength and lag change, and which repeats from trial to trial.
#[derive(Debug, Clone, PartialEq)]
struct Features {
    stood_s: f64,
    /// Mean reading (x, y) per phase bin, in m/s^2; `None` when the robot
    /// fell before a whole cycle.
    cycle: Option<[[f64; 2]; PHASE_BINS]>,
    /// The standard deviation of each axis over the span, in m/s^2.
    spread: [f64; 2],
    /// Where the trial ended (forward, left), in mm, when the span reached
    /// its end.
    end_mm: Option<[f64; 2]>,
}

impl Features {
    /// The features of `accelerometer` (one reading per `period_s`, the
    /// first at `period_s`) over the first `span_s` of a gait cycling at
    /// `frequency` Hz (a span cut short where the trial ended, as a kick
    /// ends at its goal), or `None` if a reading in it is not finite or
    /// the readings stop before the span ends without a fall.
    fn of(
        accelerometer: &[[f32; 2]],
        period_s: f32,
        fell_at_s: Option<f32>,
        span_s: f32,
        frequency: f32,
    ) -> Option<Features> {
        if !(period_s.is_finite() && period_s > 0.0 && frequency.is_finite() && frequency > 0.0) {
            return None;
        }
        let stood_s = fell_at_s.map_or(span_s, |t| t.min(span_s));
        let readings = ((stood_s / period_s).round() as usize).min(accelerometer.len());
        if (readings as f32 + 1.0) * period_s < stood_s {
            return None;
        }
        let used = &accelerometer[..readings];
        if used.iter().flatten().any(|v| !v.is_finite()) {
            return None;
        }
        let mut sums = [[0.0f64; 2]; PHASE_BINS];
        let mut counts = [0usize; PHASE_BINS];
        let mut total = [0.0f64; 2];
        for (k, r) in used.iter().enumerate() {
            let t = f64::from(period_s) * (k + 1) as f64;
            let phase = (t * f64::from(frequency)).fract();
            let bin = ((phase * PHASE_BINS as f64) as usize).min(PHASE_BINS - 1);
            counts[bin] += 1;
            for a in 0..2 {
                sums[bin][a] += f64::from(r[a]);
                total[a] += f64::from(r[a]);
            }
        }
        let n = used.len().max(1) as f64;
        let mean = [total[0] / n, total[1] / n];
        let spread = [0, 1].map(|a| {
            (used
                .iter()
                .map(|r| (f64::from(r[a]) - mean[a]).powi(2))
                .sum::<f64>()
                / n)
                .sqrt()
        });
        let whole_cycle = f64::from(stood_s) * f64::from(frequency) >= 1.0;
        let cycle = (whole_cycle && counts.iter().all(|&c| c > 0)).then(|| {
            let mut cycle = [[0.0; 2]; PHASE_BINS];
            for (bin, c) in cycle.iter_mut().enumerate() {
                for a in 0..2 {
                    c[a] = sums[bin][a] / counts[bin] as f64;
                }
            }
            cycle
        });
        Some(Features {
            stood_s: f64::from(stood_s),
            cycle,
            spread,
            end_mm: None,
        })
    }

    /// This trial's loss term against the `real` one.
    fn misfit(&self, real: &Features) -> f64 {
        let squared =
            |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum() };
        let fall = ((self.stood_s - real.stood_s) / S_FALL).powi(2);
        let spread = squared(&self.spread, &real.spread) / (S_ACCEL * S_ACCEL);
        let cycle = match (&self.cycle, &real.cycle) {
            (Some(s), Some(r)) => {
                s.iter().zip(r).map(|(a, b)| squared(a, b)).sum::<f64>()
                    / (PHASE_BINS as f64 * S_ACCEL * S_ACCEL)
            }
            _ => 0.0,
        };
        let end = match (self.end_mm, real.end_mm) {
            (Some(s), Some(r)) => squared(&s, &r) / (S_POSITION * S_POSITION),
            _ => 0.0,
        };
        fall + spread + cycle + end
    }

    /// What [`Features::misfit`] against this real trial would be on
    /// average if the simulation were right and the real trial differed
    /// from it only by the scales' noise: each squared residual over its
    /// scale is 1 on average, so the standing time counts 1, the spread 2
    /// (two axes), the cycle 2 (16 residuals weighted 1/8) and the end
    /// position 2, the last two when the real trial has them.
    fn expected_misfit(&self) -> f64 {
        1.0 + 2.0
            + if self.cycle.is_some() { 2.0 } else { 0.0 }
            + if self.end_mm.is_some() { 2.0 } else { 0.0 }
    }

    /// The same features, with the trial's end position.
    fn ending_at(self, end_mm: Option<[f64; 2]>) -> Features {
        Features { end_mm, ..self }
    }

    /// This real trial's loss term against several simulated trials of
    /// its gait: a synthetic likelihood (Wood 2010, for chaotic dynamics).
    /// Each statistic's residual is the real value's distance from the
    /// simulated trials' mean, over its scale widened by their spread
    /// (`s² = S² + v`, `v` their sample variance), plus `ln(s² / S²)`, so
    /// that knobs which make the simulation erratic do not buy a fit. A
    /// statistic counts over the trials that have it (a cycle, those that
    /// stood a whole one; an end position, those whose span reached it).
    fn misfit_against(real: &Features, replicates: &[Features]) -> f64 {
        let mut total = 0.0;
        let mut residual = |values: &[f64], real: f64, scale: f64, weight: f64| {
            if values.is_empty() {
                return;
            }
            let n = values.len() as f64;
            let mean = values.iter().sum::<f64>() / n;
            let variance = if values.len() > 1 {
                values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
            } else {
                0.0
            };
            let widened = scale * scale + variance;
            total += weight * ((mean - real).powi(2) / widened + (widened / (scale * scale)).ln());
        };
        let stood: Vec<f64> = replicates.iter().map(|f| f.stood_s).collect();
        residual(&stood, real.stood_s, S_FALL, 1.0);
        for a in 0..2 {
            let spread: Vec<f64> = replicates.iter().map(|f| f.spread[a]).collect();
            residual(&spread, real.spread[a], S_ACCEL, 1.0);
        }
        if let Some(cycle) = &real.cycle {
            let cycles: Vec<&[[f64; 2]; PHASE_BINS]> =
                replicates.iter().filter_map(|f| f.cycle.as_ref()).collect();
            for (bin, reading) in cycle.iter().enumerate() {
                for a in 0..2 {
                    let values: Vec<f64> = cycles.iter().map(|c| c[bin][a]).collect();
                    residual(&values, reading[a], S_ACCEL, 1.0 / PHASE_BINS as f64);
                }
            }
        }
        if let Some(end) = real.end_mm {
            let ends: Vec<[f64; 2]> = replicates.iter().filter_map(|f| f.end_mm).collect();
            for a in 0..2 {
                let values: Vec<f64> = ends.iter().map(|e| e[a]).collect();
                residual(&values, end[a], S_POSITION, 1.0);
            }
        }
        total
    }
}

/// The oscillator frequency of a gait, in Hz: its cycle.
fn frequency(gait: &Gait) -> f32 {
    match gait {
        Gait::Walk(p) => p.frequency,
        Gait::Kick(p) => p.frequency,
    }
}

/// Fits the learning simulation's knobs to real trials, one fit per real
/// evaluation, each warm-started from the last.
pub struct Grounder {
    simulator: Simulator,
    base: Environment,
    behaviour: Behaviour,
    space: SearchSpace,
    config: GroundingConfig,
    /// The current fit, each knob in its unit interval `[min, max] → [0, 1]`.
    unit: Vec<f64>,
    seed: u64,
    fits: usize,
    /// The trials the last fit reproduced, with their features.
    fitted: Vec<(Gait, Features)>,
}

impl Grounder {
    /// A grounder of `base` (the learning simulation), whose trials
    /// `simulator` runs; `seed` seeds the fits' CMA-ES.
    pub fn new(
        simulator: &Simulator,
        base: &Environment,
        behaviour: Behaviour,
        config: GroundingConfig,
        seed: u64,
    ) -> Result<Self, HostError> {
        config.validate()?;
        let mut settings: Settings = simulator.settings();
        let span = config.seconds.min(settings.trial_seconds(behaviour));
        settings.walk_seconds = span;
        settings.kick_seconds = span;
        let simulator = simulator
            .clone()
            .with_settings(settings)
            .map_err(|source| HostError::Simulation { source })?;
        let unit = Self::unit_of(base)
            .iter()
            .map(|u| u.clamp(0.0, 1.0))
            .collect();
        Ok(Grounder {
            simulator,
            base: base.clone(),
            behaviour,
            space: SearchSpace::from_schema(&behaviour.schema()),
            config,
            unit,
            seed,
            fits: 0,
            fitted: Vec::new(),
        })
    }

    /// The learning simulation with the current fit applied, named
    /// `grounded`.
    pub fn environment(&self) -> Environment {
        let mut environment = self.at(&self.unit);
        // A randomised learning simulation stays randomised, now around the
        // fit.
        environment.trial_noise = self.base.trial_noise.clone();
        environment.name = "grounded".into();
        environment.description = format!(
            "the learning simulation `{}` grounded in {} fit(s) to real trials",
            self.base.name, self.fits
        );
        environment
    }

    /// The unit point of `environment`'s knob values, each `[min, max] →
    /// [0, 1]` of its prior's bounds (outside `[0, 1]` when a value is
    /// outside them).
    fn unit_of(environment: &Environment) -> Vec<f64> {
        Knob::ALL
            .iter()
            .map(|k| {
                let p = k.prior();
                (k.get(environment) - p.min) / (p.max - p.min)
            })
            .collect()
    }

    /// Knob values of a unit point.
    fn values(unit: &[f64]) -> Vec<f64> {
        Knob::ALL
            .iter()
            .zip(unit)
            .map(|(k, &u)| {
                let p = k.prior();
                p.min + u.clamp(0.0, 1.0) * (p.max - p.min)
            })
            .collect()
    }

    /// The world at a unit point, without trial-to-trial changes: a fit
    /// places the centre of the robot's physics (drawn around it, the few
    /// fitted trials would pull the centre toward their seeds' draws).
    fn at(&self, unit: &[f64]) -> Environment {
        let mut environment = self.base.clone();
        environment.trial_noise = Default::default();
        for (knob, value) in Knob::ALL.iter().zip(Self::values(unit)) {
            knob.set(&mut environment, value);
        }
        environment
    }

    fn prior_term(unit: &[f64]) -> f64 {
        Knob::ALL
            .iter()
            .zip(Self::values(unit))
            .map(|(k, v)| {
                let p = k.prior();
                ((v - p.centre) / p.sd).powi(2)
            })
            .sum()
    }

    /// The loss of every unit point in `points` over `trials`, simulated in
    /// one parallel batch.
    fn losses(&self, points: &[Vec<f64>], trials: &[(Gait, Features)]) -> Vec<LossAt> {
        let expected = Self::expected_misfit(trials);
        self.misfits(points, trials)
            .into_iter()
            .zip(points)
            .map(|(misfit, unit)| LossAt {
                loss: 0.5
                    * (self.config.scales.data_term(misfit, expected) + Self::prior_term(unit)),
                misfit,
            })
            .collect()
    }

    /// What the trials' misfit sums to on average when the simulation is
    /// right ([`Features::expected_misfit`]).
    fn expected_misfit(trials: &[(Gait, Features)]) -> f64 {
        trials.iter().map(|(_, f)| f.expected_misfit()).sum()
    }

    /// The trials' summed [`Features::misfit`] at every unit point in
    /// `points`, simulated in one parallel batch.
    ///
    /// Each real trial is compared with [`GroundingConfig::replicates`]
    /// simulated ones (by [`Features::misfit_against`] when there are
    /// several), with the same seeds at every point
    /// ([`Grounder::replicate_seed`]), so that two points differ by their
    /// knobs and not by their draws.
    fn misfits(&self, points: &[Vec<f64>], trials: &[(Gait, Features)]) -> Vec<f64> {
        let replicates = self.config.replicates;
        let environments: Vec<Environment> = points.iter().map(|u| self.replicated_at(u)).collect();
        let jobs: Vec<Job<'_>> = environments
            .iter()
            .flat_map(|environment| {
                trials.iter().enumerate().flat_map(move |(k, (gait, _))| {
                    (0..replicates).map(move |r| Job {
                        gait: *gait,
                        environment,
                        seed: self.replicate_seed(k, r),
                    })
                })
            })
            .collect();
        let runs = self.simulator.run_batch_traced(&jobs);
        let period_s = self.simulator.settings().control_period_s();
        let span_s = self.simulator.settings().trial_seconds(self.behaviour);
        runs.chunks(trials.len() * replicates)
            .map(|runs| {
                runs.chunks(replicates)
                    .zip(trials)
                    .map(|(runs, (gait, real))| {
                        let simulated: Option<Vec<Features>> = runs
                            .iter()
                            .map(|(result, trace)| {
                                let accelerometer: Vec<[f32; 2]> =
                                    trace.rows.iter().map(|r| r.accelerometer).collect();
                                Features::of(
                                    &accelerometer,
                                    period_s,
                                    result.fell_at_s,
                                    span_s.min(result.duration_s),
                                    frequency(gait),
                                )
                                .map(|f| f.ending_at(Some([result.x_mm, result.y_mm])))
                            })
                            .collect();
                        match simulated.as_deref() {
                            Some([one]) => one.misfit(real),
                            Some(many) => Features::misfit_against(real, many),
                            None => f64::INFINITY,
                        }
                    })
                    .sum()
            })
            .collect()
    }

    /// The seed of replicate `r` of fitted trial `k`: `k R + r`, so `k`
    /// for a fit of one trial each (as every fit was before replicates).
    /// Like those, it does not depend on the run's seed: what differs
    /// between runs is the real trials fitted, not how they are simulated.
    fn replicate_seed(&self, k: usize, r: usize) -> u64 {
        (k * self.config.replicates + r) as u64
    }

    /// The world a fit simulates its trials in at a unit point: [`at`]
    /// for one trial per real trial; for more, each also placed by hand as
    /// the learning simulation places its robots (its placement noise,
    /// none of its changes of physics).
    ///
    /// [`at`]: Grounder::at
    fn replicated_at(&self, unit: &[f64]) -> Environment {
        let mut environment = self.at(unit);
        if self.config.replicates > 1 {
            let base = &self.base.trial_noise;
            environment.trial_noise.start_yaw = base.start_yaw;
            environment.trial_noise.start_xy = base.start_xy;
        }
        environment
    }

    /// Fits the knobs to the most recent [`GroundingConfig::trials`] usable
    /// trials of `real` (given oldest first) and keeps the fit; with
    /// `identify`, probes what the trials identify too (two more losses per
    /// knob and one per pair of knobs, a `ProbeDesign`, and
    /// [`JITTER_POINTS`] for its [`Roughness`]: the learner asks it of its
    /// last fit only). With no usable
    /// trial the fit stays where it was.
    pub fn fit(&mut self, real: &[RealTrial<'_>], identify: bool) -> Result<Fit, HostError> {
        let started = Instant::now();
        let (trials, dropped) = self.usable(real)?;
        self.fits += 1;
        let start = self.unit.clone();
        let mut fit = Fit {
            estimates: Vec::new(),
            start_loss: 0.0,
            loss: 0.0,
            trials: trials.len(),
            dropped,
            simulated: 0,
            misfit_ratio: None,
            roughness: None,
            seconds: 0.0,
        };
        if trials.is_empty() {
            self.fitted.clear();
            fit.estimates = Self::priors_at(&start);
            return Ok(fit);
        }
        let mut best_loss = self.losses(std::slice::from_ref(&start), &trials)[0];
        fit.start_loss = best_loss.loss;
        let per_point = trials.len() * self.config.replicates;
        fit.simulated += per_point;
        let mut best = start.clone();
        // The first fit searches the prior's breadth (its spreads are about
        // a fifth of each knob's range); later ones refine the last.
        let sigma = if self.fits == 1 { 0.2 } else { 0.1 };
        let mut cma = CmaEs::new(start, sigma, LAMBDA)?;
        let mut rng = ChaCha8Rng::seed_from_u64(mix(&[self.seed, self.fits as u64]));
        for _ in 0..self.config.evaluations / LAMBDA {
            let samples = cma.ask(&mut rng);
            let points: Vec<Vec<f64>> = samples.iter().map(|s| fold_into_unit(s)).collect();
            let losses = self.losses(&points, &trials);
            fit.simulated += points.len() * per_point;
            let mut order: Vec<usize> = (0..points.len()).collect();
            order.sort_by(|&a, &b| losses[a].loss.total_cmp(&losses[b].loss));
            if losses[order[0]].loss < best_loss.loss {
                best_loss = losses[order[0]];
                best = points[order[0]].clone();
            }
            cma.tell(&order)?;
        }
        if identify {
            let (estimates, ratio, roughness, probes) =
                self.estimates(&best, best_loss.misfit, &trials);
            fit.estimates = estimates;
            fit.misfit_ratio = Some(ratio);
            fit.roughness = roughness;
            fit.simulated += probes;
        } else {
            fit.estimates = Self::estimates_at(&best, |_| None);
        }
        self.unit = best;
        self.fitted = trials;
        fit.loss = best_loss.loss;
        fit.seconds = started.elapsed().as_secs_f64();
        Ok(fit)
    }

    /// The most recent [`GroundingConfig::trials`] usable trials of `real`
    /// (given oldest first), newest first, with their features; and how
    /// many were left out for missing or non-finite telemetry.
    fn usable(&self, real: &[RealTrial<'_>]) -> Result<(Vec<(Gait, Features)>, usize), HostError> {
        let span_s = self.simulator.settings().trial_seconds(self.behaviour);
        let mut dropped = 0;
        let mut trials: Vec<(Gait, Features)> = Vec::new();
        for trial in real.iter().rev() {
            let gait = self.gait(trial.x)?;
            // The end position counts when the span reaches the trial's end.
            let reached = trial.duration_s.is_some_and(|d| d <= span_s);
            let features = trial.telemetry.and_then(|t| {
                Features::of(
                    &t.accelerometer,
                    t.period_s,
                    trial.fell_at_s,
                    trial.duration_s.map_or(span_s, |d| span_s.min(d)),
                    frequency(&gait),
                )
                .map(|f| f.ending_at(trial.end_mm.filter(|_| reached)))
            });
            match features {
                Some(features) if trials.len() < self.config.trials => {
                    trials.push((gait, features));
                }
                Some(_) => {}
                None => dropped += 1,
            }
        }
        Ok((trials, dropped))
    }

    /// The last fit against a stand-in robot whose knobs are known: the
    /// loss on the trials it reproduced at the fit, at `truth`'s knob
    /// values (in the learning simulation, simulated as the fit simulates
    /// its points), on the straight line between, and with one knob at a time moved to its
    /// true value. `None` before a fit with trials.
    ///
    /// This is for the report, never the learner (which may not know what
    /// it faces): it tells a fit that stopped short of a better point (the
    /// optimiser's budget, a local minimum) from trials that prefer the
    /// fit to the truth (what they cannot identify).
    pub fn against(&self, truth: &Environment) -> Option<TruthCheck> {
        if self.fitted.is_empty() {
            return None;
        }
        let true_unit = Self::unit_of(truth);
        let outside = Knob::ALL
            .iter()
            .zip(&true_unit)
            .filter(|(_, u)| !(0.0..=1.0).contains(*u))
            .map(|(&k, _)| k)
            .collect();
        let true_unit: Vec<f64> = true_unit.iter().map(|u| u.clamp(0.0, 1.0)).collect();
        let along: Vec<Vec<f64>> = TruthCheck::PATH
            .iter()
            .map(|t| {
                self.unit
                    .iter()
                    .zip(&true_unit)
                    .map(|(f, u)| f + t * (u - f))
                    .collect()
            })
            .collect();
        let one_knob: Vec<Vec<f64>> = (0..Knob::ALL.len())
            .map(|i| {
                let mut point = self.unit.clone();
                point[i] = true_unit[i];
                point
            })
            .collect();
        let points: Vec<Vec<f64>> = along.iter().chain(&one_knob).cloned().collect();
        let mut losses = self.losses(&points, &self.fitted).into_iter();
        let path = losses.by_ref().take(along.len()).collect();
        let one_at_a_time = Knob::ALL.iter().copied().zip(losses).collect();
        Some(TruthCheck {
            trials: self.fitted.len(),
            path,
            one_at_a_time,
            outside,
        })
    }

    /// The knobs' values at `unit`, knob `Knob::ALL[i]` with
    /// `identification(i)`.
    fn estimates_at(
        unit: &[f64],
        identification: impl Fn(usize) -> Option<Identification>,
    ) -> Vec<KnobEstimate> {
        Knob::ALL
            .iter()
            .zip(Self::values(unit))
            .enumerate()
            .map(|(i, (&knob, value))| KnobEstimate {
                knob,
                value,
                prior: knob.prior(),
                identification: identification(i),
            })
            .collect()
    }

    /// The estimates of a fit that had no data: the values at `unit`, each
    /// as uncertain as its prior.
    fn priors_at(unit: &[f64]) -> Vec<KnobEstimate> {
        Self::estimates_at(unit, |i| {
            Some(Identification {
                posterior_sd: Knob::ALL[i].prior().sd,
                identified_alone: false,
                pinned: false,
                trades_with: None,
            })
        })
    }

    /// Each knob's identification at the fit `unit` (where the trials'
    /// misfit is `fitted`): the knobs probed a prior sd about the fit,
    /// alone and in pairs ([`ProbeDesign`]), and what the data term of the
    /// loss says of them, read from the loss's [`Roughness`] about the fit
    /// (`fitted` when none of its points reproduced the trials) and
    /// widened by the fit's misfit ratio. Returned with them: the ratio,
    /// the roughness (`None` when nothing was probed) and the trials the
    /// probes simulated.
    ///
    /// The loss's scales are the noise of a repeated trial; a simulation
    /// that cannot reproduce its trials that closely (a model of merged
    /// joints fitted to a robot with all of them, a chaotic gait) leaves a
    /// data term many times what the scales expect, and every probe then
    /// rises by more than the 95 % bound however little the data say.
    /// Dividing by the reduced χ² (the data term over its expectation,
    /// ½ (Σ expected misfit − knobs)) is the least-squares practice of
    /// scaling a fit's covariance by its residuals (a Birge ratio).
    fn estimates(
        &self,
        unit: &[f64],
        fitted: f64,
        trials: &[(Gait, Features)],
    ) -> (Vec<KnobEstimate>, f64, Option<Roughness>, usize) {
        if !fitted.is_finite() {
            // No point of the fit reproduced the trials at all: nothing to
            // probe about.
            return (Self::priors_at(unit), 1.0, None, 0);
        }
        // One prior sd of each knob, in its unit interval.
        let sd_unit: Vec<f64> = Knob::ALL
            .iter()
            .map(|k| {
                let p = k.prior();
                p.sd / (p.max - p.min)
            })
            .collect();
        let room: Vec<[f64; 2]> = unit
            .iter()
            .zip(&sd_unit)
            .map(|(&u, &h)| {
                let u = u.clamp(0.0, 1.0);
                [u / h, (1.0 - u) / h]
            })
            .collect();
        let design = ProbeDesign::about(&room);
        let at = |d: &[f64]| -> Vec<f64> {
            unit.iter()
                .zip(d)
                .zip(&sd_unit)
                .map(|((&u, &d), &h)| (u + d * h).clamp(0.0, 1.0))
                .collect()
        };
        // A stream of its own, salted apart from the fit's CMA-ES one: the
        // fit and what the learner does with it are as without it.
        let mut rng =
            ChaCha8Rng::seed_from_u64(mix(&[self.seed, self.fits as u64, JITTER_POINTS as u64]));
        let mut points: Vec<Vec<f64>> = design.displacements.iter().map(|d| at(d)).collect();
        for _ in 0..JITTER_POINTS {
            let d: Vec<f64> = (0..unit.len())
                .map(|_| JITTER_SD * rng.sample::<f64, _>(StandardNormal))
                .collect();
            points.push(at(&d));
        }
        // The data say what they say whatever the fit's weighting
        // ([`MisfitScales`]), so the probes compare the trials' misfit
        // itself, half of it being the data term.
        let mut misfits = self.misfits(&points, trials);
        let roughness = Roughness::of(&misfits.split_off(design.displacements.len()), fitted);
        let expected = Self::expected_misfit(trials) - Knob::ALL.len() as f64;
        let ratio = if expected > 0.0 {
            (roughness.level / expected).max(1.0)
        } else {
            1.0
        };
        let rises = data_term_rises(&misfits, roughness.level, ratio);
        let identifications = design.read(&rises, roughness.rise_allowance(ratio), &Knob::ALL);
        let estimates = Self::estimates_at(unit, |i| Some(identifications[i]));
        (
            estimates,
            ratio,
            Some(roughness),
            points.len() * trials.len() * self.config.replicates,
        )
    }

    fn gait(&self, x: &[f64]) -> Result<Gait, HostError> {
        crate::evaluator::gait_at(self.behaviour, &self.space, x)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use gaitlab_sim::ModelDetail;

    use super::*;
    use crate::evaluator::{Candidate, Evaluator, SimEvaluator};

    const PERIOD: f32 = 1.0 / 80.0;

    #[test]
    fn features_are_the_mean_reading_per_phase_of_the_cycle() {
        // A 1-Hz gait at 80 Hz: x is the bin number of the reading's
        // phase, y is a constant -0.5 but for one spike.
        let bin = |k: usize| (((k + 1) as f64 / 80.0).fract() * 8.0) as usize;
        let mut readings: Vec<[f32; 2]> = (0..400).map(|k| [bin(k) as f32, -0.5]).collect();
        let f = Features::of(&readings, PERIOD, None, 5.0, 1.0).unwrap();
        assert_eq!(f.stood_s, 5.0);
        let cycle = f.cycle.unwrap();
        for (b, c) in cycle.iter().enumerate() {
            assert!(
                (c[0] - b as f64).abs() < 1e-9 && (c[1] + 0.5).abs() < 1e-9,
                "{cycle:?}"
            );
        }
        assert!(f.spread[1] < 1e-9, "{:?}", f.spread);
        readings[100][1] = 40.0 - 0.5;
        let spiked = Features::of(&readings, PERIOD, None, 5.0, 1.0).unwrap();
        assert!((spiked.spread[1] - (400.0f64 - 1.0).sqrt() * 40.0 / 400.0).abs() < 1e-3);
        // A fall at 1.3 s ends the comparison there; one at 0.6 s comes
        // before a whole cycle, which leaves the spread alone to compare.
        let fell = Features::of(&readings, PERIOD, Some(1.3), 5.0, 1.0).unwrap();
        assert_eq!(fell.stood_s, f64::from(1.3f32));
        assert!(fell.cycle.is_some());
        let early = Features::of(&readings, PERIOD, Some(0.6), 5.0, 1.0).unwrap();
        assert!(early.cycle.is_none());
    }

    #[test]
    fn telemetry_with_gaps_or_non_finite_readings_is_not_fitted() {
        let mut readings = vec![[0.1f32, 0.2]; 400];
        let of = |r: &[[f32; 2]], fell| Features::of(r, PERIOD, fell, 5.0, 0.93);
        assert!(of(&readings, None).is_some());
        // The readings stop at 2.5 s of a 5-s span, with no fall.
        assert!(of(&readings[..200], None).is_none());
        // ... which is fine when the robot fell at 2.5 s.
        assert!(of(&readings[..200], Some(2.5)).is_some());
        readings[123][1] = f32::NAN;
        assert!(of(&readings, None).is_none());
        readings[123][1] = f32::INFINITY;
        assert!(of(&readings, None).is_none());
        assert!(Features::of(&readings, 0.0, None, 5.0, 0.93).is_none());
    }

    #[test]
    fn the_misfit_is_zero_on_the_same_trial_and_grows_with_the_difference() {
        let readings: Vec<[f32; 2]> = (0..400).map(|k| [(k as f32 * 0.1).sin(), 0.0]).collect();
        let of = |r: &[[f32; 2]], fell| Features::of(r, PERIOD, fell, 5.0, 1.0).unwrap();
        let real = of(&readings, None);
        assert_eq!(real.misfit(&real), 0.0);
        // Every phase's mean S_ACCEL off, the spread unchanged: one unit.
        let shifted: Vec<[f32; 2]> = readings.iter().map(|r| [r[0] + 0.3, r[1]]).collect();
        let off = of(&shifted, None);
        assert!(
            (off.misfit(&real) - 1.0).abs() < 1e-6,
            "{}",
            off.misfit(&real)
        );
        // Falling 2 s early costs (2 / S_FALL)^2 more than the readings.
        let early = of(&readings, Some(3.0));
        let readings_only = Features {
            stood_s: real.stood_s,
            ..early.clone()
        }
        .misfit(&real);
        assert!((early.misfit(&real) - readings_only - 4.0).abs() < 1e-6);
        // Ending S_POSITION off costs one more, when both ends are known.
        let ended = |x: f64| real.clone().ending_at(Some([x, 0.0]));
        assert!((ended(350.0).misfit(&ended(300.0)) - 1.0).abs() < 1e-9);
        assert_eq!(ended(350.0).misfit(&real), 0.0, "no real end, no term");
    }

    #[test]
    fn a_trial_is_judged_by_its_replicates_mean_and_spread() {
        let readings: Vec<[f32; 2]> = (0..400).map(|k| [(k as f32 * 0.1).sin(), 0.5]).collect();
        let of = |fell| Features::of(&readings, PERIOD, fell, 5.0, 1.0).unwrap();
        let real = of(None).ending_at(Some([300.0, 0.0]));
        let at = |x: f64| of(None).ending_at(Some([x, 0.0]));
        // Replicates that agree are one trial: the misfit without them.
        let same = [at(400.0), at(400.0), at(400.0)];
        let one = at(400.0).misfit(&real);
        assert!((one - 4.0).abs() < 1e-9, "{one}");
        assert!((Features::misfit_against(&real, &same) - one).abs() < 1e-9);
        // Spread by 200 mm about the same mean, they make a 100-mm miss
        // cheap, at the price of the log of the widened scale.
        let spread = [at(200.0), at(400.0), at(600.0)];
        let widened: f64 = 1.0 + 200.0f64.powi(2) / S_POSITION.powi(2);
        let expected = 4.0 / widened + widened.ln();
        let misfit = Features::misfit_against(&real, &spread);
        assert!(
            (misfit - expected).abs() < 1e-9,
            "{misfit} against {expected}"
        );
        // A statistic counts over the replicates that have it: one that
        // fell before a whole cycle adds its standing time only.
        let fell = of(Some(0.6)).ending_at(None);
        let with_fall = Features::misfit_against(&real, &[at(400.0), at(400.0), fell]);
        assert!(with_fall > one, "{with_fall}");
    }

    #[test]
    fn bad_grounding_constants_are_refused_naming_their_key() {
        let bad = [
            (
                GroundingConfig {
                    evaluations: 3,
                    ..Default::default()
                },
                "grounding_evaluations",
            ),
            (
                GroundingConfig {
                    seconds: 0.2,
                    ..Default::default()
                },
                "grounding_seconds",
            ),
            (
                GroundingConfig {
                    seconds: f32::NAN,
                    ..Default::default()
                },
                "grounding_seconds",
            ),
            (
                GroundingConfig {
                    trials: 0,
                    ..Default::default()
                },
                "grounding_trials",
            ),
            (
                GroundingConfig {
                    replicates: 0,
                    ..Default::default()
                },
                "grounding_replicates",
            ),
        ];
        for (config, key) in bad {
            match config.validate() {
                Err(HostError::InvalidConfig { key: k, .. }) => assert_eq!(k, key),
                other => panic!("{config:?}: {other:?}"),
            }
        }
        GroundingConfig::default().validate().unwrap();
    }

    #[test]
    fn knobs_read_and_write_the_profile_keys_they_name() {
        let mut environment = Environment::nominal();
        for (k, knob) in Knob::ALL.iter().enumerate() {
            let p = knob.prior();
            assert!(
                p.min <= p.centre && p.centre <= p.max && p.sd > 0.0,
                "{knob:?}"
            );
            assert!(
                (knob.get(&environment) - p.centre).abs() < 1e-6,
                "{knob:?} is nominal"
            );
            let value = p.min + (p.max - p.min) * (k as f64 + 1.0) / 9.0;
            knob.set(&mut environment, value);
            assert!((knob.get(&environment) - value).abs() < 1e-6, "{knob:?}");
        }
        let text = environment.to_toml("");
        for knob in Knob::ALL {
            let leaf = knob.key().rsplit('.').next().unwrap();
            assert!(
                text.contains(&format!("{leaf} = ")),
                "{} in\n{text}",
                knob.key()
            );
        }
    }

    #[test]
    fn the_randomised_simulation_spreads_each_knob_by_its_prior() {
        let randomised = Environment::named("randomised").unwrap();
        assert_eq!(randomised.model, gaitlab_sim::ModelDetail::Driven);
        for knob in Knob::ALL {
            assert!(
                (knob.get(&randomised) - knob.prior().centre).abs() < 1e-6,
                "{knob:?} is centred on its prior"
            );
            assert!(
                (knob.spread(&randomised) - knob.prior().sd).abs() < 1e-6,
                "{knob:?}: robots/simulation/randomised.toml spreads it by {}, its prior by {}",
                knob.spread(&randomised),
                knob.prior().sd
            );
        }
        assert_eq!(Knob::ServoLatency.spread(&Environment::nominal()), 0.0);
    }

    /// The Robovie-M with walking trials of `seconds`.
    pub(crate) fn walking_simulator(seconds: f32) -> Simulator {
        let settings = Settings {
            walk_seconds: seconds,
            ..Settings::default()
        };
        Simulator::robovie_m()
            .unwrap()
            .with_settings(settings)
            .unwrap()
    }

    /// Real trials of `count` gaits around the defaults on `truth`, with
    /// telemetry.
    fn trials_on(
        simulator: &Simulator,
        truth: &Environment,
        count: usize,
    ) -> (Vec<Vec<f64>>, Vec<crate::evaluator::Evaluation>) {
        let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
        let start = space.default_unit();
        let xs: Vec<Vec<f64>> = (0..count)
            .map(|k| {
                start
                    .iter()
                    .enumerate()
                    .map(|(i, &s)| (s + 0.04 * ((i * 7 + k * 3) % 5) as f64 - 0.08).clamp(0.0, 1.0))
                    .collect()
            })
            .collect();
        let mut real = SimEvaluator::new(simulator.clone(), truth.clone(), Behaviour::Walk)
            .with_telemetry(true);
        let batch: Vec<Candidate<'_>> = xs
            .iter()
            .enumerate()
            .map(|(k, x)| Candidate::new(x, k as u64))
            .collect();
        let evaluations = real.evaluate(&batch).unwrap();
        (xs, evaluations)
    }

    #[test]
    fn the_truth_check_runs_from_the_fits_own_loss_to_the_robots_knobs() {
        // The truth is the learning simulation itself with weaker servos
        // and a heavier torso, without trial noise: at its knobs the fit's
        // trials are reproduced exactly.
        let simulator = walking_simulator(2.0);
        let mut base = Environment::nominal();
        base.model = ModelDetail::Driven;
        let mut truth = base.clone();
        Knob::ServoStrength.set(&mut truth, 0.7);
        Knob::TorsoMass.set(&mut truth, 1.35);
        let (xs, evaluations) = trials_on(&simulator, &truth, 3);
        let trials: Vec<RealTrial<'_>> = xs
            .iter()
            .zip(&evaluations)
            .map(|(x, e)| RealTrial::of(x, e))
            .collect();
        let config = GroundingConfig {
            evaluations: 8,
            seconds: 2.0,
            trials: 8,
            scales: MisfitScales::Assumed,
            replicates: 1,
        };
        let mut grounder = Grounder::new(&simulator, &base, Behaviour::Walk, config, 1).unwrap();
        assert!(grounder.against(&truth).is_none(), "no fit yet");
        let fit = grounder.fit(&trials, false).unwrap();
        let check = grounder.against(&truth).unwrap();
        assert_eq!(check.trials, 3);
        assert_eq!(check.path.len(), TruthCheck::PATH.len());
        assert_eq!(
            check.at_fit().loss,
            fit.loss,
            "the fit's own loss, to the bit"
        );
        assert_eq!(check.at_truth().misfit, 0.0, "{check:?}");
        // One generation of CMA-ES stops short of the truth.
        assert!(check.at_truth().loss < check.at_fit().loss, "{check:?}");
        assert_eq!(check.one_at_a_time.len(), Knob::ALL.len());
        assert!(check.outside.is_empty());
        // A robot beyond a knob's bounds is named, and checked at the bound.
        let mut beyond = truth.clone();
        Knob::ServoStrength.set(&mut beyond, Knob::ServoStrength.prior().max + 0.5);
        let check = grounder.against(&beyond).unwrap();
        assert_eq!(check.outside, vec![Knob::ServoStrength]);
        assert!(check.at_truth().loss.is_finite());

        // With two replicates placed by hand, each real trial is simulated
        // twice per point, and the check measures what the fit minimised.
        let mut placed = base.clone();
        placed.trial_noise.start_yaw = 0.02;
        placed.trial_noise.start_xy = 0.003;
        let config = GroundingConfig {
            replicates: 2,
            ..config
        };
        let mut grounder = Grounder::new(&simulator, &placed, Behaviour::Walk, config, 1).unwrap();
        let fit = grounder.fit(&trials, false).unwrap();
        assert_eq!(fit.simulated, (1 + 8) * 3 * 2);
        let check = grounder.against(&truth).unwrap();
        assert_eq!(check.at_fit().loss, fit.loss);
        assert!(
            check.at_truth().misfit > 0.0,
            "placed otherwise than the real trials: {check:?}"
        );
    }

    #[test]
    fn a_fit_moves_the_simulation_toward_a_robot_whose_knobs_are_known() {
        // The truth is the learning model itself with weaker servos and a
        // heavier torso, so that a perfect fit exists; trials of 3 s.
        let simulator = walking_simulator(3.0);
        let mut truth = Environment::nominal();
        truth.model = ModelDetail::Driven;
        Knob::ServoStrength.set(&mut truth, 0.7);
        Knob::TorsoMass.set(&mut truth, 1.35);
        let (xs, evaluations) = trials_on(&simulator, &truth, 4);
        let mut trials: Vec<RealTrial<'_>> = xs
            .iter()
            .zip(&evaluations)
            .map(|(x, e)| RealTrial::of(x, e))
            .collect();
        // A fifth trial whose telemetry is corrupt is left out and counted.
        let mut corrupt = evaluations[0].record.telemetry.clone().unwrap();
        corrupt.accelerometer[10][0] = f32::NAN;
        trials.insert(
            0,
            RealTrial {
                telemetry: Some(&corrupt),
                ..trials[0]
            },
        );

        let config = GroundingConfig {
            evaluations: 48,
            seconds: 3.0,
            trials: 8,
            scales: MisfitScales::Assumed,
            replicates: 1,
        };
        let nominal = Environment::nominal();
        let mut grounder = Grounder::new(&simulator, &nominal, Behaviour::Walk, config, 1).unwrap();
        let first = grounder.fit(&trials, false).unwrap();
        let second = grounder.fit(&trials, true).unwrap();
        assert_eq!((first.trials, first.dropped), (4, 1));
        // Only the fit asked to identify probes the knobs, two losses each
        // and one per pair over the 4 trials (fewer where a knob sits on a
        // bound), and the loss's jitter at JITTER_POINTS more.
        assert!(first.estimates.iter().all(|e| e.identification.is_none()));
        assert!(second.estimates.iter().all(|e| e.identification.is_some()));
        let n = Knob::ALL.len();
        let probes = second.simulated - first.simulated;
        assert!(
            probes > JITTER_POINTS * 4 && probes <= (2 * n + n * (n - 1) / 2 + JITTER_POINTS) * 4,
            "{probes}"
        );
        assert!(
            second
                .roughness
                .is_some_and(|r| r.points == JITTER_POINTS && r.sd >= 0.0)
        );
        assert_eq!(first.roughness, None, "only an identifying fit measures it");
        assert_eq!(first.unidentified().len(), Knob::ALL.len());
        assert!(
            second.loss <= first.loss && first.loss < 0.7 * first.start_loss,
            "{first:?}"
        );
        assert_eq!(
            second.start_loss, first.loss,
            "the second fit starts from the first"
        );
        let fitted = grounder.environment();
        assert_eq!(
            (fitted.name.as_str(), fitted.model),
            ("grounded", ModelDetail::Driven)
        );
        assert_eq!(fitted.trial_noise, nominal.trial_noise);
        // A randomised learning simulation stays randomised around the fit.
        let randomised = Environment::named("randomised").unwrap();
        let around = Grounder::new(&simulator, &randomised, Behaviour::Walk, config, 1).unwrap();
        assert_eq!(around.environment().trial_noise, randomised.trial_noise);
        for knob in [Knob::ServoStrength, Knob::TorsoMass] {
            let (got, want) = (knob.get(&fitted), knob.get(&truth));
            assert!(
                (got - want).abs() < 0.2 * want,
                "{}: fitted {got}, truth {want}\n{second:#?}",
                knob.key()
            );
        }
        assert!(second.misfit_ratio.is_some_and(|r| r >= 1.0), "{second:?}");
        assert_eq!(first.misfit_ratio, None, "only an identifying fit has one");
    }

    /// The rises of a data term `loss` (in prior sds about the fit) at
    /// every probe of `design`.
    fn rises_of(design: &ProbeDesign, loss: impl Fn(&[f64]) -> f64) -> Vec<f64> {
        design.displacements.iter().map(|d| loss(d)).collect()
    }

    #[test]
    fn a_knob_probed_alone_is_identified_by_its_rises() {
        let prior = Knob::FootFriction.prior();
        let design = ProbeDesign::about(&[[5.0, 0.5]]);
        // One sd below; above, only the half sd to the bound.
        assert_eq!(design.displacements, vec![vec![-1.0], vec![0.5]]);
        assert!(design.pairs.is_empty());
        // A rise of 8 a sd away on both sides: rejected at face value, not
        // when the fit misses its trials 10 times over (the rises are
        // divided by the misfit ratio before they are read).
        let read = |rises: &[f64]| design.read(rises, 0.0, &[Knob::FootFriction])[0];
        // Misfits of 20 and 8 over a fit's 4: rises of 8 and 2, or 0.8 and
        // 0.2 read 10 times weaker.
        let rises = |ratio| data_term_rises(&[20.0, 8.0], 4.0, ratio);
        assert_eq!(rises(1.0), vec![8.0, 2.0]);
        let (plain, widened) = (read(&rises(1.0)), read(&rises(10.0)));
        assert!(plain.pinned && !widened.pinned);
        // Precision = 2 (r₊/a + r₋/b) / (a + b) + 1 (in prior sds): 17 and
        // 2.6.
        assert!((plain.posterior_sd - prior.sd / 17.0f64.sqrt()).abs() < 1e-12);
        assert!((widened.posterior_sd - prior.sd / 2.6f64.sqrt()).abs() < 1e-12);
        assert_eq!(plain.trades_with, None, "no other knob");
        // A side that falls identifies nothing; a simulation that failed
        // (an infinite misfit) is a rise, not a NaN.
        assert!(!read(&[8.0, -1.0]).pinned);
        let failed = read(&[f64::INFINITY, 2.0]);
        assert!(failed.pinned && failed.posterior_sd.is_finite());
        // A side nearer its bound than half a sd is not probed: a rough
        // loss's rise over 0.04 sd would read as a curvature of 1250 rises.
        let at_bound = ProbeDesign::about(&[[0.04, 5.0]]);
        assert_eq!(at_bound.displacements, vec![vec![1.0]]);
        let at_bound = at_bound.read(&[0.5], 0.0, &[Knob::FootFriction])[0];
        assert!(!at_bound.pinned);
        assert!((at_bound.posterior_sd - prior.sd / 2.0f64.sqrt()).abs() < 1e-12);
        // No room on either side: no probe, and the prior's spread.
        let none = ProbeDesign::about(&[[0.0, 0.0]]);
        assert!(none.displacements.is_empty());
        assert!(ProbeDesign::about(&[[0.3, 0.49]]).displacements.is_empty());
        let none = none.read(&[], 0.0, &[Knob::FootFriction])[0];
        assert!(!none.pinned && none.posterior_sd == prior.sd);
    }

    /// The posterior sds, in prior sds, and correlation of a data term of
    /// curvature `h` (in prior sds) with the priors' identity.
    fn posterior(h: [[f64; 2]; 2]) -> ([f64; 2], f64) {
        let precision = DMatrix::from_fn(2, 2, |i, j| h[i][j] + if i == j { 1.0 } else { 0.0 });
        let c = precision.try_inverse().unwrap();
        let sds = [c[(0, 0)].sqrt(), c[(1, 1)].sqrt()];
        (sds, c[(0, 1)] / (sds[0] * sds[1]))
    }

    #[test]
    fn the_probes_recover_a_quadratic_data_term() {
        let knobs = [Knob::ALL[0], Knob::ALL[1]];
        let priors = knobs.map(Knob::prior);
        let h = [[4.0, 1.5], [1.5, 3.0]];
        let quadratic = |g: [f64; 2]| {
            move |d: &[f64]| {
                g[0] * d[0]
                    + g[1] * d[1]
                    + 0.5
                        * (h[0][0] * d[0] * d[0]
                            + 2.0 * h[0][1] * d[0] * d[1]
                            + h[1][1] * d[1] * d[1])
            }
        };
        let (want, correlation) = posterior(h);
        assert!(correlation < -0.2, "{correlation}");
        // Unequal room (a knob near a bound) and equal room, the fit at
        // the minimum and off it: neither a knob's own curvature nor the
        // pair's cross term sees the slope.
        for (room, g) in [
            ([[5.0, 0.5], [0.6, 5.0]], [0.0, 0.0]),
            ([[5.0, 5.0], [5.0, 5.0]], [0.7, -0.4]),
            ([[5.0, 0.5], [0.6, 5.0]], [0.7, -0.4]),
        ] {
            let design = ProbeDesign::about(&room);
            let got = design.read(&rises_of(&design, quadratic(g)), 0.0, &knobs);
            for i in 0..2 {
                let sd = got[i].posterior_sd / priors[i].sd;
                assert!(
                    (sd - want[i]).abs() < 1e-9,
                    "{room:?} {g:?}: {i}: {sd} against {}",
                    want[i]
                );
                let (partner, c) = got[i].trades_with.unwrap();
                assert_eq!(partner, Knob::ALL[1 - i]);
                assert!((c - correlation).abs() < 1e-9, "{room:?} {g:?}: {i}: {c}");
            }
        }
    }

    #[test]
    fn a_pair_probe_that_failed_invents_no_ridge() {
        let knobs = [Knob::ALL[0], Knob::ALL[1]];
        let design = ProbeDesign::about(&[[5.0, 5.0], [5.0, 5.0]]);
        let mut rises = rises_of(&design, |d| 5.0 * (d[0] * d[0] + d[1] * d[1]));
        let pair = design.pairs[0].probe;
        for failed in [f64::INFINITY, f64::NAN] {
            rises[pair] = failed;
            for (i, id) in design.read(&rises, 0.0, &knobs).iter().enumerate() {
                assert!(id.pinned, "{failed}: {i}: {id:?}");
                assert!(
                    id.trades_with.is_some_and(|(_, c)| c.abs() < 1e-9),
                    "{id:?}"
                );
            }
        }
    }

    #[test]
    fn a_rough_loss_must_rise_beyond_its_jitter_to_pin_a_knob() {
        let prior = Knob::FootFriction.prior();
        let design = ProbeDesign::about(&[[5.0, 5.0]]);
        let read = |allowance| design.read(&[3.0, 3.0], allowance, &[Knob::FootFriction])[0];
        // A rise of 3 a sd away each way: pinned on a smooth loss
        // (precision 2 (3 + 3) / 2 + 1 = 7 prior sds⁻²) ...
        let smooth = read(0.0);
        assert!(smooth.pinned);
        assert!((smooth.posterior_sd - prior.sd / 7.0f64.sqrt()).abs() < 1e-12);
        // ... not when the loss's jitter may add 1.5 to a rise: each is
        // read at 3 - 1.5, under the 1.92 bound, and the posterior widens.
        let rough = read(1.5);
        assert!(!rough.pinned && !rough.identified_alone);
        let precision: f64 = 2.0 * (3.0 - 1.5) + 1.0;
        assert!((rough.posterior_sd - prior.sd / precision.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_roughness_is_the_scattered_points_spread_and_skips_failed_ones() {
        let r = Roughness::of(&[10.0, 12.0, f64::INFINITY, 14.0, f64::NAN], 5.0);
        assert_eq!((r.level, r.sd, r.points), (12.0, 2.0, 3));
        // A rise's allowance: half the misfit's sd (the data term), with
        // the level's own uncertainty, read as the rises are (ratio times
        // weaker), at t's one-sided 95 % point for the 2 degrees of freedom
        // of an sd of 3 points (2.920, where a known sd's would be 1.645).
        let allowance = 2.919_986 * 0.5 * 2.0 * (1.0f64 + 1.0 / 3.0).sqrt() / 2.0;
        assert!((r.rise_allowance(2.0) - allowance).abs() < 1e-12);
        let of_eight = Roughness::of(&[10.0, 12.0, 14.0, 10.0, 12.0, 14.0, 10.0, 14.0], 5.0);
        assert_eq!(of_eight.points, JITTER_POINTS);
        let per_sd = of_eight.rise_allowance(1.0) / (0.5 * of_eight.sd * (1.125f64).sqrt());
        assert!((per_sd - 1.894_579).abs() < 1e-12, "{per_sd}");
        // More points than the table reaches: its last entry, no panic.
        let many = Roughness::of(
            &[10.0, 12.0, 14.0, 10.0, 12.0, 14.0, 10.0, 14.0, 12.0, 12.0],
            5.0,
        );
        let per_sd = many.rise_allowance(1.0) / (0.5 * many.sd * (1.1f64).sqrt());
        assert!((per_sd - 1.894_579).abs() < 1e-12, "{per_sd}");
        // Fewer than two finite points: the fit's own misfit, no jitter.
        let lone = Roughness::of(&[f64::INFINITY, 9.0], 5.0);
        assert_eq!((lone.level, lone.sd, lone.points), (5.0, 0.0, 1));
        assert_eq!(lone.rise_allowance(1.0), 0.0);
    }

    #[test]
    fn a_pinned_knob_is_identified_only_when_known_within_a_fifth_of_its_value() {
        let knob = Knob::ServoStrength;
        let estimate = |value: f64, posterior_sd: f64, pinned: bool, alone: bool| KnobEstimate {
            knob,
            value,
            prior: knob.prior(),
            identification: Some(Identification {
                posterior_sd,
                identified_alone: alone,
                pinned,
                trades_with: None,
            }),
        };
        // 0.8 ± 1.96 × 0.08 = ± 19.6 %: identified; ± 0.09 is 22 %: coarse.
        let fine = estimate(0.8, 0.08, true, true);
        assert!((fine.relative_half_width().unwrap() - 0.1 * Z_95).abs() < 1e-12);
        assert_eq!(fine.verdict(), Verdict::Identified);
        assert_eq!(estimate(0.8, 0.09, true, true).verdict(), Verdict::Coarse);
        // A value of 0 is known to no fraction of itself.
        let zero = estimate(0.0, 1e-4, true, true);
        assert!(zero.relative_half_width().unwrap().is_infinite());
        assert_eq!(zero.verdict(), Verdict::Coarse);
        // However fine the interval, a ridge or no rejection is not identified.
        assert_eq!(
            estimate(0.8, 0.01, false, true).verdict(),
            Verdict::AloneOnly
        );
        assert_eq!(
            estimate(0.8, 0.01, false, false).verdict(),
            Verdict::Unidentified
        );
        let unprobed = KnobEstimate {
            identification: None,
            ..fine
        };
        assert_eq!(unprobed.verdict(), Verdict::NotProbed);
        assert_eq!(unprobed.relative_half_width(), None);
        let fit = Fit {
            estimates: vec![fine, unprobed, estimate(0.8, 0.09, true, true)],
            start_loss: 0.0,
            loss: 0.0,
            trials: 1,
            dropped: 0,
            simulated: 0,
            misfit_ratio: Some(1.0),
            roughness: None,
            seconds: 0.0,
        };
        assert_eq!(fit.unidentified(), vec![knob.key(), knob.key()]);
        assert_eq!(
            fit.unidentified_in_words(),
            "within 20 %: servo.strength, servo.strength"
        );
        let all_identified = Fit {
            estimates: vec![fine],
            ..fit
        };
        assert_eq!(all_identified.unidentified_in_words(), "within 20 %: none");
    }

    #[test]
    fn two_knobs_the_data_tell_apart_only_together_are_not_identified() {
        let knobs = [Knob::ALL[0], Knob::ALL[1]];
        let priors = knobs.map(Knob::prior);
        let design = ProbeDesign::about(&[[5.0, 5.0], [5.0, 5.0]]);
        assert_eq!(
            design.displacements.len(),
            4 + 1,
            "two sides each, one pair"
        );
        let k = 10.0;
        // Independent: each knob moved a sd costs k/2 = 5 > 1.92, with the
        // other following or not.
        let apart = design.read(
            &rises_of(&design, |d| 0.5 * k * (d[0] * d[0] + d[1] * d[1])),
            0.0,
            &knobs,
        );
        for (i, id) in apart.iter().enumerate() {
            assert!(id.pinned, "{i}: {id:?}");
            assert!((id.posterior_sd - priors[i].sd / (k + 1.0).sqrt()).abs() < 1e-12);
            assert!(
                id.trades_with.is_some_and(|(_, c)| c.abs() < 1e-9),
                "{id:?}"
            );
        }
        // A ridge: only the difference is seen (a grippier sole made up
        // for by a stronger servo). Alone, each knob rises by 5 a sd away;
        // with the other following, by nothing.
        let ridge = design.read(
            &rises_of(&design, |d| 0.5 * k * (d[0] - d[1]).powi(2)),
            0.0,
            &knobs,
        );
        for (i, id) in ridge.iter().enumerate() {
            assert!(id.identified_alone && !id.pinned, "{i}: {id:?}");
            assert!(id.posterior_sd > 0.7 * priors[i].sd, "{i}: {id:?}");
            let (partner, correlation) = id.trades_with.unwrap();
            assert_eq!(partner, Knob::ALL[1 - i]);
            assert!(correlation > 0.9, "{i}: {id:?}");
        }
    }

    #[test]
    fn a_fit_that_cannot_reproduce_its_trials_is_not_read_as_certain() {
        // Each gait paired with the telemetry and end of another gait's
        // trial (its neighbour's, in a ring): no knob makes the simulation
        // do that, so the data term stays far above its expectation, and
        // the identification is widened by as much.
        let simulator = walking_simulator(3.0);
        let mut truth = Environment::nominal();
        truth.model = ModelDetail::Driven;
        Knob::ServoStrength.set(&mut truth, 0.7);
        let (xs, evaluations) = trials_on(&simulator, &truth, 4);
        let honest: Vec<RealTrial<'_>> = xs
            .iter()
            .zip(&evaluations)
            .map(|(x, e)| RealTrial::of(x, e))
            .collect();
        let swapped: Vec<RealTrial<'_>> = (0..xs.len())
            .map(|k| RealTrial::of(&xs[k], &evaluations[(k + 1) % xs.len()]))
            .collect();
        let config = |scales| GroundingConfig {
            evaluations: 96,
            seconds: 3.0,
            trials: 4,
            scales,
            replicates: 1,
        };
        let fitted = |trials: &[RealTrial<'_>], scales| {
            let nominal = Environment::nominal();
            let mut grounder =
                Grounder::new(&simulator, &nominal, Behaviour::Walk, config(scales), 1).unwrap();
            let fit = grounder.fit(trials, true).unwrap();
            (fit, Grounder::prior_term(&grounder.unit))
        };
        let fit = |trials: &[RealTrial<'_>]| fitted(trials, MisfitScales::Assumed).0;
        let swapped_trials = swapped;
        let (honest, swapped) = (fit(&honest), fit(&swapped_trials));
        let (r_honest, r_swapped) = (honest.misfit_ratio.unwrap(), swapped.misfit_ratio.unwrap());
        // Measured: 1.49 (a perfect fit exists; 96 evaluations reach near
        // it from the default gait of the stepping redesign, 48 reach 2.33)
        // against 11.7.
        assert!(
            r_honest < 2.0 && r_swapped > 3.0 * r_honest,
            "misfit ratio: honest {r_honest}, swapped {r_swapped}"
        );
        // With the scales estimated, the fit of trials it cannot reproduce
        // stays nearer the priors (measured: a prior term of 1.8 against
        // 6.2).
        let (_, assumed) = fitted(&swapped_trials, MisfitScales::Assumed);
        let (_, estimated) = fitted(&swapped_trials, MisfitScales::Estimated);
        assert!(
            estimated < assumed,
            "prior term: assumed {assumed}, estimated {estimated}"
        );
    }

    #[test]
    fn an_estimated_scale_is_the_profile_likelihood_above_the_expected_misfit() {
        let (assumed, estimated) = (MisfitScales::Assumed, MisfitScales::Estimated);
        for misfit in [0.0, 3.0, 10.0] {
            // At or below what the scales expect: the loss as it is.
            assert_eq!(estimated.data_term(misfit, 10.0), misfit);
        }
        assert_eq!(assumed.data_term(400.0, 10.0), 400.0);
        // N (ln(D/N) + 1): 10 (ln 40 + 1).
        let d = estimated.data_term(400.0, 10.0);
        assert!((d - 10.0 * (40.0f64.ln() + 1.0)).abs() < 1e-9, "{d}");
        // Continuous and rising through the expectation.
        assert!((estimated.data_term(10.0 + 1e-9, 10.0) - 10.0).abs() < 1e-6);
        assert!(estimated.data_term(20.0, 10.0) > estimated.data_term(15.0, 10.0));
    }
}
