//! The world file format (`worlds/*.toml`), read with serde: the true plant, the controller's
//! model of it, sensors, rates, the estimator, the controller and its target, the planned X0,
//! the initial state, applied external forces, what the arm can touch, cases, and the
//! identification's settings. Unknown keys are rejected.
//!
//! Each section has its defaults in one place: `#[serde(default)]` on the section and one
//! `impl Default`. They are the paper's (docs/paper.md §3): Table 2/3 links with the derived
//! l2 = 0.1063 m and the assumed l3 = L3/2, Table 1 peak torques read as N·m, 8000 p/r
//! encoders on a 1 MHz clock, a 2 ms control period.

use crate::params::{Contact, Obstacle, Pendulum, Sensing, Surface};
use controllers::kalman::{KalmanConfig, NoEdge};
use controllers::settings::{CoulombSign, Feedback};
use controllers::shape::ShapeMethod;
use controllers::{AccelStencil, EstimatorConfig, LinkParams, VelocityMethod};
use serde::Deserialize;

/// Keys that were renamed, and the name to use now: an old key is refused with its new name.
pub const RENAMED: &[(&str, &str)] = &[
    ("rates.substeps", "rates.steps_per_control"),
    ("rates.solver_iterations", "rates.solver_substeps"),
    ("rates.contact_substeps", "rates.contact_pieces"),
];

/// Keys that no longer exist, each with what to do instead; refused by name.
pub const REMOVED: &[(&str, &str)] = &[(
    "controller.generic",
    "every arm runs the one controller now (controllers::controller): delete the key",
)];

/// A world file (`worlds/NAME.toml`) as written: every table and key, with its default.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// One line: what the world demonstrates.
    pub description: String,
    /// How long the run lasts, s.
    pub duration_s: f64,
    /// `[arm]`: which arm: the paper's 2-DOF arm (axis 1 fixed) or its 3-DOF form.
    #[serde(default)]
    pub arm: ArmSpec,
    /// `[plant]`: the simulated arm's true numbers (the controller never reads them).
    #[serde(default)]
    pub plant: PlantSpec,
    /// The controller's model; absent = the same numbers as the plant.
    #[serde(default)]
    pub model: Option<ModelSpec>,
    /// `[sensors]`: the encoders and their counter clock.
    #[serde(default)]
    pub sensors: SensorSpec,
    /// `[rates]`: control period, physics steps, recording periods.
    #[serde(default)]
    pub rates: RateSpec,
    /// The output chain from the command to the applied torque (plant side).
    #[serde(default)]
    pub actuation: ActuationSpec,
    /// `[estimator]`: how the controller estimates the state and the force.
    #[serde(default)]
    pub estimator: EstimatorSpec,
    /// `[controller]`: the law, its target impedance and the controller's own hardware.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// `[x0]`: the planned virtual equilibrium X0(t).
    #[serde(default)]
    pub x0: PathSpec,
    /// `[initial]`: the arm's state at t = 0.
    #[serde(default)]
    pub initial: InitialSpec,
    /// `[[external_force]]`: known forces applied to the links.
    #[serde(default)]
    pub external_force: Vec<ExternalForceSpec>,
    /// Colliders on the arm (absent: the arm touches nothing).
    pub contact: Option<Contact>,
    /// A flat surface: a fixed cuboid whose top face is at `height_m`.
    pub surface: Option<Surface>,
    /// A semicircular bump on the surface.
    pub obstacle: Option<Obstacle>,
    /// A free pendulum with a padded bob.
    pub pendulum: Option<Pendulum>,
    /// Several runs of this world side by side in one recording (see [`CaseSpec`]).
    #[serde(default)]
    pub case: Vec<CaseSpec>,
    /// Settings of the identification (`ddarm identify`, law `identify`).
    #[serde(default)]
    pub identify: IdentifySpec,
    /// The varied free motion of `law = "motion"` (controllers::motion, issue 39).
    #[serde(default)]
    pub motion: MotionFileSpec,
}

/// `[motion]`: seeded varied free motion on a 3-DOF or URDF arm (`law = "motion"`): moves to
/// random targets, multi-sines and rests, drawn on the controller's model within its limits.
/// Per-joint lists in chain order.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MotionFileSpec {
    /// The draws' seed.
    pub seed: u64,
    /// Held at the start pose until then, s.
    pub start_s: f64,
    /// Segments are drawn until then, s (absent: the run's `duration_s`).
    pub duration_s: Option<f64>,
    /// Each joint's range (lower, upper), rad; absent: the URDF's limits.
    pub range_rad: Option<Vec<[f64; 2]>>,
    /// Kept clear of each end of the range, rad.
    pub range_margin_rad: f64,
    /// Each joint's top speed, rad/s.
    pub max_speed_rad_s: Vec<f64>,
    /// A segment's share of the top speed is drawn uniform in [lo, hi].
    pub speed_share: [f64; 2],
    /// The share of each actuator's limit the model's torque may use.
    pub torque_share: f64,
    /// A plane every link stays above, m; absent: none.
    pub keep_above_z_m: Option<f64>,
    /// The links' radius for the clearance checks, m.
    pub link_radius_m: f64,
    /// A rest's length is drawn uniform in [lo, hi], s.
    pub rest_s: [f64; 2],
    /// The chance a segment is a multi-sine (else a move).
    pub sine_chance: f64,
    /// The chance a rest follows a segment.
    pub rest_chance: f64,
    /// The servo's proportional gains, N·m/rad.
    pub kp_nm_rad: Vec<f64>,
    /// Its derivative gains, N·m·s/rad.
    pub kd_nms_rad: Vec<f64>,
}

impl Default for MotionFileSpec {
    fn default() -> Self {
        Self {
            seed: 1,
            start_s: 0.5,
            duration_s: None,
            range_rad: None,
            range_margin_rad: 0.2,
            max_speed_rad_s: Vec::new(),
            speed_share: [0.05, 1.0],
            torque_share: 0.6,
            keep_above_z_m: None,
            link_radius_m: 0.05,
            rest_s: [0.2, 1.5],
            sine_chance: 0.35,
            rest_chance: 0.3,
            kp_nm_rad: Vec::new(),
            kd_nms_rad: Vec::new(),
        }
    }
}

/// One joint's release in the identification.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IdentifyJointSpec {
    /// The virtual spring K of (23).
    pub spring_nm_rad: f64,
    /// Step of the spring's equilibrium at 0.5 s (the release amplitude).
    pub step_rad: f64,
    /// The run's length, s.
    pub duration_s: f64,
}

/// `[identify]`: the paper's releases (23)–(26) and the least-squares excitation.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct IdentifySpec {
    /// The joint the law `identify` swings: 2 (link 2 alone) or 3 (joint 2 held); on the 3-DOF
    /// arm 1, 2 or 3 (the others held at 0).
    pub swing: u8,
    /// Joint 1's release (the 3-DOF arm; joints 2 and 3 held hanging).
    pub joint1: IdentifyJointSpec,
    /// Joint 2's release.
    pub joint2: IdentifyJointSpec,
    /// Joint 3's release.
    pub joint3: IdentifyJointSpec,
    /// PD gains of joint 2's hold while joint 3 swings.
    pub hold_kp_nm_rad: f64,
    /// The hold's derivative gain, N·m·s/rad.
    pub hold_kd_nms_rad: f64,
    /// The least-squares identification's exciting motion and regression.
    pub excitation: ExcitationSpec,
    /// The chain identification's (a 3-DOF or URDF arm): the Fourier series, its design and
    /// the regression (controllers::fourier, controllers::identify_chain).
    pub fourier: FourierSpec,
}

