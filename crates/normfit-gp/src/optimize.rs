//! Local optimization of a program's constants (off by default; gplearn never tunes constants).
//!
//! Levenberg-Marquardt on the weighted squared residuals `sum_i w_i (f(x_i; c) - y_i)^2` over
//! the program's constants `c`, with the Jacobian from reverse-mode derivatives over a tape of
//! preallocated per-thread buffers (one forward and one backward sweep per step); the tests
//! check it against the forward-mode optimizer it replaced (`forward`, test-only). The protected functions differentiate as
//! their closures: a branch that returns a constant (`div` with `|x2| <= 0.001`, ...) has
//! derivative 0.

// Dense normal equations and Gaussian elimination read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::eval::Columns;
use super::functions::{Function, PROTECT};
use super::problem::Batch;
use super::program::{Node, Program};

/// Constant optimization settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConstOpt {
    /// Probability that an offspring's constants are optimized before it is scored.
    pub probability: f64,
    /// Levenberg-Marquardt iterations per optimization.
    pub iterations: usize,
}

impl Default for ConstOpt {
    fn default() -> ConstOpt {
        ConstOpt {
            probability: 0.1,
            iterations: 10,
        }
    }
}

/// Most constants optimized in one program (larger programs keep theirs).
pub const MAX_CONSTANTS: usize = 24;
/// Rows used by the optimizer: at most this many, evenly spaced (Operon likewise optimizes on
/// a batch); the program is then scored on every row as usual.
pub const MAX_ROWS: usize = 256;

/// Weighted sum of squared residuals.
fn cost(pred: &[f64], y: &[f64], w: Option<&[f64]>) -> f64 {
    let mut s = 0.0;
    for (i, (p, t)) in pred.iter().zip(y).enumerate() {
        let r = p - t;
        s += w.map_or(1.0, |w| w[i]) * r * r;
    }
    if s.is_finite() { s } else { f64::INFINITY }
}

