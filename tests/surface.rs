//! Surface following (Fig. 9): sliding along a flat surface with X0 2 cm below its contact
//! height, the mean true normal force (Rapier's contact impulses) equals Kz × depth within 5 %
//! on a perfect model, and on the identified model Kz × depth plus what the model's error in
//! Coulomb friction pushes with; the sensorless estimate follows the true contact force to within
//! 20 % of it (RMS) on a perfect model; with the true state, the estimate's error is below 10 %
//! of the normal force on the least-squares model and higher on the paper method's, by its
//! Coulomb error (issue 25's bound).

use ddarm::channels as chn;
mod common;
use common::*;
use ddarm::analysis::theory::{friction_error_force, tip_friction_moment_force};
use ddarm::Knobs;

/// The target's Kz, X0's depth under the surface's contact height, and the surface.
fn kz_depth(cfg: &ddarm::RunConfig) -> (f64, f64, ddarm::params::Surface) {
    let kz = match cfg.controller.law {
        controllers::Law::Cartesian(t) => t.stiffness_n_m[1],
        _ => panic!("cartesian"),
    };
    let (surface, contact) = (
        cfg.env.surface.expect("surface"),
        cfg.env.contact.expect("contact"),
    );
    let depth = surface.height_m + contact.tip_radius_m - cfg.controller.path.start[1];
    (kz, depth, surface)
}

fn perfect() -> Knobs {
    Knobs {
        perfect_model: true,
        ..Knobs::default()
    }
}

#[test]
fn mean_normal_force_is_kz_times_depth() {
    let (cfg, out) = run("surface", &perfect(), &[]);
    let (kz, depth, surface) = kz_depth(&cfg);
    assert!((depth - 0.02).abs() < 1e-12);
    let t = out.trace.time_s();
    let fz = ch(&out, chn::FORCE_TRUE_N.z);
    let fy = ch(&out, chn::FORCE_TRUE_N.y);
    // After the start transient (X0 starts at 2 s), while X0 slides.
    let window: Vec<usize> = (0..t.len())
        .filter(|&k| t[k] >= 3.0 && t[k] <= 12.0)
        .collect();
    let mean_z = window.iter().map(|&k| fz[k]).sum::<f64>() / window.len() as f64;
    let mean_y = window.iter().map(|&k| fy[k]).sum::<f64>() / window.len() as f64;
    let expect = kz * depth;
    println!("mean normal force {mean_z:.4} N, Kz × depth {expect:.4} N; mean sliding friction {mean_y:.4} N (μ N = {:.4})", surface.friction * mean_z);
    assert!(
        (mean_z / expect - 1.0).abs() < 0.05,
        "normal force {mean_z} vs {expect}"
    );
    // Sliding in +y: friction on the arm points −y and is μ N (Coulomb, 10 % for its variation).
    assert!(
        mean_y < 0.0 && (mean_y.abs() / (surface.friction * mean_z) - 1.0).abs() < 0.10,
        "friction {mean_y}"
    );
}

