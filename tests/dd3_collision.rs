//! The 3-DOF arm's collision (dd3-collision), axis 1 carrying the impact: the paper's chain,
//! asked for 10 % of 4.727 kg along x where the arm's own inertia is about 9 kg, is unstable
//! there (it swings before the contact and drives motor 1 to its clamp after it), so the
//! pendulum receives more than from the arm's own inertia; the improved chain realises a mass
//! between the target and the arm's own, unclamped, and the force-sensor bound comes closer to
//! the target than the sensorless chain.

mod common;

use common::run_cases_where;
use ddarm::analysis::report::{collision_report, torques};
use ddarm::Knobs;

#[test]
fn axis_1_carries_the_impact_and_the_chains_realise_what_they_can() {
    let runs = run_cases_where("dd3-collision", &Knobs::default(), &[], |_| true);
    let get = |name: &str| {
        let (_, cfg, out) = runs
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("case {name}"));
        let c = collision_report(cfg, out).expect("the tip hits the pendulum");
        let motor1 = torques(cfg, out)[0];
        println!(
            "{name}: approach {:.3} m/s, momentum {:.4} N·s (predicted {:.4} from {:.3} kg), implied mass {:.3} kg; motor 1 peak {:.2} N·m, tick RMS {:.3}, clamped {}",
            c.approach_m_s,
            c.momentum_n_s,
            c.predicted_n_s,
            c.apparent_mass_kg,
            c.measured_mass_kg,
            motor1.peak_nm,
            motor1.tick_rms_nm,
            motor1.clamped_ticks
        );
        (c, motor1, out.clamped_ticks())
    };
    let (paper, paper_m1, _) = get("low_impedance");
    let (improved, improved_m1, improved_clamped) = get("low_impedance-improved");
    let (sensor, _, _) = get("low_impedance-force-sensor");
    let (high, _, _) = get("high_impedance");
    let target = improved.apparent_mass_kg;
    // The stroke is along x at the plan's 0.2 m/s: axis 1 carries it.
    assert!(
        (improved.approach_m_s - 0.2).abs() < 0.02,
        "{}",
        improved.approach_m_s
    );
    // The paper's chain along axis 1: motor 1 at its clamp, and the pendulum gets more than
    // from the arm's own inertia.
    assert!(
        paper_m1.clamped_ticks > 0,
        "paper chain motor 1 {paper_m1:?}"
    );
    assert!(
        paper.peak_swing_rad > high.peak_swing_rad,
        "paper {} vs own inertia {}",
        paper.peak_swing_rad,
        high.peak_swing_rad
    );
    // The improved chain: no clamp, a mass between the target's and the arm's own, lighter
    // than the paper chain's.
    assert_eq!(improved_clamped.iter().sum::<u64>(), 0, "{improved_m1:?}");
    assert!(
        improved.measured_mass_kg > target && improved.measured_mass_kg < high.measured_mass_kg,
        "improved {} kg (target {target}, own {})",
        improved.measured_mass_kg,
        high.measured_mass_kg
    );
    assert!(improved.measured_mass_kg < paper.measured_mass_kg);
    // The bound: a force sensor's F̂ in the same chain comes closer to the target.
    assert!(
        sensor.measured_mass_kg < improved.measured_mass_kg,
        "sensor {} vs sensorless {}",
        sensor.measured_mass_kg,
        improved.measured_mass_kg
    );
}
