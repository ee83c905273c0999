//! `ddarm sweep`: one world over a grid of overrides, run in parallel with rayon: one recording
//! per run (written in the background while the next run simulates) and one summary table,
//! `summary.csv`, a row per grid point with the figures each kind of world is judged by.

use super::Common;
use crate::analysis::report::summary_fields;
use crate::experiment::{recording, simulate, Experiment};
use crate::output::stream::{start_rrd, Stream};
use crate::output::{check_writable, tmp_path};
use crate::params::RunConfig;
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::time::Instant;

/// What a sweep is asked for.
#[derive(Clone, Debug)]
pub struct SweepArgs {
    /// `KEY=V1,V2,…` per grid axis.
    pub grid: Vec<String>,
    /// `NAME: KEY=VALUE KEY=VALUE …`: named sets of overrides, each run over the whole grid
    /// (variants × grid points), so that effects that span sections can be compared.
    pub variants: Vec<String>,
    pub out_dir: std::path::PathBuf,
    /// Parallel runs (None: every core).
    pub jobs: Option<usize>,
    pub recordings: bool,
}

/// One finished grid point: its summary fields, its simulation's wall time, and its recording
/// while the writer finishes it.
type Row = (Vec<(&'static str, f64)>, f64, Option<Stream>);

/// The cartesian product of the grid's values, as --set lists.
pub fn grid_points(grid: &[String]) -> Result<Vec<Vec<String>>> {
    let mut points: Vec<Vec<String>> = vec![Vec::new()];
    for g in grid {
        let (key, values) = g
            .split_once('=')
            .with_context(|| format!("--grid `{g}`: expected KEY=V1,V2,..."))?;
        // Split on commas outside brackets so array values like [1.0,2.0] survive.
        let mut vals = Vec::new();
        let (mut depth, mut cur) = (0i32, String::new());
        for c in values.chars() {
            match c {
                '[' | '{' => depth += 1,
                ']' | '}' => depth -= 1,
                ',' if depth == 0 => {
                    vals.push(std::mem::take(&mut cur));
                    continue;
                }
                _ => {}
            }
            cur.push(c);
        }
        vals.push(cur);
        if vals.iter().any(String::is_empty) {
            bail!("--grid `{g}`: an empty value");
        }
        points = points
            .into_iter()
            .flat_map(|p| {
                vals.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(format!("{key}={v}"));
                    q
                })
            })
            .collect();
    }
    Ok(points)
}

/// One variant: its name and its overrides.
fn parse_variant(v: &str) -> Result<(String, Vec<String>)> {
    let (name, sets) = v
        .split_once(':')
        .with_context(|| format!("--variant `{v}`: expected NAME: KEY=VALUE KEY=VALUE ..."))?;
    let name = name.trim();
    if name.is_empty() || name.contains(',') {
        bail!("--variant `{v}`: the name before `:` must be non-empty, without commas");
    }
    let sets: Vec<String> = sets.split_whitespace().map(str::to_string).collect();
    if sets.iter().any(|s| !s.contains('=')) {
        bail!("--variant `{v}`: every override is KEY=VALUE (no spaces inside one)");
    }
    Ok((name.to_string(), sets))
}

/// A grid point: its variant (if any), and its grid overrides.
struct Point {
    variant: Option<String>,
    grid: Vec<String>,
}

/// Runs the sweep.
pub fn sweep(common: &Common, args: &SweepArgs) -> Result<()> {
    let name = common.world.clone().context("sweep needs --world NAME")?;
    let points = grid_points(&args.grid)?;
    let variants = if args.variants.is_empty() {
        vec![None]
    } else {
        args.variants
            .iter()
            .map(|v| parse_variant(v).map(Some))
            .collect::<Result<Vec<_>>>()?
    };
    // Check every point before running any.
    let mut cfgs = Vec::new();
    for variant in &variants {
        for p in &points {
            let mut sets = common.sets.clone();
            sets.extend(variant.iter().flat_map(|(_, s)| s.iter().cloned()));
            sets.extend(p.iter().cloned());
            let point = Point {
                variant: variant.as_ref().map(|(n, _)| n.clone()),
                grid: p.clone(),
            };
            cfgs.push((point, Experiment::first(&name, &sets, &common.knobs)?.cfg));
        }
    }
    let out_dir = &args.out_dir;
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("{}: cannot create", out_dir.display()))?;
    let table = out_dir.join("summary.csv");
    check_writable(&table)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()
        .context("thread pool")?;
    let t0 = Instant::now();
    let results = pool.install(|| run_points(&name, &cfgs, out_dir, args.recordings));
    let elapsed = t0.elapsed().as_secs_f64();
    let busy = write_table(&table, &args.grid, &cfgs, &results)?;
    println!(
        "sweep      {} runs of {name} in {elapsed:.2} s wall on {} threads; the simulations alone took {busy:.2} s between them ({:.2}× the wall time)",
        cfgs.len(),
        pool.current_num_threads(),
        busy / elapsed
    );
    println!("table      {}", table.display());
    if args.recordings {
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
        .map(|(i, (_, cfg))| -> Result<Row> {
            let out = simulate(cfg, |_| {})?;
            let file = if recordings {
                let run = recording(cfg, "", &out.trace, &out.scene);
                Some(start_rrd(
                    &out_dir.join(format!("{name}-{i:03}.rrd")),
                    &format!("{name}-{i:03}"),
                    &cfg.description,
                    std::slice::from_ref(&run),
                )?)
            } else {
                None
            };
            Ok((summary_fields(cfg, &out), out.wall.as_secs_f64(), file))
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

/// Writes `summary.csv` (through `PATH.tmp`): `run`, the grid's keys, then the summary fields.
/// Returns the simulations' total wall time; the first failed point is the error.
fn write_table(
    table: &Path,
    grid: &[String],
    cfgs: &[(Point, RunConfig)],
    results: &[Result<Row>],
) -> Result<f64> {
    let keys: Vec<&str> = grid
        .iter()
        .filter_map(|g| g.split_once('=').map(|(k, _)| k))
        .collect();
    let tmp = tmp_path(table);
    let mut w =
        csv::Writer::from_path(&tmp).with_context(|| format!("{}: cannot write", tmp.display()))?;
    let mut busy = 0.0;
    let with_variants = cfgs.iter().any(|(p, _)| p.variant.is_some());
    for (i, ((p, _), r)) in cfgs.iter().zip(results).enumerate() {
        let (fields, wall, _) = match r {
            Ok(row) => row,
            Err(e) => {
                drop(w);
                let _ = std::fs::remove_file(&tmp);
                let variant = p.variant.as_deref().unwrap_or("");
                bail!("run {i} ({variant} {}): {e:#}", p.grid.join(" "));
            }
        };
        busy += wall;
        if i == 0 {
            let variant = with_variants.then_some("variant");
            let header = ["run"]
                .into_iter()
                .chain(variant)
                .chain(keys.iter().copied());
            w.write_record(header.chain(fields.iter().map(|(k, _)| *k)))?;
        }
        let values = p
            .grid
            .iter()
            .map(|s| s.split_once('=').map_or("", |(_, v)| v).to_string());
        let variant = with_variants.then(|| p.variant.clone().unwrap_or_default());
        let row = std::iter::once(i.to_string())
            .chain(variant)
            .chain(values)
            .chain(fields.iter().map(|(_, v)| v.to_string()));
        w.write_record(row)?;
    }
    w.flush()
        .with_context(|| format!("{}: cannot write", tmp.display()))?;
    drop(w);
    std::fs::rename(&tmp, table).with_context(|| format!("{}: cannot write", table.display()))?;
    Ok(busy)
}
