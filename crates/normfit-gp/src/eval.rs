//! Vectorized evaluation of prefix programs over column buffers.
//!
//! A program is evaluated node by node, not row by row: rows are taken in blocks of up to
//! [`BLOCK`] rows (small enough that the working buffers stay in L1/L2), and each function node
//! runs one tight loop over the block that the compiler vectorizes. The prefix sequence is
//! scanned from its end, so every function finds its arguments on a stack of operands:
//!
//! * a feature is a borrowed column slice (no copy);
//! * a constant stays a scalar, and a function of constants is folded to a scalar on the spot
//!   (a constant subtree costs nothing per row, and folding applies the very same closure, so
//!   the value is identical to evaluating it row by row);
//! * intermediate results live in reusable buffers, written in place where an argument's buffer
//!   can take the result.
//!
//! An [`Evaluator`] owns its buffers and reuses them across programs: evaluating allocates
//! nothing after the first program.

use super::functions::{self, Function};
use super::program::{Node, Program};

/// Rows per block.
pub const BLOCK: usize = 512;

/// A set of feature columns, all of the same length.
#[derive(Debug, Clone, Copy)]
pub struct Columns<'a> {
    cols: Cols<'a>,
    n_rows: usize,
}

/// Owned vectors or borrowed slices: either way, nothing is copied.
#[derive(Debug, Clone, Copy)]
enum Cols<'a> {
    Vecs(&'a [Vec<f64>]),
    Slices(&'a [&'a [f64]]),
}

fn check_lengths(mut lens: impl Iterator<Item = usize>, n_rows: usize) -> crate::Result<()> {
    match lens.position(|l| l != n_rows) {
        Some(j) => Err(crate::Error::data(
            "columns",
            format!("column X{j} does not have {n_rows} rows like the others"),
        )),
        None => Ok(()),
    }
}

impl<'a> Columns<'a> {
    /// Columns held in vectors; a typed error unless they all have `n_rows` values.
    pub fn new(cols: &'a [Vec<f64>], n_rows: usize) -> crate::Result<Columns<'a>> {
        check_lengths(cols.iter().map(Vec::len), n_rows)?;
        Ok(Columns {
            cols: Cols::Vecs(cols),
            n_rows,
        })
    }

    /// Columns borrowed as slices (e.g. from a larger table, or from numpy), without copying;
    /// a typed error unless they all have `n_rows` values.
    pub fn from_slices(cols: &'a [&'a [f64]], n_rows: usize) -> crate::Result<Columns<'a>> {
        check_lengths(cols.iter().map(|c| c.len()), n_rows)?;
        Ok(Columns {
            cols: Cols::Slices(cols),
            n_rows,
        })
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        match self.cols {
            Cols::Vecs(c) => c.len(),
            Cols::Slices(c) => c.len(),
        }
    }

    /// Column `j`.
    pub fn col(&self, j: usize) -> &'a [f64] {
        match self.cols {
            Cols::Vecs(c) => &c[j],
            Cols::Slices(c) => c[j],
        }
    }
}

enum Operand {
    Col(usize),
    Const(f64),
    Buf(Vec<f64>),
}

#[derive(Clone, Copy)]
enum Src<'s> {
    Slice(&'s [f64]),
    Scalar(f64),
}

/// Reusable evaluation state (operand stack and buffers). One per thread.
#[derive(Default)]
pub struct Evaluator {
    stack: Vec<Operand>,
    free: Vec<Vec<f64>>,
}

impl Evaluator {
    /// A new evaluator with no buffers yet.
    pub fn new() -> Evaluator {
        Evaluator::default()
    }

    /// Evaluates `program` on every row of `x` into `out` (`out.len() == x.n_rows()`).
    ///
    /// Panics if the program uses a feature index beyond `x`'s columns; callers validate
    /// programs against their data first (as the CLI and the regressor do).
    pub fn eval_into(&mut self, program: &Program, x: Columns<'_>, out: &mut [f64]) {
        assert_eq!(out.len(), x.n_rows());
        let n = x.n_rows();
        let mut r0 = 0;
        while r0 < n {
            let r1 = (r0 + BLOCK).min(n);
            self.eval_block(program.nodes(), x, r0, r1, &mut out[r0..r1]);
            r0 = r1;
        }
    }

