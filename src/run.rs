//! One run end to end: world → checked config → simulation → outputs and a one-screen summary.

use crate::analysis::{fit_second_order, SecondOrderFit};
use crate::config::RunConfig;
use crate::sim::{RunOutput, SimError, Simulation};
use crate::trace::Trace;
use controllers::Law;
use std::fmt::Write;

/// Runs `cfg` to the end, calling `progress(t_ns)` now and then.
pub fn simulate(cfg: &RunConfig, progress: impl FnMut(u64)) -> Result<RunOutput, SimError> {
    let sim = Simulation::new(cfg)?;
    let every = (cfg.duration_ns / cfg.substep_ns / 200).max(1);
    Ok(sim.run(every, progress))
}

/// Tip deviation from X0 on one axis (0 = y, 1 = z), decimated to `decim_ns`, from `from_s` on.
pub fn deviation(
    trace: &Trace,
    axis: usize,
    from_s: f64,
    decim_ns: i64,
) -> Option<(Vec<f64>, f64)> {
    let c = if axis == 0 { ":y" } else { ":z" };
    let tip = trace.channel(&format!("plant/tip/pos_m{c}"))?;
    let x0 = trace.channel(&format!("control/x0_m{c}"))?;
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

pub fn summary(cfg: &RunConfig, out: &RunOutput) -> String {
    let mut s = String::new();
    let sim_s = cfg.duration_ns as f64 * 1e-9;
    let wall = out.wall.as_secs_f64();
    let _ = writeln!(s, "world      {} — {}", cfg.name, cfg.description);
    let _ = writeln!(
        s,
        "run        {sim_s:.3} s simulated in {wall:.3} s wall: {:.1}× real time",
        sim_s / wall.max(1e-9)
    );
    let _ = writeln!(
        s,
        "rates      control {} ms ({} ticks), physics {} µs × {} solver iterations ({} steps), sensing {:?}",
        cfg.control_ns as f64 * 1e-6,
        out.control_ticks,
        cfg.substep_ns as f64 * 1e-3,
        cfg.solver_iterations,
        out.physics_steps,
        cfg.sensing
    );
    let _ = writeln!(
        s,
        "encoders   {} p/r, {} Hz clock; edges per joint {:?}",
        cfg.encoder.pulses_per_rev, cfg.encoder.clock_hz, &out.encoder_edges
    );
    let t = &out.timing;
    let _ = writeln!(
        s,
        "wall split physics {:.3} s, sensors {:.3} s, control {:.3} s, recording {:.3} s",
        t.physics.as_secs_f64(),
        t.sensors.as_secs_f64(),
        t.control.as_secs_f64(),
        t.recording.as_secs_f64()
    );
    let _ = writeln!(
        s,
        "saturation physics steps with a clipped torque: joint2 {}, joint3 {}",
        out.saturated_steps[0], out.saturated_steps[1]
    );
    if let (Law::Cartesian(target), true) = (cfg.controller.law, cfg.external.is_empty()) {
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
    }
    if let (Some(ty), Some(ey)) = (
        out.trace.channel("plant/external/force_n:y"),
        out.trace.channel("estimate/external/force_n:y"),
    ) {
        let tz = out.trace.channel("plant/external/force_n:z").unwrap_or(&[]);
        let ez = out
            .trace
            .channel("estimate/external/force_n:z")
            .unwrap_or(&[]);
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
    }
    s
}
