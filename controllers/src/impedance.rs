//! Impedance laws and target assignment (docs/paper.md §4).
//!
//! Cartesian law, moving X0 — (12)/(A17):
//!
//!   Q = (I − JᵀMJ) θ̈ + (Dv − JᵀMJ̇ − JᵀBJ) θ̇ + JᵀM Ẍ0 + JᵀB Ẋ0 + JᵀK (X0 − L(θ)) + C(θ, θ̇),
//!
//! which, fed the true state, gives Fe = M(Ẍ − Ẍ0) + B(Ẋ − Ẋ0) + K(X − X0) — (11). With the
//! acceleration term switched off every M term is dropped (the arm keeps its own inertia):
//!
//!   Q = Dv θ̇ − JᵀBJ θ̇ + JᵀB Ẋ0 + JᵀK (X0 − L(θ)) + C(θ, θ̇).
//!
//! 1-DOF law, link 2 alone — (28), with the same moving-reference feed-forward:
//!
//!   τ = (I − M) θ̈ + (Dv − B) θ̇ + M θ̈0 + B θ̇0 + K (θ0 − θ) + C(θ, θ̇).
//!
//! Target assignment (A13): M = I ξ/100, K = (2π fn)² M, B = 2ζ√(KM), per axis.
//!
//! **Inertia shaping by the estimated force** (beyond the paper, docs/paper.md §9): the law
//! commands the target's own acceleration, given the external force estimate F̂ (Jᵀ F̂ = Q̂_ext),
//!
//!   Ẍ_cmd = M⁻¹ (F̂ − B (Ẋ − Ẋ0) − K (X − X0)) + Ẍ0,   θ̈_cmd = J⁻¹ (Ẍ_cmd − J̇ θ̇),
//!   Q = I θ̈_cmd + Dv θ̇ + C(θ, θ̇) − Jᵀ F̂,
//!
//! and for link 2 alone τ = I ((τ̂ − B(θ̇ − θ̇0) − K(θ − θ0)) / M + θ̈0) + Dv θ̇ + C(θ, θ̇) − τ̂.
//! With F̂ exact the closed loop is (11); no acceleration is fed back, so its estimate's lag
//! does not enter — F̂'s own does.

use crate::model::ArmModel;
use nalgebra::{Matrix2, Vector2};

/// Diagonal Cartesian target impedance (A18), per axis (y, z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianTarget {
    /// Target mass M per axis, kg.
    pub mass_kg: Vector2<f64>,
    /// Target damping B per axis, N·s/m.
    pub damping_n_s_m: Vector2<f64>,
    /// Target stiffness K per axis, N/m.
    pub stiffness_n_m: Vector2<f64>,
}

/// 1-DOF target impedance about joint 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointTarget {
    /// Target inertia, kg·m².
    pub inertia_kgm2: f64,
    /// Target damping, N·m·s/rad.
    pub damping_nms_rad: f64,
    /// Target stiffness, N·m/rad.
    pub stiffness_nm_rad: f64,
}

/// (A13): (M, B, K) from the inertia ratio ξ (percent of `reference`), fn and ζ.
pub fn assign(reference: f64, xi_pct: f64, fn_hz: f64, zeta: f64) -> (f64, f64, f64) {
    let m = reference * xi_pct / 100.0;
    let k = (std::f64::consts::TAU * fn_hz).powi(2) * m;
    let b = 2.0 * zeta * (k * m).sqrt();
    (m, b, k)
}

impl CartesianTarget {
    /// Per-axis (A13) with the reference mass (4.727 kg in the paper).
    pub fn from_ratios(
        reference_kg: f64,
        xi_pct: [f64; 2],
        fn_hz: [f64; 2],
        zeta: [f64; 2],
    ) -> Self {
        let a = assign(reference_kg, xi_pct[0], fn_hz[0], zeta[0]);
        let b = assign(reference_kg, xi_pct[1], fn_hz[1], zeta[1]);
        Self {
            mass_kg: Vector2::new(a.0, b.0),
            damping_n_s_m: Vector2::new(a.1, b.1),
            stiffness_n_m: Vector2::new(a.2, b.2),
        }
    }
    /// Assigned undamped natural frequency per axis, √(K/M)/2π.
    pub fn natural_frequency_hz(&self) -> Vector2<f64> {
        Vector2::new(
            (self.stiffness_n_m[0] / self.mass_kg[0]).sqrt() / std::f64::consts::TAU,
            (self.stiffness_n_m[1] / self.mass_kg[1]).sqrt() / std::f64::consts::TAU,
        )
    }
    /// Assigned damping ratio per axis, B / (2√(KM)).
    pub fn damping_ratio(&self) -> Vector2<f64> {
        Vector2::new(
            self.damping_n_s_m[0] / (2.0 * (self.stiffness_n_m[0] * self.mass_kg[0]).sqrt()),
            self.damping_n_s_m[1] / (2.0 * (self.stiffness_n_m[1] * self.mass_kg[1]).sqrt()),
        )
    }
}

