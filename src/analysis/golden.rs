//! Golden force traces: what a contact experiment is judged by, downsampled, stored as CSV under
//! `tests/golden/`, and compared channel by channel with a tolerance per channel.
//!
//! **Downsampling.** Each golden row is the mean of the recorded samples over one bucket
//! (`BUCKET_NS`, 10 ms) — not a point sample: Rapier hands a rigid contact's force over in
//! single-step impulses, and a point sample would make a golden hostage to which 1 ms record
//! caught one.
//!
//! **Tolerance.** A value passes when |actual − expected| ≤ abs + rel·|expected|. The numbers
//! are in [`tolerance`], each with the effect that sets it. The simulation is deterministic, so
//! on one build the traces match bit for bit; the tolerances say how far a change may move a
//! channel before it is a change in what the arm feels.

use crate::channels::{self, Trace};
use std::fmt::Write as _;
use std::path::Path;

/// Bucket over which golden rows are averaged.
pub const BUCKET_NS: i64 = 10_000_000;

/// The channels a contact experiment is judged by, where the world records them.
pub const CHANNELS: &[&str] = &[
    channels::FORCE_TRUE_N.x,
    channels::FORCE_EST_N.x,
    channels::TAU_CMD_NM.joint(1),
    channels::TAU_APPLIED_NM.joint(1),
    channels::TIP_POS_M.x,
    channels::X0_M.x,
    channels::FORCE_TRUE_N.y,
    channels::FORCE_TRUE_N.z,
    channels::FORCE_EST_N.y,
    channels::FORCE_EST_N.z,
    channels::TAU_CMD_NM.at(0),
    channels::TAU_CMD_NM.at(1),
    channels::TAU_APPLIED_NM.at(0),
    channels::TAU_APPLIED_NM.at(1),
    channels::TIP_POS_M.y,
    channels::TIP_POS_M.z,
    channels::X0_M.y,
    channels::X0_M.z,
    channels::PENDULUM_ANGLE_RAD,
];

/// (absolute, relative) tolerance of a channel, and why.
pub fn tolerance(channel: &str) -> (f64, f64) {
    if channel.starts_with(channels::TIP_POS_M.entity) {
        // One encoder pulse (2π/8000 rad) at the full reach of 0.445 m is 0.35 mm: a change of
        // the tip path smaller than that is below what the controller itself can see.
        (3.5e-4, 0.0)
    } else if channel.starts_with(channels::X0_M.entity) {
        // X0 is the plan, computed from integer time: any difference is a change of the plan.
        (1e-9, 0.0)
    } else if channel.contains("tau_") {
        // One encoder pulse of angle through the stiffest joint-space spring in the worlds
        // (JᵀKJ ≈ 30 N·m/rad at 2 Hz on link 2: 0.025 N·m), plus 2 % for the friction
        // compensation switching a tick earlier or later.
        (0.025, 0.02)
    } else if channel.contains("force_n") {
        // The force the smallest target spring (Kz = 9.3 N/m) makes over one pulse at the tip
        // (0.35 mm) is 3 mN, but the 10 ms mean of a contact force moves by a whole impulse when
        // one lands in the next bucket: 0.05 N (a quarter of the surface world's 0.19 N normal
        // force), plus 5 %.
        (0.05, 0.05)
    } else if channel.contains("pendulum") {
        // One mrad of swing: the peak swings compared are 0.1–0.16 rad.
        (1e-3, 0.01)
    } else {
        (0.0, 0.0)
    }
}

/// Downsampled channels: `time_s` of each bucket's start and one column per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Golden {
    /// The channels' names, one per column.
    pub names: Vec<String>,
    /// Each bucket's start, s.
    pub time_s: Vec<f64>,
    /// One column per channel, a value per bucket.
    pub data: Vec<Vec<f64>>,
}

/// The judged channels of `trace`, averaged over [`BUCKET_NS`] buckets.
pub fn downsample(trace: &Trace) -> Golden {
    let cols: Vec<(String, &[f64])> = CHANNELS
        .iter()
        .filter_map(|c| trace.channel(c).map(|d| (c.to_string(), d)))
        .collect();
    let mut time_s = Vec::new();
    let mut data = vec![Vec::new(); cols.len()];
    let mut k = 0;
    while k < trace.len() {
        let bucket = trace.time_ns[k].div_euclid(BUCKET_NS);
        let end = (k..trace.len())
            .find(|&j| trace.time_ns[j].div_euclid(BUCKET_NS) != bucket)
            .unwrap_or(trace.len());
        time_s.push((bucket * BUCKET_NS) as f64 * 1e-9);
        for (i, (_, col)) in cols.iter().enumerate() {
            let slice = &col[k..end];
            let finite: Vec<f64> = slice.iter().copied().filter(|v| v.is_finite()).collect();
            data[i].push(if finite.is_empty() {
                f64::NAN
            } else {
                finite.iter().sum::<f64>() / finite.len() as f64
            });
        }
        k = end;
    }
    Golden {
        names: cols.into_iter().map(|(n, _)| n).collect(),
        time_s,
        data,
    }
}

