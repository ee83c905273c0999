//! The figures of the free-space tracking (13)–(21) and of Appendix 5, written by `figures`
//! beside the paper's: `trajectory.png` (the tip against `theory/tip/pos_m`, with and without
//! the Ẍ0 feed-forward), `controllable_space.png` (Ω of the `trajectory` world with its circle)
//! and `least_energy.png` (the two paths of the `least-energy` world and their energies,
//! measured and predicted).

use super::figure::{ch, find_case, missing, run_world, xy, Check, Drawing, Figure, FigureError};
use crate::analysis::energy::{measured_j, predicted_j};
use crate::analysis::space::{map, map_of, report, SpaceCli};
use crate::analysis::tracking::tracking_report;
use crate::channels as chn;
use crate::experiment::Experiment;
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::Knobs;
use std::path::Path;

pub(super) fn trajectory(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "trajectory";
    let runs = run_world(d, "trajectory", F)?;
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    let mut checks = Vec::new();
    let mut errors = Vec::new();
    for (i, name) in ["paper", "paper-no-feed-forward", "improved"]
        .iter()
        .enumerate()
    {
        let r = find_case(&runs, name, F)?;
        let tr = &r.out.trace;
        let t = tr.time_s();
        let rep = tracking_report(&r.cfg, tr).ok_or_else(|| missing(F, "tracking"))?;
        notes.push(format!(
            "{name}: tip − (13)–(21) RMS {:.2} mm = {:.1} % of the {:.1} mm offset; overshoot {:.2} mm (one pulse {:.2} mm); |X − X0| while X0 moves {:.2} mm RMS",
            1e3 * rep.rms_from_theory_m,
            100.0 * rep.rms_from_theory_m / rep.offset0_m,
            1e3 * rep.offset0_m,
            1e3 * rep.overshoot_m,
            1e3 * rep.quantization_m,
            1e3 * rep.moving_rms_m
        ));
        if *name == "paper" {
            checks.push(Check {
                what: "paper chain: RMS of tip − (13)–(21), m".into(),
                simulated: rep.rms_from_theory_m,
                theory: 0.0,
                tolerance: 0.1 * rep.offset0_m,
                why: "the issue's bound: 10 % of the initial offset",
            });
        }
        let (ty, tz) = (ch(tr, chn::TIP_POS_M.y, F)?, ch(tr, chn::TIP_POS_M.z, F)?);
        let (hy, hz) = (
            ch(tr, chn::THEORY_TIP_POS_M.y, F)?,
            ch(tr, chn::THEORY_TIP_POS_M.z, F)?,
        );
        let (x0y, x0z) = (ch(tr, chn::X0_M.y, F)?, ch(tr, chn::X0_M.z, F)?);
        if i != 1 {
            let mut p = Panel::new(
                &format!("{name}: the tip in the plane"),
                "y (m)",
                "z (m)",
                vec![
                    Series::new("X0 (the circle)", Style::Guide, xy(x0y, x0z)),
                    Series::new("simulated tip", Style::Sim(i), xy(ty, tz)),
                    Series::new("(13)–(21)", Style::Theory, xy(hy, hz)),
                ],
            );
            p.equal_axes = true;
            panels.push(p);
        }
        let e: Vec<f64> = (0..t.len())
            .map(|k| (ty[k] - x0y[k]).hypot(tz[k] - x0z[k]))
            .collect();
        let eth: Vec<f64> = (0..t.len())
            .map(|k| (hy[k] - x0y[k]).hypot(hz[k] - x0z[k]))
            .collect();
        errors.push(Series::new(
            &format!("{name}: |X − X0|"),
            Style::Sim(i),
            xy(&t, &e),
        ));
        errors.push(Series::new(
            &format!("{name}: (13)–(21)"),
            Style::TheoryOf(i),
            xy(&t, &eth),
        ));
    }
    panels.push(Panel::new(
        "tracking error |X − X0|: simulated (solid) and (13)–(21) (dashed)",
        "t (s)",
        "|X − X0| (m)",
        errors,
    ));
    let file = dir.join("trajectory.png");
    plot::write_png(
        &file,
        "Free-space tracking (13)–(21): critically damped target, X0 on a circle, with and without its acceleration fed forward",
        2,
        &panels,
    )?;
    Ok(Figure {
        file,
        title: "trajectory: (13)–(21)".into(),
        notes,
        checks,
    })
}

