//! A sweep as a Slurm job array: `sweep --slurm DIR` plans the grid and writes
//! [`manifest`] (one row per point, with the world file's hash and the build's commit) and the
//! job [`script`]; each array task runs its points ([`task`]), writing one row file (and one
//! recording) per point under DIR and nothing shared; [`collect`] merges the rows into
//! `DIR/summary.csv` in grid order, the table the local sweep writes.
//!
//! ```text
//! DIR/manifest.csv           point, task, variant, grid, sets, world, world_sha256, commit, knobs
//! DIR/job.sbatch             #SBATCH --array=0-N%C … ddarm sweep --manifest … --task $SLURM_ARRAY_TASK_ID
//! DIR/rows/NNNN.csv          a finished point's summary fields (renamed into place when whole)
//! DIR/rows/NNNN.err          a failed point's error
//! DIR/recordings/W-NNN.rrd   a finished point's recording
//! DIR/logs/JOB_TASK.out      each task's stdout and stderr
//! DIR/summary.csv            written by `sweep collect DIR`
//! ```

mod collect;
mod manifest;
mod script;
mod task;

pub use collect::{collect, Incomplete};
pub use manifest::ManifestRow;
pub use script::{write_array, Array, SlurmOptions};
pub use task::run_task;

use std::path::{Path, PathBuf};

/// Where a point's row file goes.
fn row_path(dir: &Path, point: usize) -> PathBuf {
    dir.join("rows").join(format!("{point:04}.csv"))
}

/// Where a failed point's error goes.
fn err_path(dir: &Path, point: usize) -> PathBuf {
    dir.join("rows").join(format!("{point:04}.err"))
}

/// Array indices as Slurm writes them: `0-3,7,9-10`.
fn index_ranges(indices: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        out.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    out.join(",")
}

#[cfg(test)]
mod tests {
    #[test]
    fn index_ranges_compress_runs() {
        assert_eq!(super::index_ranges(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(super::index_ranges(&[5]), "5");
        assert_eq!(super::index_ranges(&[]), "");
    }
}
