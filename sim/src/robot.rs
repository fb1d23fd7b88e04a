//! The robot description: a URDF file read with `urdf-rs`, checked against
//! fuzzy-nostd's joint map, and turned into a Rapier multibody.
//!
//! Building takes the set of joints to simulate. Every other joint is frozen
//! at its standing angle (0) and the links it connects are merged into one
//! rigid body (masses, centres of mass and inertias added, colliders kept):
//! a controller that never moves a joint does not pay for its degree of
//! freedom, and Rapier's multibody cost grows with links x DOF^2.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use fuzzy_nostd::{Joint, JointSet};
use rapier3d::glamx::EulerRot;
use rapier3d::prelude::*;

use crate::SimError;

/// The links the simulator looks up by name.
const REQUIRED_LINKS: [&str; 3] = ["torso", "left_foot", "right_foot"];

/// The height a foot must clear in every step cycle for a gait to step
/// rather than shuffle, in m: the bar the default walking gait is held to
/// on every built-in reality profile.
pub const STEP_CLEARANCE_M: f32 = 0.005;

/// The robot as its URDF file describes it, checked against the joint map.
#[derive(Debug, Clone)]
pub struct RobotModel {
    source: PathBuf,
    urdf: urdf_rs::Robot,
    /// Index of the root link in `urdf.links`.
    root: usize,
    /// For each link, the joint (index in `urdf.joints`) that has it as child.
    parent_joint: Vec<Option<usize>>,
    /// For each link, its pose at zero joint angles, in the root link's frame.
    rest_pose: Vec<Pose>,
    /// For each joint of the joint map, its index in `urdf.joints`.
    joint_index: [usize; fuzzy_nostd::JOINT_COUNT],
    /// Every non-root link, parents first: what forward kinematics walks.
    chain: Vec<ChainLink>,
    /// Every box of the robot's shape, in its link's frame.
    shapes: Vec<(usize, Pose, Vector)>,
    /// The left and right foot links (indices in `urdf.links`).
    feet: [usize; 2],
}

/// A link and the joint that moves it, as forward kinematics needs them.
#[derive(Debug, Clone)]
struct ChainLink {
    link: usize,
    parent: usize,
    origin: Pose,
    axis: Vector,
    /// The joint's index in the joint map.
    joint: usize,
}

