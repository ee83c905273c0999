//! What a run is judged by: the step response's fit (Fig. 6), the per-axis fit of a released
//! oscillation (Fig. 8), the impact model of the collision (Figs. 12–13), how a surface-following
//! run kept contact and recovered the shape (Figs. 9–11); the one-screen summary of a run and
//! the row of a sweep's table.

use super::energy;
use super::fit::{fit_second_order, SecondOrderFit};
use super::theory::{
    free_space, kz_depth_n, release_torque_nm, tip_friction_moment_force, traced_height,
};
use super::torque::{torque_quality, JointTorque, HF_CUTOFF_HZ};
use super::tracking::tracking_report;
use crate::channels::{self, Trace};
use crate::outcome::RunOutput;
use crate::params::RunConfig;
use controllers::Law;
use std::fmt::Write;

/// The 1-DOF step response against its target: fitted (fn, ζ) of θ − θ0 after the last change
/// of θ0, and the RMS difference from `theory/joint2/q_rad` over the same span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Fitted (fn, ζ), if the response could be fitted.
    pub fit: Option<SecondOrderFit>,
    /// RMS of θ − the theory's θ, rad.
    pub rms_from_theory_rad: f64,
    /// The last change of θ0, rad.
    pub step_rad: f64,
}

/// The 1-DOF step report of a joint-law run (None for other laws).
pub fn step_report(cfg: &RunConfig, trace: &Trace) -> Option<StepReport> {
    let Law::Joint(_) = cfg.controller.law else {
        return None;
    };
    let q = trace.channel(channels::Q_RAD.at(0))?;
    let q0 = trace.channel(channels::X0_M.y)?;
    let th = trace.channel(channels::THEORY_Q2_RAD)?;
    let from = (1..q0.len())
        .rev()
        .find(|&k| q0[k] != q0[k - 1])
        .unwrap_or(0);
    let step = q0[from] - q0[from.saturating_sub(1)];
    let h_ns = trace
        .time_ns
        .get(1)
        .map_or(1, |t| t - trace.time_ns[0])
        .max(1);
    let every = (10_000_000 / h_ns).max(1) as usize;
    let e: Vec<f64> = (from..q.len())
        .step_by(every)
        .map(|k| q[k] - q0[k])
        .collect();
    let fit = fit_second_order(&e, every as f64 * h_ns as f64 * 1e-9);
    let n = (q.len() - from).max(1) as f64;
    let rms = ((from..q.len()).map(|k| (q[k] - th[k]).powi(2)).sum::<f64>() / n).sqrt();
    Some(StepReport {
        fit,
        rms_from_theory_rad: rms,
        step_rad: step,
    })
}

/// Tip deviation from X0 on one axis (0 = y, 1 = z), decimated to `decim_ns`, from `from_s` on.
pub fn deviation(
    trace: &Trace,
    axis: usize,
    from_s: f64,
    decim_ns: i64,
) -> Option<(Vec<f64>, f64)> {
    let tip = trace.channel(channels::TIP_POS_M.axis(axis))?;
    let x0 = trace.channel(channels::X0_M.axis(axis))?;
    let step = trace
        .time_ns
        .get(1)
        .map(|t| t - trace.time_ns[0])
        .unwrap_or(1)
        .max(1);
    let every = (decim_ns / step).max(1) as usize;
    let start = trace
        .time_ns
        .iter()
        .position(|&t| t as f64 * 1e-9 >= from_s)?;
    let e: Vec<f64> = (start..trace.len())
        .step_by(every)
        .map(|k| tip[k] - x0[k])
        .collect();
    Some((e, (every as i64 * step) as f64 * 1e-9))
}

/// Per-axis (fn, ζ) of the released oscillation of the tip about X0.
pub fn fit_axes(trace: &Trace) -> [Option<SecondOrderFit>; 2] {
    [0, 1].map(|axis| {
        deviation(trace, axis, 0.0, 10_000_000).and_then(|(e, h)| fit_second_order(&e, h))
    })
}

/// The one-screen summary of a run: its rates, encoders, wall-time split, saturation and energy
/// books, then what it is judged by.
pub fn summary(cfg: &RunConfig, out: &RunOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "world      {} — {}", cfg.name, cfg.description);
    s.push_str(&provenance_lines(cfg, &[]));
    s.push_str(&case_summary(cfg, out));
    s
}

/// The provenance fields of `cfg` as the summary prints them (the model's numbers to six
/// significant digits; the recording's properties keep them whole), but `skip` and the world
/// and case names.
pub fn provenance_lines(cfg: &RunConfig, skip: &[&str]) -> String {
    let mut s = String::new();
    for (field, value) in summary_provenance(cfg) {
        if !matches!(field, "world" | "case") && !skip.contains(&field) && !value.is_empty() {
            let _ = writeln!(s, "           {field}: {value}");
        }
    }
    s
}

