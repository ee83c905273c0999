//! `[estimator]` and `[controller]`: the state estimator's settings and the law with its target
//! impedance, (28) for the joint law, (12)/(A17) for the Cartesian law, (23) for the
//! identification; the target from (A13) or given directly.

use crate::input::check::{check_dac_bits, check_finite, check_nonneg, check_pos, finite_vec};
use crate::input::file::{ExciteJointSpec, LawKind, TargetMode, TargetSpec};
use crate::input::{World, WorldError};
use crate::params::PlantParams;
use crate::params::SpatialLaw;
use controllers::collision::{CollisionConfig, ObserverVelocity, Reaction, Residual};
use controllers::controller::JointRelease;
use controllers::edge_rate::EdgeRateBandwidth;
use controllers::excite::{Excitation, JointExcitation, MAX_SPEEDS};
use controllers::fallback::ContactFallback;
use controllers::identify::{IdJoint, IdentifyTarget};
use controllers::settings::CoulombAdaptation;
use controllers::task_law::{Posture, TaskTarget};
use controllers::{ArmModel, CartesianTarget, EstimatorConfig, JointTarget, Law};
use nalgebra::{Vector2, Vector3};

pub fn estimator(world: &World) -> Result<EstimatorConfig, WorldError> {
    let s = &world.spec;
    let est = &s.estimator;
    for (k, v) in [
        ("estimator.velocity_timeout_s", est.velocity_timeout_s),
        ("estimator.accel_cutoff_hz", est.accel_cutoff_hz + 1.0),
        ("estimator.force_cutoff_hz", est.force_cutoff_hz + 1.0),
        ("estimator.observer_hz", est.observer_hz),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(world.invalid(k, "must be finite: cut-offs ≥ 0 (0 = off), the timeout and the observer bandwidth > 0"));
        }
    }
    for (k, v) in [
        (
            "estimator.kalman_disturbance_psd",
            est.kalman_disturbance_psd,
        ),
        ("estimator.kalman_edge_sigma_rad", est.kalman_edge_sigma_rad),
        ("estimator.kalman_rate_relax_s", est.kalman_rate_relax_s),
        ("estimator.momentum_hz", est.momentum_hz),
        ("estimator.kalman_accel_psd", est.kalman_accel_psd + 1.0),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(world.invalid(k, "must be finite: the Kalman PSD of the disturbance, its edge accuracy and the momentum bandwidth > 0; the acceleration PSD ≥ 0"));
        }
    }
    output_delay_s(world)?;
    Ok(EstimatorConfig {
        velocity: est.velocity,
        velocity_timeout_s: est.velocity_timeout_s,
        accel_stencil: est.accel_stencil,
        accel_cutoff_hz: est.accel_cutoff_hz,
    })
}

/// The force estimate's edge-rate low-pass (`estimator.force_edge_share` > 0), checked.
pub fn force_bandwidth(world: &World) -> Result<Option<EdgeRateBandwidth>, WorldError> {
    let est = &world.spec.estimator;
    let share = est.force_edge_share;
    if !(share.is_finite() && share >= 0.0) {
        return Err(world.invalid(
            "estimator.force_edge_share",
            format!("must be finite and ≥ 0, 0 = no edge-rate low-pass (got {share})"),
        ));
    }
    if share == 0.0 {
        return Ok(None);
    }
    if !(est.force_min_hz.is_finite() && est.force_min_hz > 0.0) {
        return Err(world.invalid(
            "estimator.force_min_hz",
            format!("must be finite and > 0 (got {})", est.force_min_hz),
        ));
    }
    if !(est.force_max_hz.is_finite() && est.force_max_hz >= est.force_min_hz) {
        return Err(world.invalid(
            "estimator.force_max_hz",
            format!(
                "must be finite and ≥ estimator.force_min_hz = {} (got {})",
                est.force_min_hz, est.force_max_hz
            ),
        ));
    }
    Ok(Some(EdgeRateBandwidth {
        share,
        min_hz: est.force_min_hz,
        max_hz: est.force_max_hz,
    }))
}

