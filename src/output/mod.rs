//! Output: the rerun recording of a run ([`rrd`] logs it, with the layout of [`blueprint`];
//! [`stream`] writes it from a thread of its own while the run simulates, to its `.rrd` file
//! and to a live viewer, [`live`]), the CSV of the scalar channels ([`csv`]), a sweep's summary
//! table ([`table`]), the controllable-space map ([`space_map`]) and a figure's PNG ([`plot`]).
//!
//! A recording or CSV is written to `PATH.tmp` and renamed to `PATH` only once complete, so a
//! failed run never leaves a half-written file under the final name.

mod blueprint;
pub mod csv;
pub mod live;
pub mod plot;
mod rrd;
pub mod space_map;
pub mod stream;
pub mod table;

use crate::channels::{SceneFrame, Trace};
use crate::params::Environment;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: cannot write")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: rerun: {message}")]
    Rerun { path: String, message: String },
}

/// `PATH.tmp`: where a recording or CSV is written until it is complete.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Checks before a run that `path` can be written: creates its folder and a probe file.
pub fn check_writable(path: &Path) -> Result<(), RecordError> {
    let io = |source| RecordError::Io {
        path: path.display().to_string(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    if path.is_dir() {
        return Err(io(std::io::Error::other(
            "is a directory; give a file name such as out.rrd",
        )));
    }
    let probe = tmp_path(path);
    std::fs::File::create(&probe).map_err(io)?;
    std::fs::remove_file(&probe).map_err(io)?;
    Ok(())
}

/// One run's part of a recording: its entity paths start with `prefix` (empty, or a case
/// name and `/`).
pub struct RunRecording<'a> {
    pub prefix: String,
    pub env: &'a Environment,
    pub trace: &'a Trace,
    pub scene: &'a [SceneFrame],
    /// Static 2D plots (a fit's data points and its line), logged under the prefix.
    pub plots: Vec<Plot2D>,
    /// Where the run came from, (field, value): logged as the recording property named after
    /// the run (`/__properties/run` or `/__properties/CASE`).
    pub properties: Vec<(&'static str, String)>,
    /// Shown after the run's view titles (e.g. that it used reference sensing).
    pub label: Option<String>,
}

/// Points and a line on one 2D entity (e.g. `identify/fit`).
#[derive(Clone)]
pub struct Plot2D {
    pub entity: String,
    pub points: Vec<[f32; 2]>,
    pub line: Vec<[f32; 2]>,
}