/// [`RunConfig::provenance_fields`] with the model's numbers to the digits that mean something.
pub fn summary_provenance(cfg: &RunConfig) -> Vec<(&'static str, String)> {
    let mut fields = cfg.provenance_fields();
    let m = &cfg.controller.model;
    let link = |l: &controllers::LinkParams| {
        format!(
            "I {} kg·m², D {} N·m·s/rad, Cf {} N·m",
            sig6(l.inertia_kgm2),
            sig6(l.viscous_nms_rad),
            sig6(l.coulomb_nm)
        )
    };
    let mut numbers = format!("link2: {}", link(&m.link2));
    if let Some(l3) = &m.link3 {
        numbers.push_str(&format!("; link3: {}", link(l3)));
    }
    if let Some(u) = cfg.urdf_numbers() {
        numbers = u;
    }
    // The improved chain's eleven keys, named as the world names them (the recording keeps them).
    let chain = crate::input::file::IMPROVED_CHAIN.join(" ");
    for f in &mut fields {
        match f.0 {
            "model_numbers" => f.1 = numbers.clone(),
            "overrides" if f.1.contains(&chain) => {
                f.1 = f.1.replace(
                    &chain,
                    "chain='improved' (its 11 keys: input::file::IMPROVED_CHAIN)",
                );
            }
            _ => {}
        }
    }
    fields
}

/// `x` to six significant digits, trailing zeros dropped (0.187101, 0.057, 0.4998).
fn sig6(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (5 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// One run's summary without its provenance: how it ran, its torque and its judged numbers.
pub fn case_summary(cfg: &RunConfig, out: &RunOutput) -> String {
    let mut s = String::new();
    for part in [
        run_lines,
        axis_lines,
        force_lines,
        collision_lines,
        step_lines,
        contact_lines,
        tracking_lines,
    ] {
        part(&mut s, cfg, out);
    }
    s
}

/// What ran, how fast, and its books.
fn run_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    let sim_s = cfg.duration_ns as f64 * 1e-9;
    let wall = out.wall.as_secs_f64();
    let t = &out.timing;
    let _ = writeln!(
        s,
        "run        {sim_s:.3} s simulated in {wall:.3} s wall: {:.1}× real time (physics {:.3} s, sensors {:.3}, control {:.3}, recording {:.3})",
        sim_s / wall.max(1e-9),
        t.physics.as_secs_f64(),
        t.sensors.as_secs_f64(),
        t.control.as_secs_f64(),
        t.recording.as_secs_f64()
    );
    let _ = writeln!(
        s,
        "rates      control {} ms ({} ticks), physics {} µs × {} solver substeps ({} steps); encoders {} p/r on a {} Hz clock, edges per joint {:?}",
        cfg.control_ns as f64 * 1e-6,
        out.control_ticks,
        cfg.physics_step_ns as f64 * 1e-3,
        cfg.solver_substeps,
        out.physics_steps,
        cfg.encoder.pulses_per_rev,
        cfg.encoder.clock_hz,
        &out.encoder_edges
    );
    // The controller's clamp (its model's limits) per control tick, the actuator's own limit
    // per physics step: a torque the plant clipped although the controller did not.
    for (i, q) in torques(cfg, out).iter().enumerate() {
        let _ = writeln!(
            s,
            "torque     joint{}: peak |τ| {:.2} N·m, tick RMS {:.3} N·m, at the clamp {} of {} ticks ({:.1} %), above {HF_CUTOFF_HZ:.0} Hz {:.1} % of the power; clipped by the actuator in {} physics steps",
            out.first_joint + i,
            q.peak_nm,
            q.tick_rms_nm,
            q.clamped_ticks,
            q.ticks,
            100.0 * q.clamped_share,
            100.0 * q.hf_share,
            out.saturated_steps[i]
        );
    }
    if cfg.controller.control.adapt_coulomb.is_some() {
        let m = cfg.controller.model;
        let _ = writeln!(
            s,
            "adapt      Coulomb friction learnt online: joint2 {:.5} N·m (model {:.5}, plant {:.5}), joint3 {:.6} N·m (model {:.6}, plant {:.6})",
            out.model_coulomb_end_nm[0],
            m.link2.coulomb_nm,
            cfg.plant.link2.coulomb_nm,
            out.model_coulomb_end_nm[1],
            m.link3.map_or(0.0, |l| l.coulomb_nm),
            cfg.plant.link3.map_or(0.0, |l| l.coulomb_nm)
        );
    }
    if let Some(f) = &out.fault {
        let _ = writeln!(s, "FAULT      {f}");
    }
    let _ = writeln!(
        s,
        "energy     largest unexplained gain {:.4} J over {:.3} J of work exchanged",
        out.max_energy_excess_j, out.work_exchanged_j
    );
}

/// The torque-quality figures of each motor the run drove (`analysis::torque`).
pub fn torques(cfg: &RunConfig, out: &RunOutput) -> Vec<JointTorque> {
    torque_quality(&out.commands, out.joints, cfg.control_ns as f64 * 1e-9)
}

/// A free Cartesian run: the released oscillation per axis against the target.
fn axis_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    // A released oscillation about a fixed X0 (a planned motion is judged by `tracking_lines`).
    let free = free_space(cfg) && cfg.controller.path.plan.is_none();
    if let (Law::Cartesian(target), true) = (cfg.controller.law, free) {
        let f = target.natural_frequency_hz();
        let z = target.damping_ratio();
        let fits = fit_axes(&out.trace);
        for (i, name) in ["y", "z"].iter().enumerate() {
            match fits[i] {
                Some(fit) => {
                    let _ = writeln!(
                        s,
                        "axis {name}     assigned fn {:.3} Hz ζ {:.3}; fitted from tip − X0: fn {:.3} Hz ({:+.1} %), ζ {:.3} ({:+.1} %)",
                        f[i], z[i], fit.fn_hz, 100.0 * (fit.fn_hz / f[i] - 1.0), fit.zeta, 100.0 * (fit.zeta / z[i] - 1.0)
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "axis {name}     assigned fn {:.3} Hz ζ {:.3}; no oscillation to fit",
                        f[i], z[i]
                    );
                }
            }
        }
        if let Some(t) = release_torque_nm(cfg, &out.trace) {
            let _ = writeln!(
                s,
                "release    the target's motion needs |τ| ≥ {:.2} / {:.2} N·m at the release (I J⁻¹ẍ + g + Coulomb, the plant's numbers): a floor for the peak of any chain that realises it",
                t[0].abs(),
                t[1].abs()
            );
        }
    }
}

