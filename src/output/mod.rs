//! Output: the rerun recording of a run ([`rrd`] logs it, with the layout of [`blueprint`];
//! [`stream`] writes it from a thread of its own while the run simulates, to its `.rrd` file
//! and to a live viewer, [`live`]) and the CSV of the scalar channels ([`csv`]).
//!
//! A recording or CSV is written to `PATH.tmp` and renamed to `PATH` only once complete, so a
//! failed run never leaves a half-written file under the final name.

mod blueprint;
pub mod csv;
pub mod live;
pub mod rrd;
pub mod stream;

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
