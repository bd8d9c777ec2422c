//! Algebraic simplification of a fitted program into a short formula , over the
//! domain it was fitted on.
//!
//! Not bit-exact (codegen's DAG is; this is what a person prints): the
//! program is rewritten into the normal form of `normal` (constants folded, like terms
//! collected, equal factors cancelled), then written back with common factors pulled out
//! (`Poly::to_expr`). A protected division becomes a plain one only where interval bounds
//! over the domain (`interval`) keep its denominator farther than 0.001 from zero, so the
//! formula and the program agree on the whole domain up to rounding; elsewhere it stays
//! `pdiv`. The result never has more operations than the program: where the rewrite does not
//! shorten it, the program itself with constants folded is the formula.
//!
//! Why not an e-graph (the egg crate): the programs gplearn evolves are long sums with many
//! copies of a few terms (`fits/paper_high.json` adds 24 copies of `-0.00395 n` at different
//! depths); collecting them through associativity and commutativity rewrites makes the
//! e-graph grow with every way of regrouping the sum, while a normal form with sorted terms
//! collects them in one pass, deterministically and in time linear in the terms.

pub(crate) mod expr;
mod interval;
mod normal;

pub use expr::Expr;
use interval::Interval;
use normal::{Factor, Poly};

use crate::gp::functions::PROTECT;
use crate::gp::{Function, Node, Program};

/// Interval evaluations one protected division may spend proving its denominator away from zero.
const PROOF_BUDGET: usize = 4096;
/// Interval evaluations one whole simplification may spend (past it, divisions stay protected).
const TOTAL_PROOF_BUDGET: usize = 200_000;
/// Programs longer than this are only constant-folded (the normal form costs more than linear
/// time in the length of a sum).
pub const MAX_NODES: usize = 10_000;

/// The normal form may build at most this many units of size (`size`) per node of the
/// program, plus [`WORK_BASE`]: past it (a product of many distinct sums makes the form
/// exponential in the program's size), the formula is the program with constants folded.
pub const WORK_PER_NODE: usize = 256;
/// See [`WORK_PER_NODE`].
pub const WORK_BASE: usize = 100_000;

/// The domain, what is left of the proof budget and of the normal form's work budget.
struct Ctx {
    boxes: Vec<Interval>,
    budget: std::cell::Cell<usize>,
    work: std::cell::Cell<usize>,
}

impl Ctx {
    /// Spends `n` units of work; false once the budget is gone.
    fn spend(&self, n: usize) -> bool {
        let left = self.work.get();
        self.work.set(left.saturating_sub(n));
        left >= n
    }
}

/// A simplified program.
#[derive(Debug, Clone, PartialEq)]
pub struct Simplified {
    /// The formula.
    pub expr: Expr,
    /// Its operations.
    pub ops: usize,
    /// The program's operations (its function nodes).
    pub ops_program: usize,
    /// Whether the normal form ran out of its work budget (the formula is then the program
    /// with constants folded).
    pub gave_up: bool,
}

/// The program's operations: its function nodes.
pub fn program_ops(program: &Program) -> usize {
    program
        .nodes()
        .iter()
        .filter(|n| matches!(n, Node::Func(_)))
        .count()
}

/// Simplifies `program` over the box `domain` (one range per feature; a missing or infinite
/// range leaves every division that needs it protected).
pub fn simplify(program: &Program, domain: &[(f64, f64)]) -> Simplified {
    let boxes: Vec<Interval> = (0..domain.len().max(max_feature(program) + 1))
        .map(|i| match domain.get(i) {
            Some(&(lo, hi)) if lo.is_finite() && hi.is_finite() => Interval::new(lo, hi),
            _ => Interval::WHOLE,
        })
        .collect();
    let ops_program = program_ops(program);
    let nodes = program.nodes();
    let long = nodes.len() > MAX_NODES;
    let ctx = Ctx {
        boxes,
        budget: std::cell::Cell::new(if long { 0 } else { TOTAL_PROOF_BUDGET }),
        work: std::cell::Cell::new(
            WORK_BASE.saturating_add(nodes.len().saturating_mul(WORK_PER_NODE)),
        ),
    };
    let folded = direct(nodes, 0, &ctx).0;
    let normal = if long {
        None
    } else {
        normal_form(nodes, 0, &ctx)
    };
    let gave_up = !long && ctx.work.get() == 0;
    let expr = match normal {
        Some((p, _)) if !gave_up => {
            let e = p.to_expr();
            if e.ops() <= folded.ops() { e } else { folded }
        }
        _ => folded,
    };
    Simplified {
        ops: expr.ops(),
        expr,
        ops_program,
        gave_up,
    }
}

