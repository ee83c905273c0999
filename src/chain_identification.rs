//! The chain identification on the simulated plant (issue 38): a 3-DOF or URDF arm excited
//! along a designed Fourier series ([`controllers::fourier`]), its log fitted by least squares
//! on the base parameters, armature and friction ([`controllers::identify_chain`]), a physically
//! consistent model made from them, checked on a second run with another trajectory that was
//! never fitted, and written as a model file the controller reads. `ddarm identify --method
//! chain` (the default on these arms) and the tests call it.
//!
//! The controller side sees what a real controller sees: its encoder registers and its
//! commands of the run, its belief of its drive, and its prior (the URDF and data sheet, or
//! the 3-DOF arm's table values). The plant's own chain is read here only to judge.

use crate::experiment::Experiment;
use crate::identification::IdentifyError;
use crate::input::file::ArmKind;
use crate::input::World;
use crate::outcome::RunOutput;
use crate::params::{ExciteDesign, Knobs, RunConfig, SpatialLaw};
use controllers::chain::SerialChain;
use controllers::identify_chain::{
    base_truth, consistency, consistent_from_base, fit, prediction_error, rows, with_parameters,
    ChainFit, ChainLsOptions, ChainTick, LinkCheck, Rows,
};
use controllers::identify_ls::DriveBelief;
use controllers::regressor::{
    identification_parameters, IdentBase, EXTRA_PER_JOINT, PARAMS_PER_LINK,
};
use nalgebra::DVector;
use std::fmt::Write;
use std::path::Path;

/// The random states the base is found from and their seed (the design uses the same).
pub const BASE_STATES: usize = 200;
/// The seed of those states.
pub const BASE_SEED: u64 = 38;
/// Iterations allowed to the alternating projections onto the consistent set.
const CONSISTENCY_ITERATIONS: usize = 5000;

/// One exciting run on the plant: its configuration, output, the design's score and the rows.
pub struct ExcitedRun {
    /// The run's configuration.
    pub cfg: RunConfig,
    /// What it produced.
    pub out: RunOutput,
    /// The design's score.
    pub design: ExciteDesign,
    /// The regression's rows.
    pub rows: Rows,
    /// The largest contact force on the arm during the run, N (0: it touched nothing).
    pub contact_peak_n: f64,
    /// The design's seed.
    pub seed: u64,
}

/// What the identification found, against the plant.
pub struct ChainRun {
    /// The fitted run.
    pub fitted: ExcitedRun,
    /// The validation run (another seed).
    pub validation: ExcitedRun,
    /// The fit.
    pub fit: ChainFit,
    /// The plant's base parameters on the same base.
    pub truth: DVector<f64>,
    /// The controller's prior (its model before identification).
    pub prior: SerialChain,
    /// The identified model: the consistent full set on the prior's kinematics.
    pub identified: SerialChain,
    /// The plant's own chain (the judge's).
    pub plant: SerialChain,
    /// The consistent set and how it was found.
    pub consistent: controllers::identify_chain::Consistent,
    /// Each link of the identified model checked.
    pub checks: Vec<LinkCheck>,
    /// Validation: per joint, the window-mean torque's RMS error over its RMS, for the
    /// identified model, the prior, and the plant's own parameters (the floor the motion
    /// reconstruction leaves).
    pub validation_error: [Vec<f64>; 3],
    /// The wall time of the whole identification, s.
    pub wall_s: f64,
}

fn refuse(problem: impl Into<String>) -> IdentifyError {
    IdentifyError::Fit {
        joint: 0,
        problem: problem.into(),
    }
}

/// The overrides of the exciting run with the design's `seed`.
fn overrides(world: &World, seed: u64, user: &[String]) -> Vec<String> {
    let f = &world.spec.identify.fourier;
    let mut v = vec![
        "controller.law='excite'".to_string(),
        format!("identify.fourier.seed={seed}"),
        format!("duration_s={:?}", f.duration_s),
    ];
    if f.steps_per_control > 0 {
        v.push(format!("rates.steps_per_control={}", f.steps_per_control));
    }
    if f.solver_substeps > 0 {
        v.push(format!("rates.solver_substeps={}", f.solver_substeps));
    }
    v.extend(user.iter().cloned());
    v
}

