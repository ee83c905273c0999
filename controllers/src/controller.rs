//! The one controller, for every arm (issues 27, 35): the tick — sample, estimate, compute,
//! hold — over [`crate::chain`]'s model, N joints and T task axes fixed at compile time. The
//! paper's arm is the chain [`SerialChain::dd2`] (link 2 alone a chain of one joint).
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
//! The improved chain's other parts: with
//! `mid_hold`, the law on the state predicted to the middle of the coming hold interval past
//! the output delay, solved for the torque that drives the prediction (Newton, two steps);
//! with `force_bandwidth`, Q̂_ext low-passed per joint at a share of its edge rate
//! ([`crate::edge_rate`]); with [`CoulombSign::Planned`], the Coulomb term inside the band
//! signed by the planned motion J⁺Ẋ0.
//!
//! With `fallback`, the law blends toward the paper's (on the stencil's θ̈) while the detector
//! of [`crate::fallback`] holds a contact, and with `force_window_s` the recorded force there
//! is the held contact's quasi-static residual, averaged ([`crate::settings::ControllerSettings`]
//! gives both their reasons).
//!
//! With `collision`, a joint-space residual — the model residual above, or a momentum observer
//! of its own — is compared each tick with a threshold per joint ([`crate::collision`]); once
//! a collision is declared, its reaction (gravity compensation with damping) replaces the law.
//!
//! With `momentum_hz`, the external force is the generalized-momentum observer's
//! ([`crate::momentum`], Ṁq̇ by a forward difference of CRBA along q̇) in place of the residual.
//!
//! With `observer_hz`, θ̈ from the model-based observer per joint ([`crate::observer`]); with
//! `lead_s`, the law on the estimate led that far; with `adapt_coulomb` (and the fallback),
//! each joint's Coulomb friction learnt online while the arm moves free. Each tick also gives the tip's rates, from which a caller recovers the surface
//! path (29)–(31) on a planar task. On the paper's arm it commands the closed forms of
//! [`crate::impedance`], [`crate::identify`] and [`crate::excite`] (tests/controller.rs). The reference comes from the
//! caller's plan on the task's axes, asked at any time (the mid-hold prediction asks ahead).

use crate::chain::{ChainData, SerialChain};
use crate::collision::{CollisionConfig, CollisionDetector, Reaction, Residual};
use crate::command_log::{dac_output_nm, CommandLog};
use crate::error::ControllerError;
use crate::estimator::{JointEstimate, JointEstimator, LowPass};
use crate::excite::Excitation;
use crate::fallback::{ContactDetector, ContactInputs};
use crate::impedance::JointTarget;
use crate::kalman::{AccelSegment, EdgeKalman};
use crate::momentum::MomentumCore;
use crate::observer::AccelObserver;
use crate::sensor::EncoderSample;
use crate::settings::{ControlSettings, CoulombSign, Feedback};
use crate::task_law::{
    self, chain_state, ChainState, JointSpaceTarget, TaskAxes, TaskReference, TaskTarget,
};
use nalgebra::{SMatrix, SVector};
use std::collections::VecDeque;

/// What the controller is told: its chain, task axes and law, and the settings every arm shares.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig<const T: usize> {
    /// The controller's model of the arm.
    pub chain: SerialChain,
    /// The task's axes.
    pub axes: TaskAxes<T>,
    /// The law.
    pub law: ChainLaw<T>,
    /// How the tick estimates, computes and holds, as on every arm.
    pub control: ControlSettings,
    /// `Some` on a redundant arm (more joints than task axes): the null space's posture
    /// impedance ([`task_law::Posture`], acting through the dynamically consistent projector).
    pub posture: Option<task_law::Posture>,
    /// `Some`: collision detection on a joint-space residual, and the reaction to one
    /// ([`crate::collision`]).
    pub collision: Option<CollisionConfig>,
}

/// Which law runs, on any chain. (A configuration, built once per run: the excitation's
/// fixed-size series make it large, and nothing copies it per tick.)
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum ChainLaw<const T: usize> {
    /// No torque at all (free swing).
    None,
    /// (8), (12)/(A17) on the task's axes (or inertia shaping by F̂, with [`Feedback::Force`]);
    /// the plan is X0 on them. Needs at least as many joints as task axes.
    Cartesian(TaskTarget<T>),
    /// (28) per joint, one target per joint in chain order; the plan's first N coordinates are
    /// the joints' references q0 (so N ≤ T). On link 2 alone, the paper's 1-DOF law.
    Joint(Vec<JointTarget>),
    /// (23), the identification's virtual-spring release ([`JointRelease`]).
    Release(JointRelease),
    /// The exciting motion of the least-squares identification, a PD servo per joint on its
    /// encoder plus the model's gravity ([`crate::excite`]; two joints at most). It reads no
    /// plan.
    Excite(Excitation),
    /// The chain identification's exciting motion ([`crate::fourier`]): the model's inverse
    /// dynamics along the Fourier series plus a PD servo per joint on its encoder. It reads no
    /// plan.
    Fourier(crate::fourier::FourierExcitation),
    /// Seeded varied free motion ([`crate::motion`], issue 39), by the same law as
    /// [`ChainLaw::Fourier`]: the model's inverse dynamics along it plus a PD servo per joint.
    /// It reads no plan.
    Motion(std::sync::Arc<crate::motion::VariedMotion>),
}

/// The identification law (23) on a chain, section 3.3: joint `joint` swings on a virtual
/// spring K about θ0 (the reference's first coordinate), every other joint is held at 0 by a PD
/// servo on its own encoder, and the model's gravity g(q) is cancelled on all of them. The
/// spring acts between the swinging link and the base, so its reaction is carried by the
/// joints inboard of it too and the holds see none of it:
///
///   τ_j = g_j(q) − K (q_j − θ0),   τ_i = g_i(q) − kp q_i − kd q̇_i − \[i < j\] K (q_j − θ0).
///
/// On the paper's arm, joint 3's release is the 2-DOF law (23) of `crate::identify` (in
/// absolute coordinates the spring is a torque on θ3 alone, θ2's PD holding θ2).
/// With the others still, joint j obeys (24) with the inertia it sees at that pose: on the 3-DOF
/// arm with links 2 and 3 hanging, axis 1's is Table 3's 0.72 kg·m².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRelease {
    /// The joint that swings (index in the chain).
    pub joint: usize,
    /// The virtual spring K, N·m/rad.
    pub spring_nm_rad: f64,
    /// The hold's proportional gain, N·m/rad.
    pub hold_kp_nm_rad: f64,
    /// The hold's derivative gain, N·m·s/rad.
    pub hold_kd_nms_rad: f64,
}

impl<const T: usize> ControllerConfig<T> {
    /// The settings every arm shares, `control`, for `law` on `chain` (the controller's model)
    /// and `axes`; no posture impedance, no collision detection.
    pub fn with_settings(
        control: &ControlSettings,
        chain: SerialChain,
        axes: TaskAxes<T>,
        law: ChainLaw<T>,
    ) -> Self {
        Self {
            chain,
            axes,
            law,
            control: *control,
            posture: None,
            collision: None,
        }
    }
}

