//! Inertia shaping holds a rigid surface only while the target mass along the normal exceeds
//! half the arm's own tip inertia there (M_z > Λ_z/2, src/commands/figures_contact.rs): fed
//! the true contact force, on `surface`, ξ 20 % (below ξ_crit everywhere on the stroke) runs
//! away to many times the target's press, ξ 70 % (above it everywhere) presses with Kz × depth.

mod common;
use common::*;
use ddarm::Knobs;

fn press_ratio(xi_pct: f64) -> (f64, (f64, f64)) {
    let target = format!("controller.target={{mode='ratio',reference_mass_kg=4.727,xi_pct=[{xi_pct:.1},{xi_pct:.1}],fn_hz=[1.0,1.0],zeta=[0.5,0.5]}}");
    let runs = run_cases_where(
        "surface",
        &Knobs::default(),
        &[target.as_str(), "controller.sensing='force-sensor'"],
        |c| c == "improved",
    );
    let (_, cfg, out) = runs.first().expect("the improved case");
    assert!(out.fault.is_none(), "ξ {xi_pct} %: {:?}", out.fault);
    let ratio = ddarm::commands::figures::press_ratio(cfg, out).expect("in contact");
    let crit = ddarm::commands::figures::xi_crit_range(cfg, 4.727).expect("a stroke");
    (ratio, crit)
}

#[test]
fn inertia_shaping_holds_a_rigid_surface_only_above_half_the_arms_inertia() {
    let (below, crit) = press_ratio(20.0);
    let (above, _) = press_ratio(70.0);
    println!(
        "ξ_crit along the stroke {:.0}–{:.0} %; force sensor: ξ 20 % presses {below:.1} × Kz·depth, ξ 70 % {above:.2} ×",
        100.0 * crit.0,
        100.0 * crit.1
    );
    assert!(crit.1 < 0.70 && crit.0 > 0.20, "{crit:?}");
    // Runaway: an order of magnitude over the target's press.
    assert!(below > 10.0, "ξ 20 %: {below}");
    // Held: Kz × depth plus the identified friction's push (≈ 10 %, tests/surface.rs), doubled.
    assert!((above - 1.0).abs() < 0.25, "ξ 70 %: {above}");
}
