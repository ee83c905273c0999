//! Appendix 5's impedance-controllable space Ω of a world (`controllers::space`) mapped over
//! the reachable workspace: for each point of a grid the largest torque ratio |τ_i| / τ_max,i of
//! either motor under the world's target, a motion and a contact-force range, which motor sets
//! it, and the stability layer (ζ_eff of the target's inertia ratio there against the chain's
//! lag); with the world's own path, the first time and motor where the path leaves Ω
//! ([`map`]). `controllable-space` (the command), `figures` and the tests use it.
//!
//! The dynamics are the controller's model's (what a planner on the arm's computer knows); the
//! limits are the world's actuator ratings (`plant.link*.torque_limit_nm`).

use crate::analysis::theory::paper_chain_lag_s;
use crate::experiment::Case;
use crate::output::space_map::{MapCell, MapData};
use anyhow::{bail, Result};
use controllers::space::{circle, Demand, Space, TorqueRatio};
use controllers::Law;
use nalgebra::Vector2;
use std::fmt::Write as _;

/// The command line's choices.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SpaceCli {
    /// Largest tip speed, m/s (default: the world path's peak |Ẋ0|).
    #[arg(long)]
    pub speed_m_s: Option<f64>,
    /// Largest planned acceleration, m/s² (default: the world path's peak |Ẍ0|).
    #[arg(long)]
    pub accel_m_s2: Option<f64>,
    /// Largest steady contact force on the tip, N, in any direction.
    #[arg(long, default_value_t = 0.0)]
    pub force_n: f64,
    /// Grid spacing, m.
    #[arg(long, default_value_t = 0.01)]
    pub grid_m: f64,
    /// Effective lag of the fed-back θ̈ for the stability layer, s (default: the chain's: the
    /// paper chain's stencil, low-pass, hold and output delay; 0 with the mid-hold prediction).
    #[arg(long)]
    pub lag_s: Option<f64>,
    /// Which case of the world (default: the first).
    #[arg(long)]
    pub case: Option<String>,
}

/// One grid point of Ω.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// The point's y, m.
    pub y_m: f64,
    /// The point's z, m.
    pub z_m: f64,
    /// The largest torque ratio of the demand there, and which motor sets it.
    pub worst: TorqueRatio,
    /// ξ per axis: the target's mass over the tip's own inertia there.
    pub xi: Vector2<f64>,
    /// The effective damping ratio per axis with the chain's lag (≤ 0: unstable).
    pub zeta_eff: Vector2<f64>,
}

impl Cell {
    /// Whether the stability layer keeps this point (ζ_eff > 0 on both axes).
    pub fn stable(&self) -> bool {
        self.zeta_eff.iter().all(|&z| z > 0.0)
    }
}

/// Where the world's path goes against Ω.
#[derive(Clone, Copy, Debug)]
pub struct PathCheck {
    /// The largest ratio along the path, and when.
    pub peak: TorqueRatio,
    /// When the peak happens, s.
    pub peak_t_s: f64,
    /// The first time the ratio exceeds 1, and its ratio.
    pub leaves: Option<(f64, TorqueRatio)>,
    /// The first time the path is on an unstable point.
    pub unstable_at_s: Option<f64>,
}

/// The map and what it was computed for.
#[derive(Clone, Debug)]
pub struct SpaceMap {
    /// The world it was computed for.
    pub world: String,
    /// Ω's grid points.
    pub cells: Vec<Cell>,
    /// The grid's spacing, m.
    pub grid_m: f64,
    /// The speed, acceleration and force the map is computed for.
    pub demand: Demand,
    /// The chain's lag the stability layer is computed with, s.
    pub lag_s: f64,
    /// The plan's X0 every 10 ms.
    pub path: Vec<[f64; 2]>,
    /// Where the path goes against Ω (None without a plan).
    pub check: Option<PathCheck>,
}

/// The case's Cartesian target, or an error naming the file for a `command` that needs one.
pub fn target_of(case: &Case, command: &str) -> Result<controllers::CartesianTarget> {
    match case.cfg.controller.law {
        Law::Cartesian(t) => Ok(t),
        _ => bail!(
            "{}: {command} needs the Cartesian law (controller.law = \"cartesian\"): its points are tip positions",
            case.world.path.display()
        ),
    }
}

/// The options' numbers, checked: each finite and ≥ 0, the grid between 2 mm and 10 cm.
pub fn check_options(cli: &SpaceCli) -> Result<()> {
    for (key, v) in [
        ("--speed-m-s", cli.speed_m_s.unwrap_or(0.0)),
        ("--accel-m-s2", cli.accel_m_s2.unwrap_or(0.0)),
        ("--force-n", cli.force_n),
        ("--lag-s", cli.lag_s.unwrap_or(0.0)),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{key} must be a finite number ≥ 0 (got {v})");
        }
    }
    if !(cli.grid_m.is_finite() && cli.grid_m >= 0.002 && cli.grid_m <= 0.1) {
        bail!(
            "--grid-m must be between 0.002 and 0.1 m (got {})",
            cli.grid_m
        );
    }
    Ok(())
}

