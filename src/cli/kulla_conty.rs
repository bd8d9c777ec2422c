//! `normfit kulla-conty --e E.json --e-avg E_AVG.json [--levels N] [--json]`: the white furnace
//! of GGX with Kulla-Conty compensation built from fits of ggx-albedo and ggx-albedo-avg.

use normfit::Result;
use normfit::io::fmt_f64;
use normfit::kulla_conty;
use normfit::record::Fit;
use std::path::{Path, PathBuf};

const AFTER: &str = "Output: the largest |compensated albedo - 1| over a levels x levels grid of roughness \
and mu inside both fits' domains (and where), the largest loss 1 - E of the uncompensated BRDF, then \
roughness,mu,single,compensated rows. --json: {\"worst\": {...}, \"worst_loss\", \"rows\": [...]}.";

#[derive(Debug, clap::Args)]
#[command(after_help = AFTER)]
pub struct Args {
    /// A fit of ggx-albedo: E(mu, roughness).
    #[arg(long)]
    e: PathBuf,
    /// A fit of ggx-albedo-avg: E_avg(roughness).
    #[arg(long)]
    e_avg: PathBuf,
    /// Levels of roughness and of mu (2 to 200).
    #[arg(long, default_value_t = 17, value_parser = clap::value_parser!(u16).range(2..=200))]
    levels: u16,
    /// Print the JSON object instead.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let f = kulla_conty::furnace(&Fit::load(&a.e)?, &Fit::load(&a.e_avg)?, a.levels as usize)?;
    let out = if a.json {
        serde_json::to_string(&f).map_err(|e| normfit::Error::data("json", e))? + "\n"
    } else {
        let w = &f.worst;
        let mut s = format!(
            "Kulla-Conty white furnace (F = 1): largest |albedo - 1| = {:.2e} at roughness {}, mu {} (uncompensated: largest loss 1 - E = {:.3})\nroughness,mu,single,compensated\n",
            (w.compensated - 1.0).abs(),
            fmt_f64(w.roughness),
            fmt_f64(w.mu),
            f.worst_loss
        );
        for r in &f.rows {
            s += &format!(
                "{},{},{},{}\n",
                fmt_f64(r.roughness),
                fmt_f64(r.mu),
                fmt_f64(r.single),
                fmt_f64(r.compensated)
            );
        }
        s
    };
    super::write_output(Path::new("-"), &out)
}
