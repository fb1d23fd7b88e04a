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
//! - [`PaperKernel`]: Table I exactly. After a real evaluation of `X_1..X_n`,
//!   every `δ_k = F_R(X_k) - F_C(X_k)` is computed first, then all `n`
//!   kernels `δ_k k(X, X_k)` are added. On a converged population the `n`
//!   kernels overlap, so `F_C(X_k)` moves by about `n δ_k`: the correction
//!   overshoots by `(n - 1) δ_k`, and the next round overshoots the other way
//!   by `n - 1` times that. It diverges geometrically; see [`Divergence`].
//! - [`SequentialKernel`]: the same kernels added one at a time, each `δ_k`
//!   measured against `F_C` already corrected by the kernels added before it
//!   in the same round, so `F_C(X_k) = F_R(X_k)` right after kernel `k` is
//!   added. Bounded on converged populations.
//! - [`Interpolating`]: the principled version: the residual `F_R - F_S` at
//!   every point measured so far (the latest measurement wins for a point
//!   measured twice) is interpolated by kernels whose weights solve
//!   `(K + λI) w = r`, so that `F_C = F_R` at every measured point up to the
//!   ridge `λ`.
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

/// The paper's kernel `exp(-‖a - b‖ / σ²)` (plain distance, not squared).
pub fn kernel(a: &[f64], b: &[f64], sigma: f64) -> f64 {
    let d2: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (-d2.sqrt() / (sigma * sigma)).exp()
}

/// A correction function `ΔF` that learns from real evaluations.
pub trait CorrectionModel: Send {
    /// The model's name (`paper`, `sequential`, `interpolating`).
    fn name(&self) -> &'static str;

    /// `ΔF(x)` at a point of the unit cube.
    fn correction(&self, x: &[f64]) -> f64;

    /// Learns from one real evaluation: `points[k]` was measured as
    /// `real[k]` while its corrected simulated fitness was `corrected[k]`
    /// (`F_S + ΔF` before this call). The three slices have equal lengths.
    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        corrected: &[f64],
    ) -> Result<(), HostError>;

    /// The points measured so far and their residuals `F_R - F_S`.
    fn measured(&self) -> &Measured;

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
            .map(|x| self.correction(x).abs())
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

fn check_lengths(points: &[Vec<f64>], real: &[f64], corrected: &[f64]) -> Result<(), HostError> {
    if points.len() == real.len() && real.len() == corrected.len() {
        Ok(())
    } else {
        Err(HostError::InvalidConfig {
            key: "absorb",
            message: format!(
                "{} points, {} real and {} corrected values",
                points.len(),
                real.len(),
                corrected.len()
            ),
        })
    }
}

/// The points tried for real and their residuals `F_R - F_S`, the latest
/// measurement of a point replacing earlier ones.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Measured {
    /// The distinct points, in order of first measurement.
    pub points: Vec<Vec<f64>>,
    /// `F_R - F_S` at each point (latest measurement).
    pub residuals: Vec<f64>,
}

impl Measured {
    /// Records the residual at `x`, replacing an earlier one at the same point.
    pub fn record(&mut self, x: &[f64], residual: f64) {
        match self.points.iter().position(|p| p.as_slice() == x) {
            Some(i) => self.residuals[i] = residual,
            None => {
                self.points.push(x.to_vec());
                self.residuals.push(residual);
            }
        }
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

/// Table I's rule exactly: all `δ_k` of a round computed first, then all `n`
/// kernels added. Diverges on a converged population (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperKernel {
    sigma: f64,
    bumps: Vec<Bump>,
    measured: Measured,
}

impl PaperKernel {
    /// An empty correction (`ΔF = 0`) with kernel width `sigma`.
    pub fn new(sigma: f64) -> Self {
        PaperKernel {
            sigma,
            bumps: Vec::new(),
            measured: Measured::default(),
        }
    }
}

impl CorrectionModel for PaperKernel {
    fn name(&self) -> &'static str {
        "paper"
    }

    fn correction(&self, x: &[f64]) -> f64 {
        sum_bumps(&self.bumps, x, self.sigma)
    }

    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        corrected: &[f64],
    ) -> Result<(), HostError> {
        check_lengths(points, real, corrected)?;
        for ((x, &r), &c) in points.iter().zip(real).zip(corrected) {
            let simulated = c - self.correction(x);
            self.measured.record(x, r - simulated);
        }
        // δ_k against F_C^i, all before any is added: the paper's Σ.
        self.bumps.extend(
            points
                .iter()
                .zip(real.iter().zip(corrected))
                .map(|(x, (&r, &c))| Bump {
                    centre: x.clone(),
                    weight: r - c,
                }),
        );
        Ok(())
    }

    fn measured(&self) -> &Measured {
        &self.measured
    }
}

