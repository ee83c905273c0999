//! Appendix 5's impedance-controllable space Ω of a world (`controllers::space`) mapped over a
//! plane of the workspace — the 2-DOF arm's (y, z), or a 3-DOF world's path plane (`[x0.plane]`,
//! the vertical plane x = 0 by default): for each point of a grid the largest torque ratio
//! |τ_i| / τ_max,i of the motors under the world's target, a motion and a contact-force range in
//! every direction (12 around the circle on the 2-DOF arm; the axes and the cube's diagonals, 14,
//! on the 3-DOF arm), which motor sets it, and the stability layer (ζ_eff per task axis of the
//! target's inertia ratio there against the chain's lag); with the world's own path, the first
//! time and motor where the path leaves Ω ([`map`]). `controllable-space` (the command),
//! `figures`, the energy channels and the tests use it.
//!
//! One path for both arms ([`PlaneTask`]); a URDF arm is refused by name (`Space::new`: more
//! joints than task axes).
//!
//! The dynamics are the controller's model's (what a planner on the arm's computer knows); the
//! limits are the world's actuator ratings (`plant.link*.torque_limit_nm`).

use crate::analysis::theory::paper_chain_lag_s;
use crate::experiment::Case;
use crate::output::space_map::{MapCell, MapData};
use crate::params::{PathPlane, RunConfig};
use anyhow::{anyhow, bail, Result};
use controllers::chain::{dd3_inverse_kinematics, relative_angles, ChainData, SerialChain};
use controllers::space::{circle, sphere, spread, Demand, PlanState, Space, TorqueRatio};
use controllers::task_law::{TaskAxes, TaskTarget};
use controllers::{Law, Reference};
use nalgebra::{SVector, Vector2, Vector3};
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

/// A world's task on its plane: Ω on the controller's model, where the plane's (a, b) is on
/// the task's axes, the inverse kinematics on the run's branch within the joints' ranges, and
/// the directions each demand is tried in.
pub struct PlaneTask<const N: usize> {
    /// Ω's inputs.
    pub space: Space<N>,
    /// The plane (the 2-DOF arm's is the vertical plane x = 0, (a, b) = (y, z)).
    pub plane: PathPlane,
    /// The joint angles with the tip at a task point, None out of reach or out of range.
    ik: Box<dyn Fn(&SVector<f64, N>) -> Option<SVector<f64, N>>>,
    /// The unit directions of the demands.
    pub directions: Vec<SVector<f64, N>>,
    /// The arm's reach from the origin, m.
    pub reach_m: f64,
    /// The paper's number of the first motor (2 on the 2-DOF arm, 1 with axis 1).
    pub first_motor: usize,
    /// Whether axis 1 turns the arm (its axis is a singular line).
    pub axis1: bool,
}

/// A world's task on the 2-DOF or the 3-DOF arm.
pub enum AnyTask {
    /// The paper's arm on (y, z).
    Planar(PlaneTask<2>),
    /// The 3-DOF arm on (x, y, z), its path on a plane.
    Spatial(PlaneTask<3>),
}

impl<const N: usize> PlaneTask<N> {
    /// The plane's point (a, b) on the task's axes.
    pub fn point(&self, a: f64, b: f64) -> SVector<f64, N> {
        let p = self.plane.point(a, b);
        SVector::from_fn(|i, _| p[self.space.axes.0[i]])
    }

    /// The plane's vector (a, b) (a rate or an acceleration) on the task's axes.
    pub fn vector(&self, v: Vector2<f64>) -> SVector<f64, N> {
        let p = self.plane.vector(v[0], v[1]);
        SVector::from_fn(|i, _| p[self.space.axes.0[i]])
    }

    /// The joint angles with the tip at the task point `x`.
    pub fn ik(&self, x: &SVector<f64, N>) -> Option<SVector<f64, N>> {
        (self.ik)(x)
    }

    /// A plan's state on the arm: the angles at X0, Ẋ0 and Ẍ0 on the task's axes.
    pub fn state(&self, r: &Reference) -> Option<PlanState<N>> {
        Some(PlanState {
            q_rad: self.ik(&self.point(r.x0[0], r.x0[1]))?,
            xd_m_s: self.vector(r.xd0),
            xdd_m_s2: self.vector(r.xdd0),
        })
    }

