//! Where a run's wall time goes: the physics step timed on every pass, the small stages on a
//! fixed-seed sample of the passes; and the process's memory ([`proc_status_kib`]).

use crate::outcome::StageTimes;
use bevy_ecs::prelude::*;
use std::time::{Duration, Instant};

/// Passes per timed pass: see [`Timing`].
pub const TIMING_SAMPLE: u32 = 8;

/// Wall time spent per stage. The physics step is timed on every pass; the small stages
/// (sensors, control, recording) are estimated from a sample of the passes: each pass is timed
/// with probability 1/[`TIMING_SAMPLE`] (a fixed-seed xorshift, so the sample neither lines up
/// with the control, record or scene grids nor changes from run to run), and a timed pass
/// counts [`TIMING_SAMPLE`]-fold. Timing every stage of every pass would take eight clock reads
/// (~25 ns each) per 2 ms physics step of a few µs; a sampled physics step would be too noisy
/// (its cost varies tenfold between free motion and a split contact step).
#[derive(Resource, Debug, Clone, Copy)]
pub struct Timing {
    pub times: StageTimes,
    /// This pass is timed.
    sampled: bool,
    rng: u64,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            times: StageTimes::default(),
            sampled: false,
            rng: 0x9E37_79B9_7F4A_7C15,
        }
    }
}

impl Timing {
    /// Draws whether the coming pass is timed.
    pub(super) fn next_pass(&mut self) {
        let mut x = self.rng;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.rng = x;
        self.sampled = x.is_multiple_of(u64::from(TIMING_SAMPLE));
    }

    /// The start of a stage, if this pass is timed.
    pub(super) fn start(&self) -> Option<Instant> {
        self.sampled.then(Instant::now)
    }

    /// Adds a timed stage's wall time, scaled up for the passes not timed.
    pub(super) fn add(stage: &mut Duration, start: Option<Instant>) {
        if let Some(t0) = start {
            *stage += t0.elapsed() * TIMING_SAMPLE;
        }
    }
}

/// A `kB` field of /proc/self/status (`VmRSS`, `VmHWM`, …), KiB; None where there is none.
pub fn proc_status_kib(field: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status
        .lines()
        .find(|l| l.strip_prefix(field).is_some_and(|r| r.starts_with(':')))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
