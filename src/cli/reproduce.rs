//! `normfit reproduce [--out DIR] [--quick]`: the README's main job. Its outputs go under
//! `target/reproduce/` by default, so the tracked tree stays as it is; `--out fits` refreshes
//! the committed fits, report and generated Rust (and the grids in `data/`).
//!
//! grid -> the paper's two fits at the paper's settings (population 300 / 400, 1000 generations,
//! everything else gplearn's defaults; the best R^2 of seeds 0..19) -> report -> generated Rust
//! (`normalization.rs`).

use normfit::Result;
use normfit::reproduce::Reproduce;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory for the fits, the report and the generated Rust (`fits` refreshes the
    /// committed ones; the default leaves the tracked tree unchanged).
    #[arg(long, default_value = "target/reproduce")]
    out: PathBuf,
    /// Few generations and seeds (for tests): not the paper's settings.
    #[arg(long)]
    quick: bool,
    /// Where the training grids go (default: data/ for --out fits, else DIR/data).
    #[arg(long)]
    data_dir: Option<PathBuf>,
    /// The committed full-domain fit that joins the report (read only; skipped when absent).
    #[arg(long, default_value = "fits/best_full.json")]
    best_full: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    let data_dir = a.data_dir.clone().unwrap_or_else(|| {
        if a.out == Path::new("fits") {
            PathBuf::from("data")
        } else {
            a.out.join("data")
        }
    });
    let cfg = Reproduce {
        out: a.out,
        data_dir,
        quick: a.quick,
        extra_fits: if a.best_full.is_file() {
            vec![a.best_full]
        } else {
            Vec::new()
        },
    };
    normfit::reproduce::run(&cfg, &|s| normfit::say_err!("normfit reproduce: {s}"))
}
