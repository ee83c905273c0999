//! The default layout of every recording (a rerun blueprint): per run (cases side by side) the
//! 3D scene on top and, below, time series grouped as a controls engineer reads them — true vs
//! estimated external force, commanded vs applied torque, tip vs X0, estimated vs true joint
//! velocity and acceleration (and the pendulum, the plots, the ideal step response where there
//! are).

use super::RunRecording;
use crate::channels::{self, scene, PerJoint};
use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial2DView, Spatial3DView, TimeSeriesView,
    Vertical,
};

/// The layout a user sees on opening the recording of `runs`.
pub fn blueprint(runs: &[RunRecording<'_>]) -> Blueprint {
    let columns: Vec<ContainerLike> = runs.iter().map(run_column).collect();
    Blueprint::new(Horizontal::new(columns)).with_auto_views(false)
}

fn series(title: &str, paths: &[String]) -> ContainerLike {
    TimeSeriesView::new(title)
        .with_origin("/")
        .with_contents(paths.iter().map(|s| format!("+ {s}")))
        .into()
}

/// One run's column: its 3D view over its grid of time series.
fn run_column(run: &RunRecording<'_>) -> ContainerLike {
    let p = |s: &str| format!("/{}{s}", run.prefix);
    let has = |c: &str| run.trace.names.iter().any(|n| n.starts_with(c));
    let joints = if has(channels::Q_RAD.at(1)) { 2 } else { 1 };
    // For each joint, channel `a` beside channel `b`.
    let pairs = |a: PerJoint, b: PerJoint| -> Vec<String> {
        (0..joints).flat_map(|i| [p(a.at(i)), p(b.at(i))]).collect()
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
    for plot in &run.plots {
        views.push(
            Spatial2DView::new(plot.entity.as_str())
                .with_origin(p(&plot.entity))
                .into(),
        );
    }
    if has(channels::THEORY_Q2_RAD) {
        views.push(series(
            "joint 2: simulated vs ideal (rad)",
            &[p(channels::Q_RAD.at(0)), p(channels::THEORY_Q2_RAD)],
        ));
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
    Vertical::new([
        Spatial3DView::new(format!("{title}: 3D"))
            .with_origin(p(scene::ROOT))
            .into(),
        Grid::new(views).with_grid_columns(2).into(),
    ])
    .with_row_shares([0.45, 0.55])
    .into()
}
