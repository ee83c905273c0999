//! `ddarm bench`: the real-time factor of the full pipeline (recording written) per world,
//! against the bare-physics replay of the same run, and (`--scaling`) how the cost grows with
//! duration, physics step and encoder resolution. Speed is measured here, never in a test.

use super::Common;
use anyhow::{Context, Result};
use ddarm::experiment::{bare_physics, recorded_run, Experiment};
use ddarm::input::list_worlds;
use ddarm::outcome::StageTimes;
use ddarm::sim::proc_status_kib;
use std::time::Instant;

/// One measurement of a world: the full run's wall time, its stage split and the
/// recording's finishing time, and the bare-physics replay of the same run.
struct Measured {
    wall_s: f64,
    write_s: f64,
    timing: StageTimes,
    bare_s: f64,
    /// Simulated time reached (a run that faults stops early).
    sim_s: f64,
}

/// `ddarm bench`: [`bench`], then with `scaling` [`bench_scaling`] on the first world named
/// (default `collision`).
pub fn run(
    common: &Common,
    worlds: &[String],
    duration: Option<f64>,
    repeat: u32,
    scaling: bool,
) -> Result<()> {
    bench(common, worlds, duration, repeat)?;
    if scaling {
        bench_scaling(common, worlds.first().map_or("collision", String::as_str))?;
    }
    Ok(())
}

/// The benchmark: every world (or the named ones) `repeat` times, with the measurement of the
/// median overhead shown.
pub fn bench(common: &Common, worlds: &[String], duration: Option<f64>, repeat: u32) -> Result<()> {
    let named: Vec<String> = if worlds.is_empty() {
        list_worlds().into_iter().map(|(n, _)| n).collect()
    } else {
        worlds.to_vec()
    };
    // `--case A,B` measures those cases of every world named alone (`WORLD:CASE` stays as is).
    let names: Vec<String> = named
        .into_iter()
        .flat_map(|n| {
            if common.cases.is_empty() || n.contains(':') {
                vec![n]
            } else {
                common.cases.iter().map(|c| format!("{n}:{c}")).collect()
            }
        })
        .collect();
    let dir = std::env::temp_dir().join(format!("ddarm-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    println!(
        "each world measured {repeat}× (a full run with its recording, then bare physics \
         replaying it); the row is the measurement with the median overhead"
    );
    println!(
        "{:<34} {:>8} {:>9} {:>10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>13}",
        "world",
        "sim s",
        "wall s",
        "RTF",
        "physics",
        "sensors",
        "control",
        "record",
        "bare RTF",
        "overhead",
        "(min–max)"
    );
    for name in &names {
        // `WORLD:CASE` measures that case; a world with cases named alone, its first case.
        let mut k = common.knobs.clone();
        k.duration_s = duration.or(k.duration_s);
        let cfg = match name.rsplit_once(':') {
            Some((world, case)) => Experiment::named_case(world, case, &common.sets, &k)?.cfg,
            None => Experiment::first(name, &common.sets, &k)?.cfg,
        };
        let file_stem = name.replace([':', '/'], "_");
        let mut all = Vec::new();
        for r in 0..repeat {
            // A fresh file each time, as a user's first run writes it (replacing the last
            // measurement's file would make this one pay for freeing that one).
            let rrd = dir.join(format!("{file_stem}-{r}.rrd"));
            let t0 = Instant::now();
            let (out, write_s) = recorded_run(&cfg, &rrd, &file_stem)?;
            let wall_s = t0.elapsed().as_secs_f64();
            let bare_s = bare_physics(&cfg, &out.trace)?.as_secs_f64();
            let _ = std::fs::remove_file(&rrd);
            all.push(Measured {
                sim_s: out.physics_steps as f64 * cfg.physics_step_ns as f64 * 1e-9,
                wall_s,
                write_s,
                timing: out.timing,
                bare_s,
            });
        }
        let overhead = |m: &Measured| m.wall_s / m.bare_s - 1.0;
        all.sort_by(|a, b| overhead(a).total_cmp(&overhead(b)));
        let m = &all[all.len() / 2];
        let (lo, hi) = (overhead(&all[0]), overhead(&all[all.len() - 1]));
        let sim_s = m.sim_s;
        let t = m.timing;
        let wall = m.wall_s;
        println!(
            "{:<34} {:>8.2} {:>9.3} {:>9.1}× {:>8.1}% {:>8.1}% {:>8.1}% {:>8.1}% {:>9.1}× {:>8.0}% {:>13}",
            name,
            sim_s,
            wall,
            sim_s / wall,
            100.0 * t.physics.as_secs_f64() / wall,
            100.0 * t.sensors.as_secs_f64() / wall,
            100.0 * t.control.as_secs_f64() / wall,
            100.0 * (t.recording.as_secs_f64() + m.write_s) / wall,
            sim_s / m.bare_s,
            100.0 * overhead(m),
            format!("({:.0}–{:.0} %)", 100.0 * lo, 100.0 * hi),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// Peak resident memory of this process so far (VmHWM), KiB.
fn peak_rss_kib() -> u64 {
    proc_status_kib("VmHWM").unwrap_or(0)
}

/// Wall time of the full pipeline (with the recording written) for `world` with `sets`.
fn timed_run(common: &Common, world: &str, duration: f64, sets: &[String]) -> Result<f64> {
    let mut all = common.sets.clone();
    all.extend(sets.iter().cloned());
    let mut k = common.knobs.clone();
    k.duration_s = Some(duration);
    let cfg = Experiment::first(world, &all, &k)?.cfg;
    let rrd = std::env::temp_dir().join(format!("ddarm-scaling-{}.rrd", std::process::id()));
    let t0 = Instant::now();
    recorded_run(&cfg, &rrd, world)?;
    let wall = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&rrd);
    Ok(wall)
}

/// Cost against duration, physics step and encoder resolution, and the peak memory of a 60 s
/// run, on `world`.
pub fn bench_scaling(common: &Common, world: &str) -> Result<()> {
    println!("\nscaling of `{world}` (full pipeline, recording written):");
    let before = peak_rss_kib();
    let w = timed_run(common, world, 60.0, &[])?;
    println!(
        "  a 60 s run: {w:.3} s wall; peak RSS of this process {} KiB (was {before} KiB before it)",
        peak_rss_kib()
    );
    let (a, b) = (
        timed_run(common, world, 10.0, &[])?,
        timed_run(common, world, 100.0, &[])?,
    );
    println!(
        "  duration   10 s: {a:.3} s wall; 100 s: {b:.3} s wall; ratio {:.2} for 10× the time",
        b / a
    );
    // Physics steps per 2 ms control period × Rapier's internal solver substeps per step.
    for (sub, iters) in [(8u32, 1u32), (4, 1), (2, 1), (1, 8), (1, 4), (1, 2)] {
        let w = timed_run(
            common,
            world,
            10.0,
            &[
                format!("rates.steps_per_control={sub}"),
                format!("rates.solver_substeps={iters}"),
                "rates.record_period_s=0.002".into(),
            ],
        )?;
        println!(
            "  {sub} step(s) of {} µs × {iters} solver substep(s) ({} µs integration step): {w:.3} s wall for 10 s, {:.1}×",
            2000 / sub,
            2000 / (sub * iters),
            10.0 / w
        );
    }
    for ppr in [8000u32, 80_000] {
        let w = timed_run(
            common,
            world,
            10.0,
            &[format!("sensors.pulses_per_rev={ppr}")],
        )?;
        println!(
            "  encoders {ppr} p/r: {w:.3} s wall for 10 s, {:.1}×",
            10.0 / w
        );
    }
    Ok(())
}
