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
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// The pulse-interval rates while the arm is slow, the chain's own estimate while it is
    /// fast: every joint's rate is w q̇_PI + (1 − w) q̂̇ with w = (hi − s) / (hi − lo) clamped to
    /// [0, 1] on the arm's speed s = max_j |q̂̇_j|. Each where it is good: one clock count in a
    /// pulse interval is a relative error of |q̇| t_clock / Δ (2 % at 1 rad/s on the Panda's
    /// 131072 pulses and 1 MHz clock; M q̇ is off by a share of that and r by K_O times it),
    /// while the Kalman filter's q̂̇ errs where the arm starts, stops and reverses slowly
    /// (issue 39, measured on panda-detection: largest |r_i| with the arm below 0.25 rad/s,
    /// 4.4 N·m on joint 1 from the filter, 1.3 N·m from the pulse intervals). A blend on each
    /// joint's own rate instead measured worse (5.0 N·m on joint 1 with the arm at 0.5–0.75
    /// rad/s: the pulse interval at a fast reversal lags by about half the edges' spacing).
    Blend {
        /// Below this rate the pulse interval's alone, rad/s.
        lo_rad_s: f64,
        /// Above it the estimate's alone, rad/s.
        hi_rad_s: f64,
    },
}

impl ObserverVelocity {
    /// The pulse-interval rate's weight w at the arm's speed `qd_est` (1 for
    /// [`ObserverVelocity::PulseInterval`], 0 for [`ObserverVelocity::Estimate`]).
    pub fn pulse_weight(&self, qd_est: f64) -> f64 {
        match *self {
            ObserverVelocity::Estimate => 0.0,
            ObserverVelocity::PulseInterval => 1.0,
            ObserverVelocity::Blend { lo_rad_s, hi_rad_s } => {
                if hi_rad_s <= lo_rad_s {
                    return if qd_est.abs() < hi_rad_s { 1.0 } else { 0.0 };
                }
                ((hi_rad_s - qd_est.abs()) / (hi_rad_s - lo_rad_s)).clamp(0.0, 1.0)
            }
        }
    }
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
    /// `Some`: thresholds scheduled on the arm's speed ([`SpeedSchedule`]) in place of
    /// `thresholds_nm`.
    pub schedule: Option<SpeedSchedule>,
}

/// Thresholds scheduled on the arm's speed (issue 39): a residual's floor depends on how fast
/// the arm moves — the pulse interval's clock count is a relative error growing with the rate,
/// the Kalman filter errs where the arm starts and stops — so a threshold calibrated over all
/// motion sits on the fastest motion's floor. The speed is s = max over the last
/// `window_ticks` ticks of max_j |q̂̇_j| (the estimate's; the window holds the threshold up
/// through the floor's own lag after a fast stretch); band b holds s ≤ `upper_rad_s[b]`, the
/// last band every s above them.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedSchedule {
    /// Each band's upper speed, rad/s, ascending.
    pub upper_rad_s: Vec<f64>,
    /// r_th per band (one more than `upper_rad_s`), per joint, N·m.
    pub thresholds_nm: Vec<Vec<f64>>,
    /// The speed's window, ticks (at least 1).
    pub window_ticks: usize,
}

impl SpeedSchedule {
    /// The band of speed `s`.
    pub fn band(&self, s: f64) -> usize {
        self.upper_rad_s.partition_point(|&u| u < s)
    }
}

