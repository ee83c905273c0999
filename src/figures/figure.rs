//! What every figure shares: the figure and its checks against theory ([`Figure`],
//! [`Check`]), the error, the runs a figure draws from, and small helpers.

use crate::channels::Trace;
use crate::experiment::Experiment;
use crate::outcome::RunOutput;
use crate::output::plot;
use crate::params::{Knobs, RunConfig};
use controllers::Law;
use std::path::{Path, PathBuf};

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// A world behind the figure is wrong.
    #[error(transparent)]
    World(#[from] crate::input::WorldError),
    /// A run behind the figure failed.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// The PNG could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// The identification behind the figure failed.
    #[error(transparent)]
    Identify(#[from] crate::identification::IdentifyError),
    /// The detection study behind the figure failed.
    #[error(transparent)]
    Study(#[from] crate::detection_study::StudyError),
    /// The runs did not give what the figure needs.
    #[error("{figure}: {problem}")]
    Data {
        /// The figure's file name.
        figure: &'static str,
        /// What is missing.
        problem: String,
    },
    /// `--only` or `--case` names something there is not.
    #[error("{0}")]
    Select(String),
    /// The figures' folder cannot be made.
    #[error("{path}: cannot create the figures folder: {source}")]
    Dir {
        /// The folder.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// One written figure and what it shows against theory, in words.
pub struct Figure {
    /// The PNG written.
    pub file: PathBuf,
    /// Its title.
    pub title: String,
    /// What it shows, a line each.
    pub notes: Vec<String>,
    /// The figure's comparisons with its theory that must hold, each with its tolerance.
    /// (Figs. 6, 8 and 13 show the paper chain's known departures from theory instead; those
    /// are pinned by tests/link2_step.rs, tests/damped_oscillation.rs and tests/collision.rs.)
    pub checks: Vec<Check>,
}

/// A figure's number against its theory: it holds when |simulated − theory| ≤ tolerance.
#[derive(Clone, Debug)]
pub struct Check {
    /// The compared quantity, in words.
    pub what: String,
    /// The simulation's value.
    pub simulated: f64,
    /// The theory's value.
    pub theory: f64,
    /// The largest allowed difference.
    pub tolerance: f64,
    /// What sets the tolerance.
    pub why: &'static str,
}

impl Check {
    /// |simulated − theory| ≤ tolerance.
    pub fn holds(&self) -> bool {
        (self.simulated - self.theory).abs() <= self.tolerance
    }
}

/// Where the figures go and which cases of their worlds are drawn (`figures --case`).
#[derive(Clone, Copy, Debug)]
pub struct Drawing<'a> {
    /// The folder the PNGs are written into.
    pub dir: &'a Path,
    /// The cases to run (`--case NAME[,NAME…]`); empty: every case of each world.
    pub cases: &'a [String],
}

impl Drawing<'_> {
    /// Whether the case `name` is run.
    pub fn keeps(&self, name: &str) -> bool {
        self.cases.is_empty() || self.cases.iter().any(|c| c == name)
    }
}

pub(crate) struct Run {
    pub(crate) case: Option<String>,
    pub(crate) cfg: RunConfig,
    pub(crate) out: RunOutput,
}

/// The cases of the world `name` that `d` keeps, each simulated; an error naming `figure` when
/// `--case` leaves none.
pub(crate) fn run_world(
    d: &Drawing<'_>,
    name: &str,
    figure: &'static str,
) -> Result<Vec<Run>, FigureError> {
    run_world_with(d, name, figure, &Knobs::default())
}

/// [`run_world`] with command-line knobs.
pub(crate) fn run_world_with(
    d: &Drawing<'_>,
    name: &str,
    figure: &'static str,
    knobs: &Knobs,
) -> Result<Vec<Run>, FigureError> {
    let exp = Experiment::open_where(name, &[], knobs, |c| d.keeps(c))?;
    if exp.cases.is_empty() {
        return Err(FigureError::Data {
            figure,
            problem: format!(
                "--case {} leaves none of the world `{name}`'s cases ({})",
                d.cases.join(","),
                Experiment::case_names(name)?.join(", ")
            ),
        });
    }
    let mut runs = Vec::new();
    for case in exp.cases {
        let out = case.simulate()?;
        runs.push(Run {
            case: case.name,
            cfg: case.cfg,
            out,
        });
    }
    Ok(runs)
}

/// The first kept run of a world with the Cartesian law, and its target impedance.
pub(crate) fn cartesian_run(
    d: &Drawing<'_>,
    world: &str,
    figure: &'static str,
) -> Result<(Run, controllers::impedance::CartesianTarget), FigureError> {
    let r = run_world(d, world, figure)?
        .into_iter()
        .next()
        .ok_or_else(|| missing(figure, "run"))?;
    let Law::Cartesian(target) = r.cfg.controller.law else {
        return Err(missing(figure, "Cartesian law"));
    };
    Ok((r, target))
}

/// The run of the case `name` among `runs`; an error saying the figure needs it when it was not
/// run (left out by `--case`).
pub(crate) fn find_case<'a>(
    runs: &'a [Run],
    name: &str,
    figure: &'static str,
) -> Result<&'a Run, FigureError> {
    runs.iter()
        .find(|r| r.case.as_deref() == Some(name))
        .ok_or_else(|| FigureError::Data {
            figure,
            problem: format!(
                "needs the case `{name}`, which was not run (name it in --case, or leave --case out)"
            ),
        })
}

pub(crate) fn missing(figure: &'static str, what: &str) -> FigureError {
    FigureError::Data {
        figure,
        problem: format!("the run recorded no {what}"),
    }
}

pub(crate) fn ch<'a>(
    tr: &'a Trace,
    name: &str,
    figure: &'static str,
) -> Result<&'a [f64], FigureError> {
    tr.channel(name).ok_or_else(|| missing(figure, name))
}

pub(crate) fn xy(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

pub(crate) fn rms(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt()
}

/// The overrides the case `name` of the world file at `path` runs with: the limit figures take
/// each chain from the world's own cases, so that they draw what the worlds run.
pub(crate) fn case_sets(
    path: &Path,
    name: &str,
    figure: &'static str,
) -> Result<Vec<String>, FigureError> {
    crate::input::World::load_cases(path, &[])?
        .into_iter()
        .find_map(|w| w.case.filter(|c| c.name == name).map(|c| c.set))
        .ok_or_else(|| FigureError::Data {
            figure,
            problem: format!("{}: the world has no case `{name}`", path.display()),
        })
}

/// A chain's overrides with the true tip force fed to its force law: the limit figures' bound.
pub(crate) fn with_force_sensor(sets: &[String]) -> Vec<String> {
    let mut out = sets.to_vec();
    out.push("controller.sensing='force-sensor'".into());
    out
}

/// The limit figures' parallel sweep (rayon): each job's overrides run on the world file at
/// `path` itself (its `[[case]]`s not applied), and each run handed to `f` with its job.
pub(crate) fn sweep_base<J: Sync, R: Send>(
    path: &Path,
    jobs: &[J],
    sets: impl Fn(&J) -> &[String] + Sync,
    f: impl Fn(&J, &crate::experiment::Case, RunOutput) -> R + Sync,
) -> Result<Vec<R>, FigureError> {
    use rayon::prelude::*;
    jobs.par_iter()
        .map(|j| {
            let case = Experiment::base(path, sets(j), &Knobs::default())?;
            let out = case.simulate()?;
            Ok(f(j, &case, out))
        })
        .collect()
}
