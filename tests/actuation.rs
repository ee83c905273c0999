//! The output chain (`[actuation]`, plant side): the applied torque lags the command by exactly
//! `compute_delay_s`, each physics step carrying the delayed command's mean over the span
//! centred on its semi-implicit sub-steps (shifted back by half a sub-step); the D/A's output
//! is a whole number of its steps, 2 τ_max / 2^bits; and a pure output delay τ takes from the
//! 1-DOF law's damping what a delayed second-order loop predicts,
//! Δζ = τ (I ω² − ∂G/∂θ) / (2 M ω).

mod common;
use common::*;
use ddarm::analysis::report::step_report;
use ddarm::channels as chn;
use ddarm::{Knobs, Sensing};

/// The share of a physics step that its span takes from before the step starts: half a
/// sub-step, h / (2 · solver_substeps) of the step's h (no contact pieces in link2-step).
fn lead_share(cfg: &ddarm::RunConfig) -> f64 {
    0.5 / cfg.solver_substeps as f64
}

#[test]
fn the_applied_torque_lags_the_command_by_exactly_the_delay() {
    // link2-step steps physics at 0.25 ms and records every 1 ms: a 1 ms delay is one row.
    let (cfg, out) = run(
        "link2-step",
        &Knobs::default(),
        &[
            IDEAL_OUTPUT[1],
            IDEAL_OUTPUT[2],
            "actuation.compute_delay_s=0.001",
        ],
    );
    assert_eq!(cfg.record_ns, 1_000_000);
    let (cmd, applied) = (
        ch(&out, chn::TAU_CMD_NM.at(0)),
        ch(&out, chn::TAU_APPLIED_NM.at(0)),
    );
    let limit = cfg.plant.link2.torque_limit_nm;
    let w = lead_share(&cfg);
    let (mut moved, mut blended) = (0, 0);
    for k in 2..cmd.len() - 1 {
        // The command written at row k − 1 reaches the D/A at row k; the step starting there
        // spans half a sub-step of the command before it.
        let (old, new) = (
            cmd[k - 2].clamp(-limit, limit),
            cmd[k - 1].clamp(-limit, limit),
        );
        let want = w * old + (1.0 - w) * new;
        assert!(
            (applied[k] - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "row {k}: {} vs {want}",
            applied[k]
        );
        blended += usize::from(old != new);
        moved += usize::from(cmd[k] != cmd[k - 1]);
    }
    assert!(
        moved > 100 && blended > 100,
        "the command changed {moved} times"
    );
}

/// The plant feels the command exactly `compute_delay_s` after it is written: on link2-step's
/// step in θ0 (a torque step of a few N·m) with a 1 ms delay, the onset of the step's
/// acceleration in the plant's true angle, q(t) = q_lin(t) + ½ a (t − t_on)² after it, is the
/// command's time + 1.000 ms to within a quarter of a physics step (h / 4 = 62.5 µs: a plant
/// one step, or half a step, late would be 0.25 or 0.125 ms off). The applied-torque channel's
/// first full-value row is a step later than its half-value one (the step carries the span
/// centred on its start, the test above): that reads as 1.25 ms, not as a late plant.
#[test]
fn the_plants_motion_feels_the_command_exactly_the_delay_later() {
    let knobs = Knobs {
        no_coulomb: true, // no break-away to wait for: the onset is the torque's alone
        ..Knobs::default()
    };
    let (cfg, out) = run(
        "link2-step",
        &knobs,
        &[
            IDEAL_OUTPUT[1],
            IDEAL_OUTPUT[2],
            "actuation.compute_delay_s=0.001",
            "rates.record_period_s=0.00025",
        ],
    );
    let h = cfg.physics_step_ns as f64 * 1e-9;
    assert_eq!(cfg.record_ns, cfg.physics_step_ns, "a row per physics step");
    let t = out.trace.time_s();
    let (cmd, q) = (ch(&out, chn::TAU_CMD_NM.at(0)), ch(&out, chn::Q_RAD.at(0)));
    let j = (1..cmd.len())
        .max_by(|&a, &b| {
            (cmd[a] - cmd[a - 1])
                .abs()
                .total_cmp(&(cmd[b] - cmd[b - 1]).abs())
        })
        .expect("rows");
    assert!((cmd[j] - cmd[j - 1]).abs() > 1.0, "a torque step");
    // The motion before the step, a line through the four rows before the command.
    let v0 = (q[j] - q[j - 4]) / (t[j] - t[j - 4]);
    for k in j + 6..j + 10 {
        let a = (q[k + 1] - 2.0 * q[k] + q[k - 1]) / (h * h);
        let dev = q[k] - (q[j] + v0 * (t[k] - t[j]));
        let onset = t[k] - (2.0 * dev / a).sqrt();
        let lag = onset - t[j];
        println!(
            "row {:.4} s: onset {:.6} s, {:.4} ms after the command",
            t[k],
            onset,
            1e3 * lag
        );
        assert!(
            (lag - 1e-3).abs() <= 0.25 * h,
            "the plant felt the torque {:.4} ms after the command, not 1.000",
            1e3 * lag
        );
    }
}

#[test]
fn dac_output_is_a_whole_number_of_steps() {
    let (cfg, out) = run(
        "link2-step",
        &Knobs::default(),
        &[IDEAL_OUTPUT[0], IDEAL_OUTPUT[2], "actuation.dac_bits=10"],
    );
    let lsb = 2.0 * cfg.plant.link2.torque_limit_nm / 1024.0;
    let (cmd, applied) = (
        ch(&out, chn::TAU_CMD_NM.at(0)),
        ch(&out, chn::TAU_APPLIED_NM.at(0)),
    );
    let mut held = 0;
    for k in 1..applied.len() {
        // A step whose span holds one D/A level (the command did not change at its start).
        if cmd[k] != cmd[k - 1] {
            continue;
        }
        held += 1;
        let codes = applied[k] / lsb;
        assert!(
            (codes - codes.round()).abs() < 1e-9,
            "row {k}: {} N·m is not whole steps of {lsb}",
            applied[k]
        );
        assert!((applied[k] - cmd[k]).abs() <= 0.5 * lsb + 1e-12, "row {k}");
    }
    assert!(held > 1000, "{held} rows held one level");
}

#[test]
fn an_output_delay_takes_the_damping_a_delayed_loop_predicts() {
    // The law itself, fed the true state at a fine period with no Coulomb friction, so that the
    // delay is the only thing that differs between the two runs.
    let knobs = Knobs {
        sensing: Some(Sensing::Reference),
        control_period_s: Some(0.00025),
        no_coulomb: true,
        ..Knobs::default()
    };
    let tau = 0.002;
    let base = run_cases("link2-step", &knobs, &IDEAL_OUTPUT);
    let delay = format!("actuation.compute_delay_s={tau}");
    let delayed = run_cases(
        "link2-step",
        &knobs,
        &[IDEAL_OUTPUT[1], IDEAL_OUTPUT[2], delay.as_str()],
    );
    for ((case, cfg, out), (_, _, out_d)) in base.iter().zip(&delayed) {
        let controllers::Law::Joint(t) = cfg.controller.law else {
            continue;
        };
        let z0 = step_report(cfg, &out.trace)
            .and_then(|r| r.fit)
            .expect("fit")
            .zeta;
        let zd = step_report(cfg, &out_d.trace)
            .and_then(|r| r.fit)
            .expect("fit")
            .zeta;
        // Linearised about the step's end, θ0 = 0.2 rad: e^{−sτ} ≈ 1 − sτ moves the roots of
        // M s² + B s + K by −τ (I ω² − G′) / (2M) in their real part.
        let model = cfg.controller.model;
        let a = model.link2;
        let g_prime = a.mass_kg * model.gravity_m_s2 * a.com_m * 0.2_f64.cos();
        let (m, k, i) = (t.inertia_kgm2, t.stiffness_nm_rad, a.inertia_kgm2);
        let w = (k / m).sqrt();
        let predicted = tau * (i * w * w - g_prime) / (2.0 * m * w);
        // The terms dropped are of relative order ω τ I / (2M) (2.5 % at ξ = 50 %), the swing
        // moves G′ by 2 %, and the fit resolves ζ to about 0.001.
        let tol = 0.05 * predicted + 0.001;
        println!("{case}: ζ {z0:.4} → {zd:.4} with a {tau} s delay: Δζ {:.4}, predicted {predicted:.4} ± {tol:.4}", z0 - zd);
        assert!(
            ((z0 - zd) - predicted).abs() <= tol,
            "{case}: Δζ {} vs {predicted}",
            z0 - zd
        );
    }
}