/// `[controller.fallback]`, checked: `Some` when enabled.
pub fn fallback(world: &World) -> Result<Option<ContactFallback>, WorldError> {
    let f = &world.spec.controller.fallback;
    if !f.enabled {
        return Ok(None);
    }
    for (k, v) in [
        ("controller.fallback.hold_s", f.hold_s),
        ("controller.fallback.entry_n", f.entry_n),
        ("controller.fallback.release_s", f.release_s),
        ("controller.fallback.release_n", f.release_n),
        ("controller.fallback.ramp_s", f.ramp_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(world.invalid(k, format!("must be finite and > 0 (got {v})")));
        }
    }
    let s = &world.spec;
    if s.controller.feedback != controllers::settings::Feedback::Force
        || s.estimator.acceleration != crate::input::file::AccelSource::Kalman
    {
        return Err(world.invalid(
            "controller.fallback.enabled",
            "the fallback blends the force law with the paper's on the Kalman filter's held joints: it needs controller.feedback = 'force' and estimator.acceleration = 'kalman'",
        ));
    }
    Ok(Some(ContactFallback {
        hold_s: f.hold_s,
        entry_n: f.entry_n,
        release_s: f.release_s,
        release_n: f.release_n,
        ramp_s: f.ramp_s,
    }))
}

/// `estimator.force_window_s` (> 0: the held contact's windowed estimate), checked. It acts
/// while the fallback's detector holds a contact, so without the fallback it has no effect.
pub fn force_window(world: &World) -> Result<Option<f64>, WorldError> {
    let w = world.spec.estimator.force_window_s;
    if !(w.is_finite() && (0.0..=1.0).contains(&w)) {
        return Err(world.invalid(
            "estimator.force_window_s",
            format!("must be between 0 (off) and 1 s (got {w})"),
        ));
    }
    Ok((w > 0.0).then_some(w))
}

/// `estimator.adapt_coulomb_tau_s` (> 0: online Coulomb friction), checked. It learns only
/// while the fallback's detector holds no contact, so it needs the fallback.
pub fn adapt_coulomb(world: &World) -> Result<Option<CoulombAdaptation>, WorldError> {
    let est = &world.spec.estimator;
    let tau = est.adapt_coulomb_tau_s;
    if !(tau.is_finite() && tau >= 0.0) {
        return Err(world.invalid(
            "estimator.adapt_coulomb_tau_s",
            format!("must be finite and ≥ 0, 0 = off (got {tau})"),
        ));
    }
    if tau == 0.0 {
        return Ok(None);
    }
    let v = est.adapt_coulomb_min_speed_rad_s;
    if !(v.is_finite() && v > 0.0) {
        return Err(world.invalid(
            "estimator.adapt_coulomb_min_speed_rad_s",
            format!("must be finite and > 0 (got {v})"),
        ));
    }
    if !world.spec.controller.fallback.enabled {
        return Err(world.invalid(
            "estimator.adapt_coulomb_tau_s",
            "the adaptation learns only while no contact is held, which the fallback's detector (the improved chain) decides: set controller.fallback.enabled = true, or adapt_coulomb_tau_s = 0; on a world with paper-chain cases give it to the improved case only (its `[[case]] set`, or `sweep --variant` with the improved chain)",
        ));
    }
    Ok(Some(CoulombAdaptation {
        time_constant_s: tau,
        min_speed_rad_s: v,
    }))
}

/// The controller's belief of its output delay: `[estimator] output_delay_s` if the world
/// states it, else the delay `[controller.drive]` implies (computation + 1/(2π f_amplifier)).
/// It never reads the plant's `[actuation]`.
pub fn output_delay_s(world: &World) -> Result<f64, WorldError> {
    let s = &world.spec;
    let d = &s.controller.drive;
    for (k, v) in [
        ("controller.drive.compute_delay_s", d.compute_delay_s),
        (
            "controller.drive.amplifier_bandwidth_hz",
            d.amplifier_bandwidth_hz,
        ),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(world.invalid(k, format!("must be finite and ≥ 0, 0 = ideal (got {v})")));
        }
    }
    let (key, delay) = match s.estimator.output_delay_s {
        Some(v) => ("estimator.output_delay_s", v),
        None => ("controller.drive", d.delay_s()),
    };
    if !(delay.is_finite() && (0.0..1.0).contains(&delay)) {
        return Err(world.invalid(
            key,
            format!("the time from a tick to its torque acting must be ≥ 0 and under 1 s (got {delay} s)"),
        ));
    }
    Ok(delay)
}

/// The D/A resolution the controller writes its commands at: `[controller.drive] dac_bits`
/// with `quantize_commands`, else 0 (it commands the computed torque and the D/A rounds it).
/// It never reads the plant's `[actuation]`.
pub fn command_dac_bits(world: &World) -> Result<u32, WorldError> {
    let d = &world.spec.controller.drive;
    let ideal = "a D/A the controller takes as ideal";
    check_dac_bits(world, "controller.drive.dac_bits", d.dac_bits, ideal)?;
    if d.quantize_commands && d.dac_bits == 0 {
        return Err(world.invalid(
            "controller.drive.quantize_commands",
            "needs the D/A's resolution, controller.drive.dac_bits > 0 (or set it false)",
        ));
    }
    Ok(if d.quantize_commands { d.dac_bits } else { 0 })
}

