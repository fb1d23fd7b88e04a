//! The learner's own cost per generation, trials excluded: the GA or CMA-ES, the
//! bookkeeping of Table I and the correction model, with evaluators that
//! cost nothing (closed-form functions of the walking schema's space).
//!
//! Last, walking trials of the default gait in the learning simulation are
//! timed (six seeds, six robots of the class), and the worst of those costs
//! is printed as a share of a generation's simulation on one core (the
//! target: under 1 %).
//!
//! `cargo bench -p gaitlab-host --bench learner` (or `cargo xtask bench learner`).

use std::hint::black_box;
use std::time::Instant;

use fuzzy_nostd::{Behaviour, WalkParams};
use gaitlab_host::choice::Choice;
use gaitlab_host::correction::ModelKind;
use gaitlab_host::evaluator::FnEvaluator;
use gaitlab_host::ga::{Ga, GaConfig, Scored};
use gaitlab_host::interleave::{InterleaveConfig, NoObserver, interleaved};
use gaitlab_host::run::RunConfig;
use gaitlab_host::search::{Breeder, Search};
use gaitlab_host::seed::generation_rng;
use gaitlab_host::space::SearchSpace;
use gaitlab_sim::{Environment, Gait, Simulator};

fn sim(v: &[f64]) -> f64 {
    v.iter()
        .enumerate()
        .map(|(i, x)| (x * (i as f64 + 1.0)).sin())
        .sum()
}

fn real(v: &[f64]) -> f64 {
    v.iter()
        .enumerate()
        .map(|(i, x)| (x * (i as f64 + 1.5)).cos())
        .sum()
}

fn scored_by_sim(population: &[Vec<f64>]) -> Vec<Scored> {
    population
        .iter()
        .map(|x| Scored {
            x: x.clone(),
            fitness: sim(x),
            fell: false,
        })
        .collect()
}

fn main() {
    let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
    println!(
        "learner overhead per generation (walking schema, {} parameters, population 20, zero-cost evaluators)",
        space.len()
    );

    // The GA alone.
    let ga = Ga::new(GaConfig::paper(space.step_unit()), space.default_unit()).expect("valid");
    let population = ga.initial(&mut generation_rng(1, 0));
    let scored = scored_by_sim(&population);
    let reps = 20_000;
    let start = Instant::now();
    for g in 0..reps {
        black_box(ga.next_generation(black_box(&scored), &mut generation_rng(1, g)));
    }
    let per = start.elapsed().as_secs_f64() / reps as f64;
    println!("{:<54} {:>10.2} us", "GA next_generation", per * 1e6);

    // CMA-ES alone: a tell (with the eigendecomposition) and an ask.
    let mut cma = Breeder::new(
        Search::Cmaes,
        GaConfig::paper(space.step_unit()),
        space.default_unit(),
    )
    .expect("valid");
    let mut population = cma.initial(&mut generation_rng(1, 0));
    let reps = 2_000;
    let start = Instant::now();
    for g in 0..reps {
        let scored = scored_by_sim(&population);
        population = cma
            .next(black_box(&scored), &[], &mut generation_rng(1, g))
            .expect("a healthy run");
    }
    let per = start.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{:<54} {:>10.2} us",
        "CMA-ES next generation (tell, ask)",
        per * 1e6
    );

    // The whole loop, per iteration (simulated generation or real step).
    // `gaitlab learn`'s defaults for the rest: distinct picks, repeats
    // raced, the noise estimated and smoothed, X* among the measured gaits.
    let defaults = RunConfig::default()
        .interleave_config(&space)
        .expect("the defaults are valid");
    let schedules = [
        (4, 5, Search::Ga),
        (25, 10, Search::Ga),
        (4, 25, Search::Cmaes),
    ];
    let mut worst_us: f64 = 0.0;
    for (rounds, h, search) in schedules {
        // `grounded` fits a simulation's physics (its cost is simulation,
        // which a learn summary reports); these runs have functions.
        for model in ModelKind::ALL.into_iter().filter(|m| !m.grounds()) {
            let config = InterleaveConfig {
                ga: GaConfig::paper(space.step_unit()),
                search,
                h,
                rounds,
                real_count: 10,
                sigma: 0.6,
                model,
                seed: 3,
                real_first: false,
                grounding: Default::default(),
                ..defaults.clone()
            };
            let runs = if rounds > 10 { 3 } else { 30 };
            let start = Instant::now();
            for _ in 0..runs {
                let mut s = FnEvaluator::new("sim", space.clone(), sim);
                let mut r = FnEvaluator::new("real", space.clone(), real);
                let out = interleaved(
                    &config,
                    space.default_unit(),
                    &mut s,
                    &mut r,
                    &mut NoObserver,
                )
                .expect("valid config");
                black_box(out);
            }
            let iterations = (rounds * (h + 1) * runs) as f64;
            let per = start.elapsed().as_secs_f64() / iterations;
            println!(
                "{:<54} {:>10.2} us",
                format!(
                    "{}, {} model, {rounds} rounds x (h={h} + 1)",
                    search.name(),
                    model.name()
                ),
                per * 1e6
            );
            worst_us = worst_us.max(per * 1e6);
        }
    }

    // What the learner's cost is measured against: a generation of walking
    // trials in the learning simulation, on one core.
    let learning = RunConfig::default().simulation;
    let environment = Environment::named(&learning).expect("the default learning simulation");
    let simulator = Simulator::robovie_m().expect("the shipped robot loads");
    let gait = Gait::Walk(WalkParams::DEFAULT);
    // Each seed another robot of the class, as the learner draws them; a
    // trial that falls ends early, so the mean is what a generation costs.
    let seeds = 6;
    let start = Instant::now();
    for seed in 0..seeds {
        black_box(simulator.run(&gait, &environment, seed));
    }
    let trial_ms = start.elapsed().as_secs_f64() * 1e3 / seeds as f64;
    let population = defaults.ga.population;
    let generation_ms = population as f64 * trial_ms;
    println!(
        "a generation's simulation: {population} trials x {trial_ms:.1} ms (`{learning}`, default gait, mean of {seeds} seeds) = {generation_ms:.0} ms on one core"
    );
    println!(
        "the learner's worst cost above, {worst_us:.1} us per generation, is {:.3} % of it (target: under 1 %)",
        worst_us * 1e-3 / generation_ms * 100.0
    );
}