impl ControllerConfig<2> {
    /// The 2-DOF world's controller settings `c` as the one controller's, on the chain of its
    /// model ([`SerialChain::dd2`]: one joint for link 2 alone, two with link 3) and the
    /// planar task (y, z), with `c`'s law: the Cartesian law, (28) on link 2, (23) on joint 2
    /// or 3, the excitation, or none.
    pub fn planar(c: &crate::settings::ControllerSettings) -> Self {
        use crate::identify::IdJoint;
        use crate::settings::Law;
        let law = match c.law {
            Law::None => ChainLaw::None,
            Law::Cartesian(t) => ChainLaw::Cartesian(TaskTarget::from(&t)),
            Law::Joint(t) => ChainLaw::Joint(vec![t]),
            Law::Identify(t) => ChainLaw::Release(JointRelease {
                joint: match t.joint {
                    IdJoint::Two => 0,
                    IdJoint::Three => 1,
                },
                spring_nm_rad: t.spring_nm_rad,
                hold_kp_nm_rad: t.hold_kp_nm_rad,
                hold_kd_nms_rad: t.hold_kd_nms_rad,
            }),
            Law::Excite(e) => ChainLaw::Excite(e),
        };
        Self::with_settings(
            &c.control,
            SerialChain::dd2(&c.model),
            TaskAxes::PLANAR,
            law,
        )
    }
}

/// What a measurement is: the encoders' registers, or a labelled true state.
#[derive(Clone, Copy, Debug)]
pub enum Measurements<'a> {
    /// One sample per joint, each of its own (relative) angle.
    Encoders(&'a [EncoderSample]),
    /// The plant's relative angles, rates and accelerations (a labelled reference).
    TrueState(&'a [JointEstimate]),
}

/// Everything one tick computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickOutput<const N: usize, const T: usize> {
    /// The motor torques to hold until the next tick, after the clamp, N·m.
    pub tau_cmd_nm: [f64; N],
    /// Whether the clamp cut the law's torque, per motor.
    pub clamped: [bool; N],
    /// Each joint's relative angle, rate and acceleration estimate.
    pub estimate: [JointEstimate; N],
    /// The sensorless force on the tip, on the task's axes (low-passed), N.
    pub force_est_n: [f64; T],
    /// The reference this tick followed.
    pub reference: TaskReference<T>,
    /// The tip's velocity from the estimate, J q̇, on the task's axes, m/s.
    pub tip_velocity_m_s: [f64; T],
    /// The tip's acceleration from the estimate, J q̈ + J̇q̇, on the task's axes, m/s².
    pub tip_acceleration_m_s2: [f64; T],
    /// With collision detection: the residual compared with the thresholds, N·m (else 0).
    pub residual_nm: [f64; N],
    /// With collision detection: the largest ratio |r_i| / r_th,i over its window (else 0).
    pub collision_ratio: f64,
    /// With collision detection: whether a collision has been declared (latched).
    pub collision: bool,
}

/// The controller's state between ticks.
pub struct Controller<const N: usize, const T: usize> {
    cfg: ControllerConfig<T>,
    data: ChainData,
    estimators: Vec<JointEstimator>,
    kalmans: Option<Vec<EdgeKalman>>,
    commands: CommandLog<N>,
    /// The previous tick's clock value and estimate.
    last: Option<(u64, [JointEstimate; N])>,
    force_lp: [LowPass; T],
    last_force: [f64; T],
    /// The edge-rate filter's state, per joint (motor coordinates).
    edge_y: [f64; N],
    /// The clock value of the tick being computed.
    now_clock: u64,
    detector: Option<ContactDetector>,
    /// The force law's weight in the blend with the paper's law (1 without the fallback).
    weight: f64,
    /// The stencil's θ̈ beside the Kalman filter, for the fallback's paper law.
    stencil_qdd: [f64; N],
    /// The paper estimator's state this tick (pulse-interval rates), for a momentum observer
    /// fed them ([`crate::collision::ObserverVelocity::PulseInterval`]).
    pulse_est: [JointEstimate; N],
    /// The held-contact force of each of the last ticks in `force_window_s`, oldest first.
    window: VecDeque<SVector<f64, T>>,
    momentum: Option<MomentumCore<N>>,
    observers: Option<[AccelObserver; N]>,
    /// The rates the Coulomb term was last signed by ([`Controller::state_at`]).
    last_qd_c: SVector<f64, N>,
    /// Collision detection, and its own momentum observer when that is its residual.
    detection: Option<(CollisionDetector, Option<MomentumCore<N>>)>,
    /// (28)'s targets per joint, with [`ChainLaw::Joint`].
    joint_target: Option<JointSpaceTarget<N>>,
    /// The last few states the chain's quantities were computed at ([`Self::dynamics`]),
    /// round-robin: the tick, the Kalman filter's predictions and the mid-hold solve ask for
    /// the same (q, q̇) several times.
    memo: [Option<Memo<N, T>>; MEMO],
    /// The Kalman update's workspaces: the acting pieces since the last tick with the model's
    /// acceleration on each, and one joint's segments of them.
    pieces: Vec<(u64, SVector<f64, N>)>,
    segments: Vec<AccelSegment>,
    memo_next: usize,
}

/// How many states [`Controller::dynamics`] remembers.
const MEMO: usize = 4;

/// One remembered state: (q, q̇) bit for bit, and the chain's quantities there.
#[derive(Clone, Copy)]
struct Memo<const N: usize, const T: usize> {
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    state: ChainState<N, T>,
}