/// `[identify.fourier]`: the exciting trajectory of `identify` on a chain (Swevers et al. 1997),
/// what its design must respect, and the regression's windows. Per-joint lists in chain order.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FourierSpec {
    /// The base frequency f_f, Hz (the period 1/f_f).
    pub base_hz: f64,
    /// Harmonics per joint (1 to 8).
    pub harmonics: usize,
    /// The blend from rest into the periodic motion, s.
    pub ramp_s: f64,
    /// When the motion starts (held at the start pose before), s.
    pub start_s: f64,
    /// The run's length, s.
    pub duration_s: f64,
    /// The design's seed (the identification run's trajectory).
    pub seed: u64,
    /// The validation run's seed (another trajectory, never fitted).
    pub validation_seed: u64,
    /// Each joint's range (lower, upper), rad; absent: the URDF's limits (a 3-DOF arm must give
    /// them).
    pub range_rad: Option<Vec<[f64; 2]>>,
    /// Kept clear of each end of the range, rad.
    pub range_margin_rad: f64,
    /// Each joint's top speed, rad/s.
    pub max_speed_rad_s: Vec<f64>,
    /// The share of each actuator's limit the model's torque may use.
    pub torque_share: f64,
    /// A plane every link stays above (the table's top, the floor), m; absent: none.
    pub keep_above_z_m: Option<f64>,
    /// The links' radius for the collision checks, m.
    pub link_radius_m: f64,
    /// The servo's proportional gains, N·m/rad.
    pub kp_nm_rad: Vec<f64>,
    /// Its derivative gains, N·m·s/rad.
    pub kd_nms_rad: Vec<f64>,
    /// Random draws the design scores.
    pub candidates: usize,
    /// Refining perturbations of the best draw.
    pub refinements: usize,
    /// Samples per period for the design's constraints and score.
    pub samples: usize,
    /// The regression's half-window ℓ, s.
    pub window_s: f64,
    /// The longest gap between a joint's edges inside a window, s.
    pub max_gap_s: f64,
    /// Edges on each side of a rate fit.
    pub fit_half_edges: usize,
    /// Newey–West lags of the intervals.
    pub hac_lags: usize,
    /// The slowest rate of any joint at a window's ends and middle, rad/s.
    pub min_speed_rad_s: f64,
    /// Physics steps per control period in the identification's runs (0: the world's).
    pub steps_per_control: u32,
    /// Rapier's solver substeps per physics step in them (0: the world's).
    pub solver_substeps: u32,
}

impl Default for FourierSpec {
    fn default() -> Self {
        Self {
            base_hz: 0.1,
            harmonics: 5,
            ramp_s: 2.0,
            start_s: 0.5,
            duration_s: 52.5,
            seed: 1,
            validation_seed: 2,
            range_rad: None,
            range_margin_rad: 0.1,
            max_speed_rad_s: Vec::new(),
            torque_share: 0.6,
            keep_above_z_m: None,
            link_radius_m: 0.05,
            kp_nm_rad: Vec::new(),
            kd_nms_rad: Vec::new(),
            candidates: 40,
            refinements: 80,
            samples: 80,
            window_s: 0.05,
            max_gap_s: 0.01,
            fit_half_edges: 4,
            hac_lags: 4,
            min_speed_rad_s: 0.05,
            steps_per_control: 0,
            solver_substeps: 0,
        }
    }
}

/// One joint's exciting motion (controllers::excite), in its encoder coordinate (θ2; θ3 − θ2).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExciteJointSpec {
    /// The stroke's middle, rad.
    pub center_rad: f64,
    /// Half the stroke, rad.
    pub half_stroke_rad: f64,
    /// Up to four plateau speeds, each run up and down the stroke.
    pub speeds_rad_s: Vec<f64>,
    /// The ramps' acceleration, rad/s².
    pub accel_rad_s2: f64,
    /// The servo's proportional gain, N·m/rad.
    pub kp_nm_rad: f64,
    /// The servo's derivative gain, N·m·s/rad.
    pub kd_nms_rad: f64,
}

/// `[identify.excitation]`: the motion and the regression of `identify --method least-squares`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ExcitationSpec {
    /// Joint 2's motion (θ2).
    pub joint2: ExciteJointSpec,
    /// Joint 3's motion (θ3 − θ2).
    pub joint3: ExciteJointSpec,
    /// When the motion starts (held at each stroke's lower end before), and the run's length.
    pub start_s: f64,
    /// The run's length, s.
    pub duration_s: f64,
    /// The regression's windows, the longest gap between a joint's edges inside one (the
    /// slowest speed used is one pulse per gap), the edges per side of each rate fit, and the
    /// Newey–West lags.
    pub window_s: f64,
    /// The longest gap between a joint's edges inside a window, s.
    pub max_gap_s: f64,
    /// Edges on each side of a rate fit.
    pub fit_half_edges: usize,
    /// Newey–West lags of the intervals.
    pub hac_lags: usize,
    /// The slowest rate of either joint at a window's ends (near reversals the rate fit is poor).
    pub min_speed_rad_s: f64,
    /// Physics steps per control period in this run (the plant's integration, not the
    /// controller's): the method resolves the integrator's own O(h) error (J02 +0.005 % at
    /// 250 µs steps, +0.001 % at 15.6 µs), so the plant is stepped finely here.
    pub steps_per_control: u32,
}

impl Default for ExcitationSpec {
    fn default() -> Self {
        Self {
            // Joint 2 swings the whole arm about the hanging position; 0.6 rad either side
            // keeps gravity (6.0 N·m at 90°) and the ramps inside its 15.2 N·m.
            joint2: ExciteJointSpec {
                center_rad: 0.0,
                half_stroke_rad: 0.6,
                speeds_rad_s: vec![0.3, 0.7, 1.5],
                accel_rad_s2: 6.0,
                kp_nm_rad: 100.0,
                kd_nms_rad: 6.0,
            },
            // Joint 3 (relative to link 2) over 1.2 rad either side, at other speeds, so that
            // its reversals do not fall on joint 2's.
            joint3: ExciteJointSpec {
                center_rad: 0.0,
                half_stroke_rad: 1.2,
                speeds_rad_s: vec![0.4, 1.0, 2.2],
                accel_rad_s2: 10.0,
                kp_nm_rad: 5.0,
                kd_nms_rad: 0.5,
            },
            start_s: 0.5,
            duration_s: 60.0,
            window_s: 0.1,
            max_gap_s: 0.01,
            fit_half_edges: 4,
            hac_lags: 4,
            min_speed_rad_s: 0.2,
            steps_per_control: 128,
        }
    }
}

impl Default for ExciteJointSpec {
    fn default() -> Self {
        ExcitationSpec::default().joint2
    }
}

