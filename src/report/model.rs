//! The report as data: every figure `normfit report` shows, computed once from the fit records
//! and the library. The renderers (`markdown`, `csv_out` and, with the
//! `plots` feature, `charts`) only lay it out.

use super::inputs::{self, CheckFile, EngineRun, EnginesFile};
pub use super::inputs::{
    RenderCentre, RenderComparison, RenderRow, Renders, Srbench, SrbenchGroup,
};
use super::tables::{self, Edge, Residuals, StabilityRow, Table1Row, Table2Row};
use crate::accuracy::{self, Cell};
use crate::error::{Error, Result};
use crate::gp::Program;
use crate::material::Material;
use crate::record::Fit;
use crate::{integral, paper};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Report options.
#[derive(Debug, Clone)]
pub struct Options {
    /// The epicenter zone of Table 1: angles where `BF >= zone_level`.
    pub zone_level: f64,
    /// `fits/measurements/check_gplearn.json`, for gplearn's points on the error-against-time chart.
    pub gplearn_check: Option<PathBuf>,
    /// `fits/measurements/compare_engines.json` (scripts/compare_engines.py): the engines on the full domain.
    pub engines: Option<PathBuf>,
    /// `fits/measurements/furnace_render.json` (scripts/furnace_render.py): the lobe rendered in Mitsuba 3.
    pub renders: Option<PathBuf>,
    /// `fits/measurements/srbench/srbench.json` (scripts/srbench.py): the Feynman problems.
    pub srbench: Option<PathBuf>,
    /// The training data of every fit, instead of the one its record names.
    pub data: Option<PathBuf>,
    /// Include the paper's own sections: Table 1, the integral's stability table, the engines
    /// comparison and the check script's runs (`report --paper`, which `reproduce` passes).
    pub paper: bool,
    /// The fits are `reproduce --quick`'s (few generations and seeds): said at the top.
    pub quick: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            zone_level: 0.6,
            gplearn_check: Some(PathBuf::from("fits/measurements/check_gplearn.json")),
            engines: Some(PathBuf::from("fits/measurements/compare_engines.json")),
            renders: Some(PathBuf::from("fits/measurements/furnace_render.json")),
            srbench: Some(PathBuf::from("fits/measurements/srbench/srbench.json")),
            data: None,
            paper: false,
            quick: false,
        }
    }
}

pub use crate::record::Points;

/// A labelled curve `(x, y)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

/// One generation of a fit's error against run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimelineRow {
    /// Generation.
    pub generation: usize,
    /// Seconds since the run started.
    pub elapsed_s: f64,
    /// Best raw fitness.
    pub best_fitness: f64,
    /// R^2 of the generation's best program on the training rows.
    pub r2: f64,
    /// Its max energy error over the fit's whole domain.
    pub max_energy_error: f64,
}

/// The relative residual curves of one `k`: one curve per `Q`, against `n`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualPanel {
    /// Degree.
    pub k: f64,
    /// `Q = ...`: `(n, (fit - coef) / coef)`.
    pub curves: Vec<Curve>,
}

/// Max |relative residual| over the training rows of each `(Q, k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Row levels Q.
    pub q: Vec<f64>,
    /// Column degrees k.
    pub k: Vec<f64>,
    /// `values[row][col]`; NaN where the training data has no row.
    pub values: Vec<Vec<f64>>,
}

/// Everything the report says about one fit.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// The fit.
    pub fit: Fit,
    /// Its Table 2 cells, in words (inside its domain; the paper's definition, `n` from `k+1`).
    pub cells_text: String,
    /// The cells of its whole domain, in words, where they differ from Table 2's (its domain
    /// starts below `n = k+1`): what [`FitReport::max_energy_error`] is over.
    pub domain_text: Option<String>,
    /// Max energy error over its Table 2 cells.
    pub table2_max: f64,
    /// Residual statistics on its training data.
    pub residuals: Residuals,
    /// Its Table 2.
    pub table2: Vec<Table2Row>,
    /// Max energy error over its whole domain ([`accuracy::domain_cells`]).
    pub max_energy_error: f64,
    /// Problems at its domain's edges.
    pub edges: Vec<Edge>,
    /// Relative residual curves, one panel per k.
    pub residual_panels: Vec<ResidualPanel>,
    /// The residual heat map.
    pub heat_map: HeatMap,
    /// Error against run time, one row per generation.
    pub timeline: Vec<TimelineRow>,
    /// Its program simplified (`normfit formula`) and checked against it.
    pub formula: crate::formula::Formula,
}

