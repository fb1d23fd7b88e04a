//! Walking and kicking trials: the fuzzy-nostd controller (the same crate the
//! firmware links) ticking at a fixed control rate over a Rapier world
//! stepping at a fixed higher rate.
//!
//! Timing: control tick `n = 1, 2, ...` starts at simulated time
//! `(n - 1) / control_hz`; the controller is stepped with `time_s = n /
//! control_hz` (the end of the period its targets are for) and `dt_s = 1 /
//! control_hz`, exactly as the golden tests and the firmware do, and the
//! targets are sent to the servos at the start of the period.
//!
//! Fitness (paper, section IV):
//! - walking, 20 s from standing: `x_e - |y_e|` in mm, where `(x_e, y_e)` is
//!   where the pelvis ends relative to where it was placed, `x` forward;
//! - kicking, at most 10 s: the ball starts just ahead of the right foot and
//!   a goal stands 0.3 m further on; the fitness is the time left when the
//!   ball has crossed the goal line between the posts, in ms (faster is
//!   better), and 0 if it never does;
//! - a fall ends the trial with fitness 0: the torso tilted more than 60
//!   degrees or the pelvis below 60 % of its standing height (the
//!   simulation's pose rule), or the robot's own accelerometer rule
//!   ([`Settings::fall`], the firmware's [`FallRule`]) on the reading the
//!   robot would get, whichever comes first; both are checked after each
//!   control tick, and the trial ends at the end of that tick.

use fuzzy_nostd::{
    Behaviour, Controller, Joint, JointSet, KickController, KickParams, WalkController, WalkParams,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rapier3d::prelude::*;

use onboard_protocol::FallRule;

use crate::SimError;
use crate::pitch;
use crate::profile::{Environment, ModelDetail, ServoProfile};
use crate::robot::{BuildOptions, BuiltRobot, RobotModel};
use crate::servo::Servo;
use crate::session::Session;
use crate::trace::Trace;

/// The fixed rates and solver settings of every trial. A fitness is only
/// comparable with another computed under the same settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Physics steps per second.
    pub physics_hz: u32,
    /// Controller steps per second (must divide `physics_hz`).
    pub control_hz: u32,
    /// Rapier's solver iterations per physics step.
    pub solver_iterations: usize,
    /// Length of a walking trial, in s.
    pub walk_seconds: f32,
    /// Longest kicking trial, in s.
    pub kick_seconds: f32,
    /// Whether the robot's velocity-dependent forces (Coriolis, centrifugal,
    /// gyroscopic) are integrated semi-implicitly, as Rapier does by
    /// default, or explicitly, which halves the cost of assembling the
    /// multibody's mass matrix every step (vendor/README.md, patch 4).
    pub semi_implicit_velocity_forces: bool,
    /// The robot's accelerometer fall rule, as its firmware applies it
    /// (the firmware and the emulated robot use [`FallRule::DEFAULT`]): a
    /// lockstep trial ends as the in-process one only if the two are equal.
    pub fall: FallRule,
}

impl Default for Settings {
    /// Physics at 160 Hz with one solver iteration, control at 80 Hz (hobby
    /// servos take a new target every 13 to 20 ms). Both periods are whole
    /// microseconds (6250 and 12500 us), as a robot's timer counts them, so
    /// the emulated robot and the firmware tick on exactly the simulation's
    /// clock. Measured on the default gaits, 200/100 Hz changed no outcome
    /// (fall, goal) but cost a third more; 100 Hz physics changed the
    /// distance walked by a factor of two. The velocity-dependent forces are
    /// integrated explicitly: the servos turn a joint at most 6 rad/s
    /// (robots/robovie-m.servos.toml), so in a 6.25 ms step a link turns at
    /// most 0.04 rad and its Coriolis and centrifugal forces barely change
    /// within the step, where an implicit treatment would matter for fast
    /// spinning bodies. It is 1.4x cheaper per trial than Rapier's
    /// semi-implicit default, and the then-default gaits' distances and goals
    /// moved within their trial-to-trial spread (numbers in commit 78b0d39).
    fn default() -> Self {
        Settings {
            physics_hz: 160,
            control_hz: 80,
            solver_iterations: 1,
            walk_seconds: 20.0,
            kick_seconds: 10.0,
            semi_implicit_velocity_forces: false,
            fall: FallRule::DEFAULT,
        }
    }
}

