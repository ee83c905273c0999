//! Shape recovery — (29)–(31): the tip path reconstructed from the sensorless force estimate and
//! the known target impedance, with no position sensor at the tip.
//!
//! As printed, (31): with X0 moving at constant speed, F = K δ, δ = X0 − X, so
//!   y = y0 − Fy/Ky,   z = z0 − Fz/Kz,
//! where F is the force the arm exerts. In this crate F̂e is the force *on* the arm (F = −F̂e), so
//! X = X0 + K⁻¹ F̂e. (31) neglects the inertia and damping terms of (11); the full impedance
//! keeps them:
//!   X = X0 + K⁻¹ (F̂e − M(Ẍ − Ẍ0) − B(Ẋ − Ẋ0)),   Ẋ = J θ̂̇,  Ẍ = J θ̂̈ + J̇ θ̂̇.

use crate::impedance::{CartesianTarget, Reference};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeMethod {
    /// (31) as printed: X = X0 + K⁻¹ F̂e.
    Printed,
    /// The full target impedance (11) solved for X.
    #[default]
    FullImpedance,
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
    if method == ShapeMethod::FullImpedance {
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
        let full = recover(ShapeMethod::FullImpedance, &t, &r, fe, xd, xdd);
        assert!((full - x).norm() < 1e-12);
        let printed = recover(ShapeMethod::Printed, &t, &r, fe, xd, xdd);
        assert!((printed - x).norm() > 1e-3, "(31) ignores M and B");
    }
}
