//! The checked parameters of one run ([`RunConfig`]): what `input` builds from a world file and
//! what the simulation, the outputs and the analysis read. Every time is integer nanoseconds,
//! every number has passed its range check, and the controller's model ([`ControllerSettings`])
//! is kept apart from the true plant ([`PlantParams`], [`Environment`]).
//!
//! The environment's sections ([`Contact`], [`Surface`], [`Obstacle`], [`Pendulum`]) are read
//! from the world file as they are (serde), then checked; the plant builds its colliders from
//! them. The controller never sees them.

use controllers::chain::SerialChain;
use controllers::task_law::TaskTarget;
use controllers::{ControllerSettings, EncoderSpec, LinkParams};
use serde::Deserialize;

/// The most joints a simulated arm has: the arrays the simulation keeps per joint are this
/// long, the arm's own joints first (the controller side's bound, `controllers::fallback`).
pub const MAX_JOINTS: usize = controllers::fallback::MAX_JOINTS;

/// The paper's reference mass for the Cartesian inertia ratios ξy, ξz: the "total weight" of
/// its section 4.2 (docs/paper.md §3). A target given as `mode = "ratio"` is ξ times this,
/// unless it names its own `reference_mass_kg`.
pub const PAPER_REFERENCE_MASS_KG: f64 = 4.727;

/// Where the controller's state comes from.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Sensing {
    /// Encoder counts and pulse times only: what a real controller has, and what the paper's
    /// chain and the improved chain both use. `paper`, its former name, is still read.
    #[serde(alias = "paper")]
    #[value(alias = "paper")]
    Encoders,
    /// The plant's true angle and velocity and the last physics step's acceleration: a labelled
    /// reference for checking the law, never the default.
    Reference,
    /// Encoder counts and pulse times for the state, and the true contact force at the tip as a
    /// force sensor would read it, fed to the force law as F̂: a labelled bound on what a
    /// sensorless F̂ could reach, not the sensorless result.
    ForceSensor,
}

impl std::fmt::Display for Sensing {
    /// The name a world file and `--sensing` take.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Sensing::Encoders => "encoders",
            Sensing::Reference => "reference",
            Sensing::ForceSensor => "force-sensor",
        })
    }
}

/// Knobs the command line may turn, validated like the file.
#[derive(Clone, Debug, Default)]
pub struct Knobs {
    /// `--duration`: the run's length over the world's, s.
    pub duration_s: Option<f64>,
    /// `--sensing`: where the controller's state comes from.
    pub sensing: Option<Sensing>,
    /// `--period`: the control period over the world's, s.
    pub control_period_s: Option<f64>,
    /// `--no-coulomb`: Coulomb friction off, in the plant and the model alike.
    pub no_coulomb: bool,
    /// The controller's model is the plant's own numbers, whatever the world's `[model]` says:
    /// a perfect-model run, labelled as such in the recording and the summary.
    pub perfect_model: bool,
    /// Run even if the planned X0 path needs more torque than an actuator has.
    pub allow_saturation: bool,
}

/// The true plant, as Rapier will build it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParams {
    /// Link 1's true values when axis 1 is active (`[arm] kind = "dd3"`), else None: the
    /// paper's 2-DOF arm with axis 1 fixed.
    pub link1: Option<LinkParams>,
    /// With link 1: the radius of links 2 and 3 taken as solid rods about their own axes (the
    /// inertia axis 1 sees of them, docs/paper.md §11), m.
    pub rod_radius_m: f64,
    /// |axis 1's angle| allowed, with link 1.
    pub joint1_range_rad: f64,
    /// Link 2's true values.
    pub link2: LinkParams,
    /// Link 3's true values (None: link 2 alone).
    pub link3: Option<LinkParams>,
    /// Gravity's magnitude, m/s².
    pub gravity_m_s2: f64,
    /// |joint coordinate| allowed, per joint, as the encoders read them (θ2, θ3 − θ2).
    pub joint_range_rad: [f64; 2],
    /// Stiction, per joint: the torque at which a joint at rest breaks away, above its sliding
    /// Coulomb friction (None: it breaks away at the sliding value). The controller's model
    /// knows only the sliding value.
    pub breakaway_nm: [Option<f64>; 2],
    /// An arm read from a URDF (`[arm] kind = "urdf"`), else None: the paper's arm above. With
    /// one, the link fields above are not used.
    pub urdf: Option<std::sync::Arc<UrdfArm>>,
}

