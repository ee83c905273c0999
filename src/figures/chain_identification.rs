//! `chain-identification.png`, written by `figures`: the chain identification of each arm
//! (`identify --world panda-identify`, `ur5-identify`, `dd3-identify`: the runs the committed
//! model files come from).
//!
//! Per arm, two panels. Left: each base parameter's error against the plant's value (projected
//! onto the same base) with its 95 % interval, as a share of the value, over the parameters whose
//! interval is below 10 % of it (the others are products of inertia near 0, where a share means
//! nothing). Right: the validation run (another trajectory, never fitted): each window's mean
//! torque as the identified model predicts it from the encoders' motion, less what the commands
//! applied, against the applied — and the same for the prior (the URDF and data sheet), the
//! model before identification. The checks are the issue's: every base parameter whose interval
//! is below 1 % within 1 % of the plant's, and the validation torque within 1 % RMS per joint.

use super::figure::{Check, Figure, FigureError};
use crate::chain_identification::{identify_chain, ChainRun};
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::Knobs;
use controllers::regressor::identification_parameters;
use std::path::Path;

const F: &str = "chain identification: the Panda, the UR5 and the 3-DOF arm";

/// The identification worlds, in the figure's order.
const WORLDS: [&str; 3] = ["panda-identify", "ur5-identify", "dd3-identify"];

pub(super) fn chain_identification(dir: &Path) -> Result<Figure, FigureError> {
    use rayon::prelude::*;
    let runs = WORLDS
        .par_iter()
        .map(|w| {
            let path = crate::input::World::resolve(w)?;
            Ok(identify_chain(&path, &[], &Knobs::default())?)
        })
        .collect::<Result<Vec<ChainRun>, FigureError>>()?;
    let mut panels = Vec::new();
    let mut checks = Vec::new();
    let mut notes = Vec::new();
    for (w, r) in WORLDS.iter().zip(&runs) {
        let (count, within, worst) = r.sharp_within(0.01);
        notes.push(format!(
            "{w}: {} base parameters, {count} with an interval below 1 %, {within} of them within 1 % of the plant's (worst {:.3} %); validation error {} % per joint (prior {} %); {:.0} s wall",
            r.fit.base.len(),
            100.0 * worst,
            pct(&r.validation_error[0]),
            pct(&r.validation_error[1]),
            r.wall_s
        ));
        checks.push(Check {
            what: format!("{w}: the worst error of a base parameter whose interval is below 1 %"),
            simulated: worst,
            theory: 0.0,
            tolerance: 0.01,
            why: "the issue's bound: within 1 % of the plant's value",
        });
        let v = r.validation_error[0].iter().fold(0.0f64, |a, e| a.max(*e));
        checks.push(Check {
            what: format!("{w}: the worst joint's validation torque error, RMS over RMS"),
            simulated: v,
            theory: 0.0,
            tolerance: 0.01,
            why: "the issue's bound: within 1 % RMS of the torque's own RMS",
        });
        panels.push(parameter_panel(w, r));
        panels.push(validation_panel(w, r));
    }
    let file = dir.join("chain-identification.png");
    plot::write_png(
        &file,
        "Chain identification: base parameters against the plant, and a validation run never fitted",
        2,
        &panels,
    )?;
    Ok(Figure {
        checks,
        file,
        title: F.into(),
        notes,
    })
}

fn pct(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{:.2}", 100.0 * x))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Each base parameter's error and interval as a share of its value, in %.
fn parameter_panel(world: &str, r: &ChainRun) -> Panel {
    let (mut err, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new());
    let mut k = 0.0;
    for (e, t) in r.fit.estimates.iter().zip(r.truth.iter()) {
        if e.half_width >= 0.1 * e.value.abs() || t.abs() == 0.0 {
            continue;
        }
        k += 1.0;
        let s = 100.0 / t.abs();
        err.push((k, (e.value - t) * s));
        lo.push((k, (e.value - e.half_width - t) * s));
        hi.push((k, (e.value + e.half_width - t) * s));
    }
    Panel::new(
        &format!("{world}: base parameters (interval below 10 %)"),
        "base parameter (in the order of the base)",
        "error against the plant (% of its value)",
        vec![
            Series::new("estimate − plant", Style::Points(0), err),
            Series::new("95 % interval, lower end", Style::Points(2), lo),
            Series::new("95 % interval, upper end", Style::Points(3), hi),
            Series::new("the plant", Style::Theory, vec![(0.0, 0.0), (k + 1.0, 0.0)]),
        ],
    )
}

/// The validation run's window-mean torque: predicted less applied, against applied, for the
/// identified model and the prior.
fn validation_panel(world: &str, r: &ChainRun) -> Panel {
    let rows = &r.validation.rows;
    let points = |chain: &controllers::chain::SerialChain| -> Vec<(f64, f64)> {
        let pred = &rows.a * identification_parameters(chain);
        (0..rows.b.len())
            .map(|i| {
                let applied = rows.b[i] / rows.half_s;
                (applied, pred[i] / rows.half_s - applied)
            })
            .collect()
    };
    Panel::new(
        &format!("{world}: validation run (never fitted), every joint"),
        "applied torque, window mean (N·m)",
        "model's prediction − applied (N·m)",
        vec![
            Series::new(
                "the prior (the model before identification)",
                Style::Points(1),
                points(&r.prior),
            ),
            Series::new(
                "the identified model",
                Style::Points(0),
                points(&r.identified),
            ),
        ],
    )
}
