//! CMA-ES, the covariance matrix adaptation evolution strategy, with an
//! ask-and-tell interface: the long optimisation behind
//! `gaitlab experiment ceiling`.
//!
//! The algorithm is Hansen's tutorial (arXiv:1604.00772, figure 6) with the
//! default constants of its table 1 and positive recombination weights only,
//! as in his reference `purecma`: sample `x_k = m + σ B D z_k` with
//! `z_k ~ N(0, I)`, rank the samples, move the mean to the weighted mean of
//! the best half, update the two evolution paths, the covariance `C` (rank
//! one and rank μ) and the step size `σ` (cumulative step-size adaptation),
//! then decompose `C = B D² Bᵀ` again.
//!
//! Why not the `cmaes` crate (0.2.2): it calls the objective itself, one
//! point at a time or on rayon's threads through a `Sync` closure, while
//! gaitlab's evaluators score whole batches (a reality profile on every
//! core, a robot one journaled trial at a time) behind `&mut`. It would
//! also add second copies of nalgebra (0.33) and rand (0.8). The algorithm
//! is short; its tests below check it against the behaviour the tutorial
//! describes.
//!
//! The strategy only sees ranks (the caller's ordering of the samples, best
//! first), so it maximises or minimises alike and never reads a fitness
//! value; a fallen trial can be ranked by how long it stood. It works in
//! `R^n`; [`fold_into_unit`] maps a sample into the unit cube the search
//! space lives in.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::Rng;
use rand_distr::StandardNormal;

use crate::HostError;

/// The state of one CMA-ES run.
#[derive(Debug, Clone)]
pub struct CmaEs {
    lambda: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    c_c: f64,
    c_sigma: f64,
    c_1: f64,
    c_mu: f64,
    damping: f64,
    chi_n: f64,
    mean: DVector<f64>,
    sigma: f64,
    covariance: DMatrix<f64>,
    /// Eigenvectors of `covariance`, as columns.
    basis: DMatrix<f64>,
    /// Square roots of its eigenvalues.
    scales: DVector<f64>,
    path_c: DVector<f64>,
    path_sigma: DVector<f64>,
    generation: usize,
    /// The samples of the last `ask`, waiting for `tell`.
    asked: Vec<DVector<f64>>,
}

impl CmaEs {
    /// A run from `mean` with step size `sigma` and `lambda` samples per
    /// generation (at least 2; Hansen's default is `4 + ⌊3 ln n⌋`, more helps
    /// on a noisy objective).
    pub fn new(mean: Vec<f64>, sigma: f64, lambda: usize) -> Result<Self, HostError> {
        let bad = |key, message: String| Err(HostError::InvalidConfig { key, message });
        let n = mean.len();
        if n == 0 || mean.iter().any(|m| !m.is_finite()) {
            return bad("mean", "needs at least one finite coordinate".to_owned());
        }
        if !(sigma.is_finite() && sigma > 0.0) {
            return bad("sigma", format!("must be finite and > 0, found {sigma}"));
        }
        if lambda < 2 {
            return bad("population", format!("must be at least 2, found {lambda}"));
        }
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let total: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let damping = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Ok(CmaEs {
            lambda,
            weights,
            mu_eff,
            c_c,
            c_sigma,
            c_1,
            c_mu,
            damping,
            chi_n,
            mean: DVector::from_vec(mean),
            sigma,
            covariance: DMatrix::identity(n, n),
            basis: DMatrix::identity(n, n),
            scales: DVector::from_element(n, 1.0),
            path_c: DVector::zeros(n),
            path_sigma: DVector::zeros(n),
            generation: 0,
            asked: Vec::new(),
        })
    }

    /// Samples per generation.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// The distribution's centre: the strategy's estimate of the optimum.
    pub fn mean(&self) -> Vec<f64> {
        self.mean.iter().copied().collect()
    }

    /// The overall step size.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Generations told so far.
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// The ratio of the longest to the shortest axis of the distribution
    /// (1 at the start; large when the problem is ill-conditioned).
    pub fn axis_ratio(&self) -> f64 {
        self.scales.max() / self.scales.min()
    }

    /// The standard deviation of the next samples along the distribution's
    /// longest axis (`σ` times the largest square root of an eigenvalue of
    /// `C`): how far the search still reaches from its mean.
    pub fn widest_step(&self) -> f64 {
        self.sigma * self.scales.max()
    }

