//! A serial chain of revolute joints, for any number of joints (issue 27): forward kinematics,
//! the tip's geometric Jacobian and J̇q̇, the mass matrix by the composite-rigid-body algorithm
//! and inverse dynamics by recursive Newton–Euler.
//!
//! Pinocchio's split and names: an immutable [`SerialChain`] (the model) and a [`ChainData`]
//! (the workspace, allocated once by [`SerialChain::data`]), and free functions over both
//! (`crba(model, data, q)`, `rnea(model, data, q, qd, qdd)`) that write into the data and
//! return a view of it: no heap allocation per call, so a control tick allocates nothing.
//!
//! **Conventions.** Joint coordinates are *relative*, as in every robotics library: q_i turns
//! link i about its joint axis, relative to link i − 1. Link i's frame is its joint's frame: at
//! q = 0 it sits at `origin_m` in the parent's frame, turned by `rotation`; q_i turns it about
//! `axis` (in that frame). Everything is in SI units; the world frame is the base's.
//!
//! **The recursions** (world-frame vectors, after Luh, Walker & Paul 1980; Craig, *Introduction
//! to Robotics*, §6.5; Featherstone, *Rigid Body Dynamics Algorithms*, 2008, ch. 5–6), with
//! R_i, p_i link i's orientation and origin, z_i = R_i a_i its axis and c_i its centre of mass:
//!
//! - forward: ω_i = ω_{i−1} + z_i q̇_i, ω̇_i = ω̇_{i−1} + z_i q̈_i + ω_{i−1} × z_i q̇_i,
//!   a_i = a_{i−1} + ω̇_{i−1} × (p_i − p_{i−1}) + ω_{i−1} × (ω_{i−1} × (p_i − p_{i−1})),
//!   with a_0 = −g (gravity as an upward acceleration of the base);
//! - each link: F_i = m_i (a_i + ω̇_i × r_i + ω_i × (ω_i × r_i)), r_i = c_i − p_i,
//!   N_i = I_i ω̇_i + ω_i × I_i ω_i (I_i about c_i, in world axes);
//! - backward: f_i = F_i + f_{i+1}, n_i = N_i + r_i × F_i + n_{i+1} + (p_{i+1} − p_i) × f_{i+1},
//!   τ_i = z_i · n_i (n_i about p_i).
//!
//! **CRBA**: the subtree of link i as one body (mass m_C, centre c_C, inertia I_C about c_C),
//! turned about z_i at unit acceleration, needs f = m_C z_i × (c_C − p_i) and, about p_i,
//! n = I_C z_i + (c_C − p_i) × f; then M_ji = M_ij = z_j · (n + (p_i − p_j) × f) for j ≤ i.
//!
//! **Armature** (a rotor's inertia reflected through its gear, `ChainJoint::armature_kgm2`)
//! adds J_a to M_ii and J_a q̈_i to τ_i, in [`crba`] and [`rnea`] alike, as Pinocchio does.
//!
//! **Friction** acts on each joint's own (relative) rate: D_i q̇_i + Cf_i s(q̇_i), s the sign
//! softened inside ±`coulomb_band_rad_s` ([`crate::model::soft_sign`]). [`rnea`] is the rigid
//! body alone (what Pinocchio's `rnea` computes); [`inverse_dynamics`] adds the friction.
//!
//! **The paper's arm.** [`SerialChain::dd2`] builds the 2-DOF arm of [`ArmModel`]: axes
//! along x, links hanging along −z, joint 3 at L2 down link 2. The paper's absolute angles
//! θ = (θ2, θ3) map to relative ones by q = (θ2, θ3 − θ2) ([`relative_angles`]); the paper's
//! (A5)–(A7) are then M = Tᵀ I(θ) T and τ = Tᵀ (I θ̈ + C) with θ = T q, T = [[1, 0], [1, 1]],
//! and the relative generalized forces are the motor torques (τa2, τa3) themselves — the
//! closed forms stay as the test oracle (tests/chain.rs).

