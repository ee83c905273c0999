//! A Kalman filter on the time-stamped encoder edges, with a disturbance state: an estimator
//! beyond the paper's (docs/paper.md §5 has the paper's; §9 says why this one).
//!
//! Per encoder coordinate (joint 2: θ2; joint 3: θ3 − θ2), the state is x = (θ, ω, d): angle,
//! rate, and the acceleration the model does not predict (external force, model and friction
//! error). Between two instants h apart, under the model's acceleration a_m for the torque
//! actually held (the controller's input, piecewise constant),
//!
//! ```text
//!   x⁺ = F x + G a_m,   F = [1 h h²/2; 0 1 h; 0 0 1],   G = (h²/2, h, 0)
//!   P⁺ = F P Fᵀ + q_d Q_d(h) + q_w Q_w(h)
//!   Q_d = [h⁵/20 h⁴/8 h³/6; h⁴/8 h³/3 h²/2; h³/6 h²/2 h]   (d a random walk, PSD q_d)
//!   Q_w = [h³/3 h²/2 0; h²/2 h 0; 0 0 0]                    (white acceleration, PSD q_w)
//! ```
//!
//! **Measurements.** An edge is an exact angle at a time known to one clock count: at the edge's
//! latched time t_e the filter is predicted to t_e and updated with z = θ_edge, H = (1, 0, 0),
//! R = σ_e² + (ω̂ t_clk)²/12 (σ_e: the encoder's own edge accuracy; the clock's quantization).
//! Edges are processed in time order: the latest two edges the registers hold, whichever are
//! new since the last tick.
//!
//! **No edge.** At a tick with no new edge the filter is predicted to the tick. The count says
//! the angle is still in its pulse cell [kΔ, (k+1)Δ], and the time since the last edge says
//! the rate is at most Δ/(t − t_edge) (unless it turned inside the cell). The filter uses this
//! one of two ways ([`NoEdge`]):
//!
//! - [`NoEdge::Measure`] (the first version): if the prediction has left the cell, the nearest
//!   cell boundary is a measurement (R = σ_e² + (Δ/10)²), and a rate over the bound is one too
//!   (R = bound²). The information is used fully — and through the covariance it moves ω̂ and d̂
//!   at once, by as much as a wall would: a force estimate read from d̂ (or from the change of ω̂)
//!   then sees a force each time, which inertia shaping returns ×(Λ/M − 1). At rest the cell's
//!   boundary acts on the estimate like a rigid contact (docs/results.md, issue 24).
//! - [`NoEdge::Project`]: the angle is clamped into the cell (a projection, ω̂ and d̂ untouched),
//!   and a rate over the bound relaxes toward it with the time constant `rate_relax_s`. No
//!   estimate jumps for want of an edge; edges alone teach d̂.
//!
//! Either way the filter reports whether the joint is **held**: no edge came and the
//! prediction, under the model and d̂, was pushing the angle out of its cell — something the
//! model does not know holds the joint (friction at rest, a contact).
//!
//! The estimate handed on is (θ̂, ω̂, a_m + d̂) at the tick; d̂ times the inertia is the
//! disturbance torque, which the controller's residual force estimate then reads.

use crate::error::ControllerError;
use crate::sensor::{EncoderSample, EncoderSpec};
use nalgebra::{Matrix3, Vector3};

/// The filter's tuning (world file `[estimator]`, `kalman_*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanConfig {
    /// PSD of the disturbance's random walk, (rad/s³)²·s: how fast d may change.
    pub disturbance_psd: f64,
    /// PSD of white acceleration noise, (rad/s²)²·s: model error that is not a slow drift.
    pub accel_psd: f64,
    /// The encoder's own edge accuracy, rad (1σ).
    pub edge_sigma_rad: f64,
    /// How a tick without an edge is used.
    pub no_edge: NoEdge,
    /// [`NoEdge::Project`]: the time constant over which a rate above the no-edge bound
    /// relaxes to it, s.
    pub rate_relax_s: f64,
}

/// What the filter does with a tick that brings no edge (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoEdge {
    /// The cell boundary and the rate bound as measurements.
    #[default]
    Measure,
    /// The angle clamped into the cell, the rate relaxed toward its bound; d̂ untouched.
    Project,
}

impl Default for KalmanConfig {
    fn default() -> Self {
        Self {
            disturbance_psd: 1.0e3,
            accel_psd: 1.0e-2,
            edge_sigma_rad: 2.0e-5,
            no_edge: NoEdge::Measure,
            rate_relax_s: 0.04,
        }
    }
}