impl Default for IdentifySpec {
    fn default() -> Self {
        Self {
            swing: 2,
            // Joint 1 (the 3-DOF arm, links 2 and 3 held hanging): K = 60 N·m/rad (1.45 Hz on
            // Table 3's 0.72 kg·m²), dead band Cf/K ≈ 1.8 mrad (2.2 pulses), a 0.3 rad release
            // and 20 s: ζ ≈ 2e-4, the decay is nearly all Coulomb's.
            joint1: IdentifyJointSpec {
                spring_nm_rad: 60.0,
                step_rad: 0.3,
                duration_s: 20.0,
            },
            // Joint 2: K = 60 N·m/rad (2.8 Hz on J02 = 0.187), dead band Cf/K ≈ 8 mrad, 0.2 rad
            // release (12.9 N·m peak with gravity, inside the 15.2 N·m limit).
            joint2: IdentifyJointSpec {
                spring_nm_rad: 60.0,
                step_rad: 0.2,
                duration_s: 8.0,
            },
            // Joint 3: K = 1 N·m/rad (0.85 Hz on J03 = 0.035), dead band Cf/K ≈ 3 mrad (4
            // pulses), a 0.5 rad release and 40 s: ζ ≈ 0.003, so the viscous part shows only
            // over many swings.
            joint3: IdentifyJointSpec {
                spring_nm_rad: 1.0,
                step_rad: 0.5,
                duration_s: 40.0,
            },
            hold_kp_nm_rad: 200.0,
            hold_kd_nms_rad: 5.0,
            excitation: ExcitationSpec::default(),
            fourier: FourierSpec::default(),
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
    /// `--set KEY=VALUE` overrides applied to the world for this case, in order.
    #[serde(default)]
    pub set: Vec<String>,
    /// A named estimator-and-law chain whose overrides follow `set` (`chain = "improved"`:
    /// [`IMPROVED_CHAIN`]), so that the worlds name the chain instead of repeating its keys.
    #[serde(default)]
    pub chain: Option<ChainPreset>,
    /// The case is expected to end in this fault (a failure shown on purpose, e.g. the paper's
    /// own numbers where they do not hold): the run records it, says so, and goes on. Another
    /// fault, one outside the window, or none fails the run.
    #[serde(default)]
    pub expect_fault: Option<ExpectedFault>,
}

/// `expect_fault = { kind = "joint-range", joint = 3, from_s = 7.0, to_s = 8.0 }`: the fault a
/// case shows on purpose, and when.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExpectedFault {
    /// Which fault.
    pub kind: ExpectedFaultKind,
    /// For `joint-range`: which joint (2 or 3); absent = either.
    #[serde(default)]
    pub joint: Option<u8>,
    /// The window the fault's time must fall in, s.
    pub from_s: f64,
    /// The window's end, s.
    pub to_s: f64,
}

/// The faults a case can expect (an interruption is never one).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ExpectedFaultKind {
    /// A state or a torque went NaN or infinite.
    NonFinite,
    /// A joint left its range.
    JointRange,
    /// The arm's energy grew without bound.
    EnergyGrowth,
}

impl ExpectedFault {
    /// Whether `f` is this fault, in its window.
    pub fn matches(&self, f: &crate::outcome::Fault) -> bool {
        use crate::outcome::FaultKind as K;
        let kind = match (&f.kind, self.kind) {
            (K::NonFinite, ExpectedFaultKind::NonFinite) => true,
            (K::EnergyGrowth { .. }, ExpectedFaultKind::EnergyGrowth) => true,
            (K::JointRange { joint, .. }, ExpectedFaultKind::JointRange) => {
                self.joint.is_none_or(|j| j == *joint)
            }
            _ => false,
        };
        kind && (self.from_s..=self.to_s).contains(&f.t_s)
    }
}

impl std::fmt::Display for ExpectedFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = match self.kind {
            ExpectedFaultKind::NonFinite => "a non-finite state".to_string(),
            ExpectedFaultKind::EnergyGrowth => "energy growth".to_string(),
            ExpectedFaultKind::JointRange => match self.joint {
                Some(j) => format!("joint {j} out of its range"),
                None => "a joint out of its range".to_string(),
            },
        };
        write!(f, "{kind} between {} s and {} s", self.from_s, self.to_s)
    }
}

/// The chains a case can name.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ChainPreset {
    /// docs/paper.md §9: [`IMPROVED_CHAIN`].
    Improved,
}

/// The improved chain (docs/paper.md §9, issue 24), one for every world:
/// - the edge Kalman filter, taught by edges alone (`kalman_no_edge = 'project'`: a tick with no
///   edge clamps the angle into its cell and relaxes the rate, but moves no estimate the force
///   path reads), its disturbance free to follow a contact (PSD 1e5);
/// - the state predicted to the middle of the coming hold interval past the output delay the
///   controller's own `[controller.drive]` implies;
/// - inertia shaping by the model residual's F̂ on that filter, low-passed per joint at 15 % of
///   its edge rate (2–80 Hz: controllers::edge_rate);
/// - Coulomb compensation in the planned direction inside the band (`coulomb_sign =
///   'planned'`): friction is compensated from the moment the plan moves;
/// - the fallback to the paper's law while a contact holds the arm (controllers::fallback),
///   and there the recorded force estimate is the held contact's: the residual without its
///   inertia across the tip's motion, its mean over the last 20 ms (`force_window_s`; the
///   law's own estimate is unchanged);
/// - its commands written as the D/A's codes, and logged so (`controller.drive.quantize_commands`):
///   without it a change below one level feeds back through the model, and the run's figures
///   jump under a 1e-9 change of a model number (issue 39).
pub const IMPROVED_CHAIN: [&str; 11] = [
    "estimator.acceleration='kalman'",
    "estimator.kalman_no_edge='project'",
    "estimator.kalman_disturbance_psd=1e5",
    "estimator.predict='mid-hold'",
    "controller.feedback='force'",
    "estimator.force='residual'",
    "estimator.force_edge_share=0.15",
    "estimator.coulomb_sign='planned'",
    "controller.fallback.enabled=true",
    "estimator.force_window_s=0.02",
    "controller.drive.quantize_commands=true",
];

impl ChainPreset {
    /// The overrides the chain stands for.
    pub fn sets(self) -> &'static [&'static str] {
        match self {
            ChainPreset::Improved => &IMPROVED_CHAIN,
        }
    }
}

/// Link values a file gives; the ones it leaves out come from elsewhere (the paper's, the
/// plant's). A given value is checked like any other — `nan` is an error, not "unset".
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Mass, kg.
    pub mass_kg: Option<f64>,
    /// Length from this joint to the next (or the tip), m.
    pub length_m: Option<f64>,
    /// The centre of mass's distance from the joint, along the link, m.
    pub com_m: Option<f64>,
    /// Moment of inertia about the joint, kg·m² (J02 / J03 of Table 3).
    pub inertia_kgm2: Option<f64>,
    /// Viscous friction D, N·m·s/rad.
    pub viscous_nms_rad: Option<f64>,
    /// Sliding (Coulomb) friction Cf, N·m.
    pub coulomb_nm: Option<f64>,
    /// The plant only: the break-away torque of the joint's dry friction, above the sliding
    /// `coulomb_nm` (stiction). Absent: it breaks away at the sliding value.
    pub static_coulomb_nm: Option<f64>,
    /// The motor's torque limit, N·m.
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

