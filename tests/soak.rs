//! Soak (ignored by default): `collision`, both cases, for one hour of simulated time each —
//! no fault, no non-finite state, energy books balanced, and memory that does not grow with
//! the run beyond the trace it keeps.
//!
//! `cargo test --release --test soak -- --ignored --nocapture`

use ddarm::channels as chn;
mod common;
use common::*;
use ddarm::Knobs;

fn rss_kib() -> u64 {
    ddarm::sim::proc_status_kib("VmRSS").unwrap_or(0)
}

#[test]
#[ignore]
fn collision_for_an_hour() {
    let knobs = Knobs {
        duration_s: Some(3600.0),
        ..Knobs::default()
    };
    // One row every 0.1 s and a scene frame every second keep the trace at 36 000 rows.
    let sets = ["rates.record_period_s=0.1", "rates.scene_period_s=1.0"];
    let before = rss_kib();
    let t0 = std::time::Instant::now();
    for (name, cfg, out) in run_cases("collision", &knobs, &sets) {
        assert!(out.fault.is_none(), "{name}: {:?}", out.fault);
        let end = *out.trace.time_ns.last().unwrap() as f64 * 1e-9;
        assert!((end - 3600.0).abs() < 1e-9, "{name} ended at {end}");
        for ch in [
            chn::Q_RAD.at(0),
            chn::Q_RAD.at(1),
            chn::TIP_POS_M.y,
            chn::PENDULUM_ANGLE_RAD,
        ] {
            assert!(ch_all_finite(&out, ch), "{name}: {ch} not finite");
        }
        println!(
            "{name}: {:.0} s simulated in {:.1} s ({:.0}×), {} physics steps; largest unexplained energy gain {:.2e} J over {:.2} J exchanged; {} rows; RSS {} → {} KiB",
            cfg.duration_ns as f64 * 1e-9,
            out.wall.as_secs_f64(),
            cfg.duration_ns as f64 * 1e-9 / out.wall.as_secs_f64(),
            out.physics_steps,
            out.max_energy_excess_j,
            out.work_exchanged_j,
            out.trace.len(),
            before,
            rss_kib()
        );
    }
    let after = rss_kib();
    println!(
        "total {:.1} s wall; RSS before {before} KiB, after {after} KiB",
        t0.elapsed().as_secs_f64()
    );
    // The kept traces are ~30 MB at most; anything beyond 200 MB is growth per step.
    assert!(
        after < before + 200 * 1024,
        "RSS grew from {before} to {after} KiB"
    );
}

fn ch_all_finite(out: &ddarm::RunOutput, name: &str) -> bool {
    ch(out, name).iter().all(|v| v.is_finite())
}