impl<const N: usize, const T: usize> Controller<N, T> {
    /// The settings' checks, each refused with its key; (28)'s targets per joint under the
    /// joint law.
    fn validate(cfg: &ControllerConfig<T>) -> Result<Option<JointSpaceTarget<N>>, ControllerError> {
        let joint_target = match &cfg.law {
            ChainLaw::Cartesian(_) if T > N => {
                return Err(ControllerError::Invalid {
                    field: "controller.law",
                    requirement: "`joint` or `none` on an arm of fewer joints than task axes (the Cartesian law needs as many; link 2 alone has one)",
                    value: N as f64,
                });
            }
            ChainLaw::Joint(t) if t.len() != N || N > T => {
                return Err(ControllerError::Invalid {
                    field: "controller.target",
                    requirement: "one joint target per joint, on an arm of at most as many joints as the plan has coordinates",
                    value: t.len() as f64,
                });
            }
            ChainLaw::Joint(t) => Some(JointSpaceTarget {
                inertia_kgm2: SVector::from_fn(|i, _| t[i].inertia_kgm2),
                damping_nms_rad: SVector::from_fn(|i, _| t[i].damping_nms_rad),
                stiffness_nm_rad: SVector::from_fn(|i, _| t[i].stiffness_nm_rad),
            }),
            ChainLaw::Excite(_) if N > 2 => {
                return Err(ControllerError::Invalid {
                    field: "controller.law",
                    requirement: "not `excite` on an arm of more than two joints (its strokes are the 2-DOF arm's)",
                    value: N as f64,
                });
            }
            ChainLaw::Fourier(f) if f.joints != N => {
                return Err(ControllerError::Invalid {
                    field: "controller.law",
                    requirement: "an exciting trajectory with one series per joint of the arm",
                    value: f.joints as f64,
                });
            }
            ChainLaw::Motion(m) if m.spec.joints != N => {
                return Err(ControllerError::Invalid {
                    field: "controller.law",
                    requirement: "a varied motion with one plan per joint of the arm",
                    value: m.spec.joints as f64,
                });
            }
            ChainLaw::Release(r) if r.joint >= N => {
                return Err(ControllerError::Invalid {
                    field: "identification joint",
                    requirement: "a joint of the arm",
                    value: r.joint as f64,
                });
            }
            _ => None,
        };
        if cfg.posture.is_some() && !matches!(cfg.law, ChainLaw::Cartesian(_)) {
            return Err(ControllerError::Invalid {
                field: "controller.posture",
                requirement: "used with the Cartesian law only (it acts in the task's null space)",
                value: 1.0,
            });
        }
        if cfg.control.fallback.is_some()
            && (cfg.control.kalman.is_none()
                || cfg.control.feedback != Feedback::Force
                || !matches!(cfg.law, ChainLaw::Cartesian(_) | ChainLaw::Joint(_)))
        {
            return Err(ControllerError::Invalid {
                field: "controller.fallback.enabled",
                requirement: "used with controller.feedback = 'force', estimator.acceleration = 'kalman' and the Cartesian or the joint law (it blends the force law with the paper's, on the filter's held joints)",
                value: 1.0,
            });
        }
        if let Some(b) = cfg.control.force_bandwidth {
            b.validate()?;
        }
        // Settings that would act on nothing are refused, not ignored.
        if cfg.control.mid_hold && cfg.control.lead_s != 0.0 {
            return Err(ControllerError::Invalid {
                field: "estimator.lead_s",
                requirement: "0 with estimator.predict = 'mid-hold' (the mid-hold prediction replaces the lead)",
                value: cfg.control.lead_s,
            });
        }
        if cfg.control.force_window_s.is_some() && cfg.control.fallback.is_none() {
            return Err(ControllerError::Invalid {
                field: "estimator.force_window_s",
                requirement: "0 without controller.fallback.enabled = true (the window acts only while the fallback's detector holds a contact)",
                value: cfg.control.force_window_s.unwrap_or(0.0),
            });
        }
        if !(cfg.control.lead_s.is_finite() && cfg.control.lead_s >= 0.0) {
            return Err(ControllerError::Invalid {
                field: "estimator.lead_s",
                requirement: "a finite number ≥ 0",
                value: cfg.control.lead_s,
            });
        }
        if !(cfg.control.force_cutoff_hz.is_finite() && cfg.control.force_cutoff_hz >= 0.0) {
            return Err(ControllerError::Invalid {
                field: "force_cutoff_hz",
                requirement: "a finite number ≥ 0",
                value: cfg.control.force_cutoff_hz,
            });
        }
        if !(cfg.control.output_delay_s.is_finite()
            && (0.0..1.0).contains(&cfg.control.output_delay_s))
        {
            return Err(ControllerError::Invalid {
                field: "estimator.output_delay_s",
                requirement: "≥ 0 and under 1 s",
                value: cfg.control.output_delay_s,
            });
        }
        Ok(joint_target)
    }

