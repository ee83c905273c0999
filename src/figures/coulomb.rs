//! `limit_coulomb.png`, written by `figures`: why "peak |τ| ≤ 1.5× the paper chain's" cannot
//! hold in `damped-oscillation` with Table 3 friction on, for any chain that realises the target.
//!
//! Theory. Released from rest at X0 + e, the target accelerates the tip by ẍ = −M⁻¹K e. To
//! follow it the arm's joints must start to move, so the motors must give
//! Q = I(θ) J⁻¹ẍ + g(θ) + f, f each joint's Coulomb friction against that motion
//! ([`crate::analysis::theory::release_torque_nm`]). On this world that is 0.88 N·m on motor 2
//! (0.38 without friction), and Cf2 = 0.50 N·m of it is friction. The paper's chain never gets
//! there: its θ̈ feedback sees a joint at rest, commands little more than the spring and gravity
//! (peak 0.47 N·m, below Cf2), and joint 2 stays stuck — the tip does not follow the target
//! (35 mm off it). 1.5 × 0.47 = 0.70 N·m lies below the floor, so the criterion excludes every
//! chain that does the task, the force-sensor bound included.
//!
//! The figure: the tip's RMS distance from the target's own motion ((13)–(21) from the release)
//! against motor 2's peak |τ| and its tick-to-tick RMS, for the paper's chain, the paper's law
//! fed the true state, the improved chain, the improved chain with its Coulomb ramp ±band
//! swept (the knob that trades how sharply friction compensation switches at a reversal), and
//! the force-sensor bound; with the two limits and the release floor as lines.

use super::figure::{case_sets, missing, with_force_sensor, Figure, FigureError};
use crate::analysis::report::torques;
use crate::analysis::theory::release_torque_nm;
use crate::analysis::tracking::tracking_report;
use crate::experiment::Experiment;
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::Knobs;
use std::path::Path;

const F: &str = "limit: Coulomb friction at the release";

/// Palette colour per chain index: paper red, the true-state check grey, improved blue, the
/// bound purple, the swept variants orange.
const COLOUR: [usize; 5] = [0, 5, 1, 3, 4];

/// One run: chain index, label, peak |τ2|, tick RMS τ2, tip − target RMS (m), release floor.
type Row = (usize, String, f64, f64, f64, Option<[f64; 2]>);

