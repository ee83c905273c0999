//! Identification of any serial chain (issue 38): the base parameters of its rigid-body
//! dynamics (Gautier 1990, [`crate::regressor::IdentBase`]) with each joint's armature, viscous
//! and Coulomb friction, by weighted least squares on an exciting run
//! ([`crate::fourier`]), from what the controller has: its encoder registers, its commands and
//! its belief of its drive — as [`crate::identify_ls`] does for the paper's arm, written over
//! the chain.
//!
//! **The equations**, in the integral (momentum) form that never forms q̈. With p = M(q) q̇ the
//! generalized momentum (armature included), Lagrange's equations are
//!
//!   ṗ = τ − τ_f(q̇) + Cᵀ(q, q̇) q̇ − g(q),  Cᵀ q̇ = Ṁ q̇ − C q̇,
//!
//! (the identity the momentum observers use, De Luca & Mattone 2003). Every term is linear in
//! the parameters x (π; J_a, D, Cf per joint):
//!
//! - p = Y_p(q, q̇) x with Y_p = Y(q, 0, q̇) taken without gravity, plus J_a,i q̇_i on row i;
//! - C q̇ + g = Y(q, q̇, 0) x (the torque regressor at zero acceleration, with gravity);
//! - Ṁ q̇ = ∂/∂ε [Y_p(q + ε q̇, q̇)] x at ε = 0 (a central difference over ε |q̇|∞ = 1e-5 rad:
//!   truncation ~1e-10, rounding ~1e-11 of the term);
//! - τ_f,i = D_i q̇_i + Cf_i sgn q̇_i.
//!
//! Each window [t_a, t_c] of two halves of length ℓ, where every joint moves one way, is
//! weighted by the triangle K(t) rising from 0 at t_a to 1 at t_b = t_a + ℓ and back to 0 at t_c
//! (a low-pass of the equations; Gautier's filtering by integration). By parts, ∫K ṗ =
//! (∫_b^c p − ∫_a^b p)/ℓ, so one window gives n rows of A x = b:
//!
//!   A = (∫_b^c Y_p − ∫_a^b Y_p)/ℓ − ∫K (Ẏ_p − Y(q, q̇, 0)) dt  [the rigid body],
//!   J_a,i: (q_i(t_c) − 2 q_i(t_b) + q_i(t_a))/ℓ,  D_i: (∫_b^c q_i − ∫_a^b q_i)/ℓ,  Cf_i: s_i ℓ,
//!   b = ∫K τ dt = (∫_b^c C − ∫_a^b C)/ℓ,  C = ∫τ,
//!
//! with the motion (q, q̇) from cubic fits to the latched encoder edges
//! ([`EdgeTrack::state`]), the integrals by Simpson's rule on the control grid halved, and τ
//! the torque the controller's commands became through the drive it believes in
//! ([`MotorTorque`], exactly). The columns are then reduced to the base ([`IdentBase`]).
//!
//! **The estimate.** Weighted least squares (each joint's rows scaled by their RMS residual of
//! a first, unweighted pass), and a heteroscedasticity- and autocorrelation-consistent
//! covariance of the windows' scores (Newey & West 1987: consecutive windows share a half) as
//! 95 % intervals.
//!
//! **Physical consistency.** The base parameters fix only combinations of π. The model the
//! controller needs is a full set: the standard parameters nearest the controller's prior (its
//! URDF), in a metric scaled per parameter, that reproduce the identified base exactly
//! (x = x₀ + S² Pᵀ (P S² Pᵀ)⁻¹ (π̂_b − P x₀), P the base map). Each link of it is then checked
//! ([`consistency`]): mass > 0, inertia about the centre of mass positive definite and meeting
//! the triangle inequality, armature and friction ≥ 0. A violation is reported by link, not
//! repaired: a penalty or LMI formulation (Sousa & Cortesão 2014; Wensing, Kim & Slotine 2017)
//! would choose inside the consistent set; this one does not.

use crate::chain::SerialChain;
use crate::identify_ls::{weighted_window_fit, DriveBelief, EdgeTrack, Estimate, MotorTorque};
use crate::regressor::{
    identification_parameters, joint_torque_regressor, IdentBase, EXTRA_PER_JOINT, PARAMS_PER_LINK,
};
use crate::sensor::{EncoderSample, EncoderSpec};
use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen, Vector3};