    /// The controller, refusing a chain of another joint count than N, a task of more axes than
    /// joints, or impossible settings.
    pub fn new(cfg: ControllerConfig<T>) -> Result<Self, ControllerError> {
        if cfg.chain.dof() != N {
            return Err(ControllerError::Invalid {
                field: "arm",
                requirement: "a chain with as many joints as the controller is built for",
                value: cfg.chain.dof() as f64,
            });
        }
        let joint_target = Self::validate(&cfg)?;
        crate::error::require_positive("control period_s", cfg.control.period_s)?;
        let estimators = (0..N)
            .map(|_| {
                JointEstimator::new(
                    cfg.control.encoder,
                    cfg.control.estimator,
                    cfg.control.period_s,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let kalmans = match cfg.control.kalman {
            Some(k) => Some(
                (0..N)
                    .map(|_| EdgeKalman::new(cfg.control.encoder, k))
                    .collect::<Result<Vec<_>, _>>()?,
            ),
            None => None,
        };
        let clock_hz = cfg.control.encoder.clock_hz as f64;
        let commands = CommandLog::new(
            (cfg.control.output_delay_s * clock_hz).round() as u64,
            (cfg.control.period_s * clock_hz) as u64,
        );
        let lp = LowPass::new(cfg.control.force_cutoff_hz, cfg.control.period_s);
        let detector = match cfg.control.fallback {
            Some(f) => Some(ContactDetector::new(f, cfg.control.period_s, N)?),
            None => None,
        };
        Ok(Self {
            weight: detector.map_or(1.0, |d| d.weight()),
            detector,
            stencil_qdd: [0.0; N],
            pulse_est: [JointEstimate::default(); N],
            window: VecDeque::new(),
            momentum: match cfg.control.momentum_hz {
                Some(f) => Some(MomentumCore::new(f, cfg.control.period_s)?),
                None => None,
            },
            observers: match cfg.control.observer_hz {
                Some(f) => Some([AccelObserver::new(f, cfg.control.period_s)?; N]),
                None => None,
            },
            last_qd_c: SVector::zeros(),
            memo: [None; MEMO],
            memo_next: 0,
            pieces: Vec::new(),
            segments: Vec::new(),
            detection: match &cfg.collision {
                Some(c) => Some((
                    CollisionDetector::new(c.clone(), N)?,
                    match c.residual {
                        Residual::Momentum { hz, .. } => {
                            Some(MomentumCore::new(hz, cfg.control.period_s)?)
                        }
                        Residual::Model => None,
                    },
                )),
                None => None,
            },
            data: cfg.chain.data(),
            estimators,
            kalmans,
            commands,
            last: None,
            force_lp: [lp; T],
            last_force: [0.0; T],
            edge_y: [0.0; N],
            now_clock: 0,
            joint_target,
            cfg,
        })
    }

    /// The force law's weight in the blend with the paper's law (1 without the fallback).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// The settings it was built from.
    pub fn config(&self) -> &ControllerConfig<T> {
        &self.cfg
    }

    /// The chain's quantities at (q, q̇), the Coulomb term signed by q̇ ([`chain_state`]),
    /// computed once per distinct state: M, h, J, J̇q̇ and the tip depend on (q, q̇) alone, and
    /// the friction is signed afresh from the chain as it is now (its Coulomb friction may be
    /// learnt), so a remembered state is bit for bit what [`chain_state`] would give.
    fn dynamics(&mut self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> ChainState<N, T> {
        let same = |a: &SVector<f64, N>, b: &SVector<f64, N>| {
            a.iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
        };
        let hit = self
            .memo
            .iter()
            .flatten()
            .find(|m| same(&m.q, q) && same(&m.qd, qd))
            .map(|m| m.state);
        if let Some(mut s) = hit {
            task_law::set_coulomb_sign(&self.cfg.chain, &mut s, qd);
            return s;
        }
        let s = chain_state(&self.cfg.chain, &mut self.data, &self.cfg.axes, q, qd, qd);
        self.memo[self.memo_next] = Some(Memo {
            q: *q,
            qd: *qd,
            state: s,
        });
        self.memo_next = (self.memo_next + 1) % MEMO;
        s
    }

    /// The model's acceleration at the estimate `est` under the joint torques `tau`.
    fn predicted(&mut self, est: &[JointEstimate; N], tau: [f64; N]) -> SVector<f64, N> {
        let q = SVector::<f64, N>::from_fn(|i, _| est[i].q_rad);
        let qd = SVector::<f64, N>::from_fn(|i, _| est[i].qd_rad_s);
        let s = self.dynamics(&q, &qd);
        task_law::forward_dynamics(&s, &SVector::from(tau))
    }

    /// The Kalman filters' update: per joint, the model's acceleration at the previous
    /// estimate under each torque that acted since the previous tick; θ̈ = a_m + d̂ under the
    /// torque acting now.
    fn kalman_estimate(&mut self, now_clock: u64, samples: &[EncoderSample]) -> [JointEstimate; N] {
        // The workspaces are the controller's, reused: no allocation per tick.
        let mut pieces = std::mem::take(&mut self.pieces);
        pieces.clear();
        match self.last {
            Some((t_prev, prev)) => {
                // The pieces first (the log is borrowed), then the model's acceleration on each.
                pieces.extend(
                    self.commands
                        .acting_pieces(t_prev, now_clock)
                        .map(|(until, tau)| (until, SVector::from(tau))),
                );
                for p in pieces.iter_mut() {
                    p.1 = self.predicted(&prev, p.1.into());
                }
            }
            None => pieces.push((now_clock, SVector::zeros())),
        }
        let mut x = [[0.0; 3]; N];
        if let Some(kf) = self.kalmans.as_mut() {
            let last = pieces.len() - 1;
            let segments = &mut self.segments;
            for (i, k) in kf.iter_mut().enumerate() {
                segments.clear();
                segments.extend(
                    pieces
                        .iter()
                        .enumerate()
                        .map(|(j, (until, a))| AccelSegment {
                            until_clock: if j == last { u64::MAX } else { *until },
                            accel_rad_s2: a[i],
                        }),
                );
                x[i] = k.update(now_clock, &samples[i], segments);
            }
        }
        self.pieces = pieces;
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

    /// The momentum observer's tick: p = M q̇ and ṗ's model part Ṁq̇ − D q̇ − Cf s(q̇_c) − h at
    /// the estimate (Ṁq̇ by a forward difference of M along q̇), the mean torque `acted` of the
    /// period just ended. Returns r ≈ Q̂_ext.
    fn momentum_update(
        &mut self,
        est: &[JointEstimate; N],
        s: &ChainState<N, T>,
        acted: SVector<f64, N>,
    ) -> SVector<f64, N> {
        let (p, model_part) = self.momentum_terms(est, s);
        match self.momentum.as_mut() {
            Some(m) => m.update(p, model_part, acted),
            None => SVector::zeros(),
        }
    }

    /// p = M q̇ and ṗ's model part Ṁq̇ − D q̇ − Cf s(q̇_c) − h at the estimate (Ṁq̇ by a forward
    /// difference of M along q̇).
    fn momentum_terms(
        &mut self,
        est: &[JointEstimate; N],
        s: &ChainState<N, T>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let eps = 1e-6;
        let shifted: [f64; N] = std::array::from_fn(|i| est[i].q_rad + est[i].qd_rad_s * eps);
        let m1 = crate::chain::crba(&self.cfg.chain, &mut self.data, &shifted);
        let m_dot =
            SMatrix::<f64, N, N>::from_fn(|i, j| (m1[(i, j)] - s.mass_matrix[(i, j)]) / eps);
        let qd = s.qd_rad_s;
        (s.mass_matrix * qd, m_dot * qd - s.friction_nm - s.bias_nm)
    }

    /// The detector's tick: its residual (the chain's own `model_residual`, or its momentum
    /// observer's on the mean torque `acted`), compared with the thresholds. Returns the
    /// residual, the window's peak ratio and whether a collision is declared.
    fn detect(
        &mut self,
        est: &[JointEstimate; N],
        s: &ChainState<N, T>,
        acted: SVector<f64, N>,
        model_residual: &SVector<f64, N>,
    ) -> Option<([f64; N], f64, bool)> {
        let observer = self.detection.as_ref()?.1.is_some();
        let r = if observer {
            let (p, model_part) = if self.pulse_observer() {
                // On the pulse-interval rates (or their blend with the estimate's): the model's
                // terms at that state.
                let mut pe = self.pulse_est;
                if let Some(v) = self.observer_velocity() {
                    if !matches!(v, crate::collision::ObserverVelocity::PulseInterval) {
                        // The weight from the arm's speed, max_j |q̂̇_j|: one source for
                        // every joint at a time.
                        let arm = est.iter().map(|e| e.qd_rad_s.abs()).fold(0.0, f64::max);
                        let w = v.pulse_weight(arm);
                        for i in 0..N {
                            pe[i].q_rad = est[i].q_rad;
                            pe[i].qd_rad_s = w * pe[i].qd_rad_s + (1.0 - w) * est[i].qd_rad_s;
                        }
                    }
                }
                let q = SVector::<f64, N>::from_fn(|i, _| pe[i].q_rad);
                let qd = SVector::<f64, N>::from_fn(|i, _| pe[i].qd_rad_s);
                let sp = self.dynamics(&q, &qd);
                self.momentum_terms(&pe, &sp)
            } else {
                self.momentum_terms(est, s)
            };
            let core = self.detection.as_mut()?.1.as_mut()?;
            core.update(p, model_part, acted)
        } else {
            *model_residual
        };
        let r: [f64; N] = r.into();
        let (det, _) = self.detection.as_mut()?;
        let speed = est.iter().map(|e| e.qd_rad_s.abs()).fold(0.0, f64::max);
        let (_, declared) = det.update(self.now_clock, &r, speed);
        Some((r, det.window_peak(), declared))
    }

    /// The rates collision detection's momentum observer is fed (None: no observer).
    fn observer_velocity(&self) -> Option<crate::collision::ObserverVelocity> {
        match self.detection.as_ref()?.0.config().residual {
            Residual::Momentum { velocity, .. } => Some(velocity),
            Residual::Model => None,
        }
    }

    /// Whether collision detection's momentum observer is fed the pulse-interval rates (alone
    /// or blended).
    fn pulse_observer(&self) -> bool {
        self.observer_velocity()
            .is_some_and(|v| !matches!(v, crate::collision::ObserverVelocity::Estimate))
    }

    /// The reaction's torque once a collision is declared ([`Reaction`]) on the estimate.
    fn reaction(&mut self, est: &[JointEstimate; N]) -> Option<[f64; N]> {
        let (det, _) = self.detection.as_ref()?;
        let Some(Reaction::GravityDamping { damping_nms_rad }) = &det.config().reaction else {
            return None;
        };
        let q: [f64; N] = std::array::from_fn(|i| est[i].q_rad);
        let g = crate::chain::gravity(&self.cfg.chain, &mut self.data, &q);
        Some(std::array::from_fn(|i| {
            g[i] - damping_nms_rad.get(i).copied().unwrap_or(0.0) * est[i].qd_rad_s
        }))
    }

    /// The tip force while a contact holds the arm: the model residual on the mean torque
    /// `acted` of the period just ended, its inertia term kept only along the tip's motion
    /// (from the stencil's θ̈; a held contact stops the tip across it).
    /// Under the joint law (every joint a direction of motion; link 2 alone moves along its one
    /// direction) the whole residual.
    fn held_contact_force(
        &self,
        s: &ChainState<N, T>,
        acted: &SVector<f64, N>,
    ) -> Option<SVector<f64, T>> {
        let statics = s.friction_nm + s.bias_nm - acted;
        let inertia = s.mass_matrix * SVector::from(self.stencil_qdd);
        if matches!(self.cfg.law, ChainLaw::Joint(_)) {
            return tip_force(s, &(inertia + statics));
        }
        let f_static = tip_force(s, &statics)?;
        let f_inertia = tip_force(s, &inertia)?;
        let xd = s.jacobian * s.qd_rad_s;
        let speed = xd.norm();
        let along = if speed > 1e-6 {
            let t = xd / speed;
            t * f_inertia.dot(&t)
        } else {
            SVector::zeros()
        };
        Some(f_static + along)
    }

    /// The contact detector's tick ([`crate::fallback`]): the filters' held joints and the
    /// torque holding them, the force estimate and the target's spring at the tip. Returns the
    /// force law's weight.
    fn update_detector(
        &mut self,
        est: &[JointEstimate; N],
        s: &ChainState<N, T>,
        q_ext: &SVector<f64, N>,
        r: &TaskReference<T>,
    ) -> f64 {
        let mut x = ContactInputs::default();
        let mut push = SVector::<f64, N>::zeros();
        if let Some(kf) = self.kalmans.as_ref() {
            for (i, k) in kf.iter().enumerate() {
                x.held[i] = k.held();
                push[i] = k.push_rad_s2();
            }
        }
        let hold = s.mass_matrix * push;
        for i in 0..N {
            x.hold_torque_nm[i] = hold[i].abs();
            x.coulomb_nm[i] = self.cfg.chain.joints[i].coulomb_nm;
        }
        if let Some(f) = tip_force(s, q_ext) {
            for a in 0..T {
                x.force_n[a] = f[a];
            }
        }
        // The target's spring and damper at the tip; under the joint law, its joint torque
        // K (q − q0) + B (q̇ − q̇0) as the tip force that balances it.
        let spring = match (&self.cfg.law, &self.joint_target) {
            (ChainLaw::Cartesian(t), _) => Some(
                t.stiffness_n_m.component_mul(&(s.tip_m - r.x0))
                    + t.damping_n_s_m
                        .component_mul(&(s.jacobian * s.qd_rad_s - r.xd0)),
            ),
            (ChainLaw::Joint(_), Some(t)) => {
                let (q0, qd0, _) = joint_reference(r);
                let q = SVector::<f64, N>::from_fn(|i, _| est[i].q_rad);
                let torque = t.stiffness_nm_rad.component_mul(&(q - q0))
                    + t.damping_nms_rad.component_mul(&(s.qd_rad_s - qd0));
                tip_force(s, &torque)
            }
            _ => None,
        };
        if let Some(spring) = spring {
            for a in 0..T {
                x.spring_n[a] = spring[a];
            }
        }
        self.detector.as_mut().map_or(1.0, |d| d.update(&x))
    }

    /// The chain's quantities at the estimate, the Coulomb term signed as configured: with
    /// [`CoulombSign::Planned`], a joint inside the band takes the planned motion's direction.
    fn state_at(&mut self, est: &[JointEstimate; N], r: &TaskReference<T>) -> ChainState<N, T> {
        let q = SVector::<f64, N>::from_fn(|i, _| est[i].q_rad);
        let qd = SVector::<f64, N>::from_fn(|i, _| est[i].qd_rad_s);
        let s = self.dynamics(&q, &qd);
        self.signed(s, r)
    }

    /// `s` (its friction signed by its own q̇) with the Coulomb term signed as configured.
    fn signed(&mut self, mut s: ChainState<N, T>, r: &TaskReference<T>) -> ChainState<N, T> {
        let qd = s.qd_rad_s;
        let chain = &self.cfg.chain;
        self.last_qd_c = qd;
        if self.cfg.control.coulomb_sign == CoulombSign::Planned {
            // The planned joint rates: J⁺ Ẋ0 under the Cartesian law, q̇0 under the joint law.
            let plan = match self.cfg.law {
                ChainLaw::Cartesian(_) => {
                    let j = &s.jacobian;
                    (j * j.transpose())
                        .try_inverse()
                        .map(|inv| j.transpose() * (inv * r.xd0))
                }
                ChainLaw::Joint(_) => Some(joint_reference(r).1),
                _ => None,
            };
            if let Some(plan) = plan {
                let band = chain.coulomb_band_rad_s;
                let qd_c = SVector::<f64, N>::from_fn(|i, _| {
                    if qd[i].abs() > band || plan[i] == 0.0 {
                        qd[i]
                    } else {
                        plan[i].signum() * band
                    }
                });
                task_law::set_coulomb_sign(chain, &mut s, &qd_c);
                self.last_qd_c = qd_c;
            }
        }
        s
    }

    /// The online Coulomb friction: while no contact is held and a joint moves faster than
    /// the threshold, Cf_i ← max(0, Cf_i − (T/τ) ρ_i sgn q̇_i), ρ the model residual.
    fn adapt_coulomb(&mut self, est: &[JointEstimate; N], residual: &SVector<f64, N>) {
        let (Some(a), Some(d)) = (self.cfg.control.adapt_coulomb, self.detector) else {
            return;
        };
        if d.in_contact() || self.weight < 1.0 {
            return;
        }
        let gain = self.cfg.control.period_s / a.time_constant_s;
        for (i, j) in self.cfg.chain.joints.iter_mut().enumerate() {
            let rate = est[i].qd_rad_s;
            if rate.abs() < a.min_speed_rad_s || !residual[i].is_finite() {
                continue;
            }
            j.coulomb_nm = (j.coulomb_nm - gain * residual[i] * rate.signum()).max(0.0);
        }
    }

    /// The controller's model of the arm now (its Coulomb friction as learnt, if adapting).
    pub fn chain(&self) -> &SerialChain {
        &self.cfg.chain
    }

    /// The law's joint torques on the state `est` toward `r`, given Q̂_ext (inertia shaping).
    fn law(
        &mut self,
        est: &[JointEstimate; N],
        r: &TaskReference<T>,
        q_ext: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let s = self.state_at(est, r);
        self.law_at(&s, est, r, q_ext)
    }

    /// [`Self::law`] with the chain's quantities at `est` already computed (`s`, from
    /// [`Self::state_at`]).
    fn law_at(
        &mut self,
        s: &ChainState<N, T>,
        est: &[JointEstimate; N],
        r: &TaskReference<T>,
        q_ext: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let s = *s;
        let q = SVector::<f64, N>::from_fn(|i, _| est[i].q_rad);
        let qdd = SVector::<f64, N>::from_fn(|i, _| est[i].qdd_rad_s2);
        // With the acceleration term off the arm keeps its own inertia: the paper's law without M.
        let force =
            self.cfg.control.feedback == Feedback::Force && self.cfg.control.acceleration_term;
        let w = self.weight;
        let stencil = SVector::from(self.stencil_qdd);
        match &self.cfg.law {
            ChainLaw::None => SVector::zeros(),
            ChainLaw::Cartesian(target) => {
                let posture = self.cfg.posture.as_ref().map(|p| p.torque(&q, &s.qd_rad_s));
                let tp = posture.as_ref();
                if force {
                    let f = task_law::cartesian_force_law_posture(&s, target, q_ext, r, tp);
                    if w < 1.0 {
                        // The fallback: the force law and the paper's (on the stencil's θ̈), weighted.
                        let paper =
                            task_law::cartesian_law_posture(&s, target, true, &stencil, r, tp);
                        f * w + paper * (1.0 - w)
                    } else {
                        f
                    }
                } else {
                    let accel = self.cfg.control.acceleration_term;
                    task_law::cartesian_law_posture(&s, target, accel, &qdd, r, tp)
                }
            }
            ChainLaw::Joint(_) => {
                let Some(t) = self.joint_target.as_ref() else {
                    return SVector::zeros();
                };
                let (q0, qd0, qdd0) = joint_reference(r);
                let refs = (&q0, &qd0, &qdd0);
                if force {
                    let f = task_law::joint_space_force_law(&s, &q, t, q_ext, refs);
                    if w < 1.0 {
                        // The fallback: the paper's law on the stencil's θ̈.
                        let paper = task_law::joint_space_law(&s, &q, t, true, &stencil, refs);
                        f * w + paper * (1.0 - w)
                    } else {
                        f
                    }
                } else {
                    let accel = self.cfg.control.acceleration_term;
                    task_law::joint_space_law(&s, &q, t, accel, &qdd, refs)
                }
            }
            ChainLaw::Release(rel) => {
                let rel = *rel;
                SVector::from(self.release_law(&rel, est, r.x0[0]))
            }
            ChainLaw::Excite(ex) => {
                let ex = *ex;
                SVector::from(self.excite_law(&ex, est))
            }
            ChainLaw::Fourier(ex) => {
                let ex = *ex;
                SVector::from(self.fourier_law(&ex, est))
            }
            ChainLaw::Motion(m) => {
                let t = self.now_clock as f64 * self.cfg.control.encoder.clock_s();
                let plan = m.at(t);
                let (kp, kd) = (m.spec.kp_nm_rad, m.spec.kd_nms_rad);
                SVector::from(self.servo_law(&plan, &kp, &kd, est))
            }
        }
    }

    /// The chain identification's law ([`crate::fourier`]): the model's inverse dynamics
    /// (armature and friction included) along the planned motion at this tick plus a PD servo
    /// per joint, τ = ID_model(q_d, q̇_d, q̈_d) + Kp (q_d − q̂) + Kd (q̇_d − q̂̇).
    fn fourier_law(
        &mut self,
        ex: &crate::fourier::FourierExcitation,
        est: &[JointEstimate; N],
    ) -> [f64; N] {
        let t = self.now_clock as f64 * self.cfg.control.encoder.clock_s();
        let plan: [(f64, f64, f64); N] = std::array::from_fn(|i| ex.at(i, t));
        let (q, qd, qdd): ([f64; N], [f64; N], [f64; N]) = (
            std::array::from_fn(|i| plan[i].0),
            std::array::from_fn(|i| plan[i].1),
            std::array::from_fn(|i| plan[i].2),
        );
        let ff = crate::chain::inverse_dynamics(&self.cfg.chain, &mut self.data, &q, &qd, &qdd);
        std::array::from_fn(|i| {
            let s = &ex.series[i];
            ff[i] + s.kp_nm_rad * (q[i] - est[i].q_rad) + s.kd_nms_rad * (qd[i] - est[i].qd_rad_s)
        })
    }

    /// The varied motion's law ([`crate::motion`]): as [`Self::fourier_law`], on the plan
    /// (q_d, q̇_d, q̈_d) per joint, τ = ID_model(q_d, q̇_d, q̈_d) + Kp (q_d − q̂) + Kd (q̇_d − q̂̇).
    fn servo_law(
        &mut self,
        plan: &[(f64, f64, f64); crate::fourier::MAX_JOINTS],
        kp: &[f64; crate::fourier::MAX_JOINTS],
        kd: &[f64; crate::fourier::MAX_JOINTS],
        est: &[JointEstimate; N],
    ) -> [f64; N] {
        let q: [f64; N] = std::array::from_fn(|i| plan[i].0);
        let qd: [f64; N] = std::array::from_fn(|i| plan[i].1);
        let qdd: [f64; N] = std::array::from_fn(|i| plan[i].2);
        let ff = crate::chain::inverse_dynamics(&self.cfg.chain, &mut self.data, &q, &qd, &qdd);
        std::array::from_fn(|i| {
            ff[i] + kp[i] * (q[i] - est[i].q_rad) + kd[i] * (qd[i] - est[i].qd_rad_s)
        })
    }

    /// The identification law (23) ([`JointRelease`]) on the state `est`, spring about `theta0`.
    fn release_law(
        &mut self,
        rel: &JointRelease,
        est: &[JointEstimate; N],
        theta0: f64,
    ) -> [f64; N] {
        let q: [f64; N] = std::array::from_fn(|i| est[i].q_rad);
        let g = crate::chain::gravity(&self.cfg.chain, &mut self.data, &q);
        let spring = rel.spring_nm_rad * (est[rel.joint].q_rad - theta0);
        std::array::from_fn(|i| {
            let e = &est[i];
            if i == rel.joint {
                g[i] - spring
            } else {
                let hold = g[i] - rel.hold_kp_nm_rad * e.q_rad - rel.hold_kd_nms_rad * e.qd_rad_s;
                if i < rel.joint {
                    hold - spring
                } else {
                    hold
                }
            }
        })
    }

    /// The excitation's law ([`crate::excite`]): the model's gravity plus a PD servo per joint
    /// on its own encoder coordinate toward the planned stroke at this tick,
    /// τ = g(q) + Kp (q_d − q̂) + Kd (q̇_d − q̂̇).
    fn excite_law(&mut self, ex: &Excitation, est: &[JointEstimate; N]) -> [f64; N] {
        let q: [f64; N] = std::array::from_fn(|i| est[i].q_rad);
        let g = crate::chain::gravity(&self.cfg.chain, &mut self.data, &q);
        let plan = ex.at(self.now_clock as f64 * self.cfg.control.encoder.clock_s());
        std::array::from_fn(|i| {
            let j = &ex.joints[i];
            g[i] + j.kp_nm_rad * (plan[i].0 - est[i].q_rad)
                + j.kd_nms_rad * (plan[i].1 - est[i].qd_rad_s)
        })
    }

    /// The first part of the mid-hold prediction, the same whatever is commanded now: `est`
    /// carried over the output delay under the commands that act then, by the model's
    /// acceleration plus the disturbance d̂ = θ̈ − a_m(acting now). Returns the state there and
    /// a_m(acting now).
    fn predicted_delay(
        &mut self,
        est: &[JointEstimate; N],
    ) -> ([JointEstimate; N], SVector<f64, N>) {
        let now = self.now_clock;
        let a_acting = self.predicted(est, self.commands.acting_at(now));
        let clock_s = self.cfg.control.encoder.clock_s();
        let mut x = *est;
        let mut start = now;
        let mut pieces = std::mem::take(&mut self.pieces);
        pieces.clear();
        pieces.extend(
            self.commands
                .acting_pieces(now, now + self.commands.delay_clock())
                .map(|(until, tau)| (until, SVector::from(tau))),
        );
        for (until, torque) in &pieces {
            let h = (*until - start) as f64 * clock_s;
            self.advance(&mut x, est, &a_acting, (*torque).into(), h);
            start = *until;
        }
        self.pieces = pieces;
        (x, a_acting)
    }

    /// `x` advanced by `h` under the joint torques `torque`: the model's acceleration at `x`
    /// plus the disturbance d̂ = θ̈(est) − a_acting, held over `h`.
    fn advance(
        &mut self,
        x: &mut [JointEstimate; N],
        est: &[JointEstimate; N],
        a_acting: &SVector<f64, N>,
        torque: [f64; N],
        h: f64,
    ) {
        let a_m = self.predicted(x, torque);
        for i in 0..N {
            let a = a_m[i] + (est[i].qdd_rad_s2 - a_acting[i]);
            x[i].q_rad += x[i].qd_rad_s * h + 0.5 * a * h * h;
            x[i].qd_rad_s += a * h;
            x[i].qdd_rad_s2 = a;
        }
    }

    /// The law on the state predicted to mid-hold, τ = law(x̂(τ)), by Newton's method on
    /// τ − law(x̂(τ)) = 0 from the held torque, the Jacobian by differences (two steps reach
    /// round-off: the map is affine in τ up to the state-dependence of C and J).
    fn law_mid_hold(
        &mut self,
        est: &[JointEstimate; N],
        ahead: &TaskReference<T>,
        q_ext: &SVector<f64, N>,
    ) -> [f64; N] {
        // The state at the middle of the coming hold interval if τ is commanded now: the
        // delay's part (the same for every τ) once, then T/2 under τ.
        let (delayed, a_acting) = self.predicted_delay(est);
        let half = 0.5 * self.cfg.control.period_s;
        // g(τ) = τ − law(x̂(τ)), with the chain's quantities at x̂(τ) (returned beside it), or
        // with M, h, J, J̇q̇ and the tip of `frozen` and only q̇ (so the friction and its sign),
        // q and θ̈ moved: the difference quotient's ε = 1e-3 N·m moves x̂ by ~1e-9 rad and
        // ~1e-6 rad/s, which changes those quantities by less than the quotient's own error, and
        // a step's Jacobian then costs one evaluation of the chain instead of 1 + N.
        let g = |this: &mut Self,
                 tau: [f64; N],
                 frozen: Option<&ChainState<N, T>>|
         -> (SVector<f64, N>, ChainState<N, T>) {
            let mut x = delayed;
            this.advance(&mut x, est, &a_acting, tau, half);
            let s = match frozen {
                None => this.state_at(&x, ahead),
                Some(f) => {
                    let mut s = *f;
                    s.qd_rad_s = SVector::from_fn(|i, _| x[i].qd_rad_s);
                    let qd = s.qd_rad_s;
                    task_law::set_coulomb_sign(&this.cfg.chain, &mut s, &qd);
                    this.signed(s, ahead)
                }
            };
            (SVector::from(tau) - this.law_at(&s, &x, ahead, q_ext), s)
        };
        let mut tau = self.commands.held();
        // g0 is g at the current τ throughout: at the held torque, then after each step.
        let (mut g0, mut s0) = g(self, tau, None);
        let start = g0.norm();
        for _ in 0..2 {
            let eps = 1e-3;
            let mut jac = nalgebra::SMatrix::<f64, N, N>::identity();
            for j in 0..N {
                let mut t = tau;
                t[j] += eps;
                let col = (g(self, t, Some(&s0)).0 - g0) / eps;
                jac.set_column(j, &col);
            }
            let Some(inv) = jac.try_inverse() else {
                break;
            };
            let step = inv * g0;
            for i in 0..N {
                tau[i] -= step[i];
            }
            if !tau.iter().all(|t| t.is_finite()) {
                return self.commands.held();
            }
            (g0, s0) = g(self, tau, None);
        }
        // A joint the law barely moves (a URDF wrist at rest in its Coulomb band: a tiny
        // inertia, the friction's sign switching inside the prediction) can send Newton astray;
        // where the solve left τ − law(x̂(τ)) larger than it found it, the law on the estimate
        // itself, unpredicted.
        let end = g0.norm();
        if end.is_nan() || end > start {
            return self.law(est, ahead, q_ext).into();
        }
        tau
    }

    /// The tick's joint estimates from the measurement: the paper's estimator per joint, or the
    /// Kalman filters (with the stencil beside them for the fallback), or the labelled true
    /// state; then the observer's θ̈ and the lead, if configured.
    fn estimate(&mut self, now_clock: u64, measured: Measurements<'_>) -> [JointEstimate; N] {
        let mut est = [JointEstimate::default(); N];
        match measured {
            Measurements::Encoders(samples) if self.kalmans.is_some() => {
                est = self.kalman_estimate(now_clock, samples);
                if self.detector.is_some() || self.pulse_observer() {
                    // The paper's estimator beside the filter: the fallback's θ̈, measured, so
                    // zero where a rigid contact holds the arm; a momentum observer's rates.
                    for (i, e) in self.estimators.iter_mut().enumerate() {
                        self.pulse_est[i] = e.update(now_clock, &samples[i]);
                        self.stencil_qdd[i] = self.pulse_est[i].qdd_rad_s2;
                    }
                }
            }
            Measurements::Encoders(samples) => {
                for (i, e) in self.estimators.iter_mut().enumerate() {
                    est[i] = e.update(now_clock, &samples[i]);
                }
                self.pulse_est = est;
            }
            Measurements::TrueState(states) => est.copy_from_slice(&states[..N]),
        }
        if self.observers.is_some() {
            let a_m = self.predicted(&est, self.commands.held());
            if let Some(obs) = self.observers.as_mut() {
                for i in 0..N {
                    est[i].qdd_rad_s2 = obs[i].update(a_m[i], est[i].qd_rad_s);
                }
            }
        }
        let lead = self.cfg.control.lead_s;
        if !self.cfg.control.mid_hold && lead > 0.0 {
            for e in est.iter_mut() {
                e.q_rad += e.qd_rad_s * lead + 0.5 * e.qdd_rad_s2 * lead * lead;
                e.qd_rad_s += e.qdd_rad_s2 * lead;
            }
        }
        est
    }

    /// One control tick at counter-clock value `now_clock`, toward the plan `reference(t_s)`.
    pub fn tick(
        &mut self,
        now_clock: u64,
        measured: Measurements<'_>,
        reference: &dyn Fn(f64) -> TaskReference<T>,
    ) -> TickOutput<N, T> {
        self.tick_sensed(now_clock, measured, reference, None)
    }

    /// [`Controller::tick`] with a force sensor's reading at the tip (on the task's axes,
    /// on the arm) as the law's F̂ instead of the estimate — a labelled bound; the recorded
    /// force estimate stays the sensorless one.
    pub fn tick_sensed(
        &mut self,
        now_clock: u64,
        measured: Measurements<'_>,
        reference: &dyn Fn(f64) -> TaskReference<T>,
        force_sensor_n: Option<[f64; T]>,
    ) -> TickOutput<N, T> {
        self.now_clock = now_clock;
        let t_s = now_clock as f64 * self.cfg.control.encoder.clock_s();
        let r = reference(t_s);
        let est = self.estimate(now_clock, measured);
        let qdd = SVector::<f64, N>::from_fn(|i, _| est[i].qdd_rad_s2);
        // The mean torque of the period just ended: for the momentum observers and the
        // held-contact force only (nothing else reads it).
        let needs_acted = self.momentum.is_some()
            || self.detection.is_some()
            || (self.cfg.control.force_window_s.is_some() && self.detector.is_some());
        let acted = match self.last {
            _ if !needs_acted => [0.0; N],
            Some((t_prev, _)) => self.commands.mean_over(t_prev, now_clock),
            None => self.commands.acting_at(now_clock),
        };
        let mut s = self.state_at(&est, &r);
        // (27): the model residual, the generalized external force.
        let acting = SVector::<f64, N>::from(self.commands.acting_at(now_clock));
        let mut q_ext = s.mass_matrix * qdd + s.friction_nm + s.bias_nm - acting;
        if self.cfg.control.adapt_coulomb.is_some() {
            self.adapt_coulomb(&est, &q_ext);
            let qd_c = self.last_qd_c;
            task_law::set_coulomb_sign(&self.cfg.chain, &mut s, &qd_c);
        }
        if self.momentum.is_some() {
            q_ext = self.momentum_update(&est, &s, SVector::from(acted));
        }
        if let Some(b) = self.cfg.control.force_bandwidth {
            let pulse = self.cfg.control.encoder.pulse_rad();
            for i in 0..N {
                let g = b.gain(est[i].qd_rad_s, pulse, self.cfg.control.period_s);
                self.edge_y[i] += g * (q_ext[i] - self.edge_y[i]);
            }
            q_ext = SVector::from(self.edge_y);
        }
        let sensorless = q_ext;
        let detected = self.detect(&est, &s, SVector::from(acted), &sensorless);
        if let Some(f) = force_sensor_n {
            q_ext = s.jacobian.transpose() * SVector::from(f);
        }
        let react = match detected {
            Some((_, _, true)) => self.reaction(&est),
            _ => None,
        };
        let tau: [f64; N] = if let Some(t) = react {
            t
        } else if self.cfg.control.mid_hold {
            let ahead =
                reference(t_s + self.cfg.control.output_delay_s + 0.5 * self.cfg.control.period_s);
            self.law_mid_hold(&est, &ahead, &q_ext)
        } else {
            // The tick's own state: computed once, shared with the law.
            self.law_at(&s, &est, &r, &q_ext).into()
        };
        if let Some(f) = tip_force(&s, &sensorless).filter(|f| f.iter().all(|v| v.is_finite())) {
            for a in 0..T {
                self.last_force[a] = self.force_lp[a].update(f[a]);
            }
        }
        if let (Some(window_s), true) = (self.cfg.control.force_window_s, self.detector.is_some()) {
            if let Some(f) = self
                .held_contact_force(&s, &SVector::from(acted))
                .filter(|f| f.iter().all(|v| v.is_finite()))
            {
                self.window.push_back(f);
                let keep = ((window_s / self.cfg.control.period_s).round() as usize).max(1);
                while self.window.len() > keep {
                    self.window.pop_front();
                }
                let fq = self.window.iter().sum::<SVector<f64, T>>() / self.window.len() as f64;
                let w = self.weight;
                for a in 0..T {
                    self.last_force[a] = w * self.last_force[a] + (1.0 - w) * fq[a];
                }
            }
        }
        let mut tau_cmd = [0.0; N];
        let mut clamped = [false; N];
        for i in 0..N {
            let limit = self.cfg.chain.joints[i].torque_limit_nm;
            tau_cmd[i] = tau[i].clamp(-limit, limit);
            clamped[i] = tau_cmd[i] != tau[i];
            tau_cmd[i] = dac_output_nm(tau_cmd[i], limit, self.cfg.control.dac_bits);
        }
        if self.detector.is_some() {
            // The weight for the next tick, from what this one saw.
            self.weight = self.update_detector(&est, &s, &q_ext, &r);
        }
        self.commands.push(now_clock, tau_cmd);
        self.last = Some((now_clock, est));
        let xd = s.jacobian * s.qd_rad_s;
        let xdd = s.jacobian * qdd + s.jdot_qd;
        TickOutput {
            tau_cmd_nm: tau_cmd,
            clamped,
            estimate: est,
            force_est_n: self.last_force,
            reference: r,
            tip_velocity_m_s: xd.into(),
            tip_acceleration_m_s2: xdd.into(),
            residual_nm: detected.map_or([0.0; N], |d| d.0),
            collision_ratio: detected.map_or(0.0, |d| d.1),
            collision: detected.is_some_and(|d| d.2),
        }
    }
}

/// The tip force of a joint-space force: F = (J Jᵀ)⁻¹ J Q (J⁻ᵀ Q where J is square), on a
/// redundant chain the dynamically consistent F = J̄ᵀ Q (both F itself for Q = Jᵀ F); `None`
/// where the inverse is singular.
fn tip_force<const N: usize, const T: usize>(
    s: &ChainState<N, T>,
    q: &SVector<f64, N>,
) -> Option<SVector<f64, T>> {
    let j = &s.jacobian;
    if N > T {
        return task_law::NullSpace::at(s).map(|ns| ns.jbar.transpose() * q);
    }
    if T > N {
        // Fewer joints than axes (link 2 alone): the least force that makes Q, J (JᵀJ)⁻¹ Q.
        return (j.transpose() * j).try_inverse().map(|inv| j * (inv * q));
    }
    (j * j.transpose()).try_inverse().map(|inv| inv * (j * q))
}

/// The plan's first N coordinates as the joints' references (q0, q̇0, q̈0), for the joint law.
fn joint_reference<const N: usize, const T: usize>(
    r: &TaskReference<T>,
) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
    let pick =
        |v: &SVector<f64, T>| SVector::<f64, N>::from_fn(|i, _| if i < T { v[i] } else { 0.0 });
    (pick(&r.x0), pick(&r.xd0), pick(&r.xdd0))
}