/// An arm read from a URDF (`[arm] kind = "urdf"`, `input::urdf`): the plant's chain, with the
/// values the file lacks (friction) as the world gives them, and each joint's range.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfArm {
    /// The file, as the world names it.
    pub file: String,
    /// The plant's chain from `arm.base_link` to `arm.tip_link`: the file's numbers under
    /// `[plant.joints]` and `[plant.deviation]` (the robot as it is).
    pub chain: SerialChain,
    /// The same chain as described: the file's numbers under `[plant.joints]`, no deviation
    /// (the data sheet; the controller's prior).
    pub nominal: SerialChain,
    /// Each joint's range, (lower, upper) rad: the URDF's `<limit>` (±∞ for a continuous joint,
    /// or a revolute one whose limit gives no interval).
    pub range_rad: Vec<[f64; 2]>,
}

impl PlantParams {
    /// The plant's own numbers as a model of the arm (no Coulomb ramp): what the theory and the
    /// checks evaluate the true dynamics with.
    pub fn arm_model(&self) -> controllers::ArmModel {
        controllers::ArmModel {
            link2: self.link2,
            link3: self.link3,
            gravity_m_s2: self.gravity_m_s2,
            coulomb_band_rad_s: 0.0,
        }
    }

    /// Motors 2 and 3's peak torque (0 for a joint the arm does not have): the planar arm's
    /// actuator ratings, as Appendix 5's Ω takes them.
    pub fn torque_limits_nm(&self) -> [f64; 2] {
        [
            self.link2.torque_limit_nm,
            self.link3.map_or(0.0, |l| l.torque_limit_nm),
        ]
    }

    /// The arm's links in chain order (link 1 first when axis 1 is active).
    pub fn links(&self) -> impl Iterator<Item = LinkParams> {
        self.link1
            .into_iter()
            .chain(std::iter::once(self.link2))
            .chain(self.link3)
    }

    /// Each actuator's peak torque in chain order (0 past the arm's joints).
    pub fn chain_torque_limits_nm(&self) -> [f64; MAX_JOINTS] {
        let mut out = [0.0; MAX_JOINTS];
        if let Some(u) = &self.urdf {
            for (o, j) in out.iter_mut().zip(&u.chain.joints) {
                *o = j.torque_limit_nm;
            }
            return out;
        }
        for (o, l) in out.iter_mut().zip(self.links()) {
            *o = l.torque_limit_nm;
        }
        out
    }

    /// Each joint's range (lower, upper) in chain order, as the encoders read the joints
    /// (relative coordinates; 0 past the arm's joints): ± the world's range on the paper's arm.
    pub fn chain_ranges_rad(&self) -> [[f64; 2]; MAX_JOINTS] {
        let mut out = [[0.0; 2]; MAX_JOINTS];
        if let Some(u) = &self.urdf {
            out[..u.range_rad.len()].copy_from_slice(&u.range_rad);
            return out;
        }
        let planar = 2 - self.first_joint();
        if planar == 1 {
            out[0] = [-self.joint1_range_rad, self.joint1_range_rad];
        }
        for (o, r) in out[planar..planar + 2].iter_mut().zip(self.joint_range_rad) {
            *o = [-r, r];
        }
        out
    }

