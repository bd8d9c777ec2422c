//! The derived quantities' statements in generated code, printed from their one definition
//! ([`crate::derived::QUANTITIES`]): Rust text directly, shaders through the lowered form
//! ([`super::ir::Sx`]) that the f32 evaluation also runs. A quantity is computed only when
//! the formula reads it or a quantity it reads needs it, each step once, in
//! [`Table::schedule`]'s order; a fixed parameter is a literal.

use super::ir::{Op, Sx};
use super::names;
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
            Some(v) => names::literal(v),
            None => p.name().to_string(),
        },
        Expr::Lit(v) => names::literal(*v),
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

/// Each derived quantity is one definition: a quantity added to a table (here a test-only one)
/// gets its value, its operation count, its Rust and its shader statements from that definition
/// alone.
#[cfg(test)]
mod tests {
    use super::{lowered, slot_name};
    use crate::codegen::shader::{self, Lang};
    use crate::derived::{Expr, Param, QUANTITIES, Quantity, TABLE, Table};
    use std::collections::BTreeSet;

    /// normfit's table and `cos_k = cos(theta(k)) = Q^(1/k) = expm1(ln Q / k) + 1`.
    fn with_cos_k() -> Vec<Quantity> {
        let mut v = QUANTITIES.to_vec();
        v.push(Quantity {
            name: "cos_k",
            column: true,
            def: Expr::Add(
                &Expr::Expm1(&Expr::Quot(&Expr::Ref("lnq"), &Expr::Param(Param::K))),
                &Expr::Lit(1.0),
            ),
        });
        v
    }

    #[test]
    fn a_quantity_added_to_a_table_gets_its_value_count_rust_and_wgsl_from_its_definition() {
        let q = with_cos_k();
        let t = Table::new(&q);
        assert_eq!(t.check(), Ok(()));
        let i = t.index("cos_k").unwrap();
        // Its value.
        for (n, k, qq) in [(50.0, 3.0, 0.5), (1e6, 0.5, 1.0 - 1e-9), (2.0, 1.5, 0.1)] {
            let v = t.value("cos_k", n, k, qq).unwrap();
            let want = f64::powf(qq, 1.0 / k);
            assert!((v / want - 1.0).abs() < 1e-14, "{v} vs {want}");
        }
        // Its count: ln Q, then a quotient, expm1 and an addition.
        assert_eq!(t.ops(&["cos_k"]), 4);
        assert_eq!(t.ops(&["cos_k", "acos_k"]), 1 + 3 + 5 + 1);
        // Its Rust, after the ln Q it reads, and with k fixed as a literal.
        let used = BTreeSet::from([i]);
        let (rust, reads, ops) = super::rust(&t, &used, [None; 3]);
        assert_eq!(
            rust,
            "    let lnq = q.ln();\n    let cos_k = (lnq / k).exp_m1() + 1.0;\n"
        );
        assert_eq!((reads, ops), (BTreeSet::from([1, 2]), 4));
        let (fixed_k, reads, _) = super::rust(&t, &used, [None, Some(3.0), None]);
        assert!(
            fixed_k.contains("let cos_k = (lnq / 3.0).exp_m1() + 1.0;"),
            "{fixed_k}"
        );
        assert_eq!(reads, BTreeSet::from([2]));
        // Its WGSL and GLSL, from the same lowered statements.
        let stmts = lowered(&t, &used, [None; 3]);
        let name = |s: usize| slot_name(&t, s);
        assert_eq!(
            shader::statements(Lang::Wgsl, &stmts, &name),
            "    let lnq = log(q);\n    let cos_k = normfit_expm1(lnq / k) + 1.0;\n"
        );
        assert_eq!(
            shader::statements(Lang::Glsl, &stmts, &name),
            "    float lnq = log(q);\n    float cos_k = normfit_expm1(lnq / k) + 1.0;\n"
        );
        // normfit's own table does not have it.
        assert_eq!(TABLE.value("cos_k", 50.0, 3.0, 0.5), None);
    }

    #[test]
    fn normfit_s_quantities_print_as_before_in_rust_and_wgsl() {
        let all: BTreeSet<usize> = ["a2", "s", "acos_k"]
            .iter()
            .map(|n| TABLE.index(n).unwrap())
            .collect();
        let (rust, _, ops) = super::rust(&TABLE, &all, [None, None, Some(0.5)]);
        assert_eq!(
            rust,
            "    let lnq = f64::ln(0.5);\n\
             \x20   let hk = ((lnq / k).exp_m1() * -0.5).sqrt().asin();\n\
             \x20   let hn = ((lnq / n).exp_m1() * -0.5).sqrt().asin();\n\
             \x20   let a = hk / hn;\n\
             \x20   let a2 = a * a;\n\
             \x20   let s = 1.0 / a2;\n\
             \x20   let acos_k = 2.0 * hk;\n"
        );
        assert_eq!(ops, 15);
        let stmts = lowered(&TABLE, &all, [None; 3]);
        let wgsl = shader::statements(Lang::Wgsl, &stmts, &shader::slot_name);
        assert!(
            wgsl.contains("    let hk = asin(sqrt(normfit_expm1(lnq / k) * (-0.5)));\n"),
            "{wgsl}"
        );
    }
}
