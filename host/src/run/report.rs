//! A finished run's results ([`write_results`]): `best.toml`,
//! `best-real.toml`, the learning curve (PNG, SVG, CSV), `real.csv` and
//! `summary.md`, and the [`Headline`] figures the command line prints.

use std::fmt::Write as _;

use fuzzy_nostd::Behaviour;

use super::{Learned, RealSpec, RunConfig, RunFolder, files, param_file};
use crate::HostError;
use crate::choice::Choice;
use crate::evaluator::Evaluation;
use crate::experiment::mean_sd;
use crate::experiment::plot::{self, Figure, Line, Marker, Panel, Series, Style};
use crate::grounding::{IDENTIFIED_WITHIN, JITTER_SD, KnobEstimate, TruthCheck, Verdict};
use crate::interleave::{BestFrom, Outcome, Recentre, Restart};
use crate::search::Search;

/// What [`write_results`] needs besides the outcome.
#[derive(Debug, Clone)]
pub struct ResultContext<'a> {
    /// The behaviour learned.
    pub behaviour: Behaviour,
    /// The effective configuration.
    pub config: &'a RunConfig,
    /// The simulation's label and the real evaluator's.
    pub evaluators: (String, String),
    /// The command line that made (or resumed) the run.
    pub command: &'a str,
    /// Wall time of this session's learning (its trials and fits, not the
    /// results), in s: what the grounding's share is reported against.
    pub learning_seconds: f64,
    /// Pictures made outside this crate (the filmstrip of `best.toml`),
    /// written into the folder and shown in the summary after the curve.
    pub figures: Vec<ExtraFigure>,
}

/// A picture for the run folder and its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraFigure {
    /// The heading it goes under in the summary.
    pub title: String,
    /// Its file name in the folder.
    pub file: String,
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// What it shows (Markdown, one paragraph).
    pub caption: String,
}

/// The best fitness values of a finished run, as the summary states them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Headline {
    /// `F_C(X*)`.
    pub best_corrected: f64,
    /// `X*`'s real trials during the run, when it was measured for real.
    pub returned: Option<Remeasured>,
    /// The best `F_R` of a real trial that stood (`None`: every one fell,
    /// and the run wrote no `best-real.toml`).
    pub best_real: Option<f64>,
    /// `X*` on fresh real trials after the run.
    pub remeasured: Option<Remeasured>,
}

/// A gait's real trials (fresh ones after the run, or its trials during
/// it): what it walks on average.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Remeasured {
    /// Trials.
    pub trials: usize,
    /// Mean fitness (a fall scores 0).
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    /// Trials that fell.
    pub falls: usize,
}

impl Remeasured {
    /// The figures of `trials`; `None` when there are none.
    pub fn of(trials: &[Evaluation]) -> Option<Self> {
        Self::of_outcomes(trials.iter().map(|e| (e.fitness, e.fell)))
    }

    /// The figures of trials given as `(fitness, fell)`; `None` when there
    /// are none.
    pub fn of_outcomes(trials: impl Iterator<Item = (f64, bool)>) -> Option<Self> {
        let (fitness, fell): (Vec<f64>, Vec<bool>) = trials.unzip();
        if fitness.is_empty() {
            return None;
        }
        let (mean, sd) = mean_sd(&fitness);
        Some(Remeasured {
            trials: fitness.len(),
            mean,
            sd,
            falls: fell.iter().filter(|&&f| f).count(),
        })
    }

    /// `mean ± sd UNIT over N fresh real trials (F fell)`.
    pub fn describe(&self, unit: &str) -> String {
        format!(
            "{:.1} ± {:.1} {unit} over {} fresh real trials ({} fell)",
            self.mean, self.sd, self.trials, self.falls
        )
    }
}