use crate::model::{soft_sign, ArmModel, LinkParams};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6xX, Rotation3, Unit, Vector2, Vector3, Vector6};

/// One revolute joint and the link it turns.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    /// The joint's name (the URDF's, or `joint2`, `joint3` for the paper's arm).
    pub name: String,
    /// The joint frame's origin in the parent link's frame, m.
    pub origin_m: Vector3<f64>,
    /// The joint frame's orientation in the parent link's frame at q = 0.
    pub rotation: Rotation3<f64>,
    /// The rotation axis, in the joint frame (unit).
    pub axis: Unit<Vector3<f64>>,
    /// The link's mass, kg.
    pub mass_kg: f64,
    /// The link's centre of mass in its frame, m.
    pub com_m: Vector3<f64>,
    /// The link's inertia tensor about its centre of mass, in its frame, kg·m².
    pub inertia_com_kgm2: Matrix3<f64>,
    /// Viscous friction on the joint's rate, N·m·s/rad.
    pub viscous_nms_rad: f64,
    /// Coulomb friction, N·m.
    pub coulomb_nm: f64,
    /// The actuator's torque limit, N·m.
    pub torque_limit_nm: f64,
    /// The rotor's inertia reflected to the joint (armature: gear ratio² × rotor inertia),
    /// kg·m²: it adds to M's diagonal and to the joint's torque as J_a q̈ (as Pinocchio's and
    /// MuJoCo's `armature`, Rapier's `Multibody::armature`).
    pub armature_kgm2: f64,
}

/// The model: the joints from the base out, the tip in the last link's frame, gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct SerialChain {
    /// The joints, base first.
    pub joints: Vec<ChainJoint>,
    /// The tip point in the last link's frame, m.
    pub tip_m: Vector3<f64>,
    /// Gravity in the world frame, m/s² (e.g. (0, 0, −9.81)).
    pub gravity_m_s2: Vector3<f64>,
    /// Half-width of the ramp that replaces sgn(q̇) in the Coulomb term, rad/s (0 = pure sign).
    pub coulomb_band_rad_s: f64,
}

/// The workspace of the algorithms: every per-link quantity, the mass matrix, the torques and
/// the Jacobian, allocated once for the chain's joint count.
#[derive(Clone, Debug)]
pub struct ChainData {
    /// Each link's orientation in the world.
    pub rotation: Vec<Matrix3<f64>>,
    /// Each link's origin (its joint's position) in the world, m.
    pub origin_m: Vec<Vector3<f64>>,
    /// Each joint's axis in the world (unit).
    pub axis: Vec<Vector3<f64>>,
    /// Each link's centre of mass in the world, m.
    pub com_m: Vec<Vector3<f64>>,
    /// Each link's inertia about its centre of mass, world axes, kg·m².
    pub inertia_kgm2: Vec<Matrix3<f64>>,
    /// The tip in the world, m (after [`forward_kinematics`]).
    pub tip_m: Vector3<f64>,
    pub(crate) omega: Vec<Vector3<f64>>,
    pub(crate) omega_dot: Vec<Vector3<f64>>,
    pub(crate) accel: Vec<Vector3<f64>>,
    /// Whether link i's inertia is c 1 (each link of the paper's planar arm): then I v = c v in
    /// every frame, and ω × I ω = 0.
    isotropic: Vec<bool>,
    /// The joint torques of the last [`rnea`] or [`inverse_dynamics`], N·m.
    pub tau_nm: DVector<f64>,
    /// The mass matrix of the last [`crba`], kg·m².
    pub mass_matrix: DMatrix<f64>,
    /// The joint-torque regressor of the last [`crate::regressor::joint_torque_regressor`]:
    /// n × 10 n.
    pub regressor: DMatrix<f64>,
    /// The tip's geometric Jacobian of the last [`tip_jacobian`]: rows (v_x, v_y, v_z, ω_x,
    /// ω_y, ω_z) in world axes, the tip point's velocity and the last link's angular velocity.
    pub jacobian: Matrix6xX<f64>,
}

