//! The rigid-contact limit of inertia shaping, in theory and as measured: ξ_crit along a
//! surface world's stroke ([`xi_crit_range`]), and how hard a run's touches pressed against the
//! target's Kz × depth ([`press_ratio`]). `limit_rigid.png` and tests/rigid_contact.rs use both.

use super::report::contact_share;
use super::theory::{kz_depth_n, planar_jacobian};
use crate::params::RunConfig;
use controllers::chain::{self, relative_angles, SerialChain};
use nalgebra::{Matrix2, Vector2};

/// The range of ξ_crit = Λ_z / (2 m_ref) along the world's X0 stroke, the tip resting on the
/// surface, on the controller's model.
pub fn xi_crit_range(cfg: &RunConfig, reference_mass_kg: f64) -> Option<(f64, f64)> {
    let (surface, contact) = (cfg.env.surface?, cfg.env.contact?);
    let model = cfg.controller.model;
    let chain = SerialChain::dd2(&model);
    let mut data = chain.data();
    let z = surface.height_m + contact.tip_radius_m;
    let path = &cfg.controller.path;
    let (y0, y1) = (
        path.at(0.0).x0[0],
        path.at(path.move_start_s + path.move_duration_s).x0[0],
    );
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..=50 {
        let y = y0 + (y1 - y0) * i as f64 / 50.0;
        let th = model.inverse_kinematics(Vector2::new(y, z), cfg.elbow_sign())?;
        let j_inv = planar_jacobian(&chain, &mut data, th).try_inverse()?;
        let q = relative_angles(th);
        let m = chain::crba(&chain, &mut data, q.as_slice());
        let m = Matrix2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
        let lambda = j_inv.transpose() * m * j_inv;
        let xi = lambda[(1, 1)] / (2.0 * reference_mass_kg);
        lo = lo.min(xi);
        hi = hi.max(xi);
    }
    lo.is_finite().then_some((lo, hi))
}

/// The mean normal force while touching, over the sliding span, against the target's press
/// Kz × depth; None when the run faulted or never touched. The touching mean, not the time
/// average: a runaway contact bounces, and its time average is held near Kz × depth by the
/// target's own impulse balance while each touch hits with many times it.
pub fn press_ratio(cfg: &RunConfig, out: &crate::outcome::RunOutput) -> Option<f64> {
    if out.fault.is_some() {
        return None;
    }
    let (_, touching) = contact_share(&out.trace)?;
    Some(touching / kz_depth_n(cfg)?)
}
