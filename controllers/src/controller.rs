//! The control tick (sample, estimate, compute, hold) and the sensorless force estimate.
//!
//! At each tick t_k the controller reads the encoder registers, updates its state estimates
//! ([`crate::estimator`]), evaluates the impedance law ([`crate::impedance`]) on them, clamps
//! each motor torque to its model's limit, and returns the torque to hold until t_{k+1}.
//!
//! **Sensorless external force** — the residual of the model (1) on the estimated states:
//!
//!   Jᵀ F̂e = I(θ̂) θ̂̈ + Dv θ̂̇ + C(θ̂, θ̂̇) − Q_held,
//!
//! where Q_held is the generalized force of the torque held over the period that just ended.
//! F̂e = J⁻ᵀ(…) for the 2-DOF arm; for link 2 alone, the force at link 2's end normal to it.
//! Filtering: θ̂̈ is already low-passed by the acceleration filter; the residual force is passed
//! through one more first-order low-pass at `force_cutoff_hz` (0 = none).

use crate::command_log::CommandLog;
use crate::edge_rate::{EdgeRateBandwidth, EdgeRateFilter};
use crate::estimator::{EstimatorConfig, JointEstimate, JointEstimator, LowPass};
use crate::excite::{excite_law, Excitation};
use crate::fallback::{ContactDetector, ContactFallback, ContactInputs};
use crate::identify::{identify_law, IdentifyTarget};
use crate::impedance::{
    cartesian_force_law, cartesian_law, joint_force_law, joint_law, CartesianTarget, JointTarget,
    Reference,
};
use crate::kalman::{AccelSegment, EdgeKalman, KalmanConfig};
use crate::model::ArmModel;
use crate::momentum::MomentumObserver;
use crate::observer::AccelObserver;
use crate::path::Path;
use crate::sensor::{EncoderSample, EncoderSpec};
use crate::error::ControllerError;
use nalgebra::{Matrix2, Vector2};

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

/// What the controller is told: its model, its law, its sensors and estimators (world file `[controller]`, `[model]`, `[encoder]`, `[estimator]`).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The model of the arm the law and the estimators compute with (the model file, never the plant's numbers).
    pub model: ArmModel,
    /// The control law: the Cartesian or joint impedance, identification or excitation.
    pub law: Law,
    /// Use the (I − JᵀMJ) θ̈ term (and every other M term); off = the arm keeps its own inertia.
    pub acceleration_term: bool,
    /// Feed the planned Ẍ0 forward (JᵀMẌ0 of (12)); off, the law is given Ẍ0 = 0.
    pub feed_forward: bool,
    /// The encoders' resolution and the counter's clock, as the controller's data sheet gives them.
    pub encoder: EncoderSpec,
    /// How θ, θ̇ and θ̈ are estimated from the encoder samples.
    pub estimator: EstimatorConfig,
    /// The control period T (the zero-order hold's interval), s.
    pub period_s: f64,
    /// Cut-off of the first-order low-pass on the recorded force estimate, Hz (0 = unfiltered).
    pub force_cutoff_hz: f64,
    /// The reference X0(t) (or θ0(t)) the law follows.
    pub path: Path,
    /// How the surface path is recovered from the force estimate.
    pub shape: crate::shape::ShapeMethod,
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

/// What the controller is fed at a tick.
#[derive(Clone, Copy, Debug)]
pub enum Measurements<'a> {
    /// Encoder registers, one per joint (joint 3's reads θ3 − θ2).
    Encoders(&'a [EncoderSample]),
    /// A labelled reference for checking the law: absolute angles, velocities and
    /// accelerations supplied from outside (in the testbed, the plant's true state).
    TrueState(&'a [JointEstimate]),
}

/// Everything the tick computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TickOutput {
    /// Motor torques to hold until the next tick (τa2, τa3), after the controller's clamp.
    pub tau_cmd_nm: [f64; 2],
    /// Whether the law asked for more than the model's torque limit on each motor, so that the
    /// command is the clamp's, not the law's.
    pub clamped: [bool; 2],
    /// Absolute-angle estimates (θ2, θ3), their rates and accelerations.
    pub estimate: [JointEstimate; 2],
    /// Sensorless external force on the arm at the tip, (Fy, Fz).
    pub force_est_n: [f64; 2],
    /// The reference at this tick.
    pub reference: Reference,
    /// The tip path recovered from the force estimate and the target impedance, (29)–(31)
    /// (Cartesian law only; NaN otherwise).
    pub surface_point_m: [f64; 2],
}

