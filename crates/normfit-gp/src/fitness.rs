//! gplearn's fitness metrics, computed the way numpy computes them.
//!
//! Sums use numpy's pairwise summation ([`np_sum`]: blocks of 8 accumulators up to 128
//! elements, halving above), and every expression keeps numpy's order of operations, so raw
//! fitness agrees with gplearn's to the last bits on the same predictions.
//!
//! | metric | raw fitness | better |
//! |---|---|---|
//! | `mean absolute error` | `sum(w |y_pred - y|) / sum(w)` | lower |
//! | `mse` | `sum(w (y_pred - y)^2) / sum(w)` | lower |
//! | `rmse` | `sqrt(mse)` | lower |
//! | `pearson` | `|weighted correlation|`, 0 where not finite | higher |
//! | `spearman` | pearson of the average ranks | higher |
//!
//! One deliberate deviation: where any prediction is not finite, the raw fitness is the worst
//! possible (`+inf` for the error metrics, `0` for the correlations) instead of numpy's NaN, so
//! selection stays deterministic (numpy's `argmin` would pick a NaN as the best).

use crate::error::{Error, Result};

/// A fitness metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// `mean absolute error` (gplearn's default).
    MeanAbsoluteError,
    /// `mse`
    Mse,
    /// `rmse`
    Rmse,
    /// `pearson`
    Pearson,
    /// `spearman`
    Spearman,
    /// Beyond gplearn: a metric registered at run time ([`register_metric`], Python's
    /// `make_fitness`).
    Custom(u16),
}

/// A metric registered at run time: `(y, y_pred, w)` -> raw fitness (`w` all ones where the fit
/// has no weights).
pub type MetricCall = std::sync::Arc<dyn Fn(&[f64], &[f64], &[f64]) -> f64 + Send + Sync>;

struct RegisteredMetric {
    name: &'static str,
    greater_is_better: bool,
    call: MetricCall,
}

fn metrics() -> &'static std::sync::RwLock<Vec<RegisteredMetric>> {
    static R: std::sync::OnceLock<std::sync::RwLock<Vec<RegisteredMetric>>> =
        std::sync::OnceLock::new();
    R.get_or_init(|| std::sync::RwLock::new(Vec::new()))
}

/// Registers a metric `name` computed by `call` (or replaces the one of that name); a typed
/// error for a name that is a built-in metric's, or one too many (1000). A non-finite value it
/// returns counts as the worst fitness.
pub fn register_metric(name: &str, greater_is_better: bool, call: MetricCall) -> Result<Metric> {
    if name.is_empty() || Metric::builtin(name).is_some() || name.chars().any(char::is_control) {
        return Err(Error::param(
            "name",
            crate::text::short(name),
            "a name that is not a built-in metric's",
        ));
    }
    let mut r = metrics().write().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = r.iter().position(|m| m.name == name) {
        r[i].greater_is_better = greater_is_better;
        r[i].call = call;
        return Ok(Metric::Custom(i as u16));
    }
    if r.len() >= 1000 {
        return Err(Error::param(
            "make_fitness",
            r.len(),
            "at most 1000 metrics registered in one process",
        ));
    }
    r.push(RegisteredMetric {
        name: Box::leak(name.to_string().into_boxed_str()),
        greater_is_better,
        call,
    });
    Ok(Metric::Custom((r.len() - 1) as u16))
}

impl Metric {
    /// Every metric.
    pub const ALL: [Metric; 5] = [
        Metric::MeanAbsoluteError,
        Metric::Mse,
        Metric::Rmse,
        Metric::Pearson,
        Metric::Spearman,
    ];

