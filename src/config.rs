//! From a [`World`] plus command-line knobs to a checked [`RunConfig`]: every time converted to
//! integer nanoseconds (1 µs, 0.25 ms and 2 ms stay exact), every number range-checked, the
//! controller's model set apart from the plant.

use crate::world::{
    ContactSpec, Elbow, LawKind, ObstacleSpec, PendulumSpec, Sensing, SurfaceSpec, TargetMode,
    TargetSpec, World, WorldError,
};
use controllers::identify::{IdJoint, IdentifyTarget};
use controllers::impedance::Path;
use controllers::{
    ArmModel, CartesianTarget, ControllerConfig, EncoderSpec, EstimatorConfig, JointTarget, Law,
    LinkParams,
};
use nalgebra::Vector2;

/// Knobs the command line may turn, validated like the file.
#[derive(Clone, Debug, Default)]
pub struct Knobs {
    pub duration_s: Option<f64>,
    pub sensing: Option<Sensing>,
    pub control_period_s: Option<f64>,
    pub no_coulomb: bool,
    /// Run even if the planned X0 path needs more torque than an actuator has.
    pub allow_saturation: bool,
}

/// The true plant, as Rapier will build it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    pub link2: LinkParams,
    pub link3: Option<LinkParams>,
    pub gravity_m_s2: f64,
    /// |joint coordinate| allowed, per joint (θ2, θ3 − θ2).
    pub joint_range_rad: [f64; 2],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    Link2,
    Link3,
}

/// A known external force (the world's, not a contact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalForce {
    pub body: Body,
    /// Distance along the link's axis from its joint.
    pub at_m: f64,
    pub start_s: f64,
    pub ramp_s: f64,
    pub hold_s: f64,
    pub force_n: [f64; 2],
}

impl ExternalForce {
    /// Force at time t: linear ramp, hold, released at once.
    pub fn at(&self, t_s: f64) -> [f64; 2] {
        let s = if t_s < self.start_s || t_s >= self.start_s + self.ramp_s + self.hold_s {
            0.0
        } else if self.ramp_s > 0.0 && t_s < self.start_s + self.ramp_s {
            (t_s - self.start_s) / self.ramp_s
        } else {
            1.0
        };
        [self.force_n[0] * s, self.force_n[1] * s]
    }
}

/// What the arm can touch: the plant side only (the controller knows none of it).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
/// The world file's own sections, checked.
pub struct Environment {
    pub contact: Option<ContactSpec>,
    pub surface: Option<SurfaceSpec>,
    pub obstacle: Option<ObstacleSpec>,
    pub pendulum: Option<PendulumSpec>,
}

#[derive(Clone, Debug)]
pub struct RunConfig {
    pub name: String,
    pub description: String,
    pub plant: PlantParams,
    pub controller: ControllerConfig,
    pub sensing: Sensing,
    pub encoder: EncoderSpec,
    pub control_ns: u64,
    pub substep_ns: u64,
    pub record_ns: u64,
    pub scene_ns: u64,
    pub duration_ns: u64,
    pub solver_iterations: usize,
    /// Physics steps in soft contact are split into this many (1 = never).
    pub contact_substeps: usize,
    /// Initial absolute angles (θ2, θ3), at rest.
    pub q0_rad: [f64; 2],
    pub external: Vec<ExternalForce>,
    pub env: Environment,
}

