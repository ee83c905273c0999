//! World files (`worlds/*.toml`): the true plant, the controller's model of it, sensors, rates,
//! the controller and its target, the planned X0, the initial state, applied external forces
//! and the duration. Read with serde; unknown keys are rejected; every number is checked
//! before a run, and an error names the file, the key and what would be valid.
//!
//! Defaults are the paper's (NOTES §3): Table 2/3 links with the derived l2 = 0.1063 m and the
//! assumed l3 = L3/2, Table 1 peak torques read as N·m, 8000 p/r encoders on a 1 MHz clock,
//! a 2 ms control period.

use controllers::{AccelStencil, LinkParams, VelocityMethod};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// An error in a world file or an override: file, key, what is wrong and what would be valid.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: key `{key}`: {problem}")]
    Invalid {
        file: String,
        key: String,
        problem: String,
    },
    #[error("unknown world `{name}`; available: {available}")]
    Unknown { name: String, available: String },
    #[error("--set {arg}: {problem}")]
    Override { arg: String, problem: String },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// One line: what the world demonstrates.
    pub description: String,
    pub duration_s: f64,
    #[serde(default)]
    pub plant: PlantSpec,
    /// The controller's model; absent = the same numbers as the plant.
    #[serde(default)]
    pub model: Option<ModelSpec>,
    #[serde(default)]
    pub sensors: SensorSpec,
    #[serde(default)]
    pub rates: RateSpec,
    #[serde(default)]
    pub estimator: EstimatorSpec,
    #[serde(default)]
    pub controller: ControllerSpec,
    #[serde(default)]
    pub x0: PathSpec,
    #[serde(default)]
    pub initial: InitialSpec,
    #[serde(default)]
    pub external_force: Vec<ExternalForceSpec>,
    /// Colliders on the arm (absent: the arm touches nothing).
    pub contact: Option<ContactSpec>,
    /// A flat surface: a fixed cuboid whose top face is at `height_m`.
    pub surface: Option<SurfaceSpec>,
    /// A semicircular bump on the surface.
    pub obstacle: Option<ObstacleSpec>,
    /// A free pendulum with a padded bob.
    pub pendulum: Option<PendulumSpec>,
    /// Several runs of this world side by side in one recording (see [`CaseSpec`]).
    #[serde(default)]
    pub case: Vec<CaseSpec>,
    /// Settings of the identification (`ddarm identify`, law `identify`).
    #[serde(default)]
    pub identify: IdentifySpec,
}

/// One joint's release in the identification.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IdentifyJointSpec {
    /// The virtual spring K of (23).
    pub spring_nm_rad: f64,
    /// Step of the spring's equilibrium at 0.5 s (the release amplitude).
    pub step_rad: f64,
    pub duration_s: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IdentifySpec {
    /// The joint the law `identify` swings: 2 (link 2 alone) or 3 (joint 2 held).
    #[serde(default = "two")]
    pub swing: u8,
    #[serde(default = "default_id2")]
    pub joint2: IdentifyJointSpec,
    #[serde(default = "default_id3")]
    pub joint3: IdentifyJointSpec,
    /// PD gains of joint 2's hold while joint 3 swings.
    #[serde(default = "default_hold_kp")]
    pub hold_kp_nm_rad: f64,
    #[serde(default = "default_hold_kd")]
    pub hold_kd_nms_rad: f64,
}

fn two() -> u8 {
    2
}
// Joint 2: K = 60 N·m/rad (2.8 Hz on J02 = 0.187), dead band Cf/K ≈ 8 mrad, 0.2 rad release
// (12.9 N·m peak with gravity, inside the 15.2 N·m limit).
fn default_id2() -> IdentifyJointSpec {
    IdentifyJointSpec {
        spring_nm_rad: 60.0,
        step_rad: 0.2,
        duration_s: 8.0,
    }
}
// Joint 3: K = 1 N·m/rad (0.85 Hz on J03 = 0.035), dead band Cf/K ≈ 3 mrad (4 pulses), a
// 0.5 rad release and 40 s: ζ ≈ 0.003, so the viscous part shows only over many swings.
fn default_id3() -> IdentifyJointSpec {
    IdentifyJointSpec {
        spring_nm_rad: 1.0,
        step_rad: 0.5,
        duration_s: 40.0,
    }
}
fn default_hold_kp() -> f64 {
    200.0
}
fn default_hold_kd() -> f64 {
    5.0
}

