//! The 2-DOF model's closed forms of (1), (A5)–(A7) that neither the controller nor the
//! identification runs — I, Dv, the Coriolis and Coulomb terms, G, C, J, J̇ and the acceleration
//! (1) predicts — as the tests' oracle: the serial chain (`controllers::chain`) is compared with
//! them at random states. (The tip and the inverse kinematics stay in `controllers::model`,
//! which the worlds' set-up reads.)

use controllers::model::{soft_sign, ArmModel};
use controllers::JointEstimate;
use nalgebra::{Matrix2, Vector2};

/// The closed forms, as methods of the 2-DOF model.
pub trait ClosedForms {
    fn inertia(&self, q: Vector2<f64>) -> Matrix2<f64>;
    fn gravity(&self, q: Vector2<f64>) -> Vector2<f64>;
    fn viscous(&self) -> Matrix2<f64>;
    fn coriolis(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Vector2<f64>;
    fn coulomb(&self, qd: Vector2<f64>) -> Vector2<f64>;
    fn c_terms(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Vector2<f64>;
    fn jacobian(&self, q: Vector2<f64>) -> Matrix2<f64>;
    fn jacobian_dot(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Matrix2<f64>;
    fn predicted_acceleration(
        &self,
        est: &[JointEstimate; 2],
        tau_nm: [f64; 2],
        joints: usize,
    ) -> [f64; 2];
}

impl ClosedForms for ArmModel {
    /// (A5) mass matrix I(θ).
    fn inertia(&self, q: Vector2<f64>) -> Matrix2<f64> {
        let (a, b) = (self.link2, self.l3());
        let m12 = b.mass_kg * a.length_m * b.com_m * (q[0] - q[1]).cos();
        Matrix2::new(
            a.inertia_kgm2 + b.mass_kg * a.length_m * a.length_m,
            m12,
            m12,
            b.inertia_kgm2,
        )
    }

    /// Gravity torque G(θ) (part of C).
    fn gravity(&self, q: Vector2<f64>) -> Vector2<f64> {
        let (a, b, g) = (self.link2, self.l3(), self.gravity_m_s2);
        Vector2::new(
            (a.mass_kg * a.com_m + b.mass_kg * a.length_m) * g * q[0].sin(),
            b.mass_kg * b.com_m * g * q[1].sin(),
        )
    }

    /// Viscous friction matrix Dv in absolute coordinates.
    fn viscous(&self) -> Matrix2<f64> {
        let (d2, d3) = (self.link2.viscous_nms_rad, self.l3().viscous_nms_rad);
        Matrix2::new(d2 + d3, -d3, -d3, d3)
    }

    /// Coriolis/centrifugal terms of (A6)–(A7).
    fn coriolis(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Vector2<f64> {
        let (a, b) = (self.link2, self.l3());
        let h = b.mass_kg * a.length_m * b.com_m * (q[0] - q[1]).sin();
        Vector2::new(h * qd[1] * qd[1], -h * qd[0] * qd[0])
    }

    /// Coulomb friction in absolute coordinates, on each joint's relative velocity.
    fn coulomb(&self, qd: Vector2<f64>) -> Vector2<f64> {
        let band = self.coulomb_band_rad_s;
        let f2 = self.link2.coulomb_nm * soft_sign(qd[0], band);
        let f3 = self.l3().coulomb_nm * soft_sign(qd[1] - qd[0], band);
        Vector2::new(f2 - f3, f3)
    }

    /// C(θ, θ̇) = Coriolis/centrifugal + gravity + Coulomb.
    fn c_terms(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Vector2<f64> {
        self.coriolis(q, qd) + self.gravity(q) + self.coulomb(qd)
    }

    /// J = ∂L/∂θ.
    fn jacobian(&self, q: Vector2<f64>) -> Matrix2<f64> {
        let (l2, l3) = (self.link2.length_m, self.l3().length_m);
        Matrix2::new(
            l2 * q[0].cos(),
            l3 * q[1].cos(),
            l2 * q[0].sin(),
            l3 * q[1].sin(),
        )
    }

    /// J̇ = dJ/dt.
    fn jacobian_dot(&self, q: Vector2<f64>, qd: Vector2<f64>) -> Matrix2<f64> {
        let (l2, l3) = (self.link2.length_m, self.l3().length_m);
        Matrix2::new(
            -l2 * q[0].sin() * qd[0],
            -l3 * q[1].sin() * qd[1],
            l2 * q[0].cos() * qd[0],
            l3 * q[1].cos() * qd[1],
        )
    }

    /// The acceleration (1) predicts for motor torques `tau_nm` held at the estimated state, with
    /// no external force: I⁻¹ (Q − Dv θ̇ − C(θ, θ̇)), absolute coordinates; `joints` = 1 for
    /// link 2 alone. Zero where the inertia matrix cannot be inverted.
    fn predicted_acceleration(
        &self,
        est: &[JointEstimate; 2],
        tau_nm: [f64; 2],
        joints: usize,
    ) -> [f64; 2] {
        if joints == 1 {
            let (q, qd) = (est[0].q_rad, est[0].qd_rad_s);
            let a = self.link2;
            let acc =
                (tau_nm[0] - a.viscous_nms_rad * qd - self.c_terms_1dof(q, qd)) / a.inertia_kgm2;
            return [acc, 0.0];
        }
        let q = Vector2::new(est[0].q_rad, est[1].q_rad);
        let qd = Vector2::new(est[0].qd_rad_s, est[1].qd_rad_s);
        let rhs = ArmModel::generalized_force(Vector2::from(tau_nm))
            - self.viscous() * qd
            - self.coriolis(q, qd)
            - self.gravity(q)
            - self.coulomb(qd);
        self.inertia(q)
            .lu()
            .solve(&rhs)
            .map_or([0.0; 2], |a| [a[0], a[1]])
    }
}
