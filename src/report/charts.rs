//! The report's PNG charts from the [`Report`] model (the `plots` feature): residual panels and
//! heat maps per fit, Fig. 9, error against run time, the engines chart.

use super::model::{Curve, Engines, FitReport, Report, Srbench};
use super::plots::{Mark, Panel, Series, draw_panels, grid_for, heat_map};
use crate::error::Result;
use std::path::Path;

fn series(curves: &[Curve], mark: Mark) -> Vec<Series> {
    curves
        .iter()
        .map(|c| Series {
            label: c.label.clone(),
            points: c.points.clone(),
            mark,
        })
        .collect()
}

/// One series per label of `points`, in order of first appearance.
fn grouped(points: Vec<(String, (f64, f64))>) -> Vec<Series> {
    let mut labels: Vec<String> = Vec::new();
    for (l, _) in &points {
        if !labels.contains(l) {
            labels.push(l.clone());
        }
    }
    labels
        .into_iter()
        .map(|l| Series {
            points: points.iter().filter(|p| p.0 == l).map(|p| p.1).collect(),
            label: l,
            mark: Mark::Points,
        })
        .collect()
}

/// Adds `point` to the series labelled `label` (a new one, drawn as lines through points, if
/// there is none yet).
fn push_point(series: &mut Vec<Series>, label: String, point: (f64, f64)) {
    match series.iter_mut().find(|x| x.label == label) {
        Some(x) => x.points.push(point),
        None => series.push(Series {
            label,
            points: vec![point],
            mark: Mark::LinePoints,
        }),
    }
}

/// Draws every chart of the report into `out`.
pub fn draw_all(r: &Report, out: &Path) -> Result<()> {
    for f in &r.fits {
        draw_fit(f, out)?;
    }
    if r.options.paper || r.fig9.len() > 1 {
        draw_fig9(r, out)?;
    }
    draw_furnace_and_runs(r, out)?;
    if let Some(s) = &r.srbench {
        draw_srbench(s, out)?;
    }
    if let Some(e) = &r.engines {
        draw_engines(e, out)?;
    }
    Ok(())
}

/// One fit's residual panels, heat map and error against time.
fn draw_fit(f: &FitReport, out: &Path) -> Result<()> {
    let name = &f.fit.name;
    let panels: Vec<Panel> = f
        .residual_panels
        .iter()
        .map(|p| Panel {
            title: format!("{name}: k = {}", p.k),
            x_desc: "n (specular exponent)".into(),
            y_desc: "relative residual (fit - coef) / coef".into(),
            log_x: true,
            log_y: false,
            series: series(&p.curves, Mark::Line),
        })
        .collect();
    let grid = grid_for(panels.len(), 2);
    draw_panels(
        &out.join(format!("residuals_{name}.png")),
        &panels,
        grid,
        (1400, 450 * grid.0 as u32),
    )?;
    let h = &f.heat_map;
    heat_map(
        &out.join(format!("heatmap_{name}.png")),
        &format!("{name}: max |relative residual| over the training rows"),
        &h.q.iter().map(|q| format!("Q = {q}")).collect::<Vec<_>>(),
        &h.k.iter().map(|k| format!("k = {k}")).collect::<Vec<_>>(),
        &h.values,
        ("level Q", "degree k"),
        "max |relative residual| (log scale)",
    )?;
    let panel = |title: &str, y_desc: &str, pts: Vec<(f64, f64)>| Panel {
        title: format!("{name}: {title}"),
        x_desc: "elapsed wall time (s)".into(),
        y_desc: y_desc.into(),
        log_x: false,
        log_y: true,
        series: vec![Series {
            label: String::new(),
            points: pts,
            mark: Mark::Line,
        }],
    };
    let t = &f.timeline;
    draw_panels(
        &out.join(format!("error_vs_time_{name}.png")),
        &[
            panel(
                "best raw fitness",
                &format!("best raw fitness ({})", f.fit.record.settings.metric.name()),
                t.iter().map(|r| (r.elapsed_s, r.best_fitness)).collect(),
            ),
            panel(
                "1 - R^2",
                "1 - R^2 of the best program",
                t.iter().map(|r| (r.elapsed_s, 1.0 - r.r2)).collect(),
            ),
            panel(
                "max energy error",
                "max |coef * 2 pi * Int - 1|",
                t.iter()
                    .map(|r| (r.elapsed_s, r.max_energy_error))
                    .collect(),
            ),
        ],
        (1, 3),
        (1800, 560),
    )?;
    Ok(())
}

