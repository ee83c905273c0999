//! `figures`: runs the paper's experiments and redraws Figs. 6–11 and 13 as PNG, each with the
//! ideal or theoretical curve beside the simulated one (dashed).
//!
//! | figure | world | simulated | theory |
//! | --- | --- | --- | --- |
//! | 6 | `link2-step` (ξ 70 %, 50 %) | θ2(t) | the target impedance (28) driven by θ0(t): `theory/joint2/q_rad` |
//! | 7 | `compliance` | applied and estimated force against tip deflection | F = K (X − X0), K = 35 N/m |
//! | 8 | `damped-oscillation`, `-2hz` | tip − X0 per axis after release | M ẍ + B ẋ + K x = 0 from the released offset, at rest |
//! | 9 | `surface` | contact force (true, estimated), y and z | F_z = K_z (z_c − z0), F_y = −μ F_z sgn(ẏ0) |
//! | 10 | `obstacle` | tip path; normal force | the path of a tip centre resting on the surface and bump |
//! | 11 | `obstacle` | surface shape recovered by (29)–(31) | the same traced surface |
//! | 13 | `collision` | pendulum angle, every case | free swing after the impact model's momentum p = (1+e) m_red v |
//! | limit | `link2-step` over ξ × T, paper and improved chain | realised ζ | ζ_eff ≈ ζ − (1 − ξ)/(2ξ)·ωτ, τ the paper chain's lag |
//! | limit, contact | `obstacle` on the paper's numbers over surface stiffness × ξ, both chains and the force-sensor bound | longest gap in contact | contact kept: no gap over 50 ms |
//! | limit, rigid | `surface` over ξ: paper chain, improved chain, improved law with a force sensor | mean normal force / Kz × depth | M > Λ/2 ([`crate::analysis::contact`]) |
//!
//! The theory of Fig. 13 is the momentum [`crate::analysis::report::collision_report`] predicts from the
//! apparent mass at the tip, handed over at mid-contact: θ(t) = θ̇₀/ω · sin ω(t − t_c),
//! θ̇₀ = p L / I_pivot, ω = √(m g L / I_pivot).

use crate::analysis::report;
use crate::analysis::theory::{
    friction_error_force, impedance_terms_rms_m, paper_chain_lag_s, released_response,
    traced_height,
};
use crate::channels::{self as chn, Trace};
use crate::experiment::Experiment;
use crate::outcome::RunOutput;
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::{Knobs, RunConfig, Sensing, PAPER_REFERENCE_MASS_KG};
use controllers::space::zeta_with_lag;
use controllers::Law;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error(transparent)]
    World(#[from] crate::input::WorldError),
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    #[error(transparent)]
    Identify(#[from] crate::identification::IdentifyError),
    #[error("{figure}: {problem}")]
    Data {
        figure: &'static str,
        problem: String,
    },
    #[error("{path}: cannot create the figures folder: {source}")]
    Dir {
        path: String,
        source: std::io::Error,
    },
}

/// One written figure and what it shows against theory, in words.
pub struct Figure {
    pub file: PathBuf,
    pub title: String,
    pub notes: Vec<String>,
    /// The figure's comparisons with its theory that must hold, each with its tolerance.
    /// (Figs. 6, 8 and 13 show the paper chain's known departures from theory instead; those
    /// are pinned by tests/link2_step.rs, tests/damped_oscillation.rs and tests/collision.rs.)
    pub checks: Vec<Check>,
}

/// A figure's number against its theory: it holds when |simulated − theory| ≤ tolerance.
#[derive(Clone, Debug)]
pub struct Check {
    pub what: String,
    pub simulated: f64,
    pub theory: f64,
    pub tolerance: f64,
    /// What sets the tolerance.
    pub why: &'static str,
}

impl Check {
    pub fn holds(&self) -> bool {
        (self.simulated - self.theory).abs() <= self.tolerance
    }
}

pub(super) struct Run {
    pub(super) case: Option<String>,
    pub(super) cfg: RunConfig,
    pub(super) out: RunOutput,
}

pub(super) fn run_world(name: &str) -> Result<Vec<Run>, FigureError> {
    run_world_with(name, &Knobs::default())
}

fn run_world_with(name: &str, knobs: &Knobs) -> Result<Vec<Run>, FigureError> {
    let exp = Experiment::open(name, &[], knobs)?;
    let mut runs = Vec::new();
    for case in exp.cases {
        let out = case.simulate()?;
        runs.push(Run {
            case: case.name,
            cfg: case.cfg,
            out,
        });
    }
    Ok(runs)
}

/// The first run of a world with the Cartesian law, and its target impedance.
fn cartesian_run(
    world: &str,
    figure: &'static str,
) -> Result<(Run, controllers::impedance::CartesianTarget), FigureError> {
    let r = run_world(world)?
        .into_iter()
        .next()
        .ok_or_else(|| missing(figure, "run"))?;
    let Law::Cartesian(target) = r.cfg.controller.law else {
        return Err(missing(figure, "Cartesian law"));
    };
    Ok((r, target))
}

pub(super) fn missing(figure: &'static str, what: &str) -> FigureError {
    FigureError::Data {
        figure,
        problem: format!("the run recorded no {what}"),
    }
}

pub(super) fn ch<'a>(
    tr: &'a Trace,
    name: &str,
    figure: &'static str,
) -> Result<&'a [f64], FigureError> {
    tr.channel(name).ok_or_else(|| missing(figure, name))
}

