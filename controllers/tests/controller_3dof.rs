//! On the 3-DOF arm (axis 1 active, `SerialChain::dd3`) the one controller runs the laws only
//! the 2-DOF wing had: sampled every T with its torque held, fed the exact state, the paper's
//! (8) makes the tip obey the target M ë + B ė + K e = 0 on all three axes, and (28) per joint
//! makes every joint obey its own I_d ë + B ė + K e = 0 — each to a gap that is the hold's:
//! first order in T (it halves from 2 ms to 1 ms) and nothing left of it extrapolated to
//! T = 0. (At 2 ms the gap is 12 % of the tip's swing and 2 % of the joints': the paper's
//! acceleration feedback acts on the θ̈ of the hold just ended, a delay the target's ξ = 20 %
//! amplifies fivefold.)

mod common;

use common::{dd3_unclamped, paper_settings, spatial_target};
use controllers::controller::{ChainLaw, Controller, ControllerConfig, Measurements};
use controllers::impedance::{assign, JointTarget};
use controllers::task_law::{chain_state, forward_dynamics, ChainState, TaskAxes, TaskReference};
use controllers::JointEstimate;
use nalgebra::{SVector, Vector3};

/// The arm from rest at `q_start` under the one controller with `law` toward the fixed
/// reference `x0` (tip position, or the joints' q0), sampled every `period_us`, the plant the
/// chain's own dynamics integrated at 10 µs (semi-implicit Euler) under the held torque; the
/// target's responses `target(e, ė) → ë` integrated beside it from the same error. Returns
/// the largest gap between the measured error (`error(q)`) and the target's, over 1 s.
fn run(
    law: ChainLaw<3>,
    period_us: u64,
    q_start: SVector<f64, 3>,
    x0: Vector3<f64>,
    error: &dyn Fn(&ChainState<3, 3>, &SVector<f64, 3>) -> Vector3<f64>,
    target: &dyn Fn(Vector3<f64>, Vector3<f64>) -> Vector3<f64>,
) -> f64 {
    let chain = dd3_unclamped();
    let cfg = ControllerConfig::with_settings(
        &paper_settings(period_us as f64 * 1e-6).control,
        chain.clone(),
        TaskAxes::SPATIAL,
        law,
    );
    let mut ctl: Controller<3, 3> = Controller::new(cfg).expect("controller");
    let mut data = chain.data();
    let plan = move |_t: f64| TaskReference {
        x0,
        xd0: Vector3::zeros(),
        xdd0: Vector3::zeros(),
    };
    let (mut q, mut qd) = (q_start, SVector::<f64, 3>::zeros());
    let state = |data: &mut _, q: &SVector<f64, 3>, qd: &SVector<f64, 3>| -> ChainState<3, 3> {
        chain_state(&chain, data, &TaskAxes::SPATIAL, q, qd, qd)
    };
    let s0 = state(&mut data, &q, &qd);
    let (mut e, mut ed) = (error(&s0, &q), Vector3::zeros());
    let mut tau = SVector::<f64, 3>::zeros();
    let mut qdd = forward_dynamics(&s0, &tau);
    let step_us = 10u64;
    let h = step_us as f64 * 1e-6;
    let mut worst: f64 = 0.0;
    for k in 0..100_000u64 {
        let now = k * step_us;
        if now.is_multiple_of(period_us) {
            let exact: [JointEstimate; 3] = std::array::from_fn(|i| JointEstimate {
                q_rad: q[i],
                qd_rad_s: qd[i],
                qdd_rad_s2: qdd[i],
            });
            tau = SVector::from(
                ctl.tick(now, Measurements::TrueState(&exact), &plan)
                    .tau_cmd_nm,
            );
        }
        let s = state(&mut data, &q, &qd);
        qdd = forward_dynamics(&s, &tau);
        qd += qdd * h;
        q += qd * h;
        ed += target(e, ed) * h;
        e += ed * h;
        let s = state(&mut data, &q, &qd);
        worst = worst.max((error(&s, &q) - e).abs().max());
    }
    worst
}

