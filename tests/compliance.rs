//! Compliance (Fig. 7): at every hold K·(X − X0) equals the applied tip force within 2 % plus
//! the Coulomb friction band |J⁻ᵀ Cf|, and the sensorless estimate equals it within 5 % plus
//! the same band.

use ddarm::channels as chn;
mod common;
use common::*;
use controllers::{chain, ArmModel};
use ddarm::Knobs;
use nalgebra::{Matrix2, Vector2};

/// Tip force that the joints' Coulomb friction can hold at absolute angles q, per axis:
/// generalized friction Q = (a − b, b) with |a| ≤ Cf2, |b| ≤ Cf3, mapped by J⁻ᵀ.
fn friction_band(l2: f64, l3: f64, cf2: f64, cf3: f64, q: [f64; 2]) -> [f64; 2] {
    let j = jacobian(l2, l3, q);
    let jit = j.transpose().try_inverse().expect("not singular");
    let a = jit * Vector2::new(1.0, 0.0);
    let b = jit * Vector2::new(-1.0, 1.0);
    [
        a[0].abs() * cf2 + b[0].abs() * cf3,
        a[1].abs() * cf2 + b[1].abs() * cf3,
    ]
}

/// The tip Jacobian J = ∂L/∂θ of the 2-DOF arm in absolute angles.
fn jacobian(l2: f64, l3: f64, q: [f64; 2]) -> Matrix2<f64> {
    Matrix2::new(
        l2 * q[0].cos(),
        l3 * q[1].cos(),
        l2 * q[0].sin(),
        l3 * q[1].sin(),
    )
}

/// One sample of a hold: the tip spring K·(X − X0), the applied and estimated force, the angles.
struct Hold {
    t_s: f64,
    spring: [f64; 2],
    applied: [f64; 2],
    est: [f64; 2],
    q: [f64; 2],
}

/// Each known force's hold sampled 1 s and 10 ms before its release (after the transient: ζ ≈
/// 0.7, fn ≈ 1 Hz).
fn holds(cfg: &ddarm::RunConfig, out: &ddarm::RunOutput) -> Vec<Hold> {
    let k = match cfg.controller.law {
        controllers::Law::Cartesian(t) => t.stiffness_n_m,
        _ => panic!("cartesian"),
    };
    let t = out.trace.time_s();
    let c = |n: &str| ch(out, n);
    let (ty, tz) = (c(chn::TIP_POS_M.y), c(chn::TIP_POS_M.z));
    let (x0y, x0z) = (c(chn::X0_M.y), c(chn::X0_M.z));
    let (fy, fz) = (c(chn::FORCE_TRUE_N.y), c(chn::FORCE_TRUE_N.z));
    let (ey, ez) = (c(chn::FORCE_EST_N.y), c(chn::FORCE_EST_N.z));
    let (q2, q3) = (c(chn::Q_RAD.at(0)), c(chn::Q_RAD.at(1)));
    let mut out = Vec::new();
    for f in &cfg.external {
        let end = f.start_s + f.ramp_s + f.hold_s;
        for at in [end - 1.0, end - 0.01] {
            let kk = t.iter().position(|&x| x >= at).expect("hold in the run");
            out.push(Hold {
                t_s: t[kk],
                spring: [k[0] * (ty[kk] - x0y[kk]), k[1] * (tz[kk] - x0z[kk])],
                applied: [fy[kk], fz[kk]],
                est: [ey[kk], ez[kk]],
                q: [q2[kk], q3[kk]],
            });
        }
    }
    out
}

#[test]
fn holds_match_applied_force_within_friction_band() {
    let (cfg, out) = run("compliance", &Knobs::default(), &[]);
    let p = &cfg.plant;
    let l3 = p.link3.expect("two links");
    let samples = holds(&cfg, &out);
    for h in &samples {
        let band = friction_band(
            p.link2.length_m,
            l3.length_m,
            p.link2.coulomb_nm,
            l3.coulomb_nm,
            h.q,
        );
        for axis in 0..2 {
            let (spring, applied, est) = (h.spring[axis], h.applied[axis], h.est[axis]);
            let err = (spring - applied).abs();
            let err_est = (est - applied).abs();
            let tol = 0.02 * applied.abs() + band[axis];
            let tol_est = 0.05 * applied.abs() + band[axis];
            println!(
                "t = {:.2} s axis {axis}: applied {applied:+.3} N, K·(X−X0) {spring:+.3} N, estimate {est:+.3} N, friction band {:.3} N (used {:.0} %)",
                h.t_s, band[axis],
                100.0 * (err - 0.02 * applied.abs()).max(0.0) / band[axis]
            );
            assert!(
                err <= tol,
                "t = {}: K·(X − X0) {spring} vs applied {applied} (tolerance {tol})",
                h.t_s
            );
            assert!(
                err_est <= tol_est,
                "t = {}: estimate {est} vs applied {applied} (tolerance {tol_est})",
                h.t_s
            );
        }
    }
    assert_eq!(samples.len(), 4);
}