    /// Stiction per joint in chain order (axis 1 and a URDF arm have none).
    pub fn chain_breakaway_nm(&self) -> [Option<f64>; MAX_JOINTS] {
        let mut out = [None; MAX_JOINTS];
        if self.urdf.is_some() {
            return out;
        }
        let planar = 2 - self.first_joint();
        out[planar] = self.breakaway_nm[0];
        out[planar + 1] = self.breakaway_nm[1];
        out
    }

    /// Joints of the arm: 2 with link 3, 1 for link 2 alone, one more with link 1; a URDF
    /// arm's chain's.
    pub fn joints(&self) -> usize {
        match &self.urdf {
            Some(u) => u.chain.dof(),
            None => self.links().count(),
        }
    }

    /// The number of the arm's first joint: 1 when axis 1 is active (and on a URDF arm, whose
    /// joints are numbered 1…N from the base), else 2.
    pub fn first_joint(&self) -> usize {
        if self.link1.is_some() || self.urdf.is_some() {
            1
        } else {
            2
        }
    }

    /// True for the paper's arms (2-DOF or 3-DOF), whose recorded angles are the paper's
    /// absolute θ2, θ3; false for a URDF arm (the URDF's joint coordinates).
    pub fn paper_arm(&self) -> bool {
        self.urdf.is_none()
    }

    /// The arm as a serial chain, relative joint coordinates: the paper's 2-DOF arm
    /// ([`SerialChain::dd2`]), with link 1 the 3-DOF arm ([`SerialChain::dd3`]), or the
    /// URDF's.
    pub fn chain(&self) -> SerialChain {
        match (&self.urdf, &self.link1) {
            (Some(u), _) => u.chain.clone(),
            (None, Some(l1)) => SerialChain::dd3(&self.arm_model(), l1, self.rod_radius_m),
            (None, None) => SerialChain::dd2(&self.arm_model()),
        }
    }
}

/// A 2-D path's plane in the world: X0 = origin + u a + v b for the path's (a, b). The
/// planar arm's is the vertical plane x = 0, (a, b) = (y, z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPlane {
    /// The plane's origin, m (world x, y, z).
    pub origin_m: [f64; 3],
    /// The direction of the path's first coordinate (unit).
    pub u: [f64; 3],
    /// The direction of its second (unit, normal to `u`).
    pub v: [f64; 3],
}

impl PathPlane {
    /// The vertical plane of the 2-DOF arm: (a, b) = (y, z).
    pub const VERTICAL: Self = Self {
        origin_m: [0.0; 3],
        u: [0.0, 1.0, 0.0],
        v: [0.0, 0.0, 1.0],
    };

    /// The point (a, b) of the plane, in the world.
    pub fn point(&self, a: f64, b: f64) -> [f64; 3] {
        let o = self.origin_m;
        [0, 1, 2].map(|i| o[i] + self.u[i] * a + self.v[i] * b)
    }

    /// The vector (a, b) of the plane (a rate or an acceleration), in the world.
    pub fn vector(&self, a: f64, b: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| self.u[i] * a + self.v[i] * b)
    }

    /// The plane's normal u × v.
    pub fn normal(&self) -> [f64; 3] {
        let (u, v) = (self.u, self.v);
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    }
}

/// What the controller is told of the 3-DOF arm beyond the planar arm's settings (its own
/// config sections, `[model.link1]` and `[controller]`): its model of link 1, its law (the
/// target on the three world axes), and the plane X0's path is drawn in. On a URDF arm also its
/// whole model chain and the null space's posture.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialControl {
    /// A URDF arm: the controller's model (the file's chain under `[model]`), else None.
    pub model_chain: Option<std::sync::Arc<SerialChain>>,
    /// A redundant arm's posture impedance (`[controller.posture]`), else None.
    pub posture: Option<controllers::task_law::Posture>,
    /// The controller's model of link 1.
    pub model_link1: LinkParams,
    /// The radius of links 2 and 3 as the model takes them about their axes, m.
    pub rod_radius_m: f64,
    /// The law.
    pub law: SpatialLaw,
    /// The plane of X0's path.
    pub plane: PathPlane,
}