pub fn law(world: &World, plant: &PlantParams, model: &ArmModel) -> Result<Law, WorldError> {
    let s = &world.spec;
    let link3 = plant.link3;
    let c = &s.controller;
    let t = &c.target;
    if plant.urdf.is_some()
        && !matches!(
            c.law,
            LawKind::None | LawKind::Cartesian | LawKind::Excite | LawKind::Motion
        )
    {
        return Err(world.invalid(
            "controller.law",
            format!(
                "a URDF arm runs `cartesian`, `excite`, `motion` or `none` (got `{}`)",
                format!("{:?}", c.law).to_lowercase()
            ),
        ));
    }
    Ok(match c.law {
        LawKind::None => Law::None,
        LawKind::Joint => {
            if link3.is_some() {
                return Err(world.invalid("controller.law", "`joint` is the 1-DOF law (28): set plant.with_link3 = false, or use `cartesian`"));
            }
            let (m, b, k) = target_mbk(world, t, 1, model.link2.inertia_kgm2)?[0];
            Law::Joint(JointTarget {
                inertia_kgm2: m,
                damping_nms_rad: b,
                stiffness_nm_rad: k,
            })
        }
        // The 3-DOF arm's releases run on the chain controller (`spatial_law`): the planar
        // settings carry no law.
        LawKind::Identify if plant.link1.is_some() => Law::None,
        LawKind::Identify => {
            let id = &s.identify;
            let (joint, spec) = match (id.swing, link3.is_some()) {
                (2, false) => (IdJoint::Two, id.joint2),
                (3, true) => (IdJoint::Three, id.joint3),
                (2, true) => return Err(world.invalid("identify.swing", "joint 2 is identified on link 2 alone (its Table 3 inertia is J02): set plant.with_link3 = false")),
                (3, false) => return Err(world.invalid("identify.swing", "joint 3 needs link 3: set plant.with_link3 = true")),
                (n, _) => return Err(world.invalid("identify.swing", format!("must be 2 or 3 (got {n})"))),
            };
            let key = if joint == IdJoint::Two {
                "identify.joint2.spring_nm_rad"
            } else {
                "identify.joint3.spring_nm_rad"
            };
            let (hold_kp_nm_rad, hold_kd_nms_rad) = hold_gains(world)?;
            Law::Identify(IdentifyTarget {
                joint,
                spring_nm_rad: check_pos(world, key, spec.spring_nm_rad)?,
                hold_kp_nm_rad,
                hold_kd_nms_rad,
            })
        }
        // The 3-DOF and URDF arms' excitation is the chain's Fourier series (`excite_chain`),
        // run by the chain controller: the planar settings carry no law.
        LawKind::Excite if plant.link1.is_some() || plant.urdf.is_some() => Law::None,
        // The varied motion runs on the chain controller (`motion_chain`).
        LawKind::Motion if plant.link1.is_some() || plant.urdf.is_some() => Law::None,
        LawKind::Motion => return Err(world.invalid(
            "controller.law",
            "`motion` drives a chain: use it on the 3-DOF arm (arm.kind = \"dd3\") or a URDF arm",
        )),
        LawKind::Excite => {
            if link3.is_none() {
                return Err(world.invalid(
                    "controller.law",
                    "`excite` moves both joints: set plant.with_link3 = true",
                ));
            }
            Law::Excite(excitation(world)?)
        }
        LawKind::Cartesian => {
            if link3.is_none() {
                return Err(world.invalid(
                    "controller.law",
                    "`cartesian` needs link 3: set plant.with_link3 = true, or use `joint`",
                ));
            }
            // On the 3-DOF arm the target has x, y, z: the planar law's settings take (y, z).
            let n = if plant.link1.is_some() || plant.urdf.is_some() {
                3
            } else {
                2
            };
            let axes = target_mbk(world, t, n, crate::params::PAPER_REFERENCE_MASS_KG)?;
            let (y, z) = (axes[n - 2], axes[n - 1]);
            let target = CartesianTarget {
                mass_kg: Vector2::new(y.0, z.0),
                damping_n_s_m: Vector2::new(y.1, z.1),
                stiffness_n_m: Vector2::new(y.2, z.2),
            };
            Law::Cartesian(target)
        }
    })
}

