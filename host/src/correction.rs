//! Correction models: the function `ΔF(X)` over the unit cube that is added
//! to the simulated fitness, `F_C = F_S + ΔF`, so that `F_C` approaches the
//! real fitness `F_R` near the points tried for real.
//!
//! Three models share one kernel, the paper's `k(X, X_k) = exp(-‖X - X_k‖ /
//! σ²)` with the Euclidean distance in the unit cube. Note that the paper
//! divides the plain distance, **not** its square, by `σ²`: the kernel is a
//! Laplacian (Matérn-½) bump with length scale `σ²`, not a Gaussian, and it
//! is kept literal here. (That kernel is positive definite in any dimension,
//! which is what lets [`Interpolating`] solve for its weights.)
//!
//! - [`KernelSum::paper`]: Table I exactly. After a real evaluation of `X_1..X_n`,
//!   every `δ_k = F_R(X_k) - F_C(X_k)` is computed first, then all `n`
//!   kernels `δ_k k(X, X_k)` are added. On a converged population the `n`
//!   kernels overlap, so `F_C(X_k)` moves by about `n δ_k`: the correction
//!   overshoots by `(n - 1) δ_k`, and the next round overshoots the other way
//!   by `n - 1` times that. It diverges geometrically; see [`Divergence`].
//! - [`KernelSum::sequential`]: the same kernels added one at a time, each `δ_k`
//!   measured against `F_C` already corrected by the kernels added before it
//!   in the same round, so `F_C(X_k) = F_R(X_k)` right after kernel `k` is
//!   added. Bounded on converged populations.
//! - [`Interpolating`]: the principled version: the residual `F_R - F_S` at
//!   every point measured so far (the latest measurement wins for a point
//!   measured twice) is interpolated by kernels whose weights solve
//!   `(K + λI) w = r`, so that `F_C = F_R` at every measured point up to the
//!   ridge `λ`.
//! - [`Interpolating::calibrated`] (`calibrated`): a multi-fidelity model in
//!   the manner of Kennedy and O'Hagan's (2000) `f_high = ρ f_low + δ`:
//!   `F_R ≈ ρ F_S + b + g(X)`, with the scale `ρ` and offset `b` fitted to
//!   the measured pairs by least squares (shrunk towards `ρ = 1`, never
//!   below 0) and `g` interpolating what is left as above. The kernels
//!   alone correct only near the points measured: far from them `F_C` is
//!   `F_S` again, so when the simulation overrates every gait (the walking
//!   experiment: 400 mm simulated, 40 mm real) the learner keeps running to
//!   the gaits it has not measured yet. `ρ` and `b` carry what was learned
//!   to every gait: how far the simulation is to be trusted.
//! - [`Interpolating::cautious`] (`cautious`): the interpolating model,
//!   pessimistic where it knows little. Read as a Gaussian process with the
//!   paper's kernel, the residual's posterior variance at `X` is
//!   `s² (1 - k_Xᵀ (K + λI)⁻¹ k_X)` (0 at a measured point, `s²` far from
//!   all), with `s` the RMS of the measured residuals; `F_C` is lowered by
//!   `κ` posterior standard deviations (a lower confidence bound, as safe
//!   Bayesian optimisation uses). A gait the simulation likes but nobody
//!   has measured then no longer outbids a gait measured good: the learner
//!   moves on from measured gaits in steps the real trials can follow.
//!
//! Every model also records the residuals `F_R - F_S` it was shown, which
//! lets one rule judge them all: [`Health`].

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

use crate::HostError;

/// `|ΔF|` at a measured point larger than this many times the largest
/// measured `|F_R - F_S|` is a divergence.
pub const DIVERGENCE_FACTOR: f64 = 100.0;

/// A condition number of the interpolation system above this is reported
/// as [`Divergence::IllConditioned`].
pub const MAX_CONDITION: f64 = 1e12;

/// The Euclidean distance `‖a - b‖` of two points of the unit cube, the
/// distance of the kernel (and of the learner's distinct real picks).
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    d2.sqrt()
}

/// The paper's kernel `exp(-‖a - b‖ / σ²)` (plain distance, not squared).
pub fn kernel(a: &[f64], b: &[f64], sigma: f64) -> f64 {
    (-distance(a, b) / (sigma * sigma)).exp()
}

/// A correction function `ΔF` that learns from real evaluations.
pub trait CorrectionModel: Send {
    /// The model's name (`paper`, `sequential`, `interpolating`,
    /// `calibrated`).
    fn name(&self) -> &'static str;

    /// `ΔF` at a point `x` of the unit cube whose simulated fitness is
    /// `simulated` (only [`Interpolating::calibrated`] uses it).
    fn correction(&self, x: &[f64], simulated: f64) -> f64;

    /// `F_C = F_S + ΔF` at `x`, whose simulated fitness is `simulated`.
    fn corrected(&self, x: &[f64], simulated: f64) -> f64 {
        simulated + self.correction(x, simulated)
    }

