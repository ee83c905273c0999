//! Ω's layers on the chain (`controllers::space`) are the paper's closed forms on the 2-DOF arm:
//! the torque a demand needs, its ratio to the limits, the tip's own inertia, the damping the lag
//! leaves and the plan's energy equal the closed forms of (A5)–(A7) to 1e-12 κ at random points;
//! on the 3-DOF arm an in-plane demand at q1 = 0 needs the 2-DOF arm's torques on joints 2–3 and
//! none on axis 1; a redundant arm is refused by name.

mod common;

use common::paper_laws::cartesian_law;
use common::*;
use controllers::chain::{absolute_angles, relative_angles, SerialChain};
use controllers::impedance::{CartesianTarget, Reference};
use controllers::seeded::Uniform;
use controllers::space::{circle, zeta_with_lag, Demand, PlanState, Space};
use controllers::task_law::{TaskAxes, TaskTarget};
use controllers::{ArmModel, ControllerError, LinkParams};
use nalgebra::{Matrix2, SVector, Vector2, Vector3};
use std::f64::consts::TAU;

/// The closed forms (the oracle): the motor torques τ = (Q2 + Q3, Q3) of Q = Iθ̈ + Dvθ̇ + C − JᵀFe
/// in the paper's absolute angles θ, and the joint rates θ̇.
fn closed_form(
    m: &ArmModel,
    th: Vector2<f64>,
    xd: Vector2<f64>,
    xdd0: Vector2<f64>,
    fe: Vector2<f64>,
) -> (Vector2<f64>, Vector2<f64>) {
    let j = m.jacobian(th);
    let j_inv = j.try_inverse().expect("regular");
    let thd = j_inv * xd;
    let thdd = j_inv * (xdd0 - m.jacobian_dot(th, thd) * thd);
    let q = m.inertia(th) * thdd + m.viscous() * thd + m.c_terms(th, thd) - j.transpose() * fe;
    (ArmModel::motor_torques(q), thd)
}

fn planar(arm: &ArmModel, target: &CartesianTarget) -> Space<2> {
    Space::new(
        SerialChain::dd2(arm),
        TaskAxes::PLANAR,
        TaskTarget::from(target),
        true,
    )
    .expect("two joints, two axes")
}

/// κ(J) at `q` (the solves' rounding grows with it).
fn kappa(chain: &SerialChain, q: &Vector2<f64>) -> f64 {
    let mut d = chain.data();
    let j = controllers::chain::tip_jacobian(chain, &mut d, q.as_slice());
    let sv = Matrix2::new(j[(1, 0)], j[(1, 1)], j[(2, 0)], j[(2, 1)]).singular_values();
    sv.max() / sv.min()
}

#[test]
fn on_the_2dof_arm_omegas_layers_are_the_closed_forms() {
    let arm = ArmModel::paper();
    let target = CartesianTarget::from_ratios(4.727, [10.0, 5.0], [1.0, 1.0], [0.5, 0.5]);
    let space = planar(&arm, &target);
    let limits = Vector2::new(
        arm.link2.torque_limit_nm,
        arm.link3.expect("link 3").torque_limit_nm,
    );
    let mut data = space.data();
    let mut rng = Uniform(5);
    for _ in 0..100 {
        let q = Vector2::new(rng.next(-1.5, 1.5), rng.next(0.3, 2.8));
        let v = |rng: &mut Uniform, m: f64| Vector2::new(rng.next(-m, m), rng.next(-m, m));
        let (xd, xdd, fe) = (v(&mut rng, 0.3), v(&mut rng, 2.0), v(&mut rng, 5.0));
        let th = absolute_angles(q);
        let k = kappa(&space.chain, &q);
        let (tau, qd) = space
            .motion(&mut data, &q, &xd, &xdd, &fe)
            .expect("regular");
        let (want, thd) = closed_form(&arm, th, xd, xdd, fe);
        close_k("torque", tau.as_slice(), want.as_slice(), 0.01, k);
        close_k("q̇", qd.as_slice(), relative_angles(thd).as_slice(), 0.01, k);
        let r = space.ratio(&mut data, &q, &xd, &xdd, &fe).expect("regular");
        let rw = want.abs().component_div(&limits);
        close_k("ratio", &[r.ratio], &[rw.max()], 0.01, k);
        assert_eq!(r.joint, usize::from(rw[1] > rw[0]));
        // Λ = J⁻ᵀ I J⁻¹ in the absolute angles: the tip's inertia is coordinate-free.
        let j_inv = arm.jacobian(th).try_inverse().expect("regular");
        let lambda = (j_inv.transpose() * arm.inertia(th) * j_inv).diagonal();
        let li = space.tip_inertia_kg(&mut data, &q).expect("regular");
        close_k("Λ", li.as_slice(), lambda.as_slice(), 0.01, k * k);
        let z = space.effective_zeta(&mut data, &q, 0.01).expect("regular");
        let (w, z0) = (target.natural_frequency_hz(), target.damping_ratio());
        let zw = Vector2::from_fn(|i, _| {
            let xi = target.mass_kg[i] / lambda[i];
            if xi >= 1.0 {
                z0[i]
            } else {
                zeta_with_lag(z0[i], xi, w[i], 0.01)
            }
        });
        close_k("ζ_eff", z.as_slice(), zw.as_slice(), 0.01, k * k);
    }
}

