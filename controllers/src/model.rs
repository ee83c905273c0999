//! The computer model of the arm (docs/paper.md §2): eq. (1)
//!
//!   I(θ) θ̈ + Dv θ̇ + C(θ, θ̇) = τ + Jᵀ Fe,
//!
//! in **absolute** angles θ = (θ2, θ3), each measured from the downward vertical, with
//!
//! - (A5) I = [[J02 + M3 L2², M3 L2 l3 cos(θ2−θ3)], [M3 L2 l3 cos(θ2−θ3), J03]],
//! - Dv = [[D2 + D3, −D3], [−D3, D3]] (dissipation ½D2θ̇2² + ½D3(θ̇3−θ̇2)²),
//! - (A6) C1 = M3 L2 l3 sin(θ2−θ3) θ̇3² + (M2 l2 + M3 L2) g sin θ2 + Cf2 s(θ̇2) − Cf3 s(θ̇3−θ̇2),
//! - (A7) C2 = −M3 L2 l3 sin(θ2−θ3) θ̇2² + M3 l3 g sin θ3 + Cf3 s(θ̇3−θ̇2),
//! - L(θ) = (L2 sin θ2 + L3 sin θ3, −(L2 cos θ2 + L3 cos θ3)), J = ∂L/∂θ, J̇.
//!
//! τ here is the generalized force in absolute coordinates, Q = (τa2 − τa3, τa3): joint 3's
//! motor sits on link 2 and its reaction acts there. [`ArmModel::motor_torques`] and
//! [`ArmModel::generalized_force`] convert. Coulomb friction acts on each joint's own relative
//! velocity; `s(v)` is the sign function, softened to a linear ramp inside ±`coulomb_band_rad_s`
//! when that band is non-zero (a model choice, since an estimated velocity is never exactly 0).
//!
//! With link 3 absent the model is the 1-DOF pendulum (22): J02 θ̈ + D2 θ̇ + Cf2 s(θ̇) + M2 g l2 sin θ.
//!
//! Kept here: the parameters, the tip and its inverse kinematics, which the worlds' set-up
//! reads. The controller and the identification compute on the serial chain (`crate::chain`);
//! I, Dv, C, G, J, J̇ and the predicted acceleration in these closed forms are the tests' oracle
//! (`controllers/tests/common/closed_forms.rs`).

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// One link's identified parameters (Tables 2–3; l2 derived, l3 assumed — docs/paper.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    /// Link mass Mi.
    pub mass_kg: f64,
    /// Joint axis to the next joint (or to the tip), Li.
    pub length_m: f64,
    /// Joint axis to the centre of mass, li.
    pub com_m: f64,
    /// Moment of inertia about the link's own joint axis, J0i.
    pub inertia_kgm2: f64,
    /// Viscous friction Di on the joint's relative velocity, N·m/(rad/s).
    pub viscous_nms_rad: f64,
    /// Coulomb friction Cfi, N·m.
    pub coulomb_nm: f64,
    /// Actuator peak torque, N·m (Table 1 read as N·m — docs/paper.md §3).
    pub torque_limit_nm: f64,
}

impl LinkParams {
    /// Axis 1 of the paper's 3-DOF arm (its future work; docs/paper.md §11): Table 2's link 1
    /// (L1 0.135 m, 4.58 kg), Table 3's axis-1 row (0.72 kg·m², 0.0022 N·m·s/rad, 0.1057 N·m) —
    /// the inertia as identified about the vertical axis 1, links 2–3 included — and Table 1's
    /// 41.5 peak torque (read as N·m, as for the other motors). The centre of mass on axis 1
    /// (`com_m` 0) is an assumption; about a vertical axis it sets no torque.
    pub fn paper_link1() -> Self {
        Self {
            mass_kg: 4.58,
            length_m: 0.135,
            com_m: 0.0,
            inertia_kgm2: 0.72,
            viscous_nms_rad: 0.0022,
            coulomb_nm: 0.1057,
            torque_limit_nm: 41.5,
        }
    }
    /// Table 2/3 link 2 with the derived l2 = 0.1063 m.
    pub fn paper_link2() -> Self {
        Self {
            mass_kg: 4.321,
            length_m: 0.32,
            com_m: 0.1063,
            inertia_kgm2: 0.1871,
            viscous_nms_rad: 0.057,
            coulomb_nm: 0.4998,
            torque_limit_nm: 15.2,
        }
    }
    /// Table 2/3 link 3 with the assumed l3 = L3/2.
    pub fn paper_link3() -> Self {
        Self {
            mass_kg: 0.473,
            length_m: 0.125,
            com_m: 0.0625,
            inertia_kgm2: 0.0351,
            viscous_nms_rad: 0.001,
            coulomb_nm: 0.0031,
            torque_limit_nm: 11.3,
        }
    }
}

