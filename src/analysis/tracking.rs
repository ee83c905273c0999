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
    /// RMS over the run of X − theory per world axis (x, y, z; NaN on an axis the task lacks).
    pub rms_per_axis_m: [f64; 3],
}

/// For a free-space Cartesian run (see [`super::theory::free_space`]) that has its theory: on
/// every task axis, (y, z) or (x, y, z) on the 3-DOF arm.
pub fn tracking_report(cfg: &RunConfig, trace: &Trace) -> Option<TrackingReport> {
    if !super::theory::free_space(cfg) {
        return None;
    }
    let axes: Vec<usize> = super::theory::task_axes(cfg)?.iter().map(|a| a.0).collect();
    let mut tip = Vec::new();
    let mut theory = Vec::new();
    for &a in &axes {
        tip.push(trace.channel(channels::TIP_POS_M.world_axis(a))?);
        theory.push(trace.channel(channels::THEORY_TIP_POS_M.world_axis(a))?);
    }
    let time = trace.time_s();
    let rows = tip[0].len();
    let e = |k: usize| -> Vec<f64> {
        axes.iter()
            .zip(&tip)
            .map(|(&a, col)| col[k] - super::theory::x0_on_axis(cfg, time[k], a).0)
            .collect()
    };
    let norm2 = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>();
    let e0 = e(0);
    let offset0_m = norm2(&e0).sqrt();
    let n = rows.max(1) as f64;
    let rms_from_theory_m = ((0..rows)
        .map(|k| {
            tip.iter()
                .zip(&theory)
                .map(|(x, t)| (x[k] - t[k]).powi(2))
                .sum::<f64>()
        })
        .sum::<f64>()
        / n)
        .sqrt();
    let mut rms_per_axis_m = [f64::NAN; 3];
    for ((&a, x), t) in axes.iter().zip(&tip).zip(&theory) {
        rms_per_axis_m[a] = ((0..rows).map(|k| (x[k] - t[k]).powi(2)).sum::<f64>() / n).sqrt();
    }
    let path = &cfg.controller.path;
    let (start_s, end_s) = match &path.plan {
        Some(p) => (p.start_s, p.end_s()),
        None => (f64::INFINITY, f64::INFINITY),
    };
    let dir: Vec<f64> = if offset0_m > 0.0 {
        e0.iter().map(|c| c / offset0_m).collect()
    } else {
        e0.clone()
    };
    let overshoot_m = (0..rows)
        .take_while(|&k| time[k] < start_s)
        .map(|k| -e(k).iter().zip(&dir).map(|(a, b)| a * b).sum::<f64>())
        .fold(0.0, f64::max);
    let moving: Vec<f64> = (0..rows)
        .filter(|&k| time[k] >= start_s && time[k] <= end_s)
        .map(|k| norm2(&e(k)))
        .collect();
    let moving_rms_m = if moving.is_empty() {
        f64::NAN
    } else {
        (moving.iter().sum::<f64>() / moving.len() as f64).sqrt()
    };
    let l2 = cfg.plant.link2.length_m;
    let l3 = cfg.plant.link3.map_or(0.0, |l| l.length_m);
    // Axis 1's pulse moves the tip by Δ times its distance from the axis, at most the reach.
    let l1 = if cfg.plant.link1.is_some() {
        l2 + l3
    } else {
        0.0
    };
    let lever_m = match &cfg.plant.urdf {
        // Each joint's pulse moves the tip by Δ times at most the links' lengths beyond it.
        Some(u) => {
            let c = &u.chain;
            (0..c.dof())
                .map(|i| {
                    c.joints[i + 1..]
                        .iter()
                        .map(|j| j.origin_m.norm())
                        .sum::<f64>()
                        + c.tip_m.norm()
                })
                .sum()
        }
        None => l1 + l2 + 2.0 * l3,
    };
    Some(TrackingReport {
        offset0_m,
        rms_from_theory_m,
        overshoot_m,
        quantization_m: cfg.encoder.pulse_rad() * lever_m,
        moving_rms_m,
        rms_per_axis_m,
    })
}
