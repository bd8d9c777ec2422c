//! A material point of the paper: the Blinn-Phong exponent `n`, the lobe's degree `k` and the
//! level `Q`, with the one validation of each ([`crate::lobe::check_n`], `check_k`, `check_q`)
//! and the paper's domain rule `n >= k + 1` (its Table 2 and fits start at `n = k + 1`).

use crate::error::{Error, Result};
use crate::lobe::{check_k, check_n, check_q};
use serde::{Deserialize, Serialize};

/// A material `(n, k, Q)`. Built by [`Material::new`] (validated) or as a plain value where
/// the parameters are known good (grid points, sampled domains).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// The Blinn-Phong exponent (> 0).
    pub n: f64,
    /// The angle-based lobe's degree (> 0).
    pub k: f64,
    /// The level at which the two lobes coincide (0 < Q < 1).
    #[serde(rename = "Q")]
    pub q: f64,
}

impl Material {
    /// The material `(n, k, q)`, each parameter checked: a typed error naming the first one
    /// out of its range.
    pub fn new(n: f64, k: f64, q: f64) -> Result<Material> {
        Ok(Material {
            n: check_n(n)?,
            k: check_k(k)?,
            q: check_q(q)?,
        })
    }

    /// Whether it is in the paper's domain, `n >= k + 1`.
    pub fn n_above_k(&self) -> bool {
        self.n >= self.k + 1.0
    }

    /// Itself if `n >= k + 1`, else a typed error naming `n` and its lower bound.
    pub fn check_n_above_k(self) -> Result<Material> {
        if self.n_above_k() {
            Ok(self)
        } else {
            Err(Error::param(
                "n",
                crate::io::fmt_f64(self.n),
                &format!("n >= k + 1 = {}", crate::io::fmt_f64(self.k + 1.0)),
            ))
        }
    }
}

impl From<(f64, f64, f64)> for Material {
    /// The material `(n, k, q)` unchecked (see [`Material::new`] for the checked one).
    fn from((n, k, q): (f64, f64, f64)) -> Material {
        Material { n, k, q }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_parameter_is_checked_and_named() {
        assert!(Material::new(50.0, 3.0, 0.5).is_ok());
        let name = |r: Result<Material>| r.unwrap_err().to_string();
        assert!(name(Material::new(0.0, 3.0, 0.5)).contains("n"));
        assert!(name(Material::new(50.0, f64::NAN, 0.5)).contains("k"));
        assert!(name(Material::new(50.0, 3.0, 1.0)).contains("Q"));
        let m = Material::new(3.5, 3.0, 0.5).unwrap();
        assert!(!m.n_above_k());
        assert!(
            m.check_n_above_k()
                .unwrap_err()
                .to_string()
                .contains("k + 1")
        );
        assert!(Material::new(4.0, 3.0, 0.5).unwrap().n_above_k());
    }
}

/// A material's coefficient and where it came from (`normfit coef`, `furnace`).
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficient {
    /// The coefficient.
    pub coef: f64,
    /// How it was obtained: `exact`, `paper` or `fit`.
    pub method: &'static str,
    /// What a text output names as its source (`exact`, `paper formula`, a fit's path).
    pub source: String,
}
