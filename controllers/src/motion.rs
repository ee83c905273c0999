//! Seeded varied free motion for any chain (issue 39): what a collision detector is calibrated
//! and judged on — point-to-point moves to random targets across the joints' ranges, multi-sine
//! joint motion and rests, at speeds from slow to the joints' limits, each segment drawn from a
//! seed and kept only if it stays within the limits.
//!
//! **The segments**, one after another from the start pose (held until `start_s`):
//!
//! - *a move*: q(τ) = a + (b − a) s(τ/T), s(u) = 10u³ − 15u⁴ + 6u⁵, to a target b uniform in
//!   each joint's range; its length T is the shortest that keeps every joint at or below a speed
//!   share σ (drawn uniform in `speed_share`) of its top speed, the quintic's peak rate being
//!   15/8 |b − a| / T;
//! - *a multi-sine*: q_i(τ) = c_i + w(τ) Σ_{l=1}^{3} A_il sin(2π f_l τ + φ_il) about the pose c
//!   it starts from, frequencies f_l uniform in 0.2–1.5 Hz, phases uniform, the window w a
//!   quintic blend in and out over 1 s (so it starts and ends at rest on c), the amplitudes
//!   scaled so that the largest rate is σ of the top speed and every joint stays in range;
//! - *a rest* of a length uniform in `rest_s`.
//!
//! A drawn move or multi-sine is sampled every 20 ms for the model's torque (within
//! `torque_share` of each limit; a move too fast for it is lengthened), a keep-out plane and the
//! links' clearance (the links as segments between joint origins, as in [`crate::fourier`]).
//! A draw that fails is drawn again (up to 20 times), and a rest takes its place if none passes.
//!
//! **The law** that follows it ([`crate::ChainLaw::Motion`]) is the chain identification's:
//! the model's inverse dynamics along the plan plus a PD servo per joint on its encoder — a
//! cobot's own position control in free motion.

use crate::chain::{inverse_dynamics, SerialChain};
use crate::fourier::{segments, Clearance, MAX_JOINTS};
use crate::seeded::Uniform;

/// What the motion must respect and how it is drawn, per joint in chain order (the first
/// `joints` entries of each array).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionSpec {
    /// The draws' seed.
    pub seed: u64,
    /// Joints driven.
    pub joints: usize,
    /// The start pose, rad.
    pub start_rad: [f64; MAX_JOINTS],
    /// Held at the start pose until then, s.
    pub start_s: f64,
    /// Segments are drawn until this time, s (the motion rests at its last pose after).
    pub duration_s: f64,
    /// Each joint's range (lower, upper), rad, already narrowed by the caller's margin.
    pub range_rad: [[f64; 2]; MAX_JOINTS],
    /// Each joint's top speed, rad/s.
    pub max_speed_rad_s: [f64; MAX_JOINTS],
    /// The speed share σ of a segment is drawn uniform in [lo, hi].
    pub speed_share: [f64; 2],
    /// The share of each actuator's limit the model's torque may reach.
    pub torque_share: f64,
    /// A plane every link stays above, m (None: none).
    pub keep_above_z_m: Option<f64>,
    /// The links' radius for the clearance checks, m.
    pub link_radius_m: f64,
    /// A rest's length is drawn uniform in [lo, hi], s.
    pub rest_s: [f64; 2],
    /// The chance a segment is a multi-sine (else a move; a rest follows every segment with
    /// the chance `rest_chance`).
    pub sine_chance: f64,
    /// The chance a rest follows a segment.
    pub rest_chance: f64,
    /// The servo's proportional gains, N·m/rad.
    pub kp_nm_rad: [f64; MAX_JOINTS],
    /// Its derivative gains, N·m·s/rad.
    pub kd_nms_rad: [f64; MAX_JOINTS],
}

/// Sines per joint in a multi-sine segment.
const SINES: usize = 3;
/// The multi-sine's blend in and out, s.
const SINE_BLEND_S: f64 = 1.0;
/// The checks' sampling, s.
const CHECK_DT_S: f64 = 0.02;
/// Draws of one segment before a rest takes its place.
const TRIES: usize = 20;