/// What the controller logged at one control tick, any joint count.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChainTick {
    /// Counter-clock time of the tick (clock counts).
    pub clock: u64,
    /// The encoder registers it read, per joint.
    pub samples: Vec<EncoderSample>,
    /// The torque it commanded (after its own clamp), per motor.
    pub tau_cmd_nm: Vec<f64>,
}

/// Settings of the regression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainLsOptions {
    /// A window's half length ℓ (whole control ticks).
    pub window_s: f64,
    /// Largest gap between a joint's edges inside a window.
    pub max_gap_s: f64,
    /// Edges on each side of an instant in its cubic fit.
    pub fit_half_edges: usize,
    /// Windows of lag in the Newey–West covariance.
    pub hac_lags: usize,
    /// Slowest rate of any joint at a window's ends and middle.
    pub min_speed_rad_s: f64,
    /// Data before this time are not used.
    pub from_s: f64,
}

/// The rows of a run: A (full x columns), b, and each row's joint and window.
#[derive(Clone, Debug)]
pub struct Rows {
    /// n rows per used window, 13 n columns (x's).
    pub a: DMatrix<f64>,
    /// ∫K τ per row, N·m·s.
    pub b: DVector<f64>,
    /// The joint count.
    pub dof: usize,
    /// Windows used.
    pub used: usize,
    /// Windows cut from the run.
    pub total: usize,
    /// ℓ, s: b / ℓ is a window's mean torque, N·m.
    pub half_s: f64,
}

/// Why the identification cannot answer.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ChainLsError {
    /// Too few windows had every joint moving one way.
    #[error("only {used} of {total} windows have every joint moving one way: too little excitation (a longer run, a lower min_speed_rad_s, or a longer max_gap_s)")]
    TooFewWindows {
        /// Windows usable.
        used: usize,
        /// Windows cut from the run.
        total: usize,
    },
    /// The log does not match the chain.
    #[error("the log has {got} joints per tick, the chain {dof}")]
    Joints {
        /// Per tick.
        got: usize,
        /// The chain's.
        dof: usize,
    },
    /// The base regressor does not have full rank on the run.
    #[error("the base regressor is singular on this run: the excitation does not separate the parameters")]
    Singular,
}

/// The chain's kinematics without gravity (for the momentum's regressor).
fn weightless(model: &SerialChain) -> SerialChain {
    let mut m = model.clone();
    m.gravity_m_s2 = Vector3::zeros();
    m
}

/// The rigid-body columns at one instant: Y_p(q, q̇) (momentum, no gravity) and
/// Ẏ_p − Y(q, q̇, 0) (the force terms −(Cᵀq̇ − g)), n × 10 n each.
fn rigid_terms(
    model: &SerialChain,
    free: &SerialChain,
    data: &mut crate::chain::ChainData,
    q: &[f64],
    qd: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = q.len();
    let zero = vec![0.0; n];
    let yp = joint_torque_regressor(free, data, q, &zero, qd).clone();
    let vmax = qd.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-3);
    let eps = 1e-5 / vmax;
    let shifted =
        |sign: f64| -> Vec<f64> { q.iter().zip(qd).map(|(a, v)| a + sign * eps * v).collect() };
    let hi = joint_torque_regressor(free, data, &shifted(1.0), &zero, qd).clone();
    let lo = joint_torque_regressor(free, data, &shifted(-1.0), &zero, qd).clone();
    let yv = joint_torque_regressor(model, data, q, qd, &zero);
    let force = (hi - lo) / (2.0 * eps) - yv;
    (yp, force)
}

