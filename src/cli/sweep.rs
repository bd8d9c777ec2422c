//! `normfit sweep --data F --population-size LIST --generations LIST --seeds N --out DIR`
//!
//! A family of fits (every population size x generations x seed, everything else gplearn's
//! defaults) for the error-against-run-time chart of `normfit report`.

use super::gpargs::DataArgs;
use super::gpargs::Purpose;
use normfit::gp::{Hooks, Params};
use normfit::io::{csv_text, fmt_f64};
use normfit::record::{self, RecordOptions};
use normfit::{Error, Result};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    data: DataArgs,
    /// Population sizes, comma-separated.
    #[arg(long, value_delimiter = ',', required = true, allow_hyphen_values = true, value_parser = super::whole::<usize>("population_size"))]
    population_size: Vec<usize>,
    /// Generation counts, comma-separated.
    #[arg(long, value_delimiter = ',', required = true, allow_hyphen_values = true, value_parser = super::whole::<usize>("generations"))]
    generations: Vec<usize>,
    /// Seeds per setting (random_state 0..N-1).
    #[arg(long, default_value_t = 3, allow_hyphen_values = true, value_parser = super::whole::<u64>("seeds"))]
    seeds: u64,
    /// Output directory: one fit JSON per run and sweep.csv.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    if a.seeds == 0 {
        return Err(Error::param("seeds", 0, ">= 1"));
    }
    let src = a.data.load(None, Purpose::Score)?;
    let settings = |population_size: usize, generations: usize, seed: u64| Params {
        population_size,
        generations,
        random_state: Some(seed),
        ..Params::default()
    };
    // Every setting is checked before the first run.
    for &p in &a.population_size {
        for &g in &a.generations {
            record::check_request(&src, &settings(p, g, 0), &RecordOptions::default())?;
        }
    }
    normfit::io::ensure_dir(&a.out)?;
    let mut rows: Vec<Vec<String>> = Vec::new();
    let total = a.population_size.len() * a.generations.len() * a.seeds as usize;
    for &p in &a.population_size {
        for &g in &a.generations {
            for s in 0..a.seeds {
                let rec = record::fit(
                    &src,
                    settings(p, g, s),
                    &RecordOptions::default(),
                    Hooks::default(),
                )?;
                let name = format!("sweep_p{p}_g{g}_s{s}.json");
                rec.save(&a.out.join(&name))?;
                normfit::say_err!(
                    "normfit sweep: [{}/{total}] population {p}, {g} generations, seed {s}: R^2 {}, {:.2} s",
                    rows.len() + 1,
                    fmt_f64(rec.r2),
                    rec.wall_s
                );
                rows.push(vec![
                    name,
                    p.to_string(),
                    g.to_string(),
                    s.to_string(),
                    fmt_f64(rec.raw_fitness),
                    fmt_f64(rec.r2),
                    rec.length.to_string(),
                    fmt_f64(rec.wall_s),
                ]);
            }
        }
    }
    let csv = csv_text(
        &[
            "file",
            "population_size",
            "generations",
            "random_state",
            "raw_fitness",
            "r2",
            "length",
            "wall_s",
        ],
        &rows,
    )?;
    normfit::io::write_atomic(&a.out.join("sweep.csv"), csv.as_bytes())
}