/// The paper's kernels added one at a time, each `δ_k` measured against
/// `F_C` already corrected by the kernels added before it.
#[derive(Debug, Clone, PartialEq)]
pub struct SequentialKernel {
    sigma: f64,
    bumps: Vec<Bump>,
    measured: Measured,
}

impl SequentialKernel {
    /// An empty correction (`ΔF = 0`) with kernel width `sigma`.
    pub fn new(sigma: f64) -> Self {
        SequentialKernel {
            sigma,
            bumps: Vec::new(),
            measured: Measured::default(),
        }
    }
}

impl CorrectionModel for SequentialKernel {
    fn name(&self) -> &'static str {
        "sequential"
    }

    fn correction(&self, x: &[f64]) -> f64 {
        sum_bumps(&self.bumps, x, self.sigma)
    }

    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        corrected: &[f64],
    ) -> Result<(), HostError> {
        check_lengths(points, real, corrected)?;
        let before = self.bumps.len();
        for ((x, &r), &c) in points.iter().zip(real).zip(corrected) {
            let simulated =
                c - self.correction(x) + sum_bumps(&self.bumps[before..], x, self.sigma);
            self.measured.record(x, r - simulated);
            // F_C(x) now, with this round's earlier kernels included.
            let now = c + sum_bumps(&self.bumps[before..], x, self.sigma);
            self.bumps.push(Bump {
                centre: x.clone(),
                weight: r - now,
            });
        }
        Ok(())
    }

    fn measured(&self) -> &Measured {
        &self.measured
    }
}

/// The residual `F_R - F_S` at every measured point, interpolated with the
/// paper's kernel: weights from `(K + λI) w = r`.
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolating {
    sigma: f64,
    ridge: f64,
    measured: Measured,
    weights: Vec<f64>,
    fault: Option<Divergence>,
}

impl Interpolating {
    /// The ridge [`Interpolating::new`] is usually given: small enough that
    /// `F_C` matches noise-free measurements to about 1e-8 relative, large
    /// enough to keep near-duplicate points solvable.
    pub const DEFAULT_RIDGE: f64 = 1e-8;

    /// An empty correction with kernel width `sigma` and ridge `ridge`
    /// (relative to the kernel's value 1 at its centre; raise it to the
    /// measurement noise variance over the residual scale squared when real
    /// trials are noisy, so that noise is smoothed instead of interpolated).
    pub fn new(sigma: f64, ridge: f64) -> Self {
        Interpolating {
            sigma,
            ridge,
            measured: Measured::default(),
            weights: Vec::new(),
            fault: None,
        }
    }

    fn solve(&mut self) {
        let points = &self.measured.points;
        let n = points.len();
        let k = DMatrix::from_fn(n, n, |i, j| {
            kernel(&points[i], &points[j], self.sigma) + if i == j { self.ridge } else { 0.0 }
        });
        let eigen = SymmetricEigen::new(k.clone()).eigenvalues;
        let (lo, hi) = eigen.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
            (lo.min(e), hi.max(e))
        });
        let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
        let r = DVector::from_column_slice(&self.measured.residuals);
        match k.cholesky() {
            Some(cholesky) => {
                self.weights = cholesky.solve(&r).iter().copied().collect();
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
        "interpolating"
    }

    fn correction(&self, x: &[f64]) -> f64 {
        self.measured
            .points
            .iter()
            .zip(&self.weights)
            .map(|(p, w)| w * kernel(x, p, self.sigma))
            .sum()
    }

    fn absorb(
        &mut self,
        points: &[Vec<f64>],
        real: &[f64],
        corrected: &[f64],
    ) -> Result<(), HostError> {
        check_lengths(points, real, corrected)?;
        let residuals: Vec<f64> = points
            .iter()
            .zip(real.iter().zip(corrected))
            .map(|(x, (&r, &c))| r - (c - self.correction(x)))
            .collect();
        for (x, residual) in points.iter().zip(residuals) {
            self.measured.record(x, residual);
        }
        self.solve();
        Ok(())
    }

    fn measured(&self) -> &Measured {
        &self.measured
    }

    fn fault(&self) -> Option<Divergence> {
        self.fault
    }
}

