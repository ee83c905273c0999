//! The paper's laws for any serial chain (issue 27): (12)/(A17) in task space, inertia shaping
//! by the estimated force, and (28) per joint, over [`crate::chain`]'s model in relative joint
//! coordinates — the same equations as [`crate::impedance`] writes for the 2-DOF arm:
//!
//!   Q = (M − JᵀM_dJ) q̈ + D q̇ + Cf s(q̇) + h(q, q̇) − JᵀM_d J̇q̇ − JᵀB_dJ q̇
//!       + JᵀM_d Ẍ0 + JᵀB_d Ẋ0 + JᵀK_d (X0 − L(q))                              (12)/(A17)
//!
//! with h = C(q, q̇) q̇ + g(q) (RNEA at q̈ = 0), M_d, B_d, K_d the diagonal target, and J, L the
//! rows of the tip's Jacobian and position on the task's axes ([`TaskAxes`]: (y, z) for the
//! planar arm, (x, y, z) for the 3-DOF one). Without the acceleration term every M_d term goes
//! and the arm keeps its own inertia. Inertia shaping commands the target's acceleration:
//!
//!   F̂ = (J Jᵀ)⁻¹ J Q̂_ext,  Ẍ_cmd = M_d⁻¹ (F̂ − B_d (Ẋ − Ẋ0) − K_d (X − X0)) + Ẍ0,
//!   q̈_cmd = J⁺ (Ẍ_cmd − J̇q̇),  J⁺ = Jᵀ (J Jᵀ)⁻¹,   Q = M q̈_cmd + D q̇ + Cf s(q̇) + h − Q̂_ext,
//!
//! which is the 2-DOF law's J⁻ᵀ and J⁻¹ where J is square.
//!
//! **A redundant arm** (more joints than task axes, N > T: the Panda's 7, the UR5's 6 for a 3-D
//! tip task) has a null space the task does not reach. Both laws then split the joint space
//! by the dynamically consistent projector (Khatib 1987): with Λ = (J M⁻¹ Jᵀ)⁻¹ the arm's
//! inertia at the tip, J̄ = M⁻¹ Jᵀ Λ, and N = I − J̄ J,
//!
//!   M q̈ = Jᵀ Λ J q̈ + Nᵀ M q̈,   J M⁻¹ Nᵀ = 0,
//!
//! so a torque Nᵀ τ moves the arm without accelerating the tip. A departure from the paper
//! (whose J is square), named here:
//!
//! - (12)'s acceleration feedback M q̈ becomes its task part Jᵀ Λ J q̈: the null space keeps the
//!   arm's own inertia, where feeding M q̈ back whole would cancel it (a loop of gain 1 on θ̈
//!   there, with nothing to hold it);
//! - inertia shaping takes F̂ = J̄ᵀ Q̂_ext, commands q̈ = J̄ (Ẍ_cmd − J̇q̇), and cancels only the
//!   task part Jᵀ F̂ of Q̂_ext (a push on the null space acts on the arm's own inertia);
//! - both add the **posture impedance** Nᵀ τ_p, τ_p = K_n (q_n − q) − B_n q̇ ([`Posture`]), so
//!   the null space settles at the posture q_n with the arm's own inertia, K_n and B_n, while
//!   the tip sees the target alone: J M⁻¹ Nᵀ τ_p = 0.
//!
//! With N = T, Jᵀ Λ J = M and J̄ = J⁻¹: the laws are the square ones, and are computed as before.
//!
//! Sizes are compile-time: N joints, T task axes, so a tick allocates nothing; the chain's
//! quantities at the state are gathered once per tick into a [`ChainState`].

use crate::chain::{terms, ChainData, SerialChain};
use crate::impedance::CartesianTarget;
use crate::model::soft_sign;
use nalgebra::{SMatrix, SVector};

/// Which of the world's axes (0 = x, 1 = y, 2 = z) the task controls, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskAxes<const T: usize>(pub [usize; T]);

impl TaskAxes<2> {
    /// The planar arm's (y, z).
    pub const PLANAR: Self = Self([1, 2]);
}