impl RobotModel {
    /// Reads and checks a URDF file.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&text, path)
    }

    /// Parses and checks URDF text; `source` names it in error messages.
    pub fn from_urdf_str(text: &str, source: &Path) -> Result<Self, SimError> {
        let invalid = |message: String| SimError::Urdf {
            path: source.to_owned(),
            message,
        };
        let urdf = urdf_rs::read_from_string(text).map_err(|e| invalid(e.to_string()))?;

        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, link) in urdf.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(invalid(format!("two links are called `{}`", link.name)));
            }
            for collision in &link.collision {
                if !matches!(collision.geometry, urdf_rs::Geometry::Box { .. }) {
                    return Err(invalid(format!(
                        "link `{}` has a collision shape other than <box>; \
                         the simulator supports boxes only",
                        link.name
                    )));
                }
            }
        }
        let mut parent_joint = vec![None; urdf.links.len()];
        for (j, joint) in urdf.joints.iter().enumerate() {
            for end in [&joint.parent.link, &joint.child.link] {
                if !link_index.contains_key(end.as_str()) {
                    return Err(invalid(format!(
                        "joint `{}` refers to the link `{end}`, which is not defined",
                        joint.name
                    )));
                }
            }
            let child = link_index[joint.child.link.as_str()];
            if parent_joint[child].replace(j).is_some() {
                return Err(invalid(format!(
                    "link `{}` is the child of two joints; a URDF robot is a tree",
                    joint.child.link
                )));
            }
        }
        let roots: Vec<usize> = (0..urdf.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let [root] = roots[..] else {
            return Err(invalid(format!(
                "expected exactly one root link, found {}",
                roots.len()
            )));
        };

        let mut joint_index = [usize::MAX; fuzzy_nostd::JOINT_COUNT];
        for (j, joint) in urdf.joints.iter().enumerate() {
            let Some(known) = Joint::from_name(&joint.name) else {
                return Err(invalid(format!(
                    "joint `{}` is not in the controller's joint map (fuzzy-nostd joints.rs); \
                     expected one of: {}",
                    joint.name,
                    joint_names()
                )));
            };
            if !matches!(joint.joint_type, urdf_rs::JointType::Revolute) {
                return Err(invalid(format!(
                    "joint `{}` must be revolute (a servo), found {:?}",
                    joint.name, joint.joint_type
                )));
            }
            let axis = joint.axis.xyz;
            if axis.iter().all(|c| *c == 0.0) || axis.iter().any(|c| !c.is_finite()) {
                return Err(invalid(format!(
                    "joint `{}` has the axis {axis:?}; expected a non-zero direction",
                    joint.name
                )));
            }
            let limits = known.limits();
            let (lower, upper) = (joint.limit.lower as f32, joint.limit.upper as f32);
            if (lower - limits.lower).abs() > 1e-6 || (upper - limits.upper).abs() > 1e-6 {
                return Err(invalid(format!(
                    "joint `{}` has limits [{lower}, {upper}] but the joint map says [{}, {}]; \
                     the firmware clamps to the joint map, so the two must agree",
                    joint.name, limits.lower, limits.upper
                )));
            }
            joint_index[known.index()] = j;
        }
        for needed in REQUIRED_LINKS {
            if !link_index.contains_key(needed) {
                return Err(invalid(format!(
                    "there is no link `{needed}`; the simulator needs the links {} \
                     (the accelerometer sits on the torso, the fitness uses the feet)",
                    REQUIRED_LINKS.join(", ")
                )));
            }
        }
        if let Some(missing) = Joint::ALL
            .iter()
            .find(|j| joint_index[j.index()] == usize::MAX)
        {
            return Err(invalid(format!(
                "the joint `{}` of the joint map is missing",
                missing.name()
            )));
        }

        let mut model = RobotModel {
            source: source.to_owned(),
            rest_pose: vec![Pose::IDENTITY; urdf.links.len()],
            urdf,
            root,
            parent_joint,
            joint_index,
            chain: Vec::new(),
            shapes: Vec::new(),
            feet: [0; 2],
        };
        let order = model.links_root_first();
        if order.len() != model.urdf.links.len() {
            return Err(invalid(format!(
                "{} links cannot be reached from the root `{}`",
                model.urdf.links.len() - order.len(),
                model.urdf.links[root].name
            )));
        }
        for link in order {
            if let Some(j) = model.parent_joint[link] {
                let joint = &model.urdf.joints[j];
                let parent = link_index_of(&model.urdf, &joint.parent.link);
                model.rest_pose[link] = model.rest_pose[parent] * pose(&joint.origin);
                let axis = Vector::new(
                    joint.axis.xyz[0] as f32,
                    joint.axis.xyz[1] as f32,
                    joint.axis.xyz[2] as f32,
                )
                .normalize_or_zero();
                model.chain.push(ChainLink {
                    link,
                    parent,
                    origin: pose(&joint.origin),
                    axis,
                    joint: Joint::from_name(&joint.name).map_or(0, Joint::index),
                });
            }
        }
        model.shapes = model.shapes();
        model.feet = ["left_foot", "right_foot"].map(|name| link_index_of(&model.urdf, name));
        Ok(model)
    }

    /// The file the model was read from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The robot's name in the URDF.
    pub fn name(&self) -> &str {
        &self.urdf.name
    }

    /// Number of links.
    pub fn link_count(&self) -> usize {
        self.urdf.links.len()
    }

    /// The revolute joints' names, in URDF order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.urdf.joints.iter().map(|j| j.name.as_str())
    }

    /// Whether the robot has a link called `name`.
    pub fn has_link(&self, name: &str) -> bool {
        self.urdf.links.iter().any(|link| link.name == name)
    }

    /// Sum of all link masses, in kg.
    pub fn total_mass(&self) -> f64 {
        self.urdf.links.iter().map(|l| l.inertial.mass.value).sum()
    }

    /// The servo limits the URDF gives a joint: (effort in N m, velocity in rad/s).
    pub fn servo_limits(&self, joint: Joint) -> (f32, f32) {
        let limit = &self.urdf.joints[self.joint_index[joint.index()]].limit;
        (limit.effort as f32, limit.velocity as f32)
    }

    /// The height of the lowest collision point above the root frame's origin
    /// at zero joint angles, negated: where to put the root so the soles touch
    /// z = 0.
    pub fn standing_root_height(&self) -> f32 {
        let mut lowest = f32::INFINITY;
        for (l, link) in self.urdf.links.iter().enumerate() {
            for collision in &link.collision {
                if let urdf_rs::Geometry::Box { size } = &collision.geometry {
                    let frame = self.rest_pose[l] * pose(&collision.origin);
                    for corner in box_corners(frame, size) {
                        lowest = lowest.min(corner[2]);
                    }
                }
            }
        }
        -lowest
    }

    /// The name of link number `link` (as in [`PlacedBox::link`]).
    pub fn link_name(&self, link: usize) -> &str {
        self.urdf.links.get(link).map_or("", |l| l.name.as_str())
    }

    /// The robot's shape with the joints at `angles` (joint-map order, rad)
    /// and the root link at `position` (m) with the orientation `orientation`
    /// (quaternion x, y, z, w): every box of every link's visual shape (its
    /// collision boxes if it has no visual box), placed in the world by
    /// forward kinematics. This is how a trace is replayed: the joint angles
    /// and the pelvis pose it records place every link.
    pub fn boxes_at(
        &self,
        angles: &[f32; fuzzy_nostd::JOINT_COUNT],
        position: [f32; 3],
        orientation: [f32; 4],
    ) -> Vec<PlacedBox> {
        let [x, y, z, w] = orientation;
        let mut frames = vec![Pose::IDENTITY; self.urdf.links.len()];
        frames[self.root] = Pose::from_parts(
            Vector::from_array(position),
            Rotation::from_xyzw(x, y, z, w).normalize(),
        );
        for c in &self.chain {
            let turn = Rotation::from_axis_angle(c.axis, angles[c.joint]);
            frames[c.link] = frames[c.parent] * c.origin * Pose::from_rotation(turn);
        }
        self.shapes
            .iter()
            .map(|&(link, offset, half)| PlacedBox {
                link,
                corners: corners(frames[link] * offset, half),
            })
            .collect()
    }

    /// The height above the floor of the lowest corner of each sole (left,
    /// right), in m, for the pose a trace row records: 0 while a foot stands
    /// flat or on an edge, positive only while the whole foot is in the air.
    /// This is how a gait's foot clearance is measured.
    pub fn sole_heights(&self, row: &crate::TraceRow) -> [f32; 2] {
        let boxes = self.boxes_at(&row.measured, row.pelvis_position, row.pelvis_orientation);
        self.feet.map(|foot| {
            boxes
                .iter()
                .filter(|placed| placed.link == foot)
                .flat_map(|placed| placed.corners.iter().map(|corner| corner[2]))
                .fold(f32::INFINITY, f32::min)
        })
    }

    /// How high each foot rises in every step cycle of a walking trace: for
    /// every whole cycle of `1 / frequency_hz` after the first, the highest
    /// [`sole_heights`](Self::sole_heights) of the left foot, then of the
    /// right, in m. A foot whose entry is under [`STEP_CLEARANCE_M`] slid
    /// through that step instead of lifting.
    pub fn cycle_lifts(&self, trace: &crate::Trace, frequency_hz: f32) -> Vec<f32> {
        let period = 1.0 / frequency_hz;
        let heights: Vec<(f32, [f32; 2])> = trace
            .rows
            .iter()
            .map(|row| (row.time_s, self.sole_heights(row)))
            .collect();
        let end = heights.last().map_or(0.0, |&(time, _)| time);
        let mut lifts = Vec::new();
        let mut cycle = 1;
        while (cycle + 1) as f32 * period <= end {
            let (from, to) = (cycle as f32 * period, (cycle + 1) as f32 * period);
            for foot in 0..2 {
                let highest = heights
                    .iter()
                    .filter(|(time, _)| *time >= from && *time < to)
                    .map(|(_, h)| h[foot])
                    .fold(f32::NEG_INFINITY, f32::max);
                lifts.push(highest);
            }
            cycle += 1;
        }
        lifts
    }

    /// Every box of every link's visual shape (its collision boxes if it
    /// has no visual box): (link, pose in the link's frame, half extents).
    fn shapes(&self) -> Vec<(usize, Pose, Vector)> {
        let mut shapes = Vec::new();
        for (l, link) in self.urdf.links.iter().enumerate() {
            let visual: Vec<_> = link
                .visual
                .iter()
                .map(|v| (&v.origin, &v.geometry))
                .filter(|(_, g)| matches!(g, urdf_rs::Geometry::Box { .. }))
                .collect();
            let boxes = if visual.is_empty() {
                link.collision
                    .iter()
                    .map(|c| (&c.origin, &c.geometry))
                    .collect()
            } else {
                visual
            };
            for (origin, geometry) in boxes {
                if let urdf_rs::Geometry::Box { size } = geometry {
                    shapes.push((l, pose(origin), half_extents(size)));
                }
            }
        }
        shapes
    }

    /// Links in an order where every parent comes before its children.
    fn links_root_first(&self) -> Vec<usize> {
        let mut order = vec![self.root];
        let mut next = 0;
        while next < order.len() {
            let parent = &self.urdf.links[order[next]].name;
            for joint in &self.urdf.joints {
                if &joint.parent.link == parent {
                    order.push(link_index_of(&self.urdf, &joint.child.link));
                }
            }
            next += 1;
        }
        order
    }

    /// Builds the robot into `world` with `simulated` joints (the others
    /// frozen and merged), the root placed at `root_pose`.
    pub fn build(
        &self,
        world: &mut PhysicsWorld,
        simulated: JointSet,
        root_pose: Pose,
        options: &BuildOptions,
    ) -> BuiltRobot {
        let order = self.links_root_first();
        // The body each link belongs to: itself if its joint is simulated (or
        // it is the root), else its parent's body.
        let mut body_of = vec![usize::MAX; self.urdf.links.len()];
        for &link in &order {
            body_of[link] = match self.parent_joint[link] {
                Some(j) if !self.is_simulated(j, simulated) => {
                    let parent = &self.urdf.joints[j].parent.link;
                    body_of[link_index_of(&self.urdf, parent)]
                }
                _ => link,
            };
        }

        let mut handles: HashMap<usize, RigidBodyHandle> = HashMap::new();
        let mut joints = [None; fuzzy_nostd::JOINT_COUNT];
        for &body_link in order.iter().filter(|&&l| body_of[l] == l) {
            let body_frame = self.rest_pose[body_link];
            let members = (0..self.urdf.links.len()).filter(|&l| body_of[l] == body_link);
            let mut mass = MassProperties::default();
            let mut colliders = Vec::new();
            for member in members {
                let link = &self.urdf.links[member];
                let relative = body_frame.inverse() * self.rest_pose[member];
                let scale = options.mass_scale(&link.name);
                mass += link_mass(&link.inertial, scale).transform_by(&relative);
                for collision in &link.collision {
                    if let urdf_rs::Geometry::Box { size } = &collision.geometry {
                        let half =
                            Vector::new(size[0] as f32, size[1] as f32, size[2] as f32) * 0.5;
                        let is_foot = link.name.ends_with("_foot");
                        let collider = ColliderBuilder::cuboid(half.x, half.y, half.z)
                            .position(relative * pose(&collision.origin))
                            .density(0.0)
                            .friction(if is_foot { options.foot_friction } else { 0.5 })
                            .collision_groups(ROBOT_COLLISIONS);
                        colliders.push(collider);
                    }
                }
            }
            let builder = RigidBodyBuilder::dynamic()
                .pose(root_pose * body_frame)
                .additional_mass_properties(mass)
                .can_sleep(false);
            let handle = world.bodies.insert(builder);
            for collider in colliders {
                world
                    .colliders
                    .insert_with_parent(collider, handle, &mut world.bodies);
            }
            handles.insert(body_link, handle);

            if let Some(j) = self.parent_joint[body_link] {
                let joint = &self.urdf.joints[j];
                let parent_link = link_index_of(&self.urdf, &joint.parent.link);
                let parent_body = body_of[parent_link];
                let in_parent = self.rest_pose[parent_body].inverse()
                    * self.rest_pose[parent_link]
                    * pose(&joint.origin);
                let axis = Vector::new(
                    joint.axis.xyz[0] as f32,
                    joint.axis.xyz[1] as f32,
                    joint.axis.xyz[2] as f32,
                )
                .normalize_or_zero();
                let basis = Pose::from_rotation(GenericJoint::complete_ang_frame(axis));
                let generic = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                    .local_frame1(in_parent * basis)
                    .local_frame2(basis)
                    .limits(
                        JointAxis::AngX,
                        [joint.limit.lower as f32, joint.limit.upper as f32],
                    )
                    .contacts_enabled(false)
                    .build();
                let inserted =
                    world
                        .multibody_joints
                        .insert(handles[&parent_body], handle, generic, true);
                if let (Some(inserted), Some(known)) = (inserted, Joint::from_name(&joint.name)) {
                    joints[known.index()] = Some(inserted);
                }
            }
        }

        let body = |name: &str| handles[&body_of[link_index_of(&self.urdf, name)]];
        let root = handles[&self.root];
        if let Some(link) = world.multibody_joints.rigid_body_link(root).copied()
            && let Some(multibody) = world.multibody_joints.get_multibody_mut(link.multibody)
        {
            multibody.set_self_contacts_enabled(false);
        }
        BuiltRobot {
            root,
            torso: body("torso"),
            feet: [body("left_foot"), body("right_foot")],
            joints,
        }
    }

    fn is_simulated(&self, urdf_joint: usize, simulated: JointSet) -> bool {
        Joint::from_name(&self.urdf.joints[urdf_joint].name)
            .is_some_and(|joint| simulated.contains(joint))
    }
}

