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

use crate::estimator::{EstimatorConfig, JointEstimate, JointEstimator, LowPass};
use crate::identify::{identify_law, IdentifyTarget};
use crate::impedance::{cartesian_law, joint_law, CartesianTarget, JointTarget, Path, Reference};
use crate::model::ArmModel;
use crate::observer::AccelObserver;
use crate::sensor::{EncoderSample, EncoderSpec};
use crate::ControllerError;
use nalgebra::Vector2;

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
}

#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    pub model: ArmModel,
    pub law: Law,
    /// Use the (I − JᵀMJ) θ̈ term (and every other M term); off = the arm keeps its own inertia.
    pub acceleration_term: bool,
    pub encoder: EncoderSpec,
    pub estimator: EstimatorConfig,
    pub period_s: f64,
    pub force_cutoff_hz: f64,
    pub path: Path,
    /// How the surface path is recovered from the force estimate.
    pub shape: crate::shape::ShapeMethod,
    pub coulomb_sign: CoulombSign,
    /// `Some(f_o)`: θ̈ from the model-based observer of [`crate::observer`] with bandwidth f_o
    /// instead of the four-point stencil and low-pass.
    pub observer_hz: Option<f64>,
    /// Delay compensation: the law is evaluated on the state predicted this far ahead,
    /// θ + θ̇ τ + ½ θ̈ τ², θ̇ + θ̈ τ (0 = off). Half the control period offsets the zero-order
    /// hold's mean delay.
    pub lead_s: f64,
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

pub struct Controller {
    cfg: ControllerConfig,
    estimators: Vec<JointEstimator>,
    held_tau: [f64; 2],
    force_lp: [LowPass; 2],
    last_force: [f64; 2],
    observers: Option<[AccelObserver; 2]>,
}

