//! The generalized-momentum observer of the external force (De Luca et al.), an estimator
//! beyond the paper's residual (docs/paper.md §9). It needs no acceleration.
//!
//! With p = I(θ) θ̇ the generalized momentum, model (1) gives
//!
//! ```text
//!   ṗ = Q + İ(θ, θ̇) θ̇ − Dv θ̇ − c(θ, θ̇) − g(θ) − f(θ̇) + Q_ext
//! ```
//!
//! (c the Coriolis/centrifugal vector of the model, so İθ̇ − c is De Luca's Cᵀ(θ, θ̇)θ̇). The
//! observer is
//!
//! ```text
//!   r = K_O ( p − p(0) − ∫₀ᵗ ( Q + İθ̇ − Dv θ̇ − c − g − f + r ) dt ),
//! ```
//!
//! so that ṙ = K_O (Q_ext − r): r is Q_ext = Jᵀ F̂ passed through a first-order lag of
//! bandwidth K_O (rad/s; the world file gives f_O = K_O / 2π). Discretized at the control
//! period T — r_k = r_{k−1} + g (Q̄_ext − r_{k−1}) — with the gain g = 1 − e^{−K_O T} in place of
//! K_O T, so that the pole is e^{−K_O T} at any period (K_O T itself would put it at 1 − K_O T,
//! past −1 — unstable — once K_O T > 2, e.g. 80 Hz at 5 ms); the integral of the
//! state-dependent terms by the trapezoid, Q being the torque that acted over the period
//! (known to the controller: its commands and its output delay), the velocity the estimator's,
//! and İθ̇ by a forward difference of I along θ̇.

use crate::error::ControllerError;
use nalgebra::SVector;

/// The observer's recursion for N joints, given each tick's momentum p and model part
/// ṗ_model = Ṁq̇ − D q̇ − c − g − f of ṗ: what every arm's observer shares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MomentumCore<const N: usize> {
    gain_per_s: f64,
    period_s: f64,
    p0: Option<SVector<f64, N>>,
    integral: SVector<f64, N>,
    r: SVector<f64, N>,
    /// The model's part of ṗ at the previous tick (for the trapezoid).
    prev_model: SVector<f64, N>,
}

impl<const N: usize> MomentumCore<N> {
    /// The observer of bandwidth `bandwidth_hz` (K_O = 2π f_O) at control period `period_s`.
    pub fn new(bandwidth_hz: f64, period_s: f64) -> Result<Self, ControllerError> {
        crate::error::require_positive("estimator.momentum_hz", bandwidth_hz)?;
        crate::error::require_positive("control period_s", period_s)?;
        let pole = (-std::f64::consts::TAU * bandwidth_hz * period_s).exp();
        Ok(Self {
            gain_per_s: (1.0 - pole) / period_s,
            period_s,
            p0: None,
            integral: SVector::zeros(),
            r: SVector::zeros(),
            prev_model: SVector::zeros(),
        })
    }

    /// One tick: the momentum `p` and the model's part of ṗ now, and the generalized force
    /// `q_acted` that acted over the period that just ended. Returns r ≈ Q_ext.
    pub fn update(
        &mut self,
        p: SVector<f64, N>,
        model_part: SVector<f64, N>,
        q_acted: SVector<f64, N>,
    ) -> SVector<f64, N> {
        let prev_model = std::mem::replace(&mut self.prev_model, model_part);
        let Some(p0) = self.p0 else {
            self.p0 = Some(p);
            return self.r;
        };
        // The held torque is constant over the period; the state-dependent part by the
        // trapezoid between the two ticks.
        let rhs = q_acted + (prev_model + model_part) * 0.5;
        self.integral += (rhs + self.r) * self.period_s;
        self.r = (p - p0 - self.integral) * self.gain_per_s;
        self.r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ArmModel;

    /// Link 2 alone driven by a known torque plus an unknown constant 0.3 N·m: integrated
    /// finely, the observer's output rises to 0.3 N·m as 1 − e^{−K_O T k}.
    #[test]
    fn a_step_of_external_torque_is_seen_as_a_first_order_lag() {
        // Coulomb friction off: a chattering sign would need a finer plant than this one.
        let mut model = ArmModel::paper();
        model.link2.coulomb_nm = 0.0;
        let a = model.link2;
        let (dt, t_ctrl) = (1e-5, 0.001);
        let mut obs = MomentumCore::<1>::new(10.0, t_ctrl).unwrap();
        let (mut q, mut qd) = (0.1, 0.0);
        let steps = (t_ctrl / dt).round() as usize;
        let tau_ext = 0.3;
        let (mut r, mut tau) = (0.0, 0.0);
        for k in 0..300 {
            // The plant over the period just ended, under the torque held over it.
            if k > 0 {
                for _ in 0..steps {
                    let acc = (tau + tau_ext - a.viscous_nms_rad * qd - model.c_terms_1dof(q, qd))
                        / a.inertia_kgm2;
                    qd += acc * dt;
                    q += qd * dt;
                }
            }
            // p = I θ̇, and ṗ's model part −Dv θ̇ − C(θ, θ̇) (link 2 alone: no İ).
            let p = SVector::from([a.inertia_kgm2 * qd]);
            let model_part = SVector::from([-a.viscous_nms_rad * qd - model.c_terms_1dof(q, qd)]);
            r = obs.update(p, model_part, SVector::from([tau]))[0];
            tau = 0.5 * (k as f64 * 0.01).sin();
            let t = k as f64 * t_ctrl;
            let pole = (-std::f64::consts::TAU * 10.0 * t_ctrl).exp();
            let expected = tau_ext * (1.0 - pole.powi(k));
            if k > 5 {
                assert!(
                    (r - expected).abs() < 0.03 * tau_ext,
                    "t {t}: r {r} vs {expected}"
                );
            }
        }
        assert!((r - tau_ext).abs() < 0.005 * tau_ext, "settles to {r}");
    }
}