    /// Learns from one real evaluation: `points[k]` was measured as
    /// `real[k]`, and its simulated fitness is `simulated[k]`. The three
    /// slices have equal lengths.
    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        simulated: &[f64],
    ) -> Result<(), HostError>;

    /// The points measured so far and their residuals `F_R - F_S`.
    fn measured(&self) -> &Measured;

    /// The measurement noise's standard deviation the model smooths with
    /// now; `None` when it takes every measurement as exact.
    fn noise_sd(&self) -> Option<f64> {
        None
    }

    /// Tells the model the variance of the `F_S` it is given (in a
    /// randomised simulation a trial is one robot of the class): the
    /// interpolating models add it to every measured point's noise, so
    /// that a residual `F_R - F_S` is smoothed by the noise of both its
    /// terms. The kernel sums take `F_S` as exact and ignore it.
    fn set_simulated_variance(&mut self, _variance: f64) {}

    /// A problem the model itself found while absorbing (e.g. an
    /// ill-conditioned system), if any.
    fn fault(&self) -> Option<Divergence> {
        None
    }

    /// How the correction looks at the measured points, and whether it has
    /// diverged.
    fn health(&self) -> Health {
        let measured = self.measured();
        let max_residual = measured
            .residuals
            .iter()
            .fold(0.0f64, |m, r| m.max(r.abs()));
        let max_correction = measured
            .points
            .iter()
            .zip(&measured.simulated)
            .map(|(x, &simulated)| self.correction(x, simulated).abs())
            .fold(0.0f64, |m, c| if c.is_nan() { f64::NAN } else { m.max(c) });
        let divergence = if !max_correction.is_finite() {
            Some(Divergence::NonFinite)
        } else if max_correction > DIVERGENCE_FACTOR * max_residual.max(1e-12) {
            Some(Divergence::Exploding {
                max_correction,
                max_residual,
            })
        } else {
            self.fault()
        };
        Health {
            max_correction,
            max_residual,
            divergence,
        }
    }
}

fn check_lengths(points: &[Vec<f64>], real: &[f64], simulated: &[f64]) -> Result<(), HostError> {
    if points.len() == real.len() && real.len() == simulated.len() {
        Ok(())
    } else {
        Err(HostError::InvalidConfig {
            key: "absorb",
            message: format!(
                "{} points, {} real and {} simulated values",
                points.len(),
                real.len(),
                simulated.len()
            ),
        })
    }
}

/// The points tried for real, their simulated fitness and their residuals
/// `F_R - F_S`, and every point's repeated measurements.
///
/// `residuals` holds each point's latest measurement (what the paper's
/// rules and a noise-blind interpolation use); `repeats` the mean of all of
/// them, and [`Measured::noise_sd`] the measurement noise that the repeats
/// show.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Measured {
    /// The distinct points, in order of first measurement.
    pub points: Vec<Vec<f64>>,
    /// `F_S` at each point (latest).
    pub simulated: Vec<f64>,
    /// `F_R - F_S` at each point (latest measurement).
    pub residuals: Vec<f64>,
    /// Every measurement of each point, summarised.
    pub repeats: Vec<Repeats>,
}

/// The real measurements of one point: how many, their mean and their
/// spread (Welford's running sums, exact for any order of arrival).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Repeats {
    /// Measurements of the point.
    pub count: usize,
    /// Their mean `F_R`.
    pub mean: f64,
    /// The sum of squared deviations from `mean`.
    squares: f64,
}

impl Repeats {
    /// A lower confidence bound of the mean: `mean − noise_sd / √count`,
    /// one standard error below it (the mean itself when `noise_sd` is 0).
    pub fn lower_bound(&self, noise_sd: f64) -> f64 {
        self.mean - noise_sd / (self.count as f64).sqrt()
    }

    fn add(&mut self, real: f64) {
        self.count += 1;
        let before = self.mean;
        self.mean += (real - before) / self.count as f64;
        self.squares += (real - before) * (real - self.mean);
    }
}

impl Measured {
    /// Records that `x`, simulated as `simulated`, measured `real`; a point
    /// measured before keeps its earlier measurements in its [`Repeats`].
    pub fn record(&mut self, x: &[f64], real: f64, simulated: f64) {
        let residual = real - simulated;
        let i = match self.points.iter().position(|p| p.as_slice() == x) {
            Some(i) => {
                self.simulated[i] = simulated;
                self.residuals[i] = residual;
                i
            }
            None => {
                self.points.push(x.to_vec());
                self.simulated.push(simulated);
                self.residuals.push(residual);
                self.repeats.push(Repeats::default());
                self.points.len() - 1
            }
        };
        self.repeats[i].add(real);
    }

    /// `F_R` at each point (latest measurement).
    pub fn real(&self) -> impl Iterator<Item = f64> + '_ {
        self.simulated
            .iter()
            .zip(&self.residuals)
            .map(|(s, r)| s + r)
    }

    /// The measurement noise's standard deviation, pooled over the points
    /// measured more than once (`Σ squared deviations / Σ (n - 1)`); `None`
    /// until some point has been.
    pub fn noise_sd(&self) -> Option<f64> {
        let (squares, dof) = self
            .repeats
            .iter()
            .filter(|r| r.count > 1)
            .fold((0.0, 0usize), |(s, d), r| (s + r.squares, d + r.count - 1));
        (dof > 0).then(|| (squares / dof as f64).sqrt())
    }
}

/// What a correction knows of the real trials' noise: how far two
/// measurements of the same gait differ.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Noise {
    /// None: every measurement is exact (the latest one of a point wins),
    /// as Table I assumes.
    #[default]
    Ignored,
    /// Estimated from the data: the pooled spread of the repeated gaits
    /// ([`Measured::noise_sd`]); 0 until a gait has been measured twice.
    Estimated,
    /// Known: this standard deviation, in the fitness's unit.
    Known(f64),
}

impl Noise {
    /// The standard deviation to smooth with, given what was measured
    /// (`None`: measurements are taken as exact).
    pub fn sd(self, measured: &Measured) -> Option<f64> {
        self.sd_given(measured.noise_sd())
    }

    /// The standard deviation to smooth with, given the data's `estimate`
    /// (`None` before they give one); `None`: values are taken as exact.
    pub fn sd_given(self, estimate: Option<f64>) -> Option<f64> {
        match self {
            Noise::Ignored => None,
            Noise::Estimated => Some(estimate.unwrap_or(0.0)),
            Noise::Known(sd) => Some(sd),
        }
    }
}