/// Runs the exciting motion of `seed` on the plant of `path` and cuts its log into rows.
fn excite(
    path: &Path,
    world: &World,
    seed: u64,
    user: &[String],
    knobs: &Knobs,
) -> Result<ExcitedRun, IdentifyError> {
    let sets = overrides(world, seed, user);
    let case = Experiment::base(path, &sets, knobs)?;
    let design = match case.cfg.spatial.as_ref().map(|s| &s.law) {
        Some(SpatialLaw::Excite(_, d)) => *d,
        _ => {
            return Err(refuse(
                "the exciting run did not get the chain's excitation law",
            ))
        }
    };
    let out = case.simulate()?;
    let cfg = case.cfg;
    let prior = prior_chain(&cfg);
    let n = prior.dof();
    let log: Vec<ChainTick> = out
        .commands
        .iter()
        .map(|c| ChainTick {
            clock: c.clock,
            samples: c.samples[..n].to_vec(),
            tau_cmd_nm: c.tau_nm[..n].to_vec(),
        })
        .collect();
    let f = &case.world.spec.identify.fourier;
    let d = &case.world.spec.controller.drive;
    let drive = DriveBelief {
        compute_delay_s: d.compute_delay_s,
        amplifier_bandwidth_hz: d.amplifier_bandwidth_hz,
        dac_bits: d.dac_bits,
        range_nm: [0.0; 2],
    };
    let range: Vec<f64> = prior.joints.iter().map(|j| j.torque_limit_nm).collect();
    let opts = ChainLsOptions {
        window_s: f.window_s,
        max_gap_s: f.max_gap_s,
        fit_half_edges: f.fit_half_edges,
        hac_lags: f.hac_lags,
        min_speed_rad_s: f.min_speed_rad_s,
        from_s: f.start_s + f.ramp_s,
    };
    let rows = rows(
        &prior,
        &log,
        &cfg.controller.control.encoder,
        &drive,
        &range,
        &opts,
    )
    .map_err(|e| refuse(e.to_string()))?;
    let contact_peak_n = out
        .trace
        .channel(crate::channels::CONTACT_NORMAL_N)
        .map_or(0.0, |c| c.iter().fold(0.0f64, |a, v| a.max(v.abs())));
    Ok(ExcitedRun {
        cfg,
        out,
        design,
        rows,
        contact_peak_n,
        seed,
    })
}

/// The controller's model chain of a run (its prior in an identification run).
pub fn prior_chain(cfg: &RunConfig) -> SerialChain {
    cfg.spatial.as_ref().map_or_else(
        || SerialChain::dd2(&cfg.controller.model),
        |s| s.chain(&cfg.controller.model),
    )
}

/// The plant's own chain of a run.
pub fn plant_chain(cfg: &RunConfig) -> SerialChain {
    cfg.plant
        .urdf
        .as_ref()
        .map_or_else(|| cfg.plant.chain(), |u| u.chain.clone())
}

