//! What closed-form models predict beside what was simulated: the 1-DOF law's ideal response
//! (28) for `theory/joint2/q_rad`, and the path a tip centre resting on the surface traces.

use crate::channels::{self, Trace};
use crate::params::RunConfig;
use controllers::Law;

/// The ideal response beside the simulated one (Fig. 6): for the 1-DOF law (28), the target
/// impedance with no external force, I_t (θ̈ − θ̈0) + B (θ̇ − θ̇0) + K (θ − θ0) = 0, from the
/// plant's initial angle at rest, driven by the recorded θ0(t) (held over each record period),
/// integrated by RK4 at the record period: `theory/joint2/q_rad`.
pub fn add_theory(cfg: &RunConfig, trace: &mut Trace) {
    let Law::Joint(t) = cfg.controller.law else {
        return;
    };
    let (Some(q0), Some(q)) = (
        trace.channel(channels::X0_M.y).map(<[f64]>::to_vec),
        trace.channel(channels::Q_RAD.at(0)),
    ) else {
        return;
    };
    let Some(&start) = q.first() else { return };
    let h = cfg.record_ns as f64 * 1e-9;
    let (m, b, k) = (t.inertia_kgm2, t.damping_nms_rad, t.stiffness_nm_rad);
    let mut x = [start, 0.0];
    let mut theory = Vec::with_capacity(q0.len());
    for &target in &q0 {
        theory.push(x[0]);
        let f = |s: [f64; 2]| [s[1], (-b * s[1] - k * (s[0] - target)) / m];
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
        let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
        let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    trace.names.push(channels::THEORY_Q2_RAD.into());
    trace.data.push(theory);
}

/// Height of the tip centre resting on the surface (and bump) at `y`.
pub fn traced_height(cfg: &RunConfig, y: f64) -> Option<f64> {
    let s = cfg.env.surface?;
    let r = cfg.env.contact?.tip_radius_m;
    let flat = s.height_m + r;
    Some(match cfg.env.obstacle {
        Some(o) => {
            let d = y - o.y_m;
            let rr = o.radius_m + r;
            if d.abs() < rr {
                flat.max(s.height_m + (rr * rr - d * d).sqrt())
            } else {
                flat
            }
        }
        None => flat,
    })
}