impl SerialChain {
    /// The number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// A workspace for this chain.
    pub fn data(&self) -> ChainData {
        let n = self.dof();
        let v = vec![Vector3::zeros(); n];
        ChainData {
            rotation: vec![Matrix3::identity(); n],
            origin_m: v.clone(),
            axis: v.clone(),
            com_m: v.clone(),
            inertia_kgm2: vec![Matrix3::zeros(); n],
            tip_m: Vector3::zeros(),
            omega: v.clone(),
            omega_dot: v.clone(),
            accel: v,
            isotropic: vec![false; n],
            tau_nm: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            regressor: DMatrix::zeros(n, 10 * n),
            jacobian: Matrix6xX::zeros(n),
        }
    }

    /// The paper's arm of `model` as a chain (module docs): axes along x, links along −z, each
    /// link's inertia about its centre of mass J0i − Mi li² about every axis (the plant's
    /// choice, `sim::plant`: only the x component acts in the plane). A one-link model gives a
    /// one-joint chain. The tip is at L3 down link 3 (L2 down link 2 alone).
    pub fn dd2(model: &ArmModel) -> Self {
        let joint = |name: &str, origin: Vector3<f64>, p: &LinkParams| {
            let centroidal = p.inertia_kgm2 - p.mass_kg * p.com_m * p.com_m;
            ChainJoint {
                name: name.to_string(),
                origin_m: origin,
                rotation: Rotation3::identity(),
                axis: Vector3::x_axis(),
                mass_kg: p.mass_kg,
                com_m: Vector3::new(0.0, 0.0, -p.com_m),
                inertia_com_kgm2: Matrix3::identity() * centroidal,
                viscous_nms_rad: p.viscous_nms_rad,
                coulomb_nm: p.coulomb_nm,
                torque_limit_nm: p.torque_limit_nm,
                armature_kgm2: 0.0,
            }
        };
        let mut joints = vec![joint("joint2", Vector3::zeros(), &model.link2)];
        let mut tip = Vector3::new(0.0, 0.0, -model.link2.length_m);
        if let Some(l3) = &model.link3 {
            joints.push(joint("joint3", tip, l3));
            tip = Vector3::new(0.0, 0.0, -l3.length_m);
        }
        Self {
            joints,
            tip_m: tip,
            gravity_m_s2: Vector3::new(0.0, 0.0, -model.gravity_m_s2),
            coulomb_band_rad_s: model.coulomb_band_rad_s,
        }
    }

    /// The paper's arm with axis 1 active (its future work; docs/paper.md §11): axis 1 vertical
    /// (+z) at `L1` below joint 2, then links 2 and 3 of `model` as in [`SerialChain::dd2`]
    /// (joint 2 at the world origin, so the tip's coordinates at q1 = 0 are the 2-DOF arm's),
    /// q = (q1, θ2, θ3 − θ2). Assumptions the paper does not print, each named:
    ///
    /// - axis 2 meets axis 1, L1 (Table 2, 0.135 m) above axis 1's bearing;
    /// - links 2 and 3 are rods of radius `rod_radius_m` about their own (long) axis, ½ M r²,
    ///   and J0i − Mi li² about the two others (the 2-DOF plant's value in its plane);
    /// - Table 3's 0.72 kg·m² is the whole arm about axis 1 identified with links 2–3 hanging
    ///   (θ2 = θ3 = 0), so link 1's own inertia about axis 1 is 0.72 less their ½ Mi r²; its
    ///   centre of mass is on axis 1, and its inertia about the horizontal axes (which never
    ///   turn it) is set equal to that.
    pub fn dd3(model: &ArmModel, link1: &LinkParams, rod_radius_m: f64) -> Self {
        let mut chain = Self::dd2(model);
        let rod = |j: &mut ChainJoint| {
            let about_rod = 0.5 * j.mass_kg * rod_radius_m * rod_radius_m;
            j.inertia_com_kgm2[(2, 2)] = about_rod;
            about_rod
        };
        let hanging: f64 = chain.joints.iter_mut().map(rod).sum();
        let own = link1.inertia_kgm2 - hanging;
        let joint1 = ChainJoint {
            name: "joint1".into(),
            origin_m: Vector3::new(0.0, 0.0, -link1.length_m),
            rotation: Rotation3::identity(),
            axis: Vector3::z_axis(),
            mass_kg: link1.mass_kg,
            com_m: Vector3::new(0.0, 0.0, link1.com_m),
            inertia_com_kgm2: Matrix3::identity() * own,
            viscous_nms_rad: link1.viscous_nms_rad,
            coulomb_nm: link1.coulomb_nm,
            torque_limit_nm: link1.torque_limit_nm,
            armature_kgm2: 0.0,
        };
        chain.joints[0].origin_m = Vector3::new(0.0, 0.0, link1.length_m);
        chain.joints.insert(0, joint1);
        chain
    }

