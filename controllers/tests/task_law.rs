//! The laws over the serial chain are the paper's: on the 2-DOF arm (12)/(A17) and inertia
//! shaping equal `impedance`'s closed forms to 1e-12 through q = (θ2, θ3 − θ2) and Q_rel = Tᵀ Q,
//! (28) per joint equals the 1-DOF law on link 2 alone, and on the 3-DOF arm the law fed the
//! exact state makes the tip obey M ë + B ė + K e = 0 on every axis, out of the old plane too.

mod common;

use common::paper_laws::{cartesian_force_law as force_2dof, cartesian_law as law_2dof, joint_law};
use common::*;
use controllers::chain::{absolute_angles, SerialChain};
use controllers::impedance::{assign, CartesianTarget, JointTarget, Reference};
use controllers::seeded::Uniform;
use controllers::task_law::{
    cartesian_force_law, cartesian_law, chain_state, joint_space_law, ChainState, JointSpaceTarget,
    TaskAxes, TaskReference, TaskTarget,
};
use controllers::{ArmModel, LinkParams};
use nalgebra::{Matrix2, SVector, Vector2, Vector3};

/// θ = T q.
fn t() -> Matrix2<f64> {
    Matrix2::new(1.0, 0.0, 1.0, 1.0)
}

#[test]
fn on_the_2dof_arm_the_chain_laws_are_a17_and_inertia_shaping() {
    let mut arm = ArmModel::paper();
    arm.coulomb_band_rad_s = 0.02;
    let chain = SerialChain::dd2(&arm);
    let mut data = chain.data();
    let target = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.1, 0.3]);
    let task = TaskTarget {
        mass_kg: target.mass_kg,
        damping_n_s_m: target.damping_n_s_m,
        stiffness_n_m: target.stiffness_n_m,
    };
    let mut rng = Uniform(12);
    for _ in 0..100 {
        let q = Vector2::new(rng.next(-2.5, 2.5), rng.next(-2.5, 2.5));
        let qd = Vector2::new(rng.next(-4.0, 4.0), rng.next(-4.0, 4.0));
        let qdd = Vector2::new(rng.next(-20.0, 20.0), rng.next(-20.0, 20.0));
        let qdc = Vector2::new(rng.next(-0.05, 0.05), rng.next(-0.05, 0.05));
        let r = Reference {
            x0: Vector2::new(rng.next(-0.3, 0.3), rng.next(-0.4, 0.0)),
            xd0: Vector2::new(rng.next(-0.2, 0.2), rng.next(-0.2, 0.2)),
            xdd0: Vector2::new(rng.next(-1.0, 1.0), rng.next(-1.0, 1.0)),
        };
        let tr = TaskReference {
            x0: r.x0,
            xd0: r.xd0,
            xdd0: r.xdd0,
        };
        let (th, thd, thdd, thdc) = (absolute_angles(q), t() * qd, t() * qdd, t() * qdc);
        let s: ChainState<2, 2> = chain_state(&chain, &mut data, &TaskAxes::PLANAR, &q, &qd, &qdc);
        for accel in [true, false] {
            let ours = cartesian_law(&s, &task, accel, &qdd, &tr);
            let paper = t().transpose() * law_2dof(&arm, &target, accel, th, thd, thdd, thdc, &r);
            close("(12)/(A17)", ours.as_slice(), paper.as_slice(), 0.01);
        }
        let q_ext_abs = Vector2::new(rng.next(-2.0, 2.0), rng.next(-2.0, 2.0));
        let ours = cartesian_force_law(&s, &task, &(t().transpose() * q_ext_abs), &tr);
        let paper = t().transpose() * force_2dof(&arm, &target, th, thd, thdc, q_ext_abs, &r);
        let sv = s.jacobian.singular_values();
        let kappa = sv.max() / sv.min();
        close_k(
            "inertia shaping",
            ours.as_slice(),
            paper.as_slice(),
            0.01,
            kappa,
        );
    }
}

#[test]
fn per_joint_28_is_the_1dof_law_on_link2_alone() {
    let mut arm = ArmModel::paper();
    arm.link3 = None;
    let chain = SerialChain::dd2(&arm);
    let mut data = chain.data();
    let (m, b, k) = assign(arm.link2.inertia_kgm2, 70.0, 2.0, 0.1);
    let target = JointTarget {
        inertia_kgm2: m,
        damping_nms_rad: b,
        stiffness_nm_rad: k,
    };
    let per_joint = JointSpaceTarget {
        inertia_kgm2: SVector::<f64, 1>::new(m),
        damping_nms_rad: SVector::<f64, 1>::new(b),
        stiffness_nm_rad: SVector::<f64, 1>::new(k),
    };
    let mut rng = Uniform(28);
    for _ in 0..100 {
        let v = |lo, hi, rng: &mut Uniform| SVector::<f64, 1>::new(rng.next(lo, hi));
        let (q, qd, qdd) = (
            v(-2.5, 2.5, &mut rng),
            v(-4.0, 4.0, &mut rng),
            v(-20.0, 20.0, &mut rng),
        );
        let (q0, qd0, qdd0) = (
            v(-1.0, 1.0, &mut rng),
            v(-1.0, 1.0, &mut rng),
            v(-5.0, 5.0, &mut rng),
        );
        let s: ChainState<1, 0> = chain_state(&chain, &mut data, &TaskAxes([]), &q, &qd, &qd);
        for accel in [true, false] {
            let ours = joint_space_law(&s, &q, &per_joint, accel, &qdd, (&q0, &qd0, &qdd0));
            let paper = joint_law(
                &arm, &target, accel, q[0], qd[0], qdd[0], q0[0], qd0[0], qdd0[0],
            );
            close("(28)", ours.as_slice(), &[paper], 0.01);
        }
    }
}

