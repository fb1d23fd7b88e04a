//! The emulated robot's body (HOST side): the Rapier simulation behind the
//! robot-side protocol handler, for `gaitlab robot emulate`.
//!
//! The handler runs the controller from its motion table exactly as the
//! firmware does; [`SimulatedBody`] is what it drives. Each trial on the
//! robot's clock starts a [`Session`] on the chosen environment (nominal or
//! a reality profile); every control tick's joint targets go to that
//! session, the handler reads the session's accelerometer, and at the end
//! the session measures the end position as a tracker would.
//!
//! A session stops moving once it is over (its duration, a fall, a goal),
//! while the handler's trial may go on (a longer `--seconds`, or the few
//! ticks the handler's own fall detection needs). When the session ended by
//! the robot's own fall rule (which it applies to the readings the handler
//! gets), the accelerometer keeps its last reading: the handler, given it,
//! ends its trial as fallen on the same tick. Otherwise the body is from
//! then on a robot lying or standing still: its accelerometer reads gravity
//! alone, in the pose where it stopped, so that a robot the simulation saw
//! fall is also seen to fall by the handler, as on the real robot.

use fuzzy_nostd::{Behaviour, JointTargets};
use gaitlab_sim::{Environment, Session, Simulator, TrialResult, fitness};
use onboard_protocol::Body;

/// The simulated body of an emulated robot: a simulator, the environment
/// it stands in, and the running trial's session.
pub struct SimulatedBody {
    simulator: Simulator,
    environment: Environment,
    seed: u64,
    trials: u64,
    session: Option<Session>,
    /// The pelvis orientation after the last tick (x, y, z, w).
    orientation: [f32; 4],
    finished: Vec<Finished>,
}

/// One trial the body has run, as the simulation measured it.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    /// The trial's seed (the body's seed plus the number of trials before it).
    pub seed: u64,
    /// Control ticks whose targets reached the simulated servos.
    pub ticks: u32,
    /// What the simulation measured.
    pub result: TrialResult,
}

impl SimulatedBody {
    /// A body in `environment`; its first trial uses `seed`, the next
    /// `seed + 1`, and so on (a reality profile draws its trial noise from
    /// the seed, so repeated trials differ as on a real robot).
    pub fn new(simulator: Simulator, environment: Environment, seed: u64) -> Self {
        SimulatedBody {
            simulator,
            environment,
            seed,
            trials: 0,
            session: None,
            orientation: UPRIGHT,
            finished: Vec::new(),
        }
    }

    /// The environment the body stands in.
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    /// The control period of the simulated trials, in µs (rounded to whole
    /// microseconds, as a handler's period is).
    pub fn period_us(&self) -> u32 {
        self.simulator.settings().control_period_us()
    }

    /// The running simulated trial's behaviour and seed, if one runs.
    pub fn trial(&self) -> Option<(Behaviour, u64)> {
        let session = self.session.as_ref()?;
        Some((session.behaviour(), self.seed.wrapping_add(self.trials - 1)))
    }

    /// Takes the trials finished since the last call.
    pub fn take_finished(&mut self) -> Vec<Finished> {
        std::mem::take(&mut self.finished)
    }

    /// Applies one tick's joint targets (`None`: the handler holds the
    /// pose) to the running trial, if any.
    pub fn apply(&mut self, targets: Option<JointTargets>) {
        if let (Some(session), Some(targets)) = (&mut self.session, targets) {
            self.orientation = session.apply(&targets).pelvis_orientation;
        }
    }

    /// Ends the running trial (if any) and measures it.
    fn finish(&mut self) -> Option<&Finished> {
        let session = self.session.take()?;
        let ticks = session.next_tick() - 1;
        let result = session.finish();
        self.finished.push(Finished {
            seed: self.seed.wrapping_add(self.trials - 1),
            ticks,
            result,
        });
        self.finished.last()
    }
}

impl Body for SimulatedBody {
    fn accelerometer(&mut self) -> [f32; 2] {
        match &self.session {
            Some(session) if !session.is_over() || session.tipped() => session.accelerometer(),
            Some(_) => at_rest(self.orientation),
            None => [0.0, 0.0],
        }
    }

