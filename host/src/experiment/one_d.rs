//! The paper's 1-D example (section III, Fig. 2 and 3): a real and a
//! simulated fitness over `x ∈ [-20, 20]` whose maxima are in different
//! places, learned by Table I with each correction model, and compared with
//! a real-only GA and a sim-only GA (its best then measured for real) over
//! many seeds.
//!
//! The functions (the paper does not give its own; these have the character
//! of its Fig. 2):
//!
//! - `F_R(x) = 10 exp(-(x - 8)² / 8) + 4 exp(-(x + 10)² / 18)`: the global
//!   maximum 10 at `x = 8` (a narrow peak, σ = 2) and a local one of about
//!   4 at `x = -10`;
//! - `F_S(x) = 12 exp(-(x + 3)² / 18) + 7 exp(-(x - 7)² / 12.5)`: the
//!   simulator's maximum 12 at `x = -3`, where `F_R(-3) ≈ 0.26` is poor, and
//!   a lower bump near the real peak but shifted by 1 (the simulator gets
//!   the good gait roughly right but prefers a bad one).
//!
//! The paper's constants: `n = 10` individuals uniform in `[-20, 20]`,
//! mutation step 0.2, `σ = 0.6`, `h = 10`, 25 real evaluations (here 25
//! rounds of 10 simulated generations and one real evaluation of the whole
//! population: 250 simulated generations, 250 real trials). The paper's `σ`
//! is in `x` units; the learner measures distances in the unit cube, so
//! `exp(-|Δx| / σ²) = exp(-|Δu| / σ_u²)` with `σ_u² = σ² / 40` (see
//! [`sigma_in_cube`]).
//!
//! What decides the outcome (measured over 20 seeds; the tables are in the
//! run folder's `README.md`): Table I simulates `h` generations before the
//! first real trial, and by then the population has gathered at `F_S`'s
//! maximum, so the ten uniform starting points, which a real-only GA
//! measures directly, are never measured; the correction is local (a bump
//! of width about `σ²`), so it then digs holes around the simulator's
//! favourite one at a time. A correction that is positive where reality
//! beat the simulation also holds the population at the points already
//! measured. [`OneDConfig::real_first`] (measure the initial population
//! first) and a start from a poor point (as in the robot experiment,
//! [`OneDConfig::start`]) are the two settings in which interleaving wins.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::comparison::{self, Afterwards, Method, MethodResult};
use super::plot::{self, Figure, Line, Marker, Panel, Series, Style};
use super::write_text;
use crate::HostError;
use crate::correction::{ModelKind, Noise};
use crate::evaluator::FnEvaluator;
use crate::ga::{GaConfig, Initialisation};
use crate::interleave::{BestFrom, InterleaveConfig, NoObserver, Outcome, Recentre, RepeatRule};
use crate::search::Search;
use crate::space::SearchSpace;

/// The real fitness `F_R` of the example.
pub fn f_real(x: f64) -> f64 {
    10.0 * (-(x - 8.0).powi(2) / 8.0).exp() + 4.0 * (-(x + 10.0).powi(2) / 18.0).exp()
}

/// The simulated fitness `F_S` of the example.
pub fn f_sim(x: f64) -> f64 {
    12.0 * (-(x + 3.0).powi(2) / 18.0).exp() + 7.0 * (-(x - 7.0).powi(2) / 12.5).exp()
}

/// The kernel width in the unit cube that gives the same kernel as `sigma`
/// in parameter units over an interval `width` wide: `sqrt(σ² / width)`
/// (the paper's distance is not squared, so the scale is `σ²`).
pub fn sigma_in_cube(sigma: f64, width: f64) -> f64 {
    (sigma * sigma / width).sqrt()
}

/// How the 1-D comparison is run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OneDConfig {
    /// Individuals per generation (paper: 10).
    pub population: usize,
    /// Mutation step in `x` units (paper: 0.2).
    pub step: f64,
    /// Kernel width in `x` units (paper: 0.6).
    pub sigma: f64,
    /// Simulated generations per round (paper: 10).
    pub h: usize,
    /// Real evaluations (paper: 25).
    pub rounds: usize,
    /// Individuals measured for real in each (paper: all 10).
    pub real_count: usize,
    /// `None`: the first generation is uniform in `[-20, 20]` (the paper);
    /// `Some(x0)`: it is `x0` plus mutation noise (a poor start, as in the
    /// robot experiment).
    pub start: Option<f64>,
    /// Spend the first real evaluation on the initial population
    /// ([`InterleaveConfig::real_first`]; not the paper's order).
    pub real_first: bool,
    /// The correction models to compare.
    pub models: Vec<ModelKind>,
    /// The first run seed.
    pub first_seed: u64,
    /// Number of seeds (paper: one run; here at least 20).
    pub seeds: u64,
}

