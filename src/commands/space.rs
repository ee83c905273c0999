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
//! Writes, in DIR: `space.csv` (`y_m, z_m, ratio, joint`, then the worst demand's torques and
//! contact force, the inertia ratios, ζ_eff and `stable`), `space.png` (the heat map with the boundary ratio = 1
//! and the path) and `space.rrd` (the same map for the viewer).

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

/// `space.csv`, written to `PATH.tmp` and renamed.
fn write_csv(path: &Path, m: &SpaceMap) -> Result<()> {
    let tmp = tmp_path(path);
    let result = (|| -> Result<()> {
        let mut w = csv::Writer::from_path(&tmp)?;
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
    let m = map(case, cli)?;
    write_csv(&csv, &m)?;
    plot::write_map(&png, &map_title(&m), &map_of(&m))?;
    space_map::write(&rrd, &exp.name, &map_title(&m), &map_of(&m))?;
    print!("{}", report(&m));
    println!(
        "wrote      {}, {}, {}",
        csv.display(),
        png.display(),
        rrd.display()
    );
    Ok(())
}