/// With no Coulomb friction to hide behind (plant and model: `--no-coulomb`), every hold's
/// K·(X − X0) equals the applied force to within what one encoder pulse per joint moves the
/// tip, through K; the sensorless estimate equals it to within the same, plus what one pulse
/// changes the model's gravity torque by (mapped to the tip by J⁻ᵀ), plus the 5 % of the
/// applied force the friction test above allows it (its velocity and acceleration estimates
/// dither across a pulse at rest). A 20 % error in the compliance cannot pass.
#[test]
fn without_friction_holds_match_applied_force_to_two_pulses() {
    let knobs = Knobs {
        no_coulomb: true,
        ..Knobs::default()
    };
    let (cfg, out) = run("compliance", &knobs, &[]);
    let k = match cfg.controller.law {
        controllers::Law::Cartesian(t) => t.stiffness_n_m,
        _ => panic!("cartesian"),
    };
    let model = cfg.controller.model;
    let pulse = cfg.encoder.pulse_rad();
    let samples = holds(&cfg, &out);
    let arm = chain::SerialChain::dd2(&model);
    let mut data = arm.data();
    for h in &samples {
        let q = Vector2::new(h.q[0], h.q[1]);
        let l3 = model.link3.expect("the 2-DOF arm").length_m;
        let j = jacobian(model.link2.length_m, l3, h.q);
        // Two pulses on each joint: the tip moves by at most 2 |J| Δ per axis.
        let tip_pulse = [
            2.0 * (j[(0, 0)].abs() + j[(0, 1)].abs()) * pulse,
            2.0 * (j[(1, 0)].abs() + j[(1, 1)].abs()) * pulse,
        ];
        // …and the model's gravity torque by ∂G/∂θ Δ, which the estimate maps by J⁻ᵀ (G on
        // the model's chain, in relative angles, as the generalized force of θ: T⁻ᵀ G_rel).
        let mut g_abs = |th: Vector2<f64>| {
            let g = chain::gravity(&arm, &mut data, chain::relative_angles(th).as_slice());
            ArmModel::generalized_force(Vector2::new(g[0], g[1]))
        };
        let mut dg = |i: usize| {
            let mut dq = Vector2::zeros();
            dq[i] = pulse;
            g_abs(q + dq) - g_abs(q)
        };
        let jit = j.transpose().try_inverse().expect("not singular");
        let g_err = jit.abs() * (dg(0).abs() + dg(1).abs());
        // …and the D/A holds each torque to within half a step, 2 τ_max / 2^bits: at most
        // lsb2/2 + lsb3/2 on either generalized force, mapped by J⁻ᵀ.
        let bits = cfg.actuation.dac_bits;
        let lsb = |limit: f64| {
            if bits == 0 {
                0.0
            } else {
                2.0 * limit / f64::from(1u32 << bits)
            }
        };
        let l3 = cfg.plant.link3.expect("two links");
        let dq = 0.5 * (lsb(cfg.plant.link2.torque_limit_nm) + lsb(l3.torque_limit_nm));
        let dac_err = jit.abs() * Vector2::new(dq, dq);
        let magnitude = h.applied[0].hypot(h.applied[1]);
        for axis in 0..2 {
            let (spring, applied, est) = (h.spring[axis], h.applied[axis], h.est[axis]);
            let tol = k[axis] * tip_pulse[axis] + dac_err[axis];
            let tol_est = tol + g_err[axis] + 0.05 * magnitude;
            println!(
                "t = {:.2} s axis {axis}: applied {applied:+.4} N, K·(X−X0) {spring:+.4} N (±{tol:.4}), estimate {est:+.4} N (±{tol_est:.4})",
                h.t_s
            );
            assert!(
                (spring - applied).abs() <= tol,
                "t = {}: K·(X − X0) {spring} vs applied {applied} (±{tol})",
                h.t_s
            );
            assert!(
                (est - applied).abs() <= tol_est,
                "t = {}: estimate {est} vs applied {applied} (±{tol_est})",
                h.t_s
            );
        }
    }
    assert_eq!(samples.len(), 4);
}
