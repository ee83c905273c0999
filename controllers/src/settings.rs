//! The world file's controller sections as read (`[controller]`, `[model]`, `[encoder]`,
//! `[estimator]`): [`ControlSettings`], the estimator, filter and drive settings every arm shares,
//! and for the paper's arm [`ControllerSettings`], its model, law and plan beside them.
//! [`crate::controller::ControllerConfig::planar`] and
//! [`crate::controller::ControllerConfig::with_settings`] turn them into the one controller's
//! configuration.

use crate::edge_rate::EdgeRateBandwidth;
use crate::estimator::EstimatorConfig;
use crate::excite::Excitation;
use crate::fallback::ContactFallback;
use crate::identify::IdentifyTarget;
use crate::impedance::{CartesianTarget, JointTarget};
use crate::kalman::KalmanConfig;
use crate::model::ArmModel;
use crate::path::Path;
use crate::sensor::EncoderSpec;

/// Which velocity's sign the Coulomb compensation follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoulombSign {
    /// The estimated joint velocity (the paper's C(θ, θ̇)).
    #[default]
    Estimate,
    /// The estimate, or inside the Coulomb band the planned motion's direction.
    Planned,
}

/// Which law runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// No torque at all (free swing).
    None,
    /// (28) on link 2 alone; the path's first component is θ0.
    Joint(JointTarget),
    /// (12)/(A17); the path is X0.
    Cartesian(CartesianTarget),
    /// (23), the virtual-spring pendulum of the identification; the path's first component is
    /// the spring's equilibrium (θ2, or φ = θ3 − θ2 for joint 3), its second joint 2's hold angle.
    Identify(IdentifyTarget),
    /// The exciting motion of the least-squares identification ([`crate::excite`]), both joints
    /// at once; it reads no path.
    Excite(Excitation),
}

/// The paper's 2-DOF arm's controller as the world file gives it (`[controller]`, `[model]`,
/// `[encoder]`, `[estimator]`): its model, law and plan, and the settings every arm shares.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSettings {
    /// The model of the arm the law and the estimators compute with (the model file, never the plant's numbers).
    pub model: ArmModel,
    /// The control law: the Cartesian or joint impedance, identification or excitation.
    pub law: Law,
    /// Feed the planned Ẍ0 forward (JᵀMẌ0 of (12)); off, the law is given Ẍ0 = 0.
    pub feed_forward: bool,
    /// The reference X0(t) (or θ0(t)) the law follows.
    pub path: Path,
    /// How the surface path is recovered from the force estimate.
    pub shape: crate::shape::ShapeMethod,
    /// How the tick estimates, computes and holds: the same settings on every arm.
    pub control: ControlSettings,
}

