//! The one path from a world (a name in `worlds/` or a file) plus overrides to its cases, their
//! checked configurations, and simulated runs with their outputs. Every command and every test
//! goes through here:
//!
//! ```text
//! world file + --set + knobs ─▶ Experiment { cases: [Case { cfg, .. }] }   (input)
//! Case.cfg ─▶ simulate / simulate_streamed ─▶ RunOutput (+ theory)         (sim, analysis)
//!                              └──▶ Stream (.rrd file, live viewer)        (output)
//! ```

use crate::analysis::theory::add_theory;
use crate::channels::{self, SceneFrame, Trace};
use crate::input::{World, WorldError};
use crate::outcome::RunOutput;
use crate::output::stream::{Stream, LIVE_EVERY_NS};
use crate::output::RecordError;
use crate::output::RunRecording;
use crate::params::{Knobs, RunConfig, Sensing};
use crate::sim::{SimError, Simulation};
use controllers::Law;
use std::path::{Path, PathBuf};

/// The names of a world's `[[case]]`s, in order.
fn case_names(worlds: &[World]) -> Vec<String> {
    worlds
        .iter()
        .filter_map(|w| w.case.as_ref().map(|c| c.name.clone()))
        .collect()
}

/// A case name the world at `path` does not have: the error lists the ones it has.
fn unknown_case(path: &Path, case: &str, names: &[String]) -> WorldError {
    WorldError::Invalid {
        file: path.display().to_string(),
        key: "case".into(),
        problem: if names.is_empty() {
            format!("no case `{case}`: the world has no [[case]]; name the world alone")
        } else {
            format!("no case `{case}`; its cases: {}", names.join(", "))
        },
    }
}

/// One run of a world: a case of it (or the world itself), checked.
#[derive(Clone, Debug)]
pub struct Case {
    /// The case's name (`None` for a world without cases).
    pub name: Option<String>,
    /// One line: what the case shows.
    pub description: String,
    /// The world file as read, with the case's and the user's overrides applied.
    pub world: World,
    /// The checked run configuration.
    pub cfg: RunConfig,
}

impl Case {
    /// The fault the world file says this case shows on purpose (`expect_fault`), if any.
    pub fn expected_fault(&self) -> Option<&crate::input::file::ExpectedFault> {
        self.world
            .case
            .as_ref()
            .and_then(|c| c.expect_fault.as_ref())
    }

    /// Whether `out` ended as the case expects: with its expected fault, in its window, or with
    /// no fault where none is expected. Else the reason, in words.
    pub fn check_fault(&self, out: &RunOutput) -> Result<(), String> {
        match (self.expected_fault(), &out.fault) {
            (None, None) => Ok(()),
            (Some(e), Some(f)) if e.matches(f) => Ok(()),
            (Some(e), Some(f)) => Err(format!("{f}; the case expects {e} (expect_fault)")),
            (Some(e), None) => Err(format!(
                "ran to its end without the fault the case expects: {e} (expect_fault)"
            )),
            (None, Some(f)) => Err(f.to_string()),
        }
    }

    fn new(world: World, knobs: &Knobs) -> Result<Self, WorldError> {
        let cfg = world.config(knobs)?;
        // The controller's own checks, at load time and naming the file: a setting that would
        // act on nothing on this arm, or an impossible one, is refused before anything runs.
        if let Err(controllers::ControllerError::Invalid {
            field,
            requirement,
            value,
        }) = crate::sim::ArmControl::new(&cfg)
        {
            return Err(world.invalid(field, format!("must be {requirement} (got {value})")));
        }
        let (name, description) = match &world.case {
            Some(c) => (Some(c.name.clone()), c.description.clone()),
            None => (None, String::new()),
        };
        Ok(Case {
            name,
            description,
            world,
            cfg,
        })
    }

    /// The prefix of its entity paths in a recording: `NAME/`, or nothing.
    pub fn prefix(&self) -> String {
        self.name
            .as_ref()
            .map(|c| format!("{c}/"))
            .unwrap_or_default()
    }

    /// `world` or `world/case`, for messages.
    pub fn label(&self) -> String {
        match &self.name {
            Some(c) => format!("{}/{c}", self.cfg.name),
            None => self.cfg.name.clone(),
        }
    }

    /// Simulates it (with the theory channels added).
    pub fn simulate(&self) -> Result<RunOutput, SimError> {
        simulate(&self.cfg, |_| {})
    }
}

/// A world's runs, checked before any of them runs.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// The world's name (its file's stem).
    pub name: String,
    /// The world file.
    pub path: PathBuf,
    /// The world's one-line description.
    pub description: String,
    /// Its runs: one, or one per case.
    pub cases: Vec<Case>,
}

impl Experiment {
    /// Every case of the world `name_or_path` (a world with no `[[case]]` is one case), each
    /// with its own overrides, then `sets`, then `knobs`.
    pub fn open(name_or_path: &str, sets: &[String], knobs: &Knobs) -> Result<Self, WorldError> {
        Self::open_where(name_or_path, sets, knobs, |_| true)
    }