fn max_feature(program: &Program) -> usize {
    program
        .nodes()
        .iter()
        .filter_map(|n| match n {
            Node::Feature(j) => Some(*j as usize),
            _ => None,
        })
        .max()
        .unwrap_or(0)
}

/// Bounds of `p` on the box `b`.
fn bound(p: &Poly, b: &[Interval]) -> Interval {
    let mut acc = Interval::point(0.0);
    for (m, c) in &p.0 {
        let mut t = Interval::point(c.0);
        for (f, e) in m {
            t = t.times(factor_bound(f, b).powi(*e));
        }
        acc = acc.plus(t);
    }
    acc
}

fn factor_bound(f: &Factor, b: &[Interval]) -> Interval {
    match f {
        Factor::Var(i) => b.get(*i).copied().unwrap_or(Interval::WHOLE),
        Factor::Sum(p) => bound(p, b),
        Factor::Func(g, args) => {
            let a = args.first().map_or(Interval::WHOLE, |a| bound(a, b));
            match g {
                Function::Abs => a.abs(),
                Function::Neg => a.times(Interval::point(-1.0)),
                Function::Sqrt => {
                    let m = a.abs();
                    Interval::new(m.lo.sqrt(), m.hi.sqrt())
                }
                Function::Sin | Function::Cos => Interval::new(-1.0, 1.0),
                _ => Interval::WHOLE,
            }
        }
    }
}

/// Whether `d` stays farther than 0.001 from zero on the whole box (within the budgets).
fn safe(d: &Poly, ctx: &Ctx) -> bool {
    let total = ctx.budget.get();
    let mut mine = total.min(PROOF_BUDGET);
    let before = mine;
    let ok = interval::proves_away_from_zero(&ctx.boxes, PROTECT, &mut mine, &|b| bound(d, b));
    ctx.budget.set(total - (before - mine));
    ok
}

/// The normal form of the subtree at `i` and the index after it; `None` where a constant is
/// not finite (no algebra holds there).
fn normal_form(nodes: &[Node], i: usize, ctx: &Ctx) -> Option<(Poly, usize)> {
    match *nodes.get(i)? {
        Node::Feature(j) => Some((Poly::factor(Factor::Var(j as usize)), i + 1)),
        Node::Const(c) => c.is_finite().then(|| (Poly::constant(c), i + 1)),
        Node::Weighted(j, w) => w.is_finite().then(|| {
            (
                Poly::constant(w).mul(&Poly::factor(Factor::Var(j as usize))),
                i + 1,
            )
        }),
        Node::Func(f) => {
            let (a, next) = normal_form(nodes, i + 1, ctx)?;
            let (b, next) = if f.arity() == 2 {
                normal_form(nodes, next, ctx)?
            } else {
                (Poly::default(), next)
            };
            // A product distributes one side over the other's terms: refuse before building
            // what the budget could not pay for.
            if matches!(f, Function::Mul | Function::Div | Function::Inv) {
                let (sa, sb) = (a.size(), b.size());
                let cost = sa
                    .saturating_mul(b.0.len().max(1))
                    .saturating_add(sb.saturating_mul(a.0.len().max(1)));
                if cost > ctx.work.get() {
                    ctx.work.set(0);
                    return None;
                }
            }
            let p = match (f, a.as_constant(), b.as_constant()) {
                (Function::Add, ..) => a.add(&b),
                (Function::Sub, ..) => a.add(&b.scale(-1.0)),
                (Function::Mul, ..) => a.mul(&b),
                (Function::Neg, ..) => a.scale(-1.0),
                (Function::Div, Some(x), Some(y)) => Poly::constant(f.apply(x, y)),
                (Function::Div, _, Some(y)) if y.abs() <= PROTECT => Poly::constant(1.0),
                (Function::Div, _, Some(y)) => a.div_scalar(y),
                (Function::Div, ..) if safe(&b, ctx) => a.div(&b),
                (Function::Inv, Some(x), _) => Poly::constant(f.apply(x, 0.0)),
                (Function::Inv, ..) if safe(&a, ctx) => Poly::constant(1.0).div(&a),
                (g, Some(x), y) if g.arity() == 1 || y.is_some() => {
                    Poly::constant(g.apply(x, y.unwrap_or(0.0)))
                }
                (Function::Sqrt, ..) => root(a),
                (g, ..) => {
                    let args = if g.arity() == 2 { vec![a, b] } else { vec![a] };
                    Poly::factor(Factor::Func(g, args))
                }
            };
            // Folding can overflow; the algebra stops there, and where the work budget is gone.
            let finite = p.0.iter().all(|(_, c)| c.0.is_finite());
            (finite && ctx.spend(p.size())).then_some((p, next))
        }
    }
}

