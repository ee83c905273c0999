//! What closed-form models predict beside what was simulated: the 1-DOF law's ideal response
//! (28) for `theory/joint2/q_rad`, the Cartesian law's free-space response (13)–(21) for
//! `theory/tip/pos_m`, and the path a tip centre resting on the surface traces.

use crate::channels::{self, Trace};
use crate::params::RunConfig;
use controllers::chain::{self, relative_angles, ChainData, SerialChain};
use controllers::model::soft_sign;
use controllers::Law;
use nalgebra::{Matrix2, Vector2};

/// The paper's planar arm `chain` at the recorded absolute angles θ = (θ2, θ3): its (y, z) tip
/// Jacobian in the chain's relative coordinates q = (θ2, θ3 − θ2), whose transpose maps a tip
/// force to the motor torques (and the tip left in `data.tip_m`).
pub(crate) fn planar_jacobian(
    chain: &SerialChain,
    data: &mut ChainData,
    theta: Vector2<f64>,
) -> Matrix2<f64> {
    let q = relative_angles(theta);
    let j = chain::tip_jacobian(chain, data, q.as_slice());
    Matrix2::new(j[(1, 0)], j[(1, 1)], j[(2, 0)], j[(2, 1)])
}

/// The channels computed after the run: the tip's free-space theory, the actuators' energy
/// ([`super::energy`]), and for the 1-DOF law its ideal step response.
///
/// The ideal response beside the simulated one (Fig. 6): for the 1-DOF law (28), the target
/// impedance with no external force, I_t (θ̈ − θ̈0) + B (θ̇ − θ̇0) + K (θ − θ0) = 0, from the
/// plant's initial angle at rest, driven by the recorded θ0(t) (held over each record period),
/// integrated by RK4 at the record period: `theory/joint2/q_rad`.
pub fn add_theory(cfg: &RunConfig, trace: &mut Trace) {
    add_tip_theory(cfg, trace);
    super::energy::add_energy(cfg, trace);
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

/// Whether nothing but the law acts on the tip: the Cartesian law with no surface, obstacle,
/// pendulum or applied load, so that Fe = 0 in (15).
pub fn free_space(cfg: &RunConfig) -> bool {
    let e = &cfg.env;
    matches!(cfg.controller.law, Law::Cartesian(_))
        && e.surface.is_none()
        && e.obstacle.is_none()
        && e.pendulum.is_none()
        && cfg.external.is_empty()
}

/// The Cartesian law's task axes in the world, each with its target (M, B, K): (y, z) on the
/// planar arm, (x, y, z) on the 3-DOF arm. None for another law.
pub fn task_axes(cfg: &RunConfig) -> Option<Vec<(usize, f64, f64, f64)>> {
    if let Some(s) = &cfg.spatial {
        let t = s.target()?;
        return Some(
            (0..3)
                .map(|i| (i, t.mass_kg[i], t.damping_n_s_m[i], t.stiffness_n_m[i]))
                .collect(),
        );
    }
    let Law::Cartesian(t) = cfg.controller.law else {
        return None;
    };
    Some(
        (0..2)
            .map(|i| (i + 1, t.mass_kg[i], t.damping_n_s_m[i], t.stiffness_n_m[i]))
            .collect(),
    )
}

/// The plan X0 at `t_s` on world axis `axis`: (X0, Ẋ0, Ẍ0), the path drawn in its plane.
pub fn x0_on_axis(cfg: &RunConfig, t_s: f64, axis: usize) -> (f64, f64, f64) {
    let r = cfg.controller.path.at(t_s);
    let p = cfg.path_plane();
    (
        p.point(r.x0[0], r.x0[1])[axis],
        p.vector(r.xd0[0], r.xd0[1])[axis],
        p.vector(r.xdd0[0], r.xdd0[1])[axis],
    )
}

/// The free-space response of the Cartesian law beside the simulated tip, (13)–(21): with
/// Fe = 0, (15) leaves the error e = X − X0 to the target alone, per axis,
///
///   ë + M⁻¹B ė + M⁻¹K e = −Ẍ0 (when the law does not feed Ẍ0 forward; 0 when it does),
///
/// from the plant's initial tip at rest (e(0) = X(0) − X0(0), ė(0) = −Ẋ0(0)), with Ẍ0 the plan's
/// exact value, integrated by RK4 over each record interval: `theory/tip/pos_m` = X0 + e, on
/// every task axis (x too on the 3-DOF arm). With critical damping, (20), the feed-forward
/// response is e = (e0 + (ė0 + ω e0) t) e^{−ωt}: no overshoot.
fn add_tip_theory(cfg: &RunConfig, trace: &mut Trace) {
    let Some(axes) = task_axes(cfg) else {
        return;
    };
    if !free_space(cfg) {
        return;
    }
    let ff = cfg.controller.feed_forward;
    let time = trace.time_s();
    let mut cols = Vec::with_capacity(axes.len());
    for &(axis, m, b, k) in &axes {
        let Some(&tip0) = trace
            .channel(channels::TIP_POS_M.world_axis(axis))
            .and_then(<[f64]>::first)
        else {
            return;
        };
        let (x00, xd00, _) = x0_on_axis(cfg, time[0], axis);
        let mut x = [tip0 - x00, -xd00];
        let drive = |ts: f64| {
            if ff {
                0.0
            } else {
                -x0_on_axis(cfg, ts, axis).2
            }
        };
        let mut col = Vec::with_capacity(time.len());
        for (i, &ts) in time.iter().enumerate() {
            col.push(x0_on_axis(cfg, ts, axis).0 + x[0]);
            let Some(&next) = time.get(i + 1) else { break };
            let h = next - ts;
            let f = |s: [f64; 2], tt: f64| [s[1], (-b * s[1] - k * s[0]) / m + drive(tt)];
            let k1 = f(x, ts);
            let k2 = f(
                [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]],
                ts + 0.5 * h,
            );
            let k3 = f(
                [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]],
                ts + 0.5 * h,
            );
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]], ts + h);
            for j in 0..2 {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        cols.push((axis, col));
    }
    for (axis, col) in cols {
        trace
            .names
            .push(channels::THEORY_TIP_POS_M.world_axis(axis).into());
        trace.data.push(col);
    }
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

