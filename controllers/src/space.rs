//! The impedance-controllable space Ω(P, ξ, Fr, ζ, R) of Appendix 5: the points of the
//! workspace where, under the target impedance, a motion and a contact force, every actuator
//! stays within its limit — and, as a second layer, where the target's inertia is not so far
//! below the arm's own that the estimator's lag takes all its damping.
//!
//! **Torque layer.** With the tip on its plan (X = X0, Ẋ = Ẋ0, Ẍ = Ẍ0: e = 0 in (11)) and held
//! there against a steady contact force Fe on the arm, the joints move at θ̇ = J⁻¹Ẋ,
//! θ̈ = J⁻¹(Ẍ − J̇θ̇), and the law (12) fed that state commands
//!
//!   Q = (I − JᵀMJ)θ̈ + (Dv − JᵀMJ̇)θ̇ + JᵀMẌ0 + C(θ, θ̇) − JᵀFe = Iθ̈ + Dvθ̇ + C(θ, θ̇) − JᵀFe
//!
//! (the target's M, B and K drop out on the plan; the force is quasi-static — the torque a
//! force's onset costs through the target's small M depends on how fast it rises, and is not
//! in this layer). The point's ratio is max_i |τ_i| / τ_max,i over the motor torques
//! τ = (Q2 + Q3, Q3), and over every demand of a set: speeds up to |Ẋ| ≤ v, accelerations
//! |Ẍ0| ≤ a and forces |Fe| ≤ F in every direction (the torque is affine in Ẍ0 and Fe, so their
//! bounding circles suffice; in Ẋ it is quadratic, so 0, v/2 and v are tried), or the states of
//! a planned path.
//!
//! **Stability layer.** The tip's own inertia on axis i at the point is Λ_ii, Λ = J⁻ᵀ I J⁻¹;
//! the target's inertia ratio there is ξ_i = M_i / Λ_ii. An effective lag τ of the acceleration
//! estimate fed back through (I − JᵀMJ) leaves the damping ratio
//!
//!   ζ_eff,i ≈ ζ_i − (1 − ξ_i)/(2ξ_i) · ω_i τ          (ξ_i < 1; no loss for ξ_i ≥ 1),
//!
//! the boundary the 1-DOF step's limit figure measures. Where ζ_eff ≤ 0 the target oscillates
//! (the paper's warning): those points are outside Ω whatever the torques.

use crate::impedance::CartesianTarget;
use crate::model::ArmModel;
use nalgebra::{Matrix2, Vector2};
use std::f64::consts::TAU;

/// The motion and contact a point of Ω must allow.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Demand {
    /// Largest tip speed |Ẋ|, m/s.
    pub speed_m_s: f64,
    /// Largest planned acceleration |Ẍ0|, m/s².
    pub accel_m_s2: f64,
    /// Largest contact force |Fe| on the tip, N.
    pub force_n: f64,
}

/// The largest torque ratio at a point and which motor sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueRatio {
    /// max_i |τ_i| / τ_max,i.
    pub ratio: f64,
    /// 0 = motor 2, 1 = motor 3.
    pub joint: usize,
    /// The motor torques of the worst demand.
    pub tau_nm: Vector2<f64>,
    /// The worst demand's contact force on the tip, N.
    pub force_n: Vector2<f64>,
}

impl TorqueRatio {
    fn worse(self, other: TorqueRatio) -> TorqueRatio {
        if other.ratio > self.ratio {
            other
        } else {
            self
        }
    }
}

/// Ω's inputs: the controller's model, the target, whether the law uses its acceleration
/// term (the stability layer's lag acts through it), and each motor's torque limit.
#[derive(Clone, Copy, Debug)]
pub struct Space<'a> {
    /// The controller's model.
    pub model: &'a ArmModel,
    /// The target impedance.
    pub target: &'a CartesianTarget,
    /// Whether the law uses its acceleration term.
    pub acceleration_term: bool,
    /// Each motor's torque limit, N·m.
    pub limits_nm: Vector2<f64>,
}

impl<'a> Space<'a> {
    /// Ω with the model's own torque limits.
    pub fn new(model: &'a ArmModel, target: &'a CartesianTarget, acceleration_term: bool) -> Self {
        Self {
            model,
            target,
            acceleration_term,
            limits_nm: Vector2::new(
                model.link2.torque_limit_nm,
                model.link3.map_or(f64::INFINITY, |l| l.torque_limit_nm),
            ),
        }
    }

