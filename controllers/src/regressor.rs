//! The joint-torque regressor of a serial chain (issue 38): the rigid-body torques are linear in
//! each link's ten standard inertial parameters, τ = Y(q, q̇, q̈) π, which is what an
//! identification fits.
//!
//! **Parameters**, in Pinocchio's order and frame (`pinocchio.computeJointTorqueRegressor`,
//! `Inertia.toDynamicParameters`): for link i, in its own frame (its joint's frame, as
//! [`crate::chain`]),
//! π_i = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz),
//! with c the centre of mass and I the inertia about the frame's *origin*, I = I_c + m (|c|² 1 −
//! c cᵀ) ([`standard_parameters`]).
//!
//! **The regressor** ([`joint_torque_regressor`]) is [`crate::chain::rnea`]'s recursion with each
//! link's wrench written linear in π_i. With R_i, p_i, ω_i, ω̇_i and a_i (the origin's
//! acceleration, gravity included) from the forward pass, h_i = m c (link frame) and ι_i the six
//! inertia entries, link i's force and its moment about p_i are
//!
//! - F_i = a_i m + (S(ω̇_i) + S(ω_i)²) R_i h_i,
//! - N_i = R_i (L(ω̇ᵢˡ) + S(ωᵢˡ) L(ωᵢˡ)) ι_i − S(a_i) R_i h_i,
//!
//! where S(v) is the cross-product matrix, ωˡ = Rᵀ ω the rate in the link's frame, and L(v) the
//! 3 × 6 matrix with I v = L(v) ι. Joint j carries every link outboard of it:
//! τ_j = z_jᵀ Σ_{i ≥ j} (N_i + S(p_i − p_j) F_i), so Y's block (j, i) is z_jᵀ [N_i | F_i]'s
//! columns moved to p_j, and zero for i < j. Friction is not in it (it is per joint, fitted
//! beside π).

use crate::chain::{forward_kinematics, velocities, ChainData, SerialChain};
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};

/// Standard inertial parameters per link.
pub const PARAMS_PER_LINK: usize = 10;

/// L(v): the 3 × 6 matrix with I v = L(v) (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz) for a symmetric I.
fn inertia_map(v: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::new(
        v.x, v.y, 0.0, v.z, 0.0, 0.0, //
        0.0, v.x, v.y, 0.0, v.z, 0.0, //
        0.0, 0.0, 0.0, v.x, v.y, v.z,
    )
}

/// The chain's standard parameters π (10 per link, base first), in the order above.
pub fn standard_parameters(model: &SerialChain) -> DVector<f64> {
    let mut pi = DVector::zeros(PARAMS_PER_LINK * model.dof());
    for (i, j) in model.joints.iter().enumerate() {
        let (m, c) = (j.mass_kg, j.com_m);
        let origin = j.inertia_com_kgm2 + m * (c.dot(&c) * Matrix3::identity() - c * c.transpose());
        let values = [
            m,
            m * c.x,
            m * c.y,
            m * c.z,
            origin[(0, 0)],
            origin[(0, 1)],
            origin[(1, 1)],
            origin[(0, 2)],
            origin[(1, 2)],
            origin[(2, 2)],
        ];
        for (k, v) in values.into_iter().enumerate() {
            pi[PARAMS_PER_LINK * i + k] = v;
        }
    }
    pi
}

/// Y(q, q̇, q̈), n × 10 n, into [`ChainData::regressor`]: Y π is [`crate::chain::rnea`] for the
/// chain's own π ([`standard_parameters`]).
pub fn joint_torque_regressor<'a>(
    model: &SerialChain,
    data: &'a mut ChainData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> &'a DMatrix<f64> {
    forward_kinematics(model, data, q);
    velocities(model, data, Some(qd), Some(qdd), -model.gravity_m_s2);
    data.regressor.fill(0.0);
    for i in 0..model.dof() {
        let r = data.rotation[i];
        let (w, wd, a) = (data.omega[i], data.omega_dot[i], data.accel[i]);
        let (wl, wdl) = (r.transpose() * w, r.transpose() * wd);
        let sw = w.cross_matrix();
        // Link i's force and moment per unit of each parameter: columns m, h (3), ι (6).
        let mut force = SMatrix::<f64, 3, 10>::zeros();
        let mut moment = SMatrix::<f64, 3, 10>::zeros();
        force.set_column(0, &a);
        force
            .fixed_view_mut::<3, 3>(0, 1)
            .copy_from(&((wd.cross_matrix() + sw * sw) * r));
        moment
            .fixed_view_mut::<3, 3>(0, 1)
            .copy_from(&(-a.cross_matrix() * r));
        moment
            .fixed_view_mut::<3, 6>(0, 4)
            .copy_from(&(r * (inertia_map(&wdl) + wl.cross_matrix() * inertia_map(&wl))));
        for j in 0..=i {
            let lever = data.origin_m[i] - data.origin_m[j];
            let about_j = moment + lever.cross_matrix() * force;
            let row = data.axis[j].transpose() * about_j;
            data.regressor
                .view_mut((j, PARAMS_PER_LINK * i), (1, PARAMS_PER_LINK))
                .copy_from(&row);
        }
    }
    &data.regressor
}

