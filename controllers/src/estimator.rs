//! State estimation from encoder registers (docs/paper.md §5).
//!
//! **Velocity** — the reciprocal of a pulse interval timed on the counter clock:
//!
//!   ω = Δ / (n · t_clk),   Δ = 2π / pulses_per_rev,  n = clock counts between two edges.
//!
//! [`VelocityMethod::PulseInterval`] is the paper's: the interval between the latest two edges.
//! [`VelocityMethod::MeanInterval`] averages over every edge since the previous control tick
//! (the angle between the edge latched at the previous tick and the latest one, over the time
//! between them); with one edge a period the two coincide. Edges of opposite direction in the
//! interval mean a turning point: the estimate is then 0.
//!
//! **No edge within a control period.** The next edge is at least `t_now − t_last_edge` away,
//! so |ω| ≤ Δ / (t_now − t_last_edge). The estimate keeps the sign of the last one and decays as
//! `min(|ω_prev|, Δ/(t_now − t_last_edge))`; once no edge has come for `velocity_timeout_s`, it is
//! 0 (the arm is taken to be at rest). Before the first edge it is 0.
//!
//! **Angle** — the angle at the latest edge (exact, see [`crate::sensor`]) plus ω·(t_now − t_edge),
//! clamped to the pulse cell the count says the encoder is in. Before any edge, the cell centre.
//!
//! **Acceleration** — a four-point differential of the velocity samples ω_k … ω_{k−3}, period T:
//!   least squares: (3ω_k + ω_{k−1} − ω_{k−2} − 3ω_{k−3}) / (10 T)
//!   smooth:        (ω_k + 3ω_{k−1} − 3ω_{k−2} − ω_{k−3}) / (6 T)
//! then a first-order low-pass y_k = y_{k−1} + α (x_k − y_{k−1}), α = 1 − exp(−2π f_c T)
//! (f_c = 0 disables it).

use crate::error::ControllerError;
use crate::sensor::{EncoderSample, EncoderSpec};
use serde::{Deserialize, Serialize};

/// How velocity is taken from pulse times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocityMethod {
    /// The paper's: reciprocal of the interval between the latest two edges.
    PulseInterval,
    /// Mean over all edges since the previous control tick.
    MeanInterval,
}

/// Four-point differential stencil for the acceleration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AccelStencil {
    /// (3 ω_k + ω_{k−1} − ω_{k−2} − 3 ω_{k−3}) / 10T: the least-squares slope through four points (the paper's).
    LeastSquares,
    /// (ω_k + 3 ω_{k−1} − 3 ω_{k−2} − ω_{k−3}) / 6T: the smoother stencil.
    Smooth,
}

impl AccelStencil {
    /// Weights for (ω_k, ω_{k−1}, ω_{k−2}, ω_{k−3}), to be divided by T.
    pub fn weights(self) -> [f64; 4] {
        match self {
            AccelStencil::LeastSquares => [0.3, 0.1, -0.1, -0.3],
            AccelStencil::Smooth => [1.0 / 6.0, 0.5, -0.5, -1.0 / 6.0],
        }
    }
}

/// Estimator settings (world file `[estimator]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimatorConfig {
    /// How θ̇ is found from the edges.
    pub velocity: VelocityMethod,
    /// With no edge for this long, s, the rate is taken as zero.
    pub velocity_timeout_s: f64,
    /// The stencil that turns the last four rates into θ̈.
    pub accel_stencil: AccelStencil,
    /// Cut-off of the low-pass on θ̈, Hz (0 = none).
    pub accel_cutoff_hz: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            velocity: VelocityMethod::PulseInterval,
            velocity_timeout_s: 0.05,
            accel_stencil: AccelStencil::LeastSquares,
            accel_cutoff_hz: 50.0,
        }
    }
}

/// One joint's estimated state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointEstimate {
    /// The angle, rad (absolute, as the paper measures it).
    pub q_rad: f64,
    /// The angular rate, rad/s.
    pub qd_rad_s: f64,
    /// The angular acceleration, rad/s².
    pub qdd_rad_s2: f64,
}