    /// Starts the strategy again from its mean with step `sigma`: the
    /// covariance back to the identity, both evolution paths cleared and
    /// the generation count (which the path's bias correction reads) back
    /// to 0, as a fresh run from there would be. A restart strategy (IPOP,
    /// Auger and Hansen 2005) does this when the search has stalled; call
    /// it between a `tell` and the next `ask`.
    pub fn restart(&mut self, sigma: f64) -> Result<(), HostError> {
        *self = CmaEs::new(self.mean(), sigma, self.lambda)?;
        Ok(())
    }

    /// Moves the distribution's centre to `mean`, keeping its shape (the
    /// covariance) and its step size, and clears the two evolution paths:
    /// the jump is no step the strategy took, and paths holding it would
    /// stretch the covariance and the step along it. For a caller that
    /// knows a better centre than the strategy's own (a gait measured on
    /// the robot); call it between a `tell` and the next `ask`.
    pub fn recentre(&mut self, mean: &[f64]) -> Result<(), HostError> {
        if mean.len() != self.mean.len() || mean.iter().any(|m| !m.is_finite()) {
            return Err(HostError::InvalidConfig {
                key: "mean",
                message: format!(
                    "a new centre needs {} finite coordinates, found {:?}",
                    self.mean.len(),
                    mean
                ),
            });
        }
        self.mean = DVector::from_column_slice(mean);
        self.path_c.fill(0.0);
        self.path_sigma.fill(0.0);
        Ok(())
    }

    /// Draws this generation's `lambda` samples from `rng`. A second `ask`
    /// before `tell` draws them again.
    pub fn ask(&mut self, rng: &mut impl Rng) -> Vec<Vec<f64>> {
        let n = self.mean.len();
        let scaled_basis = &self.basis * DMatrix::from_diagonal(&self.scales);
        self.asked = (0..self.lambda)
            .map(|_| {
                let z = DVector::from_fn(n, |_, _| rng.sample::<f64, _>(StandardNormal));
                &self.mean + &scaled_basis * z * self.sigma
            })
            .collect();
        self.asked
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect()
    }

    /// Updates the distribution from the ranking of the last `ask`'s
    /// samples: `best_first` holds their indices from the best down (at
    /// least the best half; the rest are ignored).
    pub fn tell(&mut self, best_first: &[usize]) -> Result<(), HostError> {
        let mu = self.weights.len();
        let bad = |message: String| {
            Err(HostError::InvalidConfig {
                key: "ranking",
                message,
            })
        };
        if self.asked.len() != self.lambda {
            return bad("tell without a preceding ask".to_owned());
        }
        if best_first.len() < mu {
            return bad(format!(
                "needs the best {mu} of {} samples, found {}",
                self.lambda,
                best_first.len()
            ));
        }
        let mut seen = vec![false; self.lambda];
        for &k in best_first {
            if k >= self.lambda || std::mem::replace(&mut seen[k], true) {
                return bad(format!("index {k} is out of range or repeated"));
            }
        }
        let n = self.mean.len();
        let steps: Vec<DVector<f64>> = best_first[..mu]
            .iter()
            .map(|&k| (&self.asked[k] - &self.mean) / self.sigma)
            .collect();
        let mut step = DVector::zeros(n);
        for (w, y) in self.weights.iter().zip(&steps) {
            step += y * *w;
        }
        self.mean += &step * self.sigma;

        // C^(-1/2) y = B D^(-1) Bᵀ y.
        let whitened = &self.basis * (self.basis.transpose() * &step).component_div(&self.scales);
        self.path_sigma = &self.path_sigma * (1.0 - self.c_sigma)
            + whitened * (self.c_sigma * (2.0 - self.c_sigma) * self.mu_eff).sqrt();
        let generations = (self.generation + 1) as f64;
        let norm =
            self.path_sigma.norm() / (1.0 - (1.0 - self.c_sigma).powf(2.0 * generations)).sqrt();
        let stalled = norm / self.chi_n >= 1.4 + 2.0 / (n as f64 + 1.0);
        let h_sigma = if stalled { 0.0 } else { 1.0 };
        self.path_c = &self.path_c * (1.0 - self.c_c)
            + &step * (h_sigma * (self.c_c * (2.0 - self.c_c) * self.mu_eff).sqrt());

        let mut rank_mu = DMatrix::zeros(n, n);
        for (w, y) in self.weights.iter().zip(&steps) {
            rank_mu += y * y.transpose() * *w;
        }
        let lost = (1.0 - h_sigma) * self.c_c * (2.0 - self.c_c);
        self.covariance = &self.covariance * (1.0 - self.c_1 - self.c_mu + lost * self.c_1)
            + &self.path_c * self.path_c.transpose() * self.c_1
            + rank_mu * self.c_mu;
        self.sigma *=
            ((self.c_sigma / self.damping) * (self.path_sigma.norm() / self.chi_n - 1.0)).exp();
        self.generation += 1;
        self.asked.clear();
        self.decompose()
    }