    /// gplearn's name.
    pub fn name(self) -> &'static str {
        match self {
            Metric::MeanAbsoluteError => "mean absolute error",
            Metric::Mse => "mse",
            Metric::Rmse => "rmse",
            Metric::Pearson => "pearson",
            Metric::Spearman => "spearman",
            Metric::Custom(id) => metrics()
                .read()
                .unwrap_or_else(|e| e.into_inner())
                .get(id as usize)
                .map_or("unregistered", |m| m.name),
        }
    }

    fn builtin(name: &str) -> Option<Metric> {
        if name == "mae" {
            return Some(Metric::MeanAbsoluteError);
        }
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The metric named `name` (gplearn's names; `mae` is accepted for `mean absolute error`).
    pub fn from_name(name: &str) -> Result<Metric> {
        if let Some(m) = Metric::builtin(name) {
            return Ok(m);
        }
        let r = metrics().read().unwrap_or_else(|e| e.into_inner());
        r.iter()
            .position(|m| m.name == name)
            .map(|i| Metric::Custom(i as u16))
            .ok_or_else(|| Error::UnknownName {
                what: crate::error::Named::Metric,
                name: name.to_string(),
                allowed: "'mean absolute error' (or mae), mse, rmse, pearson, spearman".into(),
            })
    }

    /// Whether a larger raw fitness is better.
    pub fn greater_is_better(self) -> bool {
        match self {
            Metric::Pearson | Metric::Spearman => true,
            Metric::Custom(id) => metrics()
                .read()
                .unwrap_or_else(|e| e.into_inner())
                .get(id as usize)
                .is_some_and(|m| m.greater_is_better),
            _ => false,
        }
    }

    /// gplearn's `metric.sign`: +1 if greater is better, else -1.
    pub fn sign(self) -> f64 {
        if self.greater_is_better() { 1.0 } else { -1.0 }
    }

    /// The worst raw fitness, given to programs with non-finite predictions.
    pub fn worst(self) -> f64 {
        match (self, self.greater_is_better()) {
            (Metric::Custom(_), true) => f64::NEG_INFINITY,
            (_, true) => 0.0,
            (_, false) => f64::INFINITY,
        }
    }

    /// Whether raw fitness `a` is strictly better than `b`.
    pub fn better(self, a: f64, b: f64) -> bool {
        if self.greater_is_better() {
            a > b
        } else {
            a < b
        }
    }

    /// gplearn's penalized fitness: `raw - parsimony * length * sign`.
    pub fn penalized(self, raw: f64, parsimony: f64, length: usize) -> f64 {
        raw - parsimony * length as f64 * self.sign()
    }

    /// Raw fitness of `y_pred` against `y` with weights `w` (`None`: all ones). `scratch` is
    /// reused working memory.
    pub fn raw(self, y: &[f64], y_pred: &[f64], w: Option<&[f64]>, scratch: &mut Scratch) -> f64 {
        if y_pred.iter().any(|v| !v.is_finite()) {
            return self.worst();
        }
        let v = match self {
            Metric::MeanAbsoluteError => {
                average(y.len(), |i| (y_pred[i] - y[i]).abs(), w, &mut scratch.a)
            }
            Metric::Mse => average(y.len(), |i| (y_pred[i] - y[i]).powi(2), w, &mut scratch.a),
            Metric::Rmse => {
                average(y.len(), |i| (y_pred[i] - y[i]).powi(2), w, &mut scratch.a).sqrt()
            }
            Metric::Pearson => weighted_pearson(y, y_pred, w, scratch),
            Metric::Custom(id) => {
                let call = metrics()
                    .read()
                    .unwrap_or_else(|e| e.into_inner())
                    .get(id as usize)
                    .map(|m| m.call.clone());
                let ones;
                let w = match w {
                    Some(w) => w,
                    None => {
                        ones = vec![1.0; y.len()];
                        &ones
                    }
                };
                match call {
                    Some(c) => {
                        let v = c(y, y_pred, w);
                        if v.is_finite() { v } else { self.worst() }
                    }
                    None => self.worst(),
                }
            }
            Metric::Spearman => {
                let mut ry = std::mem::take(&mut scratch.rank_y);
                let mut rp = std::mem::take(&mut scratch.rank_p);
                rankdata(y, &mut ry, &mut scratch.order);
                rankdata(y_pred, &mut rp, &mut scratch.order);
                // gplearn calls _weighted_pearson(y_pred_ranked, y_ranked, w).
                let v = weighted_pearson(&rp, &ry, w, scratch);
                scratch.rank_y = ry;
                scratch.rank_p = rp;
                v
            }
        };
        if v.is_nan() { self.worst() } else { v }
    }
}

/// Working memory for the metrics, reused across programs.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    a: Vec<f64>,
    b: Vec<f64>,
    rank_y: Vec<f64>,
    rank_p: Vec<f64>,
    order: Vec<usize>,
}

