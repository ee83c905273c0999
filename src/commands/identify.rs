//! `ddarm identify`: the paper's identification (section 3.3, Appendix 2) run on the simulated
//! plant, through the controller's eyes — encoder counts only.
//!
//! For each joint in turn the world is run with the law (23) of
//! [`controllers::identify`] — joint 2 on link 2 alone, joint 3 on the whole arm with joint 2
//! held — released by a step of the virtual spring's equilibrium. The turning points of the
//! encoder angle give the double amplitudes; (A10) and (A11) give I, D and Cf. The result is a
//! model file (TOML, `[link2]` and `[link3]` tables of `inertia_kgm2`, `viscous_nms_rad`,
//! `coulomb_nm`) that any world can name as its controller's model (`model.file`).

use super::Common;
use crate::channels;
use crate::experiment::{recording, Experiment};
use crate::input::{World, WorldError};
use crate::outcome::RunOutput;
use crate::output::check_writable;
use crate::output::stream::write_rrd;
use crate::output::{Plot2D, RunRecording};
use crate::params::{Knobs, RunConfig};
use crate::sim::SimError;
use controllers::identify::{fit_decay, turning_points, IdentifiedJoint};
use controllers::LinkParams;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("joint {joint}: {problem}")]
    Fit { joint: u8, problem: String },
    #[error("{path}: cannot write the model file")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

/// One joint's identification run and its fit.
pub struct JointRun {
    pub joint: u8,
    pub cfg: RunConfig,
    pub out: RunOutput,
    pub fit: IdentifiedJoint,
    /// The plant's true values, for the report.
    pub truth: LinkParams,
}

/// The overrides that turn `world` into joint `joint`'s identification run. The spring is
/// evaluated on the angle predicted half a control period ahead (`estimator.lead_s` = T/2): held
/// by the zero-order hold, a sampled spring acts T/2 late on average, which takes K·T/2 of
/// damping away — 60 N·m/rad × 1 ms = 0.06 N·m·s on joint 2, more than its D2 = 0.057.
fn overrides(world: &World, joint: u8, lead_s: f64, user: &[String]) -> Vec<String> {
    let id = &world.spec.identify;
    let spec = if joint == 2 { id.joint2 } else { id.joint3 };
    let mut v = vec![
        "controller.law='identify'".to_string(),
        format!("identify.swing={joint}"),
        "x0.start=[0.0,0.0]".into(),
        format!("x0.step=[{:?},0.0]", spec.step_rad),
        "x0.step_at_s=0.5".into(),
        "x0.velocity=[0.0,0.0]".into(),
        format!("duration_s={:?}", spec.duration_s),
        format!("estimator.lead_s={lead_s:?}"),
    ];
    if joint == 2 {
        v.push("plant.with_link3=false".into());
        v.push("initial.q_rad=[0.0]".into());
    } else {
        v.push("plant.with_link3=true".into());
        v.push("initial.q_rad=[0.0,0.0]".into());
    }
    v.extend(user.iter().cloned());
    v
}

/// Runs and fits both joints of the plant in the world file at `path`.
pub fn identify(
    path: &Path,
    user_sets: &[String],
    knobs: &Knobs,
) -> Result<Vec<JointRun>, IdentifyError> {
    let base = World::load(path, user_sets)?;
    let period_s = knobs
        .control_period_s
        .unwrap_or(base.spec.rates.control_period_s);
    let mut runs = Vec::new();
    for joint in [2u8, 3] {
        // The hold's T/2, and the output delay the controller itself believes in: its
        // computation time and its amplifier's data-sheet lag, from its own `[controller.drive]`
        // (or `[estimator] output_delay_s`) — never the plant's `[actuation]`.
        let lead_s = 0.5 * period_s + base.output_delay_s()?;
        let sets = overrides(&base, joint, lead_s, user_sets);
        let case = Experiment::base(path, &sets, knobs)?;
        let out = case.simulate()?;
        let cfg = case.cfg;
        let pulse = std::f64::consts::TAU / f64::from(cfg.encoder.pulses_per_rev);
        let counts = out
            .trace
            .channel(channels::COUNT.at(usize::from(joint) - 2))
            .ok_or_else(|| IdentifyError::Fit {
                joint,
                problem: "no encoder channel".into(),
            })?;
        let t = out.trace.time_s();
        // From the release on (the step at 0.5 s).
        let from = t.iter().position(|&x| x >= 0.5).unwrap_or(0);
        let angle: Vec<f64> = counts[from..].iter().map(|c| c * pulse).collect();
        let turns = turning_points(&t[from..], &angle, 1.5 * pulse);
        let spring = match cfg.controller.law {
            controllers::Law::Identify(t) => t.spring_nm_rad,
            _ => 0.0,
        };
        let fit = fit_decay(&turns, spring, 10.0 * pulse).ok_or_else(|| IdentifyError::Fit {
            joint,
            problem: format!(
                "{} turning points: too few swings above 10 pulses to fit (A10); give a larger step_rad, a stiffer spring or a longer duration_s",
                turns.len()
            ),
        })?;
        let truth = if joint == 2 {
            cfg.plant.link2
        } else {
            cfg.plant.link3.unwrap_or(cfg.plant.link2)
        };
        runs.push(JointRun {
            joint,
            cfg,
            out,
            fit,
            truth,
        });
    }
    Ok(runs)
}