/// Identifies the chain of the world at `path`: the exciting run, the fit, the consistent
/// model, the validation run.
pub fn identify_chain(
    path: &Path,
    user_sets: &[String],
    knobs: &Knobs,
) -> Result<ChainRun, IdentifyError> {
    let t0 = std::time::Instant::now();
    let world = World::load(path, user_sets)?;
    if world.spec.arm.kind == ArmKind::Dd2 {
        return Err(refuse(
            "the chain identification is the 3-DOF and URDF arms' (their controller takes a chain's model file); the 2-DOF arm's is `--method least-squares` or `--method paper`",
        ));
    }
    // A URDF arm's prior is its description, which the plant deviates from; with no [model]
    // the controller would start from the plant itself. (The 3-DOF arm's prior is its table
    // values, the plant's own: it has no deviation, and the prior only picks the null space.)
    if world.spec.arm.kind == ArmKind::Urdf && world.spec.model.is_none() && !knobs.perfect_model {
        return Err(refuse(format!(
            "{}: the world has no [model] section, so the controller's prior would be the plant itself: give an empty [model] (the URDF and data sheet as described) or the prior's scales",
            path.display()
        )));
    }
    let f = &world.spec.identify.fourier;
    let fitted = excite(path, &world, f.seed, user_sets, knobs)?;
    let validation = excite(path, &world, f.validation_seed, user_sets, knobs)?;
    let prior = prior_chain(&fitted.cfg);
    let plant = plant_chain(&fitted.cfg);
    let base = IdentBase::of_chain(&prior, BASE_STATES, BASE_SEED);
    let fit = fit(&fitted.rows, &base, f.hac_lags).map_err(|e| refuse(e.to_string()))?;
    let truth = base_truth(&plant, &base);
    let pi_b = DVector::from_iterator(base.len(), fit.estimates.iter().map(|e| e.value));
    let widths = DVector::from_iterator(base.len(), fit.estimates.iter().map(|e| e.half_width));
    let consistent = consistent_from_base(&base, &pi_b, &widths, &prior, CONSISTENCY_ITERATIONS);
    let x = consistent.x.clone();
    let identified = with_parameters(&prior, &x);
    let checks = consistency(&identified);
    let validation_error = [
        prediction_error(&validation.rows, &x),
        prediction_error(&validation.rows, &identification_parameters(&prior)),
        prediction_error(&validation.rows, &identification_parameters(&plant)),
    ];
    Ok(ChainRun {
        fitted,
        validation,
        fit,
        truth,
        prior,
        identified,
        plant,
        consistent,
        checks,
        validation_error,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

impl ChainRun {
    /// Base parameters whose interval is below `share` of their value: (count, how many of
    /// those lie within `share` of the truth, the worst error among them as a share).
    pub fn sharp_within(&self, share: f64) -> (usize, usize, f64) {
        let (mut count, mut within, mut worst) = (0, 0, 0.0f64);
        for (e, t) in self.fit.estimates.iter().zip(self.truth.iter()) {
            if e.half_width < share * e.value.abs() {
                count += 1;
                let err = (e.value - t).abs() / t.abs().max(1e-300);
                worst = worst.max(err);
                if err <= share {
                    within += 1;
                }
            }
        }
        (count, within, worst)
    }

    /// Per joint, the extra parameters (armature, viscous, Coulomb) that are their own base
    /// parameters: (joint, which 0/1/2, estimate, truth).
    pub fn extras(&self) -> Vec<(usize, usize, controllers::identify_ls::Estimate, f64)> {
        let n = self.prior.dof();
        let truth_x = identification_parameters(&self.plant);
        let mut v = Vec::new();
        for i in 0..n {
            for k in 0..EXTRA_PER_JOINT {
                let e = PARAMS_PER_LINK * n + EXTRA_PER_JOINT * i + k;
                if let Some(pos) = self.fit.base.own(e) {
                    v.push((i, k, self.fit.estimates[pos], truth_x[e]));
                }
            }
        }
        v
    }
}

/// The identification against the plant, as `ddarm identify` prints it.
pub fn report_chain(r: &ChainRun) -> String {
    let mut s = String::new();
    let d = &r.fitted.design;
    let (used, total) = r.fit.windows;
    let _ = writeln!(
        s,
        "excitation Fourier series, cond(W_b) {:.1} (best draw {:.1}); reaches {:.0} % of the range, {:.0} % of the top speed, {:.0} % of the torque share allowed; contact {:.2} N",
        d.condition,
        d.condition_first,
        100.0 * d.range_share,
        100.0 * d.speed_share,
        100.0 * d.torque_share,
        r.fitted.contact_peak_n
    );
    let _ = writeln!(
        s,
        "windows    {used} of {total} used (every joint moving one way); {} base parameters of {}",
        r.fit.base.len(),
        (PARAMS_PER_LINK + EXTRA_PER_JOINT) * r.prior.dof()
    );
    s.push_str(&parameter_table(r));
    let holds = r
        .fit
        .estimates
        .iter()
        .zip(r.truth.iter())
        .filter(|(e, t)| e.contains(**t))
        .count();
    let _ = writeln!(
        s,
        "intervals  {holds} of {} hold the plant's value (95 % would hold about {:.0}: the rest are off by a bias the noise does not cover)",
        r.fit.estimates.len(),
        0.95 * r.fit.estimates.len() as f64
    );
    let (count, within, worst) = r.sharp_within(0.01);
    let _ = writeln!(
        s,
        "sharp      {count} base parameters with an interval below 1 % of their value: {within} within 1 % of the plant's (worst {:.3} %)",
        100.0 * worst
    );
    let names = ["armature", "viscous", "Coulomb"];
    for (i, k, e, t) in r.extras() {
        let err = if t.abs() > 0.0 {
            format!("{:+.3} %", 100.0 * (e.value - t) / t.abs())
        } else {
            format!("(plant 0: {:+.2e})", e.value)
        };
        let _ = writeln!(
            s,
            "joint {} {:<9} {:>12.6} ± {:.2e}  plant {:>12.6}  {err}",
            i + 1,
            names[k],
            e.value,
            e.half_width,
            t,
        );
    }
    let grouped: Vec<String> = r
        .fit
        .base
        .grouped_extras
        .iter()
        .map(|&e| controllers::regressor::parameter_names(r.prior.dof())[e].clone())
        .collect();
    if !grouped.is_empty() {
        let _ = writeln!(
            s,
            "grouped    {} (not separable from the rigid body's base parameters)",
            grouped.join(", ")
        );
    }
    let c = &r.consistent;
    let bad: Vec<String> = r
        .checks
        .iter()
        .filter(|c| !c.failures.is_empty())
        .map(|c| format!("{}: {}", c.name, c.failures.join("; ")))
        .collect();
    if !bad.is_empty() {
        let _ = writeln!(s, "NOT consistent: {}", bad.join(" | "));
    } else if c.exact {
        let _ = writeln!(s, "consistent every link (mass, inertia about the centre of mass, triangle inequality, armature and friction ≥ 0), reproducing the base exactly, after {} projections", c.iterations);
    } else {
        let _ = writeln!(s, "consistent every link, after {} projections the base parameters off the estimate by at most {:.2} × their 95 % half-width (no consistent set reproduces the estimate exactly: it lies just outside the consistent set)", c.iterations, c.off_base);
    }
    let pct = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{:.2}", 100.0 * x))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(s, "validation another trajectory (seed {}), never fitted: the window-mean torque's RMS error / its RMS, % per joint", r.validation.seed);
    let _ = writeln!(s, "  identified  {}", pct(&r.validation_error[0]));
    let _ = writeln!(s, "  prior       {}", pct(&r.validation_error[1]));
    let _ = writeln!(
        s,
        "  plant       {}   (the plant's own parameters: the floor of the motion's reconstruction)",
        pct(&r.validation_error[2])
    );
    let _ = writeln!(
        s,
        "cost       {:.1} s wall for both runs, the fit and the validation",
        r.wall_s
    );
    s
}

/// The base parameters against the plant's, one line each.
fn parameter_table(r: &ChainRun) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<44} {:>13} {:>10} {:>13} {:>9} {:>8}  holds",
        "base parameter", "estimate", "± 95 %", "plant", "error", "± %"
    );
    let scale = r.truth.amax();
    for ((name, e), t) in r
        .fit
        .base
        .names()
        .iter()
        .zip(&r.fit.estimates)
        .zip(r.truth.iter())
    {
        let short: String = name.chars().take(44).collect();
        // A parameter that is 0 in the plant (a symmetric link's product of inertia): its
        // error as a share means nothing; its interval says whether 0 is found.
        let (err, width) = if t.abs() > 1e-9 * scale {
            (
                format!("{:>+8.3}%", 100.0 * (e.value - t) / t.abs()),
                format!("{:>7.3}%", 100.0 * e.half_width / e.value.abs().max(1e-300)),
            )
        } else {
            (format!("{:>9}", "(0)"), format!("{:>8}", "—"))
        };
        let _ = writeln!(
            s,
            "{:<44} {:>13.6e} {:>10.2e} {:>13.6e} {err} {width}  {}",
            short,
            e.value,
            e.half_width,
            t,
            if e.contains(*t) { "yes" } else { "NO" }
        );
    }
    s
}