/// The robot's links collide with the world, never with each other (the
/// multibody's self-contacts are off too; excluding the pairs here spares
/// the narrow phase from even looking at them).
const ROBOT_COLLISIONS: InteractionGroups = InteractionGroups::new(
    Group::GROUP_1,
    Group::GROUP_1.complement(),
    InteractionTestMode::And,
);

/// What a reality profile changes when the robot is built.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildOptions {
    /// Friction coefficient of the soles.
    pub foot_friction: f32,
    /// Mass multipliers by link name (links not listed keep their mass).
    pub mass_scales: Vec<(String, f32)>,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            foot_friction: 0.9,
            mass_scales: Vec::new(),
        }
    }
}

impl BuildOptions {
    fn mass_scale(&self, link: &str) -> f32 {
        self.mass_scales
            .iter()
            .find(|(name, _)| name == link)
            .map_or(1.0, |&(_, scale)| scale)
    }
}

/// Handles to the parts of a built robot.
#[derive(Debug, Clone, Copy)]
pub struct BuiltRobot {
    /// The root body (the pelvis).
    pub root: RigidBodyHandle,
    /// The body that carries the torso link (and the accelerometer).
    pub torso: RigidBodyHandle,
    /// The bodies that carry the left and right feet.
    pub feet: [RigidBodyHandle; 2],
    /// Each simulated joint's multibody joint, by joint-map index.
    pub joints: [Option<MultibodyJointHandle>; fuzzy_nostd::JOINT_COUNT],
}

