//! `normfit furnace --n N --k K --Q Q --use phong|microfacet|blinn-brdf [--angles 0,30,60,80]
//! [--method exact|paper|fit | --fit FILE] [--json]`: the white-furnace test.

use super::coef::Source;
use normfit::Result;
use normfit::furnace::{self, Use};
use std::path::Path;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    material: Source,
    /// How the normalized lobe is used: phong (f = coef F(angle(r, l)), r the mirror direction),
    /// microfacet (the NDF D = coef F(theta_h) of f = D / (4 cos_i cos_o), G = F = 1) or
    /// blinn-brdf (f = c F(theta_h), c from `coef --use blinn-brdf`).
    #[arg(long = "use")]
    use_: Use,
    /// Incidence angles in degrees, comma-separated (0 <= theta_i < 90).
    #[arg(long, value_delimiter = ',', default_value = "0,30,60,80", value_parser = super::number(furnace::check_angle), allow_hyphen_values = true)]
    angles: Vec<f64>,
    /// Print {"n", "k", "Q", "use", "method", "coef", "rows": [{"theta_i_deg", "albedo", "albedo_err"}]}.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let m = &a.material;
    let v = m.coefficient(a.use_.normalization())?;
    let f = furnace::furnace(m.at.material(), a.use_, v.of, &a.angles)?;
    let out = if a.json {
        serde_json::to_string(&f).map_err(|e| normfit::Error::data("json", e))? + "\n"
    } else {
        furnace::to_text(&f)
    };
    super::write_output(Path::new("-"), &out)
}
