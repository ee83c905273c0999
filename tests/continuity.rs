//! A change of 1e-9 in a model number does not move the improved chain's collision figure: 13
//! runs with the model's Cf2 changed by 1e-9 … 1.2e-8 of itself imply arm masses within 0.002 kg
//! of one another (issue 39), because the chain commands its D/A's codes and logs them
//! (`controller.drive.quantize_commands`). Logging the computed torque instead lets a change
//! below one D/A level (7.4 mN·m) feed back through the model, which predicts a motion the arm
//! never makes, and the same 13 runs then scatter over 0.029 kg (0.699–0.729 kg).

mod common;
use common::*;
use ddarm::analysis::report::collision_report;
use ddarm::Knobs;

/// The implied mass of the improved case with model Cf2 × (1 + `rel`), and `sets`.
fn implied_mass_kg(cf2_nm: f64, rel: f64, sets: &[&str]) -> f64 {
    let cf = format!("model.link2.coulomb_nm={:?}", cf2_nm * (1.0 + rel));
    let mut all = vec![cf.as_str()];
    all.extend_from_slice(sets);
    let runs = run_cases_where("collision", &Knobs::default(), &all, |c| {
        c == "low_impedance-improved"
    });
    let (_, cfg, out) = runs.first().expect("the improved case");
    collision_report(cfg, out)
        .expect("a collision")
        .measured_mass_kg
}

fn spread_kg(sets: &[&str]) -> (f64, f64) {
    let cf2 = config("collision", &Knobs::default(), &[])
        .controller
        .model
        .link2
        .coulomb_nm;
    let rels: Vec<f64> = (1..=12).map(|k| k as f64 * 1e-9).chain([1.2e-8]).collect();
    let m: Vec<f64> = rels
        .iter()
        .map(|&r| implied_mass_kg(cf2, r, sets))
        .collect();
    let lo = m.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    println!("implied masses {m:.4?} kg: {lo:.4}–{hi:.4}");
    (lo, hi)
}

#[test]
fn the_improved_collision_figure_does_not_scatter_under_a_1e9_model_change() {
    let (lo, hi) = spread_kg(&[]);
    // The bound: a spread of at most 0.002 kg (it was 0.038 kg).
    assert!(hi - lo <= 0.002, "spread {:.4} kg", hi - lo);
    // And the figure itself is kept: at most 0.71 kg (1.5 × the 0.473 kg target).
    assert!(hi <= 0.71, "implied mass up to {hi:.4} kg");
}