/// The 3-DOF arm's law. (A configuration, built once per run: the excitation's fixed-size
/// series make it large.)
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum SpatialLaw {
    /// No control: the motors command nothing.
    None,
    /// (12)/(A17) with the target impedance on x, y, z.
    Cartesian(TaskTarget<3>),
    /// The identification law (23) on one joint, the others held (`identify.swing` 1, 2 or 3).
    Release(controllers::controller::JointRelease),
    /// The chain identification's exciting motion (`law = "excite"`, `[identify.fourier]`),
    /// designed on the controller's model, and what the design scored.
    Excite(controllers::fourier::FourierExcitation, ExciteDesign),
    /// Seeded varied free motion (`law = "motion"`, `[motion]`), drawn on the controller's
    /// model.
    Motion(std::sync::Arc<controllers::motion::VariedMotion>),
}

/// What the exciting trajectory's design scored (controllers::fourier::Design).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExciteDesign {
    /// cond(W_b) over one period, unit-norm columns.
    pub condition: f64,
    /// The best random draw's, before the refinement.
    pub condition_first: f64,
    /// The largest share of a joint's range reached.
    pub range_share: f64,
    /// Of a top speed.
    pub speed_share: f64,
    /// Of a torque limit (the model's torque).
    pub torque_share: f64,
}

impl SpatialControl {
    /// The Cartesian law's target on x, y, z (None for another law).
    pub fn target(&self) -> Option<&TaskTarget<3>> {
        match &self.law {
            SpatialLaw::Cartesian(t) => Some(t),
            _ => None,
        }
    }

    /// The controller's model as a chain: its planar arm `model` with its link 1, or a URDF
    /// arm's model chain.
    pub fn chain(&self, model: &controllers::ArmModel) -> SerialChain {
        match &self.model_chain {
            Some(c) => (**c).clone(),
            None => SerialChain::dd3(model, &self.model_link1, self.rod_radius_m),
        }
    }
}

/// Which link a force acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// Link 2.
    Link2,
    /// Link 3.
    Link3,
}

impl Body {
    /// The link's index in the arm (0 = link 2).
    pub fn index(self) -> usize {
        match self {
            Body::Link2 => 0,
            Body::Link3 => 1,
        }
    }
}

/// A known external force (the world's, not a contact).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalForce {
    /// The link it acts on.
    pub body: Body,
    /// Distance along the link's axis from its joint.
    pub at_m: f64,
    /// When the ramp starts, s.
    pub start_s: f64,
    /// The ramp's length, s.
    pub ramp_s: f64,
    /// How long the full force is held, s.
    pub hold_s: f64,
    /// (Fy, Fz) in world axes, N.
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

/// Sum of the world's applied forces at `t_s`, (Fy, Fz).
pub fn total_external(loads: &[ExternalForce], t_s: f64) -> [f64; 2] {
    loads.iter().fold([0.0; 2], |acc, l| {
        let f = l.at(t_s);
        [acc[0] + f[0], acc[1] + f[1]]
    })
}

/// Colliders on the arm.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// The end effector: a sphere centred on the tip of the last link.
    pub tip_radius_m: f64,
    /// Every link is a capsule of this radius along its axis.
    pub link_radius_m: f64,
}

/// A flat surface: a fixed cuboid whose top face is at `height_m`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// z of the top face.
    pub height_m: f64,
    /// Coulomb friction coefficient between the arm and the surface (and the obstacle).
    pub friction: f64,
    /// y extent of the surface, centred on `y_m`.
    #[serde(default = "Surface::default_length_m")]
    pub length_m: f64,
    /// The surface's centre along y, m.
    #[serde(default)]
    pub y_m: f64,
    /// A compliant surface (and obstacle): a Kelvin–Voigt contact of this stiffness and damping
    /// instead of Rapier's rigid contact. Give both or neither.
    pub stiffness_n_m: Option<f64>,
    /// The compliant contact's damping, N·s/m.
    pub damping_n_s_m: Option<f64>,
    /// Compliant surface only: below this sliding speed the Coulomb friction force grows
    /// linearly with speed (regularised stick).
    #[serde(default = "Surface::default_slip_speed_m_s")]
    pub slip_speed_m_s: f64,
}