impl Golden {
    /// The CSV form: a `time_s` column, then one per channel.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("time_s");
        for n in &self.names {
            let _ = write!(s, ",{n}");
        }
        s.push('\n');
        for r in 0..self.time_s.len() {
            let _ = write!(s, "{:.3}", self.time_s[r]);
            for col in &self.data {
                // Shortest text that reads back to the same f64.
                let _ = write!(s, ",{:?}", col[r]);
            }
            s.push('\n');
        }
        s
    }

    /// Reads [`Golden::to_csv`]'s form back.
    pub fn from_csv(text: &str) -> Result<Golden, String> {
        let mut lines = text.lines();
        let header = lines.next().ok_or("empty file")?;
        let mut names: Vec<String> = header.split(',').map(str::to_string).collect();
        if names.first().map(String::as_str) != Some("time_s") {
            return Err("the header must start with time_s".into());
        }
        names.remove(0);
        let mut time_s = Vec::new();
        let mut data = vec![Vec::new(); names.len()];
        for (i, line) in lines.enumerate() {
            let vals: Vec<&str> = line.split(',').collect();
            if vals.len() != names.len() + 1 {
                return Err(format!(
                    "line {}: {} fields, expected {}",
                    i + 2,
                    vals.len(),
                    names.len() + 1
                ));
            }
            let parse = |v: &str| {
                v.parse::<f64>()
                    .map_err(|e| format!("line {}: `{v}`: {e}", i + 2))
            };
            time_s.push(parse(vals[0])?);
            for (c, v) in vals[1..].iter().enumerate() {
                data[c].push(parse(v)?);
            }
        }
        Ok(Golden {
            names,
            time_s,
            data,
        })
    }

    /// Reads a golden file.
    pub fn read(path: &Path) -> Result<Golden, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Golden::from_csv(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// The first sample of one channel outside its tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// The channel's name.
    pub channel: String,
    /// The first bucket outside, s.
    pub time_s: f64,
    /// The golden value there.
    pub expected: f64,
    /// The run's value there.
    pub actual: f64,
    /// The absolute part of the tolerance.
    pub abs_tol: f64,
    /// The relative part of the tolerance.
    pub rel_tol: f64,
    /// How many buckets of this channel are outside.
    pub count: usize,
}

impl Mismatch {
    /// A channel present in only one of the two traces, of `len` buckets.
    fn one_sided(channel: &str, len: usize) -> Mismatch {
        let (abs_tol, rel_tol) = tolerance(channel);
        Mismatch {
            channel: channel.to_string(),
            time_s: f64::NAN,
            expected: f64::NAN,
            actual: f64::NAN,
            abs_tol,
            rel_tol,
            count: len,
        }
    }
}

/// Channel-by-channel comparison; a channel missing on one side, or a different length, is a
/// mismatch too (`expected`/`actual` NaN).
pub fn compare(expected: &Golden, actual: &Golden) -> Vec<Mismatch> {
    let mut out = Vec::new();
    for (i, name) in expected.names.iter().enumerate() {
        let (abs_tol, rel_tol) = tolerance(name);
        let Some(j) = actual.names.iter().position(|n| n == name) else {
            out.push(Mismatch::one_sided(name, expected.time_s.len()));
            continue;
        };
        let (e, a) = (&expected.data[i], &actual.data[j]);
        let mut first = None;
        let mut count = 0;
        for r in 0..e.len().max(a.len()) {
            let (x, y) = (
                e.get(r).copied().unwrap_or(f64::NAN),
                a.get(r).copied().unwrap_or(f64::NAN),
            );
            let ok = (x.is_nan() && y.is_nan()) || (x - y).abs() <= abs_tol + rel_tol * x.abs();
            if !ok {
                count += 1;
                if first.is_none() {
                    let t = expected
                        .time_s
                        .get(r)
                        .or(actual.time_s.get(r))
                        .copied()
                        .unwrap_or(f64::NAN);
                    first = Some((t, x, y));
                }
            }
        }
        if let Some((time_s, x, y)) = first {
            out.push(Mismatch {
                channel: name.clone(),
                time_s,
                expected: x,
                actual: y,
                abs_tol,
                rel_tol,
                count,
            });
        }
    }
    for name in &actual.names {
        if !expected.names.contains(name) {
            out.push(Mismatch::one_sided(name, actual.time_s.len()));
        }
    }
    out
}

