//! `DIR/job.sbatch`, the job-array script `sweep --slurm DIR` writes beside the manifest:
//!
//! ```text
//! #SBATCH --array=0-(TASKS−1)%MAX_CONCURRENT   one task per --points-per-task points
//! #SBATCH --chdir=<the folder the sweep was planned in>   (world names resolve the same)
//! #SBATCH --output=DIR/logs/%A_%a.out
//! #SBATCH --partition / --time / --mem / --cpus-per-task=1
//! exec <this binary> sweep --manifest DIR/manifest.csv --task $SLURM_ARRAY_TASK_ID
//! ```
//!
//! Nothing is submitted unless `--submit` is given; then `sbatch --parsable` is called and the
//! job id printed.

use super::manifest::{join_sets, sensing_name, world_sha256, Manifest, ManifestRow};
use crate::commands::grid::Point;
use anyhow::{bail, Context, Result};
use ddarm::params::{Knobs, RunConfig, BUILD_COMMIT};
use std::path::Path;

/// The job array's options on the command line.
#[derive(clap::Args, Clone, Debug)]
pub struct SlurmOptions {
    /// With --slurm: the partition (default: the cluster's default partition).
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// With --slurm: each task's time limit, as sbatch reads it.
    #[arg(long, value_name = "D-HH:MM:SS", default_value = "00:30:00")]
    pub time: String,
    /// With --slurm: each task's memory.
    #[arg(long, value_name = "SIZE", default_value = "2G")]
    pub mem: String,
    /// With --slurm: grid points each array task runs, one after the other.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub points_per_task: u32,
    /// With --slurm: at most this many tasks of the array run at once (`%C`).
    #[arg(long, value_name = "C", default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_concurrent: u32,
}

/// What the array is made of besides its points.
pub struct Array<'a> {
    pub dir: &'a Path,
    pub world: &'a str,
    pub knobs: &'a Knobs,
    pub recordings: bool,
}

/// Writes DIR/manifest.csv and DIR/job.sbatch for the planned points; with `submit`, submits.
/// A DIR that already holds another sweep's manifest is refused (its rows would be mixed in).
pub fn write_array(
    array: &Array,
    planned: &[(Point, RunConfig)],
    opts: &SlurmOptions,
    submit: bool,
) -> Result<()> {
    let dir = array.dir;
    std::fs::create_dir_all(dir.join("logs"))
        .with_context(|| format!("{}: cannot create", dir.display()))?;
    let dir = dir
        .canonicalize()
        .with_context(|| format!("{}: cannot resolve", dir.display()))?;
    let manifest = plan_manifest(array, planned, opts.points_per_task as usize)?;
    let path = dir.join("manifest.csv");
    if path.exists() {
        let old = Manifest::read(&path).ok();
        if old.as_ref() != Some(&manifest) {
            bail!("{}: this folder holds another sweep's manifest (a different grid, world or build); its rows would be mixed with this one's: give another --slurm DIR, or remove the folder", path.display());
        }
    }
    manifest.write(&path)?;
    let exe = std::env::current_exe().context("the path of this binary")?;
    let cwd = std::env::current_dir().context("the working folder")?;
    let script = job_script(opts, manifest.tasks(), &dir, &cwd, &exe, array.world);
    let job = dir.join("job.sbatch");
    std::fs::write(&job, script).with_context(|| format!("{}: cannot write", job.display()))?;
    println!(
        "slurm      {} points of {} in {} array tasks ({} per task, at most {} at once)",
        manifest.rows.len(),
        array.world,
        manifest.tasks(),
        opts.points_per_task,
        opts.max_concurrent
    );
    println!("manifest   {}", path.display());
    println!("script     {}", job.display());
    if submit {
        let out = std::process::Command::new("sbatch")
            .arg("--parsable")
            .arg(&job)
            .output()
            .context("`sbatch` could not be started: is Slurm installed and on PATH?")?;
        if !out.status.success() {
            bail!(
                "sbatch {}: {}",
                job.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        let id = String::from_utf8_lossy(&out.stdout);
        let id = id.trim().split(';').next().unwrap_or("");
        println!("submitted  job {id}");
        println!("collect    ddarm sweep collect {}", dir.display());
    } else {
        println!("submit     sbatch {}", job.display());
    }
    Ok(())
}

/// The manifest of the planned points, `per_task` consecutive points per array task.
fn plan_manifest(
    array: &Array,
    planned: &[(Point, RunConfig)],
    per_task: usize,
) -> Result<Manifest> {
    let sha = world_sha256(array.world)?;
    let k = array.knobs;
    let rows = planned
        .iter()
        .enumerate()
        .map(|(i, (p, _))| {
            Ok(ManifestRow {
                point: i,
                task: i / per_task,
                variant: p.variant.clone().unwrap_or_default(),
                grid: join_sets(&p.grid)?,
                sets: join_sets(&p.sets)?,
                world: array.world.to_string(),
                world_sha256: sha.clone(),
                commit: BUILD_COMMIT.to_string(),
                duration_s: k.duration_s,
                sensing: sensing_name(k),
                control_period_s: k.control_period_s,
                no_coulomb: k.no_coulomb,
                perfect_model: k.perfect_model,
                allow_saturation: k.allow_saturation,
                recordings: array.recordings,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Manifest { rows })
}

/// Single-quoted for the shell.
fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

fn job_script(
    opts: &SlurmOptions,
    tasks: usize,
    dir: &Path,
    cwd: &Path,
    exe: &Path,
    world: &str,
) -> String {
    let mut s = String::from("#!/bin/bash\n");
    s += "# Written by `ddarm sweep --slurm`: one array task per group of grid points.\n";
    s += &format!(
        "#SBATCH --job-name=ddarm-{}\n",
        world.replace(['/', ' '], "_")
    );
    s += &format!(
        "#SBATCH --array=0-{}%{}\n",
        tasks.saturating_sub(1),
        opts.max_concurrent
    );
    s += &format!("#SBATCH --chdir={}\n", cwd.display());
    s += &format!("#SBATCH --output={}/logs/%A_%a.out\n", dir.display());
    s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
    s += &format!("#SBATCH --time={}\n#SBATCH --mem={}\n", opts.time, opts.mem);
    if let Some(p) = &opts.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    s += "set -euo pipefail\n";
    s += &format!(
        "exec {} sweep --manifest {} --task \"$SLURM_ARRAY_TASK_ID\"\n",
        quoted(exe),
        quoted(&dir.join("manifest.csv"))
    );
    s
}
