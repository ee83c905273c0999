//! The identification run on the simulated plant, through the controller's eyes — encoder
//! counts and its own commands only: the paper's (section 3.3, Appendix 2) and least squares on
//! an exciting trajectory ([`identify_least_squares`], issue 25). `ddarm identify`
//! (`commands::identify`) and the tests both call it.
//!
//! For each joint in turn the world is run with the law (23) of
//! [`controllers::identify`] — joint 2 on link 2 alone, joint 3 on the whole arm with joint 2
//! held — released by a step of the virtual spring's equilibrium. The turning points of the
//! encoder angle give the double amplitudes; (A10) and (A11) give I, D and Cf. The result is a
//! model file (TOML, `[link2]` and `[link3]` tables of `inertia_kgm2`, `viscous_nms_rad`,
//! `coulomb_nm`) that any world can name as its controller's model (`model.file`).

use crate::channels;
use crate::experiment::Experiment;
use crate::input::{World, WorldError};
use crate::outcome::RunOutput;
use crate::params::{Knobs, RunConfig};
use crate::sim::SimError;
use controllers::identify::{fit_decay, turning_points, IdentifiedJoint};
use controllers::identify_ls::{
    identify_ls, DriveBelief, LoggedTick, LsError, LsFit, LsOptions, PARAM_NAMES,
};
use controllers::LinkParams;
use std::fmt::Write;
use std::path::Path;

