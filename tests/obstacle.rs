//! Obstacle (Figs. 10–11): with X0 on the same straight path as on the flat surface, the tip
//! climbs over the semicircular bump — it rises by the bump's radius and ends past the bump —
//! pushed by nothing but the target spring, stays in contact (no gap over 50 ms), and the path
//! recovered from the sensorless force estimate ((29)–(31), full impedance) is within 3 mm RMS
//! of the true tip path.

mod common;
use common::*;
use ddarm::analysis::report::contact_report;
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
    // The bump pushed back while the tip climbed it.
    assert!(c.peak_bump_force_n > 0.0);
    assert!(
        c.longest_gap_s <= 0.050,
        "gap {} s from {} s",
        c.longest_gap_s,
        c.gap_start_s
    );
    assert_eq!(
        cfg.controller.shape,
        controllers::shape::ShapeMethod::FullImpedance
    );
    assert!(
        c.recovered_vs_tip_rms_m < 0.003,
        "RMS {}",
        c.recovered_vs_tip_rms_m
    );
}
