//! A sweep's grid: its points (the `--grid` axes' cartesian product, times the `--variant`s),
//! each planned and checked before any runs, and one point run as every sweep runs it — here
//! ([`super::sweep`]) or as a Slurm array task ([`super::slurm`]), so that both give the same
//! rows.

use super::Common;
use anyhow::{bail, Context, Result};
use ddarm::analysis::report::summary_fields;
use ddarm::experiment::{recording, simulate, Experiment};
use ddarm::output::stream::{start_rrd, Stream};
use ddarm::output::table::TableRow;
use ddarm::params::RunConfig;
use std::path::Path;

/// One finished grid point: its summary fields, its simulation's wall time, and its recording
/// while the writer finishes it.
pub type Row = (Vec<(&'static str, f64)>, f64, Option<Stream>);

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

/// A grid point: its variant (if any), its grid overrides, and every override it runs with
/// (the command line's, the variant's, the grid's, in that order).
#[derive(Clone, Debug)]
pub struct Point {
    pub variant: Option<String>,
    pub grid: Vec<String>,
    pub sets: Vec<String>,
}

/// Every point of the grid (variants × grid points, variants outermost), each checked and
/// configured before any runs.
pub fn plan(
    common: &Common,
    name: &str,
    grid: &[String],
    variants: &[String],
) -> Result<Vec<(Point, RunConfig)>> {
    let points = grid_points(grid)?;
    let variants = if variants.is_empty() {
        vec![None]
    } else {
        variants
            .iter()
            .map(|v| parse_variant(v).map(Some))
            .collect::<Result<Vec<_>>>()?
    };
    let mut planned = Vec::new();
    for variant in &variants {
        for p in &points {
            let mut sets = common.sets.clone();
            sets.extend(variant.iter().flat_map(|(_, s)| s.iter().cloned()));
            sets.extend(p.iter().cloned());
            let cfg = Experiment::first(name, &sets, &common.knobs)?.cfg;
            let point = Point {
                variant: variant.as_ref().map(|(n, _)| n.clone()),
                grid: p.clone(),
                sets,
            };
            planned.push((point, cfg));
        }
    }
    Ok(planned)
}

/// A point's row of the summary table.
pub fn table_row(run: usize, p: &Point, fields: &[(&'static str, f64)]) -> TableRow {
    TableRow {
        run,
        variant: p.variant.clone(),
        grid: p.grid.clone(),
        fields: fields
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

/// One grid point, as every sweep runs it (here, or as a Slurm array task): simulated, its
/// recording (if `rrd` names a file and an application id) handed to a writer, its summary
/// fields and its simulation's wall time.
pub fn simulate_point(cfg: &RunConfig, rrd: Option<(&Path, &str)>) -> Result<Row> {
    let out = simulate(cfg, |_| {})?;
    let file = match rrd {
        Some((path, id)) => {
            let run = recording(cfg, "", &out.trace, &out.scene);
            Some(start_rrd(
                path,
                id,
                &cfg.description,
                std::slice::from_ref(&run),
            )?)
        }
        None => None,
    };
    Ok((summary_fields(cfg, &out), out.wall.as_secs_f64(), file))
}
