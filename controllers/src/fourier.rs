//! The exciting trajectory of the chain identification ([`crate::identify_chain`], issue 38): a
//! finite Fourier series per joint (Swevers, Ganseman, Tükel, De Schutter & Van Brussel 1997,
//! "Optimal robot excitation and identification", IEEE T-RA 13(5)), designed for the condition
//! number of the base regressor within the joints' ranges, speeds and torques, clear of a
//! keep-out plane and of the arm's own links.
//!
//! **The trajectory.** With ω_f = 2π f_f and τ the time since the motion started,
//!
//!   q_i(τ) = q_i,start + s(τ) Σ_{l=1}^{L} [a_il/(ω_f l) sin(ω_f l τ) − b_il/(ω_f l) cos(ω_f l τ)],
//!
//! s(τ) = 10u³ − 15u⁴ + 6u⁵, u = τ / ramp (clamped to [0, 1]): a quintic blend from rest at the
//! start pose into the periodic motion (a departure from Swevers', who start on the orbit; the
//! blend lets the arm begin at rest where the world puts it). After the ramp the motion is
//! periodic with period 1/f_f and its spectrum is known: the harmonics l f_f only.
//!
//! **The design** ([`design`]). The coefficients are drawn from a seed, scaled by the largest
//! factor that keeps every sample of the ramp and one period within the limits
//! ([`DesignSpec`]), and scored by the condition number of the base regressor W_b stacked over
//! one period with its columns scaled to unit norm (the rigid-body base columns, and the
//! friction and armature columns the identification fits). The best of `candidates` draws is
//! then refined by random perturbations, each kept only if it lowers the score (a seeded
//! random search in place of Swevers' constrained Gauss–Newton; the same objective and
//! constraints). The torque limit is checked on the controller's own model — what it knows
//! before it has identified anything.
//!
//! **Collisions** are checked on the links as segments between successive joint origins (and
//! the tip), each of radius `link_radius_m`: every point must stay above `keep_above_z_m`
//! (a table, a floor), and two links that are not neighbours must stay 2 r apart, or no closer
//! than at the start pose where they start closer (the wrist's links of a Panda sit within
//! centimetres of each other by design).
//!
//! **The law** that follows it ([`crate::ChainLaw::Fourier`]): the model's inverse dynamics
//! along the plan plus a PD servo per joint on its encoder,
//! τ = RNEA_model(q_d, q̇_d, q̈_d) + friction_model(q̇_d) + Kp (q_d − q̂) + Kd (q̇_d − q̂̇).
//! The identification uses the motion the arm made, not the plan.

use crate::chain::{forward_kinematics, inverse_dynamics, SerialChain};
use crate::regressor::IdentBase;
use nalgebra::{DMatrix, Vector3};

/// The most joints an excitation drives.
pub const MAX_JOINTS: usize = 7;
/// The most harmonics per joint.
pub const MAX_HARMONICS: usize = 8;

/// One joint's series.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FourierJoint {
    /// The pose the motion starts from, rad.
    pub start_rad: f64,
    /// The sine coefficients a_l, rad/s (first `harmonics`).
    pub a: [f64; MAX_HARMONICS],
    /// The cosine coefficients b_l, rad/s.
    pub b: [f64; MAX_HARMONICS],
    /// The servo's proportional gain, N·m/rad.
    pub kp_nm_rad: f64,
    /// The servo's derivative gain, N·m·s/rad.
    pub kd_nms_rad: f64,
}

/// The whole arm's exciting motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FourierExcitation {
    /// The base frequency f_f, Hz.
    pub base_hz: f64,
    /// Harmonics per joint, L ≤ [`MAX_HARMONICS`].
    pub harmonics: usize,
    /// Joints driven (the chain's, ≤ [`MAX_JOINTS`]).
    pub joints: usize,
    /// When the motion starts (held at the start pose before), s.
    pub start_s: f64,
    /// The blend from rest, s.
    pub ramp_s: f64,
    /// Per joint.
    pub series: [FourierJoint; MAX_JOINTS],
}

/// The quintic blend s(u) and its first two derivatives in τ.
fn blend(tau: f64, ramp: f64) -> (f64, f64, f64) {
    if ramp <= 0.0 || tau >= ramp {
        return (1.0, 0.0, 0.0);
    }
    if tau <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let u = tau / ramp;
    (
        u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
        30.0 * u * u * (1.0 - u) * (1.0 - u) / ramp,
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (ramp * ramp),
    )
}

