//! The paper's chain for any serial arm (issue 27): the tick of [`crate::controller`] over
//! [`crate::chain`]'s model, N joints and T task axes fixed at compile time.
//!
//! Per tick: each joint's encoder registers give its relative angle, its rate from the pulse
//! interval and its θ̈ from the four-point stencil and low-pass ([`JointEstimator`], the
//! paper's estimator, one per joint); the model residual (27) in joint space,
//!
//!   Q̂_ext = M(q) q̈ + D q̇ + Cf s(q̇) + h(q, q̇) − τ_acting,
//!
//! τ_acting the command that acts now at the believed output delay ([`CommandLog`]); the tip
//! force F̂ = (J Jᵀ)⁻¹ J Q̂_ext on the task's axes, low-passed; the law (12)/(A17)
//! ([`task_law::cartesian_law`]) or inertia shaping by Q̂_ext ([`task_law::cartesian_force_law`]);
//! the clamp at each motor's torque limit. Relative coordinates throughout, so the joint-space
//! forces are the motor torques themselves.
//!
//! With `kalman`, θ, θ̇ come from the edge Kalman filter per joint ([`crate::kalman`]), fed
//! the model's acceleration ([`task_law::forward_dynamics`]) at the previous estimate under
//! each torque that acted since the previous tick, and θ̈ = a_m + d̂ under the torque acting
//! now — the improved chain's estimator.
//!
//! What [`crate::controller::Controller`] adds on the 2-DOF arm beyond that — the mid-hold
//! prediction, the momentum observer, the edge-rate filter, the contact fallback, the planned
//! Coulomb sign, Coulomb adaptation, shape recovery — is not here yet. On the 2-DOF arm it
//! gives the same torques as `Controller` configured alike (tests/chain_controller.rs). The
//! reference is handed in at every tick (the caller's plan on the task's axes).

use crate::chain::{ChainData, SerialChain};
use crate::command_log::CommandLog;
use crate::controller::Feedback;
use crate::estimator::{EstimatorConfig, JointEstimate, JointEstimator, LowPass};
use crate::kalman::{AccelSegment, EdgeKalman, KalmanConfig};
use crate::sensor::{EncoderSample, EncoderSpec};
use crate::task_law::{self, chain_state, ChainState, TaskAxes, TaskReference, TaskTarget};
use crate::ControllerError;
use nalgebra::SVector;

/// What the chain controller is told.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainControllerConfig<const T: usize> {
    /// The controller's model of the arm.
    pub chain: SerialChain,
    /// The task's axes.
    pub axes: TaskAxes<T>,
    /// The target impedance on them.
    pub target: TaskTarget<T>,
    /// Use the law's acceleration term (off: the arm keeps its own inertia).
    pub acceleration_term: bool,
    /// The paper's acceleration feedback, or inertia shaping by the residual.
    pub feedback: Feedback,
    /// The encoders' resolution and the counter clock.
    pub encoder: EncoderSpec,
    /// The paper's estimator, one per joint.
    pub estimator: EstimatorConfig,
    /// The control period, s.
    pub period_s: f64,
    /// Cut-off of the low-pass on the recorded tip force, Hz (0 = none).
    pub force_cutoff_hz: f64,
    /// The time from a tick to its torque acting, as the controller believes it, s.
    pub output_delay_s: f64,
    /// `Some`: θ, θ̇ from the edge Kalman filter per joint, θ̈ = a_m + d̂.
    pub kalman: Option<KalmanConfig>,
}

/// What a measurement is: the encoders' registers, or a labelled true state.
#[derive(Clone, Copy, Debug)]
pub enum ChainMeasurements<'a> {
    /// One sample per joint, each of its own (relative) angle.
    Encoders(&'a [EncoderSample]),
    /// The plant's relative angles, rates and accelerations (a labelled reference).
    TrueState(&'a [JointEstimate]),
}

/// Everything one tick computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainTick<const N: usize, const T: usize> {
    /// The motor torques to hold until the next tick, after the clamp, N·m.
    pub tau_cmd_nm: [f64; N],
    /// Whether the clamp cut the law's torque, per motor.
    pub clamped: [bool; N],
    /// Each joint's relative angle, rate and acceleration estimate.
    pub estimate: [JointEstimate; N],
    /// The sensorless force on the tip, on the task's axes (low-passed), N.
    pub force_est_n: [f64; T],
}

/// The controller's state between ticks.
pub struct ChainController<const N: usize, const T: usize> {
    cfg: ChainControllerConfig<T>,
    data: ChainData,
    estimators: Vec<JointEstimator>,
    kalmans: Option<Vec<EdgeKalman>>,
    commands: CommandLog<N>,
    /// The previous tick's clock value and estimate.
    last: Option<(u64, [JointEstimate; N])>,
    force_lp: [LowPass; T],
    last_force: [f64; T],
}