/// `identify.hold_kp_nm_rad` and `hold_kd_nms_rad`, checked: the PD servo holding the joints
/// that do not swing.
fn hold_gains(world: &World) -> Result<(f64, f64), WorldError> {
    let id = &world.spec.identify;
    Ok((
        check_nonneg(world, "identify.hold_kp_nm_rad", id.hold_kp_nm_rad)?,
        check_nonneg(world, "identify.hold_kd_nms_rad", id.hold_kd_nms_rad)?,
    ))
}

/// The 3-DOF arm's law: the Cartesian law's target on x, y, z, the identification law on one
/// joint, or none.
pub fn spatial_law(world: &World) -> Result<SpatialLaw, WorldError> {
    let s = &world.spec;
    match s.controller.law {
        LawKind::None => Ok(SpatialLaw::None),
        LawKind::Cartesian => {
            let axes = target_mbk(
                world,
                &s.controller.target,
                3,
                crate::params::PAPER_REFERENCE_MASS_KG,
            )?;
            let col = |f: fn(&(f64, f64, f64)) -> f64| Vector3::from_iterator(axes.iter().map(f));
            Ok(SpatialLaw::Cartesian(TaskTarget {
                mass_kg: col(|a| a.0),
                damping_n_s_m: col(|a| a.1),
                stiffness_n_m: col(|a| a.2),
            }))
        }
        LawKind::Identify => {
            let id = &s.identify;
            let (spec, key) = match id.swing {
                1 => (id.joint1, "identify.joint1.spring_nm_rad"),
                2 => (id.joint2, "identify.joint2.spring_nm_rad"),
                3 => (id.joint3, "identify.joint3.spring_nm_rad"),
                n => {
                    return Err(world.invalid(
                        "identify.swing",
                        format!("must be 1, 2 or 3 on the 3-DOF arm (got {n})"),
                    ))
                }
            };
            let (hold_kp_nm_rad, hold_kd_nms_rad) = hold_gains(world)?;
            Ok(SpatialLaw::Release(JointRelease {
                joint: usize::from(id.swing) - 1,
                spring_nm_rad: check_pos(world, key, spec.spring_nm_rad)?,
                hold_kp_nm_rad,
                hold_kd_nms_rad,
            }))
        }
        other => Err(world.invalid(
            "controller.law",
            format!(
                "the 3-DOF arm (arm.kind = \"dd3\") runs `cartesian`, `identify`, `excite` or `none` (got `{}`)",
                format!("{other:?}").to_lowercase()
            ),
        )),
    }
}

/// The chain identification's exciting trajectory (`law = "excite"` on a 3-DOF or URDF arm):
/// `[identify.fourier]` checked, then designed on the controller's model `chain` from the
/// start pose `start` ([`controllers::fourier::design`]) — within each joint's range (the
/// section's `range_rad`, else the URDF's limits `urdf_range`) less the margin, its top speed,
/// the torque share of its limit, the keep-out plane and the links' own clearance.
pub fn excite_chain(
    world: &World,
    chain: &controllers::chain::SerialChain,
    start: &[f64],
    urdf_range: Option<&[[f64; 2]]>,
) -> Result<SpatialLaw, WorldError> {
    use controllers::fourier::{design, DesignSpec};
    let f = &world.spec.identify.fourier;
    let n = chain.dof();
    let per_joint = |key: &str, v: &[f64]| -> Result<Vec<f64>, WorldError> {
        if v.len() != n {
            return Err(world.invalid(
                &format!("identify.fourier.{key}"),
                format!("give one value per joint, {n} (got {})", v.len()),
            ));
        }
        for &x in v {
            check_pos(world, &format!("identify.fourier.{key}"), x)?;
        }
        Ok(v.to_vec())
    };
    let max_speed = per_joint("max_speed_rad_s", &f.max_speed_rad_s)?;
    let kp = per_joint("kp_nm_rad", &f.kp_nm_rad)?;
    let kd = per_joint("kd_nms_rad", &f.kd_nms_rad)?;
    let narrowed = narrowed_ranges(
        world,
        "identify.fourier",
        f.range_rad.as_deref(),
        urdf_range,
        start,
        f.range_margin_rad,
    )?;
    let share = f.torque_share;
    crate::input::check::check(
        world,
        "identify.fourier.torque_share",
        share,
        share.is_finite() && share > 0.0 && share <= 1.0,
        format_args!("a share of the torque limit, in (0, 1]"),
    )?;
    let spec = DesignSpec {
        base_hz: check_pos(world, "identify.fourier.base_hz", f.base_hz)?,
        harmonics: f.harmonics,
        ramp_s: check_nonneg(world, "identify.fourier.ramp_s", f.ramp_s)?,
        range_rad: narrowed,
        max_speed_rad_s: max_speed,
        torque_share: share,
        keep_above_z_m: f.keep_above_z_m,
        link_radius_m: check_nonneg(world, "identify.fourier.link_radius_m", f.link_radius_m)?,
        kp_nm_rad: kp,
        kd_nms_rad: kd,
        candidates: f.candidates.max(1),
        refinements: f.refinements,
        samples: f.samples.max(8),
        seed: f.seed,
    };
    let base = controllers::regressor::IdentBase::of_chain(chain, 200, 38);
    let start_s = check_nonneg(world, "identify.fourier.start_s", f.start_s)?;
    let d = design(chain, &base, start, start_s, &spec).map_err(|e| {
        let key = match e {
            controllers::fourier::DesignError::Spec(_) => "identify.fourier.harmonics",
            controllers::fourier::DesignError::Infeasible(_) => "identify.fourier",
        };
        world.invalid(key, e.to_string())
    })?;
    Ok(SpatialLaw::Excite(
        d.excitation,
        crate::params::ExciteDesign {
            condition: d.condition,
            condition_first: d.condition_first,
            range_share: d.range_share,
            speed_share: d.speed_share,
            torque_share: d.torque_share,
        },
    ))
}

