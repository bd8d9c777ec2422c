//! `normfit reproduce` as a library pipeline: the paper's training grids, the paper's two fits at
//! the paper's settings (population 300 / 400, 1000 generations, everything else gplearn's
//! defaults; the best R^2 of seeds 0..19), the report and the generated Rust
//! (`normalization.rs`). The CLI parses its flags and calls [`run`].

use crate::dataset::Dataset;
use crate::gp::{Hooks, Params};
use crate::grid::{self, Range, Spec};
use crate::io::{csv_text, fmt_f64};
use crate::record::{self, FitRecord, RecordOptions};
use crate::report::{self, Options};
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// Seeds tried per range at the paper's settings.
pub const SEEDS: u64 = 20;

/// What to reproduce, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Reproduce {
    /// The fits, the report and the generated Rust.
    pub out: PathBuf,
    /// The training grids.
    pub data_dir: PathBuf,
    /// Few generations and seeds (for tests): not the paper's settings.
    pub quick: bool,
    /// Fits fitted elsewhere that join the report and get their own generated Rust (the
    /// committed `fits/best_full.json`); read, never written.
    pub extra_fits: Vec<PathBuf>,
}

/// Runs the reproduction; `progress` gets one line per step.
pub fn run(cfg: &Reproduce, progress: &(dyn Fn(&str) + Sync)) -> Result<()> {
    let t0 = Instant::now();
    let data_dir = &cfg.data_dir;
    crate::io::ensure_dir(&cfg.out)?;
    crate::io::ensure_dir(data_dir)?;
    let (generations, seeds) = if cfg.quick {
        (30, 2)
    } else {
        (crate::paper::GENERATIONS, SEEDS)
    };
    let mut fit_paths = Vec::new();
    for (range, population) in [Range::Low, Range::High].map(|r| (r, crate::paper::population(r))) {
        let path = data_dir.join(format!("grid_{}.csv", range.name()));
        let rows = grid::compute(&Spec::paper(range).points())?;
        crate::io::write_atomic(
            &path,
            grid::to_csv(&rows, grid::Layout::default())?.as_bytes(),
        )?;
        progress(&format!("wrote {} ({} rows)", path.display(), rows.len()));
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
                progress(&format!("{} range, population {population}, {generations} generations, seed {s}: R^2 {:.6} ({:.2} s)",
                    range.name(),
                    rec.r2,
                    rec.wall_s
                ));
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
        let out = cfg.out.join(format!("paper_{}.json", range.name()));
        best.save(&out)?;
        let csv = csv_text(
            &["random_state", "r2", "raw_fitness", "length", "wall_s"],
            &rows,
        )?;
        crate::io::write_atomic(
            &cfg.out.join(format!("seeds_{}.csv", range.name())),
            csv.as_bytes(),
        )?;
        progress(&format!(
            "{} <- seed {} (best R^2 {} of {seeds} seeds)",
            out.display(),
            best.random_state.map_or("?".into(), |s| s.to_string()),
            fmt_f64(best.r2)
        ));
        fit_paths.push(out);
    }
    let opts = Options {
        paper: true,
        quick: cfg.quick,
        ..Options::default()
    };
    let mut report_fits = fit_paths.clone();
    report_fits.extend(cfg.extra_fits.iter().cloned());
    report::write_report(&report_fits, &cfg.out, &opts, &|s| {
        progress(&format!("report: {s}"))
    })?;
    let rs = cfg.out.join("normalization.rs");
    let fits = crate::codegen::load_fits(&fit_paths)?;
    crate::io::write_atomic(&rs, crate::codegen::generate(&fits, None, None)?.as_bytes())?;
    progress(&format!("wrote {}", rs.display()));
    for extra in &cfg.extra_fits {
        let stem = extra
            .file_stem()
            .map_or("fit".into(), |s| s.to_string_lossy());
        let rs = cfg.out.join(format!("{stem}.rs"));
        let fits = crate::codegen::load_fits(std::slice::from_ref(extra))?;
        crate::io::write_atomic(&rs, crate::codegen::generate(&fits, None, None)?.as_bytes())?;
        progress(&format!("wrote {}", rs.display()));
    }
    progress(&format!(
        "done in {:.1} s: {}",
        t0.elapsed().as_secs_f64(),
        cfg.out.join("report.md").display()
    ));
    Ok(())
}
