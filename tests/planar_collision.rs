//! Collision detection runs on the paper's 2-DOF arm as on any chain (the one controller's
//! detector): on the collision world's pendulum strike, thresholds placed per joint between the
//! residual's free-motion peak and its peak in the contact (both measured on a first run, the
//! detector latched but not reacting) declare the collision inside the contact and never
//! before it, and a threshold under the free-motion peak is declared before it — a false alarm.

mod common;

use common::run_cases_where;
use ddarm::analysis::detection::{contact_span, detection_report};
use ddarm::channels::{self as chn, Layout};
use ddarm::{Knobs, RunConfig, RunOutput};

/// The case's run with `thresholds` (N·m, per joint): its config and output.
fn run(case: &str, thresholds: &[f64]) -> (RunConfig, RunOutput) {
    let list = thresholds
        .iter()
        .map(|t| format!("{t}"))
        .collect::<Vec<_>>()
        .join(", ");
    let set = format!("controller.collision.thresholds_nm=[{list}]");
    let mut runs = run_cases_where("collision", &Knobs::default(), &[&set], |n| n == case);
    let (_, cfg, out) = runs.pop().expect("the case runs");
    (cfg, out)
}

#[test]
fn the_2dof_arm_detects_the_pendulum_strike() {
    let case = "low_impedance-improved";
    // A first run: thresholds no residual reaches, so nothing is declared (and nothing
    // reacts: the reaction is `none`); the residual per joint before and in the contact.
    let (cfg, out) = run(case, &[1e6, 1e6]);
    let layout = Layout::of(&cfg);
    let normal = out
        .trace
        .channel(chn::CONTACT_NORMAL_N)
        .expect("contact channel");
    let (first, end) = contact_span(normal).expect("the tip strikes the pendulum");
    let end = end.unwrap_or(normal.len());
    let peaks: Vec<(f64, f64)> = (0..2)
        .map(|i| {
            let r = out
                .trace
                .channel(layout.joint(chn::RESIDUAL_NM, i))
                .expect("residual");
            let peak = |s: &[f64]| s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            (peak(&r[..first]), peak(&r[first..end]))
        })
        .collect();
    println!("residual peaks, free motion / contact, per joint: {peaks:?} N·m");
    // The joint where the contact stands out most; its threshold the geometric mean of the
    // two peaks, the other joint's out of reach.
    let (j, &(free, hit)) = peaks
        .iter()
        .enumerate()
        .max_by(|a, b| (a.1 .1 / a.1 .0).total_cmp(&(b.1 .1 / b.1 .0)))
        .expect("two joints");
    assert!(
        hit > free,
        "the contact does not show in the residual: {peaks:?}"
    );
    let mut th = [1e6, 1e6];
    th[j] = (free * hit).sqrt();
    let (cfg2, out2) = run(case, &th);
    let d = detection_report(&cfg2, &out2).expect("detection channels");
    println!("joint {j} at {:.3} N·m: {d:?}", th[j]);
    assert!(!d.false_alarm, "declared before the contact: {d:?}");
    let delay = d.delay_s().expect("declared");
    let t = out.trace.time_s();
    let contact_s = t[end.min(t.len() - 1)] - t[first];
    assert!(
        delay >= 0.0 && delay <= contact_s,
        "declared {delay} s after the contact's start, which lasts {contact_s} s"
    );
    // Under the free-motion peak: declared before the contact.
    th[j] = 0.5 * free;
    let (cfg3, out3) = run(case, &th);
    let d = detection_report(&cfg3, &out3).expect("detection channels");
    assert!(
        d.false_alarm,
        "a threshold under the free-motion residual: {d:?}"
    );
}
