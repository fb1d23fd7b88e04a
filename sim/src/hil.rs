//! Hardware in the loop: a trial whose body is this simulation and whose
//! controller runs on the robot (its firmware, in QEMU or on a board, or
//! an emulated robot) at the other end of the serial protocol, in
//! lockstep. Each control tick the host sends the accelerometer reading
//! ([`onboard_protocol::Sensors`]) and applies the joint targets that come
//! back, so when the robot computes what the host does the trial ends in
//! the in-process trial's final state, bit for bit.
//!
//! Behind the `hil` feature (it brings the protocol's host client).

use std::io::{Read, Write};
use std::ops::ControlFlow;

use fuzzy_nostd::Behaviour;
use onboard_protocol::TrialEnd;
use onboard_protocol::host::{Client, HilStep};

use crate::{Environment, SimError, Simulator, TraceRow, TrialResult};

/// The slot a lockstep trial uses: the last one, so that the gaits a user
/// keeps in the first slots are left alone.
pub fn slot(slots: u8) -> u8 {
    slots.saturating_sub(1)
}

/// Runs one lockstep trial of `behaviour` with `values` on the robot behind
/// `client`, the body simulated in `environment` with `seed`. `on_tick` sees
/// every tick's reply and the trace row it produced, and may stop the trial
/// with a message (a golden check comparing each tick). The robot's clock
/// must be the simulation's; the parameters go to [`slot`]`(slots)`.
///
/// The trial ends when the simulation's does. The simulation applies the
/// robot's own fall rule ([`crate::Settings::fall`]) to the readings it
/// sends: when that rule ends the trial, the robot is sent the reading once
/// more and must stop as fallen without stepping, on the same tick. A robot
/// that stops otherwise (another fall rule, another trial length) is an
/// error: the two sides no longer compute the same trial.
pub fn lockstep_trial<T: Read + Write>(
    client: &mut Client<T>,
    simulator: &Simulator,
    environment: &Environment,
    behaviour: Behaviour,
    values: &[f32],
    seed: u64,
    mut on_tick: impl FnMut(&HilStep, &TraceRow) -> ControlFlow<String>,
) -> Result<TrialResult, SimError> {
    let robot = |action: String| move |source| SimError::Robot { action, source };
    let info = client
        .info()
        .map_err(robot("asking the robot who it is".into()))?;
    let settings = simulator.settings();
    let period_us = settings.control_period_us();
    if info.period_us != period_us {
        return Err(SimError::Lockstep {
            message: format!(
                "the robot ticks every {} us, the simulation every {period_us} us \
                 (control_hz {}): a lockstep trial would step the controller on another clock",
                info.period_us, settings.control_hz
            ),
        });
    }
    let slot = slot(info.slots);
    client
        .upload(slot, behaviour, values)
        .map_err(robot(format!("uploading the parameters to slot {slot}")))?;
    let seconds = settings.trial_seconds(behaviour);
    let mut session = simulator.start(behaviour, environment, seed);
    client
        .hil_begin(slot, seconds)
        .map_err(robot("starting the lockstep trial".into()))?;
    let mut running = true;
    while !session.is_over() {
        let tick = session.next_tick();
        let step = client
            .hil_step(sensors(&session))
            .map_err(robot(format!("lockstep tick {tick}")))?;
        if !step.running && step.tick + 1 == tick {
            // The robot ended the trial before stepping this tick.
            let report = client.report().map_err(robot(format!(
                "asking why the trial ended before tick {tick}"
            )))?;
            return Err(SimError::Lockstep {
                message: format!(
                    "the robot ended the trial after tick {} ({:?}); the simulation, \
                     applying the robot's fall rule to the same readings, had not (does \
                     the robot use another fall rule than {:?}?)",
                    step.tick,
                    report.map(|r| r.end),
                    settings.fall
                ),
            });
        }
        if step.tick != tick {
            return Err(SimError::Lockstep {
                message: format!(
                    "the robot answered tick {} for the simulation's tick {tick}",
                    step.tick
                ),
            });
        }
        let row = session.apply(&step.targets);
        if let ControlFlow::Break(message) = on_tick(&step, &row) {
            return Err(SimError::Lockstep { message });
        }
        if !step.running && !session.is_over() {
            return Err(SimError::Lockstep {
                message: format!(
                    "the robot's trial was over after tick {tick}; the simulation's was \
                     not (another trial length?)"
                ),
            });
        }
        running = step.running;
    }
    if session.tipped() && running {
        confirm_fall(client, &session)?;
    }
    let running = client
        .heartbeat()
        .map_err(robot("checking the trial ended".into()))?;
    if running.is_some() {
        client.stop().map_err(robot("stopping the trial".into()))?;
    }
    Ok(session.finish())
}

/// The accelerometer reading the robot is sent for the session's next tick.
fn sensors(session: &crate::Session) -> onboard_protocol::Sensors {
    onboard_protocol::Sensors {
        accel: session.accelerometer(),
    }
}

/// After the robot's fall rule ended the simulated trial: the robot, sent
/// the same last reading, must stop as fallen before stepping the next tick.
fn confirm_fall<T: Read + Write>(
    client: &mut Client<T>,
    session: &crate::Session,
) -> Result<(), SimError> {
    let robot = |action: &str| {
        let action = action.to_owned();
        move |source| SimError::Robot { action, source }
    };
    let ticks = session.next_tick() - 1;
    let step = client.hil_step(sensors(session)).map_err(robot(
        "sending the reading the simulation saw the robot fall on",
    ))?;
    let report = client
        .report()
        .map_err(robot("asking why the trial ended"))?;
    let end = report.map(|r| (r.end, r.ticks));
    if step.running || end != Some((TrialEnd::Fell, ticks)) {
        return Err(SimError::Lockstep {
            message: format!(
                "the simulation saw the robot's fall rule end the trial after tick {ticks}; \
                 given the same reading the robot answered tick {} (running: {}) and \
                 reports {end:?}",
                step.tick, step.running
            ),
        });
    }
    Ok(())
}