/// One segment of the acceleration the model predicts: `accel_rad_s2` from the segment before
/// up to clock value `until_clock`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelSegment {
    /// The clock value (1 MHz counter) up to which this acceleration holds.
    pub until_clock: u64,
    /// The predicted acceleration, rad/s².
    pub accel_rad_s2: f64,
}

/// The filter for one encoder.
#[derive(Clone, Debug)]
pub struct EdgeKalman {
    spec: EncoderSpec,
    cfg: KalmanConfig,
    x: Vector3<f64>,
    p: Matrix3<f64>,
    /// Clock value the state refers to (None before the first reading).
    t_clock: Option<u64>,
    /// The latest edge processed.
    last_edge: Option<u64>,
    /// The first reading's clock value (the "last edge" before any edge came).
    t_start: u64,
    /// At the last update no edge came and the prediction pushed the angle out of its cell.
    held: bool,
    /// The acceleration a_m + d̂ the prediction ended the last update with, rad/s².
    push_rad_s2: f64,
}

impl EdgeKalman {
    /// The filter for one encoder, refusing non-positive noise settings.
    pub fn new(spec: EncoderSpec, cfg: KalmanConfig) -> Result<Self, ControllerError> {
        crate::error::require_positive("estimator.kalman_disturbance_psd", cfg.disturbance_psd)?;
        crate::error::require_positive("estimator.kalman_edge_sigma_rad", cfg.edge_sigma_rad)?;
        crate::error::require_positive("estimator.kalman_rate_relax_s", cfg.rate_relax_s)?;
        if !(cfg.accel_psd.is_finite() && cfg.accel_psd >= 0.0) {
            return Err(ControllerError::Invalid {
                field: "estimator.kalman_accel_psd",
                requirement: "a finite number ≥ 0",
                value: cfg.accel_psd,
            });
        }
        Ok(Self {
            spec,
            cfg,
            x: Vector3::zeros(),
            p: Matrix3::zeros(),
            t_clock: None,
            last_edge: None,
            t_start: 0,
            held: false,
            push_rad_s2: 0.0,
        })
    }

    /// (θ̂, ω̂, d̂) at the last update.
    pub fn state(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }

    /// Whether the joint was held at the last update: no edge came, and the model and the
    /// disturbance were pushing the predicted angle out of the count's cell.
    pub fn held(&self) -> bool {
        self.held
    }

    /// The acceleration a_m + d̂ the last update's prediction ended with (what holds the joint
    /// must resist it), rad/s².
    pub fn push_rad_s2(&self) -> f64 {
        self.push_rad_s2
    }

    /// Predicts from the state's time to `to_clock` under the piecewise-constant `accel`.
    fn predict(&mut self, to_clock: u64, accel: &[AccelSegment]) {
        let Some(mut t) = self.t_clock else { return };
        let clock_s = self.spec.clock_s();
        while t < to_clock {
            let seg = accel.iter().find(|s| s.until_clock > t);
            let (end, a) = match seg {
                Some(s) => (s.until_clock.min(to_clock), s.accel_rad_s2),
                None => (to_clock, accel.last().map_or(0.0, |s| s.accel_rad_s2)),
            };
            let h = (end - t) as f64 * clock_s;
            let f = Matrix3::new(1.0, h, 0.5 * h * h, 0.0, 1.0, h, 0.0, 0.0, 1.0);
            let (h2, h3) = (h * h, h * h * h);
            let (h4, h5) = (h3 * h, h3 * h2);
            let qd = Matrix3::new(
                h5 / 20.0,
                h4 / 8.0,
                h3 / 6.0,
                h4 / 8.0,
                h3 / 3.0,
                h2 / 2.0,
                h3 / 6.0,
                h2 / 2.0,
                h,
            );
            let qw = Matrix3::new(h3 / 3.0, h2 / 2.0, 0.0, h2 / 2.0, h, 0.0, 0.0, 0.0, 0.0);
            self.x = f * self.x + Vector3::new(0.5 * h2, h, 0.0) * a;
            self.p = f * self.p * f.transpose()
                + qd * self.cfg.disturbance_psd
                + qw * self.cfg.accel_psd;
            t = end;
        }
        self.t_clock = Some(t.max(to_clock));
    }

    /// Updates with a measurement `z` of state component `i` (0: the angle, 1: the rate) of
    /// variance `r`.
    fn correct(&mut self, i: usize, z: f64, r: f64) {
        let s = self.p[(i, i)] + r;
        if s <= 0.0 {
            return;
        }
        let k = self.p.column(i) / s;
        let innovation = z - self.x[i];
        self.x += k * innovation;
        self.p -= k * self.p.row(i);
        // Keep P symmetric against round-off.
        self.p = 0.5 * (self.p + self.p.transpose());
    }