/// The estimate is the model residual through a first-order 20 Hz low-pass
/// (`estimator.force_cutoff_hz`), so it is compared with the true force through the same
/// low-pass: Rapier's rigid contact hands over its force in single-step impulses (spikes of a few
/// newtons for 0.25 ms) that no 2 ms controller could see, and comparing against them would
/// measure the contact solver, not the estimate.
#[test]
fn sensorless_estimate_follows_the_contact_force() {
    let (cfg, out) = run("surface", &perfect(), &[]);
    let t = out.trace.time_s();
    let h = cfg.record_ns as f64 * 1e-9;
    let cutoff = 20.0;
    let mut sq = 0.0;
    let mut sq_raw = 0.0;
    let mut n = 0usize;
    let mut mean_normal = 0.0;
    let normal = ch(&out, chn::CONTACT_NORMAL_N);
    for axis in [0, 1] {
        let truth = ch(&out, chn::FORCE_TRUE_N.axis(axis));
        let est = ch(&out, chn::FORCE_EST_N.axis(axis));
        let mut lp = controllers::estimator::LowPass::new(cutoff, h);
        for k in 0..t.len() {
            let f = lp.update(truth[k]);
            if t[k] >= 3.0 && t[k] <= 12.0 {
                sq += (f - est[k]).powi(2);
                sq_raw += (truth[k] - est[k]).powi(2);
                if axis == 0 {
                    mean_normal += normal[k];
                    n += 1;
                }
            }
        }
    }
    mean_normal /= n as f64;
    let rms = (sq / n as f64).sqrt();
    let rms_raw = (sq_raw / n as f64).sqrt();
    println!(
        "estimate vs true contact force (both 20 Hz low-passed): RMS {rms:.4} N = {:.1} % of the mean normal force {mean_normal:.4} N; against the unfiltered truth {rms_raw:.4} N",
        100.0 * rms / mean_normal
    );
    assert!(
        rms < 0.2 * mean_normal,
        "RMS {rms} vs mean normal {mean_normal}"
    );
}

/// On the identified model the controller compensates Coulomb friction by its identified
/// values, the plant has the true ones: the difference ΔCf, in the direction each joint moves,
/// is an extra torque ΔQ = (ΔCf2 s2 − ΔCf3 s3, ΔCf3 s3) (s the sign of each joint's own rate)
/// that the surface has to take up as well, F = −J⁻ᵀ ΔQ. The mean normal force is Kz × depth
/// plus the mean of that, within the same 5 %.
#[test]
fn the_identified_models_friction_error_adds_to_the_normal_force() {
    let (cfg, out) = run("surface", &Knobs::default(), &[]);
    assert!(!cfg.provenance.perfect_model);
    let (kz, depth, _) = kz_depth(&cfg);
    let (m, p) = (cfg.controller.model, &cfg.plant);
    let d2 = m.link2.coulomb_nm - p.link2.coulomb_nm;
    let d3 = m.link3.expect("link 3").coulomb_nm - p.link3.expect("link 3").coulomb_nm;
    let t = out.trace.time_s();
    let fz = ch(&out, chn::FORCE_TRUE_N.z);
    let pushed = friction_error_force(&cfg, &out.trace).expect("two links");
    let moment = tip_friction_moment_force(&cfg, &out.trace).expect("a surface");
    let window: Vec<usize> = (0..t.len())
        .filter(|&k| t[k] >= 3.0 && t[k] <= 12.0)
        .collect();
    let (mut mean_z, mut extra, mut tip) = (0.0, 0.0, 0.0);
    for &k in &window {
        mean_z += fz[k];
        extra += pushed[k][1];
        tip += moment[k][1];
    }
    let n = window.len() as f64;
    let (mean_z, extra, tip) = (mean_z / n, extra / n, tip / n);
    let expect = kz * depth + extra + tip;
    println!(
        "identified model: mean normal force {mean_z:.4} N; Kz × depth {:.4} N + the model's friction error {extra:+.4} N + the tip's friction moment {tip:+.4} N = {expect:.4} N (ΔCf2 {d2:+.4}, ΔCf3 {d3:+.4} N·m)",
        kz * depth
    );
    assert!(
        (mean_z / expect - 1.0).abs() < 0.05,
        "normal force {mean_z} vs {expect}"
    );
}