impl Settings {
    /// The control period in whole microseconds (rounded), as a robot's
    /// timer and the protocol's handshake count it.
    pub fn control_period_us(&self) -> u32 {
        let hz = self.control_hz.max(1);
        (1_000_000 + hz / 2) / hz
    }

    /// How long a trial of `behaviour` lasts, in s.
    pub fn trial_seconds(&self, behaviour: Behaviour) -> f32 {
        match behaviour {
            Behaviour::Walk => self.walk_seconds,
            Behaviour::Kick => self.kick_seconds,
        }
    }

    /// The physics step, in s.
    pub fn physics_period_s(&self) -> f32 {
        1.0 / self.physics_hz.max(1) as f32
    }

    /// The control period the simulated controller is stepped with, in s:
    /// [`Settings::substeps`] physics steps.
    pub fn control_period_s(&self) -> f32 {
        self.substeps() as f32 * self.physics_period_s()
    }

    /// Physics steps per control tick.
    pub fn substeps(&self) -> u32 {
        (self.physics_hz / self.control_hz.max(1)).max(1)
    }

    /// Checks that the rates are positive and the control rate divides the
    /// physics rate, and that the trial lengths are positive.
    pub fn check(&self) -> Result<(), SimError> {
        let problem = if self.physics_hz == 0 || self.control_hz == 0 {
            Some("physics_hz and control_hz must be positive".to_owned())
        } else if !self.physics_hz.is_multiple_of(self.control_hz) {
            Some(format!(
                "control_hz ({}) must divide physics_hz ({})",
                self.control_hz, self.physics_hz
            ))
        } else if self.solver_iterations == 0 {
            Some("solver_iterations must be at least 1".to_owned())
        } else if !(self.walk_seconds > 0.0 && self.kick_seconds > 0.0) {
            Some("walk_seconds and kick_seconds must be positive".to_owned())
        } else {
            None
        };
        problem.map_or(Ok(()), |message| Err(SimError::Settings { message }))
    }
}

/// A parameter set for one behaviour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gait {
    /// A walking controller's parameters.
    Walk(WalkParams),
    /// A kicking controller's parameters.
    Kick(KickParams),
}

impl Gait {
    /// A gait from values in schema order (validated).
    pub fn from_values(behaviour: Behaviour, values: &[f32]) -> Result<Self, SimError> {
        Ok(match behaviour {
            Behaviour::Walk => Gait::Walk(WalkParams::from_slice(values)?),
            Behaviour::Kick => Gait::Kick(KickParams::from_slice(values)?),
        })
    }

    /// The default parameters of `behaviour`.
    pub fn default_for(behaviour: Behaviour) -> Self {
        match behaviour {
            Behaviour::Walk => Gait::Walk(WalkParams::DEFAULT),
            Behaviour::Kick => Gait::Kick(KickParams::DEFAULT),
        }
    }

    /// The parameter values in schema order.
    pub fn values(&self) -> Vec<f32> {
        match self {
            Gait::Walk(params) => params.to_array().to_vec(),
            Gait::Kick(params) => params.to_array().to_vec(),
        }
    }

    /// The behaviour.
    pub fn behaviour(&self) -> Behaviour {
        match self {
            Gait::Walk(_) => Behaviour::Walk,
            Gait::Kick(_) => Behaviour::Kick,
        }
    }
}

