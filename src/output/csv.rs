//! The scalar channels as CSV: one column per channel, time first (`time_s`, to the
//! nanosecond), values in Rust's shortest round-trip form. Written with the `csv` crate to
//! `PATH.tmp`, renamed into place when complete.

use super::{tmp_path, RecordError};
use crate::channels::Trace;
use std::path::Path;

/// Writes `trace` to `path`.
pub fn write_csv(path: &Path, trace: &Trace) -> Result<(), RecordError> {
    let tmp = tmp_path(path);
    let io = |source| RecordError::Io {
        path: path.display().to_string(),
        source,
    };
    let written = write_rows(&tmp, trace);
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    std::fs::rename(&tmp, path).map_err(io)
}

fn write_rows(tmp: &Path, trace: &Trace) -> std::io::Result<()> {
    let mut w = csv::Writer::from_path(tmp)?;
    let header = std::iter::once("time_s").chain(trace.names.iter().map(String::as_str));
    w.write_record(header)?;
    let mut row = Vec::with_capacity(trace.names.len() + 1);
    for k in 0..trace.len() {
        row.clear();
        row.push(format!("{:.9}", trace.time_ns[k] as f64 * 1e-9));
        row.extend(trace.data.iter().map(|col| col[k].to_string()));
        w.write_record(&row)?;
    }
    w.flush()
}