/// The noise of a trial, pooled from pairs of trials of the same gait:
/// each pair `(a, b)` contributes `(a - b)² / 2`, an unbiased estimate of
/// the variance with one degree of freedom.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairedSpread {
    squares: f64,
    pairs: usize,
}

impl PairedSpread {
    /// Adds two trials of one gait (a pair with a non-finite value is left
    /// out).
    pub fn add(&mut self, a: f64, b: f64) {
        if a.is_finite() && b.is_finite() {
            self.squares += (a - b) * (a - b) / 2.0;
            self.pairs += 1;
        }
    }

    /// The pooled standard deviation of one trial; `None` before a pair.
    pub fn sd(&self) -> Option<f64> {
        (self.pairs > 0).then(|| (self.squares / self.pairs as f64).sqrt())
    }
}

/// How a correction model is doing at the points measured so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Health {
    /// `max |ΔF(X_k)|` over the measured points.
    pub max_correction: f64,
    /// `max |F_R(X_k) - F_S(X_k)|`: what a sane correction needs at most.
    pub max_residual: f64,
    /// Set when the correction has diverged.
    pub divergence: Option<Divergence>,
}

/// Why a correction is no longer trusted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Divergence {
    /// `ΔF` at a measured point is more than [`DIVERGENCE_FACTOR`] times the
    /// largest real-simulated gap ever measured: the kernels overshoot.
    Exploding {
        /// `max |ΔF(X_k)|`.
        max_correction: f64,
        /// `max |F_R(X_k) - F_S(X_k)|`.
        max_residual: f64,
    },
    /// `ΔF` is NaN or infinite at a measured point.
    NonFinite,
    /// The interpolation system's condition number exceeds [`MAX_CONDITION`]
    /// (or its factorisation failed: `condition` is then infinite).
    IllConditioned {
        /// The condition number of `K + λI`.
        condition: f64,
    },
}

/// A weighted kernel.
#[derive(Debug, Clone, PartialEq)]
struct Bump {
    centre: Vec<f64>,
    weight: f64,
}

fn sum_bumps(bumps: &[Bump], x: &[f64], sigma: f64) -> f64 {
    bumps
        .iter()
        .map(|b| b.weight * kernel(x, &b.centre, sigma))
        .sum()
}

/// A sum of the paper's kernels, `ΔF(X) = Σ δ_k k(X, X_k)`, one added per
/// real measurement, by one of two rules that differ only in what each
/// `δ_k` is measured against: [`KernelSum::paper`] (Table I exactly: all of
/// a round's `δ_k` against `F_C` before the round; diverges on a converged
/// population, see the module docs) or [`KernelSum::sequential`] (each
/// against `F_C` already corrected by the kernels added before it).
#[derive(Debug, Clone, PartialEq)]
pub struct KernelSum {
    sigma: f64,
    sequential: bool,
    bumps: Vec<Bump>,
    measured: Measured,
}

impl KernelSum {
    /// Table I's rule, empty (`ΔF = 0`), with kernel width `sigma`.
    pub fn paper(sigma: f64) -> Self {
        KernelSum {
            sigma,
            sequential: false,
            bumps: Vec::new(),
            measured: Measured::default(),
        }
    }

    /// The sequential rule, empty, with kernel width `sigma`.
    pub fn sequential(sigma: f64) -> Self {
        KernelSum {
            sequential: true,
            ..KernelSum::paper(sigma)
        }
    }
}

impl CorrectionModel for KernelSum {
    fn name(&self) -> &'static str {
        if self.sequential {
            "sequential"
        } else {
            "paper"
        }
    }

    fn correction(&self, x: &[f64], _simulated: f64) -> f64 {
        sum_bumps(&self.bumps, x, self.sigma)
    }

    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        simulated: &[f64],
    ) -> Result<(), HostError> {
        check_lengths(points, real, simulated)?;
        let before = self.clone();
        for ((x, &r), &s) in points.iter().zip(real).zip(simulated) {
            self.measured.record(x, r, s);
            let against = if self.sequential { &*self } else { &before };
            let delta = r - against.corrected(x, s);
            self.bumps.push(Bump {
                centre: x.clone(),
                weight: delta,
            });
        }
        Ok(())
    }

    fn measured(&self) -> &Measured {
        &self.measured
    }
}

/// The residual `F_R - F_S` at every measured point, interpolated with the
/// paper's kernel: weights from `(K + λI) w = r`; or, [`calibrated`], the
/// residual of `F_R ≈ ρ F_S + b` (see the module docs).
///
/// [`calibrated`]: Interpolating::calibrated
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolating {
    sigma: f64,
    ridge: f64,
    calibrate: bool,
    /// `κ`: posterior standard deviations taken off `F_C` (0: none).
    caution: f64,
    /// `s`: the RMS of the residuals the kernels interpolate.
    residual_scale: f64,
    /// `(K + λI)⁻¹`, for the posterior variance (only when cautious).
    inverse: Option<DMatrix<f64>>,
    /// `ρ`: how much of a simulated difference shows for real (1 unless
    /// calibrated).
    scale: f64,
    /// `b`: the offset of reality from the scaled simulation.
    offset: f64,
    /// How noisy a measurement is: with noise, each point's mean is
    /// smoothed, not interpolated.
    noise: Noise,
    /// The variance of each point's `F_S` (0: exact).
    simulated_variance: f64,
    measured: Measured,
    weights: Vec<f64>,
    fault: Option<Divergence>,
}

