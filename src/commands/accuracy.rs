//! `ddarm accuracy --world NAME [--out-dir DIR] [--duration S] [--halvings K]`: the world's
//! plant integrated open loop over a grid of physics steps and solver substeps
//! ([`ddarm::accuracy`]), passive and under the world's own torque sequence, written for
//! `tests/xcheck/accuracy.py` (MuJoCo's integrators on the same arm, the converged reference,
//! the figure): `DIR/arm.urdf`, `DIR/sequence.csv`, `DIR/rapier.csv`.

use super::{export, Common};
use anyhow::{bail, Context};
use ddarm::accuracy::{curve, recorded_torques, Point, Sequence};
use ddarm::experiment::Experiment;
use ddarm::output::write_whole;
use std::fmt::Write as _;
use std::path::Path;

/// Rapier solver substep counts on the curve.
const SUBSTEPS: [usize; 3] = [1, 2, 4];
/// Holds between samples of q (10 ms at a 2 ms control period).
const SAMPLE_EVERY: usize = 5;

/// `ddarm accuracy`.
pub fn run(common: &Common, out_dir: &Path, halvings: u32) -> anyhow::Result<()> {
    let Some(name) = common.world.clone() else {
        bail!("accuracy needs a world: `ddarm accuracy --world trajectory` (one per arm: trajectory, ur5-trajectory, panda-collision)");
    };
    if halvings > 10 {
        bail!("--halvings {halvings}: at most 10 (the control period / 1024)");
    }
    let duration_s = common.knobs.duration_s.unwrap_or(10.0);
    let mut knobs = common.knobs.clone();
    knobs.duration_s = Some(duration_s);
    let case = Experiment::first(&name, &common.sets, &knobs)?;
    knobs.no_coulomb = true;
    let dry = Experiment::first(&name, &common.sets, &knobs)?;
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("{}: cannot create the folder", out_dir.display()))?;
    let dry_common = Common {
        knobs: knobs.clone(),
        world: Some(name.clone()),
        ..common.clone()
    };
    export::run(&dry_common, &out_dir.join("arm.urdf"), None)?;
    let seq = recorded_torques(&case)?;
    let points = curve(
        &dry,
        &seq,
        halvings,
        &SUBSTEPS,
        case.cfg.duration_ns,
        SAMPLE_EVERY,
    )?;
    let seq_path = out_dir.join("sequence.csv");
    write_whole(&seq_path, sequence_csv(&seq).as_bytes())
        .with_context(|| format!("{}: cannot write", seq_path.display()))?;
    let rapier_path = out_dir.join("rapier.csv");
    write_whole(&rapier_path, points_csv(&points).as_bytes())
        .with_context(|| format!("{}: cannot write", rapier_path.display()))?;
    println!(
        "sequence   {} ({} periods of {} ms)",
        seq_path.display(),
        seq.tau_nm.len(),
        seq.hold_ns as f64 * 1e-6
    );
    println!("rapier     {}", rapier_path.display());
    println!("case     step_us  substeps  wall_s_per_sim_s");
    for p in &points {
        println!(
            "{:<8} {:>8.3} {:>9} {:>17.5}{}",
            p.case,
            p.step_ns as f64 * 1e-3,
            p.substeps,
            p.run.wall_s / duration_s,
            if p.world { "  (the world's)" } else { "" }
        );
    }
    Ok(())
}

/// `t_s, tau1_nm, …`: each period's start and its torques.
fn sequence_csv(seq: &Sequence) -> String {
    let n = seq.tau_nm.first().map_or(0, Vec::len);
    let mut s = String::from("t_s");
    for j in 1..=n {
        let _ = write!(s, ",tau{j}_nm");
    }
    s.push('\n');
    for (k, row) in seq.tau_nm.iter().enumerate() {
        let _ = write!(s, "{}", k as f64 * seq.hold_ns as f64 * 1e-9);
        for v in row {
            let _ = write!(s, ",{v:e}");
        }
        s.push('\n');
    }
    s
}

/// One row per sample of every point: `case, step_s, substeps, world, wall_s_per_sim_s, t_s,
/// q1_rad, …`.
fn points_csv(points: &[Point]) -> String {
    let n = points
        .first()
        .and_then(|p| p.run.q_rad.first())
        .map_or(0, Vec::len);
    let mut s = String::from("case,step_s,substeps,world,wall_s_per_sim_s,t_s");
    for j in 1..=n {
        let _ = write!(s, ",q{j}_rad");
    }
    s.push('\n');
    for p in points {
        let sim_s = p
            .run
            .t_s
            .last()
            .copied()
            .unwrap_or(0.0)
            .max(f64::MIN_POSITIVE);
        let cost = p.run.wall_s / sim_s;
        for (t, q) in p.run.t_s.iter().zip(&p.run.q_rad) {
            let _ = write!(
                s,
                "{},{:e},{},{},{cost:e},{t}",
                p.case,
                p.step_ns as f64 * 1e-9,
                p.substeps,
                u8::from(p.world)
            );
            for v in q {
                let _ = write!(s, ",{v:e}");
            }
            s.push('\n');
        }
    }
    s
}