impl OneDConfig {
    /// The paper's setting, every model, 20 seeds.
    pub fn paper() -> Self {
        OneDConfig {
            population: 10,
            step: 0.2,
            sigma: 0.6,
            h: 10,
            rounds: 25,
            real_count: 10,
            start: None,
            real_first: false,
            models: Self::all_models(),
            first_seed: 0,
            seeds: 20,
        }
    }

    /// Every model that runs on functions: all but `grounded`, which fits a
    /// simulation's physics, and a fitness function has none.
    pub fn all_models() -> Vec<ModelKind> {
        ModelKind::ALL
            .into_iter()
            .filter(|m| !m.grounds())
            .collect()
    }

    /// Checks every value (seeds, models, and the learner's constants),
    /// naming the offending key.
    pub fn validate(&self) -> Result<(), HostError> {
        if self.seeds == 0 {
            return Err(HostError::InvalidConfig {
                key: "seeds",
                message: "must be at least 1".to_owned(),
            });
        }
        if !self.sigma.is_finite() || self.sigma <= 0.0 {
            return Err(HostError::InvalidConfig {
                key: "sigma",
                message: format!("must be a finite number > 0, found {}", self.sigma),
            });
        }
        if self.models.is_empty() {
            return Err(HostError::InvalidConfig {
                key: "models",
                message: "name at least one correction model".to_owned(),
            });
        }
        if let Some(model) = self.models.iter().find(|m| m.grounds()) {
            return Err(HostError::InvalidConfig {
                key: "models",
                message: format!(
                    "`{}` fits a simulation's physics to the real trials, and the 1-D example's \
                     F_S is a function with none; choose from {}",
                    model.name(),
                    Self::all_models()
                        .iter()
                        .map(|m| m.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
        self.interleave(self.models[0], self.first_seed).map(|_| ())
    }

    /// The search space `[-20, 20]` with the mutation step.
    pub fn space(&self) -> Result<SearchSpace, HostError> {
        SearchSpace::interval(-20.0, 20.0, self.start.unwrap_or(0.0), self.step)
    }

    /// The learner's configuration for one model and seed.
    pub fn interleave(&self, model: ModelKind, seed: u64) -> Result<InterleaveConfig, HostError> {
        let space = self.space()?;
        let mut ga = GaConfig::paper(space.step_unit());
        ga.population = self.population;
        ga.initialisation = match self.start {
            None => Initialisation::Uniform,
            Some(_) => Initialisation::AroundDefaults,
        };
        let width = space.dims()[0].width();
        let config = InterleaveConfig {
            ga,
            search: Search::Ga,
            h: self.h,
            rounds: self.rounds,
            real_count: self.real_count,
            sigma: sigma_in_cube(self.sigma, width),
            model,
            seed,
            real_first: self.real_first,
            // The paper's 1-D experiment: Table I's picks and result,
            // noise-free trials.
            distinct_radius: 0.0,
            repeats: 0,
            repeat_rule: RepeatRule::default(),
            pick_resimulations: 0,
            recentre: Recentre::Never,
            restart_step: 0.0,
            pick_mean: false,
            common_random_numbers: false,
            noise: Noise::Ignored,
            simulation_noise: Noise::Ignored,
            best_from: BestFrom::Population,
            grounding: Default::default(),
        };
        config.validate()?;
        Ok(config)
    }
}

/// The comparison over seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// How it was run.
    pub config: OneDConfig,
    /// One entry per method: the interleaved models, then real-only, then
    /// sim-only.
    pub methods: Vec<MethodResult>,
}

fn evaluators(
    space: &SearchSpace,
) -> (
    impl crate::evaluator::Evaluator,
    impl crate::evaluator::Evaluator,
) {
    (
        FnEvaluator::new("fn:F_S", space.clone(), |v: &[f64]| f_sim(v[0])),
        FnEvaluator::new("fn:F_R", space.clone(), |v: &[f64]| f_real(v[0])),
    )
}

/// Runs one method with one seed.
pub fn run_method(config: &OneDConfig, method: Method, seed: u64) -> Result<Outcome, HostError> {
    let space = config.space()?;
    let (mut sim, mut real) = evaluators(&space);
    let c = config.interleave(ModelKind::default(), seed)?;
    method.run(
        &c,
        space.default_unit(),
        &mut sim,
        &mut real,
        &mut NoObserver,
    )
}

/// Runs every method on every seed.
pub fn compare(config: &OneDConfig) -> Result<Comparison, HostError> {
    config.validate()?;
    let space = config.space()?;
    let mut results = Vec::new();
    for method in Method::all(&config.models) {
        let mut r = MethodResult::new(method);
        for seed in config.first_seed..config.first_seed + config.seeds {
            let out = run_method(config, method, seed)?;
            let at = |x: &[f64]| space.to_values(x)[0];
            let x = at(&out.returned.x);
            // F_R has no noise: measured again, the best is what it was.
            let best = out
                .best_real
                .as_ref()
                .map_or(f64::NAN, |b| f_real(at(&b.x)));
            let after = Afterwards {
                returned_real: f_real(x),
                returned_sim: f_sim(x),
                best_real_again: best,
                returned_again: f_real(x),
            };
            r.push(seed, &out, after);
        }
        results.push(r);
    }
    Ok(Comparison {
        config: config.clone(),
        methods: results,
    })
}

impl Comparison {
    /// The comparison as a Markdown table ([`comparison::table`]).
    pub fn table(&self) -> String {
        comparison::table(&self.methods, "")
    }
}

/// What [`run`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The comparison.
    pub comparison: Comparison,
    /// The files written, in order.
    pub files: Vec<PathBuf>,
}

/// Writes the Fig. 2 and Fig. 3 analogues of one seed's run with `model`
/// (PNG and CSV) into `dir`; returns the files.
pub fn write_figures(
    config: &OneDConfig,
    model: ModelKind,
    seed: u64,
    dir: &Path,
) -> Result<Vec<PathBuf>, HostError> {
    let space = config.space()?;
    let out = run_method(config, Method::Interleaved(model), seed)?;
    let real_only = run_method(config, Method::RealOnly, seed)?;
    let mut files = Vec::new();

    // Fig. 2: F_R, F_S, F_C = F_S + ΔF and ΔF over x, measured points.
    let xs: Vec<f64> = (0..=800).map(|k| -20.0 + 0.05 * f64::from(k)).collect();
    let delta: Vec<f64> = xs
        .iter()
        .map(|&x| out.correction.correction(&space.to_unit(&[x]), f_sim(x)))
        .collect();
    let mut csv = String::from("x,f_real,f_sim,f_corrected,delta_f\n");
    for (&x, &d) in xs.iter().zip(&delta) {
        let _ = writeln!(csv, "{x},{},{},{},{d}", f_real(x), f_sim(x), f_sim(x) + d);
    }
    let measured: Vec<(f64, f64)> = out
        .correction
        .measured()
        .points
        .iter()
        .map(|p| {
            let x = space.to_values(p)[0];
            (x, f_real(x))
        })
        .collect();
    let line = |name: &str, f: &dyn Fn(f64) -> f64, style| Series {
        name: name.to_owned(),
        points: xs.iter().map(|&x| (x, f(x))).collect(),
        style,
    };
    let fc = |x: f64| {
        let i = ((x + 20.0) / 0.05).round() as usize;
        f_sim(x) + delta[i.min(delta.len() - 1)]
    };
    let measured_count = measured.len();
    let top = Panel {
        y_label: "fitness".to_owned(),
        series: vec![
            line(
                "F_R (real)",
                &f_real,
                Style::new(plot::VERMILION, Line::Solid, Marker::None, 2),
            ),
            line(
                "F_S (simulated)",
                &f_sim,
                Style::new(plot::GREEN, Line::Dashed, Marker::None, 2),
            ),
            line(
                "F_C = F_S + ΔF",
                &fc,
                Style::new(plot::BLUE, Line::Solid, Marker::None, 3),
            ),
            Series {
                name: "measured for real".to_owned(),
                points: measured,
                style: Style::new(plot::BLACK, Line::None, Marker::Circle, 1),
            },
        ],
    };
    let bottom = Panel {
        y_label: "correction ΔF".to_owned(),
        series: vec![Series {
            name: "ΔF".to_owned(),
            points: xs.iter().copied().zip(delta.iter().copied()).collect(),
            style: Style::new(plot::PURPLE, Line::Solid, Marker::None, 2),
        }],
    };
    let best = |o: &Outcome| o.best_real.as_ref().map_or(f64::NAN, |b| b.fitness);
    let headline = format!(
        "best F_R measured {:.2} (real-only GA {:.2}); F_R(X*) {:.2}; {} real, {} simulated trials",
        best(&out),
        best(&real_only),
        f_real(space.to_values(&out.returned.x)[0]),
        out.real_trials,
        out.sim_trials
    );
    let figure = Figure {
        title: "Fig. 2: the real, simulated and corrected fitness after the last real evaluation"
            .to_owned(),
        caption: format!(
            "{} correction, seed {seed}, {measured_count} points measured; {headline}",
            model.name()
        ),
        x_label: "x".to_owned(),
        panels: vec![top, bottom],
        size: (1100, 800),
    };
    files.push(write_text(dir, "fig2.csv", &csv)?);
    files.extend(plot::write(&figure, dir, "fig2")?);

    // Fig. 3: best F_C per iteration, best F_R of each real step, and the
    // real-only run at the iterations of the same real steps.
    let real_steps: Vec<usize> = out
        .history
        .iter()
        .filter(|r| !r.real.is_empty())
        .map(|r| r.iteration)
        .collect();
    let mut csv =
        String::from("iteration,best_corrected,best_real_this_step,real_only_best_so_far\n");
    let mut real_only_best = f64::NEG_INFINITY;
    let mut real_only_points = Vec::new();
    let mut real_points = Vec::new();
    for record in &out.history {
        let step_real = record
            .real
            .iter()
            .map(|p| p.real)
            .fold(f64::NEG_INFINITY, f64::max);
        let ro = real_steps
            .iter()
            .position(|&i| i == record.iteration)
            .and_then(|k| real_only.history.get(k))
            .map(|g| {
                real_only_best = real_only_best.max(g.best.fitness);
                real_only_best
            });
        if step_real.is_finite() {
            real_points.push((record.iteration as f64, step_real));
        }
        if let Some(v) = ro {
            real_only_points.push((record.iteration as f64, v));
        }
        let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        let _ = writeln!(
            csv,
            "{},{},{},{}",
            record.iteration,
            record.best.fitness,
            opt(step_real.is_finite().then_some(step_real)),
            opt(ro)
        );
    }
    let panel = Panel {
        y_label: "fitness".to_owned(),
        series: vec![
            Series {
                name: "best F_C per iteration".to_owned(),
                points: out
                    .history
                    .iter()
                    .map(|r| (r.iteration as f64, r.best.fitness))
                    .collect(),
                style: Style::new(plot::VERMILION, Line::Solid, Marker::None, 2),
            },
            Series {
                name: "best F_R of each real evaluation".to_owned(),
                points: real_points,
                style: Style::new(plot::GREEN, Line::Dashed, Marker::Circle, 2),
            },
            Series {
                name: "real-only GA, best so far".to_owned(),
                points: real_only_points,
                style: Style::new(plot::BLUE, Line::Dotted, Marker::Square, 2),
            },
        ],
    };
    let figure = Figure {
        title: format!(
            "Fig. 3: learning with the {} correction against the real-only GA (seed {seed})",
            model.name()
        ),
        caption: headline,
        x_label: "iteration (one simulated generation each)".to_owned(),
        panels: vec![panel],
        size: (1100, 640),
    };
    files.push(write_text(dir, "fig3.csv", &csv)?);
    files.extend(plot::write(&figure, dir, "fig3")?);
    Ok(files)
}

/// Runs the comparison and writes into `dir` (which must exist and is not
/// emptied): `table.md`, `comparison.json`, the figures of the first seed
/// with the default model (else the first), and a `README.md` with the legend and the
/// command line `command` that made them.
pub fn run(config: &OneDConfig, dir: &Path, command: &str) -> Result<Report, HostError> {
    let comparison = compare(config)?;
    // The figures show the default (stable) model when it is compared.
    let model = if config.models.contains(&ModelKind::default()) {
        ModelKind::default()
    } else {
        config.models.first().copied().unwrap_or_default()
    };
    let mut files = write_figures(config, model, config.first_seed, dir)?;
    let table = comparison.table();
    files.push(write_text(dir, "table.md", &table)?);
    // Plain structs, enums and numbers (NaN becomes null): cannot fail.
    let json = serde_json::to_string_pretty(&comparison).expect("a comparison serialises");
    files.push(write_text(dir, "comparison.json", &json)?);
    let readme = format!(
        "# 1-D example (paper, section III)\n\n\
         Made by `{command}`.\n\n\
         F_R(x) = 10 exp(-(x-8)^2/8) + 4 exp(-(x+10)^2/18); \
         F_S(x) = 12 exp(-(x+3)^2/18) + 7 exp(-(x-7)^2/12.5).\n\n\
         {table}\n\
         Figures of seed {seed}, interleaved with the `{model}` correction (each also as SVG):\n\n\
         ![Fig. 2](fig2.png)\n\n\
         `fig2.png` (Fig. 2): top: F_R, F_S, F_C = F_S + ΔF after the last round, and the \
         points measured for real; bottom: the correction ΔF. Data: `fig2.csv`.\n\n\
         ![Fig. 3](fig3.png)\n\n\
         `fig3.png` (Fig. 3): best F_C per iteration, best F_R of each real evaluation, and the \
         real-only GA's best so far at the same real steps. Data: `fig3.csv`.\n",
        seed = config.first_seed,
        model = model.name(),
    );
    files.push(write_text(dir, "README.md", &readme)?);
    Ok(Report { comparison, files })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn functions_have_the_character_of_fig_2() {
        // F_S's maximum is near -3, where F_R is poor; F_R's is at 8.
        let argmax = |f: fn(f64) -> f64| {
            (0..=4000).map(|k| -20.0 + 0.01 * f64::from(k)).fold(
                (0.0, f64::NEG_INFINITY),
                |(bx, by), x| {
                    if f(x) > by { (x, f(x)) } else { (bx, by) }
                },
            )
        };
        let (xs, _) = argmax(f_sim);
        let (xr, yr) = argmax(f_real);
        assert!((xs + 3.0).abs() < 0.2, "{xs}");
        assert!((xr - 8.0).abs() < 0.05 && (yr - 10.0).abs() < 0.01);
        assert!(f_real(xs) < 0.1 * yr);
    }

    #[test]
    fn sigma_conversion_keeps_the_kernel() {
        let s = sigma_in_cube(0.6, 40.0);
        let k_x = (-(1.5f64) / 0.36).exp();
        let k_u = (-(1.5 / 40.0) / (s * s)).exp();
        assert!((k_x - k_u).abs() < 1e-12);
    }

    #[test]
    fn a_small_comparison_runs_and_interleaving_beats_sim_only() {
        let mut config = OneDConfig::paper();
        config.rounds = 6;
        config.seeds = 3;
        config.models = vec![ModelKind::Sequential, ModelKind::Interpolating];
        let comparison = compare(&config).unwrap();
        assert_eq!(comparison.methods.len(), 4);
        let mean = |method: Method| {
            let row = comparison.methods.iter().find(|m| m.method == method);
            super::super::mean_sd(&row.unwrap().best_real).0
        };
        assert!(mean(Method::Interleaved(ModelKind::Interpolating)) > mean(Method::SimOnly));
        let table = comparison.table();
        assert!(table.contains("real-only GA") && table.contains("interleaved (sequential)"));
    }

    #[test]
    fn figures_are_written() {
        let dir = std::env::temp_dir().join(format!("gaitlab-one-d-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut config = OneDConfig::paper();
        config.rounds = 3;
        let files = write_figures(&config, ModelKind::Sequential, 0, &dir).unwrap();
        for f in &files {
            assert!(std::fs::metadata(f).unwrap().len() > 100, "{}", f.display());
        }
        let svg = std::fs::read_to_string(dir.join("fig2.svg")).unwrap();
        for name in [
            "F_R (real)",
            "F_S (simulated)",
            "F_C = F_S + ΔF",
            "correction ΔF",
        ] {
            assert!(svg.contains(name), "fig2.svg lacks {name}");
        }
        let svg = std::fs::read_to_string(dir.join("fig3.svg")).unwrap();
        assert!(svg.contains("real-only GA, best so far") && svg.contains("sequential correction"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
