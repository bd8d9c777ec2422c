//! Rust source for one DAG: one `let` per operation (so every line is short and rustfmt leaves
//! it as it is), the last operation as the tail expression, and the protected helpers it needs.

use super::dag::{Dag, Expr, Id};
use super::ir::Helper;
use super::names::literal;
use crate::gp::Function;
use std::collections::BTreeSet;

/// The Rust source of helper `h`, gplearn's closures in f64; `None` for the one Rust needs no
/// helper for (`exp_m1` is in std).
pub fn rust_helper(h: Helper) -> Option<&'static str> {
    Some({
        match h {
            Helper::Div => {
                "/// gplearn's protected division: `x1 / x2` where `|x2| > 0.001`, else 1.
#[inline]
fn pdiv(x1: f64, x2: f64) -> f64 {
    if x2.abs() > 0.001 { x1 / x2 } else { 1.0 }
}
"
            }
            Helper::Log => {
                "/// gplearn's protected logarithm: `ln|x1|` where `|x1| > 0.001`, else 0.
#[inline]
fn plog(x1: f64) -> f64 {
    if x1.abs() > 0.001 { x1.abs().ln() } else { 0.0 }
}
"
            }
            Helper::Inv => {
                "/// gplearn's protected inverse: `1 / x1` where `|x1| > 0.001`, else 0.
#[inline]
fn pinv(x1: f64) -> f64 {
    if x1.abs() > 0.001 { 1.0 / x1 } else { 0.0 }
}
"
            }
            Helper::Max => {
                "/// numpy's `maximum`: NaN if either argument is NaN.
#[inline]
fn pmax(x1: f64, x2: f64) -> f64 {
    if x1.is_nan() || x2.is_nan() {
        f64::NAN
    } else if x1 >= x2 {
        x1
    } else {
        x2
    }
}
"
            }
            Helper::Min => {
                "/// numpy's `minimum`: NaN if either argument is NaN.
#[inline]
fn pmin(x1: f64, x2: f64) -> f64 {
    if x1.is_nan() || x2.is_nan() {
        f64::NAN
    } else if x1 <= x2 {
        x1
    } else {
        x2
    }
}
"
            }
            Helper::Exp => {
                "/// normfit's protected exponential: `exp(min(x1, 100))`.
#[inline]
fn pexp(x1: f64) -> f64 {
    x1.min(100.0).exp()
}
"
            }
            Helper::Pow => {
                "/// normfit's protected power: `|x1|^x2` where `|x1| > 0.001` and finite, else 1.
#[inline]
fn ppow(x1: f64, x2: f64) -> f64 {
    if x1.abs() > 0.001 {
        let r = x1.abs().powf(x2);
        if r.is_finite() { r } else { 1.0 }
    } else {
        1.0
    }
}
"
            }
            Helper::Within => {
                "/// Whether `lo <= v <= hi` (false for NaN).
#[inline]
fn within(v: f64, lo: f64, hi: f64) -> bool {
    (lo..=hi).contains(&v)
}
"
            }
            Helper::Expm1 => return None,
        }
    })
}

/// The emitted body of one function.
#[derive(Debug, Clone)]
pub struct Body {
    /// The statements and tail, indented by four spaces.
    pub text: String,
    /// Helpers it calls.
    pub helpers: BTreeSet<Helper>,
    /// Operations emitted.
    pub ops: usize,
    /// Parameters it reads.
    pub used_params: BTreeSet<usize>,
    /// Whether a `x - x` appears (clippy's eq_op would flag it; it is kept because it is not 0
    /// for infinite or NaN `x`).
    pub self_subtraction: bool,
}

