//! The chain identification's rows hold the dynamics exactly, and its fit recovers the base
//! parameters, armature and friction of a general chain from exact motion.

mod common;

use common::skew_chain;
use controllers::chain::SerialChain;
use controllers::fourier::{FourierExcitation, FourierJoint, MAX_JOINTS};
use controllers::identify_chain::{
    consistency, consistent_from_base, fit, prior_scales, standard_from_base, window,
    with_parameters, Rows,
};
use controllers::regressor::{identification_parameters, identification_row, IdentBase};
use controllers::seeded::Uniform;
use nalgebra::{DMatrix, DVector};

/// A chain with armature on every joint, from the skew chain.
fn chain() -> SerialChain {
    let mut rng = Uniform(38);
    let mut c = skew_chain(&mut rng);
    for (i, j) in c.joints.iter_mut().enumerate() {
        j.armature_kgm2 = 0.05 + 0.02 * i as f64;
        j.viscous_nms_rad = 0.3 + 0.1 * i as f64;
        j.coulomb_nm = 0.5 - 0.05 * i as f64;
    }
    c
}

/// An exciting motion of every joint, seeded.
fn motion(n: usize, seed: u64) -> FourierExcitation {
    let mut rng = Uniform(seed);
    let mut e = FourierExcitation {
        base_hz: 0.25,
        harmonics: 4,
        joints: n,
        start_s: 0.0,
        ramp_s: 0.0,
        series: [FourierJoint::default(); MAX_JOINTS],
    };
    for s in e.series.iter_mut().take(n) {
        for l in 0..4 {
            s.a[l] = rng.next(-0.8, 0.8);
            s.b[l] = rng.next(-0.8, 0.8);
        }
    }
    e
}

/// ∫K τ over [t_a, t_a + 2ℓ] of the exact torque (inverse dynamics, armature, friction) along
/// the motion, by Simpson's rule on a grid 50 times finer than the rows'.
fn kernel_torque(
    model: &SerialChain,
    ex: &FourierExcitation,
    x: &DVector<f64>,
    t_a: f64,
    len: f64,
) -> DVector<f64> {
    let mut data = model.data();
    let steps = 2000;
    let h = 2.0 * len / steps as f64;
    let mut acc = DVector::zeros(model.dof());
    for k in 0..=steps {
        let t = t_a + k as f64 * h;
        let w = if k == 0 || k == steps {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        } * h
            / 3.0;
        let kern = 1.0 - ((t - t_a) / len - 1.0).abs();
        let (q, qd, qdd) = ex.plan(t);
        acc += (w * kern) * (identification_row(model, &mut data, &q, &qd, &qdd) * x);
    }
    acc
}

