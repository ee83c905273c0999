//! The 1-DOF step (section 4.1, Fig. 6): with the true state at a fine period the law (28)
//! realises the assigned fn and ζ; with the paper's encoder chain at 3 ms the frequency holds
//! within 5 % but the damping is lost through the lagging θ̈ — less with the model-based
//! observer — and a model identified from the plant performs like the true one.

mod common;
use common::*;
use ddarm::analysis::report::{step_report, StepReport};
use ddarm::Knobs;
use ddarm::Sensing;

fn step(knobs: &Knobs, sets: &[&str]) -> Vec<(String, StepReport)> {
    run_cases("link2-step", knobs, sets)
        .into_iter()
        .filter_map(|(name, cfg, out)| step_report(&cfg, &out.trace).map(|r| (name, r)))
        .collect()
}

fn fit(r: &[(String, StepReport)], case: &str) -> (f64, f64, f64) {
    let (_, s) = r.iter().find(|(n, _)| n == case).expect("case");
    let f = s.fit.expect("an oscillation to fit");
    (f.fn_hz, f.zeta, s.rms_from_theory_rad)
}

#[test]
fn reference_run_realises_the_target() {
    let knobs = Knobs {
        sensing: Some(Sensing::Reference),
        control_period_s: Some(0.00025),
        no_coulomb: true,
        ..Knobs::default()
    };
    let r = step(&knobs, &IDEAL_OUTPUT);
    let (f, z, rms) = fit(&r, "xi50");
    println!("reference ξ = 50 %: fn {f:.4} Hz, ζ {z:.4}, RMS from ideal {rms:.5} rad");
    assert!((f / 2.0 - 1.0).abs() < 0.02, "fn {f}");
    assert!((z / 0.1 - 1.0).abs() < 0.05, "ζ {z}");
}

#[test]
fn paper_chain_keeps_the_frequency_and_loses_damping() {
    let r = step(&Knobs::default(), &[]);
    let obs = step(&Knobs::default(), &["estimator.acceleration='observer'"]);
    for case in ["xi70", "xi50"] {
        let (f, z, rms) = fit(&r, case);
        let (fo, zo, rmso) = fit(&obs, case);
        println!("paper {case}: fn {f:.4} Hz, ζ {z:.4}, RMS {rms:.4} rad; observer: fn {fo:.4} Hz, ζ {zo:.4}, RMS {rmso:.4} rad");
        assert!((f / 2.0 - 1.0).abs() < 0.05, "{case} fn {f}");
        // The lag costs damping: ζ_eff ≈ ζ − (1 − ξ)/(2ξ)·ωτ.
        assert!(z < 0.1, "{case} ζ {z}");
        // The observer's estimate lags less, so it keeps more of the damping.
        assert!(zo > z, "{case}: observer ζ {zo} vs stencil {z}");
    }
    // The smaller ξ, the larger (I − M) and the larger the loss.
    assert!(fit(&r, "xi50").1 < fit(&r, "xi70").1);
}

#[test]
fn identified_model_performs_like_the_true_one() {
    // The paper's method identified afresh; the least-squares model is the committed file the
    // world names (tests/identification.rs holds it to what `identify` writes).
    let path = ddarm::World::resolve("free-swing-friction").expect("world");
    let runs = ddarm::identification::identify(&path, &[], &Knobs::default()).expect("identify");
    let dir = std::env::temp_dir().join(format!("ddarm-l2-{}", std::process::id()));
    let file = dir.join("model.toml");
    ddarm::identification::write_model(&file, "free-swing-friction", &runs).expect("write");
    let set = format!("model.file='{}'", file.display());
    let perfect = Knobs {
        perfect_model: true,
        ..Knobs::default()
    };
    let truth = step(&perfect, &[]);
    let least_squares = step(&Knobs::default(), &[]);
    let paper = step(&Knobs::default(), &[set.as_str()]);
    for case in ["xi70", "xi50"] {
        let (f, z, _) = fit(&truth, case);
        for (name, r) in [("least-squares", &least_squares), ("paper", &paper)] {
            let (fi, zi, _) = fit(r, case);
            println!("{case}: true model fn {f:.4} ζ {z:.4}; {name} model fn {fi:.4} ζ {zi:.4}");
            assert!((fi / f - 1.0).abs() < 0.03, "{case} {name} fn {fi} vs {f}");
            assert!((zi / z - 1.0).abs() < 0.10, "{case} {name} ζ {zi} vs {z}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The paper chain's fn and ζ, as measured (see docs/results.md), pinned: a change that alters
/// the chain's damping or frequency fails here even where it keeps the direction of the loss.
/// The tolerance is how far the fit moves when the run is disturbed below anything a platform
/// could change — the start angle moved by 1e-9 rad, which shifts every encoder edge and so
/// every stick and slip of the friction — three times over, and no less than the last digit
/// pinned.
#[test]
fn paper_chain_is_pinned_to_its_measured_response() {
    const PINNED: [(&str, f64, f64); 2] = [
        ("xi70", PIN_XI70.0, PIN_XI70.1),
        ("xi50", PIN_XI50.0, PIN_XI50.1),
    ];
    let r = step(&Knobs::default(), &[]);
    let nudged = step(&Knobs::default(), &["initial.q_rad=[1e-9]"]);
    for (case, fn_pin, zeta_pin) in PINNED {
        let (f, z, _) = fit(&r, case);
        let (fd, zd, _) = fit(&nudged, case);
        let tol_f = (3.0 * (f - fd).abs()).max(5e-4);
        let tol_z = (3.0 * (z - zd).abs()).max(5e-4);
        println!(
            "paper {case}: fn {f:.5} Hz (pinned {fn_pin}, ±{tol_f:.5}), ζ {z:.5} (pinned {zeta_pin}, ±{tol_z:.5}); nudged fn {fd:.5}, ζ {zd:.5}"
        );
        assert!(
            (f - fn_pin).abs() <= tol_f,
            "{case}: fn {f} vs pinned {fn_pin} ± {tol_f}"
        );
        assert!(
            (z - zeta_pin).abs() <= tol_z,
            "{case}: ζ {z} vs pinned {zeta_pin} ± {tol_z}"
        );
    }
}

/// (fn Hz, ζ) of the paper chain at 3 ms on the identified model and the output chain, measured.
const PIN_XI70: (f64, f64) = (1.9280, 0.0705);
const PIN_XI50: (f64, f64) = (1.9413, 0.0212);