impl TaskAxes<3> {
    /// The whole tip position (x, y, z).
    pub const SPATIAL: Self = Self([0, 1, 2]);
}

/// A diagonal target impedance per task axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskTarget<const T: usize> {
    /// Target mass per axis, kg.
    pub mass_kg: SVector<f64, T>,
    /// Target damping per axis, N·s/m.
    pub damping_n_s_m: SVector<f64, T>,
    /// Target stiffness per axis, N/m.
    pub stiffness_n_m: SVector<f64, T>,
}

impl From<&CartesianTarget> for TaskTarget<2> {
    /// The paper's Cartesian target on the planar task (y, z).
    fn from(t: &CartesianTarget) -> Self {
        Self {
            mass_kg: t.mass_kg,
            damping_n_s_m: t.damping_n_s_m,
            stiffness_n_m: t.stiffness_n_m,
        }
    }
}

/// X0 and its derivatives on the task's axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskReference<const T: usize> {
    /// X0, m.
    pub x0: SVector<f64, T>,
    /// Ẋ0, m/s.
    pub xd0: SVector<f64, T>,
    /// Ẍ0, m/s².
    pub xdd0: SVector<f64, T>,
}

/// The chain's quantities at one state (q, q̇), on the task's axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainState<const N: usize, const T: usize> {
    /// M(q), kg·m².
    pub mass_matrix: SMatrix<f64, N, N>,
    /// h = C(q, q̇) q̇ + g(q), N·m.
    pub bias_nm: SVector<f64, N>,
    /// D q̇ + Cf s(q̇_c), N·m (q̇_c the rate whose sign the Coulomb term follows).
    pub friction_nm: SVector<f64, N>,
    /// The tip's Jacobian rows on the task's axes.
    pub jacobian: SMatrix<f64, T, N>,
    /// J̇q̇ on the task's axes, m/s².
    pub jdot_qd: SVector<f64, T>,
    /// The tip on the task's axes, m.
    pub tip_m: SVector<f64, T>,
    /// q̇, rad/s.
    pub qd_rad_s: SVector<f64, N>,
}

/// Gathers the chain's quantities at (q, q̇) into a [`ChainState`] (`qd_coulomb` gives the
/// Coulomb term's signs). `data` is the chain's workspace; nothing is allocated.
pub fn chain_state<const N: usize, const T: usize>(
    model: &SerialChain,
    data: &mut ChainData,
    axes: &TaskAxes<T>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qd_coulomb: &SVector<f64, N>,
) -> ChainState<N, T> {
    let jd = terms(model, data, q.as_slice(), qd.as_slice());
    let m = &data.mass_matrix;
    let mass_matrix = SMatrix::<f64, N, N>::from_fn(|i, j| m[(i, j)]);
    let bias_nm = SVector::<f64, N>::from_fn(|i, _| data.tau_nm[i]);
    let jac = &data.jacobian;
    let jacobian = SMatrix::<f64, T, N>::from_fn(|r, c| jac[(axes.0[r], c)]);
    let jdot_qd = SVector::<f64, T>::from_fn(|r, _| jd[axes.0[r]]);
    let tip_m = SVector::<f64, T>::from_fn(|r, _| data.tip_m[axes.0[r]]);
    let mut s = ChainState {
        mass_matrix,
        bias_nm,
        friction_nm: SVector::zeros(),
        jacobian,
        jdot_qd,
        tip_m,
        qd_rad_s: *qd,
    };
    set_coulomb_sign(model, &mut s, qd_coulomb);
    s
}

/// Re-signs the Coulomb term of `s` by the rates `qd_coulomb` (its viscous part stays on q̇).
pub fn set_coulomb_sign<const N: usize, const T: usize>(
    model: &SerialChain,
    s: &mut ChainState<N, T>,
    qd_coulomb: &SVector<f64, N>,
) {
    for i in 0..N {
        let j = &model.joints[i];
        s.friction_nm[i] = j.viscous_nms_rad * s.qd_rad_s[i]
            + j.coulomb_nm * soft_sign(qd_coulomb[i], model.coulomb_band_rad_s);
    }
}

