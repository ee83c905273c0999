//! The impedance-controllable space Ω(P, ξ, Fr, ζ, R) of Appendix 5, for any serial chain whose
//! task has as many axes as it has joints (the paper's arm on (y, z), its 3-DOF form on
//! (x, y, z)): the points of the workspace where, under the target impedance, a motion and a
//! contact force, every actuator stays within its limit — and, as a second layer, where the
//! target's inertia is not so far below the arm's own that the estimator's lag takes all its
//! damping. A redundant arm (more joints than axes: the Panda, the UR5 on a 3-D task) is
//! refused by name ([`Space::new`]): its torques on a plan depend on the null-space posture,
//! which Ω's inputs do not fix.
//!
//! **Torque layer.** With the tip on its plan (X = X0, Ẋ = Ẋ0, Ẍ = Ẍ0: e = 0 in (11)) and held
//! there against a steady contact force Fe on the arm, the joints move at q̇ = J⁻¹Ẋ,
//! q̈ = J⁻¹(Ẍ0 − J̇q̇), and the law (12) fed that state commands
//!
//!   τ = (M − JᵀMtJ) q̈ + (D − JᵀMtJ̇) q̇ + JᵀMtẌ0 + Cf s(q̇) + h − JᵀFe = M q̈ + D q̇ + Cf s(q̇) + h − JᵀFe
//!
//! (the target's Mt, B and K drop out on the plan; the force is quasi-static — the torque a
//! force's onset costs through the target's small Mt depends on how fast it rises, and is not
//! in this layer). q is the chain's relative coordinates, so τ is the motor torques (on the
//! paper's arm, its (Q2 + Q3, Q3)). The point's ratio is max_i |τ_i| / τ_max,i over every demand
//! of a set: speeds up to |Ẋ| ≤ v, accelerations |Ẍ0| ≤ a and forces |Fe| ≤ F in every
//! direction (the torque is affine in Ẍ0 and Fe, so their bounding circle or sphere suffices; in
//! Ẋ it is quadratic, so 0, v/2 and v are tried), or the states of a planned path.
//!
//! **Stability layer.** The tip's own inertia on axis i at the point is Λ_ii, Λ = J⁻ᵀ M J⁻¹;
//! the target's inertia ratio there is ξ_i = Mt_i / Λ_ii. An effective lag τ of the acceleration
//! estimate fed back through (M − JᵀMtJ) leaves the damping ratio
//!
//!   ζ_eff,i ≈ ζ_i − (1 − ξ_i)/(2ξ_i) · ω_i τ          (ξ_i < 1; no loss for ξ_i ≥ 1),
//!
//! the boundary the 1-DOF step's limit figure measures. Where ζ_eff ≤ 0 the target oscillates
//! (the paper's warning): those points are outside Ω whatever the torques.
//!
//! The paper's closed forms of the same layers are the test oracle (controllers/tests/space.rs).

use crate::chain::{ChainData, SerialChain};
use crate::error::ControllerError;
use crate::task_law::{chain_state, ChainState, TaskAxes, TaskTarget};
use nalgebra::{SMatrix, SVector};
use std::f64::consts::TAU;

/// The motion and contact a point of Ω must allow.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Demand {
    /// Largest tip speed |Ẋ|, m/s.
    pub speed_m_s: f64,
    /// Largest planned acceleration |Ẍ0|, m/s².
    pub accel_m_s2: f64,
    /// Largest contact force |Fe| on the tip, N.
    pub force_n: f64,
}

/// The largest torque ratio of a state (or of a set of demands) and which joint sets it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueRatio<const N: usize> {
    /// max_i |τ_i| / τ_max,i.
    pub ratio: f64,
    /// The joint (index into the chain) that sets it.
    pub joint: usize,
    /// The motor torques of the worst demand, N·m.
    pub tau_nm: SVector<f64, N>,
    /// The worst demand's contact force on the tip, N.
    pub force_n: SVector<f64, N>,
}

/// Ω's inputs: the controller's model as a chain, the task's axes (as many as joints), the
/// target on them, whether the law uses its acceleration term (the stability layer's lag acts
/// through it), and each motor's torque limit.
#[derive(Clone, Debug)]
pub struct Space<const N: usize> {
    /// The controller's model.
    pub chain: SerialChain,
    /// The task's axes.
    pub axes: TaskAxes<N>,
    /// The target impedance on them.
    pub target: TaskTarget<N>,
    /// Whether the law uses its acceleration term.
    pub acceleration_term: bool,
    /// Each motor's torque limit, N·m.
    pub limits_nm: SVector<f64, N>,
}

