//! The output chain between the controller's command and the torque a joint gets, on the plant
//! side (the controller does not model it):
//!
//! 1. **Computation delay** `compute_delay_ns`: the torque computed from the sample at t_k is
//!    written to the D/A at t_k + d (the 80386 + 80387 evaluating (A19)–(A22) in C).
//! 2. **D/A quantization** `dac_bits`: a bipolar converter over each joint's torque range
//!    ±τ_max, lsb = 2 τ_max / 2^bits; the output is round(τ / lsb) · lsb.
//! 3. **Current amplifier** `amplifier_bandwidth_hz` f_a: a first-order lag, T = 1 / (2π f_a),
//!    ẏ = (u − y) / T. Over a physics step of length h with u held, exactly
//!    y(t + h) = u + (y(t) − u) e^{−h/T},
//!    and the torque the plant gets over the step (Rapier holds a torque over a step) is the
//!    step's mean, ȳ = u + (y(t) − u) (T/h)(1 − e^{−h/T}), so the impulse is exact.
//! 4. **Saturation** at each joint's peak torque (`Plant::saturate`).
//!
//! A write that falls inside a physics step splits it: each part is integrated in turn, and the
//! step's torque is their time-weighted mean. Each stage is off at 0; with all three off the
//! chain passes the command through unchanged.
//!
//! **Which span a physics step gets.** Rapier integrates a step as semi-implicit Euler
//! sub-steps (its solver substeps, and the pieces of a step near soft contact), each applying
//! its impulse at its start. The torque a sub-step stands for is centred there only if the
//! span it is averaged over is shifted back by half a sub-step: the step at t of length h with
//! m sub-steps gets the mean over [t − h/(2m), t + h − h/(2m)) (`sim::schedule`). Averaged over
//! [t, t + h) instead, every torque acted h/(2m) early — 125 µs at 250 µs steps, 0.5 ms at 2 ms
//! steps with 2 substeps — a timing error the least-squares identification measured (D2
//! −0.59 % at 250 µs, halving with the step) before it was corrected.

use super::plant::Joints;
use crate::params::{Actuation as ChainSpec, MAX_JOINTS};
use std::collections::VecDeque;

/// The chain's state: commands written but not yet output, the D/A's output, the amplifier's.
#[derive(Clone, Debug, Default)]
pub struct OutputChain {
    spec: ChainSpec,
    /// Each joint's torque range (the D/A's full scale).
    range_nm: Joints<f64>,
    /// The arm's joints (the first of each array).
    joints: usize,
    pending: VecDeque<(u64, Joints<f64>)>,
    dac_nm: Joints<f64>,
    amp_nm: Joints<f64>,
    /// How far [`OutputChain::mean_until`] has integrated.
    front_ns: u64,
}

impl OutputChain {
    /// The chain of `joints` motors of ranges `range_nm` (the first `joints` entries).
    pub fn new(spec: ChainSpec, range_nm: &[f64], joints: usize) -> Self {
        let mut range = [0.0; MAX_JOINTS];
        for (r, &v) in range.iter_mut().zip(range_nm) {
            *r = v;
        }
        Self {
            spec,
            range_nm: range,
            joints: joints.min(MAX_JOINTS),
            ..Self::default()
        }
    }

    /// The controller's command at `t_ns`: it reaches the D/A `compute_delay_ns` later.
    pub fn write(&mut self, t_ns: u64, cmd_nm: Joints<f64>) {
        self.pending
            .push_back((t_ns + self.spec.compute_delay_ns, cmd_nm));
    }

    /// The D/A's output for a command (quantized, clamped to the range).
    fn quantize(&self, cmd_nm: Joints<f64>) -> Joints<f64> {
        if self.spec.dac_bits == 0 {
            return cmd_nm;
        }
        let levels = f64::from(1u32 << self.spec.dac_bits.min(31));
        let mut out = [0.0; MAX_JOINTS];
        for i in 0..self.joints {
            let r = self.range_nm[i];
            if r <= 0.0 {
                continue;
            }
            let lsb = 2.0 * r / levels;
            out[i] = ((cmd_nm[i] / lsb).round() * lsb).clamp(-r, r);
        }
        out
    }

    /// The amplifier over `h_s` with its input at the D/A's output: returns the part's mean.
    fn integrate(&mut self, h_s: f64) -> Joints<f64> {
        let f = self.spec.amplifier_bandwidth_hz;
        if f <= 0.0 || h_s <= 0.0 {
            self.amp_nm = self.dac_nm;
            return self.dac_nm;
        }
        let tc = 1.0 / (std::f64::consts::TAU * f);
        let decay = (-h_s / tc).exp();
        let mut mean = [0.0; MAX_JOINTS];
        for i in 0..self.joints {
            let (u, y) = (self.dac_nm[i], self.amp_nm[i]);
            mean[i] = u + (y - u) * (tc / h_s) * (1.0 - decay);
            self.amp_nm[i] = u + (y - u) * decay;
        }
        mean
    }