impl Interpolating {
    /// The ridge [`Interpolating::new`] is usually given: small enough that
    /// `F_C` matches noise-free measurements to about 1e-8 relative, large
    /// enough to keep near-duplicate points solvable.
    pub const DEFAULT_RIDGE: f64 = 1e-8;

    /// How strongly a calibration believes the simulation's scale before it
    /// has data: the least-squares fit of `ρ` is shrunk towards 1 as if this
    /// many points had shown `ρ = 1` with the measured spread of `F_S`.
    pub const PRIOR_POINTS: f64 = 1.0;

    /// An empty correction with kernel width `sigma` and ridge `ridge`
    /// (relative to the kernel's value 1 at its centre; raise it to the
    /// measurement noise variance over the residual scale squared when real
    /// trials are noisy, so that noise is smoothed instead of interpolated).
    pub fn new(sigma: f64, ridge: f64) -> Self {
        Interpolating {
            sigma,
            ridge,
            calibrate: false,
            caution: 0.0,
            residual_scale: 0.0,
            inverse: None,
            scale: 1.0,
            offset: 0.0,
            noise: Noise::Ignored,
            simulated_variance: 0.0,
            measured: Measured::default(),
            weights: Vec::new(),
            fault: None,
        }
    }

    /// The multi-fidelity version: `F_C = ρ F_S + b + g(X)`, `ρ >= 0` and
    /// `b` fitted to the measured points, `g` interpolating the rest.
    pub fn calibrated(sigma: f64, ridge: f64) -> Self {
        Interpolating {
            calibrate: true,
            ..Interpolating::new(sigma, ridge)
        }
    }

    /// The cautious version: `F_C` lowered by `kappa` posterior standard
    /// deviations of the residual (see the module docs).
    pub fn cautious(sigma: f64, ridge: f64, kappa: f64) -> Self {
        Interpolating {
            caution: kappa,
            ..Interpolating::new(sigma, ridge)
        }
    }

    /// This model, told how noisy the real trials are. With
    /// [`Noise::Ignored`] (the default) every point's latest measurement is
    /// interpolated; otherwise each point's mean over its measurements is,
    /// with the ridge of point `i` raised by `sd² / (n_i s²)` (a Gaussian
    /// process's noise variance of a mean of `n_i` trials, relative to the
    /// residuals' scale `s`), so that the correction smooths noise instead
    /// of chasing it.
    pub fn with_noise(self, noise: Noise) -> Self {
        Interpolating { noise, ..self }
    }

    /// `F_R` at each measured point, as the model reads it: the latest
    /// measurement when noise is ignored, the mean of all otherwise.
    fn real_values(&self) -> Vec<f64> {
        match self.noise {
            Noise::Ignored => self.measured.real().collect(),
            _ => self.measured.repeats.iter().map(|r| r.mean).collect(),
        }
    }

    /// The `κ` [`ModelKind::Cautious`] uses: one standard deviation.
    pub const DEFAULT_CAUTION: f64 = 1.0;

    /// The residual's posterior standard deviation at `x` over `s` (0 at a
    /// measured point, 1 far from all); 0 unless cautious.
    fn uncertainty(&self, x: &[f64]) -> f64 {
        let Some(inverse) = &self.inverse else {
            return 0.0;
        };
        let k = DVector::from_iterator(
            self.measured.points.len(),
            self.measured
                .points
                .iter()
                .map(|p| kernel(x, p, self.sigma)),
        );
        (1.0 - k.dot(&(inverse * &k))).max(0.0).sqrt()
    }

    /// The fitted `(ρ, b)`: `(1, 0)` unless calibrated.
    pub fn calibration(&self) -> (f64, f64) {
        (self.scale, self.offset)
    }

    /// Least squares of `F_R` on `F_S` over the measured points, `ρ` shrunk
    /// towards 1 by [`Interpolating::PRIOR_POINTS`] and kept `>= 0`.
    fn fit_calibration(&mut self) {
        let m = &self.measured;
        let n = m.points.len() as f64;
        if n == 0.0 {
            return;
        }
        let real = self.real_values();
        let (s_mean, r_mean) = (
            m.simulated.iter().sum::<f64>() / n,
            real.iter().sum::<f64>() / n,
        );
        let (mut sxx, mut sxy) = (0.0, 0.0);
        for (s, r) in m.simulated.iter().zip(&real) {
            sxx += (s - s_mean) * (s - s_mean);
            sxy += (s - s_mean) * (r - r_mean);
        }
        let prior = Self::PRIOR_POINTS * sxx / n;
        let scale = if sxx + prior > 0.0 {
            (sxy + prior) / (sxx + prior)
        } else {
            1.0
        };
        self.scale = scale.max(0.0);
        self.offset = r_mean - self.scale * s_mean;
    }