/// One window's n rows A (x's columns) over [t_a, t_a + 2ℓ] on the motion `state` (q, q̇ at
/// any instant, None where it is not known), its integrals by Simpson's rule with `steps`
/// intervals per half; each joint's Coulomb column by its direction at the middle (the caller
/// keeps only windows where every joint moves one way).
pub fn window(
    model: &SerialChain,
    free: &SerialChain,
    data: &mut crate::chain::ChainData,
    state: &dyn Fn(f64) -> Option<(Vec<f64>, Vec<f64>)>,
    t_a: f64,
    len: f64,
    steps: usize,
) -> Option<DMatrix<f64>> {
    let n = model.dof();
    let rigid = PARAMS_PER_LINK * n;
    let cols = (PARAMS_PER_LINK + EXTRA_PER_JOINT) * n;
    let h = len / steps as f64;
    // One half [t0, t0 + ℓ]: ∫Y_p, ∫K·force (K rising or falling), ∫q.
    let mut half = |t0: f64, rising: bool| -> Option<(DMatrix<f64>, DMatrix<f64>, Vec<f64>)> {
        let (mut ip, mut ik) = (DMatrix::zeros(n, rigid), DMatrix::zeros(n, rigid));
        let mut iq = vec![0.0; n];
        for k in 0..=steps {
            let simpson = if k == 0 || k == steps {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let wgt = simpson * h / 3.0;
            let x = k as f64 * h;
            let (q, qd) = state(t0 + x)?;
            let (yp, force) = rigid_terms(model, free, data, &q, &qd);
            let kern = if rising { x / len } else { 1.0 - x / len };
            ip += wgt * yp;
            ik += (wgt * kern) * force;
            for i in 0..n {
                iq[i] += wgt * q[i];
            }
        }
        Some((ip, ik, iq))
    };
    let (t_b, t_c) = (t_a + len, t_a + 2.0 * len);
    let (pab, kab, qab) = half(t_a, true)?;
    let (pbc, kbc, qbc) = half(t_b, false)?;
    let (qa, _) = state(t_a)?;
    let (qb, qdb) = state(t_b)?;
    let (qc, _) = state(t_c)?;
    let mut a = DMatrix::zeros(n, cols);
    let inertial = (pbc - pab) / len - (kab + kbc);
    a.view_mut((0, 0), (n, rigid)).copy_from(&inertial);
    for i in 0..n {
        let e = rigid + EXTRA_PER_JOINT * i;
        a[(i, e)] = (qc[i] - 2.0 * qb[i] + qa[i]) / len;
        a[(i, e + 1)] = (qbc[i] - qab[i]) / len;
        a[(i, e + 2)] = qdb[i].signum() * len;
    }
    Some(a)
}

/// The rows of `log` on `model`'s kinematics (its inertial values are not used).
pub fn rows(
    model: &SerialChain,
    log: &[ChainTick],
    enc: &EncoderSpec,
    drive: &DriveBelief,
    range_nm: &[f64],
    opts: &ChainLsOptions,
) -> Result<Rows, ChainLsError> {
    let n = model.dof();
    if let Some(t) = log
        .iter()
        .find(|t| t.samples.len() != n || t.tau_cmd_nm.len() != n)
    {
        return Err(ChainLsError::Joints {
            got: t.samples.len().min(t.tau_cmd_nm.len()),
            dof: n,
        });
    }
    let free = weightless(model);
    let tracks: Vec<EdgeTrack> = (0..n)
        .map(|j| EdgeTrack::from_samples(log.iter().map(|t| t.samples[j]), enc))
        .collect();
    let torque: Vec<MotorTorque> = (0..n)
        .map(|j| {
            MotorTorque::new(
                log.iter().map(|t| (t.clock, t.tau_cmd_nm[j])),
                range_nm.get(j).copied().unwrap_or(f64::INFINITY),
                drive,
                enc,
            )
        })
        .collect();
    let clock_s = enc.clock_s();
    let (Some(first), Some(last)) = (log.first(), log.last()) else {
        return Err(ChainLsError::TooFewWindows { used: 0, total: 0 });
    };
    let period = if log.len() > 1 {
        (log[1].clock - first.clock) as f64 * clock_s
    } else {
        1.0
    };
    let ticks = ((opts.window_s / period).round() as usize).max(1);
    let len = ticks as f64 * period;
    let steps = 2 * ticks;
    let (t_start, t_end) = (first.clock as f64 * clock_s, last.clock as f64 * clock_s);
    let state = |t: f64| -> Option<(Vec<f64>, Vec<f64>)> {
        let mut q = Vec::with_capacity(n);
        let mut qd = Vec::with_capacity(n);
        for tr in &tracks {
            let (x, v) = tr.state(t, opts.fit_half_edges)?;
            q.push(x);
            qd.push(v);
        }
        Some((q, qd))
    };
    let cols = (PARAMS_PER_LINK + EXTRA_PER_JOINT) * n;
    let mut data = model.data();
    let mut blocks: Vec<(DMatrix<f64>, DVector<f64>)> = Vec::new();
    let mut total = 0usize;
    let mut t_a = t_start.max(opts.from_s);
    while t_a + 2.0 * len <= t_end - opts.max_gap_s {
        let (t_b, t_c) = (t_a + len, t_a + 2.0 * len);
        total += 1;
        let block = (|| {
            for tr in &tracks {
                tr.moving(t_a, t_c, opts.max_gap_s)?;
            }
            let slowest = [t_a, t_b, t_c]
                .iter()
                .map(|&t| {
                    state(t).map(|(_, v)| v.iter().fold(f64::INFINITY, |a, v| a.min(v.abs())))
                })
                .try_fold(f64::INFINITY, |a, v| v.map(|v| a.min(v)))?;
            if slowest < opts.min_speed_rad_s {
                return None;
            }
            let a = window(model, &free, &mut data, &state, t_a, len, steps)?;
            let b = DVector::from_fn(n, |i, _| {
                (torque[i].double_integral(t_b, t_c) - torque[i].double_integral(t_a, t_b)) / len
            });
            Some((a, b))
        })();
        if let Some(bl) = block {
            blocks.push(bl);
        }
        t_a = t_b;
    }
    let used = blocks.len();
    if used < 3 * cols / n.max(1) {
        return Err(ChainLsError::TooFewWindows { used, total });
    }
    let mut a = DMatrix::zeros(used * n, cols);
    let mut b = DVector::zeros(used * n);
    for (w, (aw, bw)) in blocks.iter().enumerate() {
        a.view_mut((w * n, 0), (n, cols)).copy_from(aw);
        b.rows_mut(w * n, n).copy_from(bw);
    }
    Ok(Rows {
        a,
        b,
        dof: n,
        used,
        total,
        half_s: len,
    })
}

/// What the regression found.
#[derive(Clone, Debug)]
pub struct ChainFit {
    /// The base.
    pub base: IdentBase,
    /// Each base parameter with its 95 % interval, in the base's order.
    pub estimates: Vec<Estimate>,
    /// Windows used and cut.
    pub windows: (usize, usize),
    /// Per joint, the RMS of its rows' residual as a mean torque over ℓ, N·m.
    pub residual_rms_nm: Vec<f64>,
    /// Per joint, the RMS of its rows' mean torque, N·m (the scale of the residual).
    pub torque_rms_nm: Vec<f64>,
}

/// Weighted least squares on the base columns of `rows`, with Newey–West 95 % intervals over
/// `hac_lags` windows.
pub fn fit(rows: &Rows, base: &IdentBase, hac_lags: usize) -> Result<ChainFit, ChainLsError> {
    let n = rows.dof;
    let a = base.base.columns(&rows.a);
    let (m, r) = a.shape();
    let estimates =
        weighted_window_fit(&a, &rows.b, n, rows.used, hac_lags).ok_or(ChainLsError::Singular)?;
    let values = DVector::from_iterator(r, estimates.iter().map(|e| e.value));
    let residual_rms_nm = residual_per_joint(rows, &(&a * &values));
    let torque_rms_nm = (0..n)
        .map(|k| rms((k..m).step_by(n).map(|i| rows.b[i] / rows.half_s)))
        .collect();
    Ok(ChainFit {
        base: base.clone(),
        estimates,
        windows: (rows.used, rows.total),
        residual_rms_nm,
        torque_rms_nm,
    })
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, k) = v.fold((0.0, 0usize), |(s, k), x| (s + x * x, k + 1));
    (s / k.max(1) as f64).sqrt()
}