    fn trial_started(&mut self, behaviour: Behaviour) {
        // A trial the handler ended without asking for the position (there
        // is none today) would still be measured here.
        self.finish();
        let seed = self.seed.wrapping_add(self.trials);
        self.trials += 1;
        self.orientation = UPRIGHT;
        self.session = Some(self.simulator.start(behaviour, &self.environment, seed));
    }

    fn end_position(&mut self) -> Option<[f32; 2]> {
        let finished = self.finish()?;
        Some([
            (finished.result.x_mm / 1000.0) as f32,
            (finished.result.y_mm / 1000.0) as f32,
        ])
    }
}

/// The identity rotation (x, y, z, w).
const UPRIGHT: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

/// What a body-fixed 2-axis accelerometer (x forward, y left) reads at rest
/// in the orientation `q` (a unit quaternion x, y, z, w): gravity's
/// reaction, the world's +z at 9.81 m/s² seen in the body frame.
fn at_rest(q: [f32; 4]) -> [f32; 2] {
    let [x, y, z, w] = q;
    // The last row of q's rotation matrix: world z in body coordinates.
    [9.81 * 2.0 * (x * z - y * w), 9.81 * 2.0 * (y * z + x * w)]
}

/// The fitness of a trial measured on the robot: for walking the paper's
/// `x_e - |y_e|` in mm (0 after a fall), from the tracker's end position;
/// `None` without a position, and for kicking (whose fitness needs the
/// time of the goal, which the robot does not report).
pub fn robot_fitness(
    behaviour: Behaviour,
    fell: bool,
    end_position: Option<[f32; 2]>,
) -> Option<f64> {
    let [x, y] = end_position?;
    match behaviour {
        Behaviour::Walk => Some(fitness(
            behaviour,
            fell.then_some(0.0),
            None,
            f64::from(x) * 1000.0,
            f64::from(y) * 1000.0,
            0.0,
        )),
        Behaviour::Kick => None,
    }
}

/// The firmware's golden generator (seeded random parameter sets), from
/// its one source, for the tests below.
#[cfg(test)]
#[path = "../../../firmware/src/golden.rs"]
#[allow(dead_code)]
mod golden;

#[cfg(test)]
mod tests {
    use fuzzy_nostd::{Controller, WalkController, WalkParams};

    use super::*;

    /// Driven tick by tick as the handler drives it, the body runs the
    /// trial that `Simulator::run` runs with the same controller and dt,
    /// and reports its measured end position.
    #[test]
    fn the_body_runs_the_simulated_trial() {
        let simulator = Simulator::robovie_m().unwrap();
        let environment = Environment::nominal();
        let expected = simulator.run(
            &gaitlab_sim::Gait::Walk(WalkParams::DEFAULT),
            &environment,
            3,
        );
        let dt = simulator
            .start(Behaviour::Walk, &environment, 0)
            .control_period();
        let ticks = (simulator.settings().walk_seconds / dt).round() as u32;

        let mut body = SimulatedBody::new(simulator, environment, 3);
        assert_eq!(body.period_us(), 12_500);
        assert_eq!(body.end_position(), None, "no trial, no position");
        body.trial_started(Behaviour::Walk);
        assert_eq!(body.trial(), Some((Behaviour::Walk, 3)));
        let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
        let mut state = controller.initial_state();
        for tick in 1..=ticks + 5 {
            let _ = body.accelerometer();
            body.apply(Some(controller.step(&mut state, tick as f32 * dt, dt)));
        }
        let position = body.end_position().unwrap();
        assert_eq!(body.trial(), None);
        let finished = body.take_finished();
        assert_eq!(finished.len(), 1);
        assert_eq!((finished[0].seed, finished[0].ticks), (3, ticks));
        assert_eq!(finished[0].result, expected);
        assert_eq!(
            position,
            [
                (expected.x_mm / 1000.0) as f32,
                (expected.y_mm / 1000.0) as f32
            ]
        );
    }

