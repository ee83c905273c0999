//! The arm's Rapier multibody, built from its chain description (`controllers::chain`): the
//! plant and the controller's model come from one description of the arm (issue 27).
//!
//! Each joint's link is a dynamic body placed at its joint's origin (the chain's origins summed
//! from the base), carrying the link's mass, centre of mass and inertia tensor; a revolute
//! multibody joint about the link's axis joins it to its parent at that origin. Rapier's
//! per-DoF `damping` is the joint's viscous friction and its per-DoF `frictions` (MuJoCo's
//! frictionloss) its Coulomb friction, each on the joint's own relative rate. A joint frame
//! turned against its parent's (`ChainJoint::rotation`, a URDF joint's `rpy`) places the body
//! turned, and the joint's frames are set whole: in the parent, at the origin, turned by R·F; in
//! the child, F — F the shortest rotation taking +x (Rapier's revolute axis) to the joint's axis
//! — so that at q = 0 the child is turned by R and q is the angle about the axis. The paper's
//! arms have no turned frame and are built as before.
//!
//! [`passive_release`] swings such a multibody with no actuation, for the cross-check against
//! MuJoCo (tests/xcheck/mujoco_check.py).

use controllers::chain::{ChainJoint, SerialChain};
use rapier3d_f64::prelude::*;

/// Rapier refused to build the arm.
#[derive(Debug, thiserror::Error)]
pub enum MultibodyError {
    /// Rapier refused a multibody joint (the chain joint's name).
    #[error("Rapier refused the multibody joint for {0}")]
    Joint(String),
}

/// The arm's bodies and joints in a Rapier world, base first.
#[derive(Clone, Debug)]
pub struct ArmBodies {
    /// Each link's body.
    pub bodies: Vec<RigidBodyHandle>,
    /// Each link's joint to its parent.
    pub joints: Vec<MultibodyJointHandle>,
}

fn vector(v: &nalgebra::Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A nalgebra 3 × 3 matrix as glam's (both column-major).
fn mat3(m: &nalgebra::Matrix3<f64>) -> Matrix {
    Matrix::from_cols_slice(m.as_slice())
}

/// A nalgebra rotation as Rapier's.
fn rotation(r: &nalgebra::Rotation3<f64>) -> Rotation {
    Rotation::from_mat3(&mat3(r.matrix())).normalize()
}

/// A link's mass properties. A diagonal tensor goes in as principal moments, as the 2-DOF plant
/// always built them (so its runs are unchanged); a full one is diagonalised by parry.
fn mass_properties(j: &ChainJoint) -> MassProperties {
    let i = &j.inertia_com_kgm2;
    let com = vector(&j.com_m);
    let off_diagonal = [i[(0, 1)], i[(0, 2)], i[(1, 2)]];
    if off_diagonal.iter().all(|&x| x == 0.0) {
        MassProperties::new(com, j.mass_kg, Vector::new(i[(0, 0)], i[(1, 1)], i[(2, 2)]))
    } else {
        MassProperties::with_inertia_matrix(com, j.mass_kg, mat3(i))
    }
}

/// Builds `chain` on the fixed body `base` of `world`, at q = 0.
pub fn build_arm(
    world: &mut PhysicsWorld,
    base: RigidBodyHandle,
    chain: &SerialChain,
) -> Result<ArmBodies, MultibodyError> {
    let mut arm = ArmBodies {
        bodies: Vec::with_capacity(chain.dof()),
        joints: Vec::with_capacity(chain.dof()),
    };
    let (mut parent, mut at) = (base, Pose::IDENTITY);
    for j in &chain.joints {
        let origin = vector(&j.origin_m);
        let turned = j.rotation != nalgebra::Rotation3::identity();
        let r = rotation(&j.rotation);
        let placed = at * Pose::from_parts(origin, r);
        let mut builder = RigidBodyBuilder::dynamic();
        builder = if turned {
            builder.pose(placed)
        } else {
            // The paper's arms: the translation alone, as the 2-DOF plant always built them.
            builder.translation(placed.translation)
        };
        let body = world.insert_body(
            builder
                .additional_mass_properties(mass_properties(j))
                .linear_damping(0.0)
                .angular_damping(0.0)
                .can_sleep(false),
        );
        let axis = vector(&j.axis);
        let joint: GenericJoint = if turned {
            let f = Rotation::from_rotation_arc(Vector::X, axis);
            GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(Pose::from_parts(origin, r * f))
                .local_frame2(Pose::from_parts(Vector::ZERO, f))
                .build()
        } else {
            RevoluteJointBuilder::new(axis)
                .local_anchor1(origin)
                .local_anchor2(Vector::ZERO)
                .into()
        };
        at = placed;
        let handle = world
            .insert_multibody_joint(parent, body, joint)
            .ok_or_else(|| MultibodyError::Joint(j.name.clone()))?;
        arm.bodies.push(body);
        arm.joints.push(handle);
        parent = body;
    }
    Ok(arm)
}

/// Sets each joint's viscous and Coulomb friction and its armature (per DoF) and displaces the
/// arm to the relative joint angles `q_rad`, at rest.
pub fn set_joints(world: &mut PhysicsWorld, arm: &ArmBodies, chain: &SerialChain, q_rad: &[f64]) {
    set_joints_moving(world, arm, chain, q_rad, &[]);
}

/// [`set_joints`] with the joints moving at `qd_rad_s` (missing entries at rest).
pub fn set_joints_moving(
    world: &mut PhysicsWorld,
    arm: &ArmBodies,
    chain: &SerialChain,
    q_rad: &[f64],
    qd_rad_s: &[f64],
) {
    let Some(first) = arm.joints.first() else {
        return;
    };
    let Some((mb, _)) = world.multibody_joints.get_mut(*first) else {
        return;
    };
    let mut disp = vec![0.0; mb.ndofs()];
    for (i, j) in chain.joints.iter().enumerate() {
        if let Some(id) = mb.link(i + 1).map(|l| l.assembly_id()) {
            mb.damping_mut()[id] = j.viscous_nms_rad;
            mb.frictions_mut()[id] = j.coulomb_nm;
            mb.armature_mut()[id] = j.armature_kgm2;
            disp[id] = q_rad.get(i).copied().unwrap_or(0.0);
        }
    }
    mb.apply_displacements(&disp);
    for (i, &v) in qd_rad_s.iter().enumerate() {
        if let Some(id) = mb.link(i + 1).map(|l| l.assembly_id()) {
            mb.generalized_velocity_mut()[id] = v;
        }
    }
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, false);
}