/// At rest with no force the worst demand is gravity's alone.
#[test]
fn at_rest_the_ratio_is_gravitys() {
    let arm = ArmModel::paper();
    let t = CartesianTarget::from_ratios(4.727, [30.0, 30.0], [2.0, 2.0], [1.0, 1.0]);
    let space = planar(&arm, &t);
    let mut data = space.data();
    let q = Vector2::new(0.4, -0.3);
    let r = space
        .worst(&mut data, &q, &Demand::default(), &circle(12))
        .expect("regular");
    let g = ArmModel::motor_torques(arm.gravity(absolute_angles(q)));
    let want = (g[0].abs() / arm.link2.torque_limit_nm)
        .max(g[1].abs() / arm.link3.expect("link 3").torque_limit_nm);
    close("ratio", &[r.ratio], &[want], 0.01);
}

/// On the plan the law's torque is Ω's: the law (12) fed the state that realises the target
/// with Fe = 0 commands what `torque` says, and a force on the tip is taken by −JᵀFe.
#[test]
fn on_the_plan_the_torque_is_the_laws() {
    let arm = ArmModel::paper();
    let t = CartesianTarget::from_ratios(4.727, [30.0, 30.0], [2.0, 2.0], [1.0, 1.0]);
    let space = planar(&arm, &t);
    let mut data = space.data();
    let q = Vector2::new(0.4, -0.3);
    let th = absolute_angles(q);
    let (xd, xdd0) = (Vector2::new(0.2, -0.1), Vector2::new(-1.0, 0.7));
    let tau = space
        .torque(&mut data, &q, &xd, &xdd0, &Vector2::zeros())
        .expect("regular");
    let j_inv = arm.jacobian(th).try_inverse().expect("regular");
    let thd = j_inv * xd;
    let thdd = j_inv * (xdd0 - arm.jacobian_dot(th, thd) * thd);
    let r = Reference {
        x0: arm.tip(th),
        xd0: xd,
        xdd0,
    };
    let law = cartesian_law(&arm, &t, true, th, thd, thdd, thd, &r);
    close(
        "law",
        tau.as_slice(),
        ArmModel::motor_torques(law).as_slice(),
        1.0,
    );
    let fe = Vector2::new(2.0, -1.0);
    let with = space
        .torque(&mut data, &q, &xd, &xdd0, &fe)
        .expect("regular");
    let want = ArmModel::motor_torques(-arm.jacobian(th).transpose() * fe);
    close("−JᵀFe", (with - tau).as_slice(), want.as_slice(), 1.0);
}

/// ζ_eff follows the lag boundary ζ − (1 − ξ)/(2ξ)·ωτ where the target is lighter than the tip.
#[test]
fn the_stability_layer_follows_the_lag_boundary() {
    let arm = ArmModel::paper();
    // ξ 5 % of 4.727 kg: below the tip's own inertia on both axes.
    let t = CartesianTarget::from_ratios(4.727, [5.0, 5.0], [2.0, 2.0], [1.0, 1.0]);
    let space = planar(&arm, &t);
    let mut data = space.data();
    let q = Vector2::new(0.4, -0.3);
    let z = space.effective_zeta(&mut data, &q, 0.0).expect("regular");
    close("no lag", z.as_slice(), t.damping_ratio().as_slice(), 1.0);
    let z = space.effective_zeta(&mut data, &q, 0.01).expect("regular");
    let lambda = space.tip_inertia_kg(&mut data, &q).expect("regular");
    for i in 0..2 {
        let xi = t.mass_kg[i] / lambda[i];
        assert!(xi < 1.0, "ξ {xi} on axis {i}");
        let want = 1.0 - (1.0 - xi) / (2.0 * xi) * TAU * 2.0 * 0.01;
        close("ζ_eff", &[z[i]], &[want], 1.0);
    }
}