/// numpy's pairwise summation of a contiguous float64 array (`np.sum`, `np.add.reduce`).
pub fn np_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = 0.0;
        for &x in a {
            res += x;
        }
        res
    } else if n <= 128 {
        let mut r = [0.0f64; 8];
        r.copy_from_slice(&a[..8]);
        let end = n - n % 8;
        let mut i = 8;
        while i < end {
            for j in 0..8 {
                r[j] += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for &x in &a[end..] {
            res += x;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        np_sum(&a[..n2]) + np_sum(&a[n2..])
    }
}

/// `np.average(f(i), weights=w)`: `sum(f(i) * w_i) / sum(w)`.
fn average(n: usize, f: impl Fn(usize) -> f64, w: Option<&[f64]>, buf: &mut Vec<f64>) -> f64 {
    buf.clear();
    match w {
        Some(w) => {
            buf.extend((0..n).map(|i| f(i) * w[i]));
            np_sum(buf) / np_sum(w)
        }
        None => {
            buf.extend((0..n).map(&f));
            np_sum(buf) / n as f64
        }
    }
}

/// gplearn's `_weighted_pearson(y, y_pred, w)`.
fn weighted_pearson(y: &[f64], y_pred: &[f64], w: Option<&[f64]>, s: &mut Scratch) -> f64 {
    let n = y.len();
    let ones;
    let w = match w {
        Some(w) => w,
        None => {
            ones = vec![1.0; n];
            &ones
        }
    };
    let sw = np_sum(w);
    let mean_p = average(n, |i| y_pred[i], Some(w), &mut s.a);
    let mean_y = average(n, |i| y[i], Some(w), &mut s.a);
    // numerator: sum(w * ypd * yd) / sum(w), evaluated as (w * ypd) * yd.
    s.a.clear();
    s.a.extend((0..n).map(|i| w[i] * (y_pred[i] - mean_p) * (y[i] - mean_y)));
    let num = np_sum(&s.a) / sw;
    s.a.clear();
    s.a.extend((0..n).map(|i| w[i] * (y_pred[i] - mean_p).powi(2)));
    s.b.clear();
    s.b.extend((0..n).map(|i| w[i] * (y[i] - mean_y).powi(2)));
    let den = ((np_sum(&s.a) * np_sum(&s.b)) / (sw * sw)).sqrt();
    let corr = num / den;
    if corr.is_finite() { corr.abs() } else { 0.0 }
}

/// scipy's `rankdata(x)` with the default `average` method: ranks from 1, ties get the mean of
/// their ranks.
pub fn rankdata(x: &[f64], out: &mut Vec<f64>, order: &mut Vec<usize>) {
    let n = x.len();
    order.clear();
    order.extend(0..n);
    order.sort_by(|&i, &j| x[i].total_cmp(&x[j]));
    out.clear();
    out.resize(n, 0.0);
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && x[order[j]] == x[order[i]] {
            j += 1;
        }
        // Ranks i+1 ..= j, mean (i + 1 + j) / 2.
        let r = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            out[k] = r;
        }
        i = j;
    }
}

/// The coefficient of determination, as scikit-learn's `r2_score(y, y_pred, sample_weight=w)`:
/// `1 - sum(w (y - y_pred)^2) / sum(w (y - mean_w(y))^2)`; 1 for a perfect fit of constant `y`,
/// 0 for an imperfect one (scikit-learn's convention), `-inf` where predictions are not finite.
pub fn r2_score(y: &[f64], y_pred: &[f64], w: Option<&[f64]>) -> f64 {
    if y_pred.iter().any(|v| !v.is_finite()) {
        return f64::NEG_INFINITY;
    }
    let n = y.len();
    let wi = |i: usize| w.map_or(1.0, |w| w[i]);
    let mut buf = Vec::with_capacity(n);
    let mean = average(n, |i| y[i], w, &mut buf);
    buf.clear();
    buf.extend((0..n).map(|i| wi(i) * (y[i] - y_pred[i]).powi(2)));
    let num = np_sum(&buf);
    buf.clear();
    buf.extend((0..n).map(|i| wi(i) * (y[i] - mean).powi(2)));
    let den = np_sum(&buf);
    if den == 0.0 {
        return if num == 0.0 { 1.0 } else { 0.0 };
    }
    1.0 - num / den
}