    /// The chain's total mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.joints.iter().map(|j| j.mass_kg).sum()
    }
}

/// The 3-DOF arm's angles for the tip at `tip_m` (world x, y, z) in the paper's terms: axis 1's
/// q1 and the absolute (θ2, θ3), on the elbow branch `elbow_sign` (the sign of θ3 − θ2). The tip
/// lies in the arm's plane turned by q1 about z, (−r sin q1, r cos q1, z), so q1 = atan2(−x, y)
/// and (θ2, θ3) reach (r, z) in that plane ([`ArmModel::inverse_kinematics`]). `None` out of
/// reach.
pub fn dd3_paper_angles(
    model: &ArmModel,
    tip_m: Vector3<f64>,
    elbow_sign: f64,
) -> Option<(f64, Vector2<f64>)> {
    let q1 = (-tip_m.x).atan2(tip_m.y);
    let r = tip_m.x.hypot(tip_m.y);
    Some((
        q1,
        model.inverse_kinematics(Vector2::new(r, tip_m.z), elbow_sign)?,
    ))
}

/// [`dd3_paper_angles`] in the chain's relative coordinates q = (q1, θ2, θ3 − θ2).
pub fn dd3_inverse_kinematics(
    model: &ArmModel,
    tip_m: Vector3<f64>,
    elbow_sign: f64,
) -> Option<Vector3<f64>> {
    let (q1, th) = dd3_paper_angles(model, tip_m, elbow_sign)?;
    Some(Vector3::new(q1, th[0], th[1] - th[0]))
}

/// The paper's absolute angles (θ2, θ3) as the chain's relative ones, q = (θ2, θ3 − θ2).
pub fn relative_angles(theta: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(theta[0], theta[1] - theta[0])
}

/// The chain's relative angles q as the paper's absolute ones, θ = (q2, q2 + q3).
pub fn absolute_angles(q: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(q[0], q[0] + q[1])
}

/// Forward kinematics at `q`: every link's pose, axis, centre of mass and inertia in the
/// world, and the tip ([`ChainData::tip_m`]).
pub fn forward_kinematics(model: &SerialChain, data: &mut ChainData, q: &[f64]) {
    let mut r_prev = Matrix3::identity();
    let mut p_prev = Vector3::zeros();
    for (i, j) in model.joints.iter().enumerate() {
        let p = p_prev + r_prev * j.origin_m;
        // A joint frame aligned with its parent's (every joint of the paper's arms) skips the
        // product with the identity; a joint about a coordinate axis turns two columns.
        let frame = if *j.rotation.matrix() == Matrix3::identity() {
            r_prev
        } else {
            r_prev * j.rotation.matrix()
        };
        let r = turned(&frame, &j.axis, q[i]);
        data.rotation[i] = r;
        data.origin_m[i] = p;
        data.axis[i] = r * j.axis.into_inner();
        data.com_m[i] = p + r * j.com_m;
        // An inertia the same about every axis (each link of the paper's planar arm) is the
        // same in every frame, R (c 1) Rᵀ = c 1: no product.
        let inertia = &j.inertia_com_kgm2;
        data.isotropic[i] = is_isotropic(inertia);
        data.inertia_kgm2[i] = if data.isotropic[i] {
            *inertia
        } else {
            r * inertia * r.transpose()
        };
        r_prev = r;
        p_prev = p;
    }
    data.tip_m = p_prev + r_prev * model.tip_m;
}