/// What a map of Ω is computed for: the world's plan every 10 ms, the demand (its peak speed and
/// acceleration unless the command line gives them) and the chain's θ̈ lag.
pub struct Plan {
    /// (t s, X0 and its rates) every 10 ms of the run.
    pub states: Vec<(f64, controllers::Reference)>,
    /// The speed, acceleration and force the map is computed for.
    pub demand: Demand,
    /// The lag the stability layer is computed with, s.
    pub lag_s: f64,
}

/// The plan of `cfg` with the command line's choices (both maps' inputs).
pub fn plan(cfg: &crate::params::RunConfig, cli: &SpaceCli) -> Plan {
    let path = &cfg.controller.path;
    let n = (cfg.duration_ns / 10_000_000) as usize;
    let states: Vec<(f64, controllers::Reference)> = (0..=n)
        .map(|k| {
            let t = k as f64 * 0.01;
            (t, path.at(t))
        })
        .collect();
    let peak = |f: fn(&controllers::Reference) -> f64| {
        states.iter().map(|(_, r)| f(r)).fold(0.0, f64::max)
    };
    let demand = Demand {
        speed_m_s: cli.speed_m_s.unwrap_or_else(|| peak(|r| r.xd0.norm())),
        accel_m_s2: cli.accel_m_s2.unwrap_or_else(|| peak(|r| r.xdd0.norm())),
        force_n: cli.force_n,
    };
    let lag_s = cli.lag_s.unwrap_or_else(|| {
        if cfg.controller.mid_hold {
            0.0
        } else {
            paper_chain_lag_s(cfg.controller.period_s, cfg)
        }
    });
    Plan {
        states,
        demand,
        lag_s,
    }
}

/// Computes Ω for `case` with the command line's choices (a 2-DOF world; a 3-DOF one's is
/// [`super::space_spatial::map_spatial`]).
pub fn map(case: &Case, cli: &SpaceCli) -> Result<SpaceMap> {
    let file = case.world.path.display().to_string();
    let cfg = &case.cfg;
    if cfg.spatial.is_some() {
        bail!("{file}: a 3-DOF world's Ω is mapped on its path's plane (analysis::space_spatial)");
    }
    let target = target_of(case, "controllable-space")?;
    let model = &cfg.controller.model;
    let plant = &cfg.plant;
    let Some(link3) = plant.link3 else {
        bail!("{file}: controllable-space needs link 3 (plant.with_link3 = true)");
    };
    let space = cfg.space(&target);
    check_options(cli)?;
    let Plan {
        states,
        demand,
        lag_s,
    } = plan(cfg, cli);
    let elbow = cfg.elbow_sign();
    let ik = |x: Vector2<f64>| -> Option<Vector2<f64>> {
        let q = model.inverse_kinematics(x, elbow)?;
        let rel = [q[0], q[1] - q[0]];
        (0..2)
            .all(|i| rel[i].abs() <= plant.joint_range_rad[i])
            .then_some(q)
    };
    let reach = plant.link2.length_m + link3.length_m;
    let steps = (reach / cli.grid_m).ceil() as i64;
    let mut cells = Vec::new();
    for iz in -steps..=steps {
        for iy in -steps..=steps {
            let x = Vector2::new(iy as f64 * cli.grid_m, iz as f64 * cli.grid_m);
            // Within a few mm of the reach's edge J is near-singular: not a point to plan on.
            if (reach - x.norm()) < 0.5 * cli.grid_m {
                continue;
            }
            let Some(q) = ik(x) else { continue };
            let (Some(worst), Some(lambda), Some(zeta_eff)) = (
                space.worst(q, &demand, 12),
                space.tip_inertia_kg(q),
                space.effective_zeta(q, lag_s),
            ) else {
                continue;
            };
            cells.push(Cell {
                y_m: x[0],
                z_m: x[1],
                worst,
                xi: target.mass_kg.component_div(&lambda),
                zeta_eff,
            });
        }
    }
    // The world's own path against Ω, state by state.
    let moving = states.iter().any(|(_, r)| r.xd0 != Vector2::zeros());
    let check = moving.then(|| {
        let mut out: Option<PathCheck> = None;
        for (t, r) in &states {
            let Some(q) = ik(r.x0) else { continue };
            let Some(worst) = worst_on_path(&space, q, r, cli.force_n) else {
                continue;
            };
            let stable = space
                .effective_zeta(q, lag_s)
                .is_some_and(|z| z.iter().all(|&v| v > 0.0));
            let c = out.get_or_insert(PathCheck {
                peak: worst,
                peak_t_s: *t,
                leaves: None,
                unstable_at_s: None,
            });
            if worst.ratio > c.peak.ratio {
                c.peak = worst;
                c.peak_t_s = *t;
            }
            if worst.ratio > 1.0 && c.leaves.is_none() {
                c.leaves = Some((*t, worst));
            }
            if !stable && c.unstable_at_s.is_none() {
                c.unstable_at_s = Some(*t);
            }
        }
        out
    });
    Ok(SpaceMap {
        world: case.label(),
        cells,
        grid_m: cli.grid_m,
        demand,
        lag_s,
        path: states.iter().map(|(_, r)| [r.x0[0], r.x0[1]]).collect(),
        check: check.flatten(),
    })
}