/// The controller's model of the arm: link 2, and link 3 when present.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmModel {
    /// Link 2 (the upper arm, about axis 2).
    pub link2: LinkParams,
    /// Link 3 (the forearm, about axis 3); `None` for the one-link arm.
    pub link3: Option<LinkParams>,
    /// Gravity's magnitude, m/s².
    pub gravity_m_s2: f64,
    /// Half-width of the linear ramp that replaces sgn(v) in the Coulomb term; 0 = pure sign.
    pub coulomb_band_rad_s: f64,
}

/// Sign function, softened to a ramp inside ±band.
pub fn soft_sign(v: f64, band: f64) -> f64 {
    if band > 0.0 {
        (v / band).clamp(-1.0, 1.0)
    } else if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl ArmModel {
    /// The paper's 2-DOF arm (docs/paper.md §3).
    pub fn paper() -> Self {
        Self {
            link2: LinkParams::paper_link2(),
            link3: Some(LinkParams::paper_link3()),
            gravity_m_s2: 9.81,
            coulomb_band_rad_s: 0.0,
        }
    }

    /// Link 3, or on a 1-DOF model a massless, zero-length one (for the 2-DOF closed forms).
    pub fn l3(&self) -> LinkParams {
        self.link3.unwrap_or(LinkParams {
            mass_kg: 0.0,
            length_m: 0.0,
            com_m: 0.0,
            inertia_kgm2: 0.0,
            viscous_nms_rad: 0.0,
            coulomb_nm: 0.0,
            torque_limit_nm: 0.0,
        })
    }

    /// Tip position L(θ) = (y, z).
    pub fn tip(&self, q: Vector2<f64>) -> Vector2<f64> {
        let (l2, l3) = (self.link2.length_m, self.l3().length_m);
        Vector2::new(
            l2 * q[0].sin() + l3 * q[1].sin(),
            -(l2 * q[0].cos() + l3 * q[1].cos()),
        )
    }

    /// Motor torques (τa2, τa3) from the generalized force Q = (τa2 − τa3, τa3).
    pub fn motor_torques(q_gen: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(q_gen[0] + q_gen[1], q_gen[1])
    }

    /// Generalized force Q = (τa2 − τa3, τa3) from motor torques.
    pub fn generalized_force(tau: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(tau[0] - tau[1], tau[1])
    }

    /// 1-DOF pendulum terms of (22) for link 2 alone: gravity + Coulomb.
    pub fn c_terms_1dof(&self, q: f64, qd: f64) -> f64 {
        let a = self.link2;
        a.mass_kg * self.gravity_m_s2 * a.com_m * q.sin()
            + a.coulomb_nm * soft_sign(qd, self.coulomb_band_rad_s)
    }

    /// Inverse kinematics: absolute angles that put the tip at `x`; `elbow_sign` chooses the
    /// branch by the sign of θ3 − θ2. None when `x` is out of reach.
    pub fn inverse_kinematics(&self, x: Vector2<f64>, elbow_sign: f64) -> Option<Vector2<f64>> {
        let (l2, l3) = (self.link2.length_m, self.l3().length_m);
        let r2 = x.norm_squared();
        let c = (r2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
        if !(-1.0..=1.0).contains(&c) || l3 == 0.0 {
            return None;
        }
        let rel = elbow_sign.signum() * c.acos(); // θ3 − θ2
                                                  // Tip direction angle from the downward vertical: y = r sin φ, z = −r cos φ.
        let phi = x[0].atan2(-x[1]);
        let beta = (l3 * rel.sin()).atan2(l2 + l3 * rel.cos());
        let th2 = phi - beta;
        Some(Vector2::new(th2, th2 + rel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_kinematics_round_trip() {
        let m = ArmModel::paper();
        for sign in [1.0, -1.0] {
            let x = Vector2::new(0.125, -0.42);
            let q = m.inverse_kinematics(x, sign).expect("reachable");
            assert!((m.tip(q) - x).norm() < 1e-12);
            assert_eq!((q[1] - q[0]).signum(), sign);
        }
        assert!(m.inverse_kinematics(Vector2::new(0.5, -0.2), 1.0).is_none());
    }

    #[test]
    fn motor_and_generalized_forces_are_inverse() {
        let tau = Vector2::new(1.5, -0.25);
        let q = ArmModel::generalized_force(tau);
        assert_eq!(q, Vector2::new(1.75, -0.25));
        assert_eq!(ArmModel::motor_torques(q), tau);
    }
}
