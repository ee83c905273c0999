//! The serial-chain model equals the paper's closed forms (A5)–(A7) on its 2-DOF arm to 1e-12
//! at random states (through q = (θ2, θ3 − θ2)), and on a general 3-D chain its CRBA, RNEA and
//! Jacobian agree with each other, with Lagrange's equations and with finite differences of its
//! own kinematics.

mod common;

use common::*;
use controllers::chain::{
    self, absolute_angles, crba, forward_kinematics, gravity, inverse_dynamics, rnea, tip_jacobian,
    tip_jacobian_dot_qd, SerialChain,
};
use controllers::seeded::Uniform;
use controllers::ArmModel;
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

/// T of θ = T q.
fn t() -> Matrix2<f64> {
    Matrix2::new(1.0, 0.0, 1.0, 1.0)
}

#[test]
fn the_paper_arm_as_a_chain_equals_a5_to_a7() {
    let mut arm = ArmModel::paper();
    arm.coulomb_band_rad_s = 0.02;
    let model = SerialChain::dd2(&arm);
    let mut data = model.data();
    let mut rng = Uniform(27);
    for _ in 0..100 {
        let q = Vector2::new(rng.next(-3.1, 3.1), rng.next(-3.1, 3.1));
        let qd = Vector2::new(rng.next(-5.0, 5.0), rng.next(-5.0, 5.0));
        let qdd = Vector2::new(rng.next(-20.0, 20.0), rng.next(-20.0, 20.0));
        let (th, thd, thdd) = (absolute_angles(q), t() * qd, t() * qdd);

        let m = crba(&model, &mut data, q.as_slice()).clone();
        let m_ref = t().transpose() * arm.inertia(th) * t();
        close("M", m.as_slice(), m_ref.as_slice(), 0.01);

        let rigid =
            t().transpose() * (arm.inertia(th) * thdd + arm.coriolis(th, thd) + arm.gravity(th));
        let tau = rnea(
            &model,
            &mut data,
            q.as_slice(),
            qd.as_slice(),
            qdd.as_slice(),
        );
        close("RNEA", tau.as_slice(), rigid.as_slice(), 0.01);

        let full = t().transpose()
            * (arm.inertia(th) * thdd
                + arm.viscous() * thd
                + arm.coriolis(th, thd)
                + arm.gravity(th)
                + arm.coulomb(thd));
        let tau = inverse_dynamics(
            &model,
            &mut data,
            q.as_slice(),
            qd.as_slice(),
            qdd.as_slice(),
        );
        close("inverse dynamics", tau.as_slice(), full.as_slice(), 0.01);
        // The relative generalized forces are the motor torques (τa2, τa3).
        let motors = ArmModel::motor_torques(arm.inertia(th) * thdd + arm.gravity(th));
        let tau = inverse_dynamics(&model, &mut data, q.as_slice(), &[0.0; 2], qdd.as_slice());
        let friction_free: Vec<f64> = tau.iter().copied().collect();
        close(
            "motor torques at rest",
            &friction_free,
            motors.as_slice(),
            0.01,
        );

        let g = gravity(&model, &mut data, q.as_slice());
        let g_ref = t().transpose() * arm.gravity(th);
        close("gravity", g.as_slice(), g_ref.as_slice(), 0.01);

        forward_kinematics(&model, &mut data, q.as_slice());
        let tip = arm.tip(th);
        close("tip", data.tip_m.as_slice(), &[0.0, tip[0], tip[1]], 0.001);

        let jac = tip_jacobian(&model, &mut data, q.as_slice()).clone();
        let j_ref = arm.jacobian(th) * t();
        for c in 0..2 {
            let col = [0.0, j_ref[(0, c)], j_ref[(1, c)], 1.0, 0.0, 0.0];
            close("Jacobian", jac.column(c).as_slice(), &col, 0.001);
        }
        let jdqd = tip_jacobian_dot_qd(&model, &mut data, q.as_slice(), qd.as_slice());
        let jd_ref = arm.jacobian_dot(th, thd) * thd;
        close(
            "J̇q̇",
            jdqd.as_slice(),
            &[0.0, jd_ref[0], jd_ref[1], 0.0, 0.0, 0.0],
            0.001,
        );
    }
}

