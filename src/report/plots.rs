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

/// A plain number with `sig` significant digits (two: `20`, `0.35`, `4.5e-5`), trailing zeros
/// dropped.
fn plain(v: f64, sig: usize) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        return format!("{v:.*e}", sig.saturating_sub(1).max(1));
    }
    let digits = (sig as i64 - 1 - v.abs().log10().floor() as i64).max(0) as usize;
    let t = format!("{v:.digits$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// The significant digits that tell ticks `rel_step` apart (relative to their value): two at
/// least, at most twelve.
fn digits_for(rel_step: f64) -> usize {
    if !(rel_step > 0.0 && rel_step.is_finite()) {
        return 2;
    }
    ((-rel_step.log10()).ceil() as i64 + 1).clamp(2, 12) as usize
}

/// The label of a tick at `v` (a log10 value on a log axis whose range spans `span` decades, or
/// a plain value on a linear axis spanning `span`): powers of ten where a log axis spans three
/// decades or more, else plain values with as many digits as tell the ticks (about 7 per axis)
/// apart.
fn tick(v: f64, log: bool, span: f64) -> String {
    if log {
        if (v - v.round()).abs() < 1e-9 {
            power_of_ten(v.round() as i64)
        } else if span < 3.0 {
            // Under three decades the powers of ten alone are one or two ticks: label the rest.
            plain(10f64.powf(v), digits_for(10f64.powf(span / 7.0) - 1.0))
        } else {
            String::new()
        }
    } else if v.abs() < span * 1e-9 {
        "0".into()
    } else if v.abs() < 9.9e-4 || v.abs() >= 1e5 {
        plain(v, digits_for(span / 7.0 / v.abs()))
    } else {
        let step = span / 7.0;
        let decimals = ((-step.log10()).ceil() as i64 + 1).clamp(3, 12) as usize;
        format!("{v:.decimals$}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }
}

/// The `(rows, columns)` of a chart of `count` panels at most `cols` wide: every panel gets a
/// cell (none is dropped), no row is empty.
pub fn grid_for(count: usize, cols: usize) -> (usize, usize) {
    let cols = cols.clamp(1, count.max(1));
    (count.div_ceil(cols).max(1), cols)
}

/// Draws `panels` into `path`, `grid` = (rows, columns) at `size` pixels; where the panels
/// outnumber the grid's cells, rows are added (each as tall as the grid's) so none is dropped.
pub fn draw_panels(
    path: &Path,
    panels: &[Panel],
    grid: (usize, usize),
    size: (u32, u32),
) -> Result<()> {
    let (rows, cols) = (grid.0.max(1), grid.1.max(1));
    let need = panels.len().div_ceil(cols).max(1);
    let (grid, size) = if need > rows {
        let height = (size.1 as usize / rows * need).min(16_000) as u32;
        ((need, cols), (size.0, height))
    } else {
        ((rows, cols), size)
    };
    register_font();
    // Drawn into an exclusive temporary file beside the target, then renamed over it.
    crate::io::write_atomic_with(path, ".png", |tmp| {
        let root = BitMapBackend::new(tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(path, e))?;
        let areas = root.split_evenly(grid);
        // One colour per label across the panels (an engine keeps its colour in every panel).
        let mut labels: Vec<&str> = Vec::new();
        for s in panels.iter().flat_map(|p| &p.series) {
            if !labels.contains(&s.label.as_str()) {
                labels.push(&s.label);
            }
        }
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(panel, area, &labels).map_err(|e| err(path, e))?;
        }
        root.present().map_err(|e| err(path, e))
    })
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    labels: &[&str],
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
    let pts_all: Vec<(f64, f64)> = pts.iter().flatten().copied().collect();
    for (i, (s, pts)) in p.series.iter().zip(pts).enumerate() {
        let slot = labels.iter().position(|l| *l == s.label).unwrap_or(i);
        let color = Palette99::pick(slot).to_rgba();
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
            .position(legend_corner(&pts_all, (x0, x1), (y0, y1)))
            .draw()?;
    }
    Ok(())
}

/// The corner of the plot where the legend hides the fewest points: of the four corner
/// boxes (40% of the width, 45% of the height), the emptiest; upper right on ties.
fn legend_corner(
    pts: &[(f64, f64)],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    let (w, h) = ((x1 - x0).max(1e-300), (y1 - y0).max(1e-300));
    let count = |right: bool, upper: bool| {
        pts.iter()
            .filter(|&&(x, y)| {
                let (u, v) = ((x - x0) / w, (y - y0) / h);
                (if right { u >= 0.6 } else { u <= 0.4 })
                    && (if upper { v >= 0.55 } else { v <= 0.45 })
            })
            .count()
    };
    [
        (SeriesLabelPosition::UpperRight, count(true, true)),
        (SeriesLabelPosition::UpperLeft, count(false, true)),
        (SeriesLabelPosition::LowerRight, count(true, false)),
        (SeriesLabelPosition::LowerLeft, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|(_, c)| *c)
    .map_or(SeriesLabelPosition::UpperRight, |(p, _)| p)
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

#[cfg(test)]
mod tests {
    use super::grid_for;

    #[test]
    fn a_chart_has_a_cell_for_every_panel_and_no_empty_row() {
        for count in 1..=20 {
            let (rows, cols) = grid_for(count, 2);
            assert!(rows * cols >= count, "{count}: {rows} x {cols}");
            assert!(
                (rows - 1) * cols < count,
                "{count}: an empty row in {rows} x {cols}"
            );
        }
        // The paper's five degrees keep their 3 x 2 layout; eight (k = 1..8) get 4 x 2.
        assert_eq!(grid_for(5, 2), (3, 2));
        assert_eq!(grid_for(8, 2), (4, 2));
        assert_eq!(grid_for(0, 2), (1, 1));
    }

    /// Seven ticks across an axis from `lo` to `hi` (log10 values on a log axis).
    fn ticks(lo: f64, hi: f64, log: bool) -> Vec<String> {
        (0..7)
            .map(|i| super::tick(lo + (hi - lo) * i as f64 / 6.0, log, hi - lo))
            .collect()
    }

    fn distinct(v: &[String]) -> bool {
        let mut w = v.to_vec();
        w.sort();
        w.dedup();
        w.len() == v.len()
    }

    #[test]
    fn ticks_on_a_narrow_axis_are_told_apart() {
        // An error-against-time axis from 34 s to 36 s (log): "34, 35, 35, 35" before.
        let t = ticks(34f64.log10(), 36f64.log10(), true);
        assert!(distinct(&t), "{t:?}");
        let t = ticks(1.0, 1.001, false);
        assert!(distinct(&t), "{t:?}");
        let t = ticks(2e-5, 2.4e-5, false);
        assert!(distinct(&t), "{t:?}");
        // A wide axis keeps its short labels.
        assert_eq!(super::tick(0.5, false, 10.0), "0.5");
        assert_eq!(super::tick(2.0, true, 4.0), "100");
    }

    #[test]
    fn the_legend_goes_where_it_hides_no_curve() {
        use plotters::prelude::SeriesLabelPosition as P;
        // Curves crowding the upper right (k = 5's, say) push the legend elsewhere.
        let pts: Vec<(f64, f64)> = (0..50).map(|i| (0.7 + 0.006 * i as f64, 0.9)).collect();
        let pos = super::legend_corner(&pts, (0.0, 1.0), (0.0, 1.0));
        assert!(!matches!(pos, P::UpperRight));
        let low: Vec<(f64, f64)> = (0..50).map(|i| (0.02 * i as f64, 0.1)).collect();
        assert!(matches!(
            super::legend_corner(&low, (0.0, 1.0), (0.0, 1.0)),
            P::UpperRight
        ));
    }
}
