//! Appendix 5's impedance-controllable space Ω of a 3-DOF world (`[arm] kind = "dd3"`) on the
//! plane of its path (`[x0.plane]`; the vertical plane x = 0 by default), by
//! `controllers::chain_space` on the controller's model: for each point (a, b) of a grid on the
//! plane, the largest torque ratio |τ_i| / τ_max,i of the three motors under the world's target,
//! a motion and a contact force in any of 14 directions (the axes and the cube's diagonals), which
//! motor sets it, and the stability layer (ζ_eff per world axis of the target's inertia ratio
//! there against the chain's lag); with the world's path, the first time and motor where it
//! leaves Ω. The 2-DOF worlds' map is [`super::space`]'s.
//!
//! The torque limits are the model's (`plant.link*.torque_limit_nm`, which a model file does not
//! change).

use super::space::SpaceCli;
use crate::experiment::Case;
use crate::output::space_map::{MapCell, MapData};
use crate::params::PathPlane;
use anyhow::{bail, Result};
use controllers::chain::{dd3_inverse_kinematics, ChainData};
use controllers::chain_space::{ChainRatio, ChainSpace};
use controllers::space::Demand;
use controllers::task_law::TaskAxes;
use nalgebra::{Vector2, Vector3};
use std::fmt::Write as _;

/// One grid point of Ω on the plane.
#[derive(Clone, Copy, Debug)]
pub struct SpatialCell {
    /// The point's coordinates (a, b) on the plane, m.
    pub ab_m: [f64; 2],
    /// The largest torque ratio of the demand there.
    pub ratio: f64,
    /// The motor (index, 0 = joint 1) that sets it.
    pub joint: usize,
    /// The motor torques of that worst demand, N·m.
    pub tau_nm: [f64; 3],
    /// ξ per world axis: the target's mass over the tip's own inertia there.
    pub xi: [f64; 3],
    /// The effective damping ratio per world axis with the chain's lag (≤ 0: unstable).
    pub zeta_eff: [f64; 3],
}

impl SpatialCell {
    /// Whether the stability layer keeps this point (ζ_eff > 0 on every axis).
    pub fn stable(&self) -> bool {
        self.zeta_eff.iter().all(|&z| z > 0.0)
    }
}

/// Where the world's path goes against Ω.
#[derive(Clone, Copy, Debug)]
pub struct SpatialCheck {
    /// The largest ratio along the path, its motor (index) and when, s.
    pub peak: (f64, usize, f64),
    /// The first time the ratio exceeds 1: (t s, motor index, its torque N·m, the ratio).
    pub leaves: Option<(f64, usize, f64, f64)>,
    /// The first time the path is on an unstable point, s.
    pub unstable_at_s: Option<f64>,
}

/// The map and what it was computed for.
#[derive(Clone, Debug)]
pub struct SpatialMap {
    /// The world it was computed for.
    pub world: String,
    /// The plane.
    pub plane: PathPlane,
    /// Ω's grid points.
    pub cells: Vec<SpatialCell>,
    /// The grid's spacing, m.
    pub grid_m: f64,
    /// The speed, acceleration and force the map is computed for.
    pub demand: Demand,
    /// The chain's lag the stability layer is computed with, s.
    pub lag_s: f64,
    /// The plan's X0 every 10 ms, on the plane.
    pub path: Vec<[f64; 2]>,
    /// Where the path goes against Ω (None without a plan that moves).
    pub check: Option<SpatialCheck>,
}

/// The 14 unit directions: ±x, ±y, ±z and the cube's diagonals.
fn directions() -> Vec<Vector3<f64>> {
    let mut d = Vec::with_capacity(14);
    for i in 0..3 {
        for s in [1.0, -1.0] {
            let mut v = Vector3::zeros();
            v[i] = s;
            d.push(v);
        }
    }
    for sx in [1.0, -1.0] {
        for sy in [1.0, -1.0] {
            for sz in [1.0, -1.0] {
                d.push(Vector3::new(sx, sy, sz) / 3f64.sqrt());
            }
        }
    }
    d
}

/// `magnitude` in every direction, or the zero vector alone for 0.
fn sphere(magnitude: f64) -> Vec<Vector3<f64>> {
    if magnitude > 0.0 {
        directions().into_iter().map(|d| d * magnitude).collect()
    } else {
        vec![Vector3::zeros()]
    }
}