impl Headline {
    /// A warning when the measured best beats `X*` for real (or `X*` fell
    /// there): `X*` is then not the set to put on the robot.
    pub fn advice(&self) -> Option<String> {
        let best = self.best_real?;
        if let Some(fresh) = &self.remeasured {
            // One trial of another gait against a mean of fresh ones is
            // noise against a measurement: only falls speak.
            return (2 * fresh.falls > fresh.trials).then(|| {
                format!(
                    "X* (`{}`) fell in {} of its {} fresh real trials; the best real trial \
                     (`{}`) scored {best:.1} once: try that one, and measure it again",
                    files::BEST,
                    fresh.falls,
                    fresh.trials,
                    files::BEST_REAL
                )
            });
        }
        let returned = self.returned?;
        let r = returned.mean;
        if returned.trials > 1 {
            // Its mean against another gait's best trial: only falls speak.
            return (returned.falls > 0).then(|| {
                format!(
                    "X* (`{}`) fell in {} of its {} real trials; the best real trial \
                     (`{}`) scored {best:.1} once: try that one, and measure it again",
                    files::BEST,
                    returned.falls,
                    returned.trials,
                    files::BEST_REAL
                )
            });
        }
        if returned.falls > 0 {
            Some(format!(
                "X* (`{}`) fell when it was measured for real; the best real trial \
                 (`{}`) scored {best:.1}: prefer that one",
                files::BEST,
                files::BEST_REAL
            ))
        } else if r < best {
            Some(format!(
                "X* (`{}`) measured {r:.1} for real, less than the best real trial \
                 (`{}`, {best:.1}): prefer that one",
                files::BEST,
                files::BEST_REAL
            ))
        } else {
            None
        }
    }

    /// The best real trial that stood, as the summary and `learn` state
    /// it: its fitness, or that every real trial fell.
    pub fn describe_best_real(&self, unit: &str) -> String {
        match self.best_real {
            Some(best) => format!("{best:.1} {unit}"),
            None => format!(
                "none: every real trial fell (no `{}` written)",
                files::BEST_REAL
            ),
        }
    }

    /// `X*`'s real fitness during the run, as the summary states it:
    /// `missing` when it was not measured, `1771.6 mm` for one trial,
    /// `1654.8 mm (mean of 3 trials, 1 fell)` for more.
    pub fn describe_returned(&self, unit: &str, missing: &str) -> String {
        match self.returned {
            None => missing.to_owned(),
            Some(r) if r.trials == 1 => format!("{:.1} {unit}", r.mean),
            Some(r) => format!(
                "{:.1} {unit} (mean of {} trials, {} fell)",
                r.mean, r.trials, r.falls
            ),
        }
    }
}

/// The learning curve as the paper's Fig. 7, its series named as
/// `curve.csv`'s columns and the summary's table name them.
fn curve_figure(
    outcome: &Outcome,
    context: &ResultContext<'_>,
    headline: &Headline,
    unit: &str,
    reals: &[(usize, &crate::interleave::RealPoint)],
    so_far: Vec<(f64, f64)>,
) -> Figure {
    let opt = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.1} {unit}"));
    let real_points = |fell: bool| -> Vec<(f64, f64)> {
        reals
            .iter()
            .filter(|(_, p)| p.fell == fell)
            .map(|(i, p)| (*i as f64, p.real))
            .collect()
    };
    let mut series = vec![
        Series {
            name: "best F_C per iteration".to_owned(),
            points: outcome
                .history
                .iter()
                .map(|r| (r.iteration as f64, r.best.fitness))
                .collect(),
            style: Style::new(plot::VERMILION, Line::Solid, Marker::None, 3),
        },
        Series {
            name: "best F_R so far".to_owned(),
            points: so_far,
            style: Style::new(plot::BLUE, Line::Dashed, Marker::Square, 2),
        },
        Series {
            name: "F_R of a real trial".to_owned(),
            points: real_points(false),
            style: Style::new(plot::GREEN, Line::None, Marker::Circle, 2),
        },
    ];
    let fell = real_points(true);
    if !fell.is_empty() {
        series.push(Series {
            name: "real trial that fell".to_owned(),
            points: fell,
            style: Style::new(plot::BLACK, Line::None, Marker::Cross, 2),
        });
    }
    Figure {
        title: format!(
            "gaitlab learn {}: learning curve (seed {}, {} on {})",
            context.behaviour.name(),
            context.config.seed,
            context.evaluators.0,
            context.evaluators.1
        ),
        caption: format!(
            "X* F_C {:.1} {unit}, F_R {}; best F_R measured {}; {} simulated and {} real trials",
            headline.best_corrected,
            headline.describe_returned(unit, "-"),
            opt(headline.best_real),
            outcome.sim_trials,
            outcome.real_trials
        ),
        x_label: "iteration (one simulated generation each)".to_owned(),
        panels: vec![Panel {
            y_label: format!("fitness [{unit}]"),
            series,
        }],
        size: (1000, 600),
    }
}