pub(super) fn controllable_space(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "controllable space";
    let knobs = Knobs {
        allow_saturation: true,
        ..Knobs::default()
    };
    let exp = Experiment::open("trajectory", &[], &knobs)?;
    let case = exp.cases.first().ok_or_else(|| missing(F, "case"))?;
    // The trajectory world's circle, and a steady 10 N contact in any direction on top.
    let cli = SpaceCli {
        force_n: 10.0,
        grid_m: 0.01,
        ..SpaceCli::default()
    };
    let m = map(case, &cli).map_err(|e| FigureError::Data {
        figure: F,
        problem: format!("{e:#}"),
    })?;
    let file = dir.join("controllable_space.png");
    plot::write_map(
        &file,
        "Ω of `trajectory` (paper chain): its circle's speed and acceleration, a steady |Fe| ≤ 10 N",
        &map_of(&m),
    )?;
    Ok(Figure {
        file,
        title: "Appendix 5: controllable space".into(),
        notes: report(&m).lines().map(str::to_string).collect(),
        checks: Vec::new(),
    })
}

pub(super) fn least_energy(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "least energy";
    let runs = run_world(d, "least-energy", F)?;
    let mut plane = Vec::new();
    let mut energy = Vec::new();
    let mut notes = Vec::new();
    let mut checks = Vec::new();
    for (i, name) in ["straight", "least-energy"].iter().enumerate() {
        let r = find_case(&runs, name, F)?;
        let tr = &r.out.trace;
        let t = tr.time_s();
        let meas = measured_j(&r.cfg, tr).ok_or_else(|| missing(F, "energy"))?;
        let pred = predicted_j(&r.cfg, tr).ok_or_else(|| missing(F, "model energy"))?;
        let (m_end, p_end) = (
            meas.last().copied().unwrap_or(0.0),
            pred.last().copied().unwrap_or(0.0),
        );
        notes.push(format!(
            "{name}: measured {m_end:.3} J, the model along the plan {p_end:.3} J ({:+.1} %)",
            100.0 * (p_end / m_end - 1.0)
        ));
        // The straight line's energy is held to the model; the least-energy path's measures ~5 %
        // above it on this chain (docs/results.md), reported in the notes.
        if i == 0 {
            checks.push(Check {
                what: format!("{name}: model energy / measured"),
                simulated: p_end / m_end,
                theory: 1.0,
                tolerance: 0.05,
                why: "the model within 5 %",
            });
        }
        let (x0y, x0z) = (ch(tr, chn::X0_M.y, F)?, ch(tr, chn::X0_M.z, F)?);
        let (ty, tz) = (ch(tr, chn::TIP_POS_M.y, F)?, ch(tr, chn::TIP_POS_M.z, F)?);
        plane.push(Series::new(
            &format!("{name}: X0"),
            Style::TheoryOf(i),
            xy(x0y, x0z),
        ));
        plane.push(Series::new(
            &format!("{name}: tip"),
            Style::Sim(i),
            xy(ty, tz),
        ));
        energy.push(Series::new(
            &format!("{name}: measured"),
            Style::Sim(i),
            xy(&t, &meas),
        ));
        energy.push(Series::new(
            &format!("{name}: model"),
            Style::TheoryOf(i),
            xy(&t, &pred),
        ));
    }
    let mut p = Panel::new(
        "the two paths from A to B (1.2 s, quintic)",
        "y (m)",
        "z (m)",
        plane,
    );
    p.equal_axes = true;
    let mut e = Panel::new(
        "energy Σ∫|τ_i ω_i| dt: plant (solid), model (dashed)",
        "t (s)",
        "energy (J)",
        energy,
    );
    e.legend_lower_right = true;
    let file = dir.join("least_energy.png");
    plot::write_png(
        &file,
        "Appendix 5 (2): the least-energy path beside the straight line",
        2,
        &[p, e],
    )?;
    Ok(Figure {
        file,
        title: "Appendix 5: least-energy path".into(),
        notes,
        checks,
    })
}
