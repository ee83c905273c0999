//! The true plant: a `rapier3d-f64` multibody of the DD arm. **This is where torque is applied.**
//!
//! Geometry: the planar joints' axes along world x, so links 2 and 3 move in the vertical y–z
//! plane while axis 1 is fixed (or at 0), gravity −z. A revolute joint about +x rotates the
//! downward vertical (0, 0, −1) to (0, sin θ, −cos θ), which is the paper's convention: absolute
//! angles from the hanging-down position (docs/paper.md §2).
//!
//! - With axis 1 active (`[arm] kind = "dd3"`), joint 1 turns link 1 about the vertical z axis
//!   from its bearing L1 below the origin, and joint 2 sits on link 1 at the origin (docs/paper.md
//!   §11); turning axis 1 by q1 turns the arm's plane about z.
//! - Joint 2 joins the base (or link 1) at the origin to link 2; its coordinate is θ2.
//! - Joint 3 joins link 2's end (0, 0, −L2 in link 2's frame) to link 3; its coordinate is the
//!   relative angle θ3 − θ2 — what joint 3's encoder reads, since its motor sits on link 2.
//! - Each link's mass properties: mass Mi, centre of mass li down its axis, and a centroidal
//!   inertia about x of J0i − Mi li², so its inertia about its joint is the world's J0i.
//! - Rapier's per-DoF `damping` is the viscous Di and its per-DoF `frictions` (MuJoCo's
//!   frictionloss, a velocity-level constraint bounded by Cfi·dt) the Coulomb Cfi, each on that
//!   joint's own relative velocity — exactly the dissipation of docs/paper.md §2.
//! - A motor torque τi about joint i's world axis zi is +τi zi on its child link and −τi zi on
//!   its parent: link i gets τi zi − τi+1 zi+1, after saturation at each joint's torque limit
//!   (for the planar arm, link 2 gets τa2 − τa3 and link 3 τa3, about x).
//! - Bodies never sleep. Ground truth is read back from Rapier, never from a model.
//!
//! Arrays per joint are [`MAX_JOINTS`] long in chain order (joint 1 first when it is active),
//! the arm's own joints first; vectors are world (x, y, z).
//!
//! What the arm touches — its colliders, the surface, the obstacle, the padded pendulum and
//! the ground-truth contact force — is built and evaluated in [`super::contact`].

use super::contact::{ArmLink, ContactError, ContactSum, Contacts};
use super::multibody::{build_arm, set_joints, MultibodyError};
use crate::channels::Segment;
use crate::params::{Body, Environment, ExternalForce, PlantParams, MAX_JOINTS};
use rapier3d_f64::prelude::*;

/// A known load on the arm: the body, its point's distance along the link from the joint, and
/// the force (Fy, Fz) in N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    pub body: Body,
    pub at_m: f64,
    pub force_n: [f64; 2],
}

/// The world's applied forces at `t_s`, as the plant takes them. Written into `out` (cleared
/// first), so the step loop allocates nothing.
pub fn loads_at(forces: &[ExternalForce], t_s: f64, out: &mut Vec<Load>) {
    out.clear();
    out.extend(forces.iter().map(|l| Load {
        body: l.body,
        at_m: l.at_m,
        force_n: l.at(t_s),
    }));
}

/// Below this relative rate a joint with stiction counts as at rest (held by its break-away
/// torque): a thousandth of one encoder pulse (7.85e-4 rad) per millisecond, far below any
/// motion the controller can see.
const STICK_RAD_S: f64 = 7.85e-4;

/// One link of the arm: its body, the joint that carries it, its parameters, and the joint's
/// axis in the link's own frame.
#[derive(Clone, Copy, Debug)]
pub struct Link {
    pub body: RigidBodyHandle,
    pub joint: MultibodyJointHandle,
    /// The joint's sliding Coulomb friction, N·m (what stiction falls back to when it slides).
    pub coulomb_nm: f64,
    /// The joint's armature (rotor inertia reflected to it), kg·m².
    pub armature_kgm2: f64,
    pub axis: Vector,
    /// The link's far end in its own frame: the next joint's origin, or the tip for the last.
    pub end_m: Vector,
}

