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
//!
//! Contact (when the world has `[contact]`): each link is a capsule along its axis and the end
//! effector a sphere on the last link's tip, all massless (density 0: the link's mass properties
//! stay the world's), in collision group ARM, which meets only the environment group ENV.
//! Self-contacts of the multibody are off. The flat surface is a fixed cuboid; the semicircular
//! obstacle is a cylinder with its axis along x lying in the surface's top face, so only its
//! upper half stands out. Friction between the arm and both is the surface's coefficient.
//!
//! Rapier's contact recycling (reuse of a pair's points until it has moved 5 cm) and contact
//! clustering are off: a tip sliding over a curved bump needs fresh contact geometry each step.
//!
//! **Ground-truth contact force** on the arm: after each step, for every contact point between
//! an arm collider and the environment, Rapier's normal impulse along the manifold normal plus
//! its friction impulse (both totals over Rapier's internal substeps; the friction's world
//! direction is the one the solver keeps for warm-starting), divided by the step:
//! F = Σ (λn n + λt) / h, in world (y, z).
//!
//! **A compliant surface** (world `surface.stiffness_n_m` and `damping_n_s_m`): the surface
//! and the bump are not Rapier colliders but parry shapes with the same Kelvin–Voigt law as the
//! padding below, F_n = max(0, k δ + c δ̇), plus Coulomb friction against the sliding velocity
//! v_t, μ F_n · v_t / max(|v_t|, v_slip) (regularised below `slip_speed_m_s`). Its force is the
//! ground truth for those contacts.
//!
//! **The pendulum's padding** (tennis balls) is a Kelvin–Voigt shell rather than a Rapier
//! contact: Rapier's contact softness is a natural frequency scaled by the bodies' effective
//! mass, not a stiffness, so it cannot be given in N/m. Before each step parry's contact query
//! gives the penetration δ of every arm collider into the padded bob and its rate δ̇; the shell
//! pushes them apart with F = max(0, k δ + c δ̇) at the contact point, equal and opposite. The
//! force is held over the physics step, so it is evaluated at the step's midpoint, with the depth
//! predicted there, δ + δ̇ h/2: the impulse F·h is then right to second order in h (a force taken
//! at the step's start is first-order and, at a 2 ms step, hands over 2 % more momentum). Its
//! restitution on a fixed wall is e = exp(−πζ/√(1−ζ²)) with ζ = c / (2√(k m)). A step that
//! begins with the pad (or a compliant surface) within reach is split into as many pieces (up
//! to `rates.contact_substeps`) as keep the force's change per piece, k |δ̇| h / n, under 0.1 N,
//! each with the force evaluated afresh. The bob is a
//! dynamic body (solid sphere, massless rod) on an undamped revolute multibody joint.

use crate::config::{Body, Environment, PlantParams};
use crate::world::PendulumSpec;
use controllers::LinkParams;
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::Ball;
use rapier3d_f64::prelude::*;

/// Contacts of the padding and the compliant environment are looked for this far out, so a
/// contact that begins inside the coming step is seen at its start (see `apply_pad`).
const PREDICT_M: f64 = 0.01;

/// A soft contact's force may change by this much within one piece of a split step
/// (`rates.contact_substeps` is the most pieces a step is split into).
const CONTACT_FORCE_STEP_N: f64 = 0.05;

const ARM: Group = Group::GROUP_1;
const ENV: Group = Group::GROUP_2;

/// A known load: the body, its point's distance along the link from the joint, (Fy, Fz) in N.
pub type Load = (Body, f64, [f64; 2]);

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
    /// Total contact force on the arm over the last step (Rapier contacts + the pendulum's
    /// padding), (Fy, Fz).
    pub contact_force_n: [f64; 2],
    /// Sum of the normal components of those forces.
    pub contact_normal_n: f64,
    /// Force-weighted mean contact point, (y, z); NaN when not in contact.
    pub contact_point_m: [f64; 2],
    /// Pendulum angle from hanging, and its rate (0 without a pendulum).
    pub pendulum_angle_rad: f64,
    pub pendulum_rate_rad_s: f64,
}