/// Free-space tracking against (13)–(21), and the actuators' energy.
fn tracking_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    if let Some(t) = tracking_report(cfg, &out.trace) {
        let _ = writeln!(
            s,
            "tracking   tip − theory (13)–(21): RMS {:.2} mm = {:.1} % of the {:.1} mm initial offset; overshoot of the decay {:.2} mm (one pulse at the tip {:.2} mm); |X − X0| while X0 moves: RMS {:.2} mm",
            1e3 * t.rms_from_theory_m,
            100.0 * t.rms_from_theory_m / t.offset0_m.max(1e-12),
            1e3 * t.offset0_m,
            1e3 * t.overshoot_m,
            1e3 * t.quantization_m,
            1e3 * t.moving_rms_m
        );
        if cfg.spatial.is_some() {
            let [x, y, z] = t.rms_per_axis_m.map(|v| 1e3 * v);
            let _ = writeln!(
                s,
                "           per axis: tip − theory RMS x {x:.2} mm, y {y:.2} mm, z {z:.2} mm"
            );
        }
    }
    if let Some(e) = energy::measured_j(cfg, &out.trace).and_then(|v| v.last().copied()) {
        // The model's prediction is already a channel of the trace (`analysis::energy`).
        let pred = out
            .trace
            .channel(channels::THEORY_ENERGY_J)
            .and_then(|v| v.last().copied());
        let _ = match pred {
            Some(p) => writeln!(
                s,
                "actuators  ∫Σ|τᵢθ̇ᵢ| dt = {e:.3} J measured (applied torque, true rates); the model along the plan {p:.3} J ({:+.1} %)",
                100.0 * (p / e - 1.0)
            ),
            None => writeln!(s, "actuators  ∫Σ|τᵢθ̇ᵢ| dt = {e:.3} J measured (applied torque, true rates)"),
        };
    }
}

/// The external force: its peak and the sensorless estimate's RMS error.
fn force_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    if let (Some(ty), Some(ey)) = (
        out.trace.channel(channels::FORCE_TRUE_N.y),
        out.trace.channel(channels::FORCE_EST_N.y),
    ) {
        let tz = out.trace.channel(channels::FORCE_TRUE_N.z).unwrap_or(&[]);
        let ez = out.trace.channel(channels::FORCE_EST_N.z).unwrap_or(&[]);
        let peak = ty
            .iter()
            .zip(tz)
            .map(|(a, b)| a.hypot(*b))
            .fold(0.0, f64::max);
        if peak > 0.0 {
            let rms = (ty.iter().zip(ey).map(|(a, b)| (a - b).powi(2)).sum::<f64>()
                + tz.iter().zip(ez).map(|(a, b)| (a - b).powi(2)).sum::<f64>())
                / ty.len().max(1) as f64;
            let _ = writeln!(
                s,
                "force      peak true external {peak:.3} N; sensorless estimate RMS error {:.3} N",
                rms.sqrt()
            );
        }
        // The contact judged while X0 slides: a surface's (the pendulum's pad is judged by its
        // momentum, below).
        if let (true, Some(p), Some(w)) = (
            cfg.env.surface.is_some(),
            force_vs_period_truth(cfg, &out.trace),
            force_vs_window_truth(cfg, &out.trace, 20_000_000),
        ) {
            let (from_s, to_s) = judged_span_s(&out.trace);
            let touching = contact_share(&out.trace).map_or(String::new(), |(share, mean)| {
                format!(
                    " ({:.4} N while touching, {:.1} % of the span)",
                    mean,
                    100.0 * share
                )
            });
            let _ = writeln!(
                s,
                "           judged from {from_s:.1} s to {}: mean normal {:.4} N over the span{touching}; the estimate's RMS error against the truth averaged per control period {:.3} N ({:.0} %), over 20 ms {:.3} N ({:.1} %)",
                if to_s.is_finite() { format!("{to_s:.1} s") } else { "the end".into() },
                p.0, p.1, 100.0 * p.1 / p.0, w.1, 100.0 * w.1 / w.0
            );
            if let Some((press, moment)) = surface_theory_n(cfg, &out.trace) {
                let _ = writeln!(
                    s,
                    "           theory: Kz × depth {press:.4} N (the paper's point contact; measured {:+.1} %); + the tip's friction moment {moment:+.4} N = {:.4} N ({:+.1} %)",
                    100.0 * (p.0 / press - 1.0),
                    press + moment,
                    100.0 * (p.0 / (press + moment) - 1.0)
                );
            } else if let Some(press) = kz_depth_n(cfg) {
                // A URDF arm: the point contact, and in series with a compliant surface's
                // stiffness k_s, F = Kz k_s / (Kz + k_s) × depth.
                let series = match (
                    cfg.env.surface.and_then(|s| s.stiffness_n_m),
                    cfg.controller.law,
                ) {
                    (Some(ks), Law::Cartesian(t)) => {
                        let kz = t.stiffness_n_m[1];
                        format!(
                            "; in series with the surface's {ks:.0} N/m {:.4} N ({:+.1} %)",
                            press * ks / (kz + ks),
                            100.0 * (p.0 / (press * ks / (kz + ks)) - 1.0)
                        )
                    }
                    _ => String::new(),
                };
                let _ = writeln!(
                    s,
                    "           theory: Kz × depth {press:.4} N (the paper's point contact; measured {:+.1} %){series}",
                    100.0 * (p.0 / press - 1.0)
                );
            }
        }
    }
}

