//! A program as a hash-consed expression DAG, simplified without changing a single bit of any
//! result:
//!
//! * constant folding with the engine's own closures (a protected division folds only when its
//!   denominator is a constant: to `x / c` where `|c| > 0.001`, to `1` otherwise);
//! * identities exact in IEEE arithmetic: `x * 1`, `1 * x`, `x / 1`, `x - 0.0`, `x + (-0.0)` are
//!   `x`; `x * -1` is `-x`; `-(-x)` is `x`; `|(|x|)|` and `|-x|` are `|x|` (but not `x + 0.0`, which
//!   turns `-0.0` into `0.0`, nor `x - x` or `x * 0`, which are not 0 for infinities and NaN);
//! * common subexpressions: equal subtrees become one node (hash-consing), computed once.

use crate::gp::{Function, Node, Program};
use std::collections::HashMap;

/// A node id in the DAG.
pub type Id = usize;

/// One DAG node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Expr {
    /// Input parameter `i` of the generated function.
    Var(usize),
    /// A constant.
    Const(f64),
    /// A function of earlier nodes (the second id is unused for unary functions).
    Op(Function, Id, Id),
    /// Plain division `a / b`, from a simplified formula (whose denominator the simplifier
    /// proved farther than 0.001 from zero on the domain).
    Quot(Id, Id),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Key {
    Var(usize),
    Const(u64),
    Op(Function, Id, Id),
    Quot(Id, Id),
}

/// The DAG with its root.
#[derive(Debug, Clone, Default)]
pub struct Dag {
    /// Nodes; arguments always precede their users.
    pub nodes: Vec<Expr>,
    index: HashMap<Key, Id>,
}

/// What a program's feature becomes in the generated function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Input {
    /// Parameter `i` of the function.
    Param(usize),
    /// A value fixed by the scene.
    Fixed(f64),
}