/// Ω of a 3-DOF `case` on its path's plane with the command line's choices.
pub fn map_spatial(case: &Case, cli: &SpaceCli) -> Result<SpatialMap> {
    let cfg = &case.cfg;
    let file = case.world.path.display();
    let Some(sp) = cfg.spatial.as_ref() else {
        bail!("{file}: not a 3-DOF world (arm.kind = \"dd3\")");
    };
    let Some(target) = sp.target().copied() else {
        bail!("{file}: controllable-space needs the Cartesian law (controller.law = \"cartesian\"): its points are tip positions");
    };
    super::space::check_options(cli)?;
    let model = &cfg.controller.model;
    let chain = sp.chain(model);
    let space = ChainSpace {
        chain: &chain,
        axes: TaskAxes::SPATIAL,
        target: &target,
        acceleration_term: cfg.controller.acceleration_term,
    };
    let plane = sp.plane;
    let world_of = |a: f64, b: f64| Vector3::from(plane.point(a, b));
    let super::space::Plan {
        states,
        demand,
        lag_s,
    } = super::space::plan(cfg, cli);
    let ranges = cfg.plant.chain_ranges_rad();
    let elbow = cfg.elbow_sign();
    let ik = |p: Vector3<f64>| -> Option<Vector3<f64>> {
        let q = dd3_inverse_kinematics(model, p, elbow)?;
        (0..3).all(|i| q[i].abs() <= ranges[i][1]).then_some(q)
    };
    let mut speeds = vec![Vector3::zeros()];
    if demand.speed_m_s > 0.0 {
        speeds.extend(sphere(0.5 * demand.speed_m_s));
        speeds.extend(sphere(demand.speed_m_s));
    }
    let (accels, forces) = (sphere(demand.accel_m_s2), sphere(demand.force_n));
    let mut data = chain.data();
    let l2 = cfg.plant.link2.length_m;
    let reach = l2 + cfg.plant.link3.map_or(0.0, |l| l.length_m);
    let steps = (reach / cli.grid_m).ceil() as i64;
    let mut cells = Vec::new();
    for ib in -steps..=steps {
        for ia in -steps..=steps {
            let (a, b) = (ia as f64 * cli.grid_m, ib as f64 * cli.grid_m);
            let p = world_of(a, b);
            // Near the reach's edge, and on axis 1 (where q1 is undefined), J is near-singular.
            if reach - p.norm() < 0.5 * cli.grid_m || p.x.hypot(p.y) < 0.5 * cli.grid_m {
                continue;
            }
            let Some(q) = ik(p) else { continue };
            let (Some(w), Some(lambda), Some(zeta)) = (
                worst_ratio(&space, &mut data, &q, &speeds, &accels, &forces),
                space.tip_inertia_kg(&mut data, &q),
                space.effective_zeta(&mut data, &q, lag_s),
            ) else {
                continue;
            };
            cells.push(SpatialCell {
                ab_m: [a, b],
                ratio: w.ratio,
                joint: w.joint,
                tau_nm: w.tau_nm.into(),
                xi: target.mass_kg.component_div(&lambda).into(),
                zeta_eff: zeta.into(),
            });
        }
    }
    let moving = states.iter().any(|(_, r)| r.xd0 != Vector2::zeros());
    let check = if moving {
        check_path(&space, &mut data, &states, &plane, &ik, &forces, lag_s)
    } else {
        None
    };
    Ok(SpatialMap {
        world: case.label(),
        plane,
        cells,
        grid_m: cli.grid_m,
        demand,
        lag_s,
        path: states.iter().map(|(_, r)| [r.x0[0], r.x0[1]]).collect(),
        check,
    })
}

/// The largest torque ratio at `q` over every combination of the tip velocities, plan
/// accelerations and contact forces given (None at a singular point).
fn worst_ratio(
    space: &ChainSpace<'_, 3>,
    data: &mut ChainData,
    q: &Vector3<f64>,
    speeds: &[Vector3<f64>],
    accels: &[Vector3<f64>],
    forces: &[Vector3<f64>],
) -> Option<ChainRatio<3>> {
    let mut worst: Option<ChainRatio<3>> = None;
    for xd in speeds {
        for a in accels {
            for f in forces {
                let r = space.ratio(data, q, xd, a, f)?;
                if worst.is_none_or(|w| r.ratio > w.ratio) {
                    worst = Some(r);
                }
            }
        }
    }
    worst
}

