//! The paper's closed-form laws, the chain laws' oracle, are the paper's: fed the exact state,
//! (12)/(A17) on the 2-DOF model closes the loop to M ë + B ė + K e = 0 on each axis and (28) on
//! link 2 alone to the target pendulum, each against the target integrated directly.

mod common;

use common::paper_laws::{cartesian_law, joint_law};
use common::ClosedForms;
use controllers::impedance::{assign, CartesianTarget, JointTarget, Reference};
use controllers::ArmModel;
use nalgebra::{Matrix2, Vector2};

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
        let residual = model.inertia(q) * qdd + model.viscous() * qd + model.c_terms(q, qd) - tau;
        assert!(residual.norm() < 1e-6, "closed-loop residual {residual}");
        qd += qdd * h;
        q += qd * h;
        let edd = Vector2::new(
            -(target.damping_n_s_m[0] * ed[0] + target.stiffness_n_m[0] * e[0]) / target.mass_kg[0],
            -(target.damping_n_s_m[1] * ed[1] + target.stiffness_n_m[1] * e[1]) / target.mass_kg[1],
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
