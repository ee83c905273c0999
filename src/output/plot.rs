//! PNG plots for `figures`: panels on a grid, each a set of series drawn with plotters' bitmap
//! backend. The text face (Ubuntu Light, from `epaint_default_fonts`) is compiled in, so no
//! system font is needed. Simulated series are solid and coloured; theoretical ones are black
//! and dashed, so the two are told apart at a glance.
//!
//! A figure is drawn in memory, written to `PATH.tmp` beside the target and renamed once
//! complete, like every output.

use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw the figure: {message}")]
pub struct PlotError {
    /// The PNG's path.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// A simulated curve, in palette colour `i`.
    Sim(usize),
    /// The ideal / theoretical curve: black, dashed.
    Theory,
    /// A theoretical curve belonging to simulated series `i`: dashed in its colour.
    TheoryOf(usize),
    /// Scattered points, in palette colour `i`.
    Points(usize),
    /// A reference drawn thin and grey (geometry, the commanded path).
    Guide,
}

/// One named curve or set of points.
pub struct Series {
    /// Its legend entry.
    pub name: String,
    /// Its points, (x, y).
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
}

impl Series {
    /// A series of the finite points of `points`.
    pub fn new(name: &str, style: Style, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.to_string(),
            points: points
                .into_iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect(),
            style,
        }
    }
}

/// One plot: a title, axis labels and its series.
pub struct Panel {
    /// The title.
    pub title: String,
    /// The x axis's label.
    pub x_label: String,
    /// The y axis's label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Same scale on both axes (a path in the plane).
    pub equal_axes: bool,
    /// Fixed axis ranges (x, y) instead of the data's; points outside are not drawn.
    pub range: Option<((f64, f64), (f64, f64))>,
    /// The legend in the lower right corner instead of the upper right.
    pub legend_lower_right: bool,
}

impl Panel {
    /// A panel with the data's ranges, unequal axes and the legend upper right.
    pub fn new(title: &str, x_label: &str, y_label: &str, series: Vec<Series>) -> Self {
        Self {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            series,
            equal_axes: false,
            range: None,
            legend_lower_right: false,
        }
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(220, 60, 40),
    RGBColor(40, 110, 220),
    RGBColor(40, 160, 80),
    RGBColor(160, 80, 200),
    RGBColor(230, 150, 30),
    RGBColor(110, 110, 110),
];

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The embedded face always parses; a failure would only cost the labels.
            let _ = plotters::style::register_font(
                "sans-serif",
                style,
                epaint_default_fonts::UBUNTU_LIGHT,
            );
        }
    });
}

fn range(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(a, b) in &s.points {
            x = (x.0.min(a), x.1.max(a));
            y = (y.0.min(b), y.1.max(b));
        }
    }
    let pad = |r: (f64, f64)| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let w = (r.1 - r.0).max(1e-9);
        (r.0 - 0.05 * w, r.1 + 0.05 * w)
    };
    (pad(x), pad(y))
}

/// Draws with `draw` into memory, writes the PNG to `PATH.tmp` ([`crate::output::tmp_path`])
/// and renames it to `path` once complete; on any error the partial file is removed.
fn write_bitmap(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(
        DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    ) -> Result<(), Box<dyn std::error::Error>>,
) -> Result<(), PlotError> {
    register_font();
    let err = |m: String| PlotError {
        path: path.display().to_string(),
        message: m,
    };
    let mut pixels = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    (|| -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(root.clone())?;
        root.present()?;
        Ok(())
    })()
    .map_err(|e| err(e.to_string()))?;
    let partial: PathBuf = crate::output::tmp_path(path);
    let written = image::save_buffer_with_format(
        &partial,
        &pixels,
        size.0,
        size.1,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| e.to_string())
    .and_then(|()| std::fs::rename(&partial, path).map_err(|e| e.to_string()));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&partial);
        return Err(err(e));
    }
    Ok(())
}

/// Writes `panels` on a grid of `cols` columns under `title` to `path` (PNG).
pub fn write_png(path: &Path, title: &str, cols: usize, panels: &[Panel]) -> Result<(), PlotError> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let width = if cols == 1 { 1100 } else { 700 * cols as u32 };
    let size = (width, 60 + 420 * rows as u32);
    write_bitmap(path, size, |root| {
        let root = root.titled(title, ("sans-serif", 30))?;
        let areas = root.split_evenly((rows, cols));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        root.present()?;
        Ok(())
    })
}

