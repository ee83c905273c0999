//! `identification.png`, written by `figures`: the least-squares identification's fit
//! (`identify --method least-squares` on free-swing-friction, the run the committed model file
//! comes from) beside the paper method's.
//!
//! Each window of the exciting run gives one point per joint: its mean rate against the
//! friction torque its row measures once the fitted inertia and the known terms (gravity, the
//! coupling) are taken out (controllers::identify_ls::FrictionPoint). The fitted D v + Cf sgn v
//! goes through them; the plant's own friction (Table 3) and the paper method's (A10)/(A11)
//! numbers are drawn beside it. The checks: each fitted parameter's 95 % interval (Newey–West,
//! from the fit's own residuals) contains the plant's value.

use super::figure::{Check, Figure, FigureError};
use crate::identification::{identify, identify_least_squares, JointRun, LsRun};
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::Knobs;
use controllers::identify_ls::PARAM_NAMES;
use std::path::Path;

const F: &str = "identification: least squares against the paper's method";

/// The world `identify` runs by default, whose plant the committed model files describe.
const WORLD: &str = "free-swing-friction";

fn friction_line(name: &str, style: Style, d: f64, cf: f64, vmax: f64) -> Series {
    let pts = [(-vmax, -1.0), (-1e-9, -1.0), (1e-9, 1.0), (vmax, 1.0)]
        .iter()
        .map(|&(v, s)| (v, d * v + cf * s))
        .collect();
    Series::new(name, style, pts)
}