/// The moving virtual equilibrium and its derivatives at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// X0, m (θ0 in rad for the 1-DOF law).
    pub x0: Vector2<f64>,
    /// Ẋ0, m/s.
    pub xd0: Vector2<f64>,
    /// Ẍ0, m/s².
    pub xdd0: Vector2<f64>,
}

/// (12)/(A17): generalized force Q in absolute coordinates.
/// `qd_coulomb` is the velocity whose sign the Coulomb term compensates (normally `qd`).
#[allow(clippy::too_many_arguments)]
pub fn cartesian_law(
    model: &ArmModel,
    target: &CartesianTarget,
    acceleration_term: bool,
    q: Vector2<f64>,
    qd: Vector2<f64>,
    qdd: Vector2<f64>,
    qd_coulomb: Vector2<f64>,
    r: &Reference,
) -> Vector2<f64> {
    let j = model.jacobian(q);
    let jt = j.transpose();
    let m = Matrix2::from_diagonal(&target.mass_kg);
    let b = Matrix2::from_diagonal(&target.damping_n_s_m);
    let k = Matrix2::from_diagonal(&target.stiffness_n_m);
    let spring = jt * k * (r.x0 - model.tip(q));
    let mut out = model.viscous() * qd - jt * b * j * qd
        + jt * b * r.xd0
        + spring
        + model.coriolis(q, qd)
        + model.gravity(q)
        + model.coulomb(qd_coulomb);
    if acceleration_term {
        let jdot = model.jacobian_dot(q, qd);
        out += (model.inertia(q) - jt * m * j) * qdd - jt * m * jdot * qd + jt * m * r.xdd0;
    }
    out
}

/// (28): joint torque for link 2 alone.
#[allow(clippy::too_many_arguments)]
pub fn joint_law(
    model: &ArmModel,
    target: &JointTarget,
    acceleration_term: bool,
    q: f64,
    qd: f64,
    qdd: f64,
    q0: f64,
    qd0: f64,
    qdd0: f64,
) -> f64 {
    let mut tau = (model.link2.viscous_nms_rad - target.damping_nms_rad) * qd
        + target.damping_nms_rad * qd0
        + target.stiffness_nm_rad * (q0 - q)
        + model.c_terms_1dof(q, qd);
    if acceleration_term {
        tau += (model.link2.inertia_kgm2 - target.inertia_kgm2) * qdd + target.inertia_kgm2 * qdd0;
    }
    tau
}

/// Inertia shaping by the estimated external torque `tau_ext` for link 2 alone.
#[allow(clippy::too_many_arguments)]
pub fn joint_force_law(
    model: &ArmModel,
    target: &JointTarget,
    q: f64,
    qd: f64,
    tau_ext: f64,
    q0: f64,
    qd0: f64,
    qdd0: f64,
) -> f64 {
    let a = model.link2;
    let acc = (tau_ext - target.damping_nms_rad * (qd - qd0) - target.stiffness_nm_rad * (q - q0))
        / target.inertia_kgm2
        + qdd0;
    a.inertia_kgm2 * acc + a.viscous_nms_rad * qd + model.c_terms_1dof(q, qd) - tau_ext
}

