//! The derived quantities' statements in generated code, printed from their one definition
//! ([`crate::derived::QUANTITIES`]): Rust text directly, shaders through the lowered form
//! ([`super::shader::Sx`]) that the f32 evaluation also runs. A quantity is computed only when
//! the formula reads it or a quantity it reads needs it, each step once, in
//! [`Table::schedule`]'s order; a fixed parameter is a literal.

use super::emit;
use super::shader::{Op, Sx};
use crate::derived::{Expr, Param, Table};
use std::collections::BTreeSet;

/// The statements computing the quantities `used` (positions in `table`) in Rust, exactly as
/// [`Table::values`] computes them: the text, the parameters it reads (by [`Param::index`]) and
/// its operation count.
pub fn rust(
    table: &Table<'_>,
    used: &BTreeSet<usize>,
    fixed: [Option<f64>; 3],
) -> (String, BTreeSet<usize>, usize) {
    let (mut text, mut reads, mut ops) = (String::new(), BTreeSet::new(), 0);
    for i in table.schedule(used.iter().copied()) {
        let q = &table.quantities()[i];
        q.def.params(&mut |p| {
            if fixed[p.index()].is_none() {
                reads.insert(p.index());
            }
        });
        text += &format!("    let {} = {};\n", q.name, rust_expr(&q.def, fixed));
        ops += q.def.ops();
    }
    (text, reads, ops)
}

/// Whether `e` prints as an infix operation (and so needs parentheses as an operand).
fn infix(e: &Expr) -> bool {
    matches!(
        e,
        Expr::Add(..) | Expr::Sub(..) | Expr::Mul(..) | Expr::Quot(..)
    )
}

/// Whether `e` prints as a literal (which takes no method call: `f64::ln(0.5)`).
fn literal(e: &Expr, fixed: [Option<f64>; 3]) -> bool {
    match e {
        Expr::Lit(_) => true,
        Expr::Param(p) => fixed[p.index()].is_some(),
        _ => false,
    }
}

fn rust_expr(e: &Expr, fixed: [Option<f64>; 3]) -> String {
    let method = |x: &Expr, m: &str| {
        let r = rust_expr(x, fixed);
        if literal(x, fixed) {
            format!("f64::{m}({r})")
        } else if infix(x) {
            format!("({r}).{m}()")
        } else {
            format!("{r}.{m}()")
        }
    };
    let bin = |x: &Expr, sym: &str, y: &Expr| {
        let side = |z: &Expr| {
            let t = rust_expr(z, fixed);
            if infix(z) { format!("({t})") } else { t }
        };
        format!("{} {sym} {}", side(x), side(y))
    };
    match e {
        Expr::Param(p) => match fixed[p.index()] {
            Some(v) => emit::literal(v),
            None => p.name().to_string(),
        },
        Expr::Lit(v) => emit::literal(*v),
        Expr::Ref(r) => (*r).to_string(),
        Expr::Ln(x) => method(x, "ln"),
        Expr::Expm1(x) => method(x, "exp_m1"),
        Expr::Sqrt(x) => method(x, "sqrt"),
        Expr::Asin(x) => method(x, "asin"),
        Expr::Add(x, y) => bin(x, "+", y),
        Expr::Sub(x, y) => bin(x, "-", y),
        Expr::Mul(x, y) => bin(x, "*", y),
        Expr::Quot(x, y) => bin(x, "/", y),
    }
}

/// The statements computing the quantities `used` lowered for the shaders: quantity `i` of
/// `table` defines slot `3 + i`, parameter `p` is slot `p` (or its literal when fixed).
pub fn lowered(
    table: &Table<'_>,
    used: &BTreeSet<usize>,
    fixed: [Option<f64>; 3],
) -> Vec<(usize, Sx)> {
    table
        .schedule(used.iter().copied())
        .into_iter()
        .map(|i| (3 + i, lower(table, &table.quantities()[i].def, fixed)))
        .collect()
}

fn lower(table: &Table<'_>, e: &Expr, fixed: [Option<f64>; 3]) -> Sx {
    let l = |x: &Expr| lower(table, x, fixed);
    let op = |o: Op, args: Vec<Sx>| Sx::Op(o, args);
    match e {
        Expr::Param(p) => match fixed[p.index()] {
            Some(v) => Sx::Lit(v),
            None => Sx::Slot(p.index()),
        },
        Expr::Lit(v) => Sx::Lit(*v),
        // A checked table names only its own quantities; anything else is NaN.
        Expr::Ref(r) => table
            .index(r)
            .map_or(Sx::Lit(f64::NAN), |j| Sx::Slot(3 + j)),
        Expr::Ln(x) => op(Op::Ln, vec![l(x)]),
        Expr::Expm1(x) => op(Op::Expm1, vec![l(x)]),
        Expr::Sqrt(x) => op(Op::Sqrt, vec![l(x)]),
        Expr::Asin(x) => op(Op::Asin, vec![l(x)]),
        Expr::Add(x, y) => op(Op::Add, vec![l(x), l(y)]),
        Expr::Sub(x, y) => op(Op::Sub, vec![l(x), l(y)]),
        Expr::Mul(x, y) => op(Op::Mul, vec![l(x), l(y)]),
        Expr::Quot(x, y) => op(Op::Quot, vec![l(x), l(y)]),
    }
}

/// The name of slot `i` for `table`: the parameters, the quantities, then temporaries `t0`, ...
pub fn slot_name(table: &Table<'_>, i: usize) -> String {
    let q = table.quantities();
    match i {
        i if i < 3 => Param::ALL[i].name().into(),
        i if i < 3 + q.len() => q[i - 3].name.into(),
        i => format!("t{}", i - 3 - q.len()),
    }
}