/// A collision run: the impact model against what the pendulum received; with collision
/// detection, its delay and the force before the reaction.
fn collision_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    if let Some(c) = collision_report(cfg, out) {
        s.push_str(&collision_summary(&c));
    }
    if let Some(d) = super::detection::detection_report(cfg, out) {
        s.push_str(&super::detection::detection_summary(cfg, &d));
    }
}

/// A 1-DOF run: the step response against the assigned fn and ζ.
fn step_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    if let (Some(r), Law::Joint(t)) = (step_report(cfg, &out.trace), cfg.controller.law) {
        let f = (t.stiffness_nm_rad / t.inertia_kgm2).sqrt() / std::f64::consts::TAU;
        let z = t.damping_nms_rad / (2.0 * (t.stiffness_nm_rad * t.inertia_kgm2).sqrt());
        match r.fit {
            Some(fit) => {
                let _ = writeln!(
                    s,
                    "step       θ0 step {:.3} rad; assigned fn {f:.3} Hz ζ {z:.3}; fitted fn {:.3} Hz ({:+.1} %), ζ {:.3} ({:+.1} %); RMS from the ideal response {:.4} rad",
                    r.step_rad, fit.fn_hz, 100.0 * (fit.fn_hz / f - 1.0), fit.zeta, 100.0 * (fit.zeta / z - 1.0), r.rms_from_theory_rad
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "step       no oscillation to fit; RMS from the ideal response {:.4} rad",
                    r.rms_from_theory_rad
                );
            }
        }
    }
}

/// A surface-following run: contact kept, shape recovered.
fn contact_lines(s: &mut String, cfg: &RunConfig, out: &RunOutput) {
    if let Some(c) = contact_report(cfg, out) {
        let _ = writeln!(
            s,
            "contact    longest gap {:.3} s (from {:.3} s); tip rose {:.1} mm, ended at y = {:.3} m; peak normal force on the bump {:.2} N",
            c.longest_gap_s, c.gap_start_s, 1e3 * c.max_tip_rise_m, c.final_tip_y_m, c.peak_bump_force_n
        );
        if cfg.spatial.is_some() {
            let _ = writeln!(
                s,
                "shape      no recovered path: (29)–(31) is the planar law's, the 3-DOF arm's controller recovers none"
            );
            return;
        }
        let _ = writeln!(
            s,
            "shape      recovered path ({:?}): RMS {:.2} mm from the true tip path, {:.2} mm (vertical) from the traced surface",
            cfg.controller.shape,
            1e3 * c.recovered_vs_tip_rms_m,
            1e3 * c.recovered_vs_surface_rms_m
        );
    }
}

/// What one collision run did to the pendulum, and what the apparent-inertia impact model
/// predicts for it.
///
/// Impact model (the contact lasts π√(m/k) ≈ tens of ms, short against the target impedance's
/// period, so the spring and damper to X0 add little): two bodies meeting at speed v along y, the
/// arm with apparent mass m_a at the tip, the bob with effective mass m_b = I_pivot / L² at its
/// centre, through the pad (k, c). The momentum handed to the pendulum is
///   p = (1 + e) m_a m_b / (m_a + m_b) · v,   e = exp(−πζ/√(1 − ζ²)),  ζ = c / (2√(k m_red)).
/// m_a is the target M_y when the acceleration term is used, and the arm's own Cartesian inertia
/// along y, 1 / (e_yᵀ J I⁻¹ Jᵀ e_y) at the impact pose (true Table-3 parameters), when it is off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionReport {
    /// Time of first contact and of separation.
    pub contact_s: f64,
    /// Time of separation, s.
    pub separation_s: f64,
    /// Tip speed along y just before contact.
    pub approach_m_s: f64,
    /// Largest |pendulum angle| after contact.
    pub peak_swing_rad: f64,
    /// Momentum received: I_pivot ω / L at separation.
    pub momentum_n_s: f64,
    /// Apparent mass of the arm used in the prediction, and the predicted momentum.
    pub apparent_mass_kg: f64,
    /// The momentum the impact model predicts, N·s.
    pub predicted_n_s: f64,
    /// The restitution e the pad's damping gives.
    pub restitution: f64,
    /// The arm's apparent mass the measured momentum implies (the impact model solved for m_a).
    pub measured_mass_kg: f64,
    /// Peak contact force.
    pub peak_force_n: f64,
}

