//! Fit files (`fits/*.json`, written by `normfit fit`): loading and evaluating their programs.

use crate::error::{Error, Result};
use crate::gp::{Columns, Evaluator, Program};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One generation of a fit's log, as far as the report needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct LogEntry {
    /// Generation index.
    pub generation: usize,
    /// Best raw fitness.
    pub best_fitness: f64,
    /// The best program, in gplearn syntax.
    pub best_program: String,
    /// Seconds since the start of the fit.
    pub elapsed_s: f64,
}

/// A loaded fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The file's stem (`paper_low` for `fits/paper_low.json`).
    pub name: String,
    /// The file.
    pub path: PathBuf,
    /// The program.
    pub program: Program,
    /// Feature names, in program order (X0, X1, ...).
    pub features: Vec<String>,
    /// The training data file, as recorded.
    pub data: String,
    /// Target column.
    pub target: String,
    /// Reported R^2.
    pub r2: f64,
    /// Reported raw fitness.
    pub raw_fitness: f64,
    /// Metric name.
    pub metric: String,
    /// Engine that produced it (`normfit` or `gplearn`).
    pub engine: String,
    /// Population size and generations of the settings.
    pub population_size: u64,
    /// Generations asked for.
    pub generations: u64,
    /// Seed.
    pub random_state: Option<u64>,
    /// Wall time of the fit.
    pub wall_s: f64,
    /// Per-generation log.
    pub log: Vec<LogEntry>,
    /// Training range of each feature: `[lo, hi]`.
    pub domain: Vec<(String, f64, f64)>,
    /// The smallest `n - k` of the training rows (a fit trained on `n >= k + 1` only covers that).
    pub n_minus_k_min: Option<f64>,
}

fn field<'a>(v: &'a Value, path: &Path, key: &str) -> Result<&'a Value> {
    v.get(key)
        .filter(|x| !x.is_null())
        .ok_or_else(|| Error::data(path.display(), format!("missing field '{key}'")))
}

fn number(v: &Value, path: &Path, key: &str) -> Result<f64> {
    let x = field(v, path, key)?;
    match x {
        Value::Number(n) => n.as_f64(),
        Value::String(s) => s.parse().ok(),
        _ => None,
    }
    .ok_or_else(|| Error::data(path.display(), format!("field '{key}' is not a number")))
}

fn text(v: &Value, path: &Path, key: &str) -> Result<String> {
    field(v, path, key)?
        .as_str()
        .map(str::to_string)
        .ok_or_else(|| Error::data(path.display(), format!("field '{key}' is not a string")))
}

impl Fit {
    /// Loads a fit file; a typed error names the file and the missing or malformed field.
    pub fn load(path: &Path) -> Result<Fit> {
        let body = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Fit::parse(&body, path)
    }

    /// A fit from the text of a fit file (`path` names it in messages).
    pub fn parse(body: &str, path: &Path) -> Result<Fit> {
        let v: Value = serde_json::from_str(body)
            .map_err(|e| Error::data(path.display(), format!("not valid JSON: {e}")))?;
        let features: Vec<String> = field(&v, path, "features")?
            .as_array()
            .and_then(|a| a.iter().map(|x| x.as_str().map(str::to_string)).collect())
            .ok_or_else(|| {
                Error::data(path.display(), "field 'features' is not a list of names")
            })?;
        let program = Program::parse(&text(&v, path, "program")?, Some(&features))
            .map_err(|e| Error::data(path.display(), format!("field 'program': {e}")))?;
        crate::gp::regressor::check_features(&program, features.len())
            .map_err(|e| Error::data(path.display(), format!("field 'program': {e}")))?;
        let settings = field(&v, path, "settings")?;
        let log = match v.get("log").and_then(Value::as_array) {
            Some(entries) => entries
                .iter()
                .map(|e| {
                    Ok(LogEntry {
                        generation: number(e, path, "gen")? as usize,
                        best_fitness: number(e, path, "best_fitness").unwrap_or(f64::NAN),
                        best_program: text(e, path, "best_program")?,
                        elapsed_s: number(e, path, "elapsed_s")?,
                    })
                })
                .collect::<Result<Vec<_>>>()?,
            None => return Err(Error::data(path.display(), "missing field 'log'")),
        };
        let domain = match v.get("domain").and_then(Value::as_object) {
            Some(m) => m
                .iter()
                .map(|(k, r)| {
                    let lo = r.get(0).and_then(Value::as_f64);
                    let hi = r.get(1).and_then(Value::as_f64);
                    match (lo, hi) {
                        (Some(lo), Some(hi)) => Ok((k.clone(), lo, hi)),
                        _ => Err(Error::data(
                            path.display(),
                            format!("field 'domain.{k}' is not [lo, hi]"),
                        )),
                    }
                })
                .collect::<Result<Vec<_>>>()?,
            None => return Err(Error::data(path.display(), "missing field 'domain'")),
        };
        Ok(Fit {
            name: path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            path: path.to_path_buf(),
            program,
            features,
            data: text(&v, path, "data")?,
            target: text(&v, path, "target")?,
            r2: number(&v, path, "r2")?,
            raw_fitness: number(&v, path, "raw_fitness")?,
            metric: text(settings, path, "metric").unwrap_or_else(|_| "mean absolute error".into()),
            engine: v
                .get("engine")
                .and_then(Value::as_str)
                .unwrap_or("normfit")
                .to_string(),
            population_size: number(settings, path, "population_size")? as u64,
            generations: number(settings, path, "generations")? as u64,
            random_state: v.get("random_state").and_then(Value::as_u64),
            wall_s: number(&v, path, "wall_s")?,
            log,
            domain,
            n_minus_k_min: v.get("n_minus_k_min").and_then(Value::as_f64),
        })
    }