    fn solve(&mut self) {
        if self.calibrate {
            self.fit_calibration();
        }
        let n = self.measured.points.len();
        // What the calibration leaves at each point.
        let left: Vec<f64> = self
            .real_values()
            .iter()
            .zip(&self.measured.simulated)
            .map(|(r, s)| r - (self.scale * s + self.offset))
            .collect();
        self.residual_scale = (left.iter().map(|r| r * r).sum::<f64>() / n.max(1) as f64).sqrt();
        // The noise of each point's residual, relative to the residuals'
        // scale: its real mean's and its F_S's.
        let real_variance = self.noise.sd(&self.measured).map_or(0.0, |sd| sd * sd);
        let noise_ridge = |i: usize| {
            if self.residual_scale > 0.0 {
                // (real variance / count + simulated variance) / s², in
                // the order that gives the same bits without F_S noise.
                let count = self.measured.repeats[i].count as f64;
                (real_variance + count * self.simulated_variance)
                    / (count * self.residual_scale.powi(2))
            } else {
                0.0
            }
        };
        let points = &self.measured.points;
        let k = DMatrix::from_fn(n, n, |i, j| {
            kernel(&points[i], &points[j], self.sigma)
                + if i == j {
                    self.ridge + noise_ridge(i)
                } else {
                    0.0
                }
        });
        let eigen = SymmetricEigen::new(k.clone()).eigenvalues;
        let (lo, hi) = eigen.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
        let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
        let r = DVector::from_vec(left);
        match k.cholesky() {
            Some(cholesky) => {
                self.weights = cholesky.solve(&r).iter().copied().collect();
                self.inverse = (self.caution > 0.0).then(|| cholesky.inverse());
                self.fault =
                    (condition > MAX_CONDITION).then_some(Divergence::IllConditioned { condition });
            }
            None => {
                // Keep the previous weights (for the points they cover).
                self.weights.resize(n, 0.0);
                self.fault = Some(Divergence::IllConditioned {
                    condition: f64::INFINITY,
                });
            }
        }
    }
}

impl CorrectionModel for Interpolating {
    fn name(&self) -> &'static str {
        match (self.calibrate, self.caution > 0.0) {
            (true, _) => "calibrated",
            (false, true) => "cautious",
            (false, false) => "interpolating",
        }
    }

    fn correction(&self, x: &[f64], simulated: f64) -> f64 {
        let bumps: f64 = self
            .measured
            .points
            .iter()
            .zip(&self.weights)
            .map(|(p, w)| w * kernel(x, p, self.sigma))
            .sum();
        let doubt = if self.caution > 0.0 {
            self.caution * self.residual_scale * self.uncertainty(x)
        } else {
            0.0
        };
        // ρ = 1, b = 0 uncalibrated: ΔF is the kernels alone (and does not
        // depend on F_S, which may then be anything, even NaN).
        if self.calibrate {
            (self.scale - 1.0) * simulated + self.offset + bumps - doubt
        } else {
            bumps - doubt
        }
    }

    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        simulated: &[f64],
    ) -> Result<(), HostError> {
        check_lengths(points, real, simulated)?;
        for ((x, &r), &s) in points.iter().zip(real).zip(simulated) {
            self.measured.record(x, r, s);
        }
        self.solve();
        Ok(())
    }

    fn measured(&self) -> &Measured {
        &self.measured
    }

    fn noise_sd(&self) -> Option<f64> {
        self.noise.sd(&self.measured)
    }

    fn set_simulated_variance(&mut self, variance: f64) {
        if variance != self.simulated_variance {
            self.simulated_variance = variance;
            if !self.measured.points.is_empty() {
                self.solve();
            }
        }
    }

    fn fault(&self) -> Option<Divergence> {
        self.fault
    }
}

/// Which correction model a learner uses (a configuration value).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// [`KernelSum::paper`]: the literal rule (diverges on converged populations).
    Paper,
    /// [`KernelSum::sequential`].
    Sequential,
    /// [`Interpolating`] with [`Interpolating::DEFAULT_RIDGE`].
    Interpolating,
    /// [`Interpolating::calibrated`] with [`Interpolating::DEFAULT_RIDGE`].
    Calibrated,
    /// [`Interpolating::cautious`] with [`Interpolating::DEFAULT_RIDGE`] and
    /// [`Interpolating::DEFAULT_CAUTION`].
    Cautious,
    /// [`ModelKind::Interpolating`] on a simulation grounded in the real
    /// trials after each real evaluation ([`crate::grounding`]).
    Grounded,
}

impl ModelKind {
    /// Every model, the paper's first.
    pub const ALL: [ModelKind; 6] = [
        ModelKind::Paper,
        ModelKind::Sequential,
        ModelKind::Interpolating,
        ModelKind::Calibrated,
        ModelKind::Cautious,
        ModelKind::Grounded,
    ];

    /// The model's name, as in configuration files.
    pub const fn name(self) -> &'static str {
        match self {
            ModelKind::Paper => "paper",
            ModelKind::Sequential => "sequential",
            ModelKind::Interpolating => "interpolating",
            ModelKind::Calibrated => "calibrated",
            ModelKind::Cautious => "cautious",
            ModelKind::Grounded => "grounded",
        }
    }

    /// Whether the learner grounds its simulation in the real trials with
    /// this model (it then needs a simulation whose physics it can change).
    pub const fn grounds(self) -> bool {
        matches!(self, ModelKind::Grounded)
    }

    /// The model called `name`.
    pub fn from_name(name: &str) -> Option<ModelKind> {
        ModelKind::ALL.into_iter().find(|m| m.name() == name)
    }

    /// An empty model of this kind with kernel width `sigma`, told of the
    /// real trials' `noise` (the paper's two kernel sums take every
    /// measurement as exact, whatever `noise` says).
    pub fn build(self, sigma: f64, noise: Noise) -> Box<dyn CorrectionModel> {
        let ridge = Interpolating::DEFAULT_RIDGE;
        match self {
            ModelKind::Paper => Box::new(KernelSum::paper(sigma)),
            ModelKind::Sequential => Box::new(KernelSum::sequential(sigma)),
            ModelKind::Interpolating | ModelKind::Grounded => {
                Box::new(Interpolating::new(sigma, ridge).with_noise(noise))
            }
            ModelKind::Calibrated => {
                Box::new(Interpolating::calibrated(sigma, ridge).with_noise(noise))
            }
            ModelKind::Cautious => Box::new(
                Interpolating::cautious(sigma, ridge, Interpolating::DEFAULT_CAUTION)
                    .with_noise(noise),
            ),
        }
    }

    /// Whether the model can use a noise level (the interpolating family).
    pub const fn smooths_noise(self) -> bool {
        !matches!(self, ModelKind::Paper | ModelKind::Sequential)
    }
}