/// Per joint, the RMS of b − `pred` as a mean torque over ℓ, N·m.
fn residual_per_joint(rows: &Rows, pred: &DVector<f64>) -> Vec<f64> {
    let n = rows.dof;
    (0..n)
        .map(|k| {
            rms((k..rows.b.len())
                .step_by(n)
                .map(|i| (rows.b[i] - pred[i]) / rows.half_s))
        })
        .collect()
}

/// The torque a full parameter vector `x` predicts on `rows` against what was applied: per
/// joint, the RMS error of the windows' mean torque over the RMS of the mean torque itself.
pub fn prediction_error(rows: &Rows, x: &DVector<f64>) -> Vec<f64> {
    let n = rows.dof;
    let err = residual_per_joint(rows, &(&rows.a * x));
    (0..n)
        .map(|k| {
            err[k]
                / rms((k..rows.b.len())
                    .step_by(n)
                    .map(|i| rows.b[i] / rows.half_s))
        })
        .collect()
}

/// The standard parameters nearest the prior `x0` (scaled by `scale` per parameter) whose
/// base parameters are `pi_b`: x = x₀ + S² Pᵀ (P S² Pᵀ)⁻¹ (π_b − P x₀).
pub fn standard_from_base(
    base: &IdentBase,
    pi_b: &DVector<f64>,
    x0: &DVector<f64>,
    scale: &DVector<f64>,
) -> Option<DVector<f64>> {
    let p = base.map();
    let s2 = DMatrix::from_diagonal(&scale.map(|s| s * s));
    let ps = &p * &s2;
    let g = (&ps * p.transpose()).try_inverse()?;
    Some(x0 + ps.transpose() * g * (pi_b - &p * x0))
}