/// Writes the result files of a finished run (the summary last) and
/// returns the headline numbers.
pub fn write_results(
    folder: &RunFolder,
    learned: &Learned,
    context: &ResultContext<'_>,
) -> Result<Headline, HostError> {
    let outcome = &learned.outcome;
    let behaviour = context.behaviour;
    let unit = behaviour.fitness_unit();
    let reals: Vec<(usize, &crate::interleave::RealPoint)> = outcome
        .history
        .iter()
        .flat_map(|r| r.real.iter().map(move |p| (r.iteration, p)))
        .collect();
    let returned = Remeasured::of_outcomes(
        reals
            .iter()
            .filter(|(_, p)| p.x == outcome.returned.x)
            .map(|(_, p)| (p.real, p.fell)),
    );

    let best = param_file(behaviour, &outcome.returned.x)?;
    folder.write_new(files::BEST, best.to_toml().as_bytes())?;
    if let Some(b) = &outcome.best_real {
        folder.write_new(
            files::BEST_REAL,
            param_file(behaviour, &b.x)?.to_toml().as_bytes(),
        )?;
    }

    // The learning curve: best F_C per iteration, the real measurements,
    // the best real so far.
    let mut curve = String::from(
        "iteration,generation,best_corrected,best_real_this_iteration,best_real_so_far\n",
    );
    let mut so_far = f64::NEG_INFINITY;
    let mut so_far_points = Vec::new();
    for record in &outcome.history {
        let here = record
            .real
            .iter()
            .filter(|p| !p.fell)
            .map(|p| p.real)
            .fold(f64::NEG_INFINITY, f64::max);
        so_far = so_far.max(here);
        let cell = |v: f64| {
            if v.is_finite() {
                v.to_string()
            } else {
                String::new()
            }
        };
        if so_far.is_finite() {
            so_far_points.push((record.iteration as f64, so_far));
        }
        let _ = writeln!(
            curve,
            "{},{},{},{},{}",
            record.iteration,
            record.generation,
            record.best.fitness,
            cell(here),
            cell(so_far)
        );
    }
    folder.write_new(files::CURVE_CSV, curve.as_bytes())?;
    let mut real_csv = String::from("iteration,corrected_before,real,fell\n");
    for (iteration, p) in &reals {
        let _ = writeln!(
            real_csv,
            "{iteration},{},{},{}",
            p.corrected, p.real, p.fell
        );
    }
    folder.write_new(files::REAL_CSV, real_csv.as_bytes())?;
    let headline = Headline {
        best_corrected: outcome.returned.fitness,
        returned,
        best_real: outcome.best_real.as_ref().map(|b| b.fitness),
        remeasured: Remeasured::of(&learned.remeasured),
    };
    let figure = curve_figure(outcome, context, &headline, unit, &reals, so_far_points);
    let drawn = plot::render(&figure, files::CURVE_PNG)?;
    folder.write_new(files::CURVE_PNG, &drawn.png)?;
    folder.write_new(files::CURVE_SVG, drawn.svg.as_bytes())?;
    for extra in &context.figures {
        folder.write_new(&extra.file, &extra.bytes)?;
    }
    if let Some(grounded) = outcome.grounded() {
        let header = grounded_header(outcome, folder);
        folder.write_new(files::GROUNDED, grounded.to_toml(&header).as_bytes())?;
    }

    let summary = summary(folder, learned, context, &headline, unit);
    folder.write_new(files::SUMMARY, summary.as_bytes())?;
    Ok(headline)
}