    /// The model's energy along the case's plan from `t0_s` to `t1_s`, and its peak torque
    /// ratio (`Space::plan_energy_j`).
    pub fn plan_energy_j(
        &self,
        data: &mut ChainData,
        path: &controllers::Path,
        t0_s: f64,
        t1_s: f64,
        dt_s: f64,
    ) -> Option<(f64, f64)> {
        self.space
            .plan_energy_j(data, |t| self.state(&path.at(t)), t0_s, t1_s, dt_s)
    }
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

/// The task of a run on the 2-DOF or the 3-DOF arm under the Cartesian law, for `command`;
/// an error naming `file` on a one-link arm, another law, or a URDF arm (more joints than task
/// axes, `Space::new`).
pub fn task_of(cfg: &RunConfig, file: &str, command: &str) -> Result<AnyTask> {
    let model = &cfg.controller.model;
    let needs_law = || {
        anyhow!("{file}: {command} needs the Cartesian law (controller.law = \"cartesian\"): its points are tip positions")
    };
    let elbow = cfg.elbow_sign();
    let (l2, l3) = match cfg.plant.link3 {
        Some(l3) => (cfg.plant.link2.length_m, l3.length_m),
        None => bail!("{file}: {command} needs link 3 (plant.with_link3 = true)"),
    };
    let Some(sp) = cfg.spatial.as_ref() else {
        let Law::Cartesian(t) = cfg.controller.law else {
            return Err(needs_law());
        };
        let mut space = Space::new(
            SerialChain::dd2(model),
            TaskAxes::PLANAR,
            TaskTarget::from(&t),
            cfg.controller.control.acceleration_term,
        )?;
        space.limits_nm = Vector2::from(cfg.plant.torque_limits_nm());
        let (model, range) = (*model, cfg.plant.joint_range_rad);
        return Ok(AnyTask::Planar(PlaneTask {
            space,
            plane: PathPlane::VERTICAL,
            ik: Box::new(move |x| {
                let q = relative_angles(model.inverse_kinematics(*x, elbow)?);
                (0..2).all(|i| q[i].abs() <= range[i]).then_some(q)
            }),
            directions: circle(12),
            reach_m: l2 + l3,
            first_motor: 2,
            axis1: false,
        }));
    };
    let target = *sp.target().ok_or_else(needs_law)?;
    let space = Space::new(
        sp.chain(model),
        TaskAxes::SPATIAL,
        target,
        cfg.controller.control.acceleration_term,
    )
    .map_err(|e| anyhow!("{file}: {command}: {e}"))?;
    let (model, ranges) = (*model, cfg.plant.chain_ranges_rad());
    Ok(AnyTask::Spatial(PlaneTask {
        space,
        plane: sp.plane,
        ik: Box::new(move |p| {
            let q = dd3_inverse_kinematics(&model, *p, elbow)?;
            (0..3).all(|i| q[i].abs() <= ranges[i][1]).then_some(q)
        }),
        directions: sphere(),
        reach_m: l2 + l3,
        first_motor: 1,
        axis1: true,
    }))
}

/// One grid point of Ω.
#[derive(Clone, Debug)]
pub struct Cell {
    /// The point's coordinates (a, b) on the plane, m ((y, z) on the 2-DOF arm).
    pub ab_m: [f64; 2],
    /// The largest torque ratio of the demand there.
    pub ratio: f64,
    /// The motor (chain index) that sets it.
    pub joint: usize,
    /// The motor torques of that worst demand, N·m.
    pub tau_nm: Vec<f64>,
    /// The worst demand's contact force on the tip, per task axis, N.
    pub force_n: Vec<f64>,
    /// ξ per task axis: the target's mass over the tip's own inertia there.
    pub xi: Vec<f64>,
    /// The effective damping ratio per task axis with the chain's lag (≤ 0: unstable).
    pub zeta_eff: Vec<f64>,
}

impl Cell {
    /// Whether the stability layer keeps this point (ζ_eff > 0 on every axis).
    pub fn stable(&self) -> bool {
        self.zeta_eff.iter().all(|&z| z > 0.0)
    }
}

/// Where the world's path goes against Ω.
#[derive(Clone, Copy, Debug)]
pub struct PathCheck {
    /// The largest ratio along the path, its motor (chain index) and when, s.
    pub peak: (f64, usize, f64),
    /// The first time the ratio exceeds 1: (t s, motor index, its torque N·m, the ratio).
    pub leaves: Option<(f64, usize, f64, f64)>,
    /// The first time the path is on an unstable point, s.
    pub unstable_at_s: Option<f64>,
}

/// The map and what it was computed for.
#[derive(Clone, Debug)]
pub struct SpaceMap {
    /// The world it was computed for.
    pub world: String,
    /// The plane, and the 3-DOF arm's names of its axes (None on the 2-DOF arm's (y, z)).
    pub plane: Option<PathPlane>,
    /// The task's axis names.
    pub axes: Vec<&'static str>,
    /// The paper's number of the first motor.
    pub first_motor: usize,
    /// Ω's grid points.
    pub cells: Vec<Cell>,
    /// The grid's spacing, m.
    pub grid_m: f64,
    /// The speed, acceleration and force the map is computed for.
    pub demand: Demand,
    /// The number of directions each demand is tried in.
    pub directions: usize,
    /// The chain's lag the stability layer is computed with, s.
    pub lag_s: f64,
    /// The plan's X0 every 10 ms, on the plane.
    pub path: Vec<[f64; 2]>,
    /// Where the path goes against Ω (None without a plan that moves).
    pub check: Option<PathCheck>,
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
struct Plan {
    /// (t s, X0 and its rates) every 10 ms of the run.
    states: Vec<(f64, Reference)>,
    /// The speed, acceleration and force the map is computed for.
    demand: Demand,
    /// The lag the stability layer is computed with, s.
    lag_s: f64,
}

/// The plan of `cfg` with the command line's choices.
fn plan(cfg: &RunConfig, cli: &SpaceCli) -> Plan {
    let path = &cfg.controller.path;
    let n = (cfg.duration_ns / 10_000_000) as usize;
    let states: Vec<(f64, Reference)> = (0..=n)
        .map(|k| {
            let t = k as f64 * 0.01;
            (t, path.at(t))
        })
        .collect();
    let peak = |f: fn(&Reference) -> f64| states.iter().map(|(_, r)| f(r)).fold(0.0, f64::max);
    let demand = Demand {
        speed_m_s: cli.speed_m_s.unwrap_or_else(|| peak(|r| r.xd0.norm())),
        accel_m_s2: cli.accel_m_s2.unwrap_or_else(|| peak(|r| r.xdd0.norm())),
        force_n: cli.force_n,
    };
    let lag_s = cli.lag_s.unwrap_or_else(|| {
        if cfg.controller.control.mid_hold {
            0.0
        } else {
            paper_chain_lag_s(cfg.controller.control.period_s, cfg)
        }
    });
    Plan {
        states,
        demand,
        lag_s,
    }
}

/// Computes Ω for `case` with the command line's choices, on the 2-DOF arm's (y, z) or a 3-DOF
/// world's path plane.
pub fn map(case: &Case, cli: &SpaceCli) -> Result<SpaceMap> {
    let file = case.world.path.display().to_string();
    let task = task_of(&case.cfg, &file, "controllable-space")?;
    check_options(cli)?;
    Ok(match &task {
        AnyTask::Planar(t) => map_on(case, cli, t),
        AnyTask::Spatial(t) => map_on(case, cli, t),
    })
}

fn map_on<const N: usize>(case: &Case, cli: &SpaceCli, task: &PlaneTask<N>) -> SpaceMap {
    let cfg = &case.cfg;
    let Plan {
        states,
        demand,
        lag_s,
    } = plan(cfg, cli);
    let space = &task.space;
    let mut data = space.data();
    let mut speeds = vec![SVector::zeros()];
    if demand.speed_m_s > 0.0 {
        speeds.extend(spread(0.5 * demand.speed_m_s, &task.directions));
        speeds.extend(spread(demand.speed_m_s, &task.directions));
    }
    let accels = spread(demand.accel_m_s2, &task.directions);
    let forces = spread(demand.force_n, &task.directions);
    let steps = (task.reach_m / cli.grid_m).ceil() as i64;
    let mut cells = Vec::new();
    for ib in -steps..=steps {
        for ia in -steps..=steps {
            let (a, b) = (ia as f64 * cli.grid_m, ib as f64 * cli.grid_m);
            let p = Vector3::from(task.plane.point(a, b));
            // Near the reach's edge, and on axis 1 (where q1 is undefined), J is near-singular:
            // not a point to plan on.
            if task.reach_m - p.norm() < 0.5 * cli.grid_m
                || (task.axis1 && p.x.hypot(p.y) < 0.5 * cli.grid_m)
            {
                continue;
            }
            let Some(q) = task.ik(&task.point(a, b)) else {
                continue;
            };
            let (Some(worst), Some(lambda), Some(zeta)) = (
                space.worst_of(&mut data, &q, &speeds, &accels, &forces),
                space.tip_inertia_kg(&mut data, &q),
                space.effective_zeta(&mut data, &q, lag_s),
            ) else {
                continue;
            };
            cells.push(Cell {
                ab_m: [a, b],
                ratio: worst.ratio,
                joint: worst.joint,
                tau_nm: worst.tau_nm.as_slice().to_vec(),
                force_n: worst.force_n.as_slice().to_vec(),
                xi: space
                    .target
                    .mass_kg
                    .component_div(&lambda)
                    .as_slice()
                    .to_vec(),
                zeta_eff: zeta.as_slice().to_vec(),
            });
        }
    }
    // The world's own path against Ω, state by state: its exact X0, Ẋ0, Ẍ0, the force in every
    // direction.
    let moving = states.iter().any(|(_, r)| r.xd0 != Vector2::zeros());
    let mut check: Option<PathCheck> = None;
    for (t, r) in states.iter().filter(|_| moving) {
        let Some(s) = task.state(r) else { continue };
        let Some(w): Option<TorqueRatio<N>> =
            space.worst_of(&mut data, &s.q_rad, &[s.xd_m_s], &[s.xdd_m_s2], &forces)
        else {
            continue;
        };
        let stable = space
            .effective_zeta(&mut data, &s.q_rad, lag_s)
            .is_some_and(|z| z.iter().all(|&v| v > 0.0));
        let c = check.get_or_insert(PathCheck {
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
    SpaceMap {
        world: case.label(),
        // The 2-DOF arm's plane is (y, z) itself: named in the report only for the 3-DOF arm.
        plane: task.axis1.then_some(task.plane),
        axes: task
            .space
            .axes
            .0
            .iter()
            .map(|&a| ["x", "y", "z"][a])
            .collect(),
        first_motor: task.first_motor,
        cells,
        grid_m: cli.grid_m,
        demand,
        directions: task.directions.len(),
        lag_s,
        path: states.iter().map(|(_, r)| [r.x0[0], r.x0[1]]).collect(),
        check,
    }
}

/// What the command prints.
pub fn report(m: &SpaceMap) -> String {
    let mut s = String::new();
    let inside = m.cells.iter().filter(|c| c.ratio <= 1.0).count();
    let stable = m.cells.iter().filter(|c| c.stable()).count();
    let both = m
        .cells
        .iter()
        .filter(|c| c.ratio <= 1.0 && c.stable())
        .count();
    let d = m.demand;
    let on = match m.plane {
        Some(p) => format!(
            " on the plane origin {:?} m + u {:?} a + v {:?} b",
            p.origin_m, p.u, p.v
        ),
        None => String::new(),
    };
    let each = match m.plane {
        Some(_) => format!(", each in {} directions", m.directions),
        None => String::new(),
    };
    let _ = writeln!(
        s,
        "Ω of {}{on}: {} reachable points every {:.0} mm; demand |Ẋ| ≤ {:.3} m/s, |Ẍ0| ≤ {:.3} m/s², steady |Fe| ≤ {:.2} N{each}",
        m.world,
        m.cells.len(),
        1e3 * m.grid_m,
        d.speed_m_s,
        d.accel_m_s2,
        d.force_n
    );
    let every = match m.plane {
        Some(_) => format!(", every axis {}", m.axes.join(", ")),
        None => String::new(),
    };
    let _ = writeln!(
        s,
        "  torque layer: {inside} within the limits (ratio ≤ 1); stability layer (θ̈ lag {:.2} ms{every}): {stable} with ζ_eff > 0; in Ω: {both}",
        1e3 * m.lag_s
    );
    if m.plane.is_some() {
        let unstable_x = m.cells.iter().filter(|c| c.zeta_eff[0] <= 0.0).count();
        let _ = writeln!(
            s,
            "  unstable along x (axis 1's direction): {unstable_x} of {} points",
            m.cells.len()
        );
    }
    let Some(c) = m.check else {
        let _ = writeln!(s, "  the world's X0 does not move: no path to check");
        return s;
    };
    let (ratio, joint, t) = c.peak;
    let _ = writeln!(
        s,
        "  path: peak ratio {ratio:.3} (motor {}) at t = {t:.2} s",
        joint + m.first_motor
    );
    match c.leaves {
        Some((t, joint, tau, ratio)) => {
            let _ = writeln!(
                s,
                "  path LEAVES Ω at t = {t:.2} s: motor {} needs {:.3} N·m (ratio {ratio:.3})",
                joint + m.first_motor,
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
    s
}

/// The map's title: the demand (and the plane) it was computed for.
pub fn map_title(m: &SpaceMap) -> String {
    let on = if m.plane.is_some() {
        " on its path's plane (a, b)"
    } else {
        ""
    };
    format!(
        "impedance-controllable space of {}{on}: speed ≤ {:.2} m/s, acceleration ≤ {:.2} m/s², |Fe| ≤ {:.1} N",
        m.world, m.demand.speed_m_s, m.demand.accel_m_s2, m.demand.force_n
    )
}

/// The names of the map's two coordinates, as the CSV and the plot give them.
pub fn coordinate_names(m: &SpaceMap) -> [String; 2] {
    match m.plane {
        Some(p) => [
            format!("a (m), along {:?}", p.u),
            format!("b (m), along {:?}", p.v),
        ],
        None => ["y (m)".into(), "z (m)".into()],
    }
}

/// What the PNG and the recording draw.
pub fn map_of(m: &SpaceMap) -> MapData {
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
        axes: coordinate_names(m),
    }
}