pub(super) fn xy(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt()
}

/// `ddarm figures`: writes every figure into `dir` and prints how each compares with theory.
pub fn run(dir: &Path) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    for f in write_all(dir)? {
        println!("{:<28} {}", f.title, f.file.display());
        for n in &f.notes {
            println!("    {n}");
        }
        for c in &f.checks {
            println!(
                "    check {}: {:.4} against theory {:.4} ± {:.4} ({}): {}",
                c.what,
                c.simulated,
                c.theory,
                c.tolerance,
                c.why,
                if c.holds() { "holds" } else { "OUTSIDE" }
            );
        }
    }
    println!("figures written in {:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}

/// Writes every figure into `dir`.
pub fn write_all(dir: &Path) -> Result<Vec<Figure>, FigureError> {
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Dir {
        path: dir.display().to_string(),
        source,
    })?;
    let mut figs = vec![fig6(dir)?, fig7(dir)?, fig8(dir)?, fig9(dir)?];
    figs.extend(fig10_11(dir)?);
    figs.push(fig13(dir)?);
    figs.push(limit_step(dir)?);
    figs.push(limit_contact(dir)?);
    figs.push(super::figures_contact::limit_rigid(dir)?);
    figs.push(super::figures_coulomb::limit_coulomb(dir)?);
    figs.extend(super::figures_app5::write(dir)?);
    figs.push(super::figures_identify::identification(dir)?);
    Ok(figs)
}

fn fig6(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "Fig. 6";
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    for r in run_world("link2-step")?
        .into_iter()
        .filter(|r| matches!(r.cfg.controller.law, Law::Joint(_)))
    {
        let tr = &r.out.trace;
        let t = tr.time_s();
        let q = ch(tr, chn::Q_RAD.at(0), F)?;
        let ideal = ch(tr, chn::THEORY_Q2_RAD, F)?;
        let q0 = ch(tr, chn::X0_M.y, F)?;
        let case = r.case.clone().unwrap_or_default();
        if let Some(rep) = report::step_report(&r.cfg, tr) {
            let fit = rep.fit.map_or("no fit".into(), |f| {
                format!("fn {:.3} Hz, ζ {:.3}", f.fn_hz, f.zeta)
            });
            notes.push(format!(
                "{case}: simulated {fit} (assigned 2.0 Hz, 0.1); RMS from the ideal {:.1} mrad on a {:.0} mrad step",
                1e3 * rep.rms_from_theory_rad,
                1e3 * rep.step_rad
            ));
        }
        panels.push(Panel::new(
            &format!(
                "{case}: {}",
                r.cfg.description.split(':').next().unwrap_or("")
            ),
            "t (s)",
            "θ2 (rad)",
            vec![
                Series::new("θ0 (commanded step)", Style::Guide, xy(&t, q0)),
                Series::new(
                    if case.ends_with("-improved") {
                        "simulated θ2 (the improved chain, docs/paper.md §9)"
                    } else {
                        "simulated θ2 (paper's sensing chain)"
                    },
                    Style::Sim(0),
                    xy(&t, q),
                ),
                Series::new("ideal: target impedance (28)", Style::Theory, xy(&t, ideal)),
            ],
        ));
    }
    let titles = [
        "ξ = 70 %, the paper's chain",
        "ξ = 50 %, the paper's chain",
        "ξ = 70 %, the improved chain",
        "ξ = 50 %, the improved chain",
    ];
    for (p, r) in panels.iter_mut().zip(titles) {
        p.title = format!("{} — link 2, 3 ms, fn 2 Hz, ζ 0.1", r);
    }
    let file = dir.join("fig06_step.png");
    plot::write_png(
        &file,
        "Fig. 6 — 1-DOF step response against the ideal second-order response",
        2,
        &panels,
    )?;
    Ok(Figure {
        checks: Vec::new(),
        file,
        title: "Fig. 6: 1-DOF step response".into(),
        notes,
    })
}

