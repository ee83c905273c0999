//! A Panda striking a padded pendulum (panda-collision) is told from its motor torques and
//! encoders alone by both chains: each residual crosses its thresholds during the contact and
//! never before it, and the reaction (gravity compensation with damping) lowers the contact
//! force's peak. (No false alarm over 600 s of the same path without the obstacle: the
//! detection figure's check, tests/figures.rs.)
//!
//! On the URDF's description with an assumed error the improved chain's momentum observer missed
//! the strike: its thresholds, 1.5 × its free-motion residual, sat on that model's error floor
//! (24.5 N·m on joint 1). On the identified model (models/identified-panda.toml) they are 2.9
//! N·m and it detects it (docs/results.md).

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
        let delay = d
            .delay_s()
            .unwrap_or_else(|| panic!("{name}: never detected"));
        assert!(
            delay >= 0.0 && delay < contact,
            "{name}: declared {delay:.4} s after the contact began, which lasted {contact:.4} s"
        );
        peak.insert(name, d.peak_force_n);
    }
    for chain in ["paper", "improved"] {
        let (free, react) = (peak[chain], peak[&format!("{chain}-react")]);
        assert!(
            react < free,
            "{chain}: peak contact force with the reaction {react:.2} N, without {free:.2} N"
        );
    }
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