/// The collision report of a run with a pendulum (None without one, or with no contact).
pub fn collision_report(cfg: &RunConfig, out: &RunOutput) -> Option<CollisionReport> {
    let pd = cfg.env.pendulum?;
    let tr = &out.trace;
    let t = tr.time_s();
    let normal = tr.channel(channels::CONTACT_NORMAL_N)?;
    let angle = tr.channel(channels::PENDULUM_ANGLE_RAD)?;
    let rate = tr.channel(channels::PENDULUM_RATE_RAD_S)?;
    // The stroke: the bob swings along y about x, along x about y (across the planar arm's
    // plane, axis 1's direction on the 3-DOF arm).
    let stroke = match pd.axis {
        crate::params::PendulumAxis::X => 1,
        crate::params::PendulumAxis::Y => 0,
    };
    let tip_s = tr.channel(channels::TIP_POS_M.world_axis(stroke))?;
    let (first, sep) = super::detection::contact_span(normal)?;
    let sep = sep?;
    let l = pd.rod_length_m;
    let i_pivot = pd.pivot_inertia_kgm2();
    let m_b = i_pivot / (l * l);
    let momentum = i_pivot * rate[sep] / l;
    let peak_swing = angle[first..].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let peak_force = normal[first..sep].iter().fold(0.0_f64, |a, v| a.max(*v));
    let k0 = first.saturating_sub(2);
    let approach = (tip_s[first] - tip_s[k0]) / (t[first] - t[k0]).max(1e-12);
    let m_a = match (cfg.controller.law, &cfg.spatial) {
        (Law::Cartesian(_), Some(sp)) if cfg.controller.control.acceleration_term => {
            sp.target()?.mass_kg[stroke]
        }
        (Law::Cartesian(target), None) if cfg.controller.control.acceleration_term => {
            target.mass_kg[0]
        }
        _ => own_inertia_along(cfg, tr, first, stroke)?,
    };
    let m_red = m_a * m_b / (m_a + m_b);
    let zeta = pd.pad_damping_n_s_m / (2.0 * (pd.pad_stiffness_n_m * m_red).sqrt());
    let e = if zeta < 1.0 {
        (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp()
    } else {
        0.0
    };
    // p = (1 + e) m_red v  →  m_red, then m_a = m_red m_b / (m_b − m_red).
    let m_red_meas = momentum / ((1.0 + e) * approach);
    let measured_mass = if m_red_meas < m_b {
        m_red_meas * m_b / (m_b - m_red_meas)
    } else {
        f64::INFINITY
    };
    Some(CollisionReport {
        contact_s: t[first],
        separation_s: t[sep],
        approach_m_s: approach,
        peak_swing_rad: peak_swing,
        momentum_n_s: momentum,
        apparent_mass_kg: m_a,
        predicted_n_s: (1.0 + e) * m_red * approach,
        restitution: e,
        measured_mass_kg: measured_mass,
        peak_force_n: peak_force,
    })
}

/// The arm's own inertia at the tip along world axis `axis` at row `row`, 1 / (e J M⁻¹ Jᵀ e)
/// with the plant's true numbers, on the plant's chain (the recorded absolute θ2, θ3 of the
/// paper's arms as relative coordinates).
fn own_inertia_along(cfg: &RunConfig, tr: &Trace, row: usize, axis: usize) -> Option<f64> {
    let layout = channels::Layout::of(cfg);
    let q: Vec<f64> = (0..layout.joints)
        .map(|i| tr.channel(layout.joint(channels::Q_RAD, i)).map(|c| c[row]))
        .collect::<Option<_>>()?;
    let chain = cfg.plant.chain();
    let mut rel = q.clone();
    if cfg.plant.paper_arm() {
        let last = rel.len() - 1;
        rel[last] -= q[last - 1];
    }
    let mut data = chain.data();
    let m = controllers::chain::crba(&chain, &mut data, &rel).clone();
    let j = controllers::chain::tip_jacobian(&chain, &mut data, &rel).clone();
    let row = j.row(axis).into_owned();
    let lambda_inv = (&row * m.try_inverse()? * row.transpose())[(0, 0)];
    Some(1.0 / lambda_inv)
}

/// The collision lines of the summary.
pub fn collision_summary(c: &CollisionReport) -> String {
    format!(
        "collision  contact {:.3}–{:.3} s at {:.3} m/s, peak force {:.2} N; pendulum peak swing {:.4} rad\n           momentum received {:.4} N·s, predicted {:.4} N·s from apparent mass {:.3} kg (e {:.2}): ratio {:.2}; the momentum implies {:.3} kg\n",
        c.contact_s,
        c.separation_s,
        c.approach_m_s,
        c.peak_force_n,
        c.peak_swing_rad,
        c.momentum_n_s,
        c.predicted_n_s,
        c.apparent_mass_kg,
        c.restitution,
        c.momentum_n_s / c.predicted_n_s,
        c.measured_mass_kg
    )
}

/// How a surface-following run kept contact, and how well the shape came back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactReport {
    /// Longest stretch with no contact while X0 moves (from 0.5 s after it starts), and where
    /// it began.
    pub longest_gap_s: f64,
    /// Where the longest gap began, s.
    pub gap_start_s: f64,
    /// Largest normal force on the bump (contact point within the bump's width), if any.
    pub peak_bump_force_n: f64,
    /// Largest height of the tip above its start, and its final y.
    pub max_tip_rise_m: f64,
    /// The tip's final y, m.
    pub final_tip_y_m: f64,
    /// RMS of the recovered path (29)–(31) against the true tip path, and its vertical distance
    /// to the surface the tip centre traces (the surface and bump grown by the tip radius), over
    /// the samples in contact.
    pub recovered_vs_tip_rms_m: f64,
    /// RMS vertical distance of the recovered path to the surface, m.
    pub recovered_vs_surface_rms_m: f64,
}

