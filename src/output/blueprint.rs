//! The default layout of every recording (a rerun blueprint). A world with several cases opens
//! on a `compare` tab that overlays the judged channels of every case, one plot per quantity,
//! each beside its theory (joint 2's step and (28), the tip and (13)–(21), the pendulum's swing,
//! the contact force, the energy, and the first motor's torque: motor 2's, or axis 1's on the
//! 3-DOF arm); each case then has its own tab: the 3D
//! scene on top and, below, time series grouped as a controls engineer reads them — true vs
//! estimated external force, commanded vs applied torque, tip vs X0, estimated vs true joint
//! velocity and acceleration (and the pendulum, the plots, the ideal responses where there are).
//! A world without cases is that one case's layout alone.

use super::rerun;
use super::RunRecording;
use crate::channels::{self, scene, PerJoint};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Grid, Horizontal, Spatial2DView, Spatial3DView,
    Tabs, TimeSeriesView, Vertical,
};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, PlotLegend};

/// A view setting the SDK's blueprint builder has no setter for, and the view it belongs to.
enum ViewProperty {
    /// The 3D view's camera: 0.9 m out on +x, looking at (0, 0, −0.1) m across the arm's plane, +z up: the reach (0.445 m) fills the view.
    Camera(String),
    /// The 3-DOF arm's camera: above and to the side, (0.7, −0.6, 0.5) m, looking at (0, 0.15,
    /// −0.2) m, so that motion along x (axis 1's) shows as well as the arm's plane.
    ObliqueCamera(String),
    /// A time series' legend: hidden, so that it covers no curve (hover names each series).
    NoLegend(String),
}

/// The views' settings, collected while the layout is built.
#[derive(Default)]
struct Settings(Vec<ViewProperty>);

impl Settings {
    /// Notes `view`'s path under `property` and hands the view back.
    fn note(&mut self, view: ContainerLike, property: fn(String) -> ViewProperty) -> ContainerLike {
        if let ContainerLike::View(v) = &view {
            self.0.push(property(v.blueprint_path().to_string()));
        }
        view
    }
}

/// The layout a user sees on opening the recording of `runs`, as the messages that make it the
/// recording's default blueprint: the SDK's blueprint, plus the view settings it cannot set
/// (each 3D view's camera, the time series' legends), logged into the same blueprint store.
pub fn layout_msgs(
    app: &rerun::ApplicationId,
    runs: &[RunRecording<'_>],
) -> Result<(Vec<LogMsg>, BlueprintActivationCommand), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let mut settings = Settings::default();
    let root: ContainerLike = if runs.len() > 1 {
        let mut tabs = vec![comparison_tab(runs)];
        tabs.extend(runs.iter().map(|r| run_column(r, &mut settings)));
        Tabs::new(tabs).into()
    } else {
        let columns: Vec<ContainerLike> =
            runs.iter().map(|r| run_column(r, &mut settings)).collect();
        Horizontal::new(columns).into()
    };
    let bp = Blueprint::new(root).with_auto_views(false);
    // The SDK's own messages for it, caught in memory.
    let (mem, storage) = rerun::RecordingStreamBuilder::new(app.clone())
        .memory()
        .map_err(|x| e(&x))?;
    bp.send(
        &mem,
        BlueprintActivation {
            make_active: false,
            make_default: true,
        },
    )
    .map_err(|x| e(&x))?;
    mem.flush_blocking().map_err(|x| e(&x))?;
    let mut msgs = Vec::new();
    let mut activation = None;
    for m in storage.take() {
        match m {
            LogMsg::BlueprintActivationCommand(c) => activation = Some(c),
            m if m.store_id().is_blueprint() => msgs.push(m),
            _ => {}
        }
    }
    let activation = activation.ok_or("the blueprint sent no activation")?;
    // The settings, in the same blueprint store.
    let id = activation.blueprint_id.clone();
    let (props, storage) = rerun::RecordingStreamBuilder::new(app.clone())
        .recording_id(id.recording_id().clone())
        .blueprint()
        .memory()
        .map_err(|x| e(&x))?;
    props.set_time_sequence("blueprint", 0);
    for s in &settings.0 {
        match s {
            ViewProperty::Camera(view) => props.log(
                format!("{view}/EyeControls3D"),
                &EyeControls3D::new()
                    .with_position([0.9, 0.0, -0.1])
                    .with_look_target([0.0, 0.0, -0.1])
                    .with_eye_up([0.0, 0.0, 1.0]),
            ),
            ViewProperty::ObliqueCamera(view) => props.log(
                format!("{view}/EyeControls3D"),
                &EyeControls3D::new()
                    .with_position([0.7, -0.6, 0.5])
                    .with_look_target([0.0, 0.15, -0.2])
                    .with_eye_up([0.0, 0.0, 1.0]),
            ),
            ViewProperty::NoLegend(view) => props.log(
                format!("{view}/PlotLegend"),
                &PlotLegend::new().with_visible(false),
            ),
        }
        .map_err(|x| e(&x))?;
    }
    props.flush_blocking().map_err(|x| e(&x))?;
    msgs.extend(
        storage
            .take()
            .into_iter()
            .filter(|m| m.store_id() == &id && !matches!(m, LogMsg::SetStoreInfo(_))),
    );
    Ok((msgs, activation))
}

