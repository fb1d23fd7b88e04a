//! A trial advanced one control tick at a time by its caller.

use fuzzy_nostd::{Behaviour, JointTargets};
use onboard_protocol::FallDetector;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier3d::prelude::*;

use crate::pitch;
use crate::profile::Environment;
use crate::trace::TraceRow;
use crate::trial::{Scene, Settings, TrialResult, fitness, normal};

/// A running trial: the world, the clock, and what has happened so far.
///
/// Each [`Session::apply`] sends one control tick's joint targets to the
/// servos and advances the physics by one control period. The trial is over
/// after its duration, a fall, or a goal; [`Session::finish`] then measures
/// it as a tracker would.
pub struct Session {
    scene: Scene,
    rng: ChaCha8Rng,
    behaviour: Behaviour,
    accelerometer_noise: Normal<f32>,
    tracker_noise: Normal<f32>,
    control_dt: f32,
    physics_dt: f32,
    substeps: u32,
    seconds: f32,
    ticks: u32,
    tick: u32,
    physics_steps: u64,
    now: f32,
    start: Vector,
    standing_height: f32,
    previous_velocity: Vector,
    accelerometer: [f32; 2],
    fall_detector: FallDetector,
    tipped: bool,
    fell_at_s: Option<f32>,
    goal_at_s: Option<f32>,
}

impl Session {
    pub(crate) fn new(
        scene: Scene,
        rng: ChaCha8Rng,
        behaviour: Behaviour,
        environment: &Environment,
        settings: Settings,
    ) -> Self {
        let seconds = settings.trial_seconds(behaviour);
        let physics_dt = settings.physics_period_s();
        let substeps = settings.substeps();
        let start = scene.world.bodies[scene.robot.root].translation();
        Session {
            rng,
            behaviour,
            accelerometer_noise: normal(environment.sensor.accelerometer),
            tracker_noise: normal(environment.sensor.tracker_mm),
            control_dt: settings.control_period_s(),
            physics_dt,
            substeps,
            seconds,
            ticks: (seconds * settings.control_hz as f32).round() as u32,
            tick: 0,
            physics_steps: 0,
            now: 0.0,
            start,
            standing_height: start.z,
            previous_velocity: Vector::ZERO,
            accelerometer: [0.0, 0.0],
            fall_detector: FallDetector::new(settings.fall),
            tipped: false,
            fell_at_s: None,
            goal_at_s: None,
            scene,
        }
    }

    /// The behaviour being tried.
    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    /// The control period, in s.
    pub fn control_period(&self) -> f32 {
        self.control_dt
    }

    /// The number of the next control tick (1 for the first); the controller
    /// is stepped with `time_s = next_tick * control_period`.
    pub fn next_tick(&self) -> u32 {
        self.tick + 1
    }

    /// Simulated time, in s.
    pub fn time(&self) -> f32 {
        self.now
    }

    /// The torso accelerometer's last reading (x forward, y left), in m/s^2;
    /// `[0, 0]` before the first tick.
    pub fn accelerometer(&self) -> [f32; 2] {
        self.accelerometer
    }

    /// Whether the trial has ended (its duration, a fall, or a goal).
    pub fn is_over(&self) -> bool {
        self.tick >= self.ticks || self.fell_at_s.is_some() || self.goal_at_s.is_some()
    }

    /// Sends one tick's targets to the servos and advances the physics by a
    /// control period; returns what happened, as a trace row. After the
    /// trial is over the world does not move any more: the row holds the
    /// final pose with the targets given.
    pub fn apply(&mut self, targets: &JointTargets) -> TraceRow {
        if !self.is_over() {
            self.tick += 1;
            self.advance(targets);
        }
        let pose = self.scene.world.bodies[self.scene.robot.root].position();
        TraceRow {
            time_s: self.now,
            targets: *targets,
            pelvis_position: pose.translation.to_array(),
            pelvis_orientation: pose.rotation.to_array(),
            accelerometer: self.accelerometer,
            measured: self.scene.joint_angles(),
            ball: self
                .scene
                .ball
                .map(|ball| self.scene.world.bodies[ball].translation().to_array()),
        }
    }

