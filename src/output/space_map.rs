//! The impedance-controllable space's map as a rerun recording (`controllable-space`): one
//! coloured square per grid point in a 2D view, the boundary ratio = 1, the points the stability
//! layer rejects, the world's path and where it leaves Ω. The plane is (y, z) with z drawn
//! upward (rerun's 2D views point their second axis down, so points are logged at (y, −z)).
//!
//! Written to `PATH.tmp` and renamed once complete, like every recording.

use super::rerun;
use super::{tmp_path, RecordError};
use rerun::blueprint::{Blueprint, Spatial2DView, TextDocumentView, Vertical};
use std::path::Path;

/// One grid point: its torque ratio and whether the stability layer keeps it.
#[derive(Clone, Copy, Debug)]
pub struct MapCell {
    /// The point's y, m.
    pub y_m: f64,
    /// The point's z, m.
    pub z_m: f64,
    /// Its torque ratio.
    pub ratio: f64,
    /// Whether the stability layer keeps it.
    pub stable: bool,
}

/// What the PNG and the recording draw.
#[derive(Clone, Debug)]
pub struct MapData {
    /// The grid's points.
    pub cells: Vec<MapCell>,
    /// The grid's spacing, m.
    pub cell_m: f64,
    /// The plan's X0, in order.
    pub path: Vec<[f64; 2]>,
    /// Where the path first leaves Ω.
    pub leaves: Option<[f64; 2]>,
    /// The map's two axes, named: `["y (m)", "z (m)"]` on the 2-DOF arm, the path plane's
    /// coordinates on the 3-DOF arm.
    pub axes: [String; 2],
}

/// The colour bands of the map: ratio ≤ 0.8, ≤ 1, ≤ 1.2, above; as (label, RGB).
pub const BANDS: [(&str, [u8; 3]); 4] = [
    ("ratio ≤ 0.8", [60, 170, 90]),
    ("0.8 < ratio ≤ 1", [240, 200, 60]),
    ("1 < ratio ≤ 1.2", [240, 130, 50]),
    ("ratio > 1.2", [200, 40, 40]),
];

/// The band of a ratio.
pub fn band(ratio: f64) -> usize {
    if ratio <= 0.8 {
        0
    } else if ratio <= 1.0 {
        1
    } else if ratio <= 1.2 {
        2
    } else {
        3
    }
}

/// The cells on the boundary ratio = 1: inside, with a neighbour outside.
pub fn boundary(m: &MapData) -> Vec<[f64; 2]> {
    let key = |y: f64, z: f64| ((y / m.cell_m).round() as i64, (z / m.cell_m).round() as i64);
    let outside: std::collections::HashSet<(i64, i64)> = m
        .cells
        .iter()
        .filter(|c| c.ratio > 1.0)
        .map(|c| key(c.y_m, c.z_m))
        .collect();
    m.cells
        .iter()
        .filter(|c| c.ratio <= 1.0)
        .filter(|c| {
            let (i, j) = key(c.y_m, c.z_m);
            [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|(di, dj)| outside.contains(&(i + di, j + dj)))
        })
        .map(|c| [c.y_m, c.z_m])
        .collect()
}

fn p2(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, -p[1] as f32]
}

/// Writes the map of world `world` to `path`.
pub fn write(path: &Path, world: &str, title: &str, m: &MapData) -> Result<(), RecordError> {
    let tmp = tmp_path(path);
    let err = |e: &dyn std::fmt::Display| RecordError::Rerun {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let blueprint = Blueprint::new(Vertical::new([
        Spatial2DView::new("Ω: torque ratio (z up)")
            .with_origin("/space")
            .into(),
        TextDocumentView::new("about this map")
            .with_origin("/description")
            .into(),
    ]))
    .with_auto_views(false);
    let result = (|| -> Result<(), RecordError> {
        let rec = super::rrd::builder(&format!("controllable-space-{world}"))
            .with_default_blueprint(blueprint)
            .save(&tmp)
            .map_err(|e| err(&e))?;
        let mut legend = String::new();
        for (label, rgb) in BANDS {
            legend.push_str(&format!("- rgb{rgb:?}: {label}\n"));
        }
        let doc = format!(
            "# {title}\n\nEach disc is a grid point of the reachable workspace, coloured by the largest torque ratio |τ_i|/τ_max,i of either motor:\n\n{legend}\nBlack dots: the boundary ratio = 1. Grey crosses: the stability layer rejects the point (ζ_eff ≤ 0). Blue line: the world's path; magenta: where it first leaves Ω.\n\nThe 2D view draws (y, −z) so that z points up."
        );
        rec.log_static(
            "description",
            &rerun::TextDocument::new(doc).with_media_type(rerun::MediaType::markdown()),
        )
        .map_err(|e| err(&e))?;
        for (b, (label, rgb)) in BANDS.iter().enumerate() {
            let pts: Vec<[f32; 2]> = m
                .cells
                .iter()
                .filter(|c| band(c.ratio) == b)
                .map(|c| p2([c.y_m, c.z_m]))
                .collect();
            rec.log_static(
                format!("space/ratio/band{b}"),
                &rerun::Points2D::new(pts)
                    .with_radii([(0.55 * m.cell_m) as f32])
                    .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
                    .with_labels([*label])
                    .with_show_labels(false),
            )
            .map_err(|e| err(&e))?;
        }
        rec.log_static(
            "space/boundary",
            &rerun::Points2D::new(boundary(m).into_iter().map(p2))
                .with_radii([(0.15 * m.cell_m) as f32])
                .with_colors([rerun::Color::from_rgb(0, 0, 0)]),
        )
        .map_err(|e| err(&e))?;
        let unstable: Vec<[f32; 2]> = m
            .cells
            .iter()
            .filter(|c| !c.stable)
            .map(|c| p2([c.y_m, c.z_m]))
            .collect();
        rec.log_static(
            "space/unstable",
            &rerun::Points2D::new(unstable)
                .with_radii([(0.25 * m.cell_m) as f32])
                .with_colors([rerun::Color::from_rgb(120, 120, 120)]),
        )
        .map_err(|e| err(&e))?;
        if m.path.len() > 1 {
            rec.log_static(
                "space/path",
                &rerun::LineStrips2D::new([m.path.iter().copied().map(p2).collect::<Vec<_>>()])
                    .with_radii([(0.3 * m.cell_m) as f32])
                    .with_colors([rerun::Color::from_rgb(40, 90, 220)]),
            )
            .map_err(|e| err(&e))?;
        }
        if let Some(x) = m.leaves {
            rec.log_static(
                "space/path_leaves",
                &rerun::Points2D::new([p2(x)])
                    .with_radii([(0.5 * m.cell_m) as f32])
                    .with_colors([rerun::Color::from_rgb(220, 0, 200)])
                    .with_labels(["leaves Ω"]),
            )
            .map_err(|e| err(&e))?;
        }
        rec.flush_blocking().map_err(|e| err(&e))?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