/// The force the controller's error in Coulomb friction makes the arm push its environment
/// with, per sample: the model compensates its identified Cf, the plant has the true one, and the
/// difference ΔCf, in the direction each joint moves, is an extra motor torque Δτ = (ΔCf2 s2,
/// ΔCf3 s3) (s the sign of each joint's own rate) that the environment takes up, F = −J⁻ᵀ Δτ
/// (J the chain's, of the relative angles: in the paper's absolute angles ΔQ = (ΔCf2 s2 −
/// ΔCf3 s3, ΔCf3 s3) and J_θ, the same F). Zero on a perfect model. (Fy, Fz) per row, for the
/// 2-DOF arm.
pub fn friction_error_force(cfg: &RunConfig, trace: &Trace) -> Option<Vec<[f64; 2]>> {
    if !cfg.plant.paper_arm() {
        return None;
    }
    let (m, p) = (cfg.controller.model, &cfg.plant);
    let d2 = m.link2.coulomb_nm - p.link2.coulomb_nm;
    let d3 = m.link3?.coulomb_nm - p.link3?.coulomb_nm;
    let (q2, q3) = (
        trace.channel(channels::Q_RAD.at(0))?,
        trace.channel(channels::Q_RAD.at(1))?,
    );
    let (w2, w3) = (
        trace.channel(channels::QD_RAD_S.at(0))?,
        trace.channel(channels::QD_RAD_S.at(1))?,
    );
    let chain = SerialChain::dd2(&m);
    let mut data = chain.data();
    let mut out = Vec::with_capacity(q2.len());
    for k in 0..q2.len() {
        let (s2, s3) = (w2[k].signum(), (w3[k] - w2[k]).signum());
        // The motor torques ΔCf s; J of the relative angles maps them: J⁻ᵀ τ = J_θ⁻ᵀ ΔQ.
        let dtau = Vector2::new(d2 * s2, d3 * s3);
        let f = planar_jacobian(&chain, &mut data, Vector2::new(q2[k], q3[k]))
            .transpose()
            .try_inverse()
            .map_or(Vector2::zeros(), |jit| jit * dtau);
        out.push([-f[0], -f[1]]);
    }
    Some(out)
}