/// `row(q, q̇, q̈)` (n × `cols`) stacked over `states` random states drawn with `seed`: q within
/// ±π, q̇ within ±3 rad/s, q̈ within ±10 rad/s², each state's n draws in that order.
fn stacked(
    model: &SerialChain,
    states: usize,
    seed: u64,
    cols: usize,
    mut row: impl FnMut(&mut ChainData, &[f64], &[f64], &[f64]) -> DMatrix<f64>,
) -> DMatrix<f64> {
    let n = model.dof();
    let mut data = model.data();
    let mut rng = crate::seeded::Uniform(seed);
    let mut w = DMatrix::zeros(states * n, cols);
    for k in 0..states {
        let mut draw = |lo: f64, hi: f64| (0..n).map(|_| rng.next(lo, hi)).collect::<Vec<_>>();
        let (q, qd, qdd) = (
            draw(-std::f64::consts::PI, std::f64::consts::PI),
            draw(-3.0, 3.0),
            draw(-10.0, 10.0),
        );
        w.view_mut((k * n, 0), (n, cols))
            .copy_from(&row(&mut data, &q, &qd, &qdd));
    }
    w
}

/// The base parameters of a chain (Gautier 1990): the combinations of π that the torques
/// depend on. Some standard parameters never reach a torque (link 1's inertia about axes
/// other than its joint's) and others only in fixed sums (a link's mass and the next link's
/// first moment along a shared axis), so Y has fewer independent columns than 10 n. A
/// column-pivoted QR of Y stacked over random states, W P = Q R, picks r independent columns I
/// (the first r pivots, |R_kk| above 1e-10 |R_11|) and writes the others as W_D = W_I β with
/// β = R_II⁻¹ R_ID; then Y π = Y_I π_b for π_b = π_I + β π_D at every state.
#[derive(Clone, Debug)]
pub struct BaseParameters {
    /// The independent columns of Y (indices into π), in pivot order.
    pub independent: Vec<usize>,
    /// The other columns.
    pub dependent: Vec<usize>,
    /// How each dependent column is made of the independent ones: r × (10 n − r).
    pub beta: DMatrix<f64>,
}

/// |R_kk| below this share of |R_11| counts as zero. The gap is wide: W's structural zeros come
/// out at rounding (singular values 1e-16 of σ₁), its smallest true singular values at 0.13 σ₁
/// on a general 4-joint chain and 0.36 σ₁ on the paper's arm (controllers/tests/chain.rs
/// prints them), 7.3e-2 σ₁ on the Panda and 9.2e-2 σ₁ on the UR5 (tests/urdf.rs).
const RANK_TOL: f64 = 1e-10;

impl BaseParameters {
    /// The base of `model`, from Y at `states` random states drawn with `seed` (q within ±π,
    /// q̇ within ±3 rad/s, q̈ within ±10 rad/s²).
    pub fn of_chain(model: &SerialChain, states: usize, seed: u64) -> Self {
        let cols = PARAMS_PER_LINK * model.dof();
        let w = stacked(model, states, seed, cols, |data, q, qd, qdd| {
            joint_torque_regressor(model, data, q, qd, qdd).clone()
        });
        let qr = w.col_piv_qr();
        let r = qr.r();
        let mut order = DMatrix::from_fn(1, cols, |_, j| j as f64);
        qr.p().permute_columns(&mut order);
        let order: Vec<usize> = order.iter().map(|&x| x as usize).collect();
        let first = r[(0, 0)].abs();
        let rank = (0..cols.min(r.nrows()))
            .take_while(|&k| r[(k, k)].abs() > RANK_TOL * first)
            .count();
        let r_ii = r.view((0, 0), (rank, rank)).into_owned();
        let r_id = r.view((0, rank), (rank, cols - rank)).into_owned();
        let beta = r_ii
            .solve_upper_triangular(&r_id)
            .unwrap_or_else(|| DMatrix::zeros(rank, cols - rank));
        Self {
            independent: order[..rank].to_vec(),
            dependent: order[rank..].to_vec(),
            beta,
        }
    }

    /// The number of base parameters.
    pub fn len(&self) -> usize {
        self.independent.len()
    }

