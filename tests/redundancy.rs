//! On a redundant arm (the Panda: seven joints, a three-axis tip task) the posture torque acts
//! through the dynamically consistent projector Nᵀ without accelerating the tip (J M⁻¹ Nᵀ τ = 0),
//! and both laws give the target's tip acceleration whatever the posture torque: the task
//! impedance is the target's, the null space the posture's.

use controllers::chain::SerialChain;
use controllers::task_law::{
    cartesian_force_law_posture, cartesian_law_posture, chain_state, forward_dynamics, NullSpace,
    TaskAxes, TaskReference, TaskTarget,
};
use ddarm::input::urdf::read_chain;
use nalgebra::{SVector, Vector3};
use std::path::PathBuf;

fn panda() -> SerialChain {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("arms/panda/panda.urdf");
    let mut c = read_chain(&path, "panda_link0", "panda_hand_tcp", 9.81).expect("panda");
    for (i, j) in c.joints.iter_mut().enumerate() {
        j.viscous_nms_rad = 0.1 * (i + 1) as f64;
    }
    c
}

/// A seeded state well inside the Panda's range.
fn state(k: u64) -> ([f64; 7], [f64; 7]) {
    let mut rng = controllers::seeded::Uniform(17 + k);
    let base = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785];
    let q = std::array::from_fn(|i| base[i] + rng.next(-0.4, 0.4));
    let qd = std::array::from_fn(|_| rng.next(-0.5, 0.5));
    (q, qd)
}

#[test]
fn the_posture_torque_leaves_the_tip_unaccelerated() {
    let chain = panda();
    let mut data = chain.data();
    let mut worst = 0.0_f64;
    for k in 0..50 {
        let (q, qd) = state(k);
        let (q, qd) = (SVector::<f64, 7>::from(q), SVector::<f64, 7>::from(qd));
        let s = chain_state::<7, 3>(&chain, &mut data, &TaskAxes::SPATIAL, &q, &qd, &qd);
        let ns = NullSpace::at(&s).expect("regular");
        let mut rng = controllers::seeded::Uniform(99 + k);
        let tau = SVector::<f64, 7>::from_fn(|_, _| rng.next(-10.0, 10.0));
        // The tip's acceleration from Nᵀ τ alone: J M⁻¹ Nᵀ τ (no bias, no friction).
        let mut bare = s;
        bare.bias_nm = SVector::zeros();
        bare.friction_nm = SVector::zeros();
        let qdd = forward_dynamics(&bare, &ns.project(&s, &tau));
        let tip = s.jacobian * qdd;
        // Against what τ itself would do to the tip.
        let whole = s.jacobian * forward_dynamics(&bare, &tau);
        worst = worst.max(tip.norm() / whole.norm());
    }
    println!("|J M⁻¹ Nᵀ τ| / |J M⁻¹ τ| at most {worst:.2e} over 50 states");
    // Round-off of a 7 × 7 Cholesky and a 3 × 3 inverse (condition numbers ~1e3).
    assert!(worst < 1e-10, "{worst}");
}

#[test]
fn both_laws_give_the_target_at_the_tip_whatever_the_posture() {
    let chain = panda();
    let mut data = chain.data();
    let target = TaskTarget {
        mass_kg: Vector3::new(2.0, 2.5, 3.0),
        damping_n_s_m: Vector3::new(40.0, 50.0, 60.0),
        stiffness_n_m: Vector3::new(700.0, 800.0, 900.0),
    };
    let r = TaskReference {
        x0: Vector3::new(0.45, 0.05, 0.40),
        xd0: Vector3::new(0.1, -0.05, 0.02),
        xdd0: Vector3::new(0.3, 0.1, -0.2),
    };
    let mut worst = [0.0_f64; 2];
    for k in 0..50 {
        let (q, qd) = state(k);
        let (q, qd) = (SVector::<f64, 7>::from(q), SVector::<f64, 7>::from(qd));
        let s = chain_state::<7, 3>(&chain, &mut data, &TaskAxes::SPATIAL, &q, &qd, &qd);
        let mut rng = controllers::seeded::Uniform(7 + k);
        let f_ext = Vector3::new(
            rng.next(-5.0, 5.0),
            rng.next(-5.0, 5.0),
            rng.next(-5.0, 5.0),
        );
        let q_ext = s.jacobian.transpose() * f_ext;
        let posture = SVector::<f64, 7>::from_fn(|_, _| rng.next(-20.0, 20.0));
        // The target's tip acceleration: M_d⁻¹ (F − B_d (Ẋ − Ẋ0) − K_d (X − X0)) + Ẍ0.
        let xd = s.jacobian * qd;
        let want = (f_ext
            - target.damping_n_s_m.component_mul(&(xd - r.xd0))
            - target.stiffness_n_m.component_mul(&(s.tip_m - r.x0)))
        .component_div(&target.mass_kg)
            + r.xdd0;
        // The arm under the law's torque and the external force: q̈ = M⁻¹ (τ + Q_ext − D q̇ − h).
        let tip_accel =
            |tau: SVector<f64, 7>| s.jacobian * forward_dynamics(&s, &(tau + q_ext)) + s.jdot_qd;
        // Inertia shaping with the true Q_ext.
        let shaped = cartesian_force_law_posture(&s, &target, &q_ext, &r, Some(&posture));
        worst[0] = worst[0].max((tip_accel(shaped) - want).norm() / want.norm());
        // The paper's law on the acceleration it produces: τ(q̈) is affine, A q̈ + τ(0), so the
        // closed loop M q̈ = τ(q̈) + Q_ext − D q̇ − h is solved directly, (M − A) q̈ = τ(0) + … —
        // M − A = Nᵀ M + Jᵀ M_d J is positive definite.
        let law = |qdd: &SVector<f64, 7>| {
            cartesian_law_posture(&s, &target, true, qdd, &r, Some(&posture))
        };
        let tau0 = law(&SVector::zeros());
        let a = nalgebra::SMatrix::<f64, 7, 7>::from_fn(|i, j| {
            let mut e = SVector::<f64, 7>::zeros();
            e[j] = 1.0;
            law(&e)[i] - tau0[i]
        });
        let qdd = (s.mass_matrix - a).try_inverse().expect("regular")
            * (tau0 + q_ext - s.friction_nm - s.bias_nm);
        let tau = law(&qdd);
        worst[1] = worst[1].max((tip_accel(tau) - want).norm() / want.norm());
    }
    println!(
        "tip acceleration against the target's, largest relative error: inertia shaping {:.2e}, the paper's law {:.2e}",
        worst[0], worst[1]
    );
    assert!(worst[0] < 1e-9, "{:?}", worst);
    assert!(worst[1] < 1e-6, "{:?}", worst);
}