impl Surface {
    fn default_length_m() -> f64 {
        0.6
    }
    fn default_slip_speed_m_s() -> f64 {
        0.002
    }
}

/// A semicircular bump on the surface.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Radius of the half-cylinder (axis along x, normal to the arm's plane).
    pub radius_m: f64,
    /// y of its axis; the axis lies in the surface's top face.
    pub y_m: f64,
}

/// A free pendulum with a padded bob.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Pendulum {
    /// (y, z) of the pivot.
    pub pivot_m: [f64; 2],
    /// Pivot to bob centre (massless rod).
    pub rod_length_m: f64,
    /// The bob's mass, kg.
    pub bob_mass_kg: f64,
    /// The bob's radius, its padding's outer surface, m.
    pub bob_radius_m: f64,
    /// The padding (tennis balls): a Kelvin–Voigt shell, F = k δ + c δ̇ while compressed.
    pub pad_stiffness_n_m: f64,
    /// The padding's damping c, N·s/m.
    pub pad_damping_n_s_m: f64,
    /// Initial angle from the hanging position.
    #[serde(default)]
    pub angle_rad: f64,
    /// The pivot's x, m (0: in the planar arm's plane).
    #[serde(default)]
    pub pivot_x_m: f64,
    /// The axis it swings about: `x` (in the planar arm's y–z plane) or `y` (along x, across
    /// that plane, so that axis 1 carries the impact).
    #[serde(default)]
    pub axis: PendulumAxis,
}

/// `pendulum.axis`: what the pendulum swings about.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PendulumAxis {
    /// World x: the bob moves in the y–z plane.
    #[default]
    X,
    /// World y: the bob moves along x.
    Y,
}

impl Pendulum {
    /// The bob's inertia about the pivot: a solid sphere of its mass and radius on a massless
    /// rod, I = m L² + (2/5) m r².
    pub fn pivot_inertia_kgm2(&self) -> f64 {
        let (m, r, l) = (self.bob_mass_kg, self.bob_radius_m, self.rod_length_m);
        m * l * l + 0.4 * m * r * r
    }
}

/// What the arm can touch: the plant side only (the controller knows none of it).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Environment {
    /// The tip's and the links' colliders.
    pub contact: Option<Contact>,
    /// The surface.
    pub surface: Option<Surface>,
    /// The bump on it.
    pub obstacle: Option<Obstacle>,
    /// The pendulum.
    pub pendulum: Option<Pendulum>,
}

/// The output chain from the controller's command to the torque a joint gets (plant side;
/// see `sim::actuation`). Each stage is off at 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Actuation {
    /// From sampling to the torque's output.
    pub compute_delay_ns: u64,
    /// D/A resolution over each joint's torque range (0 = ideal).
    pub dac_bits: u32,
    /// The current amplifier's first-order bandwidth (0 = ideal).
    pub amplifier_bandwidth_hz: f64,
}

impl Actuation {
    /// True when any stage is on.
    pub fn active(&self) -> bool {
        self.compute_delay_ns > 0 || self.dac_bits > 0 || self.amplifier_bandwidth_hz > 0.0
    }
}

