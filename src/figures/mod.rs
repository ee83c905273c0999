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
//! | chain-identification | `panda-identify`, `ur5-identify`, `dd3-identify` (`identify` on each) | base parameters against the plant's with their intervals; a validation run's window-mean torque, identified model and prior | the plant's values (the bounds: 1 % on the sharp parameters, 1 % RMS on the validation torque) |
//! | detection | `panda-detection` ([`crate::detection_study`]): each residual calibrated on 3 seeds of varied free motion, judged on 6 others (30 min) and 48 strikes (tip, forearm, upper arm; 0.05–0.5 m/s; 0.5 and 2 kg) | false alarms per hour, detection rate, delay (median, 95th percentile), and the 95th-percentile delay against false alarms, over a scale of the thresholds | none; the checks are the study's claims (the calibration reproduces the world's thresholds, the improved residual's no higher than the paper's, no false alarm at × 1, every strike the paper's detects detected no later, isolation ≥ 90 %) |
//! | limit, rigid | `surface` over ξ: paper chain, improved chain, improved law with a force sensor | mean normal force / Kz × depth | M > Λ/2 ([`crate::analysis::contact`]) |
//!
//! The theory of Fig. 13 is the momentum [`crate::analysis::report::collision_report`] predicts from the
//! apparent mass at the tip, handed over at mid-contact: θ(t) = θ̇₀/ω · sin ω(t − t_c),
//! θ̇₀ = p L / I_pivot, ω = √(m g L / I_pivot).

mod app5;
mod chain_identification;
mod coulomb;
pub mod detection;
mod figure;
mod identification;
mod limits;
mod paper;
mod rigid;

pub use figure::{Check, Drawing, Figure, FigureError};
use std::path::Path;

/// One entry of [`FIGURES`]: how a figure (or a pair) is drawn.
type Draw = fn(&Drawing<'_>) -> Result<Vec<Figure>, FigureError>;

/// Every figure `figures` draws, in order: its name (`--only`), whether it draws the cases of
/// its worlds (so that `--case` applies to it; the others sweep a grid or identify), and how.
pub const FIGURES: [(&str, bool, Draw); 16] = [
    ("fig6", true, |d| Ok(vec![paper::fig6(d)?])),
    ("fig7", true, |d| Ok(vec![paper::fig7(d)?])),
    ("fig8", true, |d| Ok(vec![paper::fig8(d)?])),
    ("fig9", true, |d| Ok(vec![paper::fig9(d)?])),
    ("fig10-11", true, paper::fig10_11),
    ("fig13", true, |d| Ok(vec![paper::fig13(d)?])),
    ("limit-step", false, |d| {
        Ok(vec![limits::limit_step(d.dir)?])
    }),
    ("limit-contact", false, |d| {
        Ok(vec![limits::limit_contact(d.dir)?])
    }),
    ("limit-rigid", false, |d| {
        Ok(vec![rigid::limit_rigid(d.dir)?])
    }),
    ("limit-coulomb", false, |d| {
        Ok(vec![coulomb::limit_coulomb(d.dir)?])
    }),
    ("trajectory", true, |d| Ok(vec![app5::trajectory(d)?])),
    ("controllable-space", false, |d| {
        Ok(vec![app5::controllable_space(d.dir)?])
    }),
    ("least-energy", true, |d| Ok(vec![app5::least_energy(d)?])),
    ("identification", false, |d| {
        Ok(vec![identification::identification(d.dir)?])
    }),
    ("chain-identification", false, |d| {
        Ok(vec![chain_identification::chain_identification(d.dir)?])
    }),
    ("detection", false, |d| {
        Ok(vec![detection::detection(d.dir)?])
    }),
];

/// Writes every figure into `dir`.
pub fn write_all(dir: &Path) -> Result<Vec<Figure>, FigureError> {
    write(dir, &[], &[])
}

/// Writes the figures named in `only` (all when empty) into `dir`, running only the cases named
/// in `cases` (all when empty). An unknown figure, a case none of the chosen figures' worlds
/// has, or `--case` on a figure that draws no cases is refused before anything runs.
pub fn write(dir: &Path, only: &[String], cases: &[String]) -> Result<Vec<Figure>, FigureError> {
    let names: Vec<&str> = FIGURES.iter().map(|f| f.0).collect();
    if let Some(bad) = only.iter().find(|o| !names.contains(&o.as_str())) {
        return Err(FigureError::Select(format!(
            "--only: no figure `{bad}`; the figures: {}",
            names.join(", ")
        )));
    }
    let chosen: Vec<_> = FIGURES
        .iter()
        .filter(|f| only.is_empty() || only.iter().any(|o| o == f.0))
        .collect();
    if !cases.is_empty() {
        check_cases(&chosen, cases)?;
    }
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Dir {
        path: dir.display().to_string(),
        source,
    })?;
    let d = Drawing { dir, cases };
    let mut figs = Vec::new();
    for (_, _, draw) in chosen {
        figs.extend(draw(&d)?);
    }
    Ok(figs)
}

/// `--case` applies only to figures that draw cases, and each name must be a case of one of
/// the chosen figures' worlds.
fn check_cases(chosen: &[&(&str, bool, Draw)], cases: &[String]) -> Result<(), FigureError> {
    if let Some(f) = chosen.iter().find(|f| !f.1) {
        return Err(FigureError::Select(format!(
            "--case: `{}` sweeps a grid or identifies and draws no world's cases; choose the figures that do with --only ({})",
            f.0,
            FIGURES.iter().filter(|f| f.1).map(|f| f.0).collect::<Vec<_>>().join(", ")
        )));
    }
    let mut known: Vec<String> = Vec::new();
    for f in chosen {
        for w in WORLDS.iter().filter(|w| w.0 == f.0).flat_map(|w| w.1) {
            for c in crate::experiment::Experiment::case_names(w)? {
                if !known.contains(&c) {
                    known.push(c);
                }
            }
        }
    }
    match cases.iter().find(|c| !known.contains(c)) {
        Some(bad) if known.is_empty() => Err(FigureError::Select(format!(
            "--case: no case `{bad}`: the chosen figures' worlds have no [[case]]; leave --case out"
        ))),
        Some(bad) => Err(FigureError::Select(format!(
            "--case: no case `{bad}` in the chosen figures' worlds; their cases: {}",
            known.join(", ")
        ))),
        None => Ok(()),
    }
}

/// The worlds whose cases each case-drawing figure runs.
const WORLDS: [(&str, &[&str]); 8] = [
    ("fig6", &["link2-step"]),
    ("fig7", &["compliance"]),
    ("fig8", &["damped-oscillation", "damped-oscillation-2hz"]),
    ("fig9", &["surface"]),
    ("fig10-11", &["obstacle"]),
    ("fig13", &["collision"]),
    ("trajectory", &["trajectory"]),
    ("least-energy", &["least-energy"]),
];
