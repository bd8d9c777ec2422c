//! The one scorer: a program's predictions on a problem's rows, linearly scaled when asked
//! (beyond gplearn: the least-squares `alpha + beta f`, Keijzer's scaling), and its raw fitness
//! by the metric; with gplearn's `max_samples < 1`, in-bag and out-of-bag as gplearn's
//! `_Program.raw_fitness` / `oob_fitness_` (the out-of-bag rows drawn like numpy's
//! `sample_without_replacement`). The loop scores its offspring here, and the Pareto front and
//! the polish rescore their programs here.

use super::eval::{Columns, Evaluator};
use super::fitness::{Metric, Scratch};
use super::program::Program;
use super::random::Rng;

/// How programs are scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scorer {
    /// The metric of the raw fitness.
    pub metric: Metric,
    /// Whether predictions are linearly scaled before the metric (beyond gplearn).
    pub linear_scaling: bool,
}

/// A thread's buffers for scoring (reused across programs).
#[derive(Default)]
pub struct Buffers {
    eval: Evaluator,
    /// The last scored program's predictions (scaled, when the scorer scales).
    pub pred: Vec<f64>,
    scratch: Scratch,
    w_in: Vec<f64>,
    w_oob: Vec<f64>,
}

/// A program's score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scored {
    /// Raw fitness on the (in-bag) rows.
    pub raw: f64,
    /// Raw fitness on the out-of-bag rows (with `max_samples < 1`).
    pub oob: Option<f64>,
    /// The linear scaling `(alpha, beta)` applied, if any.
    pub scale: Option<(f64, f64)>,
}

impl Scorer {
    /// Scales `pred` in place by the least-squares `(alpha, beta)` on the weights `w` when
    /// this scorer scales (and a scaling exists).
    fn scale(&self, pred: &mut [f64], y: &[f64], w: Option<&[f64]>) -> Option<(f64, f64)> {
        if !self.linear_scaling {
            return None;
        }
        let s = super::scaling::fit(pred, y, w)?;
        super::scaling::apply(pred, s);
        Some(s)
    }

    /// `program` scored on every row of `(x, y, w)`; its predictions are left in `b.pred`.
    pub fn score(
        &self,
        b: &mut Buffers,
        program: &Program,
        (x, y, w): (Columns<'_>, &[f64], Option<&[f64]>),
    ) -> Scored {
        b.pred.resize(x.n_rows(), 0.0);
        b.eval.eval_into(program, x, &mut b.pred);
        let scale = self.scale(&mut b.pred, y, w);
        Scored {
            raw: self.metric.raw(y, &b.pred, w, &mut b.scratch),
            oob: None,
            scale,
        }
    }

    /// `program` scored on `n_in` in-bag rows of `(x, y, w)` and on the others, drawn from
    /// `rng` (gplearn's `max_samples`); every row when `n_in` is all of them. The scaling is
    /// fitted on the in-bag rows, and the out-of-bag rows see the same one.
    pub fn score_bagged(
        &self,
        b: &mut Buffers,
        program: &Program,
        (x, y, w): (Columns<'_>, &[f64], Option<&[f64]>),
        n_in: usize,
        rng: &mut Rng,
    ) -> Scored {
        let n = x.n_rows();
        if n_in == n {
            return self.score(b, program, (x, y, w));
        }
        b.pred.resize(n, 0.0);
        b.eval.eval_into(program, x, &mut b.pred);
        let base = |i: usize| w.map_or(1.0, |s| s[i]);
        b.w_in.clear();
        b.w_in.extend((0..n).map(base));
        b.w_oob.clear();
        b.w_oob.resize(n, 0.0);
        for i in rand::seq::index::sample(rng, n, n - n_in) {
            b.w_oob[i] = b.w_in[i];
            b.w_in[i] = 0.0;
        }
        let scale = self.scale(&mut b.pred, y, Some(&b.w_in));
        let raw = self.metric.raw(y, &b.pred, Some(&b.w_in), &mut b.scratch);
        let oob = self.metric.raw(y, &b.pred, Some(&b.w_oob), &mut b.scratch);
        Scored {
            raw,
            oob: Some(oob),
            scale,
        }
    }
}
