//! `limit_rigid.png`, written by `figures`: where inertia shaping can hold a rigid surface.
//!
//! Theory. Pressed on a rigid surface, the tip does not move along the normal n, so the surface
//! takes whatever the motors push with: F_k = −u_k (n-components; Λ_n the arm's own tip inertia
//! along n, Λ = J⁻ᵀ I J⁻¹). Inertia shaping by a measured force, read a whole number d ≥ 1 of
//! periods late, commands u_k = (Λ_n/M_n) (F_{k−d} − K e − B ė) − F_{k−d}, so
//!
//!   F_k = −(Λ_n/M_n − 1) F_{k−d} + (Λ_n/M_n) K e,
//!
//! whose fixed point is F = K e (the target's press) and whose roots z^d = −(Λ_n/M_n − 1) lie
//! inside the unit circle only while Λ_n/M_n − 1 < 1:
//!
//!   M_n > Λ_n / 2,   i.e. ξ > Λ_n / (2 · m_ref) for a target given as a ratio ξ of m_ref,
//!
//! whatever the period and the delay, and with a perfect force sensor too. Below it the force
//! grows from period to period until the tip leaves the surface: chatter and bounces. The
//! threshold moves with the pose; along the `surface` world's stroke Λ_z is 3.1–5.4 kg, so
//! ξ_crit is 33–57 % of 4.727 kg — the paper's ξz = 5 % is an order of magnitude below it.
//!
//! The figure: the `surface` world over ξ (both axes) — inertia shaping alone, sensorless and
//! fed a force sensor (the improved chain with its fallback off: the law's own limit), the
//! improved chain as it runs (its fallback to the paper's law in a held contact on), and the
//! paper's acceleration feedback — each as its mean normal force over the target's press
//! Kz × depth (1 = the assigned contact; a run that faults is drawn at the top), with ξ_crit's
//! range along the stroke.

use super::figure::{
    case_sets, missing, sweep_base, with_force_sensor, Check, Figure, FigureError,
};
use crate::analysis::contact::{press_ratio, xi_crit_range};
use crate::experiment::Experiment;
use crate::output::plot::{self, Panel, Series, Style};
use crate::params::{Knobs, PAPER_REFERENCE_MASS_KG};
use std::path::Path;

const F: &str = "limit: rigid contact";

/// One run: chain index, ξ %, press ratio (None: faulted).
type Row = (usize, f64, Option<f64>);