/// The detector's state.
#[derive(Clone, Debug)]
pub struct CollisionDetector {
    cfg: CollisionConfig,
    detected_clock: Option<u64>,
    recent: VecDeque<f64>,
    speeds: VecDeque<f64>,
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
        if let Some(sc) = &cfg.schedule {
            if sc.thresholds_nm.len() != sc.upper_rad_s.len() + 1
                || sc.thresholds_nm.iter().any(|t| t.len() != joints)
            {
                return Err(ControllerError::Invalid {
                    field: "collision schedule thresholds_nm",
                    requirement: "one row per band (one more than the bands' upper speeds), one value per joint",
                    value: sc.thresholds_nm.len() as f64,
                });
            }
            for t in sc.thresholds_nm.iter().flatten() {
                crate::error::require_positive("collision schedule thresholds_nm", *t)?;
            }
            if sc
                .upper_rad_s
                .windows(2)
                .any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
                || sc.upper_rad_s.iter().any(|u| !(u.is_finite() && *u >= 0.0))
            {
                return Err(ControllerError::Invalid {
                    field: "collision schedule upper_rad_s",
                    requirement: "finite, ≥ 0 and ascending",
                    value: sc.upper_rad_s.first().copied().unwrap_or(f64::NAN),
                });
            }
        }
        Ok(Self {
            speeds: VecDeque::new(),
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

    /// One tick at `now_clock` with the residual `r` (one per joint) and the arm's speed
    /// `speed_rad_s` = max_j |q̂̇_j| (read only with a [`SpeedSchedule`]): ρ now, and whether a
    /// collision is declared (latched).
    pub fn update(&mut self, now_clock: u64, r: &[f64], speed_rad_s: f64) -> (f64, bool) {
        self.ticks += 1;
        let armed = self.ticks > self.cfg.arm_after_ticks;
        let thresholds: &[f64] = match &self.cfg.schedule {
            Some(sc) => {
                if self.speeds.len() == sc.window_ticks.max(1) {
                    self.speeds.pop_front();
                }
                self.speeds.push_back(speed_rad_s);
                let s = self.speeds.iter().copied().fold(0.0, f64::max);
                &sc.thresholds_nm[sc.band(s)]
            }
            None => &self.cfg.thresholds_nm,
        };
        let ratio = if armed {
            r.iter()
                .zip(thresholds)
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

/// Isolation (Haddadin et al. 2017, §V): a force on link k acts on the joints that move link k,
/// Q_ext = J_kᵀ F with J_k's columns past joint k zero, so the outermost joint whose residual
/// stands out marks the link struck. Returns that joint's index in the chain (the contact is on
/// the link it turns or on one further out that no later joint feels), the outermost i with
/// |r_i| > `share` r_th,i; None when no joint stands out.
pub fn isolate(r: &[f64], thresholds_nm: &[f64], share: f64) -> Option<usize> {
    r.iter()
        .zip(thresholds_nm)
        .rposition(|(x, t)| x.abs() > share * t)
}

#[cfg(test)]
mod isolation_tests {
    use super::isolate;

    /// The outermost joint above its share of the threshold is the one named; below every
    /// share nothing is.
    #[test]
    fn the_outermost_joint_that_stands_out_is_named() {
        let th = [1.0, 1.0, 1.0, 1.0];
        assert_eq!(isolate(&[3.0, -2.0, 0.1, 0.2], &th, 0.5), Some(1));
        assert_eq!(isolate(&[3.0, -2.0, 0.1, -0.6], &th, 0.5), Some(3));
        assert_eq!(isolate(&[0.3, 0.2, 0.1, 0.2], &th, 0.5), None);
    }
}

#[cfg(test)]
mod schedule_tests {
    use super::*;

    fn config(schedule: Option<SpeedSchedule>) -> CollisionConfig {
        CollisionConfig {
            residual: Residual::Model,
            thresholds_nm: vec![1.0, 1.0],
            reaction: None,
            window_ticks: 1,
            arm_after_ticks: 0,
            schedule,
        }
    }

    fn detector(schedule: Option<SpeedSchedule>) -> CollisionDetector {
        CollisionDetector::new(config(schedule), 2).expect("valid")
    }

    /// A scheduled detector compares the residual with its speed band's thresholds, the band
    /// chosen on the largest speed over its window: a residual within the fast band's
    /// threshold but above the slow band's alarms only once the window has forgotten the fast
    /// stretch.
    #[test]
    fn the_thresholds_follow_the_windowed_speed() {
        let sc = SpeedSchedule {
            upper_rad_s: vec![0.5],
            thresholds_nm: vec![vec![1.0, 1.0], vec![4.0, 4.0]],
            window_ticks: 3,
        };
        assert_eq!(sc.band(0.5), 0);
        assert_eq!(sc.band(0.51), 1);
        let mut d = detector(Some(sc));
        let r = [2.0, 0.0];
        assert_eq!(d.update(1, &r, 1.0), (0.5, false));
        // Slow again, but the window still holds the fast tick.
        assert_eq!(d.update(2, &r, 0.1), (0.5, false));
        assert_eq!(d.update(3, &r, 0.1), (0.5, false));
        // The fast tick has left the window: the slow band's threshold, an alarm.
        assert_eq!(d.update(4, &r, 0.1), (2.0, true));
        // Without a schedule the one set of thresholds at any speed.
        let mut plain = detector(None);
        assert_eq!(plain.update(1, &r, 5.0), (2.0, true));
    }

    /// A schedule whose rows do not match its bands or joints is refused by name.
    #[test]
    fn a_malformed_schedule_is_refused() {
        let bad = SpeedSchedule {
            upper_rad_s: vec![0.5, 1.0],
            thresholds_nm: vec![vec![1.0, 1.0], vec![4.0, 4.0]],
            window_ticks: 3,
        };
        let err = CollisionDetector::new(config(Some(bad)), 2).expect_err("refused");
        assert!(err.to_string().contains("schedule"), "{err}");
    }

    /// The blend gives the pulse-interval rates all the weight while the arm is slower than
    /// lo, none above hi, and falls linearly between.
    #[test]
    fn the_blend_weighs_by_the_arms_speed() {
        let v = ObserverVelocity::Blend {
            lo_rad_s: 0.25,
            hi_rad_s: 0.5,
        };
        assert_eq!(v.pulse_weight(0.1), 1.0);
        assert_eq!(v.pulse_weight(-0.25), 1.0);
        assert!((v.pulse_weight(0.375) - 0.5).abs() < 1e-12);
        assert_eq!(v.pulse_weight(0.6), 0.0);
        assert_eq!(ObserverVelocity::Estimate.pulse_weight(0.0), 0.0);
        assert_eq!(ObserverVelocity::PulseInterval.pulse_weight(9.0), 1.0);
    }
}
