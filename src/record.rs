//! Output: the rerun recording (`.rrd`, rerun 0.36.3 SDK) and the CSV of scalar channels.
//!
//! Scalars go out batched, one `send_columns` per entity path on the `sim_time` timeline
//! (integer nanoseconds, shown as seconds). Vector channels (`plant/tip/pos_m` = [y, z], …) are
//! one entity with two scalars, named `y` and `z`. The 3D scene (`world/…`) is one row per
//! frame at the scene period, also sent as columns: the links, the virtual equilibrium X0, the
//! tip, and the true
//! (`world/force/true`) and estimated (`world/force/estimated`) external force as arrows at the
//! tip, 1 N drawn as [`ARROW_M_PER_N`] m.
//!
//! A recording is written to `PATH.tmp` and renamed to `PATH` only once complete, so a failed
//! run never leaves a half-written recording under the final name.

use crate::config::Environment;
use crate::trace::{SceneFrame, Trace};
use std::io::Write;
use std::path::{Path, PathBuf};

pub const ARROW_M_PER_N: f64 = 0.02;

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

/// The rerun application id of a world's recordings, `ddarm-WORLD`. The viewer keeps the layout
/// a user arranged per application id, so each world gets its own: one world's layout never
/// replaces another's default blueprint.
pub fn application_id(world: &str) -> rerun::ApplicationId {
    // `try_new` refuses only an empty id (other characters are mapped), never this one.
    rerun::ApplicationId::try_new(format!("ddarm-{world}")).unwrap_or_else(|_| "ddarm".into())
}

/// `PATH.tmp`: where a recording or CSV is written until it is complete.
pub(crate) fn tmp_path(path: &Path) -> PathBuf {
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

/// Entity path and component names of the trace's channels, grouped.
fn groups(trace: &Trace) -> Vec<(String, Vec<usize>)> {
    let mut out: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, n) in trace.names.iter().enumerate() {
        let entity = n.split(':').next().unwrap_or(n).to_string();
        match out.last_mut() {
            Some((e, idx)) if *e == entity => idx.push(i),
            _ => out.push((entity, vec![i])),
        }
    }
    out
}

fn v3(p: [f64; 2]) -> [f32; 3] {
    [0.0, p[0] as f32, p[1] as f32]
}

/// One run's part of a recording: its entity paths start with `prefix` (empty, or a case
/// name and `/`).
pub struct RunRecording<'a> {
    pub prefix: String,
    pub env: &'a Environment,
    pub trace: &'a Trace,
    pub scene: &'a [SceneFrame],
    /// Static 2D plots (a fit's data points and its line), logged under the prefix.
    pub plots: Vec<Plot2D>,
}

/// Points and a line on one 2D entity (e.g. `identify/fit`).
#[derive(Clone)]
pub struct Plot2D {
    pub entity: String,
    pub points: Vec<[f32; 2]>,
    pub line: Vec<[f32; 2]>,
}