/// What a trial measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialResult {
    /// The behaviour tried.
    pub behaviour: Behaviour,
    /// The fitness (mm for walking, ms for kicking), 0 after a fall.
    pub fitness: f64,
    /// When the robot fell, if it did, in s.
    pub fell_at_s: Option<f32>,
    /// Forward distance of the pelvis from where it was placed, in mm (as the
    /// tracker measured it).
    pub x_mm: f64,
    /// Sideways distance of the pelvis (left positive), in mm.
    pub y_mm: f64,
    /// When the ball crossed the goal line (kicking only), in s.
    pub goal_at_s: Option<f32>,
    /// Simulated time, in s.
    pub duration_s: f32,
    /// A 64-bit digest of the final state of every body (poses and
    /// velocities): equal digests mean bit-identical trials.
    pub state_digest: u64,
}

impl TrialResult {
    /// Whether the robot fell.
    pub fn fell(&self) -> bool {
        self.fell_at_s.is_some()
    }
}

/// The simulated robot: its description, its servos and the trial settings.
#[derive(Debug, Clone)]
pub struct Simulator {
    model: RobotModel,
    servos: ServoProfile,
    settings: Settings,
}

impl Simulator {
    /// The Robovie-M as shipped in `robots/`, with default settings.
    pub fn robovie_m() -> Result<Self, SimError> {
        let model = RobotModel::from_urdf_str(
            include_str!("../../robots/robovie-m.urdf"),
            std::path::Path::new("robots/robovie-m.urdf"),
        )?;
        let servos = ServoProfile::from_toml_str(
            include_str!("../../robots/robovie-m.servos.toml"),
            std::path::Path::new("robots/robovie-m.servos.toml"),
        )?;
        Simulator::new(model, servos, Settings::default())
    }

    /// A simulator for any robot description and servo profile.
    pub fn new(
        model: RobotModel,
        servos: ServoProfile,
        settings: Settings,
    ) -> Result<Self, SimError> {
        settings.check()?;
        Ok(Simulator {
            model,
            servos,
            settings,
        })
    }

    /// Checks that `environment` fits this robot: every link whose mass it
    /// scales exists. Call it once before running trials in an environment
    /// read from a file.
    pub fn check(&self, environment: &Environment) -> Result<(), SimError> {
        let scaled = [
            ("body", &environment.body.mass_scale),
            ("trial_noise", &environment.trial_noise.mass_scale),
        ];
        for (table, scales) in scaled {
            if let Some(link) = scales.keys().find(|link| !self.model.has_link(link)) {
                return Err(SimError::Profile {
                    path: environment.name.clone().into(),
                    message: format!(
                        "`{table}.mass_scale.{link}`: the robot `{}` has no link `{link}`",
                        self.model.name()
                    ),
                });
            }
        }
        Ok(())
    }

    /// The robot description.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The settings every trial uses.
    pub fn settings(&self) -> Settings {
        self.settings
    }

    /// The same simulator with other settings (checked).
    pub fn with_settings(mut self, settings: Settings) -> Result<Self, SimError> {
        settings.check()?;
        self.settings = settings;
        Ok(self)
    }

    /// Runs one trial. The same gait, environment and seed give a
    /// bit-identical result on every run, process and thread.
    pub fn run(&self, gait: &Gait, environment: &Environment, seed: u64) -> TrialResult {
        self.run_traced(gait, environment, seed, None)
    }

    /// Runs one trial, recording every control tick into `trace` if given.
    pub fn run_traced(
        &self,
        gait: &Gait,
        environment: &Environment,
        seed: u64,
        trace: Option<&mut Trace>,
    ) -> TrialResult {
        match gait {
            Gait::Walk(p) => match WalkController::new(p) {
                Ok(c) => self.run_controller(&c, Behaviour::Walk, environment, seed, trace),
                Err(_) => refused(Behaviour::Walk),
            },
            Gait::Kick(p) => match KickController::new(p) {
                Ok(c) => self.run_controller(&c, Behaviour::Kick, environment, seed, trace),
                Err(_) => refused(Behaviour::Kick),
            },
        }
    }

    /// The number of degrees of freedom of the multibody a trial in
    /// `environment` simulates for `behaviour` (6 for the floating base plus
    /// one per simulated joint).
    pub fn degrees_of_freedom(&self, behaviour: Behaviour, environment: &Environment) -> usize {
        6 + simulated_joints(behaviour, environment).len()
    }