impl Controller {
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
        Ok(Self {
            cfg,
            estimators,
            held_tau: [0.0; 2],
            force_lp: [lp, lp],
            last_force: [0.0; 2],
            observers,
        })
    }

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

    /// The state estimates at `now_tick` (absolute angles), from the encoders or given: the
    /// observer's θ̈ if there is one, then predicted `lead_s` ahead.
    fn estimate(&mut self, now_tick: u64, measured: Measurements<'_>) -> [JointEstimate; 2] {
        let n = self.joints();
        let mut est = [JointEstimate::default(); 2];
        match measured {
            Measurements::Encoders(samples) => {
                for (i, e) in self.estimators.iter_mut().enumerate() {
                    est[i] = e.update(now_tick, &samples[i]);
                }
                if n == 2 {
                    // Joint 3's encoder reads θ3 − θ2.
                    est[1].q_rad += est[0].q_rad;
                    est[1].qd_rad_s += est[0].qd_rad_s;
                    est[1].qdd_rad_s2 += est[0].qdd_rad_s2;
                }
            }
            Measurements::TrueState(states) => est[..n].copy_from_slice(&states[..n]),
        }
        if let Some(obs) = self.observers.as_mut() {
            let a_m = self
                .cfg
                .model
                .predicted_acceleration(&est, self.held_tau, n);
            for i in 0..n {
                est[i].qdd_rad_s2 = obs[i].update(a_m[i], est[i].qd_rad_s);
            }
        }
        let lead = self.cfg.lead_s;
        if lead > 0.0 {
            for e in est.iter_mut().take(n) {
                e.q_rad += e.qd_rad_s * lead + 0.5 * e.qdd_rad_s2 * lead * lead;
                e.qd_rad_s += e.qdd_rad_s2 * lead;
            }
        }
        est
    }

    /// The 2-DOF arm: the law's motor torques, the model residual's force at the tip (None
    /// where Jᵀ is singular), and for the Cartesian law the target with the tip's rates Ẋ, Ẍ.
    #[allow(clippy::type_complexity)]
    fn law_2dof(
        &self,
        est: &[JointEstimate; 2],
        reference: &Reference,
    ) -> (
        [f64; 2],
        Option<[f64; 2]>,
        Option<(CartesianTarget, Vector2<f64>, Vector2<f64>)>,
    ) {
        let model = &self.cfg.model;
        let mut tip_rates = None;
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
        let qdd = Vector2::new(est[0].qdd_rad_s2, est[1].qdd_rad_s2);
        let held_q = ArmModel::generalized_force(Vector2::from(self.held_tau));
        let qd_c = self.coulomb_velocity(q, qd, reference);
        let residual = model.inertia(q) * qdd
            + model.viscous() * qd
            + model.coriolis(q, qd)
            + model.gravity(q)
            + model.coulomb(qd_c)
            - held_q;
        let force = model.jacobian(q).transpose().lu().solve(&residual);
        let q_gen = match self.cfg.law {
            Law::Cartesian(t) => {
                let j = model.jacobian(q);
                tip_rates = Some((t, j * qd, j * qdd + model.jacobian_dot(q, qd) * qd));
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
            Law::Identify(t) => ArmModel::generalized_force(Vector2::from(identify_law(
                model,
                &t,
                q,
                qd,
                reference.x0[0],
                reference.x0[1],
            ))),
            Law::Joint(_) | Law::None => Vector2::zeros(),
        };
        let tau = ArmModel::motor_torques(q_gen);
        ([tau[0], tau[1]], force.map(|f| [f[0], f[1]]), tip_rates)
    }

    /// Link 2 alone: the law's torque and the model residual's force at link 2's end, normal
    /// to it.
    fn law_1dof(&self, est: &JointEstimate, reference: &Reference) -> ([f64; 2], [f64; 2]) {
        let model = &self.cfg.model;
        let (q, qd, qdd) = (est.q_rad, est.qd_rad_s, est.qdd_rad_s2);
        let a = model.link2;
        let residual = a.inertia_kgm2 * qdd + a.viscous_nms_rad * qd + model.c_terms_1dof(q, qd)
            - self.held_tau[0];
        let f = residual / a.length_m;
        let tau = match self.cfg.law {
            Law::Joint(t) => joint_law(
                model,
                &t,
                self.cfg.acceleration_term,
                q,
                qd,
                qdd,
                reference.x0[0],
                reference.xd0[0],
                reference.xdd0[0],
            ),
            Law::Identify(t) => identify_law(
                model,
                &t,
                Vector2::new(q, 0.0),
                Vector2::new(qd, 0.0),
                reference.x0[0],
                0.0,
            )[0],
            Law::Cartesian(_) | Law::None => 0.0,
        };
        ([tau, 0.0], [f * q.cos(), f * q.sin()])
    }

    /// One control tick at counter-clock value `now_tick`: estimate, evaluate the law, update
    /// the force estimate and the recovered surface point, clamp and hold the torque.
    pub fn tick(&mut self, now_tick: u64, measured: Measurements<'_>) -> TickOutput {
        let t_s = now_tick as f64 * self.cfg.encoder.tick_s();
        let n = self.joints();
        let est = self.estimate(now_tick, measured);
        let model = &self.cfg.model;
        let reference = self.cfg.path.at(t_s);
        let (tau, residual_force, tip_rates) = if n == 2 {
            self.law_2dof(&est, &reference)
        } else {
            let (tau, f) = self.law_1dof(&est[0], &reference);
            (tau, Some(f), None)
        };
        if let Some(f) = residual_force.filter(|f| f.iter().all(|v| v.is_finite())) {
            self.last_force = [self.force_lp[0].update(f[0]), self.force_lp[1].update(f[1])];
        }
        let surface_point_m = match tip_rates {
            Some((t, xd, xdd)) => {
                let f = Vector2::from(self.last_force);
                let p = crate::shape::recover(self.cfg.shape, &t, &reference, f, xd, xdd);
                [p[0], p[1]]
            }
            None => [f64::NAN; 2],
        };
        let limits = [
            model.link2.torque_limit_nm,
            model.link3.map_or(0.0, |l| l.torque_limit_nm),
        ];
        let mut tau_cmd = [0.0; 2];
        for i in 0..n {
            tau_cmd[i] = tau[i].clamp(-limits[i], limits[i]);
        }
        self.held_tau = tau_cmd;
        TickOutput {
            tau_cmd_nm: tau_cmd,
            estimate: est,
            force_est_n: self.last_force,
            reference,
            surface_point_m,
        }
    }
}