pub(super) fn limit_rigid(dir: &Path) -> Result<Figure, FigureError> {
    let path = crate::input::World::resolve("surface")?;
    let chains = rigid_chains(&path)?;
    // Λ is the controller's model's along the world's stroke: no target enters it.
    let (lo, hi) = xi_crit_range(
        &Experiment::base(&path, &[], &Knobs::default())?.cfg,
        PAPER_REFERENCE_MASS_KG,
    )
    .ok_or_else(|| missing(F, "the surface's stroke"))?;
    let xis = [10.0, 20.0, 30.0, 40.0, 45.0, 50.0, 55.0, 60.0, 70.0, 80.0];
    let jobs: Vec<(usize, f64, Vec<String>)> = chains
        .iter()
        .enumerate()
        .flat_map(|(ci, (_, sets))| xis.map(|xi| (ci, xi, with_xi(sets, xi))))
        .collect();
    let rows: Vec<Row> = sweep_base(
        &path,
        &jobs,
        |j| &j.2,
        |(ci, xi, _), case, out| (*ci, *xi, press_ratio(&case.cfg, &out)),
    )?;
    const TOP: f64 = 3.0; // log10 of the ratio; a fault is drawn here
    let mut series = Vec::new();
    let mut notes = vec![format!(
        "ξ_crit = Λz / (2 · 4.727 kg) along the stroke: {:.0}–{:.0} % (inertia shaping holds a rigid surface only above it)",
        100.0 * lo,
        100.0 * hi
    )];
    let mut checks = Vec::new();
    for (ci, (label, _)) in chains.iter().enumerate() {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.0 == ci)
            .map(|r| (r.1, r.2.map_or(TOP, |v| v.max(1e-3).log10().min(TOP))))
            .collect();
        notes.push(format!(
            "{label}: mean normal / Kz × depth {} at ξ {} %",
            rows.iter()
                .filter(|r| r.0 == ci)
                .map(|r| r.2.map_or("fault".into(), |v| format!("{v:.2}")))
                .collect::<Vec<_>>()
                .join(" "),
            xis.map(|x| format!("{x:.0}")).join(" ")
        ));
        if ci == 2 {
            // The bound's two sides: well below ξ_crit the press runs away, well above it holds.
            let at = |xi: f64| {
                rows.iter()
                    .find(|r| r.0 == ci && r.1 == xi)
                    .and_then(|r| r.2)
            };
            let below = at(20.0).unwrap_or(f64::INFINITY);
            let above = at(70.0).unwrap_or(f64::INFINITY);
            checks.push(Check {
                what: "force sensor, ξ 70 % (above ξ_crit): mean normal / Kz × depth".into(),
                simulated: above,
                theory: 1.0,
                tolerance: 0.25,
                why: "Kz × depth plus the identified friction's push and the sliding's share (tests/surface.rs: ≈ 10 %), doubled",
            });
            notes.push(format!(
                "force sensor at ξ 20 % (below ξ_crit): mean normal {below:.1} × the target's press"
            ));
        }
        if ci == 3 {
            // The fallback: the target's press at every ξ, below ξ_crit too.
            let worst = rows
                .iter()
                .filter(|r| r.0 == ci)
                .map(|r| r.2.unwrap_or(f64::INFINITY))
                .fold(1.0_f64, |a, v| {
                    if (v - 1.0).abs() > (a - 1.0).abs() {
                        v
                    } else {
                        a
                    }
                });
            checks.push(Check {
                what: "improved chain, the ξ farthest from the target's press: mean normal / Kz × depth".into(),
                simulated: worst,
                theory: 1.0,
                tolerance: 0.25,
                why: "Kz × depth plus the identified friction's push and the sliding's share (tests/surface.rs: ≈ 10 %), doubled",
            });
        }
        let style = if ci == 0 {
            Style::Sim(ci)
        } else {
            Style::Points(ci)
        };
        series.push(Series::new(label, style, pts));
    }
    for (x, name) in [(lo, "ξ_crit along the stroke, lowest"), (hi, "highest")] {
        series.push(Series::new(
            name,
            Style::Guide,
            vec![(100.0 * x, -1.0), (100.0 * x, TOP)],
        ));
    }
    series.push(Series::new(
        "the target's press (ratio 1)",
        Style::Theory,
        vec![(5.0, 0.0), (85.0, 0.0)],
    ));
    let mut panel = Panel::new(
        "surface (rigid): mean normal force over Kz × depth against ξ (both axes; top = fault)",
        "ξ, % of 4.727 kg",
        "log10 (mean normal force / Kz × depth)",
        series,
    );
    panel.range = Some(((5.0, 85.0), (-1.0, TOP + 0.1)));
    let file = dir.join("limit_rigid.png");
    plot::write_png(
        &file,
        "Where the limit lies on a rigid surface: inertia shaping needs M > Λ/2",
        1,
        &[panel],
    )?;
    Ok(Figure {
        checks,
        file,
        title: F.into(),
        notes,
    })
}

/// The four chains of the figure, (label, overrides), each taken from the world's own cases.
fn rigid_chains(path: &Path) -> Result<[(&'static str, Vec<String>); 4], FigureError> {
    let improved = case_sets(path, "improved", F)?;
    let mut alone = improved.clone();
    // Without the fallback its held-contact window has nothing to act in: off too.
    alone.push("controller.fallback.enabled=false".into());
    alone.push("estimator.force_window_s=0".into());
    let sensor = with_force_sensor(&alone);
    Ok([
        ("paper chain", case_sets(path, "paper", F)?),
        ("inertia shaping alone, sensorless", alone),
        ("inertia shaping alone, force sensor (bound)", sensor),
        ("improved chain (falls back in a held contact)", improved),
    ])
}

/// `sets` with the surface's target at ξ % on both axes (fn 1 Hz, ζ 0.5, as the world's).
fn with_xi(sets: &[String], xi: f64) -> Vec<String> {
    let mut sets = sets.to_vec();
    sets.push(format!("controller.target={{mode='ratio',reference_mass_kg={PAPER_REFERENCE_MASS_KG},xi_pct=[{xi:.1},{xi:.1}],fn_hz=[1.0,1.0],zeta=[0.5,0.5]}}"));
    sets
}
