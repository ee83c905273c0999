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

use controllers::{EncoderSample, EncoderSpec};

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
        s.prev_edge_tick = s.last_edge_tick;
        s.prev_edge_dir = s.last_edge_dir;
        s.last_edge_tick = Some(tick);
        s.last_edge_dir = dir;
        s.count = count;
        self.edges += 1;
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
        assert_eq!(s.last_edge_tick, Some(1000 + 208)); // 1000 µs + 208.33 µs, floored
        assert_eq!(s.prev_edge_tick, Some(1000 + 125));
        assert_eq!(s.last_edge_dir, 1);
        // Back down across 3Δ and 2Δ: count 1, the edge angle is 2Δ.
        e.advance(1_250_000, 3.5 * d, 1_500_000, 1.5 * d);
        let s = e.sample();
        assert_eq!(s.count, 1);
        assert_eq!(s.last_edge_dir, -1);
        assert!((s.angle_at_last_edge(&SPEC).unwrap() - 2.0 * d).abs() < 1e-15);
        assert_eq!(s.last_edge_tick, Some(1250 + 187)); // 3/4 of the step, 187.5 µs floored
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
}