    /// The cases of the world whose names `keep` accepts (a world without cases is kept), each
    /// checked; the others are neither checked nor run, so overrides meant for some cases need
    /// not fit the rest.
    pub fn open_where(
        name_or_path: &str,
        sets: &[String],
        knobs: &Knobs,
        keep: impl Fn(&str) -> bool,
    ) -> Result<Self, WorldError> {
        let path = World::resolve(name_or_path)?;
        let cases = World::load_cases(&path, sets)?
            .into_iter()
            .filter(|w| w.case.as_ref().is_none_or(|c| keep(&c.name)))
            .map(|w| Case::new(w, knobs))
            .collect::<Result<Vec<_>, _>>()?;
        let (name, description) = match cases.first() {
            Some(c) => (c.world.name.clone(), c.world.spec.description.clone()),
            None => (String::new(), String::new()),
        };
        Ok(Experiment {
            name,
            path,
            description,
            cases,
        })
    }

    /// The cases named in `only` (`--case NAME[,NAME…]`), in the world's order; all of them
    /// when `only` is empty. A name the world does not have is an error that lists its cases.
    pub fn open_cases(
        name_or_path: &str,
        sets: &[String],
        knobs: &Knobs,
        only: &[String],
    ) -> Result<Self, WorldError> {
        if only.is_empty() {
            return Self::open(name_or_path, sets, knobs);
        }
        let path = World::resolve(name_or_path)?;
        let names = case_names(&World::load_cases(&path, sets)?);
        if let Some(bad) = only.iter().find(|c| !names.contains(c)) {
            return Err(unknown_case(&path, bad, &names));
        }
        Self::open_where(name_or_path, sets, knobs, |c| only.iter().any(|o| o == c))
    }

    /// The names of the world's `[[case]]`s, in order (none for a world without cases).
    pub fn case_names(name_or_path: &str) -> Result<Vec<String>, WorldError> {
        let path = World::resolve(name_or_path)?;
        Ok(case_names(&World::load_cases(&path, &[])?))
    }

    /// The first case only (what the benchmark and a sweep measure).
    pub fn first(name_or_path: &str, sets: &[String], knobs: &Knobs) -> Result<Case, WorldError> {
        let path = World::resolve(name_or_path)?;
        let world = World::load_cases(&path, sets)?
            .into_iter()
            .next()
            .ok_or_else(|| WorldError::Parse {
                file: path.display().to_string(),
                message: "the world has no runs".into(),
            })?;
        Case::new(world, knobs)
    }

    /// The case named `case` of the world `name_or_path`; an error naming the world's cases if
    /// it has none of that name.
    pub fn named_case(
        name_or_path: &str,
        case: &str,
        sets: &[String],
        knobs: &Knobs,
    ) -> Result<Case, WorldError> {
        let path = World::resolve(name_or_path)?;
        let worlds = World::load_cases(&path, sets)?;
        let names = case_names(&worlds);
        match worlds
            .into_iter()
            .find(|w| w.case.as_ref().is_some_and(|c| c.name == case))
        {
            Some(w) => Case::new(w, knobs),
            None => Err(unknown_case(&path, case, &names)),
        }
    }

    /// The world file at `path` itself, its `[[case]]` tables not applied (the identification
    /// and the single-run tests rewrite it with their own overrides).
    pub fn base(path: &Path, sets: &[String], knobs: &Knobs) -> Result<Case, WorldError> {
        Case::new(World::load(path, sets)?, knobs)
    }

    /// The entity-path prefix of each case.
    pub fn prefixes(&self) -> Vec<String> {
        self.cases.iter().map(Case::prefix).collect()
    }

    /// The configurations of the cases.
    pub fn configs(&self) -> Vec<RunConfig> {
        self.cases.iter().map(|c| c.cfg.clone()).collect()
    }

    /// Simulates every case, no recording.
    pub fn simulate(&self) -> Result<Vec<RunOutput>, SimError> {
        self.cases.iter().map(Case::simulate).collect()
    }
}

/// Why a run could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The simulation refused or failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The recording could not be written.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// Runs `cfg` to the end, calling `progress(t_ns)` now and then (about 200 times).
pub fn simulate(cfg: &RunConfig, mut progress: impl FnMut(u64)) -> Result<RunOutput, SimError> {
    let every = (cfg.duration_ns / cfg.physics_step_ns / 200).max(1);
    simulate_with(cfg, every, |sim| progress(sim.t_ns()))
}

/// As [`simulate`], handing the running simulation to `progress` every `every` physics steps
/// (the live stream reads what has been recorded so far); the theory channels are added at
/// the end.
pub fn simulate_with(
    cfg: &RunConfig,
    every: u64,
    progress: impl FnMut(&Simulation),
) -> Result<RunOutput, SimError> {
    let sim = Simulation::new(cfg)?;
    let mut out = sim.run(every, progress);
    add_theory(cfg, &mut out.trace);
    Ok(out)
}