/// Whether `m` is c 1 for some c.
fn is_isotropic(m: &Matrix3<f64>) -> bool {
    let c = m[(0, 0)];
    m[(1, 1)] == c
        && m[(2, 2)] == c
        && [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]
            .iter()
            .all(|&ij| m[ij] == 0.0)
}

/// `frame` turned by `angle` about `axis` (in the frame's own axes): frame · R(axis, angle).
/// About a coordinate axis only the other two columns change, by the same products and sums
/// the full product makes with R's exact zeros and ones dropped (x·1 = x, x + 0 = x): bit for
/// bit the same matrix.
fn turned(frame: &Matrix3<f64>, axis: &Unit<Vector3<f64>>, angle: f64) -> Matrix3<f64> {
    let a = axis.as_ref();
    let which = match (a.x, a.y, a.z) {
        (x, y, z) if x == 1.0 && y == 0.0 && z == 0.0 => Some((1, 2)),
        (x, y, z) if x == 0.0 && y == 1.0 && z == 0.0 => Some((2, 0)),
        (x, y, z) if x == 0.0 && y == 0.0 && z == 1.0 => Some((0, 1)),
        _ => None,
    };
    let Some((u, v)) = which.filter(|_| angle != 0.0) else {
        return frame * Rotation3::from_axis_angle(axis, angle).matrix();
    };
    let (sin, cos) = angle.sin_cos();
    let mut out = *frame;
    for row in 0..3 {
        let (fu, fv) = (frame[(row, u)], frame[(row, v)]);
        // R's column u is cos e_u + sin e_v, its column v −sin e_u + cos e_v (a sum of two
        // products is the same in either order).
        let (cu, cv) = (fu * cos + fv * sin, fu * (-sin) + fv * cos);
        out[(row, u)] = cu;
        out[(row, v)] = cv;
    }
    out
}

/// The velocity recursion with base acceleration `base_accel` (−g for dynamics, 0 for the
/// tip's J̇q̇): each link's ω, ω̇ and origin acceleration; `None` rates are zero. Kinematics must
/// be current.
pub(crate) fn velocities(
    model: &SerialChain,
    data: &mut ChainData,
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    base_accel: Vector3<f64>,
) {
    let (mut w, mut wd, mut a) = (Vector3::zeros(), Vector3::zeros(), base_accel);
    let mut p_prev = Vector3::zeros();
    for i in 0..model.dof() {
        let z = data.axis[i];
        let (rate, accel) = (qd.map_or(0.0, |v| v[i]), qdd.map_or(0.0, |v| v[i]));
        let d = data.origin_m[i] - p_prev;
        a += wd.cross(&d) + w.cross(&w.cross(&d));
        wd += z * accel + w.cross(&(z * rate));
        w += z * rate;
        data.omega[i] = w;
        data.omega_dot[i] = wd;
        data.accel[i] = a;
        p_prev = data.origin_m[i];
    }
}

/// The backward recursion: each link's force and moment (about its origin) from the tip in,
/// and τ_i = z_i · n_i into [`ChainData::tau_nm`].
fn backward(model: &SerialChain, data: &mut ChainData) {
    let n = model.dof();
    let (mut f_next, mut n_next) = (Vector3::zeros(), Vector3::zeros());
    let mut p_next = Vector3::zeros();
    for i in (0..n).rev() {
        let j = &model.joints[i];
        let (w, wd) = (data.omega[i], data.omega_dot[i]);
        let r = data.com_m[i] - data.origin_m[i];
        let inertia = data.inertia_kgm2[i];
        let f_link = j.mass_kg * (data.accel[i] + wd.cross(&r) + w.cross(&w.cross(&r)));
        let n_link = if data.isotropic[i] {
            inertia[(0, 0)] * wd
        } else {
            inertia * wd + w.cross(&(inertia * w))
        };
        let lever = if i + 1 < n {
            p_next - data.origin_m[i]
        } else {
            Vector3::zeros()
        };
        let f = f_link + f_next;
        let moment = n_link + r.cross(&f_link) + n_next + lever.cross(&f_next);
        data.tau_nm[i] = data.axis[i].dot(&moment);
        f_next = f;
        n_next = moment;
        p_next = data.origin_m[i];
    }
}