/// The plan's energy and peak torque ratio over its first second at 2 ms steps, the plan given
/// as (q, Ẋ0, Ẍ0) at t.
fn energy_over_the_plan<const N: usize>(
    space: &Space<N>,
    plan: impl Fn(f64) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>),
) -> (f64, f64) {
    let at = |t| {
        let (q_rad, xd_m_s, xdd_m_s2) = plan(t);
        Some(PlanState {
            q_rad,
            xd_m_s,
            xdd_m_s2,
        })
    };
    space
        .plan_energy_j(&mut space.data(), at, 0.0, 1.0, 0.002)
        .expect("regular")
}

/// The plan's energy ∫ Σ|τ_i q̇_i| dt is the closed forms' |τ2 θ̇2| + |τ3 (θ̇3 − θ̇2)| along a
/// circle, by the same midpoint rule.
#[test]
fn the_plans_energy_is_the_closed_forms() {
    let arm = ArmModel::paper();
    let t = CartesianTarget::from_ratios(4.727, [30.0, 30.0], [2.0, 2.0], [1.0, 1.0]);
    let space = planar(&arm, &t);
    let (c, r, w) = (Vector2::new(0.1, -0.35), 0.08, TAU * 0.7);
    let plan = |t: f64| {
        let (s, k) = (w * t).sin_cos();
        let x = c + r * Vector2::new(k, s);
        let xd = r * w * Vector2::new(-s, k);
        let xdd = -r * w * w * Vector2::new(k, s);
        (arm.inverse_kinematics(x, 1.0).expect("in reach"), xd, xdd)
    };
    let (e, peak) = energy_over_the_plan(&space, |t| {
        let (th, xd, xdd) = plan(t);
        (relative_angles(th), xd, xdd)
    });
    let (mut want, mut want_peak) = (0.0, 0.0f64);
    let limits = Vector2::new(
        arm.link2.torque_limit_nm,
        arm.link3.expect("link 3").torque_limit_nm,
    );
    for k in 0..500 {
        let (th, xd, xdd) = plan((k as f64 + 0.5) * 0.002);
        let (tau, thd) = closed_form(&arm, th, xd, xdd, Vector2::zeros());
        want += ((tau[0] * thd[0]).abs() + (tau[1] * (thd[1] - thd[0])).abs()) * 0.002;
        want_peak = want_peak.max(tau.abs().component_div(&limits).max());
    }
    assert!(e > 0.01, "a moving plan costs energy: {e} J");
    close_k("energy", &[e], &[want], 1e-3, 1e3);
    close_k("peak", &[peak], &[want_peak], 1e-3, 1e3);
}

#[test]
fn on_the_3dof_arm_an_in_plane_demand_is_the_2dof_arms() {
    let arm = ArmModel::paper();
    let dd3 = SerialChain::dd3(&arm, &LinkParams::paper_link1(), 0.02);
    let t3 = TaskTarget {
        mass_kg: Vector3::new(0.5, 0.5, 0.5),
        damping_n_s_m: Vector3::new(5.0, 5.0, 5.0),
        stiffness_n_m: Vector3::new(20.0, 20.0, 20.0),
    };
    let t2 = TaskTarget {
        mass_kg: Vector2::new(0.5, 0.5),
        damping_n_s_m: Vector2::new(5.0, 5.0),
        stiffness_n_m: Vector2::new(20.0, 20.0),
    };
    let s3 = Space::new(dd3, TaskAxes::SPATIAL, t3, true).expect("square");
    let s2 = Space::new(SerialChain::dd2(&arm), TaskAxes::PLANAR, t2, true).expect("square");
    let (mut d3, mut d2) = (s3.data(), s2.data());
    let mut rng = Uniform(9);
    for _ in 0..50 {
        let (q2, q3) = (rng.next(-1.5, 1.5), rng.next(0.3, 2.8));
        let v = |rng: &mut Uniform, m: f64| (rng.next(-m, m), rng.next(-m, m));
        let ((vy, vz), (ay, az), (fy, fz)) = (v(&mut rng, 0.3), v(&mut rng, 2.0), v(&mut rng, 5.0));
        let tau3 = s3
            .torque(
                &mut d3,
                &SVector::<f64, 3>::new(0.0, q2, q3),
                &Vector3::new(0.0, vy, vz),
                &Vector3::new(0.0, ay, az),
                &Vector3::new(0.0, fy, fz),
            )
            .expect("regular");
        let tau2 = s2
            .torque(
                &mut d2,
                &Vector2::new(q2, q3),
                &Vector2::new(vy, vz),
                &Vector2::new(ay, az),
                &Vector2::new(fy, fz),
            )
            .expect("regular");
        assert!(tau3[0].abs() <= 1e-9, "axis 1 needs {} N·m", tau3[0]);
        close_k(
            "joints 2–3",
            &[tau3[1], tau3[2]],
            tau2.as_slice(),
            0.01,
            1e3,
        );
    }
}

