//! `sweep collect DIR`: merges the array tasks' row files into `DIR/summary.csv`, in grid order
//! and in the local sweep's table shape. Points without a row are listed as failed (with the
//! error their task left) or missing (no row and no error: the task has not run, is running,
//! or was killed), with the `sbatch --array=…` line that reruns exactly their tasks. An
//! incomplete sweep still gets its table of the finished points, and the command fails with
//! [`Incomplete`] (exit status 1).

use super::manifest::Manifest;
use super::{err_path, index_ranges, row_path};
use anyhow::{Context, Result};
use ddarm::output::table::{write_table, TableRow};
use std::path::Path;

/// The sweep is not complete yet: `missing` points have no row, `failed` points left an error.
#[derive(Debug, thiserror::Error)]
#[error("the sweep is incomplete: {missing} points missing, {failed} failed")]
pub struct Incomplete {
    pub missing: usize,
    pub failed: usize,
}

/// Collects DIR.
pub fn collect(dir: &Path) -> Result<()> {
    let path = dir.join("manifest.csv");
    let manifest = Manifest::read(&path)?;
    let (mut rows, mut failed, mut missing) = (Vec::new(), Vec::new(), Vec::new());
    for r in &manifest.rows {
        let row_file = row_path(dir, r.point);
        if row_file.is_file() {
            let fields = read_row(&row_file)?;
            rows.push(TableRow {
                run: r.point,
                variant: r.variant(),
                grid: r.grid(),
                fields,
            });
        } else if let Ok(e) = std::fs::read_to_string(err_path(dir, r.point)) {
            failed.push((r, e.trim().to_string()));
        } else {
            missing.push(r);
        }
    }
    let table = dir.join("summary.csv");
    write_table(&table, &rows)?;
    println!(
        "collect    {} of {} points finished, {} failed, {} missing",
        rows.len(),
        manifest.rows.len(),
        failed.len(),
        missing.len()
    );
    println!("table      {}", table.display());
    for (r, e) in &failed {
        println!(
            "failed     point {} (task {}; {}): {e}",
            r.point, r.task, r.grid
        );
    }
    for r in &missing {
        println!("missing    point {} (task {}; {})", r.point, r.task, r.grid);
    }
    if failed.is_empty() && missing.is_empty() {
        return Ok(());
    }
    let mut tasks: Vec<usize> = failed
        .iter()
        .map(|(r, _)| r.task)
        .chain(missing.iter().map(|r| r.task))
        .collect();
    tasks.sort_unstable();
    tasks.dedup();
    let job = dir.join("job.sbatch");
    let cap = std::fs::read_to_string(&job)
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("#SBATCH --array="))
                .and_then(|a| a.split_once('%'))
                .map(|(_, c)| format!("%{}", c.trim()))
        })
        .unwrap_or_default();
    println!(
        "resubmit   sbatch --array={}{cap} {}",
        index_ranges(&tasks),
        job.display()
    );
    Err(Incomplete {
        missing: missing.len(),
        failed: failed.len(),
    }
    .into())
}

/// A row file's (field, value) pairs.
fn read_row(path: &Path) -> Result<Vec<(String, String)>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let header = r.headers()?.clone();
    let record = r
        .records()
        .next()
        .with_context(|| format!("{}: no row (remove it and rerun its task)", path.display()))??;
    Ok(header
        .iter()
        .zip(record.iter())
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect())
}