#[test]
fn link2_alone_is_the_pendulum_22() {
    let mut arm = ArmModel::paper();
    arm.link3 = None;
    let model = SerialChain::dd2(&arm);
    assert_eq!(model.dof(), 1);
    let mut data = model.data();
    let mut rng = Uniform(22);
    for _ in 0..100 {
        let (q, qd, qdd) = (
            rng.next(-3.0, 3.0),
            rng.next(-5.0, 5.0),
            rng.next(-20.0, 20.0),
        );
        let tau = inverse_dynamics(&model, &mut data, &[q], &[qd], &[qdd])[0];
        let a = arm.link2;
        let expected = a.inertia_kgm2 * qdd + a.viscous_nms_rad * qd + arm.c_terms_1dof(q, qd);
        close("(22)", &[tau], &[expected], 0.01);
    }
}

/// A random state of `n` joints: q and q̇ within ±3 (rad, rad/s), q̈ within ±10 rad/s².
fn random_state(rng: &mut Uniform, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = (0..n).map(|_| rng.next(-3.0, 3.0)).collect();
    let qd = (0..n).map(|_| rng.next(-3.0, 3.0)).collect();
    let qdd = (0..n).map(|_| rng.next(-10.0, 10.0)).collect();
    (q, qd, qdd)
}

#[test]
fn crba_rnea_and_the_jacobian_agree_on_a_general_chain() {
    let mut rng = Uniform(7);
    let model = skew_chain(&mut rng);
    let n = model.dof();
    let mut data = model.data();
    for _ in 0..50 {
        let (q, qd, qdd) = random_state(&mut rng, n);
        let m = crba(&model, &mut data, &q).clone();
        assert!(m.clone().cholesky().is_some(), "M is not positive definite");
        // M's columns are RNEA at rest with a unit acceleration, less gravity.
        let g = gravity(&model, &mut data, &q).clone();
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let col = rnea(&model, &mut data, &q, &vec![0.0; n], &e) - &g;
            close("M column", col.as_slice(), m.column(j).as_slice(), 0.01);
        }
        // RNEA = M q̈ + (the rate terms at q̈ = 0).
        let h = rnea(&model, &mut data, &q, &qd, &vec![0.0; n]).clone();
        let tau = rnea(&model, &mut data, &q, &qd, &qdd).clone();
        let expected = &m * DVector::from_column_slice(&qdd) + &h;
        close("RNEA = M q̈ + h", tau.as_slice(), expected.as_slice(), 0.01);
        // Lagrange: h − g = Ṁ q̇ − ½ ∇_q (q̇ᵀ M q̇), with ∂M/∂q_k by central differences of
        // CRBA (the only check here not exact to rounding: 1e-7 relative from the step). It
        // holds the gyroscopic ω × Iω, which does no work and so escapes an energy balance.
        let eps = 1e-5;
        let v = DVector::from_column_slice(&qd);
        let mut m_dot = DMatrix::zeros(n, n);
        let mut grad = DVector::zeros(n);
        for k in 0..n {
            let mut at = |s: f64| -> DMatrix<f64> {
                let mut qs = q.clone();
                qs[k] += s;
                crba(&model, &mut data, &qs).clone()
            };
            let dm = (at(eps) - at(-eps)) / (2.0 * eps);
            m_dot += &dm * qd[k];
            grad[k] = v.dot(&(&dm * &v));
        }
        let lagrange = &m_dot * &v - 0.5 * grad;
        let rate_terms = &h - &g;
        let err = (&rate_terms - &lagrange).norm();
        assert!(
            err <= 1e-7 * lagrange.norm().max(1.0),
            "rate terms {rate_terms} against Lagrange's {lagrange}"
        );
        // The Jacobian's linear rows are the tip's derivative (central differences).
        // One pass for a law: the same numbers as the separate calls.
        let jd_sep = tip_jacobian_dot_qd(&model, &mut data, &q, &qd);
        let jac_sep = tip_jacobian(&model, &mut data, &q).clone();
        let jd_one = controllers::chain::terms(&model, &mut data, &q, &qd);
        close("terms: M", data.mass_matrix.as_slice(), m.as_slice(), 0.01);
        close("terms: h", data.tau_nm.as_slice(), h.as_slice(), 0.01);
        close(
            "terms: J",
            data.jacobian.as_slice(),
            jac_sep.as_slice(),
            0.01,
        );
        close("terms: J̇q̇", jd_one.as_slice(), jd_sep.as_slice(), 0.01);
        let jac = tip_jacobian(&model, &mut data, &q).clone();
        for j in 0..n {
            let tip_at = |s: f64, data: &mut chain::ChainData| {
                let mut qs = q.clone();
                qs[j] += s;
                forward_kinematics(&model, data, &qs);
                data.tip_m
            };
            let d = (tip_at(eps, &mut data) - tip_at(-eps, &mut data)) / (2.0 * eps);
            let lin = jac.fixed_view::<3, 1>(0, j);
            assert!(
                (lin - d).norm() <= 1e-8,
                "Jacobian column {j}: {lin} against {d}"
            );
        }
        // J̇q̇ is the Jacobian's derivative along q̇, times q̇.
        let mut jac_at = |s: f64| {
            let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
            tip_jacobian(&model, &mut data, &qs).clone()
        };
        let j_dot = (jac_at(eps) - jac_at(-eps)) / (2.0 * eps);
        let expected = j_dot * DVector::from_column_slice(&qd);
        let jdqd = tip_jacobian_dot_qd(&model, &mut data, &q, &qd);
        assert!(
            (jdqd - expected).norm() <= 1e-7 * expected.norm().max(1.0),
            "J̇q̇ {jdqd} against {expected}"
        );
    }
}