/// A compliant piece of the environment (fixed): shape, pose and its contact law.
struct SoftShape {
    pose: Pose,
    shape: SharedShape,
    stiffness_n_m: f64,
    damping_n_s_m: f64,
    friction: f64,
    slip_speed_m_s: f64,
}

struct Pendulum {
    body: RigidBodyHandle,
    joint: MultibodyJointHandle,
    p: PendulumSpec,
    ball: Ball,
}

/// Accumulates contact forces: total, normal sum, force-weighted point.
#[derive(Default)]
struct ContactSum {
    force: [f64; 2],
    normal: f64,
    weighted_point: [f64; 2],
}

impl ContactSum {
    /// Adds `w` times `other` (the mean over the pieces of a split step).
    fn accumulate(&mut self, other: &ContactSum, w: f64) {
        for i in 0..2 {
            self.force[i] += w * other.force[i];
            self.weighted_point[i] += w * other.weighted_point[i];
        }
        self.normal += w * other.normal;
    }

    fn add(&mut self, f: Vector, normal_part: f64, point: Vector) {
        self.force[0] += f.y;
        self.force[1] += f.z;
        let w = normal_part.abs();
        self.normal += w;
        self.weighted_point[0] += w * point.y;
        self.weighted_point[1] += w * point.z;
    }
}

