//! Obstacle (Figs. 10–11): with X0 on the same straight path as on the flat surface, the tip
//! climbs over the semicircular bump — it rises by the bump's radius and ends past the bump —
//! pushed by nothing but the target spring, and stays in contact (no gap over 50 ms). The
//! surface recovered by the paper's (31), X0 + K⁻¹F̂, is off the true tip path by no more than
//! the M and B terms (31) leaves out, evaluated on the true motion, plus 3 mm; the kinematics
//! baseline (the encoders' forward kinematics, restated) is within 3 mm.

mod common;
use common::*;
use controllers::shape::ShapeMethod;
use ddarm::analysis::report::contact_report;
use ddarm::analysis::theory::impedance_terms_rms_m;
use ddarm::channels as chn;
use ddarm::Knobs;

#[test]
fn climbs_over_the_bump_without_replanning() {
    let (cfg, out) = run("obstacle", &Knobs::default(), &[]);
    let c = contact_report(&cfg, &out).expect("a surface world");
    let ob = cfg.env.obstacle.expect("bump");
    let tip_r = cfg.env.contact.expect("contact").tip_radius_m;
    println!(
        "tip rose {:.2} mm (bump radius {:.1} mm), ended at y = {:.4} m; peak normal force on the bump {:.2} N; longest contact gap {:.3} s from {:.3} s; recovered path RMS {:.2} mm from the tip path, {:.2} mm (vertical) from the traced surface",
        1e3 * c.max_tip_rise_m,
        1e3 * ob.radius_m,
        c.final_tip_y_m,
        c.peak_bump_force_n,
        c.longest_gap_s,
        c.gap_start_s,
        1e3 * c.recovered_vs_tip_rms_m,
        1e3 * c.recovered_vs_surface_rms_m
    );
    // The tip centre passes over the top: it rises by R (within 1 mm of contact compliance and
    // penetration), and ends beyond the far foot of the bump (y_c + R + r).
    assert!(
        (c.max_tip_rise_m - ob.radius_m).abs() < 1e-3,
        "rise {}",
        c.max_tip_rise_m
    );
    assert!(c.final_tip_y_m > ob.y_m + ob.radius_m + tip_r);
    // Fig. 10: the y force builds while the tip is pressed against the near side of the bump
    // (its normal points back, −y, against the motion) and reverses on the far side (+y): in
    // the true force and in the sensorless estimate. On the flat, sliding friction alone gives
    // F_y = −μN, so the near side must push back harder than that.
    let (fy, ey) = (ch(&out, chn::FORCE_TRUE_N.y), ch(&out, chn::FORCE_EST_N.y));
    let (cp, normal) = (
        ch(&out, chn::CONTACT_POINT_M.y),
        ch(&out, chn::CONTACT_NORMAL_N),
    );
    let mu = cfg.env.surface.expect("surface").friction;
    let mean = |x: &[f64], side: f64| {
        let picked: Vec<f64> = (0..x.len())
            .filter(|&k| normal[k] > 0.0 && side * (cp[k] - ob.y_m) > 0.0)
            .filter(|&k| (cp[k] - ob.y_m).abs() < ob.radius_m)
            .map(|k| x[k])
            .collect();
        picked.iter().sum::<f64>() / picked.len().max(1) as f64
    };
    let flat_normal = {
        let v: Vec<f64> = (0..normal.len())
            .filter(|&k| normal[k] > 0.0 && (cp[k] - ob.y_m).abs() > ob.radius_m + tip_r)
            .map(|k| normal[k])
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let (near, far) = (mean(fy, -1.0), mean(fy, 1.0));
    let (near_est, far_est) = (mean(ey, -1.0), mean(ey, 1.0));
    println!(
        "F_y on the near side {near:+.3} N (estimate {near_est:+.3}), on the far side {far:+.3} N (estimate {far_est:+.3}); sliding friction on the flat −μN = {:+.3} N",
        -mu * flat_normal
    );
    assert!(
        near < -mu * flat_normal && near_est < -mu * flat_normal,
        "near side {near} / {near_est}"
    );
    assert!(far > 0.0 && far_est > 0.0, "far side {far} / {far_est}");
    assert!(
        c.longest_gap_s <= 0.050,
        "gap {} s from {} s",
        c.longest_gap_s,
        c.gap_start_s
    );
    assert_eq!(cfg.controller.shape, ShapeMethod::Paper);
    let missed = impedance_terms_rms_m(&cfg, &out.trace).expect("the Cartesian law in contact");
    println!(
        "(31): RMS {:.2} mm from the tip path; the M and B terms it leaves out, on the true motion: {:.2} mm RMS",
        1e3 * c.recovered_vs_tip_rms_m,
        1e3 * missed
    );
    assert!(
        c.recovered_vs_tip_rms_m < missed + 0.003,
        "RMS {} vs {} left out",
        c.recovered_vs_tip_rms_m,
        missed
    );
    let (kcfg, kout) = run(
        "obstacle",
        &Knobs::default(),
        &["estimator.shape='kinematics'"],
    );
    let k = contact_report(&kcfg, &kout).expect("a surface world");
    println!(
        "kinematics baseline: RMS {:.2} mm from the tip path",
        1e3 * k.recovered_vs_tip_rms_m
    );
    assert!(
        k.recovered_vs_tip_rms_m < 0.003,
        "RMS {}",
        k.recovered_vs_tip_rms_m
    );
}