/// The gaps at T = 2 ms and 1 ms, and the swing they are judged against.
fn judge(what: &str, gaps: (f64, f64), swing: f64) {
    let (t2, t1) = gaps;
    println!("{what}: gap {t2:.3e} at 2 ms, {t1:.3e} at 1 ms (swing {swing:.3e})");
    let ratio = t2 / t1;
    assert!(
        (1.6..=2.4).contains(&ratio),
        "{what}: gap {t2} → {t1}: not the hold's first order in T"
    );
    // Extrapolated to T = 0 (Richardson, g(T) ≈ c T), the gap vanishes: the law itself is
    // exact and only the hold errs. 1 % of the swing leaves room for the plant's 10 µs
    // integration; a missing term of the law leaves a gap that does not shrink with T (JᵀMJ̇q̇
    // left out of (8): 11 mm of a 30 mm swing, tests/task_law.rs).
    let limit = 2.0 * t1 - t2;
    assert!(
        limit.abs() <= 0.01 * swing,
        "{what}: the gap extrapolated to T = 0 is {limit} against a swing of {swing}"
    );
}

#[test]
fn on_the_3dof_arm_8_makes_the_tip_obey_the_target_on_x_y_z() {
    let task = spatial_target();
    let q_start = SVector::<f64, 3>::new(0.3, 0.5, 0.9);
    let chain = dd3_unclamped();
    let mut data = chain.data();
    let z = SVector::<f64, 3>::zeros();
    let start: ChainState<3, 3> =
        chain_state(&chain, &mut data, &TaskAxes::SPATIAL, &q_start, &z, &z);
    let offset = Vector3::new(0.02, -0.03, 0.025);
    let x0 = start.tip_m + offset;
    let error = |s: &ChainState<3, 3>, _q: &SVector<f64, 3>| s.tip_m - x0;
    let target = |e: Vector3<f64>, ed: Vector3<f64>| {
        -(task.damping_n_s_m.component_mul(&ed) + task.stiffness_n_m.component_mul(&e))
            .component_div(&task.mass_kg)
    };
    let gap = |us| run(ChainLaw::Cartesian(task), us, q_start, x0, &error, &target);
    judge("(8), tip", (gap(2000), gap(1000)), offset.abs().max());
}

#[test]
fn on_the_3dof_arm_28_makes_every_joint_obey_its_own_target() {
    // Per joint: I_d 0.3 / 0.15 / 0.02 kg·m² at 1, 1.5, 2 Hz, ζ 0.2.
    let joint = |i: f64, f: f64| {
        let (m, b, k) = assign(i, 100.0, f, 0.2);
        JointTarget {
            inertia_kgm2: m,
            damping_nms_rad: b,
            stiffness_nm_rad: k,
        }
    };
    let targets = vec![joint(0.3, 1.0), joint(0.15, 1.5), joint(0.02, 2.0)];
    let q_start = SVector::<f64, 3>::new(0.3, 0.5, 0.9);
    let offset = Vector3::new(0.1, -0.15, 0.12);
    let q0 = q_start + offset;
    let error = |_s: &ChainState<3, 3>, q: &SVector<f64, 3>| q - q0;
    let t = targets.clone();
    let target = move |e: Vector3<f64>, ed: Vector3<f64>| {
        Vector3::from_fn(|i, _| {
            -(t[i].damping_nms_rad * ed[i] + t[i].stiffness_nm_rad * e[i]) / t[i].inertia_kgm2
        })
    };
    let gap = |us| {
        run(
            ChainLaw::Joint(targets.clone()),
            us,
            q_start,
            q0,
            &error,
            &target,
        )
    };
    judge("(28), joints", (gap(2000), gap(1000)), offset.abs().max());
}
