//! The numbers of the report: energy errors (Table 2), the lobe's approximation error (Table 1),
//! residuals, and the stability of the integral and of each fit at the edges of its domain.

use crate::error::{Error, Result};
use crate::integral;
use crate::lobe::{Lobe, acos_root};
use crate::paper;
use crate::record::Fit;
use rayon::prelude::*;

/// The paper's published Table 1 (`Q,k,max_relative_error_percent`).
pub const TABLE1_PAPER: &str = include_str!("../../data/table1_paper.csv");
/// The paper's published Table 2 (`Q,k,max_abs_energy_error`).
pub const TABLE2_PAPER: &str = include_str!("../../data/table2_paper.csv");
/// The 30-digit reference fixture of `Int` and `coef`.
pub const REFERENCE_INT: &str = include_str!("../../data/reference_int.csv");

/// Parses a small numeric CSV with a header into rows of fields.
pub fn parse_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
        .collect()
}

/// A published value looked up by `(Q, k)`.
pub fn published(table: &str, q: f64, k: f64) -> Option<f64> {
    parse_rows(table).into_iter().find_map(|r| {
        let (rq, rk): (f64, f64) = (r[0].parse().ok()?, r[1].parse().ok()?);
        ((rq - q).abs() < 1e-9 && rk == k)
            .then(|| r[2].parse().ok())
            .flatten()
    })
}

/// The paper's `Q` levels 0.1 ..= 0.9 inside `[lo, hi]`.
pub fn q_levels(lo: f64, hi: f64) -> Vec<f64> {
    (1..=9)
        .map(|i| i as f64 / 10.0)
        .filter(|q| *q >= lo - 1e-12 && *q <= hi + 1e-12)
        .collect()
}

/// The energy-error set of one `(Q, k)` cell: integer `n` in `[k+1, 1000]` with `Int` there.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Level.
    pub q: f64,
    /// Degree.
    pub k: f64,
    /// Exponents.
    pub n: Vec<f64>,
    /// `Int(n, k, Q)` for each.
    pub int: Vec<f64>,
}

impl Cell {
    /// The cell for `(q, k)` with `n` from `n_lo` to 1000 (integers).
    pub fn new(q: f64, k: f64, n_lo: f64) -> Result<Cell> {
        let n: Vec<f64> = (n_lo.ceil() as i64..=1000).map(|v| v as f64).collect();
        let int = n
            .iter()
            .map(|&n| integral::int(n, k, q).map(|i| i.value))
            .collect::<Result<Vec<_>>>()?;
        Ok(Cell { q, k, n, int })
    }

    /// The points `(n, k, Q)`.
    pub fn points(&self) -> Vec<(f64, f64, f64)> {
        self.n.iter().map(|&n| (n, self.k, self.q)).collect()
    }

    /// `max_n |coef_n * 2 pi Int_n - 1|` for the coefficients `coef` (one per `n`); infinite if any
    /// is not finite.
    pub fn max_energy_error(&self, coef: &[f64]) -> f64 {
        coef.iter()
            .zip(&self.int)
            .map(|(c, i)| {
                let e = (c * 2.0 * std::f64::consts::PI * i - 1.0).abs();
                if e.is_finite() { e } else { f64::INFINITY }
            })
            .fold(0.0, f64::max)
    }
}

/// The Table 2 cells (k = 1..5, the paper's Q levels in `[q_lo, q_hi]`, n in [k+1, 1000]).
pub fn table2_cells(q_lo: f64, q_hi: f64) -> Result<Vec<Cell>> {
    let mut specs = Vec::new();
    for q in q_levels(q_lo, q_hi) {
        for k in 1..=5 {
            specs.push((q, k as f64));
        }
    }
    specs
        .par_iter()
        .map(|&(q, k)| Cell::new(q, k, k + 1.0))
        .collect()
}

/// The paper's decoded formula for the cell's `Q` range.
pub fn paper_formula(n: f64, k: f64, q: f64) -> f64 {
    if q <= 0.45 {
        paper::coef_low(n, k, q)
    } else {
        paper::coef_high(n, k, q)
    }
}

/// One row of a fit's Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table2Row {
    /// Level.
    pub q: f64,
    /// Degree.
    pub k: f64,
    /// The paper's published value, if any.
    pub published: Option<f64>,
    /// Max energy error of the paper's decoded formula.
    pub paper_formula: f64,
    /// Max energy error of the fit.
    pub fit: f64,
}

/// Table 2 for a fit (or `None`: the paper's formula alone) over the cells.
pub fn table2(fit: Option<&Fit>, cells: &[Cell]) -> Result<Vec<Table2Row>> {
    cells
        .iter()
        .map(|c| {
            let pf: Vec<f64> = c.n.iter().map(|&n| paper_formula(n, c.k, c.q)).collect();
            let fit_err = match fit {
                Some(f) => c.max_energy_error(&f.eval(&c.points())?),
                None => f64::NAN,
            };
            Ok(Table2Row {
                q: c.q,
                k: c.k,
                published: published(TABLE2_PAPER, c.q, c.k),
                paper_formula: c.max_energy_error(&pf),
                fit: fit_err,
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
    /// The fit at n = k + 1.
    pub at_k1: f64,
    /// The fit at n = 1000.
    pub at_1000: f64,
    /// Exact coefficient at n = k + 1 and n = 1000.
    pub exact_k1: f64,
    /// Exact at n = 1000.
    pub exact_1000: f64,
    /// Problems found: negative, non-finite, non-monotone in n.
    pub flags: Vec<String>,
}

/// Edges of a fit's domain: k = 1..5 inside its k range, Q at both ends, n from k + 1 to 1000.
pub fn edges(fit: &Fit) -> Result<Vec<Edge>> {
    let (q_lo, q_hi) = fit.range("Q").unwrap_or((0.1, 0.9));
    let (k_lo, k_hi) = fit.range("k").unwrap_or((1.0, 5.0));
    let mut out = Vec::new();
    for k in (k_lo.ceil() as i64)..=(k_hi.floor() as i64) {
        let k = k as f64;
        for q in [q_lo, q_hi] {
            let pts: Vec<(f64, f64, f64)> =
                ((k as i64 + 1)..=1000).map(|n| (n as f64, k, q)).collect();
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
                    pts[i].0
                ));
            }
            out.push(Edge {
                k,
                q,
                at_k1: v[0],
                at_1000: *v.last().expect("n range is not empty"),
                exact_k1: integral::coef(k + 1.0, k, q)?.coef,
                exact_1000: integral::coef(1000.0, k, q)?.coef,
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
