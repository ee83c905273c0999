//! Contact (when the world has `[contact]`): each link is a capsule along its axis (the last
//! one ending r_tip short of the tip) and the end effector a sphere on the last link's tip,
//! all massless (density 0: the link's mass properties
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
//! to `rates.contact_pieces`) as keep the force's change per piece, k |δ̇| h / n, under 0.1 N,
//! each with the force evaluated afresh. The bob is a
//! dynamic body (solid sphere, massless rod) on an undamped revolute multibody joint.
use crate::params::{Environment, Pendulum as PendulumParams, PendulumAxis};
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::Ball;
use rapier3d_f64::prelude::*;

/// Contacts of the padding and the compliant environment are looked for this far out, so a
/// contact that begins inside the coming step is seen at its start (see `apply_pad`).
pub const PREDICT_M: f64 = 0.01;

/// A soft contact's force may change by this much within one piece of a split step
/// (`rates.contact_pieces` is the most pieces a step is split into).
const CONTACT_FORCE_STEP_N: f64 = 0.05;

const ARM: Group = Group::GROUP_1;
const ENV: Group = Group::GROUP_2;

/// A compliant piece of the environment (fixed): shape, pose and its contact law.
struct SoftShape {
    pose: Pose,
    shape: SharedShape,
    /// Its bounding box grown by [`PREDICT_M`]: an arm collider whose box misses it is out of
    /// reach, and skips the exact query.
    reach: Aabb,
    stiffness_n_m: f64,
    damping_n_s_m: f64,
    friction: f64,
    slip_speed_m_s: f64,
}

struct Pendulum {
    body: RigidBodyHandle,
    joint: MultibodyJointHandle,
    p: PendulumParams,
    ball: Ball,
}

/// What the contact model needs of one of the arm's links: its body and its length.
#[derive(Clone, Copy, Debug)]
pub struct ArmLink {
    pub body: RigidBodyHandle,
    /// The link's far end (the next joint, or the tip) in its own frame, m: the paper's links
    /// hang along −z, (0, 0, −L).
    pub end_m: Vector,
}

#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    #[error("Rapier refused the multibody joint for {0}")]
    Joint(&'static str),
}

/// Accumulates contact forces: total, normal sum, force-weighted point, world (x, y, z).
#[derive(Clone, Copy, Default)]
pub struct ContactSum {
    pub force: [f64; 3],
    pub normal: f64,
    pub weighted_point: [f64; 3],
}

impl ContactSum {
    /// Adds `w` times `other` (the mean over the pieces of a split step).
    pub fn accumulate(&mut self, other: &ContactSum, w: f64) {
        for i in 0..3 {
            self.force[i] += w * other.force[i];
            self.weighted_point[i] += w * other.weighted_point[i];
        }
        self.normal += w * other.normal;
    }

    fn add(&mut self, f: Vector, normal_part: f64, point: Vector) {
        self.force[0] += f.x;
        self.force[1] += f.y;
        self.force[2] += f.z;
        let w = normal_part.abs();
        self.normal += w;
        self.weighted_point[0] += w * point.x;
        self.weighted_point[1] += w * point.y;
        self.weighted_point[2] += w * point.z;
    }
}

/// Everything the arm can touch, and the arm's own colliders.
#[derive(Default)]
pub struct Contacts {
    arm_colliders: Vec<ColliderHandle>,
    pendulum: Option<Pendulum>,
    soft_env: Vec<SoftShape>,
}

impl Contacts {
    /// Builds the arm's colliders on `links` (the multibody `arm`: its self-contacts are
    /// switched off) and the environment `env` in `world`.
    pub fn build(
        world: &mut PhysicsWorld,
        arm: MultibodyJointHandle,
        links: &[ArmLink],
        env: &Environment,
    ) -> Result<Self, ContactError> {
        let mut c = Contacts::default();
        let friction = env.surface.map_or(0.0, |s| s.friction);
        c.build_arm(world, arm, links, env);
        c.build_surface(world, env, friction);
        if let Some(pp) = env.pendulum {
            c.pendulum = Some(build_pendulum(world, pp)?);
        }
        Ok(c)
    }

