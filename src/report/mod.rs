//! `normfit report`: R^2 and residual reports of fits, Tables 1 and 2 beside the paper's, error
//! against run time, and the stability of the integral and of each fit at its domain's edges.
//!
//! A report is a typed data model computed once ([`model::build`], from the fit records and the
//! library; nothing is copied from a previous run), then rendered ([`write_report`]): `markdown`
//! (`report.md`), `csv_out` (the CSV tables, through the csv crate) and, with the `plots`
//! feature, `charts` (PNG charts drawn by `plots`). `tables` holds the numerical work; its rows
//! are the model's ([`Table1Row`], [`Table2Row`], [`Residuals`], [`Edge`], [`StabilityRow`]).

#[cfg(feature = "plots")]
mod charts;
mod csv_out;
pub mod family;
pub mod inputs;
mod markdown;
pub mod model;
#[cfg(feature = "plots")]
mod plots;
mod tables;

use crate::error::Result;
use crate::io::write_atomic;
use crate::paper;
pub use model::{FitReport, Options, Report};
use std::path::{Path, PathBuf};
pub use tables::{Edge, Residuals, StabilityRow, Table1Row, Table2Row};

/// The paper's reported R^2 for a fit whose Q range is `(lo, hi)`.
pub fn paper_r2(q_range: Option<(f64, f64)>) -> Option<f64> {
    let (lo, hi) = q_range?;
    Some(match crate::grid::Range::covering(lo, hi)? {
        crate::grid::Range::Low => paper::R2_LOW,
        crate::grid::Range::High => paper::R2_HIGH,
    })
}

/// Computes the report of `fit_paths` and writes it into `out` (`report.md`, the CSV tables,
/// and the charts when the `plots` feature is on); `progress` receives one line per step.
pub fn write_report(
    fit_paths: &[PathBuf],
    out: &Path,
    opts: &Options,
    progress: &dyn Fn(&str),
) -> Result<Report> {
    let fits = model::load_fits(fit_paths, opts)?;
    // Held until every file is written: no second report mixes its files in.
    let _writer = crate::io::FolderWriter::hold(out)?;
    let report = model::build(fits, opts, progress)?;
    csv_out::write_all(&report, out)?;
    #[cfg(feature = "plots")]
    {
        progress("charts");
        charts::draw_all(&report, out)?;
    }
    let md = markdown::render(&report, cfg!(feature = "plots"), out);
    write_atomic(&out.join("report.md"), md.as_bytes())?;
    Ok(report)
}
