//! The paper's figures, each with its ideal or theoretical curve: Figs. 6–11 and 13
//! (the table in [`super`]).

use super::figure::*;
use crate::analysis::report;
use crate::analysis::theory::{
    friction_error_force, impedance_terms_rms_m, released_response, traced_height,
};
use crate::channels::{self as chn};
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::{Knobs, Sensing, PAPER_REFERENCE_MASS_KG};
use controllers::Law;

pub(super) fn fig6(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "Fig. 6";
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    for r in run_world(d, "link2-step", F)?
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

pub(super) fn fig7(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "Fig. 7";
    let (r, target) = cartesian_run(d, "compliance", F)?;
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

pub(super) fn fig8(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "Fig. 8";
    let mut panels = Vec::new();
    let mut notes = Vec::new();
    for (world, label) in [
        ("damped-oscillation", "(a) fy = fz = 1 Hz"),
        ("damped-oscillation-2hz", "(b) fy = 1 Hz, fz = 2 Hz"),
    ] {
        let runs = run_world(d, world, F)?;
        let r = runs.first().ok_or_else(|| missing(F, "run"))?;
        let Law::Cartesian(target) = r.cfg.controller.law else {
            return Err(missing(F, "Cartesian law"));
        };
        // The improved chain's case beside the paper's (docs/paper.md §9).
        let improved = find_case(&runs, "improved", F)?;
        let it = improved.out.trace.time_s();
        let ifits = report::fit_axes(&improved.out.trace);
        // The labelled check beside it: the law fed the plant's true state at 0.25 ms, with
        // the joints' Coulomb friction off in plant and model.
        let check = run_world_with(
            d,
            world,
            F,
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

pub(super) fn fig9(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "Fig. 9";
    let (r, target) = cartesian_run(d, "surface", F)?;
    let surface = r.cfg.env.surface.ok_or_else(|| missing(F, "surface"))?;
    let tip_r = r.cfg.env.contact.map_or(0.0, |c| c.tip_radius_m);
    let tr = &r.out.trace;
    let t = tr.time_s();
    let h = r.cfg.record_ns as f64 * 1e-9;
    let fc = r.cfg.controller.control.force_cutoff_hz;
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

pub(super) fn fig10_11(d: &Drawing<'_>) -> Result<Vec<Figure>, FigureError> {
    let dir = d.dir;
    const F: &str = "Figs. 10–11";
    let runs = run_world(d, "obstacle", F)?;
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
                    &low_pass(normal, h, r.cfg.controller.control.force_cutoff_hz)[from..],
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

pub(super) fn fig13(d: &Drawing<'_>) -> Result<Figure, FigureError> {
    let dir = d.dir;
    const F: &str = "Fig. 13";
    let runs = run_world(d, "collision", F)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::theory::released_response;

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