/// Link `i`'s pseudo-inertia J = [[Σ, h], [hᵀ, m]] of its ten parameters π_i (Wensing, Kim &
/// Slotine 2017), Σ = ½ tr(I_o) 1 − I_o the second moments about the frame's origin: the link
/// is physically consistent (m ≥ 0, the inertia about the centre of mass positive
/// semi-definite and meeting the triangle inequality) exactly where J ⪰ 0.
fn pseudo_inertia(p: &[f64]) -> nalgebra::Matrix4<f64> {
    let io = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let sigma = 0.5 * io.trace() * Matrix3::identity() - io;
    let mut j = nalgebra::Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    for k in 0..3 {
        j[(k, 3)] = p[1 + k];
        j[(3, k)] = p[1 + k];
    }
    j[(3, 3)] = p[0];
    j
}

/// The ten parameters of a pseudo-inertia (the inverse of [`pseudo_inertia`]: I_o = tr(Σ) 1 − Σ).
fn from_pseudo_inertia(j: &nalgebra::Matrix4<f64>) -> [f64; PARAMS_PER_LINK] {
    let sigma: Matrix3<f64> = j.fixed_view::<3, 3>(0, 0).into();
    let io = sigma.trace() * Matrix3::identity() - sigma;
    [
        j[(3, 3)],
        j[(0, 3)],
        j[(1, 3)],
        j[(2, 3)],
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ]
}

/// The metric in which both projections of [`consistent_from_base`] are taken: per link, the
/// Frobenius norm of its pseudo-inertia (π_iᵀ Q_i π_i = ‖J(π_i)‖²_F) over the prior's; per extra
/// parameter, its square over its scale. Returns the inverse metric, block by block.
fn metric_inverse(prior: &SerialChain, x0: &DVector<f64>) -> DMatrix<f64> {
    let n = prior.dof();
    let cols = (PARAMS_PER_LINK + EXTRA_PER_JOINT) * n;
    let scales = prior_scales(prior);
    let mut w = DMatrix::zeros(cols, cols);
    for i in 0..n {
        let k = PARAMS_PER_LINK * i;
        let size = pseudo_inertia(&x0.as_slice()[k..k + PARAMS_PER_LINK])
            .norm_squared()
            .max(1e-12);
        // Q_i = Lᵀ L, L: π_i ↦ vec J (linear).
        let mut l = DMatrix::zeros(16, PARAMS_PER_LINK);
        for c in 0..PARAMS_PER_LINK {
            let mut e = [0.0; PARAMS_PER_LINK];
            e[c] = 1.0;
            let j = pseudo_inertia(&e);
            for (r, v) in j.iter().enumerate() {
                l[(r, c)] = *v;
            }
        }
        let q = l.transpose() * l / size;
        let qi = q
            .try_inverse()
            .unwrap_or_else(|| DMatrix::identity(PARAMS_PER_LINK, PARAMS_PER_LINK));
        w.view_mut((k, k), (PARAMS_PER_LINK, PARAMS_PER_LINK))
            .copy_from(&qi);
    }
    for e in PARAMS_PER_LINK * n..cols {
        w[(e, e)] = scales[e] * scales[e];
    }
    w
}

/// What [`consistent_from_base`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Consistent {
    /// The full parameter set: every link consistent.
    pub x: DVector<f64>,
    /// Projections taken.
    pub iterations: usize,
    /// Whether `x` reproduces the identified base exactly (the affine iterate was consistent);
    /// else `x` is the last consistent iterate, off the identified base by `off_base`.
    pub exact: bool,
    /// The largest |P x − π̂_b| over each base parameter's 95 % half-width (0 when exact).
    pub off_base: f64,
}

