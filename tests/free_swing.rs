//! Link 2 alone swings at 0.781 Hz (section 4.1), and with Table 3 friction its peaks follow an
//! independent integration of the pendulum equation (22).

use ddarm::channels as chn;
mod common;
use common::*;
use ddarm::analysis::fit::{extrema, zero_crossing_frequency};
use ddarm::Knobs;

#[test]
fn free_swing_period_is_0_781_hz() {
    let (_, out) = run("free-swing", &Knobs::default(), &[]);
    let t = out.trace.time_s();
    let q = ch(&out, chn::Q_RAD.at(0));
    let f = zero_crossing_frequency(&t, q, 0.0).expect("it oscillates");
    println!("free swing: {f:.5} Hz (paper 0.781 Hz)");
    // Viscous damping ζ ≈ 0.03 shifts the damped frequency by √(1−ζ²) − 1 ≈ −0.05 %: the 1 %
    // tolerance is the paper's two-figure reading of the period.
    assert!((f / 0.781 - 1.0).abs() < 0.01, "free swing at {f} Hz");
}

/// Independent model: I θ̈ + D θ̇ + Cf sgn θ̇ + M g l sin θ = 0 (22), with sticking when the
/// velocity passes zero where |M g l sin θ| ≤ Cf. Semi-implicit Euler at 10 µs.
fn pendulum_peaks(i: f64, d: f64, cf: f64, mgl: f64, q0: f64, duration: f64) -> Vec<(f64, f64)> {
    let h = 1e-5;
    let (mut q, mut v) = (q0, 0.0f64);
    let mut peaks = Vec::new();
    let mut t = 0.0;
    let mut dir = -q0.signum(); // released from rest, it first moves toward the bottom
    while t < duration {
        let gravity = mgl * q.sin();
        if v == 0.0 {
            if gravity.abs() <= cf {
                break; // stuck for good
            }
            dir = -gravity.signum();
        }
        let a = (-d * v - cf * dir - gravity) / i;
        let v_new = v + a * h;
        if v != 0.0 && v_new.signum() != v.signum() || (v == 0.0 && v_new.signum() != dir) {
            // Turning point inside the step: a peak.
            peaks.push((t, q));
            v = 0.0;
        } else {
            v = v_new;
            q += v * h;
        }
        t += h;
    }
    peaks
}

#[test]
fn free_swing_with_friction_follows_equation_22() {
    let (cfg, out) = run("free-swing-friction", &Knobs::default(), &[]);
    let l = cfg.plant.link2;
    let mgl = l.mass_kg * cfg.plant.gravity_m_s2 * l.com_m;
    let reference = pendulum_peaks(
        l.inertia_kgm2,
        l.viscous_nms_rad,
        l.coulomb_nm,
        mgl,
        1.0,
        12.0,
    );
    let q = ch(&out, chn::Q_RAD.at(0));
    let t = out.trace.time_s();
    // The testbed's turning points, start excluded.
    let mut sim: Vec<(f64, f64)> = extrema(q)
        .into_iter()
        .filter(|(k, _)| *k > 0)
        .map(|(k, v)| (t[k], v))
        .collect();
    // The last turning point is where dry friction holds it for good; Rapier's friction
    // constraint leaves a creep of ~1e-10 rad/s there, so take the final angle as that peak.
    if let (Some(&last), Some(&q_end)) = (t.last(), q.last()) {
        if sim.last().is_none_or(|p| (p.1 - q_end).abs() > 1e-6) {
            sim.push((last, q_end));
        }
    }
    // From 1.0 rad the dry friction stops it after a few swings.
    assert!(
        reference.len() >= 3,
        "the reference swings several times: {reference:?}"
    );
    let n = reference.len();
    assert_eq!(
        sim.len(),
        n,
        "same number of turning points\ntestbed {sim:?}\nreference {reference:?}"
    );
    for k in 0..n {
        let (ts, qs) = sim[k];
        let (tr, qr) = reference[k];
        println!("peak {k}: testbed {qs:+.5} rad at {ts:.3} s, eq. (22) {qr:+.5} rad at {tr:.3} s");
        assert!(
            (qs - qr).abs() <= 0.05 * qr.abs(),
            "peak {k}: testbed {qs} vs eq. (22) {qr}"
        );
    }
}
