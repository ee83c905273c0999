//! Appendix 5 (2), planned: the path between two points in a given time that minimises the
//! actuators' energy ∫ Σ_i |P_i| dt on the controller's model ([`optimise`] over a sine series:
//! the method is described in `commands::energy`). The command and tests/least_energy.rs use it.

use crate::analysis::space::{task_of, AnyTask, PlaneTask};
use crate::experiment::Case;
use anyhow::{bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use controllers::{Geometry, Path};
use nalgebra::Vector2;

/// The mark on the world file's line that `--write` replaces.
pub const MARK: &str =
    "# least-energy: written by `cargo run -- least-energy --world least-energy --write`";

/// The task and the model it is planned on.
pub struct Task<'a> {
    /// The world's case whose X0 is a sine-series path.
    pub case: &'a Case,
    /// The model, the target and the torque limits the energy is computed with, on (y, z).
    pub task: PlaneTask<2>,
    /// When the path starts, s.
    pub t0_s: f64,
    /// When it ends, s.
    pub t1_s: f64,
}

impl<'a> Task<'a> {
    /// From a world's case on the 2-DOF arm whose X0 is a sine-series path (its coefficients
    /// are (y, z) pairs: a 3-DOF world's plane would need its own, and is refused by name).
    pub fn new(case: &'a Case) -> Result<Self> {
        let cfg = &case.cfg;
        let file = case.world.path.display().to_string();
        let Some(plan) = &cfg.controller.path.plan else {
            bail!("{file}: least-energy needs [x0.path] with shape = \"sine-series\" (the task: x0.start to end_m in duration_s)");
        };
        if !matches!(plan.geometry, Geometry::SineSeries { .. }) {
            bail!("{file}: least-energy needs x0.path.shape = \"sine-series\"");
        }
        let AnyTask::Planar(task) = task_of(cfg, &file, "least-energy")? else {
            bail!("{file}: least-energy plans on the 2-DOF arm's (y, z) (arm.kind = \"dd2\"); this world's arm turns axis 1");
        };
        Ok(Self {
            case,
            task,
            t0_s: plan.start_s,
            t1_s: plan.end_s(),
        })
    }

    /// The case's path with coefficients `c` (y1, z1, y2, z2, …).
    pub fn path(&self, c: &[f64]) -> Path {
        let mut p = self.case.cfg.controller.path.clone();
        if let Some(plan) = &mut p.plan {
            if let Geometry::SineSeries { coeffs, .. } = &mut plan.geometry {
                *coeffs = c.chunks(2).map(|k| Vector2::new(k[0], k[1])).collect();
            }
        }
        p
    }

    /// The model's energy of the path with coefficients `c`, and its peak torque ratio.
    pub fn energy(&self, c: &[f64]) -> Option<(f64, f64)> {
        let mut data = self.task.space.data();
        self.task
            .plan_energy_j(&mut data, &self.path(c), self.t0_s, self.t1_s, 0.002)
    }
}

/// The optimiser's cost: the energy, plus a penalty over the torque limits.
struct Cost<'t, 'a>(&'t Task<'a>);

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, c: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(match self.0.energy(c) {
            Some((e, peak)) => e + 100.0 * (peak - 1.0).max(0.0),
            None => 1000.0,
        })
    }
}

/// What the optimisation found.
pub struct Found {
    /// The sine-series coefficients found, (y, z) per mode, m.
    pub coeffs: Vec<f64>,
    /// The straight line's energy, J.
    pub straight_j: f64,
    /// The found path's energy, J.
    pub found_j: f64,
    /// The found path's largest torque ratio (≤ 1 stays within the motors).
    pub peak_ratio: f64,
    /// Nelder–Mead iterations used.
    pub iterations: u64,
}

/// Minimises the task's energy over `modes` coefficients per axis.
pub fn optimise(task: &Task<'_>, modes: usize, max_iters: u64) -> Result<Found> {
    let n = 2 * modes;
    let zero = vec![0.0; n];
    let mut simplex = vec![zero.clone()];
    for i in 0..n {
        let mut v = zero.clone();
        v[i] = 0.02;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-7)?;
    let res = Executor::new(Cost(task), solver)
        .configure(|s| s.max_iters(max_iters))
        .run()?;
    let state = res.state();
    let coeffs = state
        .get_best_param()
        .cloned()
        .context("the optimiser returned no parameters")?;
    let straight = task
        .energy(&zero)
        .context("the straight line leaves the reach")?;
    let found = task
        .energy(&coeffs)
        .context("the path found leaves the reach")?;
    Ok(Found {
        coeffs,
        straight_j: straight.0,
        found_j: found.0,
        peak_ratio: found.1,
        iterations: state.get_iter(),
    })
}

/// The `set` line of the least-energy case for coefficients `c`.
pub fn set_line(c: &[f64]) -> String {
    let pairs: Vec<String> = c
        .chunks(2)
        .map(|k| format!("[{:.5}, {:.5}]", k[0], k[1]))
        .collect();
    format!(
        "set = [\"x0.path.coeffs_m=[{}]\"]  {MARK}",
        pairs.join(", ")
    )
}