    fn advance(&mut self, targets: &JointTargets) {
        let scene = &mut self.scene;
        for (joint, _, servo) in &mut scene.servos {
            servo.command(self.physics_steps, targets.get(*joint));
        }
        for _ in 0..self.substeps {
            self.physics_steps += 1;
            self.now = self.physics_steps as f32 * self.physics_dt;
            scene.drive_servos(self.physics_steps);
            scene.world.step();
        }

        let torso = &scene.world.bodies[scene.robot.torso];
        let velocity = torso.linvel();
        let specific_force =
            (velocity - self.previous_velocity) / self.control_dt + Vector::Z * 9.81;
        self.previous_velocity = velocity;
        let in_torso = torso.rotation().inverse() * specific_force;
        self.accelerometer = [
            in_torso.x + self.accelerometer_noise.sample(&mut self.rng),
            in_torso.y + self.accelerometer_noise.sample(&mut self.rng),
        ];

        // The robot's rule sees this reading at the start of its next tick
        // (before stepping its controller), so a fall it detects ends the
        // trial here, after this tick, as the pose rule does.
        self.tipped = self.fall_detector.update(self.accelerometer);
        let upright = (*torso.rotation() * Vector::Z).z;
        let root = scene.world.bodies[scene.robot.root].translation();
        if self.tipped || upright < 0.5 || root.z < 0.6 * self.standing_height {
            self.fell_at_s = Some(self.now);
            return;
        }
        if let Some(ball) = scene.ball {
            let p = scene.world.bodies[ball].translation();
            if pitch::is_goal(p.to_array(), scene.goal_line_x) {
                self.goal_at_s = Some(self.now);
            }
        }
    }

    /// Whether the robot's accelerometer rule ([`Settings::fall`](crate::Settings::fall))
    /// ended the trial (the pose rule may have fired on the same tick): a
    /// robot given [`Session::accelerometer`] next would stop its trial as
    /// fallen without stepping.
    pub fn tipped(&self) -> bool {
        self.tipped
    }

    /// Ends the trial: the tracker measures the end position (with the
    /// environment's tracker noise) and the fitness is computed.
    pub fn finish(mut self) -> TrialResult {
        let end = self.scene.world.bodies[self.scene.robot.root].translation();
        let noise = |rng: &mut ChaCha8Rng, d: &Normal<f32>| f64::from(d.sample(rng));
        let x_mm =
            f64::from(end.x - self.start.x) * 1000.0 + noise(&mut self.rng, &self.tracker_noise);
        let y_mm =
            f64::from(end.y - self.start.y) * 1000.0 + noise(&mut self.rng, &self.tracker_noise);
        TrialResult {
            behaviour: self.behaviour,
            fitness: fitness(
                self.behaviour,
                self.fell_at_s,
                self.goal_at_s,
                x_mm,
                y_mm,
                self.seconds,
            ),
            fell_at_s: self.fell_at_s,
            x_mm,
            y_mm,
            goal_at_s: self.goal_at_s,
            duration_s: self.now,
            state_digest: self.scene.digest(),
        }
    }
}

#[cfg(test)]
mod tests {
    use fuzzy_nostd::{Behaviour, Controller, WalkController, WalkParams};

    use crate::{Environment, Simulator};

    /// Forward kinematics from a trace row (measured angles and pelvis
    /// pose) puts every box where Rapier has the collider, on the nominal
    /// (merged) robot and on the full one, mid-stride: a replay shows the
    /// simulated robot, not an approximation of it.
    #[test]
    fn a_trace_row_places_every_link_where_the_simulation_has_it() {
        let simulator = Simulator::robovie_m().unwrap();
        let controller = WalkController::new(&WalkParams::DEFAULT).unwrap();
        for environment in [
            Environment::nominal(),
            Environment::named("worn-servos").unwrap(),
        ] {
            let mut session = simulator.start(Behaviour::Walk, &environment, 1);
            let mut state = controller.initial_state();
            let dt = session.control_period();
            let mut row = None;
            for _ in 0..120 {
                let time = session.next_tick() as f32 * dt;
                row = Some(session.apply(&controller.step(&mut state, time, dt)));
            }
            let row = row.unwrap();
            assert!(row.measured.iter().any(|a| a.abs() > 0.05), "{row:?}");
            let boxes = simulator.model().boxes_at(
                &row.measured,
                row.pelvis_position,
                row.pelvis_orientation,
            );
            let world = &session.scene.world;
            let mut colliders = 0;
            for (_, collider) in world.colliders.iter() {
                let Some(parent) = collider.parent() else {
                    continue;
                };
                if !world.bodies[parent].is_dynamic() {
                    continue;
                }
                colliders += 1;
                let centre = collider.position().translation.to_array();
                let nearest = boxes
                    .iter()
                    .map(|b| {
                        let c = b.corners;
                        (0..3)
                            .map(|k| (0.5 * (c[0][k] + c[7][k]) - centre[k]).powi(2))
                            .sum::<f32>()
                            .sqrt()
                    })
                    .fold(f32::INFINITY, f32::min);
                assert!(nearest < 1e-4, "{}: {nearest} m off", environment.name);
            }
            assert_eq!(colliders, boxes.len());
        }
    }
}
