//! Free-space tracking of a moving X0, (13)–(21): the tip against `theory/tip/pos_m`, the
//! overshoot of the initial error's decay, and the tracking error while X0 moves.

use crate::channels::{self, Trace};
use crate::params::RunConfig;

/// How a free-space run tracked its plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingReport {
    /// |X(0) − X0(0)|: the offset the tip starts from.
    pub offset0_m: f64,
    /// RMS over the run of |X − theory| (both axes).
    pub rms_from_theory_m: f64,
    /// While X0 is still, before the plan starts: the largest excursion of X − X0 past X0,
    /// against the direction of the initial offset (0 when the decay never crosses X0).
    pub overshoot_m: f64,
    /// The tip's quantization: one encoder pulse at each joint moves the tip by at most
    /// Δ (|L2| + 2|L3|) (joint 2 swings the whole reach, joint 3's relative count link 3).
    pub quantization_m: f64,
    /// RMS of |X − X0| while the plan moves (from its start to its end).
    pub moving_rms_m: f64,
}

/// For a free-space Cartesian run (see [`super::theory::free_space`]) that has its theory.
pub fn tracking_report(cfg: &RunConfig, trace: &Trace) -> Option<TrackingReport> {
    if !super::theory::free_space(cfg) {
        return None;
    }
    let ty = trace.channel(channels::THEORY_TIP_POS_M.y)?;
    let tz = trace.channel(channels::THEORY_TIP_POS_M.z)?;
    let (y, z) = (
        trace.channel(channels::TIP_POS_M.y)?,
        trace.channel(channels::TIP_POS_M.z)?,
    );
    let time = trace.time_s();
    let path = &cfg.controller.path;
    let x0 = |k: usize| path.at(time[k]).x0;
    let e = |k: usize| nalgebra::Vector2::new(y[k], z[k]) - x0(k);
    let e0 = e(0);
    let offset0_m = e0.norm();
    let n = y.len().max(1) as f64;
    let rms_from_theory_m = ((0..y.len())
        .map(|k| (y[k] - ty[k]).powi(2) + (z[k] - tz[k]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let (start_s, end_s) = match &path.plan {
        Some(p) => (p.start_s, p.end_s()),
        None => (f64::INFINITY, f64::INFINITY),
    };
    let dir = if offset0_m > 0.0 { e0 / offset0_m } else { e0 };
    let overshoot_m = (0..y.len())
        .take_while(|&k| time[k] < start_s)
        .map(|k| -e(k).dot(&dir))
        .fold(0.0, f64::max);
    let moving: Vec<f64> = (0..y.len())
        .filter(|&k| time[k] >= start_s && time[k] <= end_s)
        .map(|k| e(k).norm_squared())
        .collect();
    let moving_rms_m = if moving.is_empty() {
        f64::NAN
    } else {
        (moving.iter().sum::<f64>() / moving.len() as f64).sqrt()
    };
    let l2 = cfg.plant.link2.length_m;
    let l3 = cfg.plant.link3.map_or(0.0, |l| l.length_m);
    Some(TrackingReport {
        offset0_m,
        rms_from_theory_m,
        overshoot_m,
        quantization_m: cfg.encoder.pulse_rad() * (l2 + 2.0 * l3),
        moving_rms_m,
    })
}
