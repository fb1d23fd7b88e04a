//! Golden check 2 (part of `cargo xtask golden`, over check 3's link): the
//! firmware's controller in the loop of the Rapier world (lockstep over the
//! UART: the host sends each tick's accelerometer reading and applies the
//! targets that come back) gives exactly the in-process trial.
//!
//! - The default walking trial on `nominal`: every tick's targets equal the
//!   host's controller outputs bit for bit, and the final-state digest is
//!   the in-process trial's.
//! - The first [`RANDOM_SETS`] parameter sets per behaviour of check 1
//!   ([`golden::params`]: SplitMix64 units through `Schema::from_unit`,
//!   inside the bounds), the odd ones on `nominal` and the even ones on
//!   `worn-servos` (accelerometer and tracker noise): final-state digest,
//!   fitness and fall time equal the in-process trial's. Most of them fall,
//!   most by the simulation's pose rule (a toppling robot's accelerometer
//!   reads less than g · sin θ); the robot's accelerometer rule ends walk
//!   set 3 and kick set 9 first (measured 2026-12-18; odd on `nominal` so
//!   that kick set 9, which only falls by that rule there, is among them).
//!   The check counts both kinds, so that it is seen to test the fall rule.

use std::ops::ControlFlow;
use std::os::unix::net::UnixStream;

use anyhow::{Context, Result, bail};
use fuzzy_nostd::{Behaviour, WalkParams};
use gaitlab_sim::{Environment, FallRule, Gait, Settings, Simulator, TrialResult};
use onboard_protocol::host::Client;

use super::golden;
use super::link::{first_joint_difference, host_targets};

/// Random parameter sets per behaviour (the first indices of check 1's).
pub const RANDOM_SETS: u32 = 12;

/// What check 2 compared.
pub struct HilFigures {
    /// Lockstep ticks of the default walking trial.
    pub default_ticks: u32,
    /// Its final-state digest.
    pub default_digest: u64,
    /// Random sets tried in lockstep (the controllers accepted them).
    pub trials: usize,
    /// Of these, the trials that fell.
    pub falls: usize,
    /// Of the falls, those the accelerometer rule ended before the pose rule.
    pub accel_falls: usize,
    /// Lockstep ticks of the random sets' trials.
    pub ticks: u32,
}

/// Golden check 2 over `client` (see the module documentation).
pub fn check(client: &mut Client<UnixStream>) -> Result<HilFigures> {
    let simulator = Simulator::robovie_m().context("loading the simulated robot")?;
    let (default_ticks, default_digest) = default_walk(client, &simulator)?;
    let pose_only = simulator.clone().with_settings(Settings {
        fall: FallRule {
            accel: f32::INFINITY,
            ticks: u16::MAX,
        },
        ..simulator.settings()
    })?;
    let worlds = [Environment::nominal(), Environment::named("worn-servos")?];
    let mut figures = HilFigures {
        default_ticks,
        default_digest,
        trials: 0,
        falls: 0,
        accel_falls: 0,
        ticks: 0,
    };
    for behaviour in Behaviour::ALL {
        for index in 0..RANDOM_SETS {
            let mut values = [0.0f32; golden::MAX_PARAMS];
            let n = golden::params(behaviour, index, &mut values);
            let values = &values[..n];
            // A set a controller refuses runs nowhere (check 1 counts them).
            let Ok(gait) = Gait::from_values(behaviour, values) else {
                continue;
            };
            // (Zero ticks: only whether the host's controller accepts it.)
            if host_targets(behaviour, values, 0.0, 0).is_err() {
                continue;
            }
            let environment = &worlds[(index as usize + 1) % worlds.len()];
            let seed = u64::from(index);
            let expected = simulator.run(&gait, environment, seed);
            let mut ticks = 0;
            let got = gaitlab_sim::hil::lockstep_trial(
                client,
                &simulator,
                environment,
                behaviour,
                values,
                seed,
                |_, _| {
                    ticks += 1;
                    ControlFlow::Continue(())
                },
            )
            .with_context(|| trial_name(behaviour, index, environment))?;
            if !same_outcome(&got, &expected) {
                bail!(
                    "{}: with the firmware in the loop {}; in process {}",
                    trial_name(behaviour, index, environment),
                    outcome(&got),
                    outcome(&expected)
                );
            }
            figures.trials += 1;
            figures.ticks += ticks;
            if let Some(fell) = expected.fell_at_s {
                figures.falls += 1;
                let pose = pose_only.run(&gait, environment, seed).fell_at_s;
                if pose.is_none_or(|pose| fell < pose) {
                    figures.accel_falls += 1;
                }
            }
        }
    }
    Ok(figures)
}

/// The default walking trial on `nominal`, its targets compared tick by
/// tick with the host's; its lockstep ticks and final-state digest.
fn default_walk(client: &mut Client<UnixStream>, simulator: &Simulator) -> Result<(u32, u64)> {
    let environment = Environment::nominal();
    let settings = simulator.settings();
    let values = WalkParams::DEFAULT.to_array();
    let seed = 0;
    let gait = Gait::from_values(Behaviour::Walk, &values)?;
    let expected = simulator.run(&gait, &environment, seed);

    let dt = settings.control_period_s();
    let planned = (settings.walk_seconds * settings.control_hz as f32).round() as u32;
    let host = host_targets(Behaviour::Walk, &values, dt, planned)?;
    let mut ticks = 0;
    let result = gaitlab_sim::hil::lockstep_trial(
        client,
        simulator,
        &environment,
        Behaviour::Walk,
        &values,
        seed,
        |step, _| {
            ticks += 1;
            let got = step.targets.as_array().map(golden::canonical_bits);
            match host.get(step.tick as usize - 1) {
                Some(expected) => match first_joint_difference(step.tick, &got, expected) {
                    Some(difference) => ControlFlow::Break(format!(
                        "the firmware's targets differ from the host's; {difference}"
                    )),
                    None => ControlFlow::Continue(()),
                },
                None => ControlFlow::Break(format!(
                    "tick {} is past the {planned} the host planned",
                    step.tick
                )),
            }
        },
    )
    .context("HIL trial of the default walk")?;
    if !same_outcome(&result, &expected) {
        bail!(
            "HIL trial of the default walk: {} after {ticks} ticks; in process {}",
            outcome(&result),
            outcome(&expected)
        );
    }
    Ok((ticks, result.state_digest))
}

/// Whether two trials ended alike: final-state digest, fitness and fall time,
/// to the bit.
fn same_outcome(a: &TrialResult, b: &TrialResult) -> bool {
    a.state_digest == b.state_digest
        && a.fitness.to_bits() == b.fitness.to_bits()
        && a.fell_at_s.map(f32::to_bits) == b.fell_at_s.map(f32::to_bits)
}

/// A trial's digest, fitness and fall, for a message.
fn outcome(result: &TrialResult) -> String {
    format!(
        "digest {:#018x}, fitness {:.3}, fell at {:?} s",
        result.state_digest, result.fitness, result.fell_at_s
    )
}

/// Which random set on which world, for a message.
fn trial_name(behaviour: Behaviour, index: u32, environment: &Environment) -> String {
    format!(
        "HIL trial of random {} set {index} on {} (seed {index})",
        behaviour.name(),
        environment.name
    )
}
