//! The simplifier's rules one by one on small programs, then end to end on random programs.

use super::*;
use crate::gp::eval::eval_row;
use crate::gp::init::{Primitives, build_program};
use crate::gp::{InitMethod, random::program_rng};
use rand::Rng as _;

const BOX: [(f64, f64); 3] = [(1.0, 1000.0), (1.0, 5.0), (0.1, 0.9)];

fn run(text: &str) -> Simplified {
    simplify(&Program::parse(text, None).unwrap(), &BOX)
}

fn infix(text: &str) -> String {
    run(text).expr.infix(&["n".into(), "k".into(), "Q".into()])
}

#[test]
fn constants_fold() {
    assert_eq!(infix("mul(add(2.0, 3.0), X0)"), "5.0*n");
    assert_eq!(infix("div(div(1.0, 4.0), 2.0)"), "0.125");
    assert_eq!(infix("sub(X1, neg(2.0))"), "k + 2.0");
}

#[test]
fn like_terms_collect() {
    assert_eq!(
        infix("add(mul(0.5, X0), add(X1, mul(X0, 1.5)))"),
        "2.0*n + k"
    );
    assert_eq!(infix("add(X0, add(X0, add(X0, X0)))"), "4.0*n");
}

#[test]
fn opposites_cancel() {
    assert_eq!(infix("add(X1, sub(X0, X0))"), "k");
    assert_eq!(infix("sub(mul(X0, X1), mul(X1, X0))"), "0.0");
}

#[test]
fn a_proven_denominator_cancels_and_becomes_plain() {
    // k + 1 >= 2 on the box: the division is plain, and (n (k + 1)) / (k + 1) is n.
    assert_eq!(infix("div(mul(X0, add(X1, 1.0)), add(X1, 1.0))"), "n");
    assert_eq!(infix("div(X0, add(X1, 1.0))"), "n/(k + 1.0)");
}

#[test]
fn a_denominator_that_can_reach_zero_stays_protected() {
    // k - 2 is 0 at k = 2, inside [1, 5].
    let s = run("div(X0, sub(X1, 2.0))");
    assert_eq!(
        s.expr.infix(&["n".into(), "k".into(), "Q".into()]),
        "pdiv(n, k - 2.0)"
    );
    for k in [1.5, 2.0, 2.0005, 3.0] {
        let row = [7.0, k, 0.5];
        let p = eval_row(
            &Program::parse("div(X0, sub(X1, 2.0))", None).unwrap(),
            &row,
        );
        assert_eq!(s.expr.eval(&row), p, "k = {k}");
    }
    // A constant denominator within 0.001 of zero is gplearn's 1.
    assert_eq!(infix("div(X0, 0.0005)"), "1.0");
}

#[test]
fn common_factors_come_out() {
    // n k + n Q + n as n (k + Q + 1): 3 operations instead of 4.
    let s = run("add(mul(X0, X1), add(mul(X0, X2), X0))");
    assert_eq!(s.ops, 3, "{:?}", s.expr);
    // Terms over a common denominator: n/k + Q/k as (n + Q)/k.
    let s = run("add(div(X0, X1), div(X2, X1))");
    assert_eq!(s.ops, 2, "{:?}", s.expr);
}

#[test]
fn powers_count_their_multiplications() {
    let s = run("mul(mul(X0, X0), X0)");
    assert_eq!(infix("mul(mul(X0, X0), X0)"), "n^3");
    assert_eq!(s.ops, 2);
}

#[test]
fn a_rewrite_that_does_not_shorten_leaves_the_program() {
    // (n + 1)(k + 2): 3 operations either way, never more.
    let s = run("mul(add(X0, 1.0), add(X1, 2.0))");
    assert_eq!(s.ops, 3);
    assert_eq!(s.ops_program, 3);
}

