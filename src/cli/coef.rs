//! `normfit coef --n N --k K --Q Q [--method exact|paper|fit | --fit FILE] [--json]`

use normfit::record::Fit;
use normfit::{integral, io::fmt_f64, lobe, paper};
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Specular exponent n (> 0).
    #[arg(long, value_parser = super::number(lobe::check_n), allow_hyphen_values = true)]
    n: f64,
    /// Degree k of the angle-based lobe (> 0).
    #[arg(long, value_parser = super::number(lobe::check_k), allow_hyphen_values = true)]
    k: f64,
    /// Level Q at which the lobes coincide (0 < Q < 1).
    #[arg(long = "Q", visible_alias = "q", value_parser = super::number(lobe::check_q), allow_hyphen_values = true)]
    q: f64,
    /// exact: the integral (closed form or quadrature); paper: the paper's fitted formulas;
    /// fit: normfit's single formula (fits/best_full.json, built in). [default: exact]
    #[arg(long, value_enum, conflicts_with = "fit")]
    method: Option<Method>,
    /// A fit record: that fit's formula, inside its domain only (outside it: exit 2 naming the
    /// bound).
    #[arg(long)]
    fit: Option<PathBuf>,
    /// Print one JSON object: n, k, Q, method, coef (and int, int_err for exact; fit for --fit).
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Method {
    Exact,
    Paper,
    /// The one formula over Q in [0.1, 0.9], k in [1, 5], n in [k+1, 1000]: fits/best_full.json.
    Fit,
}

/// `fits/best_full.json`, built into the binary so `--method fit` works from anywhere.
const BEST_FULL: &str = include_str!("../../fits/best_full.json");

/// A fit's value at the point, its domain enforced.
fn fit_value(fit: &Fit, a: &Args) -> normfit::Result<f64> {
    fit.check_domain(a.n, a.k, a.q)?;
    Ok(fit.eval(&[(a.n, a.k, a.q)])?[0])
}

pub fn run(a: Args) -> normfit::Result<()> {
    let line = if let Some(path) = &a.fit {
        let fit = Fit::load(path)?;
        let c = fit_value(&fit, &a)?;
        if a.json {
            serde_json::json!({
                "n": a.n, "k": a.k, "Q": a.q, "method": "fit", "fit": path.display().to_string(),
                "coef": c,
            })
            .to_string()
        } else {
            format!("coef = {} ({})", fmt_f64(c), path.display())
        }
    } else {
        match a.method.unwrap_or(Method::Exact) {
            Method::Exact => {
                let c = integral::coef(a.n, a.k, a.q)?;
                if a.json {
                    serde_json::json!({
                        "n": a.n, "k": a.k, "Q": a.q, "method": "exact", "coef": c.coef,
                        "int": c.int.value, "int_err": c.int.err,
                    })
                    .to_string()
                } else {
                    format!(
                        "coef = {} (+- {:.1e}); Int = {} (+- {:.1e}, {})",
                        fmt_f64(c.coef),
                        c.coef_err,
                        fmt_f64(c.int.value),
                        c.int.err,
                        c.int.method.name()
                    )
                }
            }
            Method::Fit => {
                let fit = Fit::parse(BEST_FULL, Path::new("fits/best_full.json"))?;
                let c = fit_value(&fit, &a)?;
                if a.json {
                    serde_json::json!({"n": a.n, "k": a.k, "Q": a.q, "method": "fit", "coef": c})
                        .to_string()
                } else {
                    format!("coef = {} (fits/best_full.json)", fmt_f64(c))
                }
            }
            Method::Paper => {
                let c = paper::paper_coef(a.n, a.k, a.q)?;
                if a.json {
                    serde_json::json!({"n": a.n, "k": a.k, "Q": a.q, "method": "paper", "coef": c})
                        .to_string()
                } else {
                    format!("coef = {} (paper formula)", fmt_f64(c))
                }
            }
        }
    };
    super::write_output(Path::new("-"), &(line + "\n"))
}
