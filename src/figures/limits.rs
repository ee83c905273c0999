//! Where the paper's numbers meet their limits: the 1-DOF step's ζ over ξ × period
//! (`limit_step.png`) and contact kept over surface stiffness × ξ (`limit_contact.png`).

use super::figure::*;
use crate::analysis::report;
use crate::analysis::theory::paper_chain_lag_s;
use crate::experiment::Experiment;
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::{Knobs, PAPER_REFERENCE_MASS_KG};
use controllers::space::zeta_with_lag;
use std::path::Path;

/// Where the limit lies for the 1-DOF step: the realised ζ over ξ × control period, for the
/// paper's chain and the improved one, with ζ_eff of the paper chain's lag drawn over it.
pub(super) fn limit_step(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "limit: 1-DOF step";
    let xis = [30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0];
    // Periods with a whole number of 250 µs physics steps (at 1 ms the improved chain's
    // 1.318 ms output delay spans more than one period).
    let periods = [(0.001, 4), (0.002, 8), (0.003, 12), (0.005, 20)];
    let path = crate::input::World::resolve("link2-step")?;
    // The improved chain as the world's `xi70-improved` case sets it (its target is the file's).
    let improved = case_sets(&path, "xi70-improved", F)?;
    let jobs = step_jobs(&periods, &xis, &improved);
    let rows = sweep_base(
        &path,
        &jobs,
        |j| &j.3,
        |(pi, xi, chain, _), case, out| {
            let zeta = report::step_report(&case.cfg, &out.trace)
                .and_then(|r| r.fit)
                .map_or(f64::NAN, |f| f.zeta);
            (*pi, *xi, *chain, zeta, case.cfg.clone())
        },
    )?;
    let mut series = Vec::new();
    let mut notes = Vec::new();
    for (pi, &(t, _)) in periods.iter().enumerate() {
        let ms = t * 1e3;
        let pick = |chain: usize| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| r.0 == pi && r.2 == chain)
                .map(|r| (r.1, r.3))
                .collect()
        };
        let cfg = &rows
            .iter()
            .find(|r| r.0 == pi)
            .ok_or_else(|| missing(F, "run"))?
            .4;
        let lag = paper_chain_lag_s(t, cfg);
        let predicted: Vec<(f64, f64)> = (25..=95)
            .map(|x| x as f64)
            .map(|x| (x, zeta_with_lag(0.1, x / 100.0, 2.0, lag)))
            .collect();
        let (paper, better) = (pick(0), pick(1));
        notes.push(format!(
            "{ms:.0} ms: paper chain ζ {} (lag τ = {:.1} ms: ζ_eff {}); improved ζ {}",
            paper
                .iter()
                .map(|p| format!("{:.3}", p.1))
                .collect::<Vec<_>>()
                .join(" "),
            lag * 1e3,
            predicted
                .iter()
                .filter(|p| xis.contains(&p.0))
                .map(|p| format!("{:.3}", p.1))
                .collect::<Vec<_>>()
                .join(" "),
            better
                .iter()
                .map(|p| format!("{:.3}", p.1))
                .collect::<Vec<_>>()
                .join(" "),
        ));
        series.push(Series::new(
            &format!("paper chain, {ms:.0} ms"),
            Style::Sim(pi),
            paper,
        ));
        series.push(Series::new(
            &format!("ζ − (1 − ξ)/(2ξ)·ωτ, τ = {:.1} ms", lag * 1e3),
            Style::TheoryOf(pi),
            predicted,
        ));
        series.push(Series::new(
            &format!("improved chain, {ms:.0} ms"),
            Style::Points(pi),
            better,
        ));
    }
    series.push(Series::new(
        "assigned ζ = 0.1",
        Style::Guide,
        vec![(25.0, 0.1), (95.0, 0.1)],
    ));
    let mut panel = Panel::new(
        "link 2, fn 2 Hz, ζ 0.1 assigned: realised ζ against ξ (= M / I) and the control period",
        "ξ (%)",
        "realised ζ (fit of the step response)",
        series,
    );
    panel.range = Some(((25.0, 95.0), (-0.15, 0.15)));
    panel.legend_lower_right = true;
    let file = dir.join("limit_step.png");
    plot::write_png(
        &file,
        "Where the limit lies: the 1-DOF step's realised ζ against ξ and T",
        1,
        &[panel],
    )?;
    // The improved chain's worst point against the assigned ζ (the goal's 10 %).
    let worst = rows
        .iter()
        .filter(|r| r.2 == 1)
        .map(|r| r.3)
        .fold(0.1, |w: f64, z| {
            if (z - 0.1).abs() > (w - 0.1).abs() || z.is_nan() {
                z
            } else {
                w
            }
        });
    Ok(Figure {
        checks: vec![Check {
            what: "the improved chain's realised ζ farthest from 0.1 over every ξ and T".into(),
            simulated: worst,
            theory: 0.1,
            tolerance: 0.01,
            why: "the issue's goal: within 10 % of the assigned ζ",
        }],
        file,
        title: "limit: 1-DOF step ζ over ξ × T".into(),
        notes,
    })
}