/// One box of the robot's shape placed in the world: what a replay draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedBox {
    /// The link it belongs to (its index; [`RobotModel::link_name`] names it).
    pub link: usize,
    /// The eight corners in world coordinates, in m: corner `i` lies at minus
    /// (bit clear) or plus (bit set) half the box's size along its own x, y
    /// and z axes for bits 0, 1 and 2 of `i`.
    pub corners: [[f32; 3]; 8],
}

/// The corners of a box of `size` (URDF order x, y, z, in m) centred in
/// `frame`, numbered as in [`PlacedBox::corners`].
fn box_corners(frame: Pose, size: &urdf_rs::Vec3) -> [[f32; 3]; 8] {
    corners(frame, half_extents(size))
}

/// Half of a URDF box size.
fn half_extents(size: &urdf_rs::Vec3) -> Vector {
    Vector::new(size[0] as f32, size[1] as f32, size[2] as f32) * 0.5
}

/// The corners of a box with half extents `half` centred in `frame`.
fn corners(frame: Pose, half: Vector) -> [[f32; 3]; 8] {
    std::array::from_fn(|corner| {
        let sign = |bit: u32| if corner & (1 << bit) == 0 { -1.0 } else { 1.0 };
        let p = Vector::new(half.x * sign(0), half.y * sign(1), half.z * sign(2));
        frame.transform_point(p).to_array()
    })
}

