//! Local optimization of a program's constants (off by default; gplearn never tunes constants).
//!
//! Levenberg-Marquardt on the weighted squared residuals `sum_i w_i (f(x_i; c) - y_i)^2` over
//! the program's constants `c`, with the Jacobian from forward-mode derivatives of the prefix
//! program: every node carries its value column and one derivative column per constant,
//! evaluated over all rows at once (as Operon does). The protected functions differentiate as
//! their closures: a branch that returns a constant (`div` with `|x2| <= 0.001`, ...) has
//! derivative 0.

// Dense normal equations and Gaussian elimination read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::eval::Columns;
use super::functions::{Function, PROTECT};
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

/// Values and derivatives of a subtree over all rows: `val[r]`, `grad[j][r]`.
struct Jet {
    val: Vec<f64>,
    grad: Vec<Vec<f64>>,
}

fn jet(nodes: &[Node], i: usize, x: Columns<'_>, slots: &[usize], p: usize) -> (Jet, usize) {
    let rows = x.n_rows();
    match nodes[i] {
        Node::Feature(j) => (
            Jet {
                val: x.col(j as usize).to_vec(),
                grad: vec![vec![0.0; rows]; p],
            },
            i + 1,
        ),
        Node::Const(c) => {
            let mut grad = vec![vec![0.0; rows]; p];
            grad[slots[i]] = vec![1.0; rows];
            (
                Jet {
                    val: vec![c; rows],
                    grad,
                },
                i + 1,
            )
        }
        Node::Func(f) => {
            let (a, next) = jet(nodes, i + 1, x, slots, p);
            let (b, next) = if f.arity() == 2 {
                let (b, n2) = jet(nodes, next, x, slots, p);
                (Some(b), n2)
            } else {
                (None, next)
            };
            let mut val = vec![0.0; rows];
            // d f / d a and d f / d b per row.
            let mut da = vec![0.0; rows];
            let mut db = vec![0.0; rows];
            for r in 0..rows {
                let u = a.val[r];
                let v = b.as_ref().map_or(0.0, |b| b.val[r]);
                val[r] = f.apply(u, v);
                let (ga, gb) = match f {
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
                    Function::Sin => (u.cos(), 0.0),
                    Function::Cos => (-u.sin(), 0.0),
                    Function::Tan => {
                        let c = u.cos();
                        (1.0 / (c * c), 0.0)
                    }
                };
                da[r] = ga;
                db[r] = gb;
            }
            let mut grad = a.grad;
            for (j, g) in grad.iter_mut().enumerate() {
                for r in 0..rows {
                    let mut d = da[r] * g[r];
                    if let Some(b) = &b {
                        d += db[r] * b.grad[j][r];
                    }
                    g[r] = d;
                }
            }
            (Jet { val, grad }, next)
        }
    }
}

/// Weighted sum of squared residuals.
fn cost(pred: &[f64], y: &[f64], w: Option<&[f64]>) -> f64 {
    let mut s = 0.0;
    for (i, (p, t)) in pred.iter().zip(y).enumerate() {
        let r = p - t;
        s += w.map_or(1.0, |w| w[i]) * r * r;
    }
    if s.is_finite() { s } else { f64::INFINITY }
}

/// Solves `m x = b` (dense, `p x p`) by Gaussian elimination with partial pivoting.
fn solve(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let p = b.len();
    for col in 0..p {
        let piv = (col..p).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() < 1e-300 || !m[piv][col].is_finite() {
            return None;
        }
        m.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..p {
            let f = m[r][col] / m[col][col];
            for c in col..p {
                m[r][c] -= f * m[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = vec![0.0; p];
    for r in (0..p).rev() {
        let s: f64 = (r + 1..p).map(|c| m[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / m[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

fn with_constants(program: &Program, consts: &[usize], values: &[f64]) -> Program {
    let mut nodes = program.nodes().to_vec();
    for (&i, &v) in consts.iter().zip(values) {
        nodes[i] = Node::Const(v);
    }
    Program::from_valid(nodes)
}

/// The program with its constants optimized by at most `iterations` Levenberg-Marquardt steps
/// (the input itself if it has no constants, too many, or no step improves the fit).
pub fn optimize(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    iterations: usize,
) -> Program {
    if x.n_rows() > MAX_ROWS {
        let rows = x.n_rows();
        let pick: Vec<usize> = (0..MAX_ROWS).map(|i| i * rows / MAX_ROWS).collect();
        let cols: Vec<Vec<f64>> = (0..x.n_cols())
            .map(|j| pick.iter().map(|&r| x.col(j)[r]).collect())
            .collect();
        let ys: Vec<f64> = pick.iter().map(|&r| y[r]).collect();
        let ws: Option<Vec<f64>> = w.map(|w| pick.iter().map(|&r| w[r]).collect());
        // Every column was just sampled to MAX_ROWS values, so this cannot fail.
        return match Columns::new(&cols, MAX_ROWS) {
            Ok(sub) => optimize(program, sub, &ys, ws.as_deref(), iterations),
            Err(_) => program.clone(),
        };
    }
    let nodes = program.nodes();
    let consts: Vec<usize> = (0..nodes.len())
        .filter(|&i| matches!(nodes[i], Node::Const(_)))
        .collect();
    let p = consts.len();
    if p == 0 || p > MAX_CONSTANTS || iterations == 0 {
        return program.clone();
    }
    let mut slots = vec![0usize; nodes.len()];
    for (j, &i) in consts.iter().enumerate() {
        slots[i] = j;
    }
    let mut theta: Vec<f64> = consts
        .iter()
        .map(|&i| match nodes[i] {
            Node::Const(c) => c,
            _ => unreachable!(),
        })
        .collect();
    let mut current = program.clone();
    let (j0, _) = jet(current.nodes(), 0, x, &slots, p);
    let mut c0 = cost(&j0.val, y, w);
    if !c0.is_finite() {
        return program.clone();
    }
    let mut lambda = 1e-3;
    let rows = x.n_rows();
    let mut last = j0;
    for _ in 0..iterations {
        // Normal equations of the weighted residuals.
        let mut a = vec![vec![0.0; p]; p];
        let mut g = vec![0.0; p];
        for r in 0..rows {
            let wr = w.map_or(1.0, |w| w[r]);
            let res = last.val[r] - y[r];
            for i in 0..p {
                let ji = last.grad[i][r];
                if ji == 0.0 {
                    continue;
                }
                g[i] += wr * ji * res;
                for k in i..p {
                    a[i][k] += wr * ji * last.grad[k][r];
                }
            }
        }
        for i in 0..p {
            for k in 0..i {
                a[i][k] = a[k][i];
            }
        }
        let mut improved = false;
        for _ in 0..8 {
            let mut m = a.clone();
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += lambda * row[i].max(1e-12);
            }
            let Some(delta) = solve(m, g.iter().map(|v| -v).collect()) else {
                lambda *= 8.0;
                continue;
            };
            let trial: Vec<f64> = theta.iter().zip(&delta).map(|(t, d)| t + d).collect();
            let cand = with_constants(&current, &consts, &trial);
            let (jc, _) = jet(cand.nodes(), 0, x, &slots, p);
            let c1 = cost(&jc.val, y, w);
            if c1 < c0 {
                theta = trial;
                current = cand;
                c0 = c1;
                last = jc;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    current
}

#[cfg(test)]
mod tests {
    use super::*;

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
