//! The improved chain (edge Kalman filter, mid-hold prediction, inertia shaping by F̂ at the edge
//! rate, the paper's law in a held contact) realises the impedance the paper's chain loses, on the realistic defaults
//! (identified model, output chain, 8000 p/r encoders, Table 3 friction): Fig. 6 at 3 ms within
//! 10 % of ζ = 0.1 and 2 % of fn = 2.0 Hz at ξ 70 % and 50 %; the damped oscillation (a) at 2 ms,
//! Coulomb off, within 10 % of ζ = 0.1 on each axis; the collision's momentum implies at
//! most 1.6 × the 0.47 kg target (0.757 kg; 0.707 kg measured, 0.707–0.722 kg when the model's
//! Cf2 moves by 1e-5 … 1e-2 of itself), near the force-sensor bound, with a smaller swing than
//! the paper chain's.

mod common;
use common::*;
use ddarm::analysis::report::{collision_report, step_report};
use ddarm::Knobs;

#[test]
fn fig6_improved_realises_the_assigned_fn_and_zeta_at_3ms() {
    let runs = run_cases_where("link2-step", &Knobs::default(), &[], |c| {
        c.ends_with("-improved")
    });
    for case in ["xi70-improved", "xi50-improved"] {
        let (_, cfg, out) = runs.iter().find(|(n, _, _)| n == case).expect("case");
        let fit = step_report(cfg, &out.trace)
            .and_then(|s| s.fit)
            .expect("a fit");
        println!("{case}: fn {:.4} Hz, ζ {:.4}", fit.fn_hz, fit.zeta);
        // The goal: ζ within 10 % of the assigned 0.1, fn within 2 % of 2.0 Hz.
        assert!(
            (fit.zeta / 0.1 - 1.0).abs() < 0.10,
            "{case}: ζ {}",
            fit.zeta
        );
        assert!(
            (fit.fn_hz / 2.0 - 1.0).abs() < 0.02,
            "{case}: fn {}",
            fit.fn_hz
        );
        assert_eq!(
            out.clipped(),
            0,
            "{case} clips (actuators {:?}, controller {:?})",
            out.saturated_steps,
            out.clamped_ticks()
        );
    }
}

#[test]
fn damped_oscillation_a_improved_realises_zeta_on_each_axis() {
    let knobs = Knobs {
        no_coulomb: true,
        ..Default::default()
    };
    let runs = run_cases_where("damped-oscillation", &knobs, &[], |c| c == "improved");
    let (_, _, out) = runs.first().expect("the improved case");
    let fits = ddarm::analysis::report::fit_axes(&out.trace);
    for (axis, fit) in fits.iter().enumerate() {
        let fit = fit.expect("an oscillation to fit");
        println!("axis {axis}: fn {:.4} Hz, ζ {:.4}", fit.fn_hz, fit.zeta);
        // The goal: ζ within 10 % of the assigned 0.1 on each axis.
        assert!(
            (fit.zeta / 0.1 - 1.0).abs() < 0.10,
            "axis {axis}: ζ {}",
            fit.zeta
        );
    }
    assert_eq!(
        out.clipped(),
        0,
        "the improved case clips (actuators {:?}, controller {:?})",
        out.saturated_steps,
        out.clamped_ticks()
    );
}