impl<const N: usize> Space<N> {
    /// Ω of `chain` on `axes` with the chain's own torque limits; refused unless the chain has
    /// exactly N joints (module doc: a redundant arm's Ω is not defined by these inputs).
    pub fn new(
        chain: SerialChain,
        axes: TaskAxes<N>,
        target: TaskTarget<N>,
        acceleration_term: bool,
    ) -> Result<Self, ControllerError> {
        if chain.dof() != N {
            return Err(ControllerError::NotApplicable {
                what: "Appendix 5's Ω",
                needs: "as many joints as task axes (a redundant arm's torques on a plan depend on its null-space posture)",
                joints: chain.dof(),
                axes: N,
            });
        }
        let limits_nm = SVector::from_fn(|i, _| chain.joints[i].torque_limit_nm);
        Ok(Self {
            chain,
            axes,
            target,
            acceleration_term,
            limits_nm,
        })
    }

    /// A workspace for [`Space`]'s computations.
    pub fn data(&self) -> ChainData {
        self.chain.data()
    }

    fn state(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> ChainState<N, N> {
        chain_state(&self.chain, data, &self.axes, q, qd, qd)
    }

    /// The motor torques the arm needs at joint angles `q` with the tip moving at `xd`,
    /// accelerating at `xdd0` (the plan's) and a steady force `fe` on it (module doc), and the
    /// joint rates q̇ = J⁻¹ẋ; `None` at a singular point.
    pub fn motion(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        xdd0: &SVector<f64, N>,
        fe: &SVector<f64, N>,
    ) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        let s0 = self.state(data, q, &SVector::zeros());
        let j_inv = s0.jacobian.try_inverse()?;
        let qd = j_inv * xd;
        let s = self.state(data, q, &qd);
        let qdd = j_inv * (xdd0 - s.jdot_qd);
        let tau = s.mass_matrix * qdd + s.friction_nm + s.bias_nm - s.jacobian.transpose() * fe;
        Some((tau, qd))
    }

    /// The motor torques of [`Space::motion`] alone.
    pub fn torque(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        xdd0: &SVector<f64, N>,
        fe: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        self.motion(data, q, xd, xdd0, fe).map(|(tau, _)| tau)
    }

    /// The torque ratio of torques `tau` under force `fe` (the first joint wins a tie).
    fn ratio_of(&self, tau: SVector<f64, N>, fe: SVector<f64, N>) -> TorqueRatio<N> {
        let (mut ratio, mut joint) = (0.0, 0);
        for i in 0..N {
            let r = tau[i].abs() / self.limits_nm[i];
            if r > ratio {
                (ratio, joint) = (r, i);
            }
        }
        TorqueRatio {
            ratio,
            joint,
            tau_nm: tau,
            force_n: fe,
        }
    }

    /// The torque ratio of one state.
    pub fn ratio(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        xd: &SVector<f64, N>,
        xdd0: &SVector<f64, N>,
        fe: &SVector<f64, N>,
    ) -> Option<TorqueRatio<N>> {
        Some(self.ratio_of(self.torque(data, q, xd, xdd0, fe)?, *fe))
    }

    /// The worst ratio over every demand of `d` at `q`, each magnitude in every direction of
    /// `dirs` (unit vectors on the task's axes). `None` at a singular point.
    pub fn worst(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        d: &Demand,
        dirs: &[SVector<f64, N>],
    ) -> Option<TorqueRatio<N>> {
        let mut speeds = vec![SVector::zeros()];
        if d.speed_m_s > 0.0 {
            speeds.extend(spread(0.5 * d.speed_m_s, dirs));
            speeds.extend(spread(d.speed_m_s, dirs));
        }
        self.worst_of(
            data,
            q,
            &speeds,
            &spread(d.accel_m_s2, dirs),
            &spread(d.force_n, dirs),
        )
    }

    /// The worst ratio at `q` over every combination of the tip velocities, plan accelerations
    /// and contact forces given (the first met wins a tie). `None` at a singular point (or with
    /// an empty set).
    pub fn worst_of(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        speeds: &[SVector<f64, N>],
        accels: &[SVector<f64, N>],
        forces: &[SVector<f64, N>],
    ) -> Option<TorqueRatio<N>> {
        let mut worst: Option<TorqueRatio<N>> = None;
        for xd in speeds {
            for a in accels {
                for f in forces {
                    let r = self.ratio(data, q, xd, a, f)?;
                    if worst.is_none_or(|w| r.ratio > w.ratio) {
                        worst = Some(r);
                    }
                }
            }
        }
        worst
    }