    /// The amplifier's mean output from where the last call ended (0 at first) to `end_ns`,
    /// before saturation: [`OutputChain::step`] over that span.
    pub fn mean_until(&mut self, end_ns: u64) -> Joints<f64> {
        let from = self.front_ns;
        if end_ns <= from {
            return self.amp_nm;
        }
        self.front_ns = end_ns;
        self.step(from, end_ns - from)
    }

    /// The torque the amplifier delivers over the physics step [t, t + h), before saturation:
    /// the time-weighted mean over the parts the step's D/A writes split it into.
    pub fn step(&mut self, t_ns: u64, h_ns: u64) -> Joints<f64> {
        let end = t_ns + h_ns;
        let (mut at, mut sum, mut parts) = (t_ns, [0.0; MAX_JOINTS], 0);
        let mut last = [0.0; MAX_JOINTS];
        loop {
            let next = match self.pending.front() {
                Some(&(w, _)) if w < end => w.max(at),
                _ => end,
            };
            if next > at {
                last = self.integrate((next - at) as f64 * 1e-9);
                for i in 0..self.joints {
                    sum[i] += last[i] * (next - at) as f64;
                }
                parts += 1;
                at = next;
            }
            if at >= end {
                break;
            }
            if let Some((_, cmd)) = self.pending.pop_front() {
                self.dac_nm = self.quantize(cmd);
            }
        }
        // One part is the whole step: its mean, exactly (no rounding through the weights).
        if parts == 1 {
            return last;
        }
        sum.map(|v| v / h_ns as f64)
    }
}

#[cfg(test)]
mod tests {
    /// Two joints' values, the rest 0.
    fn pair(a: f64, b: f64) -> super::Joints<f64> {
        let mut v = [0.0; super::MAX_JOINTS];
        (v[0], v[1]) = (a, b);
        v
    }
    use super::*;

    const H: u64 = 250_000;

    #[test]
    fn a_delay_shifts_the_command_by_exactly_its_length() {
        let spec = ChainSpec {
            compute_delay_ns: 500_000,
            ..ChainSpec::default()
        };
        let mut c = OutputChain::new(spec, &[10.0, 10.0], 2);
        c.write(0, pair(1.0, -2.0));
        assert_eq!(c.step(0, H), pair(0.0, 0.0));
        assert_eq!(c.step(H, H), pair(0.0, 0.0));
        assert_eq!(c.step(2 * H, H), pair(1.0, -2.0));
        // A write inside a step: the step gets the time-weighted mean.
        c.write(3 * H - 400_000, pair(3.0, 0.0));
        let mid = c.step(3 * H, H);
        assert!((mid[0] - (1.0 * 0.4 + 3.0 * 0.6)).abs() < 1e-12, "{mid:?}");
    }

    #[test]
    fn the_dac_steps_are_twice_the_range_over_two_to_the_bits() {
        let spec = ChainSpec {
            dac_bits: 8,
            ..ChainSpec::default()
        };
        let mut c = OutputChain::new(spec, &[15.2, 11.3], 2);
        c.write(0, pair(0.1234, -11.0));
        let out = c.step(0, H);
        let lsb = [2.0 * 15.2 / 256.0, 2.0 * 11.3 / 256.0];
        for i in 0..2 {
            let codes = out[i] / lsb[i];
            assert!((codes - codes.round()).abs() < 1e-9, "{out:?}");
        }
        assert!((out[0] - 0.1234).abs() <= 0.5 * lsb[0]);
    }

    #[test]
    fn the_amplifier_is_a_first_order_lag() {
        let f = 100.0;
        let spec = ChainSpec {
            amplifier_bandwidth_hz: f,
            ..ChainSpec::default()
        };
        let mut c = OutputChain::new(spec, &[10.0, 10.0], 2);
        c.write(0, pair(1.0, 0.0));
        let tc = 1.0 / (std::f64::consts::TAU * f);
        let h = H as f64 * 1e-9;
        let mut t = 0.0;
        for k in 0..40 {
            let mean = c.step(k * H, H)[0];
            // The exact mean of 1 − e^{−t/T} over [t, t + h].
            let exact = 1.0 - (tc / h) * ((-t / tc).exp() - (-(t + h) / tc).exp());
            assert!((mean - exact).abs() < 1e-12, "step {k}: {mean} vs {exact}");
            t += h;
        }
    }
}