impl FourierExcitation {
    /// The period of the motion once blended in, s.
    pub fn period_s(&self) -> f64 {
        1.0 / self.base_hz
    }

    /// Joint `i`'s planned (q, q̇, q̈) at `t_s`.
    pub fn at(&self, i: usize, t_s: f64) -> (f64, f64, f64) {
        let j = &self.series[i];
        let tau = t_s - self.start_s;
        if tau <= 0.0 {
            return (j.start_rad, 0.0, 0.0);
        }
        let w = std::f64::consts::TAU * self.base_hz;
        let (mut f, mut fd, mut fdd) = (0.0, 0.0, 0.0);
        for l in 0..self.harmonics {
            let wl = w * (l + 1) as f64;
            let (s, c) = (wl * tau).sin_cos();
            let (a, b) = (j.a[l], j.b[l]);
            f += (a * s - b * c) / wl;
            fd += a * c + b * s;
            fdd += wl * (-a * s + b * c);
        }
        let (s, sd, sdd) = blend(tau, self.ramp_s);
        (
            j.start_rad + s * f,
            sd * f + s * fd,
            sdd * f + 2.0 * sd * fd + s * fdd,
        )
    }

    /// Every joint's plan at `t_s`: (q, q̇, q̈) as three vectors of `joints`.
    pub fn plan(&self, t_s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut out = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..self.joints {
            let (q, qd, qdd) = self.at(i, t_s);
            out.0.push(q);
            out.1.push(qd);
            out.2.push(qdd);
        }
        out
    }
}

/// What the design must respect, per joint in chain order.
#[derive(Clone, Debug, PartialEq)]
pub struct DesignSpec {
    /// f_f, Hz.
    pub base_hz: f64,
    /// L.
    pub harmonics: usize,
    /// The blend from rest, s.
    pub ramp_s: f64,
    /// Each joint's range (lower, upper), rad, already narrowed by the margin the caller keeps.
    pub range_rad: Vec<[f64; 2]>,
    /// Each joint's top speed, rad/s.
    pub max_speed_rad_s: Vec<f64>,
    /// The share of each actuator's torque limit the model's torque may reach.
    pub torque_share: f64,
    /// The plane every link must stay above (a table, a floor), m; None: no plane.
    pub keep_above_z_m: Option<f64>,
    /// The links' radius for the collision checks, m.
    pub link_radius_m: f64,
    /// The servo gains per joint.
    pub kp_nm_rad: Vec<f64>,
    /// Derivative gains per joint.
    pub kd_nms_rad: Vec<f64>,
    /// Random draws scored.
    pub candidates: usize,
    /// Refining perturbations tried on the best draw.
    pub refinements: usize,
    /// Samples per period for the constraints and the score.
    pub samples: usize,
    /// The seed of the draws.
    pub seed: u64,
}

/// Why a design failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DesignError {
    /// The spec does not fit the chain or is not finite.
    #[error("{0}")]
    Spec(String),
    /// No draw met the limits even scaled down twentyfold.
    #[error("no exciting trajectory within the limits from the start pose ({0}): widen the ranges, raise the speeds, lower the base frequency, or start away from the limits")]
    Infeasible(String),
}

/// The designed trajectory and what it scored.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// The trajectory.
    pub excitation: FourierExcitation,
    /// cond(W_b) with unit-norm columns over one period.
    pub condition: f64,
    /// The best random draw's score, before the refinement.
    pub condition_first: f64,
    /// The largest share of any joint's range, speed and torque limit reached.
    pub range_share: f64,
    /// The largest share of a speed limit reached.
    pub speed_share: f64,
    /// The largest share of a torque limit reached (the model's torque).
    pub torque_share: f64,
}

/// The links as segments between successive joint origins and the tip, after
/// [`forward_kinematics`].
pub fn segments(
    model: &SerialChain,
    data: &crate::chain::ChainData,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let n = model.dof();
    (0..n)
        .map(|i| {
            let b = if i + 1 < n {
                data.origin_m[i + 1]
            } else {
                data.tip_m
            };
            (data.origin_m[i], b)
        })
        .collect()
}