/// `[arm]`: the arm's form.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmSpec {
    /// `dd2`: the paper's experiments, joints 2 and 3 with axis 1 fixed; `dd3`: axis 1 active
    /// too (the paper's future work, docs/paper.md §11).
    pub kind: ArmKind,
    /// `dd3`: links 2 and 3 as solid rods of this radius about their own axes (what axis 1 sees
    /// of them; the paper prints no value), m.
    pub rod_radius_m: f64,
    /// `dd3`: |axis 1's angle| allowed, rad.
    pub joint1_range_rad: f64,
    /// `urdf`: the robot description, relative to the current directory or else the world
    /// file's folder (docs/arms.md).
    pub urdf: Option<String>,
    /// `urdf`: the link the chain starts from (its frame is the world's).
    pub base_link: Option<String>,
    /// `urdf`: the link whose origin is the tip.
    pub tip_link: Option<String>,
    /// `urdf`: the joints the controller actuates, base first; they must be the moving joints
    /// between base_link and tip_link (joints off that path — the Panda's fingers — are locked
    /// at 0 and merged). Absent: all of them; an empty list is refused (it would actuate
    /// nothing, or mean "all" by accident).
    pub actuated: Option<Vec<String>>,
}

impl Default for ArmSpec {
    fn default() -> Self {
        Self {
            kind: ArmKind::Dd2,
            rod_radius_m: 0.02,
            joint1_range_rad: std::f64::consts::PI,
            urdf: None,
            base_link: None,
            tip_link: None,
            actuated: None,
        }
    }
}

/// `arm.kind`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ArmKind {
    /// Joints 2 and 3, axis 1 fixed.
    Dd2,
    /// Joints 1, 2 and 3, axis 1 vertical.
    Dd3,
    /// A robot description (`arm.urdf`): the chain from `base_link` to `tip_link`.
    Urdf,
}

/// `[plant.joints]` / `[model.joints]`: per-joint values a URDF lacks, base first (absent: the
/// URDF's `<dynamics>`, 0 where it has none; an empty list is refused; docs/arms.md names the
/// values used).
#[derive(Clone, Debug, Deserialize, Default, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct JointsSpec {
    /// Viscous friction per joint, N·m·s/rad.
    pub viscous_nms_rad: Option<Vec<f64>>,
    /// Coulomb friction per joint, N·m.
    pub coulomb_nm: Option<Vec<f64>>,
    /// Armature per joint (the rotor's inertia reflected to the joint), kg·m² (absent: 0; URDF
    /// has no element for it).
    pub armature_kgm2: Option<Vec<f64>>,
}

/// `[plant]`: the arm as it really is (Tables 1–3 unless a key says otherwise).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSpec {
    /// Gravity's magnitude, m/s² (0: the arm lies flat).
    pub gravity_m_s2: f64,
    /// false: link 3 removed, link 2 alone (docs/paper.md §7: free swing, 1-DOF step).
    pub with_link3: bool,
    /// Link 1 (the column axis 1 turns; `arm.kind = "dd3"` only).
    pub link1: LinkSpec,
    /// Link 2 (axis 2 to axis 3).
    pub link2: LinkSpec,
    /// Link 3 (axis 3 to the tip).
    pub link3: LinkSpec,
    /// Each joint's range, as its encoder reads it (θ2, θ3 − θ2): |angle| beyond it stops the run.
    #[serde(deserialize_with = "pair")]
    pub joint_range_rad: [f64; 2],
    /// A URDF arm's friction per joint (`arm.kind = "urdf"`).
    pub joints: JointsSpec,
    /// How the real arm differs from its description (`arm.kind = "urdf"`): seeded deviations
    /// of every link's inertial values and every joint's armature and friction.
    pub deviation: Option<DeviationSpec>,
    /// A payload the controller is not told of (`arm.kind = "urdf"`): a point mass on the last
    /// link, kg (0: none).
    pub payload_kg: f64,
    /// Where the payload sits in the last link's frame, m (absent: at the tip).
    pub payload_at_m: Option<[f64; 3]>,
}

/// `[plant.deviation]`: a real robot is not its URDF. Each link's mass, centre of mass and
/// inertia, each joint's armature and friction, are drawn once from `seed`, uniform within ±
/// the stated spread, over the file's numbers and `[plant.joints]` (the data sheet's, which the
/// controller's prior keeps).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DeviationSpec {
    /// The draws' seed.
    pub seed: u64,
    /// Each link's mass, ± %.
    pub mass_pct: f64,
    /// Each link's centre of mass, ± mm on each axis of its frame.
    pub com_mm: f64,
    /// Each link's inertia about its centre of mass: its three principal second moments
    /// (Σ_k = (λ_i + λ_j − λ_k)/2, which a physical body has ≥ 0), each ± %.
    pub inertia_pct: f64,
    /// Each joint's armature, ± %.
    pub armature_pct: f64,
    /// Each joint's viscous and Coulomb friction, ± % each.
    pub friction_pct: f64,
    /// Where the spreads come from (recorded with the run).
    pub source: String,
}

impl Default for DeviationSpec {
    fn default() -> Self {
        Self {
            seed: 1,
            mass_pct: 0.0,
            com_mm: 0.0,
            inertia_pct: 0.0,
            armature_pct: 0.0,
            friction_pct: 0.0,
            source: String::new(),
        }
    }
}

impl Default for PlantSpec {
    fn default() -> Self {
        Self {
            gravity_m_s2: 9.81,
            with_link3: true,
            link1: LinkSpec::default(),
            link2: LinkSpec::default(),
            link3: LinkSpec::default(),
            joint_range_rad: [std::f64::consts::PI, std::f64::consts::PI],
            joints: JointsSpec::default(),
            deviation: None,
            payload_kg: 0.0,
            payload_at_m: None,
        }
    }
}

/// The controller's model: explicit link values over the plant's, then scale factors.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSpec {
    /// A model file (as `ddarm identify` writes: `[link2]`, `[link3]` tables of link values on
    /// the 2-DOF arm, `[[joint]]` tables on a chain) over the plant's numbers (a URDF arm: over
    /// its description), under the values below. A relative path is taken from the current
    /// directory, else from the world file's folder; `""` names none (a case's way back to the
    /// description).
    pub file: Option<String>,
    /// Link 1's values over the file's and the plant's (`arm.kind = "dd3"`).
    pub link1: LinkSpec,
    /// Link 2's values over the file's and the plant's.
    pub link2: LinkSpec,
    /// Link 3's values over the file's and the plant's.
    pub link3: LinkSpec,
    /// Multiplies both links' inertia (mismatch studies).
    pub inertia_scale: f64,
    /// Multiplies both links' viscous and Coulomb friction.
    pub friction_scale: f64,
    /// A URDF arm: multiplies every link's mass and inertia tensor in the model (a payload or
    /// a mass error the controller does not know of).
    pub mass_scale: f64,
    /// A URDF arm's friction per joint, as the controller believes it (empty: the plant's).
    pub joints: JointsSpec,
}

impl Default for ModelSpec {
    fn default() -> Self {
        Self {
            file: None,
            link1: LinkSpec::default(),
            link2: LinkSpec::default(),
            link3: LinkSpec::default(),
            inertia_scale: 1.0,
            friction_scale: 1.0,
            mass_scale: 1.0,
            joints: JointsSpec::default(),
        }
    }
}