/// Inertia shaping by the estimated external force for the arm: generalized force Q, given
/// Q̂_ext = Jᵀ F̂ (absolute coordinates). Where J is singular the commanded joint acceleration
/// is zero.
pub fn cartesian_force_law(
    model: &ArmModel,
    target: &CartesianTarget,
    q: Vector2<f64>,
    qd: Vector2<f64>,
    qd_coulomb: Vector2<f64>,
    q_ext: Vector2<f64>,
    r: &Reference,
) -> Vector2<f64> {
    let j = model.jacobian(q);
    let f_hat = j
        .transpose()
        .lu()
        .solve(&q_ext)
        .unwrap_or_else(Vector2::zeros);
    let xd = j * qd;
    let x = model.tip(q);
    let acc = (f_hat
        - target.damping_n_s_m.component_mul(&(xd - r.xd0))
        - target.stiffness_n_m.component_mul(&(x - r.x0)))
    .component_div(&target.mass_kg)
        + r.xdd0;
    let qdd_cmd = j
        .lu()
        .solve(&(acc - model.jacobian_dot(q, qd) * qd))
        .unwrap_or_else(Vector2::zeros);
    model.inertia(q) * qdd_cmd
        + model.viscous() * qd
        + model.coriolis(q, qd)
        + model.gravity(q)
        + model.coulomb(qd_coulomb)
        - q_ext
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a13_by_hand() {
        // ξ = 20 % of 4.727 kg at 1 Hz, ζ = 0.1: M = 0.9454, K = 37.322, B = 1.18802
        let (m, b, k) = assign(4.727, 20.0, 1.0, 0.1);
        assert!((m - 0.9454).abs() < 1e-12);
        assert!((k - 0.9454 * 39.478_417_6).abs() < 1e-6);
        assert!((b - 0.2 * (k * m).sqrt()).abs() < 1e-12);
        let t = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.1, 0.1]);
        assert!((t.natural_frequency_hz() - Vector2::new(1.0, 2.0)).norm() < 1e-12);
        assert!((t.damping_ratio() - Vector2::new(0.1, 0.1)).norm() < 1e-12);
    }

    /// Fed exact states, the Cartesian law closes the loop to the target impedance:
    /// integrating plant (1) under the law gives the same trajectory as integrating
    /// M ë + B ė + K e = 0 directly.
    #[test]
    fn cartesian_law_with_exact_state_reproduces_ideal_closed_loop() {
        let model = ArmModel::paper();
        let target = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.1, 0.1]);
        let x0 = Vector2::new(0.125, -0.36);
        let r = Reference {
            x0,
            ..Default::default()
        };
        let mut q = model
            .inverse_kinematics(x0 + Vector2::new(-0.03, 0.03), 1.0)
            .unwrap();
        let mut qd = Vector2::zeros();
        // Ideal: e'' = −M⁻¹(B e' + K e) per axis.
        let mut e = model.tip(q) - x0;
        let mut ed: Vector2<f64> = Vector2::zeros();
        let h = 1e-5;
        let mut max_err: f64 = 0.0;
        let mut qdd;
        for _ in 0..200_000 {
            // Plant I θ̈ + Dv θ̇ + C = Q(θ̈) with the law fed the exact θ̈: the law is affine in
            // θ̈, Q = Q(0) + (I − JᵀMJ) θ̈, so the closed loop solves JᵀMJ θ̈ = Q(0) − Dv θ̇ − C.
            let q_free = cartesian_law(&model, &target, true, q, qd, Vector2::zeros(), qd, &r);
            let j = model.jacobian(q);
            let jmj = j.transpose() * Matrix2::from_diagonal(&target.mass_kg) * j;
            let rhs = q_free - model.viscous() * qd - model.c_terms(q, qd);
            qdd = jmj.lu().solve(&rhs).unwrap();
            let tau = cartesian_law(&model, &target, true, q, qd, qdd, qd, &r);
            let residual =
                model.inertia(q) * qdd + model.viscous() * qd + model.c_terms(q, qd) - tau;
            assert!(residual.norm() < 1e-6, "closed-loop residual {residual}");
            qd += qdd * h;
            q += qd * h;
            let edd = Vector2::new(
                -(target.damping_n_s_m[0] * ed[0] + target.stiffness_n_m[0] * e[0])
                    / target.mass_kg[0],
                -(target.damping_n_s_m[1] * ed[1] + target.stiffness_n_m[1] * e[1])
                    / target.mass_kg[1],
            );
            ed += edd * h;
            e += ed * h;
            max_err = max_err.max((model.tip(q) - x0 - e).norm());
        }
        // Both integrated with the same semi-implicit Euler step; the mismatch is O(h).
        assert!(
            max_err < 5e-5,
            "max deviation from the ideal closed loop: {max_err} m"
        );
    }

    #[test]
    fn joint_law_with_exact_state_is_the_target_pendulum() {
        // Closed loop with exact θ̈: I θ̈ = τ − Dθ̇ − C → M θ̈ + B θ̇ + K (θ − θ0) = 0.
        let model = ArmModel {
            link3: None,
            ..ArmModel::paper()
        };
        let (m, b, k) = assign(model.link2.inertia_kgm2, 50.0, 2.0, 0.1);
        let t = JointTarget {
            inertia_kgm2: m,
            damping_nms_rad: b,
            stiffness_nm_rad: k,
        };
        let (q, qd, qdd, q0) = (0.1, -0.3, 2.0, 0.2);
        let tau = joint_law(&model, &t, true, q, qd, qdd, q0, 0.0, 0.0);
        let i = model.link2.inertia_kgm2;
        let plant_residual =
            i * qdd + model.link2.viscous_nms_rad * qd + model.c_terms_1dof(q, qd) - tau;
        let target_residual = m * qdd + b * qd + k * (q - q0);
        assert!((plant_residual - target_residual).abs() < 1e-12);
    }
}