    /// Evaluates `program` into a new vector.
    pub fn eval(&mut self, program: &Program, x: Columns<'_>) -> Vec<f64> {
        let mut out = vec![0.0; x.n_rows()];
        self.eval_into(program, x, &mut out);
        out
    }

    fn take_buf(&mut self, len: usize) -> Vec<f64> {
        let mut b = self.free.pop().unwrap_or_default();
        b.resize(len, 0.0);
        b
    }

    // A `Program` is valid by construction (`Program::new` checks every arity, and the
    // operators only splice whole subtrees), so the operand stack never runs short: a failed
    // `expect` here is a bug in normfit, never a consequence of input.
    #[allow(clippy::expect_used)]
    fn eval_block(
        &mut self,
        nodes: &[Node],
        x: Columns<'_>,
        r0: usize,
        r1: usize,
        out: &mut [f64],
    ) {
        let len = r1 - r0;
        fn src<'s>(op: &'s Operand, x: Columns<'s>, r0: usize, r1: usize) -> Src<'s> {
            match op {
                Operand::Col(j) => Src::Slice(&x.col(*j)[r0..r1]),
                Operand::Const(c) => Src::Scalar(*c),
                Operand::Buf(b) => Src::Slice(&b[..r1 - r0]),
            }
        }
        for node in nodes.iter().rev() {
            let op = match *node {
                Node::Feature(j) => Operand::Col(j as usize),
                Node::Const(c) => Operand::Const(c),
                // mul(w, Xj): w * x, as binary_into computes it.
                Node::Weighted(j, w) => {
                    let mut b = self.take_buf(len);
                    for (o, &v) in b[..len].iter_mut().zip(&x.col(j as usize)[r0..r1]) {
                        *o = w * v;
                    }
                    Operand::Buf(b)
                }
                // A registered function: one call over the block (its arguments materialized).
                Node::Func(Function::Custom(id)) => {
                    let arity = Function::Custom(id).arity();
                    let mut args: Vec<Operand> = (0..arity)
                        .map(|_| self.stack.pop().expect("valid program"))
                        .collect();
                    let mut bufs: Vec<Vec<f64>> = Vec::with_capacity(arity);
                    for a in args.drain(..) {
                        let mut b = self.take_buf(len);
                        match a {
                            Operand::Col(j) => b[..len].copy_from_slice(&x.col(j)[r0..r1]),
                            Operand::Const(c) => b[..len].fill(c),
                            Operand::Buf(ab) => {
                                b[..len].copy_from_slice(&ab[..len]);
                                self.free.push(ab);
                            }
                        }
                        bufs.push(b);
                    }
                    let mut out = self.take_buf(len);
                    {
                        let views: Vec<&[f64]> = bufs.iter().map(|b| &b[..len]).collect();
                        functions::call_custom(id, &views, &mut out[..len]);
                    }
                    self.free.extend(bufs);
                    Operand::Buf(out)
                }
                Node::Func(f) if f.arity() == 1 => {
                    let a = self.stack.pop().expect("valid program");
                    match a {
                        Operand::Const(c) => Operand::Const(f.apply(c, 0.0)),
                        Operand::Buf(mut b) => {
                            unary_in_place(f, &mut b[..len]);
                            Operand::Buf(b)
                        }
                        Operand::Col(_) => {
                            let mut b = self.take_buf(len);
                            unary_into(f, src(&a, x, r0, r1), &mut b[..len]);
                            Operand::Buf(b)
                        }
                    }
                }
                Node::Func(f) => {
                    let a = self.stack.pop().expect("valid program");
                    let b = self.stack.pop().expect("valid program");
                    match (a, b) {
                        (Operand::Const(p), Operand::Const(q)) => Operand::Const(f.apply(p, q)),
                        (Operand::Buf(mut ba), b) => {
                            binary_left(f, &mut ba[..len], src(&b, x, r0, r1));
                            if let Operand::Buf(bb) = b {
                                self.free.push(bb);
                            }
                            Operand::Buf(ba)
                        }
                        (a, Operand::Buf(mut bb)) => {
                            binary_right(f, src(&a, x, r0, r1), &mut bb[..len]);
                            Operand::Buf(bb)
                        }
                        (a, b) => {
                            let mut buf = self.take_buf(len);
                            binary_into(f, src(&a, x, r0, r1), src(&b, x, r0, r1), &mut buf[..len]);
                            Operand::Buf(buf)
                        }
                    }
                }
            };
            self.stack.push(op);
        }
        let result = self.stack.pop().expect("valid program");
        debug_assert!(self.stack.is_empty());
        match result {
            Operand::Col(j) => out.copy_from_slice(&x.col(j)[r0..r1]),
            Operand::Const(c) => out.fill(c),
            Operand::Buf(b) => {
                out.copy_from_slice(&b[..len]);
                self.free.push(b);
            }
        }
    }
}

