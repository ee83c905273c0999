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

mod app5;
mod coulomb;
mod figure;
mod identification;
mod limits;
mod paper;
mod rigid;

pub use figure::{Check, Figure, FigureError};
use std::path::Path;

/// Writes every figure into `dir`.
pub fn write_all(dir: &Path) -> Result<Vec<Figure>, FigureError> {
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Dir {
        path: dir.display().to_string(),
        source,
    })?;
    let mut figs = vec![
        paper::fig6(dir)?,
        paper::fig7(dir)?,
        paper::fig8(dir)?,
        paper::fig9(dir)?,
    ];
    figs.extend(paper::fig10_11(dir)?);
    figs.push(paper::fig13(dir)?);
    figs.push(limits::limit_step(dir)?);
    figs.push(limits::limit_contact(dir)?);
    figs.push(rigid::limit_rigid(dir)?);
    figs.push(coulomb::limit_coulomb(dir)?);
    figs.extend(app5::write(dir)?);
    figs.push(identification::identification(dir)?);
    Ok(figs)
}