/// The relative joint angles and rates, written into `q` and `qd` (one per joint).
pub fn joint_coords(world: &PhysicsWorld, arm: &ArmBodies, q: &mut [f64], qd: &mut [f64]) {
    let Some(first) = arm.joints.first() else {
        return;
    };
    if let Some((mb, _)) = world.multibody_joints.get(*first) {
        let vel = mb.generalized_velocity();
        for i in 0..arm.joints.len().min(q.len()).min(qd.len()) {
            if let Some(link) = mb.link(i + 1) {
                q[i] = link.joint().coords()[3];
                qd[i] = vel[link.assembly_id()];
            }
        }
    }
}

/// The arm of `chain` released from the relative angles `q0_rad` at the rates `qd0_rad_s` with
/// no actuation, stepped at `step_s` (one Rapier solver iteration, as the plant's default) for
/// `duration_s`: (t, q) every `every` steps, from t = 0.
pub fn passive_release(
    chain: &SerialChain,
    q0_rad: &[f64],
    qd0_rad_s: &[f64],
    step_s: f64,
    duration_s: f64,
    every: usize,
) -> Result<Vec<(f64, Vec<f64>)>, MultibodyError> {
    let mut world = PhysicsWorld::new();
    world.gravity = vector(&chain.gravity_m_s2);
    world.integration_parameters.dt = step_s;
    world.integration_parameters.num_solver_iterations = 1;
    let base = world.insert_body(RigidBodyBuilder::fixed());
    let arm = build_arm(&mut world, base, chain)?;
    set_joints_moving(&mut world, &arm, chain, q0_rad, qd0_rad_s);
    let n = chain.dof();
    let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
    let steps = (duration_s / step_s).round() as usize;
    let mut out = Vec::with_capacity(steps / every.max(1) + 1);
    for k in 0..=steps {
        if k % every.max(1) == 0 {
            joint_coords(&world, &arm, &mut q, &mut qd);
            out.push((k as f64 * step_s, q.clone()));
        }
        if k < steps {
            world.step();
        }
    }
    Ok(out)
}