#[test]
fn the_dd3_arm_has_table_3s_inertia_about_axis_1_hanging() {
    use controllers::LinkParams;
    let arm = ArmModel::paper();
    let model = SerialChain::dd3(&arm, &LinkParams::paper_link1(), 0.02);
    assert_eq!(model.dof(), 3);
    let mut data = model.data();
    // Hanging: the 0.72 kg·m² of Table 3, by construction of link 1's share.
    let m = crba(&model, &mut data, &[0.3, 0.0, 0.0]).clone();
    assert!((m[(0, 0)] - 0.72).abs() <= 1e-12, "{}", m[(0, 0)]);
    // Stretched out horizontally: link 2's J02 and link 3 about an axis L2 + l3 away, on top.
    let (a, b) = (arm.link2, arm.link3.expect("link 3"));
    let l1_own = 0.72 - 0.5 * (a.mass_kg + b.mass_kg) * 0.02 * 0.02;
    let stretched = l1_own
        + a.inertia_kgm2
        + (b.inertia_kgm2 - b.mass_kg * b.com_m * b.com_m)
        + b.mass_kg * (a.length_m + b.com_m).powi(2);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let m = crba(&model, &mut data, &[0.0, half_pi, 0.0]).clone();
    assert!(
        (m[(0, 0)] - stretched).abs() <= 1e-12,
        "{} against {stretched}",
        m[(0, 0)]
    );
    // At q1 = 0 the plane's dynamics are the 2-DOF arm's: the lower 2 × 2 block and the tip.
    let q = [0.0, 0.4, -0.9];
    let m = crba(&model, &mut data, &q).clone();
    let planar = SerialChain::dd2(&arm);
    let mut pd = planar.data();
    let m2 = crba(&planar, &mut pd, &q[1..]).clone();
    for i in 0..2 {
        for j in 0..2 {
            assert!((m[(i + 1, j + 1)] - m2[(i, j)]).abs() <= 1e-15);
        }
    }
    forward_kinematics(&model, &mut data, &q);
    forward_kinematics(&planar, &mut pd, &q[1..]);
    assert!((data.tip_m - pd.tip_m).norm() <= 1e-15);
}

/// The closed-form J and J̇ of the oracle are the tip's derivatives.
#[test]
fn closed_form_jacobian_matches_finite_difference() {
    let m = ArmModel::paper();
    let q = Vector2::new(0.4, 1.1);
    let j = m.jacobian(q);
    let h = 1e-6;
    for c in 0..2 {
        let mut dq = Vector2::zeros();
        dq[c] = h;
        let fd = (m.tip(q + dq) - m.tip(q - dq)) / (2.0 * h);
        assert!((fd - j.column(c)).norm() < 1e-8);
    }
    let qd = Vector2::new(0.7, -1.3);
    let fd = (m.jacobian(q + qd * h) - m.jacobian(q - qd * h)) / (2.0 * h);
    assert!((fd - m.jacobian_dot(q, qd)).norm() < 1e-8);
}