    /// Whether there are none (a chain of no joints).
    pub fn is_empty(&self) -> bool {
        self.independent.is_empty()
    }

    /// π_b = π_I + β π_D: the base parameters of the standard ones `pi`.
    pub fn project(&self, pi: &DVector<f64>) -> DVector<f64> {
        let pi_i = DVector::from_iterator(self.len(), self.independent.iter().map(|&k| pi[k]));
        let pi_d =
            DVector::from_iterator(self.dependent.len(), self.dependent.iter().map(|&k| pi[k]));
        pi_i + &self.beta * pi_d
    }

    /// Y_I: the independent columns of a regressor `y`.
    pub fn columns(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        y.select_columns(self.independent.iter())
    }
}

/// Per joint, after the ten inertial parameters of every link: armature J_a, viscous D and
/// Coulomb Cf friction ([`IdentBase`]'s extra columns, in that order, joint by joint).
pub const EXTRA_PER_JOINT: usize = 3;

/// The names of the identification's parameters, link by link then joint by joint (1-based):
/// `m3`, `mcx3`, …, `Izz3`; `Ja3`, `D3`, `Cf3`.
pub fn parameter_names(dof: usize) -> Vec<String> {
    const INERTIAL: [&str; PARAMS_PER_LINK] = [
        "m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz",
    ];
    let mut v = Vec::new();
    for i in 1..=dof {
        v.extend(INERTIAL.iter().map(|n| format!("{n}{i}")));
    }
    for i in 1..=dof {
        v.extend(["Ja", "D", "Cf"].iter().map(|n| format!("{n}{i}")));
    }
    v
}

/// The identification's full parameter vector x of a chain: π ([`standard_parameters`]), then
/// per joint (J_a, D, Cf).
pub fn identification_parameters(model: &SerialChain) -> DVector<f64> {
    let n = model.dof();
    let pi = standard_parameters(model);
    let mut x = DVector::zeros((PARAMS_PER_LINK + EXTRA_PER_JOINT) * n);
    x.rows_mut(0, PARAMS_PER_LINK * n).copy_from(&pi);
    for (i, j) in model.joints.iter().enumerate() {
        let k = PARAMS_PER_LINK * n + EXTRA_PER_JOINT * i;
        x[k] = j.armature_kgm2;
        x[k + 1] = j.viscous_nms_rad;
        x[k + 2] = j.coulomb_nm;
    }
    x
}