/// The distance between segments [p1, q1] and [p2, q2] (Ericson, *Real-Time Collision
/// Detection*, 2005, §5.1.9).
pub fn segment_distance(
    p1: Vector3<f64>,
    q1: Vector3<f64>,
    p2: Vector3<f64>,
    q2: Vector3<f64>,
) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let eps = 1e-18;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > eps {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// The links' geometric limits: every segment end that starts above the keep-out plane stays
/// `link_radius_m` above it, and two links that are not neighbours stay 2 r apart, or no closer
/// than 0.9 × their distance at the start pose where they start closer.
pub(crate) struct Clearance {
    /// Per pair (i, j), j ≥ i + 2: the smallest distance allowed.
    pairs: Vec<(usize, usize, f64)>,
    /// Points of the start pose above the plane (by segment end): only those are held above it.
    plane_checked: Vec<bool>,
    keep_above_z_m: Option<f64>,
    link_radius_m: f64,
}

impl Clearance {
    /// The limits at the start pose `start`.
    pub(crate) fn new(
        model: &SerialChain,
        start: &[f64],
        link_radius_m: f64,
        keep_above_z_m: Option<f64>,
    ) -> Self {
        let mut data = model.data();
        forward_kinematics(model, &mut data, start);
        let segs = segments(model, &data);
        let n = segs.len();
        let two_r = 2.0 * link_radius_m;
        let mut pairs = Vec::new();
        for i in 0..n {
            for j in i + 2..n {
                let d0 = segment_distance(segs[i].0, segs[i].1, segs[j].0, segs[j].1);
                pairs.push((i, j, two_r.min(0.9 * d0)));
            }
        }
        let plane_checked = segs
            .iter()
            .map(|s| keep_above_z_m.is_some_and(|z| s.1.z > z + link_radius_m))
            .collect();
        Self {
            pairs,
            plane_checked,
            keep_above_z_m,
            link_radius_m,
        }
    }

    /// Whether the links `segs` (at some pose) are within the limits.
    pub(crate) fn clear(&self, segs: &[(Vector3<f64>, Vector3<f64>)]) -> bool {
        if let Some(z) = self.keep_above_z_m {
            for (s, check) in segs.iter().zip(&self.plane_checked) {
                if *check && s.1.z < z + self.link_radius_m {
                    return false;
                }
            }
        }
        self.pairs
            .iter()
            .all(|&(i, j, min)| segment_distance(segs[i].0, segs[i].1, segs[j].0, segs[j].1) >= min)
    }
}

/// The limits, evaluated on a trajectory.
struct Limits<'a> {
    model: &'a SerialChain,
    spec: &'a DesignSpec,
    clearance: Clearance,
}

impl<'a> Limits<'a> {
    fn new(model: &'a SerialChain, spec: &'a DesignSpec, start: &[f64]) -> Self {
        Self {
            model,
            spec,
            clearance: Clearance::new(model, start, spec.link_radius_m, spec.keep_above_z_m),
        }
    }

    /// The largest share of any limit the trajectory reaches over the ramp and one period
    /// (≤ 1: within every limit; collisions count as a share above 1), and the shares of range,
    /// speed and torque apart.
    fn worst(&self, ex: &FourierExcitation, data: &mut crate::chain::ChainData) -> [f64; 4] {
        let n = self.model.dof();
        let total = ex.ramp_s + ex.period_s();
        let steps =
            self.spec.samples + (self.spec.samples as f64 * ex.ramp_s * ex.base_hz).ceil() as usize;
        let (mut range, mut speed, mut torque, mut geometry) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for k in 0..=steps {
            let t = ex.start_s + total * k as f64 / steps as f64;
            let (q, qd, qdd) = ex.plan(t);
            for i in 0..n {
                let [lo, hi] = self.spec.range_rad[i];
                let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                range = range.max((q[i] - mid).abs() / half);
                speed = speed.max(qd[i].abs() / self.spec.max_speed_rad_s[i]);
            }
            let tau = inverse_dynamics(self.model, data, &q, &qd, &qdd);
            for (i, j) in self.model.joints.iter().enumerate() {
                torque = torque.max(tau[i].abs() / (self.spec.torque_share * j.torque_limit_nm));
            }
            let segs = segments(self.model, data);
            if !self.clearance.clear(&segs) {
                geometry = geometry.max(2.0);
            }
        }
        [
            range.max(speed).max(torque).max(geometry),
            range,
            speed,
            torque,
        ]
    }
}

