//! A preview of the paper's chain with axis 1 active (the paper's future work), on an ideal
//! plant — the 3-DOF chain model itself integrated at 10 µs: no Rapier, no output chain, no
//! Coulomb friction — with the simulator's own 8000 p/r encoders (`sim::encoder`, each edge
//! latched at its crossing time on the 1 MHz clock) and a 2 ms controller, the tip
//! released 2 cm off X0 on every axis (ξ 20 %, 1 Hz, ζ 0.1 per axis). The paper's chain
//! diverges along x, the direction axis 1 moves the tip, where the arm's own inertia is ten
//! times the target's: Ω's stability layer (`controllers::space`) predicts ζ_eff < 0 there and > 0 on
//! y and z. The improved chain (as every world runs it) stays stable on every axis without
//! clamping — but not well along x: over seven starts 1e-9 rad apart its ζ there is about three
//! quarters of the target's (0.076), and motor 1's command is the roughest (tick-to-tick RMS
//! 0.13 N·m, nineteen times motor 2's): inertia shaping closes a force loop of gain Λ_x/M − 1 ≈
//! 10 around F̂'s noise. Printed, and judged only as stable (mean ζ in 0.05–0.125) and
//! unclamped: a shortfall to fix, shown as it is. With a force sensor's F̂ (the labelled bound)
//! the same chain is quieter: motor 1's tick RMS falls below a fifth (measured: 0.017 N·m) and
//! ζ is 0.100 on every axis.

use controllers::chain::SerialChain;
use controllers::controller::{ChainLaw, Controller, ControllerConfig, Measurements};
use controllers::edge_rate::EdgeRateBandwidth;
use controllers::fallback::ContactFallback;
use controllers::impedance::assign;
use controllers::kalman::{KalmanConfig, NoEdge};
use controllers::sensor::{EncoderSample, EncoderSpec};
use controllers::settings::{CoulombSign, Feedback};
use controllers::space::Space;
use controllers::task_law::{
    chain_state, forward_dynamics, ChainState, TaskAxes, TaskReference, TaskTarget,
};
use controllers::{ArmModel, EstimatorConfig, LinkParams};
use ddarm::analysis::fit::fit_second_order;
use ddarm::sim::encoder::Encoder;
use nalgebra::SVector;

const N: usize = 3;
const PERIOD_S: f64 = 0.002;

fn arm() -> SerialChain {
    let mut dd3 = SerialChain::dd3(&ArmModel::paper(), &LinkParams::paper_link1(), 0.02);
    for j in &mut dd3.joints {
        j.coulomb_nm = 0.0;
    }
    dd3
}

fn target(xi_pct: f64) -> TaskTarget<N> {
    let a = assign(4.727, xi_pct, 1.0, 0.1);
    TaskTarget {
        mass_kg: SVector::repeat(a.0),
        damping_n_s_m: SVector::repeat(a.1),
        stiffness_n_m: SVector::repeat(a.2),
    }
}

const Q0: [f64; N] = [0.3, 0.5, 0.9];

/// Per motor: the largest |τ|, the RMS of its tick-to-tick change, the ticks the clamp acted.
type Torque = [(f64, f64, usize); N];

