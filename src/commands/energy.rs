//! `ddarm least-energy --world NAME`: Appendix 5 (2), the path between two points in a given
//! time that minimises the actuators' energy ∫ Σ_i |P_i| dt (each motor's power P_i = τ_i θ̇_i on
//! its own: `analysis::energy`), for the target impedance.
//!
//! **A direct method.** The world's first case gives the task: a `sine-series` path from
//! `x0.start` to `x0.path.end_m` in `x0.path.duration_s` under its time law. The path's shape is
//! parametrised by N sine coefficients per axis, X = A + (B − A)s + Σ_k c_k sin(kπs)
//! (`controllers::path`), so that every candidate keeps the end points and the time law, and
//! the cost is the controller's model's energy along it with the tip on the plan
//! (`controllers::space::Space::plan_energy_j`, every 2 ms) — plus a penalty where a candidate
//! leaves the reach (1000 J) or needs more than an actuator's limit (100 J per unit of ratio
//! over 1). argmin's Nelder–Mead minimises it from the straight line (all c_k = 0), with an
//! initial simplex of 2 cm steps.
//!
//! With `--write` the world file's line marked `# least-energy: written by ...` is replaced by
//! the case's new `set`, so the world runs the path found beside the straight line.

use super::Common;
use crate::experiment::{Case, Experiment};
use anyhow::{bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use controllers::space::Space;
use controllers::{Geometry, Path};
use nalgebra::Vector2;

/// The mark on the world file's line that `--write` replaces.
pub const MARK: &str =
    "# least-energy: written by `cargo run -- least-energy --world least-energy --write`";

#[derive(clap::Args, Clone, Debug)]
pub struct EnergyCli {
    /// Sine coefficients per axis.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=8))]
    pub modes: u32,
    /// Nelder–Mead iterations at most.
    #[arg(long, default_value_t = 600)]
    pub max_iters: u64,
    /// Replace the world file's marked line with the path found.
    #[arg(long)]
    pub write: bool,
}

/// The task and the model it is planned on.
#[derive(Clone, Copy)]
pub struct Task<'a> {
    pub case: &'a Case,
    pub space: Space<'a>,
    pub elbow: f64,
    pub t0_s: f64,
    pub t1_s: f64,
}

impl<'a> Task<'a> {
    /// From a world's case whose X0 is a sine-series path.
    pub fn new(case: &'a Case, target: &'a controllers::CartesianTarget) -> Result<Self> {
        let cfg = &case.cfg;
        let file = case.world.path.display();
        let Some(plan) = &cfg.controller.path.plan else {
            bail!("{file}: least-energy needs [x0.path] with shape = \"sine-series\" (the task: x0.start to end_m in duration_s)");
        };
        if !matches!(plan.geometry, Geometry::SineSeries { .. }) {
            bail!("{file}: least-energy needs x0.path.shape = \"sine-series\"");
        }
        if cfg.plant.link3.is_none() {
            bail!("{file}: least-energy needs link 3 (plant.with_link3 = true)");
        }
        Ok(Self {
            case,
            space: cfg.space(target),
            elbow: cfg.elbow_sign(),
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
        self.space
            .plan_energy_j(&self.path(c), self.elbow, self.t0_s, self.t1_s, 0.002)
    }
}

impl CostFunction for Task<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, c: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(match self.energy(c) {
            Some((e, peak)) => e + 100.0 * (peak - 1.0).max(0.0),
            None => 1000.0,
        })
    }
}

/// What the optimisation found.
pub struct Found {
    pub coeffs: Vec<f64>,
    pub straight_j: f64,
    pub found_j: f64,
    pub peak_ratio: f64,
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
    let res = Executor::new(*task, solver)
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

pub fn run(common: &Common, cli: &EnergyCli) -> Result<()> {
    let Some(name) = &common.world else {
        bail!("least-energy needs --world NAME (e.g. least-energy)");
    };
    let exp = Experiment::open(name, &common.sets, &common.knobs)?;
    let case = exp.cases.first().context("the world has no runs")?;
    let target = super::space::target_of(case, "least-energy")?;
    let task = Task::new(case, &target)?;
    let f = optimise(&task, cli.modes as usize, cli.max_iters)?;
    println!(
        "least-energy {}: {} → {} in {:.2} s",
        exp.name,
        fmt(case.cfg.controller.path.start),
        fmt(task.path(&f.coeffs).at(task.t1_s).x0),
        task.t1_s - task.t0_s
    );
    println!(
        "  model energy ∫Σ|τᵢθ̇ᵢ| dt: straight line {:.4} J, path found {:.4} J ({:+.1} %), peak torque ratio {:.3}; {} Nelder–Mead iterations",
        f.straight_j,
        f.found_j,
        100.0 * (f.found_j / f.straight_j - 1.0),
        f.peak_ratio,
        f.iterations
    );
    let line = set_line(&f.coeffs);
    println!("  {line}");
    if cli.write {
        let text = std::fs::read_to_string(&exp.path)
            .with_context(|| format!("{}: cannot read", exp.path.display()))?;
        let marked = text.lines().filter(|l| l.contains(MARK)).count();
        if marked != 1 {
            bail!(
                "{}: --write replaces the one line that ends with `{MARK}` (found {marked}); put it as the `set` of the least-energy case",
                exp.path.display()
            );
        }
        let out: Vec<String> = text
            .lines()
            .map(|l| {
                if l.contains(MARK) {
                    line.clone()
                } else {
                    l.to_string()
                }
            })
            .collect();
        let tmp = crate::output::tmp_path(&exp.path);
        std::fs::write(&tmp, out.join("\n") + "\n")
            .and_then(|()| std::fs::rename(&tmp, &exp.path))
            .with_context(|| format!("{}: cannot write", exp.path.display()))?;
        println!("wrote      {}", exp.path.display());
    }
    Ok(())
}

fn fmt(x: Vector2<f64>) -> String {
    format!("({:.3}, {:.3}) m", x[0], x[1])
}