/// gplearn's `auto` parsimony coefficient: `np.cov(length, fitness)[1, 0] / np.var(length)`
/// (sample covariance over population variance); 0 where it is undefined.
pub fn covariant_parsimony(len: &[f64], fit: &[f64]) -> f64 {
    let m = len.len().min(fit.len());
    if m < 2 {
        return 0.0;
    }
    let (len, fit) = (&len[..m], &fit[..m]);
    let ml = np_sum(len) / m as f64;
    let mf = np_sum(fit) / m as f64;
    let prod: Vec<f64> = len
        .iter()
        .zip(fit)
        .map(|(l, f)| (l - ml) * (f - mf))
        .collect();
    let cov = np_sum(&prod) / (m - 1) as f64;
    let sq: Vec<f64> = len.iter().map(|l| (l - ml).powi(2)).collect();
    let var = np_sum(&sq) / m as f64;
    let c = cov / var;
    if c.is_finite() { c } else { 0.0 }
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_registered_metric_scores_and_keeps_its_direction() {
        let m = register_metric(
            "test_neg_max",
            true,
            std::sync::Arc::new(|y: &[f64], p: &[f64], _w: &[f64]| {
                -y.iter()
                    .zip(p)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            }),
        )
        .unwrap();
        assert!(m.greater_is_better() && m.name() == "test_neg_max");
        assert_eq!(Metric::from_name("test_neg_max").unwrap(), m);
        let mut s = Scratch::default();
        assert_eq!(m.raw(&[1.0, 2.0], &[1.5, 2.0], None, &mut s), -0.5);
        assert_eq!(
            m.raw(&[1.0, 2.0], &[f64::NAN, 2.0], None, &mut s),
            f64::NEG_INFINITY
        );
        assert!(m.better(-0.1, -0.5));
        assert!(
            register_metric(
                "mse",
                false,
                std::sync::Arc::new(|_: &[f64], _: &[f64], _: &[f64]| 0.0)
            )
            .is_err()
        );
    }

    use super::*;

    #[test]
    fn metrics_by_hand() {
        let y = [1.0, 2.0, 3.0, 4.0];
        let p = [1.5, 2.0, 2.0, 5.0];
        let mut s = Scratch::default();
        // |0.5| + 0 + 1 + 1 = 2.5 / 4
        assert_eq!(Metric::MeanAbsoluteError.raw(&y, &p, None, &mut s), 0.625);
        // 0.25 + 0 + 1 + 1 = 2.25 / 4
        assert_eq!(Metric::Mse.raw(&y, &p, None, &mut s), 0.5625);
        assert_eq!(Metric::Rmse.raw(&y, &p, None, &mut s), 0.75);
        let w = [1.0, 0.0, 2.0, 1.0];
        // (0.5 + 0 + 2 + 1) / 4
        assert_eq!(
            Metric::MeanAbsoluteError.raw(&y, &p, Some(&w), &mut s),
            0.875
        );
        // pearson of p and y: means 2.625, 2.5; cov = sum(dp dy) = ... by hand:
        // dp = [-1.125, -0.625, -0.625, 2.375], dy = [-1.5, -0.5, 0.5, 1.5]
        // sum dp dy = 1.6875 + 0.3125 - 0.3125 + 3.5625 = 5.25
        // sum dp^2 = 1.265625 + 0.390625 + 0.390625 + 5.640625 = 7.6875; sum dy^2 = 5
        let want = 5.25 / (7.6875f64 * 5.0).sqrt();
        let got = Metric::Pearson.raw(&y, &p, None, &mut s);
        assert!((got - want).abs() < 1e-15, "{got} {want}");
        // spearman: ranks of p = [1, 2.5, 2.5, 4] hmm: p sorted 1.5, 2, 2, 5 -> [1, 2.5, 2.5, 4]
        let rp = [1.0, 2.5, 2.5, 4.0];
        let ry = [1.0, 2.0, 3.0, 4.0];
        let want = Metric::Pearson.raw(&ry, &rp, None, &mut s);
        assert_eq!(Metric::Spearman.raw(&y, &p, None, &mut s), want);
        // Negative correlation gives its magnitude.
        let neg = [4.0, 3.0, 2.0, 1.0];
        assert!((Metric::Pearson.raw(&y, &neg, None, &mut s) - 1.0).abs() < 1e-15);
        // Constant predictions: correlation undefined, gplearn returns 0.
        assert_eq!(Metric::Pearson.raw(&y, &[2.0; 4], None, &mut s), 0.0);
    }

    #[test]
    fn non_finite_predictions_are_worst() {
        let y = [1.0, 2.0];
        let mut s = Scratch::default();
        for m in Metric::ALL {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert_eq!(m.raw(&y, &[1.0, bad], None, &mut s), m.worst(), "{m:?}");
            }
        }
        assert_eq!(r2_score(&y, &[1.0, f64::NAN], None), f64::NEG_INFINITY);
    }

    #[test]
    fn penalty_direction() {
        assert_eq!(Metric::Mse.penalized(1.0, 0.01, 10), 1.1);
        assert_eq!(Metric::Pearson.penalized(1.0, 0.01, 10), 0.9);
    }

    #[test]
    fn r2_by_hand() {
        let y = [1.0, 2.0, 3.0];
        assert_eq!(r2_score(&y, &y, None), 1.0);
        // ss_res = 0.25 * 2 = 0.5, ss_tot = 2: 1 - 0.25
        assert_eq!(r2_score(&y, &[1.5, 2.0, 2.5], None), 0.75);
    }

    #[test]
    fn pairwise_sum_matches_exact_sums_of_integers() {
        let a: Vec<f64> = (1..=1000).map(f64::from).collect();
        for n in [0, 1, 7, 8, 9, 128, 129, 1000] {
            assert_eq!(np_sum(&a[..n]), (n * (n + 1) / 2) as f64);
        }
    }

    #[test]
    fn ranks_with_ties() {
        let (mut out, mut order) = (Vec::new(), Vec::new());
        rankdata(&[3.0, 1.0, 3.0, 2.0, 3.0], &mut out, &mut order);
        assert_eq!(out, vec![4.0, 1.0, 4.0, 2.0, 4.0]);
    }
}