/// How the one controller's tick estimates, computes and holds (world file `[controller]`,
/// `[encoder]`, `[estimator]`, `[controller.drive]`, `[controller.fallback]`): each setting means
/// the same on every arm ([`crate::controller::ControllerConfig`] carries it beside the arm's
/// chain, task and law).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlSettings {
    /// Use the (I − JᵀMJ) θ̈ term (and every other M term); off = the arm keeps its own inertia.
    pub acceleration_term: bool,
    /// The encoders' resolution and the counter's clock, as the controller's data sheet gives them.
    pub encoder: EncoderSpec,
    /// How θ, θ̇ and θ̈ are estimated from the encoder samples.
    pub estimator: EstimatorConfig,
    /// The control period T (the zero-order hold's interval), s.
    pub period_s: f64,
    /// Cut-off of the first-order low-pass on the recorded force estimate, Hz (0 = unfiltered).
    pub force_cutoff_hz: f64,
    /// Which velocity gives the sign of the Coulomb term in the law.
    pub coulomb_sign: CoulombSign,
    /// `Some(f_o)`: θ̈ from the model-based observer of [`crate::observer`] with bandwidth f_o
    /// instead of the four-point stencil and low-pass.
    pub observer_hz: Option<f64>,
    /// Delay compensation: the law is evaluated on the state predicted this far ahead,
    /// θ + θ̇ τ + ½ θ̈ τ², θ̇ + θ̈ τ (0 = off). Half the control period offsets the zero-order
    /// hold's mean delay.
    pub lead_s: f64,
    /// `Some`: θ, θ̇ from the Kalman filter on the edges of [`crate::kalman`], θ̈ = a_m + d̂
    /// (replaces the stencil and the observer).
    pub kalman: Option<KalmanConfig>,
    /// The time from a tick to the moment its torque starts to act (computation, D/A, the
    /// amplifier's lag), as the controller knows it. The Kalman filter's and the momentum
    /// observer's torque input and the mid-hold prediction use it.
    pub output_delay_s: f64,
    /// Its D/A's resolution over each motor's ±τ_max (0 = none): each command is the code the
    /// D/A is written ([`crate::command_log::dac_output_nm`]).
    pub dac_bits: u32,
    /// Evaluate the law on the state predicted to the middle of the coming hold interval,
    /// t + delay + T/2, under the model — with the torque being computed solved for, since it
    /// drives the last T/2 of the prediction (and θ̈ there). Replaces `lead_s`.
    pub mid_hold: bool,
    /// Which force the law feeds back: the paper's model residual or a force sensor's reading.
    pub feedback: Feedback,
    /// `Some(f_O)`: the external force from the momentum observer of [`crate::momentum`] of
    /// bandwidth f_O instead of the model residual.
    pub momentum_hz: Option<f64>,
    /// `Some`: the force estimate low-passed per joint at a share of its edge rate
    /// ([`crate::edge_rate`]).
    pub force_bandwidth: Option<EdgeRateBandwidth>,
    /// `Some` (with [`Feedback::Force`] and the Kalman filter): fall back to the paper's law
    /// while a contact holds the arm ([`crate::fallback`]).
    pub fallback: Option<ContactFallback>,
    /// `Some(W)` (acts with the fallback only): while its detector holds the arm in contact, the recorded
    /// force estimate is the mean over the last W of the quasi-static residual — the model's
    /// g + Dv θ̇ + C + Coulomb less the torque that acted, without the inertia term, which a
    /// held contact keeps at zero (the same assumption as the fallback's law) and which
    /// otherwise only adds the θ̈ estimate's noise. Blended by the fallback's weight; the law's
    /// own force estimate is not changed.
    pub force_window_s: Option<f64>,
    /// `Some` (acts with the fallback only): learn each joint's Coulomb friction online while
    /// the arm moves free ([`CoulombAdaptation`]).
    pub adapt_coulomb: Option<CoulombAdaptation>,
}

/// Online Coulomb friction (beyond the paper; issue 25): while no contact is held (the
/// fallback's detector) and a joint moves faster than `min_speed_rad_s`, the model residual in
/// that motor's coordinate is, in free space, (Cf_model − Cf_true) sgn θ̇ plus noise — a
/// friction error is the one model error that flips with the motion — so
///
///   Cf_i ← max(0, Cf_i − (T/τ) ρ_i sgn θ̇_i),   ρ = motor_torques(residual),
///
/// a first-order estimate of time constant τ = `time_constant_s`. Frozen in a held contact,
/// where the residual is the contact force; the model's other numbers are not touched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoulombAdaptation {
    /// τ, the estimate's time constant, s.
    pub time_constant_s: f64,
    /// Below this joint speed (rad/s) the friction's sign is unsure and the joint is not adapted.
    pub min_speed_rad_s: f64,
}

/// How the law realises the target inertia.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Feedback {
    /// The paper's: the estimated acceleration fed back through (I − JᵀMJ), (12)/(28).
    #[default]
    Acceleration,
    /// Inertia shaping by the estimated external force F̂: the tip is commanded
    /// Ẍ = M⁻¹(F̂ − B(Ẋ − Ẋ0) − K(X − X0)) + Ẍ0 and the model turns that into torques,
    /// Q = I θ̈_cmd + Dv θ̇ + C(θ, θ̇) − JᵀF̂ with θ̈_cmd = J⁻¹(Ẍ − J̇θ̇).
    Force,
}
