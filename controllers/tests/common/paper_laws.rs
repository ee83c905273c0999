//! The paper's laws in the closed forms of the 2-DOF model (`controllers::model`), in absolute
//! coordinates: the oracle the chain's laws (`controllers::task_law`) are checked against, and
//! nothing the controller runs. docs/paper.md §4:
//!
//!   Q = (I − JᵀMJ) θ̈ + (Dv − JᵀMJ̇ − JᵀBJ) θ̇ + JᵀM Ẍ0 + JᵀB Ẋ0 + JᵀK (X0 − L(θ)) + C(θ, θ̇)  (12)/(A17),
//!   τ = (I − M) θ̈ + (Dv − B) θ̇ + M θ̈0 + B θ̇0 + K (θ0 − θ) + C(θ, θ̇)  (28),
//!
//! and inertia shaping, Q = I θ̈_cmd + Dv θ̇ + C(θ, θ̇) − Jᵀ F̂ with
//! θ̈_cmd = J⁻¹ (M⁻¹ (F̂ − B (Ẋ − Ẋ0) − K (X − X0)) + Ẍ0 − J̇ θ̇).

use super::closed_forms::ClosedForms;
use controllers::excite::Excitation;
use controllers::identify::{IdJoint, IdentifyTarget};
use controllers::impedance::{CartesianTarget, JointTarget, Reference};
use controllers::ArmModel;
use nalgebra::{Matrix2, Vector2};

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

/// (23): motor torques (τa2, τa3) for absolute angles `q`, rates `qd`, spring equilibrium
/// `theta0` (θ2 for joint 2, φ = θ3 − θ2 for joint 3) and the joint-2 hold angle `hold_q2`.
pub fn identify_law(
    model: &ArmModel,
    t: &IdentifyTarget,
    q: Vector2<f64>,
    qd: Vector2<f64>,
    theta0: f64,
    hold_q2: f64,
) -> [f64; 2] {
    let g = model.gravity_m_s2;
    match (t.joint, model.link3) {
        (IdJoint::Two, _) => {
            let a = model.link2;
            [
                a.mass_kg * g * a.com_m * q[0].sin() - t.spring_nm_rad * (q[0] - theta0),
                0.0,
            ]
        }
        (IdJoint::Three, Some(_)) => {
            let grav = model.gravity(q);
            let q3 = grav[1] - t.spring_nm_rad * (q[1] - q[0] - theta0);
            let q2 = grav[0] + t.hold_kp_nm_rad * (hold_q2 - q[0]) - t.hold_kd_nms_rad * qd[0];
            let tau = ArmModel::motor_torques(Vector2::new(q2, q3));
            [tau[0], tau[1]]
        }
        (IdJoint::Three, None) => [0.0, 0.0],
    }
}

/// The law: gravity from the model plus a PD servo per motor on its encoder coordinate, for
/// absolute angles `q` and rates `qd` (the estimates) at `t_s`. Motor torques (τa2, τa3).
pub fn excite_law(
    model: &ArmModel,
    ex: &Excitation,
    q: Vector2<f64>,
    qd: Vector2<f64>,
    t_s: f64,
) -> [f64; 2] {
    let plan = ex.at(t_s);
    let g = ArmModel::motor_torques(model.gravity(q));
    let enc = [q[0], q[1] - q[0]];
    let enc_d = [qd[0], qd[1] - qd[0]];
    let mut tau = [g[0], g[1]];
    for i in 0..2 {
        let j = &ex.joints[i];
        tau[i] += j.kp_nm_rad * (plan[i].0 - enc[i]) + j.kd_nms_rad * (plan[i].1 - enc_d[i]);
    }
    tau
}
