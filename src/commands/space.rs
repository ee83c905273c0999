//! `ddarm controllable-space --world NAME`: Appendix 5's impedance-controllable space Ω of a
//! world (`controllers::space`) mapped over the reachable workspace — for each point of a grid,
//! the largest torque ratio |τ_i| / τ_max,i of either motor under the world's target, a motion
//! and a contact-force range, which motor sets it, and the stability layer (ζ_eff of the
//! target's inertia ratio there against the chain's lag). With the world's own path it also
//! gives the first time and motor where the path leaves Ω.
//!
//! The dynamics are the controller's model's (what a planner on the arm's computer knows); the
//! limits are the world's actuator ratings (`plant.link*.torque_limit_nm`).
//!
//! On a 3-DOF world the map is on its path's plane (one path, `analysis::space`): every motor and
//! every world axis, the plane's (a, b) in place of (y, z). A URDF arm is refused by name (more
//! joints than task axes).
//!
//! Writes, in DIR: `space.csv` (`y_m, z_m, ratio, joint`, then the worst demand's torques and
//! contact force, the inertia ratios, ζ_eff and `stable`; on a 3-DOF world `a_m, b_m, …`),
//! `space.png` (the heat map with the boundary ratio = 1 and the path) and `space.rrd` (the same
//! map for the viewer).

use super::Common;
use anyhow::{bail, Context, Result};
pub use ddarm::analysis::space::SpaceCli;
use ddarm::analysis::space::{map, map_of, map_title, report, SpaceMap};
use ddarm::experiment::Experiment;
use ddarm::output::plot;
use ddarm::output::space_map::{self};
use ddarm::output::{check_writable, tmp_path};
use ddarm::params::Knobs;
use std::path::{Path, PathBuf};

/// `space.csv`: the point's (a, b) (`y_m, z_m` on the 2-DOF arm), its ratio and motor, the
/// worst demand's motor torques and contact force, ξ and ζ_eff per task axis, `stable`.
fn write_csv(path: &Path, m: &SpaceMap) -> Result<()> {
    write_rows(path, |w| {
        let mut head: Vec<String> = match m.plane {
            Some(_) => vec!["a_m".into(), "b_m".into()],
            None => vec!["y_m".into(), "z_m".into()],
        };
        head.extend(["ratio".into(), "joint".into()]);
        let motors = m.axes.len();
        head.extend((0..motors).map(|i| format!("tau{}_nm", i + m.first_motor)));
        head.extend(m.axes.iter().map(|a| format!("f{a}_n")));
        head.extend(m.axes.iter().map(|a| format!("xi_{a}")));
        head.extend(m.axes.iter().map(|a| format!("zeta_eff_{a}")));
        head.push("stable".into());
        w.write_record(&head)?;
        for c in &m.cells {
            let mut row = vec![
                format!("{:.4}", c.ab_m[0]),
                format!("{:.4}", c.ab_m[1]),
                format!("{:.5}", c.ratio),
                format!("{}", c.joint + m.first_motor),
            ];
            row.extend(c.tau_nm.iter().map(|v| format!("{v:.5}")));
            row.extend(c.force_n.iter().map(|v| format!("{v:.4}")));
            row.extend(c.xi.iter().map(|v| format!("{v:.4}")));
            row.extend(c.zeta_eff.iter().map(|v| format!("{v:.4}")));
            row.push(format!("{}", u8::from(c.stable())));
            w.write_record(row)?;
        }
        Ok(())
    })
}

/// A CSV written by `rows` to `PATH.tmp`, renamed when complete, removed on failure.
fn write_rows(
    path: &Path,
    rows: impl FnOnce(&mut csv::Writer<std::fs::File>) -> Result<()>,
) -> Result<()> {
    let tmp = tmp_path(path);
    let result = (|| -> Result<()> {
        let mut w = csv::Writer::from_path(&tmp)?;
        rows(&mut w)?;
        w.flush()?;
        Ok(())
    })();
    match result {
        Ok(()) => {
            std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot write", path.display()))
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e.context(format!("{}: cannot write", path.display())))
        }
    }
}

/// Runs the command.
pub fn run(common: &Common, cli: &SpaceCli) -> Result<()> {
    let Some(name) = &common.world else {
        bail!("controllable-space needs --world NAME");
    };
    // The pre-check of the path is this computation: skip it to report where the path leaves Ω.
    let knobs = Knobs {
        allow_saturation: true,
        ..common.knobs.clone()
    };
    let exp = Experiment::open(name, &common.sets, &knobs)?;
    let case = match &cli.case {
        Some(c) => exp
            .cases
            .iter()
            .find(|k| k.name.as_deref() == Some(c.as_str()))
            .with_context(|| {
                let names: Vec<_> = exp.cases.iter().filter_map(|k| k.name.clone()).collect();
                format!(
                    "{}: no case `{c}` (it has: {})",
                    exp.path.display(),
                    names.join(", ")
                )
            })?,
        None => exp.cases.first().context("the world has no runs")?,
    };
    let dir = common.out.clone().unwrap_or_else(|| {
        PathBuf::from("recordings").join(format!("controllable-space-{}", exp.name))
    });
    let (csv, png, rrd) = (
        dir.join("space.csv"),
        dir.join("space.png"),
        dir.join("space.rrd"),
    );
    // The map first: a world it does not apply to is refused before anything is created.
    let m = map(case, cli)?;
    for p in [&csv, &png, &rrd] {
        check_writable(p)?;
    }
    write_csv(&csv, &m)?;
    let (title, data, text) = (map_title(&m), map_of(&m), report(&m));
    plot::write_map(&png, &title, &data)?;
    space_map::write(&rrd, &exp.name, &title, &data)?;
    print!("{text}");
    println!(
        "wrote      {}, {}, {}",
        csv.display(),
        png.display(),
        rrd.display()
    );
    Ok(())
}
