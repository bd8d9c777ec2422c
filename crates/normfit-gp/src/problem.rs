//! A regression problem: the feature columns, the target and optional sample weights, checked
//! once (as scikit-learn's `check_X_y` and gplearn's `fit` check them) and then shared by every
//! step of a fit and by scoring.

use super::eval::Columns;
use super::fitness::np_sum;
use crate::error::{Error, Result};

/// Features, target and weights that passed [`Problem::new`]'s checks.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    x: Columns<'a>,
    y: &'a [f64],
    w: Option<&'a [f64]>,
}

impl<'a> Problem<'a> {
    /// Checks that there is at least one row and one feature, one finite target value per row,
    /// finite features, and (if given) one finite weight `>= 0` per row with a positive sum.
    pub fn new(x: Columns<'a>, y: &'a [f64], w: Option<&'a [f64]>) -> Result<Problem<'a>> {
        let n = x.n_rows();
        if n == 0 {
            return Err(Error::data("data", "no rows"));
        }
        if x.n_cols() == 0 {
            return Err(Error::data("data", "no feature columns"));
        }
        if y.len() != n {
            return Err(Error::data(
                "data",
                format!("{} target values for {n} rows", y.len()),
            ));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(Error::data(
                "target",
                format!("row {}: not a finite number", i + 1),
            ));
        }
        for j in 0..x.n_cols() {
            if let Some(i) = x.col(j).iter().position(|v| !v.is_finite()) {
                return Err(Error::data(
                    format!("feature X{j}"),
                    format!("row {}: not a finite number", i + 1),
                ));
            }
        }
        if let Some(w) = w {
            check_weights(w, n)?;
        }
        Ok(Problem { x, y, w })
    }

    /// The feature columns.
    pub fn x(&self) -> Columns<'a> {
        self.x
    }

    /// The target.
    pub fn y(&self) -> &'a [f64] {
        self.y
    }

    /// The sample weights, if any.
    pub fn w(&self) -> Option<&'a [f64]> {
        self.w
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.x.n_rows()
    }
}

/// At most `m` rows of `(x, y, w)`, evenly spaced (every row when there are no more than `m`):
/// the batch the constant optimizer and the polish read. Owned columns; see [`Batch::columns`].
pub struct Batch {
    /// Feature columns.
    pub cols: Vec<Vec<f64>>,
    /// Target.
    pub y: Vec<f64>,
    /// Sample weights, if any.
    pub w: Option<Vec<f64>>,
}

impl Batch {
    /// The batch of `(x, y, w)` with at most `m >= 1` rows.
    pub fn of(x: Columns<'_>, y: &[f64], w: Option<&[f64]>, m: usize) -> Batch {
        let n = x.n_rows();
        if n <= m {
            return Batch::rows(x, y, w, &(0..n).collect::<Vec<usize>>());
        }
        Batch::rows(x, y, w, &(0..m).map(|i| i * n / m).collect::<Vec<usize>>())
    }

    /// The rows `pick` (indices below `x.n_rows()`) of `(x, y, w)`, in that order.
    pub fn rows(x: Columns<'_>, y: &[f64], w: Option<&[f64]>, pick: &[usize]) -> Batch {
        let take = |v: &[f64]| pick.iter().map(|&r| v[r]).collect::<Vec<f64>>();
        Batch {
            cols: (0..x.n_cols()).map(|j| take(x.col(j))).collect(),
            y: take(y),
            w: w.map(take),
        }
    }

    /// The batch's feature columns (`None` only for a batch of no rows or columns).
    pub fn columns(&self) -> Option<Columns<'_>> {
        Columns::new(&self.cols, self.y.len()).ok()
    }
}

/// The one check of sample weights: `n` finite values `>= 0` with a positive sum (what gplearn
/// needs for its weighted metrics to be defined).
pub fn check_weights(w: &[f64], n: usize) -> Result<()> {
    const ALLOWED: &str = "one finite weight >= 0 per row, with a positive sum";
    if w.len() != n {
        return Err(Error::param(
            "sample_weight",
            format!("{} values for {n} rows", w.len()),
            ALLOWED,
        ));
    }
    if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(Error::param(
            "sample_weight",
            format!("{} at row {}", crate::text::fmt_f64(w[i]), i + 1),
            ALLOWED,
        ));
    }
    if np_sum(w) <= 0.0 {
        return Err(Error::param("sample_weight", "a sum of 0", ALLOWED));
    }
    Ok(())
}