impl<const N: usize, const T: usize> ChainController<N, T> {
    /// The controller, refusing a chain of another joint count than N, a task of more axes than
    /// joints, or impossible settings.
    pub fn new(cfg: ChainControllerConfig<T>) -> Result<Self, ControllerError> {
        if cfg.chain.dof() != N {
            return Err(ControllerError::Invalid {
                field: "arm",
                requirement: "a chain with as many joints as the controller is built for",
                value: cfg.chain.dof() as f64,
            });
        }
        if T > N {
            return Err(ControllerError::Invalid {
                field: "task axes",
                requirement: "at most as many as the arm's joints",
                value: T as f64,
            });
        }
        crate::require_positive("control period_s", cfg.period_s)?;
        let estimators = (0..N)
            .map(|_| JointEstimator::new(cfg.encoder, cfg.estimator, cfg.period_s))
            .collect::<Result<Vec<_>, _>>()?;
        let kalmans = match cfg.kalman {
            Some(k) => Some(
                (0..N)
                    .map(|_| EdgeKalman::new(cfg.encoder, k))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
            None => None,
        };
        let clock_hz = cfg.encoder.clock_hz as f64;
        let commands = CommandLog::new(
            (cfg.output_delay_s * clock_hz).round() as u64,
            (cfg.period_s * clock_hz) as u64,
        );
        let lp = LowPass::new(cfg.force_cutoff_hz, cfg.period_s);
        Ok(Self {
            data: cfg.chain.data(),
            estimators,
            kalmans,
            commands,
            last: None,
            force_lp: [lp; T],
            last_force: [0.0; T],
            cfg,
        })
    }

    /// The settings it was built from.
    pub fn config(&self) -> &ChainControllerConfig<T> {
        &self.cfg
    }

    /// The model's acceleration at the estimate `est` under the joint torques `tau`.
    fn predicted(&mut self, est: &[JointEstimate; N], tau: [f64; N]) -> SVector<f64, N> {
        let q = SVector::<f64, N>::from_fn(|i, _| est[i].q_rad);
        let qd = SVector::<f64, N>::from_fn(|i, _| est[i].qd_rad_s);
        let s: ChainState<N, 0> =
            chain_state(&self.cfg.chain, &mut self.data, &TaskAxes([]), &q, &qd, &qd);
        task_law::forward_dynamics(&s, &SVector::from(tau))
    }

    /// The Kalman filters' update: per joint, the model's acceleration at the previous
    /// estimate under each torque that acted since the previous tick; θ̈ = a_m + d̂ under the
    /// torque acting now.
    fn kalman_estimate(&mut self, now_clock: u64, samples: &[EncoderSample]) -> [JointEstimate; N] {
        let pieces: Vec<(u64, SVector<f64, N>)> = match self.last {
            Some((t_prev, prev)) => self
                .commands
                .acting_pieces(t_prev, now_clock)
                .into_iter()
                .map(|(until, tau)| (until, self.predicted(&prev, tau)))
                .collect(),
            None => vec![(now_clock, SVector::zeros())],
        };
        let mut x = [[0.0; 3]; N];
        if let Some(kf) = self.kalmans.as_mut() {
            let last = pieces.len() - 1;
            for (i, k) in kf.iter_mut().enumerate() {
                let segments: Vec<AccelSegment> = pieces
                    .iter()
                    .enumerate()
                    .map(|(j, (until, a))| AccelSegment {
                        until_clock: if j == last { u64::MAX } else { *until },
                        accel_rad_s2: a[i],
                    })
                    .collect();
                x[i] = k.update(now_clock, &samples[i], &segments);
            }
        }
        let mut est = [JointEstimate::default(); N];
        for i in 0..N {
            est[i].q_rad = x[i][0];
            est[i].qd_rad_s = x[i][1];
        }
        let a_now = self.predicted(&est, self.commands.acting_at(now_clock));
        for i in 0..N {
            est[i].qdd_rad_s2 = a_now[i] + x[i][2];
        }
        est
    }

    /// One control tick at counter-clock value `now_clock`, toward the reference `r`.
    pub fn tick(
        &mut self,
        now_clock: u64,
        measured: ChainMeasurements<'_>,
        r: &TaskReference<T>,
    ) -> ChainTick<N, T> {
        let mut est = [JointEstimate::default(); N];
        match measured {
            ChainMeasurements::Encoders(samples) if self.kalmans.is_some() => {
                est = self.kalman_estimate(now_clock, samples);
            }
            ChainMeasurements::Encoders(samples) => {
                for (i, e) in self.estimators.iter_mut().enumerate() {
                    est[i] = e.update(now_clock, &samples[i]);
                }
            }
            ChainMeasurements::TrueState(states) => est.copy_from_slice(&states[..N]),
        }
        let q = SVector::<f64, N>::from_fn(|i, _| est[i].q_rad);
        let qd = SVector::<f64, N>::from_fn(|i, _| est[i].qd_rad_s);
        let qdd = SVector::<f64, N>::from_fn(|i, _| est[i].qdd_rad_s2);
        let s = chain_state(
            &self.cfg.chain,
            &mut self.data,
            &self.cfg.axes,
            &q,
            &qd,
            &qd,
        );
        // (27): the model residual, the generalized external force.
        let acting = SVector::<f64, N>::from(self.commands.acting_at(now_clock));
        let q_ext = s.mass_matrix * qdd + s.friction_nm + s.bias_nm - acting;
        let j = &s.jacobian;
        if let Some(inv) = (j * j.transpose()).try_inverse() {
            let f = inv * (j * q_ext);
            if f.iter().all(|v| v.is_finite()) {
                for a in 0..T {
                    self.last_force[a] = self.force_lp[a].update(f[a]);
                }
            }
        }
        let force = self.cfg.feedback == Feedback::Force && self.cfg.acceleration_term;
        let tau = if force {
            task_law::cartesian_force_law(&s, &self.cfg.target, &q_ext, r)
        } else {
            task_law::cartesian_law(&s, &self.cfg.target, self.cfg.acceleration_term, &qdd, r)
        };
        let mut tau_cmd = [0.0; N];
        let mut clamped = [false; N];
        for i in 0..N {
            let limit = self.cfg.chain.joints[i].torque_limit_nm;
            tau_cmd[i] = tau[i].clamp(-limit, limit);
            clamped[i] = tau_cmd[i] != tau[i];
        }
        self.commands.push(now_clock, tau_cmd);
        self.last = Some((now_clock, est));
        ChainTick {
            tau_cmd_nm: tau_cmd,
            clamped,
            estimate: est,
            force_est_n: self.last_force,
        }
    }
}