/// Recursive Newton–Euler: the joint torques τ = M(q) q̈ + C(q, q̇) q̇ + g(q) of the rigid
/// chain (no friction), into [`ChainData::tau_nm`].
pub fn rnea<'a>(
    model: &SerialChain,
    data: &'a mut ChainData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    forward_kinematics(model, data, q);
    velocities(model, data, Some(qd), Some(qdd), -model.gravity_m_s2);
    backward(model, data);
    add_armature(model, qdd, &mut data.tau_nm);
    &data.tau_nm
}

/// Each joint's armature torque J_a q̈, added to `tau` (nothing where J_a = 0).
fn add_armature(model: &SerialChain, qdd: &[f64], tau: &mut DVector<f64>) {
    for (i, j) in model.joints.iter().enumerate() {
        if j.armature_kgm2 != 0.0 {
            tau[i] += j.armature_kgm2 * qdd[i];
        }
    }
}

/// The joint friction D q̇ + Cf s(q̇), added to `tau`.
pub fn add_friction(model: &SerialChain, qd: &[f64], tau: &mut DVector<f64>) {
    for (i, j) in model.joints.iter().enumerate() {
        tau[i] +=
            j.viscous_nms_rad * qd[i] + j.coulomb_nm * soft_sign(qd[i], model.coulomb_band_rad_s);
    }
}

/// Inverse dynamics with friction: τ = M q̈ + C q̇ + g + D q̇ + Cf s(q̇), into
/// [`ChainData::tau_nm`].
pub fn inverse_dynamics<'a>(
    model: &SerialChain,
    data: &'a mut ChainData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a DVector<f64> {
    rnea(model, data, q, qd, qdd);
    add_friction(model, qd, &mut data.tau_nm);
    &data.tau_nm
}

/// The gravity torques g(q) (RNEA at rest), into [`ChainData::tau_nm`].
pub fn gravity<'a>(model: &SerialChain, data: &'a mut ChainData, q: &[f64]) -> &'a DVector<f64> {
    forward_kinematics(model, data, q);
    velocities(model, data, None, None, -model.gravity_m_s2);
    backward(model, data);
    &data.tau_nm
}

/// The composite-rigid-body algorithm: the mass matrix M(q), into [`ChainData::mass_matrix`].
pub fn crba<'a>(model: &SerialChain, data: &'a mut ChainData, q: &[f64]) -> &'a DMatrix<f64> {
    forward_kinematics(model, data, q);
    crba_on_kinematics(model, data);
    &data.mass_matrix
}

/// CRBA on the kinematics already in `data`. The subtree of links i..n turned about z_i at
/// unit acceleration needs, about p_i, n = Σ_k [I_k z_i + m_k ((r_k·r_k) z_i − r_k (r_k·z_i))]
/// with r_k = c_k − p_i (each link's inertia moved to p_i, applied to z_i: the same n as the
/// composite body's I_C z + (c_C − p_i) × f, without forming I_C), and
/// f = z_i × Σ_k m_k r_k.
fn crba_on_kinematics(model: &SerialChain, data: &mut ChainData) {
    let n = model.dof();
    for i in (0..n).rev() {
        let z = data.axis[i];
        let p = data.origin_m[i];
        let (mut moment, mut first) = (Vector3::zeros(), Vector3::zeros());
        for k in i..n {
            let m_k = model.joints[k].mass_kg;
            let r = data.com_m[k] - p;
            let i_z = if data.isotropic[k] {
                data.inertia_kgm2[k][(0, 0)] * z
            } else {
                data.inertia_kgm2[k] * z
            };
            moment += i_z + m_k * (r.dot(&r) * z - r * r.dot(&z));
            first += m_k * r;
        }
        let f = z.cross(&first);
        for j in 0..=i {
            let mji = data.axis[j].dot(&(moment + (p - data.origin_m[j]).cross(&f)));
            data.mass_matrix[(j, i)] = mji;
            data.mass_matrix[(i, j)] = mji;
        }
        let armature = model.joints[i].armature_kgm2;
        if armature != 0.0 {
            data.mass_matrix[(i, i)] += armature;
        }
    }
}

