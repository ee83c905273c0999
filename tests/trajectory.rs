//! Free-space tracking (13)–(21): with Ẍ0 fed forward, the paper chain's tip follows the
//! critically damped response `theory/tip/pos_m` to within 10 % of its initial offset (RMS),
//! its initial error decays with no overshoot past one encoder pulse at the tip, and dropping
//! the JᵀMẌ0 term makes the tracking error measurably larger.

mod common;

use common::run_cases_where;
use ddarm::analysis::tracking::tracking_report;
use ddarm::Knobs;

#[test]
fn the_tip_follows_13_to_21_and_the_feed_forward_matters() {
    let runs = run_cases_where("trajectory", &Knobs::default(), &[], |c| {
        c.starts_with("paper")
    });
    let report = |name: &str| {
        let (_, cfg, out) = runs
            .iter()
            .find(|(n, _, _)| n == name)
            .unwrap_or_else(|| panic!("case {name}"));
        assert!(out.fault.is_none(), "{name}: {:?}", out.fault);
        assert_eq!(
            out.clipped(),
            0,
            "{name} clipped a torque (actuators {:?}, controller {:?})",
            out.saturated_steps,
            out.clamped_ticks()
        );
        tracking_report(cfg, &out.trace).expect("a free-space run with its theory")
    };
    let ff = report("paper");
    let no_ff = report("paper-no-feed-forward");
    println!("with Ẍ0 fed forward: {ff:?}\nwithout: {no_ff:?}");
    // The world's own numbers: a 2.8 cm offset.
    assert!(
        (ff.offset0_m - 0.02 * 2f64.sqrt()).abs() < 1e-3,
        "{}",
        ff.offset0_m
    );
    // (13)–(21) within 10 % of the offset, RMS over the run.
    assert!(
        ff.rms_from_theory_m < 0.1 * ff.offset0_m,
        "tip − theory RMS {:.4} m against 10 % of {:.4} m",
        ff.rms_from_theory_m,
        ff.offset0_m
    );
    // Critical damping: no overshoot of the decay past what one pulse per joint moves the tip.
    assert!(
        ff.overshoot_m <= ff.quantization_m,
        "overshoot {:.5} m past one pulse at the tip {:.5} m",
        ff.overshoot_m,
        ff.quantization_m
    );
    // Without JᵀMẌ0 the error is driven by −Ẍ0: 1.75 m/s² over ω² = 158 s⁻² is ~11 mm at the
    // cruise. The feed-forward must at least halve the error while X0 moves.
    assert!(
        ff.moving_rms_m < 0.5 * no_ff.moving_rms_m,
        "|X − X0| while moving: {:.4} m with the feed-forward, {:.4} m without",
        ff.moving_rms_m,
        no_ff.moving_rms_m
    );
    // And the theory explains the run without it too: (13)–(21) driven by −Ẍ0.
    assert!(
        no_ff.rms_from_theory_m < 0.1 * no_ff.offset0_m,
        "without the feed-forward, tip − theory RMS {:.4} m",
        no_ff.rms_from_theory_m
    );
}