/// The worst ratio of one path state: its exact X0, Ẋ0, Ẍ0, the force in every direction.
fn worst_on_path(
    space: &Space<'_>,
    q: Vector2<f64>,
    r: &controllers::Reference,
    force_n: f64,
) -> Option<TorqueRatio> {
    space.worst_of(q, &[r.xd0], &[r.xdd0], &circle(force_n, 12))
}

/// What the command prints.
pub fn report(m: &SpaceMap) -> String {
    let mut s = String::new();
    let inside = m.cells.iter().filter(|c| c.worst.ratio <= 1.0).count();
    let stable = m.cells.iter().filter(|c| c.stable()).count();
    let both = m
        .cells
        .iter()
        .filter(|c| c.worst.ratio <= 1.0 && c.stable())
        .count();
    let d = m.demand;
    let _ = writeln!(
        s,
        "Ω of {}: {} reachable points every {:.0} mm; demand |Ẋ| ≤ {:.3} m/s, |Ẍ0| ≤ {:.3} m/s², steady |Fe| ≤ {:.2} N",
        m.world,
        m.cells.len(),
        1e3 * m.grid_m,
        d.speed_m_s,
        d.accel_m_s2,
        d.force_n
    );
    let _ = writeln!(
        s,
        "  torque layer: {inside} within the limits (ratio ≤ 1); stability layer (θ̈ lag {:.2} ms): {stable} with ζ_eff > 0; in Ω: {both}",
        1e3 * m.lag_s
    );
    path_lines(
        &mut s,
        m.check.map(|c| PathLines {
            peak: (c.peak.ratio, c.peak.joint + 2, c.peak_t_s),
            leaves: c
                .leaves
                .map(|(t, r)| (t, r.joint + 2, r.tau_nm[r.joint], r.ratio)),
            unstable_at_s: c.unstable_at_s,
        }),
    );
    s
}

/// A path check as the report prints it, motors by the paper's number.
#[derive(Clone, Copy, Debug)]
pub struct PathLines {
    /// The peak ratio, its motor and when, s.
    pub peak: (f64, usize, f64),
    /// Where the path leaves Ω: (t s, motor, its torque N·m, the ratio).
    pub leaves: Option<(f64, usize, f64, f64)>,
    /// When the path enters the unstable layer, s.
    pub unstable_at_s: Option<f64>,
}

/// The report's lines on the world's path against Ω (None: X0 does not move).
pub fn path_lines(s: &mut String, check: Option<PathLines>) {
    let Some(c) = check else {
        let _ = writeln!(s, "  the world's X0 does not move: no path to check");
        return;
    };
    let (ratio, motor, t) = c.peak;
    let _ = writeln!(
        s,
        "  path: peak ratio {ratio:.3} (motor {motor}) at t = {t:.2} s"
    );
    match c.leaves {
        Some((t, motor, tau, ratio)) => {
            let _ = writeln!(
                s,
                "  path LEAVES Ω at t = {t:.2} s: motor {motor} needs {:.3} N·m (ratio {ratio:.3})",
                tau.abs()
            );
        }
        None => {
            let _ = writeln!(s, "  path stays within the torque limits");
        }
    }
    if let Some(t) = c.unstable_at_s {
        let _ = writeln!(
            s,
            "  path enters the unstable layer at t = {t:.2} s (ζ_eff ≤ 0)"
        );
    }
}

/// The map's title: the demand it was computed for.
pub fn map_title(m: &SpaceMap) -> String {
    format!(
        "impedance-controllable space of {}: speed ≤ {:.2} m/s, acceleration ≤ {:.2} m/s², |Fe| ≤ {:.1} N",
        m.world, m.demand.speed_m_s, m.demand.accel_m_s2, m.demand.force_n
    )
}

/// What the PNG and the recording draw.
pub fn map_of(m: &SpaceMap) -> MapData {
    MapData {
        cells: m
            .cells
            .iter()
            .map(|c| MapCell {
                y_m: c.y_m,
                z_m: c.z_m,
                ratio: c.worst.ratio,
                stable: c.stable(),
            })
            .collect(),
        cell_m: m.grid_m,
        path: m.path.clone(),
        leaves: m.check.and_then(|c| c.leaves).and_then(|(t, _)| {
            let k = (t / 0.01).round() as usize;
            m.path.get(k).copied()
        }),
        axes: ["y (m)".into(), "z (m)".into()],
    }
}