/// The paper's Fig. 9: the energy error at k = 5, Q = 0.5.
fn draw_fig9(r: &Report, out: &Path) -> Result<()> {
    draw_panels(
        &out.join("fig9.png"),
        &[Panel {
            title: "Energy error at k = 5, Q = 0.5 (paper's Fig. 9)".into(),
            x_desc: "n (specular exponent)".into(),
            y_desc: "coef * 2 pi * Int - 1".into(),
            log_x: false,
            log_y: false,
            series: series(&r.fig9, Mark::Line),
        }],
        (1, 1),
        (1100, 700),
    )?;
    Ok(())
}

/// The white furnace per use, and the runs' final errors against their time.
fn draw_furnace_and_runs(r: &Report, out: &Path) -> Result<()> {
    let furnace: Vec<Panel> = r
        .furnace
        .iter()
        .map(|p| Panel {
            title: format!("White furnace: {} use", p.use_.name()),
            x_desc: "incidence angle theta_i (degrees)".into(),
            y_desc: "directional albedo".into(),
            log_x: false,
            log_y: false,
            series: series(&p.curves, Mark::Line),
        })
        .collect();
    draw_panels(&out.join("furnace.png"), &furnace, (1, 3), (1800, 600))?;
    let pick = |f: fn(&super::model::RunPoint) -> f64| -> Vec<(String, (f64, f64))> {
        r.runs
            .iter()
            .map(|p| (p.label.clone(), (p.wall_s, f(p))))
            .collect()
    };
    draw_panels(
        &out.join("error_vs_time.png"),
        &[
            Panel {
                title: "Final 1 - R^2 against run time".into(),
                x_desc: "wall time of the run (s)".into(),
                y_desc: "1 - R^2".into(),
                log_x: true,
                log_y: true,
                series: grouped(pick(|p| p.one_minus_r2)),
            },
            Panel {
                title: "Final max energy error against run time".into(),
                x_desc: "wall time of the run (s)".into(),
                y_desc: "max |coef * 2 pi * Int - 1|".into(),
                log_x: true,
                log_y: true,
                series: grouped(pick(|p| p.max_energy_error)),
            },
        ],
        (1, 2),
        (1600, 650),
    )
}

/// The Feynman problems' solution rate against wall time: one curve per engine family through
/// its budgets.
fn draw_srbench(s: &Srbench, out: &Path) -> Result<()> {
    // Solution rate against wall time: one curve per engine family through its budgets.
    let panels: Vec<Panel> = [0.0, 0.01]
        .iter()
        .filter(|&&noise| s.summary.iter().any(|g| g.noise == noise))
        .map(|&noise| {
            let mut series: Vec<Series> = Vec::new();
            for g in s.summary.iter().filter(|g| g.noise == noise) {
                let Some(wall) = g.median_wall else { continue };
                let point = (wall, 100.0 * g.solution_rate);
                push_point(&mut series, format!("{} ({})", g.family, g.split), point);
            }
            for x in &mut series {
                x.points.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            Panel {
                title: format!(
                    "Feynman problems, {}: solved (test R^2 > 0.999) against time",
                    if noise == 0.0 {
                        "noise-free"
                    } else {
                        "1% noise"
                    }
                ),
                x_desc: "median wall time of a run (s)".into(),
                y_desc: "runs solved (%)".into(),
                log_x: true,
                log_y: false,
                series,
            }
        })
        .collect();
    if !panels.is_empty() {
        let cols = panels.len();
        draw_panels(
            &out.join("srbench_solution_rate.png"),
            &panels,
            (1, cols),
            (900 * cols as u32, 650),
        )?;
    }
    Ok(())
}

/// The engines' validation error against run time.
fn draw_engines(e: &Engines, out: &Path) -> Result<()> {
    // One curve per engine and thread count, through its budgets' medians by wall time.
    let mut series: Vec<Series> = Vec::new();
    for g in &e.groups {
        let label = format!(
            "{}, {} thread{}",
            g.engine,
            g.threads,
            if g.threads == 1 { "" } else { "s" }
        );
        push_point(&mut series, label, (g.wall_s, g.val_err));
    }
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    draw_panels(
        &out.join("engines_error_vs_time.png"),
        &[Panel {
            title: "Validation max energy error against run time, by engine (medians)".into(),
            x_desc: "median wall time of the fit (s)".into(),
            y_desc: "median max |coef_fit / coef - 1| on 10^4 unseen points".into(),
            log_x: true,
            log_y: true,
            series,
        }],
        (1, 1),
        (1100, 700),
    )?;
    Ok(())
}
