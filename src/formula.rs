//! `normfit formula`: a fit's program simplified into a formula a person can print
//! ([`crate::simplify`]), and checked: the formula against the program on the training rows
//! and on 10^4 random points of the fit's domain (the material's for the lobe, the family's
//! parameters for a family, each feature's recorded range for generic data), the largest
//! relative difference reported.

use crate::error::{Error, Result};
use crate::gp::{Columns, Evaluator};
use crate::record::Fit;
use crate::simplify::{self, Expr, expr::func_legend};
use serde::Serialize;

/// Random domain points the formula is checked on.
pub const RANDOM_POINTS: usize = 10_000;
/// Node evaluations the check of a formula may spend (points times the formula's nodes): a
/// formula of 500,000 nodes is checked at 64 points (the training rows first), one of 100 nodes
/// at every training row and [`RANDOM_POINTS`] random ones. The output says how many.
pub const CHECK_BUDGET: usize = 20_000_000;
/// Points a formula is checked at, however long it is.
pub const MIN_CHECK_POINTS: usize = 64;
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
    /// For a family's fit: operations computing the derived inputs it reads (`alpha =
    /// roughness^2`: 1), beside `ops`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ops_inputs: Option<usize>,
    /// Largest `|formula - program| / |program|` over the points.
    pub max_rel_diff: f64,
    /// Points compared: the training rows and the random domain points.
    pub points: usize,
    /// What the kept protected functions mean (empty where there are none).
    pub legend: Vec<String>,
    /// Set where the algebra gave up (its work budget, proportional to the program's size):
    /// the formula is then the program with constants folded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// The formula itself.
    #[serde(skip)]
    pub expr: Expr,
}

/// The largest relative difference of `got` from `want`, pair by pair: 0 where they are
/// equal, infinite where they differ and one is not finite.
pub fn max_rel_diff(got: impl IntoIterator<Item = f64>, want: &[f64]) -> f64 {
    got.into_iter()
        .zip(want)
        .map(|(g, &w)| {
            if g == w {
                0.0
            } else if !(g.is_finite() && w.is_finite()) {
                f64::INFINITY
            } else {
                (g - w).abs() / w.abs().max(f64::MIN_POSITIVE)
            }
        })
        .fold(0.0, f64::max)
}

/// The formula of `fit`, checked against its program.
pub fn formula(fit: &Fit) -> Result<Formula> {
    if fit.program.has_custom() {
        return Err(crate::error::Error::data(
            fit.path.display(),
            "the program calls a function made at run time (make_function): it has no formula",
        ));
    }
    let domain: Vec<(f64, f64)> = fit
        .features()
        .iter()
        .map(|f| {
            fit.column_range(f)
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
        })
        .collect();
    let s = simplify::simplify(&fit.program, &domain);
    // The feature columns once, for the program and the formula: the training rows and random
    // points of the domain (of the material, or of the family's parameters).
    // The check's points within its budget: the training rows, then random ones.
    let allowed = (CHECK_BUDGET / (2 * s.ops + 1)).max(MIN_CHECK_POINTS);
    let (cols, count, ops_inputs) = match fit.family() {
        None if !fit.is_lobe() => {
            let cols = fit.generic_columns(allowed, RANDOM_POINTS, SEED)?;
            let cols: Vec<Vec<f64>> = cols
                .into_iter()
                .map(|mut c| {
                    c.truncate(allowed);
                    c
                })
                .collect();
            let count = cols.first().map_or(0, Vec::len);
            (cols, count, None)
        }
        None => {
            let (mut pts, _) = fit.training_data()?;
            pts.truncate(allowed);
            pts.extend(fit.random_points(RANDOM_POINTS.min(allowed - pts.len()), SEED));
            (fit.feature_columns(&pts)?, pts.len(), None)
        }
        Some(fam) => {
            let f = fam.family();
            let (mut pts, _) = fit.family_training(f)?;
            pts.truncate(allowed);
            pts.extend(fit.family_random(f, RANDOM_POINTS.min(allowed - pts.len()), SEED));
            let inputs = f.derived_ops(&f.derived_read(&fit.record.columns, |i| s.expr.reads(i)));
            (fit.family_columns(f, &pts)?, pts.len(), Some(inputs))
        }
    };
    let want = Evaluator::new().eval(&fit.program, Columns::new(&cols, count)?);
    let got = (0..count).map(|i| {
        let row: Vec<f64> = cols.iter().map(|c| c[i]).collect();
        s.expr.eval(&row)
    });
    let worst = max_rel_diff(got, &want);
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
        points: count,
        ops_inputs,
        legend,
        note: s.gave_up.then(|| {
            "the algebra stopped at its work budget (proportional to the program's size): \
             this is the program with constants folded"
                .to_string()
        }),
        expr: s.expr,
    })
}

impl Formula {
    /// A typed error unless the formula is within [`MAX_REL_DIFF`] of the program.
    pub fn check(&self, fit: &Fit) -> Result<()> {
        if self.max_rel_diff <= MAX_REL_DIFF {
            return Ok(());
        }
        Err(Error::FormulaDiffers {
            record: fit.path.display().to_string(),
            max_rel_diff: self.max_rel_diff,
            points: self.points,
            tolerance: MAX_REL_DIFF,
        })
    }
}
