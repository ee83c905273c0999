//! Encoder emulation. **This is where encoder edges are made.**
//!
//! Physics steps at its own period (0.25 ms by default); the encoder's edges are found between
//! two steps, never by stepping physics at the counter's rate. Rapier integrates semi-implicitly
//! (q₁ = q₀ + v₁·h), so within a step the joint angle moves linearly from q₀ to q₁: the edge at
//! level kΔ (Δ = 2π / pulses_per_rev) is crossed at
//!
//!   t = t₀ + h · (kΔ − q₀) / (q₁ − q₀),
//!
//! and latched as the counter-clock value ⌊t · f_clk⌋ (1 MHz in the paper). Crossed upward the
//! count becomes k, downward k − 1 (see `controllers::sensor`). A reversal inside one step is not
//! seen — consistent with the integrator, which has none either.
//!
//! With Rapier's internal solver substeps (`rates.solver_substeps` > 1) one physics step is
//! several integrator steps whose intermediate states are not handed out, so the angle inside
//! the step is taken as the cubic Hermite curve through both ends' angles and rates,
//!
//!   q(s) = h₀₀(s) q₀ + h₁₀(s) h q̇₀ + h₀₁(s) q₁ + h₁₁(s) h q̇₁,   s = (t − t₀)/h ∈ [0, 1],
//!
//! split at its turning points (roots of q′(s)) into monotone pieces; every level a piece
//! crosses is located by Newton's method, kept inside a shrinking bracket, to 1e-12 of the step
//! (far below one 1 µs clock count), so a reversal inside a step is seen as edges down and back up.

use controllers::{EncoderSample, EncoderSpec};

/// One joint's encoder and its up/down counter, latched on the counter clock.
#[derive(Clone, Debug)]
pub struct Encoder {
    spec: EncoderSpec,
    pulse_rad: f64,
    sample: EncoderSample,
    edges: u64,
}

impl Encoder {
    /// An encoder at angle `q0` (count ⌊q0/Δ⌋, no edge yet).
    pub fn new(spec: EncoderSpec, q0_rad: f64) -> Self {
        let pulse_rad = spec.pulse_rad();
        Self {
            spec,
            pulse_rad,
            sample: EncoderSample {
                count: (q0_rad / pulse_rad).floor() as i64,
                ..Default::default()
            },
            edges: 0,
        }
    }

    /// Registers as they read now.
    pub fn sample(&self) -> EncoderSample {
        self.sample
    }

    /// Edges seen since the start.
    pub fn edges(&self) -> u64 {
        self.edges
    }

    fn latch(&mut self, t_ns: f64, count: i64, dir: i8) {
        let tick = (t_ns * self.spec.clock_hz as f64 / 1e9).floor() as u64;
        let s = &mut self.sample;
        s.prev_edge_clock = s.last_edge_clock;
        s.prev_edge_dir = s.last_edge_dir;
        s.last_edge_clock = Some(tick);
        s.last_edge_dir = dir;
        s.count = count;
        self.edges += 1;
    }