/// Component-wise: a joint's absolute estimate is link 2's plus its own relative one.
impl std::ops::Add for JointEstimate {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            q_rad: self.q_rad + o.q_rad,
            qd_rad_s: self.qd_rad_s + o.qd_rad_s,
            qdd_rad_s2: self.qdd_rad_s2 + o.qdd_rad_s2,
        }
    }
}

/// Component-wise: a joint's relative estimate is its absolute one less link 2's.
impl std::ops::Sub for JointEstimate {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            q_rad: self.q_rad - o.q_rad,
            qd_rad_s: self.qd_rad_s - o.qd_rad_s,
            qdd_rad_s2: self.qdd_rad_s2 - o.qdd_rad_s2,
        }
    }
}

/// First-order low-pass y_k = y_{k−1} + α (x_k − y_{k−1}).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LowPass {
    alpha: f64,
    y: Option<f64>,
}

impl LowPass {
    /// Cut-off `cutoff_hz` at sample period `period_s`; 0 Hz passes the input through.
    pub fn new(cutoff_hz: f64, period_s: f64) -> Self {
        let alpha = if cutoff_hz > 0.0 {
            1.0 - (-std::f64::consts::TAU * cutoff_hz * period_s).exp()
        } else {
            1.0
        };
        Self { alpha, y: None }
    }
    /// Starts from `y0` rather than from the first input.
    pub fn with_state(mut self, y0: f64) -> Self {
        self.y = Some(y0);
        self
    }
    /// Feeds one sample and returns the filtered value.
    pub fn update(&mut self, x: f64) -> f64 {
        let y = match self.y {
            Some(y) => y + self.alpha * (x - y),
            None => x,
        };
        self.y = Some(y);
        y
    }
}

/// Estimator for one encoder, updated once per control tick.
#[derive(Clone, Debug)]
pub struct JointEstimator {
    spec: EncoderSpec,
    cfg: EstimatorConfig,
    period_s: f64,
    /// Edge latched at the previous tick: (tick, angle, direction).
    ref_edge: Option<(u64, f64, i8)>,
    omega: f64,
    history: [f64; 4],
    accel_lp: LowPass,
}

impl JointEstimator {
    /// The estimator for one encoder at control period `period_s`.
    pub fn new(
        spec: EncoderSpec,
        cfg: EstimatorConfig,
        period_s: f64,
    ) -> Result<Self, ControllerError> {
        crate::error::require_positive("control period_s", period_s)?;
        crate::error::require_positive("pulses_per_rev", f64::from(spec.pulses_per_rev))?;
        crate::error::require_positive("clock_hz", spec.clock_hz as f64)?;
        crate::error::require_positive("velocity_timeout_s", cfg.velocity_timeout_s)?;
        if !(cfg.accel_cutoff_hz.is_finite() && cfg.accel_cutoff_hz >= 0.0) {
            return Err(ControllerError::Invalid {
                field: "accel_cutoff_hz",
                requirement: "a finite number ≥ 0",
                value: cfg.accel_cutoff_hz,
            });
        }
        Ok(Self {
            spec,
            cfg,
            period_s,
            ref_edge: None,
            omega: 0.0,
            history: [0.0; 4],
            accel_lp: LowPass::new(cfg.accel_cutoff_hz, period_s).with_state(0.0),
        })
    }