/// The recording stream's builder for world (or command) `app`: its application id, its name
/// and the default blueprint for the runs of `layout` (whose data may still be empty).
pub fn builder(app: &str, layout: &[RunRecording<'_>]) -> rerun::RecordingStreamBuilder {
    rerun::RecordingStreamBuilder::new(application_id(app))
        .recording_name(app.to_string())
        .with_default_blueprint(blueprint(layout))
}

/// Writes the recording of one or more finished runs (cases side by side): the same writer as a
/// run streamed while it simulates ([`crate::stream::Stream`]), fed each run whole.
pub fn write_rrd(
    path: &Path,
    app: &str,
    description: &str,
    runs: &[RunRecording<'_>],
) -> Result<(), RecordError> {
    start_rrd(path, app, description, runs)?.finish()
}

/// [`write_rrd`] without the wait: the runs are handed to the writer thread, which writes and
/// closes the file in the background; [`crate::stream::Stream::finish`] waits for it and
/// renames the file into place.
pub fn start_rrd(
    path: &Path,
    app: &str,
    description: &str,
    runs: &[RunRecording<'_>],
) -> Result<crate::stream::Stream, RecordError> {
    let mut file = crate::stream::Stream::to_file(path, app, description, runs)?;
    for run in runs {
        file.begin_run(&run.prefix, run.env, &run.trace.names)?;
        file.end_run(run)?;
    }
    file.close();
    Ok(file)
}

/// Writes the scalar channels as one CSV, time first (`time_s`).
pub fn write_csv(path: &Path, trace: &Trace) -> Result<(), RecordError> {
    let tmp = tmp_path(path);
    let io = |source| RecordError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(&tmp).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    let write = |w: &mut std::io::BufWriter<std::fs::File>| -> std::io::Result<()> {
        write!(w, "time_s")?;
        for n in &trace.names {
            write!(w, ",{n}")?;
        }
        writeln!(w)?;
        for row in 0..trace.len() {
            write!(w, "{:.9}", trace.time_ns[row] as f64 * 1e-9)?;
            for col in &trace.data {
                write!(w, ",{}", col[row])?;
            }
            writeln!(w)?;
        }
        w.flush()
    };
    if let Err(e) = write(&mut w) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    drop(w);
    std::fs::rename(&tmp, path).map_err(io)
}

/// The layout a user sees on opening the recording, per run (side by side for cases): the 3D
/// scene, and time series grouped as a controls engineer reads them — true vs estimated
/// external force, commanded vs applied torque, tip vs X0, estimated vs true joint velocity and
/// acceleration (and the pendulum, the ideal step response, where there are).
fn blueprint(runs: &[RunRecording<'_>]) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TimeSeriesView, Vertical,
    };
    let columns: Vec<ContainerLike> = runs
        .iter()
        .map(|run| {
            let p = |s: &str| format!("/{}{s}", run.prefix);
            let has = |c: &str| run.trace.names.iter().any(|n| n.starts_with(c));
            let series = |title: &str, paths: &[String]| -> ContainerLike {
                TimeSeriesView::new(title)
                    .with_origin("/")
                    .with_contents(paths.iter().map(|s| format!("+ {s}")))
                    .into()
            };
            let joints: Vec<u32> = if has("plant/joint3") {
                vec![2, 3]
            } else {
                vec![2]
            };
            let per_joint = |a: &str, b: &str| -> Vec<String> {
                joints
                    .iter()
                    .flat_map(|j| {
                        [
                            p(&format!("{a}/joint{j}/{b}")),
                            p(&format!("plant/joint{j}/{b}")),
                        ]
                    })
                    .collect()
            };
            let mut views = vec![
                series(
                    "external force: true vs estimated (N)",
                    &[p("plant/external/force_n"), p("estimate/external/force_n")],
                ),
                series(
                    "torque: commanded vs applied (N·m)",
                    &joints
                        .iter()
                        .flat_map(|j| {
                            [
                                p(&format!("control/joint{j}/tau_cmd_nm")),
                                p(&format!("plant/joint{j}/tau_applied_nm")),
                            ]
                        })
                        .collect::<Vec<_>>(),
                ),
                series("tip vs X0 (m)", &[p("plant/tip/pos_m"), p("control/x0_m")]),
                series(
                    "joint velocity: estimated vs true (rad/s)",
                    &per_joint("estimate", "qd_rad_s"),
                ),
                series(
                    "joint acceleration: estimated vs true (rad/s²)",
                    &per_joint("estimate", "qdd_rad_s2"),
                ),
            ];
            if has("plant/pendulum") {
                views.push(series(
                    "pendulum angle (rad)",
                    &[p("plant/pendulum/angle_rad")],
                ));
            }
            for plot in &run.plots {
                views.push(
                    rerun::blueprint::Spatial2DView::new(plot.entity.as_str())
                        .with_origin(p(&plot.entity))
                        .into(),
                );
            }
            if has("theory/joint2") {
                views.push(series(
                    "joint 2: simulated vs ideal (rad)",
                    &[p("plant/joint2/q_rad"), p("theory/joint2/q_rad")],
                ));
            }
            let title = if run.prefix.is_empty() {
                "arm".to_string()
            } else {
                run.prefix.trim_end_matches('/').to_string()
            };
            Vertical::new([
                Spatial3DView::new(format!("{title}: 3D"))
                    .with_origin(p("world"))
                    .into(),
                Grid::new(views).with_grid_columns(2).into(),
            ])
            .with_row_shares([0.45, 0.55])
            .into()
        })
        .collect();
    Blueprint::new(Horizontal::new(columns)).with_auto_views(false)
}

/// What a run's part of the recording holds before any data: the view coordinates, the
/// environment, the scene's styles, and the names of two-component series.
pub fn log_setup(
    rec: &rerun::RecordingStream,
    prefix: &str,
    env: &Environment,
    names: &[String],
) -> Result<(), rerun::RecordingStreamError> {
    let e = |path: &str| format!("{prefix}{path}");
    rec.log_static(e("world"), &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    if let Some(s) = env.surface {
        rec.log_static(
            e("world/surface"),
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [[0.0, s.y_m as f32, (s.height_m - 0.025) as f32]],
                [[0.1, (0.5 * s.length_m) as f32, 0.025]],
            )
            .with_colors([rerun::Color::from_rgb(120, 100, 80)]),
        )?;
        if let Some(o) = env.obstacle {
            let arc: Vec<[f32; 3]> = (0..=48)
                .map(|i| {
                    let a = std::f64::consts::PI * f64::from(i) / 48.0;
                    v3([
                        o.y_m + o.radius_m * a.cos(),
                        s.height_m + o.radius_m * a.sin(),
                    ])
                })
                .collect();
            rec.log_static(
                e("world/obstacle"),
                &rerun::LineStrips3D::new([arc]).with_radii([0.004]),
            )?;
        }
    }
    for entity in names.iter().filter_map(|n| n.strip_suffix(":y")) {
        rec.log_static(e(entity), &rerun::SeriesLines::new().with_names(["y", "z"]))?;
    }
    log_static_styles(rec, prefix, env)
}

/// Rows `rows` of the scalar channels for which `keep(name)` holds, batched: one
/// `send_columns` per entity path on `sim_time`.
pub fn log_scalars(
    rec: &rerun::RecordingStream,
    prefix: &str,
    trace: &Trace,
    rows: std::ops::Range<usize>,
    keep: impl Fn(&str) -> bool,
) -> Result<(), rerun::RecordingStreamError> {
    if rows.is_empty() {
        return Ok(());
    }
    let times = &trace.time_ns[rows.clone()];
    for (entity, idx) in groups(trace) {
        if !keep(&entity) {
            continue;
        }
        let k = idx.len();
        let mut values = Vec::with_capacity(k * times.len());
        for row in rows.clone() {
            for &i in &idx {
                values.push(trace.data[i][row]);
            }
        }
        let time = rerun::TimeColumn::new_duration_nanos("sim_time", times.iter().copied());
        let cols = rerun::Scalars::new(values).columns(std::iter::repeat_n(k, times.len()))?;
        rec.send_columns(format!("{prefix}{entity}"), [time], cols)?;
    }
    Ok(())
}

/// What a run's part logs once the run is over, owned (for the recording's writer thread):
/// its static 2D plots and the whole paths drawn in the scene.
pub struct Finish {
    prefix: String,
    plots: Vec<Plot2D>,
    /// (entity, points, colour) of each whole path.
    paths: Vec<(&'static str, Vec<[f32; 3]>, rerun::Color)>,
}

/// The whole-run part of `run`: its plots, and the true tip's path and the one recovered from
/// the force estimate (29)–(31), every tenth row.
pub fn finish_of(run: &RunRecording<'_>) -> Finish {
    let trace = run.trace;
    let mut paths = Vec::new();
    for (entity, channel, color) in [
        (
            "world/path/true_tip",
            "plant/tip/pos_m",
            rerun::Color::from_rgb(230, 80, 60),
        ),
        (
            "world/path/recovered",
            "estimate/surface/path_m",
            rerun::Color::from_rgb(70, 140, 240),
        ),
    ] {
        if let (Some(y), Some(z)) = (
            trace.channel(&format!("{channel}:y")),
            trace.channel(&format!("{channel}:z")),
        ) {
            let strip: Vec<[f32; 3]> = y
                .iter()
                .zip(z)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .step_by(10)
                .map(|(a, b)| v3([*a, *b]))
                .collect();
            if strip.len() > 1 {
                paths.push((entity, strip, color));
            }
        }
    }
    Finish {
        prefix: run.prefix.clone(),
        plots: run.plots.clone(),
        paths,
    }
}

/// Logs what [`finish_of`] gathered.
pub fn log_finish(
    rec: &rerun::RecordingStream,
    f: &Finish,
) -> Result<(), rerun::RecordingStreamError> {
    let e = |path: &str| format!("{}{path}", f.prefix);
    for p in &f.plots {
        rec.log_static(
            e(&format!("{}/points", p.entity)),
            &rerun::Points2D::new(p.points.iter().copied()).with_radii([0.002]),
        )?;
        rec.log_static(
            e(&format!("{}/line", p.entity)),
            &rerun::LineStrips2D::new([p.line.clone()]),
        )?;
    }
    for (entity, strip, color) in &f.paths {
        rec.log_static(
            e(entity),
            &rerun::LineStrips3D::new([strip.clone()])
                .with_radii([0.001])
                .with_colors([*color]),
        )?;
    }
    Ok(())
}

/// Radii, colours and labels of the scene's entities: static, logged once per run, so the
/// per-frame columns carry only what moves.
fn log_static_styles(
    rec: &rerun::RecordingStream,
    prefix: &str,
    env: &Environment,
) -> Result<(), rerun::RecordingStreamError> {
    let e = |path: &str| format!("{prefix}{path}");
    rec.log_static(
        e("world/arm/links"),
        &rerun::LineStrips3D::update_fields()
            .with_radii([0.006])
            .with_colors([rerun::Color::from_rgb(170, 170, 190)]),
    )?;
    rec.log_static(
        e("world/arm/joints"),
        &rerun::Points3D::update_fields().with_radii([0.012]),
    )?;
    if let Some(c) = env.contact {
        rec.log_static(
            e("world/arm/tip"),
            &rerun::Points3D::update_fields()
                .with_radii([c.tip_radius_m as f32])
                .with_colors([rerun::Color::from_unmultiplied_rgba(200, 200, 220, 160)]),
        )?;
    }
    rec.log_static(
        e("world/x0"),
        &rerun::Points3D::update_fields()
            .with_radii([0.008])
            .with_colors([rerun::Color::from_rgb(80, 200, 120)])
            .with_labels(["X0"]),
    )?;
    if let Some(pd) = env.pendulum {
        rec.log_static(
            e("world/pendulum/rod"),
            &rerun::LineStrips3D::update_fields().with_radii([0.002]),
        )?;
        rec.log_static(
            e("world/pendulum/bob"),
            &rerun::Points3D::update_fields()
                .with_radii([pd.bob_radius_m as f32])
                .with_colors([rerun::Color::from_rgb(200, 220, 60)]),
        )?;
    }
    for (name, color) in [
        ("world/force/true", rerun::Color::from_rgb(230, 80, 60)),
        (
            "world/force/estimated",
            rerun::Color::from_rgb(70, 140, 240),
        ),
    ] {
        rec.log_static(
            e(name),
            &rerun::Arrows3D::update_fields().with_colors([color]),
        )?;
    }
    Ok(())
}

/// The moving part of the 3D scene for `frames`, batched: one `send_columns` per entity, one
/// row per frame on `sim_time`. Called once for a whole run, or per slice while streaming.
pub fn log_scene(
    rec: &rerun::RecordingStream,
    prefix: &str,
    env: &Environment,
    frames: &[SceneFrame],
) -> Result<(), rerun::RecordingStreamError> {
    if frames.is_empty() {
        return Ok(());
    }
    let e = |path: &str| format!("{prefix}{path}");
    let time =
        || rerun::TimeColumn::new_duration_nanos("sim_time", frames.iter().map(|f| f.t_ns as i64));
    let strips: Vec<Vec<[f32; 3]>> = frames
        .iter()
        .map(|f| {
            let mut strip = Vec::with_capacity(f.links.len() + 1);
            if let Some(first) = f.links.first() {
                strip.push(v3(first.0));
            }
            strip.extend(f.links.iter().map(|l| v3(l.1)));
            strip
        })
        .collect();
    let lengths: Vec<usize> = strips.iter().map(Vec::len).collect();
    rec.send_columns(
        e("world/arm/joints"),
        [time()],
        rerun::Points3D::update_fields()
            .with_positions(strips.iter().flatten().copied())
            .columns(lengths)?,
    )?;
    rec.send_columns(
        e("world/arm/links"),
        [time()],
        rerun::LineStrips3D::update_fields()
            .with_strips(strips)
            .columns_of_unit_batches()?,
    )?;
    // One point per frame.
    let point_per_frame = |entity: &str, at: fn(&SceneFrame) -> [f64; 2]| {
        rec.send_columns(
            e(entity),
            [time()],
            rerun::Points3D::update_fields()
                .with_positions(frames.iter().map(|f| v3(at(f))))
                .columns_of_unit_batches()?,
        )
    };
    if env.contact.is_some() {
        point_per_frame("world/arm/tip", |f| f.tip_m)?;
    }
    point_per_frame("world/x0", |f| f.x0_m)?;
    if let Some(pd) = env.pendulum {
        let with_bob: Vec<(&SceneFrame, [f64; 2])> = frames
            .iter()
            .filter_map(|f| f.bob_m.map(|b| (f, b)))
            .collect();
        let bob_time = || {
            rerun::TimeColumn::new_duration_nanos(
                "sim_time",
                with_bob.iter().map(|(f, _)| f.t_ns as i64),
            )
        };
        rec.send_columns(
            e("world/pendulum/rod"),
            [bob_time()],
            rerun::LineStrips3D::update_fields()
                .with_strips(with_bob.iter().map(|(_, b)| [v3(pd.pivot_m), v3(*b)]))
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            e("world/pendulum/bob"),
            [bob_time()],
            rerun::Points3D::update_fields()
                .with_positions(with_bob.iter().map(|(_, b)| v3(*b)))
                .columns_of_unit_batches()?,
        )?;
    }
    let s = ARROW_M_PER_N;
    for (name, force) in [
        (
            "world/force/true",
            (|f: &SceneFrame| f.force_true_n) as fn(&SceneFrame) -> [f64; 2],
        ),
        ("world/force/estimated", |f: &SceneFrame| f.force_est_n),
    ] {
        rec.send_columns(
            e(name),
            [time()],
            rerun::Arrows3D::update_fields()
                .with_vectors(frames.iter().map(|f| {
                    let v = force(f);
                    [0.0, (v[0] * s) as f32, (v[1] * s) as f32]
                }))
                .with_origins(frames.iter().map(|f| v3(f.tip_m)))
                .columns_of_unit_batches()?,
        )?;
    }
    Ok(())
}
