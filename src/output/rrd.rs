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
//! The default layout is in [`super::blueprint`]; the writer thread that calls these is
//! [`super::stream`].

use super::rerun;
use super::{Plot2D, RecordError, RunRecording};
use crate::channels::{self, scene, SceneFrame, Trace};
use crate::params::Environment;

pub const ARROW_M_PER_N: f64 = 0.02;

/// The rerun application id of a world's recordings, `ddarm-WORLD`. The viewer keeps the layout
/// a user arranged per application id, so each world gets its own: one world's layout never
/// replaces another's default blueprint.
pub fn application_id(world: &str) -> rerun::ApplicationId {
    // `try_new` refuses only an empty id (other characters are mapped), never this one.
    rerun::ApplicationId::try_new(format!("ddarm-{world}")).unwrap_or_else(|_| "ddarm".into())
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

pub(super) fn v3(p: [f64; 2]) -> [f32; 3] {
    [0.0, p[0] as f32, p[1] as f32]
}

/// A world point (x, y, z) as rerun's.
fn p3(p: [f64; 3]) -> [f32; 3] {
    p.map(|c| c as f32)
}

/// The recording stream's builder for world (or command) `app`: its application id and name.
pub fn builder(app: &str) -> rerun::RecordingStreamBuilder {
    rerun::RecordingStreamBuilder::new(application_id(app)).recording_name(app.to_string())
}

/// The default layout for the runs of `layout` (whose data may still be empty), as the
/// messages a stream sends once it is open ([`super::blueprint::layout_msgs`]).
pub fn layout(app: &str, layout: &[RunRecording<'_>]) -> Result<Layout, RecordError> {
    super::blueprint::layout_msgs(&application_id(app), layout)
        .map(|(msgs, activation)| Layout { msgs, activation })
        .map_err(|e| RecordError::Rerun {
            path: app.to_string(),
            message: format!("the layout: {e}"),
        })
}

/// A default blueprint, ready to send.
pub struct Layout {
    msgs: Vec<rerun::external::re_log_types::LogMsg>,
    activation: rerun::external::re_log_types::BlueprintActivationCommand,
}

impl Layout {
    /// Sends it through `rec`: it becomes the recording's default blueprint.
    pub fn send(self, rec: &rerun::RecordingStream) {
        rec.send_blueprint(self.msgs, self.activation);
    }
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
    rec.log_static(e(scene::ROOT), &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    if let Some(s) = env.surface {
        rec.log_static(
            e(scene::SURFACE),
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
                e(scene::OBSTACLE),
                &rerun::LineStrips3D::new([arc]).with_radii([0.004]),
            )?;
        }
    }
    for entity in names.iter().filter_map(|n| n.strip_suffix(":y")) {
        let spatial = names.iter().any(|n| n.strip_suffix(":x") == Some(entity));
        let lines = if spatial {
            rerun::SeriesLines::new().with_names(["x", "y", "z"])
        } else {
            rerun::SeriesLines::new().with_names(["y", "z"])
        };
        rec.log_static(e(entity), &lines)?;
    }
    log_static_styles(rec, prefix, env)
}

/// A run's properties as the recording property named after the run: `run` for a recording
/// of one run, else the case (the prefix without its `/`).
pub fn log_properties(
    rec: &rerun::RecordingStream,
    prefix: &str,
    properties: &[(&'static str, String)],
) -> Result<(), rerun::RecordingStreamError> {
    if properties.is_empty() {
        return Ok(());
    }
    let name = match prefix.trim_end_matches('/') {
        "" => "run",
        case => case,
    };
    let values = properties
        .iter()
        .fold(rerun::AnyValues::default(), |v, (k, text)| {
            v.with_component::<rerun::components::Text>(*k, [text.as_str()])
        });
    rec.send_property(name, &values)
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
            scene::PATH_TRUE_TIP,
            channels::TIP_POS_M,
            rerun::Color::from_rgb(230, 80, 60),
        ),
        (
            scene::PATH_RECOVERED,
            channels::SURFACE_PATH_M,
            rerun::Color::from_rgb(70, 140, 240),
        ),
    ] {
        if let Some((y, z)) = trace.vec2(channel) {
            // x on the 3-DOF arm, else the planar arm's plane x = 0.
            let zeros = vec![0.0; y.len()];
            let x = trace.channel(channel.x).unwrap_or(&zeros);
            let strip: Vec<[f32; 3]> = (0..y.len())
                .map(|k| [x[k], y[k], z[k]])
                .filter(|p| p.iter().all(|c| c.is_finite()))
                .step_by(10)
                .map(p3)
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
        e(scene::LINKS),
        &rerun::LineStrips3D::update_fields()
            .with_radii([0.006])
            .with_colors([rerun::Color::from_rgb(170, 170, 190)]),
    )?;
    rec.log_static(
        e(scene::JOINTS),
        &rerun::Points3D::update_fields().with_radii([0.012]),
    )?;
    if let Some(c) = env.contact {
        rec.log_static(
            e(scene::TIP),
            &rerun::Points3D::update_fields()
                .with_radii([c.tip_radius_m as f32])
                .with_colors([rerun::Color::from_unmultiplied_rgba(200, 200, 220, 160)]),
        )?;
    }
    rec.log_static(
        e(scene::X0),
        &rerun::Points3D::update_fields()
            .with_radii([0.008])
            .with_colors([rerun::Color::from_rgb(80, 200, 120)])
            .with_labels(["X0"]),
    )?;
    if let Some(pd) = env.pendulum {
        rec.log_static(
            e(scene::ROD),
            &rerun::LineStrips3D::update_fields().with_radii([0.002]),
        )?;
        rec.log_static(
            e(scene::BOB),
            &rerun::Points3D::update_fields()
                .with_radii([pd.bob_radius_m as f32])
                .with_colors([rerun::Color::from_rgb(200, 220, 60)]),
        )?;
    }
    for (name, color) in [
        (scene::FORCE_TRUE, rerun::Color::from_rgb(230, 80, 60)),
        (scene::FORCE_ESTIMATED, rerun::Color::from_rgb(70, 140, 240)),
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
                strip.push(p3(first.from_m));
            }
            strip.extend(f.links.iter().map(|l| p3(l.to_m)));
            strip
        })
        .collect();
    let lengths: Vec<usize> = strips.iter().map(Vec::len).collect();
    rec.send_columns(
        e(scene::JOINTS),
        [time()],
        rerun::Points3D::update_fields()
            .with_positions(strips.iter().flatten().copied())
            .columns(lengths)?,
    )?;
    rec.send_columns(
        e(scene::LINKS),
        [time()],
        rerun::LineStrips3D::update_fields()
            .with_strips(strips)
            .columns_of_unit_batches()?,
    )?;
    // One point per frame.
    let point_per_frame = |entity: &str, at: fn(&SceneFrame) -> [f64; 3]| {
        rec.send_columns(
            e(entity),
            [time()],
            rerun::Points3D::update_fields()
                .with_positions(frames.iter().map(|f| p3(at(f))))
                .columns_of_unit_batches()?,
        )
    };
    if env.contact.is_some() {
        point_per_frame(scene::TIP, |f| f.tip_m)?;
    }
    point_per_frame(scene::X0, |f| f.x0_m)?;
    if let Some(pd) = env.pendulum {
        let pivot = p3([pd.pivot_x_m, pd.pivot_m[0], pd.pivot_m[1]]);
        let with_bob: Vec<(&SceneFrame, [f64; 3])> = frames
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
            e(scene::ROD),
            [bob_time()],
            rerun::LineStrips3D::update_fields()
                .with_strips(with_bob.iter().map(|(_, b)| [pivot, p3(*b)]))
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            e(scene::BOB),
            [bob_time()],
            rerun::Points3D::update_fields()
                .with_positions(with_bob.iter().map(|(_, b)| p3(*b)))
                .columns_of_unit_batches()?,
        )?;
    }
    let s = ARROW_M_PER_N;
    for (name, force) in [
        (
            scene::FORCE_TRUE,
            (|f: &SceneFrame| f.force_true_n) as fn(&SceneFrame) -> [f64; 3],
        ),
        (scene::FORCE_ESTIMATED, |f: &SceneFrame| f.force_est_n),
    ] {
        rec.send_columns(
            e(name),
            [time()],
            rerun::Arrows3D::update_fields()
                .with_vectors(frames.iter().map(|f| force(f).map(|c| (c * s) as f32)))
                .with_origins(frames.iter().map(|f| p3(f.tip_m)))
                .columns_of_unit_batches()?,
        )?;
    }
    Ok(())
}