/// One value per joint, chain order.
pub type Joints<T> = [T; MAX_JOINTS];

/// The end of one piece of a physics step (a step split near soft contact has several): where
/// it ends as a fraction of the step, and the relative joint angles and rates there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    pub end_frac: f64,
    pub q_rel_rad: Joints<f64>,
    pub qd_rel_rad_s: Joints<f64>,
}

/// The plant's state as Rapier has it after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// Relative joint coordinates, as the encoders read them: (θ2, θ3 − θ2), after q1 when axis
    /// 1 is active; and their rates.
    pub q_rel_rad: Joints<f64>,
    pub qd_rel_rad_s: Joints<f64>,
    /// The paper's angles: q1, then the absolute (θ2, θ3); their rates, and their accelerations
    /// over the last step.
    pub q_abs_rad: Joints<f64>,
    pub qd_abs_rad_s: Joints<f64>,
    pub qdd_abs_rad_s2: Joints<f64>,
    /// Tip of the last link, (x, y, z), from the body pose.
    pub tip_m: [f64; 3],
    /// Total contact force on the arm over the last step (Rapier contacts + the pendulum's
    /// padding), (Fx, Fy, Fz).
    pub contact_force_n: [f64; 3],
    /// Sum of the normal components of those forces.
    pub contact_normal_n: f64,
    /// Force-weighted mean contact point, (x, y, z); NaN when not in contact.
    pub contact_point_m: [f64; 3],
    /// Pendulum angle from hanging, and its rate (0 without a pendulum).
    pub pendulum_angle_rad: f64,
    pub pendulum_rate_rad_s: f64,
}

pub struct Plant {
    world: PhysicsWorld,
    links: Vec<Link>,
    /// Where link 2 is in `links` (1 when axis 1 is active): the world's loads name links 2
    /// and 3.
    planar_offset: usize,
    /// True when every joint turns about world x (the planar arm): torques are applied about
    /// x without turning each axis into the world.
    planar: bool,
    /// The paper's arm (its absolute angles recorded), not a URDF's.
    paper: bool,
    torque_limit_nm: Joints<f64>,
    /// Each joint's range (lower, upper) as its encoder reads it (the watchdog's bound).
    range_rad: Joints<[f64; 2]>,
    state: PlantState,
    dt_s: f64,
    contacts: Contacts,
    /// Forces from the padding and the compliant environment over the last step.
    pad: ContactSum,
    /// Rapier's contact forces over the last step.
    rigid: ContactSum,
    /// The held actuation (applied torques, known loads), re-applied to each piece of a split
    /// step.
    torque_nm: Joints<f64>,
    loads: Vec<Load>,
    /// The most pieces a step in soft contact is split into (1 = never).
    contact_pieces: usize,
    /// Rapier's substeps per physics step (`rates.solver_substeps`).
    solver_substeps: usize,
    /// The pieces the coming step was planned with ([`Plant::plan_step`]).
    planned_pieces: Option<usize>,
    /// The end of each piece of the last step (one for an unsplit step).
    pieces: Vec<Piece>,
    /// Stiction per joint: the break-away torque, where it is above the sliding friction.
    breakaway_nm: Joints<Option<f64>>,
}