/// The varied free motion (`law = "motion"` on a 3-DOF or URDF arm): `[motion]` checked, then
/// drawn on the controller's model `chain` from the start pose `start`
/// ([`controllers::motion::generate`]) within each joint's range (the section's `range_rad`,
/// else the URDF's limits `urdf_range`) less the margin, its top speed, the torque share, the
/// keep-out plane and the links' clearance.
pub fn motion_chain(
    world: &World,
    chain: &controllers::chain::SerialChain,
    start: &[f64],
    urdf_range: Option<&[[f64; 2]]>,
) -> Result<SpatialLaw, WorldError> {
    use controllers::fourier::MAX_JOINTS;
    use controllers::motion::{generate, MotionSpec};
    let m = &world.spec.motion;
    let n = chain.dof();
    if n > MAX_JOINTS {
        return Err(world.invalid(
            "controller.law",
            format!("`motion` drives at most {MAX_JOINTS} joints (the arm has {n})"),
        ));
    }
    let per_joint = |key: &str, v: &[f64]| -> Result<[f64; MAX_JOINTS], WorldError> {
        if v.len() != n {
            return Err(world.invalid(
                &format!("motion.{key}"),
                format!("give one value per joint, {n} (got {})", v.len()),
            ));
        }
        let mut out = [0.0; MAX_JOINTS];
        for (i, &x) in v.iter().enumerate() {
            out[i] = check_pos(world, &format!("motion.{key}"), x)?;
        }
        Ok(out)
    };
    let max_speed_rad_s = per_joint("max_speed_rad_s", &m.max_speed_rad_s)?;
    let kp_nm_rad = per_joint("kp_nm_rad", &m.kp_nm_rad)?;
    let kd_nms_rad = per_joint("kd_nms_rad", &m.kd_nms_rad)?;
    let narrowed = narrowed_ranges(
        world,
        "motion",
        m.range_rad.as_deref(),
        urdf_range,
        start,
        m.range_margin_rad,
    )?;
    let mut range_rad = [[0.0; 2]; MAX_JOINTS];
    let mut start_rad = [0.0; MAX_JOINTS];
    for (i, r) in narrowed.iter().enumerate() {
        range_rad[i] = *r;
        start_rad[i] = start[i];
    }
    let share = m.torque_share;
    crate::input::check::check(
        world,
        "motion.torque_share",
        share,
        share.is_finite() && share > 0.0 && share <= 1.0,
        format_args!("a share of the torque limit, in (0, 1]"),
    )?;
    for (key, x) in [
        ("motion.sine_chance", m.sine_chance),
        ("motion.rest_chance", m.rest_chance),
    ] {
        crate::input::check::check(
            world,
            key,
            x,
            (0.0..=1.0).contains(&x),
            format_args!("a chance, in [0, 1]"),
        )?;
    }
    let spec = MotionSpec {
        seed: m.seed,
        joints: n,
        start_rad,
        start_s: check_nonneg(world, "motion.start_s", m.start_s)?,
        duration_s: match m.duration_s {
            Some(d) => check_pos(world, "motion.duration_s", d)?,
            None => world.spec.duration_s,
        },
        range_rad,
        max_speed_rad_s,
        speed_share: m.speed_share,
        torque_share: share,
        keep_above_z_m: m.keep_above_z_m,
        link_radius_m: check_nonneg(world, "motion.link_radius_m", m.link_radius_m)?,
        rest_s: m.rest_s,
        sine_chance: m.sine_chance,
        rest_chance: m.rest_chance,
        kp_nm_rad,
        kd_nms_rad,
    };
    let motion = generate(chain, &spec).map_err(|e| {
        let key = if e.to_string().contains("speed share") {
            "motion.speed_share"
        } else if e.to_string().contains("rest") {
            "motion.rest_s"
        } else {
            "motion"
        };
        world.invalid(key, e.to_string())
    })?;
    Ok(SpatialLaw::Motion(std::sync::Arc::new(motion)))
}