pub struct Plant {
    world: PhysicsWorld,
    links: Vec<(RigidBodyHandle, MultibodyJointHandle, LinkParams)>,
    torque_limit_nm: [f64; 2],
    state: PlantState,
    dt_s: f64,
    arm_colliders: Vec<ColliderHandle>,
    pendulum: Option<Pendulum>,
    soft_env: Vec<SoftShape>,
    /// Forces from the padding and the compliant environment over the last step.
    pad: ContactSum,
    /// Rapier's contact forces over the last step.
    rigid: ContactSum,
    /// The held actuation (applied torques, known loads), re-applied to each piece of a split
    /// step.
    actuation: ([f64; 2], Vec<Load>),
    /// Pieces a step in soft contact is split into (1 = never).
    contact_substeps: usize,
    /// Joint angles and rates at the end of each piece of the last step, with the piece's end
    /// as a fraction of the step (one entry, 1.0, for an unsplit step).
    pieces: Vec<(f64, [f64; 2], [f64; 2])>,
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
        env: &Environment,
        q0: [f64; 2],
        dt_s: f64,
        solver_iterations: usize,
        contact_substeps: usize,
    ) -> Result<Self, PlantError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -p.gravity_m_s2);
        world.integration_parameters.dt = dt_s;
        world.integration_parameters.num_solver_iterations = solver_iterations;
        // Rapier recycles a pair's contact points until it has moved 5 cm, and merges
        // manifolds into clusters: both leave stale normals and points on a sliding tip.
        world.integration_parameters.contact_recycling = false;
        world.integration_parameters.contact_clustering = false;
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
            arm_colliders: Vec::new(),
            pendulum: None,
            soft_env: Vec::new(),
            pad: ContactSum::default(),
            rigid: ContactSum::default(),
            actuation: ([0.0; 2], Vec::new()),
            contact_substeps: contact_substeps.max(1),
            pieces: Vec::new(),
        };
        plant.set_up_joints(q0);
        plant.build_environment(env)?;
        plant.state = plant.read_state(None);
        Ok(plant)
    }

    fn build_environment(&mut self, env: &Environment) -> Result<(), PlantError> {
        let arm_groups = InteractionGroups::new(ARM, ENV, InteractionTestMode::And);
        let env_groups = InteractionGroups::new(ENV, ARM, InteractionTestMode::And);
        let friction = env.surface.map_or(0.0, |s| s.friction);
        if let Some(c) = env.contact {
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(self.links[0].1) {
                mb.set_self_contacts_enabled(false);
            }
            // Massless (the link keeps the world's mass properties); friction is the
            // environment's (the lower coefficient wins).
            let arm_part = |shape: ColliderBuilder, down_m: f64| {
                shape
                    .translation(Vector::new(0.0, 0.0, -down_m))
                    .density(0.0)
                    .friction(1.0)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .collision_groups(arm_groups)
                    .solver_groups(arm_groups)
            };
            let n = self.links.len();
            for i in 0..n {
                let (body, _, lp) = self.links[i];
                let capsule = ColliderBuilder::capsule_z(0.5 * lp.length_m, c.link_radius_m);
                let h = self
                    .world
                    .insert_collider(arm_part(capsule, 0.5 * lp.length_m), Some(body));
                self.arm_colliders.push(h);
                if i + 1 == n {
                    let tip = arm_part(ColliderBuilder::ball(c.tip_radius_m), lp.length_m);
                    let h = self.world.insert_collider(tip, Some(body));
                    self.arm_colliders.push(h);
                }
            }
        }
        if let Some(sf) = env.surface {
            let ground = self.world.insert_body(RigidBodyBuilder::fixed());
            let thickness = 0.05;
            let env_part = |shape: ColliderBuilder, y_m: f64, z_m: f64| {
                shape
                    .translation(Vector::new(0.0, y_m, z_m))
                    .friction(friction)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .collision_groups(env_groups)
                    .solver_groups(env_groups)
            };
            // Parry's cylinder stands along y: turned about z it lies along x.
            let turn = Vector::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
            let mut parts = vec![(
                SharedShape::cuboid(0.1, 0.5 * sf.length_m, 0.5 * thickness),
                Vector::new(0.0, sf.y_m, sf.height_m - 0.5 * thickness),
                Vector::ZERO,
            )];
            if let Some(ob) = env.obstacle {
                parts.push((
                    SharedShape::cylinder(0.1, ob.radius_m),
                    Vector::new(0.0, ob.y_m, sf.height_m),
                    turn,
                ));
            }
            for (shape, at, rot) in parts {
                match (sf.stiffness_n_m, sf.damping_n_s_m) {
                    (Some(k), Some(c)) => self.soft_env.push(SoftShape {
                        pose: Pose::new(at, rot),
                        shape,
                        stiffness_n_m: k,
                        damping_n_s_m: c,
                        friction,
                        slip_speed_m_s: sf.slip_speed_m_s,
                    }),
                    _ => {
                        let part = env_part(ColliderBuilder::new(shape), at.y, at.z).rotation(rot);
                        self.world.insert_collider(part, Some(ground));
                    }
                }
            }
        }
        if let Some(pp) = env.pendulum {
            let pivot = self
                .world
                .insert_body(RigidBodyBuilder::fixed().translation(Vector::new(
                    0.0,
                    pp.pivot_m[0],
                    pp.pivot_m[1],
                )));
            let inertia = 0.4 * pp.bob_mass_kg * pp.bob_radius_m * pp.bob_radius_m;
            let bob = self.world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(
                        0.0,
                        pp.pivot_m[0],
                        pp.pivot_m[1] - pp.rod_length_m,
                    ))
                    .additional_mass_properties(MassProperties::new(
                        Vector::ZERO,
                        pp.bob_mass_kg,
                        Vector::new(inertia, inertia, inertia),
                    ))
                    .can_sleep(false),
            );
            let joint = RevoluteJointBuilder::new(Vector::X)
                .local_anchor1(Vector::ZERO)
                .local_anchor2(Vector::new(0.0, 0.0, pp.rod_length_m));
            let jh = self
                .world
                .insert_multibody_joint(pivot, bob, joint)
                .ok_or(PlantError::Joint("pendulum"))?;
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(jh) {
                let mut disp = vec![0.0; mb.ndofs()];
                if let Some(id) = mb.link(1).map(|l| l.assembly_id()) {
                    mb.damping_mut()[id] = 0.0;
                    disp[id] = pp.angle_rad;
                }
                mb.apply_displacements(&disp);
                mb.forward_kinematics(&self.world.bodies, true);
                mb.update_rigid_bodies(&mut self.world.bodies, false);
            }
            self.pendulum = Some(Pendulum {
                body: bob,
                joint: jh,
                p: pp,
                ball: Ball::new(pp.bob_radius_m),
            });
        }
        Ok(())
    }

    /// The padding's Kelvin–Voigt force between the bob and every arm collider, applied to both
    /// bodies for the coming step; returns its sum on the arm.
    fn apply_pad(&mut self) -> ContactSum {
        let mut sum = ContactSum::default();
        let Some(pd) = &self.pendulum else {
            return sum;
        };
        let (bob, k, c_damp) = (pd.body, pd.p.pad_stiffness_n_m, pd.p.pad_damping_n_s_m);
        // The coming (piece of the) step.
        let h = self.world.integration_parameters.dt;
        let ball = pd.ball;
        self.world.bodies[bob].reset_forces(false);
        let bob_pose = *self.world.bodies[bob].position();
        let mut pushes = Vec::new();
        for &ch in &self.arm_colliders {
            let col = &self.world.colliders[ch];
            let Some(parent) = col.parent() else { continue };
            let Ok(Some(c)) =
                query::contact(&bob_pose, &ball, col.position(), col.shape(), PREDICT_M)
            else {
                continue;
            };
            let v_arm = self.world.bodies[parent].velocity_at_point(c.point2);
            let v_bob = self.world.bodies[bob].velocity_at_point(c.point1);
            let rate = -(v_arm - v_bob).dot(c.normal1);
            let depth = -c.dist + 0.5 * h * rate;
            if depth <= 0.0 {
                continue;
            }
            let f = (k * depth + c_damp * rate).max(0.0);
            if f > 0.0 {
                pushes.push((parent, c.normal1 * f, c.point1, c.point2, f));
            }
        }
        for (parent, f, p_bob, p_arm, mag) in pushes {
            self.world.bodies[parent].add_force_at_point(f, p_arm, false);
            self.world.bodies[bob].add_force_at_point(-f, p_bob, false);
            sum.add(f, mag, p_arm);
        }
        sum
    }

    /// The compliant environment's Kelvin–Voigt force on every arm collider, applied for the
    /// coming step; returns its sum. Normal F_n = max(0, k δ + c δ̇); friction opposes the
    /// sliding velocity v_t with μ F_n · v_t / max(|v_t|, v_slip).
    fn apply_soft_env(&mut self) -> ContactSum {
        let mut sum = ContactSum::default();
        let mut pushes = Vec::new();
        for s in &self.soft_env {
            for &ch in &self.arm_colliders {
                let col = &self.world.colliders[ch];
                let Some(parent) = col.parent() else { continue };
                let Ok(Some(c)) = query::contact(
                    &s.pose,
                    s.shape.as_ref(),
                    col.position(),
                    col.shape(),
                    PREDICT_M,
                ) else {
                    continue;
                };
                let n = c.normal1;
                let v = self.world.bodies[parent].velocity_at_point(c.point2);
                let depth = -c.dist - 0.5 * self.world.integration_parameters.dt * v.dot(n);
                if depth <= 0.0 {
                    continue;
                }
                let f_n = (s.stiffness_n_m * depth - s.damping_n_s_m * v.dot(n)).max(0.0);
                if f_n <= 0.0 {
                    continue;
                }
                let v_t = v - n * v.dot(n);
                let f_t = v_t * (-s.friction * f_n / v_t.length().max(s.slip_speed_m_s));
                pushes.push((parent, n * f_n + f_t, c.point2, f_n));
            }
        }
        for (parent, f, point, f_n) in pushes {
            self.world.bodies[parent].add_force_at_point(f, point, false);
            sum.add(f, f_n, point);
        }
        sum
    }

    /// Rapier's contact impulses on the arm over the last step, as forces.
    fn measure_contacts(&self) -> ContactSum {
        let mut sum = ContactSum::default();
        let h = self.world.integration_parameters.dt;
        for &ch in &self.arm_colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(ch) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                // The stored impulses act on collider 1's body; collider 2's gets the opposite.
                let sign = if pair.collider1 == ch { 1.0 } else { -1.0 };
                let Some(c1) = self.world.colliders.get(pair.collider1) else {
                    continue;
                };
                for m in pair.manifolds() {
                    for pt in &m.points {
                        // `impulse` and `tangent_impulse` are totals over Rapier's internal
                        // substeps; the world-space tangent is the last substep's, so it gives
                        // the direction and `tangent_impulse` the size (equal with one substep).
                        let last = pt.data.warmstart_tangent_world;
                        let total_t = pt.data.tangent_impulse.norm();
                        let tangent = if last.length() > 0.0 {
                            last * (total_t / last.length())
                        } else {
                            Vector::ZERO
                        };
                        let impulse = m.data.normal * (-pt.data.impulse) + tangent;
                        let f = impulse * (sign / h);
                        let point = c1.position().transform_point(pt.local_p1);
                        sum.add(f, pt.data.impulse / h, point);
                    }
                }
            }
        }
        sum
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
        (s.joint_rad, s.joint_vel_rad_s) = self.joint_coords();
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
        if prev.is_some() {
            let rapier = &self.rigid;
            let total = [
                rapier.force[0] + self.pad.force[0],
                rapier.force[1] + self.pad.force[1],
            ];
            let w = rapier.normal + self.pad.normal;
            s.contact_force_n = total;
            s.contact_normal_n = w;
            s.contact_point_m = if w > 0.0 {
                [
                    (rapier.weighted_point[0] + self.pad.weighted_point[0]) / w,
                    (rapier.weighted_point[1] + self.pad.weighted_point[1]) / w,
                ]
            } else {
                [f64::NAN, f64::NAN]
            };
        } else {
            s.contact_point_m = [f64::NAN, f64::NAN];
        }
        if let Some(p) = &self.pendulum {
            if let Some((mb, id)) = self.world.multibody_joints.get(p.joint) {
                if let Some(link) = mb.link(id) {
                    s.pendulum_angle_rad = link.joint().coords()[3];
                    s.pendulum_rate_rad_s = mb.generalized_velocity()[link.assembly_id()];
                }
            }
        }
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

    /// Kinetic plus gravitational energy of the arm's links and the pendulum's bob, from
    /// Rapier's bodies (J).
    pub fn mechanical_energy_j(&self) -> f64 {
        let g = self.world.gravity;
        let bodies = self
            .links
            .iter()
            .map(|l| l.0)
            .chain(self.pendulum.as_ref().map(|p| p.body));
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
    pub fn input_power_w(&self, tau_applied_nm: [f64; 2], ext: &[Load]) -> f64 {
        let s = &self.state;
        let mut p: f64 = (0..self.links.len())
            .map(|i| tau_applied_nm[i] * s.joint_vel_rad_s[i])
            .sum();
        for &(body, at_m, f) in ext {
            let i = match body {
                Body::Link2 => 0,
                Body::Link3 => 1,
            };
            if let Some(&(h, _, _)) = self.links.get(i) {
                let rb = &self.world.bodies[h];
                let point = rb.position().transform_point(Vector::new(0.0, 0.0, -at_m));
                let v = rb.velocity_at_point(point);
                p += f[0] * v.y + f[1] * v.z;
            }
        }
        p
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
    pub fn actuate(&mut self, tau_cmd_nm: [f64; 2], ext: &[Load]) -> [f64; 2] {
        let tau = self.saturate(tau_cmd_nm);
        self.actuation.0 = tau;
        self.actuation.1.clear();
        self.actuation.1.extend_from_slice(ext);
        self.apply_actuation();
        tau
    }

    /// Sets the links' torques and forces to the held actuation (clearing the padding's).
    fn apply_actuation(&mut self) {
        let n = self.links.len();
        let (tau, ext) = (self.actuation.0, std::mem::take(&mut self.actuation.1));
        for i in 0..n {
            let child = tau[i];
            let reaction = if i + 1 < n { tau[i + 1] } else { 0.0 };
            let rb = &mut self.world.bodies[self.links[i].0];
            rb.reset_torques(false);
            rb.reset_forces(false);
            rb.add_torque(Vector::new(child - reaction, 0.0, 0.0), false);
        }
        for &(body, at_m, f) in &ext {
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
        self.actuation.1 = ext;
    }

    /// How many pieces the coming step needs so that no soft contact's force changes by more
    /// than [`CONTACT_FORCE_STEP_N`] within one: ⌈k |δ̇| h / ΔF⌉ for every arm collider within
    /// [`PREDICT_M`] of the padded bob or a compliant shape (δ̇ its closing speed), at most
    /// `contact_substeps`. 1 when nothing is near.
    fn pieces_needed(&self) -> usize {
        let h = self.dt_s;
        let mut worst = 0.0_f64;
        let mut check =
            |pose: &Pose, shape: &dyn Shape, k: f64, other_v: &dyn Fn(Vector) -> Vector| {
                for &ch in &self.arm_colliders {
                    let col = &self.world.colliders[ch];
                    let Some(parent) = col.parent() else { continue };
                    if let Ok(Some(c)) =
                        query::contact(pose, shape, col.position(), col.shape(), PREDICT_M)
                    {
                        let v = self.world.bodies[parent].velocity_at_point(c.point2)
                            - other_v(c.point1);
                        worst = worst.max(k * v.dot(c.normal1).abs() * h);
                    }
                }
            };
        if let Some(p) = &self.pendulum {
            let bob = &self.world.bodies[p.body];
            check(bob.position(), &p.ball, p.p.pad_stiffness_n_m, &|at| {
                bob.velocity_at_point(at)
            });
        }
        for s in &self.soft_env {
            check(&s.pose, s.shape.as_ref(), s.stiffness_n_m, &|_| {
                Vector::ZERO
            });
        }
        ((worst / CONTACT_FORCE_STEP_N).ceil() as usize).clamp(1, self.contact_substeps)
    }

    fn joint_coords(&self) -> ([f64; 2], [f64; 2]) {
        let (mut q, mut v) = ([0.0; 2], [0.0; 2]);
        if let Some((mb, _)) = self.world.multibody_joints.get(self.links[0].1) {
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

    /// The joint angles and rates at the end of each piece of the last step, with the piece's
    /// end as a fraction of the step: one entry for an ordinary step, `rates.contact_substeps`
    /// for a step split in soft contact. The encoders' edges are found piece by piece.
    pub fn pieces(&self) -> &[(f64, [f64; 2], [f64; 2])] {
        &self.pieces
    }

    /// One physics step of `dt_s` (the padding's force is set at its start). A step that starts
    /// with the padding or a compliant surface within reach is split into up to
    /// `contact_substeps` equal pieces (as many as keep each piece's force change under
    /// [`CONTACT_FORCE_STEP_N`]), each with the soft forces evaluated afresh and the actuation
    /// held; the contact forces are then the means over the pieces.
    pub fn step(&mut self) {
        let prev = self.state;
        let n = if self.contact_substeps > 1 {
            self.pieces_needed()
        } else {
            1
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
            let pad = self.apply_pad();
            let soft = self.apply_soft_env();
            soft_sum.accumulate(&pad, w);
            soft_sum.accumulate(&soft, w);
            self.world.step();
            rigid_sum.accumulate(&self.measure_contacts(), w);
            let (q, v) = self.joint_coords();
            self.pieces.push(((k + 1) as f64 * w, q, v));
        }
        self.world.integration_parameters.dt = h;
        self.pad = soft_sum;
        self.rigid = rigid_sum;
        self.state = self.read_state(Some(&prev));
    }

    /// Pendulum bob centre, (y, z), when there is one.
    pub fn bob_m(&self) -> Option<[f64; 2]> {
        self.pendulum.as_ref().map(|p| {
            let t = self.world.bodies[p.body].translation();
            [t.y, t.z]
        })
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
