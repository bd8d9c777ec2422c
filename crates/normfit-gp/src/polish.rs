//! Beyond gplearn (off by default): a minimax polish of the final programs' constants.
//!
//! The search scores programs by a mean (of squared or absolute residuals), so its best program
//! can have residuals many times its RMS in a corner of the domain. A user who needs a bound on
//! the error everywhere wants the largest weighted residual `max_i sqrt(w_i) |f(x_i) - y_i|` as
//! small as it can be for the program's shape. After the last generation, the polish takes
//! `candidates` distinct programs of the population, the best by raw fitness (what the fit
//! returns without the polish) and then the best by penalized fitness, each as it predicts (its
//! linear scaling as constants), and tunes each one's constants by Lawson's
//! iteratively reweighted least squares: `rounds` weighted Levenberg-Marquardt fits of at most
//! `iterations` steps each ([`super::optimize::optimize_on`], every row), each round multiplying
//! every row's weight by its share of the largest residual, so the weight gathers where the
//! error peaks. The constants with the smallest largest residual seen are kept (never worse than
//! the program's own), and the candidate with the smallest largest residual is the result
//! (ties: the better-ranked one). Candidates are polished in parallel, each on its own, so the
//! result does not depend on the thread count.

use super::budget::Stop;
use super::eval::{Columns, Evaluator};
use super::individual::Individual;
use super::optimize::{on_rows, optimize_on};
use super::problem::{Batch, Problem};
use super::program::Program;
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The polish's settings (a fit's `polish` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Polish {
    /// Distinct programs of the last population polished: the one with the best raw fitness
    /// (the fit's result without the polish), then the best by penalized fitness.
    pub candidates: usize,
    /// Reweighting rounds per candidate.
    pub rounds: usize,
    /// Levenberg-Marquardt steps per round.
    pub iterations: usize,
    /// Residuals relative to the target, `sqrt(w_i) |f(x_i) - y_i| / |y_i|` (every target value
    /// must then be nonzero).
    pub relative: bool,
}

impl Default for Polish {
    fn default() -> Polish {
        Polish {
            candidates: 4,
            rounds: 30,
            iterations: 30,
            relative: false,
        }
    }
}

/// Most rows the polish reads: beyond this, evenly spaced rows (so its memory stays bounded;
/// the tape holds one value per node and row).
pub const MAX_ROWS: usize = 1 << 16;
/// Most candidates, rounds or iterations.
pub const MAX_SETTING: usize = 10_000;
/// The floor of a row's weight factor per round, relative to the largest residual (keeps every
/// row in the fit).
const WEIGHT_FLOOR: f64 = 1e-3;
/// Rows weighted below this fraction of the largest weight sit out a round's fit.
const ACTIVE: f64 = 1e-6;

/// What the polish did: the result and its evidence (a fit record's `polish`).
#[derive(Debug, Clone, PartialEq)]
pub struct Polished {
    /// The polished program (scaling included), its fitness on every row.
    pub individual: Individual,
    /// Rank of the winning candidate (0: the best raw fitness, then by penalized fitness).
    pub rank: usize,
    /// Candidates polished.
    pub candidates: usize,
    /// The largest weighted residual of the program the fit returns without the polish (best
    /// raw fitness).
    pub max_residual_before: f64,
    /// The largest weighted residual of the result.
    pub max_residual: f64,
    /// Seconds the polish took.
    pub seconds: f64,
}

