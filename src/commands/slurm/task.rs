//! One array task: `sweep --manifest DIR/manifest.csv --task I` runs the manifest's points of
//! task I, one after the other, each exactly as the local sweep runs it
//! (`Experiment::first`, then the same `grid::simulate_point`). Each finished point's fields go to
//! `DIR/rows/NNNN.csv` (written to `.tmp`, renamed when whole) after its recording is complete,
//! so a row file's presence means the point is done: a rerun of the task skips it. A failed
//! point leaves `DIR/rows/NNNN.err` with its error and the task goes on to the next.

use super::manifest::Manifest;
use super::{err_path, row_path};
use crate::commands::grid::simulate_point;
use anyhow::{bail, Context, Result};
use ddarm::experiment::Experiment;
use std::path::Path;
use std::time::Instant;

/// Runs array task `task` of the manifest at `path`.
pub fn run_task(path: &Path, task: usize) -> Result<()> {
    let manifest = Manifest::read(path)?;
    manifest.check_matches(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let rows: Vec<_> = manifest.rows.iter().filter(|r| r.task == task).collect();
    if rows.is_empty() {
        bail!(
            "{}: no task {task}: the array has tasks 0–{}",
            path.display(),
            manifest.tasks().saturating_sub(1)
        );
    }
    for sub in ["rows", "recordings"] {
        std::fs::create_dir_all(dir.join(sub))
            .with_context(|| format!("{}: cannot create", dir.join(sub).display()))?;
    }
    let t0 = Instant::now();
    let (mut ran, mut skipped, mut failed, mut busy) = (0, 0, 0, 0.0);
    for row in rows {
        if row_path(dir, row.point).is_file() {
            skipped += 1;
            continue;
        }
        let started = Instant::now();
        match run_point(dir, path, row) {
            Ok(()) => {
                ran += 1;
                let _ = std::fs::remove_file(err_path(dir, row.point));
            }
            Err(e) => {
                failed += 1;
                eprintln!("point {}: {e:#}", row.point);
                write_whole(&err_path(dir, row.point), format!("{e:#}\n").as_bytes())?;
            }
        }
        busy += started.elapsed().as_secs_f64();
    }
    println!(
        "task {task}: {ran} points run, {skipped} already finished, {failed} failed; {:.2} s wall, {busy:.2} s in the points",
        t0.elapsed().as_secs_f64()
    );
    if failed > 0 {
        bail!(
            "task {task}: {failed} points failed (their errors are in {}/rows/*.err)",
            dir.display()
        );
    }
    Ok(())
}

/// Simulates one point; writes its recording, then its row.
fn run_point(dir: &Path, path: &Path, row: &super::ManifestRow) -> Result<()> {
    let knobs = row.knobs(path)?;
    let cfg = Experiment::first(&row.world, &row.sets(), &knobs)?.cfg;
    let name = Path::new(&row.world)
        .file_stem()
        .map_or_else(|| row.world.clone(), |s| s.to_string_lossy().into_owned());
    let id = format!("{name}-{:03}", row.point);
    let file = dir.join("recordings").join(format!("{id}.rrd"));
    let rrd = row.recordings.then_some((file.as_path(), id.as_str()));
    let (fields, _, stream) = simulate_point(&cfg, rrd)?;
    if let Some(s) = stream {
        s.finish()?;
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(fields.iter().map(|(k, _)| *k))?;
    w.write_record(fields.iter().map(|(_, v)| v.to_string()))?;
    let bytes = w.into_inner().context("row")?;
    write_whole(&row_path(dir, row.point), &bytes)
}

/// Writes `bytes` to `path`, whole ([`ddarm::output::write_whole`]).
fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    ddarm::output::write_whole(path, bytes)
        .with_context(|| format!("{}: cannot write", path.display()))
}