/// A model file's contents.
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Link 1's identified values (the 3-DOF arm's).
    #[serde(default)]
    pub link1: LinkSpec,
    /// Link 2's identified values.
    #[serde(default)]
    pub link2: LinkSpec,
    /// Link 3's identified values.
    #[serde(default)]
    pub link3: LinkSpec,
    /// Where a chain's file came from (`ddarm identify` on a chain): not read by the model.
    #[serde(default)]
    pub source: Option<toml::Table>,
    /// A chain's identified values, joint by joint (`ddarm identify` on a URDF or 3-DOF arm).
    #[serde(default)]
    pub joint: Vec<ChainJointFile>,
}

/// One joint of an identified chain's model file: its link's inertial values in its frame and
/// the joint's armature and friction.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ChainJointFile {
    /// The joint's name (the URDF's, or `joint1` … on the 3-DOF arm).
    pub name: String,
    /// The link's mass, kg.
    pub mass_kg: f64,
    /// Its centre of mass in its frame, m.
    pub com_m: [f64; 3],
    /// Its inertia about the centre of mass, in its frame: xx, xy, yy, xz, yz, zz, kg·m².
    pub inertia_kgm2: [f64; 6],
    /// The rotor's reflected inertia, kg·m².
    pub armature_kgm2: f64,
    /// Viscous friction, N·m·s/rad.
    pub viscous_nms_rad: f64,
    /// Coulomb friction, N·m.
    pub coulomb_nm: f64,
}

/// `[sensors]`: the optical encoders and the pulse-interval counter.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    /// Pulses per revolution of each encoder.
    pub pulses_per_rev: u32,
    /// The counter's clock that times the pulses, Hz.
    pub clock_hz: u64,
}

impl Default for SensorSpec {
    fn default() -> Self {
        Self {
            pulses_per_rev: 8000,
            clock_hz: 1_000_000,
        }
    }
}

/// The rates. One word, one meaning: a *physics step* is one Rapier `step`
/// (`steps_per_control` of them per control period); Rapier's own *solver substeps* divide a
/// physics step inside Rapier; a step near soft contact is split into *contact pieces*.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RateSpec {
    /// The control period T, s (the paper's 2 ms).
    pub control_period_s: f64,
    /// Physics steps per control period.
    pub steps_per_control: u32,
    /// Rapier's internal solver substeps per physics step.
    pub solver_substeps: u32,
    /// The most pieces a physics step is split into while the padding or a compliant surface
    /// is within reach (their forces are explicit, held per piece).
    pub contact_pieces: u32,
    /// Scalar channels are recorded at this period (a whole number of physics steps).
    pub record_period_s: f64,
    /// The 3D scene is recorded at this period (a whole number of physics steps).
    pub scene_period_s: f64,
}

impl Default for RateSpec {
    fn default() -> Self {
        Self {
            control_period_s: 0.002,
            steps_per_control: 8,
            solver_substeps: 1,
            contact_pieces: 1,
            record_period_s: 0.001,
            scene_period_s: 0.02,
        }
    }
}

/// `[actuation]`: what stands between the controller's command and the joint's torque. The
/// defaults are an arm of the paper's time (docs/paper.md §5); 0 switches a stage off.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuationSpec {
    /// From sampling to the torque's output, s.
    pub compute_delay_s: f64,
    /// D/A resolution over each joint's torque range ±τ_max.
    pub dac_bits: u32,
    /// The current amplifier's first-order bandwidth, Hz.
    pub amplifier_bandwidth_hz: f64,
}

impl Default for ActuationSpec {
    fn default() -> Self {
        Self {
            // (A19)–(A22), the estimator and the residual on an 80386 + 80387 at 16 MHz.
            compute_delay_s: 0.001,
            // A D/A board of the period.
            dac_bits: 12,
            // The current loop of a DD motor's servo amplifier.
            amplifier_bandwidth_hz: 500.0,
        }
    }
}

/// `[estimator]`: what the controller computes θ̇, θ̈ and F̂ with.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorSpec {
    /// θ̇ from the `pulse-interval` (the paper's) or the `mean-interval` since the last tick.
    pub velocity: VelocityMethod,
    /// With no edge for this long, s, the rate is taken as zero.
    pub velocity_timeout_s: f64,
    /// The θ̈ stencil: `least-squares` (the paper's) or `smooth`.
    pub accel_stencil: AccelStencil,
    /// Cut-off of the low-pass on θ̈, Hz (0 = none).
    pub accel_cutoff_hz: f64,
    /// Cut-off of the low-pass on the recorded force estimate, Hz (0 = none).
    pub force_cutoff_hz: f64,
    /// The model's Coulomb term uses a ramp of this half-width instead of sgn(θ̇).
    pub coulomb_band_rad_s: f64,
    /// Surface recovery: `paper` ((31), X0 + K⁻¹F̂, default) or `kinematics` (the full
    /// impedance solved for X, which restates the encoders' forward kinematics: a baseline).
    pub shape: ShapeMethod,
    /// Coulomb compensation follows the `estimate`d velocity (default) or, inside the band,
    /// the `planned` motion.
    pub coulomb_sign: CoulombSign,
    /// θ̈ from the `stencil` (the paper's four-point differential + low-pass, default) or the
    /// model-based `observer` (controllers::observer) of bandwidth `observer_hz`.
    pub acceleration: AccelSource,
    /// The observer's bandwidth, Hz.
    pub observer_hz: f64,
    /// Delay compensation: evaluate the law on the state predicted this far ahead (s).
    pub lead_s: f64,
    /// `kalman` (θ̈ = a_m + d̂ from the edge Kalman filter, controllers::kalman): its tuning.
    pub kalman_disturbance_psd: f64,
    /// The filter's acceleration-noise PSD.
    pub kalman_accel_psd: f64,
    /// One edge's position noise, rad.
    pub kalman_edge_sigma_rad: f64,
    /// What the filter does with a tick that brings no edge: `measure` (the cell boundary and
    /// the rate bound as measurements, default) or `project` (the angle clamped into the cell,
    /// the rate relaxed toward its bound over `kalman_rate_relax_s`; controllers::kalman).
    pub kalman_no_edge: NoEdge,
    /// With `project`: the rate's relaxation time toward its bound, s.
    pub kalman_rate_relax_s: f64,
    /// The force estimate low-passed per joint at this share of its edge rate, between
    /// `force_min_hz` and `force_max_hz` (0 = not filtered; controllers::edge_rate).
    pub force_edge_share: f64,
    /// The force filter's lowest bandwidth, Hz.
    pub force_min_hz: f64,
    /// The force filter's highest bandwidth, Hz.
    pub force_max_hz: f64,
    /// While the fallback holds a contact, the recorded force estimate is the quasi-static
    /// residual's mean over this window (s; 0 = off; controllers::controller).
    pub force_window_s: f64,
    /// Learn each joint's Coulomb friction online while the arm moves free (with the
    /// fallback): the estimate's time constant, s (0 = off), and the slowest rate it learns at.
    pub adapt_coulomb_tau_s: f64,
    /// The slowest joint rate the adaptation learns at, rad/s.
    pub adapt_coulomb_min_speed_rad_s: f64,
    /// The controller's belief of the time from a tick to its torque acting (s); absent, the
    /// delay its `[controller.drive]` implies.
    pub output_delay_s: Option<f64>,
    /// `none` (default; `lead_s` applies) or `mid-hold`: the law on the state predicted to
    /// t + output_delay_s + T/2, the torque being computed solved for.
    pub predict: Predict,
    /// The external force: the model `residual` (default) or the `momentum` observer of
    /// bandwidth `momentum_hz`.
    pub force: ForceSource,
    /// The momentum observer's bandwidth, Hz.
    pub momentum_hz: f64,
}