/// The acceleration the model predicts at (q, q̇) for the joint torques `tau` with no external
/// force: M⁻¹ (τ − D q̇ − Cf s(q̇_c) − h) ([`chain_state`]'s quantities), by Cholesky (M is
/// symmetric positive definite); zero where it is not.
pub fn forward_dynamics<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    tau: &SVector<f64, N>,
) -> SVector<f64, N> {
    let rhs = tau - s.friction_nm - s.bias_nm;
    cholesky_solve(&s.mass_matrix, &rhs).unwrap_or_else(SVector::zeros)
}

/// Solves A x = b for a symmetric positive-definite A (A = L Lᵀ, then two triangular
/// solves), in place on the stack; `None` where A is not positive definite.
fn cholesky_solve<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    Some(cholesky_substitute(&cholesky(a)?, b))
}

/// The lower-triangular L of A = L Lᵀ for a symmetric positive-definite A; `None` where A is
/// not positive definite.
fn cholesky<const N: usize>(a: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let mut l = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let djj = d.sqrt();
        l[(j, j)] = djj;
        for i in (j + 1)..N {
            let mut v = a[(i, j)];
            for k in 0..j {
                v -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = v / djj;
        }
    }
    Some(l)
}

/// x of L Lᵀ x = b: the forward and the back substitution.
fn cholesky_substitute<const N: usize>(
    l: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut y = *b;
    for i in 0..N {
        for k in 0..i {
            y[i] -= l[(i, k)] * y[k];
        }
        y[i] /= l[(i, i)];
    }
    for i in (0..N).rev() {
        for k in (i + 1)..N {
            y[i] -= l[(k, i)] * y[k];
        }
        y[i] /= l[(i, i)];
    }
    y
}

/// A joint-space posture for a redundant arm's null space: τ_p = K_n (q_n − q) − B_n q̇, acting
/// through Nᵀ (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Posture {
    /// The posture q_n, rad (one per joint, relative coordinates).
    pub q_rad: Vec<f64>,
    /// K_n per joint, N·m/rad.
    pub stiffness_nm_rad: Vec<f64>,
    /// B_n per joint, N·m·s/rad.
    pub damping_nms_rad: Vec<f64>,
}

impl Posture {
    /// τ_p at (q, q̇) (joints past the posture's lists get none).
    pub fn torque<const N: usize>(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|i, _| {
            let k = self.stiffness_nm_rad.get(i).copied().unwrap_or(0.0);
            let b = self.damping_nms_rad.get(i).copied().unwrap_or(0.0);
            let q_n = self.q_rad.get(i).copied().unwrap_or(q[i]);
            k * (q_n - q[i]) - b * qd[i]
        })
    }
}

/// A redundant chain's split at one state (module docs): Λ = (J M⁻¹ Jᵀ)⁻¹ and J̄ = M⁻¹ Jᵀ Λ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NullSpace<const N: usize, const T: usize> {
    /// Λ, the arm's inertia at the tip on the task's axes, kg.
    pub task_inertia_kg: SMatrix<f64, T, T>,
    /// J̄, the dynamically consistent inverse of J.
    pub jbar: SMatrix<f64, N, T>,
}

impl<const N: usize, const T: usize> NullSpace<N, T> {
    /// The split at `s`; `None` where M or J M⁻¹ Jᵀ is singular.
    pub fn at(s: &ChainState<N, T>) -> Option<Self> {
        let j = &s.jacobian;
        // M⁻¹ Jᵀ, column by column on one Cholesky factor of M.
        let l = cholesky(&s.mass_matrix)?;
        let mut minv_jt = SMatrix::<f64, N, T>::zeros();
        for c in 0..T {
            minv_jt.set_column(c, &cholesky_substitute(&l, &j.row(c).transpose()));
        }
        let lambda = (j * minv_jt).try_inverse()?;
        Some(Self {
            task_inertia_kg: lambda,
            jbar: minv_jt * lambda,
        })
    }

    /// Nᵀ τ = τ − Jᵀ J̄ᵀ τ: the part of the joint torque `tau` that does not accelerate the tip.
    pub fn project(&self, s: &ChainState<N, T>, tau: &SVector<f64, N>) -> SVector<f64, N> {
        tau - s.jacobian.transpose() * (self.jbar.transpose() * tau)
    }
}