/// One segment of the motion. (Drawn once per run: the multi-sine's fixed-size arrays make it
/// the large variant, and nothing copies segments per tick.)
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Segment {
    /// A quintic move from `from` to `to`.
    Move {
        /// Its start, s.
        t0_s: f64,
        /// Its length, s.
        length_s: f64,
        /// The start pose, rad.
        from: [f64; MAX_JOINTS],
        /// The target, rad.
        to: [f64; MAX_JOINTS],
        /// The speed share it was drawn at.
        share: f64,
    },
    /// A windowed sum of sines about `center`.
    Sine {
        /// Its start, s.
        t0_s: f64,
        /// Its length, s.
        length_s: f64,
        /// The pose it swings about, rad.
        center: [f64; MAX_JOINTS],
        /// Amplitudes A_il, rad.
        amp_rad: [[f64; SINES]; MAX_JOINTS],
        /// Frequencies f_l, Hz (shared by the joints).
        freq_hz: [f64; SINES],
        /// Phases φ_il, rad.
        phase_rad: [[f64; SINES]; MAX_JOINTS],
        /// The speed share σ it was drawn at.
        share: f64,
    },
    /// Held at `at`.
    Rest {
        /// Its start, s.
        t0_s: f64,
        /// Its length, s.
        length_s: f64,
        /// The pose, rad.
        at: [f64; MAX_JOINTS],
    },
}

impl Segment {
    fn span(&self) -> (f64, f64) {
        match self {
            Segment::Move { t0_s, length_s, .. }
            | Segment::Sine { t0_s, length_s, .. }
            | Segment::Rest { t0_s, length_s, .. } => (*t0_s, *length_s),
        }
    }

    /// Joint `i`'s (q, q̇, q̈) at `t_s` (within the segment).
    fn at(&self, i: usize, t_s: f64) -> (f64, f64, f64) {
        match self {
            Segment::Move {
                t0_s,
                length_s,
                from,
                to,
                ..
            } => {
                let (s, sd, sdd) = quintic((t_s - t0_s) / length_s);
                let d = to[i] - from[i];
                (
                    from[i] + d * s,
                    d * sd / length_s,
                    d * sdd / (length_s * length_s),
                )
            }
            Segment::Sine {
                t0_s,
                length_s,
                center,
                amp_rad,
                freq_hz,
                phase_rad,
                ..
            } => {
                let tau = t_s - t0_s;
                let (w, wd, wdd) = window(tau, *length_s);
                let (mut f, mut fd, mut fdd) = (0.0, 0.0, 0.0);
                for l in 0..SINES {
                    let om = std::f64::consts::TAU * freq_hz[l];
                    let (s, c) = (om * tau + phase_rad[i][l]).sin_cos();
                    let a = amp_rad[i][l];
                    f += a * s;
                    fd += a * om * c;
                    fdd -= a * om * om * s;
                }
                (
                    center[i] + w * f,
                    wd * f + w * fd,
                    wdd * f + 2.0 * wd * fd + w * fdd,
                )
            }
            Segment::Rest { at, .. } => (at[i], 0.0, 0.0),
        }
    }

    fn end_pose(&self, n: usize) -> [f64; MAX_JOINTS] {
        let (t0, len) = self.span();
        let mut q = [0.0; MAX_JOINTS];
        for (i, x) in q.iter_mut().enumerate().take(n) {
            *x = self.at(i, t0 + len).0;
        }
        q
    }
}

/// s(u), ds/du, d²s/du² of the quintic from rest to rest, u clamped to [0, 1].
fn quintic(u: f64) -> (f64, f64, f64) {
    if u <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if u >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    (
        u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
        30.0 * u * u * (1.0 - u) * (1.0 - u),
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
    )
}

/// The multi-sine's window: a quintic blend in over [`SINE_BLEND_S`], 1, a blend out.
fn window(tau: f64, length_s: f64) -> (f64, f64, f64) {
    let b = SINE_BLEND_S;
    if tau < b {
        let (s, sd, sdd) = quintic(tau / b);
        (s, sd / b, sdd / (b * b))
    } else if tau > length_s - b {
        let (s, sd, sdd) = quintic((length_s - tau) / b);
        (s, -sd / b, sdd / (b * b))
    } else {
        (1.0, 0.0, 0.0)
    }
}

/// The whole motion: its segments in time order and the servo's gains.
#[derive(Clone, Debug, PartialEq)]
pub struct VariedMotion {
    /// The spec it was drawn from.
    pub spec: MotionSpec,
    /// The segments, from `spec.start_s` on.
    pub segments: Vec<Segment>,
}

