//! The true plant: a `rapier3d-f64` multibody of the DD arm. **This is where torque is applied.**
//!
//! Geometry: joint axes along world x, the arm moves in the vertical y–z plane, gravity −z.
//! A revolute joint about +x rotates the downward vertical (0, 0, −1) to (0, sin θ, −cos θ), which
//! is the paper's convention: absolute angles from the hanging-down position (NOTES §2).
//!
//! - Joint 2 joins the fixed base (at the origin) to link 2; its coordinate is θ2.
//! - Joint 3 joins link 2's end (0, 0, −L2 in link 2's frame) to link 3; its coordinate is the
//!   relative angle θ3 − θ2 — what joint 3's encoder reads, since its motor sits on link 2.
//! - Each link's mass properties: mass Mi, centre of mass li down its axis, and a centroidal
//!   inertia about x of J0i − Mi li², so its inertia about its joint is the world's J0i.
//! - Rapier's per-DoF `damping` is the viscous Di and its per-DoF `frictions` (MuJoCo's
//!   frictionloss, a velocity-level constraint bounded by Cfi·dt) the Coulomb Cfi, each on that
//!   joint's own relative velocity — exactly the dissipation of NOTES §2.
//! - A motor torque τ is +τ on the child link and −τ on the parent: link 2 gets τa2 − τa3 and
//!   link 3 gets τa3, after saturation at each joint's torque limit.
//! - Bodies never sleep. Ground truth is read back from Rapier, never from a model.

use crate::config::{Body, PlantParams};
use controllers::LinkParams;
use rapier3d_f64::prelude::*;

/// The plant's state as Rapier has it after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// Joint coordinates as the encoders read them: (θ2, θ3 − θ2).
    pub joint_rad: [f64; 2],
    pub joint_vel_rad_s: [f64; 2],
    /// Absolute angles (θ2, θ3) and their rates, accelerations over the last step.
    pub q_rad: [f64; 2],
    pub qd_rad_s: [f64; 2],
    pub qdd_rad_s2: [f64; 2],
    /// Tip of the last link, (y, z), from the body pose.
    pub tip_m: [f64; 2],
    /// Elbow (joint 3), (y, z).
    pub elbow_m: [f64; 2],
}

pub struct Plant {
    world: PhysicsWorld,
    links: Vec<(RigidBodyHandle, MultibodyJointHandle, LinkParams)>,
    torque_limit_nm: [f64; 2],
    state: PlantState,
    dt_s: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error("Rapier refused the multibody joint for {0}")]
    Joint(&'static str),
}

fn link_body(p: &LinkParams, translation: Vector) -> RigidBodyBuilder {
    let centroidal = p.inertia_kgm2 - p.mass_kg * p.com_m * p.com_m;
    // Planar motion about x: only the x inertia matters; the others are set equal (positive).
    let mprops = MassProperties::new(
        Vector::new(0.0, 0.0, -p.com_m),
        p.mass_kg,
        Vector::new(centroidal, centroidal, centroidal),
    );
    RigidBodyBuilder::dynamic()
        .translation(translation)
        .additional_mass_properties(mprops)
        .linear_damping(0.0)
        .angular_damping(0.0)
        .can_sleep(false)
}