    /// The motor torques the arm needs with the tip at joint angles `q` moving at `xd` and
    /// accelerating at `xdd0` (the plan's), a steady force `fe` on the tip (module doc).
    pub fn torque(
        &self,
        q: Vector2<f64>,
        xd: Vector2<f64>,
        xdd0: Vector2<f64>,
        fe: Vector2<f64>,
    ) -> Option<Vector2<f64>> {
        let m = self.model;
        let j = m.jacobian(q);
        let j_inv = j.try_inverse()?;
        let qd = j_inv * xd;
        let qdd = j_inv * (xdd0 - m.jacobian_dot(q, qd) * qd);
        let q_gen = m.inertia(q) * qdd + m.viscous() * qd + m.c_terms(q, qd) - j.transpose() * fe;
        Some(ArmModel::motor_torques(q_gen))
    }

    /// The ratio of one state.
    pub fn ratio(
        &self,
        q: Vector2<f64>,
        xd: Vector2<f64>,
        xdd0: Vector2<f64>,
        fe: Vector2<f64>,
    ) -> Option<TorqueRatio> {
        let tau = self.torque(q, xd, xdd0, fe)?;
        let r = tau.abs().component_div(&self.limits_nm);
        let joint = usize::from(r[1] > r[0]);
        Some(TorqueRatio {
            ratio: r[joint],
            joint,
            tau_nm: tau,
            force_n: fe,
        })
    }

    /// The worst ratio over every demand of `d` at `q`, each direction tried every 2π/`dirs`.
    /// `None` at a singular point.
    pub fn worst(&self, q: Vector2<f64>, d: &Demand, dirs: usize) -> Option<TorqueRatio> {
        let mut speeds = vec![Vector2::zeros()];
        if d.speed_m_s > 0.0 {
            speeds.extend(circle(0.5 * d.speed_m_s, dirs));
            speeds.extend(circle(d.speed_m_s, dirs));
        }
        self.worst_of(
            q,
            &speeds,
            &circle(d.accel_m_s2, dirs),
            &circle(d.force_n, dirs),
        )
    }

    /// The worst ratio at `q` over every combination of the tip velocities, plan accelerations
    /// and contact forces given. `None` at a singular point (or with an empty set).
    pub fn worst_of(
        &self,
        q: Vector2<f64>,
        speeds: &[Vector2<f64>],
        accels: &[Vector2<f64>],
        forces: &[Vector2<f64>],
    ) -> Option<TorqueRatio> {
        let mut worst: Option<TorqueRatio> = None;
        for xd in speeds {
            for a in accels {
                for f in forces {
                    let r = self.ratio(q, *xd, *a, *f)?;
                    worst = Some(match worst {
                        Some(w) => w.worse(r),
                        None => r,
                    });
                }
            }
        }
        worst
    }

    /// The model's actuator energy along a plan, ∫ Σ_i |P_i| dt with P_i the power of motor i,
    /// P2 = τ2 θ̇2, P3 = τ3 (θ̇3 − θ̇2) (motor 3 turns the relative angle): each motor's output
    /// counted on its own, as the paper's P = (p1, …, pm) lists them (no motor is credited with
    /// power another gives back). The tip on the plan with no contact force; the
    /// midpoint rule every `dt_s` over [t0, t1], and the largest torque ratio met. `None` where
    /// the plan leaves the reach of the `elbow` branch or meets a singular point.
    pub fn plan_energy_j(
        &self,
        path: &crate::path::Path,
        elbow: f64,
        t0_s: f64,
        t1_s: f64,
        dt_s: f64,
    ) -> Option<(f64, f64)> {
        let n = ((t1_s - t0_s) / dt_s).ceil().max(1.0) as usize;
        let h = (t1_s - t0_s) / n as f64;
        let (mut e, mut peak) = (0.0, 0.0f64);
        for k in 0..n {
            let r = path.at(t0_s + (k as f64 + 0.5) * h);
            let q = self.model.inverse_kinematics(r.x0, elbow)?;
            let worst = self.ratio(q, r.xd0, r.xdd0, Vector2::zeros())?;
            let (tau, qd) = (worst.tau_nm, self.model.jacobian(q).try_inverse()? * r.xd0);
            e += ((tau[0] * qd[0]).abs() + (tau[1] * (qd[1] - qd[0])).abs()) * h;
            peak = peak.max(worst.ratio);
        }
        Some((e, peak))
    }

    /// The tip's own inertia per axis at `q`: the diagonal of Λ = J⁻ᵀ I J⁻¹.
    pub fn tip_inertia_kg(&self, q: Vector2<f64>) -> Option<Vector2<f64>> {
        let m = self.model;
        let j_inv = m.jacobian(q).try_inverse()?;
        let lambda: Matrix2<f64> = j_inv.transpose() * m.inertia(q) * j_inv;
        Some(lambda.diagonal())
    }

