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
use anyhow::{bail, Context, Result};
use ddarm::experiment::Experiment;
use nalgebra::Vector2;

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
use ddarm::analysis::least_energy::{optimise, set_line, Task, MARK};

pub fn run(common: &Common, cli: &EnergyCli) -> Result<()> {
    let Some(name) = &common.world else {
        bail!("least-energy needs --world NAME (e.g. least-energy)");
    };
    let exp = Experiment::open(name, &common.sets, &common.knobs)?;
    let case = exp.cases.first().context("the world has no runs")?;
    let task = Task::new(case)?;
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
        let tmp = ddarm::output::tmp_path(&exp.path);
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