    /// The model's actuator energy along a plan, ∫ Σ_i |τ_i q̇_i| dt: each motor's output on its
    /// own joint's (relative) rate, as the paper's P = (p1, …, pm) lists them (no motor is
    /// credited with power another gives back; on the paper's arm P3 = τ3 (θ̇3 − θ̇2)). The tip on
    /// the plan with no contact force: `at(t)` gives the joint angles and the tip's planned
    /// velocity and acceleration on the task's axes at t. The midpoint rule every `dt_s` over
    /// [t0, t1], and the largest torque ratio met. `None` where `at` finds no angles or the plan
    /// meets a singular point.
    pub fn plan_energy_j(
        &self,
        data: &mut ChainData,
        at: impl Fn(f64) -> Option<PlanState<N>>,
        t0_s: f64,
        t1_s: f64,
        dt_s: f64,
    ) -> Option<(f64, f64)> {
        let n = ((t1_s - t0_s) / dt_s).ceil().max(1.0) as usize;
        let h = (t1_s - t0_s) / n as f64;
        let (mut e, mut peak) = (0.0, 0.0f64);
        let zero = SVector::zeros();
        for k in 0..n {
            let p = at(t0_s + (k as f64 + 0.5) * h)?;
            let (tau, qd) = self.motion(data, &p.q_rad, &p.xd_m_s, &p.xdd_m_s2, &zero)?;
            e += tau.component_mul(&qd).abs().sum() * h;
            peak = peak.max(self.ratio_of(tau, zero).ratio);
        }
        Some((e, peak))
    }

    /// The tip's own inertia per task axis at `q`: the diagonal of Λ = J⁻ᵀ M J⁻¹.
    pub fn tip_inertia_kg(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
    ) -> Option<SVector<f64, N>> {
        let s = self.state(data, q, &SVector::zeros());
        let j_inv = s.jacobian.try_inverse()?;
        let lambda: SMatrix<f64, N, N> = j_inv.transpose() * s.mass_matrix * j_inv;
        Some(lambda.diagonal())
    }

    /// ζ_eff per axis at `q` for an effective lag `lag_s` of the acceleration estimate (module
    /// doc); the assigned ζ where ξ ≥ 1 or without the acceleration term.
    pub fn effective_zeta(
        &self,
        data: &mut ChainData,
        q: &SVector<f64, N>,
        lag_s: f64,
    ) -> Option<SVector<f64, N>> {
        let lambda = self.tip_inertia_kg(data, q)?;
        let t = &self.target;
        Some(SVector::<f64, N>::from_fn(|i, _| {
            let (m, k, b) = (t.mass_kg[i], t.stiffness_n_m[i], t.damping_n_s_m[i]);
            let z = b / (2.0 * (k * m).sqrt());
            let xi = m / lambda[i];
            if !self.acceleration_term || xi >= 1.0 {
                z
            } else {
                zeta_with_lag(z, xi, (k / m).sqrt() / TAU, lag_s)
            }
        }))
    }
}

/// One state of a plan as [`Space::plan_energy_j`] takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanState<const N: usize> {
    /// The joint angles with the tip on X0, rad (the chain's coordinates).
    pub q_rad: SVector<f64, N>,
    /// Ẋ0 on the task's axes, m/s.
    pub xd_m_s: SVector<f64, N>,
    /// Ẍ0 on the task's axes, m/s².
    pub xdd_m_s2: SVector<f64, N>,
}

/// `mag` times each of `dirs` (the zero vector alone for `mag` = 0).
pub fn spread<const N: usize>(mag: f64, dirs: &[SVector<f64, N>]) -> Vec<SVector<f64, N>> {
    if mag == 0.0 {
        return vec![SVector::zeros()];
    }
    dirs.iter().map(|d| d * mag).collect()
}

/// `n` unit vectors spread evenly over the circle, from +y (the planar arm's demand directions).
pub fn circle(n: usize) -> Vec<SVector<f64, 2>> {
    let n = n.max(1);
    (0..n)
        .map(|i| {
            let a = TAU * i as f64 / n as f64;
            SVector::<f64, 2>::new(a.cos(), a.sin())
        })
        .collect()
}

/// The 14 unit directions of a 3-D task: ±x, ±y, ±z and the cube's diagonals.
pub fn sphere() -> Vec<SVector<f64, 3>> {
    let mut d = Vec::with_capacity(14);
    for i in 0..3 {
        for s in [1.0, -1.0] {
            let mut v = SVector::<f64, 3>::zeros();
            v[i] = s;
            d.push(v);
        }
    }
    for sx in [1.0, -1.0] {
        for sy in [1.0, -1.0] {
            for sz in [1.0, -1.0] {
                d.push(SVector::<f64, 3>::new(sx, sy, sz) / 3f64.sqrt());
            }
        }
    }
    d
}

/// ζ_eff ≈ ζ − (1 − ξ)/(2ξ)·ωτ: the damping a lag τ of θ̈ in the (M − JᵀMtJ)q̈ term leaves a
/// target of inertia ratio ξ (a fraction) and natural frequency fn.
pub fn zeta_with_lag(zeta: f64, xi: f64, fn_hz: f64, lag_s: f64) -> f64 {
    zeta - (1.0 - xi) / (2.0 * xi) * TAU * fn_hz * lag_s
}