/// The tip's error X − X0 per axis every 10 ms over 5 s, under the paper's chain or the
/// improved one (the edge Kalman filter, mid-hold, inertia shaping by the residual), and the
/// torque it commanded.
fn run(improved: bool, q1_offset_rad: f64, sensor: bool, xi_pct: f64) -> (Vec<[f64; N]>, Torque) {
    let chain = arm();
    let spec = EncoderSpec {
        pulses_per_rev: 8000,
        clock_hz: 1_000_000,
    };
    let kalman = KalmanConfig {
        disturbance_psd: 1e5,
        no_edge: NoEdge::Project,
        ..KalmanConfig::default()
    };
    let cfg = ControllerConfig {
        chain: chain.clone(),
        axes: TaskAxes::SPATIAL,
        law: ChainLaw::Cartesian(target(xi_pct)),
        posture: None,
        collision: None,
        control: controllers::ControlSettings {
            acceleration_term: true,
            feedback: if improved {
                Feedback::Force
            } else {
                Feedback::Acceleration
            },
            encoder: spec,
            estimator: EstimatorConfig::default(),
            period_s: PERIOD_S,
            force_cutoff_hz: 20.0,
            output_delay_s: 0.0,
            // No output chain in this plant: no D/A to write codes to.
            dac_bits: 0,
            kalman: improved.then_some(kalman),
            mid_hold: improved,
            // The improved chain as every world runs it (input::file::IMPROVED_CHAIN).
            force_bandwidth: improved.then_some(EdgeRateBandwidth {
                share: 0.15,
                min_hz: 2.0,
                max_hz: 80.0,
            }),
            coulomb_sign: if improved {
                CoulombSign::Planned
            } else {
                CoulombSign::Estimate
            },
            fallback: improved.then_some(ContactFallback::DEFAULT),
            force_window_s: improved.then_some(0.02),
            momentum_hz: None,
            observer_hz: None,
            lead_s: 0.0,
            adapt_coulomb: None,
        },
    };
    let mut ctl: Controller<N, N> = Controller::new(cfg).expect("controller");
    let mut data = chain.data();
    let axes = TaskAxes::SPATIAL;
    let start = [Q0[0] + q1_offset_rad, Q0[1], Q0[2]];
    let (mut q, mut qd) = (SVector::<f64, N>::from(start), SVector::<f64, N>::zeros());
    let s0: ChainState<N, N> = chain_state(&chain, &mut data, &axes, &q, &qd, &qd);
    let x0 = s0.tip_m - SVector::<f64, N>::repeat(0.02);
    let plan = move |_t: f64| TaskReference {
        x0,
        xd0: SVector::zeros(),
        xdd0: SVector::zeros(),
    };
    // The simulator's own encoders: each edge latched at its crossing time on the 1 MHz clock.
    let mut enc: Vec<Encoder> = start.iter().map(|&a| Encoder::new(spec, a)).collect();
    let mut samples = [EncoderSample::default(); N];
    let (h, sub) = (1e-5, 200u64);
    let mut err = Vec::new();
    let (mut torque, mut prev, mut sq): (Torque, [f64; N], [f64; N]) =
        ([(0.0, 0.0, 0); N], [0.0; N], [0.0; N]);
    for k in 0..2500u64 {
        let now = k * 2000;
        // The bound: a force sensor at the tip, reading the true external force (none here).
        let reading = sensor.then_some([0.0; N]);
        for (s, e) in samples.iter_mut().zip(&enc) {
            *s = e.sample();
        }
        let o = ctl.tick_sensed(now, Measurements::Encoders(&samples), &plan, reading);
        for i in 0..N {
            let t = &mut torque[i];
            t.0 = t.0.max(o.tau_cmd_nm[i].abs());
            t.2 += usize::from(o.clamped[i]);
            if k > 100 {
                sq[i] += (o.tau_cmd_nm[i] - prev[i]).powi(2);
            }
            prev[i] = o.tau_cmd_nm[i];
        }
        let tau = SVector::<f64, N>::from(o.tau_cmd_nm);
        for i in 1..=sub {
            let s: ChainState<N, N> = chain_state(&chain, &mut data, &axes, &q, &qd, &qd);
            if i == 1 && k % 5 == 0 {
                err.push(std::array::from_fn(|a| s.tip_m[a] - x0[a]));
            }
            let qdd = forward_dynamics(&s, &tau);
            let q_before = q;
            qd += qdd * h;
            q += qd * h;
            let (t0_ns, t1_ns) = ((now + (i - 1) * 10) * 1000, (now + i * 10) * 1000);
            for (j, e) in enc.iter_mut().enumerate() {
                e.advance(t0_ns, q_before[j], t1_ns, q[j]);
            }
        }
    }
    for i in 0..N {
        torque[i].1 = (sq[i] / 2399.0).sqrt();
    }
    (err, torque)
}

/// The paper chain's effective θ̈ lag on this ideal plant: the stencil's 1.5 T, the hold's
/// T/2, its 50 Hz low-pass (no output chain).
const LAG_S: f64 = 2.0 * PERIOD_S + 1.0 / (std::f64::consts::TAU * 50.0);

/// Ω's stability layer at the start pose for the target of `xi_pct`: ζ_eff per axis with the
/// paper chain's lag, and the tip's own inertia Λ per axis.
fn omega_at_start(xi_pct: f64) -> (SVector<f64, N>, SVector<f64, N>) {
    let space = Space::new(arm(), TaskAxes::SPATIAL, target(xi_pct), true).expect("square");
    let mut data = space.data();
    let q0 = SVector::<f64, N>::from(Q0);
    let zeta_eff = space
        .effective_zeta(&mut data, &q0, LAG_S)
        .expect("regular");
    let lambda = space.tip_inertia_kg(&mut data, &q0).expect("regular");
    (zeta_eff, lambda)
}