fn fig7(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "Fig. 7";
    let (r, target) = cartesian_run("compliance", F)?;
    let tr = &r.out.trace;
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    for (axis, c) in [(0usize, "y"), (1, "z")] {
        let tip = ch(tr, chn::TIP_POS_M.axis(axis), F)?;
        let x0 = ch(tr, chn::X0_M.axis(axis), F)?;
        let f_true = ch(tr, chn::FORCE_TRUE_N.axis(axis), F)?;
        let f_est = ch(tr, chn::FORCE_EST_N.axis(axis), F)?;
        let k = target.stiffness_n_m[axis];
        let every = 20;
        let dev: Vec<f64> = tip.iter().zip(x0).map(|(a, b)| a - b).collect();
        // Only while this axis is loaded (the ramp, the hold, and 1 s after the release).
        let t = tr.time_s();
        let windows: Vec<(f64, f64)> = r
            .cfg
            .external
            .iter()
            .filter(|l| l.force_n[axis] != 0.0)
            .map(|l| (l.start_s, l.start_s + l.ramp_s + l.hold_s + 1.0))
            .collect();
        let loaded = |k: usize| windows.iter().any(|(a, b)| t[k] >= *a && t[k] < *b);
        let pts = |f: &[f64]| -> Vec<(f64, f64)> {
            (0..dev.len())
                .filter(|&k| loaded(k))
                .step_by(every)
                .map(|k| (dev[k], f[k]))
                .collect()
        };
        let (lo, hi) = (0..dev.len())
            .filter(|&k| loaded(k))
            .fold((0.0_f64, 0.0_f64), |(a, b), k| {
                (a.min(dev[k]), b.max(dev[k]))
            });
        // Slope of the applied force against deflection, where the load is on.
        let on: Vec<(f64, f64)> = dev
            .iter()
            .zip(f_true)
            .filter(|(_, f)| f.abs() > 0.5)
            .map(|(d, f)| (*d, *f))
            .collect();
        let slope = on.iter().map(|(d, f)| d * f).sum::<f64>()
            / on.iter().map(|(d, _)| d * d).sum::<f64>().max(1e-12);
        let peak = on.iter().fold(0.0_f64, |a, (d, _)| a.max(d.abs()));
        notes.push(format!(
            "{c}: applied force / deflection {slope:.1} N/m (target K {k:.0} N/m); largest deflection {:.1} mm (3.5 N / K = {:.1} mm; the joints' Coulomb friction, up to ~1.6 N at the tip, holds the arm short while the model's compensation fades at low speed)",
            1e3 * peak,
            1e3 * 3.5 / k
        ));
        panels.push(Panel::new(
            &format!("{c} axis: K = {k:.0} N/m"),
            &format!("tip − X0, {c} (m)"),
            &format!("force {c} (N)"),
            vec![
                Series::new("applied (true) force", Style::Points(0), pts(f_true)),
                Series::new("sensorless estimate", Style::Points(1), pts(f_est)),
                Series::new(
                    "theory F = K (X − X0)",
                    Style::Theory,
                    vec![(lo, k * lo), (hi, k * hi)],
                ),
            ],
        ));
    }
    let file = dir.join("fig07_compliance.png");
    plot::write_png(
        &file,
        "Fig. 7 — compliance: reaction force against deflection",
        2,
        &panels,
    )?;
    Ok(Figure {
        checks: Vec::new(),
        file,
        title: "Fig. 7: compliance".into(),
        notes,
    })
}