/// cond(W_b) with unit-norm columns, W_b the identification's base regressor
/// ([`IdentBase::regressor_row`]) stacked over one period of `ex` after its ramp.
pub fn condition(
    model: &SerialChain,
    base: &IdentBase,
    ex: &FourierExcitation,
    samples: usize,
) -> f64 {
    let n = model.dof();
    let mut data = model.data();
    let cols = base.len();
    let mut w = DMatrix::zeros(samples * n, cols);
    for k in 0..samples {
        let t = ex.start_s + ex.ramp_s + ex.period_s() * k as f64 / samples as f64;
        let (q, qd, qdd) = ex.plan(t);
        let y = base.regressor_row(model, &mut data, &q, &qd, &qdd);
        w.view_mut((k * n, 0), (n, cols)).copy_from(&y);
    }
    for mut c in w.column_iter_mut() {
        let norm = c.norm();
        if norm > 0.0 {
            c /= norm;
        } else {
            return f64::INFINITY;
        }
    }
    let sv = w.singular_values();
    let (max, min) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &s| (a.max(s), b.min(s)));
    if min > 0.0 {
        max / min
    } else {
        f64::INFINITY
    }
}

/// The design: the coefficient direction `c` scaled by the largest factor (bisection, 12 steps)
/// that keeps it within every limit, or None where even a twentieth of it breaks one.
fn scaled(
    limits: &Limits,
    base: &FourierExcitation,
    data: &mut crate::chain::ChainData,
) -> Option<(FourierExcitation, [f64; 4])> {
    let at = |alpha: f64| {
        let mut e = *base;
        for s in e.series.iter_mut().take(e.joints) {
            for l in 0..e.harmonics {
                s.a[l] *= alpha;
                s.b[l] *= alpha;
            }
        }
        e
    };
    let (mut lo, mut hi) = (0.05, 1.0);
    let first = at(hi);
    let w = limits.worst(&first, data);
    if w[0] <= 1.0 {
        return Some((first, w));
    }
    if limits.worst(&at(lo), data)[0] > 1.0 {
        return None;
    }
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        if limits.worst(&at(mid), data)[0] <= 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let e = at(lo);
    let w = limits.worst(&e, data);
    Some((e, w))
}