impl Polish {
    /// Checks the settings (each `1 ..= 10000`).
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("polish_candidates", self.candidates),
            ("polish_rounds", self.rounds),
            ("polish_iterations", self.iterations),
        ] {
            if !(1..=MAX_SETTING).contains(&v) {
                return Err(Error::param(name, v, "1 ..= 10000"));
            }
        }
        Ok(())
    }

    /// A generous estimate of the polish's seconds on `n_rows` rows for programs of up to
    /// `length` nodes on `threads` threads (its candidates run in parallel): every round of
    /// every candidate taking all its iterations, at 4 ns per node and row of an iteration (a
    /// forward and a backward sweep and the normal equations).
    pub fn estimate(&self, n_rows: usize, length: usize, threads: usize) -> f64 {
        let waves = self.candidates.div_ceil(threads.max(1));
        let per_iteration = n_rows.min(MAX_ROWS) as f64 * length as f64 * 4e-9;
        waves as f64 * self.rounds as f64 * self.iterations as f64 * per_iteration
    }

    /// Checks that the polish can run on `problem` (with `relative`: no zero target value);
    /// the loop calls it before the first generation.
    pub fn check(&self, problem: &Problem<'_>) -> Result<()> {
        match problem.y().iter().position(|&v| v == 0.0) {
            Some(i) if self.relative => Err(Error::data(
                "target",
                format!(
                    "row {}: 0, but polish_relative divides every residual by the target",
                    i + 1
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Polishes the candidates of `population` (whose best raw fitness is `best`, scored with
    /// `metric` and parsimony coefficient `c`) on `problem` (passed [`check`](Self::check));
    /// `None` when the best's raw fitness is not finite.
    /// Each candidate's rounds stop early when `stop` says so (keeping the best constants so
    /// far).
    pub fn run(
        &self,
        population: &[Individual],
        best: usize,
        problem: &Problem<'_>,
        scorer: super::score::Scorer,
        c: f64,
        stop: &Stop<'_>,
    ) -> Option<Polished> {
        let metric = scorer.metric;
        let t0 = Instant::now();
        if !population.get(best)?.raw_fitness.is_finite() {
            return None;
        }
        let mut order: Vec<usize> = (0..population.len())
            .filter(|&i| population[i].raw_fitness.is_finite())
            .collect();
        // Best penalized fitness first (a stable sort: ties in population order).
        let s = metric.sign();
        order.sort_by(|&a, &b| (s * population[b].fitness).total_cmp(&(s * population[a].fitness)));
        // The program the fit returns without the polish comes first, so the result is never
        // worse than it; then the best by penalized fitness.
        let mut picked: Vec<Program> = vec![population.get(best)?.scaled_program()];
        for &i in &order {
            if picked.len() >= self.candidates {
                break;
            }
            let prog = population[i].scaled_program();
            if !picked.contains(&prog) {
                picked.push(prog);
            }
        }
        let rows = rows_of(problem, self.relative);
        let data = rows.columns()?;
        let (x, y, w) = (data, rows.y.as_slice(), rows.w.as_deref());
        let before = max_residual(&Evaluator::new().eval(&picked[0], x), y, w);
        let polished: Vec<(Program, f64)> = picked
            .par_iter()
            .map(|p| minimax(p, x, y, w, self.rounds, self.iterations, stop))
            .collect();
        let (rank, (program, max)) = polished
            .into_iter()
            .enumerate()
            .reduce(|a, b| if b.1.1 < a.1.1 { b } else { a })?;
        // The scaling is part of the program by now.
        let scorer = super::score::Scorer {
            linear_scaling: false,
            ..scorer
        };
        let all = (problem.x(), problem.y(), problem.w());
        let raw = scorer.score(&mut Default::default(), &program, all).raw;
        let fitness = metric.penalized(raw, c, program.len());
        Some(Polished {
            individual: Individual {
                program,
                raw_fitness: raw,
                oob_fitness: None,
                fitness,
                scale: None,
                lineage: None,
            },
            rank,
            candidates: picked.len(),
            max_residual_before: before,
            max_residual: max,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// With `nsga2`: every member of `front` polished as the final program is (its constants
    /// tuned for the smallest largest residual, `rounds` x `iterations`, never worse than its
    /// own), in parallel and each on its own, rescored on every row of `problem` (its scaling is
    /// part of it by now), and the front made non-dominated again by that largest residual:
    /// the front a user chooses from is measured as the result is.
    pub fn front(
        &self,
        front: Vec<super::archive::FrontEntry>,
        problem: &Problem<'_>,
        scorer: super::score::Scorer,
        stop: &Stop<'_>,
    ) -> Vec<super::archive::FrontEntry> {
        let rows = rows_of(problem, self.relative);
        let Some(data) = rows.columns() else {
            return front;
        };
        let (x, y, w) = (data, rows.y.as_slice(), rows.w.as_deref());
        let scorer = super::score::Scorer {
            linear_scaling: false,
            ..scorer
        };
        let all = (problem.x(), problem.y(), problem.w());
        let polished: Vec<super::archive::FrontEntry> = front
            .into_par_iter()
            .map(|e| {
                let (program, max) =
                    minimax(&e.program, x, y, w, self.rounds, self.iterations, stop);
                let mut b = super::score::Buffers::default();
                let raw = scorer.score(&mut b, &program, all).raw;
                super::archive::FrontEntry {
                    raw_fitness: raw,
                    r2: super::fitness::r2_score(problem.y(), &b.pred, None),
                    ops: program.ops(),
                    max_residual: Some(max),
                    program,
                }
            })
            .collect();
        super::archive::non_dominated(polished, super::archive::Size::Ops, |a, b| {
            a.max_residual.unwrap_or(f64::INFINITY) < b.max_residual.unwrap_or(f64::INFINITY)
        })
    }
}

/// The rows the polish reads: every row, or [`MAX_ROWS`] evenly spaced ones; with `relative`,
/// weights `w_i / y_i^2`.
fn rows_of(problem: &Problem<'_>, relative: bool) -> Batch {
    let mut b = Batch::of(problem.x(), problem.y(), problem.w(), MAX_ROWS);
    if relative {
        let w = (0..b.y.len())
            .map(|i| b.w.as_ref().map_or(1.0, |w| w[i]) / (b.y[i] * b.y[i]))
            .collect();
        b.w = Some(w);
    }
    b
}

/// `max_i sqrt(w_i) |pred_i - y_i|` (infinite where a prediction is not finite).
pub fn max_residual(pred: &[f64], y: &[f64], w: Option<&[f64]>) -> f64 {
    let mut m: f64 = 0.0;
    for i in 0..y.len().min(pred.len()) {
        let r = residual(pred, y, w, i);
        if !r.is_finite() {
            return f64::INFINITY;
        }
        m = m.max(r);
    }
    m
}

/// Row `i`'s weighted residual `sqrt(w_i) |pred_i - y_i|`.
fn residual(pred: &[f64], y: &[f64], w: Option<&[f64]>, i: usize) -> f64 {
    w.map_or(1.0, |w| w[i].sqrt()) * (pred[i] - y[i]).abs()
}

/// Weighted Levenberg-Marquardt on the rows whose weight is above [`ACTIVE`] times the largest
/// (the others add less than that to the normal equations; late rounds weigh a few rows).
fn fit_active(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    weights: &[f64],
    iterations: usize,
) -> Program {
    let top = weights.iter().copied().fold(0.0, f64::max);
    let active: Vec<usize> = (0..y.len())
        .filter(|&i| weights[i] > top * ACTIVE)
        .collect();
    if active.len() == y.len() {
        return optimize_on(program, x, y, Some(weights), iterations);
    }
    on_rows(
        program,
        &Batch::rows(x, y, Some(weights), &active),
        iterations,
        optimize_on,
    )
}

/// `program` with its constants tuned for the smallest largest weighted residual on `(x, y, w)`
/// by Lawson's reweighting (see the module header), and that residual; never worse than the
/// program's own. Stops before a round when `stop` says so.
pub fn minimax(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    rounds: usize,
    iterations: usize,
    stop: &Stop<'_>,
) -> (Program, f64) {
    let n = y.len();
    let mut eval = Evaluator::new();
    let mut pred = vec![0.0; n];
    eval.eval_into(program, x, &mut pred);
    let mut best = (program.clone(), max_residual(&pred, y, w));
    if !best.1.is_finite() || best.1 == 0.0 {
        return best;
    }
    let mut lawson = vec![1.0; n];
    let mut weights = vec![0.0; n];
    let mut current = program.clone();
    for _ in 0..rounds {
        if stop.now() {
            break;
        }
        for i in 0..n {
            weights[i] = lawson[i] * w.map_or(1.0, |w| w[i]);
        }
        current = fit_active(&current, x, y, &weights, iterations);
        eval.eval_into(&current, x, &mut pred);
        let max = max_residual(&pred, y, w);
        if !max.is_finite() || max == 0.0 {
            if max == 0.0 {
                best = (current, 0.0);
            }
            break;
        }
        if max < best.1 {
            best = (current.clone(), max);
        }
        let mut sum = 0.0;
        for (i, l) in lawson.iter_mut().enumerate() {
            *l *= residual(&pred, y, w, i) / max + WEIGHT_FLOOR;
            sum += *l;
        }
        let mean = sum / n as f64;
        if !(mean.is_finite() && mean > 0.0) {
            break;
        }
        for l in &mut lawson {
            *l /= mean;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `e^x` on 201 evenly spaced points of `[0, 1]`.
    fn exp_data() -> (Vec<Vec<f64>>, Vec<f64>) {
        let xs: Vec<f64> = (0..=200).map(|i| i as f64 / 200.0).collect();
        let ys = xs.iter().map(|x| x.exp()).collect();
        (vec![xs], ys)
    }

    fn line(a: f64, b: f64) -> Program {
        Program::parse(&format!("add({a:?}, mul({b:?}, X0))"), None).unwrap()
    }

    fn max_of(p: &Program, cols: &[Vec<f64>], y: &[f64], w: Option<&[f64]>) -> f64 {
        let x = Columns::new(cols, y.len()).unwrap();
        max_residual(&Evaluator::new().eval(p, x), y, w)
    }

    #[test]
    fn the_polished_line_is_chebyshevs_best_line_for_exp_on_the_unit_interval() {
        // The best uniform line for a convex f on [0, 1]: slope f(1) - f(0) = e - 1, touching
        // at xi = ln(e - 1); the error E = (1 - (e - 1) (1 - ln(e - 1))) / 2 in closed form.
        let e = std::f64::consts::E;
        let best = (1.0 - (e - 1.0) * (1.0 - (e - 1.0).ln())) / 2.0;
        let (cols, y) = exp_data();
        let x = Columns::new(&cols, y.len()).unwrap();
        // Start from the least-squares line: its largest error is well above the minimax one.
        let l2 = optimize_on(&line(0.5, 0.5), x, &y, None, 50);
        let l2_max = max_of(&l2, &cols, &y, None);
        assert!(l2_max > 1.2 * best, "{l2_max} vs {best}");
        let (p, max) = minimax(&l2, x, &y, None, 30, 30, &Stop::never());
        // Lawson's reweighting converges linearly: 30 rounds come within 0.3% (scipy's linprog
        // gives the same 0.1059327 for these 201 points), and no line does better.
        assert!(max >= best * (1.0 - 1e-6), "{max} below the minimax {best}");
        assert!(max < best * 1.004, "{max} vs {best}");
        assert_eq!(max, max_of(&p, &cols, &y, None));
        let c: Vec<f64> = p
            .nodes()
            .iter()
            .filter_map(|n| match n {
                super::super::program::Node::Const(c) => Some(*c),
                _ => None,
            })
            .collect();
        assert!((c[1] - (e - 1.0)).abs() < 1e-2, "slope {}", c[1]);
    }

    #[test]
    fn relative_residuals_trade_absolute_error_for_relative_error() {
        let (cols, y) = exp_data();
        let x = Columns::new(&cols, y.len()).unwrap();
        let rel: Vec<f64> = y.iter().map(|v| 1.0 / (v * v)).collect();
        let (abs_p, _) = minimax(&line(1.0, 1.7), x, &y, None, 30, 30, &Stop::never());
        let (rel_p, _) = minimax(&line(1.0, 1.7), x, &y, Some(&rel), 30, 30, &Stop::never());
        let (abs_a, abs_r) = (
            max_of(&abs_p, &cols, &y, None),
            max_of(&abs_p, &cols, &y, Some(&rel)),
        );
        let (rel_a, rel_r) = (
            max_of(&rel_p, &cols, &y, None),
            max_of(&rel_p, &cols, &y, Some(&rel)),
        );
        assert!(rel_r < 0.95 * abs_r, "relative {rel_r} vs {abs_r}");
        assert!(abs_a < 0.95 * rel_a, "absolute {abs_a} vs {rel_a}");
    }

    #[test]
    fn the_polish_never_returns_a_worse_program_than_its_input() {
        let (cols, y) = exp_data();
        let x = Columns::new(&cols, y.len()).unwrap();
        for p in [
            line(0.894_07, 1.718_28),
            Program::parse("X0", None).unwrap(),
            Program::parse("div(1.0, sub(X0, 0.5))", None).unwrap(),
        ] {
            let before = max_of(&p, &cols, &y, None);
            let (q, max) = minimax(&p, x, &y, None, 5, 5, &Stop::never());
            assert!(max <= before, "{max} > {before} for {}", p.to_gplearn(None));
            assert_eq!(max, max_of(&q, &cols, &y, None));
        }
    }

    #[test]
    fn its_settings_are_checked_and_a_zero_target_is_refused_for_relative_residuals() {
        for (p, name) in [
            (
                Polish {
                    candidates: 0,
                    ..Polish::default()
                },
                "polish_candidates",
            ),
            (
                Polish {
                    rounds: 10_001,
                    ..Polish::default()
                },
                "polish_rounds",
            ),
            (
                Polish {
                    iterations: 0,
                    ..Polish::default()
                },
                "polish_iterations",
            ),
        ] {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(name) && e.contains("1 ..= 10000"), "{e}");
        }
        let cols = vec![vec![0.0, 1.0, 2.0]];
        let y = vec![1.0, 0.0, 2.0];
        let problem = Problem::new(Columns::new(&cols, 3).unwrap(), &y, None).unwrap();
        assert!(Polish::default().check(&problem).is_ok());
        let rel = Polish {
            relative: true,
            ..Polish::default()
        };
        let e = rel.check(&problem).unwrap_err().to_string();
        assert!(e.contains("row 2") && e.contains("polish_relative"), "{e}");
    }
}
