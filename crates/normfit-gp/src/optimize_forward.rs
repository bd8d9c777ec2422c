//! The forward-mode constant optimizer that the reverse-mode tape replaced (`optimize::forward`,
//! compiled for tests only), kept as the tests' independent reference for the tape optimizer
//! ([`super::optimize`]): forward-mode derivatives, every node carrying its value column and one derivative column per
//! constant, over all rows at once.

use super::super::eval::Columns;
use super::super::program::{Node, Program};
use super::{MAX_CONSTANTS, MAX_ROWS, cost, on_batch, partials};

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
        Node::Weighted(j, w) => {
            let col = x.col(j as usize);
            let mut grad = vec![vec![0.0; rows]; p];
            grad[slots[i]] = col.to_vec();
            (
                Jet {
                    val: col.iter().map(|&v| w * v).collect(),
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
                let (ga, gb) = partials(f, u, v);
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
        nodes[i] = nodes[i].with_parameter(v);
    }
    Program::from_valid(nodes)
}

/// The forward-mode optimizer, the tests' independent reference: forward-mode derivatives
/// with a fresh `Vec` per node per constant. Same steps as [`super::optimize`].
pub fn optimize_forward(
    program: &Program,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
    iterations: usize,
) -> Program {
    if x.n_rows() > MAX_ROWS {
        return on_batch(program, x, y, w, iterations, optimize_forward);
    }
    let nodes = program.nodes();
    let consts: Vec<usize> = (0..nodes.len())
        .filter(|&i| nodes[i].parameter().is_some())
        .collect();
    let p = consts.len();
    if p == 0 || p > MAX_CONSTANTS || iterations == 0 || program.has_custom() {
        return program.clone();
    }
    let mut slots = vec![0usize; nodes.len()];
    for (j, &i) in consts.iter().enumerate() {
        slots[i] = j;
    }
    let mut theta: Vec<f64> = consts
        .iter()
        .filter_map(|&i| nodes[i].parameter())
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