/// Where the limit lies in contact: the obstacle world on the paper's numbers (its
/// `paper-numbers` and `improved` cases, and inertia shaping alone — the improved chain with
/// its fallback off — fed a force sensor as the bound of the law), the longest gap in contact against the surface's stiffness (compliant, and rigid)
/// and ξ (equal on both axes, and the paper's 10 % / 5 %). The compliant surface's damping is
/// 40 N·s/m, a rubber pad's: against the target's 0.24–1.9 kg at 500–10 000 N/m a contact
/// damping ratio of 0.2–1.8. (At 5 N·s/m, an almost elastic pad, even the force sensor's run
/// bounces off it for 0.17–0.32 s.)
pub(super) fn limit_contact(dir: &Path) -> Result<Figure, FigureError> {
    use rayon::prelude::*;
    const F: &str = "limit: contact";
    let path = crate::input::World::resolve("obstacle")?;
    let improved = case_sets(&path, "improved", F)?;
    let mut alone = improved.clone();
    // Without the fallback its held-contact window has nothing to act in: off too.
    alone.push("controller.fallback.enabled=false".into());
    alone.push("estimator.force_window_s=0".into());
    let sensor = with_force_sensor(&alone);
    let chains = [case_sets(&path, "paper-numbers", F)?, improved, sensor];
    // (ξy, ξz) in %: equal on both axes, and the paper's own pair last.
    let xis = [
        (5.0, 5.0),
        (10.0, 10.0),
        (20.0, 20.0),
        (40.0, 40.0),
        (10.0, 5.0),
    ];
    let xi_name = |(y, z): (f64, f64)| {
        if y == z {
            format!("{y:.0} %")
        } else {
            format!("{y:.0} / {z:.0} % (the paper's)")
        }
    };
    // log10 of the stiffness; 5.0 stands for the rigid surface.
    let stiffness: [Option<f64>; 4] = [Some(500.0), Some(2000.0), Some(10000.0), None];
    let mut jobs = Vec::new();
    for (ci, chain) in chains.iter().enumerate() {
        for (xi_i, xi) in xis.iter().enumerate() {
            for k in stiffness {
                let mut sets = chain.clone();
                let (xy, xz) = xi;
                sets.push(format!("controller.target={{mode='ratio',reference_mass_kg={PAPER_REFERENCE_MASS_KG},xi_pct=[{xy:.1},{xz:.1}],fn_hz=[1.0,1.0],zeta=[0.5,0.5]}}"));
                if let Some(k) = k {
                    sets.push(format!("surface.stiffness_n_m={k:.1}"));
                    sets.push("surface.damping_n_s_m=40.0".into());
                }
                jobs.push((ci, xi_i, k.map_or(5.0, f64::log10), sets));
            }
        }
    }
    let rows: Vec<(usize, usize, f64, f64)> = jobs
        .par_iter()
        .map(|(ci, xi_i, x, sets)| {
            let case = Experiment::base(&path, sets, &Knobs::default())?;
            let out = case.simulate()?;
            // A run that faults has lost the arm: drawn at the top of the scale.
            let gap = match (&out.fault, report::contact_report(&case.cfg, &out)) {
                (None, Some(c)) => c.longest_gap_s,
                _ => f64::INFINITY,
            };
            Ok((*ci, *xi_i, *x, gap))
        })
        .collect::<Result<Vec<_>, FigureError>>()?;
    let mut series = Vec::new();
    let mut notes = Vec::new();
    for (xi_i, xi) in xis.iter().enumerate() {
        for (ci, label) in [
            "paper chain",
            "improved chain",
            "inertia shaping alone, force sensor (bound)",
        ]
        .iter()
        .enumerate()
        {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.0 == ci && r.1 == xi_i)
                .map(|r| (r.2, r.3.min(5.0)))
                .collect();
            notes.push(format!(
                "ξ {}, {label}: longest gap {} s at 500, 2000, 10000 N/m, rigid",
                xi_name(*xi),
                pts.iter()
                    .map(|p| if p.1 >= 5.0 {
                        "fault".into()
                    } else {
                        format!("{:.3}", p.1)
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
            let style = match ci {
                0 => Style::Sim(xi_i),
                1 => Style::Points(xi_i),
                _ => Style::TheoryOf(xi_i),
            };
            series.push(Series::new(
                &format!("{label}, ξ {}", xi_name(*xi)),
                style,
                pts,
            ));
        }
    }
    series.push(Series::new(
        "50 ms: contact kept",
        Style::Guide,
        vec![(2.6, 0.05), (5.1, 0.05)],
    ));
    let mut panel = Panel::new(
        "obstacle, the paper's numbers (2 cm tip, ζ 0.5, fn 1 Hz): longest gap against the surface's stiffness (x = 5: rigid)",
        "log10 surface stiffness (N/m); 5 = rigid",
        "longest gap in contact (s; 5 = the arm faulted)",
        series,
    );
    panel.range = Some(((2.6, 5.1), (0.0, 5.2)));
    let file = dir.join("limit_contact.png");
    plot::write_png(
        &file,
        "Where the limit lies in contact: the obstacle against stiffness and ξ",
        1,
        &[panel],
    )?;
    Ok(Figure {
        checks: Vec::new(),
        file,
        title: "limit: contact over stiffness × ξ".into(),
        notes,
    })
}

/// The runs of `limit_step`: (period index, ξ %, chain 0 = paper / 1 = improved, overrides).
fn step_jobs(
    periods: &[(f64, u32)],
    xis: &[f64],
    improved: &[String],
) -> Vec<(usize, f64, usize, Vec<String>)> {
    let mut jobs = Vec::new();
    for (pi, &(t, steps)) in periods.iter().enumerate() {
        for &xi in xis {
            for chain in [0usize, 1] {
                let mut sets = vec![
                    format!("rates.control_period_s={t}"),
                    format!("rates.steps_per_control={steps}"),
                    format!("controller.target={{mode='ratio',xi_pct=[{xi:.1}],fn_hz=[2.0],zeta=[0.1]}}"),
                ];
                if chain == 1 {
                    sets.extend(improved.iter().cloned());
                }
                jobs.push((pi, xi, chain, sets));
            }
        }
    }
    jobs
}
