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
//! On a 3-DOF world the map is on its path's plane (`analysis::space_spatial`): every motor and
//! every world axis, the plane's (a, b) in place of (y, z).
//!
//! Writes, in DIR: `space.csv` (`y_m, z_m, ratio, joint`, then the worst demand's torques and
//! contact force, the inertia ratios, ζ_eff and `stable`; on a 3-DOF world `a_m, b_m, …`), `space.png` (the heat map with the boundary ratio = 1
//! and the path) and `space.rrd` (the same map for the viewer).

use super::Common;
use anyhow::{bail, Context, Result};
pub use ddarm::analysis::space::SpaceCli;
use ddarm::analysis::space::{map, map_of, map_title, report, SpaceMap};
use ddarm::analysis::space_spatial::{
    map_of_spatial, map_spatial, map_title_spatial, report_spatial, SpatialMap,
};
use ddarm::experiment::Experiment;
use ddarm::output::plot;
use ddarm::output::space_map::{self};
use ddarm::output::{check_writable, tmp_path};
use ddarm::params::Knobs;
use std::path::{Path, PathBuf};

/// `space.csv` of a 2-DOF world.
fn write_csv(path: &Path, m: &SpaceMap) -> Result<()> {
    write_rows(path, |w| {
        w.write_record([
            "y_m",
            "z_m",
            "ratio",
            "joint",
            "tau2_nm",
            "tau3_nm",
            "fy_n",
            "fz_n",
            "xi_y",
            "xi_z",
            "zeta_eff_y",
            "zeta_eff_z",
            "stable",
        ])?;
        for c in &m.cells {
            w.write_record([
                format!("{:.4}", c.y_m),
                format!("{:.4}", c.z_m),
                format!("{:.5}", c.worst.ratio),
                format!("{}", c.worst.joint + 2),
                format!("{:.5}", c.worst.tau_nm[0]),
                format!("{:.5}", c.worst.tau_nm[1]),
                format!("{:.4}", c.worst.force_n[0]),
                format!("{:.4}", c.worst.force_n[1]),
                format!("{:.4}", c.xi[0]),
                format!("{:.4}", c.xi[1]),
                format!("{:.4}", c.zeta_eff[0]),
                format!("{:.4}", c.zeta_eff[1]),
                format!("{}", u8::from(c.stable())),
            ])?;
        }
        Ok(())
    })
}

/// `space.csv` of a 3-DOF world: the plane's (a, b), the three motors, the three world axes.
fn write_csv_spatial(path: &Path, m: &SpatialMap) -> Result<()> {
    write_rows(path, |w| {
        w.write_record([
            "a_m",
            "b_m",
            "ratio",
            "joint",
            "tau1_nm",
            "tau2_nm",
            "tau3_nm",
            "xi_x",
            "xi_y",
            "xi_z",
            "zeta_eff_x",
            "zeta_eff_y",
            "zeta_eff_z",
            "stable",
        ])?;
        for c in &m.cells {
            let mut row = vec![
                format!("{:.4}", c.ab_m[0]),
                format!("{:.4}", c.ab_m[1]),
                format!("{:.5}", c.ratio),
                format!("{}", c.joint + 1),
            ];
            row.extend(c.tau_nm.iter().map(|v| format!("{v:.5}")));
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
    for p in [&csv, &png, &rrd] {
        check_writable(p)?;
    }
    let (title, data, text) = if case.cfg.spatial.is_some() {
        let m = map_spatial(case, cli)?;
        write_csv_spatial(&csv, &m)?;
        (
            map_title_spatial(&m),
            map_of_spatial(&m),
            report_spatial(&m),
        )
    } else {
        let m = map(case, cli)?;
        write_csv(&csv, &m)?;
        (map_title(&m), map_of(&m), report(&m))
    };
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
