//! The vendored Rapier's patch 5 (vendor/README.md): a step runs its
//! opening forward kinematics only when something may have moved a
//! multibody's links since the step before ended with its own. A user's
//! change to the coordinates, the joint frames or a link's body must still
//! reach the next step exactly as if the forward kinematics had run.

use rapier3d::prelude::*;

/// A pendulum: a fixed root and a 0.5 m arm on a revolute joint about x.
struct Pendulum {
    world: PhysicsWorld,
    joint: MultibodyJointHandle,
    arm: RigidBodyHandle,
}

impl Pendulum {
    /// The pendulum turned 0.4 rad from hanging straight down after its
    /// first step (which settles the root as fixed), and stepped 20 times
    /// more.
    fn swinging() -> Pendulum {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        let root = world.insert_body(RigidBodyBuilder::fixed());
        let (arm, _) = world.insert(
            RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, -0.5)),
            ColliderBuilder::ball(0.05),
        );
        let hinge = RevoluteJointBuilder::new(Vector::X).local_anchor2(Vector::new(0.0, 0.0, 0.5));
        let joint = world
            .insert_multibody_joint(root, arm, hinge)
            .expect("a fixed root and one arm make a multibody");
        let mut pendulum = Pendulum { world, joint, arm };
        pendulum.world.step();
        pendulum.multibody().apply_displacements(&[0.4]);
        pendulum.forward_kinematics();
        for _ in 0..20 {
            pendulum.world.step();
        }
        pendulum
    }

    fn multibody(&mut self) -> &mut Multibody {
        self.world.multibody_joints.get_mut(self.joint).unwrap().0
    }

    fn link(&self) -> usize {
        self.world.multibody_joints.get(self.joint).unwrap().1
    }

    /// What a user who wants the poses now does: forward kinematics, and
    /// the link poses written to their bodies.
    fn forward_kinematics(&mut self) {
        let (multibody, _) = self.world.multibody_joints.get_mut(self.joint).unwrap();
        multibody.forward_kinematics(&self.world.bodies, false);
        multibody.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// The bits of the arm's pose and angular velocity after 10 more steps.
    fn after_steps(mut self) -> Vec<u32> {
        for _ in 0..10 {
            self.world.step();
        }
        let body = &self.world.bodies[self.arm];
        let (position, rotation) = (body.translation(), body.rotation());
        [
            position.x,
            position.y,
            position.z,
            rotation.x,
            rotation.y,
            rotation.z,
            rotation.w,
            body.angvel().x,
        ]
        .iter()
        .map(|v| v.to_bits())
        .collect()
    }
}

/// What the swinging pendulum does after `change`, and then after the
/// forward kinematics run by hand (`forward_kinematics`) or not; and what
/// it does untouched.
fn outcomes(change: impl Fn(&mut Pendulum), forward_kinematics: bool) -> (Vec<u32>, Vec<u32>) {
    let mut changed = Pendulum::swinging();
    change(&mut changed);
    if forward_kinematics {
        changed.forward_kinematics();
    }
    (changed.after_steps(), Pendulum::swinging().after_steps())
}

/// `change` moves the arm, and the step sees it as it does after the
/// forward kinematics run by hand.
fn the_step_sees(change: impl Fn(&mut Pendulum)) {
    let (by_hand, untouched) = outcomes(&change, true);
    let (left_to_the_step, _) = outcomes(&change, false);
    assert_ne!(by_hand, untouched, "the change moves the arm");
    assert_eq!(left_to_the_step, by_hand);
}

#[test]
fn displaced_coordinates_reach_the_next_step() {
    the_step_sees(|p| p.multibody().apply_displacements(&[0.3]));
}

#[test]
fn a_joint_frame_changed_through_link_mut_reaches_the_next_step() {
    the_step_sees(|p| {
        let link = p.link();
        let joint = &mut p.multibody().link_mut(link).unwrap().joint;
        joint.data.local_frame2.translation = Vector::new(0.0, 0.0, 0.8);
    });
}

#[test]
fn a_link_body_changed_by_the_user_reaches_the_next_step() {
    // The arm's centre of mass moved 0.2 m along it: the forward kinematics
    // reads it (the jacobians' lever arms). Here the hand-run forward
    // kinematics would read the old one (Rapier updates a body's mass
    // properties at the start of the step), so the reference marks the
    // multibody by hand instead (`link_mut` changes nothing else).
    let weight_the_arm = |p: &mut Pendulum| {
        let mass = MassProperties::new(Vector::new(0.0, 0.0, -0.2), 2.0, Vector::splat(0.01));
        p.world.bodies[p.arm].set_additional_mass_properties(mass, true);
    };
    let (left_to_the_step, untouched) = outcomes(weight_the_arm, false);
    let (marked, _) = outcomes(
        |p| {
            weight_the_arm(p);
            let link = p.link();
            p.multibody().link_mut(link).unwrap();
        },
        false,
    );
    assert_ne!(marked, untouched, "the heavier arm swings otherwise");
    assert_eq!(left_to_the_step, marked);
}

#[test]
fn a_spring_set_without_link_mut_acts_as_through_it() {
    let through_link_mut = |p: &mut Pendulum| {
        let link = p.link();
        let joint = &mut p.multibody().link_mut(link).unwrap().joint;
        joint.set_spring(3, 40.0, 0.0);
    };
    let without = |p: &mut Pendulum| {
        let link = p.link();
        assert!(p.multibody().set_link_spring(link, 3, 40.0, 0.0));
        assert!(
            !p.multibody().set_link_spring(99, 3, 40.0, 0.0),
            "no link 99"
        );
    };
    let (through, untouched) = outcomes(through_link_mut, false);
    assert_ne!(through, untouched, "the spring pulls the arm");
    assert_eq!(outcomes(without, false).0, through);
}