/// `estimator.predict`: the state the law is evaluated on.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Predict {
    /// The estimate (advanced by `lead_s`, if set).
    #[default]
    None,
    /// The state predicted to the middle of the coming hold interval.
    MidHold,
}

/// `estimator.force`: where F̂ comes from.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ForceSource {
    /// The model residual of the law, (27).
    #[default]
    Residual,
    /// The generalized-momentum observer (controllers::momentum).
    Momentum,
}

impl Default for EstimatorSpec {
    fn default() -> Self {
        // The estimator's own defaults (controllers::EstimatorConfig), then the rest.
        let e = EstimatorConfig::default();
        Self {
            velocity: e.velocity,
            velocity_timeout_s: e.velocity_timeout_s,
            accel_stencil: e.accel_stencil,
            accel_cutoff_hz: e.accel_cutoff_hz,
            force_cutoff_hz: 20.0,
            coulomb_band_rad_s: 0.02,
            shape: ShapeMethod::default(),
            coulomb_sign: CoulombSign::default(),
            acceleration: AccelSource::default(),
            observer_hz: 20.0,
            lead_s: 0.0,
            kalman_disturbance_psd: KalmanConfig::default().disturbance_psd,
            kalman_accel_psd: KalmanConfig::default().accel_psd,
            kalman_edge_sigma_rad: KalmanConfig::default().edge_sigma_rad,
            kalman_no_edge: KalmanConfig::default().no_edge,
            kalman_rate_relax_s: KalmanConfig::default().rate_relax_s,
            force_edge_share: 0.0,
            force_min_hz: 2.0,
            force_max_hz: 80.0,
            force_window_s: 0.0,
            adapt_coulomb_tau_s: 0.0,
            adapt_coulomb_min_speed_rad_s: 0.1,
            output_delay_s: None,
            predict: Predict::None,
            force: ForceSource::Residual,
            momentum_hz: 30.0,
        }
    }
}

/// `estimator.acceleration`: where θ̈ comes from.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum AccelSource {
    /// The paper's four-point differential and low-pass.
    #[default]
    Stencil,
    /// The model-based observer (controllers::observer).
    Observer,
    /// The edge Kalman filter (controllers::kalman).
    Kalman,
}

/// `controller.law`: which law computes the torque.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LawKind {
    /// No torque: the arm hangs free.
    #[default]
    None,
    /// The 1-DOF joint impedance (28) about joint 2.
    Joint,
    /// The Cartesian impedance (12)/(A17) at the tip.
    Cartesian,
    /// The identification pendulum (23) on the joint `identify.swing` names.
    Identify,
    /// The exciting motion of the least-squares identification (`[identify.excitation]`).
    Excite,
    /// Seeded varied free motion (`[motion]`) on a 3-DOF or URDF arm.
    Motion,
}

/// `[controller]`: the law and what it is told.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSpec {
    /// Which law runs.
    pub law: LawKind,
    /// `acceleration` (the paper's (12)/(28), default) or `force` (inertia shaping by F̂).
    pub feedback: Feedback,
    /// Use the law's (I − JᵀMJ) θ̈ term (off: the arm keeps its own inertia).
    pub acceleration_term: bool,
    /// Feed the planned Ẍ0 forward through JᵀMẌ0 of (12)/(A17) (default true, the paper's law);
    /// false drops the term, to show what it does.
    pub feed_forward: bool,
    /// `encoders` (the sensorless chain), `reference` (the true state) or `force-sensor`: the latter two are labelled bounds.
    pub sensing: Sensing,
    /// The target impedance.
    pub target: TargetSpec,
    /// What the controller knows of its own output hardware.
    pub drive: DriveSpec,
    /// The improved chain's fallback to the paper's law in a held contact.
    pub fallback: FallbackSpec,
    /// A redundant URDF arm's null-space posture impedance about its initial joint angles.
    pub posture: PostureSpec,
    /// Collision detection on a joint-space residual, and the reaction (a URDF or 3-DOF arm).
    pub collision: CollisionSpec,
}

/// `[controller.collision]`: collision detection from the motor torques and the encoders
/// (controllers::collision) on the chain controller. Off while `thresholds_nm` is empty.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CollisionSpec {
    /// `model`: the chain's own model residual (27); `momentum`: a generalized-momentum
    /// observer of bandwidth `momentum_hz`.
    pub residual: ResidualKind,
    /// The momentum observer's bandwidth, Hz.
    pub momentum_hz: f64,
    /// The rates the momentum observer's p = M q̇ is built on: `estimate` (the chain's own),
    /// `pulse-interval` (the paper's estimator's, beside the improved chain's Kalman filter) or
    /// `blend` (the pulse-interval rate below `momentum_blend_rad_s`'s lo, the estimate above
    /// its hi).
    pub momentum_velocity: MomentumVelocityKind,
    /// `blend`'s band (lo, hi) of the arm's speed max_j |q̂̇_j|, rad/s: the pulse-interval rates
    /// below lo, the estimate above hi.
    pub momentum_blend_rad_s: [f64; 2],
    /// r_th per joint, N·m (one value for every joint, or one per joint).
    pub thresholds_nm: Vec<f64>,
    /// Thresholds scheduled on the arm's speed (controllers::collision::SpeedSchedule): each
    /// band's upper speed max_j |q̂̇_j|, rad/s, ascending (empty: `thresholds_nm` at any speed).
    pub speed_bands_rad_s: Vec<f64>,
    /// With `speed_bands_rad_s`: r_th per band (one row more than the bands), one value per
    /// joint, N·m; `thresholds_nm` is then the fastest band's.
    pub band_thresholds_nm: Vec<Vec<f64>>,
    /// The window the arm's speed is taken as its largest over, s.
    pub speed_window_s: f64,
    /// `none`: the collision is only reported; `gravity-damping`: the law gives way to
    /// τ = g(q) − D_r q̇ once it is declared.
    pub reaction: ReactionKind,
    /// D_r per joint (one value, or one per joint), N·m·s/rad.
    pub reaction_damping_nms_rad: Vec<f64>,
    /// The window the recorded peak ratio max |r_i| / r_th,i is taken over, s.
    pub window_s: f64,
    /// The detector is armed this long after the start, s (the residual before the first
    /// commands act is the whole gravity torque).
    pub arm_after_s: f64,
}

impl Default for CollisionSpec {
    fn default() -> Self {
        Self {
            residual: ResidualKind::Model,
            momentum_hz: 20.0,
            momentum_velocity: MomentumVelocityKind::Estimate,
            momentum_blend_rad_s: [0.25, 0.5],
            thresholds_nm: Vec::new(),
            speed_bands_rad_s: Vec::new(),
            band_thresholds_nm: Vec::new(),
            speed_window_s: 0.05,
            reaction: ReactionKind::None,
            reaction_damping_nms_rad: Vec::new(),
            window_s: 0.02,
            arm_after_s: 0.1,
        }
    }
}