fn zeta(err: &[[f64; N]], axis: usize) -> f64 {
    let x: Vec<f64> = err.iter().map(|e| e[axis]).collect();
    fit_second_order(&x, 0.01).map_or(f64::NAN, |f| f.zeta)
}

#[test]
fn axis_1_unsettles_the_paper_chain_as_omega_predicts_and_the_improved_chain_holds() {
    let (zeta_eff, lambda) = omega_at_start(20.0);
    println!(
        "Λ {lambda:?} kg, ζ_eff {zeta_eff:?} (lag {:.1} ms)",
        1e3 * LAG_S
    );
    assert!(zeta_eff[0] < 0.0 && zeta_eff[1] > 0.0 && zeta_eff[2] > 0.0);

    let (paper, paper_torque) = run(false, 0.0, false, 20.0);
    println!(
        "paper chain torque per motor (peak N·m, tick RMS N·m, clamped ticks): {paper_torque:.3?}"
    );
    // Along x the error grows: the last second's swing exceeds the 2 cm release.
    let late = paper[400..].iter().map(|e| e[0].abs()).fold(0.0, f64::max);
    println!(
        "paper chain: |x − x0| in the last second up to {:.1} mm",
        1e3 * late
    );
    assert!(late > 0.02, "the paper chain settled along x: {late} m");

    let runs: Vec<Vec<f64>> = (0..7)
        .map(|k| {
            let (e, torque) = run(true, k as f64 * 1e-9, false, 20.0);
            if k == 0 {
                println!("improved chain torque per motor: {torque:.3?}");
                assert!(torque.iter().all(|t| t.2 == 0), "the improved chain clamps");
            }
            (0..N).map(|a| zeta(&e, a)).collect()
        })
        .collect();
    for a in 0..N {
        let z: Vec<f64> = runs.iter().map(|r| r[a]).collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        println!("improved chain, axis {a}: ζ {z:.3?}, mean {mean:.3} (assigned 0.1)");
        assert!((0.05..0.125).contains(&mean), "axis {a}: mean ζ {mean}");
    }
}

#[test]
fn with_a_force_sensor_the_improved_chains_axis_1_is_quiet() {
    // The labelled bound: the same improved chain fed the true tip force (zero in free space)
    // as F̂. Its motor 1 command is what the chain needs without F̂'s noise.
    let (e, torque) = run(true, 0.0, true, 20.0);
    let z: Vec<f64> = (0..N).map(|a| zeta(&e, a)).collect();
    println!("force-sensor bound: ζ {z:.3?}, torque per motor {torque:.3?}");
    let (_, sensorless) = run(true, 0.0, false, 20.0);
    assert!(
        torque[0].1 < 0.2 * sensorless[0].1,
        "motor 1's tick RMS with a sensor {} against {} without",
        torque[0].1,
        sensorless[0].1
    );
}

#[test]
fn at_xi_100_percent_the_paper_chain_settles_along_axis_1_short_of_omegas_prediction() {
    // Ω's first-order stability layer (ζ − (1 − ξ_x)/(2ξ_x)·ωτ) puts the paper chain's boundary
    // along x at ξ_x = M/Λ_x ≈ 0.18 here — ξ ≈ 39 % of 4.727 kg. The runs fall short of it:
    // ζ_x −0.014 at 60 % (predicted 0.042), 0.008 at 80 % (0.062), 0.024 at 100 % (0.074),
    // measured. At 100 % the arm settles along x, with a third of the predicted damping: the
    // layer is optimistic on axis 1, and what it leaves out (the pulse-interval rate's own lag
    // at axis 1's low edge rates is one candidate) is not isolated.
    let (predicted, _) = omega_at_start(100.0);
    let (e, torque) = run(false, 0.0, false, 100.0);
    let z: Vec<f64> = (0..N).map(|a| zeta(&e, a)).collect();
    println!(
        "ξ 100 %: paper chain ζ {z:.3?} against Ω's ζ_eff {predicted:.3?}; torque {torque:.3?}"
    );
    assert!(
        z[0] > 0.0,
        "the paper chain diverges along x at ξ 100 %: ζ {}",
        z[0]
    );
    assert!(
        z[0] < 0.5 * predicted[0],
        "ζ_x {} no longer short of Ω's {}: the note above is stale",
        z[0],
        predicted[0]
    );
}