/// A knob's verdict for the summary's table, with its 95 % interval's
/// half width where the data bound it.
fn verdict_in_words(estimate: &KnobEstimate) -> String {
    let verdict = estimate.verdict();
    match (verdict, estimate.relative_half_width()) {
        (Verdict::Identified | Verdict::Coarse, Some(w)) if w.is_finite() => {
            format!("{} (±{:.0} %)", verdict.label(), 100.0 * w)
        }
        _ => verdict.label().to_owned(),
    }
}

/// The comment atop `grounded.toml`: what it is and how to reuse it.
fn grounded_header(outcome: &Outcome, folder: &RunFolder) -> String {
    let last = outcome.grounding.last();
    format!(
        "The learning simulation grounded in this run's real trials: {} fit(s), the last\n\
         to {} trial(s). Knobs the data could not identify {}.\n\
         Reuse it as the learning simulation: simulation = \"{}\"",
        outcome.grounding.len(),
        last.map_or(0, |f| f.trials),
        last.map_or_else(|| "(no fit ran)".to_owned(), |f| f.unidentified_in_words()),
        folder.path(files::GROUNDED).display()
    )
}

/// The summary's grounding section: each knob's fits, the last one's
/// spread, what the data identify, and what the fits cost.
fn grounding_section(
    outcome: &Outcome,
    span_s: f32,
    truth: Option<&gaitlab_sim::Environment>,
    learning_seconds: f64,
) -> String {
    let fits = &outcome.grounding;
    let mut s = String::from("\n## Grounding\n\n");
    let Some(last) = fits.last() else {
        return s + "No fit ran (a single real evaluation leaves no generation to ground).\n";
    };
    if fits.iter().all(|f| f.trials == 0) {
        let _ = writeln!(
            s,
            "No fit had a real trial to reproduce: none of the {} had complete telemetry (an \
             operator or a tracker measures only where the robot ended, which the fitted span \
             does not reach), so the simulation stayed as it was and only `ΔF` corrected it.",
            last.dropped
        );
        return s;
    }
    let _ = writeln!(
        s,
        "After each real evaluation but the last, the simulation's physics were fitted to the \
         real trials' telemetry (when the robot fell; its accelerometer's spread and its mean in \
         each eighth of the gait cycle: `gaitlab_host::grounding`), and the next generations ran on the fit. The fitted \
         simulation is `{}`.\n",
        files::GROUNDED
    );
    let mut header = String::from("| knob | prior |");
    let mut rule = String::from("|---|---|");
    for k in 1..=fits.len() {
        let _ = write!(header, " fit {k} |");
        rule.push_str("---:|");
    }
    let _ = write!(
        s,
        "{header} last fit's sd | identified | most correlated with |"
    );
    if let Some(truth) = truth {
        let model = match truth.model {
            gaitlab_sim::ModelDetail::Driven => "driven joints",
            gaitlab_sim::ModelDetail::Full => "all 22 joints",
        };
        let _ = write!(s, " the stand-in `{}` ({model}) |", truth.name);
    }
    let _ = writeln!(
        s,
        "\n{rule}---:|---|---|{}",
        if truth.is_some() { "---:|" } else { "" }
    );
    for (i, estimate) in last.estimates.iter().enumerate() {
        let p = estimate.prior;
        let _ = write!(
            s,
            "| `{}` | {} ± {} in [{}, {}] |",
            estimate.knob.key(),
            p.centre,
            p.sd,
            p.min,
            p.max
        );
        for fit in fits {
            let _ = write!(s, " {:.4} |", fit.estimates[i].value);
        }
        let _ = match estimate.identification {
            Some(i) => write!(
                s,
                " {:.4} | {} | {} |",
                i.posterior_sd,
                verdict_in_words(estimate),
                i.trades_with
                    .map_or("-".to_owned(), |(knob, correlation)| format!(
                        "`{}` ({correlation:+.2})",
                        knob.key()
                    ))
            ),
            None => write!(s, " - | not probed | - |"),
        };
        match truth {
            Some(truth) => {
                let _ = writeln!(s, " {:.4} |", estimate.knob.get(truth));
            }
            None => s.push('\n'),
        }
    }
    if let Some(ratio) = last.misfit_ratio {
        let _ = writeln!(
            s,
            "\nA knob is identified when its trials reject it a prior sd from the fit, moved \
             alone on every side and with the other knobs following as far as their priors let \
             them, and its 95 % posterior interval (the ± after the verdict) is within {:.0} % \
             of its value (\"coarsely\": rejected so, but known more loosely; \"alone only\": \
             pinned alone, free along a ridge with another knob); the sd is its posterior with \
             the others free, and the correlation names the knob it trades against most (two \
             knobs seen only in combination correlate near ±1).",
            100.0 * IDENTIFIED_WITHIN
        );
        let _ = writeln!(
            s,
            "\nAbout the last fit, the simulation reproduces its trials {ratio:.1} times worse \
             than the noise of a repeated trial would explain (the data term's reduced χ² at \
             the misfit's mean below, at least 1): the sd and identification above are widened \
             by it."
        );
    }
    if let Some(r) = last.roughness.filter(|r| r.points >= 2) {
        let _ = writeln!(
            s,
            "\nThe trials' misfit about the fit, at {} points scattered {JITTER_SD} prior sd from \
             it, is {:.2} ± {:.2} (a walk is chaotic: its loss is rough at every scale); \
             each probe's rise is read from that mean, not from the fit's own luckiest misfit, \
             and a knob's own rises at their one-sided 95 % lower bound given that spread \
             (half of it, with the mean's own uncertainty, over the misfit ratio, times \
             Student's t for its {} degrees of freedom).",
            r.points,
            r.level,
            r.sd,
            r.points - 1
        );
    }
    if let (Some(truth), Some(grounder)) = (truth, outcome.grounder.as_ref())
        && let Some(check) = grounder.against(truth)
    {
        let other_model = grounder.environment().model != truth.model;
        s.push_str(&truth_check_in_words(&check, other_model));
    }
    let seconds: f64 = fits.iter().map(|f| f.seconds).sum();
    let simulated: usize = fits.iter().map(|f| f.simulated).sum();
    // Each fit looks at every real trial so far: the last one's count is
    // the run's.
    let dropped = last.dropped;
    let _ = writeln!(
        s,
        "\nLoss per fit (start → fitted): {}. The fits simulated {simulated} trials of at most \
         {span_s} s in {seconds:.1} s of wall time, {:.0} % of the learning's {learning_seconds:.1} \
         s; {dropped} real trial(s) were left out for missing or non-finite telemetry.",
        fits.iter()
            .map(|f| format!("{:.2} → {:.2} ({} trials)", f.start_loss, f.loss, f.trials))
            .collect::<Vec<_>>()
            .join(", "),
        100.0 * seconds / learning_seconds.max(f64::MIN_POSITIVE),
    );
    s
}