/// The model file of an identified chain: `[source]` (where it came from; the model does not
/// read it) and one `[[joint]]` table per joint; each base parameter with its interval as a
/// comment. Written whole (`.tmp`, then renamed).
pub fn write_model_chain(path: &Path, world: &str, r: &ChainRun) -> Result<(), IdentifyError> {
    let (used, total) = r.fit.windows;
    let mut s = format!(
        "# Identified by `ddarm identify --world {world}`: a Fourier excitation (cond(W_b) {:.1}),\n\
         # least squares on the dynamics in integral form over {used} of {total} windows, {} base\n\
         # parameters with their 95 % intervals (Newey–West) below; the full set is the physically\n\
         # consistent one that reproduces them exactly, nearest the prior (the URDF and data sheet).\n\
         # Name this file as a world's `model.file` for this arm.\n",
        r.fitted.design.condition,
        r.fit.base.len()
    );
    for (name, e) in r.fit.base.names().iter().zip(&r.fit.estimates) {
        let _ = writeln!(s, "#   {name} = {:.9e} ± {:.2e}", e.value, e.half_width);
    }
    let _ = write!(
        s,
        "\n[source]\nworld = {:?}\nmethod = \"chain\"\nwindows = {used}\n",
        world
    );
    for j in &r.identified.joints {
        let i = j.inertia_com_kgm2;
        let _ = write!(
            s,
            "\n[[joint]]\nname = {:?}\nmass_kg = {:?}\ncom_m = [{:?}, {:?}, {:?}]\ninertia_kgm2 = [{:?}, {:?}, {:?}, {:?}, {:?}, {:?}]\narmature_kgm2 = {:?}\nviscous_nms_rad = {:?}\ncoulomb_nm = {:?}\n",
            j.name,
            j.mass_kg,
            j.com_m.x,
            j.com_m.y,
            j.com_m.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
            j.armature_kgm2,
            j.viscous_nms_rad,
            j.coulomb_nm
        );
    }
    crate::identification::write_atomically(path, &s)
}
