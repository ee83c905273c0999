//! The encoder interface: what the counter hardware latches, and nothing more (docs/paper.md §5).
//!
//! An incremental encoder of `pulses_per_rev` pulses per revolution drives an up/down counter.
//! A free-running counter clock (1 MHz in the paper) is latched at every pulse edge. At a
//! control tick the controller reads, per joint, the pulse count, the clock value latched at the
//! latest edge and at the edge before it, and the direction of the latest edge.
//!
//! Convention: the count is ⌊φ / Δ⌋ with Δ = 2π / pulses_per_rev and φ the angle the encoder
//! reads (counted from the hanging-down index). An edge crossed upward at level kΔ leaves count
//! k; crossed downward, count k − 1. So the angle at the latest edge is exactly
//! `Δ·(count + (dir < 0))`.

use serde::{Deserialize, Serialize};

/// Encoder and counter-clock constants.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EncoderSpec {
    /// Pulses per revolution (after any quadrature multiplication).
    pub pulses_per_rev: u32,
    /// The counter's clock that times the pulses, Hz (1 MHz in the paper).
    pub clock_hz: u64,
}

impl EncoderSpec {
    /// Angle of one pulse, Δ = 2π / pulses_per_rev.
    pub fn pulse_rad(&self) -> f64 {
        std::f64::consts::TAU / self.pulses_per_rev as f64
    }
    /// Length of one count of the counter clock, in seconds.
    pub fn clock_s(&self) -> f64 {
        1.0 / self.clock_hz as f64
    }
}

/// One joint's encoder registers as read at a control tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EncoderSample {
    /// Up/down pulse count.
    pub count: i64,
    /// Counter-clock value latched at the latest edge (None before the first edge).
    pub last_edge_clock: Option<u64>,
    /// Counter-clock value latched at the edge before the latest one.
    pub prev_edge_clock: Option<u64>,
    /// Direction of the latest edge: +1 up, −1 down, 0 before the first edge.
    pub last_edge_dir: i8,
    /// Direction of the edge before the latest one.
    pub prev_edge_dir: i8,
}

impl EncoderSample {
    /// Angle at the latest edge, exact up to the encoder's own accuracy.
    pub fn angle_at_last_edge(&self, spec: &EncoderSpec) -> Option<f64> {
        self.last_edge_clock?;
        let level = self.count + i64::from(self.last_edge_dir < 0);
        Some(level as f64 * spec.pulse_rad())
    }
}