#[test]
fn a_roots_scale_comes_out_and_joins_the_terms_coefficient() {
    // 0.5 sqrt(|4 n|) is sqrt(|n|): the scale folds into the term, one multiplication and
    // then the other gone; sqrt(|-9 k|) + sqrt(|k|) is one root, 4 sqrt(|k|).
    assert_eq!(infix("mul(0.5, sqrt(mul(4.0, X0)))"), "psqrt(n)");
    let s = run("mul(0.5, sqrt(mul(4.0, X0)))");
    assert_eq!((s.ops, s.ops_program), (1, 3));
    assert_eq!(infix("add(sqrt(mul(-9.0, X1)), sqrt(X1))"), "4.0*psqrt(k)");
    // Alone, the scale moves out and costs what it cost inside.
    assert_eq!(infix("sqrt(add(X0, X0))"), "1.4142135623730951*psqrt(n)");
    assert_eq!(run("sqrt(add(X0, X0))").ops, 2);
    // A sum under the root: its first non-constant term's coefficient comes out.
    assert_eq!(
        infix("mul(3.0, sqrt(add(mul(4.0, X1), mul(8.0, X2))))"),
        "6.0*psqrt(k + 2.0*Q)"
    );
    // The values stay: sqrt(|c x|) = sqrt(|c|) sqrt(|x|) for every sign of c and x.
    for text in [
        "mul(0.3, sqrt(mul(-7.0, sub(X1, 3.0))))",
        "sqrt(add(1.5, mul(-2.0, X2)))",
    ] {
        let p = Program::parse(text, None).unwrap();
        let f = simplify(&p, &BOX);
        for row in [[10.0, 1.0, 0.2], [10.0, 4.5, 0.9], [500.0, 3.0, 0.75]] {
            let (want, got) = (eval_row(&p, &row), f.expr.eval(&row));
            assert!(
                (want - got).abs() <= 1e-14 * want.abs().max(1.0),
                "{text}: {want} {got}"
            );
        }
    }
}

#[test]
fn other_functions_are_kept_with_simplified_arguments() {
    assert_eq!(infix("sin(add(X0, X0))"), "sin(2.0*n)");
    assert_eq!(infix("log(0.0005)"), "0.0");
    let s = run("add(sin(X0), sin(X0))");
    assert_eq!(s.ops, 2);
}

/// `|a| + |b|`-style magnitude of the program at a row: the scale its rounding errors are
/// relative to.
fn magnitude(nodes: &[Node], i: usize, row: &[f64]) -> (f64, f64, usize) {
    match nodes[i] {
        Node::Feature(j) => (row[j as usize], row[j as usize].abs(), i + 1),
        Node::Const(c) => (c, c.abs(), i + 1),
        Node::Weighted(j, w) => (w * row[j as usize], (w * row[j as usize]).abs(), i + 1),
        Node::Func(f) => {
            let (a, ma, next) = magnitude(nodes, i + 1, row);
            let (b, mb, next) = if f.arity() == 2 {
                magnitude(nodes, next, row)
            } else {
                (0.0, 0.0, next)
            };
            let v = f.apply(a, b);
            let m = match f {
                Function::Add | Function::Sub => ma + mb,
                Function::Mul => ma * mb,
                Function::Div if b.abs() > PROTECT => ma / b.abs() + v.abs(),
                _ => v.abs(),
            };
            (v, m.max(v.abs()), next)
        }
    }
}

#[test]
fn random_programs_keep_their_values_and_never_grow() {
    let prims = Primitives {
        functions: vec![Function::Add, Function::Sub, Function::Mul, Function::Div],
        n_features: 3,
        const_range: Some((-1.0, 1.0)),
        weighted: false,
    };
    let mut shorter = 0;
    let mut checked = 0usize;
    for i in 0..3000 {
        let mut rng = program_rng(15, 0, i);
        let p = build_program(&prims, (2, 6), InitMethod::HalfAndHalf, &mut rng);
        let s = simplify(&p, &BOX);
        assert!(
            s.ops <= s.ops_program,
            "{} grew: {:?}",
            p.to_gplearn(None),
            s
        );
        shorter += usize::from(s.ops < s.ops_program);
        for _ in 0..20 {
            let row: Vec<f64> = BOX.iter().map(|&(a, b)| rng.random_range(a..b)).collect();
            let (want, mag, _) = magnitude(p.nodes(), 0, &row);
            if !(want.is_finite() && mag.is_finite()) {
                continue;
            }
            let got = s.expr.eval(&row);
            checked += 1;
            assert!(
                (got - want).abs() <= 1e-9 * mag.max(1e-300),
                "{} at {row:?}: {got} vs {want} (magnitude {mag}); formula {:?}",
                p.to_gplearn(None),
                s.expr
            );
        }
    }
    assert!(checked > 50_000, "{checked}");
    assert!(
        shorter > 1000,
        "only {shorter} of 3000 programs got shorter"
    );
}