    fn run_controller<C: Controller>(
        &self,
        controller: &C,
        behaviour: Behaviour,
        environment: &Environment,
        seed: u64,
        mut trace: Option<&mut Trace>,
    ) -> TrialResult {
        let mut session = self.start(behaviour, environment, seed);
        let dt = session.control_period();
        let mut state = controller.initial_state();
        while !session.is_over() {
            let time = session.next_tick() as f32 * dt;
            let targets = controller.step(&mut state, time, dt);
            let tick = session.apply(&targets);
            if let Some(trace) = trace.as_deref_mut() {
                trace.rows.push(tick);
            }
        }
        session.finish()
    }

    /// Starts a trial that the caller advances one control tick at a time
    /// with [`Session::apply`]: the way a controller running elsewhere (the
    /// firmware in the loop, the emulated robot) drives the simulated body.
    /// [`Simulator::run`] is this loop with the controller in-process, so
    /// both give bit-identical results for the same targets.
    pub fn start(&self, behaviour: Behaviour, environment: &Environment, seed: u64) -> Session {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let scene = self.build_scene(behaviour, environment, &mut rng);
        Session::new(scene, rng, behaviour, environment, self.settings)
    }

    fn build_scene(
        &self,
        behaviour: Behaviour,
        environment: &Environment,
        rng: &mut ChaCha8Rng,
    ) -> Scene {
        let noise = &environment.trial_noise;
        let friction =
            (environment.body.foot_friction + normal(noise.foot_friction).sample(rng)).max(0.05);
        let strength = (environment.servo.strength + normal(noise.strength).sample(rng)).max(0.05);
        let yaw = normal(noise.start_yaw).sample(rng);
        let offset = Vector::new(
            normal(noise.start_xy).sample(rng),
            normal(noise.start_xy).sample(rng),
            0.0,
        );
        // A robot randomised over its class draws after the lab's noise, and
        // only what it randomises: a profile without it keeps its trials'
        // random stream, and so its results, as they were.
        let mut draw = |sd: f32| {
            if sd > 0.0 {
                normal(sd).sample(rng)
            } else {
                0.0
            }
        };
        let latency = (environment.servo.extra_latency + draw(noise.extra_latency)).max(0.0);
        let backlash = (environment.servo.extra_backlash + draw(noise.extra_backlash)).max(0.0);
        let deadband = (environment.servo.extra_deadband + draw(noise.extra_deadband)).max(0.0);
        let mut mass_scales = environment.body.mass_scale.clone();
        for (link, &sd) in &noise.mass_scale {
            let scale = mass_scales.entry(link.clone()).or_insert(1.0);
            *scale = (*scale + draw(sd)).max(0.1);
        }

        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = 1.0 / self.settings.physics_hz as f32;
        world.integration_parameters.num_solver_iterations = self.settings.solver_iterations;
        // Contacts are predicted 5 mm ahead (Rapier's default is 20 mm): at
        // these rates nothing travels that far in a step, and the default had
        // the ankle links, 18 mm above the floor, carry idle contacts.
        world.integration_parameters.normalized_prediction_distance = 0.005;
        // No continuous collision detection: nothing in a trial moves far
        // enough in a physics step to tunnel through the floor or the ball
        // (Rapier's automatic CCD of fast bodies never engaged in the golden
        // trials), and the per-body checks were about 1 % of a trial.
        world.integration_parameters.max_ccd_substeps = 0;
        // The floor's friction multiplies the other body's: with 1.0 the
        // effective friction of a sole is the sole's (Rapier would otherwise
        // average the two and halve every change a profile makes).
        let ground = world.bodies.insert(RigidBodyBuilder::fixed());
        world.colliders.insert_with_parent(
            ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
            ground,
            &mut world.bodies,
        );

        let options = BuildOptions {
            foot_friction: friction,
            mass_scales: mass_scales.into_iter().collect(),
        };
        let root_pose = Pose::from_parts(
            offset + Vector::Z * (self.model.standing_root_height() + 0.0005),
            Rotation::from_rotation_z(yaw),
        );
        let simulated = simulated_joints(behaviour, environment);
        let robot = self.model.build(&mut world, simulated, root_pose, &options);

        let physics_dt = 1.0 / self.settings.physics_hz as f32;
        let mut servos = Vec::new();
        for joint in simulated.iter() {
            let Some(handle) = robot.joints[joint.index()] else {
                continue;
            };
            let mut spec = self.servos.spec(joint);
            spec.stiffness *= strength;
            spec.torque_limit *= strength;
            spec.latency += latency;
            spec.backlash += backlash;
            spec.deadband += deadband;
            if let Some((multibody, link)) = world.multibody_joints.get_mut(handle)
                && let Some(dof) = multibody.link(link).map(|l| l.assembly_id())
            {
                multibody.damping_mut()[dof] = spec.damping;
                multibody.armature_mut()[dof] = spec.armature;
            }
            servos.push((joint, handle, Servo::new(spec, 0.0, physics_dt)));
        }
        // The floating base is free: Rapier gives every angular DOF of a new
        // multibody a default damping of 0.1, which would act as air drag on
        // the whole robot's rotation.
        if let Some(link) = world.multibody_joints.rigid_body_link(robot.root).copied()
            && let Some(multibody) = world.multibody_joints.get_multibody_mut(link.multibody)
        {
            for dof in 0..6 {
                multibody.damping_mut()[dof] = 0.0;
            }
            multibody
                .set_semi_implicit_velocity_forces(self.settings.semi_implicit_velocity_forces);
        }

        let (ball, goal_line_x) = if behaviour == Behaviour::Kick {
            let (ball, line) = add_ball_and_goal(&mut world, &robot);
            (Some(ball), line)
        } else {
            (None, f32::INFINITY)
        };
        Scene {
            world,
            robot,
            servos,
            ball,
            goal_line_x,
        }
    }
}