/// The simplest form of Appendix 5's impedance-controllable space: along the planned X0 path
/// (every 10 ms), the torque the law needs to hold the target there — gravity, plus the target
/// damper on the planned velocity — against each actuator's limit. The first offending time and
/// joint is an error.
fn check_actuators(
    world: &World,
    plant: &PlantParams,
    model: &ArmModel,
    law: &Law,
    path: &Path,
    q0: [f64; 2],
    duration_ns: u64,
) -> Result<(), WorldError> {
    let limits = [
        plant.link2.torque_limit_nm,
        plant.link3.map_or(f64::INFINITY, |l| l.torque_limit_nm),
    ];
    let elbow = if q0[1] - q0[0] >= 0.0 { 1.0 } else { -1.0 };
    let steps = duration_ns / 10_000_000;
    for k in 0..=steps {
        let t = k as f64 * 0.01;
        let r = path.at(t);
        let (tau, what) = match law {
            Law::Cartesian(target) => {
                let Some(q) = model.inverse_kinematics(r.x0, elbow) else {
                    continue; // the reach check has its own message
                };
                let j = model.jacobian(q);
                let f = target.damping_n_s_m.component_mul(&r.xd0);
                let q_gen = model.gravity(q) + j.transpose() * f;
                let tau = ArmModel::motor_torques(q_gen);
                (
                    [tau[0], tau[1]],
                    format!("X0 = ({:.3}, {:.3}) m", r.x0[0], r.x0[1]),
                )
            }
            Law::Joint(target) => {
                let a = model.link2;
                let tau = a.mass_kg * model.gravity_m_s2 * a.com_m * r.x0[0].sin()
                    + target.damping_nms_rad * r.xd0[0];
                ([tau, 0.0], format!("θ0 = {:.3} rad", r.x0[0]))
            }
            _ => return Ok(()),
        };
        for i in 0..2 {
            if tau[i].abs() > limits[i] {
                return Err(world.invalid(
                    "x0",
                    format!(
                        "at t = {t:.2} s joint {} needs {:.3} N·m to hold {what}, over its {:.3} N·m limit (plant.link{}.torque_limit_nm); change the path or the limit, or pass --allow-saturation to run anyway",
                        i + 2,
                        tau[i].abs(),
                        limits[i],
                        i + 2
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every length in the world is the size of a lab: 0 < v ≤ 10 m (parry's contact queries fail
/// on shapes of astronomical size).
const MAX_SIZE_M: f64 = 10.0;

/// `v` if it passes, else the error `KEY: must be WHAT (got v)`.
fn check(
    world: &World,
    key: &str,
    v: f64,
    passes: bool,
    what: std::fmt::Arguments<'_>,
) -> Result<f64, WorldError> {
    if passes {
        Ok(v)
    } else {
        Err(world.invalid(key, format!("must be {what} (got {v})")))
    }
}

fn check_size(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v > 0.0 && v <= MAX_SIZE_M;
    check(
        world,
        key,
        v,
        passes,
        format_args!("a length > 0 and ≤ {MAX_SIZE_M} m"),
    )
}

fn check_coord(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v.abs() <= MAX_SIZE_M;
    check(
        world,
        key,
        v,
        passes,
        format_args!("a position within ±{MAX_SIZE_M} m"),
    )
}

fn check_pos(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v > 0.0;
    check(world, key, v, passes, format_args!("finite and > 0"))
}

fn check_nonneg(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v >= 0.0;
    check(world, key, v, passes, format_args!("finite and ≥ 0"))
}

fn check_finite(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    check(world, key, v, v.is_finite(), format_args!("finite"))
}

fn environment(world: &World) -> Result<Environment, WorldError> {
    let s = &world.spec;
    let contact = match &s.contact {
        None => None,
        Some(c) => Some(ContactSpec {
            tip_radius_m: check_size(world, "contact.tip_radius_m", c.tip_radius_m)?,
            link_radius_m: check_size(world, "contact.link_radius_m", c.link_radius_m)?,
        }),
    };
    let needs_contact = |key: &str| {
        world.invalid(
            key,
            "the arm has no colliders: add [contact] with tip_radius_m and link_radius_m",
        )
    };
    let surface = match &s.surface {
        None => None,
        Some(p) => {
            if contact.is_none() {
                return Err(needs_contact("surface"));
            }
            let friction = check_nonneg(world, "surface.friction", p.friction)?;
            let (stiffness_n_m, damping_n_s_m) = match (p.stiffness_n_m, p.damping_n_s_m) {
                (None, None) => (None, None),
                (Some(k), Some(c)) => (
                    Some(check_pos(world, "surface.stiffness_n_m", k)?),
                    Some(check_nonneg(world, "surface.damping_n_s_m", c)?),
                ),
                _ => {
                    return Err(world.invalid(
                        "surface.stiffness_n_m",
                        "a compliant surface needs both stiffness_n_m and damping_n_s_m (neither = rigid)",
                    ))
                }
            };
            Some(SurfaceSpec {
                height_m: check_coord(world, "surface.height_m", p.height_m)?,
                friction,
                length_m: check_size(world, "surface.length_m", p.length_m)?,
                y_m: check_coord(world, "surface.y_m", p.y_m)?,
                stiffness_n_m,
                damping_n_s_m,
                slip_speed_m_s: check_pos(world, "surface.slip_speed_m_s", p.slip_speed_m_s)?,
            })
        }
    };
    let obstacle = match &s.obstacle {
        None => None,
        Some(o) => {
            if surface.is_none() {
                return Err(world.invalid("obstacle", "sits on the surface: add [surface]"));
            }
            Some(ObstacleSpec {
                radius_m: check_size(world, "obstacle.radius_m", o.radius_m)?,
                y_m: check_coord(world, "obstacle.y_m", o.y_m)?,
            })
        }
    };
    let pendulum = match &s.pendulum {
        None => None,
        Some(p) => {
            if contact.is_none() {
                return Err(needs_contact("pendulum"));
            }
            let damping = check_nonneg(world, "pendulum.pad_damping_n_s_m", p.pad_damping_n_s_m)?;
            Some(PendulumSpec {
                pivot_m: [
                    check_coord(world, "pendulum.pivot_m", p.pivot_m[0])?,
                    check_coord(world, "pendulum.pivot_m", p.pivot_m[1])?,
                ],
                rod_length_m: check_size(world, "pendulum.rod_length_m", p.rod_length_m)?,
                bob_mass_kg: check_pos(world, "pendulum.bob_mass_kg", p.bob_mass_kg)?,
                bob_radius_m: check_size(world, "pendulum.bob_radius_m", p.bob_radius_m)?,
                pad_stiffness_n_m: check_pos(
                    world,
                    "pendulum.pad_stiffness_n_m",
                    p.pad_stiffness_n_m,
                )?,
                pad_damping_n_s_m: damping,
                angle_rad: check_finite(world, "pendulum.angle_rad", p.angle_rad)?,
            })
        }
    };
    Ok(Environment {
        contact,
        surface,
        obstacle,
        pendulum,
    })
}

fn ns_of(world: &World, key: &str, s: f64) -> Result<u64, WorldError> {
    if !(s.is_finite() && s > 0.0) {
        return Err(world.invalid(key, format!("must be a finite time > 0 s (got {s})")));
    }
    let ns = (s * 1e9).round();
    if ns < 1.0 || ((ns - s * 1e9).abs() > 1e-6 * ns) || ns > 1e15 {
        return Err(world.invalid(
            key,
            format!("{s} s is not a whole number of nanoseconds in range"),
        ));
    }
    Ok(ns as u64)
}

fn check_link(world: &World, key: &str, l: &LinkParams) -> Result<(), WorldError> {
    let checks: [(&str, f64, bool); 7] = [
        ("mass_kg", l.mass_kg, l.mass_kg > 0.0 && l.mass_kg <= 1e3),
        (
            "length_m",
            l.length_m,
            l.length_m > 0.0 && l.length_m <= MAX_SIZE_M,
        ),
        ("com_m", l.com_m, l.com_m >= 0.0 && l.com_m <= l.length_m),
        ("inertia_kgm2", l.inertia_kgm2, l.inertia_kgm2 > 0.0),
        (
            "viscous_nms_rad",
            l.viscous_nms_rad,
            l.viscous_nms_rad >= 0.0,
        ),
        ("coulomb_nm", l.coulomb_nm, l.coulomb_nm >= 0.0),
        (
            "torque_limit_nm",
            l.torque_limit_nm,
            l.torque_limit_nm > 0.0,
        ),
    ];
    for (k, v, ok) in checks {
        if !v.is_finite() || !ok {
            let need = match k {
                "com_m" => "between 0 and length_m",
                "viscous_nms_rad" | "coulomb_nm" => "finite and ≥ 0",
                "mass_kg" => "> 0 and ≤ 1000 kg",
                "length_m" => "> 0 and ≤ 10 m",
                _ => "finite and > 0",
            };
            return Err(world.invalid(&format!("{key}.{k}"), format!("must be {need} (got {v})")));
        }
    }
    // The inertia about the joint must hold the mass at its centre: J0 ≥ M l².
    if l.inertia_kgm2 < l.mass_kg * l.com_m * l.com_m {
        return Err(world.invalid(
            &format!("{key}.inertia_kgm2"),
            format!(
                "{} kg·m² is below M·l² = {:.6} kg·m² (a body's inertia about its joint cannot be less)",
                l.inertia_kgm2,
                l.mass_kg * l.com_m * l.com_m
            ),
        ));
    }
    Ok(())
}

fn scale_model(l: LinkParams, inertia: f64, friction: f64) -> LinkParams {
    LinkParams {
        inertia_kgm2: l.inertia_kgm2 * inertia,
        viscous_nms_rad: l.viscous_nms_rad * friction,
        coulomb_nm: l.coulomb_nm * friction,
        ..l
    }
}

fn finite_vec(
    world: &World,
    key: &str,
    v: &[f64],
    n: usize,
    positive: bool,
) -> Result<Vec<f64>, WorldError> {
    if v.len() != n {
        return Err(world.invalid(key, format!("needs {n} value(s) (got {})", v.len())));
    }
    for x in v {
        if !x.is_finite() || (positive && *x <= 0.0) || *x < 0.0 {
            let need = if positive { "> 0" } else { "≥ 0" };
            return Err(world.invalid(
                key,
                format!("every value must be finite and {need} (got {x})"),
            ));
        }
    }
    Ok(v.to_vec())
}

impl RunConfig {
    pub fn from_world(world: &World, knobs: &Knobs) -> Result<RunConfig, WorldError> {
        let s = &world.spec;
        let g = s.plant.gravity_m_s2;
        if !(g.is_finite() && g >= 0.0) {
            return Err(world.invalid(
                "plant.gravity_m_s2",
                format!("must be finite and ≥ 0 (got {g})"),
            ));
        }
        let mut link2 = s.plant.link2.over(&LinkParams::paper_link2());
        let mut link3 = s
            .plant
            .with_link3
            .then(|| s.plant.link3.over(&LinkParams::paper_link3()));
        if !s.plant.with_link3 && !s.plant.link3.is_empty() {
            return Err(world.invalid("plant.link3", "given, but plant.with_link3 = false"));
        }
        if knobs.no_coulomb {
            link2.coulomb_nm = 0.0;
            if let Some(l) = link3.as_mut() {
                l.coulomb_nm = 0.0;
            }
        }
        check_link(world, "plant.link2", &link2)?;
        if let Some(l) = &link3 {
            check_link(world, "plant.link3", l)?;
        }
        for r in s.plant.joint_range_rad {
            check_pos(world, "plant.joint_range_rad", r)?;
        }
        let plant = PlantParams {
            link2,
            link3,
            gravity_m_s2: g,
            joint_range_rad: s.plant.joint_range_rad,
        };

        // The controller's model.
        let (m2, m3) = match &s.model {
            None => (link2, link3),
            Some(m) => {
                for (k, v) in [
                    ("model.inertia_scale", m.inertia_scale),
                    ("model.friction_scale", m.friction_scale),
                ] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(world.invalid(k, format!("must be finite and > 0 (got {v})")));
                    }
                }
                let file = world.model_file()?.unwrap_or_default();
                let a = scale_model(
                    m.link2.over(&file.link2.over(&link2)),
                    m.inertia_scale,
                    m.friction_scale,
                );
                let b = link3.map(|l| {
                    scale_model(
                        m.link3.over(&file.link3.over(&l)),
                        m.inertia_scale,
                        m.friction_scale,
                    )
                });
                (a, b)
            }
        };
        let (mut m2, mut m3) = (m2, m3);
        if knobs.no_coulomb {
            m2.coulomb_nm = 0.0;
            if let Some(l) = m3.as_mut() {
                l.coulomb_nm = 0.0;
            }
        }
        check_link(world, "model.link2", &m2)?;
        if let Some(l) = &m3 {
            check_link(world, "model.link3", l)?;
        }
        let band = s.estimator.coulomb_band_rad_s;
        if !(band.is_finite() && band >= 0.0) {
            return Err(world.invalid(
                "estimator.coulomb_band_rad_s",
                format!("must be finite and ≥ 0 (got {band})"),
            ));
        }
        let model = ArmModel {
            link2: m2,
            link3: m3,
            gravity_m_s2: g,
            coulomb_band_rad_s: band,
        };

        // Sensors and rates.
        if s.sensors.pulses_per_rev == 0 {
            return Err(world.invalid(
                "sensors.pulses_per_rev",
                "must be ≥ 1 (the paper's encoder: 8000)",
            ));
        }
        if s.sensors.clock_hz == 0 || s.sensors.clock_hz > 1_000_000_000 {
            return Err(world.invalid(
                "sensors.clock_hz",
                "must be between 1 Hz and 1 GHz (the paper's: 1000000)",
            ));
        }
        let encoder = EncoderSpec {
            pulses_per_rev: s.sensors.pulses_per_rev,
            clock_hz: s.sensors.clock_hz,
        };
        let ticks_ok = |ns: u64| (ns as u128 * encoder.clock_hz as u128) % 1_000_000_000 == 0;
        let world_control_ns = ns_of(world, "rates.control_period_s", s.rates.control_period_s)?;
        let period_s = knobs.control_period_s.unwrap_or(s.rates.control_period_s);
        let control_ns = ns_of(world, "rates.control_period_s", period_s)?;
        for (ns, p) in [
            (world_control_ns, s.rates.control_period_s),
            (control_ns, period_s),
        ] {
            if !ticks_ok(ns) {
                return Err(world.invalid(
                    "rates.control_period_s",
                    format!(
                        "{p} s is not a whole number of counter ticks at {} Hz",
                        encoder.clock_hz
                    ),
                ));
            }
        }
        if s.rates.substeps == 0 || world_control_ns % u64::from(s.rates.substeps) != 0 {
            return Err(world.invalid(
                "rates.substeps",
                format!("{} does not divide the control period ({world_control_ns} ns) into whole nanoseconds", s.rates.substeps),
            ));
        }
        let world_substep_ns = world_control_ns / u64::from(s.rates.substeps);
        // With --control-period the physics step stays the world's when it divides the new
        // period; a period shorter than it becomes the physics step itself.
        let substep_ns = if control_ns % world_substep_ns == 0 {
            world_substep_ns
        } else if control_ns < world_substep_ns {
            control_ns
        } else {
            return Err(world.invalid(
                "rates.control_period_s",
                format!("{period_s} s is not a whole number of the world's physics steps ({world_substep_ns} ns)"),
            ));
        };
        if s.rates.solver_iterations == 0 || s.rates.solver_iterations > 64 {
            return Err(world.invalid("rates.solver_iterations", "must be between 1 and 64"));
        }
        if s.rates.contact_substeps == 0 || s.rates.contact_substeps > 64 {
            return Err(world.invalid("rates.contact_substeps", "must be between 1 and 64"));
        }
        let record_ns = ns_of(world, "rates.record_period_s", s.rates.record_period_s)?;
        let scene_ns = ns_of(world, "rates.scene_period_s", s.rates.scene_period_s)?;
        for (k, v) in [
            ("rates.record_period_s", record_ns),
            ("rates.scene_period_s", scene_ns),
        ] {
            if v % substep_ns != 0 {
                return Err(world.invalid(
                    k,
                    format!("must be a whole number of physics steps ({substep_ns} ns)"),
                ));
            }
        }
        let duration_s = knobs.duration_s.unwrap_or(s.duration_s);
        let duration_ns = ns_of(world, "duration_s", duration_s)?;

        // Estimator.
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
        let estimator = EstimatorConfig {
            velocity: est.velocity,
            velocity_timeout_s: est.velocity_timeout_s,
            accel_stencil: est.accel_stencil,
            accel_cutoff_hz: est.accel_cutoff_hz,
        };

        // Law and target.
        let c = &s.controller;
        let t = &c.target;
        let law = match c.law {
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
                Law::Identify(IdentifyTarget {
                    joint,
                    spring_nm_rad: check_pos(world, key, spec.spring_nm_rad)?,
                    hold_kp_nm_rad: check_nonneg(
                        world,
                        "identify.hold_kp_nm_rad",
                        id.hold_kp_nm_rad,
                    )?,
                    hold_kd_nms_rad: check_nonneg(
                        world,
                        "identify.hold_kd_nms_rad",
                        id.hold_kd_nms_rad,
                    )?,
                })
            }
            LawKind::Cartesian => {
                if link3.is_none() {
                    return Err(world.invalid(
                        "controller.law",
                        "`cartesian` needs link 3: set plant.with_link3 = true, or use `joint`",
                    ));
                }
                let axes = target_mbk(world, t, 2, 4.727)?;
                let target = CartesianTarget {
                    mass_kg: Vector2::new(axes[0].0, axes[1].0),
                    damping_n_s_m: Vector2::new(axes[0].1, axes[1].1),
                    stiffness_n_m: Vector2::new(axes[0].2, axes[1].2),
                };
                Law::Cartesian(target)
            }
        };

        // Planned reference.
        let p = &s.x0;
        for (k, v) in [
            ("x0.start", p.start[0]),
            ("x0.start", p.start[1]),
            ("x0.step", p.step[0]),
            ("x0.step", p.step[1]),
            ("x0.velocity", p.velocity[0]),
            ("x0.velocity", p.velocity[1]),
            ("x0.step_at_s", p.step_at_s),
            ("x0.move_start_s", p.move_start_s),
            ("x0.move_duration_s", p.move_duration_s),
        ] {
            if !v.is_finite() {
                return Err(world.invalid(k, format!("must be finite (got {v})")));
            }
        }
        if p.move_duration_s < 0.0 {
            return Err(world.invalid("x0.move_duration_s", "must be ≥ 0"));
        }
        let env = environment(world)?;
        // An explicit Kelvin–Voigt contact is stable while ω·h < 2 (ω = √(k/m)); with m = 0.1 kg,
        // well under any effective mass at the arm's links, that is k < 0.1 kg / h² (1.6 MN/m
        // at 0.25 ms) and c < 0.1 kg / h.
        // The soft contacts are stepped at the physics step split by `rates.contact_substeps`.
        let h = substep_ns as f64 * 1e-9 / f64::from(s.rates.contact_substeps.max(1));
        for (key, value, limit) in [
            (
                "surface.stiffness_n_m",
                env.surface.and_then(|s| s.stiffness_n_m),
                0.1 / (h * h),
            ),
            (
                "surface.damping_n_s_m",
                env.surface.and_then(|s| s.damping_n_s_m),
                0.1 / h,
            ),
            (
                "pendulum.pad_stiffness_n_m",
                env.pendulum.map(|p| p.pad_stiffness_n_m),
                0.1 / (h * h),
            ),
            (
                "pendulum.pad_damping_n_s_m",
                env.pendulum.map(|p| p.pad_damping_n_s_m),
                0.1 / h,
            ),
        ] {
            if let Some(v) = value.filter(|&v| v > limit) {
                return Err(world.invalid(
                    key,
                    format!("{v} is too stiff for the contact step of {} µs (the explicit contact diverges above {limit:.3e}); lower it or raise rates.substeps or rates.contact_substeps", h * 1e6),
                ));
            }
        }
        let mut start = p.start;
        if let Some(depth) = p.below_surface_m {
            let (Some(surf), Some(c)) = (env.surface, env.contact) else {
                return Err(world.invalid("x0.below_surface_m", "needs [surface] and [contact]"));
            };
            start[1] =
                surf.height_m + c.tip_radius_m - check_finite(world, "x0.below_surface_m", depth)?;
        }
        let path = Path {
            start: Vector2::from(start),
            step: Vector2::from(p.step),
            step_at_s: p.step_at_s,
            velocity: Vector2::from(p.velocity),
            move_start_s: p.move_start_s,
            move_duration_s: p.move_duration_s,
        };
        if matches!(law, Law::Cartesian(_)) {
            // Every planned X0 must be inside the arm's reach.
            let reach_hi = link2.length_m + link3.map_or(0.0, |l| l.length_m);
            let reach_lo = (link2.length_m - link3.map_or(0.0, |l| l.length_m)).abs();
            let n = 200;
            for i in 0..=n {
                let ts = duration_s * i as f64 / n as f64;
                let x = path.at(ts).x0;
                let r = x.norm();
                if r >= reach_hi || r <= reach_lo {
                    return Err(world.invalid(
                        "x0",
                        format!(
                            "X0 = ({:.4}, {:.4}) m at t = {ts:.3} s is {r:.4} m from joint 2, outside the reach ({reach_lo:.3}, {reach_hi:.3}) m",
                            x[0], x[1]
                        ),
                    ));
                }
            }
        }

        // Initial state.
        let n = if link3.is_some() { 2 } else { 1 };
        let q0_rad = match (&s.initial.q_rad, &s.initial.tip_offset_m) {
            (Some(_), Some(_)) => {
                return Err(world.invalid("initial", "give either q_rad or tip_offset_m, not both"))
            }
            (Some(q), None) => {
                let q = finite_vec_any(world, "initial.q_rad", q, n)?;
                [q[0], if n == 2 { q[1] } else { 0.0 }]
            }
            (None, Some(off)) => {
                if n == 1 {
                    return Err(world.invalid(
                        "initial.tip_offset_m",
                        "needs link 3; for link 2 alone give initial.q_rad = [θ2]",
                    ));
                }
                let x = path.at(0.0).x0 + Vector2::new(off[0], off[1]);
                let sign = if s.initial.elbow == Elbow::Positive {
                    1.0
                } else {
                    -1.0
                };
                let pm = ArmModel {
                    link2,
                    link3,
                    gravity_m_s2: g,
                    coulomb_band_rad_s: 0.0,
                };
                let q = pm.inverse_kinematics(x, sign).ok_or_else(|| {
                    world.invalid(
                        "initial.tip_offset_m",
                        format!("puts the tip at ({:.4}, {:.4}) m, out of reach", x[0], x[1]),
                    )
                })?;
                [q[0], q[1]]
            }
            (None, None) => [0.0, 0.0],
        };
        let rel0 = [q0_rad[0], q0_rad[1] - q0_rad[0]];
        for i in 0..n {
            if rel0[i].abs() > s.plant.joint_range_rad[i] {
                return Err(world.invalid(
                    "initial",
                    format!(
                        "joint {} starts at {:.4} rad, outside its range ±{:.4} rad (plant.joint_range_rad)",
                        i + 2,
                        rel0[i],
                        s.plant.joint_range_rad[i]
                    ),
                ));
            }
        }
        if !knobs.allow_saturation {
            check_actuators(world, &plant, &model, &law, &path, q0_rad, duration_ns)?;
        }

        // External forces.
        let mut external = Vec::new();
        for (i, f) in s.external_force.iter().enumerate() {
            let key = format!("external_force[{i}]");
            let (body, len) = match (f.body.as_str(), &link3) {
                ("link2", _) => (Body::Link2, link2.length_m),
                ("link3", Some(l)) => (Body::Link3, l.length_m),
                (other, _) => {
                    let have = if link3.is_some() {
                        "`link2` or `link3`"
                    } else {
                        "`link2` (link 3 is removed)"
                    };
                    return Err(world.invalid(
                        &format!("{key}.body"),
                        format!("no body `{other}` in this plant; use {have}"),
                    ));
                }
            };
            let at_m = f.at_m.unwrap_or(len);
            for (k, v, ok) in [
                ("at_m", at_m, (0.0..=len).contains(&at_m)),
                ("start_s", f.start_s, f.start_s >= 0.0),
                ("ramp_s", f.ramp_s, f.ramp_s >= 0.0),
                ("hold_s", f.hold_s, f.hold_s >= 0.0),
                ("force_n", f.force_n[0], f.force_n[0].abs() <= 1e4),
                ("force_n", f.force_n[1], f.force_n[1].abs() <= 1e4),
            ] {
                if !v.is_finite() || !ok {
                    return Err(world.invalid(&format!("{key}.{k}"), format!("must be finite and in range (got {v}; at_m within the link's length {len} m, times ≥ 0, |force| ≤ 10 kN)")));
                }
            }
            external.push(ExternalForce {
                body,
                at_m,
                start_s: f.start_s,
                ramp_s: f.ramp_s,
                hold_s: f.hold_s,
                force_n: f.force_n,
            });
        }

        let controller = ControllerConfig {
            model,
            law,
            acceleration_term: c.acceleration_term,
            encoder,
            estimator,
            period_s: control_ns as f64 * 1e-9,
            force_cutoff_hz: est.force_cutoff_hz,
            path,
            shape: est.shape,
            coulomb_sign: est.coulomb_sign,
            observer_hz: (est.acceleration == crate::world::AccelSource::Observer)
                .then_some(est.observer_hz),
            lead_s: est.lead_s,
        };
        Ok(RunConfig {
            name: world.name.clone(),
            description: s.description.clone(),
            plant,
            controller,
            sensing: knobs.sensing.unwrap_or(c.sensing),
            encoder,
            control_ns,
            substep_ns,
            record_ns,
            scene_ns,
            duration_ns,
            solver_iterations: s.rates.solver_iterations as usize,
            contact_substeps: s.rates.contact_substeps as usize,
            q0_rad,
            external,
            env,
        })
    }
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

fn finite_vec_any(world: &World, key: &str, v: &[f64], n: usize) -> Result<Vec<f64>, WorldError> {
    if v.len() != n {
        return Err(world.invalid(key, format!("needs {n} value(s) (got {})", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(world.invalid(key, format!("must be finite (got {x})")));
    }
    Ok(v.to_vec())
}