/// A physically consistent full set for the identified base parameters `pi_b` (95 %
/// half-widths `half_width`), from the prior `prior` (the controller's URDF): alternating
/// projections (von Neumann) between the affine set {x : P x = π̂_b} and the consistent set
/// (every link's pseudo-inertia J ⪰ δ 1 with δ = 1e-9 ‖J_prior‖, armature and friction ≥ 0),
/// both in the metric of [`metric_inverse`]: J's Frobenius norm per link, in which clipping J's
/// eigenvalues is the projection onto its cone. Both sets are convex, so the iterates converge
/// to a point of their intersection where there is one — slowly where it only grazes the
/// cone, as it does where a link's true inertia sits near the triangle inequality's edge and
/// the estimate's error puts π̂_b just outside. Returns the affine iterate once it is consistent
/// (exact), else after `iterations` the last consistent iterate and how far its base
/// parameters lie from π̂_b in units of their intervals: a model that is physical and within
/// the data's uncertainty where that is below 1.
pub fn consistent_from_base(
    base: &IdentBase,
    pi_b: &DVector<f64>,
    half_width: &DVector<f64>,
    prior: &SerialChain,
    iterations: usize,
) -> Consistent {
    let n = prior.dof();
    let x0 = identification_parameters(prior);
    let winv = metric_inverse(prior, &x0);
    let p = base.map();
    let pw = &p * &winv;
    let g = (&pw * p.transpose())
        .try_inverse()
        .unwrap_or_else(|| DMatrix::zeros(p.nrows(), p.nrows()));
    let affine = |x: &DVector<f64>| -> DVector<f64> { x + pw.transpose() * &g * (pi_b - &p * x) };
    let floors: Vec<f64> = (0..n)
        .map(|i| {
            let k = PARAMS_PER_LINK * i;
            1e-9 * pseudo_inertia(&x0.as_slice()[k..k + PARAMS_PER_LINK]).norm()
        })
        .collect();
    let consistent = |x: &DVector<f64>| -> bool {
        (0..n).all(|i| {
            let k = PARAMS_PER_LINK * i;
            let j = pseudo_inertia(&x.as_slice()[k..k + PARAMS_PER_LINK]);
            j.symmetric_eigenvalues().min() >= 0.0
        }) && x.rows(PARAMS_PER_LINK * n, EXTRA_PER_JOINT * n).min() >= 0.0
    };
    let project = |x: &mut DVector<f64>| {
        for i in 0..n {
            let k = PARAMS_PER_LINK * i;
            let j = pseudo_inertia(&x.as_slice()[k..k + PARAMS_PER_LINK]);
            let eig = SymmetricEigen::new(j);
            let clipped = eig.eigenvalues.map(|l| l.max(floors[i]));
            let jp = eig.eigenvectors
                * nalgebra::Matrix4::from_diagonal(&clipped)
                * eig.eigenvectors.transpose();
            for (c, v) in from_pseudo_inertia(&jp).into_iter().enumerate() {
                x[k + c] = v;
            }
        }
        for e in PARAMS_PER_LINK * n..x.len() {
            x[e] = x[e].max(0.0);
        }
    };
    let off = |x: &DVector<f64>| -> f64 {
        (&p * x - pi_b)
            .iter()
            .zip(half_width.iter())
            .fold(0.0f64, |a, (d, h)| a.max(d.abs() / h.max(1e-300)))
    };
    let mut x = affine(&x0);
    let mut last = x.clone();
    for it in 0..=iterations {
        if consistent(&x) {
            return Consistent {
                x,
                iterations: it,
                exact: true,
                off_base: 0.0,
            };
        }
        last = x.clone();
        project(&mut last);
        x = affine(&last);
    }
    let off_base = off(&last);
    Consistent {
        x: last,
        iterations,
        exact: false,
        off_base,
    }
}