/// A constant optimizer: program, features, target, weights, iterations.
pub type Optimizer = fn(&Program, Columns<'_>, &[f64], Option<&[f64]>, usize) -> Program;

/// Runs `opt` on [`MAX_ROWS`] evenly spaced rows of `x` (Operon likewise optimizes on a batch).
fn on_batch(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    iterations: usize,
    opt: Optimizer,
) -> Program {
    on_rows(program, &Batch::of(x, y, w, MAX_ROWS), iterations, opt)
}

/// Runs `opt` on the rows of `batch` (the program itself for a batch of no rows).
pub fn on_rows(program: &Program, batch: &Batch, iterations: usize, opt: Optimizer) -> Program {
    match batch.columns() {
        Some(sub) => opt(program, sub, &batch.y, batch.w.as_deref(), iterations),
        None => program.clone(),
    }
}

/// Partial derivatives of `f` at `(u, v)` with respect to both arguments, as its protected
/// closure differentiates (a branch that returns a constant has derivative 0).
#[inline]
fn partials(f: Function, u: f64, v: f64) -> (f64, f64) {
    match f {
        Function::Add => (1.0, 1.0),
        Function::Sub => (1.0, -1.0),
        Function::Mul => (v, u),
        Function::Div => {
            if v.abs() > PROTECT {
                (1.0 / v, -u / (v * v))
            } else {
                (0.0, 0.0)
            }
        }
        Function::Sqrt => {
            let s = u.abs().sqrt();
            (if s > 0.0 { u.signum() * 0.5 / s } else { 0.0 }, 0.0)
        }
        Function::Log => (if u.abs() > PROTECT { 1.0 / u } else { 0.0 }, 0.0),
        Function::Abs => (u.signum(), 0.0),
        Function::Neg => (-1.0, 0.0),
        Function::Inv => (
            if u.abs() > PROTECT {
                -1.0 / (u * u)
            } else {
                0.0
            },
            0.0,
        ),
        Function::Max => {
            if u >= v {
                (1.0, 0.0)
            } else {
                (0.0, 1.0)
            }
        }
        Function::Min => {
            if u <= v {
                (1.0, 0.0)
            } else {
                (0.0, 1.0)
            }
        }
        Function::Exp => (if u < 100.0 { u.exp() } else { 0.0 }, 0.0),
        Function::Pow => {
            if u.abs() > PROTECT {
                let r = u.abs().powf(v);
                if r.is_finite() {
                    (v * r / u, r * u.abs().ln())
                } else {
                    (0.0, 0.0)
                }
            } else {
                (0.0, 0.0)
            }
        }
        // No derivative: programs that use one are not optimized (see `optimize_on`).
        Function::Custom(_) => (0.0, 0.0),
        Function::Sin => (u.cos(), 0.0),
        Function::Cos => (-u.sin(), 0.0),
        Function::Tan => {
            let c = u.cos();
            (1.0 / (c * c), 0.0)
        }
    }
}

/// Reusable buffers of the reverse-mode optimizer: one forward value and one adjoint per node and
/// row, the Jacobian (one row of derivatives per constant), the normal equations. Sized once per
/// program; nothing is allocated per node or per iteration.
#[derive(Default)]
pub struct Tape {
    /// Node kinds and children: `(first child, second child)` (usize::MAX where absent).
    kids: Vec<(usize, usize)>,
    /// Constant slot of each node (usize::MAX where not a constant).
    slot: Vec<usize>,
    val: Vec<f64>,
    adj: Vec<f64>,
    jac: Vec<f64>,
    normal: Vec<f64>,
    work: Vec<f64>,
    grad: Vec<f64>,
    rhs: Vec<f64>,
    trial: Vec<f64>,
}

impl Tape {
    /// Prepares the tape for `nodes` with `p` constants over `rows` rows.
    fn load(&mut self, nodes: &[Node], p: usize, rows: usize) {
        let n = nodes.len();
        self.kids.clear();
        self.slot.clear();
        let mut next_slot = 0;
        for (i, node) in nodes.iter().enumerate() {
            let kids = match node {
                Node::Func(f) if f.arity() == 2 => {
                    let b = super::program::subtree_end(nodes, i + 1).unwrap_or(n);
                    (i + 1, b)
                }
                Node::Func(_) => (i + 1, usize::MAX),
                _ => (usize::MAX, usize::MAX),
            };
            self.kids.push(kids);
            if node.parameter().is_some() {
                self.slot.push(next_slot);
                next_slot += 1;
            } else {
                self.slot.push(usize::MAX);
            }
        }
        for (buf, len) in [
            (&mut self.val, n * rows),
            (&mut self.adj, n * rows),
            (&mut self.jac, p * rows),
            (&mut self.normal, p * p),
            (&mut self.work, p * p),
            (&mut self.grad, p),
            (&mut self.rhs, p),
            (&mut self.trial, p),
        ] {
            buf.clear();
            buf.resize(len, 0.0);
        }
    }

    /// Forward pass: every node's value over the rows, constants from `theta`; returns the cost.
    fn forward(
        &mut self,
        nodes: &[Node],
        theta: &[f64],
        x: Columns<'_>,
        y: &[f64],
        w: Option<&[f64]>,
    ) -> f64 {
        let rows = x.n_rows();
        for i in (0..nodes.len()).rev() {
            let (a, b) = self.kids[i];
            let (head, tail) = self.val.split_at_mut((i + 1) * rows);
            let out = &mut head[i * rows..];
            match nodes[i] {
                Node::Feature(j) => out.copy_from_slice(x.col(j as usize)),
                Node::Const(_) => out.fill(theta[self.slot[i]]),
                Node::Weighted(j, _) => {
                    let wj = theta[self.slot[i]];
                    for (o, &v) in out.iter_mut().zip(x.col(j as usize)) {
                        *o = wj * v;
                    }
                }
                Node::Func(f) => {
                    let base = (i + 1) * rows;
                    let ua = &tail[(a - i - 1) * rows..(a - i) * rows];
                    if b == usize::MAX {
                        for r in 0..rows {
                            out[r] = f.apply(ua[r], 0.0);
                        }
                    } else {
                        let ub = &tail[(b * rows - base)..(b * rows - base + rows)];
                        for r in 0..rows {
                            out[r] = f.apply(ua[r], ub[r]);
                        }
                    }
                }
            }
        }
        cost(&self.val[..rows], y, w)
    }

    /// Backward pass after [`forward`](Self::forward): the Jacobian of the root's values with
    /// respect to the constants, `jac[slot * rows + r]`.
    fn backward(&mut self, nodes: &[Node], x: Columns<'_>) {
        let rows = self.val.len() / nodes.len().max(1);
        self.adj[..rows].fill(1.0);
        for i in 0..nodes.len() {
            match nodes[i] {
                Node::Const(_) => {
                    let s = self.slot[i];
                    self.jac[s * rows..(s + 1) * rows]
                        .copy_from_slice(&self.adj[i * rows..(i + 1) * rows]);
                }
                // d(w x)/dw = x.
                Node::Weighted(j, _) => {
                    let s = self.slot[i];
                    let col = x.col(j as usize);
                    for r in 0..rows {
                        self.jac[s * rows + r] = self.adj[i * rows + r] * col[r];
                    }
                }
                Node::Feature(_) => {}
                Node::Func(f) => {
                    let (a, b) = self.kids[i];
                    for r in 0..rows {
                        let u = self.val[a * rows + r];
                        let v = if b == usize::MAX {
                            0.0
                        } else {
                            self.val[b * rows + r]
                        };
                        let (ga, gb) = partials(f, u, v);
                        let up = self.adj[i * rows + r];
                        self.adj[a * rows + r] = up * ga;
                        if b != usize::MAX {
                            self.adj[b * rows + r] = up * gb;
                        }
                    }
                }
            }
        }
    }
}

/// Solves the `p x p` system in `m` (row-major, overwritten) for `b` (overwritten with the
/// solution) by Gaussian elimination with partial pivoting; `false` where it is singular.
fn solve_in_place(m: &mut [f64], b: &mut [f64], p: usize) -> bool {
    for col in 0..p {
        let mut piv = col;
        for r in col + 1..p {
            if m[r * p + col].abs() > m[piv * p + col].abs() {
                piv = r;
            }
        }
        if m[piv * p + col].abs() < 1e-300 || !m[piv * p + col].is_finite() {
            return false;
        }
        if piv != col {
            for c in 0..p {
                m.swap(col * p + c, piv * p + c);
            }
            b.swap(col, piv);
        }
        for r in col + 1..p {
            let f = m[r * p + col] / m[col * p + col];
            for c in col..p {
                m[r * p + c] -= f * m[col * p + c];
            }
            b[r] -= f * b[col];
        }
    }
    for r in (0..p).rev() {
        let mut s = b[r];
        for c in r + 1..p {
            s -= m[r * p + c] * b[c];
        }
        b[r] = s / m[r * p + r];
    }
    b.iter().all(|v| v.is_finite())
}

thread_local! {
    static TAPE: std::cell::RefCell<Tape> = std::cell::RefCell::new(Tape::default());
}

/// The constants of `nodes`, in prefix order.
fn constants(nodes: &[Node]) -> Vec<f64> {
    nodes.iter().filter_map(|n| n.parameter()).collect()
}

/// The program with its constants optimized by at most `iterations` Levenberg-Marquardt steps
/// (the input itself if it has no constants, too many, or no step improves the fit). The
/// Jacobian comes from reverse-mode differentiation of the prefix program over a tape of
/// preallocated per-thread buffers ([`Tape`]): one forward and one backward sweep per step.
pub fn optimize(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    iterations: usize,
) -> Program {
    if x.n_rows() > MAX_ROWS {
        return on_batch(program, x, y, w, iterations, optimize);
    }
    optimize_on(program, x, y, w, iterations)
}

/// [`optimize`] on every row of `x` (no batch; the tape holds one value per node and row).
pub fn optimize_on(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    iterations: usize,
) -> Program {
    let theta0 = constants(program.nodes());
    let p = theta0.len();
    // A registered function has no derivative: such a program keeps its constants.
    if p == 0 || p > MAX_CONSTANTS || iterations == 0 || program.has_custom() {
        return program.clone();
    }
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        levenberg_marquardt(&mut t, program, theta0, x, y, w, iterations)
    })
}