/// The contact report of a run with a surface (None without one).
pub fn contact_report(cfg: &RunConfig, out: &RunOutput) -> Option<ContactReport> {
    cfg.env.surface?;
    let tr = &out.trace;
    let t = tr.time_s();
    let normal = tr.channel(channels::CONTACT_NORMAL_N)?;
    let cp_y = tr.channel(channels::CONTACT_POINT_M.y)?;
    let (ty, tz) = tr.vec2(channels::TIP_POS_M)?;
    let (ry, rz) = tr.vec2(channels::SURFACE_PATH_M)?;
    let path = &cfg.controller.path;
    let (from, to) = (
        path.move_start_s + 0.5,
        path.move_start_s + path.move_duration_s,
    );
    let (mut gap, mut gap_at, mut run_from) = (0.0_f64, f64::NAN, None::<f64>);
    let mut peak_bump = 0.0_f64;
    let (mut se_tip, mut se_surf, mut n) = (0.0, 0.0, 0usize);
    for k in 0..t.len() {
        if t[k] < from || t[k] > to {
            continue;
        }
        if normal[k] <= 0.0 {
            let s = *run_from.get_or_insert(t[k]);
            if t[k] - s > gap {
                gap = t[k] - s;
                gap_at = s;
            }
            continue;
        }
        run_from = None;
        if let Some(o) = cfg.env.obstacle {
            if (cp_y[k] - o.y_m).abs() < o.radius_m {
                peak_bump = peak_bump.max(normal[k]);
            }
        }
        if ry[k].is_finite() && rz[k].is_finite() {
            se_tip += (ry[k] - ty[k]).powi(2) + (rz[k] - tz[k]).powi(2);
            if let Some(h) = traced_height(cfg, ry[k]) {
                se_surf += (rz[k] - h).powi(2);
            }
            n += 1;
        }
    }
    let z0 = tz.first().copied().unwrap_or(0.0);
    let nn = n.max(1) as f64;
    Some(ContactReport {
        longest_gap_s: gap,
        gap_start_s: gap_at,
        peak_bump_force_n: peak_bump,
        max_tip_rise_m: tz.iter().fold(f64::NEG_INFINITY, |a, v| a.max(*v)) - z0,
        final_tip_y_m: ty.last().copied().unwrap_or(f64::NAN),
        recovered_vs_tip_rms_m: (se_tip / nn).sqrt(),
        recovered_vs_surface_rms_m: (se_surf / nn).sqrt(),
    })
}