/// Dispatches a function to a monomorphized kernel: `$k!(closure)` for each function.
macro_rules! dispatch {
    ($f:expr, $k:ident) => {
        match $f {
            Function::Add => $k!(|a: f64, b: f64| a + b),
            Function::Sub => $k!(|a: f64, b: f64| a - b),
            Function::Mul => $k!(|a: f64, b: f64| a * b),
            Function::Div => $k!(functions::div),
            Function::Max => $k!(functions::max),
            Function::Min => $k!(functions::min),
            Function::Sqrt => $k!(|a: f64, _b: f64| a.abs().sqrt()),
            Function::Log => $k!(|a: f64, _b: f64| functions::log(a)),
            Function::Abs => $k!(|a: f64, _b: f64| a.abs()),
            Function::Neg => $k!(|a: f64, _b: f64| -a),
            Function::Inv => $k!(|a: f64, _b: f64| functions::inv(a)),
            Function::Sin => $k!(|a: f64, _b: f64| a.sin()),
            Function::Cos => $k!(|a: f64, _b: f64| a.cos()),
            Function::Tan => $k!(|a: f64, _b: f64| a.tan()),
            Function::Exp => $k!(|a: f64, _b: f64| functions::exp(a)),
            Function::Pow => $k!(functions::pow),
            // Evaluated block by block before it reaches a kernel; per value here (constants).
            g @ Function::Custom(_) => $k!(move |a: f64, b: f64| g.apply(a, b)),
        }
    };
}

#[inline(always)]
fn map_in_place(f: impl Fn(f64, f64) -> f64, a: &mut [f64]) {
    for v in a.iter_mut() {
        *v = f(*v, 0.0);
    }
}

fn unary_in_place(f: Function, a: &mut [f64]) {
    macro_rules! k {
        ($g:expr) => {
            map_in_place($g, a)
        };
    }
    dispatch!(f, k)
}

fn unary_into(f: Function, a: Src<'_>, out: &mut [f64]) {
    let Src::Slice(a) = a else {
        unreachable!("constants are folded")
    };
    macro_rules! k {
        ($g:expr) => {{
            let g = $g;
            for (o, &v) in out.iter_mut().zip(a) {
                *o = g(v, 0.0);
            }
        }};
    }
    dispatch!(f, k)
}

#[inline(always)]
fn left_kernel(g: impl Fn(f64, f64) -> f64, a: &mut [f64], b: Src<'_>) {
    match b {
        Src::Slice(b) => {
            for (x, &y) in a.iter_mut().zip(b) {
                *x = g(*x, y);
            }
        }
        Src::Scalar(c) => {
            for x in a.iter_mut() {
                *x = g(*x, c);
            }
        }
    }
}