pub(super) fn limit_coulomb(dir: &Path) -> Result<Figure, FigureError> {
    use rayon::prelude::*;
    let path = crate::input::World::resolve("damped-oscillation")?;
    let jobs = coulomb_jobs(&path)?;
    let rows: Vec<Row> = jobs
        .par_iter()
        .map(|(ci, label, sets)| {
            let case = Experiment::base(&path, sets, &Knobs::default())?;
            let out = case.simulate()?;
            let t = torques(&case.cfg, &out);
            let q = t.first().ok_or_else(|| missing(F, "torque"))?;
            let track = tracking_report(&case.cfg, &out.trace)
                .ok_or_else(|| missing(F, "target's motion"))?;
            Ok((
                *ci,
                label.clone(),
                q.peak_nm,
                q.tick_rms_nm,
                track.rms_from_theory_m,
                release_torque_nm(&case.cfg, &out.trace),
            ))
        })
        .collect::<Result<Vec<_>, FigureError>>()?;
    let floor = rows
        .iter()
        .find_map(|r| r.5)
        .ok_or_else(|| missing(F, "release"))?[0]
        .abs();
    let paper_row = rows
        .iter()
        .find(|r| r.0 == 0)
        .ok_or_else(|| missing(F, "paper chain"))?;
    let (p_peak, p_tick) = (paper_row.2, paper_row.3);
    let mut notes = vec![format!(
        "the target's release needs ≥ {floor:.2} N·m on motor 2 (I J⁻¹ẍ + g + Coulomb, the plant's numbers); 1.5 × the paper chain's peak is {:.2} N·m",
        1.5 * p_peak
    )];
    for r in &rows {
        notes.push(format!(
            "{}: peak |τ2| {:.2} N·m, tick RMS {:.3} N·m, tip − target RMS {:.1} mm",
            r.1,
            r.2,
            r.3,
            1e3 * r.4
        ));
    }
    let labels = [
        "paper chain",
        "the paper's law on the true state (labelled check)",
        "improved chain",
        "force-sensor bound",
        "improved, Coulomb ramp ±0.01–0.12 rad/s",
    ];
    let mm_top = 1e3 * rows.iter().map(|r| r.4).fold(0.0, f64::max) * 1.1;
    let make = |x_of: &dyn Fn(&Row) -> f64,
                lines: Vec<(String, f64, Style)>,
                title: &str,
                x: &str,
                x_range: (f64, f64)| {
        // The swept variants first, so that the chain's own point is drawn over them.
        let mut series: Vec<Series> = [4, 0, 1, 2, 3]
            .into_iter()
            .map(|ci| {
                let label = labels[ci];
                let pts = rows
                    .iter()
                    .filter(|r| r.0 == ci)
                    .map(|r| (x_of(r), 1e3 * r.4))
                    .collect();
                Series::new(label, Style::Points(COLOUR[ci]), pts)
            })
            .collect();
        for (name, at, style) in lines {
            series.push(Series::new(&name, style, vec![(at, 0.0), (at, mm_top)]));
        }
        let mut p = Panel::new(title, x, "tip − the target's motion, RMS (mm)", series);
        p.range = Some((x_range, (-1.0, 1.8 * mm_top)));
        p
    };
    let peak_panel = make(
        &|r: &Row| r.2,
        vec![
            (
                format!("1.5 × the paper chain's peak ({:.2} N·m)", 1.5 * p_peak),
                1.5 * p_peak,
                Style::Guide,
            ),
            (
                format!("the release needs ≥ {floor:.2} N·m (theory)"),
                floor,
                Style::Theory,
            ),
        ],
        "damped (a), friction on: off the target vs peak |τ2|",
        "peak |τ2| (N·m)",
        (0.3, 1.2),
    );
    let tick_panel = make(
        &|r: &Row| r.3,
        vec![(
            format!("2 × the paper chain's tick RMS ({:.3} N·m)", 2.0 * p_tick),
            2.0 * p_tick,
            Style::Guide,
        )],
        "… vs the tick-to-tick RMS of τ2",
        "tick RMS of τ2 (N·m)",
        (0.0, 0.03),
    );
    let file = dir.join("limit_coulomb.png");
    plot::write_png(
        &file,
        "Where the torque criterion meets physics: realising the target breaks joint 2 away",
        2,
        &[peak_panel, tick_panel],
    )?;
    Ok(Figure {
        checks: Vec::new(),
        file,
        title: F.into(),
        notes,
    })
}

/// The runs of the figure: (chain index, label, overrides) — the paper chain, its law on the
/// true state, the improved chain, the force-sensor bound, and the improved chain over its
/// Coulomb ramp's band.
fn coulomb_jobs(path: &Path) -> Result<Vec<(usize, String, Vec<String>)>, FigureError> {
    let paper = case_sets(path, "paper", F)?;
    let improved = case_sets(path, "improved", F)?;
    let mut reference = paper.clone();
    reference.push("controller.sensing='reference'".into());
    let bands = [0.01, 0.03, 0.04, 0.05, 0.06, 0.08, 0.12];
    let mut jobs: Vec<(usize, String, Vec<String>)> = vec![
        (0, "paper chain".into(), paper),
        (1, "the paper's law on the true state".into(), reference),
        (
            2,
            "improved chain (Coulomb ramp ±0.02 rad/s)".into(),
            improved.clone(),
        ),
        (3, "force-sensor bound".into(), with_force_sensor(&improved)),
    ];
    for b in bands {
        let mut sets = improved.clone();
        sets.push(format!("estimator.coulomb_band_rad_s={b:?}"));
        jobs.push((4, format!("improved, ramp ±{b} rad/s"), sets));
    }
    Ok(jobs)
}