impl Default for ModelKind {
    /// The stable default: [`ModelKind::Interpolating`].
    fn default() -> Self {
        ModelKind::Interpolating
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A simulated and a real fitness over the unit square.
    fn f_s(x: &[f64]) -> f64 {
        10.0 * x[0] - 3.0 * x[1]
    }
    fn f_r(x: &[f64]) -> f64 {
        8.0 - 40.0 * (x[0] - 0.3).powi(2) + 2.0 * x[1]
    }

    /// One real round on `points`: what the learner does.
    fn round(model: &mut dyn CorrectionModel, points: &[Vec<f64>]) {
        let simulated: Vec<f64> = points.iter().map(|x| f_s(x)).collect();
        let real: Vec<f64> = points.iter().map(|x| f_r(x)).collect();
        model.absorb(points, &real, &simulated).unwrap();
    }

    fn corrected(model: &dyn CorrectionModel, x: &[f64]) -> f64 {
        model.corrected(x, f_s(x))
    }

    fn spread_points() -> Vec<Vec<f64>> {
        vec![
            vec![0.1, 0.2],
            vec![0.5, 0.9],
            vec![0.8, 0.4],
            vec![0.3, 0.6],
        ]
    }

    #[test]
    fn kernel_is_literal_not_squared() {
        let sigma = 0.5;
        let k = kernel(&[0.0, 0.0], &[0.3, 0.4], sigma);
        assert!((k - (-0.5f64 / 0.25).exp()).abs() < 1e-15);
    }

    #[test]
    fn paper_kernel_matches_a_single_point_exactly() {
        let mut model = KernelSum::paper(0.3);
        let x = vec![vec![0.4, 0.4]];
        round(&mut model, &x);
        assert!((corrected(&model, &x[0]) - f_r(&x[0])).abs() < 1e-12);
    }

    #[test]
    fn sequential_matches_the_last_point_of_each_round_exactly() {
        let mut model = KernelSum::sequential(0.6);
        let points = spread_points();
        for _ in 0..3 {
            round(&mut model, &points);
            let last = points.last().unwrap();
            assert!((corrected(&model, last) - f_r(last)).abs() < 1e-9);
        }
    }

    #[test]
    fn interpolating_and_calibrated_match_every_measured_point() {
        for (mut model, name) in [
            (
                Interpolating::new(0.6, Interpolating::DEFAULT_RIDGE),
                "interpolating",
            ),
            (
                Interpolating::calibrated(0.6, Interpolating::DEFAULT_RIDGE),
                "calibrated",
            ),
        ] {
            let points = spread_points();
            round(&mut model, &points[..2]);
            round(&mut model, &points[2..]);
            for x in &points {
                let error = (corrected(&model, x) - f_r(x)).abs();
                assert!(error < 1e-6, "{name} {x:?}: {error}");
            }
            assert_eq!(model.health().divergence, None, "{name}");
            assert_eq!(model.name(), name);
        }
    }

    /// A simulation that overrates every gait tenfold: the calibration
    /// carries that to points never measured, the kernels alone do not.
    #[test]
    fn calibration_corrects_far_from_the_measured_points() {
        let real = |x: &[f64]| 0.1 * f_s(x) + 5.0;
        // 19 points on a grid of the square's left part.
        let points: Vec<Vec<f64>> = (0..19)
            .map(|k| vec![0.1 * (k % 5) as f64, 0.2 * (k / 5) as f64])
            .collect();
        let simulated: Vec<f64> = points.iter().map(|x| f_s(x)).collect();
        let measured: Vec<f64> = points.iter().map(|x| real(x)).collect();
        let mut calibrated = Interpolating::calibrated(0.3, Interpolating::DEFAULT_RIDGE);
        calibrated.absorb(&points, &measured, &simulated).unwrap();
        // Shrunk towards 1 by one prior point of 20: (19 · 0.1 + 1) / 20.
        let (rho, _) = calibrated.calibration();
        assert!((rho - 0.145).abs() < 1e-9, "{rho}");
        let mut kernels = Interpolating::new(0.3, Interpolating::DEFAULT_RIDGE);
        kernels.absorb(&points, &measured, &simulated).unwrap();
        let far = [1.0, 0.1];
        let error = |m: &Interpolating| (m.corrected(&far, f_s(&far)) - real(&far)).abs();
        assert!(
            error(&calibrated) < 0.2 * error(&kernels),
            "calibrated off by {}, the kernels alone by {}",
            error(&calibrated),
            error(&kernels)
        );
    }

    #[test]
    fn cautious_matches_measured_points_and_doubts_the_rest() {
        let mut cautious = Interpolating::cautious(0.3, Interpolating::DEFAULT_RIDGE, 1.0);
        let mut plain = Interpolating::new(0.3, Interpolating::DEFAULT_RIDGE);
        let points = spread_points();
        round(&mut cautious, &points);
        round(&mut plain, &points);
        assert_eq!(cautious.name(), "cautious");
        let residuals = &cautious.measured().residuals;
        let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / 4.0).sqrt();
        for x in &points {
            // The ridge leaves a posterior deviation of about sqrt(λ).
            let error = (corrected(&cautious, x) - f_r(x)).abs();
            assert!(error < 1e-3 * rms, "{x:?}: {error}");
        }
        // Far from every point: the kernels are ~0 and the doubt is one
        // full residual scale.
        let far = [40.0, 40.0];
        let doubt = corrected(&plain, &far) - corrected(&cautious, &far);
        assert!((doubt - rms).abs() < 1e-9 * rms, "{doubt} vs {rms}");
        // Between: less than the full doubt.
        let near = [0.12, 0.22];
        let doubt = corrected(&plain, &near) - corrected(&cautious, &near);
        assert!(doubt > 0.0 && doubt < rms, "{doubt} vs {rms}");
    }