/// A run's final error against its wall time (the across-fits chart).
#[derive(Debug, Clone, PartialEq)]
pub struct RunPoint {
    /// Series label (`normfit fits`, `gplearn (check_gplearn runs)`, ...).
    pub label: String,
    /// Wall time of the run.
    pub wall_s: f64,
    /// `1 - R^2` of its final program.
    pub one_minus_r2: f64,
    /// Its max energy error.
    pub max_energy_error: f64,
}

/// One engine and budget of `scripts/compare_engines.py`.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineGroup {
    /// Engine.
    pub engine: String,
    /// Threads of each run.
    pub threads: u64,
    /// `population x generations`, or `population, --max-time T`.
    pub budget: String,
    /// Runs.
    pub runs: usize,
    /// Median wall time.
    pub wall_s: f64,
    /// Median validation R^2.
    pub val_r2: f64,
    /// Median validation max energy error.
    pub val_err: f64,
    /// Best validation max energy error.
    pub best_err: f64,
    /// `(wall_s, validation max energy error)` of every run.
    pub points: Vec<(f64, f64)>,
}

/// The engines comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Engines {
    /// The JSON it came from.
    pub path: String,
    /// The task in words.
    pub task: String,
    /// Engine and budget groups, in order of first appearance.
    pub groups: Vec<EngineGroup>,
}

/// One use's white-furnace curves: albedo against incidence angle.
#[derive(Debug, Clone, PartialEq)]
pub struct FurnacePanel {
    /// The use.
    pub use_: crate::furnace::Use,
    /// `exact at <material>` and `<fit> at <material>` (fits of that use's coefficient only):
    /// `(theta_i in degrees, albedo)`.
    pub curves: Vec<Curve>,
}

/// The whole report.
#[derive(Debug, Clone)]
pub struct Report {
    /// The options it was computed with.
    pub options: Options,
    /// One entry per fit, in the order given.
    pub fits: Vec<FitReport>,
    /// Table 1 (with `paper`).
    pub table1: Option<Vec<Table1Row>>,
    /// Fig. 9: the energy error at k = 5, Q = 0.5 against n, for the paper's formula and each fit
    /// that covers it.
    pub fig9: Vec<Curve>,
    /// The fits absent from Fig. 9, with the reason.
    pub fig9_absent: Vec<Absent>,
    /// The white-furnace test at the centre of each fit's domain, for the three uses.
    pub furnace: Vec<FurnacePanel>,
    /// Final errors against wall time: the fits and the check script's search runs.
    pub runs: Vec<RunPoint>,
    /// How many of `runs` come from the check script.
    pub n_check_runs: usize,
    /// The engines comparison, if its JSON was found.
    pub engines: Option<Engines>,
    /// The Mitsuba 3 renders, if their JSON was found.
    pub renders: Option<Renders>,
    /// The Feynman problems, if their JSON was found.
    pub srbench: Option<Srbench>,
    /// The stiff and extreme cases of the integral (with `paper`).
    pub stability: Option<Vec<StabilityRow>>,
}