impl Default for IdentifySpec {
    fn default() -> Self {
        Self {
            swing: two(),
            joint2: default_id2(),
            joint3: default_id3(),
            hold_kp_nm_rad: default_hold_kp(),
            hold_kd_nms_rad: default_hold_kd(),
        }
    }
}

/// One run of a world with cases: the world file with `set` applied (the `--set KEY=VALUE`
/// syntax), then the user's own `--set`. Its entity paths in the recording start with `NAME/`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// Letters, digits, `_` and `-` (it becomes an entity-path prefix).
    pub name: String,
    /// One line: what this case shows.
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub set: Vec<String>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// The end effector: a sphere centred on the tip of the last link.
    pub tip_radius_m: f64,
    /// Every link is a capsule of this radius along its axis.
    pub link_radius_m: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// z of the top face.
    pub height_m: f64,
    /// Coulomb friction coefficient between the arm and the surface (and the obstacle).
    pub friction: f64,
    /// y extent of the surface, centred on `y_m`.
    #[serde(default = "default_surface_len")]
    pub length_m: f64,
    #[serde(default)]
    pub y_m: f64,
    /// A compliant surface (and obstacle): a Kelvin–Voigt contact of this stiffness and damping
    /// instead of Rapier's rigid contact. Give both or neither.
    pub stiffness_n_m: Option<f64>,
    pub damping_n_s_m: Option<f64>,
    /// Compliant surface only: below this sliding speed the Coulomb friction force grows
    /// linearly with speed (regularised stick).
    #[serde(default = "default_slip_speed")]
    pub slip_speed_m_s: f64,
}