/// gplearn's protected root `sqrt(|a|)` of a nonconstant `a`, with `a`'s scale taken out:
/// `sqrt(|c q|) = sqrt(|c|) sqrt(|q|)`, `q`'s first non-constant term with coefficient 1 (as a
/// sum factor keeps it). So `c1 * sqrt(c2 * x)` is one constant times `sqrt(x)`, one
/// multiplication fewer, and roots of one sum at two scales are one factor whose terms collect.
/// Where the scale would not be finite, the root stays as it is.
fn root(a: Poly) -> Poly {
    let (lead, q) = a.monic();
    let scale = lead.abs().sqrt();
    if scale > 0.0 && scale.is_finite() && q.0.iter().all(|(_, c)| c.0.is_finite()) {
        Poly::factor(Factor::Func(Function::Sqrt, vec![q])).scale(scale)
    } else {
        Poly::factor(Factor::Func(Function::Sqrt, vec![a]))
    }
}

/// The program as a formula with only constants folded and proven divisions made plain: the
/// fallback, never longer than the program.
fn direct(nodes: &[Node], i: usize, ctx: &Ctx) -> (Expr, usize) {
    match nodes.get(i) {
        None => (Expr::Const(f64::NAN), i),
        Some(Node::Feature(j)) => (Expr::Var(*j as usize), i + 1),
        Some(Node::Const(c)) => (Expr::Const(*c), i + 1),
        Some(&Node::Weighted(j, w)) => (
            Expr::bin(Expr::Mul, Expr::Const(w), Expr::Var(j as usize)),
            i + 1,
        ),
        Some(&Node::Func(f)) => {
            let (a, next) = direct(nodes, i + 1, ctx);
            let (b, next) = if f.arity() == 2 {
                direct(nodes, next, ctx)
            } else {
                (Expr::Const(0.0), next)
            };
            let e = match (f, &a, &b) {
                (_, Expr::Const(x), Expr::Const(y)) => Expr::Const(f.apply(*x, *y)),
                (g, Expr::Const(x), _) if g.arity() == 1 => Expr::Const(g.apply(*x, 0.0)),
                (Function::Add, ..) => Expr::bin(Expr::Add, a, b),
                (Function::Sub, ..) => Expr::bin(Expr::Sub, a, b),
                (Function::Mul, ..) => Expr::bin(Expr::Mul, a, b),
                (Function::Neg, ..) => Expr::Neg(Box::new(a)),
                (Function::Div, _, Expr::Const(y)) if y.abs() <= PROTECT => Expr::Const(1.0),
                (Function::Div, _, Expr::Const(_)) => Expr::bin(Expr::Div, a, b),
                (Function::Div, ..) => {
                    let proven = ctx.budget.get() > 0
                        && denominator(nodes, i + 1, ctx).is_some_and(|d| safe(&d, ctx));
                    if proven {
                        Expr::bin(Expr::Div, a, b)
                    } else {
                        Expr::Func(f, vec![a, b])
                    }
                }
                (g, ..) if g.arity() == 2 => Expr::Func(g, vec![a, b]),
                (g, ..) => Expr::Func(g, vec![a]),
            };
            (e, next)
        }
    }
}

/// The normal form of the second argument of the binary function whose first argument starts
/// at `first`.
fn denominator(nodes: &[Node], first: usize, ctx: &Ctx) -> Option<Poly> {
    let after_first = crate::gp::program::subtree_end(nodes, first)?;
    normal_form(nodes, after_first, ctx).map(|(p, _)| p)
}

#[cfg(test)]
mod tests;
