//! On the paper's arm (`SerialChain::dd2`) the one controller is the paper's closed forms: fed the
//! true state at random states, it commands (12)/(A17) and inertia shaping of
//! `controllers::impedance` (acceleration term on and off), (28) and its force law on link 2
//! alone, the identification law (23) on joint 2 and on joint 3 and the excitation's law, to
//! 1e-12, and records the tip force J⁻ᵀ of the model residual (27). A chain of another joint
//! count, and a law an arm cannot run, are refused by name.
//!
//! (The improved chain's parts — the edge Kalman filter, mid-hold, the edge-rate filter, the
//! fallback — have no closed form: commit 826765d compared them tick by tick with the 2-DOF
//! controller this one replaced, and the goldens hold them at the world level.)

mod common;

use common::paper_laws::{cartesian_force_law, cartesian_law, joint_force_law, joint_law};
use common::paper_laws::{excite_law, identify_law};
use common::ClosedForms;
use controllers::chain::SerialChain;
use controllers::controller::{ChainLaw, Controller, ControllerConfig, Measurements};
use controllers::excite::{Excitation, JointExcitation};
use controllers::identify::{IdJoint, IdentifyTarget};
use controllers::impedance::{CartesianTarget, JointTarget, Reference};
use controllers::seeded::Uniform;
use controllers::settings::{ControllerSettings, Feedback};
use controllers::task_law::{TaskAxes, TaskReference};
use controllers::{ArmModel, JointEstimate, Law, Path};
use nalgebra::{Matrix2, Vector2};

const PERIOD_S: f64 = 0.002;

/// The 2-DOF world's settings with `law` on `model`, the paper's estimator, no force filter
/// (the recorded force is the residual's own), a moving plan.
fn settings(model: &ArmModel, law: Law, feedback: Feedback, accel: bool) -> ControllerSettings {
    let mut model = *model;
    // No clamp: the law's own torque is compared.
    model.link2.torque_limit_nm = 1e6;
    if let Some(l3) = model.link3.as_mut() {
        l3.torque_limit_nm = 1e6;
    }
    let base = common::paper_settings(PERIOD_S);
    ControllerSettings {
        model,
        law,
        path: path(),
        control: controllers::ControlSettings {
            acceleration_term: accel,
            output_delay_s: 0.0015,
            dac_bits: 0,
            feedback,
            ..base.control
        },
        ..base
    }
}

/// A moving plan with Ẋ0 and Ẍ0: quintic segments through two points.
fn path() -> Path {
    use controllers::path::{Geometry, Plan, TimeLaw};
    Path {
        start: Vector2::new(0.125, -0.36),
        plan: Some(Plan {
            geometry: Geometry::Waypoints {
                points: vec![Vector2::new(0.05, -0.40), Vector2::new(0.15, -0.33)],
                segment_s: 0.8,
            },
            law: TimeLaw::Quintic,
            start_s: 0.2,
        }),
        ..Default::default()
    }
}

fn plan(t_s: f64) -> TaskReference<2> {
    let r = path().at(t_s);
    TaskReference {
        x0: r.x0,
        xd0: r.xd0,
        xdd0: r.xdd0,
    }
}

/// A random relative state (q, q̇, q̈) of `n` joints and a time on the plan; the elbow bent by
/// 0.5 to 2.6 rad either way (off the singularity, where J⁻¹ would amplify rounding).
fn random_state(rng: &mut Uniform, n: usize) -> ([JointEstimate; 2], f64) {
    let mut est = [JointEstimate::default(); 2];
    for (i, e) in est.iter_mut().enumerate().take(n) {
        let q = if i == 1 {
            rng.next(0.5, 2.6) * if rng.next(-1.0, 1.0) < 0.0 { -1.0 } else { 1.0 }
        } else {
            rng.next(-2.5, 2.5)
        };
        *e = JointEstimate {
            q_rad: q,
            qd_rad_s: rng.next(-3.0, 3.0),
            qdd_rad_s2: rng.next(-20.0, 20.0),
        };
    }
    // On the counter clock (the controller reads its plan at the tick's clock value).
    (est, (rng.next(0.0, 2.5) * 1e6).round() * 1e-6)
}