    /// The angle moved along the cubic Hermite curve from (`q0`, rate `v0`) at `t0_ns` to
    /// (`q1`, `v1`) at `t1_ns`: latch every edge crossed, in time order.
    pub fn advance_cubic(&mut self, t0_ns: u64, q0: f64, v0: f64, t1_ns: u64, q1: f64, v1: f64) {
        let h_ns = (t1_ns - t0_ns) as f64;
        let h_s = h_ns * 1e-9;
        // q(s) = a s³ + b s² + c s + d on s ∈ [0, 1].
        let (m0, m1) = (h_s * v0, h_s * v1);
        let a = 2.0 * q0 + m0 - 2.0 * q1 + m1;
        let b = -3.0 * q0 - 2.0 * m0 + 3.0 * q1 - m1;
        let c = m0;
        let q = |s: f64| ((a * s + b) * s + c) * s + q0;
        let dq = |s: f64| (3.0 * a * s + 2.0 * b) * s + c;
        // Turning points: 3a s² + 2b s + c = 0 inside (0, 1); the cuts 0, roots…, 1, in order.
        let mut cuts = [0.0; 4];
        let mut n = 1;
        let (qa, qb, qc) = (3.0 * a, 2.0 * b, c);
        let mut roots = [f64::NAN; 2];
        if qa.abs() > 1e-300 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc > 0.0 {
                let r = disc.sqrt();
                let (r0, r1) = ((-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa));
                roots = [r0.min(r1), r0.max(r1)];
            }
        } else if qb.abs() > 1e-300 {
            roots[0] = -qc / qb;
        }
        for r in roots {
            if r > 0.0 && r < 1.0 {
                cuts[n] = r;
                n += 1;
            }
        }
        cuts[n] = 1.0;
        n += 1;
        let d = self.pulse_rad;
        let t0 = t0_ns as f64;
        for w in cuts[..n].windows(2) {
            let (sa, sb) = (w[0], w[1]);
            let (ya, yb) = (q(sa), if sb == 1.0 { q1 } else { q(sb) });
            let (c0, c1) = ((ya / d).floor() as i64, (yb / d).floor() as i64);
            if c0 == c1 {
                continue;
            }
            // The piece is monotone: Newton's method for each level, kept inside a bracket
            // that shrinks with every evaluation (a bisection step whenever Newton would leave
            // it), to 1e-12 of the step.
            let up = yb > ya;
            let crossing = |level: f64| {
                let (mut lo, mut hi) = (sa, sb);
                let mut s = sa + (sb - sa) * ((level - ya) / (yb - ya)).clamp(0.0, 1.0);
                for _ in 0..100 {
                    let f = q(s) - level;
                    if (f < 0.0) == up {
                        lo = s;
                    } else {
                        hi = s;
                    }
                    let newton = s - f / dq(s);
                    if (newton - s).abs() <= 1e-12 {
                        // Converged: s stands (on a straight piece that is the first guess,
                        // the same crossing as `advance` finds).
                        break;
                    }
                    s = if newton > lo && newton < hi {
                        newton
                    } else {
                        0.5 * (lo + hi)
                    };
                    if hi - lo <= 1e-12 {
                        break;
                    }
                }
                (t0 + h_ns * s).min(t1_ns as f64)
            };
            if c1 > c0 {
                for k in (c0 + 1)..=c1 {
                    let t = crossing(k as f64 * d);
                    self.latch(t, k, 1);
                }
            } else {
                for k in ((c1 + 1)..=c0).rev() {
                    let t = crossing(k as f64 * d);
                    self.latch(t, k - 1, -1);
                }
            }
        }
    }

    /// The angle moved from `q0` at `t0_ns` to `q1` at `t1_ns`: latch every edge crossed.
    pub fn advance(&mut self, t0_ns: u64, q0: f64, t1_ns: u64, q1: f64) {
        let d = self.pulse_rad;
        let c0 = (q0 / d).floor() as i64;
        let c1 = (q1 / d).floor() as i64;
        if c0 == c1 || q1 == q0 {
            return;
        }
        let (t0, h) = (t0_ns as f64, (t1_ns - t0_ns) as f64);
        let at =
            |level: f64| (t0 + h * ((level - q0) / (q1 - q0)).clamp(0.0, 1.0)).min(t1_ns as f64);
        if c1 > c0 {
            for k in (c0 + 1)..=c1 {
                self.latch(at(k as f64 * d), k, 1);
            }
        } else {
            for k in ((c1 + 1)..=c0).rev() {
                self.latch(at(k as f64 * d), k - 1, -1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: EncoderSpec = EncoderSpec {
        pulses_per_rev: 8000,
        clock_hz: 1_000_000,
    };

    #[test]
    fn edges_are_interpolated_between_steps_and_quantized_to_the_clock() {
        let d = SPEC.pulse_rad();
        let mut e = Encoder::new(SPEC, 0.5 * d);
        // Over one 250 µs step from 0.5Δ to 3.5Δ: edges at Δ, 2Δ, 3Δ → 1/6, 1/2, 5/6 of the step.
        e.advance(1_000_000, 0.5 * d, 1_250_000, 3.5 * d);
        let s = e.sample();
        assert_eq!(s.count, 3);
        assert_eq!(e.edges(), 3);
        assert_eq!(s.last_edge_clock, Some(1000 + 208)); // 1000 µs + 208.33 µs, floored
        assert_eq!(s.prev_edge_clock, Some(1000 + 125));
        assert_eq!(s.last_edge_dir, 1);
        // Back down across 3Δ and 2Δ: count 1, the edge angle is 2Δ.
        e.advance(1_250_000, 3.5 * d, 1_500_000, 1.5 * d);
        let s = e.sample();
        assert_eq!(s.count, 1);
        assert_eq!(s.last_edge_dir, -1);
        assert!((s.angle_at_last_edge(&SPEC).unwrap() - 2.0 * d).abs() < 1e-15);
        assert_eq!(s.last_edge_clock, Some(1250 + 187)); // 3/4 of the step, 187.5 µs floored
    }

    #[test]
    fn cubic_edges_follow_the_curve_through_both_ends() {
        let d = SPEC.pulse_rad();
        // Constant rate: the cubic is the line, so it agrees with `advance`.
        let (mut lin, mut cub) = (Encoder::new(SPEC, 0.5 * d), Encoder::new(SPEC, 0.5 * d));
        let h_s = 250e-6;
        let v = 3.0 * d / h_s;
        lin.advance(1_000_000, 0.5 * d, 1_250_000, 3.5 * d);
        cub.advance_cubic(1_000_000, 0.5 * d, v, 1_250_000, 3.5 * d, v);
        assert_eq!(lin.sample(), cub.sample());
        assert_eq!(cub.edges(), 3);
        // A reversal inside the step: up from 0.5Δ at rate +v, back to 0.5Δ at rate −v. The
        // curve peaks at 0.5Δ + v·h/4 = 1.25Δ: one edge up across Δ, one back down.
        let mut e = Encoder::new(SPEC, 0.5 * d);
        e.advance_cubic(0, 0.5 * d, v, 250_000, 0.5 * d, -v);
        assert_eq!(e.edges(), 2);
        let s = e.sample();
        assert_eq!(s.count, 0);
        assert_eq!(s.last_edge_dir, -1);
        assert_eq!(s.prev_edge_dir, 1);
        // q(s) = 0.5Δ + 3Δ·s(1 − s) crosses Δ at s = (1 ± √(1/3))/2.
        let s_up = 0.5 * (1.0 - (1.0f64 / 3.0).sqrt());
        assert_eq!(s.prev_edge_clock, Some((s_up * 250.0).floor() as u64));
        assert_eq!(
            s.last_edge_clock,
            Some(((1.0 - s_up) * 250.0).floor() as u64)
        );
    }

    #[test]
    fn negative_angles_count_down_from_zero() {
        let d = SPEC.pulse_rad();
        let mut e = Encoder::new(SPEC, 0.1 * d);
        assert_eq!(e.sample().count, 0);
        e.advance(0, 0.1 * d, 100_000, -1.2 * d);
        assert_eq!(e.sample().count, -2);
        assert_eq!(e.edges(), 2);
    }

    /// The edges of a cubic step by brute force: every level crossing of q(s) found by
    /// bisection between samples 1e-4 of the step apart (no turning points needed; a level
    /// crossed twice between samples would be missed, which a 2 ms step at these rates cannot
    /// do), latched as `latch` does.
    fn reference_edges(q0: f64, v0: f64, q1: f64, v1: f64, h_ns: u64) -> Vec<(i64, u64, i8)> {
        let h_s = h_ns as f64 * 1e-9;
        let (m0, m1) = (h_s * v0, h_s * v1);
        let a = 2.0 * q0 + m0 - 2.0 * q1 + m1;
        let b = -3.0 * q0 - 2.0 * m0 + 3.0 * q1 - m1;
        let q = |s: f64| ((a * s + b) * s + m0) * s + q0;
        let d = SPEC.pulse_rad();
        let mut out = Vec::new();
        let n = 10_000;
        for i in 0..n {
            let (sa, sb) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            let (ya, yb) = (q(sa), if i + 1 == n { q1 } else { q(sb) });
            let (c0, c1) = ((ya / d).floor() as i64, (yb / d).floor() as i64);
            let levels: Vec<i64> = if c1 > c0 {
                ((c0 + 1)..=c1).collect()
            } else {
                ((c1 + 1)..=c0).rev().collect()
            };
            for k in levels {
                let level = k as f64 * d;
                let (mut lo, mut hi) = (sa, sb);
                while hi - lo > 1e-15 {
                    let mid = 0.5 * (lo + hi);
                    if (q(mid) < level) == (yb > ya) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let tick = (0.5 * (lo + hi) * h_ns as f64 * 1e-3).floor() as u64;
                out.push(if yb > ya {
                    (k, tick, 1)
                } else {
                    (k - 1, tick, -1)
                });
            }
        }
        out
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, failure_persistence: None, ..Default::default() })]

        /// Newton's method on the cubic finds the same edges, in the same order and on the
        /// same 1 µs ticks, as brute-force bisection, reversals included.
        #[test]
        fn cubic_edges_match_brute_force(
            q0 in -0.01f64..0.01,
            v0 in -3.0f64..3.0,
            v1 in -3.0f64..3.0,
            dq in -0.006f64..0.006,
        ) {
            let h_ns = 2_000_000;
            let q1 = q0 + dq;
            let mut e = Encoder::new(SPEC, q0);
            e.advance_cubic(0, q0, v0, h_ns, q1, v1);
            let want = reference_edges(q0, v0, q1, v1, h_ns);
            proptest::prop_assert_eq!(e.edges() as usize, want.len());
            let got = e.sample();
            if let Some(&(count, tick, dir)) = want.last() {
                proptest::prop_assert_eq!((got.count, got.last_edge_clock, got.last_edge_dir), (count, Some(tick), dir));
            }
            if want.len() >= 2 {
                let (_, tick, dir) = want[want.len() - 2];
                proptest::prop_assert_eq!((got.prev_edge_clock, got.prev_edge_dir), (Some(tick), dir));
            }
        }
    }
}