/// Runs `cfg` as one run's part (under `prefix`) of every stream in `streams`, pushing to them
/// as it goes; `progress(t_ns)` is called on the way.
pub fn simulate_streamed(
    cfg: &RunConfig,
    prefix: &str,
    streams: &mut [&mut Stream],
    mut progress: impl FnMut(u64),
) -> Result<RunOutput, RunError> {
    let names = Trace::new(channel_layout(cfg));
    let set_up = recording(cfg, prefix, &names, &[]);
    for s in streams.iter_mut() {
        s.begin_run(&set_up)?;
    }
    let period = streams
        .iter()
        .map(|s| s.every_ns())
        .min()
        .unwrap_or(LIVE_EVERY_NS);
    let every = (period / cfg.physics_step_ns).max(1);
    let mut failed = None;
    let out = simulate_with(cfg, every, |sim| {
        progress(sim.t_ns());
        let Some((trace, scene)) = sim.recorded() else {
            return;
        };
        for s in streams.iter_mut() {
            if failed.is_none() {
                failed = s.push(sim.t_ns(), sim.end_ns(), trace, scene).err();
            }
        }
    })?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    let run = recording(cfg, prefix, &out.trace, &out.scene);
    for s in streams.iter_mut() {
        s.end_run(&run)?;
    }
    Ok(out)
}

/// Every channel a run of `cfg` records, in order, before it runs (for a stream's layout):
/// the simulation's own and the theory added after the run.
pub fn channel_layout(cfg: &RunConfig) -> Vec<String> {
    let layout = channels::Layout::of(cfg);
    let mut names = channels::recorded_as(&layout);
    if matches!(cfg.controller.law, Law::Joint(_)) {
        names.push(channels::THEORY_Q2_RAD.into());
    }
    if crate::analysis::theory::free_space(cfg) {
        let columns = channels::THEORY_TIP_POS_M.columns(layout.spatial);
        names.extend(columns.into_iter().map(String::from));
    }
    if crate::analysis::energy::applies(cfg) {
        names.push(channels::THEORY_ENERGY_J.into());
        names.push(channels::MEASURED_ENERGY_J.into());
    }
    names
}

/// The channel names of runs not yet made, as empty traces for [`layout`].
pub fn layout_traces(cfgs: &[RunConfig]) -> Vec<Trace> {
    cfgs.iter().map(|c| Trace::new(channel_layout(c))).collect()
}

/// The recording layout of runs not yet made: each run's environment and (empty) trace under
/// its prefix, for a stream's blueprint.
pub fn layout<'a>(
    cfgs: &'a [RunConfig],
    traces: &'a [Trace],
    prefixes: &[String],
) -> Vec<RunRecording<'a>> {
    cfgs.iter()
        .zip(traces)
        .zip(prefixes)
        .map(|((cfg, trace), prefix)| recording(cfg, prefix, trace, &[]))
        .collect()
}

/// One run's part of a recording: under `prefix`, with its provenance as the run's
/// recording property, and its views labelled when it is a reference run.
pub fn recording<'a>(
    cfg: &'a RunConfig,
    prefix: &str,
    trace: &'a Trace,
    scene: &'a [SceneFrame],
) -> RunRecording<'a> {
    RunRecording {
        prefix: prefix.to_string(),
        env: &cfg.env,
        trace,
        scene,
        plots: Vec::new(),
        properties: cfg.provenance_fields(),
        label: match cfg.sensing {
            Sensing::Encoders => None,
            Sensing::Reference => {
                Some("REFERENCE sensing: the plant's true state, not the encoders".to_string())
            }
            Sensing::ForceSensor => {
                Some("FORCE SENSOR: the true tip force as F̂ (a bound)".to_string())
            }
        },
    }
}

/// A run as a user's: its recording streamed to `rrd` (application `app`) while it
/// simulates. Returns the output and the seconds spent finishing the file after the last step.
pub fn recorded_run(cfg: &RunConfig, rrd: &Path, app: &str) -> Result<(RunOutput, f64), RunError> {
    let cfgs = std::slice::from_ref(cfg);
    let traces = layout_traces(cfgs);
    let layout = layout(cfgs, &traces, &[String::new()]);
    let mut file = Stream::to_file(rrd, app, &cfg.description, &layout)?;
    let out = simulate_streamed(cfg, "", &mut [&mut file], |_| {})?;
    let tw = std::time::Instant::now();
    file.finish()?;
    Ok((out, tw.elapsed().as_secs_f64()))
}

/// The bare-physics replay of a full run of `cfg` (see [`Simulation::replay`]): its wall time.
pub fn bare_physics(cfg: &RunConfig, full_run: &Trace) -> Result<std::time::Duration, SimError> {
    Ok(Simulation::replay(cfg, full_run)?.run_bare())
}