fn fig8(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "Fig. 8";
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    for (world, label) in [
        ("damped-oscillation", "(a) fy = fz = 1 Hz"),
        ("damped-oscillation-2hz", "(b) fy = 1 Hz, fz = 2 Hz"),
    ] {
        let runs = run_world(world)?;
        let r = runs.first().ok_or_else(|| missing(F, "run"))?;
        let Law::Cartesian(target) = r.cfg.controller.law else {
            return Err(missing(F, "Cartesian law"));
        };
        // The improved chain's case beside the paper's (docs/paper.md §9).
        let improved = runs
            .iter()
            .find(|x| x.case.as_deref() == Some("improved"))
            .ok_or_else(|| missing(F, "the improved case"))?;
        let it = improved.out.trace.time_s();
        let ifits = report::fit_axes(&improved.out.trace);
        // The labelled check beside it: the law fed the plant's true state at 0.25 ms, with
        // the joints' Coulomb friction off in plant and model.
        let check = run_world_with(
            world,
            &Knobs {
                sensing: Some(Sensing::Reference),
                control_period_s: Some(0.00025),
                no_coulomb: true,
                ..Knobs::default()
            },
        )?;
        let rc = check.first().ok_or_else(|| missing(F, "reference run"))?;
        let tr = &r.out.trace;
        let t = tr.time_s();
        let fits = report::fit_axes(tr);
        for (axis, c) in [(0usize, "y"), (1, "z")] {
            let tip = ch(tr, chn::TIP_POS_M.axis(axis), F)?;
            let x0 = ch(tr, chn::X0_M.axis(axis), F)?;
            let dev: Vec<f64> = tip.iter().zip(x0).map(|(a, b)| a - b).collect();
            let a = dev.first().copied().unwrap_or(0.0);
            let (m, b, k) = (
                target.mass_kg[axis],
                target.damping_n_s_m[axis],
                target.stiffness_n_m[axis],
            );
            let theory: Vec<f64> = t
                .iter()
                .map(|&s| released_response(m, b, k, a, s))
                .collect();
            let ct = rc.out.trace.time_s();
            let c_tip = ch(&rc.out.trace, chn::TIP_POS_M.axis(axis), F)?;
            let c_x0 = ch(&rc.out.trace, chn::X0_M.axis(axis), F)?;
            let c_dev: Vec<f64> = c_tip.iter().zip(c_x0).map(|(a, b)| a - b).collect();
            let fn_hz = (k / m).sqrt() / std::f64::consts::TAU;
            let zeta = b / (2.0 * (k * m).sqrt());
            let show = |f: Option<crate::analysis::fit::SecondOrderFit>| {
                f.map_or("no fit".into(), |f| {
                    format!("fn {:.3} Hz, ζ {:.3}", f.fn_hz, f.zeta)
                })
            };
            let (fit, ifit) = (show(fits[axis]), show(ifits[axis]));
            let i_tip = ch(&improved.out.trace, chn::TIP_POS_M.axis(axis), F)?;
            let i_x0 = ch(&improved.out.trace, chn::X0_M.axis(axis), F)?;
            let i_dev: Vec<f64> = i_tip.iter().zip(i_x0).map(|(a, b)| a - b).collect();
            notes.push(format!(
                "{label} {c}: paper chain {fit}, improved chain {ifit}; assigned fn {fn_hz:.3} Hz, ζ {zeta:.3}; RMS from theory {:.2} mm / {:.2} mm",
                1e3 * rms(&dev, &theory),
                1e3 * rms(&i_dev, &theory)
            ));
            panels.push(Panel::new(
                &format!(
                    "{label}: {c} (ξ{c} {:.0} %)",
                    100.0 * m / PAPER_REFERENCE_MASS_KG
                ),
                "t (s)",
                &format!("tip − X0, {c} (m)"),
                vec![
                    Series::new(
                        "simulated (paper's sensing chain)",
                        Style::Sim(axis),
                        xy(&t, &dev),
                    ),
                    Series::new(
                        "simulated (the improved chain)",
                        Style::Sim(3),
                        xy(&it, &i_dev),
                    ),
                    Series::new(
                        "check: true state at 0.25 ms, no Coulomb friction",
                        Style::Sim(2),
                        xy(&ct, &c_dev),
                    ),
                    Series::new(
                        &format!("assigned impedance: {fn_hz:.1} Hz, ζ {zeta:.2}"),
                        Style::Theory,
                        xy(&t, &theory),
                    ),
                ],
            ));
        }
    }
    let file = dir.join("fig08_damped_oscillation.png");
    plot::write_png(
        &file,
        "Fig. 8 — released damped oscillation against the assigned impedance",
        2,
        &panels,
    )?;
    Ok(Figure {
        checks: Vec::new(),
        file,
        title: "Fig. 8: damped oscillation".into(),
        notes,
    })
}

