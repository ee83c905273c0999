//! The plant's integration error is first order and nothing else: integrated open loop under a
//! world's recorded torques, the Rapier multibody's gap to an RK4 solution of the same chain's
//! equations of motion, M(q) q̈ = τ − C(q, q̇) q̇ − g(q) − D q̇ (`controllers::chain`, a
//! reference independent of Rapier), halves when the physics step halves, and a step split in
//! two solver substeps is that halved step.

use controllers::chain::{crba, rnea, SerialChain};
use ddarm::accuracy::recorded_torques;
use ddarm::experiment::Experiment;
use ddarm::sim::{open_loop, Stepping};
use ddarm::Knobs;
use nalgebra::DVector;

/// q̈ of the chain at (q, q̇) under τ, with its viscous friction.
fn qdd(chain: &SerialChain, q: &[f64], qd: &[f64], tau: &[f64]) -> DVector<f64> {
    let mut data = chain.data();
    let zeros = vec![0.0; q.len()];
    let mut rhs = DVector::from_column_slice(tau) - rnea(chain, &mut data, q, qd, &zeros);
    for (i, j) in chain.joints.iter().enumerate() {
        rhs[i] -= j.viscous_nms_rad * qd[i];
    }
    let m = crba(chain, &mut data, q).clone();
    m.lu().solve(&rhs).expect("M(q) is positive definite")
}

/// RK4 on the chain from (q0, 0) with each hold's torque over `div` steps: q after each hold.
fn rk4(
    chain: &SerialChain,
    q0: &[f64],
    tau: &[Vec<f64>],
    hold_s: f64,
    div: usize,
) -> Vec<Vec<f64>> {
    let n = q0.len();
    let (mut q, mut v) = (DVector::from_column_slice(q0), DVector::zeros(n));
    let h = hold_s / div as f64;
    let mut out = vec![q.as_slice().to_vec()];
    for t in tau {
        for _ in 0..div {
            let f = |q: &DVector<f64>, v: &DVector<f64>| qdd(chain, q.as_slice(), v.as_slice(), t);
            let (k1q, k1v) = (v.clone(), f(&q, &v));
            let (q2, v2) = (&q + &k1q * (h / 2.0), &v + &k1v * (h / 2.0));
            let (k2q, k2v) = (v2.clone(), f(&q2, &v2));
            let (q3, v3) = (&q + &k2q * (h / 2.0), &v + &k2v * (h / 2.0));
            let (k3q, k3v) = (v3.clone(), f(&q3, &v3));
            let (q4, v4) = (&q + &k3q * h, &v + &k3v * h);
            let (k4q, k4v) = (v4.clone(), f(&q4, &v4));
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
        out.push(q.as_slice().to_vec());
    }
    out
}

#[test]
fn the_plants_gap_to_the_chains_rk4_solution_is_first_order_in_the_step() {
    // The trajectory world's torques over 1 s (its run, Coulomb friction and all), applied to
    // its plant without dry friction: the rigid arm with its viscous friction, which both
    // integrate by the same equations.
    let knobs = Knobs {
        duration_s: Some(1.0),
        ..Knobs::default()
    };
    let case = Experiment::first("trajectory", &[], &knobs).expect("world");
    let seq = recorded_torques(&case).expect("torques");
    let dry = Experiment::first(
        "trajectory",
        &[],
        &Knobs {
            no_coulomb: true,
            ..knobs
        },
    )
    .expect("world");
    let chain = dry.cfg.plant.chain();
    let q0 = dry.cfg.q0_joint_rad();
    let hold_s = seq.hold_ns as f64 * 1e-9;
    // RK4's error at hold/64 (31 µs) is ~1e-12 rad here: far below the plant's 1e-4.
    let reference = rk4(&chain, &q0, &seq.tau_nm, hold_s, 64);
    let gap = |step_ns: u64, substeps: usize| {
        let run = open_loop(
            &dry.cfg.plant,
            &q0,
            &seq.tau_nm,
            Stepping {
                hold_ns: seq.hold_ns,
                holds: seq.tau_nm.len(),
                step_ns,
                substeps,
                sample_every: 1,
            },
        )
        .expect("plant");
        run.q_rad
            .iter()
            .zip(&reference)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max)
    };
    let (g500, g250, g125) = (gap(500_000, 1), gap(250_000, 1), gap(125_000, 1));
    let g250x2 = gap(250_000, 2);
    println!(
        "largest |Δq| over 1 s against RK4: 500 µs {g500:.3e}, 250 µs {g250:.3e}, 125 µs {g125:.3e}, 250 µs × 2 substeps {g250x2:.3e} rad"
    );
    // First order: the error's next term is O(h²), so the ratio of gaps at h and h/2 is
    // 2 (1 + O(h)): within 10 % at these steps, where the gap itself is 1e-4 of a 1 rad swing.
    for (coarse, fine) in [(g500, g250), (g250, g125)] {
        let ratio = coarse / fine;
        assert!(
            (1.8..=2.2).contains(&ratio),
            "halving the step divides the gap by {ratio:.3}, not 2: a difference in the model, not integration error alone"
        );
    }
    // A step split into two solver substeps is the halved step.
    assert!(
        (g250x2 / g125 - 1.0).abs() <= 0.1,
        "250 µs × 2 substeps {g250x2:.3e} rad against 125 µs {g125:.3e} rad"
    );
}