fn draw_panel(
    panel: &Panel,
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
) -> Result<(), Box<dyn std::error::Error>> {
    let ((mut x0, mut x1), (mut y0, mut y1)) = panel.range.unwrap_or_else(|| range(panel));
    if panel.equal_axes {
        // Widen the narrower extent so one metre is as long on both axes (the plotting area is
        // the panel less its margins and label areas).
        let (w_px, h_px) = area.dim_in_pixel();
        let aspect = (f64::from(w_px) - 100.0).max(1.0) / (f64::from(h_px) - 90.0).max(1.0);
        let (wx, wy) = (x1 - x0, y1 - y0);
        if wx / wy < aspect {
            let grow = 0.5 * (wy * aspect - wx);
            x0 -= grow;
            x1 += grow;
        } else {
            let grow = 0.5 * (wx / aspect - wy);
            y0 -= grow;
            y1 += grow;
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let inside = |&(x, y): &(f64, f64)| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    for s in &panel.series {
        let clipped: Series;
        let s = if panel.range.is_some() {
            clipped = Series {
                name: s.name.clone(),
                points: s.points.iter().copied().filter(inside).collect(),
                style: s.style,
            };
            &clipped
        } else {
            s
        };
        match s.style {
            Style::Sim(i) => {
                let c = PALETTE[i % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            Style::Theory | Style::TheoryOf(_) => {
                let c = match s.style {
                    Style::TheoryOf(i) => PALETTE[i % PALETTE.len()],
                    _ => BLACK,
                };
                chart
                    .draw_series(DashedLineSeries::new(
                        s.points.iter().copied(),
                        8,
                        5,
                        c.stroke_width(2),
                    ))?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            Style::Points(i) => {
                let c = PALETTE[i % PALETTE.len()];
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .map(|&(x, y)| Circle::new((x, y), 2, c.filled())),
                    )?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, c.filled()));
            }
            Style::Guide => {
                let c = RGBColor(150, 150, 150);
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(1)))?
                    .label(s.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], c.stroke_width(1))
                    });
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(200, 200, 200))
        .label_font(("sans-serif", 15))
        .position(if panel.legend_lower_right {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperRight
        })
        .draw()?;
    Ok(())
}

/// The controllable-space heat map: one square per grid point coloured by its band
/// (`space_map::BANDS`), the boundary ratio = 1 as black dots, the stability layer's rejected
/// points as grey crosses, the path in blue and where it leaves Ω in magenta; (y, z) to scale.
pub fn write_map(
    path: &Path,
    title: &str,
    m: &crate::output::space_map::MapData,
) -> Result<(), PlotError> {
    use crate::output::space_map::{band, boundary, BANDS};
    let (mut y0, mut y1, mut z0, mut z1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for c in &m.cells {
        y0 = y0.min(c.y_m);
        y1 = y1.max(c.y_m);
        z0 = z0.min(c.z_m);
        z1 = z1.max(c.z_m);
    }
    if !y0.is_finite() {
        (y0, y1, z0, z1) = (-0.5, 0.5, -0.5, 0.5);
    }
    let pad = m.cell_m;
    let (y0, y1, z0, z1) = (y0 - pad, y1 + pad, z0 - pad, z1 + pad);
    let w = 900u32;
    let h = ((f64::from(w) - 100.0) * (z1 - z0) / (y1 - y0) + 150.0).clamp(300.0, 1400.0) as u32;
    write_bitmap(path, (w, h), |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(y0..y1, z0..z1)?;
        chart
            .configure_mesh()
            .x_desc(m.axes[0].as_str())
            .y_desc(m.axes[1].as_str())
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .disable_mesh()
            .draw()?;
        let half = 0.5 * m.cell_m;
        for (b, (label, rgb)) in BANDS.iter().enumerate() {
            let c = RGBColor(rgb[0], rgb[1], rgb[2]);
            chart
                .draw_series(m.cells.iter().filter(|x| band(x.ratio) == b).map(|x| {
                    Rectangle::new(
                        [(x.y_m - half, x.z_m - half), (x.y_m + half, x.z_m + half)],
                        c.filled(),
                    )
                }))?
                .label(*label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(
                m.cells
                    .iter()
                    .filter(|x| !x.stable)
                    .map(|x| Cross::new((x.y_m, x.z_m), 3, grey.stroke_width(1))),
            )?
            .label("unstable: ζ_eff ≤ 0")
            .legend(move |(x, y)| Cross::new((x + 6, y), 4, grey.stroke_width(1)));
        chart
            .draw_series(
                boundary(m)
                    .into_iter()
                    .map(|p| Circle::new((p[0], p[1]), 2, BLACK.filled())),
            )?
            .label("boundary ratio = 1")
            .legend(|(x, y)| Circle::new((x + 6, y), 3, BLACK.filled()));
        if m.path.len() > 1 {
            let blue = RGBColor(40, 90, 220);
            chart
                .draw_series(LineSeries::new(
                    m.path.iter().map(|p| (p[0], p[1])),
                    blue.stroke_width(2),
                ))?
                .label("the world's path X0")
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], blue.stroke_width(2))
                });
        }
        if let Some(p) = m.leaves {
            let mag = RGBColor(220, 0, 200);
            chart
                .draw_series([Circle::new((p[0], p[1]), 7, mag.stroke_width(3))])?
                .label("the path leaves Ω")
                .legend(move |(x, y)| Circle::new((x + 6, y), 5, mag.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        root.present()?;
        Ok(())
    })
}