/// Each joint's range for a designed motion (`section` = `identify.fourier` or `motion`): the
/// section's `range_rad` (one [lower, upper] per joint), else the URDF's limits `urdf_range`, a
/// continuous joint ±π about its start, narrowed by `range_margin_rad` at each end.
fn narrowed_ranges(
    world: &World,
    section: &str,
    given: Option<&[[f64; 2]]>,
    urdf_range: Option<&[[f64; 2]]>,
    start: &[f64],
    margin: f64,
) -> Result<Vec<[f64; 2]>, WorldError> {
    let n = start.len();
    let margin = check_nonneg(world, &format!("{section}.range_margin_rad"), margin)?;
    let ranges: Vec<[f64; 2]> = match (given, urdf_range) {
        (Some(r), _) if r.len() != n => {
            return Err(world.invalid(
                &format!("{section}.range_rad"),
                format!("give one [lower, upper] per joint, {n} (got {})", r.len()),
            ))
        }
        (Some(r), _) => r.to_vec(),
        (None, Some(u)) => u.to_vec(),
        (None, None) => {
            return Err(world.invalid(
                &format!("{section}.range_rad"),
                format!(
                    "the 3-DOF arm has no URDF limits: give one [lower, upper] per joint ({n})"
                ),
            ))
        }
    };
    let mut narrowed = Vec::with_capacity(n);
    for (i, [lo, hi]) in ranges.iter().copied().enumerate() {
        // A continuous joint (±∞) gets ±π about its start.
        let (lo, hi) = if lo.is_finite() && hi.is_finite() {
            (lo, hi)
        } else {
            (
                start[i] - std::f64::consts::PI,
                start[i] + std::f64::consts::PI,
            )
        };
        if hi - lo <= 2.0 * margin {
            return Err(world.invalid(
                &format!("{section}.range_margin_rad"),
                format!("joint {} has a range of {} rad: nothing is left inside a margin of {margin} rad at each end", i + 1, hi - lo),
            ));
        }
        narrowed.push([lo + margin, hi - margin]);
    }
    Ok(narrowed)
}

/// Per-axis (M, B, K) for `n` axes: (A13) from ξ (percent of `reference_mass_kg`, default
/// `default_reference`), fn and ζ, or given directly.
fn target_mbk(
    world: &World,
    t: &TargetSpec,
    n: usize,
    default_reference: f64,
) -> Result<Vec<(f64, f64, f64)>, WorldError> {
    match t.mode {
        TargetMode::Ratio => {
            let r = t.reference_mass_kg.unwrap_or(default_reference);
            if !(r.is_finite() && r > 0.0) {
                return Err(world.invalid(
                    "controller.target.reference_mass_kg",
                    format!("must be finite and > 0 (got {r})"),
                ));
            }
            let xi = finite_vec(world, "controller.target.xi_pct", &t.xi_pct, n, true)?;
            let f = finite_vec(world, "controller.target.fn_hz", &t.fn_hz, n, true)?;
            let z = finite_vec(world, "controller.target.zeta", &t.zeta, n, false)?;
            Ok((0..n)
                .map(|i| controllers::impedance::assign(r, xi[i], f[i], z[i]))
                .collect())
        }
        TargetMode::Direct => {
            let m = finite_vec(world, "controller.target.mass", &t.mass, n, true)?;
            let b = finite_vec(world, "controller.target.damping", &t.damping, n, false)?;
            let k = finite_vec(world, "controller.target.stiffness", &t.stiffness, n, false)?;
            Ok((0..n).map(|i| (m[i], b[i], k[i])).collect())
        }
    }
}

