//! (29)–(31) on the 3-DOF arm's task: the one controller presses the tip, X0 moving at constant
//! speed along x below a flat pad, and the surface recovered from its sensorless force estimate,
//! X = X0 + K⁻¹ F̂ (31), stays on the tip it pressed. Fed the exact state on a perfect model,
//! F̂ is the contact force to rounding at every tick; (31) then errs by what it neglects,
//! M(Ẍ − Ẍ0) + B(Ẋ − Ẋ0), and by the sampled law's departure from the target (largest where a
//! joint reverses and its Coulomb term flips inside a hold) — over the sliding, under a tenth
//! of the pad's compliance F / k_pad RMS: the recovery resolves how far the tip sinks into the
//! pad, which it reports as the surface.

mod common;

use common::{dd3_unclamped, paper_settings};
use controllers::controller::{ChainLaw, Controller, ControllerConfig, Measurements};
use controllers::impedance::assign;
use controllers::task_law::{
    chain_state, forward_dynamics, ChainState, TaskAxes, TaskReference, TaskTarget,
};
use controllers::JointEstimate;
use nalgebra::{SVector, Vector3};

#[test]
fn on_the_3dof_arm_31_recovers_the_pressed_surface() {
    let chain = dd3_unclamped();
    // ξ 30 % of 4.727 kg at 2 Hz, ζ 0.7 on every axis.
    let (m, b, k) = assign(4.727, 30.0, 2.0, 0.7);
    let task = TaskTarget {
        mass_kg: Vector3::repeat(m),
        damping_n_s_m: Vector3::repeat(b),
        stiffness_n_m: Vector3::repeat(k),
    };
    let cfg = ControllerConfig::with_settings(
        &paper_settings(0.002).control,
        chain.clone(),
        TaskAxes::SPATIAL,
        ChainLaw::Cartesian(task),
    );
    let mut ctl: Controller<3, 3> = Controller::new(cfg).expect("controller");
    let mut data = chain.data();
    let axes = TaskAxes::SPATIAL;
    let (mut q, mut qd) = (
        SVector::<f64, 3>::new(0.3, 0.5, 0.9),
        SVector::<f64, 3>::zeros(),
    );
    let s0: ChainState<3, 3> = chain_state(&chain, &mut data, &axes, &q, &qd, &qd);
    let start = s0.tip_m;
    // The pad: z ≤ start z − 5 mm, 2 kN/m and 20 N·s/m (the collision world's pad), no
    // friction. X0 20 mm below the tip, moving along x at 5 cm/s.
    let (pad_z, k_pad, b_pad) = (start.z - 0.005, 2000.0, 20.0);
    let speed = 0.05;
    let x0 = move |t: f64| TaskReference {
        x0: start + Vector3::new(speed * t, 0.0, -0.02),
        xd0: Vector3::new(speed, 0.0, 0.0),
        xdd0: Vector3::zeros(),
    };
    let contact = |s: &ChainState<3, 3>| -> f64 {
        let depth = pad_z - s.tip_m.z;
        if depth <= 0.0 {
            return 0.0;
        }
        let vz = (s.jacobian * s.qd_rad_s).z;
        (k_pad * depth - b_pad * vz).max(0.0)
    };
    let accel = |s: &ChainState<3, 3>, tau: &SVector<f64, 3>| {
        let f = Vector3::new(0.0, 0.0, contact(s));
        forward_dynamics(s, &(tau + s.jacobian.transpose() * f))
    };
    let (h, period_us, step_us) = (1e-5, 2000u64, 10u64);
    let mut tau = SVector::<f64, 3>::zeros();
    let mut qdd;
    let (mut worst_gap, mut pressed, mut sum_sq, mut depth_sum, mut n) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
    for kk in 0..200_000u64 {
        let now = kk * step_us;
        if now.is_multiple_of(period_us) {
            // The true state now: θ̈ under the torque still held (the one the residual takes
            // as acting), at this instant's friction and contact.
            let s: ChainState<3, 3> = chain_state(&chain, &mut data, &axes, &q, &qd, &qd);
            qdd = accel(&s, &tau);
            let exact: [JointEstimate; 3] = std::array::from_fn(|i| JointEstimate {
                q_rad: q[i],
                qd_rad_s: qd[i],
                qdd_rad_s2: qdd[i],
            });
            let o = ctl.tick(now, Measurements::TrueState(&exact), &x0);
            tau = SVector::from(o.tau_cmd_nm);
            let t = now as f64 * 1e-6;
            let s: ChainState<3, 3> = chain_state(&chain, &mut data, &axes, &q, &qd, &qd);
            if t > 0.5 {
                let f = contact(&s);
                assert!(f > 0.0, "t {t:.3} s: the tip left the pad");
                // The sensorless force is the contact's: exact state, the model the plant.
                let fe = Vector3::from(o.force_est_n);
                assert!(
                    (fe - Vector3::new(0.0, 0.0, f)).norm() <= 1e-9 * f.max(1.0),
                    "t {t:.3} s: F̂ {fe:?} against the contact's {f} N"
                );
                // (31): X = X0 + K⁻¹ F̂, on z, against the tip.
                let z_rec = o.reference.x0.z + o.force_est_n[2] / k;
                let gap = z_rec - s.tip_m.z;
                sum_sq += gap * gap;
                worst_gap = worst_gap.max(gap.abs());
                depth_sum += f / k_pad;
                pressed = pressed.max(f);
                n += 1;
            }
        }
        let s: ChainState<3, 3> = chain_state(&chain, &mut data, &axes, &q, &qd, &qd);
        qdd = accel(&s, &tau);
        qd += qdd * h;
        q += qd * h;
    }
    let (rms, depth) = ((sum_sq / n as f64).sqrt(), depth_sum / n as f64);
    println!(
        "pressed with up to {pressed:.2} N, {:.3} mm into the pad on average; (31) on the tip: RMS {rms:.2e} m, worst {worst_gap:.2e} m",
        1e3 * depth
    );
    assert!(
        rms <= 0.1 * depth,
        "(31) off the pressed tip by {rms} m RMS, the pad's compliance {depth} m"
    );
    assert!(pressed > 1.0, "the tip did not press the pad: {pressed} N");
}
