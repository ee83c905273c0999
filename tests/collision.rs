//! Collision with a padded pendulum (Figs. 12–13): with the acceleration term the pendulum
//! swings less than with the arm's own inertia, and the momentum it receives is what the impact
//! of the arm's apparent mass predicts — exactly so with the true state, heavier with the
//! paper's encoder chain, whose lag the 40 ms impact is too short to hide.

mod common;
use common::*;
use ddarm::analysis::report::{collision_report, CollisionReport};
use ddarm::Knobs;
use ddarm::Sensing;

fn reports(knobs: &Knobs, sets: &[&str]) -> (CollisionReport, CollisionReport) {
    let runs = run_cases("collision", knobs, sets);
    assert_eq!(runs.len(), 2);
    let get = |name: &str| {
        let (_, cfg, out) = runs.iter().find(|(n, _, _)| n == name).expect("case");
        collision_report(cfg, out).expect("the tip hits the pendulum")
    };
    (get("low_impedance"), get("high_impedance"))
}

#[test]
fn low_impedance_swings_the_pendulum_less() {
    let (low, high) = reports(&Knobs::default(), &[]);
    for (name, c) in [("low", &low), ("high", &high)] {
        println!(
            "{name}: approach {:.3} m/s, contact {:.0} ms, peak swing {:.4} rad, momentum {:.4} N·s, predicted {:.4} (m_a {:.3} kg), ratio {:.2}, implied mass {:.3} kg",
            c.approach_m_s,
            1e3 * (c.separation_s - c.contact_s),
            c.peak_swing_rad,
            c.momentum_n_s,
            c.predicted_n_s,
            c.apparent_mass_kg,
            c.momentum_n_s / c.predicted_n_s,
            c.measured_mass_kg
        );
    }
    assert!(
        low.peak_swing_rad < high.peak_swing_rad,
        "peak swing {} (low) vs {} (high)",
        low.peak_swing_rad,
        high.peak_swing_rad
    );
    // Also per unit approach speed: the arm, not only its speed, hands over less momentum.
    assert!(low.momentum_n_s / low.approach_m_s < high.momentum_n_s / high.approach_m_s);
    // Without the acceleration term the arm's own Cartesian inertia predicts the momentum. The
    // impulse-model neglects what acts on the arm during the ~45 ms contact (the target spring
    // and damper, friction-compensation error): 15 %.
    let r = high.momentum_n_s / high.predicted_n_s;
    assert!((r - 1.0).abs() < 0.15, "high-impedance momentum ratio {r}");
    // The paper chain realises more than the target's 0.47 kg during the impact (its θ̈ lags by
    // several ms of a 40 ms contact), but less than the arm's own inertia.
    assert!(low.measured_mass_kg > low.apparent_mass_kg);
    assert!(low.measured_mass_kg < high.measured_mass_kg);
}

#[test]
fn with_the_true_state_the_target_mass_is_what_the_pendulum_feels() {
    let knobs = Knobs {
        sensing: Some(Sensing::Reference),
        control_period_s: Some(0.00025),
        ..Knobs::default()
    };
    let (low, _) = reports(&knobs, &IDEAL_OUTPUT);
    let r = low.momentum_n_s / low.predicted_n_s;
    println!(
        "reference low impedance: momentum {:.4} N·s, predicted {:.4}, ratio {r:.3}, implied mass {:.3} kg (target {:.3})",
        low.momentum_n_s, low.predicted_n_s, low.measured_mass_kg, low.apparent_mass_kg
    );
    assert!((r - 1.0).abs() < 0.15, "ratio {r}");
}
