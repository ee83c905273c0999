//! `DIR/manifest.csv`: the planned grid, one row per point — its index, its array task, its
//! variant, its grid overrides and every override it runs with, the world it runs, the
//! SHA-256 of that world file and the commit the planning binary was built from, and the
//! command line's knobs (`--duration`, `--sensing`, …). An array task re-reads it and refuses to
//! run when the world file's hash or its own build's commit differs: the rows it would write
//! could not be merged with the others'.

use anyhow::{bail, Context, Result};
use ddarm::input::World;
use ddarm::params::{Knobs, Sensing, BUILD_COMMIT};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::Path;

/// Separates overrides in the `grid` and `sets` columns (a value may hold spaces and commas).
pub const SEP: &str = " | ";

/// One grid point of the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestRow {
    pub point: usize,
    pub task: usize,
    /// Empty: the sweep has no variants.
    pub variant: String,
    /// The point's grid overrides, `KEY=VALUE`, joined by [`SEP`].
    pub grid: String,
    /// Every override the point runs with, joined by [`SEP`].
    pub sets: String,
    /// The world as the sweep named it (resolved from the job's working folder).
    pub world: String,
    pub world_sha256: String,
    pub commit: String,
    pub duration_s: Option<f64>,
    /// Empty: the world's own.
    pub sensing: String,
    pub control_period_s: Option<f64>,
    pub no_coulomb: bool,
    pub perfect_model: bool,
    pub allow_saturation: bool,
    pub recordings: bool,
}

/// The whole manifest, rows in grid order.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    pub rows: Vec<ManifestRow>,
}

/// SHA-256 of the world file `world` resolves to, in hex.
pub fn world_sha256(world: &str) -> Result<String> {
    let path = World::resolve(world)?;
    let bytes = std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    Ok(format!("{:x}", Sha256::digest(&bytes)))
}

/// Joins overrides for a `grid` or `sets` column, refusing one that holds the separator.
pub fn join_sets(sets: &[String]) -> Result<String> {
    if let Some(s) = sets.iter().find(|s| s.contains(SEP.trim())) {
        bail!("override `{s}`: a sweep written for Slurm cannot carry `|` in an override");
    }
    Ok(sets.join(SEP))
}

fn split_sets(s: &str) -> Vec<String> {
    if s.is_empty() {
        return Vec::new();
    }
    s.split(SEP).map(str::to_string).collect()
}

impl ManifestRow {
    pub fn grid(&self) -> Vec<String> {
        split_sets(&self.grid)
    }

    pub fn sets(&self) -> Vec<String> {
        split_sets(&self.sets)
    }

    pub fn variant(&self) -> Option<String> {
        (!self.variant.is_empty()).then(|| self.variant.clone())
    }

    /// The command line's knobs the point runs with.
    pub fn knobs(&self, file: &Path) -> Result<Knobs> {
        let sensing = if self.sensing.is_empty() {
            None
        } else {
            Some(
                <Sensing as clap::ValueEnum>::from_str(&self.sensing, false).map_err(|e| {
                    anyhow::anyhow!(
                        "{}: point {}: sensing `{}`: {e}",
                        file.display(),
                        self.point,
                        self.sensing
                    )
                })?,
            )
        };
        Ok(Knobs {
            duration_s: self.duration_s,
            sensing,
            control_period_s: self.control_period_s,
            no_coulomb: self.no_coulomb,
            perfect_model: self.perfect_model,
            allow_saturation: self.allow_saturation,
        })
    }
}

/// `--sensing`'s value as the command line spells it (empty: none given).
pub fn sensing_name(knobs: &Knobs) -> String {
    knobs
        .sensing
        .and_then(|s| clap::ValueEnum::to_possible_value(&s))
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

impl Manifest {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let mut r = csv::Reader::from_path(path)
            .with_context(|| format!("{}: cannot read the manifest", path.display()))?;
        let rows = r
            .deserialize()
            .collect::<Result<Vec<ManifestRow>, _>>()
            .with_context(|| format!("{}: not a manifest written by `sweep --slurm` (rewrite it with the same command)", path.display()))?;
        if rows.is_empty() {
            bail!("{}: the manifest has no points", path.display());
        }
        if rows.iter().enumerate().any(|(i, r)| r.point != i) {
            bail!("{}: the points are not numbered 0, 1, 2, … in order (rewrite it with `sweep --slurm`)", path.display());
        }
        Ok(Self { rows })
    }

    /// Writes `path` (through `PATH.tmp`).
    pub fn write(&self, path: &Path) -> Result<()> {
        let tmp = ddarm::output::tmp_path(path);
        let mut w = csv::Writer::from_path(&tmp)
            .with_context(|| format!("{}: cannot write", tmp.display()))?;
        for r in &self.rows {
            w.serialize(r)
                .with_context(|| format!("{}: cannot write", tmp.display()))?;
        }
        w.flush()
            .with_context(|| format!("{}: cannot write", tmp.display()))?;
        drop(w);
        std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot write", path.display()))
    }

    /// The number of array tasks.
    pub fn tasks(&self) -> usize {
        self.rows.iter().map(|r| r.task + 1).max().unwrap_or(0)
    }

    /// Refuses a manifest this binary cannot run faithfully: its world file has changed since
    /// the sweep was planned, or this binary is built from another commit.
    pub fn check_matches(&self, path: &Path) -> Result<()> {
        let first = &self.rows[0];
        let now = world_sha256(&first.world)?;
        if now != first.world_sha256 {
            bail!(
                "{}: the world `{}` has changed since this sweep was planned (sha256 {} in the manifest, {} now): its points would not match the rows already written; restore the world file, or plan a new sweep into a fresh folder with `sweep --slurm`",
                path.display(), first.world, first.world_sha256, now
            );
        }
        if first.commit != BUILD_COMMIT {
            bail!(
                "{}: the sweep was planned by ddarm built from commit {}, but this binary is built from {}: build ddarm at {} (git checkout {} && cargo build), or plan a new sweep into a fresh folder",
                path.display(), first.commit, BUILD_COMMIT, first.commit, first.commit
            );
        }
        Ok(())
    }
}
