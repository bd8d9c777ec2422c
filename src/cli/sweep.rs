//! `normfit sweep --data F --population-size LIST --generations LIST --seeds N --out DIR`
//!
//! A family of fits (every population size x generations x seed, everything else gplearn's
//! defaults) for the error-against-run-time chart of `normfit report`.

use super::fit::{GpArgs, fit_json};
use super::gpargs::DataArgs;
use clap::Parser as _;
use normfit::{Error, Result};
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    data: DataArgs,
    /// Population sizes, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    population_size: Vec<usize>,
    /// Generation counts, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    generations: Vec<usize>,
    /// Seeds per setting (random_state 0..N-1).
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Output directory: one fit JSON per run and sweep.csv.
    #[arg(long)]
    out: PathBuf,
}

/// gplearn's defaults as the fit command parses them.
#[derive(Debug, clap::Parser)]
struct Defaults {
    #[command(flatten)]
    gp: GpArgs,
}

pub fn run(a: Args) -> Result<()> {
    if a.seeds == 0 {
        return Err(Error::param("seeds", 0, ">= 1"));
    }
    normfit::io::ensure_dir(&a.out)?;
    let mut csv = String::from(
        "file,population_size,generations,random_state,raw_fitness,r2,length,wall_s\n",
    );
    let total = a.population_size.len() * a.generations.len() * a.seeds as usize;
    let mut done = 0;
    for &p in &a.population_size {
        for &g in &a.generations {
            for s in 0..a.seeds {
                let mut gp = Defaults::parse_from(["normfit"]).gp;
                gp.population_size = p;
                gp.generations = g;
                gp.random_state = Some(s);
                gp.verbose = 0;
                let json = fit_json(&a.data, &gp, None)?;
                let name = format!("sweep_p{p}_g{g}_s{s}.json");
                let text = serde_json::to_string_pretty(&json).expect("JSON") + "\n";
                normfit::io::write_atomic(&a.out.join(&name), text.as_bytes())?;
                done += 1;
                eprintln!(
                    "normfit sweep: [{done}/{total}] population {p}, {g} generations, seed {s}: R^2 {}, {:.2} s",
                    json["r2"],
                    json["wall_s"].as_f64().unwrap_or(0.0)
                );
                let _ = writeln!(
                    csv,
                    "{name},{p},{g},{s},{},{},{},{}",
                    json["raw_fitness"], json["r2"], json["length"], json["wall_s"]
                );
            }
        }
    }
    normfit::io::write_atomic(&a.out.join("sweep.csv"), csv.as_bytes())
}