/// Where a run's parameters came from, for the recording's properties and the summary.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Provenance {
    /// The world file, as given.
    pub world_file: String,
    /// The case, for a world with cases.
    pub case: Option<String>,
    /// The `KEY=VALUE` overrides applied to the file (the case's, then the user's).
    pub overrides: Vec<String>,
    /// The controller's model file (`model.file`), if it names one.
    pub model_file: Option<String>,
    /// True when the controller's model is the plant's own numbers, unchanged: no `[model]`
    /// section (a perfect-model run).
    pub perfect_model: bool,
    /// How a URDF arm's plant differs from its description (`[plant.deviation]`), if it does.
    pub plant_deviation: Option<String>,
}

/// One run, checked.
#[derive(Clone, Debug)]
pub struct RunConfig {
    /// The world's name.
    pub name: String,
    /// What the run shows, one line.
    pub description: String,
    /// The true arm.
    pub plant: PlantParams,
    /// What the controller is told (its model, law and estimators).
    pub controller: ControllerSettings,
    /// Where the controller's state comes from.
    pub sensing: Sensing,
    /// The plant's encoders.
    pub encoder: EncoderSpec,
    /// The control period, ns.
    pub control_ns: u64,
    /// One physics step (one Rapier `step`).
    pub physics_step_ns: u64,
    /// The scalar channels' record period, ns.
    pub record_ns: u64,
    /// The scene's record period, ns.
    pub scene_ns: u64,
    /// The run's length, ns.
    pub duration_ns: u64,
    /// Rapier's internal solver substeps per physics step.
    pub solver_substeps: usize,
    /// The most pieces a physics step near soft contact is split into (1 = never split).
    pub contact_pieces: usize,
    /// Initial absolute angles (θ2, θ3), at rest.
    pub q0_abs_rad: [f64; 2],
    /// Known external forces.
    pub external: Vec<ExternalForce>,
    /// What the arm can touch.
    pub env: Environment,
    /// The output chain, command to applied torque.
    pub actuation: Actuation,
    /// Where the parameters came from.
    pub provenance: Provenance,
    /// Axis 1's initial angle (with link 1), rad.
    pub q0_axis1_rad: f64,
    /// The 3-DOF arm's controller settings (with link 1; the chain controller runs it), and a
    /// URDF arm's.
    pub spatial: Option<SpatialControl>,
    /// Collision detection and its reaction (`[controller.collision]`), on any arm; else None.
    pub collision: Option<controllers::collision::CollisionConfig>,
    /// A URDF arm's initial joint coordinates (the URDF's), at rest; empty on the paper's arms.
    pub q0_urdf_rad: Vec<f64>,
}

/// The commit this binary was built from (`build.rs`; "unknown" outside a git checkout).
pub const BUILD_COMMIT: &str = env!("DDARM_BUILD_COMMIT");

impl RunConfig {
    /// The initial joint coordinates in chain order, as the encoders read them (relative):
    /// (θ2, θ3 − θ2), with axis 1's angle first when it is active.
    pub fn q0_joint_rad(&self) -> Vec<f64> {
        if self.plant.urdf.is_some() {
            return self.q0_urdf_rad.clone();
        }
        let [t2, t3] = self.q0_abs_rad;
        let planar = [t2, t3 - t2];
        let n = self.plant.joints();
        self.plant
            .link1
            .map(|_| self.q0_axis1_rad)
            .into_iter()
            .chain(planar)
            .take(n)
            .collect()
    }

    /// The plane X0's path is drawn in (the vertical plane for the planar arm).
    pub fn path_plane(&self) -> PathPlane {
        self.spatial
            .as_ref()
            .map_or(PathPlane::VERTICAL, |s| s.plane)
    }

    /// The elbow branch the run starts on, as `ArmModel::inverse_kinematics` takes it: the sign
    /// of θ3 − θ2 (+1 at 0).
    pub fn elbow_sign(&self) -> f64 {
        if self.q0_abs_rad[1] - self.q0_abs_rad[0] >= 0.0 {
            1.0
        } else {
            -1.0
        }
    }