/// Why a motion could not be drawn.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MotionError {
    /// The spec does not fit the chain, or is not finite.
    #[error("{0}")]
    Spec(String),
}

impl VariedMotion {
    /// Every joint's planned (q, q̇, q̈) at `t_s`.
    pub fn at(&self, t_s: f64) -> [(f64, f64, f64); MAX_JOINTS] {
        let n = self.spec.joints;
        let mut out = [(0.0, 0.0, 0.0); MAX_JOINTS];
        let seg = self.segment_at(t_s);
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = match seg {
                Some(s) => s.at(i, t_s),
                None => (self.rest_pose(t_s)[i], 0.0, 0.0),
            };
        }
        out
    }

    /// The segment running at `t_s` (None before the start and after the last).
    pub fn segment_at(&self, t_s: f64) -> Option<&Segment> {
        let k = self.segments.partition_point(|s| s.span().0 <= t_s);
        let s = self.segments.get(k.checked_sub(1)?)?;
        let (t0, len) = s.span();
        (t_s <= t0 + len).then_some(s)
    }

    fn rest_pose(&self, t_s: f64) -> [f64; MAX_JOINTS] {
        match self.segments.last() {
            Some(s) if t_s > s.span().0 => s.end_pose(self.spec.joints),
            _ => self.spec.start_rad,
        }
    }
}

/// The checks of a drawn segment on the model: torque within its share, the plane and the
/// links' clearance ([`crate::fourier`]'s, from the start pose).
struct Checks<'a> {
    model: &'a SerialChain,
    spec: &'a MotionSpec,
    clearance: Clearance,
}

impl<'a> Checks<'a> {
    fn new(model: &'a SerialChain, spec: &'a MotionSpec) -> Self {
        let n = model.dof();
        Self {
            model,
            spec,
            clearance: Clearance::new(
                model,
                &spec.start_rad[..n],
                spec.link_radius_m,
                spec.keep_above_z_m,
            ),
        }
    }

    /// (torque within its share, geometry clear) over the segment's samples.
    fn segment(&self, seg: &Segment, data: &mut crate::chain::ChainData) -> (bool, bool) {
        let n = self.model.dof();
        let (t0, len) = seg.span();
        let steps = (len / CHECK_DT_S).ceil().max(1.0) as usize;
        let (mut torque_ok, mut geometry_ok) = (true, true);
        for k in 0..=steps {
            let t = t0 + len * k as f64 / steps as f64;
            let p: Vec<(f64, f64, f64)> = (0..n).map(|i| seg.at(i, t)).collect();
            let q: Vec<f64> = p.iter().map(|x| x.0).collect();
            let qd: Vec<f64> = p.iter().map(|x| x.1).collect();
            let qdd: Vec<f64> = p.iter().map(|x| x.2).collect();
            let tau = inverse_dynamics(self.model, data, &q, &qd, &qdd);
            for (i, j) in self.model.joints.iter().enumerate() {
                if tau[i].abs() > self.spec.torque_share * j.torque_limit_nm {
                    torque_ok = false;
                }
            }
            if !self.clearance.clear(&segments(self.model, data)) {
                geometry_ok = false;
            }
            if !torque_ok && !geometry_ok {
                break;
            }
        }
        (torque_ok, geometry_ok)
    }
}

