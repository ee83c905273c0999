//! A Panda striking a padded pendulum (panda-collision) is told from its motor torques and
//! encoders alone by the paper's chain: its model residual crosses its thresholds during the
//! contact and never before it, and the reaction (gravity compensation with damping) lowers the
//! contact force's peak. Neither chain raises an alarm before the contact. (No false alarm over
//! 600 s of the same path without the obstacle: the detection figure's check, tests/figures.rs.)
//!
//! The improved chain's momentum observer does not detect the first strike at the pad's stated
//! stiffness: its thresholds, 1.5 × its free-motion residual, sit above what the strike raises
//! (docs/results.md; issue 39). The test prints its report and asserts no more of it.

use ddarm::analysis::detection::{contact_span, detection_report};
use ddarm::{Experiment, Knobs};

#[test]
fn the_strike_is_detected_during_the_contact_and_the_reaction_lowers_its_force() {
    let exp = Experiment::open("panda-collision", &[], &Knobs::default()).expect("world");
    let mut peak = std::collections::HashMap::new();
    for case in exp.cases {
        let name = case.name.clone().unwrap_or_default();
        let out = case.simulate().expect("runs");
        assert!(out.fault.is_none(), "{name}: {:?}", out.fault);
        assert_eq!(
            out.clipped(),
            0,
            "{name}: clipped {:?}",
            out.clamped_ticks()
        );
        let d = detection_report(&case.cfg, &out).expect("detection recorded");
        println!("{name}: {d:?}, delay {:?}", d.delay_s());
        let contact = case_contact(&out);
        assert!(!d.false_alarm, "{name}: declared before the contact");
        if !name.starts_with("paper") {
            continue;
        }
        let delay = d
            .delay_s()
            .unwrap_or_else(|| panic!("{name}: never detected"));
        assert!(
            delay >= 0.0 && delay < contact,
            "{name}: declared {delay:.4} s after the contact began, which lasted {contact:.4} s"
        );
        peak.insert(name, d.peak_force_n);
    }
    let (free, react) = (peak["paper"], peak["paper-react"]);
    assert!(
        react < free,
        "paper: peak contact force with the reaction {react:.2} N, without {free:.2} N"
    );
}

/// How long the first contact lasts, s.
fn case_contact(out: &ddarm::RunOutput) -> f64 {
    let n = out
        .trace
        .channel(ddarm::channels::CONTACT_NORMAL_N)
        .expect("contact force");
    let t = out.trace.time_s();
    let (first, end) = contact_span(n).expect("a contact");
    t[end.unwrap_or(n.len() - 1)] - t[first]
}