fn levenberg_marquardt(
    t: &mut Tape,
    program: &Program,
    mut theta: Vec<f64>,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    iterations: usize,
) -> Program {
    let nodes = program.nodes();
    let (p, rows) = (theta.len(), x.n_rows());
    t.load(nodes, p, rows);
    let mut c0 = t.forward(nodes, &theta, x, y, w);
    if !c0.is_finite() {
        return program.clone();
    }
    let mut lambda = 1e-3;
    let mut changed = false;
    for _ in 0..iterations {
        t.backward(nodes, x);
        // Normal equations of the weighted residuals.
        t.normal.fill(0.0);
        t.grad.fill(0.0);
        for r in 0..rows {
            let wr = w.map_or(1.0, |w| w[r]);
            let res = t.val[r] - y[r];
            for i in 0..p {
                let ji = t.jac[i * rows + r];
                if ji == 0.0 {
                    continue;
                }
                t.grad[i] += wr * ji * res;
                for k in i..p {
                    t.normal[i * p + k] += wr * ji * t.jac[k * rows + r];
                }
            }
        }
        for i in 0..p {
            for k in 0..i {
                t.normal[i * p + k] = t.normal[k * p + i];
            }
        }
        let mut improved = false;
        for _ in 0..8 {
            t.work.copy_from_slice(&t.normal);
            for i in 0..p {
                let d = t.work[i * p + i];
                t.work[i * p + i] += lambda * d.max(1e-12);
            }
            for i in 0..p {
                t.rhs[i] = -t.grad[i];
            }
            let (work, rhs) = (&mut t.work, &mut t.rhs);
            if !solve_in_place(work, rhs, p) {
                lambda *= 8.0;
                continue;
            }
            for i in 0..p {
                t.trial[i] = theta[i] + t.rhs[i];
            }
            let trial = std::mem::take(&mut t.trial);
            let c1 = t.forward(nodes, &trial, x, y, w);
            t.trial = trial;
            if c1 < c0 {
                theta.copy_from_slice(&t.trial);
                c0 = c1;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                changed = true;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
        // The tape holds the accepted point's values (its last forward pass).
    }
    if !changed {
        return program.clone();
    }
    let mut out = nodes.to_vec();
    let mut k = 0;
    for n in out.iter_mut() {
        if n.parameter().is_some() {
            *n = n.with_parameter(theta[k]);
            k += 1;
        }
    }
    Program::from_valid(out)
}

/// The Jacobian of `program`'s values at `x` with respect to its constants (in prefix order),
/// `jac[constant][row]`, by the reverse-mode tape (for tests and benchmarks).
pub fn jacobian(program: &Program, x: Columns<'_>) -> Vec<Vec<f64>> {
    let nodes = program.nodes();
    let theta = constants(nodes);
    let rows = x.n_rows();
    let mut t = Tape::default();
    t.load(nodes, theta.len(), rows);
    let zeros = vec![0.0; rows];
    t.forward(nodes, &theta, x, &zeros, None);
    t.backward(nodes, x);
    (0..theta.len())
        .map(|j| t.jac[j * rows..(j + 1) * rows].to_vec())
        .collect()
}

#[cfg(test)]
#[path = "optimize_forward.rs"]
mod forward;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tape_jacobian_matches_finite_differences_on_random_programs() {
        use crate::init::{InitMethod, Primitives, build_program};
        use crate::random::program_rng;
        let prims = Primitives {
            functions: vec![
                Function::Add,
                Function::Sub,
                Function::Mul,
                Function::Div,
                Function::Sin,
                Function::Sqrt,
            ],
            n_features: 2,
            const_range: Some((-2.0, 2.0)),
            // Weighted variables too: their weights are parameters of the tape.
            weighted: true,
        };
        let n = 40;
        let cols = vec![
            (0..n).map(|i| 0.3 + i as f64 / 17.0).collect::<Vec<f64>>(),
            (0..n).map(|i| 1.1 + ((i * 5) % 7) as f64 / 3.0).collect(),
        ];
        let x = Columns::new(&cols, n).unwrap();
        let mut checked = 0;
        for seed in 0..300 {
            let prog = build_program(
                &prims,
                (2, 5),
                InitMethod::HalfAndHalf,
                &mut program_rng(seed, 0, 0),
            );
            // Every parameter: the constants and the weights of weighted variables.
            let consts: Vec<usize> = (0..prog.len())
                .filter(|&i| prog.nodes()[i].parameter().is_some())
                .collect();
            if consts.is_empty() {
                continue;
            }
            let jac = jacobian(&prog, x);
            let mut ev = crate::Evaluator::new();
            for (j, &i) in consts.iter().enumerate() {
                let Some(c) = prog.nodes()[i].parameter() else {
                    unreachable!()
                };
                let h = 1e-6 * c.abs().max(1.0);
                let mut at = |v: f64| {
                    let mut nodes = prog.nodes().to_vec();
                    nodes[i] = nodes[i].with_parameter(v);
                    ev.eval(&Program::from_valid(nodes), x)
                };
                let (up, down) = (at(c + h), at(c - h));
                let (up4, down4) = (at(c + h / 4.0), at(c - h / 4.0));
                for r in 0..n {
                    let fd = (up[r] - down[r]) / (2.0 * h);
                    let fd4 = (up4[r] - down4[r]) / (h / 2.0);
                    let an = jac[j][r];
                    // Only where the central difference has converged (two step sizes agree):
                    // not at a protected branch, a kink or a pole.
                    if !(fd.is_finite() && fd4.is_finite() && an.is_finite())
                        || (fd - fd4).abs() > 1e-7 * (1.0 + fd4.abs())
                    {
                        continue;
                    }
                    assert!(
                        (fd4 - an).abs() <= 1e-5 * (1.0 + an.abs()),
                        "{prog} constant {j} row {r}: finite difference {fd4}, tape {an}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 2000, "{checked}");
    }

    #[test]
    fn the_tape_optimizer_agrees_with_the_forward_reference() {
        let n = 120;
        let x0: Vec<f64> = (0..n).map(|i| 0.1 + i as f64 / 30.0).collect();
        let y: Vec<f64> = x0.iter().map(|v| 1.7 * v / (0.4 + v) - 0.3).collect();
        let cols = vec![x0];
        let x = Columns::new(&cols, n).unwrap();
        let start = Program::parse("sub(div(mul(1.0, X0), add(1.0, X0)), 0.1)", None).unwrap();
        let a = optimize(&start, x, &y, None, 30);
        let b = super::forward::optimize_forward(&start, x, &y, None, 30);
        let ev = |p: &Program| super::super::Evaluator::new().eval(p, x);
        let (pa, pb) = (ev(&a), ev(&b));
        let ca = cost(&pa, &y, None);
        let cb = cost(&pb, &y, None);
        assert!(ca < 1e-20 && cb < 1e-20, "{ca} {cb}");
    }

    #[test]
    fn recovers_constants_of_a_rational_model() {
        // y = (2.5 x0 + 0.5) / (1 + 0.75 x1), started from wrong constants.
        let n = 200;
        let x0: Vec<f64> = (0..n).map(|i| i as f64 / 50.0).collect();
        let x1: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 / 5.0).collect();
        let y: Vec<f64> = (0..n)
            .map(|i| (2.5 * x0[i] + 0.5) / (1.0 + 0.75 * x1[i]))
            .collect();
        let cols = vec![x0, x1];
        let x = Columns::new(&cols, n).unwrap();
        let start =
            Program::parse("div(add(mul(1.0, X0), 0.1), add(1.0, mul(0.2, X1)))", None).unwrap();
        let fitted = optimize(&start, x, &y, None, 50);
        let pred = super::super::Evaluator::new().eval(&fitted, x);
        let worst = pred
            .iter()
            .zip(&y)
            .map(|(p, t)| (p - t).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "{fitted}: {worst}");
        // A program without constants is returned unchanged.
        let plain = Program::parse("mul(X0, X1)", None).unwrap();
        assert_eq!(optimize(&plain, x, &y, None, 10), plain);
    }
}