/// `[identify.excitation]` checked into the law's motion (controllers::excite).
pub fn excitation(world: &World) -> Result<Excitation, WorldError> {
    let e = &world.spec.identify.excitation;
    let joint = |name: &str, j: &ExciteJointSpec| -> Result<JointExcitation, WorldError> {
        let key = |k: &str| format!("identify.excitation.{name}.{k}");
        if j.speeds_rad_s.is_empty() || j.speeds_rad_s.len() > MAX_SPEEDS {
            return Err(world.invalid(
                &key("speeds_rad_s"),
                format!(
                    "give 1 to {MAX_SPEEDS} plateau speeds (got {})",
                    j.speeds_rad_s.len()
                ),
            ));
        }
        let mut speeds = [0.0; MAX_SPEEDS];
        for (i, v) in j.speeds_rad_s.iter().enumerate() {
            speeds[i] = check_pos(world, &key("speeds_rad_s"), *v)?;
        }
        Ok(JointExcitation {
            center_rad: check_finite(world, &key("center_rad"), j.center_rad)?,
            half_stroke_rad: check_pos(world, &key("half_stroke_rad"), j.half_stroke_rad)?,
            speeds_rad_s: speeds,
            accel_rad_s2: check_pos(world, &key("accel_rad_s2"), j.accel_rad_s2)?,
            kp_nm_rad: check_nonneg(world, &key("kp_nm_rad"), j.kp_nm_rad)?,
            kd_nms_rad: check_nonneg(world, &key("kd_nms_rad"), j.kd_nms_rad)?,
        })
    };
    Ok(Excitation {
        joints: [joint("joint2", &e.joint2)?, joint("joint3", &e.joint3)?],
        start_s: check_nonneg(world, "identify.excitation.start_s", e.start_s)?,
    })
}

/// `[controller.posture]` on a URDF arm: None when it gives no stiffness; else K_n and B_n
/// (one value, or one per joint; finite, ≥ 0) about the initial angles `q0`.
pub fn posture(world: &World, q0: &[f64]) -> Result<Option<Posture>, WorldError> {
    let p = &world.spec.controller.posture;
    if p.stiffness_nm_rad.is_empty() && p.damping_nms_rad.is_empty() {
        return Ok(None);
    }
    let n = q0.len();
    let per = |key: &str, v: &[f64]| {
        per_joint(world, key, if v.is_empty() { &[0.0] } else { v }, n, false)
    };
    Ok(Some(Posture {
        q_rad: q0.to_vec(),
        stiffness_nm_rad: per("controller.posture.stiffness_nm_rad", &p.stiffness_nm_rad)?,
        damping_nms_rad: per("controller.posture.damping_nms_rad", &p.damping_nms_rad)?,
    }))
}

/// One value for every one of `joints` joints, or one per joint, each finite and > 0
/// (`positive`) or ≥ 0; else an error at `key` saying so.
fn per_joint(
    world: &World,
    key: &str,
    v: &[f64],
    joints: usize,
    positive: bool,
) -> Result<Vec<f64>, WorldError> {
    let out = match v.len() {
        1 => vec![v[0]; joints],
        n if n == joints => v.to_vec(),
        n => {
            return Err(world.invalid(
                key,
                format!("give one value, or one per joint ({joints}); got {n}"),
            ))
        }
    };
    for &x in &out {
        if positive {
            check_pos(world, key, x)?;
        } else {
            check_nonneg(world, key, x)?;
        }
    }
    Ok(out)
}