    /// One control tick at clock value `now_clock`: the registers, and the model's acceleration
    /// for the torque that acted since the previous tick. Returns (θ̂, ω̂, d̂) at `now_clock`.
    pub fn update(
        &mut self,
        now_clock: u64,
        s: &EncoderSample,
        accel: &[AccelSegment],
    ) -> [f64; 3] {
        let pulse = self.spec.pulse_rad();
        let clock_s = self.spec.clock_s();
        let cell_lo = s.count as f64 * pulse;
        let sigma2 = self.cfg.edge_sigma_rad * self.cfg.edge_sigma_rad;
        if self.t_clock.is_none() {
            // Start at the cell's centre, at rest, with the cell's spread.
            self.x = Vector3::new(cell_lo + 0.5 * pulse, 0.0, 0.0);
            self.p = Matrix3::from_diagonal(&Vector3::new(pulse * pulse / 12.0, 1e-2, 1.0));
            self.t_clock = Some(now_clock);
            self.t_start = now_clock;
            self.last_edge = s.last_edge_clock;
            return self.state();
        }
        // The new edges, oldest first: the one before the latest, then the latest.
        let mut edges = [(0u64, 0.0f64); 2];
        let mut n_edges = 0;
        if let (Some(t_last), Some(a_last)) = (s.last_edge_clock, s.angle_at_last_edge(&self.spec))
        {
            let seen = |t: u64| self.last_edge.is_some_and(|l| t <= l);
            if let Some(t_prev) = s.prev_edge_clock {
                if !seen(t_prev) && t_prev < t_last {
                    let a_prev = if s.prev_edge_dir == s.last_edge_dir {
                        a_last - f64::from(s.last_edge_dir) * pulse
                    } else {
                        a_last
                    };
                    edges[n_edges] = (t_prev, a_prev);
                    n_edges += 1;
                }
            }
            if !seen(t_last) {
                edges[n_edges] = (t_last, a_last);
                n_edges += 1;
            }
        }
        let t_state = self.t_clock.unwrap_or(now_clock);
        let edges = &edges[..n_edges];
        for (t_e, angle) in edges {
            if *t_e < t_state {
                // An edge older than the state (it came within the last tick's clock count): taken
                // as measured now, with the angle it implies having moved since.
                continue;
            }
            self.predict(*t_e, accel);
            let r = sigma2 + (self.x[1] * clock_s).powi(2) / 12.0;
            self.correct(0, *angle, r);
            self.last_edge = Some(*t_e);
        }
        self.predict(now_clock, accel);
        // After the last edge the angle is still in the count's cell.
        let hi = cell_lo + pulse;
        let outside = self.x[0] - self.x[0].clamp(cell_lo, hi);
        self.push_rad_s2 = accel.last().map_or(0.0, |a| a.accel_rad_s2) + self.x[2];
        self.held = edges.is_empty() && outside != 0.0 && outside * self.push_rad_s2 > 0.0;
        // And since no edge came for `since`, the rate is at most Δ/since (unless it turned).
        let since_edge = s.last_edge_clock.or(self.last_edge).unwrap_or(self.t_start);
        let since = now_clock.saturating_sub(since_edge) as f64 * clock_s;
        let bound = pulse / since.max(clock_s);
        match self.cfg.no_edge {
            NoEdge::Measure => {
                if outside != 0.0 {
                    let z = self.x[0].clamp(cell_lo, hi);
                    self.correct(0, z, sigma2 + (0.1 * pulse).powi(2));
                }
                let known = s.last_edge_clock.or(self.last_edge).is_some();
                if edges.is_empty() && known && self.x[1].abs() > bound {
                    self.correct(1, self.x[1].signum() * bound, bound * bound);
                }
            }
            NoEdge::Project => {
                self.x[0] = self.x[0].clamp(cell_lo, hi);
                if edges.is_empty() && self.x[1].abs() > bound {
                    let span_s = now_clock.saturating_sub(t_state) as f64 * clock_s;
                    let alpha = 1.0 - (-span_s / self.cfg.rate_relax_s).exp();
                    self.x[1] -= alpha * (self.x[1] - self.x[1].signum() * bound);
                }
            }
        }
        self.state()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: EncoderSpec = EncoderSpec {
        pulses_per_rev: 8000,
        clock_hz: 1_000_000,
    };

    /// Runs the filter on an encoder following θ(t), edges made exactly: the counter is
    /// walked one clock count at a time and read every `period` counts.
    fn run(theta: &dyn Fn(f64) -> f64, accel_model: f64, ticks: u64, period: u64) -> Vec<[f64; 4]> {
        let mut k = EdgeKalman::new(SPEC, KalmanConfig::default()).unwrap();
        let mut out = Vec::new();
        let pulse = SPEC.pulse_rad();
        // Incremental registers: simulate the counter once, reading it at each tick.
        let mut s = EncoderSample {
            count: (theta(0.0) / pulse).floor() as i64,
            ..Default::default()
        };
        for n in 0..ticks {
            let now = n * period;
            if n > 0 {
                for t in (now - period + 1)..=now {
                    let c = (theta(t as f64 * 1e-6) / pulse).floor() as i64;
                    if c != s.count {
                        s.prev_edge_clock = s.last_edge_clock;
                        s.prev_edge_dir = s.last_edge_dir;
                        s.last_edge_clock = Some(t);
                        s.last_edge_dir = if c > s.count { 1 } else { -1 };
                        s.count = c;
                    }
                }
            }
            let seg = [AccelSegment {
                until_clock: now,
                accel_rad_s2: accel_model,
            }];
            let x = k.update(now, &s, &seg);
            out.push([now as f64 * 1e-6, x[0], x[1], x[2]]);
        }
        out
    }

    /// A constant rate: θ̂ within a small fraction of a pulse, ω̂ to 0.1 %, after 0.2 s.
    #[test]
    fn constant_rate_is_tracked_between_edges() {
        let th = |t: f64| 0.5 * t + 1e-4;
        let out = run(&th, 0.0, 400, 2000);
        for r in &out[100..] {
            assert!((r[1] - th(r[0])).abs() < 0.05 * SPEC.pulse_rad(), "θ {r:?}");
            assert!((r[2] - 0.5).abs() < 5e-4, "ω {r:?}");
        }
    }

    /// A slow rate, an edge every 7.9 periods: ω̂ to 1 %.
    #[test]
    fn slow_rate_is_tracked_with_few_edges() {
        let th = |t: f64| 0.05 * t + 1e-4;
        let out = run(&th, 0.0, 1000, 2000);
        for r in &out[500..] {
            assert!((r[2] - 0.05).abs() < 5e-4, "ω {r:?}");
            assert!((r[1] - th(r[0])).abs() < 0.2 * SPEC.pulse_rad(), "θ {r:?}");
        }
    }

    /// A sinusoid the model does not know (a_m = 0): the disturbance state takes the whole
    /// acceleration, −A ω² sin ωt, with a small lag; the rate stays within 1 % of the peak.
    #[test]
    fn unknown_acceleration_goes_to_the_disturbance() {
        let (amp, w) = (0.2, std::f64::consts::TAU * 2.0);
        let th = |t: f64| amp * (w * t).sin();
        let out = run(&th, 0.0, 1000, 2000);
        let peak_acc = amp * w * w;
        let mut worst_d: f64 = 0.0;
        let mut worst_w: f64 = 0.0;
        for r in &out[250..] {
            let t = r[0];
            worst_w = worst_w.max((r[2] - amp * w * (w * t).cos()).abs());
            worst_d = worst_d.max((r[3] + amp * w * w * (w * t).sin()).abs());
        }
        assert!(worst_w < 0.01 * amp * w, "rate error {worst_w}");
        assert!(
            worst_d < 0.1 * peak_acc,
            "disturbance error {worst_d} of {peak_acc}"
        );
    }

    /// When the model predicts the acceleration exactly, d̂ stays near zero.
    #[test]
    fn a_known_acceleration_leaves_no_disturbance() {
        let th = |t: f64| 0.5 * 3.0 * t * t;
        let out = run(&th, 3.0, 500, 2000);
        for r in &out[100..] {
            assert!(r[3].abs() < 0.05 * 3.0, "d {r:?}");
            assert!((r[2] - 3.0 * r[0]).abs() < 2e-3, "ω {r:?}");
        }
    }

    /// At rest after a motion, no edges come: the cell bound pulls the rate to zero, and the
    /// angle stays in its pulse cell.
    #[test]
    fn no_edges_bound_the_rate() {
        // Moves at 0.5 rad/s for 0.1 s, then stops dead (the model is told nothing).
        let th = |t: f64| 0.5 * t.min(0.1) + 1e-4;
        let out = run(&th, 0.0, 300, 2000);
        let pulse = SPEC.pulse_rad();
        let last = out.last().unwrap();
        assert!(last[2].abs() < 0.02, "ω at rest {last:?}");
        assert!((last[1] - th(last[0])).abs() <= pulse, "θ at rest {last:?}");
    }
}