/// The one controller, built by `ControllerConfig::planar` from `s`, fed the true state `est`
/// at `t_s` on its first tick (nothing has acted yet): its motor torques and tip force.
fn tick<const N: usize>(
    s: &ControllerSettings,
    est: &[JointEstimate],
    t_s: f64,
) -> ([f64; N], [f64; 2]) {
    let cfg = ControllerConfig::planar(s);
    let mut c: Controller<N, 2> = Controller::new(cfg).expect("controller");
    let now = (t_s * 1e6).round() as u64;
    let o = c.tick(now, Measurements::TrueState(&est[..N]), &plan);
    (o.tau_cmd_nm, o.force_est_n)
}

fn close(what: &str, ours: &[f64], paper: &[f64]) {
    for (a, b) in ours.iter().zip(paper) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{what}: the chain's {ours:?}, the closed form's {paper:?}"
        );
    }
}

/// The absolute angles, rates and accelerations θ = T q of the relative ones.
fn absolute(est: &[JointEstimate; 2]) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
    let t = Matrix2::new(1.0, 0.0, 1.0, 1.0);
    let v = |f: fn(&JointEstimate) -> f64| t * Vector2::new(f(&est[0]), f(&est[1]));
    (v(|e| e.q_rad), v(|e| e.qd_rad_s), v(|e| e.qdd_rad_s2))
}

fn reference(t_s: f64) -> Reference {
    path().at(t_s)
}

#[test]
fn on_the_paper_arm_it_commands_a17_and_inertia_shaping() {
    let mut arm = ArmModel::paper();
    arm.coulomb_band_rad_s = 0.02;
    let target = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.3, 0.3]);
    let mut rng = Uniform(35);
    for _ in 0..200 {
        let (est, t_s) = random_state(&mut rng, 2);
        let (th, thd, thdd) = absolute(&est);
        let r = reference(t_s);
        // (27) in absolute coordinates, nothing acting yet: the residual is the model's torque.
        let q_ext = arm.inertia(th) * thdd + arm.viscous() * thd + arm.c_terms(th, thd);
        for accel in [true, false] {
            let s = settings(&arm, Law::Cartesian(target), Feedback::Acceleration, accel);
            let (tau, f) = tick::<2>(&s, &est, t_s);
            let paper = cartesian_law(&arm, &target, accel, th, thd, thdd, thd, &r);
            close(
                "(12)/(A17)",
                &tau,
                ArmModel::motor_torques(paper).as_slice(),
            );
            // Jᵀ F̂ = Q̂ to rounding: the chain solves F̂ = (J Jᵀ)⁻¹ J Q̂ (condition κ², κ
            // J's) from a residual of terms as large as |I θ̈| or |C|, a few dozen ulps each.
            let j = arm.jacobian(th);
            let sv = j.singular_values();
            let kappa = sv.max() / sv.min();
            let scale = (arm.inertia(th) * thdd)
                .norm()
                .max(arm.c_terms(th, thd).norm())
                .max(1.0);
            let gap = (j.transpose() * Vector2::from(f) - q_ext).norm();
            assert!(
                gap <= 1e-14 * kappa * kappa * scale,
                "Jᵀ F̂ − Q̂ = {gap} (κ {kappa}, {scale} N·m)"
            );
        }
        let s = settings(&arm, Law::Cartesian(target), Feedback::Force, true);
        let (tau, _) = tick::<2>(&s, &est, t_s);
        let paper = cartesian_force_law(&arm, &target, th, thd, thd, q_ext, &r);
        close(
            "inertia shaping",
            &tau,
            ArmModel::motor_torques(paper).as_slice(),
        );
    }
}

#[test]
fn on_link_2_alone_it_commands_the_1dof_law_28() {
    let mut arm = ArmModel::paper();
    arm.link3 = None;
    arm.coulomb_band_rad_s = 0.02;
    let target = JointTarget {
        inertia_kgm2: 0.2,
        damping_nms_rad: 0.3,
        stiffness_nm_rad: 30.0,
    };
    let mut rng = Uniform(28);
    for _ in 0..200 {
        let (est, t_s) = random_state(&mut rng, 1);
        let e = est[0];
        let r = reference(t_s);
        let (q0, qd0, qdd0) = (r.x0[0], r.xd0[0], r.xdd0[0]);
        for accel in [true, false] {
            let s = settings(&arm, Law::Joint(target), Feedback::Acceleration, accel);
            let (tau, _) = tick::<1>(&s, &est, t_s);
            let paper = joint_law(
                &arm,
                &target,
                accel,
                e.q_rad,
                e.qd_rad_s,
                e.qdd_rad_s2,
                q0,
                qd0,
                qdd0,
            );
            close("(28)", &tau, &[paper]);
        }
        let l2 = arm.link2;
        let tau_ext = l2.inertia_kgm2 * e.qdd_rad_s2
            + l2.viscous_nms_rad * e.qd_rad_s
            + arm.c_terms_1dof(e.q_rad, e.qd_rad_s);
        let s = settings(&arm, Law::Joint(target), Feedback::Force, true);
        let (tau, _) = tick::<1>(&s, &est, t_s);
        let paper = joint_force_law(&arm, &target, e.q_rad, e.qd_rad_s, tau_ext, q0, qd0, qdd0);
        close("(28)'s inertia shaping", &tau, &[paper]);
    }
}