/// (12)/(A17): the joint torques for the measured (or estimated) acceleration `qdd`; on a
/// redundant chain (N > T) the acceleration feedback is its task part (module docs), and
/// [`cartesian_law_posture`] adds the posture.
pub fn cartesian_law<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    target: &TaskTarget<T>,
    acceleration_term: bool,
    qdd: &SVector<f64, N>,
    r: &TaskReference<T>,
) -> SVector<f64, N> {
    cartesian_law_posture(s, target, acceleration_term, qdd, r, None)
}

/// [`cartesian_law`] with a null-space posture torque τ_p, acting where N > T (and the split
/// is regular: where it is not, the square law's terms alone).
pub fn cartesian_law_posture<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    target: &TaskTarget<T>,
    acceleration_term: bool,
    qdd: &SVector<f64, N>,
    r: &TaskReference<T>,
    posture_nm: Option<&SVector<f64, N>>,
) -> SVector<f64, N> {
    let j = &s.jacobian;
    let jt = j.transpose();
    let b = SMatrix::<f64, T, T>::from_diagonal(&target.damping_n_s_m);
    let k = SMatrix::<f64, T, T>::from_diagonal(&target.stiffness_n_m);
    let mut out = s.friction_nm + s.bias_nm - jt * (b * (j * s.qd_rad_s))
        + jt * (b * r.xd0)
        + jt * (k * (r.x0 - s.tip_m));
    let split = if N > T { NullSpace::at(s) } else { None };
    if acceleration_term {
        let m = SMatrix::<f64, T, T>::from_diagonal(&target.mass_kg);
        let own = match &split {
            // The task part Jᵀ Λ J q̈ of M q̈ (module docs).
            Some(ns) => jt * (ns.task_inertia_kg * (j * qdd)),
            None => s.mass_matrix * qdd,
        };
        out += own - jt * (m * (j * qdd)) - jt * (m * s.jdot_qd) + jt * (m * r.xdd0);
    }
    if let (Some(ns), Some(tp)) = (&split, posture_nm) {
        out += ns.project(s, tp);
    }
    out
}

/// J⁺ = Jᵀ (J Jᵀ)⁻¹ and (J Jᵀ)⁻¹; `None` where J J ᵀ is singular.
fn pseudo_inverse<const N: usize, const T: usize>(
    j: &SMatrix<f64, T, N>,
) -> Option<(SMatrix<f64, N, T>, SMatrix<f64, T, T>)> {
    let jjt_inv = (j * j.transpose()).try_inverse()?;
    Some((j.transpose() * jjt_inv, jjt_inv))
}

/// Inertia shaping by the estimated external joint torque `q_ext` (module docs). Where J Jᵀ
/// is singular the commanded acceleration and the force are zero.
pub fn cartesian_force_law<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    target: &TaskTarget<T>,
    q_ext: &SVector<f64, N>,
    r: &TaskReference<T>,
) -> SVector<f64, N> {
    cartesian_force_law_posture(s, target, q_ext, r, None)
}

/// [`cartesian_force_law`] on a redundant chain (N > T): F̂ = J̄ᵀ Q̂_ext, q̈ = J̄ (Ẍ_cmd − J̇q̇),
/// only Jᵀ F̂ cancelled, and the posture torque τ_p through Nᵀ (module docs). Where N = T (or
/// the split is singular) it is [`cartesian_force_law`].
pub fn cartesian_force_law_posture<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    target: &TaskTarget<T>,
    q_ext: &SVector<f64, N>,
    r: &TaskReference<T>,
    posture_nm: Option<&SVector<f64, N>>,
) -> SVector<f64, N> {
    let j = &s.jacobian;
    if let Some(ns) = if N > T { NullSpace::at(s) } else { None } {
        let f_hat = ns.jbar.transpose() * q_ext;
        let qdd_cmd = ns.jbar * (target_acceleration(s, target, &f_hat, r) - s.jdot_qd);
        let mut out = s.mass_matrix * qdd_cmd + s.friction_nm + s.bias_nm - j.transpose() * f_hat;
        if let Some(tp) = posture_nm {
            out += ns.project(s, tp);
        }
        return out;
    }
    let (qdd_cmd, _) = match pseudo_inverse(j) {
        Some((pinv, jjt_inv)) => {
            let f_hat = jjt_inv * (j * q_ext);
            let acc = target_acceleration(s, target, &f_hat, r);
            (pinv * (acc - s.jdot_qd), f_hat)
        }
        None => (SVector::zeros(), SVector::zeros()),
    };
    s.mass_matrix * qdd_cmd + s.friction_nm + s.bias_nm - q_ext
}