/// `controller.collision.momentum_velocity`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MomentumVelocityKind {
    /// The chain's own estimate.
    #[default]
    Estimate,
    /// The paper estimator's pulse-interval rate.
    PulseInterval,
    /// The pulse-interval rate at low speeds, the estimate at high ones
    /// (`momentum_blend_rad_s`).
    Blend,
}

/// `controller.collision.residual`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ResidualKind {
    /// The model residual (27) on the chain's own estimate.
    Model,
    /// The generalized-momentum observer.
    Momentum,
}

/// `controller.collision.reaction`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ReactionKind {
    /// Report only.
    None,
    /// Gravity compensation with joint damping.
    GravityDamping,
}

/// `[controller.posture]`: on a redundant arm (more joints than the task's three axes), the
/// null space's impedance τ_p = K_n (q_n − q) − B_n q̇ about the initial angles q_n, acting
/// through the dynamically consistent projector (controllers::task_law). One value for every
/// joint, or one per joint.
#[derive(Clone, Debug, Deserialize, Default, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PostureSpec {
    /// K_n, N·m/rad.
    pub stiffness_nm_rad: Vec<f64>,
    /// B_n, N·m·s/rad.
    pub damping_nms_rad: Vec<f64>,
}

impl Default for ControllerSpec {
    fn default() -> Self {
        Self {
            law: LawKind::None,
            feedback: Feedback::Acceleration,
            acceleration_term: true,
            feed_forward: true,
            sensing: Sensing::Encoders,
            target: TargetSpec::default(),
            drive: DriveSpec::default(),
            fallback: FallbackSpec::default(),
            posture: PostureSpec::default(),
            collision: CollisionSpec::default(),
        }
    }
}

/// `[controller.fallback]`: with `enabled`, the force law (inertia shaping) gives way to the
/// paper's law while a contact holds the arm (controllers::fallback, whose docs give the
/// detector; docs/worlds.md each number's reason).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FallbackSpec {
    /// Turn the fallback on.
    pub enabled: bool,
    /// How long the joints must be held before a contact is declared, s.
    pub hold_s: f64,
    /// The force estimate above which a held arm is in contact, N.
    pub entry_n: f64,
    /// How long no joint may be held before the contact ends, s.
    pub release_s: f64,
    /// The averaged force below which a contact may end, N.
    pub release_n: f64,
    /// The force law's weight rises over this after a release, s.
    pub ramp_s: f64,
}

impl Default for FallbackSpec {
    fn default() -> Self {
        let d = controllers::fallback::ContactFallback::DEFAULT;
        Self {
            enabled: false,
            hold_s: d.hold_s,
            entry_n: d.entry_n,
            release_s: d.release_s,
            release_n: d.release_n,
            ramp_s: d.ramp_s,
        }
    }
}

/// `[controller.drive]`: the controller's own knowledge of the hardware between its command and
/// the joint — its computation time (it can time its own loop) and its current amplifier's
/// data-sheet bandwidth. From these it takes the delay from a tick to its torque acting,
/// δ = compute_delay_s + 1/(2π amplifier_bandwidth_hz), unless `[estimator] output_delay_s`
/// states δ directly. The plant's `[actuation]` is what the hardware really does; the two are
/// set apart on purpose, and agree by default because they describe the same controller of
/// the paper's time (docs/paper.md §5).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriveSpec {
    /// Its computation time, from sampling to the torque's output, s.
    pub compute_delay_s: f64,
    /// 0 = an amplifier the controller takes as ideal (no lag).
    pub amplifier_bandwidth_hz: f64,
    /// Its D/A's resolution over each motor's ±τ_max (0 = none); the least-squares
    /// identification reconstructs the torque its commands became with it.
    pub dac_bits: u32,
    /// Command the D/A's code (the torque its nearest level puts out) and log that as what
    /// acts, instead of the computed torque, which the D/A rounds without the controller
    /// knowing (the paper's, false). The improved chain's (issue 39): its model predicts from
    /// its log, and a log of the computed torque has it predict motion a change below one
    /// level never makes, which the Kalman filter's disturbance reads as a force and inertia
    /// shaping feeds back ×(M/M_d − 1).
    pub quantize_commands: bool,
}

impl Default for DriveSpec {
    fn default() -> Self {
        Self {
            compute_delay_s: 0.001,
            amplifier_bandwidth_hz: 500.0,
            dac_bits: 12,
            quantize_commands: false,
        }
    }
}

impl DriveSpec {
    /// δ = compute_delay_s + 1/(2π f_a): the computation, then the amplifier's first-order lag
    /// taken as its mean delay.
    pub fn delay_s(&self) -> f64 {
        let lag = if self.amplifier_bandwidth_hz > 0.0 {
            1.0 / (std::f64::consts::TAU * self.amplifier_bandwidth_hz)
        } else {
            0.0
        };
        self.compute_delay_s + lag
    }
}

/// Target impedance, per axis (y, z) for the Cartesian law, one value for the joint law.
/// Either `mode = "ratio"` with `xi_pct`, `fn_hz`, `zeta` (A13), or `mode = "direct"` with
/// `mass`, `damping`, `stiffness` (kg, N·s/m, N/m — or kg·m², N·m·s/rad, N·m/rad for the joint law).
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TargetSpec {
    /// `ratio` (ξ, fn, ζ) or `direct` (mass, damping, stiffness).
    pub mode: TargetMode,
    /// Reference inertia for ξ: 4.727 kg for the Cartesian law; the model's J02 for the joint law.
    pub reference_mass_kg: Option<f64>,
    /// ξ = M / reference mass, %, per axis (A13).
    pub xi_pct: Vec<f64>,
    /// Natural frequency per axis, Hz.
    pub fn_hz: Vec<f64>,
    /// Damping ratio ζ per axis.
    pub zeta: Vec<f64>,
    /// Target mass M per axis (kg; kg·m² for the joint law).
    pub mass: Vec<f64>,
    /// Target damping B per axis (N·s/m; N·m·s/rad).
    pub damping: Vec<f64>,
    /// Target stiffness K per axis (N/m; N·m/rad).
    pub stiffness: Vec<f64>,
}

/// `controller.target.mode`: how the target is given.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum TargetMode {
    /// ξ, fn and ζ per axis, the paper's (A13).
    #[default]
    Ratio,
    /// M, B and K per axis.
    Direct,
}

/// The planned virtual equilibrium: X0 = (y0, z0) in metres for the Cartesian law, θ0 in
/// `start[0]` radians for the joint law. `start + step·H(t − step_at_s) +
/// velocity·clamp(t − move_start_s, 0, move_duration_s)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathSpec {
    /// X0(0): (y0, z0), m (θ0 in `start[0]` for the joint law).
    #[serde(deserialize_with = "pair")]
    pub start: [f64; 2],
    /// The step's size.
    #[serde(deserialize_with = "pair")]
    pub step: [f64; 2],
    /// When the step happens, s.
    pub step_at_s: f64,
    /// The ramp's velocity (per second).
    #[serde(deserialize_with = "pair")]
    pub velocity: [f64; 2],
    /// When the ramp starts, s.
    pub move_start_s: f64,
    /// How long the ramp lasts, s.
    pub move_duration_s: f64,
    /// When given, z0 of `start` is replaced by the contact height of the surface
    /// (`surface.height_m` + `contact.tip_radius_m`) minus this depth.
    pub below_surface_m: Option<f64>,
    /// A planned motion from `start` under a time law (controllers::path), instead of the ramp
    /// of `step`, `velocity` and `move_*` (which must then stay zero).
    pub path: Option<PlanSpec>,
    /// `arm.kind = "dd3"`: the plane the path's (a, b) lie in (default: the vertical plane
    /// x = 0, (a, b) = (y, z)).
    pub plane: Option<PlaneSpec>,
}

