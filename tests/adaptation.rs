//! Online Coulomb adaptation (`estimator.adapt_coulomb_tau_s`, beyond the paper) learns link 2's
//! Coulomb friction in free motion: on the trajectory world (7 s of free motion), a model Cf2
//! 5 % above the plant's ends at least halfway back to it with τ = 2 s, and stays at +5 % with
//! the adaptation off.

mod common;
use common::*;
use ddarm::Knobs;

const CF_HIGH_NM: f64 = 0.525; // the plant's 0.4998 N·m + 5 %

fn improved_end_cf(sets: &[&str]) -> (f64, f64) {
    let mut all = vec!["model.link2.coulomb_nm=0.525"];
    all.extend_from_slice(sets);
    let runs = run_cases_where("trajectory", &Knobs::default(), &all, |c| c == "improved");
    let (_, cfg, out) = runs.into_iter().next().expect("the improved case");
    assert_eq!(out.clipped(), 0, "the improved chain clips");
    (out.model_coulomb_end_nm[0], cfg.plant.link2.coulomb_nm)
}

#[test]
fn coulomb_adaptation_pulls_a_wrong_model_toward_the_plant_in_free_motion() {
    let (off, truth) = improved_end_cf(&[]);
    assert_eq!(
        off, CF_HIGH_NM,
        "with the adaptation off the model is not touched"
    );
    let (on, _) = improved_end_cf(&["estimator.adapt_coulomb_tau_s=2.0"]);
    let err_start = CF_HIGH_NM / truth - 1.0;
    let err_end = on / truth - 1.0;
    println!(
        "Cf2: start {:+.2} %, end {:+.2} % of the plant's",
        100.0 * err_start,
        100.0 * err_end
    );
    // Starting from the plant's own value the same run drifts +0.5 % (the residual's bias in
    // free motion: θ̈ lag and inertia error at the reversals), so the bound is half the start
    // error, not the drift.
    assert!(
        err_end.abs() < 0.5 * err_start.abs(),
        "Cf2 ends {:+.2} % of the plant's (start {:+.2} %)",
        100.0 * err_end,
        100.0 * err_start
    );
}