    /// Check 1's random kick set `index` (`cargo xtask golden`): the
    /// firmware's own generator, so this test follows it if it changes.
    fn golden_kick(index: u32) -> Vec<f32> {
        let mut out = [0.0; super::golden::MAX_PARAMS];
        let n = super::golden::params(Behaviour::Kick, index, &mut out);
        out[..n].to_vec()
    }

    /// Trials on the robot's own clock that the accelerometer rule ends
    /// (check 1's random kick sets 9 and 15 on nominal, 17 and 19 ticks):
    /// the handler, reading the body, reports the fall on the tick the
    /// simulation's own trial ended, and the body measured the in-process
    /// trial.
    #[test]
    fn the_handler_sees_the_fall_the_session_ended_on() {
        use onboard_protocol::{
            HandlerConfig, MAX_FRAME, Request, SlotEntry, TrialEnd, frame, params_hash,
        };
        let kick_9 = golden_kick(9);
        let kick_15 = golden_kick(15);
        for (values, seed, ticks) in [(kick_9, 9, 17), (kick_15, 15, 19)] {
            let simulator = Simulator::robovie_m().unwrap();
            let environment = Environment::nominal();
            let gait = gaitlab_sim::Gait::from_values(Behaviour::Kick, &values).unwrap();
            let expected = simulator.run(&gait, &environment, seed);
            assert_eq!(expected.fell_at_s, Some(ticks as f32 / 80.0));

            let mut body = SimulatedBody::new(simulator, environment, seed);
            let config = HandlerConfig {
                period_us: body.period_us(),
                ..HandlerConfig::DEFAULT
            };
            let mut handler: onboard_protocol::Handler = onboard_protocol::Handler::new(config);
            let hash = params_hash(Behaviour::Kick, &values);
            let entry = SlotEntry::new(Behaviour::Kick, &values, hash).unwrap();
            handler.restore(0, entry).unwrap();
            let run = Request::Run {
                slot: 0,
                duration_ms: 10_000,
                telemetry_every: 0,
                lockstep: false,
            };
            let mut out = [0u8; MAX_FRAME];
            let len = frame::encode(1, &run, &mut out).unwrap();
            handler.receive(&out[..len], 0, &mut body, |_| {});
            for _ in 0..100 {
                if handler.trial().is_none() {
                    break;
                }
                let tick = handler.tick(0, &mut body, &mut out);
                body.apply(tick.targets);
            }
            let report = handler.last_report().copied().expect("the trial ended");
            assert_eq!((report.end, report.ticks), (TrialEnd::Fell, ticks));
            let finished = body.take_finished();
            assert_eq!(finished.len(), 1);
            assert_eq!(finished[0].ticks, ticks);
            assert_eq!(finished[0].result, expected);
        }
    }

    #[test]
    fn at_rest_the_accelerometer_reads_gravity() {
        assert_eq!(at_rest(UPRIGHT), [0.0, 0.0]);
        let half = std::f32::consts::FRAC_1_SQRT_2;
        // Pitched forward by 90 degrees (about +y): lying on its face, the
        // reaction to gravity points backwards along the body's x axis.
        let [ax, ay] = at_rest([0.0, half, 0.0, half]);
        assert!((ax + 9.81).abs() < 1e-4 && ay.abs() < 1e-4, "{ax} {ay}");
        // Rolled by 90 degrees (about +x): lying on its right side.
        let [ax, ay] = at_rest([half, 0.0, 0.0, half]);
        assert!(ax.abs() < 1e-4 && (ay - 9.81).abs() < 1e-4, "{ax} {ay}");
    }

    #[test]
    fn walking_fitness_from_the_tracker() {
        let at = Some([0.25, -0.05]);
        let f = robot_fitness(Behaviour::Walk, false, at).unwrap();
        assert!((f - 200.0).abs() < 1e-3, "{f}");
        assert_eq!(robot_fitness(Behaviour::Walk, true, at), Some(0.0));
        assert_eq!(robot_fitness(Behaviour::Walk, false, None), None);
        assert_eq!(robot_fitness(Behaviour::Kick, false, at), None);
    }
}
