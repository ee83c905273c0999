//! The force estimate low-passed at a bandwidth the encoder's edge rate can carry: an option
//! of the improved chain (docs/paper.md §9, issue 24).
//!
//! A sensorless force estimate is only as fast as the information the edges bring. A joint
//! turning at φ̇ crosses |φ̇|/Δ pulse boundaries a second (Δ = 2π/pulses); between two edges the
//! estimate can only extrapolate, and when the next edge comes after a long gap its correction
//! arrives all at once. Fed back through inertia shaping (×(Λ/M − 1), 9 at ξ = 10 %), such a
//! correction is a torque step. So each encoder coordinate i of the generalized force estimate
//! (in the motors' coordinates, Aᵀ Q̂ with A = [[1, 0], [1, 1]]) is passed through a first-order
//! low-pass whose bandwidth is a share κ of that joint's edge rate, held between two bounds:
//!
//! ```text
//!   f_i = clamp(κ |φ̇_i| / Δ, f_min, f_max),   g_i = 1 − exp(−2π f_i T),
//!   y_i ← y_i + g_i (x_i − y_i)
//! ```
//!
//! At 0.5 rad/s (an edge every 1.6 ms at 8000 p/r) κ = 0.15 gives 95 Hz, held at f_max; at rest
//! it falls to f_min. An impact on a moving arm is seen at full speed; the slow corrections of a
//! joint creeping an edge every tens of ms are smoothed over as many.

use crate::error::ControllerError;

/// The filter's settings (world file `[estimator]`, `force_edge_share`, `force_min_hz`,
/// `force_max_hz`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeRateBandwidth {
    /// κ: the bandwidth as a share of the joint's edge rate.
    pub share: f64,
    /// The lowest bandwidth, Hz (the filter never goes slower).
    pub min_hz: f64,
    /// The highest bandwidth, Hz.
    pub max_hz: f64,
}

impl EdgeRateBandwidth {
    /// The settings, refused with their key unless κ > 0 and 0 < f_min ≤ f_max < ∞.
    pub fn validate(&self) -> Result<(), ControllerError> {
        crate::error::require_positive("estimator.force_edge_share", self.share)?;
        crate::error::require_positive("estimator.force_min_hz", self.min_hz)?;
        if !(self.max_hz.is_finite() && self.max_hz >= self.min_hz) {
            return Err(ControllerError::Invalid {
                field: "estimator.force_max_hz",
                requirement: "finite and ≥ estimator.force_min_hz",
                value: self.max_hz,
            });
        }
        Ok(())
    }

    /// The bandwidth at a joint's encoder rate `rate_rad_s` for pulses of `pulse_rad`:
    /// κ|φ̇|/Δ between the bounds, Hz.
    pub fn bandwidth_hz(&self, rate_rad_s: f64, pulse_rad: f64) -> f64 {
        (self.share * rate_rad_s.abs() / pulse_rad).clamp(self.min_hz, self.max_hz)
    }

    /// The first-order filter's gain over one period at that bandwidth, 1 − e^{−2π f T}.
    pub fn gain(&self, rate_rad_s: f64, pulse_rad: f64, period_s: f64) -> f64 {
        let f = self.bandwidth_hz(rate_rad_s, pulse_rad);
        1.0 - (-std::f64::consts::TAU * f * period_s).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PULSE: f64 = std::f64::consts::TAU / 8000.0;

    fn filter() -> EdgeRateBandwidth {
        let cfg = EdgeRateBandwidth {
            share: 0.15,
            min_hz: 2.0,
            max_hz: 80.0,
        };
        cfg.validate().unwrap();
        cfg
    }

    /// The bandwidth follows the edge rate between its bounds: κ|φ̇|/Δ.
    #[test]
    fn bandwidth_is_a_share_of_the_edge_rate() {
        let f = filter();
        assert_eq!(f.bandwidth_hz(0.0, PULSE), 2.0);
        assert_eq!(f.bandwidth_hz(10.0, PULSE), 80.0);
        // 0.1 rad/s: 127.3 edges/s, 15 % of it.
        let want = 0.15 * 0.1 / PULSE;
        assert!((f.bandwidth_hz(-0.1, PULSE) - want).abs() < 1e-9);
    }

    /// A step of external torque at a fast joint is followed as a first-order lag at f_max; at
    /// rest, at f_min.
    #[test]
    fn a_step_is_followed_at_the_joint_s_bandwidth() {
        for (rate, hz) in [(5.0, 80.0), (0.0, 2.0)] {
            let f = filter();
            let mut y = 0.0;
            for _ in 0..10 {
                y += f.gain(rate, PULSE, 0.002) * (1.0 - y);
            }
            let want = 1.0 - (-std::f64::consts::TAU * hz * 0.002 * 10.0).exp();
            assert!((y - want).abs() < 1e-12, "{rate} rad/s: {y} vs {want}");
        }
    }

    #[test]
    fn rejects_impossible_settings() {
        let bad = EdgeRateBandwidth {
            share: 0.15,
            min_hz: 5.0,
            max_hz: 2.0,
        };
        assert!(bad.validate().is_err());
    }
}