    /// ζ_eff per axis at `q` for an effective lag `lag_s` of the acceleration estimate (module
    /// doc); the assigned ζ where ξ ≥ 1 or without the acceleration term.
    pub fn effective_zeta(&self, q: Vector2<f64>, lag_s: f64) -> Option<Vector2<f64>> {
        let lambda = self.tip_inertia_kg(q)?;
        let t = self.target;
        let (w, z) = (t.natural_frequency_hz() * TAU, t.damping_ratio());
        Some(Vector2::from_fn(|i, _| {
            let xi = t.mass_kg[i] / lambda[i];
            if !self.acceleration_term || xi >= 1.0 {
                z[i]
            } else {
                zeta_with_lag(z[i], xi, w[i] / TAU, lag_s)
            }
        }))
    }
}

/// `dirs` vectors of length `mag` spread evenly over the circle (the zero vector alone for
/// `mag` = 0).
pub fn circle(mag: f64, dirs: usize) -> Vec<Vector2<f64>> {
    if mag == 0.0 {
        return vec![Vector2::zeros()];
    }
    let dirs = dirs.max(1);
    (0..dirs)
        .map(|i| {
            let a = TAU * i as f64 / dirs as f64;
            Vector2::new(a.cos(), a.sin()) * mag
        })
        .collect()
}

/// ζ_eff ≈ ζ − (1 − ξ)/(2ξ)·ωτ: the damping a lag τ of θ̈ in the (I − JᵀMJ)θ̈ term leaves a
/// target of inertia ratio ξ (a fraction) and natural frequency fn.
pub fn zeta_with_lag(zeta: f64, xi: f64, fn_hz: f64, lag_s: f64) -> f64 {
    zeta - (1.0 - xi) / (2.0 * xi) * TAU * fn_hz * lag_s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target() -> CartesianTarget {
        CartesianTarget::from_ratios(4.727, [30.0, 30.0], [2.0, 2.0], [1.0, 1.0])
    }

    /// At rest with no force the ratio is gravity's (plus nothing else) against the limits.
    #[test]
    fn at_rest_the_ratio_is_gravitys() {
        let model = ArmModel::paper();
        let t = target();
        let s = Space::new(&model, &t, true);
        let q = Vector2::new(0.4, -0.3);
        let r = s.worst(q, &Demand::default(), 12).unwrap();
        let g = ArmModel::motor_torques(model.gravity(q));
        let want = (g[0].abs() / model.link2.torque_limit_nm)
            .max(g[1].abs() / model.link3.unwrap().torque_limit_nm);
        assert!((r.ratio - want).abs() < 1e-9, "{} vs {want}", r.ratio);
    }

    /// On the plan the law's torque is the inverse dynamics: the law (12) fed the state that
    /// realises the target with Fe = 0 commands exactly what `torque` says.
    #[test]
    fn on_the_plan_the_torque_is_the_laws() {
        let model = ArmModel::paper();
        let t = target();
        let s = Space::new(&model, &t, true);
        let q = Vector2::new(0.4, -0.3);
        let (xd, xdd0) = (Vector2::new(0.2, -0.1), Vector2::new(-1.0, 0.7));
        let tau = s.torque(q, xd, xdd0, Vector2::zeros()).unwrap();
        let j_inv = model.jacobian(q).try_inverse().unwrap();
        let qd = j_inv * xd;
        let qdd = j_inv * (xdd0 - model.jacobian_dot(q, qd) * qd);
        let r = crate::impedance::Reference {
            x0: model.tip(q),
            xd0: xd,
            xdd0,
        };
        let law = crate::impedance::cartesian_law(&model, &t, true, q, qd, qdd, qd, &r);
        assert!((tau - ArmModel::motor_torques(law)).norm() < 1e-9);
        // A force on the tip is taken by −JᵀFe.
        let fe = Vector2::new(2.0, -1.0);
        let with = s.torque(q, xd, xdd0, fe).unwrap();
        let want = ArmModel::motor_torques(-model.jacobian(q).transpose() * fe);
        assert!((with - tau - want).norm() < 1e-9);
    }

    #[test]
    fn the_stability_layer_follows_the_lag_boundary() {
        let model = ArmModel::paper();
        // ξ 5 % of 4.727 kg: below the tip's own inertia on both axes.
        let t = CartesianTarget::from_ratios(4.727, [5.0, 5.0], [2.0, 2.0], [1.0, 1.0]);
        let s = Space::new(&model, &t, true);
        let q = Vector2::new(0.4, -0.3);
        assert_eq!(s.effective_zeta(q, 0.0).unwrap(), t.damping_ratio());
        let z = s.effective_zeta(q, 0.01).unwrap();
        let lambda = s.tip_inertia_kg(q).unwrap();
        for i in 0..2 {
            let xi = t.mass_kg[i] / lambda[i];
            assert!(xi < 1.0, "ξ {xi} on axis {i}");
            let want = 1.0 - (1.0 - xi) / (2.0 * xi) * TAU * 2.0 * 0.01;
            assert!((z[i] - want).abs() < 1e-12);
        }
    }
}
