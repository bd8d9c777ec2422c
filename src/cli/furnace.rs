//! `normfit furnace --n N --k K --Q Q --use phong|microfacet|blinn-brdf [--angles 0,30,60,80]
//! [--method exact|paper|fit | --fit FILE] [--json]`: the white-furnace test.

use super::coef::Source;
use normfit::Result;
use normfit::furnace::{self, Use};
use normfit::io::fmt_f64;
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
    let rows = a
        .angles
        .iter()
        .map(|&deg| furnace::albedo(m.at.n, m.at.k, m.at.q, a.use_, v.coef, deg))
        .collect::<Result<Vec<_>>>()?;
    let out = if a.json {
        let rows: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "theta_i_deg": r.theta_i_deg, "albedo": r.albedo, "albedo_err": r.albedo_err,
                })
            })
            .collect();
        serde_json::json!({
            "n": m.at.n, "k": m.at.k, "Q": m.at.q, "use": a.use_.name(), "method": v.method,
            "coef": v.coef, "rows": rows,
        })
        .to_string()
            + "\n"
    } else {
        let mut s = format!(
            "white furnace: n = {}, k = {}, Q = {}, {} use, coef = {} ({})\ntheta_i_deg,albedo,albedo_err\n",
            fmt_f64(m.at.n),
            fmt_f64(m.at.k),
            fmt_f64(m.at.q),
            a.use_.name(),
            fmt_f64(v.coef),
            v.source
        );
        for r in &rows {
            s += &format!(
                "{},{},{:.1e}\n",
                fmt_f64(r.theta_i_deg),
                fmt_f64(r.albedo),
                r.albedo_err
            );
        }
        s
    };
    super::write_output(Path::new("-"), &out)
}
