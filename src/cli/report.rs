//! `normfit report --fits FILE.json [FILE.json ...] --out DIR [--data FILE.csv] [--zone-level L]`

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
    /// The training data of the fits, instead of the file each record names.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Table 1's epicenter zone: the angles where BF >= this level (0 < level < 1; default: the report's, 0.6).
    #[arg(long, value_parser = super::number(zone_level), allow_hyphen_values = true)]
    zone_level: Option<f64>,
    /// The check script's JSON, for gplearn's points on the error-against-time chart (skipped if
    /// absent) [default: fits/measurements/check_gplearn.json].
    #[arg(long)]
    gplearn_check: Option<PathBuf>,
    /// scripts/compare_engines.py's JSON, for the engines section (skipped if absent) [default:
    /// fits/measurements/compare_engines.json].
    #[arg(long)]
    engines: Option<PathBuf>,
    /// scripts/furnace_render.py's JSON, for the Mitsuba 3 renders (skipped if absent)
    /// [default: fits/measurements/furnace_render.json].
    #[arg(long)]
    renders: Option<PathBuf>,
    /// scripts/srbench.py's JSON, for the Feynman problems (skipped if absent) [default:
    /// fits/measurements/srbench/srbench.json].
    #[arg(long)]
    srbench: Option<PathBuf>,
    /// Include the paper's own sections: Table 1, the integral's stability table, the engines
    /// comparison and the check script's runs (reproduce passes it).
    #[arg(long)]
    paper: bool,
}

fn zone_level(v: f64) -> Result<f64> {
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(normfit::Error::param("zone-level", v, "0 < level < 1"))
    }
}

pub fn run(a: Args) -> Result<()> {
    // The fits of another integral family than the lobe: their own report.
    let loaded = a
        .fits
        .iter()
        .map(|p| normfit::record::Fit::load(p))
        .collect::<Result<Vec<_>>>()?;
    if loaded.iter().any(|f| f.family().is_some()) {
        normfit::say_err!("normfit report: measuring the fits against the exact integrals");
        let rep = normfit::report::family::compute(&loaded)?;
        normfit::report::family::write(&rep, &a.out)?;
        normfit::say_err!(
            "normfit report: wrote {}",
            a.out.join("report.md").display()
        );
        return Ok(());
    }
    let d = Options::default();
    let opts = Options {
        zone_level: a.zone_level.unwrap_or(d.zone_level),
        gplearn_check: a.gplearn_check.or(d.gplearn_check),
        engines: a.engines.or(d.engines),
        renders: a.renders.or(d.renders),
        srbench: a.srbench.or(d.srbench),
        data: a.data,
        paper: a.paper,
        quick: false,
    };
    let rep = report::write_report(&a.fits, &a.out, &opts, &|s| {
        normfit::say_err!("normfit report: {s}")
    })?;
    for f in &rep.fits {
        if let Some(w) = normfit::accuracy::large_error_warning(&f.fit.name, f.max_energy_error) {
            normfit::say_err!("normfit report: {w}");
        }
    }
    normfit::say_err!(
        "normfit report: wrote {}",
        a.out.join("report.md").display()
    );
    Ok(())
}