/// Emits the DAG's operations from `root` with the parameter names `params`.
pub fn body(dag: &Dag, root: Id, params: &[&str]) -> Body {
    let order = dag.schedule(root);
    let mut names = vec![String::new(); dag.nodes.len()];
    let mut helpers = BTreeSet::new();
    let mut used_params = BTreeSet::new();
    let mut self_subtraction = false;
    let operand = |id: Id, names: &[String], used: &mut BTreeSet<usize>| -> String {
        match dag.nodes[id] {
            Expr::Var(p) => {
                used.insert(p);
                params[p].to_string()
            }
            Expr::Const(c) if c < 0.0 || (c == 0.0 && c.is_sign_negative()) => {
                format!("({})", literal(c))
            }
            Expr::Const(c) => literal(c),
            Expr::Op(..) | Expr::Quot(..) => names[id].clone(),
        }
    };
    let mut text = String::new();
    for (i, &id) in order.iter().enumerate() {
        if let Expr::Quot(a, b) = dag.nodes[id] {
            let expr = format!(
                "{} / {}",
                operand(a, &names, &mut used_params),
                operand(b, &names, &mut used_params)
            );
            if i + 1 == order.len() {
                text += &format!("    {expr}\n");
            } else {
                names[id] = format!("t{i}");
                text += &format!("    let t{i} = {expr};\n");
            }
            continue;
        }
        let Expr::Op(f, a, b) = dag.nodes[id] else {
            unreachable!("schedule holds operations only")
        };
        let x = operand(a, &names, &mut used_params);
        let y = if f.arity() == 2 {
            operand(b, &names, &mut used_params)
        } else {
            String::new()
        };
        // Negative literals are parenthesized as operators' operands, not as call arguments
        // (where rustc's unused_parens would flag them).
        let (x, y) = match f {
            Function::Add | Function::Sub | Function::Mul | Function::Div => (x, y),
            _ => (bare(&x), bare(&y)),
        };
        self_subtraction |= matches!(f, Function::Sub) && a == b;
        let expr = call(f, &x, &y, (&dag.nodes[a], &dag.nodes[b]), &mut helpers);
        if i + 1 == order.len() {
            text += &format!("    {expr}\n");
        } else {
            names[id] = format!("t{i}");
            text += &format!("    let t{i} = {expr};\n");
        }
    }
    if order.is_empty() {
        // The whole program is a parameter or a constant.
        let s = match dag.nodes[root] {
            Expr::Var(p) => {
                used_params.insert(p);
                params[p].to_string()
            }
            Expr::Const(c) => literal(c),
            Expr::Op(..) | Expr::Quot(..) => unreachable!("an operation would be scheduled"),
        };
        text += &format!("    {s}\n");
    }
    Body {
        text,
        helpers,
        ops: order.len(),
        used_params,
        self_subtraction,
    }
}

/// The Rust expression of `f` on the operands `x` and `y` (the printed operands, and the DAG
/// nodes they are), noting in `helpers` the protected helpers it calls.
fn call(
    f: Function,
    x: &str,
    y: &str,
    operands: (&Expr, &Expr),
    helpers: &mut BTreeSet<Helper>,
) -> String {
    match f {
        Function::Add => format!("{x} + {y}"),
        Function::Sub => format!("{x} - {y}"),
        Function::Mul => format!("{x} * {y}"),
        Function::Div => match operands.1 {
            // The DAG keeps a constant denominator only where |c| > 0.001.
            Expr::Const(_) => format!("{x} / {y}"),
            _ => {
                helpers.insert(Helper::Div);
                format!("pdiv({}, {})", bare(x), bare(y))
            }
        },
        Function::Sqrt => match operands.0 {
            Expr::Op(Function::Abs, ..) => format!("{x}.sqrt()"),
            _ => format!("{x}.abs().sqrt()"),
        },
        Function::Log => {
            helpers.insert(Helper::Log);
            format!("plog({x})")
        }
        Function::Inv => {
            helpers.insert(Helper::Inv);
            format!("pinv({x})")
        }
        Function::Abs => format!("{x}.abs()"),
        Function::Neg => format!("-{x}"),
        Function::Max => {
            helpers.insert(Helper::Max);
            format!("pmax({x}, {y})")
        }
        Function::Min => {
            helpers.insert(Helper::Min);
            format!("pmin({x}, {y})")
        }
        Function::Sin => format!("{x}.sin()"),
        Function::Cos => format!("{x}.cos()"),
        Function::Tan => format!("{x}.tan()"),
        Function::Exp => {
            helpers.insert(Helper::Exp);
            format!("pexp({x})")
        }
        Function::Pow => {
            helpers.insert(Helper::Pow);
            format!("ppow({x}, {y})")
        }
        // Refused before emission (codegen takes no registered function).
        Function::Custom(_) => "f64::NAN".to_string(),
    }
}

/// An operand without the parentheses a negative literal gets as an operator's operand (a call
/// argument needs none: rustc's unused_parens would flag them).
fn bare(s: &str) -> String {
    s.trim_start_matches('(').trim_end_matches(')').to_string()
}
