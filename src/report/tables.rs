//! The numbers of the report: energy errors (Table 2), the lobe's approximation error (Table 1),
//! residuals, and the stability of the integral and of each fit at the edges of its domain.

use crate::accuracy::{Cell, TABLE2_PAPER, parse_rows, published};
use crate::error::{Error, Result};
use crate::integral;
use crate::lobe::{Lobe, acos_root};
use crate::material::Material;
use crate::paper;
use crate::record::Fit;
use rayon::prelude::*;

/// The paper's published Table 1 (`Q,k,max_relative_error_percent`).
pub const TABLE1_PAPER: &str = include_str!("../../data/table1_paper.csv");
/// The 30-digit reference fixture of `Int` and `coef`.
pub const REFERENCE_INT: &str = include_str!("../../data/reference_int.csv");

/// The paper's decoded formula, where the paper gives one (its two `Q` ranges).
pub fn paper_formula(n: f64, k: f64, q: f64) -> Option<f64> {
    paper::paper_coef(n, k, q).ok()
}

/// One row of a fit's Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table2Row {
    /// Level.
    pub q: f64,
    /// Degree.
    pub k: f64,
    /// The paper's published value (only for the paper's own cells).
    pub published: Option<f64>,
    /// Max energy error of the paper's decoded formula (only for the paper's own cells).
    pub paper_formula: Option<f64>,
    /// Max energy error of the fit.
    pub fit: f64,
}

/// Table 2 of a fit over its cells.
pub fn table2(fit: &Fit, cells: &[Cell]) -> Result<Vec<Table2Row>> {
    cells
        .iter()
        .map(|c| {
            let papers = c.is_papers();
            let pf = papers
                .then(|| {
                    c.n.iter()
                        .map(|&n| paper_formula(n, c.k, c.q))
                        .collect::<Option<Vec<f64>>>()
                })
                .flatten();
            Ok(Table2Row {
                q: c.q,
                k: c.k,
                published: if papers {
                    published(TABLE2_PAPER, c.q, c.k)
                } else {
                    None
                },
                paper_formula: pf.map(|v| c.max_energy_error(&v)),
                fit: c.max_energy_error(&fit.eval(&c.points())?),
            })
        })
        .collect()
}

/// The maximum over `x` in the epicenter zone (`BF(x) >= level`) of `|F(x) - BF(x)| / BF(x)`.
///
/// The ratio is evaluated as `|exp(k ln cos(a x) - n ln cos x) - 1|` with `ln cos` from
/// `ln_1p(-2 sin^2(x/2))`, so it keeps its digits for narrow lobes; the maximum is found by a
/// scan of 256 points refined by golden-section search around the best one.
pub fn zone_max_rel_error(lobe: &Lobe, level: f64) -> f64 {
    let x_end = acos_root(level.ln(), lobe.n);
    let ln_cos = |x: f64| (-2.0 * (0.5 * x).sin().powi(2)).ln_1p();
    let r = |x: f64| {
        if lobe.a * x >= std::f64::consts::FRAC_PI_2 {
            1.0
        } else {
            (lobe.k * ln_cos(lobe.a * x) - lobe.n * ln_cos(x))
                .exp_m1()
                .abs()
        }
    };
    let m = 256;
    let h = x_end / m as f64;
    let (mut best_i, mut best) = (0, 0.0);
    for i in 0..=m {
        let v = r(i as f64 * h);
        if v > best {
            best = v;
            best_i = i;
        }
    }
    let (mut lo, mut hi) = (
        (best_i.max(1) - 1) as f64 * h,
        ((best_i + 1).min(m)) as f64 * h,
    );
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let x1 = hi - g * (hi - lo);
        let x2 = lo + g * (hi - lo);
        if r(x1) >= r(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    best.max(r(0.5 * (lo + hi)))
}

/// One row of Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table1Row {
    /// Level.
    pub q: f64,
    /// Degree.
    pub k: f64,
    /// The paper's value, percent.
    pub published_percent: Option<f64>,
    /// Ours: max over integer n in [k+1, 1000] of the zone maximum, percent.
    pub computed_percent: f64,
}

/// Table 1 at zone level `level` (Q = 0.1..0.9, k = 1..5).
pub fn table1(level: f64) -> Result<Vec<Table1Row>> {
    if !(level > 0.0 && level < 1.0) {
        return Err(Error::param("zone-level", level, "0 < level < 1"));
    }
    let mut specs = Vec::new();
    for qi in 1..=9 {
        for k in 1..=5 {
            specs.push((qi as f64 / 10.0, k as f64));
        }
    }
    specs
        .par_iter()
        .map(|&(q, k)| {
            let mut worst = 0.0f64;
            for n in (k as i64 + 1)..=1000 {
                let lobe = Lobe::new(n as f64, k, q)?;
                worst = worst.max(zone_max_rel_error(&lobe, level));
            }
            Ok(Table1Row {
                q,
                k,
                published_percent: published(TABLE1_PAPER, q, k),
                computed_percent: 100.0 * worst,
            })
        })
        .collect()
}

