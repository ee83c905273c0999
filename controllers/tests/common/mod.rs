//! Shared helpers of the controller crate's tests.
#![allow(dead_code)]

pub mod closed_forms;
pub mod paper_laws;

#[allow(unused_imports)]
pub use closed_forms::ClosedForms;

/// ‖a − b‖ ≤ 1e-12 κ ‖b‖, the norm floored at `scale` (a quantity's size on the arm) so that a
/// value near zero is judged against its size, not against itself; κ = 1 where no system is
/// solved, the Jacobian's condition number where one is (rounding grows with it).
pub fn close_k(what: &str, a: &[f64], b: &[f64], scale: f64, kappa: f64) {
    let diff: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let size: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt().max(scale);
    assert!(
        diff <= 1e-12 * kappa * size,
        "{what}: {a:?} against {b:?} (relative {:.2e}, κ {kappa:.1})",
        diff / size
    );
}

/// [`close_k`] with κ = 1.
pub fn close(what: &str, a: &[f64], b: &[f64], scale: f64) {
    close_k(what, a, b, scale, 1.0);
}

use controllers::chain::SerialChain;
use controllers::impedance::assign;
use controllers::settings::{ControllerSettings, CoulombSign, Feedback};
use controllers::shape::ShapeMethod;
use controllers::task_law::TaskTarget;
use controllers::{ArmModel, EstimatorConfig, Law, LinkParams, Path};
use nalgebra::Vector3;

/// The paper's chain with no lag to compensate: the paper's estimator (unused where the state
/// is given), 8000 p/r on a 1 MHz clock, no output delay, no filters, no law, period
/// `period_s`.
pub fn paper_settings(period_s: f64) -> ControllerSettings {
    ControllerSettings {
        model: ArmModel::paper(),
        law: Law::None,
        feed_forward: true,
        path: Path::default(),
        shape: ShapeMethod::Paper,
        control: controllers::ControlSettings {
            acceleration_term: true,
            encoder: controllers::EncoderSpec {
                pulses_per_rev: 8000,
                clock_hz: 1_000_000,
            },
            estimator: EstimatorConfig::default(),
            period_s,
            force_cutoff_hz: 0.0,
            coulomb_sign: CoulombSign::Estimate,
            observer_hz: None,
            lead_s: 0.0,
            kalman: None,
            output_delay_s: 0.0,
            dac_bits: 0,
            mid_hold: false,
            feedback: Feedback::Acceleration,
            momentum_hz: None,
            force_bandwidth: None,
            fallback: None,
            force_window_s: None,
            adapt_coulomb: None,
        },
    }
}

/// The paper's 3-DOF arm (links 2 and 3 rods of 2 cm radius) with the clamp out of the way, so
/// that the law's own torque is judged.
pub fn dd3_unclamped() -> SerialChain {
    let mut c = SerialChain::dd3(&ArmModel::paper(), &LinkParams::paper_link1(), 0.02);
    for j in c.joints.iter_mut() {
        j.torque_limit_nm = 1e6;
    }
    c
}

/// ξ 20 / 50 / 30 % of 4.727 kg at 1, 1.5, 2 Hz, ζ 0.2 on x, y, z (the paper's Fig. 8 form,
/// per axis).
pub fn spatial_target() -> TaskTarget<3> {
    let axis = |xi, f| assign(4.727, xi, f, 0.2);
    let (ax, ay, az) = (axis(20.0, 1.0), axis(50.0, 1.5), axis(30.0, 2.0));
    TaskTarget {
        mass_kg: Vector3::new(ax.0, ay.0, az.0),
        damping_n_s_m: Vector3::new(ax.1, ay.1, az.1),
        stiffness_n_m: Vector3::new(ax.2, ay.2, az.2),
    }
}

/// A chain no closed form covers: four joints on skew axes, offset origins, turned frames and
/// full inertia tensors.
pub fn skew_chain(rng: &mut controllers::seeded::Uniform) -> controllers::chain::SerialChain {
    use controllers::chain::{ChainJoint, SerialChain};
    use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
    let joints = (0..4)
        .map(|i| {
            let axis = Unit::new_normalize(Vector3::new(
                rng.next(-1.0, 1.0),
                rng.next(-1.0, 1.0),
                rng.next(-1.0, 1.0),
            ));
            // A positive-definite tensor: Rᵀ diag Rᵀ with principal moments that satisfy the
            // triangle inequality.
            let r = Rotation3::new(Vector3::new(rng.next(-1.0, 1.0), rng.next(-1.0, 1.0), 0.3));
            let d = Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, rng.next(0.015, 0.045)));
            ChainJoint {
                name: format!("j{i}"),
                origin_m: Vector3::new(rng.next(-0.2, 0.2), rng.next(-0.2, 0.2), 0.3),
                rotation: Rotation3::new(Vector3::new(rng.next(-1.0, 1.0), 0.2, 0.1)),
                axis,
                mass_kg: rng.next(0.5, 3.0),
                com_m: Vector3::new(rng.next(-0.1, 0.1), 0.02, rng.next(0.0, 0.2)),
                inertia_com_kgm2: r.matrix() * d * r.matrix().transpose(),
                viscous_nms_rad: 0.1,
                coulomb_nm: 0.2,
                torque_limit_nm: 50.0,
                armature_kgm2: 0.0,
            }
        })
        .collect();
    SerialChain {
        joints,
        tip_m: Vector3::new(0.05, 0.0, 0.1),
        gravity_m_s2: Vector3::new(0.0, 0.0, -9.81),
        coulomb_band_rad_s: 0.0,
    }
}