/// `[controller.collision]` for a chain of `joints` joints at control period `period_s`: None
/// while it gives no thresholds. Every arm's (the one controller's detector).
pub fn collision(
    world: &World,
    joints: usize,
    period_s: f64,
) -> Result<Option<CollisionConfig>, WorldError> {
    use crate::input::file::{ReactionKind, ResidualKind};
    let c = &world.spec.controller.collision;
    if c.thresholds_nm.is_empty() && c.band_thresholds_nm.is_empty() {
        if c.reaction != ReactionKind::None {
            return Err(world.invalid(
                "controller.collision.reaction",
                "reacts to a detection that has no thresholds: give controller.collision.thresholds_nm",
            ));
        }
        return Ok(None);
    }
    let per = |key: &str, v: &[f64], positive: bool| per_joint(world, key, v, joints, positive);
    // With a speed schedule `thresholds_nm` is the fastest band's (given or not).
    let thresholds_nm = match (c.thresholds_nm.is_empty(), c.band_thresholds_nm.last()) {
        (true, Some(top)) => per("controller.collision.band_thresholds_nm", top, true)?,
        _ => per("controller.collision.thresholds_nm", &c.thresholds_nm, true)?,
    };
    if c.residual == ResidualKind::Model
        && c.momentum_velocity != crate::input::file::MomentumVelocityKind::Estimate
    {
        return Err(world.invalid(
            "controller.collision.momentum_velocity",
            "feeds the momentum observer: set controller.collision.residual = \"momentum\", or remove it",
        ));
    }
    let residual = match c.residual {
        ResidualKind::Model => Residual::Model,
        ResidualKind::Momentum => Residual::Momentum {
            hz: check_pos(world, "controller.collision.momentum_hz", c.momentum_hz)?,
            velocity: match c.momentum_velocity {
                crate::input::file::MomentumVelocityKind::Estimate => ObserverVelocity::Estimate,
                crate::input::file::MomentumVelocityKind::PulseInterval => {
                    ObserverVelocity::PulseInterval
                }
                crate::input::file::MomentumVelocityKind::Blend => {
                    let [lo, hi] = c.momentum_blend_rad_s;
                    crate::input::check::check(
                        world,
                        "controller.collision.momentum_blend_rad_s",
                        lo,
                        lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi,
                        format_args!("[lo, hi] with 0 ≤ lo < hi, rad/s (got [{lo}, {hi}])"),
                    )?;
                    ObserverVelocity::Blend {
                        lo_rad_s: lo,
                        hi_rad_s: hi,
                    }
                }
            },
        },
    };
    let reaction = match c.reaction {
        ReactionKind::None => None,
        ReactionKind::GravityDamping => Some(Reaction::GravityDamping {
            damping_nms_rad: per(
                "controller.collision.reaction_damping_nms_rad",
                if c.reaction_damping_nms_rad.is_empty() {
                    &[0.0]
                } else {
                    &c.reaction_damping_nms_rad
                },
                false,
            )?,
        }),
    };
    let window_s = check_pos(world, "controller.collision.window_s", c.window_s)?;
    let arm_s = check_nonneg(world, "controller.collision.arm_after_s", c.arm_after_s)?;
    let schedule = speed_schedule(world, c, joints, period_s, &thresholds_nm)?;
    Ok(Some(CollisionConfig {
        residual,
        thresholds_nm,
        reaction,
        window_ticks: ((window_s / period_s).round() as usize).max(1),
        arm_after_ticks: (arm_s / period_s).round() as u64,
        schedule,
    }))
}

/// `controller.collision.speed_bands_rad_s` and `band_thresholds_nm` checked into the
/// thresholds' schedule on the arm's speed (None without them); `thresholds_nm` must be the
/// fastest band's.
fn speed_schedule(
    world: &World,
    c: &crate::input::file::CollisionSpec,
    joints: usize,
    period_s: f64,
    thresholds_nm: &[f64],
) -> Result<Option<controllers::collision::SpeedSchedule>, WorldError> {
    if c.speed_bands_rad_s.is_empty() && c.band_thresholds_nm.is_empty() {
        return Ok(None);
    }
    {
        let bands = &c.speed_bands_rad_s;
        for (k, w) in bands.windows(2).enumerate() {
            if w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less) {
                return Err(world.invalid(
                    "controller.collision.speed_bands_rad_s",
                    format!(
                        "the bands' upper speeds must ascend (entry {} is {}, entry {} is {})",
                        k + 1,
                        w[0],
                        k + 2,
                        w[1]
                    ),
                ));
            }
        }
        for &u in bands {
            check_nonneg(world, "controller.collision.speed_bands_rad_s", u)?;
        }
        if c.band_thresholds_nm.len() != bands.len() + 1 {
            return Err(world.invalid(
                "controller.collision.band_thresholds_nm",
                format!(
                    "give one row of thresholds per speed band, {} for the {} upper speeds in speed_bands_rad_s (got {})",
                    bands.len() + 1,
                    bands.len(),
                    c.band_thresholds_nm.len()
                ),
            ));
        }
        let rows = c
            .band_thresholds_nm
            .iter()
            .map(|row| {
                per_joint(
                    world,
                    "controller.collision.band_thresholds_nm",
                    row,
                    joints,
                    true,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let window = check_pos(
            world,
            "controller.collision.speed_window_s",
            c.speed_window_s,
        )?;
        if rows.last().map(Vec::as_slice) != Some(thresholds_nm) {
            return Err(world.invalid(
                "controller.collision.thresholds_nm",
                "with band_thresholds_nm it is the fastest band's: remove it, or give the last row's values",
            ));
        }
        Ok(Some(controllers::collision::SpeedSchedule {
            upper_rad_s: bands.clone(),
            thresholds_nm: rows,
            window_ticks: ((window / period_s).round() as usize).max(1),
        }))
    }
}