/// Residual statistics of a fit on its training data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residuals {
    /// R^2 recomputed from the program.
    pub r2: f64,
    /// Mean absolute error.
    pub mae: f64,
    /// Root mean square error.
    pub rmse: f64,
    /// Max absolute residual.
    pub max_abs: f64,
    /// Max relative residual `|fit - coef| / coef`.
    pub max_rel: f64,
}

/// Residuals of `pred` against `y`.
pub fn residuals(y: &[f64], pred: &[f64]) -> Residuals {
    let n = y.len() as f64;
    let abs: Vec<f64> = y.iter().zip(pred).map(|(a, b)| (b - a).abs()).collect();
    Residuals {
        r2: crate::gp::fitness::r2_score(y, pred, None),
        mae: abs.iter().sum::<f64>() / n,
        rmse: (abs.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
        max_abs: abs.iter().copied().fold(0.0, f64::max),
        max_rel: abs
            .iter()
            .zip(y)
            .map(|(d, y)| d / y.abs())
            .fold(0.0, f64::max),
    }
}

/// A fit's behaviour at one edge of its domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// Degree.
    pub k: f64,
    /// Level (an end of the fit's Q range).
    pub q: f64,
    /// The smallest n of the edge (`k + 1`, or the domain's lower end above it).
    pub n_lo: f64,
    /// The largest n of the edge (the domain's upper end).
    pub n_hi: f64,
    /// The fit at `n_lo`.
    pub at_k1: f64,
    /// The fit at `n_hi`.
    pub at_1000: f64,
    /// Exact coefficient at `n_lo`.
    pub exact_k1: f64,
    /// Exact at `n_hi`.
    pub exact_1000: f64,
    /// Problems found: negative, non-finite, non-monotone in n.
    pub flags: Vec<String>,
}

/// Edges of a fit's domain: each of its degrees ([`Fit::k_samples`]), Q at both ends of its
/// range, `n` over the integers of its `n` range for that `k` (at most 1000 of them).
pub fn edges(fit: &Fit) -> Result<Vec<Edge>> {
    let (q_lo, q_hi) = fit
        .range(crate::derived::Param::Q)
        .unwrap_or(crate::grid::PAPER_Q_BOUNDS);
    let norm = fit.record.normalization;
    let mut out = Vec::new();
    for k in fit.k_samples() {
        let Some((lo, hi)) = fit.n_span(k) else {
            continue;
        };
        let (lo, hi) = (lo.max(k + 1.0), hi);
        if lo > hi {
            continue;
        }
        let step = ((hi - lo) / 999.0).max(1.0);
        let ns: Vec<f64> = (0..1000)
            .map(|i| lo + step * i as f64)
            .take_while(|&n| n <= hi)
            .chain(std::iter::once(hi))
            .collect();
        for q in [q_lo, q_hi] {
            let pts: Vec<Material> = ns.iter().map(|&n| Material { n, k, q }).collect();
            let v = fit.eval(&pts)?;
            let mut flags = Vec::new();
            if v.iter().any(|x| !x.is_finite()) {
                flags.push("non-finite".to_string());
            }
            if v.iter().any(|x| *x < 0.0) {
                flags.push("negative".to_string());
            }
            if let Some(i) = v.windows(2).position(|w| w[1] < w[0]) {
                flags.push(format!(
                    "non-monotone in n (decreases after n = {})",
                    crate::io::fmt_f64(pts[i].n)
                ));
            }
            out.push(Edge {
                k,
                q,
                n_lo: lo,
                n_hi: hi,
                at_k1: v.first().copied().unwrap_or(f64::NAN),
                at_1000: v.last().copied().unwrap_or(f64::NAN),
                exact_k1: integral::coef_for(lo, k, q, norm)?.coef,
                exact_1000: integral::coef_for(hi, k, q, norm)?.coef,
                flags,
            });
        }
    }
    Ok(out)
}

/// One row of the stiff and extreme cases table.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityRow {
    /// Exponent.
    pub n: f64,
    /// Degree.
    pub k: f64,
    /// Level.
    pub q: f64,
    /// `regular` or `extreme`.
    pub regime: String,
    /// The 30-digit reference (as text) and as f64.
    pub reference: String,
    /// Ours.
    pub ours: f64,
    /// Relative error.
    pub rel_err: f64,
    /// Our error estimate, relative.
    pub rel_estimate: f64,
    /// Closed form or quadrature.
    pub method: &'static str,
}

/// The stiff and extreme cases of the reference fixture, recomputed.
pub fn stability() -> Result<Vec<StabilityRow>> {
    parse_rows(REFERENCE_INT)
        .into_iter()
        .filter(|r| r[3] == "extreme")
        .map(|r| {
            let f = |i: usize| r[i].parse::<f64>().unwrap_or(f64::NAN);
            let (n, k, q) = (f(0), f(1), f(2));
            let c = integral::int(n, k, q)?;
            let reference = f(4);
            Ok(StabilityRow {
                n,
                k,
                q,
                regime: r[3].clone(),
                reference: r[4].clone(),
                ours: c.value,
                rel_err: (c.value / reference - 1.0).abs(),
                rel_estimate: c.err / c.value,
                method: c.method.name(),
            })
        })
        .collect()
}