    /// The training range of feature `name`, if recorded.
    pub fn range(&self, name: &str) -> Option<(f64, f64)> {
        self.domain
            .iter()
            .find(|(k, _, _)| k == name)
            .map(|&(_, lo, hi)| (lo, hi))
    }

    /// Whether the fit was trained on `n >= k + 1` only (then it covers only that).
    pub fn needs_n_above_k(&self) -> bool {
        self.n_minus_k_min.is_some_and(|d| d >= 1.0 - 1e-9)
    }

    /// Whether `(n, k, q)` lies in the fit's training domain.
    pub fn covers(&self, n: f64, k: f64, q: f64) -> bool {
        [("n", n), ("k", k), ("Q", q)]
            .iter()
            .all(|&(name, v)| self.range(name).is_none_or(|(lo, hi)| v >= lo && v <= hi))
            && (!self.needs_n_above_k() || n >= k + 1.0)
    }

    /// A typed error naming the first parameter of `(n, k, q)` outside the fit's domain.
    pub fn check_domain(&self, n: f64, k: f64, q: f64) -> Result<()> {
        for (p, v) in [("k", k), ("Q", q), ("n", n)] {
            if let Some((lo, hi)) = self.range(p) {
                let lo_text = if p == "n" && self.needs_n_above_k() {
                    "k + 1".to_string()
                } else {
                    crate::io::fmt_f64(lo)
                };
                let lo = if p == "n" && self.needs_n_above_k() {
                    lo.max(k + 1.0)
                } else {
                    lo
                };
                if !(v >= lo && v <= hi) {
                    return Err(Error::param(
                        p,
                        crate::io::fmt_f64(v),
                        &format!(
                            "{lo_text} <= {p} <= {} (the domain of {})",
                            crate::io::fmt_f64(hi),
                            self.path.display()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The domain in words: `n in [1, 1000], k in [1, 5], Q in [0.1, 0.4]` (and `n >= k + 1`).
    pub fn domain_text(&self) -> String {
        let mut parts: Vec<String> = ["n", "k", "Q"]
            .iter()
            .filter_map(|p| {
                self.range(p).map(|(lo, hi)| {
                    let lo = if *p == "n" && self.needs_n_above_k() {
                        "k + 1".to_string()
                    } else {
                        crate::io::fmt_f64(lo)
                    };
                    format!("{p} in [{lo}, {}]", crate::io::fmt_f64(hi))
                })
            })
            .collect();
        if parts.is_empty() {
            parts.push("unrestricted".into());
        }
        parts.join(", ")
    }

    /// Evaluates `program` (over this fit's features, which must be named n, k, Q) at the points.
    pub fn eval_points(&self, program: &Program, points: &[(f64, f64, f64)]) -> Result<Vec<f64>> {
        let cols: Vec<Vec<f64>> = self
            .features
            .iter()
            .map(|f| {
                let pick: fn(&(f64, f64, f64)) -> f64 = match f.as_str() {
                    "n" => |p| p.0,
                    "k" => |p| p.1,
                    "Q" => |p| p.2,
                    other => {
                        if crate::derived::quantity(other, 2.0, 1.0, 0.5).is_none() {
                            return Err(Error::data(
                                self.path.display(),
                                format!(
                                    "feature '{other}': expected n, k, Q or a derived quantity ({})",
                                    crate::derived::NAMES[..5].join(", ")
                                ),
                            ));
                        }
                        let name = other.to_string();
                        return Ok(points
                            .iter()
                            .map(|&(n, k, q)| {
                                crate::derived::quantity(&name, n, k, q).expect("checked name")
                            })
                            .collect());
                    }
                };
                Ok(points.iter().map(pick).collect())
            })
            .collect::<Result<_>>()?;
        Ok(Evaluator::new().eval(program, Columns::new(&cols, points.len())))
    }

    /// The fit's own program at the points.
    pub fn eval(&self, points: &[(f64, f64, f64)]) -> Result<Vec<f64>> {
        self.eval_points(&self.program, points)
    }
}