    /// Velocity from the registers at clock value `now_clock`.
    fn velocity(&self, now_clock: u64, s: &EncoderSample) -> f64 {
        let pulse = self.spec.pulse_rad();
        let clock_s = self.spec.clock_s();
        let Some(last_clock) = s.last_edge_clock else {
            return 0.0;
        };
        let new_edge = self.ref_edge.is_none_or(|(t, _, _)| t != last_clock);
        if new_edge {
            let last_angle = s.angle_at_last_edge(&self.spec).unwrap_or(0.0);
            let (from_clock, from_angle, from_dir) = match self.cfg.velocity {
                VelocityMethod::PulseInterval => match s.prev_edge_clock {
                    Some(t) => {
                        // Angle at the previous edge: one pulse back along the latest edge's
                        // direction, unless the direction changed (a turning point).
                        let a = if s.prev_edge_dir == s.last_edge_dir {
                            last_angle - f64::from(s.last_edge_dir) * pulse
                        } else {
                            last_angle
                        };
                        (t, a, s.prev_edge_dir)
                    }
                    None => return 0.0,
                },
                VelocityMethod::MeanInterval => match self.ref_edge {
                    Some(r) => r,
                    None => match s.prev_edge_clock {
                        Some(t) => (
                            t,
                            last_angle - f64::from(s.last_edge_dir) * pulse,
                            s.prev_edge_dir,
                        ),
                        None => return 0.0,
                    },
                },
            };
            let dt = last_clock.saturating_sub(from_clock) as f64 * clock_s;
            let dq = last_angle - from_angle;
            if from_dir != s.last_edge_dir || dt <= 0.0 || dq == 0.0 {
                // Turning point between the two edges, or two edges on one clock count.
                if dt <= 0.0 && dq != 0.0 {
                    // Faster than one pulse per clock count: bound by one count.
                    return dq / clock_s;
                }
                return 0.0;
            }
            dq / dt
        } else {
            let since = now_clock.saturating_sub(last_clock) as f64 * clock_s;
            if since >= self.cfg.velocity_timeout_s {
                0.0
            } else if since > 0.0 {
                let bound = pulse / since;
                self.omega.signum() * self.omega.abs().min(bound)
            } else {
                self.omega
            }
        }
    }