/// `x` through the estimate's own first-order low-pass (sample period `h_s`, cut-off `fc_hz`,
/// 0 = none), started on the first sample.
fn low_pass(x: &[f64], h_s: f64, fc_hz: f64) -> Vec<f64> {
    let mut lp = controllers::estimator::LowPass::new(fc_hz, h_s);
    x.iter().map(|&v| lp.update(v)).collect()
}

fn fig9(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "Fig. 9";
    let (r, target) = cartesian_run("surface", F)?;
    let surface = r.cfg.env.surface.ok_or_else(|| missing(F, "surface"))?;
    let tip_r = r.cfg.env.contact.map_or(0.0, |c| c.tip_radius_m);
    let tr = &r.out.trace;
    let t = tr.time_s();
    let h = r.cfg.record_ns as f64 * 1e-9;
    let fc = r.cfg.controller.force_cutoff_hz;
    let x0y = ch(tr, chn::X0_M.y, F)?;
    let x0z = ch(tr, chn::X0_M.z, F)?;
    let kz = target.stiffness_n_m[1];
    let z_contact = surface.height_m + tip_r;
    // Kz × depth, plus what the controller's friction-model error pushes with (zero on a
    // perfect model): analysis::theory::friction_error_force.
    let pushed = friction_error_force(&r.cfg, tr).ok_or_else(|| missing(F, "two links"))?;
    let fz_theory: Vec<f64> = x0z
        .iter()
        .zip(&pushed)
        .map(|(z, e)| kz * (z_contact - z).max(0.0) + e[1])
        .collect();
    let fy_theory: Vec<f64> = (0..t.len())
        .map(|k| {
            let v = if k + 1 < t.len() {
                x0y[k + 1] - x0y[k]
            } else {
                0.0
            };
            -surface.friction
                * fz_theory[k]
                * if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                }
        })
        .collect();
    // From 1 s on: the first instants (the tip settling onto the surface) would set the scale.
    let from = t.iter().position(|&s| s >= 1.0).unwrap_or(0);
    let after = |x: &[f64]| -> Vec<(f64, f64)> { xy(&t[from..], &x[from..]) };
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    let mut checks = Vec::new();
    for (axis, c, theory, label) in [
        (
            1,
            "z",
            &fz_theory,
            "theory F_z = K_z × depth + the model's friction error",
        ),
        (0, "y", &fy_theory, "theory F_y = −μ F_z (sliding)"),
    ] {
        let truth = ch(tr, chn::FORCE_TRUE_N.axis(axis), F)?;
        let est = ch(tr, chn::FORCE_EST_N.axis(axis), F)?;
        let truth_lp = low_pass(truth, h, fc);
        let moving: Vec<usize> = (0..t.len())
            .filter(|&k| {
                t[k] > r.cfg.controller.path.move_start_s + 1.0
                    && t[k]
                        < r.cfg.controller.path.move_start_s + r.cfg.controller.path.move_duration_s
            })
            .collect();
        let mean =
            |x: &[f64]| moving.iter().map(|&k| x[k]).sum::<f64>() / moving.len().max(1) as f64;
        notes.push(format!(
            "F{c} while sliding: true mean {:.4} N, estimate mean {:.4} N, theory {:.4} N",
            mean(truth),
            mean(est),
            mean(theory)
        ));
        if axis == 1 {
            checks.push(Check {
                what: "mean normal force while sliding (N)".into(),
                simulated: mean(truth),
                theory: mean(theory),
                tolerance: 0.05 * mean(theory).abs(),
                why: "5 %: Kz × depth holds within it on a perfect model (tests/surface.rs)",
            });
        }
        panels.push(Panel::new(
            &format!("contact force {c}"),
            "t (s)",
            &format!("F{c} (N)"),
            vec![
                Series::new(
                    &format!("true, through the estimate's {fc:.0} Hz low-pass"),
                    Style::Sim(0),
                    after(&truth_lp),
                ),
                Series::new("sensorless estimate", Style::Sim(1), after(est)),
                Series::new(label, Style::Theory, after(theory)),
            ],
        ));
    }
    let file = dir.join("fig09_surface.png");
    plot::write_png(
        &file,
        "Fig. 9 — flat-surface following: contact force against K × depth and μN",
        2,
        &panels,
    )?;
    Ok(Figure {
        checks,
        file,
        title: "Fig. 9: flat surface".into(),
        notes,
    })
}

