//! `normfit kulla-conty --e E.json (--e-avg E_AVG.json | --e-avg-of-e) [--levels N] [--json]`:
//! the white furnace of GGX with Kulla-Conty compensation built from a fit of ggx-albedo and a
//! fit of ggx-albedo-avg, or the average of the fitted E.

use normfit::Result;
use normfit::kulla_conty;
use normfit::record::Fit;
use std::path::{Path, PathBuf};

const AFTER: &str = "Output: the largest |compensated albedo - 1| over a levels x levels grid of roughness \
and mu inside the fits' domains (and where), the largest loss 1 - E of the uncompensated BRDF, then \
roughness,mu,single,compensated rows; with --by-roughness, one row per roughness instead: \
roughness,e_avg,e_avg_of_e,e_error,worst,pass_lo,pass_hi (the E_avg used, the fitted E's average, \
E's own largest error, the largest |albedo - 1|, and the E_avg values for which every mu of the \
level is within --tolerance; \"none\" where no E_avg is: there only a better E passes). --json: \
{\"worst\": {...}, \"worst_loss\", \"tolerance\", \"by_roughness\": [...], \"e_avg_fitted\", \"levels_within\", \"levels_without_band\", \"rows\": [...]}. The \
fitted E is held in [0, 1]; with --e-avg-of-e the compensation's albedo is 1 - E itself, so the \
furnace measures E's error alone.";

#[derive(Debug, clap::Args)]
#[command(after_help = AFTER)]
pub struct Args {
    /// A fit of ggx-albedo: E(mu, roughness).
    #[arg(long)]
    e: PathBuf,
    /// A fit of ggx-albedo-avg: E_avg(roughness).
    #[arg(
        long,
        required_unless_present = "e_avg_of_e",
        conflicts_with = "e_avg_of_e"
    )]
    e_avg: Option<PathBuf>,
    /// E_avg as the average 2 int E mu dmu of the fitted E (what a renderer bakes into a 1D
    /// table from its E) instead of a fit of it.
    #[arg(long)]
    e_avg_of_e: bool,
    /// Levels of roughness and of mu (2 to 200).
    #[arg(long, default_value_t = 17, value_parser = clap::value_parser!(u16).range(2..=200))]
    levels: u16,
    /// The tolerance on |albedo - 1| that the pass bands are for (0 < T < 1).
    #[arg(long, default_value_t = kulla_conty::DEFAULT_TOLERANCE, value_parser = super::number(kulla_conty::check_tolerance), allow_hyphen_values = true)]
    tolerance: f64,
    /// One row per roughness level (E's own error, the E_avg used against the fitted E's
    /// average, the band of E_avg that passes) instead of one per point.
    #[arg(long)]
    by_roughness: bool,
    /// Print the JSON object instead.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let e = Fit::load(&a.e)?;
    let e_avg = a.e_avg.as_deref().map(Fit::load).transpose()?;
    let average = e_avg
        .as_ref()
        .map_or(kulla_conty::Average::OfE, kulla_conty::Average::Fit);
    let f = kulla_conty::furnace(&e, average, a.levels as usize, a.tolerance)?;
    let out = if a.json {
        serde_json::to_string(&f).map_err(|e| normfit::Error::data("json", e))? + "\n"
    } else {
        kulla_conty::to_text(&f, a.by_roughness)
    };
    super::write_output(Path::new("-"), &out)
}