/// One line of a sweep's summary table: the figures each kind of world is judged by (NaN where
/// they do not apply).
pub fn summary_fields(cfg: &RunConfig, out: &RunOutput) -> Vec<(&'static str, f64)> {
    let mut v = vec![
        ("sim_s", cfg.duration_ns as f64 * 1e-9),
        ("wall_s", out.wall.as_secs_f64()),
        ("fault", f64::from(u8::from(out.fault.is_some()))),
        (
            "saturated_steps",
            (out.saturated_steps[0] + out.saturated_steps[1]) as f64,
        ),
        (
            "clamped_ticks",
            (out.clamped_ticks()[0] + out.clamped_ticks()[1]) as f64,
        ),
        ("energy_excess_j", out.max_energy_excess_j),
        ("coulomb_end_j2_nm", out.model_coulomb_end_nm[0]),
        ("coulomb_end_j3_nm", out.model_coulomb_end_nm[1]),
    ];
    let tq = torques(cfg, out);
    let keys = [
        (
            "tau_peak_j2_nm",
            "tau_tick_rms_j2_nm",
            "tau_clamped_share_j2",
            "tau_hf_share_j2",
        ),
        (
            "tau_peak_j3_nm",
            "tau_tick_rms_j3_nm",
            "tau_clamped_share_j3",
            "tau_hf_share_j3",
        ),
    ];
    for (i, k) in keys.iter().enumerate() {
        let q = tq.get(i);
        v.push((k.0, q.map_or(f64::NAN, |q| q.peak_nm)));
        v.push((k.1, q.map_or(f64::NAN, |q| q.tick_rms_nm)));
        v.push((k.2, q.map_or(f64::NAN, |q| q.clamped_share)));
        v.push((k.3, q.map_or(f64::NAN, |q| q.hf_share)));
    }
    let fits = fit_axes(&out.trace);
    for (i, k) in [("fit_fn_y_hz", "fit_zeta_y"), ("fit_fn_z_hz", "fit_zeta_z")]
        .iter()
        .enumerate()
    {
        v.push((k.0, fits[i].map_or(f64::NAN, |f| f.fn_hz)));
        v.push((k.1, fits[i].map_or(f64::NAN, |f| f.zeta)));
    }
    let st = step_report(cfg, &out.trace);
    v.push((
        "step_fn_hz",
        st.and_then(|s| s.fit).map_or(f64::NAN, |f| f.fn_hz),
    ));
    v.push((
        "step_zeta",
        st.and_then(|s| s.fit).map_or(f64::NAN, |f| f.zeta),
    ));
    v.push((
        "step_rms_rad",
        st.map_or(f64::NAN, |s| s.rms_from_theory_rad),
    ));
    let c = contact_report(cfg, out);
    v.push(("contact_gap_s", c.map_or(f64::NAN, |c| c.longest_gap_s)));
    v.push(("contact_final_y_m", c.map_or(f64::NAN, |c| c.final_tip_y_m)));
    v.push((
        "recovered_rms_m",
        c.map_or(f64::NAN, |c| c.recovered_vs_tip_rms_m),
    ));
    let col = collision_report(cfg, out);
    v.push(("peak_swing_rad", col.map_or(f64::NAN, |c| c.peak_swing_rad)));
    v.push((
        "implied_mass_kg",
        col.map_or(f64::NAN, |c| c.measured_mass_kg),
    ));
    let f = force_vs_period_truth(cfg, &out.trace);
    v.push(("normal_force_mean_n", f.map_or(f64::NAN, |f| f.0)));
    v.push(("force_est_err_period_rms_n", f.map_or(f64::NAN, |f| f.1)));
    let touch = contact_share(&out.trace);
    v.push(("normal_force_touching_n", touch.map_or(f64::NAN, |c| c.1)));
    v.push(("contact_share", touch.map_or(f64::NAN, |c| c.0)));
    let f20 = force_vs_window_truth(cfg, &out.trace, 20_000_000);
    v.push(("force_est_err_20ms_rms_n", f20.map_or(f64::NAN, |f| f.1)));
    v.push((
        "force_est_lag_s",
        force_est_lag_s(cfg, &out.trace).unwrap_or(f64::NAN),
    ));
    let tr = tracking_report(cfg, &out.trace);
    v.push(("track_rms_m", tr.map_or(f64::NAN, |t| t.rms_from_theory_m)));
    v.push((
        "track_rms_ratio",
        tr.map_or(f64::NAN, |t| t.rms_from_theory_m / t.offset0_m),
    ));
    v.push(("track_overshoot_m", tr.map_or(f64::NAN, |t| t.overshoot_m)));
    v.push((
        "track_moving_rms_m",
        tr.map_or(f64::NAN, |t| t.moving_rms_m),
    ));
    let last = |v: Option<Vec<f64>>| v.and_then(|v| v.last().copied()).unwrap_or(f64::NAN);
    v.push(("energy_j", last(energy::measured_j(cfg, &out.trace))));
    let model = out.trace.channel(channels::THEORY_ENERGY_J);
    v.push((
        "energy_model_j",
        model.and_then(|v| v.last().copied()).unwrap_or(f64::NAN),
    ));
    v.push(("momentum_n_s", col.map_or(f64::NAN, |c| c.momentum_n_s)));
    v.push((
        "momentum_ratio",
        col.map_or(f64::NAN, |c| c.momentum_n_s / c.predicted_n_s),
    ));
    v
}

/// Over the judged span ([`judged_span_s`]): the mean normal force — its time average, a
/// micro-gap counting as zero force, which is what the impulse balance of the target compares
/// with Kz × depth (⟨M z̈ + B ż⟩ = 0 over a long span, so ⟨F⟩ = Kz ⟨z0 − z⟩); the mean over the
/// touching samples alone is biased up by the gap share ([`contact_share`]) — and, in contact
/// (normal force > 0), the RMS of the sensorless estimate against the true external force
/// averaged over the control period that ends at each sample (what a 2 ms controller could at
/// best have seen), both axes.
pub fn force_vs_period_truth(cfg: &RunConfig, trace: &Trace) -> Option<(f64, f64)> {
    force_vs_window_truth(cfg, trace, cfg.control_ns)
}