/// Draws the motion `spec` asks for on the model `model` (the controller's own: it knows its
/// limits before anything touches it).
pub fn generate(model: &SerialChain, spec: &MotionSpec) -> Result<VariedMotion, MotionError> {
    let n = model.dof();
    if n != spec.joints || n > MAX_JOINTS || n == 0 {
        return Err(MotionError::Spec(format!(
            "the motion drives {} joints, the chain has {n} (at most {MAX_JOINTS})",
            spec.joints
        )));
    }
    let finite = |x: f64| x.is_finite();
    for i in 0..n {
        let [lo, hi] = spec.range_rad[i];
        if !(finite(lo) && finite(hi) && lo < hi) {
            return Err(MotionError::Spec(format!(
                "joint {}'s range [{lo}, {hi}] rad is not a finite interval",
                i + 1
            )));
        }
        if !(spec.max_speed_rad_s[i] > 0.0 && finite(spec.max_speed_rad_s[i])) {
            return Err(MotionError::Spec(format!(
                "joint {}'s top speed must be finite and > 0 (got {})",
                i + 1,
                spec.max_speed_rad_s[i]
            )));
        }
    }
    let [s_lo, s_hi] = spec.speed_share;
    if !(s_lo > 0.0 && s_lo <= s_hi && s_hi <= 1.0) {
        return Err(MotionError::Spec(format!(
            "the speed share [{s_lo}, {s_hi}] must lie in (0, 1], low first"
        )));
    }
    let [r_lo, r_hi] = spec.rest_s;
    if !(r_lo >= 0.0 && r_lo <= r_hi && finite(r_hi)) {
        return Err(MotionError::Spec(format!(
            "the rest's length [{r_lo}, {r_hi}] s must be finite, ≥ 0, low first"
        )));
    }
    let checks = Checks::new(model, spec);
    let mut data = model.data();
    let mut rng = Uniform(spec.seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut segments = Vec::new();
    let mut t = spec.start_s;
    // The pose a segment starts from, clamped into the ranges (the first move brings a start
    // pose outside them back in).
    let mut at = spec.start_rad;
    while t < spec.duration_s {
        let mut placed = None;
        for _ in 0..TRIES {
            let share = rng.next(s_lo, s_hi);
            let sine = rng.next(0.0, 1.0) < spec.sine_chance;
            let seg = if sine {
                draw_sine(spec, n, &at, t, share, &mut rng)
            } else {
                draw_move(spec, n, &at, t, share, &mut rng)
            };
            let Some(mut seg) = seg else { continue };
            // A move too fast for the torque is lengthened (up to 3 times).
            let mut ok = checks.segment(&seg, &mut data);
            let mut stretch = 0;
            while !ok.0 && ok.1 && stretch < 3 {
                if let Segment::Move { length_s, .. } = &mut seg {
                    *length_s *= 1.4;
                } else if let Segment::Sine { amp_rad, .. } = &mut seg {
                    for row in amp_rad.iter_mut() {
                        for a in row.iter_mut() {
                            *a *= 0.6;
                        }
                    }
                }
                ok = checks.segment(&seg, &mut data);
                stretch += 1;
            }
            if ok.0 && ok.1 {
                placed = Some(seg);
                break;
            }
        }
        let seg = placed.unwrap_or(Segment::Rest {
            t0_s: t,
            length_s: r_hi.max(0.5),
            at,
        });
        let (t0, len) = seg.span();
        at = seg.end_pose(n);
        t = t0 + len;
        segments.push(seg);
        if rng.next(0.0, 1.0) < spec.rest_chance && r_hi > 0.0 {
            let len = rng.next(r_lo, r_hi);
            if len > 0.0 {
                segments.push(Segment::Rest {
                    t0_s: t,
                    length_s: len,
                    at,
                });
                t += len;
            }
        }
    }
    Ok(VariedMotion {
        spec: *spec,
        segments,
    })
}

fn draw_move(
    spec: &MotionSpec,
    n: usize,
    from: &[f64; MAX_JOINTS],
    t0_s: f64,
    share: f64,
    rng: &mut Uniform,
) -> Option<Segment> {
    let mut to = [0.0; MAX_JOINTS];
    let mut length_s: f64 = 0.3;
    for i in 0..n {
        let [lo, hi] = spec.range_rad[i];
        to[i] = rng.next(lo, hi);
        let top = share * spec.max_speed_rad_s[i];
        length_s = length_s.max(1.875 * (to[i] - from[i]).abs() / top);
    }
    Some(Segment::Move {
        t0_s,
        length_s,
        from: *from,
        to,
        share,
    })
}

fn draw_sine(
    spec: &MotionSpec,
    n: usize,
    center: &[f64; MAX_JOINTS],
    t0_s: f64,
    share: f64,
    rng: &mut Uniform,
) -> Option<Segment> {
    let length_s = rng.next(3.0, 8.0);
    let mut freq_hz = [0.0; SINES];
    for f in freq_hz.iter_mut() {
        *f = rng.next(0.2, 1.5);
    }
    let mut amp_rad = [[0.0; SINES]; MAX_JOINTS];
    let mut phase_rad = [[0.0; SINES]; MAX_JOINTS];
    for i in 0..n {
        let [lo, hi] = spec.range_rad[i];
        // Room on the nearer side of the range; a joint at its end stays still.
        let room = (center[i] - lo).min(hi - center[i]).max(0.0);
        let mut raw = [0.0; SINES];
        for l in 0..SINES {
            raw[l] = rng.next(0.0, 1.0);
            phase_rad[i][l] = rng.next(0.0, std::f64::consts::TAU);
        }
        // Σ A_l 2π f_l = σ v_max bounds the rate; Σ A_l ≤ room the range.
        let rate: f64 = (0..SINES)
            .map(|l| raw[l] * std::f64::consts::TAU * freq_hz[l])
            .sum();
        let sum: f64 = raw.iter().sum();
        if rate <= 0.0 || sum <= 0.0 {
            continue;
        }
        let scale = (share * spec.max_speed_rad_s[i] / rate).min(room / sum);
        for l in 0..SINES {
            amp_rad[i][l] = scale * raw[l];
        }
    }
    Some(Segment::Sine {
        t0_s,
        length_s,
        center: *center,
        amp_rad,
        freq_hz,
        phase_rad,
        share,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::SerialChain;
    use crate::model::ArmModel;

    fn spec(n: usize, seed: u64) -> MotionSpec {
        let mut s = MotionSpec {
            seed,
            joints: n,
            start_rad: [0.0; MAX_JOINTS],
            start_s: 0.5,
            duration_s: 120.0,
            range_rad: [[-1.0, 1.0]; MAX_JOINTS],
            max_speed_rad_s: [2.0; MAX_JOINTS],
            speed_share: [0.05, 1.0],
            torque_share: 0.9,
            keep_above_z_m: None,
            link_radius_m: 0.02,
            rest_s: [0.2, 1.0],
            sine_chance: 0.4,
            rest_chance: 0.3,
            kp_nm_rad: [100.0; MAX_JOINTS],
            kd_nms_rad: [10.0; MAX_JOINTS],
        };
        s.start_rad[1] = 0.3;
        s
    }

    /// The drawn motion is continuous in q and q̇ across its segments, stays within every
    /// joint's range and top speed, and mixes moves, multi-sines and rests at speeds over the
    /// share's span.
    #[test]
    fn the_motion_is_continuous_and_within_its_limits() {
        let chain = SerialChain::dd2(&ArmModel::paper());
        let sp = spec(2, 7);
        let m = generate(&chain, &sp).expect("drawn");
        let (mut moves, mut sines, mut rests) = (0, 0, 0);
        let (mut slow, mut fast) = (f64::INFINITY, 0.0f64);
        for s in &m.segments {
            match s {
                Segment::Move { share, .. } => {
                    moves += 1;
                    slow = slow.min(*share);
                    fast = fast.max(*share);
                }
                Segment::Sine { .. } => sines += 1,
                Segment::Rest { .. } => rests += 1,
            }
        }
        assert!(
            moves > 5 && sines > 3 && rests > 3,
            "{moves} {sines} {rests}"
        );
        assert!(slow < 0.3 && fast > 0.8, "shares {slow}..{fast}");
        let dt = 1e-3;
        let mut prev = m.at(0.0);
        let mut top = [0.0f64; 2];
        for k in 1..(125.0 / dt) as usize {
            let p = m.at(k as f64 * dt);
            for i in 0..2 {
                let [lo, hi] = sp.range_rad[i];
                assert!(
                    p[i].0 >= lo - 1e-9 && p[i].0 <= hi + 1e-9,
                    "joint {i} at {}",
                    p[i].0
                );
                top[i] = top[i].max(p[i].1.abs() / sp.max_speed_rad_s[i]);
                // q and q̇ continuous: the change over dt is its rate (and acceleration) × dt.
                assert!((p[i].0 - prev[i].0).abs() <= 2.0 * dt * 2.0 + 1e-9);
                assert!(
                    (p[i].1 - prev[i].1).abs() <= 60.0 * dt,
                    "q̇ jumps at {}",
                    k as f64 * dt
                );
            }
            prev = p;
        }
        assert!(
            top.iter().all(|&s| s <= 1.0 + 1e-9 && s > 0.7),
            "top speed shares {top:?}"
        );
    }

    /// The draws are the seed's: the same seed the same motion, another seed another.
    #[test]
    fn the_seed_decides_the_motion() {
        let chain = SerialChain::dd2(&ArmModel::paper());
        let a = generate(&chain, &spec(2, 3)).expect("a");
        let b = generate(&chain, &spec(2, 3)).expect("b");
        let c = generate(&chain, &spec(2, 4)).expect("c");
        assert_eq!(a, b);
        assert_ne!(a.segments, c.segments);
    }
}