#[test]
fn collision_improved_comes_within_60_percent_of_the_target_mass() {
    let runs = run_cases_where("collision", &Knobs::default(), &[], |c| {
        c.starts_with("low_impedance")
    });
    let report = |case: &str| {
        let (_, cfg, out) = runs.iter().find(|(n, _, _)| n == case).expect("case");
        collision_report(cfg, out).expect("a collision")
    };
    let (paper, improved, sensor) = (
        report("low_impedance"),
        report("low_impedance-improved"),
        report("low_impedance-force-sensor"),
    );
    println!(
        "implied mass: paper {:.3} kg, improved {:.3} kg, force sensor {:.3} kg (target {:.3}); swing {:.4} / {:.4} / {:.4} rad",
        paper.measured_mass_kg, improved.measured_mass_kg, sensor.measured_mass_kg,
        improved.apparent_mass_kg, paper.peak_swing_rad, improved.peak_swing_rad, sensor.peak_swing_rad
    );
    // 0.707 kg, and unmoved by a 1e-9 change of a model number (tests/continuity.rs, which holds
    // the issue's ≤ 0.71 kg there). A change that flips one D/A code (Cf2 by 1e-5 … 1e-2 of
    // itself) moves it over 0.707–0.722 kg, as it moves the paper chain's 1.595 kg over
    // 1.552–1.595 kg: an encoder edge then lands on the other side of a tick, and a sensorless
    // θ̈ fed back ×(1 − ξ) carries the count's step (the force-sensor bound moves by 0.001 kg).
    // So the claim is within 60 % of the target, 1.6 × 0.473 = 0.757 kg, above that spread.
    assert!(improved.measured_mass_kg <= 1.6 * improved.apparent_mass_kg);
    assert!(improved.peak_swing_rad < paper.peak_swing_rad);
    // The bound, a force sensor's F̂, is no better than 50 % either: the period and the
    // pad's contact time (≈ 35 ms, 17 periods) bound it, not the estimate.
    assert!(sensor.measured_mass_kg <= 1.5 * sensor.apparent_mass_kg);
}

/// The obstacle with the paper's own numbers: the paper's chain loses the surface and throws
/// joint 3 out of its range (the case expects that fault). The improved chain finds the contact
/// holding the arm and presses with the paper's law: no fault, no gap over 50 ms — and it stops
/// at the foot of the bump, where the paper's law stops too when it is fed the true state with
/// the same friction compensation: the target's springs (18.7 / 9.3 N/m at ξ 10 % / 5 %) do not
/// drag the tip over the bump against the joints' dry friction (docs/results.md).
#[test]
fn obstacle_with_the_papers_numbers() {
    use ddarm::analysis::report::contact_report;
    let runs = run_cases_where("obstacle", &Knobs::default(), &[], |c| c != "tuned");
    let (_, _, paper) = runs
        .iter()
        .find(|(n, _, _)| n == "paper-numbers")
        .expect("case");
    assert!(
        paper.fault.is_some(),
        "the paper's chain was expected to fault"
    );
    let (_, cfg, improved) = runs.iter().find(|(n, _, _)| n == "improved").expect("case");
    assert!(improved.fault.is_none(), "{:?}", improved.fault);
    let c = contact_report(cfg, improved).expect("contact");
    // The paper's law, the true state, the improved chain's Coulomb sign (the planned one).
    let reference = run_cases_where(
        "obstacle",
        &Knobs {
            sensing: Some(ddarm::Sensing::Reference),
            ..Knobs::default()
        },
        &["estimator.coulomb_sign='planned'"],
        |n| n == "paper-numbers",
    );
    let (_, rcfg, rout) = reference.first().expect("case");
    let r = contact_report(rcfg, rout).expect("contact");
    println!(
        "improved: longest gap {:.3} s, ends at y {:.3} m; the paper's law on the true state ends at y {:.3} m (gap {:.3} s)",
        c.longest_gap_s, c.final_tip_y_m, r.final_tip_y_m, r.longest_gap_s
    );
    assert!(c.longest_gap_s < 0.05, "gap {}", c.longest_gap_s);
    // Short of the bump's top (y = 0), where the paper's law stops: within one tip radius.
    assert!(c.final_tip_y_m < 0.0, "ends at {}", c.final_tip_y_m);
    assert!(
        (c.final_tip_y_m - r.final_tip_y_m).abs() < 0.02,
        "{} vs {}",
        c.final_tip_y_m,
        r.final_tip_y_m
    );
}