/// The tip's geometric Jacobian at `q`, into [`ChainData::jacobian`]: column i is
/// (z_i × (p_tip − p_i), z_i).
pub fn tip_jacobian<'a>(
    model: &SerialChain,
    data: &'a mut ChainData,
    q: &[f64],
) -> &'a Matrix6xX<f64> {
    forward_kinematics(model, data, q);
    jacobian_on_kinematics(model, data);
    &data.jacobian
}

/// The tip Jacobian on the kinematics already in `data`.
fn jacobian_on_kinematics(model: &SerialChain, data: &mut ChainData) {
    for i in 0..model.dof() {
        let z = data.axis[i];
        let lin = z.cross(&(data.tip_m - data.origin_m[i]));
        data.jacobian
            .fixed_view_mut::<6, 1>(0, i)
            .copy_from(&Vector6::new(lin.x, lin.y, lin.z, z.x, z.y, z.z));
    }
}

/// J̇(q, q̇) q̇: the tip point's acceleration and the last link's angular acceleration at q̈ = 0
/// (no gravity), rows as [`ChainData::jacobian`]'s.
pub fn tip_jacobian_dot_qd(
    model: &SerialChain,
    data: &mut ChainData,
    q: &[f64],
    qd: &[f64],
) -> Vector6<f64> {
    forward_kinematics(model, data, q);
    let n = model.dof();
    if n == 0 {
        return Vector6::zeros();
    }
    velocities(model, data, Some(qd), None, Vector3::zeros());
    let (w, wd) = (data.omega[n - 1], data.omega_dot[n - 1]);
    let r = data.tip_m - data.origin_m[n - 1];
    let a = data.accel[n - 1] + wd.cross(&r) + w.cross(&w.cross(&r));
    Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z)
}

/// Everything a law needs at (q, q̇) in one pass of the kinematics: M(q) into
/// [`ChainData::mass_matrix`], h = C(q, q̇) q̇ + g(q) into [`ChainData::tau_nm`], the tip
/// Jacobian into [`ChainData::jacobian`] and the tip position into [`ChainData::tip_m`];
/// returns J̇q̇. The one velocity pass (q̈ = 0, the base accelerating at −g) gives both h and
/// J̇q̇: every linear acceleration carries the same −g, so J̇q̇'s linear part is the tip's
/// acceleration + g. The same numbers as [`crba`], [`rnea`], [`tip_jacobian`] and
/// [`tip_jacobian_dot_qd`] called one by one, to rounding, at a fifth of the kinematics.
pub fn terms(model: &SerialChain, data: &mut ChainData, q: &[f64], qd: &[f64]) -> Vector6<f64> {
    forward_kinematics(model, data, q);
    crba_on_kinematics(model, data);
    jacobian_on_kinematics(model, data);
    let n = model.dof();
    velocities(model, data, Some(qd), None, -model.gravity_m_s2);
    let jdot = if n == 0 {
        Vector6::zeros()
    } else {
        let (w, wd) = (data.omega[n - 1], data.omega_dot[n - 1]);
        let r = data.tip_m - data.origin_m[n - 1];
        let a = data.accel[n - 1] + wd.cross(&r) + w.cross(&w.cross(&r)) + model.gravity_m_s2;
        Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z)
    };
    backward(model, data);
    jdot
}