fn series(title: &str, paths: &[String]) -> ContainerLike {
    TimeSeriesView::new(title)
        .with_origin("/")
        .with_contents(paths.iter().map(|s| format!("+ {s}")))
        .into()
}

/// The `compare` tab: for each judged quantity one plot with every case's channel and, where
/// the run has it, its theory beside it (legends shown: the case is in each series' path).
fn comparison_tab(runs: &[RunRecording<'_>]) -> ContainerLike {
    let has = |r: &RunRecording<'_>, c: &str| r.trace.names.iter().any(|n| n.starts_with(c));
    let every = |channels: &[&str]| -> Vec<String> {
        runs.iter()
            .flat_map(|r| {
                channels
                    .iter()
                    .filter(|c| has(r, c))
                    .map(|c| format!("/{}{c}", r.prefix))
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let any = |c: &str| runs.iter().any(|r| has(r, c));
    let mut views = Vec::new();
    // An identification's recording: its fit's plots first (the chain identification's
    // validation per joint, the releases' (A10) lines, the friction against rate), then its
    // runs' torques; it has no X0 to follow or contact to judge.
    if runs.iter().any(|r| !r.plots.is_empty()) {
        for r in runs {
            for plot in &r.plots {
                let entity = format!("/{}{}", r.prefix, plot.entity);
                views.push(
                    Spatial2DView::new(plot.entity.as_str())
                        .with_origin(entity.as_str())
                        .into(),
                );
            }
        }
        views.push(series(
            "every motor's torque (N·m): commanded, every run",
            &runs
                .iter()
                .flat_map(|r| {
                    (1..=crate::params::MAX_JOINTS)
                        .map(|j| channels::TAU_CMD_NM.joint(j))
                        .filter(|c| has(r, c))
                        .map(|c| format!("/{}{c}", r.prefix))
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<_>>(),
        ));
        return Grid::new(views)
            .with_grid_columns(3)
            .with_name("compare")
            .into();
    }
    if any(channels::THEORY_Q2_RAD) {
        views.push(series(
            "joint 2 (rad): every case beside its ideal response (28)",
            &every(&[channels::Q_RAD.at(0), channels::THEORY_Q2_RAD]),
        ));
    }
    if any(channels::THEORY_TIP_POS_M.y) {
        views.push(series(
            "tip (m): every case beside (13)–(21)",
            &every(&[
                channels::TIP_POS_M.entity,
                channels::THEORY_TIP_POS_M.entity,
            ]),
        ));
    } else {
        views.push(series(
            "tip vs X0 (m): every case",
            &every(&[channels::TIP_POS_M.entity, channels::X0_M.entity]),
        ));
    }
    if any(channels::PENDULUM_ANGLE_RAD) {
        views.push(series(
            "pendulum angle (rad): every case",
            &every(&[channels::PENDULUM_ANGLE_RAD]),
        ));
    }
    views.push(series(
        "external force (N): true vs estimated, every case",
        &every(&[channels::FORCE_TRUE_N.entity, channels::FORCE_EST_N.entity]),
    ));
    if any(channels::THEORY_ENERGY_J) {
        views.push(series(
            "actuator energy (J): measured vs the model, every case",
            &every(&[channels::MEASURED_ENERGY_J, channels::THEORY_ENERGY_J]),
        ));
    }
    if any(channels::COLLISION_RATIO) {
        views.push(series(
            "collision detection: max |r_i| / r_th,i (alarm above 1) and the latched flag, every case",
            &every(&[channels::COLLISION_RATIO, channels::COLLISION_DETECTED]),
        ));
    }
    // The first motor: joint 2's on the planar arm, axis 1's on the 3-DOF arm.
    let first = if any(channels::TAU_CMD_NM.joint(1)) {
        1
    } else {
        2
    };
    views.push(series(
        &format!("motor {first}'s torque (N·m): commanded, every case"),
        &every(&[channels::TAU_CMD_NM.joint(first)]),
    ));
    Grid::new(views)
        .with_grid_columns(2)
        .with_name("compare")
        .into()
}

/// One run's column: its 3D view over its grid of time series.
fn run_column(run: &RunRecording<'_>, settings: &mut Settings) -> ContainerLike {
    let p = |s: &str| format!("/{}{s}", run.prefix);
    let has = |c: &str| run.trace.names.iter().any(|n| n.starts_with(c));
    // The joints the run recorded, by the paper's numbers.
    let joints: Vec<usize> = (1..=channels::PER_JOINT[0].0.len())
        .filter(|&n| has(channels::Q_RAD.joint(n)))
        .collect();
    // For each joint, channel `a` beside channel `b`.
    let pairs = |a: PerJoint, b: PerJoint| -> Vec<String> {
        joints
            .iter()
            .flat_map(|&n| [p(a.joint(n)), p(b.joint(n))])
            .collect()
    };
    let mut views = vec![
        series(
            "external force: true vs estimated (N)",
            &[
                p(channels::FORCE_TRUE_N.entity),
                p(channels::FORCE_EST_N.entity),
            ],
        ),
        series(
            "torque: commanded vs applied (N·m)",
            &pairs(channels::TAU_CMD_NM, channels::TAU_APPLIED_NM),
        ),
        series(
            "clipping: the controller's clamp vs the actuator's saturation (1 = on)",
            &pairs(channels::CLAMPED, channels::SATURATED),
        ),
        series(
            "tip vs X0 (m)",
            &[p(channels::TIP_POS_M.entity), p(channels::X0_M.entity)],
        ),
        series(
            "joint velocity: estimated vs true (rad/s)",
            &pairs(channels::EST_QD_RAD_S, channels::QD_RAD_S),
        ),
        series(
            "joint acceleration: estimated vs true (rad/s²)",
            &pairs(channels::EST_QDD_RAD_S2, channels::QDD_RAD_S2),
        ),
    ];
    if has(channels::PENDULUM_ANGLE_RAD) {
        views.push(series(
            "pendulum angle (rad)",
            &[p(channels::PENDULUM_ANGLE_RAD)],
        ));
    }
    let mut views: Vec<ContainerLike> = views
        .into_iter()
        .map(|v| settings.note(v, ViewProperty::NoLegend))
        .collect();
    for plot in &run.plots {
        views.push(
            Spatial2DView::new(plot.entity.as_str())
                .with_origin(p(&plot.entity))
                .into(),
        );
    }
    if has(channels::THEORY_Q2_RAD) {
        let ideal = series(
            "joint 2: simulated vs ideal (rad)",
            &[p(channels::Q_RAD.at(0)), p(channels::THEORY_Q2_RAD)],
        );
        views.push(settings.note(ideal, ViewProperty::NoLegend));
    }
    if has(channels::THEORY_TIP_POS_M.y) {
        let ideal = series(
            "tip: simulated vs (13)–(21) (m)",
            &[
                p(channels::TIP_POS_M.entity),
                p(channels::THEORY_TIP_POS_M.entity),
            ],
        );
        views.push(settings.note(ideal, ViewProperty::NoLegend));
    }
    if has(channels::THEORY_ENERGY_J) {
        let energy = series(
            "actuator energy ∫Σ|τᵢθ̇ᵢ| dt: measured vs model (J)",
            &[p(channels::MEASURED_ENERGY_J), p(channels::THEORY_ENERGY_J)],
        );
        views.push(settings.note(energy, ViewProperty::NoLegend));
    }
    let title = if run.prefix.is_empty() {
        "arm".to_string()
    } else {
        run.prefix.trim_end_matches('/').to_string()
    };
    let title = match &run.label {
        Some(label) => format!("{title} — {label}"),
        None => title,
    };
    let view3d = Spatial3DView::new(format!("{title}: 3D"))
        .with_origin(p(scene::ROOT))
        .into();
    let camera = if has(channels::TIP_POS_M.x) {
        ViewProperty::ObliqueCamera
    } else {
        ViewProperty::Camera
    };
    Vertical::new([
        settings.note(view3d, camera),
        Grid::new(views).with_grid_columns(2).into(),
    ])
    .with_row_shares([0.45, 0.55])
    .with_name(title)
    .into()
}