fn fig10_11(dir: &Path) -> Result<Vec<Figure>, FigureError> {
    const F: &str = "Figs. 10–11";
    let runs = run_world("obstacle")?;
    let r = runs.first().ok_or_else(|| missing(F, "run"))?;
    let tr = &r.out.trace;
    let t = tr.time_s();
    let (ty, tz) = (ch(tr, chn::TIP_POS_M.y, F)?, ch(tr, chn::TIP_POS_M.z, F)?);
    let (xy0, xz0) = (ch(tr, chn::X0_M.y, F)?, ch(tr, chn::X0_M.z, F)?);
    let (ry, rz) = (
        ch(tr, chn::SURFACE_PATH_M.y, F)?,
        ch(tr, chn::SURFACE_PATH_M.z, F)?,
    );
    let (lo, hi) = ty
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(*y), b.max(*y))
        });
    let traced: Vec<(f64, f64)> = (0..=400)
        .filter_map(|i| {
            let y = lo + (hi - lo) * f64::from(i) / 400.0;
            traced_height(&r.cfg, y).map(|z| (y, z))
        })
        .collect();
    let normal = ch(tr, chn::CONTACT_NORMAL_N, F)?;
    let est_y = ch(tr, chn::FORCE_EST_N.y, F)?;
    let est_z = ch(tr, chn::FORCE_EST_N.z, F)?;
    let est_mag: Vec<f64> = est_y.iter().zip(est_z).map(|(a, b)| a.hypot(*b)).collect();
    let from = t.iter().position(|&s| s >= 0.5).unwrap_or(0);
    let rep = report::contact_report(&r.cfg, &r.out).ok_or_else(|| missing(F, "contact"))?;
    let dec = |a: &[f64], b: &[f64]| decimate(a, b, 10);
    let mut path = Panel::new(
        "tip path over the bump (no re-planning: X0 is a straight line)",
        "y (m)",
        "z (m)",
        vec![
            Series::new("X0 (commanded)", Style::Guide, dec(xy0, xz0)),
            Series::new("simulated tip centre", Style::Sim(0), dec(ty, tz)),
            Series::new(
                "theory: tip centre resting on surface and bump",
                Style::Theory,
                traced.clone(),
            ),
        ],
    );
    path.equal_axes = true;
    let h = r.cfg.record_ns as f64 * 1e-9;
    let forces = Panel::new(
        "normal contact force",
        "t (s)",
        "N (N)",
        vec![
            Series::new(
                "true normal force, through the estimate's low-pass",
                Style::Sim(0),
                xy(
                    &t[from..],
                    &low_pass(normal, h, r.cfg.controller.force_cutoff_hz)[from..],
                ),
            ),
            Series::new(
                "sensorless estimate |F|",
                Style::Sim(1),
                xy(&t[from..], &est_mag[from..]),
            ),
        ],
    );
    let f10 = dir.join("fig10_obstacle.png");
    plot::write_png(
        &f10,
        "Fig. 10 — climbing a semicircular obstacle",
        2,
        &[path, forces],
    )?;
    let shape = shape_panel(dec(ty, tz), decimate(ry, rz, 5), &traced, (lo, hi));
    let f11 = dir.join("fig11_shape.png");
    plot::write_png(
        &f11,
        "Fig. 11 — the obstacle's shape recovered without a force sensor",
        1,
        &[shape],
    )?;
    Ok(vec![
        Figure {
            checks: vec![Check {
                what: "tip rise over the bump (m)".into(),
                simulated: rep.max_tip_rise_m,
                theory: r.cfg.env.obstacle.map_or(f64::NAN, |o| o.radius_m),
                tolerance: 1e-3,
                why: "contact penetration and Rapier's allowed error: under 1 mm",
            }],
            file: f10,
            title: "Fig. 10: obstacle".into(),
            notes: vec![format!(
                "tip rose {:.1} mm over the bump; longest contact gap {:.3} s; peak normal force on the bump {:.1} N",
                1e3 * rep.max_tip_rise_m,
                rep.longest_gap_s,
                rep.peak_bump_force_n
            )],
        },
        Figure {
            checks: vec![Check {
                what: "(31)'s RMS from the tip path, against what it leaves out of (11) (m)".into(),
                simulated: rep.recovered_vs_tip_rms_m,
                theory: impedance_terms_rms_m(&r.cfg, tr).unwrap_or(f64::NAN),
                tolerance: 3e-3,
                why: "the encoders' forward kinematics alone are within 3 mm (tests/obstacle.rs)",
            }],
            file: f11,
            title: "Fig. 11: recovered shape".into(),
            notes: vec![format!(
                "recovered path: RMS {:.2} mm from the true tip path, {:.2} mm (vertical) from the traced surface",
                1e3 * rep.recovered_vs_tip_rms_m,
                1e3 * rep.recovered_vs_surface_rms_m
            )],
        },
    ])
}

