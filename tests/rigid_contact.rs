//! Inertia shaping holds a rigid surface only while the target mass along the normal exceeds
//! half the arm's own tip inertia there (M_z > Λ_z/2, src/analysis/contact.rs): fed
//! the true contact force, on `surface`, ξ 20 % (below ξ_crit everywhere on the stroke) runs
//! away to many times the target's press, ξ 70 % (above it everywhere) presses with Kz × depth.
//! The improved chain knows this limit: on the surface's own ξ 10 % / 5 % it finds the arm held
//! and falls back to the paper's law, pressing with Kz × depth like the paper's chain; with the
//! fallback switched off, its inertia shaping runs away as the limit says.

mod common;
use common::*;
use ddarm::Knobs;

fn press_ratio(xi_pct: f64) -> (f64, (f64, f64)) {
    let m_ref = ddarm::params::PAPER_REFERENCE_MASS_KG;
    let target = format!("controller.target={{mode='ratio',reference_mass_kg={m_ref},xi_pct=[{xi_pct:.1},{xi_pct:.1}],fn_hz=[1.0,1.0],zeta=[0.5,0.5]}}");
    let runs = run_cases_where(
        "surface",
        &Knobs::default(),
        &[
            target.as_str(),
            "controller.sensing='force-sensor'",
            // The law's own limit: inertia shaping alone (the fallback's window with it).
            "controller.fallback.enabled=false",
            "estimator.force_window_s=0",
        ],
        |c| c == "improved",
    );
    let (_, cfg, out) = runs.first().expect("the improved case");
    assert!(out.fault.is_none(), "ξ {xi_pct} %: {:?}", out.fault);
    let ratio = ddarm::analysis::contact::press_ratio(cfg, out).expect("in contact");
    let crit = ddarm::analysis::contact::xi_crit_range(cfg, m_ref).expect("a stroke");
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

/// The press of the surface world's improved case (sensorless), with `sets`, over Kz × depth,
/// and its clamped ticks.
fn improved_press(sets: &[&str]) -> (f64, u64) {
    let runs = run_cases_where("surface", &Knobs::default(), sets, |c| c == "improved");
    let (_, cfg, out) = runs.first().expect("the improved case");
    let ratio = ddarm::analysis::contact::press_ratio(cfg, out).expect("in contact");
    let c = out.clamped_ticks();
    (ratio, c[0] + c[1])
}

#[test]
fn the_improved_chain_falls_back_where_inertia_shaping_cannot_hold_the_surface() {
    let paper = run_cases_where("surface", &Knobs::default(), &[], |c| c == "paper");
    let (_, pcfg, pout) = paper.first().expect("the paper case");
    let paper_ratio = ddarm::analysis::contact::press_ratio(pcfg, pout).expect("in contact");
    let (with, clamped) = improved_press(&[]);
    let (without, _) = improved_press(&[
        "controller.fallback.enabled=false",
        "estimator.force_window_s=0",
    ]);
    println!(
        "press over Kz·depth: paper chain {paper_ratio:.3}, improved {with:.3} ({clamped} clamped ticks), improved without the fallback {without:.1}"
    );
    // As the paper's chain presses, to the 10 % the identified friction moves it by (tests/surface.rs).
    assert!(
        (with / paper_ratio - 1.0).abs() < 0.1,
        "{with} vs {paper_ratio}"
    );
    assert_eq!(clamped, 0);
    assert!(without > 10.0, "without the fallback: {without}");
}