    #[test]
    fn calibration_never_turns_the_simulation_upside_down() {
        let points = spread_points();
        let simulated: Vec<f64> = points.iter().map(|x| f_s(x)).collect();
        let real: Vec<f64> = simulated.iter().map(|s| 3.0 - s).collect();
        let mut model = Interpolating::calibrated(0.6, Interpolating::DEFAULT_RIDGE);
        model.absorb(&points, &real, &simulated).unwrap();
        assert_eq!(model.calibration().0, 0.0);
        // One point: no spread of F_S to fit a scale to, only the offset.
        let mut one = Interpolating::calibrated(0.6, Interpolating::DEFAULT_RIDGE);
        one.absorb(&points[..1], &[2.0], &[10.0]).unwrap();
        assert_eq!(one.calibration(), (1.0, -8.0));
    }

    #[test]
    fn interpolating_keeps_the_latest_measurement_of_a_point() {
        let mut model = Interpolating::new(0.6, Interpolating::DEFAULT_RIDGE);
        let x = vec![vec![0.5, 0.5], vec![0.5, 0.5]];
        model.absorb(&x, &[1.0, 3.0], &[0.0, 0.0]).unwrap();
        assert_eq!(model.measured().points.len(), 1);
        assert!((model.correction(&x[0], 0.0) - 3.0).abs() < 1e-6);
        model.absorb(&x[..1], &[5.0], &[0.0]).unwrap();
        assert!((model.correction(&x[0], 0.0) - 5.0).abs() < 1e-6);
    }

    /// The weakness the issue reports: a converged population (10 points
    /// within 1e-3 of each other), σ = 0.6, 25 real rounds.
    fn converged_rounds(model: &mut dyn CorrectionModel) -> Vec<f64> {
        let points: Vec<Vec<f64>> = (0..10)
            .map(|k| vec![0.3 + 1e-4 * k as f64, 0.5 - 1e-4 * k as f64])
            .collect();
        (0..25)
            .map(|_| {
                round(model, &points);
                points
                    .iter()
                    .map(|x| corrected(model, x).abs())
                    .fold(0.0, f64::max)
            })
            .collect()
    }

    #[test]
    fn paper_kernel_diverges_on_a_converged_population_and_is_detected() {
        let mut model = KernelSum::paper(0.6);
        let peaks = converged_rounds(&mut model);
        assert!(peaks[24] > 1e14, "|F_C| reached only {}", peaks[24]);
        match model.health().divergence {
            Some(Divergence::Exploding { .. } | Divergence::NonFinite) => {}
            other => panic!("divergence not detected: {other:?}"),
        }
        // ... and it is detected early: by the third round.
        let mut early = KernelSum::paper(0.6);
        let points: Vec<Vec<f64>> = (0..10).map(|k| vec![0.3, 0.5 + 1e-4 * k as f64]).collect();
        for _ in 0..3 {
            round(&mut early, &points);
        }
        assert!(early.health().divergence.is_some());
    }

    #[test]
    fn stable_models_stay_bounded_on_a_converged_population() {
        for kind in [
            ModelKind::Sequential,
            ModelKind::Interpolating,
            ModelKind::Calibrated,
            ModelKind::Cautious,
        ] {
            let mut model = kind.build(0.6, Noise::Ignored);
            let peaks = converged_rounds(model.as_mut());
            assert!(
                peaks.iter().all(|&p| p < 100.0),
                "{}: {peaks:?}",
                kind.name()
            );
            assert_eq!(model.health().divergence, None, "{}", kind.name());
        }
        assert_eq!(ModelKind::default(), ModelKind::Interpolating);
    }

    #[test]
    fn an_ill_conditioned_system_is_reported() {
        // Huge σ: every kernel is ~1 everywhere, K is nearly all ones.
        let mut model = Interpolating::new(1e6, 0.0);
        let points: Vec<Vec<f64>> = (0..6).map(|k| vec![k as f64 * 1e-3]).collect();
        let real: Vec<f64> = (0..6).map(|k| k as f64).collect();
        model.absorb(&points, &real, &[0.0; 6]).unwrap();
        assert!(matches!(
            model.fault(),
            Some(Divergence::IllConditioned { .. })
        ));
    }

    #[test]
    fn mismatched_lengths_are_an_error() {
        let mut model = KernelSum::sequential(0.6);
        assert!(model.absorb(&[vec![0.0]], &[1.0, 2.0], &[0.0]).is_err());
    }

    #[test]
    fn repeats_are_averaged_and_show_the_noise() {
        let mut m = Measured::default();
        assert_eq!(m.noise_sd(), None);
        for (x, real) in [
            (0.1, 1.0),
            (0.2, 10.0),
            (0.1, 3.0),
            (0.2, 14.0),
            (0.3, 7.0),
            (0.2, 12.0),
        ] {
            m.record(&[x], real, 0.0);
        }
        assert_eq!(m.points.len(), 3);
        let counts: Vec<usize> = m.repeats.iter().map(|r| r.count).collect();
        assert_eq!(counts, [2, 3, 1]);
        assert!((m.repeats[0].mean - 2.0).abs() < 1e-12);
        assert!((m.repeats[1].mean - 12.0).abs() < 1e-12);
        // The latest measurement stays what Table I's rules read.
        assert_eq!(m.residuals, [3.0, 12.0, 7.0]);
        // Pooled: (2 + 8) squared deviations over (1 + 2) degrees of freedom.
        let sd = m.noise_sd().unwrap();
        assert!((sd - (10.0f64 / 3.0).sqrt()).abs() < 1e-12, "{sd}");
    }

