//! The target impedance and its assignment (docs/paper.md §4), and the plan's reference.
//!
//! Target assignment (A13): M = I ξ/100, K = (2π fn)² M, B = 2ζ√(KM), per axis.
//!
//! The laws that use them — (12)/(A17), (28) and inertia shaping by F̂ — run on the serial
//! chain ([`crate::task_law`]), for every arm; their closed forms on the 2-DOF model are the
//! tests' oracle (`controllers/tests/common/paper_laws.rs`), not code the controller runs.

use nalgebra::Vector2;

/// Diagonal Cartesian target impedance (A18), per axis (y, z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianTarget {
    /// Target mass M per axis, kg.
    pub mass_kg: Vector2<f64>,
    /// Target damping B per axis, N·s/m.
    pub damping_n_s_m: Vector2<f64>,
    /// Target stiffness K per axis, N/m.
    pub stiffness_n_m: Vector2<f64>,
}

/// 1-DOF target impedance about joint 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointTarget {
    /// Target inertia, kg·m².
    pub inertia_kgm2: f64,
    /// Target damping, N·m·s/rad.
    pub damping_nms_rad: f64,
    /// Target stiffness, N·m/rad.
    pub stiffness_nm_rad: f64,
}

/// (A13): (M, B, K) from the inertia ratio ξ (percent of `reference`), fn and ζ.
pub fn assign(reference: f64, xi_pct: f64, fn_hz: f64, zeta: f64) -> (f64, f64, f64) {
    let m = reference * xi_pct / 100.0;
    let k = (std::f64::consts::TAU * fn_hz).powi(2) * m;
    let b = 2.0 * zeta * (k * m).sqrt();
    (m, b, k)
}

impl CartesianTarget {
    /// Per-axis (A13) with the reference mass (4.727 kg in the paper).
    pub fn from_ratios(
        reference_kg: f64,
        xi_pct: [f64; 2],
        fn_hz: [f64; 2],
        zeta: [f64; 2],
    ) -> Self {
        let a = assign(reference_kg, xi_pct[0], fn_hz[0], zeta[0]);
        let b = assign(reference_kg, xi_pct[1], fn_hz[1], zeta[1]);
        Self {
            mass_kg: Vector2::new(a.0, b.0),
            damping_n_s_m: Vector2::new(a.1, b.1),
            stiffness_n_m: Vector2::new(a.2, b.2),
        }
    }
    /// Assigned undamped natural frequency per axis, √(K/M)/2π.
    pub fn natural_frequency_hz(&self) -> Vector2<f64> {
        Vector2::new(
            (self.stiffness_n_m[0] / self.mass_kg[0]).sqrt() / std::f64::consts::TAU,
            (self.stiffness_n_m[1] / self.mass_kg[1]).sqrt() / std::f64::consts::TAU,
        )
    }
    /// Assigned damping ratio per axis, B / (2√(KM)).
    pub fn damping_ratio(&self) -> Vector2<f64> {
        Vector2::new(
            self.damping_n_s_m[0] / (2.0 * (self.stiffness_n_m[0] * self.mass_kg[0]).sqrt()),
            self.damping_n_s_m[1] / (2.0 * (self.stiffness_n_m[1] * self.mass_kg[1]).sqrt()),
        )
    }
}

/// The moving virtual equilibrium and its derivatives at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// X0, m (θ0 in rad for the 1-DOF law).
    pub x0: Vector2<f64>,
    /// Ẋ0, m/s.
    pub xd0: Vector2<f64>,
    /// Ẍ0, m/s².
    pub xdd0: Vector2<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a13_by_hand() {
        // ξ = 20 % of 4.727 kg at 1 Hz, ζ = 0.1: M = 0.9454, K = 37.322, B = 1.18802
        let (m, b, k) = assign(4.727, 20.0, 1.0, 0.1);
        assert!((m - 0.9454).abs() < 1e-12);
        assert!((k - 0.9454 * 39.478_417_6).abs() < 1e-6);
        assert!((b - 0.2 * (k * m).sqrt()).abs() < 1e-12);
        let t = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.1, 0.1]);
        assert!((t.natural_frequency_hz() - Vector2::new(1.0, 2.0)).norm() < 1e-12);
        assert!((t.damping_ratio() - Vector2::new(0.1, 0.1)).norm() < 1e-12);
    }
}