pub(super) fn identification(dir: &Path) -> Result<Figure, FigureError> {
    let path = crate::input::World::resolve(WORLD)?;
    let t0 = std::time::Instant::now();
    let ls = identify_least_squares(&path, &[], &Knobs::default())?;
    let ls_wall_s = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let paper = identify(&path, &[], &Knobs::default())?;
    let paper_wall_s = t1.elapsed().as_secs_f64();
    let p = ls.fit.params;
    let truth = ls.truths();
    let mut notes = vec![format!(
        "least squares: {} of {} windows, residual RMS {:.2e} / {:.2e} N·m (joint 2 / 3 rows), {:.0} s simulated in {ls_wall_s:.1} s wall; the paper's method {paper_wall_s:.1} s wall",
        ls.fit.windows_used,
        ls.fit.windows_total,
        ls.fit.residual_rms_nm[0],
        ls.fit.residual_rms_nm[1],
        ls.cfg.duration_ns as f64 * 1e-9,
    )];
    let mut checks = Vec::new();
    for i in 0..6 {
        let pj = paper.get(i / 3).map(|r| {
            let f = &r.fit;
            [f.inertia_kgm2, f.viscous_nms_rad, f.coulomb_nm][i % 3]
        });
        notes.push(format!(
            "{}: least squares {:+.4} % ± {:.4} %, the paper's method {}",
            PARAM_NAMES[i],
            100.0 * (p[i].value / truth[i] - 1.0),
            100.0 * p[i].half_width / truth[i].abs(),
            pj.map_or("—".into(), |v| format!(
                "{:+.2} %",
                100.0 * (v / truth[i] - 1.0)
            )),
        ));
        checks.push(Check {
            what: format!("{} (least squares)", PARAM_NAMES[i]),
            simulated: p[i].value,
            theory: truth[i],
            tolerance: p[i].half_width,
            why: "the fit's own 95 % interval (Newey–West on its residuals)",
        });
    }
    let (top, bottom): (Vec<Panel>, Vec<Panel>) =
        (0..2).map(|j| joint_panels(&ls, &paper, j)).unzip();
    let panels: Vec<Panel> = top.into_iter().chain(bottom).collect();
    let file = dir.join("identification.png");
    plot::write_png(
        &file,
        "Identification: least squares on an exciting run (both joints) vs the paper's releases",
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

/// Joint `j`'s two panels: each window's friction against its rate with the fitted lines, and
/// the same less the plant's friction.
fn joint_panels(ls: &LsRun, paper: &[JointRun], j: usize) -> (Panel, Panel) {
    let p = ls.fit.params;
    let truth = ls.truths();
    let (d, cf) = (p[3 * j + 1].value, p[3 * j + 2].value);
    let (td, tcf) = (truth[3 * j + 1], truth[3 * j + 2]);
    let plant = |v: f64| td * v + tcf * v.signum();
    let vmax = ls
        .fit
        .points
        .iter()
        .fold(0.0_f64, |a, w| a.max(w.rate_rad_s[j].abs()))
        * 1.05;
    let fmax = ls
        .fit
        .points
        .iter()
        .fold(0.0_f64, |a, w| a.max(w.friction_nm[j].abs()));
    let pts = |minus_plant: bool| -> Vec<(f64, f64)> {
        ls.fit
            .points
            .iter()
            .map(|w| {
                let v = w.rate_rad_s[j];
                let off = if minus_plant { plant(v) } else { 0.0 };
                (v, w.friction_nm[j] - off)
            })
            .collect()
    };
    let paper_fit = paper
        .get(j)
        .map(|r| (r.fit.viscous_nms_rad, r.fit.coulomb_nm));
    let coord = if j == 0 {
        "dθ2/dt"
    } else {
        "dφ/dt = d(θ3 − θ2)/dt"
    };
    // Above: friction against rate; the legend's room kept clear of the points.
    let mut series = vec![Series::new(
        "each window's friction (least squares' rows)",
        Style::Points(1),
        pts(false),
    )];
    if let Some((pd, pcf)) = paper_fit {
        series.push(friction_line(
            &format!("the paper's method: D {pd:.4}, Cf {pcf:.4}"),
            Style::Sim(0),
            pd,
            pcf,
            vmax,
        ));
    }
    series.push(friction_line(
        &format!("least squares: D {d:.5}, Cf {cf:.5}"),
        Style::Sim(1),
        d,
        cf,
        vmax,
    ));
    series.push(friction_line(
        &format!("the plant (Table 3): D {td}, Cf {tcf}"),
        Style::Theory,
        td,
        tcf,
        vmax,
    ));
    let mut panel = Panel::new(
        &format!("joint {}: friction against rate", j + 2),
        &format!("window's mean {coord} (rad/s)"),
        "friction torque (N·m)",
        series,
    );
    panel.range = Some(((-vmax, vmax), (-1.2 * fmax, 2.4 * fmax)));
    let above = panel;
    // Below: everything less the plant's own friction, so that the errors show.
    let mut series = vec![Series::new(
        "each window less the plant's friction",
        Style::Points(1),
        pts(true),
    )];
    let mut emax = pts(true).iter().fold(0.0_f64, |a, q| a.max(q.1.abs()));
    if let Some((pd, pcf)) = paper_fit {
        series.push(friction_line(
            &format!(
                "the paper's method: D {:+.2} %, Cf {:+.2} %",
                100.0 * (pd / td - 1.0),
                100.0 * (pcf / tcf - 1.0)
            ),
            Style::Sim(0),
            pd - td,
            pcf - tcf,
            vmax,
        ));
        emax = emax.max((pd - td).abs() * vmax + (pcf - tcf).abs());
    }
    series.push(friction_line(
        &format!(
            "least squares: D {:+.4} %, Cf {:+.4} %",
            100.0 * (d / td - 1.0),
            100.0 * (cf / tcf - 1.0)
        ),
        Style::Sim(1),
        d - td,
        cf - tcf,
        vmax,
    ));
    series.push(Series::new(
        "the plant",
        Style::Theory,
        vec![(-vmax, 0.0), (vmax, 0.0)],
    ));
    let mut panel = Panel::new(
        &format!("joint {}: less the plant's friction", j + 2),
        &format!("window's mean {coord} (rad/s)"),
        "friction error (N·m)",
        series,
    );
    panel.range = Some(((-vmax, vmax), (-1.2 * emax, 2.4 * emax)));
    (above, panel)
}