/// What (31) leaves out of (11) on the plant's true motion: the RMS, over the samples in
/// contact where a path was recovered, of K⁻¹(M(Ẍ − Ẍ0) + B(Ẋ − Ẋ0)) (central differences over
/// ±10 rows), per sample, both axes.
pub fn impedance_terms_rms_m(cfg: &RunConfig, trace: &Trace) -> Option<f64> {
    let Law::Cartesian(t) = cfg.controller.law else {
        return None;
    };
    let time = trace.time_s();
    let normal = trace.channel(channels::CONTACT_NORMAL_N)?;
    let (recovered, _) = trace.vec2(channels::SURFACE_PATH_M)?;
    let d = 10;
    let (mut se, mut n) = (0.0, 0usize);
    for axis in 0..2 {
        let x = trace.channel(channels::TIP_POS_M.axis(axis))?;
        let x0 = trace.channel(channels::X0_M.axis(axis))?;
        for k in d..x.len().saturating_sub(d) {
            if normal[k] <= 0.0 || !recovered[k].is_finite() {
                continue;
            }
            let h = time[k + d] - time[k];
            let e = |j: usize| x[j] - x0[j];
            let v = (e(k + d) - e(k - d)) / (2.0 * h);
            let a = (e(k + d) - 2.0 * e(k) + e(k - d)) / (h * h);
            let m = (t.mass_kg[axis] * a + t.damping_n_s_m[axis] * v) / t.stiffness_n_m[axis];
            se += m * m;
            n += 1;
        }
    }
    (n > 0).then(|| (se / (n as f64 / 2.0)).sqrt())
}

/// The paper chain's effective lag of the fed-back θ̈ at period T: the four-point stencil's
/// centre 1.5 T, its first-order low-pass 1/(2π f_c), the hold's mean T/2, and the output delay
/// (computation + the amplifier's 1/(2π f_a)). docs/results.md, "Where the limit lies".
pub fn paper_chain_lag_s(period_s: f64, cfg: &RunConfig) -> f64 {
    let fc = cfg.controller.control.estimator.accel_cutoff_hz;
    let lp = if fc > 0.0 {
        1.0 / (std::f64::consts::TAU * fc)
    } else {
        0.0
    };
    let a = &cfg.actuation;
    let amp = if a.amplifier_bandwidth_hz > 0.0 {
        1.0 / (std::f64::consts::TAU * a.amplifier_bandwidth_hz)
    } else {
        0.0
    };
    1.5 * period_s + lp + 0.5 * period_s + a.compute_delay_ns as f64 * 1e-9 + amp
}

/// The motor torques the target's own motion needs the instant after a release from rest, on
/// the plant's true numbers, at the run's first sample: the target accelerates the tip by
/// ẍ = M⁻¹(−K (X − X0)) (ẋ = 0: no damper, Coriolis or J̇θ̇ term), so
/// τ = M(q) J⁻¹ ẍ + g(q) + f on the plant's chain (relative coordinates: the motor torques),
/// with f each joint's sliding Coulomb friction opposing the motion that q̈ = J⁻¹ẍ starts
/// (stiction, where the plant has it, would add to it). Any chain that makes the tip follow the
/// target commands at least |τ| there; the torque to *hold* the arm at rest instead is only g(q)
/// and whatever friction spares.
/// (None for a run without the Cartesian law or a 2-DOF arm.)
pub fn release_torque_nm(cfg: &RunConfig, trace: &Trace) -> Option<[f64; 2]> {
    let Law::Cartesian(t) = cfg.controller.law else {
        return None;
    };
    cfg.plant.link3?;
    let chain = SerialChain::dd2(&cfg.plant.arm_model());
    let mut data = chain.data();
    let th = Vector2::new(
        *trace.channel(channels::Q_RAD.at(0))?.first()?,
        *trace.channel(channels::Q_RAD.at(1))?.first()?,
    );
    let q = relative_angles(th);
    let jac = planar_jacobian(&chain, &mut data, th);
    let x = Vector2::new(data.tip_m[1], data.tip_m[2]);
    let x0 = Vector2::new(
        *trace.channel(channels::X0_M.axis(0))?.first()?,
        *trace.channel(channels::X0_M.axis(1))?.first()?,
    );
    let e = x - x0;
    let xdd = Vector2::new(
        -t.stiffness_n_m[0] * e[0] / t.mass_kg[0],
        -t.stiffness_n_m[1] * e[1] / t.mass_kg[1],
    );
    let qdd = jac.lu().solve(&xdd)?;
    // The joints start to move the way q̈ points: friction opposes that, on each joint's own
    // (relative) rate.
    let m = chain::crba(&chain, &mut data, q.as_slice()).clone();
    let g = chain::gravity(&chain, &mut data, q.as_slice()).clone();
    let tau = Vector2::from_fn(|i, _| {
        (0..2).map(|j| m[(i, j)] * qdd[j]).sum::<f64>()
            + g[i]
            + chain.joints[i].coulomb_nm * soft_sign(qdd[i], chain.coulomb_band_rad_s)
    });
    Some([tau[0], tau[1]])
}