/// Why the Rapier plant could not be built.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// Rapier refused the arm's multibody ([`MultibodyError`]).
    #[error(transparent)]
    Multibody(#[from] MultibodyError),
    /// A contact shape is impossible.
    #[error(transparent)]
    Contact(#[from] ContactError),
}

impl Plant {
    /// Builds the arm at joint coordinates `q0_rad` (chain order, relative: as the encoders
    /// read them), at rest, stepping `dt_s` per physics step in `solver_substeps` Rapier
    /// substeps, a step near soft contact split into at most `contact_pieces`.
    pub fn new(
        p: &PlantParams,
        env: &Environment,
        q0_rad: &[f64],
        dt_s: f64,
        solver_substeps: usize,
        contact_pieces: usize,
    ) -> Result<Self, PlantError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -p.gravity_m_s2);
        world.integration_parameters.dt = dt_s;
        world.integration_parameters.num_solver_iterations = solver_substeps;
        // Rapier recycles a pair's contact points until it has moved 5 cm, and merges
        // manifolds into clusters: both leave stale normals and points on a sliding tip.
        world.integration_parameters.contact_recycling = false;
        world.integration_parameters.contact_clustering = false;
        let base = world.insert_body(RigidBodyBuilder::fixed());
        // The arm from its chain description (`sim::multibody`), the one the model also has.
        let chain = p.chain();
        let arm = build_arm(&mut world, base, &chain)?;
        let xyz = |v: &nalgebra::Vector3<f64>| Vector::new(v.x, v.y, v.z);
        let links: Vec<Link> = arm
            .bodies
            .iter()
            .zip(&arm.joints)
            .zip(&chain.joints)
            .enumerate()
            .map(|(i, ((&body, &joint), j))| Link {
                body,
                joint,
                coulomb_nm: j.coulomb_nm,
                armature_kgm2: j.armature_kgm2,
                axis: xyz(&j.axis),
                end_m: chain
                    .joints
                    .get(i + 1)
                    .map_or(xyz(&chain.tip_m), |next| xyz(&next.origin_m)),
            })
            .collect();
        let planar = links.iter().all(|l| l.axis == Vector::X);
        // The paper's links 2 and 3 carry the colliders (link 1 is the column on axis 1); every
        // link of a URDF arm does.
        let collide_from = if p.paper_arm() {
            2 - p.first_joint()
        } else {
            0
        };
        let mut plant = Plant {
            world,
            links,
            paper: p.paper_arm(),
            planar_offset: 2 - p.first_joint(),
            planar,
            torque_limit_nm: p.chain_torque_limits_nm(),
            range_rad: p.chain_ranges_rad(),
            state: PlantState::default(),
            dt_s,
            contacts: Contacts::default(),
            pad: ContactSum::default(),
            rigid: ContactSum::default(),
            torque_nm: [0.0; MAX_JOINTS],
            loads: Vec::new(),
            contact_pieces: contact_pieces.max(1),
            solver_substeps: solver_substeps.max(1),
            planned_pieces: None,
            pieces: Vec::new(),
            breakaway_nm: p.chain_breakaway_nm(),
        };
        set_joints(&mut plant.world, &arm, &chain, q0_rad);
        let arm: Vec<ArmLink> = plant.links[collide_from..]
            .iter()
            .map(|l| ArmLink {
                body: l.body,
                end_m: l.end_m,
            })
            .collect();
        plant.contacts = Contacts::build(&mut plant.world, plant.links[0].joint, &arm, env)?;
        plant.state = plant.read_state(None);
        Ok(plant)
    }

    fn read_state(&self, prev: Option<&PlantState>) -> PlantState {
        let mut s = PlantState::default();
        (s.q_rel_rad, s.qd_rel_rad_s) = self.joint_coords();
        (s.q_abs_rad, s.qd_abs_rad_s) = (s.q_rel_rad, s.qd_rel_rad_s);
        // θ3 = θ2 + (θ3 − θ2): joint 3's absolute angle, when there is a joint 3 (the paper's
        // arms; a URDF arm's angles are its joint coordinates).
        let j3 = self.planar_offset + 1;
        if self.paper && j3 < self.links.len() {
            s.q_abs_rad[j3] += s.q_rel_rad[j3 - 1];
            s.qd_abs_rad_s[j3] += s.qd_rel_rad_s[j3 - 1];
        }
        if let Some(p) = prev {
            for i in 0..self.links.len() {
                s.qdd_abs_rad_s2[i] = (s.qd_abs_rad_s[i] - p.qd_abs_rad_s[i]) / self.dt_s;
            }
        }
        let last = self.links[self.links.len() - 1];
        let tip = self.world.bodies[last.body]
            .position()
            .transform_point(last.end_m);
        s.tip_m = [tip.x, tip.y, tip.z];
        s.contact_point_m = [f64::NAN; 3];
        if prev.is_some() {
            let (rapier, pad) = (&self.rigid, &self.pad);
            let w = rapier.normal + pad.normal;
            s.contact_force_n = [0, 1, 2].map(|i| rapier.force[i] + pad.force[i]);
            s.contact_normal_n = w;
            if w > 0.0 {
                s.contact_point_m =
                    [0, 1, 2].map(|i| (rapier.weighted_point[i] + pad.weighted_point[i]) / w);
            }
        }
        (s.pendulum_angle_rad, s.pendulum_rate_rad_s) = self.contacts.pendulum_state(&self.world);
        s
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    pub fn joints(&self) -> usize {
        self.links.len()
    }

    /// Each joint's range (lower, upper) as its encoder reads it, rad (`plant.joint_range_rad`,
    /// `arm.joint1_range_rad`, a URDF's limits).
    pub fn range_rad(&self) -> &Joints<[f64; 2]> {
        &self.range_rad
    }

    /// The paper's number of the first joint: 1 when axis 1 is active, else 2.
    pub fn first_joint(&self) -> usize {
        2 - self.planar_offset
    }

    /// The tip as the fault messages give it: (y, z) for the planar arm, (x, y, z) else.
    pub fn tip_for_words(&self) -> Vec<f64> {
        let t = &self.state.tip_m;
        if self.planar_offset == 0 {
            t[1..].to_vec()
        } else {
            t.to_vec()
        }
    }

    /// The link a world load names (links 2 and 3 of the paper).
    fn load_link(&self, body: Body) -> Option<&Link> {
        self.links.get(self.planar_offset + body.index())
    }

    /// Kinetic plus gravitational energy of the arm's links and the pendulum's bob, from
    /// Rapier's bodies, and the rotors' ½ J_a q̇² of the joints with an armature (J).
    pub fn mechanical_energy_j(&self) -> f64 {
        let bodies = self.bodies_energy_j();
        if self.links.iter().all(|l| l.armature_kgm2 == 0.0) {
            return bodies;
        }
        let (_, rate) = self.joint_coords();
        let rotors: f64 = self
            .links
            .iter()
            .zip(rate)
            .map(|(l, v)| 0.5 * l.armature_kgm2 * v * v)
            .sum();
        bodies + rotors
    }

    /// Kinetic plus gravitational energy of Rapier's bodies: the links and the bob (J).
    fn bodies_energy_j(&self) -> f64 {
        let g = self.world.gravity;
        let bodies = self
            .links
            .iter()
            .map(|l| l.body)
            .chain(self.contacts.bob_body());
        bodies
            .map(|h| {
                let rb = &self.world.bodies[h];
                let com = rb.mass_properties().world_com;
                rb.kinetic_energy() - rb.mass() * g.dot(com)
            })
            .sum()
    }

    /// Power the motors (applied torques on the joints' own velocities) and the world's known
    /// loads put into the arm now (W).
    pub fn input_power_w(&self, tau_applied_nm: Joints<f64>, ext: &[Load]) -> f64 {
        let s = &self.state;
        let mut p: f64 = (0..self.links.len())
            .map(|i| tau_applied_nm[i] * s.qd_rel_rad_s[i])
            .sum();
        for load in ext {
            if let Some(link) = self.load_link(load.body) {
                let rb = &self.world.bodies[link.body];
                let point = rb
                    .position()
                    .transform_point(Vector::new(0.0, 0.0, -load.at_m));
                let f = load.force_n;
                let v = rb.velocity_at_point(point);
                p += f[0] * v.y + f[1] * v.z;
            }
        }
        p
    }

    /// The torque each actuator delivers for command `tau_cmd_nm`: clipped at its peak torque.
    /// The schedule calls this once per control tick (the command is held until the next).
    pub fn saturate(&self, tau_cmd_nm: Joints<f64>) -> Joints<f64> {
        let mut tau = [0.0; MAX_JOINTS];
        for i in 0..self.links.len() {
            tau[i] = tau_cmd_nm[i].clamp(-self.torque_limit_nm[i], self.torque_limit_nm[i]);
        }
        tau
    }

    /// **Applies the torque**: `tau_applied_nm` (already saturated, [`Plant::saturate`]) as
    /// joint torques, with the known loads `ext`. Both persist until the next call.
    pub fn actuate(&mut self, tau_applied_nm: Joints<f64>, ext: &[Load]) {
        self.torque_nm = tau_applied_nm;
        self.loads.clear();
        self.loads.extend_from_slice(ext);
        self.apply_actuation();
    }

    /// Sets the links' torques and forces to the held actuation (clearing the padding's).
    fn apply_actuation(&mut self) {
        let n = self.links.len();
        let tau = self.torque_nm;
        // Each joint's axis in the world (its child link's frame turns it).
        let mut axes = [Vector::X; MAX_JOINTS];
        if !self.planar {
            for (a, l) in axes.iter_mut().zip(&self.links) {
                *a = self.world.bodies[l.body].rotation() * l.axis;
            }
        }
        for i in 0..n {
            let child = tau[i];
            let reaction = if i + 1 < n { tau[i + 1] } else { 0.0 };
            let torque = if self.planar {
                Vector::new(child - reaction, 0.0, 0.0)
            } else {
                axes[i] * child - axes[(i + 1).min(n - 1)] * reaction
            };
            let rb = &mut self.world.bodies[self.links[i].body];
            rb.reset_torques(false);
            rb.reset_forces(false);
            rb.add_torque(torque, false);
        }
        for load in &self.loads {
            if let Some(&link) = self.links.get(self.planar_offset + load.body.index()) {
                let rb = &mut self.world.bodies[link.body];
                let point = rb
                    .position()
                    .transform_point(Vector::new(0.0, 0.0, -load.at_m));
                let f = load.force_n;
                rb.add_force_at_point(Vector::new(0.0, f[0], f[1]), point, false);
            }
        }
    }

    fn joint_coords(&self) -> (Joints<f64>, Joints<f64>) {
        let (mut q, mut v) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
        if let Some((mb, _)) = self.world.multibody_joints.get(self.links[0].joint) {
            let vel = mb.generalized_velocity();
            for i in 0..self.links.len() {
                if let Some(link) = mb.link(i + 1) {
                    q[i] = link.joint().coords()[3];
                    v[i] = vel[link.assembly_id()];
                }
            }
        }
        (q, v)
    }

    /// The end of each piece of the last step: one for an ordinary step, up to
    /// `rates.contact_pieces` for a step split near soft contact. The encoders' edges are found
    /// piece by piece.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    fn pieces_needed(&self) -> usize {
        if self.contact_pieces > 1 {
            self.contacts
                .pieces_needed(&self.world, self.dt_s, self.contact_pieces)
        } else {
            1
        }
    }

    /// Plans the coming step: how many pieces it is split into, and so how many impulses
    /// Rapier spreads the held torque over, `pieces × solver_substeps`, equally spaced from the
    /// step's start. Each is the semi-implicit (symplectic) Euler update v += h_i a, x += h_i v,
    /// which applies its impulse at its sub-step's start: the torque it stands for should be
    /// centred there, so the held torque is the actuator's mean over the step shifted back by
    /// half a sub-step (see `sim::schedule`). Returns that sub-step count.
    pub fn plan_step(&mut self) -> usize {
        let n = self.pieces_needed();
        self.planned_pieces = Some(n);
        n * self.solver_substeps
    }

    /// One physics step of `dt_s` (the padding's force is set at its start). A step that starts
    /// with the padding or a compliant surface within reach is split into up to
    /// `contact_pieces` equal pieces (as many as keep each piece's soft-contact force change
    /// under 0.05 N, see [`Contacts::pieces_needed`]), each with the soft forces evaluated afresh and the actuation
    /// held; the contact forces are then the means over the pieces.
    pub fn step(&mut self) {
        let prev = self.state;
        let n = match self.planned_pieces.take() {
            Some(n) => n,
            None => self.pieces_needed(),
        };
        let h = self.dt_s;
        let w = 1.0 / n as f64;
        self.world.integration_parameters.dt = h * w;
        let (mut soft_sum, mut rigid_sum) = (ContactSum::default(), ContactSum::default());
        self.pieces.clear();
        for k in 0..n {
            if k > 0 {
                self.apply_actuation();
            }
            self.set_dry_friction();
            let pad = self.contacts.apply_pad(&mut self.world);
            let soft = self.contacts.apply_soft_env(&mut self.world);
            soft_sum.accumulate(&pad, w);
            soft_sum.accumulate(&soft, w);
            self.world.step();
            rigid_sum.accumulate(&self.contacts.measure(&self.world), w);
            let (q, v) = self.joint_coords();
            self.pieces.push(Piece {
                end_frac: (k + 1) as f64 * w,
                q_rel_rad: q,
                qd_rel_rad_s: v,
            });
        }
        self.world.integration_parameters.dt = h;
        self.pad = soft_sum;
        self.rigid = rigid_sum;
        self.state = self.read_state(Some(&prev));
    }

    /// Stiction: a joint at rest (|relative rate| under [`STICK_RAD_S`]) is held by its
    /// break-away torque, a moving one by its sliding Coulomb friction. Rapier's per-DoF dry
    /// friction is a velocity-level constraint bounded by friction × step, so the bound set here
    /// is the largest torque the joint's friction can hold during the coming step. Does
    /// nothing for joints without a break-away value (the friction stays the sliding one).
    fn set_dry_friction(&mut self) {
        if self.breakaway_nm.iter().all(Option::is_none) {
            return;
        }
        let (_, rate) = self.joint_coords();
        let Some((mb, _)) = self.world.multibody_joints.get_mut(self.links[0].joint) else {
            return;
        };
        for (i, link) in self.links.iter().enumerate() {
            let (Some(breakaway), Some(id)) = (
                self.breakaway_nm[i],
                mb.link(i + 1).map(|l| l.assembly_id()),
            ) else {
                continue;
            };
            mb.frictions_mut()[id] = if rate[i].abs() < STICK_RAD_S {
                breakaway
            } else {
                link.coulomb_nm
            };
        }
    }

    /// Pendulum bob centre, (x, y, z), when there is one.
    pub fn bob_m(&self) -> Option<[f64; 3]> {
        self.contacts.bob_m(&self.world)
    }

    /// Each link in the world, from its joint to the next joint (the last to the tip), for
    /// drawing.
    pub fn link_segments(&self) -> Vec<Segment> {
        let at = |l: &Link| {
            self.world.bodies[l.body]
                .position()
                .transform_point(Vector::ZERO)
        };
        let xyz = |v: Vector| [v.x, v.y, v.z];
        let tip = self.state.tip_m;
        self.links
            .iter()
            .enumerate()
            .map(|(i, l)| Segment {
                from_m: xyz(at(l)),
                to_m: self.links.get(i + 1).map_or(tip, |next| xyz(at(next))),
            })
            .collect()
    }
}