impl Plant {
    /// Builds the arm at absolute angles `q0` (θ2, θ3), at rest, stepping `dt_s` per physics step.
    pub fn new(
        p: &PlantParams,
        q0: [f64; 2],
        dt_s: f64,
        solver_iterations: usize,
    ) -> Result<Self, PlantError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -p.gravity_m_s2);
        world.integration_parameters.dt = dt_s;
        world.integration_parameters.num_solver_iterations = solver_iterations;
        let base = world.insert_body(RigidBodyBuilder::fixed());
        let l2 = world.insert_body(link_body(&p.link2, Vector::ZERO));
        let j2 = RevoluteJointBuilder::new(Vector::X)
            .local_anchor1(Vector::ZERO)
            .local_anchor2(Vector::ZERO);
        let h2 = world
            .insert_multibody_joint(base, l2, j2)
            .ok_or(PlantError::Joint("joint 2"))?;
        let mut links = vec![(l2, h2, p.link2)];
        if let Some(p3) = p.link3 {
            let elbow = Vector::new(0.0, 0.0, -p.link2.length_m);
            let l3 = world.insert_body(link_body(&p3, elbow));
            let j3 = RevoluteJointBuilder::new(Vector::X)
                .local_anchor1(elbow)
                .local_anchor2(Vector::ZERO);
            let h3 = world
                .insert_multibody_joint(l2, l3, j3)
                .ok_or(PlantError::Joint("joint 3"))?;
            links.push((l3, h3, p3));
        }
        let torque_limit_nm = [
            p.link2.torque_limit_nm,
            p.link3.map_or(0.0, |l| l.torque_limit_nm),
        ];
        let mut plant = Plant {
            world,
            links,
            torque_limit_nm,
            state: PlantState::default(),
            dt_s,
        };
        plant.set_up_joints(q0);
        plant.state = plant.read_state(None);
        Ok(plant)
    }

    /// Friction per DoF, and the initial displacement to the relative coordinates of `q0`.
    fn set_up_joints(&mut self, q0: [f64; 2]) {
        let rel = [q0[0], q0[1] - q0[0]];
        let (_, h2, _) = self.links[0];
        let Some((mb, _)) = self.world.multibody_joints.get_mut(h2) else {
            return;
        };
        let mut disp = vec![0.0; mb.ndofs()];
        let ids: Vec<usize> = (0..self.links.len())
            .filter_map(|i| mb.link(i + 1).map(|l| l.assembly_id()))
            .collect();
        for (i, &id) in ids.iter().enumerate() {
            mb.damping_mut()[id] = self.links[i].2.viscous_nms_rad;
            mb.frictions_mut()[id] = self.links[i].2.coulomb_nm;
            disp[id] = rel[i];
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, false);
    }

    fn read_state(&self, prev: Option<&PlantState>) -> PlantState {
        let mut s = PlantState::default();
        let (_, h2, _) = self.links[0];
        if let Some((mb, _)) = self.world.multibody_joints.get(h2) {
            let v = mb.generalized_velocity();
            for i in 0..self.links.len() {
                if let Some(link) = mb.link(i + 1) {
                    s.joint_rad[i] = link.joint().coords()[3];
                    s.joint_vel_rad_s[i] = v[link.assembly_id()];
                }
            }
        }
        s.q_rad = [s.joint_rad[0], s.joint_rad[0] + s.joint_rad[1]];
        s.qd_rad_s = [
            s.joint_vel_rad_s[0],
            s.joint_vel_rad_s[0] + s.joint_vel_rad_s[1],
        ];
        if let Some(p) = prev {
            for i in 0..2 {
                s.qdd_rad_s2[i] = (s.qd_rad_s[i] - p.qd_rad_s[i]) / self.dt_s;
            }
        }
        let last = self.links.len() - 1;
        let (hl, _, pl) = self.links[last];
        let tip = self.world.bodies[hl]
            .position()
            .transform_point(Vector::new(0.0, 0.0, -pl.length_m));
        s.tip_m = [tip.y, tip.z];
        let elbow = self.world.bodies[self.links[0].0]
            .position()
            .transform_point(Vector::new(0.0, 0.0, -self.links[0].2.length_m));
        s.elbow_m = [elbow.y, elbow.z];
        if self.links.len() == 1 {
            s.q_rad[1] = 0.0;
            s.qd_rad_s[1] = 0.0;
            s.qdd_rad_s2[1] = 0.0;
        }
        s
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    pub fn joints(&self) -> usize {
        self.links.len()
    }

    /// The torque each actuator delivers for command `tau_cmd_nm`: clipped at its peak torque.
    pub fn saturate(&self, tau_cmd_nm: [f64; 2]) -> [f64; 2] {
        let mut tau = [0.0; 2];
        for i in 0..self.links.len() {
            tau[i] = tau_cmd_nm[i].clamp(-self.torque_limit_nm[i], self.torque_limit_nm[i]);
        }
        tau
    }

    /// Saturates the command at each joint's limit and applies it as joint torques, with the
    /// external point forces `ext` ((body, distance along the link, (Fy, Fz))). Returns the
    /// torques applied. Both persist until the next call.
    pub fn actuate(&mut self, tau_cmd_nm: [f64; 2], ext: &[(Body, f64, [f64; 2])]) -> [f64; 2] {
        let n = self.links.len();
        let tau = self.saturate(tau_cmd_nm);
        for i in 0..n {
            let child = tau[i];
            let reaction = if i + 1 < n { tau[i + 1] } else { 0.0 };
            let rb = &mut self.world.bodies[self.links[i].0];
            rb.reset_torques(false);
            rb.reset_forces(false);
            rb.add_torque(Vector::new(child - reaction, 0.0, 0.0), false);
        }
        for &(body, at_m, f) in ext {
            let i = match body {
                Body::Link2 => 0,
                Body::Link3 => 1,
            };
            if let Some(&(h, _, _)) = self.links.get(i) {
                let rb = &mut self.world.bodies[h];
                let point = rb.position().transform_point(Vector::new(0.0, 0.0, -at_m));
                rb.add_force_at_point(Vector::new(0.0, f[0], f[1]), point, false);
            }
        }
        tau
    }

    /// One physics step of `dt_s`.
    pub fn step(&mut self) {
        let prev = self.state;
        self.world.step();
        self.state = self.read_state(Some(&prev));
    }

    /// World pose (y, z, angle about x) of each link's joint, for drawing.
    pub fn link_segments(&self) -> Vec<([f64; 2], [f64; 2])> {
        let mut out = Vec::new();
        for &(h, _, p) in &self.links {
            let pose = self.world.bodies[h].position();
            let a = pose.transform_point(Vector::ZERO);
            let b = pose.transform_point(Vector::new(0.0, 0.0, -p.length_m));
            out.push(([a.y, a.z], [b.y, b.z]));
        }
        out
    }
}
