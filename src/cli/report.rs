//! `normfit report --fits FILE.json [FILE.json ...] --out DIR [--zone-level L]`

use normfit::Result;
use normfit::report::{self, Options};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fit files written by `normfit fit` (or `sweep`, `reproduce`).
    #[arg(long, num_args = 1.., required = true)]
    fits: Vec<PathBuf>,
    /// Output directory for report.md, the CSV tables and the PNG charts.
    #[arg(long)]
    out: PathBuf,
    /// Table 1's epicenter zone: the angles where BF >= this level (0 < level < 1).
    #[arg(long, default_value_t = 0.6)]
    zone_level: f64,
    /// The check script's JSON, for gplearn's points on the error-against-time chart (skipped if absent).
    #[arg(long, default_value = "fits/check_gplearn.json")]
    gplearn_check: PathBuf,
    /// scripts/compare_engines.py's JSON, for the engines section (skipped if absent).
    #[arg(long, default_value = "fits/compare_engines.json")]
    engines: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    let opts = Options {
        zone_level: a.zone_level,
        gplearn_check: Some(a.gplearn_check),
        engines: Some(a.engines),
    };
    if !(opts.zone_level > 0.0 && opts.zone_level < 1.0) {
        return Err(normfit::Error::param(
            "zone-level",
            a.zone_level,
            "0 < level < 1",
        ));
    }
    report::write_report(&a.fits, &a.out, &opts, &|s| {
        eprintln!("normfit report: {s}")
    })?;
    eprintln!(
        "normfit report: wrote {}",
        a.out.join("report.md").display()
    );
    Ok(())
}