/// The paper's fitness: `x_e - |y_e|` (mm) for walking; for kicking, the
/// time left in the trial when the goal was scored (ms); 0 after a fall or
/// without a goal.
pub fn fitness(
    behaviour: Behaviour,
    fell_at_s: Option<f32>,
    goal_at_s: Option<f32>,
    x_mm: f64,
    y_mm: f64,
    trial_seconds: f32,
) -> f64 {
    match (behaviour, fell_at_s, goal_at_s) {
        (_, Some(_), _) => 0.0,
        (Behaviour::Walk, None, _) => x_mm - y_mm.abs(),
        (Behaviour::Kick, None, Some(t)) => f64::from(trial_seconds - t).max(0.0) * 1000.0,
        (Behaviour::Kick, None, None) => 0.0,
    }
}

/// A trial of a controller the schema refused: nothing ran.
fn refused(behaviour: Behaviour) -> TrialResult {
    TrialResult {
        behaviour,
        fitness: 0.0,
        fell_at_s: None,
        x_mm: 0.0,
        y_mm: 0.0,
        goal_at_s: None,
        duration_s: 0.0,
        state_digest: 0,
    }
}

/// The joints a trial simulates: the driven ones, or all of them.
fn simulated_joints(behaviour: Behaviour, environment: &Environment) -> JointSet {
    match environment.model {
        ModelDetail::Full => JointSet::of(&Joint::ALL),
        ModelDetail::Driven => match behaviour {
            Behaviour::Walk => WalkController::DRIVEN_JOINTS,
            Behaviour::Kick => KickController::DRIVEN_JOINTS,
        },
    }
}

pub(crate) fn normal(standard_deviation: f32) -> Normal<f32> {
    Normal::new(0.0, standard_deviation.max(0.0)).unwrap_or_else(|_| {
        Normal::new(0.0, 0.0).expect("a zero standard deviation is always valid")
    })
}