/// The bound on the sensorless force estimate (< 10 % of the normal force against the 20 ms
/// truth): with the plant's *true* state, the residual's error is set by the model, because a
/// constant error in Coulomb friction is the same joint torque as a constant contact force. On
/// the least-squares model (Cf within 0.003 %) it is below 10 %; on the paper method's
/// (Cf2 −0.8 %) it is higher by what that error pushes with. The committed model file is the
/// least-squares one: with the old file put back (Cf2 +1.8 %: 17 %) this fails.
#[test]
fn the_identified_coulomb_friction_bounds_the_force_estimate() {
    use ddarm::analysis::report::force_vs_window_truth;
    let knobs = Knobs {
        sensing: Some(ddarm::Sensing::Reference),
        ..Knobs::default()
    };
    let share = |sets: &[&str]| {
        let (cfg, out) = run("surface", &knobs, sets);
        let (normal, err) =
            force_vs_window_truth(&cfg, &out.trace, 20_000_000).expect("in contact");
        err / normal
    };
    let identified = share(&[]);
    let paper_model = share(&["model.file='../models/identified-paper.toml'"]);
    println!(
        "true state: F̂ error vs 20 ms truth {:.1} % of the normal force on the least-squares model, {:.1} % on the paper method's",
        100.0 * identified,
        100.0 * paper_model
    );
    assert!(identified < 0.10, "least-squares model: {identified}");
    // The paper method's Cf2 error, 0.004 N·m ≈ 0.013 N at the tip (7 % of the normal force
    // if it all showed), must show by at least 1 % of it.
    assert!(
        paper_model > identified + 0.01,
        "paper model {paper_model} vs {identified}"
    );
}

/// Issue 25's goals on the committed (least-squares) model, realistic defaults. The paper
/// chain's mean normal force — its time average over the judged span, a micro-gap counting as
/// zero, which is what the target's impulse balance gives as Kz × depth — is within 5 % of
/// Kz × depth, and within the force of one encoder pulse at the tip through Kz of Kz × depth
/// plus the tip's friction moment (the paper's point-contact theory leaves that out: +3.5 %
/// here; with μ = 0 the press is Kz × depth to 0.2 %). The improved chain's sensorless estimate
/// (its held-contact estimate, the mean over the 20 ms it is judged against) is within 10 % RMS
/// of the 20 ms truth. With the old model file (Cf2 +1.8 %) put back, both fail: +12.9 % and 15.4 %.
#[test]
fn on_the_identified_model_the_surface_goals_hold() {
    use ddarm::analysis::report::{
        contact_share, force_vs_period_truth, force_vs_window_truth, surface_theory_n,
    };
    let runs = run_cases("surface", &Knobs::default(), &[]);
    let get = |name: &str| runs.iter().find(|(n, _, _)| n == name).expect("case");
    let (_, pcfg, pout) = get("paper");
    let (normal, _) = force_vs_period_truth(pcfg, &pout.trace).expect("in contact");
    let (press, tip) = surface_theory_n(pcfg, &pout.trace).expect("a surface");
    let expect = press + tip;
    let (share, touching) = contact_share(&pout.trace).expect("in contact");
    // One pulse of joint 2 at the tip (|J| ≤ the arm's reach, 0.35 m) through Kz.
    let (kz, _, _) = kz_depth(pcfg);
    let pulse = std::f64::consts::TAU / f64::from(pcfg.controller.control.encoder.pulses_per_rev);
    let one_pulse_n = kz * pulse * 0.35;
    let (_, icfg, iout) = get("improved");
    let (inormal, err) = force_vs_window_truth(icfg, &iout.trace, 20_000_000).expect("in contact");
    println!(
        "paper chain: mean normal {normal:.4} N over the span ({touching:.4} N while touching, {:.1} % of it) for Kz × depth {press:.4} N ({:+.2} %), + the tip's friction moment {tip:+.4} N = {expect:.4} N ({:+.2} %, one pulse ±{one_pulse_n:.4} N); improved chain: F̂ vs 20 ms truth {:.1} % of {inormal:.4} N",
        100.0 * share,
        100.0 * (normal / press - 1.0),
        100.0 * (normal / expect - 1.0),
        100.0 * err / inormal
    );
    assert!(
        (normal / press - 1.0).abs() < 0.05,
        "normal {normal} vs Kz × depth {press}"
    );
    assert!(
        (normal - expect).abs() < one_pulse_n,
        "normal {normal} vs {expect}"
    );
    assert!(err / inormal < 0.10, "F̂ error {err} of {inormal}");
}