#[inline(always)]
fn right_kernel(g: impl Fn(f64, f64) -> f64, a: Src<'_>, b: &mut [f64]) {
    match a {
        Src::Slice(a) => {
            for (y, &x) in b.iter_mut().zip(a) {
                *y = g(x, *y);
            }
        }
        Src::Scalar(c) => {
            for y in b.iter_mut() {
                *y = g(c, *y);
            }
        }
    }
}

#[inline(always)]
fn into_kernel(g: impl Fn(f64, f64) -> f64, a: Src<'_>, b: Src<'_>, out: &mut [f64]) {
    match (a, b) {
        (Src::Slice(a), Src::Slice(b)) => {
            for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
                *o = g(x, y);
            }
        }
        (Src::Slice(a), Src::Scalar(c)) => {
            for (o, &x) in out.iter_mut().zip(a) {
                *o = g(x, c);
            }
        }
        (Src::Scalar(c), Src::Slice(b)) => {
            for (o, &y) in out.iter_mut().zip(b) {
                *o = g(c, y);
            }
        }
        (Src::Scalar(p), Src::Scalar(q)) => out.fill(g(p, q)),
    }
}

fn binary_left(f: Function, a: &mut [f64], b: Src<'_>) {
    macro_rules! k {
        ($g:expr) => {
            left_kernel($g, a, b)
        };
    }
    dispatch!(f, k)
}

fn binary_right(f: Function, a: Src<'_>, b: &mut [f64]) {
    macro_rules! k {
        ($g:expr) => {
            right_kernel($g, a, b)
        };
    }
    dispatch!(f, k)
}

fn binary_into(f: Function, a: Src<'_>, b: Src<'_>, out: &mut [f64]) {
    macro_rules! k {
        ($g:expr) => {
            into_kernel($g, a, b, out)
        };
    }
    dispatch!(f, k)
}

/// Reference evaluation of one row by recursion over the tree: slow, obviously correct, used
/// by the tests to check the vectorized evaluator.
pub fn eval_row(program: &Program, row: &[f64]) -> f64 {
    fn at(nodes: &[Node], i: usize, row: &[f64]) -> (f64, usize) {
        match nodes[i] {
            Node::Feature(j) => (row[j as usize], i + 1),
            Node::Const(c) => (c, i + 1),
            Node::Weighted(j, w) => (w * row[j as usize], i + 1),
            Node::Func(f) => {
                let (a, next) = at(nodes, i + 1, row);
                if f.arity() == 1 {
                    (f.apply(a, 0.0), next)
                } else {
                    let (b, next) = at(nodes, next, row);
                    (f.apply(a, b), next)
                }
            }
        }
    }
    at(program.nodes(), 0, row).0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vectorized_equals_row_by_row_bit_for_bit() {
        let n = 1300; // several blocks and a partial one
        let cols: Vec<Vec<f64>> = (0..3)
            .map(|j| {
                (0..n)
                    .map(|i| ((i * 7 + j * 13) % 101) as f64 / 50.0 - 1.0 + 0.0005 * j as f64)
                    .collect()
            })
            .collect();
        let x = Columns::new(&cols, n).unwrap();
        let mut ev = Evaluator::new();
        for text in [
            "add(mul(X0, X1), 0.5)",
            "div(X0, sub(X1, X1))",
            "div(sin(0.3), cos(X2))",
            "max(X0, min(X1, neg(X2)))",
            "log(inv(sqrt(abs(tan(X0)))))",
            "sub(add(1.0, 2.0), mul(X0, div(X1, X2)))",
            "X1",
            "0.25",
            "mul(add(X0, X1), add(X1, X2))",
        ] {
            let p = Program::parse(text, None).unwrap();
            let got = ev.eval(&p, x);
            for i in 0..n {
                let row = [cols[0][i], cols[1][i], cols[2][i]];
                let want = eval_row(&p, &row);
                assert!(
                    got[i].to_bits() == want.to_bits() || (got[i].is_nan() && want.is_nan()),
                    "{text} row {i}: {} vs {want}",
                    got[i]
                );
            }
        }
    }
}