/// Every `every`-th (a, b) pair.
fn decimate(a: &[f64], b: &[f64], every: usize) -> Vec<(f64, f64)> {
    a.iter()
        .zip(b)
        .step_by(every)
        .map(|(x, y)| (*x, *y))
        .collect()
}

/// Fig. 11's panel: the true tip path, the recovered points and the traced surface, framed on
/// the stroke `y_range`.
fn shape_panel(
    tip: Vec<(f64, f64)>,
    recovered: Vec<(f64, f64)>,
    traced: &[(f64, f64)],
    (lo, hi): (f64, f64),
) -> Panel {
    let mut shape = Panel::new(
        "surface shape recovered from the force estimate (29)–(31)",
        "y (m)",
        "z (m)",
        vec![
            Series::new("true tip centre", Style::Sim(0), tip),
            Series::new(
                "recovered by the paper's (31), X0 + F/K, in contact",
                Style::Points(1),
                recovered,
            ),
            Series::new("theory: the traced surface", Style::Theory, traced.to_vec()),
        ],
    );
    let (zl, zh) = traced
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, z)| {
            (a.min(*z), b.max(*z))
        });
    shape.range = Some(((lo - 0.01, hi + 0.01), (zl - 0.03, zh + 0.03)));
    shape.equal_axes = true;
    shape
}

fn fig13(dir: &Path) -> Result<Figure, FigureError> {
    const F: &str = "Fig. 13";
    let runs = run_world("collision")?;
    let mut series = Vec::new();
    let mut notes = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        let pd = r.cfg.env.pendulum.ok_or_else(|| missing(F, "pendulum"))?;
        let rep =
            report::collision_report(&r.cfg, &r.out).ok_or_else(|| missing(F, "collision"))?;
        let tr = &r.out.trace;
        let t = tr.time_s();
        let angle = ch(tr, chn::PENDULUM_ANGLE_RAD, F)?;
        let (m, l) = (pd.bob_mass_kg, pd.rod_length_m);
        let i_pivot = pd.pivot_inertia_kgm2();
        let w = (m * r.cfg.plant.gravity_m_s2 * l / i_pivot).sqrt();
        let rate0 = rep.predicted_n_s * l / i_pivot;
        let tc = 0.5 * (rep.contact_s + rep.separation_s);
        // The swing's sign is the way the pad pushed the bob: that of the largest angle.
        let sign = angle
            .iter()
            .fold(0.0_f64, |a, v| if v.abs() > a.abs() { *v } else { a })
            .signum();
        let theory: Vec<(f64, f64)> = t
            .iter()
            .filter(|&&s| s >= tc && s <= tc + std::f64::consts::PI / w)
            .map(|&s| (s, sign * rate0 / w * (w * (s - tc)).sin()))
            .collect();
        let case = r.case.clone().unwrap_or_default();
        notes.push(format!(
            "{case}: peak swing {:.4} rad, theory {:.4} rad (apparent mass {:.2} kg, momentum ratio {:.2})",
            rep.peak_swing_rad,
            rate0 / w,
            rep.apparent_mass_kg,
            rep.momentum_n_s / rep.predicted_n_s
        ));
        series.push(Series::new(
            &format!("simulated: {case}"),
            Style::Sim(i),
            xy(&t, angle),
        ));
        series.push(Series::new(
            &format!("theory: {case} (m_a {:.2} kg)", rep.apparent_mass_kg),
            Style::TheoryOf(i),
            theory,
        ));
    }
    let panel = Panel::new(
        "pendulum angle after the impact: the paper's chain, the improved chain, the force-sensor bound, the arm's own inertia (theory: the first swing)",
        "t (s)",
        "pendulum angle (rad)",
        series,
    );
    let file = dir.join("fig13_collision.png");
    plot::write_png(
        &file,
        "Fig. 13 — collision with a free pendulum",
        1,
        &[panel],
    )?;
    Ok(Figure {
        checks: Vec::new(),
        file,
        title: "Fig. 13: collision".into(),
        notes,
    })
}