/// The world's path against Ω, state by state: its exact X0, Ẋ0, Ẍ0 on the plane, the force in
/// every direction.
fn check_path(
    space: &ChainSpace<'_, 3>,
    data: &mut ChainData,
    states: &[(f64, controllers::Reference)],
    plane: &PathPlane,
    ik: &dyn Fn(Vector3<f64>) -> Option<Vector3<f64>>,
    forces: &[Vector3<f64>],
    lag_s: f64,
) -> Option<SpatialCheck> {
    let mut check: Option<SpatialCheck> = None;
    for (t, r) in states {
        let Some(q) = ik(Vector3::from(plane.point(r.x0[0], r.x0[1]))) else {
            continue;
        };
        let xd = Vector3::from(plane.vector(r.xd0[0], r.xd0[1]));
        let xdd = Vector3::from(plane.vector(r.xdd0[0], r.xdd0[1]));
        let Some(w) = worst_ratio(space, data, &q, &[xd], &[xdd], forces) else {
            continue;
        };
        let stable = space
            .effective_zeta(data, &q, lag_s)
            .is_some_and(|z| z.iter().all(|&v| v > 0.0));
        let c = check.get_or_insert(SpatialCheck {
            peak: (w.ratio, w.joint, *t),
            leaves: None,
            unstable_at_s: None,
        });
        if w.ratio > c.peak.0 {
            c.peak = (w.ratio, w.joint, *t);
        }
        if w.ratio > 1.0 && c.leaves.is_none() {
            c.leaves = Some((*t, w.joint, w.tau_nm[w.joint], w.ratio));
        }
        if !stable && c.unstable_at_s.is_none() {
            c.unstable_at_s = Some(*t);
        }
    }
    check
}

/// What the command prints.
pub fn report_spatial(m: &SpatialMap) -> String {
    let mut s = String::new();
    let inside = m.cells.iter().filter(|c| c.ratio <= 1.0).count();
    let stable = m.cells.iter().filter(|c| c.stable()).count();
    let both = m
        .cells
        .iter()
        .filter(|c| c.ratio <= 1.0 && c.stable())
        .count();
    let d = m.demand;
    let p = m.plane;
    let _ = writeln!(
        s,
        "Ω of {} on the plane origin {:?} m + u {:?} a + v {:?} b: {} reachable points every {:.0} mm; demand |Ẋ| ≤ {:.3} m/s, |Ẍ0| ≤ {:.3} m/s², steady |Fe| ≤ {:.2} N, each in 14 directions",
        m.world,
        p.origin_m,
        p.u,
        p.v,
        m.cells.len(),
        1e3 * m.grid_m,
        d.speed_m_s,
        d.accel_m_s2,
        d.force_n
    );
    let _ = writeln!(
        s,
        "  torque layer: {inside} within the limits (ratio ≤ 1); stability layer (θ̈ lag {:.2} ms, every axis x, y, z): {stable} with ζ_eff > 0; in Ω: {both}",
        1e3 * m.lag_s
    );
    let unstable_x = m.cells.iter().filter(|c| c.zeta_eff[0] <= 0.0).count();
    let _ = writeln!(
        s,
        "  unstable along x (axis 1's direction): {unstable_x} of {} points",
        m.cells.len()
    );
    super::space::path_lines(
        &mut s,
        m.check.map(|c| super::space::PathLines {
            peak: (c.peak.0, c.peak.1 + 1, c.peak.2),
            leaves: c.leaves.map(|(t, j, tau, r)| (t, j + 1, tau, r)),
            unstable_at_s: c.unstable_at_s,
        }),
    );
    s
}

/// The map's title: the demand and the plane it was computed for.
pub fn map_title_spatial(m: &SpatialMap) -> String {
    format!(
        "impedance-controllable space of {} on its path's plane (a, b): speed ≤ {:.2} m/s, acceleration ≤ {:.2} m/s², |Fe| ≤ {:.1} N",
        m.world, m.demand.speed_m_s, m.demand.accel_m_s2, m.demand.force_n
    )
}

/// What the PNG and the recording draw: the plane's (a, b) in place of the 2-DOF map's (y, z).
pub fn map_of_spatial(m: &SpatialMap) -> MapData {
    MapData {
        cells: m
            .cells
            .iter()
            .map(|c| MapCell {
                y_m: c.ab_m[0],
                z_m: c.ab_m[1],
                ratio: c.ratio,
                stable: c.stable(),
            })
            .collect(),
        cell_m: m.grid_m,
        path: m.path.clone(),
        leaves: m.check.and_then(|c| c.leaves).and_then(|(t, ..)| {
            let k = (t / 0.01).round() as usize;
            m.path.get(k).copied()
        }),
        axes: [
            format!("a (m), along {:?}", m.plane.u),
            format!("b (m), along {:?}", m.plane.v),
        ],
    }
}
