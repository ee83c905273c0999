//! `ddarm sweep`: one world over a grid of overrides, run in parallel with rayon: one recording
//! per run (written in the background while the next run simulates) and one summary table,
//! `summary.csv`, a row per grid point with the figures each kind of world is judged by.
//!
//! The same grid can instead be written as a Slurm job array (`--slurm DIR`, see [`super::slurm`]):
//! each array task runs its points (`sweep --manifest DIR/manifest.csv --task I`) and
//! `sweep collect DIR` merges their rows into the same table.

use super::grid::{plan, simulate_point, table_row, Point, Row};
use super::{slurm, Common};
use anyhow::{bail, Context, Result};
use ddarm::output::check_writable;
use ddarm::output::stream::Stream;
use ddarm::output::table::write_table;
use ddarm::params::RunConfig;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `ddarm sweep …`: the command line.
#[derive(clap::Args, Clone, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepCli {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// KEY=V1,V2,… (a world key and its values, as for --set); repeat for a grid.
    #[arg(long = "grid", value_name = "KEY=V1,V2,...")]
    pub grid: Vec<String>,
    /// "NAME: KEY=VALUE KEY=VALUE" — a named set of overrides; each runs the whole grid.
    #[arg(long = "variant", value_name = "NAME: KEY=VALUE ...")]
    pub variant: Vec<String>,
    /// Where the recordings and summary.csv go.
    #[arg(long, default_value = "recordings/sweep")]
    pub out_dir: PathBuf,
    /// Parallel runs (default: every core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No recordings, only the table.
    #[arg(long)]
    pub no_recordings: bool,
    /// Write the grid as a Slurm job array into DIR (manifest.csv, job.sbatch) instead of
    /// running it here.
    #[arg(long, value_name = "DIR")]
    pub slurm: Option<PathBuf>,
    /// With --slurm: submit the array with `sbatch` and print its job id.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    #[command(flatten)]
    pub slurm_options: slurm::SlurmOptions,
    /// Run one array task of a manifest written by --slurm (what job.sbatch calls).
    #[arg(long, value_name = "FILE", requires = "task")]
    pub manifest: Option<PathBuf>,
    /// The array task to run (SLURM_ARRAY_TASK_ID).
    #[arg(long, requires = "manifest")]
    pub task: Option<usize>,
}

#[derive(clap::Subcommand, Clone, Debug)]
pub enum SweepAction {
    /// Merge a job array's rows into DIR/summary.csv in grid order; list the missing and
    /// failed points and the `sbatch` line that reruns exactly those.
    Collect {
        /// The folder given to `sweep --slurm`.
        dir: PathBuf,
    },
}

/// `ddarm sweep`: runs the grid here, writes it as a job array, runs one array task, or
/// collects an array's rows.
pub fn main(common: &Common, cli: &SweepCli) -> Result<()> {
    if let Some(SweepAction::Collect { dir }) = &cli.action {
        return slurm::collect(dir);
    }
    if let (Some(manifest), Some(task)) = (&cli.manifest, cli.task) {
        if common.world.is_some() || !common.sets.is_empty() || !cli.grid.is_empty() {
            bail!("sweep --manifest {}: the manifest carries the world, the grid and the overrides; run it without --world, --set or --grid", manifest.display());
        }
        return slurm::run_task(manifest, task);
    }
    let name = common.world.clone().context("sweep needs --world NAME")?;
    let planned = plan(common, &name, &cli.grid, &cli.variant)?;
    if let Some(dir) = &cli.slurm {
        let array = slurm::Array {
            dir,
            world: &name,
            knobs: &common.knobs,
            recordings: !cli.no_recordings,
        };
        return slurm::write_array(&array, &planned, &cli.slurm_options, cli.submit);
    }
    sweep(&name, &planned, &cli.out_dir, cli.jobs, !cli.no_recordings)
}

/// Runs the planned points here, `jobs` at a time (None: every core).
fn sweep(
    name: &str,
    cfgs: &[(Point, RunConfig)],
    out_dir: &Path,
    jobs: Option<usize>,
    recordings: bool,
) -> Result<()> {
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("{}: cannot create", out_dir.display()))?;
    let table = out_dir.join("summary.csv");
    check_writable(&table)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .context("thread pool")?;
    let t0 = Instant::now();
    let results = pool.install(|| run_points(name, cfgs, out_dir, recordings));
    let elapsed = t0.elapsed().as_secs_f64();
    let mut rows = Vec::with_capacity(cfgs.len());
    let mut busy = 0.0;
    for (i, ((p, _), r)) in cfgs.iter().zip(&results).enumerate() {
        let (fields, wall, _) = match r {
            Ok(row) => row,
            Err(e) => {
                let variant = p.variant.as_deref().unwrap_or("");
                bail!("run {i} ({variant} {}): {e:#}", p.grid.join(" "));
            }
        };
        busy += wall;
        rows.push(table_row(i, p, fields));
    }
    write_table(&table, &rows)?;
    println!(
        "sweep      {} runs of {name} in {elapsed:.2} s wall on {} threads; the simulations alone took {busy:.2} s between them ({:.2}× the wall time)",
        cfgs.len(),
        pool.current_num_threads(),
        busy / elapsed
    );
    println!("table      {}", table.display());
    if recordings {
        println!("recordings {}/{name}-NNN.rrd", out_dir.display());
    }
    Ok(())
}

/// Simulates every point in parallel; each recording is handed to its writer whole once the run
/// is over (one chunk per entity: in a sweep both cores simulate, so the writers' total work
/// counts), and written in the background while the next run simulates. Waits for the writers.
fn run_points(
    name: &str,
    cfgs: &[(Point, RunConfig)],
    out_dir: &Path,
    recordings: bool,
) -> Vec<Result<Row>> {
    use rayon::prelude::*;
    let mut results: Vec<Result<Row>> = cfgs
        .par_iter()
        .enumerate()
        .map(|(i, (_, cfg))| {
            let id = format!("{name}-{i:03}");
            let rrd = recordings.then(|| (out_dir.join(format!("{id}.rrd")), id));
            simulate_point(cfg, rrd.as_ref().map(|(p, id)| (p.as_path(), id.as_str())))
        })
        .collect();
    for r in &mut results {
        let file = r.as_mut().ok().and_then(|(_, _, f)| f.take());
        if let Some(Err(e)) = file.map(Stream::finish) {
            *r = Err(e.into());
        }
    }
    results
}
