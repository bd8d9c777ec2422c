//! `normfit coef --n N --k K --Q Q [--use phong|microfacet|blinn-brdf] [--method exact|paper|fit |
//! --fit FILE] [--json]`

use normfit::furnace::Use;
use normfit::integral::{self, Normalization};
use normfit::material::Coefficient;
use normfit::record::Fit;
use normfit::{Error, Result, io::fmt_f64, lobe, paper};
use std::path::{Path, PathBuf};

/// A material's n, k and Q (shared with `furnace` and `sample`).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct Point {
    /// Specular exponent n (> 0).
    #[arg(long, value_parser = super::number(lobe::check_n), allow_hyphen_values = true)]
    pub n: f64,
    /// Degree k of the angle-based lobe (> 0).
    #[arg(long, value_parser = super::number(lobe::check_k), allow_hyphen_values = true)]
    pub k: f64,
    /// Level Q at which the lobes coincide (0 < Q < 1).
    #[arg(long = "Q", visible_alias = "q", value_parser = super::number(lobe::check_q), allow_hyphen_values = true)]
    pub q: f64,
}

impl Point {
    /// The material (each field was checked when parsed).
    pub fn material(&self) -> normfit::Material {
        normfit::Material {
            n: self.n,
            k: self.k,
            q: self.q,
        }
    }
}

/// The material and where its coefficient comes from (shared with `furnace`).
#[derive(Debug, Clone, clap::Args)]
pub struct Source {
    #[command(flatten)]
    pub at: Point,
    /// exact: the integral (closed form or quadrature); paper: the paper's fitted formulas;
    /// fit: normfit's single formula (fits/best_full.json, built in). [default: exact]
    #[arg(long, value_enum, conflicts_with = "fit")]
    pub method: Option<Method>,
    /// A fit record: that fit's formula, inside its domain only (outside it: exit 2 naming the
    /// bound).
    #[arg(long)]
    pub fit: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    material: Source,
    /// The use the coefficient is for: phong and microfacet take the paper's coefficient (the
    /// default), blinn-brdf the plain BRDF c F(theta_h)'s.
    #[arg(long = "use")]
    use_: Option<Use>,
    /// Print one JSON object: n, k, Q, use, method, coef (and int, int_err for exact; fit for --fit).
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    Exact,
    Paper,
    /// The one formula over Q in [0.1, 0.9], k in [1, 5], n in [k+1, 1000]: fits/best_full.json.
    Fit,
}

/// `fits/best_full.json`, built into the binary so `--method fit` works from anywhere.
const BEST_FULL: &str = include_str!("../../fits/best_full.json");

/// A coefficient, how it was obtained, and with `exact` the integral.
pub struct Value {
    /// The coefficient and its source.
    pub of: Coefficient,
    /// With `exact`: the integral.
    pub exact: Option<integral::Coef>,
}

/// A fit's value at the material, its domain and normalization enforced.
fn fit_value(fit: &Fit, m: &Source, norm: Normalization) -> Result<f64> {
    if fit.record.normalization != norm {
        return Err(Error::param(
            "use",
            norm.name(),
            &format!(
                "the normalization {} fits ({})",
                fit.path.display(),
                fit.record.normalization.name()
            ),
        ));
    }
    fit.check_domain(m.at.n, m.at.k, m.at.q)?;
    Ok(fit.eval(&[m.at.material()])?[0])
}

impl Source {
    /// The coefficient of `norm` for the material, by the method asked for.
    pub fn coefficient(&self, norm: Normalization) -> Result<Value> {
        if let Some(path) = &self.fit {
            let fit = Fit::load(path)?;
            return Ok(Value {
                of: Coefficient {
                    coef: fit_value(&fit, self, norm)?,
                    method: "fit",
                    source: path.display().to_string(),
                },
                exact: None,
            });
        }
        Ok(match self.method.unwrap_or(Method::Exact) {
            Method::Exact => {
                let c = integral::coef_for(self.at.n, self.at.k, self.at.q, norm)?;
                Value {
                    of: Coefficient {
                        coef: c.coef,
                        method: "exact",
                        source: "exact".into(),
                    },
                    exact: Some(c),
                }
            }
            Method::Fit => {
                let fit = Fit::parse(BEST_FULL, Path::new("fits/best_full.json"))?;
                Value {
                    of: Coefficient {
                        coef: fit_value(&fit, self, norm)?,
                        method: "fit",
                        source: "fits/best_full.json".into(),
                    },
                    exact: None,
                }
            }
            Method::Paper => {
                if norm != Normalization::Paper {
                    return Err(Error::param(
                        "method",
                        "paper",
                        &format!(
                            "exact or --fit for {} (the paper's formula is the paper's coefficient)",
                            norm.name()
                        ),
                    ));
                }
                Value {
                    of: Coefficient {
                        coef: paper::paper_coef(self.at.n, self.at.k, self.at.q)?,
                        method: "paper",
                        source: "paper formula".into(),
                    },
                    exact: None,
                }
            }
        })
    }
}

pub fn run(a: Args) -> Result<()> {
    let m = &a.material;
    let norm = a.use_.map_or(Normalization::Paper, Use::normalization);
    let v = m.coefficient(norm)?;
    let use_name = a.use_.map_or("phong, microfacet", Use::name);
    let line = if a.json {
        let mut j = serde_json::json!({
            "n": m.at.n, "k": m.at.k, "Q": m.at.q, "method": v.of.method, "coef": v.of.coef,
        });
        // The contract keys stay as they were; `use` only when asked for.
        if let Some(u) = a.use_ {
            j["use"] = serde_json::json!(u.name());
        }
        if let Some(c) = v.exact {
            j["int"] = serde_json::json!(c.int.value);
            j["int_err"] = serde_json::json!(c.int.err);
        }
        if let Some(f) = &m.fit {
            j["fit"] = serde_json::json!(f.display().to_string());
        }
        j.to_string()
    } else {
        match v.exact {
            Some(c) => format!(
                "coef = {} (+- {:.1e}); Int = {} (+- {:.1e}, {}); for {use_name}",
                fmt_f64(c.coef),
                c.coef_err,
                fmt_f64(c.int.value),
                c.int.err,
                c.int.method.name()
            ),
            None => format!(
                "coef = {} ({}); for {use_name}",
                fmt_f64(v.of.coef),
                v.of.source
            ),
        }
    };
    super::write_output(Path::new("-"), &(line + "\n"))
}