    /// A URDF arm's model as the provenance gives it: the file, its joints and mass, the
    /// model's mass and friction beside the plant's (None on the paper's arms).
    pub fn urdf_numbers(&self) -> Option<String> {
        let u = self.plant.urdf.as_ref()?;
        let model = self.spatial.as_ref()?.chain(&self.controller.model);
        let list = |c: &SerialChain, f: fn(&controllers::chain::ChainJoint) -> f64| {
            c.joints
                .iter()
                .map(|j| format!("{:.4}", f(j)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        Some(format!(
            "URDF {}: {} joints; model mass {:.4} kg (plant {:.4} kg), viscous [{}] N·m·s/rad (plant [{}]), Coulomb [{}] N·m (plant [{}])",
            u.file,
            model.dof(),
            model.mass_kg(),
            u.chain.mass_kg(),
            list(&model, |j| j.viscous_nms_rad),
            list(&u.chain, |j| j.viscous_nms_rad),
            list(&model, |j| j.coulomb_nm),
            list(&u.chain, |j| j.coulomb_nm),
        ))
    }

    /// Where this run came from, as (field, value) pairs: the recording's properties and the
    /// summary's first lines.
    pub fn provenance_fields(&self) -> Vec<(&'static str, String)> {
        let p = &self.provenance;
        let sensing = match self.sensing {
            Sensing::Encoders => "encoders: encoder counts and pulse times only".to_string(),
            Sensing::Reference => {
                "REFERENCE: the plant's true state, a check of the law, not the sensorless result"
                    .to_string()
            }
            Sensing::ForceSensor => "FORCE SENSOR: encoders for the state plus the true tip force as F̂, a bound, not the sensorless result".to_string(),
        };
        let model = match (&p.model_file, p.perfect_model) {
            (Some(f), true) => format!(
                "the plant's own numbers (a perfect model: --perfect-model, instead of {f})"
            ),
            (_, true) => "the plant's own numbers (a perfect model)".to_string(),
            (Some(f), false) if self.plant.urdf.is_some() => {
                format!("model file {f}, over the URDF's description")
            }
            (Some(f), false) => format!("model file {f}, over the plant's numbers"),
            (None, false) if self.plant.urdf.is_some() => {
                "the URDF's description (no deviation) under the world's [model] values".to_string()
            }
            (None, false) => "the plant's numbers under the world's [model] values".to_string(),
        };
        let m = &self.controller.model;
        let link = |l: &LinkParams| {
            format!(
                "I {} kg·m², D {} N·m·s/rad, Cf {} N·m",
                l.inertia_kgm2, l.viscous_nms_rad, l.coulomb_nm
            )
        };
        let mut numbers = match &self.spatial {
            Some(sp) => format!("link1: {}; ", link(&sp.model_link1)),
            None => String::new(),
        };
        numbers.push_str(&format!("link2: {}", link(&m.link2)));
        if let Some(l3) = &m.link3 {
            numbers.push_str(&format!("; link3: {}", link(l3)));
        }
        if let Some(u) = self.urdf_numbers() {
            numbers = u;
        }
        let a = &self.actuation;
        let actuation = if a.active() {
            format!(
                "computation delay {} ms, D/A {} bits, amplifier {} Hz (0 = ideal)",
                a.compute_delay_ns as f64 * 1e-6,
                a.dac_bits,
                a.amplifier_bandwidth_hz
            )
        } else {
            "ideal: no computation delay, D/A or amplifier lag".to_string()
        };
        vec![
            ("world", self.name.clone()),
            ("world_file", p.world_file.clone()),
            ("case", p.case.clone().unwrap_or_else(|| "(none)".into())),
            ("sensing", sensing),
            ("model", model),
            ("model_numbers", numbers),
            ("actuation", actuation),
            (
                "plant",
                p.plant_deviation
                    .clone()
                    .unwrap_or_else(|| "as described (no [plant.deviation])".to_string()),
            ),
            ("overrides", p.overrides.join(" ")),
            ("build_commit", BUILD_COMMIT.to_string()),
        ]
    }
}