/// Per-parameter scales for [`standard_from_base`] from a prior chain: each link's mass, its
/// mass times its extent for the first moments, its mass times its extent squared for the
/// inertias (the extent the larger of its centre of mass's distance and 5 cm); the armature
/// and friction by their prior or 1e-3 of their units.
pub fn prior_scales(model: &SerialChain) -> DVector<f64> {
    let n = model.dof();
    let mut s = DVector::zeros((PARAMS_PER_LINK + EXTRA_PER_JOINT) * n);
    for (i, j) in model.joints.iter().enumerate() {
        let m = j.mass_kg.max(1e-3);
        let ext = j.com_m.norm().max(0.05);
        let k = PARAMS_PER_LINK * i;
        s[k] = m;
        for c in 1..4 {
            s[k + c] = m * ext;
        }
        for c in 4..10 {
            s[k + c] = m * ext * ext;
        }
        let e = PARAMS_PER_LINK * n + EXTRA_PER_JOINT * i;
        s[e] = j.armature_kgm2.max(1e-3);
        s[e + 1] = j.viscous_nms_rad.max(1e-3);
        s[e + 2] = j.coulomb_nm.max(1e-3);
    }
    s
}

/// `model` with the parameters `x` ([`identification_parameters`]'s order): each link's mass,
/// centre of mass and inertia about it, each joint's armature and friction.
pub fn with_parameters(model: &SerialChain, x: &DVector<f64>) -> SerialChain {
    let n = model.dof();
    let mut c = model.clone();
    for (i, j) in c.joints.iter_mut().enumerate() {
        let k = PARAMS_PER_LINK * i;
        let m = x[k];
        let h = Vector3::new(x[k + 1], x[k + 2], x[k + 3]);
        let com = if m != 0.0 { h / m } else { Vector3::zeros() };
        let io = Matrix3::new(
            x[k + 4],
            x[k + 5],
            x[k + 7], //
            x[k + 5],
            x[k + 6],
            x[k + 8], //
            x[k + 7],
            x[k + 8],
            x[k + 9],
        );
        j.mass_kg = m;
        j.com_m = com;
        j.inertia_com_kgm2 = io - m * (com.dot(&com) * Matrix3::identity() - com * com.transpose());
        let e = PARAMS_PER_LINK * n + EXTRA_PER_JOINT * i;
        j.armature_kgm2 = x[e];
        j.viscous_nms_rad = x[e + 1];
        j.coulomb_nm = x[e + 2];
    }
    c
}

/// One link's physical consistency.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkCheck {
    /// The joint's name.
    pub name: String,
    /// What fails (empty: consistent).
    pub failures: Vec<String>,
}

/// Each link of `model` checked: mass > 0; inertia about the centre of mass positive definite
/// (its eigenvalues λ > 0) and meeting the triangle inequality (λ_i ≤ λ_j + λ_k: a density
/// with non-negative second moments); armature, viscous and Coulomb friction ≥ 0.
pub fn consistency(model: &SerialChain) -> Vec<LinkCheck> {
    model
        .joints
        .iter()
        .map(|j| {
            let mut f = Vec::new();
            if j.mass_kg.is_nan() || j.mass_kg <= 0.0 {
                f.push(format!("mass {} kg ≤ 0", j.mass_kg));
            }
            let lam = SymmetricEigen::new(j.inertia_com_kgm2).eigenvalues;
            let tol = 1e-12 * lam.amax().max(1e-12);
            if lam.iter().any(|&l| l <= 0.0) {
                f.push(format!("inertia about the centre of mass not positive definite (eigenvalues {:.3e}, {:.3e}, {:.3e})", lam[0], lam[1], lam[2]));
            }
            for i in 0..3 {
                if lam[i] > lam[(i + 1) % 3] + lam[(i + 2) % 3] + tol {
                    f.push(format!("inertia breaks the triangle inequality (eigenvalues {:.3e}, {:.3e}, {:.3e})", lam[0], lam[1], lam[2]));
                    break;
                }
            }
            for (what, v) in [
                ("armature", j.armature_kgm2),
                ("viscous friction", j.viscous_nms_rad),
                ("Coulomb friction", j.coulomb_nm),
            ] {
                if v < 0.0 {
                    f.push(format!("{what} {v} < 0"));
                }
            }
            LinkCheck {
                name: j.name.clone(),
                failures: f,
            }
        })
        .collect()
}

/// The truth of the base parameters: the full vector of `model` projected onto `base`.
pub fn base_truth(model: &SerialChain, base: &IdentBase) -> DVector<f64> {
    base.project(&identification_parameters(model))
}