/// The full torque-form row of the identification, n × 13 n: [Y(q, q̇, q̈) | per joint q̈_i,
/// q̇_i, sgn q̇_i on row i] (sgn with the chain's Coulomb band), so that row · x is
/// [`crate::chain::inverse_dynamics`] with the armature.
pub fn identification_row(
    model: &SerialChain,
    data: &mut ChainData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> DMatrix<f64> {
    let n = model.dof();
    let mut w = DMatrix::zeros(n, (PARAMS_PER_LINK + EXTRA_PER_JOINT) * n);
    let y = joint_torque_regressor(model, data, q, qd, qdd);
    w.view_mut((0, 0), (n, PARAMS_PER_LINK * n)).copy_from(y);
    for i in 0..n {
        let k = PARAMS_PER_LINK * n + EXTRA_PER_JOINT * i;
        w[(i, k)] = qdd[i];
        w[(i, k + 1)] = qd[i];
        w[(i, k + 2)] = crate::model::soft_sign(qd[i], model.coulomb_band_rad_s);
    }
    w
}

/// The base of the identification's parameters x ([`identification_parameters`]): the rigid
/// body's base parameters ([`BaseParameters::of_chain`]), then each joint's armature, viscous
/// and Coulomb friction — each its own parameter where its column is independent of those
/// before it, else grouped into them (joint 1's armature on a vertical first axis adds to the
/// base parameter of link 1's I_zz: both only ever multiply q̈₁ on row 1).
#[derive(Clone, Debug)]
pub struct IdentBase {
    /// The base over x's columns.
    pub base: BaseParameters,
    /// The chain's joint count.
    pub dof: usize,
    /// Each extra parameter (armature, viscous, Coulomb per joint) that is not its own base
    /// parameter: its index in x.
    pub grouped_extras: Vec<usize>,
}

/// An extra column whose least-squares residual on the base columns before it is below this
/// share of its norm counts as in their span (structurally in it: the residual is at
/// rounding, 1e-15; independent columns leave 1e-2 or more).
const SPAN_TOL: f64 = 1e-8;

impl IdentBase {
    /// The base of `model`'s identification, from its rows at `states` random states (as
    /// [`BaseParameters::of_chain`]).
    pub fn of_chain(model: &SerialChain, states: usize, seed: u64) -> Self {
        let n = model.dof();
        let inertial = BaseParameters::of_chain(model, states, seed);
        let cols = (PARAMS_PER_LINK + EXTRA_PER_JOINT) * n;
        let w = stacked(
            model,
            states,
            seed ^ 0x9e37_79b9_7f4a_7c15,
            cols,
            |data, q, qd, qdd| identification_row(model, data, q, qd, qdd),
        );
        let mut independent = inertial.independent.clone();
        let mut dependent = inertial.dependent.clone();
        // Coefficients of each dependent column on the independent ones, by column.
        let mut coeffs: Vec<DVector<f64>> = (0..dependent.len())
            .map(|d| inertial.beta.column(d).into_owned())
            .collect();
        let mut grouped = Vec::new();
        for e in PARAMS_PER_LINK * n..cols {
            let wi = w.select_columns(independent.iter());
            let col = w.column(e).into_owned();
            let qr = wi.clone().qr();
            let c = qr
                .r()
                .solve_upper_triangular(&(qr.q().transpose() * &col))
                .unwrap_or_else(|| DVector::zeros(independent.len()));
            let resid = (&col - &wi * &c).norm();
            if resid <= SPAN_TOL * col.norm() {
                dependent.push(e);
                coeffs.push(c);
                grouped.push(e);
            } else {
                independent.push(e);
            }
        }
        let r = independent.len();
        let mut beta = DMatrix::zeros(r, dependent.len());
        for (d, c) in coeffs.iter().enumerate() {
            beta.view_mut((0, d), (c.len(), 1)).copy_from(c);
        }
        Self {
            base: BaseParameters {
                independent,
                dependent,
                beta,
            },
            dof: n,
            grouped_extras: grouped,
        }
    }

    /// The number of base parameters.
    pub fn len(&self) -> usize {
        self.base.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.base.is_empty()
    }

    /// The base parameters of the full vector `x`.
    pub fn project(&self, x: &DVector<f64>) -> DVector<f64> {
        self.base.project(x)
    }

    /// The base regressor's row at a state, n × r.
    pub fn regressor_row(
        &self,
        model: &SerialChain,
        data: &mut ChainData,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> DMatrix<f64> {
        self.base
            .columns(&identification_row(model, data, q, qd, qdd))
    }

    /// The r × 13 n map P with π_b = P x.
    pub fn map(&self) -> DMatrix<f64> {
        let cols = self.base.independent.len() + self.base.dependent.len();
        let mut p = DMatrix::zeros(self.len(), cols);
        for (k, &i) in self.base.independent.iter().enumerate() {
            p[(k, i)] = 1.0;
        }
        for (d, &j) in self.base.dependent.iter().enumerate() {
            for k in 0..self.len() {
                p[(k, j)] = self.base.beta[(k, d)];
            }
        }
        p
    }

    /// Each base parameter written out: its own column's name, then every grouped column with
    /// a coefficient above 1e-9 (`Izz1 + 1·Ja1`).
    pub fn names(&self) -> Vec<String> {
        let names = parameter_names(self.dof);
        self.base
            .independent
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                let mut s = names[i].clone();
                for (d, &j) in self.base.dependent.iter().enumerate() {
                    let b = self.base.beta[(k, d)];
                    if b.abs() > 1e-9 {
                        s.push_str(&format!(
                            " {} {:.4}·{}",
                            if b < 0.0 { "−" } else { "+" },
                            b.abs(),
                            names[j]
                        ));
                    }
                }
                s
            })
            .collect()
    }

    /// Where extra parameter `e` (an index into x) is its own base parameter: its position in
    /// the base.
    pub fn own(&self, e: usize) -> Option<usize> {
        let k = self.base.independent.iter().position(|&i| i == e)?;
        let alone = (0..self.base.dependent.len()).all(|d| self.base.beta[(k, d)].abs() <= 1e-12);
        alone.then_some(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::rnea;
    use crate::model::ArmModel;

    #[test]
    fn the_regressor_times_the_paper_arms_parameters_is_its_rnea() {
        let chain = SerialChain::dd2(&ArmModel::paper());
        let mut data = chain.data();
        let pi = standard_parameters(&chain);
        let (q, qd, qdd) = ([0.3, 1.1], [0.7, -1.9], [2.0, -4.0]);
        let y = joint_torque_regressor(&chain, &mut data, &q, &qd, &qdd).clone();
        let tau = rnea(&chain, &mut data, &q, &qd, &qdd).clone();
        let err = (&y * &pi - &tau).amax();
        assert!(err <= 1e-12 * (1.0 + tau.amax()), "Y π − τ = {err:e}");
    }
}