impl Dag {
    fn intern(&mut self, e: Expr) -> Id {
        let key = match e {
            Expr::Var(i) => Key::Var(i),
            Expr::Const(c) => Key::Const(c.to_bits()),
            Expr::Op(f, a, b) => Key::Op(f, a, if f.arity() == 1 { 0 } else { b }),
            Expr::Quot(a, b) => Key::Quot(a, b),
        };
        if let Some(&id) = self.index.get(&key) {
            return id;
        }
        self.nodes.push(e);
        self.index.insert(key, self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    fn constant(&self, id: Id) -> Option<f64> {
        match self.nodes[id] {
            Expr::Const(c) => Some(c),
            _ => None,
        }
    }

    /// A function node, simplified (see the module documentation).
    fn op(&mut self, f: Function, a: Id, b: Id) -> Id {
        let (ca, cb) = (self.constant(a), self.constant(b));
        let is = |c: Option<f64>, v: f64| c.is_some_and(|c| c.to_bits() == v.to_bits());
        if f.arity() == 1 {
            if let Some(c) = ca {
                return self.intern(Expr::Const(f.apply(c, 0.0)));
            }
            match (f, self.nodes[a]) {
                (Function::Neg, Expr::Op(Function::Neg, x, _)) => return x,
                (Function::Abs, Expr::Op(Function::Abs, _, _)) => return a,
                (Function::Abs, Expr::Op(Function::Neg, x, _)) => {
                    return self.op(Function::Abs, x, x);
                }
                _ => {}
            }
            return self.intern(Expr::Op(f, a, a));
        }
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.intern(Expr::Const(f.apply(x, y)));
        }
        match f {
            Function::Mul if is(cb, 1.0) => return a,
            Function::Mul if is(ca, 1.0) => return b,
            Function::Mul if is(cb, -1.0) => return self.op(Function::Neg, a, a),
            Function::Mul if is(ca, -1.0) => return self.op(Function::Neg, b, b),
            Function::Div => {
                if let Some(c) = cb {
                    if c.abs() <= crate::gp::functions::PROTECT {
                        return self.intern(Expr::Const(1.0));
                    }
                    if c == 1.0 {
                        return a;
                    }
                }
            }
            Function::Sub if is(cb, 0.0) => return a,
            Function::Add if is(cb, -0.0) => return a,
            Function::Add if is(ca, -0.0) => return b,
            _ => {}
        }
        self.intern(Expr::Op(f, a, b))
    }

    /// The DAG of `program` with its features mapped to `inputs`; returns the DAG and its root.
    pub fn build(program: &Program, inputs: &[Input]) -> (Dag, Id) {
        let mut dag = Dag::default();
        let nodes = program.nodes();
        let root = dag.subtree(nodes, 0, inputs).0;
        (dag, root)
    }

    /// The DAG of a simplified formula (over the same features as the program) with its
    /// features mapped to `inputs`; its operations go through the same folding and sharing.
    pub fn from_formula(formula: &crate::simplify::Expr, inputs: &[Input]) -> (Dag, Id) {
        let mut dag = Dag::default();
        let root = dag.formula(formula, inputs);
        (dag, root)
    }

    fn formula(&mut self, e: &crate::simplify::Expr, inputs: &[Input]) -> Id {
        use crate::simplify::Expr as S;
        match e {
            S::Const(c) => self.intern(Expr::Const(*c)),
            S::Var(j) => {
                let e = match inputs.get(*j) {
                    Some(Input::Param(p)) => Expr::Var(*p),
                    Some(Input::Fixed(v)) => Expr::Const(*v),
                    None => Expr::Const(f64::NAN),
                };
                self.intern(e)
            }
            S::Add(a, b) | S::Sub(a, b) | S::Mul(a, b) => {
                let f = match e {
                    S::Add(..) => Function::Add,
                    S::Sub(..) => Function::Sub,
                    _ => Function::Mul,
                };
                let (a, b) = (self.formula(a, inputs), self.formula(b, inputs));
                self.op(f, a, b)
            }
            S::Div(a, b) => {
                let (a, b) = (self.formula(a, inputs), self.formula(b, inputs));
                match (self.constant(a), self.constant(b)) {
                    (Some(x), Some(y)) => self.intern(Expr::Const(x / y)),
                    _ => self.intern(Expr::Quot(a, b)),
                }
            }
            S::Pow(a, k) => {
                let x = self.formula(a, inputs);
                (1..*k).fold(x, |acc, _| self.op(Function::Mul, acc, x))
            }
            S::Neg(a) => {
                let x = self.formula(a, inputs);
                self.op(Function::Neg, x, x)
            }
            S::Func(f, args) => {
                let ids: Vec<Id> = args.iter().map(|a| self.formula(a, inputs)).collect();
                let a = ids.first().copied().unwrap_or(0);
                let b = ids.get(1).copied().unwrap_or(a);
                self.op(*f, a, b)
            }
        }
    }

    fn subtree(&mut self, nodes: &[Node], i: usize, inputs: &[Input]) -> (Id, usize) {
        match nodes[i] {
            Node::Feature(j) => {
                let e = match inputs[j as usize] {
                    Input::Param(p) => Expr::Var(p),
                    Input::Fixed(v) => Expr::Const(v),
                };
                (self.intern(e), i + 1)
            }
            Node::Const(c) => (self.intern(Expr::Const(c)), i + 1),
            // `mul(w, Xi)`, as the program prints it.
            Node::Weighted(j, w) => {
                let x = match inputs[j as usize] {
                    Input::Param(p) => Expr::Var(p),
                    Input::Fixed(v) => Expr::Const(v),
                };
                let (c, x) = (self.intern(Expr::Const(w)), self.intern(x));
                (self.op(Function::Mul, c, x), i + 1)
            }
            Node::Func(f) => {
                let (a, next) = self.subtree(nodes, i + 1, inputs);
                if f.arity() == 1 {
                    (self.op(f, a, a), next)
                } else {
                    let (b, next) = self.subtree(nodes, next, inputs);
                    (self.op(f, a, b), next)
                }
            }
        }
    }

    /// The operation nodes reachable from `root`, arguments first (the order of emission).
    pub fn schedule(&self, root: Id) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut order = Vec::new();
        let mut stack = vec![(root, false)];
        while let Some((id, done)) = stack.pop() {
            if done {
                order.push(id);
                continue;
            }
            if seen[id] {
                continue;
            }
            seen[id] = true;
            match self.nodes[id] {
                Expr::Op(f, a, b) => {
                    stack.push((id, true));
                    if f.arity() == 2 {
                        stack.push((b, false));
                    }
                    stack.push((a, false));
                }
                Expr::Quot(a, b) => {
                    stack.push((id, true));
                    stack.push((b, false));
                    stack.push((a, false));
                }
                Expr::Var(_) | Expr::Const(_) => {}
            }
        }
        order
    }