fn link_index_of(urdf: &urdf_rs::Robot, name: &str) -> usize {
    urdf.links
        .iter()
        .position(|l| l.name == name)
        .unwrap_or(usize::MAX)
}

fn joint_names() -> String {
    Joint::ALL.map(Joint::name).join(", ")
}

/// A URDF `<origin>`: translation, then fixed-axis roll-pitch-yaw.
fn pose(origin: &urdf_rs::Pose) -> Pose {
    Pose::from_parts(
        Vector::new(
            origin.xyz[0] as f32,
            origin.xyz[1] as f32,
            origin.xyz[2] as f32,
        ),
        Rotation::from_euler(
            EulerRot::ZYX,
            origin.rpy[2] as f32,
            origin.rpy[1] as f32,
            origin.rpy[0] as f32,
        ),
    )
}

/// A link's mass properties in its own frame, mass scaled by `scale`.
fn link_mass(inertial: &urdf_rs::Inertial, scale: f32) -> MassProperties {
    let i = &inertial.inertia;
    let frame = pose(&inertial.origin);
    let tensor = Matrix::from_cols(
        Vector::new(i.ixx as f32, i.ixy as f32, i.ixz as f32),
        Vector::new(i.ixy as f32, i.iyy as f32, i.iyz as f32),
        Vector::new(i.ixz as f32, i.iyz as f32, i.izz as f32),
    );
    let rotation = Matrix::from_quat(frame.rotation);
    let tensor = rotation * tensor * rotation.transpose() * scale;
    MassProperties::with_inertia_matrix(
        frame.translation,
        inertial.mass.value as f32 * scale,
        tensor,
    )
}
