//! Appendix 5's impedance-controllable space Ω for any serial chain (issue 27): the two layers
//! of [`crate::space`] — the torque a point needs for a demand, and the damping the estimator's
//! lag leaves the target there — on the chain model, with the task's axes T equal to the joint
//! count N (a square Jacobian: the paper's arms; a redundant arm's Ω needs its null-space
//! posture, issue 28). On the 2-DOF arm they are `space`'s numbers (tests/chain_space.rs).
//!
//! Torque layer: with the tip on its plan (X = X0, Ẋ = Ẋ0, Ẍ = Ẍ0) against a steady force Fe,
//! q̇ = J⁻¹Ẋ, q̈ = J⁻¹(Ẍ0 − J̇q̇) and τ = M q̈ + D q̇ + Cf s(q̇) + h − JᵀFe (the motor torques, in
//! relative coordinates). Stability layer: Λ = J⁻ᵀ M J⁻¹, ξ_i = M_i / Λ_ii and
//! ζ_eff,i = ζ_i − (1 − ξ_i)/(2ξ_i)·ω_i τ for ξ_i < 1 ([`crate::space::zeta_with_lag`]).

use crate::chain::{ChainData, SerialChain};
use crate::space::zeta_with_lag;
use crate::task_law::{chain_state, ChainState, TaskAxes, TaskTarget};
use nalgebra::{SMatrix, SVector};
use std::f64::consts::TAU;

/// The largest torque ratio of one state and which joint sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainRatio<const N: usize> {
    /// max_i |τ_i| / τ_max,i.
    pub ratio: f64,
    /// The joint (index) that sets it.
    pub joint: usize,
    /// The motor torques, N·m.
    pub tau_nm: SVector<f64, N>,
}

/// Ω's inputs on a chain: the model, the task's axes, the target, whether the law uses its
/// acceleration term.
pub struct ChainSpace<'a, const N: usize> {
    /// The controller's model.
    pub chain: &'a SerialChain,
    /// The task's axes (as many as joints).
    pub axes: TaskAxes<N>,
    /// The target impedance on them.
    pub target: &'a TaskTarget<N>,
    /// Whether the law uses its acceleration term.
    pub acceleration_term: bool,
}

impl<const N: usize> ChainSpace<'_, N> {
    fn state(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> ChainState<N, N> {
        chain_state(self.chain, data, &self.axes, q, qd, qd)
    }

    /// The motor torques the arm needs at joint angles `q` with the tip moving at `xd`,
    /// accelerating at `xdd0` and a steady force `fe` on it; `None` at a singular point.
    pub fn torque(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        xdd0: &SVector<f64, N>,
        fe: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        let s0 = self.state(data, q, &SVector::zeros());
        let j_inv = s0.jacobian.try_inverse()?;
        let qd = j_inv * xd;
        let s = self.state(data, q, &qd);
        let qdd = j_inv * (xdd0 - s.jdot_qd);
        Some(s.mass_matrix * qdd + s.friction_nm + s.bias_nm - s.jacobian.transpose() * fe)
    }

    /// The torque ratio of one state.
    pub fn ratio(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        xdd0: &SVector<f64, N>,
        fe: &SVector<f64, N>,
    ) -> Option<ChainRatio<N>> {
        let tau = self.torque(data, q, xd, xdd0, fe)?;
        let (mut ratio, mut joint) = (0.0, 0);
        for i in 0..N {
            let r = tau[i].abs() / self.chain.joints[i].torque_limit_nm;
            if r > ratio {
                (ratio, joint) = (r, i);
            }
        }
        Some(ChainRatio {
            ratio,
            joint,
            tau_nm: tau,
        })
    }

    /// The tip's own inertia per task axis at `q`: the diagonal of Λ = J⁻ᵀ M J⁻¹.
    pub fn tip_inertia_kg(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        let s = self.state(data, q, &SVector::zeros());
        let j_inv = s.jacobian.try_inverse()?;
        let lambda: SMatrix<f64, N, N> = j_inv.transpose() * s.mass_matrix * j_inv;
        Some(lambda.diagonal())
    }

    /// ζ_eff per axis at `q` for an effective lag `lag_s` of the acceleration estimate; the
    /// assigned ζ where ξ ≥ 1 or without the acceleration term.
    pub fn effective_zeta(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        lag_s: f64,
    ) -> Option<SVector<f64, N>> {
        let lambda = self.tip_inertia_kg(data, q)?;
        let t = self.target;
        Some(SVector::<f64, N>::from_fn(|i, _| {
            let (m, k, b) = (t.mass_kg[i], t.stiffness_n_m[i], t.damping_n_s_m[i]);
            let w = (k / m).sqrt();
            let z = b / (2.0 * (k * m).sqrt());
            let xi = m / lambda[i];
            if !self.acceleration_term || xi >= 1.0 {
                z
            } else {
                zeta_with_lag(z, xi, w / TAU, lag_s)
            }
        }))
    }
}
