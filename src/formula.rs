//! `normfit formula`: a fit's program simplified into a formula a person can print
//! ([`crate::simplify`]), and checked: the formula against the program on the training rows
//! and on 10^4 random points of the fit's domain, the largest relative difference reported.

use crate::error::{Error, Result};
use crate::record::Fit;
use crate::simplify::{self, Expr, expr::func_legend};
use serde::Serialize;

/// Random domain points the formula is checked on.
pub const RANDOM_POINTS: usize = 10_000;
/// The seed of those points.
const SEED: u64 = 15;
/// The largest relative difference accepted without `--allow-diff`.
pub const MAX_REL_DIFF: f64 = 1e-9;

/// A fit's simplified formula and its check.
#[derive(Debug, Clone, Serialize)]
pub struct Formula {
    /// Plain arithmetic in the feature names (`^` for integer powers).
    pub infix: String,
    /// LaTeX.
    pub latex: String,
    /// Operations in the formula.
    pub ops: usize,
    /// Operations in the program.
    pub ops_program: usize,
    /// Largest `|formula - program| / |program|` over the points.
    pub max_rel_diff: f64,
    /// Points compared: the training rows and the random domain points.
    pub points: usize,
    /// What the kept protected functions mean (empty where there are none).
    pub legend: Vec<String>,
    /// The formula itself.
    #[serde(skip)]
    pub expr: Expr,
}

/// The relative difference of `got` from `want` (0 where both are 0; infinite where one is
/// not finite and the other is).
fn rel_diff(got: f64, want: f64) -> f64 {
    if got == want {
        0.0
    } else if !(got.is_finite() && want.is_finite()) {
        f64::INFINITY
    } else {
        (got - want).abs() / want.abs().max(f64::MIN_POSITIVE)
    }
}

/// The formula of `fit`, checked against its program.
pub fn formula(fit: &Fit) -> Result<Formula> {
    let domain: Vec<(f64, f64)> = fit
        .features()
        .iter()
        .map(|f| fit.range(f).unwrap_or((f64::NEG_INFINITY, f64::INFINITY)))
        .collect();
    let s = simplify::simplify(&fit.program, &domain);
    let (mut pts, _) = fit.training_data()?;
    pts.extend(fit.random_points(RANDOM_POINTS, SEED));
    let want = fit.eval(&pts)?;
    let cols = fit.feature_columns(&pts)?;
    let mut row = vec![0.0; cols.len()];
    let mut worst = 0.0f64;
    for (i, w) in want.iter().enumerate() {
        for (r, c) in row.iter_mut().zip(&cols) {
            *r = c[i];
        }
        let d = rel_diff(s.expr.eval(&row), *w);
        worst = if d.is_nan() {
            f64::INFINITY
        } else {
            worst.max(d)
        };
    }
    let names = fit.features();
    let mut legend: Vec<String> = s
        .expr
        .functions()
        .into_iter()
        .filter_map(func_legend)
        .map(String::from)
        .collect();
    legend.dedup();
    Ok(Formula {
        infix: s.expr.infix(names),
        latex: s.expr.latex(names),
        ops: s.ops,
        ops_program: s.ops_program,
        max_rel_diff: worst,
        points: pts.len(),
        legend,
        expr: s.expr,
    })
}

impl Formula {
    /// A typed error unless the formula is within [`MAX_REL_DIFF`] of the program.
    pub fn check(&self, fit: &Fit) -> Result<()> {
        if self.max_rel_diff <= MAX_REL_DIFF {
            return Ok(());
        }
        Err(Error::data(
            fit.path.display(),
            format!(
                "the simplified formula differs from the program by up to {:.3e} (relative) on {} points, more than {MAX_REL_DIFF:e}; --allow-diff prints it anyway",
                self.max_rel_diff, self.points
            ),
        ))
    }
}