/// The target's acceleration under the force `f_hat`: Ẍ_cmd = M_d⁻¹ (F̂ − B_d (Ẋ − Ẋ0) −
/// K_d (X − X0)) + Ẍ0, Ẋ = J q̇.
fn target_acceleration<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    target: &TaskTarget<T>,
    f_hat: &SVector<f64, T>,
    r: &TaskReference<T>,
) -> SVector<f64, T> {
    let xd = s.jacobian * s.qd_rad_s;
    (f_hat
        - target.damping_n_s_m.component_mul(&(xd - r.xd0))
        - target.stiffness_n_m.component_mul(&(s.tip_m - r.x0)))
    .component_div(&target.mass_kg)
        + r.xdd0
}

/// A diagonal joint-space target per joint: (28) for every joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSpaceTarget<const N: usize> {
    /// Target inertia per joint, kg·m².
    pub inertia_kgm2: SVector<f64, N>,
    /// Target damping per joint, N·m·s/rad.
    pub damping_nms_rad: SVector<f64, N>,
    /// Target stiffness per joint, N·m/rad.
    pub stiffness_nm_rad: SVector<f64, N>,
}

/// (28) per joint: τ = (M − M_d) q̈ + D q̇ + Cf s(q̇) + h − B_d q̇ + M_d q̈0 + B_d q̇0 + K_d (q0 − q)
/// (without the acceleration term, no M terms), for the reference (q0, q̇0, q̈0).
pub fn joint_space_law<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    q: &SVector<f64, N>,
    target: &JointSpaceTarget<N>,
    acceleration_term: bool,
    qdd: &SVector<f64, N>,
    reference: (&SVector<f64, N>, &SVector<f64, N>, &SVector<f64, N>),
) -> SVector<f64, N> {
    let (q0, qd0, qdd0) = reference;
    let mut out = s.friction_nm + s.bias_nm - target.damping_nms_rad.component_mul(&s.qd_rad_s)
        + target.damping_nms_rad.component_mul(qd0)
        + target.stiffness_nm_rad.component_mul(&(q0 - q));
    if acceleration_term {
        out += s.mass_matrix * qdd - target.inertia_kgm2.component_mul(qdd)
            + target.inertia_kgm2.component_mul(qdd0);
    }
    out
}

/// Inertia shaping in joint space by the estimated external joint force Q̂_ext ((28)'s
/// counterpart of [`cartesian_force_law`]): each joint is commanded
///
///   q̈_cmd = M_d⁻¹ (Q̂_ext − B_d (q̇ − q̇0) − K_d (q − q0)) + q̈0,
///
/// and the model turns that into torques, τ = M q̈_cmd + D q̇ + Cf s(q̇) + h − Q̂_ext. On one
/// joint it is the 1-DOF law I θ̈_cmd + Dv θ̇ + C(θ, θ̇) − τ̂_ext.
pub fn joint_space_force_law<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    q: &SVector<f64, N>,
    target: &JointSpaceTarget<N>,
    q_ext: &SVector<f64, N>,
    reference: (&SVector<f64, N>, &SVector<f64, N>, &SVector<f64, N>),
) -> SVector<f64, N> {
    let (q0, qd0, qdd0) = reference;
    let acc = (q_ext
        - target.damping_nms_rad.component_mul(&(s.qd_rad_s - qd0))
        - target.stiffness_nm_rad.component_mul(&(q - q0)))
    .component_div(&target.inertia_kgm2)
        + qdd0;
    s.mass_matrix * acc + s.friction_nm + s.bias_nm - q_ext
}
