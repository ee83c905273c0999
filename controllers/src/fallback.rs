//! The improved chain's fallback to the paper's law in a held contact (issue 24).
//!
//! Inertia shaping by F̂ closes a force loop of gain Λ_n/M_n − 1 around whatever the tip
//! touches. On a rigid contact it is stable only while M_n > Λ_n/2 — at any period, for any
//! delay, with a force sensor too (docs/results.md, `limit_rigid.png`). The paper's law does
//! not need F̂: on a rigid contact its measured θ̈ is zero and it presses with K(X0 − X), as the
//! target does. In free space at small ξ the roles turn: the paper's law loses its damping to
//! the θ̈ lag, inertia shaping does not. So the improved chain uses inertia shaping in free
//! space and compliant contact, and the paper's law (on the stencil's θ̈, which a rigid contact
//! holds at zero) while a contact holds the arm. The weight w ∈ [0, 1] of the force law blends
//! the two: Q = w Q_force + (1 − w) Q_paper — one weight for both axes, since on a rigid
//! contact the tangential force loop is unstable too (measured on `surface`: inertia shaping
//! along y alone, the paper's law along z, still chatters), coupled through Λ.
//!
//! **Contact, from the controller's own data.** At rest a contact force below the joints'
//! break-away is indistinguishable from friction (both are a torque that holds a joint still),
//! so the detector asks for more than that:
//!
//! - **held beyond friction**: a joint's filter has found it *held* (no edge, and the model's
//!   prediction pushing the angle out of its pulse cell: `kalman::EdgeKalman::held`) for
//!   `hold_s`, and the torque that holds it, |(I_φ (a_m + d̂))_i|, exceeds the model's Cf_i —
//!   more than the joint's own friction could give; or
//! - **quasi-static force balance**: the force estimate exceeds `entry_n` and balances the
//!   target's own spring and damper, |F̂ − K(X − X0) − B(Ẋ − Ẋ0)| < 0.3 |F̂| (all averaged over
//!   `release_s`), for `hold_s`: by M Ẍ = F − B Ẋ − K X the tip does not accelerate although a
//!   force acts on it.
//!
//! It is released once no joint has been held for `release_s` and the averaged |F̂| is under
//! max(`release_n`, half the spring's force) — the tip moves, and what held it is gone (a tip
//! that lifts off far from X0 still feels the spring, but no longer balances it).
//!
//! The weight falls to 0 within `ramp_s`/5 of a detection and rises over `ramp_s` after a
//! release. Forces are at the tip in N (for link 2 alone, at its end).
//!
//! **The start.** The detector starts held (weight 0): the controller starts in the paper's
//! law and hands over to inertia shaping once the arm has moved free for `release_s`. Before
//! its first edges the filter knows the arm's rate only from the model, and a force estimate
//! made of that start-up error, returned ×(Λ/M − 1) by inertia shaping, doubled the start-up
//! torque (measured on `collision`: 6.46 N·m at 66 ms with the model's Cf 1 % low, where the
//! paper's chain holds the arm with 4.27).

use crate::error::ControllerError;

/// The fallback's settings (world file `[controller.fallback]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactFallback {
    /// How long the joints must be held before a contact is declared, s.
    pub hold_s: f64,
    /// The force estimate above which a held arm is in contact, N.
    pub entry_n: f64,
    /// How long no joint may be held before the contact ends, s; also the averaging time of the
    /// force balance.
    pub release_s: f64,
    /// The averaged force below which a contact may end, N (or half the spring's, if larger).
    pub release_n: f64,
    /// The force law's weight rises over this after a release, s (and falls within a fifth of it).
    pub ramp_s: f64,
}

impl ContactFallback {
    /// The world file's defaults (docs/worlds.md gives each one's reason).
    pub const DEFAULT: Self = Self {
        hold_s: 0.05,
        entry_n: 0.1,
        release_s: 0.05,
        release_n: 0.05,
        ramp_s: 0.1,
    };