    /// Update at a control tick with the registers read at clock value `now_clock`.
    pub fn update(&mut self, now_clock: u64, s: &EncoderSample) -> JointEstimate {
        let pulse = self.spec.pulse_rad();
        let omega = self.velocity(now_clock, s);
        self.omega = omega;
        if let (Some(t), Some(a)) = (s.last_edge_clock, s.angle_at_last_edge(&self.spec)) {
            self.ref_edge = Some((t, a, s.last_edge_dir));
        }
        // Angle: extrapolate from the latest edge, clamped to the current pulse cell.
        let cell_lo = s.count as f64 * pulse;
        let q = match (s.last_edge_clock, s.angle_at_last_edge(&self.spec)) {
            (Some(t), Some(a)) => {
                let since = now_clock.saturating_sub(t) as f64 * self.spec.clock_s();
                (a + omega * since).clamp(cell_lo, cell_lo + pulse)
            }
            _ => cell_lo + 0.5 * pulse,
        };
        // Acceleration: four-point differential, then low-pass.
        self.history = [omega, self.history[0], self.history[1], self.history[2]];
        let w = self.cfg.accel_stencil.weights();
        let raw: f64 = w
            .iter()
            .zip(self.history.iter())
            .map(|(w, h)| w * h)
            .sum::<f64>()
            / self.period_s;
        let qdd = self.accel_lp.update(raw);
        JointEstimate {
            q_rad: q,
            qd_rad_s: omega,
            qdd_rad_s2: qdd,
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

    /// Registers of an encoder turning at constant `omega` from angle 0 at tick 0, read at `now`.
    fn registers(omega: f64, now: u64) -> EncoderSample {
        let pulse = SPEC.pulse_rad();
        let q = omega * now as f64 * 1e-6;
        let count = (q / pulse).floor() as i64;
        let edge_clock = |k: i64| ((k as f64 * pulse / omega) * 1e6).floor() as u64;
        EncoderSample {
            count,
            last_edge_clock: (count >= 1).then(|| edge_clock(count)),
            prev_edge_clock: (count >= 2).then(|| edge_clock(count - 1)),
            last_edge_dir: if count >= 1 { 1 } else { 0 },
            prev_edge_dir: if count >= 2 { 1 } else { 0 },
        }
    }

    #[test]
    fn constant_speed_is_measured_to_clock_quantization() {
        // 2 rad/s: one pulse every 392.7 µs; the interval is known to ±1 tick → ±0.26 %.
        for method in [VelocityMethod::PulseInterval, VelocityMethod::MeanInterval] {
            let cfg = EstimatorConfig {
                velocity: method,
                ..Default::default()
            };
            let mut e = JointEstimator::new(SPEC, cfg, 0.002).unwrap();
            let mut last = JointEstimate::default();
            for k in 1..200u64 {
                last = e.update(k * 2000, &registers(2.0, k * 2000));
            }
            let tol = 2.0 * (1.0 / 392.0) + 1e-9;
            assert!(
                (last.qd_rad_s - 2.0).abs() / 2.0 < tol,
                "{method:?}: {}",
                last.qd_rad_s
            );
            assert!(
                last.qdd_rad_s2.abs() < 20.0,
                "accel at constant speed: {}",
                last.qdd_rad_s2
            );
            // Angle within one pulse of the truth.
            assert!((last.q_rad - 2.0 * 199.0 * 0.002).abs() < SPEC.pulse_rad());
        }
    }

    #[test]
    fn no_pulse_decays_as_one_pulse_over_elapsed_time_then_zero() {
        let cfg = EstimatorConfig {
            velocity_timeout_s: 0.05,
            ..Default::default()
        };
        let mut e = JointEstimator::new(SPEC, cfg, 0.002).unwrap();
        // Edges at 1000 and 1500 µs: 1.5708 rad/s.
        let s = EncoderSample {
            count: 2,
            last_edge_clock: Some(1500),
            prev_edge_clock: Some(1000),
            last_edge_dir: 1,
            prev_edge_dir: 1,
        };
        let v0 = e.update(2000, &s).qd_rad_s;
        assert!((v0 - SPEC.pulse_rad() / 500e-6).abs() < 1e-9);
        // No edge since: bound Δ/(t − 1500 µs) once below the last estimate.
        let v1 = e.update(4000, &s).qd_rad_s;
        assert!((v1 - SPEC.pulse_rad() / 2500e-6).abs() < 1e-9, "{v1}");
        let v2 = e.update(10_000, &s).qd_rad_s;
        assert!((v2 - SPEC.pulse_rad() / 8500e-6).abs() < 1e-9, "{v2}");
        let v3 = e.update(60_000, &s).qd_rad_s;
        assert_eq!(v3, 0.0, "past the timeout the arm is taken to be at rest");
    }

    #[test]
    fn turning_point_reads_zero() {
        let mut e = JointEstimator::new(SPEC, EstimatorConfig::default(), 0.002).unwrap();
        let s = EncoderSample {
            count: 4,
            last_edge_clock: Some(1800),
            prev_edge_clock: Some(1200),
            last_edge_dir: -1,
            prev_edge_dir: 1,
        };
        assert_eq!(e.update(2000, &s).qd_rad_s, 0.0);
    }

    #[test]
    fn stencils_are_exact_on_a_ramp() {
        // ω_k = a·k·T: both stencils give a exactly.
        for st in [AccelStencil::LeastSquares, AccelStencil::Smooth] {
            let w = st.weights();
            let t = 0.002;
            let a = 3.0;
            let hist = [3.0 * a * t, 2.0 * a * t, a * t, 0.0];
            let v: f64 = w.iter().zip(hist).map(|(w, h)| w * h).sum::<f64>() / t;
            assert!((v - a).abs() < 1e-12, "{st:?}: {v}");
        }
    }

    #[test]
    fn low_pass_step_response() {
        // After one time constant a first-order filter reaches 1 − 1/e.
        let fc = 10.0;
        let t = 1e-4;
        let mut lp = LowPass::new(fc, t).with_state(0.0);
        let n = (1.0 / (std::f64::consts::TAU * fc) / t).round() as usize;
        let mut y = 0.0;
        for _ in 0..n {
            y = lp.update(1.0);
        }
        assert!((y - (1.0 - (-1.0f64).exp())).abs() < 2e-3, "{y}");
    }
}