    #[test]
    fn a_lower_bound_is_a_standard_error_below_the_mean() {
        let mut m = Measured::default();
        for (x, real) in [(0.1, 9.0), (0.2, 13.0), (0.1, 10.0), (0.1, 11.0)] {
            m.record(&[x], real, 0.0);
        }
        let (thrice, once) = (m.repeats[0], m.repeats[1]);
        assert_eq!(thrice.lower_bound(0.0), 10.0);
        // sd 4: 10 - 4/√3 = 7.69 against 13 - 4 = 9: the single trial leads.
        assert!((thrice.lower_bound(4.0) - (10.0 - 4.0 / 3f64.sqrt())).abs() < 1e-12);
        assert_eq!(once.lower_bound(4.0), 9.0);
        // sd 8: 5.38 against 5: the gait measured three times does.
        assert!(thrice.lower_bound(8.0) > once.lower_bound(8.0));
    }

    #[test]
    fn a_noise_aware_correction_smooths_a_repeated_gait() {
        let x = vec![0.5, 0.5];
        let far = vec![0.0, 0.0];
        let absorb = |model: &mut Interpolating| {
            for real in [10.0, 14.0, 12.0] {
                model
                    .absorb(std::slice::from_ref(&x), &[real], &[0.0])
                    .unwrap();
            }
            model
                .absorb(std::slice::from_ref(&far), &[2.0], &[0.0])
                .unwrap();
        };
        // Exact measurements: the latest trial of the gait is its F_C.
        let mut exact = Interpolating::new(0.4, Interpolating::DEFAULT_RIDGE);
        absorb(&mut exact);
        assert!((exact.corrected(&x, 0.0) - 12.0).abs() < 1e-6);
        assert_eq!(exact.noise_sd(), None);
        // Estimated noise (sd 2 from the three trials): the mean 12, pulled
        // towards its neighbour's trend, never above the mean.
        let mut smooth =
            Interpolating::new(0.4, Interpolating::DEFAULT_RIDGE).with_noise(Noise::Estimated);
        absorb(&mut smooth);
        assert!((smooth.noise_sd().unwrap() - 2.0).abs() < 1e-12);
        let fc = smooth.corrected(&x, 0.0);
        assert!(fc < 12.0 && fc > 9.0, "{fc}");
        // Known and large: smoothed harder.
        let mut loud =
            Interpolating::new(0.4, Interpolating::DEFAULT_RIDGE).with_noise(Noise::Known(20.0));
        absorb(&mut loud);
        assert!(loud.corrected(&x, 0.0) < fc);
        // The paper's kernel sums ignore noise whatever they are told.
        let paper = ModelKind::Paper.build(0.4, Noise::Known(20.0));
        assert_eq!(paper.noise_sd(), None);
    }

    #[test]
    fn a_noisy_simulated_trial_is_smoothed_not_interpolated() {
        // Three neighbouring gaits walk 10 for real; the middle one's
        // simulated trial fell (F_S 0) where the others' scored 9.
        let points = vec![vec![0.4], vec![0.5], vec![0.6]];
        let (real, simulated) = ([10.0, 10.0, 10.0], [9.0, 0.0, 9.0]);
        let mut exact = Interpolating::new(0.4, Interpolating::DEFAULT_RIDGE);
        exact.absorb(&points, &real, &simulated).unwrap();
        // F_S taken as exact: a bump of +10 at the fall, F_C = F_R there.
        let bump = exact.correction(&[0.5], 0.0);
        assert!((bump - 10.0).abs() < 1e-6, "{bump}");
        // Told a simulated trial's variance, set before or after the points
        // arrive: the fall's residual is pulled towards its neighbours' +1.
        let mut smooth = exact.clone();
        smooth.set_simulated_variance(25.0);
        let mut told_first = Interpolating::new(0.4, Interpolating::DEFAULT_RIDGE);
        told_first.set_simulated_variance(25.0);
        told_first.absorb(&points, &real, &simulated).unwrap();
        let smoothed = smooth.correction(&[0.5], 0.0);
        assert!(smoothed > 1.0 && smoothed < 0.8 * bump, "{smoothed}");
        assert_eq!(smoothed, told_first.correction(&[0.5], 0.0));
        // A variance of 0 leaves the correction as it was, bit for bit.
        let mut zero = exact.clone();
        zero.set_simulated_variance(0.0);
        for x in [0.3, 0.5, 0.55] {
            assert_eq!(
                zero.correction(&[x], 0.0).to_bits(),
                exact.correction(&[x], 0.0).to_bits()
            );
        }
        // The paper's kernel sums take F_S as exact.
        let mut paper = ModelKind::Paper.build(0.4, Noise::Ignored);
        paper.absorb(&points, &real, &simulated).unwrap();
        let before = paper.correction(&[0.5], 0.0);
        paper.set_simulated_variance(25.0);
        assert_eq!(paper.correction(&[0.5], 0.0), before);
    }

    #[test]
    fn paired_trials_give_the_pooled_noise_of_one_trial() {
        let mut spread = PairedSpread::default();
        assert_eq!(spread.sd(), None);
        // (3 - 1)² / 2 = 2 and 0: variance 1; a non-finite pair is left out.
        spread.add(1.0, 3.0);
        spread.add(2.0, 2.0);
        spread.add(f64::NAN, 2.0);
        assert_eq!(spread.sd(), Some(1.0));
    }
}