/// The largest change of each channel between `old` and `new`: (channel, |Δ| at its largest,
/// the time there), channels of either side; a channel on one side only is NaN. What a
/// re-bless prints, so that its commit message can name it.
pub fn largest_changes(old: &Golden, new: &Golden) -> Vec<(String, f64, f64)> {
    let mut out = Vec::new();
    for (j, name) in new.names.iter().enumerate() {
        let Some(i) = old.names.iter().position(|n| n == name) else {
            out.push((name.clone(), f64::NAN, f64::NAN));
            continue;
        };
        let (a, b) = (&old.data[i], &new.data[j]);
        let mut worst = (0.0_f64, f64::NAN);
        for r in 0..a.len().max(b.len()) {
            let (x, y) = (a.get(r).copied(), b.get(r).copied());
            let d = match (x, y) {
                (Some(x), Some(y)) if x.is_nan() && y.is_nan() => 0.0,
                (Some(x), Some(y)) => (x - y).abs(),
                _ => f64::INFINITY,
            };
            if d > worst.0 || (d.is_nan() && !worst.0.is_nan()) {
                let t = new.time_s.get(r).or(old.time_s.get(r)).copied();
                worst = (d, t.unwrap_or(f64::NAN));
            }
        }
        out.push((name.clone(), worst.0, worst.1));
    }
    for name in &old.names {
        if !new.names.contains(name) {
            out.push((name.clone(), f64::NAN, f64::NAN));
        }
    }
    out
}

/// One line per mismatching channel, naming the run.
pub fn describe(run: &str, mismatches: &[Mismatch]) -> String {
    let mut s = String::new();
    for m in mismatches {
        if m.time_s.is_nan() {
            let _ = writeln!(
                s,
                "{run}: channel `{}` is in only one of golden and actual",
                m.channel
            );
        } else {
            let _ = writeln!(
                s,
                "{run}: `{}` first outside tolerance at t = {:.3} s: expected {:.6}, actual {:.6} (tolerance {} + {}·|expected|; {} of the 10 ms buckets outside)",
                m.channel, m.time_s, m.expected, m.actual, m.abs_tol, m.rel_tol, m.count
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_exactly() {
        let g = Golden {
            names: vec![
                channels::TIP_POS_M.y.into(),
                channels::PENDULUM_ANGLE_RAD.into(),
            ],
            time_s: vec![0.0, 0.01],
            data: vec![vec![0.1 + 0.2, -1e-17], vec![f64::NAN, 3.0]],
        };
        let back = Golden::from_csv(&g.to_csv()).unwrap();
        assert_eq!(back.names, g.names);
        assert!(back.data[0]
            .iter()
            .zip(&g.data[0])
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(back.data[1][0].is_nan() && back.data[1][1] == 3.0);
    }

    #[test]
    fn a_change_beyond_tolerance_is_named() {
        let g = Golden {
            names: vec![channels::FORCE_TRUE_N.z.into()],
            time_s: vec![0.0, 0.01, 0.02],
            data: vec![vec![0.2, 0.2, 0.2]],
        };
        let mut a = g.clone();
        a.data[0][1] = 0.2 + 0.05 + 0.05 * 0.2 - 1e-9; // just inside
        assert!(compare(&g, &a).is_empty());
        a.data[0][2] = 0.4;
        let m = compare(&g, &a);
        assert_eq!(m.len(), 1);
        assert_eq!(m[0].channel, channels::FORCE_TRUE_N.z);
        assert_eq!((m[0].time_s, m[0].count), (0.02, 1));
    }

    #[test]
    fn a_rebless_reports_the_largest_change_per_channel() {
        let old = Golden {
            names: vec![channels::FORCE_TRUE_N.z.into(), channels::X0_M.y.into()],
            time_s: vec![0.0, 0.01, 0.02],
            data: vec![vec![1.0, 2.0, 3.0], vec![0.1, 0.1, 0.1]],
        };
        let mut new = old.clone();
        new.data[0][1] = 2.5;
        new.data[0][2] = 3.1;
        let c = largest_changes(&old, &new);
        assert_eq!(c[0].0, channels::FORCE_TRUE_N.z);
        assert!((c[0].1 - 0.5).abs() < 1e-12 && c[0].2 == 0.01, "{c:?}");
        assert_eq!(c[1].1, 0.0);
    }
}
