//! Each derived quantity is one definition: a quantity added to a table (here a test-only one)
//! gets its value, its operation count, its Rust and its shader statements from that definition
//! alone.

use normfit::codegen::quantities;
use normfit::codegen::shader::{self, Lang};
use normfit::derived::{Expr, Param, QUANTITIES, Quantity, TABLE, Table};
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
    let (rust, reads, ops) = quantities::rust(&t, &used, [None; 3]);
    assert_eq!(
        rust,
        "    let lnq = q.ln();\n    let cos_k = (lnq / k).exp_m1() + 1.0;\n"
    );
    assert_eq!((reads, ops), (BTreeSet::from([1, 2]), 4));
    let (fixed_k, reads, _) = quantities::rust(&t, &used, [None, Some(3.0), None]);
    assert!(
        fixed_k.contains("let cos_k = (lnq / 3.0).exp_m1() + 1.0;"),
        "{fixed_k}"
    );
    assert_eq!(reads, BTreeSet::from([2]));
    // Its WGSL and GLSL, from the same lowered statements.
    let stmts = quantities::lowered(&t, &used, [None; 3]);
    let name = |s: usize| quantities::slot_name(&t, s);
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
    let (rust, _, ops) = quantities::rust(&TABLE, &all, [None, None, Some(0.5)]);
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
    let stmts = quantities::lowered(&TABLE, &all, [None; 3]);
    let wgsl = shader::statements(Lang::Wgsl, &stmts, &shader::slot_name);
    assert!(
        wgsl.contains("    let hk = asin(sqrt(normfit_expm1(lnq / k) * (-0.5)));\n"),
        "{wgsl}"
    );
}