/// More joints than task axes: refused with the counts, not computed on the first N joints.
#[test]
fn a_redundant_arm_is_refused_by_name() {
    let arm = ArmModel::paper();
    let dd3 = SerialChain::dd3(&arm, &LinkParams::paper_link1(), 0.02);
    let t2 = TaskTarget::from(&CartesianTarget::from_ratios(
        4.727,
        [10.0, 10.0],
        [1.0, 1.0],
        [0.5, 0.5],
    ));
    let err = Space::new(dd3, TaskAxes::PLANAR, t2, true).expect_err("3 joints on 2 axes");
    assert!(matches!(
        err,
        ControllerError::NotApplicable {
            joints: 3,
            axes: 2,
            ..
        }
    ));
    assert!(err.to_string().contains("null-space posture"), "{err}");
}

/// On the 3-DOF arm a plan in the vertical plane through axis 1 (q1 = 0) costs the 2-DOF arm's
/// energy: axis 1 neither turns nor holds a torque, so it does no work.
#[test]
fn on_the_3dof_arm_an_in_plane_plan_costs_the_2dof_arms_energy() {
    let arm = ArmModel::paper();
    let t = CartesianTarget::from_ratios(4.727, [30.0, 30.0], [2.0, 2.0], [1.0, 1.0]);
    let t2 = TaskTarget::from(&t);
    let t3 = TaskTarget {
        mass_kg: Vector3::new(0.5, t2.mass_kg[0], t2.mass_kg[1]),
        damping_n_s_m: Vector3::new(5.0, t2.damping_n_s_m[0], t2.damping_n_s_m[1]),
        stiffness_n_m: Vector3::new(20.0, t2.stiffness_n_m[0], t2.stiffness_n_m[1]),
    };
    let dd3 = SerialChain::dd3(&arm, &LinkParams::paper_link1(), 0.02);
    let s3 = Space::new(dd3, TaskAxes::SPATIAL, t3, true).expect("square");
    let s2 = planar(&arm, &t);
    let (c, r, w) = (Vector2::new(0.12, -0.35), 0.06, TAU * 0.9);
    let plan = |t: f64| {
        let (s, k) = (w * t).sin_cos();
        let x = c + r * Vector2::new(k, s);
        let th = arm.inverse_kinematics(x, 1.0).expect("in reach");
        (
            relative_angles(th),
            r * w * Vector2::new(-s, k),
            -r * w * w * Vector2::new(k, s),
        )
    };
    let (e2, p2) = energy_over_the_plan(&s2, plan);
    let lift = |v: Vector2<f64>| Vector3::new(0.0, v[0], v[1]);
    let (e3, p3) = energy_over_the_plan(&s3, |t| {
        let (q, xd, xdd) = plan(t);
        (Vector3::new(0.0, q[0], q[1]), lift(xd), lift(xdd))
    });
    assert!(e2 > 0.01, "a moving plan costs energy: {e2} J");
    close_k("energy", &[e3], &[e2], 1e-3, 1e3);
    // Axis 1's limit differs from joint 2's, but axis 1 needs no torque: the same peak.
    close_k("peak", &[p3], &[p2], 1e-3, 1e3);
}