/// The identified values against the plant's, one line per joint.
pub fn report(runs: &[JointRun]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<6} {:>8} {:>8} {:>8} {:>9} {:>6} {:>22} {:>22} {:>22}",
        "joint",
        "K N·m/rad",
        "fn Hz",
        "ζ",
        "Δ mrad",
        "swings",
        "I kg·m² (true, err)",
        "D N·m·s (true, err)",
        "Cf N·m (true, err)"
    );
    for r in runs {
        let f = &r.fit;
        let e = |a: f64, b: f64| 100.0 * (a / b - 1.0);
        let _ = writeln!(
            s,
            "{:<6} {:>8.3} {:>8.4} {:>8.5} {:>9.3} {:>6} {:>8.5} ({:.4}, {:+.1}%) {:>8.5} ({:.4}, {:+.1}%) {:>8.5} ({:.4}, {:+.1}%)",
            r.joint,
            f.spring_nm_rad,
            f.fn_hz,
            f.zeta,
            1e3 * f.dead_band_rad,
            f.pairs.len() + 1,
            f.inertia_kgm2,
            r.truth.inertia_kgm2,
            e(f.inertia_kgm2, r.truth.inertia_kgm2),
            f.viscous_nms_rad,
            r.truth.viscous_nms_rad,
            e(f.viscous_nms_rad, r.truth.viscous_nms_rad),
            f.coulomb_nm,
            r.truth.coulomb_nm,
            e(f.coulomb_nm, r.truth.coulomb_nm),
        );
    }
    s
}

/// Writes the model file: `.tmp`, then renamed.
pub fn write_model(path: &Path, world: &str, runs: &[JointRun]) -> Result<(), IdentifyError> {
    let mut s = format!(
        "# Identified by `ddarm identify --world {world}`: virtual-spring releases, (A10) fit of the\n\
         # double amplitudes, (A11). Name this file as a world's `model.file`; the plant's numbers\n\
         # fill what it does not give (mass, lengths, centre of mass, torque limits).\n"
    );
    for r in runs {
        let f = &r.fit;
        let _ = write!(
            s,
            "\n[link{}]\n# K = {} N·m/rad, fn = {:.5} Hz, ζ = {:.6}, Δ = {:.6} rad, {} swings\ninertia_kgm2 = {:?}\nviscous_nms_rad = {:?}\ncoulomb_nm = {:?}\n",
            r.joint,
            f.spring_nm_rad,
            f.fn_hz,
            f.zeta,
            f.dead_band_rad,
            f.pairs.len() + 1,
            f.inertia_kgm2,
            f.viscous_nms_rad,
            f.coulomb_nm
        );
    }
    let io = |source| IdentifyError::Write {
        path: path.display().to_string(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, s).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// `ddarm identify`: identifies the plant of `common.world` (default `free-swing-friction`),
/// prints the fit against the truth, writes the model file and a recording of the releases.
pub fn run(common: &Common, model_out: &Path) -> anyhow::Result<()> {
    let name = common
        .world
        .clone()
        .unwrap_or_else(|| "free-swing-friction".into());
    let path = World::resolve(&name)?;
    let world_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out_path = common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("recordings").join(format!("identify-{world_name}.rrd")));
    check_writable(&out_path)?;
    check_writable(model_out)?;
    let t0 = Instant::now();
    let runs = identify(&path, &common.sets, &common.knobs)?;
    let sim_s: f64 = runs.iter().map(|r| r.cfg.duration_ns as f64 * 1e-9).sum();
    println!(
        "identify   plant of {} — {:.0} s simulated in {:.2} s wall",
        path.display(),
        sim_s,
        t0.elapsed().as_secs_f64()
    );
    print!("{}", report(&runs));
    let recs: Vec<RunRecording<'_>> = runs
        .iter()
        .map(|r| {
            let f = &r.fit;
            let xmax = f.pairs.iter().fold(0.0_f64, |a, p| a.max(p.0));
            let prefix = format!("joint{}/", r.joint);
            let mut rec = recording(&r.cfg, &prefix, &r.out.trace, &r.out.scene);
            rec.plots = vec![Plot2D {
                entity: "identify/double_amplitude".into(),
                points: f.pairs.iter().map(|p| [p.0 as f32, p.1 as f32]).collect(),
                line: [0.0, xmax]
                    .iter()
                    .map(|&x| [x as f32, (f.slope * x + f.intercept) as f32])
                    .collect(),
            }];
            rec
        })
        .collect();
    write_rrd(
        &out_path,
        &format!("identify-{world_name}"),
        "Identification: virtual-spring releases of joint 2 (link 2 alone) and joint 3 (joint 2 held); identify/double_amplitude plots X_k against X_{k+1} with the (A10) line",
        &recs,
    )?;
    write_model(model_out, &world_name, &runs)?;
    println!("model      {}", model_out.display());
    println!(
        "recording  {}; view with: rerun {}",
        out_path.display(),
        out_path.display()
    );
    Ok(())
}
