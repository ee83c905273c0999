//! The cases of one run side by side: what each is judged by, next to the torque it commanded.
//!
//! A world with cases (the paper's chain, the improved chain, the force-sensor bound, …) ends
//! its summary with this table, so that no chain's result is read without its torque (peak |τ|,
//! the RMS of the tick-to-tick change, the ticks at the controller's clamp).

use super::energy;
use super::report::{
    collision_report, contact_report, fit_axes, force_vs_period_truth, step_report, torques,
};
use super::theory::free_space;
use super::tracking::tracking_report;
use crate::channels;
use crate::outcome::RunOutput;
use crate::params::RunConfig;
use controllers::Law;
use std::fmt::Write;

/// One case of the table.
pub struct CaseRun<'a> {
    /// The case's name.
    pub name: &'a str,
    /// The run's configuration.
    pub cfg: &'a RunConfig,
    /// What it produced.
    pub out: &'a RunOutput,
}

/// What a run is judged by, in words: the figures of every report that applies to it.
pub fn judged(cfg: &RunConfig, out: &RunOutput) -> String {
    let mut parts: Vec<String> = Vec::new();
    if let (Some(r), Law::Joint(_)) = (step_report(cfg, &out.trace), cfg.controller.law) {
        match r.fit {
            Some(f) => parts.push(format!("step fn {:.3} Hz ζ {:.3}", f.fn_hz, f.zeta)),
            None => parts.push("step: no oscillation to fit".into()),
        }
    }
    let released = free_space(cfg) && cfg.controller.path.plan.is_none();
    if let (Law::Cartesian(_), true) = (cfg.controller.law, released) {
        let fits = fit_axes(&out.trace);
        let z = |i: usize| fits[i].map_or("–".to_string(), |f| format!("{:.3}", f.zeta));
        parts.push(format!("ζ y {} z {}", z(0), z(1)));
    }
    if let Some(d) = crate::analysis::detection::detection_report(cfg, out) {
        // Collision detection judges the strike; the pendulum's momentum is the impact's.
        parts.push(format!(
            "detected {}, force before reaction {:.2} N, peak {:.2} N{}",
            d.delay_s()
                .map_or("never".to_string(), |x| format!("after {:.1} ms", 1e3 * x)),
            d.peak_force_before_reaction_n,
            d.peak_force_n,
            if d.false_alarm { ", FALSE ALARM" } else { "" }
        ));
    } else if let Some(c) = collision_report(cfg, out) {
        parts.push(format!(
            "implied mass {:.3} kg, swing {:.4} rad",
            c.measured_mass_kg, c.peak_swing_rad
        ));
    } else if let Some(c) = contact_report(cfg, out) {
        let normal = force_vs_period_truth(cfg, &out.trace)
            .map_or(String::new(), |f| format!(", mean normal {:.3} N", f.0));
        parts.push(format!(
            "gap {:.3} s, ends y {:.3} m{normal}",
            c.longest_gap_s, c.final_tip_y_m
        ));
    }
    if let Some(t) = tracking_report(cfg, &out.trace) {
        parts.push(format!(
            "tip − (13)–(21) RMS {:.2} mm",
            1e3 * t.rms_from_theory_m
        ));
    }
    let model_j = out
        .trace
        .channel(channels::THEORY_ENERGY_J)
        .and_then(|v| v.last().copied());
    if let Some(p) = model_j {
        if let Some(m) = energy::measured_j(cfg, &out.trace).and_then(|v| v.last().copied()) {
            parts.push(format!("energy {m:.3} J (model {p:.3} J)"));
        }
    }
    if let Some(f) = &out.fault {
        parts.push(format!("FAULT at {:.2} s", f.t_s));
    }
    if parts.is_empty() {
        "–".into()
    } else {
        parts.join("; ")
    }
}

/// The table: one row per case, its judged figures, then per motor peak |τ|, tick RMS and
/// ticks at the controller's clamp.
pub fn comparison(cases: &[CaseRun<'_>]) -> String {
    let rows: Vec<(String, String, String)> = cases
        .iter()
        .map(|c| {
            let tq = torques(c.cfg, c.out)
                .iter()
                .map(|q| {
                    format!(
                        "{:5.2} {:6.3} {:4}",
                        q.peak_nm, q.tick_rms_nm, q.clamped_ticks
                    )
                })
                .collect::<Vec<_>>()
                .join("  │ ");
            (c.name.to_string(), judged(c.cfg, c.out), tq)
        })
        .collect();
    let w_name = rows
        .iter()
        .map(|r| r.0.chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    let w_judged = rows
        .iter()
        .map(|r| r.1.chars().count())
        .max()
        .unwrap_or(9)
        .max(9);
    let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(s.chars().count())));
    let motors = cases.first().map_or(String::new(), |c| {
        (0..c.out.joints.max(2))
            .map(|i| format!("joint {}", c.out.first_joint + i))
            .collect::<Vec<_>>()
            .join(" │ ")
    });
    let mut s = String::new();
    let _ = writeln!(
        s,
        "compare    {} │ {} │ per motor ({motors}): peak |τ| N·m, tick RMS N·m, clamped ticks",
        pad("case", w_name),
        pad("judged by", w_judged)
    );
    for (name, judged, tq) in &rows {
        let _ = writeln!(
            s,
            "           {} │ {} │ {tq}",
            pad(name, w_name),
            pad(judged, w_judged)
        );
    }
    s
}
