//! Output: the rerun recording of a run ([`rrd`] logs it, with the layout of [`blueprint`];
//! [`stream`] writes it from a thread of its own while the run simulates, to its `.rrd` file
//! and to a live viewer, [`live`]), the CSV of the scalar channels ([`csv`]), a sweep's summary
//! table ([`table`]), the controllable-space map ([`space_map`]), a figure's PNG ([`plot`]), and
//! the arm for other tools: its URDF ([`urdf`]) and its model's dynamics at random states
//! ([`dynamics_table`]).
//!
//! A recording or CSV is written to `PATH.tmp` and renamed to `PATH` only once complete, so a
//! failed run never leaves a half-written file under the final name.

mod blueprint;
pub mod csv;
pub mod dynamics_table;
pub mod live;
pub mod plot;
pub mod rerun;
mod rrd;
pub mod space_map;
pub mod stream;
pub mod table;
pub mod urdf;

use crate::channels::{SceneFrame, Trace};
use crate::params::Environment;
use std::path::{Path, PathBuf};

/// Why a recording or a CSV could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file system refused.
    #[error("{path}: cannot write")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// rerun's writer refused.
    #[error("{path}: rerun: {message}")]
    Rerun {
        /// The file.
        path: String,
        /// rerun's message.
        message: String,
    },
}

/// `PATH.tmp`: where a recording or CSV is written until it is complete.
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

/// Writes `bytes` to `path` through `PATH.tmp` — its folder made first, the partial file removed
/// if the write fails, renamed only when complete — so that `path` is only ever whole (a model
/// file, a URDF, a sweep's row). The caller names the error.
pub fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = tmp_path(path);
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path)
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
    /// The entity-path prefix: empty, or `CASE/`.
    pub prefix: String,
    /// What the arm can touch, drawn in the scene.
    pub env: &'a Environment,
    /// The scalar channels.
    pub trace: &'a Trace,
    /// The scene's frames.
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
    /// The entity path.
    pub entity: String,
    /// The points, (x, y).
    pub points: Vec<[f32; 2]>,
    /// The line's vertices, (x, y).
    pub line: Vec<[f32; 2]>,
}
