//! Shape recovery — (29)–(31): the tip path reconstructed from the sensorless force estimate and
//! the known target impedance, with no position sensor at the tip.
//!
//! **The paper's, (31)** (the default): with X0 moving at constant speed, F = K δ, δ = X0 − X, so
//!   y = y0 − Fy/Ky,   z = z0 − Fz/Kz,
//! where F is the force the arm exerts. In this crate F̂e is the force *on* the arm (F = −F̂e), so
//! X = X0 + K⁻¹ F̂e. It neglects the inertia and damping terms of (11): that is its error.
//!
//! **Kinematics** (a baseline, not a force-based recovery): the full impedance (11) solved for X,
//!   X = X0 + K⁻¹ (F̂e − M(Ẍ − Ẍ0) − B(Ẋ − Ẋ0)),   Ẋ = J θ̂̇,  Ẍ = J θ̂̈ + J̇ θ̂̇.
//! Because F̂e is the residual of the same law on the same model and estimates, this is
//! algebraically L(θ̂), the forward kinematics of the encoder angles, to within one pulse and the
//! force filter: it restates the encoders, and says nothing of how good the force estimate is.

use crate::impedance::{CartesianTarget, Reference};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// How the surface's shape is recovered from the force estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeMethod {
    /// (31), the paper's: X = X0 + K⁻¹ F̂e.
    #[default]
    Paper,
    /// The full target impedance (11) solved for X: the forward kinematics of the encoder
    /// angles, restated (a baseline).
    Kinematics,
}

/// The reconstructed tip position.
pub fn recover(
    method: ShapeMethod,
    target: &CartesianTarget,
    r: &Reference,
    force_est: Vector2<f64>,
    xd: Vector2<f64>,
    xdd: Vector2<f64>,
) -> Vector2<f64> {
    let mut f = force_est;
    if method == ShapeMethod::Kinematics {
        f -= target.mass_kg.component_mul(&(xdd - r.xdd0))
            + target.damping_n_s_m.component_mul(&(xd - r.xd0));
    }
    r.x0 + f.component_div(&target.stiffness_n_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_the_tip_from_the_impedance_relation() {
        let t = CartesianTarget {
            mass_kg: Vector2::new(0.5, 0.2),
            damping_n_s_m: Vector2::new(3.0, 1.5),
            stiffness_n_m: Vector2::new(20.0, 9.0),
        };
        let r = Reference {
            x0: Vector2::new(0.1, -0.4),
            xd0: Vector2::new(0.03, 0.0),
            xdd0: Vector2::zeros(),
        };
        let x = Vector2::new(0.095, -0.37);
        let (xd, xdd) = (Vector2::new(0.025, 0.01), Vector2::new(0.2, -0.1));
        // Fe from (11) at this state.
        let fe = t.mass_kg.component_mul(&(xdd - r.xdd0))
            + t.damping_n_s_m.component_mul(&(xd - r.xd0))
            + t.stiffness_n_m.component_mul(&(x - r.x0));
        let kinematics = recover(ShapeMethod::Kinematics, &t, &r, fe, xd, xdd);
        assert!((kinematics - x).norm() < 1e-12);
        let paper = recover(ShapeMethod::Paper, &t, &r, fe, xd, xdd);
        // (31) misses exactly the M and B terms.
        let missed = (t.mass_kg.component_mul(&(xdd - r.xdd0))
            + t.damping_n_s_m.component_mul(&(xd - r.xd0)))
        .component_div(&t.stiffness_n_m);
        assert!(
            (paper - (x + missed)).norm() < 1e-12,
            "(31) ignores M and B"
        );
    }
}