/// The summary's paragraph on the last fit against the stand-in's own
/// knobs: which of the two the trials and the priors prefer, and whether
/// the loss rises between them. `other_model` says the stand-in is not of
/// the learning simulation's model, whose best knobs then need not be its.
fn truth_check_in_words(check: &TruthCheck, other_model: bool) -> String {
    let (fit, truth) = (check.at_fit(), check.at_truth());
    let mut s = format!(
        "\nAgainst the stand-in's own knob values (the last column, simulated as the fit \
         simulates its points), on the {} trials of the last fit: loss {:.2} (misfit {:.2}) at \
         the fit, {:.2} (misfit {:.2}) at the stand-in's values. ",
        check.trials, fit.loss, fit.misfit, truth.loss, truth.misfit
    );
    s += match (truth.loss < fit.loss, truth.misfit < fit.misfit) {
        (true, true) => {
            "The trials prefer the stand-in's values: the fit stopped short of them (too few \
             evaluations, a rough loss, or another basin)."
        }
        (true, false) => {
            "The stand-in's values have the lower loss by their priors alone; the trials prefer \
             the fit."
        }
        (false, true) => {
            "The trials alone prefer the stand-in's values, and the priors the fit: the priors \
             hold the fit off them."
        }
        (false, false) => {
            "The trials prefer the fit: where it differs from the stand-in, these trials do not \
             pin the knobs, and no fit of this loss would find them from these trials."
        }
    };
    if other_model {
        s += " The stand-in is not of the learning simulation's model, so its knob values need \
              not be that model's best.";
    }
    if let Some(barrier) = check.barrier() {
        let _ = write!(
            s,
            " On the straight line between, the loss rises to {:.2}.",
            barrier.loss
        );
    }
    let _ = write!(
        s,
        " Loss along that line ({}): {}. The loss's change with one knob at a time moved from \
         the fit to the stand-in's value: {}.",
        TruthCheck::PATH
            .iter()
            .map(|t| format!("{t}"))
            .collect::<Vec<_>>()
            .join(", "),
        check
            .path
            .iter()
            .map(|l| format!("{:.2}", l.loss))
            .collect::<Vec<_>>()
            .join(", "),
        check
            .one_at_a_time
            .iter()
            .map(|(k, l)| format!("`{}` {:+.2}", k.key(), l.loss - fit.loss))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if !check.outside.is_empty() {
        let _ = write!(
            s,
            " Outside the fit's bounds, taken at the bound: {}.",
            check
                .outside
                .iter()
                .map(|k| format!("`{}`", k.key()))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    s.push('\n');
    s
}

/// The summary's sentence on CMA-ES's restarts (`restart_step`).
fn restarts_in_words(restarts: &[Restart], step: f64) -> String {
    if restarts.is_empty() {
        return format!(
            "CMA-ES did not restart: its widest step stayed at or above restart_step = {step}."
        );
    }
    let each: Vec<String> = restarts
        .iter()
        .map(|r| {
            format!(
                "after real evaluation {} (its widest step had shrunk to {:.3})",
                r.after_evaluation, r.widest_step
            )
        })
        .collect();
    format!(
        "CMA-ES restarted with a step of {step} {}.",
        each.join(" and ")
    )
}

fn summary(
    folder: &RunFolder,
    learned: &Learned,
    context: &ResultContext<'_>,
    headline: &Headline,
    unit: &str,
) -> String {
    let outcome = &learned.outcome;
    let c = context.config;
    let name = context.behaviour.name();
    let dir = folder.dir().display();
    let mut s = format!("# gaitlab learn {name}: results\n\n");
    let _ = writeln!(s, "Made by `{}`.\n", context.command);
    let _ = writeln!(
        s,
        "Simulation `{}`, real trials on `{}`; seed {}, {}, population {}, h = {}, {} real \
         evaluations of the best {}, correction `{}` with sigma = {}. {} iterations, {} \
         simulated and {} real trials.",
        context.evaluators.0,
        context.evaluators.1,
        c.seed,
        match (c.search(), Recentre::from_name(&c.recentre)) {
            (Some(Search::Cmaes), recentre) => format!(
                "CMA-ES breeding{}{}",
                if recentre == Some(Recentre::BestMeasured) {
                    ", moved to the best measured gait after each real evaluation"
                } else {
                    ""
                },
                if c.pick_mean {
                    ", its mean measured in each real evaluation"
                } else {
                    ""
                }
            ),
            _ => "the paper's GA breeding".to_owned(),
        },
        c.population,
        c.h,
        c.rounds,
        c.real_count,
        c.model,
        c.sigma,
        outcome.history.len(),
        outcome.sim_trials,
        outcome.real_trials
    );
    let measured = outcome.correction.measured();
    let twice = measured.repeats.iter().filter(|r| r.count > 1).count();
    let noise = match outcome.correction.noise_sd() {
        Some(sd) if twice > 0 => {
            format!("the noise estimated from them, sd {sd:.1} {unit}, smoothed by the correction")
        }
        Some(sd) => format!("noise sd {sd:.1} {unit} smoothed by the correction"),
        None => "every trial taken as exact".to_owned(),
    };
    let picks = if c.distinct_radius > 0.0 {
        format!(
            "new picks at least {} apart in the unit cube",
            c.distinct_radius
        )
    } else {
        "the best by corrected fitness, as Table I".to_owned()
    };
    let _ = writeln!(
        s,
        "\nThe real trials measured {} distinct gaits ({picks}; {} repeats per round after the \
         first); {} measured more than once; {}.",
        measured.points.len(),
        c.repeats(),
        twice,
        noise
    );
    if c.restart_step > 0.0 {
        let _ = writeln!(
            s,
            "\n{}",
            restarts_in_words(&outcome.restarts, c.restart_step)
        );
    }
    let chosen = match BestFrom::from_name(&c.best_from) {
        Some(BestFrom::LowerBound) => {
            "the measured gait whose real mean less one standard error of the noise is highest"
        }
        Some(BestFrom::Measured) if outcome.correction.noise_sd().is_some() => {
            "the measured gait with the best real mean as the correction smooths it"
        }
        Some(BestFrom::Measured) => "the measured gait with the best mean of its trials",
        _ if outcome.correction.noise_sd().is_some() => {
            "the best by corrected fitness of the final population and the measured gaits"
        }
        _ => "the final population's best by corrected fitness, as Table I",
    };
    let _ = writeln!(
        s,
        "\n`best.toml` (X*) is {chosen} (`best_from = \"{}\"`).",
        c.best_from
    );
    let r = learned.replayed;
    if r.simulated + r.real > 0 {
        let _ = writeln!(
            s,
            "\nResumed: {} simulated and {} real trials came from the journal; {} real \
             trials ran after the resume.",
            r.simulated, r.real, r.real_ran
        );
    }
    let _ = writeln!(s, "\n| result | fitness |\n|---|---|");
    let _ = writeln!(
        s,
        "| best corrected fitness F_C of X* (`best.toml`) | {:.1} {unit} |",
        headline.best_corrected
    );
    let _ = writeln!(
        s,
        "| real fitness F_R of X* (during the run) | {} |",
        headline.describe_returned(unit, "not measured")
    );
    if let Some(fresh) = &headline.remeasured {
        let _ = writeln!(
            s,
            "| **X* re-measured** after the run, apart from the {} real trials of learning | \
             {} |",
            outcome.real_trials,
            fresh.describe(unit)
        );
    }
    let _ = writeln!(
        s,
        "| best real fitness F_R measured (`best-real.toml`) | {} |",
        headline.describe_best_real(unit)
    );
    if let Some(advice) = headline.advice() {
        let _ = writeln!(s, "\n**Note:** {advice}.");
    }
    let health = outcome.history.iter().rev().find_map(|r| r.health);
    if let Some(h) = health {
        let _ = writeln!(
            s,
            "\nCorrection at the measured points: max |ΔF| = {:.1}, max |F_R - F_S| = {:.1}.",
            h.max_correction, h.max_residual
        );
    }
    match &outcome.divergence {
        Some((round, d)) => {
            let _ = writeln!(
                s,
                "\n**The correction diverged** after real evaluation {} ({d:?}): F_C is not \
                 to be trusted; use `best-real.toml`, or run again with `model = \
                 \"interpolating\"`.",
                round + 1
            );
        }
        None => {
            let _ = writeln!(s, "\nThe correction stayed bounded (no divergence).");
        }
    }
    if context.config.model_kind().grounds() {
        // A stand-in's knobs, for the reader to diff the fit against (the
        // learner never saw them).
        let truth = match c.real_spec() {
            Ok(RealSpec::Reality(name)) => gaitlab_sim::Environment::named(&name).ok(),
            _ => None,
        };
        s.push_str(&grounding_section(
            outcome,
            c.grounding_seconds,
            truth.as_ref(),
            context.learning_seconds,
        ));
    }
    let _ = writeln!(
        s,
        "\n## The learning curve\n\n![learning curve]({png})\n\n`{png}` (and `{svg}`): the \
         paper's Fig. 7; x = iteration, y = fitness in {unit}: the best corrected fitness F_C of \
         each iteration (solid), every real trial's F_R (circles; a cross when it fell), the \
         best F_R so far (dashed, squares). Data: `{csv}` and `{real}`.",
        png = files::CURVE_PNG,
        svg = files::CURVE_SVG,
        csv = files::CURVE_CSV,
        real = files::REAL_CSV,
    );
    for figure in &context.figures {
        let _ = writeln!(
            s,
            "\n## {title}\n\n![{file}]({file})\n\n{caption}",
            title = figure.title,
            file = figure.file,
            caption = figure.caption
        );
    }
    let _ = writeln!(
        s,
        "\nPut the result on the robot:\n\n```sh\ngaitlab robot --port PORT upload --slot 0 \
         {dir}/{}\n```",
        files::BEST
    );
    let best_real = match headline.best_real {
        Some(_) => format!(" `{}` (the best measured for real),", files::BEST_REAL),
        None => String::new(),
    };
    let _ = writeln!(
        s,
        "\nFiles: `{}` (X*),{best_real} `{}` (the effective configuration; `--resume` reads \
         it), `{}` (every evaluation), `{}` and `{}` (data), `{}` and `{}` (the learning curve).",
        files::BEST,
        files::CONFIG,
        files::JOURNAL,
        files::CURVE_CSV,
        files::REAL_CSV,
        files::CURVE_PNG,
        files::CURVE_SVG,
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_headline_reads_x_star_by_all_its_trials() {
        let trials = |trials, mean, falls| {
            Some(Remeasured {
                trials,
                mean,
                sd: 0.0,
                falls,
            })
        };
        let headline = |returned| Headline {
            best_corrected: 1500.0,
            returned,
            best_real: Some(1800.0),
            remeasured: None,
        };
        let fell_once = headline(trials(3, 1200.0, 1));
        assert_eq!(
            fell_once.describe_returned("mm", "-"),
            "1200.0 mm (mean of 3 trials, 1 fell)"
        );
        let advice = fell_once.advice().unwrap();
        assert!(
            advice.contains("fell in 1 of its 3 real trials"),
            "{advice}"
        );
        // A mean below another gait's luckiest trial is no reason to prefer
        // that gait.
        assert_eq!(headline(trials(3, 1200.0, 0)).advice(), None);
        let once = headline(trials(1, 1900.0, 0));
        assert_eq!(once.describe_returned("mm", "-"), "1900.0 mm");
        assert_eq!(once.advice(), None);
        let advice = headline(trials(1, 1000.0, 0)).advice().unwrap();
        assert!(advice.contains("measured 1000.0 for real"), "{advice}");
        let never = headline(None);
        assert_eq!(
            never.describe_returned("mm", "not measured"),
            "not measured"
        );
        assert_eq!(never.advice(), None);
    }

    #[test]
    fn the_summary_says_when_and_from_what_cma_es_restarted() {
        let none = restarts_in_words(&[], 0.05);
        assert_eq!(
            none,
            "CMA-ES did not restart: its widest step stayed at or above restart_step = 0.05."
        );
        let restarts = [
            Restart {
                after_evaluation: 1,
                widest_step: 0.0312,
            },
            Restart {
                after_evaluation: 2,
                widest_step: 0.04,
            },
        ];
        assert_eq!(
            restarts_in_words(&restarts, 0.05),
            "CMA-ES restarted with a step of 0.05 after real evaluation 1 (its widest step had \
             shrunk to 0.031) and after real evaluation 2 (its widest step had shrunk to 0.040)."
        );
    }
}