/// The largest distance between the arm's tip under the law, fed the exact state, and the
/// target's own response M ë + B ė + K e = 0 per axis, both integrated from the same start by
/// semi-implicit Euler at step `h` for 1 s.
fn tip_against_target(h: f64) -> f64 {
    let chain = SerialChain::dd3(&ArmModel::paper(), &LinkParams::paper_link1(), 0.02);
    let mut data = chain.data();
    let task = spatial_target();
    // X0 fixed; the arm starts at rest at a pose whose tip is off X0 on every axis.
    let mut q = SVector::<f64, 3>::new(0.3, 0.5, 0.9);
    let mut qd = SVector::<f64, 3>::zeros();
    let start: ChainState<3, 3> = chain_state(&chain, &mut data, &TaskAxes::SPATIAL, &q, &qd, &qd);
    let x0 = start.tip_m + Vector3::new(0.02, -0.03, 0.025);
    let r = TaskReference {
        x0,
        xd0: Vector3::zeros(),
        xdd0: Vector3::zeros(),
    };
    let (mut e, mut ed) = (start.tip_m - x0, Vector3::<f64>::zeros());
    let mut worst: f64 = 0.0;
    for _ in 0..(1.0 / h).round() as usize {
        // The law is affine in q̈: Q = Q(0) + (M − JᵀM_dJ) q̈, and the plant is M q̈ + h + f = Q,
        // so the closed loop solves JᵀM_dJ q̈ = Q(0) − h − f.
        let s: ChainState<3, 3> = chain_state(&chain, &mut data, &TaskAxes::SPATIAL, &q, &qd, &qd);
        let q_free = cartesian_law(&s, &task, true, &SVector::zeros(), &r);
        let jmj =
            s.jacobian.transpose() * nalgebra::Matrix3::from_diagonal(&task.mass_kg) * s.jacobian;
        let qdd = jmj
            .lu()
            .solve(&(q_free - s.bias_nm - s.friction_nm))
            .expect("J is square and regular here");
        let edd = -(task.damping_n_s_m.component_mul(&ed) + task.stiffness_n_m.component_mul(&e))
            .component_div(&task.mass_kg);
        qd += qdd * h;
        q += qd * h;
        ed += edd * h;
        e += ed * h;
        let s: ChainState<3, 3> = chain_state(&chain, &mut data, &TaskAxes::SPATIAL, &q, &qd, &qd);
        worst = worst.max(((s.tip_m - x0) - e).abs().max());
    }
    worst
}

#[test]
fn on_the_3dof_arm_the_tip_obeys_the_target_on_every_axis() {
    // The two integrations differ by their first-order steps only: the gap halves with the
    // step, and stays a thousandth of the 25–30 mm swing (a missing term of the law, e.g.
    // JᵀM J̇q̇, leaves 11 mm at any step).
    let (coarse, fine) = (tip_against_target(4e-5), tip_against_target(2e-5));
    let ratio = coarse / fine;
    assert!(
        (1.7..=2.3).contains(&ratio),
        "gap {coarse} → {fine} m: not first order"
    );
    assert!(
        coarse <= 2.5e-5,
        "tip against the target's response: {coarse} m"
    );
}

#[test]
fn forward_dynamics_is_the_2dof_models_predicted_acceleration() {
    let mut arm = ArmModel::paper();
    arm.coulomb_band_rad_s = 0.02;
    let chain = SerialChain::dd2(&arm);
    let mut data = chain.data();
    let mut rng = Uniform(41);
    for _ in 0..100 {
        let q = Vector2::new(rng.next(-2.5, 2.5), rng.next(-2.5, 2.5));
        let qd = Vector2::new(rng.next(-4.0, 4.0), rng.next(-4.0, 4.0));
        let tau = [rng.next(-10.0, 10.0), rng.next(-5.0, 5.0)];
        let (th, thd) = (absolute_angles(q), t() * qd);
        let est = [0, 1].map(|i| controllers::JointEstimate {
            q_rad: th[i],
            qd_rad_s: thd[i],
            qdd_rad_s2: 0.0,
        });
        let paper = arm.predicted_acceleration(&est, tau, 2);
        let s: ChainState<2, 0> = chain_state(&chain, &mut data, &TaskAxes([]), &q, &qd, &qd);
        let ours = controllers::task_law::forward_dynamics(&s, &Vector2::from(tau));
        // θ̈ = T q̈.
        let ours_abs = t() * ours;
        let m = s.mass_matrix;
        let kappa = m.norm() * m.try_inverse().expect("M").norm();
        close_k("forward dynamics", ours_abs.as_slice(), &paper, 1.0, kappa);
    }
}