    /// `C = B D² Bᵀ`, with `C` made exactly symmetric first.
    fn decompose(&mut self) -> Result<(), HostError> {
        let symmetric = (&self.covariance + self.covariance.transpose()) * 0.5;
        let eigen = SymmetricEigen::new(symmetric.clone());
        let healthy = self.sigma.is_finite()
            && self.sigma > 0.0
            && eigen.eigenvalues.iter().all(|v| v.is_finite() && *v > 0.0);
        if !healthy {
            return Err(HostError::InvalidConfig {
                key: "sigma",
                message: format!(
                    "the covariance degenerated at generation {} (step size {:e}); \
                     start with a larger sigma or fewer trials",
                    self.generation, self.sigma
                ),
            });
        }
        self.covariance = symmetric;
        self.scales = eigen.eigenvalues.map(f64::sqrt);
        self.basis = eigen.eigenvectors;
        Ok(())
    }
}

/// Maps a point of `R^n` into the unit cube by folding each coordinate at
/// the bounds, as a mirror would (`1.2 → 0.8`, `-0.3 → 0.3`, `2.4 → 0.4`).
/// The objective the strategy sees is then a folded copy of the cube's,
/// with no penalty weight to choose and no mass piled on the bounds, as
/// clipping would pile it.
pub fn fold_into_unit(x: &[f64]) -> Vec<f64> {
    x.iter()
        .map(|&v| {
            let r = v.rem_euclid(2.0);
            if r > 1.0 { 2.0 - r } else { r }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seed::generation_rng;

    /// Minimises `f` for `generations`, returning the best value seen.
    fn minimise(
        f: impl Fn(&[f64]) -> f64,
        start: Vec<f64>,
        sigma: f64,
        generations: usize,
    ) -> (f64, CmaEs) {
        let n = start.len();
        let lambda = 4 + (3.0 * (n as f64).ln()) as usize;
        let mut cma = CmaEs::new(start, sigma, lambda).unwrap();
        let best = descend(&mut cma, &f, 0..generations as u64);
        (best, cma)
    }

    /// Runs `cma` on `f` for the generations numbered `generations` (each
    /// number seeds its draws), returning the best value seen.
    fn descend(
        cma: &mut CmaEs,
        f: &impl Fn(&[f64]) -> f64,
        generations: std::ops::Range<u64>,
    ) -> f64 {
        let mut best = f64::INFINITY;
        for g in generations {
            let xs = cma.ask(&mut generation_rng(7, g));
            let values: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            let mut order: Vec<usize> = (0..xs.len()).collect();
            order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
            best = best.min(values[order[0]]);
            cma.tell(&order).unwrap();
        }
        best
    }

    #[test]
    fn it_converges_on_the_sphere_with_a_shrinking_step() {
        let sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
        let (best, cma) = minimise(sphere, vec![3.0; 10], 1.0, 300);
        assert!(best < 1e-10, "sphere best {best}");
        assert!(cma.sigma() < 1e-4, "sigma {}", cma.sigma());
        assert!(cma.axis_ratio() < 10.0, "round problem, round distribution");
    }

    #[test]
    fn it_learns_an_ill_conditioned_ellipsoid_and_rosenbrock() {
        // Axis scales 1 .. 1000: an isotropic strategy would crawl.
        let ellipsoid = |x: &[f64]| {
            x.iter()
                .enumerate()
                .map(|(i, v)| 1e6f64.powf(i as f64 / 7.0) * v * v)
                .sum::<f64>()
        };
        let (best, cma) = minimise(ellipsoid, vec![1.0; 8], 0.5, 600);
        assert!(best < 1e-8, "ellipsoid best {best}");
        assert!(cma.axis_ratio() > 300.0, "axis ratio {}", cma.axis_ratio());

        let rosenbrock = |x: &[f64]| {
            x.windows(2)
                .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
                .sum::<f64>()
        };
        let (best, _) = minimise(rosenbrock, vec![0.0; 5], 0.3, 1000);
        assert!(best < 1e-8, "rosenbrock best {best}");
    }

    #[test]
    fn the_same_generators_give_the_same_run() {
        let f = |x: &[f64]| (x[0] - 0.2).abs() + (x[1] + 0.4).powi(2);
        let (a, ca) = minimise(f, vec![1.0, 1.0], 0.5, 40);
        let (b, cb) = minimise(f, vec![1.0, 1.0], 0.5, 40);
        assert_eq!(a.to_bits(), b.to_bits());
        assert_eq!(ca.mean(), cb.mean());
    }

    #[test]
    fn bad_inputs_are_refused_by_name() {
        let err = |r: Result<CmaEs, HostError>| r.unwrap_err().to_string();
        assert!(err(CmaEs::new(vec![], 0.1, 10)).contains("mean"));
        assert!(err(CmaEs::new(vec![0.5], 0.0, 10)).contains("sigma"));
        assert!(err(CmaEs::new(vec![0.5], 0.1, 1)).contains("population"));
        let mut cma = CmaEs::new(vec![0.5; 3], 0.1, 6).unwrap();
        assert!(
            cma.tell(&[0, 1, 2])
                .unwrap_err()
                .to_string()
                .contains("ask")
        );
        cma.ask(&mut generation_rng(1, 0));
        assert!(cma.tell(&[0, 1]).is_err(), "fewer than the best half");
        assert!(cma.tell(&[0, 0, 1]).is_err(), "a repeated index");
        assert!(cma.tell(&[0, 1, 9]).is_err(), "an index out of range");
        assert!(cma.tell(&[5, 4, 3]).is_ok());
    }

    #[test]
    fn a_recentred_strategy_samples_around_its_new_centre_and_still_converges() {
        let sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
        let (_, mut cma) = minimise(sphere, vec![3.0; 4], 1.0, 30);
        let (sigma, shape) = (cma.sigma(), cma.axis_ratio());
        cma.recentre(&[2.0; 4]).unwrap();
        assert_eq!(cma.mean(), vec![2.0; 4]);
        assert_eq!((cma.sigma(), cma.axis_ratio()), (sigma, shape));
        let samples = cma.ask(&mut generation_rng(7, 100));
        for axis in 0..4 {
            let centre = samples.iter().map(|x| x[axis]).sum::<f64>() / samples.len() as f64;
            assert!(
                (centre - 2.0).abs() < 3.0 * sigma * shape,
                "{centre} (sigma {sigma})"
            );
        }
        let best = descend(&mut cma, &sphere, 101..401);
        assert!(best < 1e-10, "after the move, best {best}");

        let err = |r: Result<(), HostError>| r.unwrap_err().to_string();
        assert!(err(cma.recentre(&[0.5; 3])).contains("4 finite coordinates"));
        assert!(err(cma.recentre(&[0.5, f64::NAN, 0.5, 0.5])).contains("finite"));
    }

    #[test]
    fn a_restart_widens_a_converged_strategy_around_its_mean() {
        let sphere = |x: &[f64]| x.iter().map(|v| (v - 0.3) * (v - 0.3)).sum::<f64>();
        let (_, mut cma) = minimise(sphere, vec![0.8; 4], 0.2, 120);
        let converged = cma.widest_step();
        assert!(converged < 1e-3, "converged to a step of {converged}");
        let mean = cma.mean();
        cma.restart(0.2).unwrap();
        assert_eq!(cma.mean(), mean, "a restart keeps the centre");
        assert!((cma.widest_step() - 0.2).abs() < 1e-12);
        assert_eq!(cma.generation(), 0);
        let spread = cma
            .ask(&mut generation_rng(9, 0))
            .iter()
            .map(|x| sphere(x))
            .sum::<f64>();
        assert!(spread > 1e-3, "the new samples reach out again: {spread}");
        assert!(cma.restart(0.0).is_err(), "a restart needs a step > 0");
    }

    #[test]
    fn folding_mirrors_at_the_bounds() {
        let folded = fold_into_unit(&[0.25, 1.2, -0.3, 2.4, -1.0, 3.0]);
        let expected = [0.25, 0.8, 0.3, 0.4, 1.0, 1.0];
        for (f, e) in folded.iter().zip(expected) {
            assert!((f - e).abs() < 1e-12, "{folded:?}");
        }
    }
}
