//! PNG plots for `figures`: panels on a grid, each a set of series drawn with plotters' bitmap
//! backend. The text face (Ubuntu Light, from `epaint_default_fonts`) is compiled in, so no
//! system font is needed. Simulated series are solid and coloured; theoretical ones are black
//! and dashed, so the two are told apart at a glance.
//!
//! A figure is drawn into `NAME.partial.png` beside the target and renamed once complete.

use plotters::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw the figure: {message}")]
pub struct PlotError {
    pub path: String,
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

pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

impl Series {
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

pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Same scale on both axes (a path in the plane).
    pub equal_axes: bool,
    /// Fixed axis ranges (x, y) instead of the data's; points outside are not drawn.
    pub range: Option<((f64, f64), (f64, f64))>,
    /// The legend in the lower right corner instead of the upper right.
    pub legend_lower_right: bool,
}

impl Panel {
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

const PALETTE: [RGBColor; 4] = [
    RGBColor(220, 60, 40),
    RGBColor(40, 110, 220),
    RGBColor(40, 160, 80),
    RGBColor(160, 80, 200),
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

/// Writes `panels` on a grid of `cols` columns under `title` to `path` (PNG).
pub fn write_png(path: &Path, title: &str, cols: usize, panels: &[Panel]) -> Result<(), PlotError> {
    register_font();
    let err = |m: String| PlotError {
        path: path.display().to_string(),
        message: m,
    };
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let partial: PathBuf = path.with_file_name(format!("{stem}.partial.png"));
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let width = if cols == 1 { 1100 } else { 700 * cols as u32 };
    let size = (width, 60 + 420 * rows as u32);
    let result = (|| -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(&partial, size).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 30))?;
        let areas = root.split_evenly((rows, cols));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        root.present()?;
        Ok(())
    })();
    match result {
        Ok(()) => std::fs::rename(&partial, path).map_err(|e| err(e.to_string())),
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(err(e.to_string()))
        }
    }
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
