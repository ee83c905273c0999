//! The 3-DOF arm in free space (dd3-trajectory): with axis 1 active and X0 on a horizontal
//! circle, the paper's chain follows (13)–(21) on x, y and z to within 10 % of the initial
//! offset (RMS), with no overshoot of the decay past one pulse at the tip and no clipped torque;
//! the improved chain follows closer still.

mod common;

use common::run_cases_where;
use ddarm::analysis::report::torques;
use ddarm::analysis::tracking::tracking_report;
use ddarm::Knobs;

#[test]
fn both_chains_follow_13_to_21_on_every_axis() {
    let runs = run_cases_where("dd3-trajectory", &Knobs::default(), &[], |_| true);
    let report = |name: &str| {
        let (_, cfg, out) = runs
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("case {name}"));
        assert!(out.fault.is_none(), "{name}: {:?}", out.fault);
        assert_eq!(out.joints, 3, "{name}: three joints driven");
        assert_eq!(
            out.clipped(),
            0,
            "{name} clipped a torque (actuators {:?}, controller {:?})",
            out.saturated_steps,
            out.clamped_ticks()
        );
        for (i, q) in torques(cfg, out).iter().enumerate() {
            println!(
                "{name} motor {}: peak {:.2} N·m, tick RMS {:.3} N·m",
                i + 1,
                q.peak_nm,
                q.tick_rms_nm
            );
        }
        // Axis 1 moves: the circle's x is its work.
        assert!(
            out.encoder_edges[0] > 500,
            "{name}: {:?}",
            out.encoder_edges
        );
        tracking_report(cfg, &out.trace).expect("a free-space run with its theory")
    };
    let paper = report("paper");
    let improved = report("improved");
    println!("paper: {paper:?}\nimproved: {improved:?}");
    // The world's offset: 2 cm on each of the three axes.
    assert!(
        (paper.offset0_m - 0.02 * 3f64.sqrt()).abs() < 1e-3,
        "{}",
        paper.offset0_m
    );
    for (name, r) in [("paper", &paper), ("improved", &improved)] {
        assert!(
            r.rms_from_theory_m < 0.1 * r.offset0_m,
            "{name}: tip − theory RMS {:.4} m against 10 % of {:.4} m",
            r.rms_from_theory_m,
            r.offset0_m
        );
        assert!(
            r.overshoot_m <= r.quantization_m,
            "{name}: overshoot {:.5} m past one pulse at the tip {:.5} m",
            r.overshoot_m,
            r.quantization_m
        );
    }
    assert!(
        improved.rms_from_theory_m < paper.rms_from_theory_m,
        "improved {:.5} m vs paper {:.5} m",
        improved.rms_from_theory_m,
        paper.rms_from_theory_m
    );
}