    /// Refuses non-positive settings, naming the key.
    pub fn check(&self) -> Result<(), ControllerError> {
        crate::error::require_positive("controller.fallback.hold_s", self.hold_s)?;
        crate::error::require_positive("controller.fallback.entry_n", self.entry_n)?;
        crate::error::require_positive("controller.fallback.release_s", self.release_s)?;
        crate::error::require_positive("controller.fallback.release_n", self.release_n)?;
        crate::error::require_positive("controller.fallback.ramp_s", self.ramp_s)?;
        Ok(())
    }
}

/// The most joints the detector watches (a 7-joint cobot's).
pub const MAX_JOINTS: usize = 7;

/// What the detector is told at each tick: per joint (the first `joints` entries) and per task
/// axis (up to three; the unused ones zero).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactInputs {
    /// Per encoder coordinate: the filter found the joint held.
    pub held: [bool; MAX_JOINTS],
    /// Per encoder coordinate: the torque that holds it, |(I_φ (a_m + d̂))_i|, N·m.
    pub hold_torque_nm: [f64; MAX_JOINTS],
    /// The model's Coulomb friction per joint, N·m.
    pub coulomb_nm: [f64; MAX_JOINTS],
    /// The force estimate at the tip, N.
    pub force_n: [f64; 3],
    /// The target's spring and damper force at the tip, K(X − X0) + B(Ẋ − Ẋ0), N.
    pub spring_n: [f64; 3],
}

/// The detector's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactDetector {
    cfg: ContactFallback,
    period_s: f64,
    joints: usize,
    held_s: [f64; MAX_JOINTS],
    free_s: f64,
    static_s: f64,
    force_lp: f64,
    spring_lp: f64,
    mismatch_lp: f64,
    in_contact: bool,
    weight: f64,
}

impl ContactDetector {
    /// The detector at control period `period_s` for `joints` joints (1 to [`MAX_JOINTS`]).
    pub fn new(
        cfg: ContactFallback,
        period_s: f64,
        joints: usize,
    ) -> Result<Self, ControllerError> {
        cfg.check()?;
        if joints == 0 || joints > MAX_JOINTS {
            return Err(ControllerError::Invalid {
                field: "controller.fallback",
                requirement: "an arm of 1 to 7 joints",
                value: joints as f64,
            });
        }
        Ok(Self {
            cfg,
            period_s,
            joints,
            held_s: [0.0; MAX_JOINTS],
            free_s: 0.0,
            static_s: 0.0,
            force_lp: 0.0,
            spring_lp: 0.0,
            mismatch_lp: 0.0,
            in_contact: true,
            weight: 0.0,
        })
    }

    /// Whether a contact is declared now.
    pub fn in_contact(&self) -> bool {
        self.in_contact
    }