/// Puts the ball just ahead of the right foot and the goal beyond it;
/// returns the ball and the x of the goal line.
fn add_ball_and_goal(world: &mut PhysicsWorld, robot: &BuiltRobot) -> (RigidBodyHandle, f32) {
    let foot = &world.bodies[robot.feet[1]];
    let (mut toe, mut left, mut right) = (f32::NEG_INFINITY, f32::NEG_INFINITY, f32::INFINITY);
    for &collider in foot.colliders() {
        let aabb = world.colliders[collider].compute_aabb();
        toe = toe.max(aabb.maxs.x);
        left = left.max(aabb.maxs.y);
        right = right.min(aabb.mins.y);
    }
    let foot_y = 0.5 * (left + right);
    let ball_x = toe + pitch::GAP_TO_BALL + pitch::BALL_RADIUS;
    let ball = world.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(ball_x, foot_y, pitch::BALL_RADIUS))
            // Rolling resistance of a ball on a carpet, which Rapier's
            // contacts do not model.
            .linear_damping(0.3)
            .angular_damping(0.3)
            .can_sleep(false),
    );
    let ball_volume = 4.0 / 3.0 * std::f32::consts::PI * pitch::BALL_RADIUS.powi(3);
    world.colliders.insert_with_parent(
        ColliderBuilder::ball(pitch::BALL_RADIUS)
            .density(pitch::BALL_MASS / ball_volume)
            .friction(0.5)
            .restitution(0.5),
        ball,
        &mut world.bodies,
    );

    let line = ball_x + pitch::BALL_TO_GOAL_LINE;
    let goal = world.bodies.insert(RigidBodyBuilder::fixed());
    for ([hx, hy, hz], [cx, cy, cz]) in pitch::goal_parts(line) {
        world.colliders.insert_with_parent(
            ColliderBuilder::cuboid(hx, hy, hz).translation(Vector::new(cx, cy, cz)),
            goal,
            &mut world.bodies,
        );
    }
    (ball, line)
}

/// One trial's world.
pub(crate) struct Scene {
    pub(crate) world: PhysicsWorld,
    pub(crate) robot: BuiltRobot,
    pub(crate) servos: Vec<(Joint, MultibodyJointHandle, Servo)>,
    pub(crate) ball: Option<RigidBodyHandle>,
    pub(crate) goal_line_x: f32,
}

impl Scene {
    /// Updates every servo's spring for physics step number `step`.
    pub(crate) fn drive_servos(&mut self, step: u64) {
        for (_, handle, servo) in &mut self.servos {
            let Some((multibody, link)) = self.world.multibody_joints.get_mut(*handle) else {
                continue;
            };
            let Some((dof, angle)) = multibody
                .link(link)
                .map(|l| (l.assembly_id(), l.joint.coords()[3]))
            else {
                continue;
            };
            let velocity = multibody.generalized_velocity()[dof];
            let spring = servo.spring(step, angle, velocity);
            // Not through `link_mut`: a spring moves no link, and the step
            // then skips its opening forward kinematics (vendor patch 5).
            multibody.set_link_spring(link, 3, spring.stiffness, spring.rest);
        }
    }

    /// Each joint's angle in joint-map order, in rad; 0 for the joints
    /// this trial freezes.
    pub(crate) fn joint_angles(&self) -> [f32; fuzzy_nostd::JOINT_COUNT] {
        let mut angles = [0.0; fuzzy_nostd::JOINT_COUNT];
        for (joint, handle, _) in &self.servos {
            if let Some((multibody, link)) = self.world.multibody_joints.get(*handle)
                && let Some(link) = multibody.link(link)
            {
                angles[joint.index()] = link.joint.coords()[3];
            }
        }
        angles
    }

    /// FNV-1a over the bits of every body's pose and velocity.
    pub(crate) fn digest(&self) -> u64 {
        let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
        for (_, body) in self.world.bodies.iter() {
            let pose = body.position();
            let values = pose
                .translation
                .to_array()
                .into_iter()
                .chain(pose.rotation.to_array())
                .chain(body.linvel().to_array())
                .chain(body.angvel().to_array());
            for value in values {
                for byte in value.to_bits().to_le_bytes() {
                    digest = (digest ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
                }
            }
        }
        digest
    }
}