/// The lag of the sensorless force estimate behind the true external force (the recorded
/// rows, each the mean over its record period), by cross-correlation: the shift s (whole rows,
/// 0–100 ms) that maximises Σ ê(t)·f(t − s) over both axes, means removed. None when the true
/// force never moves.
pub fn force_est_lag_s(cfg: &RunConfig, trace: &Trace) -> Option<f64> {
    let (ty, tz) = trace.vec2(channels::FORCE_TRUE_N)?;
    let (ey, ez) = trace.vec2(channels::FORCE_EST_N)?;
    let n = ty.len();
    let row_s = cfg.record_ns as f64 * 1e-9;
    let max_shift = ((0.1 / row_s) as usize).min(n / 4);
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len().max(1) as f64;
    let centred = |x: &[f64]| -> Vec<f64> {
        let m = mean(x);
        x.iter().map(|v| v - m).collect()
    };
    let (ty, tz, ey, ez) = (centred(ty), centred(tz), centred(ey), centred(ez));
    if ty.iter().chain(&tz).all(|v| v.abs() < 1e-12) {
        return None;
    }
    let score = |s: usize| -> f64 {
        (s..n)
            .map(|k| ey[k] * ty[k - s] + ez[k] * tz[k - s])
            .sum::<f64>()
            / (n - s) as f64
    };
    let best = (0..=max_shift).max_by(|a, b| score(*a).total_cmp(&score(*b)))?;
    Some(best as f64 * row_s)
}

/// The span a contact's force estimate is judged over: while X0 slides, from 1 s after it
/// starts to move (the first touch and its settling are over) to when it stops; from 1 s on
/// when X0 never moves. For `surface` and `obstacle`: 3–12 s.
pub fn judged_span_s(trace: &Trace) -> (f64, f64) {
    let t = trace.time_s();
    let moving = trace.vec2(channels::X0_M).map(|(y, z)| {
        let changed = |k: usize| y[k] != y[k - 1] || z[k] != z[k - 1];
        let first = (1..y.len()).find(|&k| changed(k));
        let last = (1..y.len()).rev().find(|&k| changed(k));
        (first, last)
    });
    match moving {
        Some((Some(a), Some(b))) if b > a => (t[a - 1] + 1.0, t[b]),
        _ => (1.0, f64::INFINITY),
    }
}

/// As [`force_vs_period_truth`], against the true force averaged over the `window_ns` that end
/// at each sample (the 20 ms moving window: the estimate is not asked for what a
/// filter of that length would smooth away).
pub fn force_vs_window_truth(cfg: &RunConfig, trace: &Trace, window_ns: u64) -> Option<(f64, f64)> {
    let normal = trace.channel(channels::CONTACT_NORMAL_N)?;
    let (ty, tz) = trace.vec2(channels::FORCE_TRUE_N)?;
    let (ey, ez) = trace.vec2(channels::FORCE_EST_N)?;
    let per = (window_ns / cfg.record_ns).max(1) as usize;
    let t = trace.time_s();
    let (from_s, to_s) = judged_span_s(trace);
    let (mut sum_n, mut span, mut se, mut n) = (0.0, 0usize, 0.0, 0usize);
    for k in per..t.len() {
        if t[k] < from_s || t[k] > to_s {
            continue;
        }
        sum_n += normal[k].max(0.0);
        span += 1;
        if normal[k] <= 0.0 {
            continue;
        }
        let mean = |x: &[f64]| x[k + 1 - per..=k].iter().sum::<f64>() / per as f64;
        se += (ey[k] - mean(ty)).powi(2) + (ez[k] - mean(tz)).powi(2);
        n += 1;
    }
    (n > 0).then(|| (sum_n / span as f64, (se / n as f64).sqrt()))
}

/// The surface's press in theory over the judged span: Kz × depth, and the mean push of the
/// tip's friction moment ([`tip_friction_moment_force`]) over the same samples as the mean
/// normal of [`force_vs_window_truth`]. None without a flat surface under the Cartesian law.
pub fn surface_theory_n(cfg: &RunConfig, trace: &Trace) -> Option<(f64, f64)> {
    let press = kz_depth_n(cfg)?;
    let moment = tip_friction_moment_force(cfg, trace)?;
    let t = trace.time_s();
    let (from_s, to_s) = judged_span_s(trace);
    let span: Vec<f64> = (0..t.len().min(moment.len()))
        .filter(|&k| t[k] >= from_s && t[k] <= to_s)
        .map(|k| moment[k][1])
        .collect();
    (!span.is_empty()).then(|| (press, span.iter().sum::<f64>() / span.len() as f64))
}

/// The share of the judged span ([`judged_span_s`]) in contact (normal force > 0), and the mean
/// normal force over those samples alone.
pub fn contact_share(trace: &Trace) -> Option<(f64, f64)> {
    let normal = trace.channel(channels::CONTACT_NORMAL_N)?;
    let t = trace.time_s();
    let (from_s, to_s) = judged_span_s(trace);
    let span: Vec<f64> = (0..t.len())
        .filter(|&k| t[k] >= from_s && t[k] <= to_s)
        .map(|k| normal[k])
        .collect();
    let touching: Vec<f64> = span.iter().copied().filter(|&f| f > 0.0).collect();
    (!touching.is_empty()).then(|| {
        (
            touching.len() as f64 / span.len() as f64,
            touching.iter().sum::<f64>() / touching.len() as f64,
        )
    })
}