/// Why an identification could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// The world is wrong.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The run failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A release gave too little to fit.
    #[error("joint {joint}: {problem}")]
    Fit {
        /// 2 or 3.
        joint: u8,
        /// What the fit lacked.
        problem: String,
    },
    /// The regression could not answer.
    #[error("least squares: {0}")]
    Ls(#[from] LsError),
    /// The model file could not be written.
    #[error("{path}: cannot write the model file")]
    Write {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// One joint's identification run and its fit.
pub struct JointRun {
    /// 2 or 3.
    pub joint: u8,
    /// The release's run configuration.
    pub cfg: RunConfig,
    /// What it produced.
    pub out: RunOutput,
    /// The fit of (24)–(26).
    pub fit: IdentifiedJoint,
    /// The plant's true values, for the report.
    pub truth: LinkParams,
}

/// The overrides that turn `world` into joint `joint`'s identification run. The spring is
/// evaluated on the angle predicted half a control period ahead (`estimator.lead_s` = T/2): held
/// by the zero-order hold, a sampled spring acts T/2 late on average, which takes K·T/2 of
/// damping away — 60 N·m/rad × 1 ms = 0.06 N·m·s on joint 2, more than its D2 = 0.057.
///
/// On the 3-DOF arm joint 1 swings on the whole arm with joints 2 and 3 held hanging, and joints
/// 2 and 3 are released as on the 2-DOF arm, axis 1 fixed (`arm.kind = "dd2"`), as the paper
/// identified them.
fn overrides(world: &World, joint: u8, lead_s: f64, user: &[String]) -> Vec<String> {
    let id = &world.spec.identify;
    let spec = match joint {
        1 => id.joint1,
        2 => id.joint2,
        _ => id.joint3,
    };
    let dd3 = world.spec.arm.kind == crate::input::file::ArmKind::Dd3;
    let mut v = Vec::new();
    if dd3 && joint > 1 {
        v.push("arm.kind='dd2'".to_string());
    }
    v.extend([
        "controller.law='identify'".to_string(),
        format!("identify.swing={joint}"),
        "x0.start=[0.0,0.0]".into(),
        format!("x0.step=[{:?},0.0]", spec.step_rad),
        "x0.step_at_s=0.5".into(),
        "x0.velocity=[0.0,0.0]".into(),
        format!("duration_s={:?}", spec.duration_s),
        format!("estimator.lead_s={lead_s:?}"),
    ]);
    if joint == 1 {
        v.push("initial.q_rad=[0.0,0.0,0.0]".into());
    } else if joint == 2 {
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
    let joints: &[u8] = if base.spec.arm.kind == crate::input::file::ArmKind::Dd3 {
        &[1, 2, 3]
    } else {
        &[2, 3]
    };
    for &joint in joints {
        runs.push(release(path, &base, joint, period_s, user_sets, knobs)?);
    }
    Ok(runs)
}

/// Joint `joint`'s release on the plant of the world `base` (file `path`) and its fit.
fn release(
    path: &Path,
    base: &World,
    joint: u8,
    period_s: f64,
    user_sets: &[String],
    knobs: &Knobs,
) -> Result<JointRun, IdentifyError> {
    // The hold's T/2, and the output delay the controller itself believes in: its
    // computation time and its amplifier's data-sheet lag, from its own `[controller.drive]`
    // (or `[estimator] output_delay_s`) — never the plant's `[actuation]`.
    let lead_s = 0.5 * period_s + base.output_delay_s()?;
    let sets = overrides(base, joint, lead_s, user_sets);
    let case = Experiment::base(path, &sets, knobs)?;
    let out = case.simulate()?;
    let cfg = case.cfg;
    let pulse = std::f64::consts::TAU / f64::from(cfg.encoder.pulses_per_rev);
    let counts = out
        .trace
        .channel(channels::COUNT.joint(usize::from(joint)))
        .ok_or_else(|| IdentifyError::Fit {
            joint,
            problem: "no encoder channel".into(),
        })?;
    let t = out.trace.time_s();
    // From the release on (the step at 0.5 s).
    let from = t.iter().position(|&x| x >= 0.5).unwrap_or(0);
    let angle: Vec<f64> = counts[from..].iter().map(|c| c * pulse).collect();
    let turns = turning_points(&t[from..], &angle, 1.5 * pulse);
    let spring = match (cfg.controller.law, cfg.spatial.as_ref().map(|s| &s.law)) {
        (_, Some(crate::params::SpatialLaw::Release(r))) => r.spring_nm_rad,
        (controllers::Law::Identify(t), _) => t.spring_nm_rad,
        _ => 0.0,
    };
    let fit = fit_decay(&turns, spring, 10.0 * pulse).ok_or_else(|| IdentifyError::Fit {
            joint,
            problem: format!(
                "{} turning points: too few swings above 10 pulses to fit (A10); give a larger step_rad, a stiffer spring or a longer duration_s",
                turns.len()
            ),
        })?;
    let truth = match (joint, cfg.plant.link1) {
        (1, Some(l1)) => axis1_truth(&cfg, l1),
        (2, _) => cfg.plant.link2,
        _ => cfg.plant.link3.unwrap_or(cfg.plant.link2),
    };
    Ok(JointRun {
        joint,
        cfg,
        out,
        fit,
        truth,
    })
}

/// Axis 1's true values as its release sees them: its link's friction, and the inertia the
/// whole arm has about axis 1 with links 2 and 3 hanging, M11(0) of the plant's chain (Table 3's
/// 0.72 kg·m², by docs/paper.md §11's split).
fn axis1_truth(cfg: &RunConfig, link1: LinkParams) -> LinkParams {
    let chain = cfg.plant.chain();
    let mut data = chain.data();
    let m = controllers::chain::crba(&chain, &mut data, &vec![0.0; chain.dof()]);
    LinkParams {
        inertia_kgm2: m[(0, 0)],
        ..link1
    }
}

/// Which identification `ddarm identify` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// The paper's: virtual-spring releases, one joint at a time, (A10)/(A11).
    Paper,
    /// Least squares on the rigid-body dynamics in integral form over an exciting trajectory
    /// of both joints (controllers::identify_ls).
    LeastSquares,
    /// A 3-DOF or URDF arm's base parameters, armature and friction on a designed Fourier
    /// excitation (controllers::identify_chain; [`crate::chain_identification`]).
    Chain,
}

impl Method {
    /// The model file each method writes unless told otherwise, for the arm `arm` (the URDF
    /// arm's named by its file's stem: `models/identified-panda.toml`).
    pub fn default_model_file(self, arm: &crate::input::file::ArmSpec) -> String {
        use crate::input::file::ArmKind;
        match (self, arm.kind) {
            (Method::Paper, ArmKind::Dd3) => "models/identified-dd3-paper.toml".into(),
            (Method::Paper, _) => "models/identified-paper.toml".into(),
            (Method::LeastSquares, ArmKind::Dd3) => "models/identified-dd3-ls.toml".into(),
            (Method::LeastSquares, _) => "models/identified.toml".into(),
            (Method::Chain, ArmKind::Dd3) => "models/identified-dd3.toml".into(),
            (Method::Chain, _) => {
                let stem = arm
                    .urdf
                    .as_deref()
                    .and_then(|u| Path::new(u).file_stem())
                    .map_or_else(|| "urdf".to_string(), |s| s.to_string_lossy().into_owned());
                let short = stem.split('_').next().unwrap_or(&stem).to_string();
                format!("models/identified-{short}.toml")
            }
        }
    }

    /// The method a world's arm is identified by unless told: the chain identification on the
    /// 3-DOF and URDF arms, least squares on the 2-DOF arm.
    pub fn default_for(arm: crate::input::file::ArmKind) -> Self {
        match arm {
            crate::input::file::ArmKind::Dd2 => Method::LeastSquares,
            _ => Method::Chain,
        }
    }

    /// The `--method` value.
    pub fn name(self) -> &'static str {
        match self {
            Method::Paper => "paper",
            Method::LeastSquares => "least-squares",
            Method::Chain => "chain",
        }
    }
}

/// The least-squares identification's run and its fit.
pub struct LsRun {
    /// The excitation's run configuration.
    pub cfg: RunConfig,
    /// What it produced.
    pub out: RunOutput,
    /// The regression's result.
    pub fit: LsFit,
    /// The plant's true links 2 and 3, for the report.
    pub truth: [LinkParams; 2],
    /// The plant's computation delay less the controller's belief of it: what ε should find
    /// (0 on the defaults).
    pub delay_error_s: f64,
    /// On the 3-DOF arm: joint 1's virtual-spring release (the exciting trajectory moves joints
    /// 2 and 3 only, axis 1 fixed).
    pub axis1: Option<JointRun>,
}

impl LsRun {
    /// The truth of each of [`LsFit::params`], in order (ε's: the plant's computation delay
    /// less the controller's belief).
    pub fn truths(&self) -> [f64; 7] {
        let [a, b] = self.truth;
        [
            a.inertia_kgm2,
            a.viscous_nms_rad,
            a.coulomb_nm,
            b.inertia_kgm2,
            b.viscous_nms_rad,
            b.coulomb_nm,
            self.delay_error_s,
        ]
    }

    /// The identified links: the model's (the plant's numbers where the file gives nothing)
    /// with inertia, viscous and Coulomb friction replaced.
    pub fn links(&self) -> [LinkParams; 2] {
        let p = self.fit.params;
        let m = self.cfg.controller.model;
        let mut a = m.link2;
        let mut b = m.link3.unwrap_or(m.link2);
        (a.inertia_kgm2, a.viscous_nms_rad, a.coulomb_nm) = (p[0].value, p[1].value, p[2].value);
        (b.inertia_kgm2, b.viscous_nms_rad, b.coulomb_nm) = (p[3].value, p[4].value, p[5].value);
        [a, b]
    }
}

/// The overrides that turn `world` into the exciting run: both joints moved by the law
/// `excite` from the lower ends of their strokes.
fn ls_overrides(world: &World, user: &[String]) -> Vec<String> {
    let e = &world.spec.identify.excitation;
    let q2 = e.joint2.center_rad - e.joint2.half_stroke_rad;
    let phi = e.joint3.center_rad - e.joint3.half_stroke_rad;
    let mut v = Vec::new();
    if world.spec.arm.kind == crate::input::file::ArmKind::Dd3 {
        // Joints 2 and 3 with axis 1 fixed, as the paper identified them.
        v.push("arm.kind='dd2'".to_string());
    }
    v.extend([
        "controller.law='excite'".to_string(),
        "plant.with_link3=true".into(),
        format!("initial.q_rad=[{q2:?},{:?}]", q2 + phi),
        format!("duration_s={:?}", e.duration_s),
        format!("rates.steps_per_control={}", e.steps_per_control),
    ]);
    v.extend(user.iter().cloned());
    v
}

/// The exciting run steps the physics `identify.excitation.steps_per_control` times per control
/// period of the world: refused, in the identification's words and naming both settings, where
/// that count does not divide the world's period into whole nanoseconds (the run would fail
/// on a `rates.steps_per_control` the world never set).
fn check_excitation_rates(world: &World, user: &[String]) -> Result<(), IdentifyError> {
    let steps = world.spec.identify.excitation.steps_per_control;
    let period_s = world.spec.rates.control_period_s;
    let period_ns = (period_s * 1e9).round();
    let overridden = user
        .iter()
        .any(|s| s.starts_with("rates.steps_per_control"));
    if overridden || steps == 0 || !period_ns.is_finite() || period_ns % f64::from(steps) == 0.0 {
        return Ok(());
    }
    Err(IdentifyError::World(world.invalid(
        "identify.excitation.steps_per_control",
        format!(
            "identify's exciting run takes {steps} physics steps per control period, and this world's rates.control_period_s = {period_s} s ({period_ns} ns) does not split into {steps} steps of whole nanoseconds: set identify.excitation.steps_per_control to a divisor of {period_ns} (the world's own rates.steps_per_control = {} is one), or run identify on a world with a 2 ms period",
            world.spec.rates.steps_per_control
        ),
    )))
}

/// Runs the exciting motion on the plant of the world file at `path` and fits its log.
pub fn identify_least_squares(
    path: &Path,
    user_sets: &[String],
    knobs: &Knobs,
) -> Result<LsRun, IdentifyError> {
    let base = World::load(path, user_sets)?;
    check_excitation_rates(&base, user_sets)?;
    let sets = ls_overrides(&base, user_sets);
    let case = Experiment::base(path, &sets, knobs)?;
    let out = case.simulate()?;
    let cfg = case.cfg;
    let e = &case.world.spec.identify.excitation;
    let d = &case.world.spec.controller.drive;
    let m = cfg.controller.model;
    let drive = DriveBelief {
        compute_delay_s: d.compute_delay_s,
        amplifier_bandwidth_hz: d.amplifier_bandwidth_hz,
        dac_bits: d.dac_bits,
        range_nm: [
            m.link2.torque_limit_nm,
            m.link3.map_or(0.0, |l| l.torque_limit_nm),
        ],
    };
    let opts = LsOptions {
        window_s: e.window_s,
        max_gap_s: e.max_gap_s,
        fit_half_edges: e.fit_half_edges,
        hac_lags: e.hac_lags,
        min_speed_rad_s: e.min_speed_rad_s,
        from_s: e.start_s + 0.5,
    };
    let log: Vec<LoggedTick> = out
        .commands
        .iter()
        .map(|c| LoggedTick {
            clock: c.clock,
            samples: [c.samples[0], c.samples[1]],
            tau_cmd_nm: [c.tau_nm[0], c.tau_nm[1]],
        })
        .collect();
    let fit = identify_ls(&m, &log, &cfg.controller.control.encoder, &drive, &opts)?;
    let truth = [cfg.plant.link2, cfg.plant.link3.unwrap_or(cfg.plant.link2)];
    let delay_error_s = cfg.actuation.compute_delay_ns as f64 * 1e-9 - d.compute_delay_s;
    let axis1 = if base.spec.arm.kind == crate::input::file::ArmKind::Dd3 {
        let period_s = knobs
            .control_period_s
            .unwrap_or(base.spec.rates.control_period_s);
        Some(release(path, &base, 1, period_s, user_sets, knobs)?)
    } else {
        None
    };
    Ok(LsRun {
        cfg,
        out,
        fit,
        truth,
        delay_error_s,
        axis1,
    })
}

/// The least-squares estimates against the plant's, one line per parameter.
pub fn report_ls(r: &LsRun) -> String {
    let mut s = String::new();
    let f = &r.fit;
    let _ = writeln!(
        s,
        "windows    {} of {} used (both joints moving one way); residual RMS {:.2e} / {:.2e} N·m (joint 2 / joint 3 rows)",
        f.windows_used, f.windows_total, f.residual_rms_nm[0], f.residual_rms_nm[1]
    );
    let _ = writeln!(
        s,
        "{:<5} {:>14} {:>12} {:>14} {:>9} {:>9}  interval holds the plant's value",
        "param", "estimate", "± 95 %", "plant", "error", "± %"
    );
    for (i, (p, t)) in f.params.iter().zip(r.truths()).enumerate() {
        let holds = if p.contains(t) { "yes" } else { "NO" };
        if i == 6 {
            let _ = writeln!(
                s,
                "{:<5} {:>11.2} µs {:>9.2} µs {:>11.2} µs {:>19}  {holds}   (the torque acted this much later than the drive's stated delay)",
                PARAM_NAMES[i],
                1e6 * p.value,
                1e6 * p.half_width,
                1e6 * t,
                ""
            );
            continue;
        }
        let _ = writeln!(
            s,
            "{:<5} {:>14.8} {:>12.2e} {:>14.8} {:>+8.3}% {:>8.3}%  {holds}",
            PARAM_NAMES[i],
            p.value,
            p.half_width,
            t,
            100.0 * (p.value / t - 1.0),
            100.0 * p.half_width / t.abs(),
        );
    }
    if let Some(a) = &r.axis1 {
        s.push_str("joint 1 by its virtual-spring release (the exciting trajectory moves joints 2 and 3):\n");
        s.push_str(&report(std::slice::from_ref(a)));
    }
    s
}

/// Writes the least-squares model file: `.tmp`, then renamed.
pub fn write_model_ls(path: &Path, world: &str, r: &LsRun) -> Result<(), IdentifyError> {
    let f = &r.fit;
    let mut s = format!(
        "# Identified by `ddarm identify --world {world} --method least-squares`: both joints\n\
         # excited, least squares on the dynamics in integral form, {} of {} windows. Name this\n\
         # file as a world's `model.file`; the plant's numbers fill what it does not give (mass,\n\
         # lengths, centre of mass, torque limits). Each value's 95 % interval (Newey–West) beside it.\n",
        f.windows_used, f.windows_total
    );
    if let Some(a) = &r.axis1 {
        let _ = write!(
            s,
            "\n[link1]\n# joint 1 by its virtual-spring release: {}",
            release_numbers(a)
        );
    }
    for (j, link) in r.links().iter().enumerate() {
        let p = &f.params[3 * j..3 * j + 3];
        let _ = write!(
            s,
            "\n[link{}]\ninertia_kgm2 = {:?} # ± {:.2e}\nviscous_nms_rad = {:?} # ± {:.2e}\ncoulomb_nm = {:?} # ± {:.2e}\n",
            j + 2,
            link.inertia_kgm2,
            p[0].half_width,
            link.viscous_nms_rad,
            p[1].half_width,
            link.coulomb_nm,
            p[2].half_width
        );
    }
    write_atomically(path, &s)
}

/// `text` into `path`, whole ([`crate::output::write_whole`]).
pub(crate) fn write_atomically(path: &Path, text: &str) -> Result<(), IdentifyError> {
    crate::output::write_whole(path, text.as_bytes()).map_err(|source| IdentifyError::Write {
        path: path.display().to_string(),
        source,
    })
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
        "# Identified by `ddarm identify --world {world} --method paper`: virtual-spring releases, (A10) fit of the\n\
         # double amplitudes, (A11). Name this file as a world's `model.file`; the plant's numbers\n\
         # fill what it does not give (mass, lengths, centre of mass, torque limits).\n"
    );
    for r in runs {
        let _ = write!(s, "\n[link{}]\n# {}", r.joint, release_numbers(r));
    }
    write_atomically(path, &s)
}

/// One release's fit as a model file's lines: its numbers as a comment, then the link's
/// inertia, viscous and Coulomb friction.
fn release_numbers(r: &JointRun) -> String {
    let f = &r.fit;
    format!(
        "K = {} N·m/rad, fn = {:.5} Hz, ζ = {:.6}, Δ = {:.6} rad, {} swings\ninertia_kgm2 = {:?}\nviscous_nms_rad = {:?}\ncoulomb_nm = {:?}\n",
        f.spring_nm_rad,
        f.fn_hz,
        f.zeta,
        f.dead_band_rad,
        f.pairs.len() + 1,
        f.inertia_kgm2,
        f.viscous_nms_rad,
        f.coulomb_nm
    )
}