#[test]
fn on_the_paper_arm_it_commands_the_identification_laws() {
    let id = |joint| IdentifyTarget {
        joint,
        spring_nm_rad: 2.0,
        hold_kp_nm_rad: 200.0,
        hold_kd_nms_rad: 4.0,
    };
    let stroke = |c: f64, v: f64| JointExcitation {
        center_rad: c,
        half_stroke_rad: 0.3,
        speeds_rad_s: [0.2, 1.0, 0.0, 0.0],
        accel_rad_s2: 4.0,
        kp_nm_rad: 40.0,
        kd_nms_rad: 1.0 + v,
    };
    let ex = Excitation {
        joints: [stroke(0.3, 0.0), stroke(1.0, 0.5)],
        start_s: 0.2,
    };
    let arm = ArmModel::paper();
    let mut link2 = arm;
    link2.link3 = None;
    let mut rng = Uniform(23);
    for _ in 0..200 {
        let (est, t_s) = random_state(&mut rng, 2);
        let (th, thd, _) = absolute(&est);
        let theta0 = reference(t_s).x0[0];
        // (23) on joint 2 (link 2 alone) and on joint 3, joint 2 held at θ2 = 0.
        let s = settings(
            &link2,
            Law::Identify(id(IdJoint::Two)),
            Feedback::Acceleration,
            true,
        );
        let (tau, _) = tick::<1>(&s, &est, t_s);
        close(
            "(23) on joint 2",
            &tau,
            &identify_law(&link2, &id(IdJoint::Two), th, thd, theta0, 0.0)[..1],
        );
        let s = settings(
            &arm,
            Law::Identify(id(IdJoint::Three)),
            Feedback::Acceleration,
            true,
        );
        let (tau, _) = tick::<2>(&s, &est, t_s);
        close(
            "(23) on joint 3",
            &tau,
            &identify_law(&arm, &id(IdJoint::Three), th, thd, theta0, 0.0),
        );
        let s = settings(&arm, Law::Excite(ex), Feedback::Acceleration, true);
        let (tau, _) = tick::<2>(&s, &est, t_s);
        close(
            "the excitation",
            &tau,
            &excite_law(&arm, &ex, th, thd, (t_s * 1e6).round() * 1e-6),
        );
        let s = settings(&arm, Law::None, Feedback::Acceleration, true);
        assert_eq!(
            tick::<2>(&s, &est, t_s).0,
            [0.0; 2],
            "no control commands nothing"
        );
    }
}

#[test]
fn a_chain_of_another_joint_count_or_an_impossible_law_is_refused() {
    let target = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.3, 0.3]);
    let s = settings(
        &ArmModel::paper(),
        Law::Cartesian(target),
        Feedback::Acceleration,
        true,
    );
    let cfg = ControllerConfig::planar(&s);
    assert!(Controller::<3, 2>::new(cfg.clone()).is_err());
    // The Cartesian law on a one-joint chain (link 2 alone has one joint for two task axes).
    let mut one = cfg.clone();
    let mut arm = ArmModel::paper();
    arm.link3 = None;
    one.chain = SerialChain::dd2(&arm);
    let err = Controller::<1, 2>::new(one)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("controller.law"), "{err}");
    // A posture impedance off the Cartesian law.
    let mut posture = cfg;
    posture.law = ChainLaw::None;
    posture.axes = TaskAxes::PLANAR;
    posture.posture = Some(controllers::task_law::Posture {
        q_rad: vec![0.0; 2],
        stiffness_nm_rad: vec![1.0; 2],
        damping_nms_rad: vec![0.1; 2],
    });
    let err = Controller::<2, 2>::new(posture)
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("controller.posture"), "{err}");
}