/// The controller's state between ticks: estimators, filters, observers and its command history.
pub struct Controller {
    cfg: ControllerConfig,
    estimators: Vec<JointEstimator>,
    /// The commands still acting or about to act ([`CommandLog`]).
    commands: CommandLog<2>,
    /// The clock value of the tick being computed.
    now_clock: u64,
    force_lp: [LowPass; 2],
    last_force: [f64; 2],
    observers: Option<[AccelObserver; 2]>,
    kalmans: Option<Vec<EdgeKalman>>,
    momentum: Option<MomentumObserver>,
    edge_filter: Option<EdgeRateFilter>,
    detector: Option<ContactDetector>,
    /// The stencil's θ̈ (absolute) beside the Kalman filter, for the fallback's paper law.
    stencil_qdd: [f64; 2],
    /// The force law's weight in the blend with the paper's law (1 without the fallback).
    weight: f64,
    /// The quasi-static residual of each of the last ticks in `force_window_s`, oldest first.
    qs_window: std::collections::VecDeque<Vector2<f64>>,
    /// The previous tick's clock value and state estimate (before any prediction).
    last: Option<(u64, [JointEstimate; 2])>,
}

impl Controller {
    /// Builds the controller, refusing impossible settings with the key that holds them.
    pub fn new(cfg: ControllerConfig) -> Result<Self, ControllerError> {
        let n = if cfg.model.link3.is_some() { 2 } else { 1 };
        if matches!(cfg.law, Law::Cartesian(_)) && n == 1 {
            return Err(ControllerError::Invalid {
                field: "controller.law",
                requirement: "`joint` or `none` for link 2 alone (the Cartesian law needs link 3)",
                value: 1.0,
            });
        }
        if !(cfg.lead_s.is_finite() && cfg.lead_s >= 0.0) {
            return Err(ControllerError::Invalid {
                field: "estimator.lead_s",
                requirement: "a finite number ≥ 0",
                value: cfg.lead_s,
            });
        }
        if !(cfg.force_cutoff_hz.is_finite() && cfg.force_cutoff_hz >= 0.0) {
            return Err(ControllerError::Invalid {
                field: "force_cutoff_hz",
                requirement: "a finite number ≥ 0",
                value: cfg.force_cutoff_hz,
            });
        }
        let estimators = (0..n)
            .map(|_| JointEstimator::new(cfg.encoder, cfg.estimator, cfg.period_s))
            .collect::<Result<Vec<_>, _>>()?;
        let lp = LowPass::new(cfg.force_cutoff_hz, cfg.period_s);
        let observers = match cfg.observer_hz {
            Some(f) => {
                let o = AccelObserver::new(f, cfg.period_s)?;
                Some([o, o])
            }
            None => None,
        };
        if !(cfg.output_delay_s.is_finite() && (0.0..1.0).contains(&cfg.output_delay_s)) {
            return Err(ControllerError::Invalid {
                field: "estimator.output_delay_s",
                requirement: "≥ 0 and under 1 s",
                value: cfg.output_delay_s,
            });
        }
        let kalmans = match cfg.kalman {
            Some(k) => Some(
                (0..n)
                    .map(|_| EdgeKalman::new(cfg.encoder, k))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
            None => None,
        };
        let edge_filter = match cfg.force_bandwidth {
            Some(b) => Some(EdgeRateFilter::new(
                b,
                cfg.period_s,
                cfg.encoder.pulse_rad(),
            )?),
            None => None,
        };
        let detector = match cfg.fallback {
            Some(f) => {
                if cfg.kalman.is_none() || cfg.feedback != Feedback::Force {
                    return Err(ControllerError::Invalid {
                        field: "controller.fallback.enabled",
                        requirement: "used with controller.feedback = 'force' and estimator.acceleration = 'kalman' (it blends the force law with the paper's, on the filter's held joints)",
                        value: 1.0,
                    });
                }
                Some(ContactDetector::new(f, cfg.period_s, n)?)
            }
            None => None,
        };
        let clock_hz = cfg.encoder.clock_hz as f64;
        let delay_clock = (cfg.output_delay_s * clock_hz).round() as u64;
        let period_clock = (cfg.period_s * clock_hz) as u64;
        let momentum = match cfg.momentum_hz {
            Some(f) => Some(MomentumObserver::new(f, cfg.period_s)?),
            None => None,
        };
        Ok(Self {
            cfg,
            estimators,
            commands: CommandLog::new(delay_clock, period_clock),
            now_clock: 0,
            force_lp: [lp, lp],
            last_force: [0.0; 2],
            observers,
            kalmans,
            momentum,
            edge_filter,
            detector,
            stencil_qdd: [0.0; 2],
            weight: detector.map_or(1.0, |d| d.weight()),
            qs_window: std::collections::VecDeque::new(),
            last: None,
        })
    }

    /// The settings the controller was built from.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// Number of joints this controller drives.
    pub fn joints(&self) -> usize {
        self.estimators.len()
    }

    /// The velocity whose sign the Coulomb term compensates (absolute coordinates). With
    /// [`CoulombSign::Planned`], a joint whose estimated relative speed is inside the model's
    /// Coulomb band takes the direction of the planned motion, θ̇_plan = J⁻¹ Ẋ0, instead:
    /// friction is compensated from the moment the plan moves rather than after the joint has
    /// broken away by itself.
    fn coulomb_velocity(&self, q: Vector2<f64>, qd: Vector2<f64>, r: &Reference) -> Vector2<f64> {
        if self.cfg.coulomb_sign == CoulombSign::Estimate {
            return qd;
        }
        let Some(plan) = self.cfg.model.jacobian(q).lu().solve(&r.xd0) else {
            return qd;
        };
        let band = self.cfg.model.coulomb_band_rad_s;
        let rel_est = [qd[0], qd[1] - qd[0]];
        let rel_plan = [plan[0], plan[1] - plan[0]];
        let pick = |i: usize| {
            if rel_est[i].abs() > band || rel_plan[i] == 0.0 {
                rel_est[i]
            } else {
                rel_plan[i].signum() * band
            }
        };
        let (r2, r3) = (pick(0), pick(1));
        Vector2::new(r2, r2 + r3)
    }

    /// The Kalman filters' update: per encoder coordinate, the model's acceleration under the
    /// torques that acted since the previous tick (the one before the last command until the
    /// switch, the last command after), evaluated at the previous estimate.
    fn kalman_estimate(&mut self, now_clock: u64, samples: &[EncoderSample]) -> [JointEstimate; 2] {
        let n = self.joints();
        let model = &self.cfg.model;
        // The model's acceleration, at the previous estimate, under each torque that acted.
        let pieces: Vec<(u64, [f64; 2])> = match self.last {
            Some((t_prev, prev)) => self
                .commands
                .acting_pieces(t_prev, now_clock)
                .into_iter()
                .map(|(until, tau)| (until, model.predicted_acceleration(&prev, tau, n)))
                .collect(),
            None => vec![(now_clock, [0.0; 2])],
        };
        // Joint 3's encoder reads θ3 − θ2.
        let coord = |a: [f64; 2], i: usize| if i == 0 { a[0] } else { a[1] - a[0] };
        let mut x = [[0.0; 3]; 2];
        if let Some(kf) = self.kalmans.as_mut() {
            for (i, k) in kf.iter_mut().enumerate() {
                let last = pieces.len() - 1;
                let segments: Vec<AccelSegment> = pieces
                    .iter()
                    .enumerate()
                    .map(|(j, (until, a))| AccelSegment {
                        until_clock: if j == last { u64::MAX } else { *until },
                        accel_rad_s2: coord(*a, i),
                    })
                    .collect();
                x[i] = k.update(now_clock, &samples[i], &segments);
            }
        }
        let mut est = [JointEstimate::default(); 2];
        for i in 0..n {
            let base = if i == 0 { [0.0; 3] } else { x[0] };
            est[i].q_rad = x[i][0] + base[0];
            est[i].qd_rad_s = x[i][1] + base[1];
        }
        // θ̈ = a_m + d̂ under the torque acting now.
        let a_now = model.predicted_acceleration(&est, self.commands.acting_at(now_clock), n);
        for i in 0..n {
            let d = if i == 0 { x[0][2] } else { x[1][2] + x[0][2] };
            est[i].qdd_rad_s2 = a_now[i] + d;
        }
        est
    }

    /// The state estimates at `now_clock` (absolute angles), from the encoders or given: the
    /// Kalman filter's or the observer's θ̈ if there is one.
    fn estimate(&mut self, now_clock: u64, measured: Measurements<'_>) -> [JointEstimate; 2] {
        let n = self.joints();
        let mut est = [JointEstimate::default(); 2];
        match measured {
            Measurements::Encoders(samples) if self.kalmans.is_some() => {
                est = self.kalman_estimate(now_clock, samples);
                if self.detector.is_some() {
                    // The paper's stencil beside the filter: the fallback's θ̈, measured, so
                    // zero where a rigid contact holds the arm.
                    let mut p = [JointEstimate::default(); 2];
                    for (i, e) in self.estimators.iter_mut().enumerate() {
                        p[i] = e.update(now_clock, &samples[i]);
                    }
                    if n == 2 {
                        p[1].qdd_rad_s2 += p[0].qdd_rad_s2;
                    }
                    self.stencil_qdd = [p[0].qdd_rad_s2, p[1].qdd_rad_s2];
                }
            }
            Measurements::Encoders(samples) => {
                for (i, e) in self.estimators.iter_mut().enumerate() {
                    est[i] = e.update(now_clock, &samples[i]);
                }
                if n == 2 {
                    // Joint 3's encoder reads θ3 − θ2.
                    est[1] = est[1] + est[0];
                }
            }
            Measurements::TrueState(states) => est[..n].copy_from_slice(&states[..n]),
        }
        let held = self.commands.held();
        if let Some(obs) = self.observers.as_mut() {
            let a_m = self.cfg.model.predicted_acceleration(&est, held, n);
            for i in 0..n {
                est[i].qdd_rad_s2 = obs[i].update(a_m[i], est[i].qd_rad_s);
            }
        }
        est
    }

    /// `est` predicted `lead_s` ahead with its own θ̈ (the simple delay compensation).
    fn lead(&self, mut est: [JointEstimate; 2]) -> [JointEstimate; 2] {
        let lead = self.cfg.lead_s;
        if lead > 0.0 {
            for e in est.iter_mut().take(self.joints()) {
                e.q_rad += e.qd_rad_s * lead + 0.5 * e.qdd_rad_s2 * lead * lead;
                e.qd_rad_s += e.qdd_rad_s2 * lead;
            }
        }
        est
    }

    /// The state at the middle of the coming hold interval if `tau` is commanded now: `est`
    /// carried over the output delay under the commands already issued that act then, then
    /// T/2 under `tau` — each by the model's acceleration plus the disturbance
    /// d̂ = θ̈ − a_m(acting now) the estimate implies; θ̈ there is the last acceleration.
    fn predicted(&self, est: &[JointEstimate; 2], tau: [f64; 2]) -> [JointEstimate; 2] {
        let n = self.joints();
        let model = &self.cfg.model;
        let now = self.now_clock;
        let a_acting = model.predicted_acceleration(est, self.commands.acting_at(now), n);
        let clock_s = self.cfg.encoder.clock_s();
        let mut x = *est;
        let advance = |x: &mut [JointEstimate; 2], torque: [f64; 2], h: f64| {
            let a_m = model.predicted_acceleration(x, torque, n);
            for i in 0..n {
                let a = a_m[i] + (est[i].qdd_rad_s2 - a_acting[i]);
                x[i].q_rad += x[i].qd_rad_s * h + 0.5 * a * h * h;
                x[i].qd_rad_s += a * h;
                x[i].qdd_rad_s2 = a;
            }
        };
        let mut start = now;
        for (until, torque) in self
            .commands
            .acting_pieces(now, now + self.commands.delay_clock())
        {
            advance(&mut x, torque, (until - start) as f64 * clock_s);
            start = until;
        }
        advance(&mut x, tau, 0.5 * self.cfg.period_s);
        x
    }

    /// One step of [`CoulombAdaptation`] on this tick's residual (motor coordinates).
    fn adapt_coulomb(&mut self, est: &[JointEstimate; 2], residual: Vector2<f64>) {
        let (Some(a), Some(d)) = (self.cfg.adapt_coulomb, self.detector) else {
            return;
        };
        if d.in_contact() || self.weight < 1.0 {
            return;
        }
        let n = self.joints();
        let rho = if n == 1 {
            residual
        } else {
            ArmModel::motor_torques(residual)
        };
        let rates = encoder_rates(est);
        let gain = self.cfg.period_s / a.time_constant_s;
        let model = &mut self.cfg.model;
        for i in 0..n {
            if rates[i].abs() < a.min_speed_rad_s || !rho[i].is_finite() {
                continue;
            }
            let link = if i == 0 {
                &mut model.link2
            } else if let Some(l) = model.link3.as_mut() {
                l
            } else {
                continue;
            };
            link.coulomb_nm = (link.coulomb_nm - gain * rho[i] * rates[i].signum()).max(0.0);
        }
    }

    /// The mean motor torque that acted over the period just ended (each command by its share
    /// of it, at the believed output delay); at the first tick, the one acting now.
    fn acted_mean(&self, now_clock: u64) -> Vector2<f64> {
        match self.last {
            Some((t_prev, _)) => Vector2::from(self.commands.mean_over(t_prev, now_clock)),
            None => Vector2::from(self.commands.acting_at(now_clock)),
        }
    }

    /// The tip force while a contact holds the arm (`force_window_s`): the model residual on
    /// the mean torque `acted` of the period just ended, with its inertia term kept only along
    /// the tip's motion. A held contact stops the tip across its motion (the same assumption
    /// as the fallback's law, θ̈ held at zero), so there the inertia term would add only the θ̈
    /// estimate's noise; along the motion (sliding) it is real and kept, from the four-point
    /// stencil's θ̈. With the tip at rest, no inertia term at all. Link 2 alone moves along its
    /// one direction: the whole residual.
    fn held_contact_force(
        &self,
        est: &[JointEstimate; 2],
        reference: &Reference,
        acted: Vector2<f64>,
    ) -> Option<[f64; 2]> {
        let model = &self.cfg.model;
        if self.joints() == 1 {
            let (q, qd) = (est[0].q_rad, est[0].qd_rad_s);
            let a = model.link2;
            let r = a.inertia_kgm2 * self.stencil_qdd[0]
                + a.viscous_nms_rad * qd
                + model.c_terms_1dof(q, qd)
                - acted[0];
            return self.tip_force(est, Vector2::new(r, 0.0));
        }
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
        let qd_c = self.coulomb_velocity(q, qd, reference);
        let statics =
            model.viscous() * qd + model.coriolis(q, qd) + model.gravity(q) + model.coulomb(qd_c)
                - ArmModel::generalized_force(acted);
        let jt = model.jacobian(q).transpose();
        let f_static = jt.lu().solve(&statics)?;
        let f_inertia = jt
            .lu()
            .solve(&(model.inertia(q) * Vector2::from(self.stencil_qdd)))?;
        let xd = model.jacobian(q) * qd;
        let speed = xd.norm();
        let along = if speed > 1e-6 {
            let t = xd / speed;
            t * f_inertia.dot(&t)
        } else {
            Vector2::zeros()
        };
        let f = f_static + along;
        Some([f[0], f[1]])
    }

    /// The model residual on the estimate: the generalized external force
    /// Q_ext = I θ̈ + Dv θ̇ + C(θ, θ̇) − Q_held (for link 2 alone, its first component).
    fn residual(&self, est: &[JointEstimate; 2], reference: &Reference) -> Vector2<f64> {
        let model = &self.cfg.model;
        if self.joints() == 1 {
            let (q, qd, qdd) = (est[0].q_rad, est[0].qd_rad_s, est[0].qdd_rad_s2);
            let a = model.link2;
            let r = a.inertia_kgm2 * qdd + a.viscous_nms_rad * qd + model.c_terms_1dof(q, qd)
                - self.commands.acting_at(self.now_clock)[0];
            return Vector2::new(r, 0.0);
        }
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
        let qdd = Vector2::new(est[0].qdd_rad_s2, est[1].qdd_rad_s2);
        let qd_c = self.coulomb_velocity(q, qd, reference);
        model.inertia(q) * qdd
            + model.viscous() * qd
            + model.coriolis(q, qd)
            + model.gravity(q)
            + model.coulomb(qd_c)
            - ArmModel::generalized_force(Vector2::from(self.commands.acting_at(self.now_clock)))
    }

    /// The contact detector's tick ([`crate::fallback`]): the filters' held joints and the
    /// torque holding them, the force estimate and the target's spring at the tip (for link 2
    /// alone, at its end). Returns the force law's weight.
    fn update_detector(
        &mut self,
        est: &[JointEstimate; 2],
        q_ext: Vector2<f64>,
        r: &Reference,
    ) -> f64 {
        let n = self.joints();
        let model = &self.cfg.model;
        let mut x = ContactInputs::default();
        x.coulomb_nm[0] = model.link2.coulomb_nm;
        x.coulomb_nm[1] = model.link3.map_or(0.0, |l| l.coulomb_nm);
        let mut push = Vector2::zeros();
        if let Some(kf) = self.kalmans.as_ref() {
            for (i, k) in kf.iter().enumerate() {
                x.held[i] = k.held();
                push[i] = k.push_rad_s2();
            }
        }
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
        match (n, self.cfg.law) {
            (1, Law::Joint(t)) => {
                let l = model.link2.length_m;
                x.hold_torque_nm[0] = (model.link2.inertia_kgm2 * push[0]).abs();
                x.force_n[0] = q_ext[0] / l;
                let spring =
                    t.stiffness_nm_rad * (q[0] - r.x0[0]) + t.damping_nms_rad * (qd[0] - r.xd0[0]);
                x.spring_n[0] = spring / l;
            }
            (2, Law::Cartesian(t)) => {
                let a = Matrix2::new(1.0, 0.0, 1.0, 1.0);
                let hold = a.transpose() * model.inertia(q) * a * push;
                (x.hold_torque_nm[0], x.hold_torque_nm[1]) = (hold[0].abs(), hold[1].abs());
                if let Some(f) = self.tip_force(est, q_ext) {
                    (x.force_n[0], x.force_n[1]) = (f[0], f[1]);
                }
                let j = model.jacobian(q);
                let spring = t.stiffness_n_m.component_mul(&(model.tip(q) - r.x0))
                    + t.damping_n_s_m.component_mul(&(j * qd - r.xd0));
                (x.spring_n[0], x.spring_n[1]) = (spring[0], spring[1]);
            }
            _ => return 1.0,
        }
        self.detector.as_mut().map_or(1.0, |d| d.update(&x))
    }

    /// The external force at the tip from a generalized force (None where Jᵀ is singular);
    /// for link 2 alone, the force at link 2's end normal to it.
    fn tip_force(&self, est: &[JointEstimate; 2], q_ext: Vector2<f64>) -> Option<[f64; 2]> {
        let model = &self.cfg.model;
        if self.joints() == 1 {
            let q = est[0].q_rad;
            let f = q_ext[0] / model.link2.length_m;
            return Some([f * q.cos(), f * q.sin()]);
        }
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let f = model.jacobian(q).transpose().lu().solve(&q_ext)?;
        Some([f[0], f[1]])
    }

    /// The law's motor torques on the state `est`, the generalized external force `q_ext`
    /// (used by [`Feedback::Force`]), and for the Cartesian law the target with the tip's rates
    /// Ẋ, Ẍ.
    fn law(
        &self,
        est: &[JointEstimate; 2],
        reference: &Reference,
        q_ext: Vector2<f64>,
    ) -> (
        [f64; 2],
        Option<(CartesianTarget, Vector2<f64>, Vector2<f64>)>,
    ) {
        let model = &self.cfg.model;
        // With the acceleration term off the arm keeps its own inertia: the paper's law without M.
        let force = self.cfg.feedback == Feedback::Force && self.cfg.acceleration_term;
        if self.joints() == 1 {
            let (q, qd, qdd) = (est[0].q_rad, est[0].qd_rad_s, est[0].qdd_rad_s2);
            let (q0, qd0, qdd0) = (reference.x0[0], reference.xd0[0], reference.xdd0[0]);
            let tau = match self.cfg.law {
                Law::Joint(t) if force => {
                    let tf = joint_force_law(model, &t, q, qd, q_ext[0], q0, qd0, qdd0);
                    if self.weight < 1.0 {
                        // The fallback: the paper's law on the stencil's θ̈.
                        let qdd_p = self.stencil_qdd[0];
                        let tp = joint_law(model, &t, true, q, qd, qdd_p, q0, qd0, qdd0);
                        self.weight * tf + (1.0 - self.weight) * tp
                    } else {
                        tf
                    }
                }
                Law::Joint(t) => joint_law(
                    model,
                    &t,
                    self.cfg.acceleration_term,
                    q,
                    qd,
                    qdd,
                    q0,
                    qd0,
                    qdd0,
                ),
                Law::Identify(t) => identify_law(
                    model,
                    &t,
                    Vector2::new(q, 0.0),
                    Vector2::new(qd, 0.0),
                    q0,
                    0.0,
                )[0],
                Law::Cartesian(_) | Law::None | Law::Excite(_) => 0.0,
            };
            return ([tau, 0.0], None);
        }
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
        let qdd = Vector2::new(est[0].qdd_rad_s2, est[1].qdd_rad_s2);
        let qd_c = self.coulomb_velocity(q, qd, reference);
        let mut tip_rates = None;
        let q_gen = match self.cfg.law {
            Law::Cartesian(t) => {
                let j = model.jacobian(q);
                tip_rates = Some((t, j * qd, j * qdd + model.jacobian_dot(q, qd) * qd));
                if force && self.weight < 1.0 {
                    // The fallback: the force law and the paper's (on the stencil's θ̈), weighted.
                    let qf = cartesian_force_law(model, &t, q, qd, qd_c, q_ext, reference);
                    let qdd_p = Vector2::from(self.stencil_qdd);
                    let qp = cartesian_law(model, &t, true, q, qd, qdd_p, qd_c, reference);
                    self.weight * qf + (1.0 - self.weight) * qp
                } else if force {
                    cartesian_force_law(model, &t, q, qd, qd_c, q_ext, reference)
                } else {
                    cartesian_law(
                        model,
                        &t,
                        self.cfg.acceleration_term,
                        q,
                        qd,
                        qdd,
                        qd_c,
                        reference,
                    )
                }
            }
            Law::Identify(t) => ArmModel::generalized_force(Vector2::from(identify_law(
                model,
                &t,
                q,
                qd,
                reference.x0[0],
                reference.x0[1],
            ))),
            Law::Excite(ex) => ArmModel::generalized_force(Vector2::from(excite_law(
                model,
                &ex,
                q,
                qd,
                self.now_clock as f64 * self.cfg.encoder.clock_s(),
            ))),
            Law::Joint(_) | Law::None => Vector2::zeros(),
        };
        let tau = ArmModel::motor_torques(q_gen);
        ([tau[0], tau[1]], tip_rates)
    }

    /// The law's torque on the state predicted to mid-hold, solved for the torque that drives
    /// the prediction: τ = law(x̂(τ)) by Newton's method on τ − law(x̂(τ)) = 0, the Jacobian by
    /// differences (the map is affine in τ up to the state-dependence of C and J, so two steps
    /// reach round-off).
    fn law_mid_hold(
        &self,
        est: &[JointEstimate; 2],
        reference: &Reference,
        q_ext: Vector2<f64>,
    ) -> [f64; 2] {
        let n = self.joints();
        let g = |tau: [f64; 2]| -> Vector2<f64> {
            let out = self.law(&self.predicted(est, tau), reference, q_ext).0;
            Vector2::new(tau[0] - out[0], tau[1] - out[1])
        };
        let mut tau = self.commands.held();
        for _ in 0..2 {
            let g0 = g(tau);
            let eps = 1e-3;
            let mut jac = nalgebra::Matrix2::identity();
            for j in 0..n {
                let mut t = tau;
                t[j] += eps;
                let col = (g(t) - g0) / eps;
                jac.set_column(j, &col);
            }
            let step = if n == 1 {
                Vector2::new(g0[0] / jac[(0, 0)], 0.0)
            } else {
                match jac.lu().solve(&g0) {
                    Some(s) => s,
                    None => break,
                }
            };
            tau = [tau[0] - step[0], tau[1] - step[1]];
            if !(tau[0].is_finite() && tau[1].is_finite()) {
                return self.commands.held();
            }
        }
        tau
    }

    /// The planned reference at `t_s`, Ẍ0 dropped when it is not fed forward.
    fn reference_at(&self, t_s: f64) -> Reference {
        let mut r = self.cfg.path.at(t_s);
        if !self.cfg.feed_forward {
            r.xdd0 = Vector2::zeros();
        }
        r
    }

    /// One control tick at counter-clock value `now_clock`: estimate, evaluate the law, update
    /// the force estimate and the recovered surface point, clamp and hold the torque.
    pub fn tick(&mut self, now_clock: u64, measured: Measurements<'_>) -> TickOutput {
        self.tick_sensed(now_clock, measured, None)
    }

    /// [`Controller::tick`] with a force sensor's reading at the tip, (Fy, Fz) on the arm, as
    /// the law's F̂ instead of the estimate (a bound on what a sensorless F̂ could reach; the
    /// recorded force estimate stays the sensorless one).
    pub fn tick_sensed(
        &mut self,
        now_clock: u64,
        measured: Measurements<'_>,
        force_sensor_n: Option<[f64; 2]>,
    ) -> TickOutput {
        let t_s = now_clock as f64 * self.cfg.encoder.clock_s();
        let n = self.joints();
        self.now_clock = now_clock;
        let est = self.estimate(now_clock, measured);
        // Without the mid-hold prediction, everything runs on the estimate led by `lead_s`.
        let est = if self.cfg.mid_hold {
            est
        } else {
            self.lead(est)
        };
        let reference = self.reference_at(t_s);
        // The external force: the model residual, or the momentum observer's.
        let residual = self.residual(&est, &reference);
        self.adapt_coulomb(&est, residual);
        let acted = self.acted_mean(now_clock);
        let q_ext = match self.momentum {
            Some(mut m) => {
                let q = Vector2::new(est[0].q_rad, est[1].q_rad);
                let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
                let gen = if n == 1 {
                    acted
                } else {
                    ArmModel::generalized_force(acted)
                };
                let qd_c = if n == 1 {
                    qd
                } else {
                    self.coulomb_velocity(q, qd, &reference)
                };
                let r = m.update(&self.cfg.model, q, qd, qd_c, gen, n);
                self.momentum = Some(m);
                r
            }
            None => residual,
        };
        // Low-passed at what the edges carry (the improved chain's force path).
        let q_ext = match self.edge_filter.as_mut() {
            Some(f) => {
                let rates = encoder_rates(&est);
                f.update(q_ext, rates, n)
            }
            None => q_ext,
        };
        let sensorless = q_ext;
        let q_ext = match force_sensor_n {
            Some(f) if n == 1 => {
                let q = est[0].q_rad;
                let l = self.cfg.model.link2.length_m;
                Vector2::new(l * (f[0] * q.cos() + f[1] * q.sin()), 0.0)
            }
            Some(f) => {
                let q = Vector2::new(est[0].q_rad, est[1].q_rad);
                self.cfg.model.jacobian(q).transpose() * Vector2::from(f)
            }
            None => q_ext,
        };
        let (tau, tip_rates) = if self.cfg.mid_hold {
            // The recorded estimate and the tip rates stay the current ones.
            // The state is predicted to t + δ + T/2: so is the reference it is compared with.
            let rates = self.law(&est, &reference, q_ext).1;
            let ahead = self.reference_at(t_s + self.cfg.output_delay_s + 0.5 * self.cfg.period_s);
            (self.law_mid_hold(&est, &ahead, q_ext), rates)
        } else {
            self.law(&est, &reference, q_ext)
        };
        if let Some(f) = self
            .tip_force(&est, sensorless)
            .filter(|f| f.iter().all(|v| v.is_finite()))
        {
            self.last_force = [self.force_lp[0].update(f[0]), self.force_lp[1].update(f[1])];
        }
        if let (Some(window_s), true) = (self.cfg.force_window_s, self.detector.is_some()) {
            // In a held contact: the held-contact estimate's mean over the window.
            if let Some(f) = self
                .held_contact_force(&est, &reference, acted)
                .filter(|f| f.iter().all(|v| v.is_finite()))
            {
                self.qs_window.push_back(Vector2::from(f));
                let keep = ((window_s / self.cfg.period_s).round() as usize).max(1);
                while self.qs_window.len() > keep {
                    self.qs_window.pop_front();
                }
                let fq = self.qs_window.iter().sum::<Vector2<f64>>() / self.qs_window.len() as f64;
                let w = self.weight;
                self.last_force = [0, 1].map(|i| w * self.last_force[i] + (1.0 - w) * fq[i]);
            }
        }
        let surface_point_m = match tip_rates {
            Some((t, xd, xdd)) => {
                let f = Vector2::from(self.last_force);
                let p = crate::shape::recover(self.cfg.shape, &t, &reference, f, xd, xdd);
                [p[0], p[1]]
            }
            None => [f64::NAN; 2],
        };
        let model = &self.cfg.model;
        let limits = [
            model.link2.torque_limit_nm,
            model.link3.map_or(0.0, |l| l.torque_limit_nm),
        ];
        let mut tau_cmd = [0.0; 2];
        let mut clamped = [false; 2];
        for i in 0..n {
            tau_cmd[i] = tau[i].clamp(-limits[i], limits[i]);
            clamped[i] = tau_cmd[i] != tau[i];
        }
        if self.detector.is_some() {
            // The weight for the next tick, from what this one saw.
            self.weight = self.update_detector(&est, q_ext, &reference);
        }
        self.commands.push(now_clock, tau_cmd);
        self.last = Some((now_clock, est));
        TickOutput {
            tau_cmd_nm: tau_cmd,
            clamped,
            estimate: est,
            force_est_n: self.last_force,
            reference,
            surface_point_m,
        }
    }
}

/// Each joint's rate in its own encoder coordinate (θ̇2, φ̇ = θ̇3 − θ̇2) from the absolute
/// estimates.
fn encoder_rates(est: &[JointEstimate; 2]) -> [f64; 2] {
    [est[0].qd_rad_s, est[1].qd_rad_s - est[0].qd_rad_s]
}