/// The paper's point-contact press on a flat surface: Kz × depth, depth the distance from X0's
/// start up to the surface's contact height (its top face + the tip radius). None without a
/// surface, a tip, or the Cartesian law.
pub fn kz_depth_n(cfg: &RunConfig) -> Option<f64> {
    let Law::Cartesian(t) = cfg.controller.law else {
        return None;
    };
    let (surface, contact) = (cfg.env.surface?, cfg.env.contact?);
    let depth = surface.height_m + contact.tip_radius_m - cfg.controller.path.start[1];
    Some(t.stiffness_n_m[1] * depth)
}

/// What the surface's friction pushes the tip into the surface with, per sample: the contact
/// force acts at the contact point, a tip radius r below the tip centre the arm's kinematics
/// end at, so the tangential (friction) force F_t adds a moment M = r F_t about the tip
/// centre, which link 3 takes up: τ = (M, M) on the motors (link 3's angle is q2 + q3; (0, M) in
/// the paper's absolute angles). Held by the law's spring, the contact force changes by
/// ΔF = −J⁻ᵀ τ — the paper's point-contact
/// F_z = K_z × depth leaves it out. (Fy, Fz) per row, from the plant's true tangential force;
/// None without a surface or link 3.
pub fn tip_friction_moment_force(cfg: &RunConfig, trace: &Trace) -> Option<Vec<[f64; 2]>> {
    let r = cfg.env.contact?.tip_radius_m;
    cfg.env.surface?;
    cfg.plant.link3?;
    // The planar arm's closed forms (a URDF arm's tip moment is not modelled here).
    if !cfg.plant.paper_arm() {
        return None;
    }
    let chain = SerialChain::dd2(&cfg.plant.arm_model());
    let mut data = chain.data();
    let (q2, q3) = (
        trace.channel(channels::Q_RAD.at(0))?,
        trace.channel(channels::Q_RAD.at(1))?,
    );
    let ft = trace.channel(channels::FORCE_TRUE_N.y)?;
    let mut out = Vec::with_capacity(q2.len());
    for k in 0..q2.len() {
        // A moment on link 3 turns both motors' coordinates: τ = (M, M).
        let m = Vector2::new(r * ft[k], r * ft[k]);
        let f = planar_jacobian(&chain, &mut data, Vector2::new(q2[k], q3[k]))
            .transpose()
            .try_inverse()
            .map_or(Vector2::zeros(), |jit| -(jit * m));
        out.push([f[0], f[1]]);
    }
    Some(out)
}

/// x(t) of M ẍ + B ẋ + K x = 0 from x(0) = a, ẋ(0) = 0 (underdamped or not).
pub fn released_response(m: f64, b: f64, k: f64, a: f64, t: f64) -> f64 {
    let wn = (k / m).sqrt();
    let z = b / (2.0 * (k * m).sqrt());
    if z < 1.0 {
        let wd = wn * (1.0 - z * z).sqrt();
        a * (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin())
    } else {
        // Critically damped limit is enough for the worlds shipped (none is overdamped).
        a * (-wn * t).exp() * (1.0 + wn * t)
    }
}