/// The exciting trajectory for `model` from the pose `start` (motion from `start_s`), by the
/// seeded search above.
pub fn design(
    model: &SerialChain,
    base: &IdentBase,
    start: &[f64],
    start_s: f64,
    spec: &DesignSpec,
) -> Result<Design, DesignError> {
    let n = model.dof();
    let per_joint = [
        spec.range_rad.len(),
        spec.max_speed_rad_s.len(),
        spec.kp_nm_rad.len(),
        spec.kd_nms_rad.len(),
        start.len(),
    ];
    if n > MAX_JOINTS || per_joint.iter().any(|&k| k != n) {
        return Err(DesignError::Spec(format!(
            "the excitation needs one range, top speed, kp, kd and start angle per joint of the {n}-joint chain (at most {MAX_JOINTS})"
        )));
    }
    if spec.harmonics == 0 || spec.harmonics > MAX_HARMONICS {
        return Err(DesignError::Spec(format!(
            "harmonics must be 1 to {MAX_HARMONICS} (got {})",
            spec.harmonics
        )));
    }
    for i in 0..n {
        let [lo, hi] = spec.range_rad[i];
        if !(lo < start[i] && start[i] < hi) {
            return Err(DesignError::Infeasible(format!(
                "joint {} starts at {} rad, outside its range narrowed by the margin, [{lo}, {hi}]",
                i + 1,
                start[i]
            )));
        }
    }
    let limits = Limits::new(model, spec, start);
    let mut rng = crate::seeded::Uniform(spec.seed);
    let mut data = model.data();
    let mut blank = FourierExcitation {
        base_hz: spec.base_hz,
        harmonics: spec.harmonics,
        joints: n,
        start_s,
        ramp_s: spec.ramp_s,
        series: [FourierJoint::default(); MAX_JOINTS],
    };
    for i in 0..n {
        blank.series[i].start_rad = start[i];
        blank.series[i].kp_nm_rad = spec.kp_nm_rad[i];
        blank.series[i].kd_nms_rad = spec.kd_nms_rad[i];
    }
    // A draw: each coefficient uniform within ± the joint's top speed over L (so that the sum
    // of the harmonics' speeds stays near it).
    let draw = |rng: &mut crate::seeded::Uniform| {
        let mut e = blank;
        for i in 0..n {
            let amp = spec.max_speed_rad_s[i] / spec.harmonics as f64;
            for l in 0..spec.harmonics {
                e.series[i].a[l] = rng.next(-amp, amp);
                e.series[i].b[l] = rng.next(-amp, amp);
            }
        }
        e
    };
    let mut best: Option<(f64, FourierExcitation, [f64; 4])> = None;
    for _ in 0..spec.candidates {
        let e = draw(&mut rng);
        let Some((e, w)) = scaled(&limits, &e, &mut data) else {
            continue;
        };
        let c = condition(model, base, &e, spec.samples);
        if best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((c, e, w));
        }
    }
    let Some((mut score, mut ex, mut shares)) = best else {
        return Err(DesignError::Infeasible(format!(
            "{} draws, none within the limits scaled down to 5 %",
            spec.candidates
        )));
    };
    let first = score;
    for k in 0..spec.refinements {
        let sigma = 0.3 * (1.0 - k as f64 / spec.refinements.max(1) as f64) + 0.02;
        let mut e = ex;
        for i in 0..n {
            let amp = spec.max_speed_rad_s[i] / spec.harmonics as f64;
            for l in 0..spec.harmonics {
                e.series[i].a[l] += rng.next(-sigma, sigma) * amp;
                e.series[i].b[l] += rng.next(-sigma, sigma) * amp;
            }
        }
        let Some((e, w)) = scaled(&limits, &e, &mut data) else {
            continue;
        };
        let c = condition(model, base, &e, spec.samples);
        if c < score {
            (score, ex, shares) = (c, e, w);
        }
    }
    Ok(Design {
        excitation: ex,
        condition: score,
        condition_first: first,
        range_share: shares[1],
        speed_share: shares[2],
        torque_share: shares[3],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn excitation() -> FourierExcitation {
        let mut e = FourierExcitation {
            base_hz: 0.2,
            harmonics: 3,
            joints: 1,
            start_s: 1.0,
            ramp_s: 2.0,
            series: [FourierJoint::default(); MAX_JOINTS],
        };
        e.series[0].start_rad = 0.3;
        e.series[0].a[..3].copy_from_slice(&[0.4, -0.2, 0.1]);
        e.series[0].b[..3].copy_from_slice(&[0.1, 0.3, -0.2]);
        e
    }

    /// The plan's position is the integral of its speed and its speed of its acceleration,
    /// through the blend and after it; it starts at rest at the start pose.
    #[test]
    fn the_plan_is_consistent_and_starts_at_rest() {
        let e = excitation();
        assert_eq!(e.at(0, 1.0), (0.3, 0.0, 0.0));
        let h = 1e-5;
        let (mut x, mut v) = (0.3, 0.0);
        let mut t = 1.0;
        while t < 9.0 {
            let (_, xd, xdd) = e.at(0, t + 0.5 * h);
            x += xd * h;
            v += xdd * h;
            t += h;
            let (xp, vp, _) = e.at(0, t);
            assert!(
                (x - xp).abs() < 1e-6 && (v - vp).abs() < 1e-6,
                "at {t}: {x} {xp} {v} {vp}"
            );
        }
        // Periodic after the blend.
        let (a, b) = (e.at(0, 3.5), e.at(0, 8.5));
        assert!((a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
    }

    /// Crossing segments are 0 apart, parallel ones their offset, skew ones their common
    /// normal's length.
    #[test]
    fn segment_distances() {
        let v = Vector3::new;
        let d = segment_distance(
            v(-1.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, -1.0, 0.0),
            v(0.0, 1.0, 0.0),
        );
        assert!(d.abs() < 1e-15);
        let d = segment_distance(
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 0.5, 0.0),
            v(1.0, 0.5, 0.0),
        );
        assert!((d - 0.5).abs() < 1e-15);
        let d = segment_distance(
            v(-1.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, -1.0, 0.3),
            v(0.0, 1.0, 0.3),
        );
        assert!((d - 0.3).abs() < 1e-15);
        let d = segment_distance(
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(2.0, 0.0, 0.0),
            v(3.0, 0.0, 0.0),
        );
        assert!((d - 1.0).abs() < 1e-15);
    }
}
