//! A sweep's summary table, `summary.csv`: one row per grid point, in grid order — `run`,
//! `variant` (when the sweep has variants), the grid's keys, then the summary fields, values in
//! Rust's shortest round-trip form. The local sweep and `sweep collect` (the Slurm job array's
//! rows merged) both write it here, so the two tables have the same shape by construction.
//! Written to `PATH.tmp`, renamed into place when complete.

use super::{tmp_path, RecordError};
use std::path::Path;

/// One grid point's row.
#[derive(Clone, Debug, PartialEq)]
pub struct TableRow {
    /// The point's index in the grid (variants × grid points, variants outermost).
    pub run: usize,
    /// The sweep's variant, when it has variants.
    pub variant: Option<String>,
    /// The point's grid overrides, `KEY=VALUE`, in the grid's order.
    pub grid: Vec<String>,
    /// (summary field, value as written).
    pub fields: Vec<(String, String)>,
}

/// The keys of `--grid KEY=V1,V2,…` axes (or of one point's `KEY=VALUE` overrides), in order.
pub fn grid_keys(grid: &[String]) -> Vec<String> {
    grid.iter()
        .filter_map(|g| g.split_once('=').map(|(k, _)| k.to_string()))
        .collect()
}

/// Writes `rows` to `path`; the header comes from the first row.
pub fn write_table(path: &Path, rows: &[TableRow]) -> Result<(), RecordError> {
    let tmp = tmp_path(path);
    let io = |source| RecordError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Err(e) = write_rows(&tmp, rows) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    std::fs::rename(&tmp, path).map_err(io)
}

fn write_rows(tmp: &Path, rows: &[TableRow]) -> std::io::Result<()> {
    let mut w = csv::Writer::from_path(tmp)?;
    let with_variants = rows.iter().any(|r| r.variant.is_some());
    if let Some(first) = rows.first() {
        let keys = grid_keys(&first.grid);
        let header = ["run".to_string()]
            .into_iter()
            .chain(with_variants.then(|| "variant".to_string()))
            .chain(keys)
            .chain(first.fields.iter().map(|(k, _)| k.clone()));
        w.write_record(header)?;
    }
    for r in rows {
        let values = r
            .grid
            .iter()
            .map(|s| s.split_once('=').map_or("", |(_, v)| v).to_string());
        let row = std::iter::once(r.run.to_string())
            .chain(with_variants.then(|| r.variant.clone().unwrap_or_default()))
            .chain(values)
            .chain(r.fields.iter().map(|(_, v)| v.clone()));
        w.write_record(row)?;
    }
    w.flush()
}