/// The overrides the case `name` of the world file at `path` runs with: the limit figures take
/// each chain from the world's own cases, so that they draw what the worlds run.
pub(super) fn case_sets(
    path: &Path,
    name: &str,
    figure: &'static str,
) -> Result<Vec<String>, FigureError> {
    crate::input::World::load_cases(path, &[])?
        .into_iter()
        .find_map(|w| w.case.filter(|c| c.name == name).map(|c| c.set))
        .ok_or_else(|| missing(figure, name))
}

/// A chain's overrides with the true tip force fed to its force law: the limit figures' bound.
pub(super) fn with_force_sensor(sets: &[String]) -> Vec<String> {
    let mut out = sets.to_vec();
    out.push("controller.sensing='force-sensor'".into());
    out
}

/// Where the limit lies for the 1-DOF step: the realised ζ over ξ × control period, for the
/// paper's chain and the improved one, with ζ_eff of the paper chain's lag drawn over it.
fn limit_step(dir: &Path) -> Result<Figure, FigureError> {
    use rayon::prelude::*;
    const F: &str = "limit: 1-DOF step";
    let xis = [30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0];
    // Periods with a whole number of 250 µs physics steps (at 1 ms the improved chain's
    // 1.318 ms output delay spans more than one period).
    let periods = [(0.001, 4), (0.002, 8), (0.003, 12), (0.005, 20)];
    let path = crate::input::World::resolve("link2-step")?;
    // The improved chain as the world's `xi70-improved` case sets it (its target is the file's).
    let improved = case_sets(&path, "xi70-improved", F)?;
    let mut jobs = Vec::new();
    for (pi, &(t, steps)) in periods.iter().enumerate() {
        for &xi in &xis {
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
    let results: Vec<Result<(usize, f64, usize, f64, RunConfig), FigureError>> = jobs
        .par_iter()
        .map(|(pi, xi, chain, sets)| {
            let case = Experiment::base(&path, sets, &Knobs::default())?;
            let out = case.simulate()?;
            let zeta = report::step_report(&case.cfg, &out.trace)
                .and_then(|r| r.fit)
                .map_or(f64::NAN, |f| f.zeta);
            Ok((*pi, *xi, *chain, zeta, case.cfg))
        })
        .collect();
    let mut series = Vec::new();
    let mut notes = Vec::new();
    let mut rows = Vec::new();
    for r in results {
        rows.push(r?);
    }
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
fn limit_contact(dir: &Path) -> Result<Figure, FigureError> {
    use rayon::prelude::*;
    const F: &str = "limit: contact";
    let path = crate::input::World::resolve("obstacle")?;
    let improved = case_sets(&path, "improved", F)?;
    let mut alone = improved.clone();
    alone.push("controller.fallback.enabled=false".into());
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn released_starts_at_rest_and_decays_by_the_logarithmic_decrement() {
        let (m, k, zeta): (f64, f64, f64) = (0.945, 37.3, 0.1);
        let b = 2.0 * zeta * (k * m).sqrt();
        let a = 0.03;
        assert!((released_response(m, b, k, a, 0.0) - a).abs() < 1e-15);
        let h = 1e-6;
        assert!(
            ((released_response(m, b, k, a, h) - released_response(m, b, k, a, 0.0)) / h).abs()
                < 1e-3
        );
        // One damped period later the amplitude has shrunk by exp(−2πζ/√(1−ζ²)).
        let wn = (k / m).sqrt();
        let td = std::f64::consts::TAU / (wn * (1.0 - zeta * zeta).sqrt());
        let ratio = released_response(m, b, k, a, td) / a;
        let want = (-std::f64::consts::TAU * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((ratio - want).abs() < 1e-12, "{ratio} vs {want}");
    }

    #[test]
    fn low_pass_settles_on_a_step_with_its_time_constant() {
        let h = 1e-3;
        let x = vec![1.0; 2000];
        let mut step = x.clone();
        step[0] = 0.0;
        let y = low_pass(&step, h, 20.0);
        // After one time constant 1/(2π·20) s ≈ 8 ms: 1 − e⁻¹ of the way.
        let k = (1.0 / (std::f64::consts::TAU * 20.0) / h).round() as usize;
        assert!((y[k] - (1.0 - (-1.0f64).exp())).abs() < 0.03, "{}", y[k]);
        assert!((y[1999] - 1.0).abs() < 1e-9);
        assert_eq!(low_pass(&x, h, 0.0), x);
    }
}