    /// Evaluates the DAG at `params` with the engine's closures (for tests).
    #[cfg(test)]
    pub fn eval(&self, root: Id, params: &[f64]) -> f64 {
        let mut vals = vec![0.0; self.nodes.len()];
        for (i, e) in self.nodes.iter().enumerate() {
            vals[i] = match *e {
                Expr::Var(p) => params[p],
                Expr::Const(c) => c,
                Expr::Op(f, a, b) => f.apply(vals[a], vals[b]),
                Expr::Quot(a, b) => vals[a] / vals[b],
            };
        }
        vals[root]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::eval::eval_row;

    fn build(text: &str) -> (Dag, Id) {
        let p = Program::parse(text, None).unwrap();
        Dag::build(&p, &[Input::Param(0), Input::Param(1), Input::Param(2)])
    }

    #[test]
    fn folds_and_shares_without_changing_values() {
        let text =
            "add(mul(div(X0, 0.5), 1.0), sub(div(X1, 0.0005), div(add(X0, X1), add(X0, X1))))";
        let (dag, root) = build(text);
        // div(X1, 0.0005) is 1 whatever X1; add(X0, X1) is computed once; * 1.0 is gone.
        let ops = dag.schedule(root).len();
        assert_eq!(ops, 5, "{:?}", dag.nodes); // X0/0.5, X0+X1, pdiv(s, s), 1 - that, sum
        let p = Program::parse(text, None).unwrap();
        for row in [
            [1.0, 2.0, 3.0],
            [-0.0, 0.0, 1.0],
            [f64::NAN, 1.0, 0.0],
            [1e300, 1e300, 0.0],
        ] {
            let (a, b) = (dag.eval(root, &row), eval_row(&p, &row));
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{row:?}"
            );
        }
    }

    #[test]
    fn only_exact_identities() {
        // x + 0.0 is kept (it turns -0.0 into 0.0); x - 0.0 and x * -1 simplify.
        let (dag, root) = build("add(X0, 0.0)");
        assert_eq!(dag.schedule(root).len(), 1);
        let (dag, root) = build("sub(X0, 0.0)");
        assert_eq!(dag.schedule(root).len(), 0);
        let (dag, root) = build("neg(mul(X0, -1.0))");
        assert_eq!(dag.schedule(root).len(), 0);
        let (dag, root) = build("sub(X0, X0)");
        assert_eq!(dag.schedule(root).len(), 1);
    }

    #[test]
    fn fixed_inputs_fold() {
        let p = Program::parse("mul(add(X1, 2.0), X0)", None).unwrap();
        let (dag, root) = Dag::build(&p, &[Input::Param(0), Input::Fixed(3.0), Input::Param(1)]);
        assert_eq!(dag.schedule(root).len(), 1);
        assert_eq!(dag.eval(root, &[2.0]), 10.0);
    }
}