fn default_surface_len() -> f64 {
    0.6
}
fn default_slip_speed() -> f64 {
    0.002
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Radius of the half-cylinder (axis along x, normal to the arm's plane).
    pub radius_m: f64,
    /// y of its axis; the axis lies in the surface's top face.
    pub y_m: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PendulumSpec {
    /// (y, z) of the pivot.
    pub pivot_m: [f64; 2],
    /// Pivot to bob centre (massless rod).
    pub rod_length_m: f64,
    pub bob_mass_kg: f64,
    pub bob_radius_m: f64,
    /// The padding (tennis balls): a Kelvin–Voigt shell, F = k δ + c δ̇ while compressed.
    pub pad_stiffness_n_m: f64,
    pub pad_damping_n_s_m: f64,
    /// Initial angle from the hanging position.
    #[serde(default)]
    pub angle_rad: f64,
}

/// Link values a file gives; the ones it leaves out come from elsewhere (the paper's, the
/// plant's). A given value is checked like any other — `nan` is an error, not "unset".
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    pub mass_kg: Option<f64>,
    pub length_m: Option<f64>,
    pub com_m: Option<f64>,
    pub inertia_kgm2: Option<f64>,
    pub viscous_nms_rad: Option<f64>,
    pub coulomb_nm: Option<f64>,
    pub torque_limit_nm: Option<f64>,
}

impl LinkSpec {
    /// True when the file gave none of the keys.
    pub fn is_empty(&self) -> bool {
        *self == LinkSpec::default()
    }
    /// Fills keys the file left out from `base`.
    pub fn over(&self, base: &LinkParams) -> LinkParams {
        LinkParams {
            mass_kg: self.mass_kg.unwrap_or(base.mass_kg),
            length_m: self.length_m.unwrap_or(base.length_m),
            com_m: self.com_m.unwrap_or(base.com_m),
            inertia_kgm2: self.inertia_kgm2.unwrap_or(base.inertia_kgm2),
            viscous_nms_rad: self.viscous_nms_rad.unwrap_or(base.viscous_nms_rad),
            coulomb_nm: self.coulomb_nm.unwrap_or(base.coulomb_nm),
            torque_limit_nm: self.torque_limit_nm.unwrap_or(base.torque_limit_nm),
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// false: link 3 removed, link 2 alone (NOTES §7 free swing, 1-DOF step).
    #[serde(default = "yes")]
    pub with_link3: bool,
    #[serde(default)]
    pub link2: LinkSpec,
    #[serde(default)]
    pub link3: LinkSpec,
    /// Each joint's range, as its encoder reads it (θ2, θ3 − θ2): |angle| beyond it stops the run.
    #[serde(default = "default_range")]
    pub joint_range_rad: [f64; 2],
}

fn default_range() -> [f64; 2] {
    [std::f64::consts::PI, std::f64::consts::PI]
}

fn default_gravity() -> f64 {
    9.81
}
fn yes() -> bool {
    true
}

impl Default for PlantSpec {
    fn default() -> Self {
        Self {
            gravity_m_s2: default_gravity(),
            with_link3: true,
            link2: LinkSpec::default(),
            link3: LinkSpec::default(),
            joint_range_rad: default_range(),
        }
    }
}

/// The controller's model: explicit link values over the plant's, then scale factors.
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// A model file (as `ddarm identify` writes: `[link2]`, `[link3]` tables of link values) over
    /// the plant's numbers, under the values below. A relative path is taken from the current
    /// directory, else from the world file's folder.
    pub file: Option<String>,
    #[serde(default)]
    pub link2: LinkSpec,
    #[serde(default)]
    pub link3: LinkSpec,
    /// Multiplies both links' inertia (mismatch studies).
    #[serde(default = "one")]
    pub inertia_scale: f64,
    /// Multiplies both links' viscous and Coulomb friction.
    #[serde(default = "one")]
    pub friction_scale: f64,
}

fn one() -> f64 {
    1.0
}

/// A model file's contents.
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    #[serde(default)]
    pub link2: LinkSpec,
    #[serde(default)]
    pub link3: LinkSpec,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    #[serde(default = "default_ppr")]
    pub pulses_per_rev: u32,
    #[serde(default = "default_clock")]
    pub clock_hz: u64,
}

fn default_ppr() -> u32 {
    8000
}
fn default_clock() -> u64 {
    1_000_000
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            pulses_per_rev: default_ppr(),
            clock_hz: default_clock(),
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateSpec {
    #[serde(default = "default_period")]
    pub control_period_s: f64,
    /// Physics steps per control period.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    /// Rapier's internal solver iterations per physics step.
    #[serde(default = "one_u")]
    pub solver_iterations: u32,
    /// A physics step that starts with the padding or a compliant surface in (or about to be
    /// in) contact is split into this many steps: their forces are explicit and held per step.
    #[serde(default = "one_u")]
    pub contact_substeps: u32,
    /// Scalar channels are recorded at this period (a whole number of physics steps).
    #[serde(default = "default_record")]
    pub record_period_s: f64,
    /// The 3D scene is recorded at this period (a whole number of physics steps).
    #[serde(default = "default_scene")]
    pub scene_period_s: f64,
}

fn default_period() -> f64 {
    0.002
}
fn default_substeps() -> u32 {
    8
}
fn one_u() -> u32 {
    1
}
fn default_record() -> f64 {
    0.001
}
fn default_scene() -> f64 {
    0.02
}

impl Default for RateSpec {
    fn default() -> Self {
        Self {
            control_period_s: default_period(),
            substeps: default_substeps(),
            solver_iterations: 1,
            contact_substeps: 1,
            record_period_s: default_record(),
            scene_period_s: default_scene(),
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSpec {
    #[serde(default = "default_velocity")]
    pub velocity: VelocityMethod,
    #[serde(default = "default_timeout")]
    pub velocity_timeout_s: f64,
    #[serde(default = "default_stencil")]
    pub accel_stencil: AccelStencil,
    #[serde(default = "default_accel_cutoff")]
    pub accel_cutoff_hz: f64,
    #[serde(default = "default_force_cutoff")]
    pub force_cutoff_hz: f64,
    /// The model's Coulomb term uses a ramp of this half-width instead of sgn(θ̇).
    #[serde(default = "default_band")]
    pub coulomb_band_rad_s: f64,
    /// Surface recovery: `full-impedance` (default) or `printed` ((31) as printed).
    #[serde(default)]
    pub shape: controllers::shape::ShapeMethod,
    /// Coulomb compensation follows the `estimate`d velocity (default) or, inside the band,
    /// the `planned` motion.
    #[serde(default)]
    pub coulomb_sign: controllers::controller::CoulombSign,
    /// θ̈ from the `stencil` (the paper's four-point differential + low-pass, default) or the
    /// model-based `observer` (controllers::observer) of bandwidth `observer_hz`.
    #[serde(default)]
    pub acceleration: AccelSource,
    #[serde(default = "default_observer_hz")]
    pub observer_hz: f64,
    /// Delay compensation: evaluate the law on the state predicted this far ahead (s).
    #[serde(default)]
    pub lead_s: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AccelSource {
    #[default]
    Stencil,
    Observer,
}

fn default_observer_hz() -> f64 {
    20.0
}

fn default_velocity() -> VelocityMethod {
    VelocityMethod::PulseInterval
}
fn default_timeout() -> f64 {
    0.05
}
fn default_stencil() -> AccelStencil {
    AccelStencil::LeastSquares
}
fn default_accel_cutoff() -> f64 {
    50.0
}
fn default_force_cutoff() -> f64 {
    20.0
}
fn default_band() -> f64 {
    0.02
}

impl Default for EstimatorSpec {
    fn default() -> Self {
        Self {
            velocity: default_velocity(),
            velocity_timeout_s: default_timeout(),
            accel_stencil: default_stencil(),
            accel_cutoff_hz: default_accel_cutoff(),
            force_cutoff_hz: default_force_cutoff(),
            coulomb_band_rad_s: default_band(),
            shape: Default::default(),
            coulomb_sign: Default::default(),
            acceleration: Default::default(),
            observer_hz: default_observer_hz(),
            lead_s: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum LawKind {
    None,
    Joint,
    Cartesian,
    /// The identification pendulum (23) on the joint `identify.swing` names.
    Identify,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Sensing {
    /// Encoder counts and pulse times only (the paper's chain).
    Paper,
    /// The plant's true angle and velocity and the last substep's acceleration: a labelled
    /// reference for checking the law, never the default.
    Reference,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    #[serde(default = "default_law")]
    pub law: LawKind,
    #[serde(default = "yes")]
    pub acceleration_term: bool,
    #[serde(default = "default_sensing")]
    pub sensing: Sensing,
    #[serde(default)]
    pub target: TargetSpec,
}

fn default_law() -> LawKind {
    LawKind::None
}
fn default_sensing() -> Sensing {
    Sensing::Paper
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            law: default_law(),
            acceleration_term: true,
            sensing: default_sensing(),
            target: TargetSpec::default(),
        }
    }
}

/// Target impedance, per axis (y, z) for the Cartesian law, one value for the joint law.
/// Either `mode = "ratio"` with `xi_pct`, `fn_hz`, `zeta` (A13), or `mode = "direct"` with
/// `mass`, `damping`, `stiffness` (kg, N·s/m, N/m — or kg·m², N·m·s/rad, N·m/rad for the joint law).
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    #[serde(default)]
    pub mode: TargetMode,
    /// Reference inertia for ξ: 4.727 kg for the Cartesian law; the model's J02 for the joint law.
    pub reference_mass_kg: Option<f64>,
    #[serde(default)]
    pub xi_pct: Vec<f64>,
    #[serde(default)]
    pub fn_hz: Vec<f64>,
    #[serde(default)]
    pub zeta: Vec<f64>,
    #[serde(default)]
    pub mass: Vec<f64>,
    #[serde(default)]
    pub damping: Vec<f64>,
    #[serde(default)]
    pub stiffness: Vec<f64>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TargetMode {
    #[default]
    Ratio,
    Direct,
}

/// The planned virtual equilibrium: X0 = (y0, z0) in metres for the Cartesian law, θ0 in
/// `start[0]` radians for the joint law. `start + step·H(t − step_at_s) +
/// velocity·clamp(t − move_start_s, 0, move_duration_s)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    #[serde(default = "default_x0")]
    pub start: [f64; 2],
    #[serde(default)]
    pub step: [f64; 2],
    #[serde(default)]
    pub step_at_s: f64,
    #[serde(default)]
    pub velocity: [f64; 2],
    #[serde(default)]
    pub move_start_s: f64,
    #[serde(default)]
    pub move_duration_s: f64,
    /// When given, z0 of `start` is replaced by the contact height of the surface
    /// (`surface.height_m` + `contact.tip_radius_m`) minus this depth.
    pub below_surface_m: Option<f64>,
}

fn default_x0() -> [f64; 2] {
    [0.125, -0.36]
}

impl Default for PathSpec {
    fn default() -> Self {
        Self {
            start: default_x0(),
            step: [0.0; 2],
            step_at_s: 0.0,
            velocity: [0.0; 2],
            move_start_s: 0.0,
            move_duration_s: 0.0,
            below_surface_m: None,
        }
    }
}

/// Initial state, at rest: either joint angles `q_rad` (absolute θ2, θ3), or the tip at
/// X0(0) + `tip_offset_m` with the elbow branch chosen by the sign of θ3 − θ2.
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    pub q_rad: Option<Vec<f64>>,
    pub tip_offset_m: Option<[f64; 2]>,
    #[serde(default)]
    pub elbow: Elbow,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Elbow {
    #[default]
    Positive,
    Negative,
}

/// A known force applied to a body point: ramps up over `ramp_s` from `start_s`, is held for
/// `hold_s`, then released at once.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalForceSpec {
    /// `link2` or `link3`; the point is on the link's axis, `at_m` from its joint (default: its end).
    pub body: String,
    pub at_m: Option<f64>,
    pub start_s: f64,
    #[serde(default)]
    pub ramp_s: f64,
    pub hold_s: f64,
    /// (Fy, Fz) in world axes.
    pub force_n: [f64; 2],
}

/// A world file read from disk, with where it came from.
#[derive(Clone, Debug)]
pub struct World {
    pub name: String,
    pub path: PathBuf,
    pub spec: WorldFile,
    /// The case this is, for a world with `[[case]]`s.
    pub case: Option<CaseSpec>,
}

/// The folder that holds the shipped worlds.
/// `worlds/` in the current directory if there is one (a user running from the repository or
/// a copy of it), else the one beside the sources this binary was built from.
pub fn worlds_dir() -> PathBuf {
    let here = PathBuf::from("worlds");
    if here.is_dir() {
        return here;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("worlds")
}

/// (name, description) of every world in `worlds/`.
pub fn list_worlds() -> Vec<(String, String)> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(worlds_dir()) {
        for e in rd.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "toml") {
                let name = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let desc = World::load(&p, &[])
                    .map(|w| w.spec.description)
                    .unwrap_or_else(|e| format!("(invalid: {e})"));
                out.push((name, desc));
            }
        }
    }
    out.sort();
    out
}

/// Parses `KEY=VALUE` into a dotted key and a TOML value (a bare word is taken as a string).
fn parse_override(arg: &str) -> Result<(Vec<String>, toml::Value), WorldError> {
    let (key, value) = arg.split_once('=').ok_or_else(|| WorldError::Override {
        arg: arg.into(),
        problem: "expected KEY=VALUE, e.g. rates.substeps=4".into(),
    })?;
    let parsed = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let path: Vec<String> = key.trim().split('.').map(str::to_string).collect();
    if path.iter().any(|p| p.is_empty()) {
        return Err(WorldError::Override {
            arg: arg.into(),
            problem: "empty key segment".into(),
        });
    }
    Ok((path, parsed))
}

fn set_dotted(
    table: &mut toml::Table,
    path: &[String],
    value: toml::Value,
    arg: &str,
) -> Result<(), WorldError> {
    let (last, parents) = path.split_last().ok_or_else(|| WorldError::Override {
        arg: arg.into(),
        problem: "empty key".into(),
    })?;
    let mut cur = table;
    for p in parents {
        let entry = cur
            .entry(p.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| WorldError::Override {
            arg: arg.into(),
            problem: format!("`{p}` is not a table"),
        })?;
    }
    cur.insert(last.clone(), value);
    Ok(())
}

impl World {
    /// Resolves a name from `worlds/` or a path to a file.
    pub fn resolve(name_or_path: &str) -> Result<PathBuf, WorldError> {
        let p = Path::new(name_or_path);
        if p.is_file() {
            return Ok(p.to_path_buf());
        }
        let candidate = worlds_dir().join(format!("{name_or_path}.toml"));
        if candidate.is_file() {
            return Ok(candidate);
        }
        let available = list_worlds()
            .into_iter()
            .map(|(n, _)| n)
            .collect::<Vec<_>>()
            .join(", ");
        Err(WorldError::Unknown {
            name: name_or_path.into(),
            available,
        })
    }

    /// Reads a world file and applies `--set KEY=VALUE` overrides before deserializing.
    pub fn load(path: &Path, overrides: &[String]) -> Result<World, WorldError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io {
            file: file.clone(),
            source,
        })?;
        let spec = if overrides.is_empty() {
            toml::from_str::<WorldFile>(&text).map_err(|e| WorldError::Parse {
                file: file.clone(),
                message: e.to_string().trim_end().to_string(),
            })?
        } else {
            let mut table = text.parse::<toml::Table>().map_err(|e| WorldError::Parse {
                file: file.clone(),
                message: e.to_string().trim_end().to_string(),
            })?;
            for arg in overrides {
                let (key, value) = parse_override(arg)?;
                set_dotted(&mut table, &key, value, arg)?;
            }
            WorldFile::deserialize(toml::Value::Table(table)).map_err(|e| WorldError::Parse {
                file: format!("{file} (with --set {})", overrides.join(" ")),
                message: e.to_string().trim_end().to_string(),
            })?
        };
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "world".into());
        Ok(World {
            name,
            path: path.to_path_buf(),
            spec,
            case: None,
        })
    }

    /// The runs a world file stands for: itself, or one world per `[[case]]`, each with the
    /// case's settings and then `overrides` applied.
    pub fn load_cases(path: &Path, overrides: &[String]) -> Result<Vec<World>, WorldError> {
        let base = World::load(path, overrides)?;
        if base.spec.case.is_empty() {
            return Ok(vec![base]);
        }
        let mut out: Vec<World> = Vec::new();
        for (i, case) in base.spec.case.iter().enumerate() {
            let key = format!("case[{i}].name");
            let ok = !case.name.is_empty()
                && case
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok {
                return Err(base.invalid(
                    &key,
                    format!(
                        "`{}` must be non-empty letters, digits, `_` or `-` (it prefixes entity paths)",
                        case.name
                    ),
                ));
            }
            if out
                .iter()
                .any(|w| w.case.as_ref().is_some_and(|c| c.name == case.name))
            {
                return Err(base.invalid(&key, format!("`{}` names two cases", case.name)));
            }
            let sets: Vec<String> = case.set.iter().chain(overrides).cloned().collect();
            let mut w = World::load(path, &sets)?;
            w.case = Some(case.clone());
            out.push(w);
        }
        Ok(out)
    }

    /// The model file `model.file` names, read and parsed (None when there is none).
    pub fn model_file(&self) -> Result<Option<ModelFile>, WorldError> {
        let Some(name) = self.spec.model.as_ref().and_then(|m| m.file.as_ref()) else {
            return Ok(None);
        };
        let given = PathBuf::from(name);
        let path = if given.is_absolute() || given.is_file() {
            given
        } else {
            self.path
                .parent()
                .map(|d| d.join(&given))
                .filter(|p| p.is_file())
                .unwrap_or(given)
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            self.invalid(
                "model.file",
                format!(
                    "cannot read {}: {e} (write one with `cargo run -- identify --world NAME --model-out {}`, or give an existing file)",
                    path.display(),
                    path.display()
                ),
            )
        })?;
        toml::from_str::<ModelFile>(&text)
            .map(Some)
            .map_err(|e| WorldError::Parse {
                file: path.display().to_string(),
                message: e.to_string().trim_end().to_string(),
            })
    }

    pub fn invalid(&self, key: &str, problem: impl Into<String>) -> WorldError {
        WorldError::Invalid {
            file: self.path.display().to_string(),
            key: key.into(),
            problem: problem.into(),
        }
    }
}