    /// The force law's weight w (1: inertia shaping, 0: the paper's law).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// One tick; returns the weight.
    pub fn update(&mut self, x: &ContactInputs) -> f64 {
        let (t, c) = (self.period_s, self.cfg);
        let mut beyond = false;
        let mut any_held = false;
        for i in 0..self.joints {
            if x.held[i] {
                self.held_s[i] += t;
                any_held = true;
                beyond |= self.held_s[i] >= c.hold_s && x.hold_torque_nm[i] > x.coulomb_nm[i];
            } else {
                self.held_s[i] = 0.0;
            }
        }
        self.free_s = if any_held { 0.0 } else { self.free_s + t };
        // hypot(v, 0) is |v| exactly: a planar arm's third axis leaves its norms as they were.
        let norm = |v: [f64; 3]| v[0].hypot(v[1]).hypot(v[2]);
        let a = 1.0 - (-t / c.release_s).exp();
        let mismatch = [0, 1, 2].map(|i| x.force_n[i] - x.spring_n[i]);
        self.force_lp += a * (norm(x.force_n) - self.force_lp);
        self.spring_lp += a * (norm(x.spring_n) - self.spring_lp);
        self.mismatch_lp += a * (norm(mismatch) - self.mismatch_lp);
        let balanced = self.force_lp > c.entry_n && self.mismatch_lp < 0.3 * self.force_lp;
        self.static_s = if balanced { self.static_s + t } else { 0.0 };
        if beyond || self.static_s >= c.hold_s {
            self.in_contact = true;
        } else if self.in_contact
            && self.free_s >= c.release_s
            && self.force_lp < c.release_n.max(0.5 * self.spring_lp)
        {
            self.in_contact = false;
        }
        let step = t / c.ramp_s;
        self.weight = if self.in_contact {
            (self.weight - 5.0 * step).max(0.0)
        } else {
            (self.weight + step).min(1.0)
        };
        self.weight
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A detector past its start: released by free motion, weight back at 1.
    fn detector() -> ContactDetector {
        let mut d = ContactDetector::new(ContactFallback::DEFAULT, 0.002, 2).unwrap();
        for _ in 0..100 {
            d.update(&inputs(false, 0.0, 0.0, 0.0));
        }
        assert_eq!(d.weight(), 1.0);
        d
    }

    fn inputs(held: bool, hold_nm: f64, force: f64, spring: f64) -> ContactInputs {
        let mut x = ContactInputs {
            force_n: [0.0, force, 0.0],
            spring_n: [0.0, spring, 0.0],
            ..Default::default()
        };
        (x.held[0], x.hold_torque_nm[0]) = (held, hold_nm);
        (x.coulomb_nm[0], x.coulomb_nm[1]) = (0.5, 0.003);
        x
    }

    /// Held within friction — a joint at rest — is no contact; held beyond it for hold_s is.
    #[test]
    fn friction_at_rest_is_not_a_contact_a_push_beyond_it_is() {
        let mut d = detector();
        for _ in 0..200 {
            d.update(&inputs(true, 0.4, 0.0, 0.0));
        }
        assert!(!d.in_contact());
        assert_eq!(d.weight(), 1.0);
        let mut d = detector();
        for k in 0..200 {
            d.update(&inputs(true, 0.8, 0.0, 0.0));
            // Not before hold_s (25 ticks).
            if k < 23 {
                assert!(!d.in_contact(), "tick {k}");
            }
        }
        assert!(d.in_contact());
        assert_eq!(d.weight(), 0.0);
    }

    /// A force that balances the spring while the tip moves is a contact; a force the spring
    /// does not balance (an impact: the tip decelerates) is not; once the force is gone for
    /// release_s it is released and the weight comes back over ramp_s.
    #[test]
    fn a_balanced_force_is_a_contact_an_unbalanced_one_is_not() {
        let mut d = detector();
        for _ in 0..100 {
            d.update(&inputs(false, 0.0, 4.0, 0.5));
        }
        assert!(!d.in_contact(), "an impact");
        // The averages forget the impact over a few release_s, then hold_s of balance.
        for _ in 0..200 {
            d.update(&inputs(false, 0.0, 0.19, 0.19));
        }
        assert!(d.in_contact(), "a press");
        // Lifted off 2 cm from X0: the spring still pulls, nothing balances it.
        for _ in 0..200 {
            d.update(&inputs(false, 0.0, 0.0, 0.19));
        }
        assert!(!d.in_contact());
        assert_eq!(d.weight(), 1.0);
    }

    /// The controller starts in the paper's law (held, weight 0): it hands over to inertia
    /// shaping once the arm has moved free for release_s, over ramp_s.
    #[test]
    fn it_starts_held_and_hands_over_after_free_motion() {
        let mut d = ContactDetector::new(ContactFallback::DEFAULT, 0.002, 2).unwrap();
        assert!(d.in_contact());
        assert_eq!(d.weight(), 0.0);
        let mut released_at = None;
        for k in 0..200 {
            d.update(&inputs(false, 0.0, 0.0, 0.0));
            if released_at.is_none() && !d.in_contact() {
                released_at = Some(k);
            }
        }
        // release_s = 25 ticks of free motion, then ramp_s = 50 ticks to full weight.
        assert_eq!(released_at, Some(24));
        assert_eq!(d.weight(), 1.0);
    }
}