/// Which correction model a learner uses (a configuration value).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// [`PaperKernel`]: the literal rule (diverges on converged populations).
    Paper,
    /// [`SequentialKernel`].
    Sequential,
    /// [`Interpolating`] with [`Interpolating::DEFAULT_RIDGE`].
    Interpolating,
}

impl ModelKind {
    /// Every model, the paper's first.
    pub const ALL: [ModelKind; 3] = [
        ModelKind::Paper,
        ModelKind::Sequential,
        ModelKind::Interpolating,
    ];

    /// The model's name, as in configuration files.
    pub const fn name(self) -> &'static str {
        match self {
            ModelKind::Paper => "paper",
            ModelKind::Sequential => "sequential",
            ModelKind::Interpolating => "interpolating",
        }
    }

    /// The model called `name`.
    pub fn from_name(name: &str) -> Option<ModelKind> {
        ModelKind::ALL.into_iter().find(|m| m.name() == name)
    }

    /// An empty model of this kind with kernel width `sigma`.
    pub fn build(self, sigma: f64) -> Box<dyn CorrectionModel> {
        match self {
            ModelKind::Paper => Box::new(PaperKernel::new(sigma)),
            ModelKind::Sequential => Box::new(SequentialKernel::new(sigma)),
            ModelKind::Interpolating => {
                Box::new(Interpolating::new(sigma, Interpolating::DEFAULT_RIDGE))
            }
        }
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
        let corrected: Vec<f64> = points
            .iter()
            .map(|x| f_s(x) + model.correction(x))
            .collect();
        let real: Vec<f64> = points.iter().map(|x| f_r(x)).collect();
        model.absorb(points, &real, &corrected).unwrap();
    }

    fn corrected(model: &dyn CorrectionModel, x: &[f64]) -> f64 {
        f_s(x) + model.correction(x)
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
        let mut model = PaperKernel::new(0.3);
        let x = vec![vec![0.4, 0.4]];
        round(&mut model, &x);
        assert!((corrected(&model, &x[0]) - f_r(&x[0])).abs() < 1e-12);
    }

    #[test]
    fn sequential_matches_the_last_point_of_each_round_exactly() {
        let mut model = SequentialKernel::new(0.6);
        let points = spread_points();
        for _ in 0..3 {
            round(&mut model, &points);
            let last = points.last().unwrap();
            assert!((corrected(&model, last) - f_r(last)).abs() < 1e-9);
        }
    }

    #[test]
    fn interpolating_matches_every_measured_point() {
        let mut model = Interpolating::new(0.6, Interpolating::DEFAULT_RIDGE);
        let points = spread_points();
        round(&mut model, &points[..2]);
        round(&mut model, &points[2..]);
        for x in &points {
            let error = (corrected(&model, x) - f_r(x)).abs();
            assert!(error < 1e-6, "{x:?}: {error}");
        }
        assert_eq!(model.health().divergence, None);
    }

    #[test]
    fn interpolating_keeps_the_latest_measurement_of_a_point() {
        let mut model = Interpolating::new(0.6, Interpolating::DEFAULT_RIDGE);
        let x = vec![vec![0.5, 0.5], vec![0.5, 0.5]];
        model.absorb(&x, &[1.0, 3.0], &[0.0, 0.0]).unwrap();
        assert_eq!(model.measured().points.len(), 1);
        assert!((model.correction(&x[0]) - 3.0).abs() < 1e-6);
        model.absorb(&x[..1], &[5.0], &[3.0]).unwrap();
        assert!((model.correction(&x[0]) - 5.0).abs() < 1e-6);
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
        let mut model = PaperKernel::new(0.6);
        let peaks = converged_rounds(&mut model);
        assert!(peaks[24] > 1e14, "|F_C| reached only {}", peaks[24]);
        match model.health().divergence {
            Some(Divergence::Exploding { .. } | Divergence::NonFinite) => {}
            other => panic!("divergence not detected: {other:?}"),
        }
        // ... and it is detected early: by the third round.
        let mut early = PaperKernel::new(0.6);
        let points: Vec<Vec<f64>> = (0..10).map(|k| vec![0.3, 0.5 + 1e-4 * k as f64]).collect();
        for _ in 0..3 {
            round(&mut early, &points);
        }
        assert!(early.health().divergence.is_some());
    }

    #[test]
    fn stable_models_stay_bounded_on_a_converged_population() {
        for kind in [ModelKind::Sequential, ModelKind::Interpolating] {
            let mut model = kind.build(0.6);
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
        let mut model = SequentialKernel::new(0.6);
        assert!(model.absorb(&[vec![0.0]], &[1.0, 2.0], &[0.0]).is_err());
    }
}
