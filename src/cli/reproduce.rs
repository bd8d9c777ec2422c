//! `normfit reproduce [--out DIR] [--quick]`: the README's main job.
//!
//! grid -> the paper's two fits at the paper's settings (population 300 / 400, 1000 generations,
//! everything else gplearn's defaults; the best R^2 of seeds 0..19) -> report -> generated Rust
//! (`normalization.rs`).

use normfit::dataset::Dataset;
use normfit::gp::{Hooks, Params};
use normfit::grid::{self, Range, Spec};
use normfit::io::{csv_text, fmt_f64};
use normfit::record::{self, FitRecord, RecordOptions};
use normfit::report::{self, Options};
use normfit::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory for the fits, the report and the generated Rust.
    #[arg(long, default_value = "fits")]
    out: PathBuf,
    /// Few generations and seeds (for tests): not the paper's settings.
    #[arg(long)]
    quick: bool,
    /// Where the training grids go (default: data/ for --out fits, else DIR/data).
    #[arg(long)]
    data_dir: Option<PathBuf>,
}

/// Seeds tried per range at the paper's settings.
pub const SEEDS: u64 = 20;

pub fn run(a: Args) -> Result<()> {
    let t0 = Instant::now();
    normfit::io::ensure_dir(&a.out)?;
    let data_dir = a.data_dir.clone().unwrap_or_else(|| {
        if a.out == Path::new("fits") {
            PathBuf::from("data")
        } else {
            a.out.join("data")
        }
    });
    normfit::io::ensure_dir(&data_dir)?;
    let (generations, seeds) = if a.quick {
        (30, 2)
    } else {
        (normfit::paper::GENERATIONS, SEEDS)
    };
    let mut fit_paths = Vec::new();
    for (range, population) in [Range::Low, Range::High].map(|r| (r, normfit::paper::population(r)))
    {
        let path = data_dir.join(format!("grid_{}.csv", range.name()));
        let rows = grid::compute(&Spec::paper(range).points())?;
        normfit::io::write_atomic(&path, grid::to_csv(&rows, false)?.as_bytes())?;
        normfit::say_err!(
            "normfit reproduce: wrote {} ({} rows)",
            path.display(),
            rows.len()
        );
        let features: Vec<String> = ["n", "k", "Q"].iter().map(|s| s.to_string()).collect();
        let src = Dataset::open(&path, Some(&features), Some("coef"), None)?;
        // Seeds run side by side, one thread each: cheaper than parallelizing each small
        // population, and the result of each seed is the same either way.
        let runs: Vec<FitRecord> = (0..seeds)
            .into_par_iter()
            .map(|s| {
                let params = Params {
                    population_size: population,
                    generations,
                    random_state: Some(s),
                    n_jobs: Some(1),
                    ..Params::default()
                };
                let rec = record::fit(&src, params, &RecordOptions::default(), Hooks::default())?;
                normfit::say_err!(
                    "normfit reproduce: {} range, population {population}, {generations} generations, seed {s}: R^2 {:.6} ({:.2} s)",
                    range.name(),
                    rec.r2,
                    rec.wall_s
                );
                Ok(rec)
            })
            .collect::<Result<_>>()?;
        let mut best: Option<FitRecord> = None;
        let mut rows: Vec<Vec<String>> = Vec::new();
        for (s, rec) in runs.into_iter().enumerate() {
            rows.push(vec![
                s.to_string(),
                fmt_f64(rec.r2),
                fmt_f64(rec.raw_fitness),
                rec.length.to_string(),
                fmt_f64(rec.wall_s),
            ]);
            // The best R^2 (a NaN never wins); the first seed on ties.
            if best.as_ref().is_none_or(|b| rec.r2 > b.r2) {
                best = Some(rec);
            }
        }
        let best = best.ok_or_else(|| Error::param("seeds", 0, ">= 1"))?;
        let out = a.out.join(format!("paper_{}.json", range.name()));
        best.save(&out)?;
        let csv = csv_text(
            &["random_state", "r2", "raw_fitness", "length", "wall_s"],
            &rows,
        )?;
        normfit::io::write_atomic(
            &a.out.join(format!("seeds_{}.csv", range.name())),
            csv.as_bytes(),
        )?;
        normfit::say_err!(
            "normfit reproduce: {} <- seed {} (best R^2 {} of {seeds} seeds)",
            out.display(),
            best.random_state.map_or("?".into(), |s| s.to_string()),
            fmt_f64(best.r2)
        );
        fit_paths.push(out);
    }
    let opts = Options {
        paper: true,
        quick: a.quick,
        ..Options::default()
    };
    // The single full-domain formula (issue 7) is fitted separately (`normfit fit ... --out
    // fits/best_full.json`, see the README); when present it joins the report beside the paper's.
    let best = a.out.join("best_full.json");
    let mut report_fits = fit_paths.clone();
    if best.exists() {
        report_fits.push(best.clone());
    }
    report::write_report(&report_fits, &a.out, &opts, &|s| {
        normfit::say_err!("normfit reproduce: report: {s}")
    })?;
    let rs = a.out.join("normalization.rs");
    let fits = normfit::codegen::load_fits(&fit_paths)?;
    normfit::io::write_atomic(
        &rs,
        normfit::codegen::generate(&fits, None, None)?.as_bytes(),
    )?;
    normfit::say_err!("normfit reproduce: wrote {}", rs.display());
    if best.exists() {
        let rs = a.out.join("best_full.rs");
        let fits = normfit::codegen::load_fits(std::slice::from_ref(&best))?;
        normfit::io::write_atomic(
            &rs,
            normfit::codegen::generate(&fits, None, None)?.as_bytes(),
        )?;
        normfit::say_err!("normfit reproduce: wrote {}", rs.display());
    }
    normfit::say_err!(
        "normfit reproduce: done in {:.1} s: {}",
        t0.elapsed().as_secs_f64(),
        a.out.join("report.md").display()
    );
    Ok(())
}
