//! PNG charts with plotters: line and point panels (optionally logarithmic axes) and heat maps.
//!
//! Text uses the DejaVu Sans font embedded in the binary (no system font libraries needed).
//! Each file is drawn to a temporary name beside the target and renamed, so it appears atomically.

use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        // The font is embedded and valid; registering can only fail for a broken font file.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A polyline.
    Line,
    /// Filled circles.
    Points,
    /// A polyline with a filled circle at each point.
    LinePoints,
}

/// One labelled series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points `(x, y)`; on a logarithmic axis non-positive values are dropped.
    pub points: Vec<(f64, f64)>,
    /// Line or points.
    pub mark: Mark,
}

/// One chart panel.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// X axis description (with units).
    pub x_desc: String,
    /// Y axis description (with units).
    pub y_desc: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The series.
    pub series: Vec<Series>,
}

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(path, format!("cannot draw: {e}"))
}

fn transform(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// A power of ten as a reader writes it: `0.001` .. `10000` plainly, `1e-5`, `1e6` beyond.
fn power_of_ten(e: i64) -> String {
    match e {
        -3..=-1 => format!("{:.*}", (-e) as usize, 10f64.powi(e as i32)),
        0..=4 => format!("{}", 10i64.pow(e as u32)),
        _ => format!("1e{e}"),
    }
}

/// A plain number with two significant digits (`20`, `0.35`, `4.5e-5`).
fn plain(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        return format!("{v:.1e}");
    }
    let digits = (1 - v.abs().log10().floor() as i64).max(0) as usize;
    let t = format!("{v:.digits$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// The label of a tick at `v` (a log10 value on a log axis whose range spans `span` decades):
/// powers of ten only where the axis spans a decade or more, else plain values.
fn tick(v: f64, log: bool, span: f64) -> String {
    if !log && v.abs() < 1e-12 {
        return "0".into();
    }
    if log {
        if (v - v.round()).abs() < 1e-9 {
            power_of_ten(v.round() as i64)
        } else if span < 1.0 {
            plain(10f64.powf(v))
        } else {
            String::new()
        }
    } else if v != 0.0 && (v.abs() < 9.9e-4 || v.abs() >= 1e5) {
        format!("{v:.1e}")
    } else {
        format!("{v:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

/// Draws `panels` on a `rows x cols` grid into the PNG `path` of `size` pixels.
pub fn draw_panels(
    path: &Path,
    panels: &[Panel],
    grid: (usize, usize),
    size: (u32, u32),
) -> Result<()> {
    register_font();
    // Drawn into an exclusive temporary file beside the target, then renamed over it.
    crate::io::write_atomic_with(path, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let areas = root.split_evenly(grid);
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area).map_err(|e| err(path, e))?;
        }
        root.present().map_err(|e| err(path, e))
    })
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let pts: Vec<Vec<(f64, f64)>> = p
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .filter_map(|&(x, y)| Some((transform(x, p.log_x)?, transform(y, p.log_y)?)))
                .collect()
        })
        .collect();
    let (x0, x1) = range(pts.iter().flatten().map(|p| p.0));
    let (y0, y1) = range(pts.iter().flatten().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let (lx, ly) = (p.log_x, p.log_y);
    chart
        .configure_mesh()
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .x_label_formatter(&|v| tick(*v, lx, x1 - x0))
        .y_label_formatter(&|v| tick(*v, ly, y1 - y0))
        .x_labels(7)
        .y_labels(7)
        .draw()?;
    for (i, (s, pts)) in p.series.iter().zip(pts).enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let style = ShapeStyle::from(color).stroke_width(2);
        let anno = match s.mark {
            Mark::Line => chart.draw_series(LineSeries::new(pts, style))?,
            Mark::LinePoints => {
                chart.draw_series(LineSeries::new(pts, style.filled()).point_size(4))?
            }
            Mark::Points => chart.draw_series(
                pts.into_iter()
                    .map(move |xy| Circle::new(xy, 5, color.filled())),
            )?,
        };
        anno.label(s.label.as_str()).legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
        });
    }
    if p.series.len() > 1 || p.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

fn heat_colour(t: f64) -> RGBColor {
    RGBColor(
        (60.0 + 195.0 * t) as u8,
        (200.0 - 150.0 * t) as u8,
        (90.0 - 40.0 * t) as u8,
    )
}

/// A heat map of `values[row][col]` (colour on a log scale, shown by a labelled colour bar), with
/// each cell's value written in it. A NaN cell (no data there) is left blank and marked so.
pub fn heat_map(
    path: &Path,
    title: &str,
    rows: &[String],
    cols: &[String],
    values: &[Vec<f64>],
    (row_desc, col_desc): (&str, &str),
    scale_desc: &str,
) -> Result<()> {
    register_font();
    crate::io::write_atomic_with(path, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, (1040, 120 + 70 * rows.len().max(2) as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let (main, bar) = root.split_horizontally(880);
        let logs: Vec<f64> = values
            .iter()
            .flatten()
            .filter(|v| **v > 0.0 && v.is_finite())
            .map(|v| v.log10())
            .collect();
        let (lo, hi) = range(logs.into_iter());
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..cols.len() as f64, 0f64..rows.len() as f64)
            .map_err(|e| err(path, e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(col_desc)
            .y_desc(row_desc)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 16))
            .x_labels(cols.len() * 2 + 1)
            .y_labels(rows.len() * 2 + 1)
            .x_label_formatter(&|v| label_at(*v, cols))
            .y_label_formatter(&|v| label_at(*v, rows))
            .draw()
            .map_err(|e| err(path, e))?;
        for (r, row) in values.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                let (x, y) = (c as f64, r as f64);
                let (fill, text) = if v.is_nan() {
                    (RGBColor(235, 235, 235), "no rows".to_string())
                } else {
                    let t = if v > 0.0 && v.is_finite() {
                        ((v.log10() - lo) / (hi - lo)).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    (heat_colour(t), format!("{v:.2e}"))
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x, y), (x + 1.0, y + 1.0)],
                        fill.filled(),
                    )))
                    .map_err(|e| err(path, e))?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (x + 0.3, y + 0.6),
                        ("sans-serif", 16).into_font().color(&BLACK),
                    )))
                    .map_err(|e| err(path, e))?;
            }
        }
        // The colour bar: the same log scale, its ticks at powers of ten or plain values.
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(44)
            .margin_bottom(60)
            .margin_right(30)
            .y_label_area_size(90)
            .build_cartesian_2d(0f64..1f64, lo..hi)
            .map_err(|e| err(path, e))?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(scale_desc)
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 14))
            .y_label_formatter(&|v| tick(*v, true, hi - lo))
            .y_labels(6)
            .draw()
            .map_err(|e| err(path, e))?;
        let steps = 64;
        scale
            .draw_series((0..steps).map(|i| {
                let (a, b) = (
                    lo + (hi - lo) * i as f64 / steps as f64,
                    lo + (hi - lo) * (i + 1) as f64 / steps as f64,
                );
                Rectangle::new(
                    [(0.0, a), (1.0, b)],
                    heat_colour((i as f64 + 0.5) / steps as f64).filled(),
                )
            }))
            .map_err(|e| err(path, e))?;
        root.present().map_err(|e| err(path, e))
    })
}

fn label_at(v: f64, labels: &[String]) -> String {
    let i = v - 0.5;
    if (i - i.round()).abs() < 1e-6 && i >= 0.0 && (i.round() as usize) < labels.len() {
        labels[i.round() as usize].clone()
    } else {
        String::new()
    }
}
