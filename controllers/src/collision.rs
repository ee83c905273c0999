//! Collision detection from motor torques and encoders alone (issue 28): a joint-space residual
//! against a threshold per joint, what a torque-controlled cobot stops on with no skin or force
//! sensor (Haddadin, De Luca & Albu-Schäffer, "Robot collisions: a survey on detection,
//! isolation, and identification", IEEE T-RO 2017, §IV).
//!
//! The residual r ≈ Q_ext is one of two:
//!
//! - [`Residual::Model`], the paper's: its model residual (27) Q̂_ext = M q̈ + D q̇ + Cf s(q̇) + h −
//!   τ on the chain's own estimate — the four-point stencil's θ̈ from pulse intervals on the
//!   paper's chain, the Kalman filter's on the improved one;
//! - [`Residual::Momentum`], the generalized-momentum observer ([`crate::momentum`]): no
//!   acceleration, a first-order lag of bandwidth f_O on Q_ext (De Luca & Mattone 2005).
//!
//! A collision is declared at the first tick with |r_i| > r_th,i on any joint i once the
//! detector is armed (`arm_after_ticks` from the start: before the first commands act the
//! residual is the whole gravity torque), and stays declared (latched, as a cobot's protective
//! stop). With a [`Reaction`], from the next tick on
//! the law gives way to it. Each tick also gives the detection ratio ρ = max_i |r_i| / r_th,i and
//! its peak over the last `window` ticks — what the threshold curve (delay against false
//! alarms over a scale of the thresholds) is drawn from: an alarm at scale s is a tick with
//! ρ > s.

use crate::error::ControllerError;
use std::collections::VecDeque;

/// Which residual is compared with the thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Residual {
    /// The chain's model residual (27) on its own estimate.
    Model,
    /// The generalized-momentum observer of bandwidth `hz`.
    Momentum {
        /// f_O, Hz.
        hz: f64,
        /// The joint rates its momentum p = M q̇ is built on.
        velocity: ObserverVelocity,
    },
}

/// The joint rates a momentum observer is fed (issue 39).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserverVelocity {
    /// The chain's own estimate: the paper chain's pulse-interval rate, the improved chain's
    /// edge Kalman filter's.
    Estimate,
    /// The pulse-interval rate of the paper's estimator (the last pulse's length) on either
    /// chain: on the improved chain, run beside its Kalman filter. The Kalman filter's q̇ jumps
    /// where a joint reverses (its model's Coulomb sign flips with the estimate), and a jump in
    /// q̇ is a jump in M q̇, so the observer's residual spikes there; the pulse-interval rate
    /// reads the edges alone.
    PulseInterval,
}

/// What the arm does once a collision is declared.
#[derive(Clone, Debug, PartialEq)]
pub enum Reaction {
    /// Gravity compensation with joint damping: τ = g(q) − D_r q̇ (the model's gravity, the
    /// estimate's q̇), which lets the arm yield to the obstacle and come to rest.
    GravityDamping {
        /// D_r per joint, N·m·s/rad.
        damping_nms_rad: Vec<f64>,
    },
}

/// The detector's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionConfig {
    /// The residual compared.
    pub residual: Residual,
    /// r_th per joint, N·m.
    pub thresholds_nm: Vec<f64>,
    /// `Some`: what the arm does once a collision is declared; None: it keeps its law (the
    /// detection is only reported).
    pub reaction: Option<Reaction>,
    /// The ticks the reported peak ratio is taken over (at least 1).
    pub window_ticks: usize,
    /// Ticks from the start before the detector is armed: until the first commands have acted
    /// the residual is the whole gravity torque (ρ is reported as 0 before).
    pub arm_after_ticks: u64,
}

/// The detector's state.
#[derive(Clone, Debug)]
pub struct CollisionDetector {
    cfg: CollisionConfig,
    detected_clock: Option<u64>,
    recent: VecDeque<f64>,
    ticks: u64,
}

impl CollisionDetector {
    /// The detector for `joints` joints; refused where a threshold is not finite and > 0 or
    /// their count differs from the joints'.
    pub fn new(cfg: CollisionConfig, joints: usize) -> Result<Self, ControllerError> {
        if cfg.thresholds_nm.len() != joints {
            return Err(ControllerError::Invalid {
                field: "collision thresholds_nm",
                requirement: "one per joint",
                value: cfg.thresholds_nm.len() as f64,
            });
        }
        for &t in &cfg.thresholds_nm {
            crate::error::require_positive("collision thresholds_nm", t)?;
        }
        if let Residual::Momentum { hz, .. } = cfg.residual {
            crate::error::require_positive("collision momentum_hz", hz)?;
        }
        Ok(Self {
            recent: VecDeque::with_capacity(cfg.window_ticks.max(1)),
            cfg,
            detected_clock: None,
            ticks: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &CollisionConfig {
        &self.cfg
    }

    /// One tick at `now_clock` with the residual `r` (one per joint): ρ now, and whether a
    /// collision is declared (latched).
    pub fn update(&mut self, now_clock: u64, r: &[f64]) -> (f64, bool) {
        self.ticks += 1;
        let armed = self.ticks > self.cfg.arm_after_ticks;
        let ratio = if armed {
            r.iter()
                .zip(&self.cfg.thresholds_nm)
                .map(|(x, t)| x.abs() / t)
                .fold(0.0, f64::max)
        } else {
            0.0
        };
        if self.recent.len() == self.cfg.window_ticks.max(1) {
            self.recent.pop_front();
        }
        self.recent.push_back(ratio);
        if self.detected_clock.is_none() && ratio > 1.0 {
            self.detected_clock = Some(now_clock);
        }
        (ratio, self.detected_clock.is_some())
    }

    /// The largest ρ over the last `window_ticks` ticks.
    pub fn window_peak(&self) -> f64 {
        self.recent.iter().copied().fold(0.0, f64::max)
    }

    /// The counter-clock value of the tick that declared the collision.
    pub fn detected_clock(&self) -> Option<u64> {
        self.detected_clock
    }
}
