//! The learner end to end on the real evaluators, with tiny budgets: a
//! simulated trial through [`SimEvaluator`] is exactly the simulator's own
//! trial, batches are deterministic and independent of their order, and the
//! interleaved loop runs with the simulation on both sides.

use fuzzy_nostd::Behaviour;
use gaitlab_host::correction::{ModelKind, Noise};
use gaitlab_host::evaluator::{Candidate, Evaluator, SimEvaluator};
use gaitlab_host::ga::GaConfig;
use gaitlab_host::interleave::{
    BestFrom, InterleaveConfig, NoObserver, Recentre, RepeatRule, interleaved,
};
use gaitlab_host::search::Search;
use gaitlab_host::seed::{Stream, trial_seed};
use gaitlab_host::space::SearchSpace;
use gaitlab_sim::{Environment, Gait, Settings, Simulator};

/// A short trial keeps the debug-build test quick.
fn simulator() -> Simulator {
    let settings = Settings {
        walk_seconds: 0.5,
        ..Settings::default()
    };
    Simulator::robovie_m()
        .expect("the shipped robot loads")
        .with_settings(settings)
        .expect("short trials are valid settings")
}

#[test]
fn sim_evaluator_is_the_simulators_trial_and_order_free() {
    let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
    let mut evaluator = SimEvaluator::new(simulator(), Environment::nominal(), Behaviour::Walk);
    assert_eq!(evaluator.label(), "sim:nominal");
    let defaults = space.default_unit();
    let mut other = defaults.clone();
    other[0] = (other[0] + 0.2).min(1.0);
    let (s0, s1) = (
        trial_seed(5, Stream::Simulated, 0, 0),
        trial_seed(5, Stream::Simulated, 0, 1),
    );
    let forward = evaluator
        .evaluate(&[Candidate::new(&defaults, s0), Candidate::new(&other, s1)])
        .unwrap();
    let backward = evaluator
        .evaluate(&[Candidate::new(&other, s1), Candidate::new(&defaults, s0)])
        .unwrap();
    assert_eq!(forward[0], backward[1]);
    assert_eq!(forward[1], backward[0]);

    let direct = simulator().run(
        &Gait::default_for(Behaviour::Walk),
        &Environment::nominal(),
        s0,
    );
    assert_eq!(forward[0].fitness, direct.fitness);
    assert_eq!(forward[0].record.state_digest, Some(direct.state_digest));
}

#[test]
fn interleaving_runs_on_the_simulation() {
    let space = SearchSpace::from_schema(&Behaviour::Walk.schema());
    let mut ga = GaConfig::paper(space.step_unit());
    ga.population = 2;
    let config = InterleaveConfig {
        ga,
        search: Search::Ga,
        h: 1,
        rounds: 1,
        real_count: 1,
        sigma: 0.6,
        model: ModelKind::default(),
        seed: 1,
        real_first: false,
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
    let mut sim = SimEvaluator::new(simulator(), Environment::nominal(), Behaviour::Walk);
    let mut real = SimEvaluator::new(simulator(), Environment::nominal(), Behaviour::Walk);
    let out = interleaved(
        &config,
        space.default_unit(),
        &mut sim,
        &mut real,
        &mut NoObserver,
    )
    .unwrap();
    assert_eq!((out.sim_trials, out.real_trials), (4, 1));
    // Real and simulated world are the same here (nominal, no noise): after
    // the real evaluation the correction is zero where it was measured.
    let measured = &out.history.last().unwrap().real[0];
    assert!((measured.real - measured.corrected).abs() < 1e-9);
    assert!(out.correction.correction(&measured.x, measured.real).abs() < 1e-6);
}