/// Sample exponents in `[lo, hi]`: the integers up to 10 there, then log-spaced.
fn sample_n(lo: f64, hi: f64) -> Vec<f64> {
    let mut v: Vec<f64> = vec![lo];
    v.extend((1..=10).map(f64::from).filter(|&n| n > lo && n < hi));
    let mut x = v.last().copied().unwrap_or(lo).max(lo);
    let ratio = (hi / lo.max(1e-300)).powf(1.0 / 60.0).max(1.12);
    while x * ratio < hi {
        x *= ratio;
        v.push(x.round().max(x.min(10.0)));
    }
    v.push(hi);
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

fn residual_panels(fit: &Fit) -> Result<Vec<ResidualPanel>> {
    let norm = fit.record.normalization;
    fit.k_samples()
        .into_iter()
        .filter_map(|k| fit.n_span(k).map(|span| (k, span)))
        .map(|(k, (lo, hi))| {
            let ns = sample_n(lo, hi);
            let curves = fit
                .q_samples()
                .iter()
                .map(|&q| {
                    let p: Points = ns.iter().map(|&n| Material { n, k, q }).collect();
                    let v = fit.eval(&p)?;
                    let points = p
                        .iter()
                        .zip(v)
                        .map(|(&Material { n, .. }, fv)| {
                            let c = integral::coef_for(n, k, q, norm)?.coef;
                            Ok((n, (fv - c) / c))
                        })
                        .collect::<Result<Vec<_>>>()?;
                    Ok(Curve {
                        label: format!("Q = {q}"),
                        points,
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(ResidualPanel { k, curves })
        })
        .collect()
}

/// The index of the sample nearest to `v`.
fn nearest(samples: &[f64], v: f64) -> Option<usize> {
    (0..samples.len()).min_by(|&a, &b| (samples[a] - v).abs().total_cmp(&(samples[b] - v).abs()))
}

/// The data's own levels of a quantity where it has few ([`crate::record::distinct_levels`]),
/// else `samples` (each row then binned to its nearest).
fn levels(values: impl Iterator<Item = f64>, samples: Vec<f64>) -> Vec<f64> {
    crate::record::distinct_levels(values).unwrap_or(samples)
}

/// Max |relative residual| of the training rows, each binned to its `(Q, k)` level: the data's
/// own levels where it is a grid, else the nearest sample of the fit's domain; NaN where no row
/// falls.
fn heat_map(fit: &Fit, pts: &[Material], y: &[f64], pred: &[f64]) -> HeatMap {
    let qs = levels(pts.iter().map(|p| p.q), fit.q_samples());
    let ks = levels(pts.iter().map(|p| p.k), fit.k_samples());
    let mut values = vec![vec![f64::NAN; ks.len()]; qs.len()];
    for ((&Material { k, q, .. }, &yv), &pv) in pts.iter().zip(y).zip(pred) {
        if let (Some(r), Some(c)) = (nearest(&qs, q), nearest(&ks, k)) {
            let e = ((pv - yv) / yv).abs();
            let cell = &mut values[r][c];
            *cell = if cell.is_nan() { e } else { cell.max(e) };
        }
    }
    HeatMap {
        q: qs,
        k: ks,
        values,
    }
}

fn timeline(fit: &Fit, pts: &[Material], y: &[f64], cells: &[Cell]) -> Result<Vec<TimelineRow>> {
    let mut memo: HashMap<&str, (f64, f64)> = HashMap::new();
    fit.record
        .log
        .iter()
        .map(|l| {
            let (r2, e) = match memo.get(l.best_program.as_str()) {
                Some(v) => *v,
                None => {
                    let p = Program::parse(&l.best_program, Some(fit.features())).map_err(|e| {
                        Error::data(
                            fit.path.display(),
                            format!("field 'log' generation {}: {e}", l.generation),
                        )
                    })?;
                    let r2 = crate::gp::fitness::r2_score(y, &fit.eval_points(&p, pts)?, None);
                    let e = accuracy::program_max_energy_error(fit, &p, cells)?;
                    memo.insert(&l.best_program, (r2, e));
                    (r2, e)
                }
            };
            Ok(TimelineRow {
                generation: l.generation,
                elapsed_s: l.elapsed_s,
                best_fitness: l.best_fitness,
                r2,
                max_energy_error: e,
            })
        })
        .collect()
}

/// A fit's name and why it is left out of a figure.
pub type Absent = (String, String);

/// Fig. 9's curves, and the fits left out with the reason.
fn fig9(fits: &[Fit]) -> Result<(Vec<Curve>, Vec<Absent>)> {
    let (k, q) = (5.0, 0.5);
    let cell = Cell::new(q, k, 6.0)?;
    let energy = |coef: &[f64]| -> Vec<(f64, f64)> {
        cell.n
            .iter()
            .zip(coef.iter().zip(&cell.int))
            .map(|(&n, (c, i))| (n, c * 2.0 * std::f64::consts::PI * i - 1.0))
            .collect()
    };
    let pf: Vec<f64> = cell.n.iter().map(|&n| paper::coef_high(n, k, q)).collect();
    let mut curves = vec![Curve {
        label: "paper's formula".into(),
        points: energy(&pf),
    }];
    let mut absent = Vec::new();
    for f in fits {
        let why = if f.record.normalization != crate::integral::Normalization::Paper {
            Some(format!(
                "it fits the {} coefficient, not the paper's",
                f.record.normalization.name()
            ))
        } else {
            [6.0, 1000.0]
                .iter()
                .find_map(|&n| f.check_domain(n, k, q).err())
                .map(|e| format!("n in [6, 1000] at k = 5, Q = 0.5 is outside its domain ({e})"))
        };
        match why {
            Some(reason) => absent.push((f.name.clone(), reason)),
            None => curves.push(Curve {
                label: f.name.clone(),
                points: energy(&f.eval(&cell.points())?),
            }),
        }
    }
    Ok((curves, absent))
}

/// A material at the centre of a fit's domain: its middle degree and level, the geometric
/// middle of its n range there.
pub fn domain_centre(fit: &Fit) -> Option<Material> {
    let ks = fit.k_samples();
    let qs = fit.q_samples();
    let k = *ks.get(ks.len() / 2)?;
    let q = *qs.get(qs.len() / 2)?;
    let (lo, hi) = fit.n_span(k)?;
    let n = (lo.max(1e-300) * hi).sqrt().round().clamp(lo, hi);
    Some(Material { n, k, q })
}

fn furnace(fits: &[Fit]) -> Result<Vec<FurnacePanel>> {
    use crate::furnace::{Use, albedo};
    let angles: Vec<f64> = (0..18).map(|i| 5.0 * i as f64).collect();
    let curve = |label: String, m: Material, u: Use, c: f64| -> Result<Curve> {
        let points = angles
            .iter()
            .map(|&deg| Ok((deg, albedo(m.n, m.k, m.q, u, c, deg)?.albedo)))
            .collect::<Result<Vec<_>>>()?;
        Ok(Curve { label, points })
    };
    Use::ALL
        .iter()
        .map(|&u| {
            let mut curves = Vec::new();
            for f in fits {
                let Some(m) = domain_centre(f) else {
                    continue;
                };
                let at = format!(
                    "n = {}, k = {}, Q = {}",
                    crate::io::fmt_f64(m.n),
                    crate::io::fmt_f64(m.k),
                    crate::io::fmt_f64(m.q)
                );
                let exact = integral::coef_for(m.n, m.k, m.q, u.normalization())?.coef;
                let label = format!("exact at {at}");
                if !curves.iter().any(|c: &Curve| c.label == label) {
                    curves.push(curve(label, m, u, exact)?);
                }
                if f.record.normalization == u.normalization() {
                    let c = f.eval(&[m])?[0];
                    curves.push(curve(format!("{} at {at}", f.name), m, u, c)?);
                }
            }
            Ok(FurnacePanel { use_: u, curves })
        })
        .collect()
}

/// The check script's runs as points, their energy error over the Table 2 cells of their grid.
fn check_points(path: &Path, host: Option<&Fit>) -> Result<Vec<RunPoint>> {
    let Some(host) = host else {
        return Ok(Vec::new());
    };
    let names: Vec<String> = ["n", "k", "Q"].iter().map(|s| s.to_string()).collect();
    let mut probe = host.clone();
    probe.record.features = names.clone();
    probe.record.columns = names.clone();
    let Some(file) = inputs::load::<CheckFile>(path, "scripts/check_gplearn.py")? else {
        return Ok(Vec::new());
    };
    let runs = file.search_runs();
    if runs.is_empty() {
        return Ok(Vec::new());
    }
    let cells = |lo: f64, hi: f64| -> Result<Vec<Cell>> {
        let mut v = Vec::new();
        for q in accuracy::q_levels(lo, hi) {
            for k in 1..=5 {
                v.push(Cell::new(q, k as f64, k as f64 + 1.0)?);
            }
        }
        Ok(v)
    };
    let ((l0, l1), (h0, h1)) = (crate::paper::LOW_RANGE, crate::paper::HIGH_RANGE);
    let (low, high) = (cells(l0, l1)?, cells(h0, h1)?);
    let mut out = Vec::new();
    for run in runs {
        let grid_cells = if run.grid.contains("low") {
            &low
        } else {
            &high
        };
        let Ok(p) = Program::parse(run.program, Some(&names)) else {
            continue;
        };
        out.push(RunPoint {
            label: format!("{} (check_gplearn runs)", run.engine),
            wall_s: run.wall_s,
            one_minus_r2: 1.0 - run.r2,
            max_energy_error: accuracy::program_max_energy_error(&probe, &p, grid_cells)?,
        });
    }
    Ok(out)
}

fn engines(path: &Path) -> Result<Option<Engines>> {
    let Some(file) = inputs::load::<EnginesFile>(path, "scripts/compare_engines.py")? else {
        return Ok(None);
    };
    let runs = file.runs;
    let mut keys: Vec<(String, u64, String)> = Vec::new();
    for r in &runs {
        let k = r.key();
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    // numpy's median, as the script computes its own: the middle value, or the mean of the two
    // middle values of an even count.
    let median = |mut xs: Vec<f64>| -> f64 {
        xs.sort_by(f64::total_cmp);
        let n = xs.len();
        match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => xs[n / 2],
            _ => (xs[n / 2 - 1] + xs[n / 2]) / 2.0,
        }
    };
    let groups = keys
        .into_iter()
        .map(|k| {
            let rs: Vec<&EngineRun> = runs.iter().filter(|r| r.key() == k).collect();
            let get = |f: fn(&EngineRun) -> Option<f64>| -> Vec<f64> {
                rs.iter().filter_map(|r| f(r)).collect()
            };
            let errs = get(|r| r.val_max_energy_error);
            let (engine, threads, budget) = k;
            EngineGroup {
                runs: rs.len(),
                wall_s: median(get(|r| r.wall_s)),
                val_r2: median(get(|r| r.val_r2)),
                val_err: median(errs.clone()),
                best_err: errs.iter().copied().fold(f64::INFINITY, f64::min),
                points: rs
                    .iter()
                    .filter_map(|r| Some((r.wall_s?, r.val_max_energy_error?)))
                    .collect(),
                engine,
                threads,
                budget,
            }
        })
        .collect();
    Ok(Some(Engines {
        path: path.display().to_string(),
        task: file.task,
        groups,
    }))
}

/// Loads the fits (each overriding its data with `opts.data`), refusing two with one name
/// (their outputs would overwrite each other).
pub fn load_fits(fit_paths: &[PathBuf], opts: &Options) -> Result<Vec<Fit>> {
    if fit_paths.is_empty() {
        return Err(Error::param("fits", "(none)", "at least one fit file"));
    }
    let mut fits: Vec<Fit> = Vec::new();
    for p in fit_paths {
        let mut fit = Fit::load(p)?;
        if let Some(d) = &opts.data {
            fit.record.data = crate::record::absolute(d)?.display().to_string();
        }
        if !fit.data_path().is_file() {
            return Err(Error::RecordData {
                record: fit.path.display().to_string(),
                message: format!("{} is not a file", fit.data_path().display()),
            });
        }
        if let Some(other) = fits.iter().find(|f| f.name == fit.name) {
            return Err(Error::param(
                "fits",
                format!("{} and {}", other.path.display(), p.display()),
                "fit files with different names (the report's files are named after them)",
            ));
        }
        fits.push(fit);
    }
    Ok(fits)
}

/// Computes the report of `fits`; `progress` receives one line per step.
pub fn build(fits: Vec<Fit>, opts: &Options, progress: &dyn Fn(&str)) -> Result<Report> {
    if !(opts.zone_level > 0.0 && opts.zone_level < 1.0) {
        return Err(Error::param(
            "zone_level",
            crate::io::fmt_f64(opts.zone_level),
            "0 < level < 1",
        ));
    }
    let mut reports = Vec::new();
    for fit in &fits {
        progress(&format!(
            "{}: residuals, Table 2, edges, error against time",
            fit.name
        ));
        let (pts, y) = fit.training_data()?;
        let pred = fit.eval(&pts)?;
        let t2_cells = accuracy::table2_cells(fit)?;
        let table2 = tables::table2(fit, &t2_cells)?;
        let cells_text = accuracy::cells_text(&t2_cells);
        // NaN (shown as "-") when the domain holds no cell: never a 0 that reads as a perfect
        // fit.
        let table2_max = accuracy::worst(table2.iter().map(|r| r.fit));
        let (cells, domain_text, max_energy_error) = if accuracy::table2_leaves_out(fit) {
            let cells = accuracy::domain_cells(fit)?;
            let e = accuracy::max_energy_error(fit, &cells)?;
            let text = accuracy::cells_text(&cells);
            (cells, Some(text), e)
        } else {
            (t2_cells, None, table2_max)
        };
        reports.push(FitReport {
            cells_text,
            domain_text,
            table2_max,
            residuals: tables::residuals(&y, &pred),
            max_energy_error,
            table2,
            edges: tables::edges(fit)?,
            residual_panels: residual_panels(fit)?,
            heat_map: heat_map(fit, &pts, &y, &pred),
            timeline: timeline(fit, &pts, &y, &cells)?,
            formula: crate::formula::formula(fit)?,
            fit: fit.clone(),
        });
    }
    let table1 = if opts.paper {
        progress("Table 1 (the lobe's approximation error in the epicenter zone)");
        Some(tables::table1(opts.zone_level)?)
    } else {
        None
    };
    progress("Fig. 9, runs");
    let mut runs: Vec<RunPoint> = reports
        .iter()
        .map(|r| RunPoint {
            label: format!("{} fits", r.fit.record.engine),
            wall_s: r.fit.record.wall_s,
            one_minus_r2: 1.0 - r.residuals.r2,
            max_energy_error: r.max_energy_error,
        })
        .collect();
    let check = match (&opts.gplearn_check, opts.paper) {
        (Some(p), true) => check_points(p, fits.first())?,
        _ => Vec::new(),
    };
    let n_check_runs = check.len();
    runs.extend(check);
    let (fig9, fig9_absent) = fig9(&fits)?;
    progress("white furnace");
    Ok(Report {
        furnace: furnace(&fits)?,
        fig9,
        fig9_absent,
        engines: match (&opts.engines, opts.paper) {
            (Some(p), true) => engines(p)?,
            _ => None,
        },
        renders: match (&opts.renders, opts.paper) {
            (Some(p), true) => Renders::load(p)?,
            _ => None,
        },
        srbench: match (&opts.srbench, opts.paper) {
            (Some(p), true) => Srbench::load(p)?,
            _ => None,
        },
        stability: if opts.paper {
            progress("stability");
            Some(tables::stability()?)
        } else {
            None
        },
        options: opts.clone(),
        fits: reports,
        table1,
        runs,
        n_check_runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_low() -> Fit {
        Fit::load(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fits/paper_low.json"
        )))
        .unwrap()
    }

    #[test]
    fn the_model_recomputes_the_records_r2_and_covers_every_generation() {
        let fit = paper_low();
        let opts = Options {
            gplearn_check: None,
            engines: None,
            ..Options::default()
        };
        let r = build(vec![fit.clone()], &opts, &|_| {}).unwrap();
        let f = &r.fits[0];
        assert_eq!(f.residuals.r2, fit.record.r2);
        assert_eq!(f.timeline.len(), fit.record.log.len());
        // Table 2 of the low range: Q = 0.1..0.4 times k = 1..5.
        assert_eq!(f.table2.len(), 20);
        assert!(f.table2.iter().all(|row| row.q <= 0.4 + 1e-12));
        assert_eq!(
            f.table2_max,
            f.table2.iter().map(|row| row.fit).fold(0.0, f64::max)
        );
        // Its domain starts at n = 1, below k + 1: the domain-wide figure covers that part
        // too, so it is at least Table 2's, and the report names the cells it is over.
        assert!(
            f.max_energy_error >= f.table2_max,
            "{} {}",
            f.max_energy_error,
            f.table2_max
        );
        assert!(
            f.domain_text
                .as_deref()
                .is_some_and(|t| t.contains("n in [1, 1000]"))
        );
        // The last generation's best program is the record's program.
        let last = f.timeline.last().unwrap();
        assert_eq!(last.r2, fit.record.r2);
        assert_eq!(last.max_energy_error, f.max_energy_error);
        // One residual panel per k, one curve per Q level of the range.
        assert_eq!(f.residual_panels.len(), 5);
        assert!(f.residual_panels.iter().all(|p| p.curves.len() == 4));
        assert_eq!(f.heat_map.values.len(), 4);
        assert_eq!(r.runs.len(), 1);
        assert_eq!(r.n_check_runs, 0);
        // Fig. 9 is at Q = 0.5, outside the low range: only the paper's curve.
        assert_eq!(r.fig9.len(), 1);
    }

    #[test]
    fn two_fits_with_one_name_are_refused() {
        let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/fits/paper_low.json"));
        let e = load_fits(&[p.clone(), p], &Options::default()).unwrap_err();
        assert!(e.to_string().contains("different names"), "{e}");
    }
}
