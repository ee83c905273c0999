//! A model-based acceleration observer: an option beyond the paper's four-point differential.
//!
//! docs/paper.md §5: the four-point stencil and its low-pass delay θ̈ by several milliseconds, and the
//! law feeds that lag back through (I − JᵀMJ) θ̈ — the smaller the target inertia, the more of
//! the assigned damping it eats. The controller knows the torque it has been holding, so most of
//! the acceleration need not be differentiated at all: the model predicts it.
//!
//!   θ̈ = a_m + d,   a_m = I(θ̂)⁻¹ (Q_held − Dv θ̂̇ − C(θ̂, θ̂̇))                    (from (1))
//!
//! a_m is what the model says the held torque does; d is all the model does not know — the
//! external force I⁻¹JᵀFe, model error, friction the Coulomb term misses — taken as a slowly
//! varying disturbance. Per joint (absolute coordinates), a two-state observer runs on the
//! pulse-interval velocity ω_m at the control period T:
//!
//!   predict  ω⁻ = ω̂ + T (a_m + d̂)
//!   correct  e = ω_m − ω⁻,   ω̂ = ω⁻ + l1 e,   d̂ = d̂ + l2 e / T
//!
//! with l1 = 1 − p², l2 = (1 − p)², p = exp(−2π f_o T), which puts both poles of the estimation
//! error at p (f_o, the observer bandwidth, in the world file). The estimate handed to the law is
//! θ̈̂ = a_m + d̂: only the disturbance part lags, and in free space it is nearly zero. The residual
//! force estimate of [`crate::controller`] then reads J⁻ᵀ I d̂ — a disturbance observer.

use crate::error::ControllerError;

/// Observer on one joint's velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelObserver {
    l1: f64,
    l2: f64,
    period_s: f64,
    omega: Option<f64>,
    dist: f64,
}

impl AccelObserver {
    /// The observer of bandwidth `bandwidth_hz` at control period `period_s`.
    pub fn new(bandwidth_hz: f64, period_s: f64) -> Result<Self, ControllerError> {
        crate::error::require_positive("estimator.observer_hz", bandwidth_hz)?;
        crate::error::require_positive("control period_s", period_s)?;
        let p = (-std::f64::consts::TAU * bandwidth_hz * period_s).exp();
        Ok(Self {
            l1: 1.0 - p * p,
            l2: (1.0 - p) * (1.0 - p),
            period_s,
            omega: None,
            dist: 0.0,
        })
    }

    /// One tick: `model_accel` is a_m for the torque held over the period that just ended,
    /// `omega_meas` the velocity estimate from pulse times. Returns θ̈̂ = a_m + d̂.
    pub fn update(&mut self, model_accel: f64, omega_meas: f64) -> f64 {
        let t = self.period_s;
        let omega = match self.omega {
            None => omega_meas,
            Some(w) => {
                let predicted = w + t * (model_accel + self.dist);
                let e = omega_meas - predicted;
                self.dist += self.l2 * e / t;
                predicted + self.l1 * e
            }
        };
        self.omega = Some(omega);
        model_accel + self.dist
    }

    /// The disturbance estimate d̂ (rad/s²).
    pub fn disturbance(&self) -> f64 {
        self.dist
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant unknown acceleration on top of a known one is found, and the error settles at
    /// the rate the poles say: after n ticks it has shrunk like (1 + n(1−p)) pⁿ.
    #[test]
    fn finds_a_constant_disturbance() {
        let (t, fo) = (0.002, 20.0);
        let mut o = AccelObserver::new(fo, t).unwrap();
        let (a_known, d_true) = (3.0, -1.5);
        let mut w = 0.0;
        let mut last = 0.0;
        for _ in 0..200 {
            w += t * (a_known + d_true);
            last = o.update(a_known, w);
        }
        assert!((last - (a_known + d_true)).abs() < 1e-6, "{last}");
        assert!((o.disturbance() - d_true).abs() < 1e-6);
    }

    /// With a perfect model and no disturbance the estimate is the model's at once: no lag.
    #[test]
    fn no_lag_when_the_model_is_right() {
        let t = 0.002;
        let mut o = AccelObserver::new(10.0, t).unwrap();
        let mut w = 0.0;
        for k in 0..100 {
            // a is the acceleration over the period that ends at this tick.
            let a = (k as f64 * 0.1).sin() * 5.0;
            w += t * a;
            let est = o.update(a, w);
            assert!((est - a).abs() < 1e-9, "tick {k}: {est} vs {a}");
        }
    }

    #[test]
    fn rejects_impossible_bandwidth() {
        assert!(AccelObserver::new(0.0, 0.002).is_err());
        assert!(AccelObserver::new(f64::NAN, 0.002).is_err());
    }
}
