//! Fit the paper's low-range grid with the library, save the fit record, and print the Rust
//! normalization function generated from it.
//!
//! `cargo run --release --example fit_record -- [OUT_DIR]` (default: a temporary folder).

use normfit::prelude::*;
use std::path::PathBuf;

fn main() -> Result<()> {
    let dir = match std::env::args_os().nth(1) {
        Some(d) => PathBuf::from(d),
        None => std::env::temp_dir().join("normfit-example"),
    };
    let data = dir.join("grid_low.csv");
    save_grid(
        &data,
        &compute(&Spec::paper(Range::Low).points())?,
        Layout::default(),
    )?;

    let src = Dataset::open(&data, None, Some("coef"), None)?;
    // The paper's settings for this range (population 300, 1000 generations), one seed.
    let params = Params {
        population_size: normfit::paper::population(Range::Low),
        generations: normfit::paper::GENERATIONS,
        random_state: Some(5),
        ..Params::default()
    };
    let record = normfit::record::fit(&src, params, &RecordOptions::default(), Hooks::default())?;
    let path = dir.join("paper_low.json");
    record.save(&path)?;
    eprintln!(
        "{}: R^2 {:.6}, {} nodes, {:.2} s",
        path.display(),
        record.r2,
        record.length,
        record.wall_s
    );
    let fit = Fit::load(&path)?;
    print!("{}", generate(&[FitInfo::new(fit)?], None, None)?);
    Ok(())
}
