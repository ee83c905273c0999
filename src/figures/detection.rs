//! `detection.png`, written by `figures`: collision detection on the Panda (`panda-collision`),
//! the threshold curve of each chain's residual — the detection delay after the true contact
//! against the false alarms per hour of free motion, over a scale s of the world's thresholds
//! ([`crate::analysis::detection::threshold_curve`]).
//!
//! The runs: each chain's strike (the world's `paper` and `improved` cases as they are), and the
//! same cases over the world's whole 600 s path with the pendulum moved out of reach (the free
//! motion, recorded every 10 ms: each row's ratio is the peak over the detector's 20 ms window).
//! At s the thresholds are s × the world's; an alarm is a row with ρ > s. There is no closed
//! form: the check is the world's own claim at s = 1, no false alarm over the free motion (the
//! regression test of that claim is tests/figures.rs, which holds every figure's checks).

use super::figure::{missing, Check, Figure, FigureError};
use crate::analysis::detection::{threshold_curve, ThresholdPoint};
use crate::experiment::Experiment;
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::Knobs;
use std::path::Path;

const F: &str = "detection: the threshold curve";

/// The scales of the thresholds the curve is drawn at.
pub const SCALES: [f64; 12] = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.25, 1.5, 2.0, 3.0];

/// The overrides that turn `panda-collision`'s strike into its free motion: the whole path, the
/// pendulum out of reach, a row every 10 ms.
pub const FREE_MOTION: [&str; 3] = [
    "duration_s=600.0",
    "pendulum.pivot_x_m=5.0",
    "rates.record_period_s=0.01",
];

/// Each chain's curve: (case, points), from its strike and its free motion.
pub fn curves() -> Result<Vec<(String, Vec<ThresholdPoint>)>, FigureError> {
    use rayon::prelude::*;
    let chains = ["paper", "improved"];
    let free: Vec<String> = FREE_MOTION.iter().map(|s| s.to_string()).collect();
    let jobs: Vec<(&str, bool)> = chains
        .iter()
        .flat_map(|c| [(*c, false), (*c, true)])
        .collect();
    let runs = jobs
        .par_iter()
        .map(|(case, is_free)| {
            let sets = if *is_free { free.clone() } else { Vec::new() };
            let exp = Experiment::open_where("panda-collision", &sets, &Knobs::default(), |c| {
                c == *case
            })?;
            let c = exp
                .cases
                .into_iter()
                .next()
                .ok_or_else(|| missing(F, case))?;
            Ok(c.simulate()?.trace)
        })
        .collect::<Result<Vec<_>, FigureError>>()?;
    Ok(chains
        .iter()
        .enumerate()
        .map(|(i, c)| {
            (
                c.to_string(),
                threshold_curve(&runs[2 * i], &runs[2 * i + 1], &SCALES),
            )
        })
        .collect())
}

pub(super) fn detection(dir: &Path) -> Result<Figure, FigureError> {
    let curves = curves()?;
    let mut notes = Vec::new();
    let mut delay = Vec::new();
    let mut alarms = Vec::new();
    for (i, (name, pts)) in curves.iter().enumerate() {
        for p in pts {
            notes.push(format!(
                "{name}, thresholds × {:.2}: delay {}, {:.1} false alarms per hour",
                p.scale,
                p.delay_s.map_or("never detected".to_string(), |d| format!(
                    "{:.1} ms",
                    1e3 * d
                )),
                p.false_alarms_per_h
            ));
        }
        let label = format!("{name} chain");
        delay.push(Series::new(
            &label,
            Style::Sim(i),
            pts.iter()
                .filter_map(|p| p.delay_s.map(|d| (p.scale, 1e3 * d)))
                .collect(),
        ));
        alarms.push(Series::new(
            &label,
            Style::Sim(i),
            pts.iter()
                .map(|p| (p.scale, p.false_alarms_per_h))
                .collect(),
        ));
    }
    for s in [&mut delay, &mut alarms] {
        let top = s
            .iter()
            .flat_map(|x| x.points.iter().map(|p| p.1))
            .fold(1.0, f64::max);
        s.push(Series::new(
            "the world's thresholds (× 1)",
            Style::Guide,
            vec![(1.0, 0.0), (1.0, top)],
        ));
    }
    // The world's claim: at its thresholds (× 1) no false alarm over the free motion.
    let checks = curves
        .iter()
        .filter_map(|(name, pts)| {
            let at_one = pts.iter().find(|p| p.scale == 1.0)?;
            Some(Check {
                what: format!("{name} chain: false alarms per hour at the world's thresholds"),
                simulated: at_one.false_alarms_per_h,
                theory: 0.0,
                tolerance: 0.0,
                why: "a cobot may not stop with nothing touching it: none in 600 s of the path",
            })
        })
        .collect();
    let file = dir.join("detection.png");
    plot::write_png(
        &file,
        "Collision detection on the Panda: delay after contact and false alarms, over the thresholds",
        2,
        &[
            Panel::new(
                "delay after the true contact (strike)",
                "thresholds × s",
                "delay (ms)",
                delay,
            ),
            Panel::new(
                "false alarms over 600 s of the same path, no obstacle",
                "thresholds × s",
                "false alarms per hour",
                alarms,
            ),
        ],
    )?;
    Ok(Figure {
        checks,
        file,
        title: F.into(),
        notes,
    })
}