fn close_to(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// The oracle itself, by hand: (A5)'s I(θ) and G(θ) at one state.
#[test]
fn mass_matrix_by_hand() {
    // θ2 = 0.3, θ3 = 0.9: cos(−0.6) = 0.825336
    let m = ArmModel::paper();
    let i = m.inertia(Vector2::new(0.3, 0.9));
    // J02 + M3 L2² = 0.1871 + 0.473·0.1024 = 0.2355352
    assert!(close_to(i[(0, 0)], 0.235_535_2, 1e-9));
    // M3 L2 l3 cos = 0.473·0.32·0.0625·0.825336 = 0.0078076…
    assert!(close_to(
        i[(0, 1)],
        0.473 * 0.32 * 0.0625 * 0.825_335_6,
        1e-9
    ));
    assert!(close_to(i[(0, 1)], 0.007_807_67, 1e-7));
    assert_eq!(i[(0, 1)], i[(1, 0)]);
    assert!(close_to(i[(1, 1)], 0.0351, 1e-12));
}

#[test]
fn gravity_torque_by_hand() {
    let m = ArmModel::paper();
    let g = m.gravity(Vector2::new(0.5, -0.2));
    // (4.321·0.1063 + 0.473·0.32)·9.81·sin 0.5 = (0.4593223 + 0.15136)·9.81·0.4794255
    let g2 = (4.321 * 0.1063 + 0.473 * 0.32) * 9.81 * 0.479_425_54;
    assert!(close_to(g[0], g2, 1e-7));
    assert!(close_to(g[0], 2.872_13, 1e-4));
    // 0.473·0.0625·9.81·sin(−0.2) = −0.0576…
    assert!(close_to(
        g[1],
        0.473 * 0.0625 * 9.81 * (-0.198_669_33),
        1e-9
    ));
}

/// The regressor is the RNEA, linear in each link's ten parameters: Y(q, q̇, q̈) π = RNEA(q, q̇,
/// q̈) on the general chain at random states (Pinocchio's regressor is checked against the
/// exported arms in `.ci/run`, tests/xcheck/pinocchio_check.py).
#[test]
fn the_regressor_times_the_standard_parameters_is_rnea_on_a_general_chain() {
    use controllers::regressor::{joint_torque_regressor, standard_parameters};
    let mut rng = Uniform(38);
    let model = skew_chain(&mut rng);
    let n = model.dof();
    let mut data = model.data();
    let pi = standard_parameters(&model);
    for _ in 0..50 {
        let (q, qd, qdd) = random_state(&mut rng, n);
        let y = joint_torque_regressor(&model, &mut data, &q, &qd, &qdd).clone();
        let tau = rnea(&model, &mut data, &q, &qd, &qdd).clone();
        close("Y π", (&y * &pi).as_slice(), tau.as_slice(), 0.01);
        // Block (j, i) is zero for a link i inboard of joint j.
        for j in 0..n {
            for i in 0..j {
                assert_eq!(y.view((j, 10 * i), (1, 10)).amax(), 0.0, "Y[{j}, link {i}]");
            }
        }
    }
}

/// The base parameters carry every torque: Y_b π_b = Y π at states the base was not computed
/// on, with fewer parameters than the standard ten per link (Gautier's reduction by QR).
#[test]
fn the_base_parameters_reproduce_every_torque_with_fewer_columns() {
    use controllers::regressor::{joint_torque_regressor, standard_parameters, BaseParameters};
    let mut rng = Uniform(39);
    for model in [skew_chain(&mut rng), SerialChain::dd2(&ArmModel::paper())] {
        let n = model.dof();
        let base = BaseParameters::of_chain(&model, 40, 5);
        let pi = standard_parameters(&model);
        let pi_b = base.project(&pi);
        assert!(
            base.len() < 10 * n,
            "{} base parameters of {}",
            base.len(),
            10 * n
        );
        let mut data = model.data();
        let mut w = DMatrix::zeros(30 * n, 10 * n);
        for k in 0..30 {
            let (q, qd, qdd) = random_state(&mut rng, n);
            let y = joint_torque_regressor(&model, &mut data, &q, &qd, &qdd).clone();
            let full = &y * &pi;
            let reduced = base.columns(&y) * &pi_b;
            close("Y_b π_b", reduced.as_slice(), full.as_slice(), 0.01);
            w.view_mut((k * n, 0), (n, 10 * n)).copy_from(&y);
        }
        // The count is the rank of Y stacked over these other states, by its SVD.
        let sv = w.singular_values();
        let rank = sv.iter().filter(|&&s| s > 1e-10 * sv.max()).count();
        assert_eq!(base.len(), rank, "QR's base against the SVD's rank");
        let mut sorted: Vec<f64> = sv.iter().map(|&s| s / sv.max()).collect();
        sorted.sort_by(|a, b| b.total_cmp(a));
        println!(
            "{n} joints: {} base parameters of {}; singular values / σ₁ at the cut {:.1e} | {:.1e}",
            base.len(),
            10 * n,
            sorted[rank - 1],
            sorted.get(rank).copied().unwrap_or(0.0)
        );
    }
}