/// `[x0.plane]`: X0 = origin_m + u a + v b for the path's (a, b).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// The plane's origin, (x, y, z) m.
    pub origin_m: [f64; 3],
    /// The direction of a (a unit vector, x, y, z).
    pub u: [f64; 3],
    /// The direction of b (a unit vector normal to u).
    pub v: [f64; 3],
}

/// `[x0.path]`: one geometry — `waypoints_m` with `segment_s`, or `shape = "circle"` with
/// `center_m`, or `shape = "figure-eight"` with `half_size_m` (both with `cycles` and
/// `duration_s`), or `shape = "sine-series"` with `end_m`, `coeffs_m` and `duration_s` — under `law = "quintic"` or `"trapezoid"` (with `accel_fraction`), from
/// `start_s`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanSpec {
    /// The time law: `quintic` or `trapezoid`.
    pub law: TimeLawKind,
    /// With `trapezoid`: the share of the time on each ramp.
    pub accel_fraction: f64,
    /// When the motion starts, s.
    pub start_s: f64,
    /// The geometry: `waypoints`, `circle`, `figure-eight` or `sine-series`.
    pub shape: ShapeKind,
    /// With `waypoints`: the points after the start, m.
    #[serde(deserialize_with = "pairs")]
    pub waypoints_m: Vec<[f64; 2]>,
    /// With `waypoints`: each segment's duration, s.
    pub segment_s: f64,
    /// With `circle`: its centre, m.
    #[serde(default, deserialize_with = "pair_opt")]
    pub center_m: Option<[f64; 2]>,
    /// With `figure-eight`: its half-widths, m.
    #[serde(default, deserialize_with = "pair_opt")]
    pub half_size_m: Option<[f64; 2]>,
    /// With `sine-series`: the end point, m.
    #[serde(default, deserialize_with = "pair_opt")]
    pub end_m: Option<[f64; 2]>,
    /// With `sine-series`: the coefficients c_k, m.
    #[serde(deserialize_with = "pairs")]
    pub coeffs_m: Vec<[f64; 2]>,
    /// With `circle` or `figure-eight`: the turns (negative: clockwise).
    pub cycles: f64,
    /// With `circle`, `figure-eight` or `sine-series`: the motion's duration, s.
    pub duration_s: f64,
}

impl Default for PlanSpec {
    fn default() -> Self {
        Self {
            law: TimeLawKind::Quintic,
            accel_fraction: 0.25,
            start_s: 0.0,
            shape: ShapeKind::Waypoints,
            waypoints_m: Vec::new(),
            segment_s: 1.0,
            center_m: None,
            half_size_m: None,
            end_m: None,
            coeffs_m: Vec::new(),
            cycles: 1.0,
            duration_s: 0.0,
        }
    }
}

/// `x0.path.law`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum TimeLawKind {
    /// s = 10u³ − 15u⁴ + 6u⁵.
    Quintic,
    /// Trapezoidal speed (`accel_fraction`).
    Trapezoid,
}

/// `x0.path.shape`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeKind {
    /// Straight segments through `waypoints_m`.
    Waypoints,
    /// A circle about `center_m` through the start.
    Circle,
    /// A 1:2 Lissajous curve of `half_size_m` about the start.
    FigureEight,
    /// The start to `end_m`, bent by a sine series (the least-energy path's form).
    SineSeries,
}

impl Default for PathSpec {
    fn default() -> Self {
        Self {
            start: [0.125, -0.36],
            step: [0.0; 2],
            step_at_s: 0.0,
            velocity: [0.0; 2],
            move_start_s: 0.0,
            move_duration_s: 0.0,
            below_surface_m: None,
            path: None,
            plane: None,
        }
    }
}

/// Initial state, at rest: either absolute joint angles `q_rad` (θ2, θ3), or the tip at
/// X0(0) + `tip_offset_m` with the elbow branch chosen by the sign of θ3 − θ2.
#[derive(Clone, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InitialSpec {
    /// Absolute joint angles (θ2, θ3), rad; with axis 1 active (`arm.kind = "dd3"`), (q1, θ2,
    /// θ3).
    pub q_rad: Option<Vec<f64>>,
    /// The tip's offset from X0(0), m (used when `q_rad` is absent).
    #[serde(default, deserialize_with = "pair_opt")]
    pub tip_offset_m: Option<[f64; 2]>,
    /// The elbow branch of the inverse kinematics.
    pub elbow: Elbow,
    /// `arm.kind = "dd3"`: the tip's offset from X0(0) along the path plane's normal u × v, m
    /// (with `tip_offset_m` in the plane).
    pub tip_offset_normal_m: f64,
}

/// `initial.elbow`: the sign of θ3 − θ2.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Elbow {
    /// θ3 − θ2 ≥ 0.
    #[default]
    Positive,
    /// θ3 − θ2 < 0.
    Negative,
}

/// A known force applied to a body point: ramps up over `ramp_s` from `start_s`, is held for
/// `hold_s`, then released at once.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalForceSpec {
    /// `link2` or `link3`; the point is on the link's axis, `at_m` from its joint (default: its end).
    pub body: String,
    /// The point's distance from the link's joint along its axis, m (default: its end).
    pub at_m: Option<f64>,
    /// When the ramp starts, s.
    pub start_s: f64,
    /// The ramp's length, s.
    #[serde(default)]
    pub ramp_s: f64,
    /// How long the full force is held, s.
    pub hold_s: f64,
    /// (Fy, Fz) in world axes.
    #[serde(deserialize_with = "pair")]
    pub force_n: [f64; 2],
}

/// A `[a, b]` key: exactly two numbers (toml alone would say only "expected fewer elements").
fn pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    two(&v).map_err(serde::de::Error::custom)
}

/// An optional `[a, b]` key.
fn pair_opt<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    let v = Option::<Vec<f64>>::deserialize(d)?;
    v.map(|v| two(&v))
        .transpose()
        .map_err(serde::de::Error::custom)
}

/// A list of `[a, b]` pairs.
fn pairs<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    let v = Vec::<Vec<f64>>::deserialize(d)?;
    v.iter()
        .enumerate()
        .map(|(i, p)| two(p).map_err(|e| format!("entry {i}: {e}")))
        .collect::<Result<_, _>>()
        .map_err(serde::de::Error::custom)
}

fn two(v: &[f64]) -> Result<[f64; 2], String> {
    <[f64; 2]>::try_from(v).map_err(|_| {
        format!(
            "needs exactly 2 values, as [y, z] or one per joint (got {}: {v:?})",
            v.len()
        )
    })
}