/// The moving windows of the motion (every joint one way over the window): their rows.
fn exact_rows(model: &SerialChain, ex: &FourierExcitation, x: &DVector<f64>, len: f64) -> Rows {
    let n = model.dof();
    let mut free = model.clone();
    free.gravity_m_s2 = nalgebra::Vector3::zeros();
    let mut data = model.data();
    let state = |t: f64| {
        let (q, qd, _) = ex.plan(t);
        Some((q, qd))
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut t_a = 0.0;
    let (mut used, mut total) = (0, 0);
    while t_a + 2.0 * len <= 4.0 * ex.period_s() {
        total += 1;
        let one_way = (0..=20).all(|k| {
            let (_, v0, _) = ex.plan(t_a);
            let (_, v, _) = ex.plan(t_a + 2.0 * len * k as f64 / 20.0);
            v.iter()
                .zip(&v0)
                .all(|(v, v0)| v * v0 > 0.0 && v.abs() > 0.05)
        });
        if one_way {
            a.push(window(model, &free, &mut data, &state, t_a, len, 20).unwrap());
            b.push(kernel_torque(model, ex, x, t_a, len));
            used += 1;
        }
        t_a += len;
    }
    let cols = x.len();
    let mut am = DMatrix::zeros(used * n, cols);
    let mut bm = DVector::zeros(used * n);
    for w in 0..used {
        am.view_mut((w * n, 0), (n, cols)).copy_from(&a[w]);
        bm.rows_mut(w * n, n).copy_from(&b[w]);
    }
    Rows {
        a: am,
        b: bm,
        dof: n,
        used,
        total,
        half_s: len,
    }
}

/// The rows' equation A x = ∫K τ holds on the exact motion to Simpson's error: the momentum
/// form, the Cᵀq̇ identity and the armature and friction columns are right.
#[test]
fn a_window_holds_the_dynamics() {
    let model = chain();
    let x = identification_parameters(&model);
    let ex = motion(model.dof(), 1);
    let rows = exact_rows(&model, &ex, &x, 0.05);
    assert!(rows.used >= 20, "{} windows", rows.used);
    let err = (&rows.a * &x - &rows.b).amax();
    let size = rows.b.amax();
    assert!(err <= 1e-6 * size, "A x − b = {err:e} of {size:e}");
}

/// Exact rows give back every base parameter (to the quadrature's 1e-6), each joint's
/// armature and friction where they are their own, and a consistent standard set nearest the
/// prior that reproduces them.
#[test]
fn the_fit_recovers_the_base_parameters() {
    let model = chain();
    let x = identification_parameters(&model);
    let base = IdentBase::of_chain(&model, 200, 7);
    let ex = motion(model.dof(), 2);
    let rows = exact_rows(&model, &ex, &x, 0.05);
    let f = fit(&rows, &base, 4).unwrap();
    let truth = base.project(&x);
    for (k, (e, t)) in f.estimates.iter().zip(truth.iter()).enumerate() {
        let scale = truth.amax() * 1e-6 + t.abs() * 1e-5;
        assert!(
            (e.value - t).abs() <= scale,
            "{}: {} vs {}",
            base.names()[k],
            e.value,
            t
        );
    }
    // The skew chain's first axis is general: its armature groups with link 1's inertia about
    // it; every other joint's is its own.
    let n = model.dof();
    let arm = |i: usize| 10 * n + 3 * i;
    assert!(base.own(arm(0)).is_none());
    for i in 1..n {
        assert!(base.own(arm(i)).is_some(), "joint {} armature", i + 1);
        assert!(base.own(arm(i) + 1).is_some() && base.own(arm(i) + 2).is_some());
    }
    // The standard set from a prior 5 % off reproduces the base and is consistent.
    let mut prior = model.clone();
    for j in &mut prior.joints {
        j.mass_kg *= 1.05;
        j.armature_kgm2 = 0.0;
    }
    let pi_b = DVector::from_iterator(base.len(), f.estimates.iter().map(|e| e.value));
    // The nearest set in a diagonal metric puts link 1's grouped armature into its inertia
    // about axis 1 and breaks its triangle inequality; the alternating projections do not.
    let near = standard_from_base(
        &base,
        &pi_b,
        &identification_parameters(&prior),
        &prior_scales(&prior),
    )
    .unwrap();
    assert!((base.project(&near) - &pi_b).amax() <= 1e-9 * pi_b.amax());
    let near_checks = consistency(&with_parameters(&model, &near));
    assert!(
        !near_checks[0].failures.is_empty(),
        "the nearest set in a diagonal metric keeps link 1 physical: {near_checks:?}"
    );
    let widths = DVector::from_iterator(
        base.len(),
        f.estimates.iter().map(|e| e.half_width.max(1e-12)),
    );
    let c = consistent_from_base(&base, &pi_b, &widths, &prior, 500);
    assert!(
        c.exact,
        "no consistent set reproducing the base in 500 iterations"
    );
    assert!((base.project(&c.x) - &pi_b).amax() <= 1e-9 * pi_b.amax());
    let checks = consistency(&with_parameters(&model, &c.x));
    assert!(
        checks.iter().all(|c| c.failures.is_empty()),
        "{checks:?} after {}",
        c.iterations
    );
}