    fn build_arm(
        &mut self,
        world: &mut PhysicsWorld,
        arm: MultibodyJointHandle,
        links: &[ArmLink],
        env: &Environment,
    ) {
        let arm_groups = InteractionGroups::new(ARM, ENV, InteractionTestMode::And);
        if let Some(c) = env.contact {
            if let Some((mb, _)) = world.multibody_joints.get_mut(arm) {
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
            let n = links.len();
            for i in 0..n {
                let ArmLink { body, end_m } = links[i];
                // A capsule from the link's joint to its far end: down −z for the paper's links
                // (built as they always were), between the two points for any other. The last
                // link's stops where the tip's sphere begins along its axis, r_tip short of the
                // tip: ended at the tip, its end cap would lie inside the sphere, touch what the
                // sphere touches and, against a compliant surface, push a second time (with
                // r_link = r_tip, the same push at the same point: the surface twice as stiff).
                let length_m = end_m.length();
                let capsule_end_m = if i + 1 == n && length_m > 0.0 {
                    end_m * ((length_m - c.tip_radius_m).max(0.0) / length_m)
                } else {
                    end_m
                };
                let e = capsule_end_m;
                let h = if e.x == 0.0 && e.y == 0.0 && e.z < 0.0 {
                    let length_m = -e.z;
                    let capsule = ColliderBuilder::capsule_z(0.5 * length_m, c.link_radius_m);
                    Some(world.insert_collider(arm_part(capsule, 0.5 * length_m), Some(body)))
                } else if e.length() > 0.0 {
                    let capsule =
                        ColliderBuilder::capsule_from_endpoints(Vector::ZERO, e, c.link_radius_m);
                    Some(world.insert_collider(arm_part(capsule, 0.0), Some(body)))
                } else {
                    None
                };
                self.arm_colliders.extend(h);
                if i + 1 == n {
                    let tip =
                        arm_part(ColliderBuilder::ball(c.tip_radius_m), 0.0).translation(end_m);
                    let h = world.insert_collider(tip, Some(body));
                    self.arm_colliders.push(h);
                }
            }
        }
    }

    fn build_surface(&mut self, world: &mut PhysicsWorld, env: &Environment, friction: f64) {
        let env_groups = InteractionGroups::new(ENV, ARM, InteractionTestMode::And);
        if let Some(sf) = env.surface {
            let ground = world.insert_body(RigidBodyBuilder::fixed());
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
                        reach: shape.compute_aabb(&Pose::new(at, rot)).loosened(PREDICT_M),
                        shape,
                        stiffness_n_m: k,
                        damping_n_s_m: c,
                        friction,
                        slip_speed_m_s: sf.slip_speed_m_s,
                    }),
                    _ => {
                        let part = env_part(ColliderBuilder::new(shape), at.y, at.z).rotation(rot);
                        world.insert_collider(part, Some(ground));
                    }
                }
            }
        }
    }

    /// The arm's colliders, with their bodies, whose bounding boxes meet `reach` (a shape's box
    /// grown by [`PREDICT_M`]): the only ones an exact query within [`PREDICT_M`] can find.
    fn in_reach<'a>(
        &'a self,
        world: &'a PhysicsWorld,
        reach: Aabb,
    ) -> impl Iterator<Item = (&'a Collider, RigidBodyHandle)> + 'a {
        self.arm_colliders.iter().filter_map(move |&ch| {
            let col = &world.colliders[ch];
            let parent = col.parent()?;
            reach
                .intersects(&col.compute_aabb())
                .then_some((col, parent))
        })
    }

    /// The padding's Kelvin–Voigt force between the bob and every arm collider, applied to both
    /// bodies for the coming step; returns its sum on the arm.
    pub fn apply_pad(&self, world: &mut PhysicsWorld) -> ContactSum {
        let mut sum = ContactSum::default();
        let Some(pd) = &self.pendulum else {
            return sum;
        };
        let (bob, k, c_damp) = (pd.body, pd.p.pad_stiffness_n_m, pd.p.pad_damping_n_s_m);
        // The coming (piece of the) step.
        let h = world.integration_parameters.dt;
        let ball = pd.ball;
        world.bodies[bob].reset_forces(false);
        let bob_pose = *world.bodies[bob].position();
        let reach = ball.compute_aabb(&bob_pose).loosened(PREDICT_M);
        let mut pushes = Vec::new();
        for (col, parent) in self.in_reach(world, reach) {
            let Ok(Some(c)) =
                query::contact(&bob_pose, &ball, col.position(), col.shape(), PREDICT_M)
            else {
                continue;
            };
            let v_arm = world.bodies[parent].velocity_at_point(c.point2);
            let v_bob = world.bodies[bob].velocity_at_point(c.point1);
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
            world.bodies[parent].add_force_at_point(f, p_arm, false);
            world.bodies[bob].add_force_at_point(-f, p_bob, false);
            sum.add(f, mag, p_arm);
        }
        sum
    }

    /// The compliant environment's Kelvin–Voigt force on every arm collider, applied for the
    /// coming step; returns its sum. Normal F_n = max(0, k δ + c δ̇); friction opposes the
    /// sliding velocity v_t with μ F_n · v_t / max(|v_t|, v_slip).
    pub fn apply_soft_env(&self, world: &mut PhysicsWorld) -> ContactSum {
        let mut sum = ContactSum::default();
        let mut pushes = Vec::new();
        for s in &self.soft_env {
            for (col, parent) in self.in_reach(world, s.reach) {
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
                let v = world.bodies[parent].velocity_at_point(c.point2);
                let depth = -c.dist - 0.5 * world.integration_parameters.dt * v.dot(n);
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
            world.bodies[parent].add_force_at_point(f, point, false);
            sum.add(f, f_n, point);
        }
        sum
    }

    /// Rapier's contact impulses on the arm over the last step, as forces.
    pub fn measure(&self, world: &PhysicsWorld) -> ContactSum {
        let mut sum = ContactSum::default();
        let h = world.integration_parameters.dt;
        for &ch in &self.arm_colliders {
            for pair in world.narrow_phase.contact_pairs_with(ch) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                // The stored impulses act on collider 1's body; collider 2's gets the opposite.
                let sign = if pair.collider1 == ch { 1.0 } else { -1.0 };
                let Some(c1) = world.colliders.get(pair.collider1) else {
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

    /// How many pieces the coming step needs so that no soft contact's force changes by more
    /// than [`CONTACT_FORCE_STEP_N`] within one: ⌈k |δ̇| h / ΔF⌉ for every arm collider within
    /// [`PREDICT_M`] of the padded bob or a compliant shape (δ̇ its closing speed), at most
    /// `most`. 1 when nothing is near.
    pub fn pieces_needed(&self, world: &PhysicsWorld, h: f64, most: usize) -> usize {
        let mut worst = 0.0_f64;
        let mut check =
            |pose: &Pose, shape: &dyn Shape, k: f64, other_v: &dyn Fn(Vector) -> Vector| {
                let reach = shape.compute_aabb(pose).loosened(PREDICT_M);
                for (col, parent) in self.in_reach(world, reach) {
                    if let Ok(Some(c)) =
                        query::contact(pose, shape, col.position(), col.shape(), PREDICT_M)
                    {
                        let v =
                            world.bodies[parent].velocity_at_point(c.point2) - other_v(c.point1);
                        worst = worst.max(k * v.dot(c.normal1).abs() * h);
                    }
                }
            };
        if let Some(p) = &self.pendulum {
            let bob = &world.bodies[p.body];
            check(bob.position(), &p.ball, p.p.pad_stiffness_n_m, &|at| {
                bob.velocity_at_point(at)
            });
        }
        for s in &self.soft_env {
            check(&s.pose, s.shape.as_ref(), s.stiffness_n_m, &|_| {
                Vector::ZERO
            });
        }
        ((worst / CONTACT_FORCE_STEP_N).ceil() as usize).clamp(1, most)
    }

    /// The pendulum's body, for the energy books.
    pub fn bob_body(&self) -> Option<RigidBodyHandle> {
        self.pendulum.as_ref().map(|p| p.body)
    }

    /// Pendulum angle from hanging and its rate (0 without a pendulum).
    pub fn pendulum_state(&self, world: &PhysicsWorld) -> (f64, f64) {
        if let Some(p) = &self.pendulum {
            if let Some((mb, id)) = world.multibody_joints.get(p.joint) {
                if let Some(link) = mb.link(id) {
                    return (
                        link.joint().coords()[3],
                        mb.generalized_velocity()[link.assembly_id()],
                    );
                }
            }
        }
        (0.0, 0.0)
    }

    /// Pendulum bob centre, (x, y, z), when there is one.
    pub fn bob_m(&self, world: &PhysicsWorld) -> Option<[f64; 3]> {
        self.pendulum.as_ref().map(|p| {
            let t = world.bodies[p.body].translation();
            [t.x, t.y, t.z]
        })
    }
}

/// The padded bob on an undamped revolute joint about a fixed pivot: about x (it swings in the
/// planar arm's y–z plane; a positive angle moves it along +y) or, `axis = "y"`, about −y (it
/// swings along x, across that plane; a positive angle moves it along +x).
fn build_pendulum(world: &mut PhysicsWorld, pp: PendulumParams) -> Result<Pendulum, ContactError> {
    let pivot = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(
        pp.pivot_x_m,
        pp.pivot_m[0],
        pp.pivot_m[1],
    )));
    let inertia = 0.4 * pp.bob_mass_kg * pp.bob_radius_m * pp.bob_radius_m;
    let bob = world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(
                pp.pivot_x_m,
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
    let axis = match pp.axis {
        PendulumAxis::X => Vector::X,
        PendulumAxis::Y => -Vector::Y,
    };
    let joint = RevoluteJointBuilder::new(axis)
        .local_anchor1(Vector::ZERO)
        .local_anchor2(Vector::new(0.0, 0.0, pp.rod_length_m));
    let jh = world
        .insert_multibody_joint(pivot, bob, joint)
        .ok_or(ContactError::Joint("pendulum"))?;
    if let Some((mb, _)) = world.multibody_joints.get_mut(jh) {
        let mut disp = vec![0.0; mb.ndofs()];
        if let Some(id) = mb.link(1).map(|l| l.assembly_id()) {
            mb.damping_mut()[id] = 0.0;
            disp[id] = pp.angle_rad;
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, true);
        mb.update_rigid_bodies(&mut world.bodies, false);
    }
    Ok(Pendulum {
        body: bob,
        joint: jh,
        p: pp,
        ball: Ball::new(pp.bob_radius_m),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Contact, Surface};

    /// A compliant surface pressed by the tip alone pushes once, at its stiffness: the last
    /// link's capsule, as thick as the tip's sphere, does not push a second time at the same
    /// point (it did when it ended at the tip: 2 k δ).
    #[test]
    fn the_tip_alone_presses_a_compliant_surface_once() {
        for (tip_radius_m, end_m) in [
            (0.01, Vector::new(0.0, 0.0, -0.1)),
            (0.01, Vector::new(0.0, 0.06, -0.08)),
        ] {
            let (k, depth_m) = (20_000.0, 0.001);
            let mut world = PhysicsWorld::new();
            // The link hangs from a fixed body so that the sphere's lowest point is `depth_m`
            // below the surface's top face (z = 0).
            let z0 = -end_m.z + tip_radius_m - depth_m;
            let body = world.insert_body(
                RigidBodyBuilder::fixed().translation(Vector::new(-end_m.x, -end_m.y, z0)),
            );
            let env = Environment {
                contact: Some(Contact {
                    tip_radius_m,
                    link_radius_m: tip_radius_m,
                }),
                surface: Some(Surface {
                    height_m: 0.0,
                    friction: 0.0,
                    length_m: 0.6,
                    y_m: 0.0,
                    stiffness_n_m: Some(k),
                    damping_n_s_m: Some(0.0),
                    slip_speed_m_s: 0.002,
                }),
                obstacle: None,
                pendulum: None,
            };
            let links = [ArmLink { body, end_m }];
            let c = Contacts::build(&mut world, MultibodyJointHandle::invalid(), &links, &env)
                .expect("contacts");
            let sum = c.apply_soft_env(&mut world);
            assert!(
                (sum.normal - k * depth_m).abs() < 1e-9 * k * depth_m,
                "normal force {} N for k δ = {} N",
                sum.normal,
                k * depth_m
            );
        }
    }
}
