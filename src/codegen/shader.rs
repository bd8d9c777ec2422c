//! WGSL and GLSL from the same DAGs the Rust emitter writes, for the renderers that evaluate the
//! normalization per pixel (textured materials).
//!
//! Shaders compute in f32. The operations are lowered once into [`Lowered`] statements, which
//! are both rendered (WGSL: `fn ... -> f32` and `let`; GLSL: a function library with no
//! `#version` and no `main`, meant to be included) and evaluated here in f32 ([`Lowered::eval_f32`])
//! so that each function's comment states its measured f32 error against the engine's f64
//! program. The derived quantities follow [`crate::derived`], with one change: shading
//! languages have no `expm1`, so `normfit_expm1` computes `exp(x) - 1` without the cancellation
//! near 0 (its degree-11 Taylor polynomial for `|x| < 0.5`, truncation below 1.1e-12). Protected
//! operations are the helpers `normfit_pdiv`, `normfit_plog`, `normfit_pinv`, each emitted only
//! where used; `max` and `min` are the languages' own, whose NaN behaviour the languages leave
//! open (numpy's propagates NaN).

use super::dag::{Dag, Expr as D, Id};
use crate::error::Result;
use crate::gp::Function;
use std::collections::BTreeSet;

use super::ir::{EXPM1_C, apply_f32};
pub use super::ir::{Helper, Op, Sx};
use super::syntax::{Binding, Ty};
pub use super::syntax::{Lang, literal32};

/// Slots 0..3 are the parameters n, k, q, then one per derived quantity
/// ([`crate::derived::QUANTITIES`]), then the temporaries `t0`, `t1`, ...
const TEMPS: usize = 3 + crate::derived::QUANTITIES.len();

/// The name of slot `i`.
pub fn slot_name(i: usize) -> String {
    super::quantities::slot_name(&crate::derived::TABLE, i)
}

/// A function body lowered for f32: statements, each defining a slot, and the returned value.
#[derive(Debug, Clone, PartialEq)]
pub struct Lowered {
    /// `(slot, value)` in order.
    pub stmts: Vec<(usize, Sx)>,
    /// The returned value.
    pub result: Sx,
}

fn var(i: usize, fixed: [Option<f64>; 3]) -> Sx {
    match fixed.get(i).copied().flatten() {
        Some(v) => Sx::Lit(v),
        None => Sx::Slot(i),
    }
}

fn op(o: Op, args: Vec<Sx>) -> Sx {
    Sx::Op(o, args)
}

/// Lowers the DAG from `root`, with the derived quantities it reads computed first (`fixed`:
/// the material's fixed n, k, Q, as literals).
pub fn lower(dag: &Dag, root: Id, fixed: [Option<f64>; 3]) -> Lowered {
    let order = dag.schedule(root);
    let mut slot_of = vec![usize::MAX; dag.nodes.len()];
    let mut used = BTreeSet::new();
    let value = |id: Id, slot_of: &[usize], used: &mut BTreeSet<usize>| -> Sx {
        match dag.nodes[id] {
            D::Var(p) => {
                used.insert(p);
                var(p, fixed)
            }
            D::Const(c) => Sx::Lit(c),
            D::Op(..) | D::Quot(..) => Sx::Slot(slot_of[id]),
        }
    };
    let mut body = Vec::new();
    for (i, &id) in order.iter().enumerate() {
        let sx = match dag.nodes[id] {
            D::Quot(a, b) => op(
                Op::Quot,
                vec![value(a, &slot_of, &mut used), value(b, &slot_of, &mut used)],
            ),
            D::Op(f, a, b) => {
                let x = value(a, &slot_of, &mut used);
                let mut y = || value(b, &slot_of, &mut used);
                match f {
                    Function::Add => op(Op::Add, vec![x, y()]),
                    Function::Sub => op(Op::Sub, vec![x, y()]),
                    Function::Mul => op(Op::Mul, vec![x, y()]),
                    // The DAG keeps a constant denominator only where |c| > 0.001.
                    Function::Div if matches!(dag.nodes[b], D::Const(_)) => {
                        op(Op::Quot, vec![x, y()])
                    }
                    Function::Div => op(Op::PDiv, vec![x, y()]),
                    Function::Sqrt => op(Op::SqrtAbs, vec![x]),
                    Function::Log => op(Op::PLog, vec![x]),
                    Function::Abs => op(Op::Abs, vec![x]),
                    Function::Neg => op(Op::Neg, vec![x]),
                    Function::Inv => op(Op::PInv, vec![x]),
                    Function::Exp => op(Op::PExp, vec![x]),
                    Function::Pow => op(Op::PPow, vec![x, y()]),
                    // Refused before lowering (codegen takes no registered function).
                    Function::Custom(_) => Sx::Lit(f64::NAN),
                    Function::Max => op(Op::Max, vec![x, y()]),
                    Function::Min => op(Op::Min, vec![x, y()]),
                    Function::Sin => op(Op::Sin, vec![x]),
                    Function::Cos => op(Op::Cos, vec![x]),
                    Function::Tan => op(Op::Tan, vec![x]),
                }
            }
            D::Var(_) | D::Const(_) => continue,
        };
        slot_of[id] = TEMPS + i;
        body.push((TEMPS + i, sx));
    }
    let result = value(root, &slot_of, &mut used);
    let result = match body.last() {
        // The last operation is the result: return it, no temporary.
        Some((s, _)) if result == Sx::Slot(*s) => body.pop().map_or(result, |(_, sx)| sx),
        _ => result,
    };
    // The derived quantities the body reads (slot 3 + i is quantity i).
    let derived: BTreeSet<usize> = used.iter().filter(|&&v| v >= 3).map(|v| v - 3).collect();
    let mut stmts = super::quantities::lowered(&crate::derived::TABLE, &derived, fixed);
    stmts.extend(body);
    Lowered { stmts, result }
}

impl Lowered {
    /// The value at `(n, k, q)` in f32 (what a shader computes, with IEEE f32 operations; a
    /// GPU's `log`, `exp`, `sqrt` and `asin` may differ by a few ulps).
    pub fn eval_f32(&self, nkq: [f64; 3]) -> f64 {
        let mut slots = vec![0.0f32; TEMPS + self.stmts.len() + 1];
        for (i, v) in nkq.iter().enumerate() {
            slots[i] = *v as f32;
        }
        let get = |sx: &Sx, slots: &[f32]| eval32(sx, slots);
        for (s, sx) in &self.stmts {
            let v = get(sx, &slots);
            if let Some(slot) = slots.get_mut(*s) {
                *slot = v;
            }
        }
        f64::from(get(&self.result, &slots))
    }

    /// The value at `(n, k, q)` in f64 (the same statements; for tests of the lowering).
    #[cfg(test)]
    pub fn eval_f64(&self, nkq: [f64; 3]) -> f64 {
        let mut slots = vec![0.0f64; TEMPS + self.stmts.len() + 1];
        slots[..3].copy_from_slice(&nkq);
        for (s, sx) in &self.stmts {
            let v = eval64(sx, &slots);
            if let Some(slot) = slots.get_mut(*s) {
                *slot = v;
            }
        }
        eval64(&self.result, &slots)
    }

    /// The helpers the statements call.
    pub fn helpers(&self) -> BTreeSet<Helper> {
        let mut out = BTreeSet::new();
        fn walk(sx: &Sx, out: &mut BTreeSet<Helper>) {
            if let Sx::Op(o, args) = sx {
                if let Some(h) = o.helper() {
                    out.insert(h);
                }
                args.iter().for_each(|a| walk(a, out));
            }
        }
        for (_, sx) in &self.stmts {
            walk(sx, &mut out);
        }
        walk(&self.result, &mut out);
        out
    }

    /// Operations in the statements and the result.
    pub fn ops(&self) -> usize {
        fn count(sx: &Sx) -> usize {
            match sx {
                Sx::Op(_, args) => 1 + args.iter().map(count).sum::<usize>(),
                _ => 0,
            }
        }
        self.stmts.iter().map(|(_, s)| count(s)).sum::<usize>() + count(&self.result)
    }

    /// Every literal, for the f32 range check.
    fn literals(&self) -> Vec<f64> {
        let mut out = Vec::new();
        fn walk(sx: &Sx, out: &mut Vec<f64>) {
            match sx {
                Sx::Lit(v) => out.push(*v),
                Sx::Op(_, args) => args.iter().for_each(|a| walk(a, out)),
                Sx::Slot(_) => {}
            }
        }
        for (_, sx) in &self.stmts {
            walk(sx, &mut out);
        }
        walk(&self.result, &mut out);
        out
    }
}

fn eval32(sx: &Sx, slots: &[f32]) -> f32 {
    match sx {
        Sx::Slot(i) => slots.get(*i).copied().unwrap_or(f32::NAN),
        Sx::Lit(v) => *v as f32,
        Sx::Op(o, args) => {
            let a = args.first().map_or(f32::NAN, |a| eval32(a, slots));
            let b = args.get(1).map_or(0.0, |b| eval32(b, slots));
            apply_f32(*o, a, b)
        }
    }
}

#[cfg(test)]
fn eval64(sx: &Sx, slots: &[f64]) -> f64 {
    match sx {
        Sx::Slot(i) => slots.get(*i).copied().unwrap_or(f64::NAN),
        Sx::Lit(v) => *v,
        Sx::Op(o, args) => {
            let a = args.first().map_or(f64::NAN, |a| eval64(a, slots));
            let b = args.get(1).map_or(0.0, |b| eval64(b, slots));
            super::ir::apply_f64(*o, a, b)
        }
    }
}

fn render(sx: &Sx, top: bool, name: &dyn Fn(usize) -> String) -> String {
    match sx {
        Sx::Slot(i) => name(*i),
        // Literals were checked by `check_literals`.
        Sx::Lit(v) => literal32(*v).unwrap_or_else(|_| "0.0".into()),
        Sx::Op(o, args) => {
            let a = |i: usize| {
                args.get(i)
                    .map_or_else(String::new, |x| render(x, false, name))
            };
            let bare = |i: usize| {
                args.get(i)
                    .map_or_else(String::new, |x| render(x, true, name))
            };
            let infix = |sym: &str| {
                let s = format!("{} {sym} {}", a(0), a(1));
                if top { s } else { format!("({s})") }
            };
            match o {
                Op::Add => infix("+"),
                Op::Sub => infix("-"),
                Op::Mul => infix("*"),
                Op::Quot => infix("/"),
                Op::Neg => format!("-{}", a(0)),
                Op::Abs => format!("abs({})", bare(0)),
                Op::SqrtAbs => format!("sqrt(abs({}))", bare(0)),
                Op::Sqrt => format!("sqrt({})", bare(0)),
                Op::Ln => format!("log({})", bare(0)),
                Op::Asin => format!("asin({})", bare(0)),
                Op::Sin => format!("sin({})", bare(0)),
                Op::Cos => format!("cos({})", bare(0)),
                Op::Tan => format!("tan({})", bare(0)),
                Op::Max => format!("max({}, {})", bare(0), bare(1)),
                Op::Min => format!("min({}, {})", bare(0), bare(1)),
                Op::PDiv => format!("normfit_pdiv({}, {})", bare(0), bare(1)),
                Op::PLog => format!("normfit_plog({})", bare(0)),
                Op::PInv => format!("normfit_pinv({})", bare(0)),
                Op::Expm1 => format!("normfit_expm1({})", bare(0)),
                Op::PExp => format!("normfit_pexp({})", bare(0)),
                Op::PPow => format!("normfit_ppow({}, {})", bare(0), bare(1)),
            }
        }
    }
}

/// A typed error unless every literal is a finite f32.
pub fn check_literals(l: &Lowered) -> Result<()> {
    l.literals()
        .into_iter()
        .try_for_each(|v| literal32(v).map(|_| ()))
}

/// The function `name(params)` in `lang` (WGSL or GLSL), `doc` before it.
pub fn function(lang: Lang, name: &str, doc: &str, l: &Lowered, fixed: [Option<f64>; 3]) -> String {
    let syn = lang.syntax();
    let params: Vec<String> = crate::derived::Param::ALL
        .iter()
        .filter(|p| fixed[p.index()].is_none())
        .map(|p| syn.param(p.name(), Ty::Float))
        .collect();
    let mut s = String::from(doc);
    s += &syn.function_open(name, &params, syn.ty(Ty::Float), &[]);
    s += &statements(lang, &l.stmts, &slot_name);
    s += &format!(
        "    {}\n}}\n",
        syn.ret(&render(&l.result, true, &slot_name))
    );
    s
}

/// `stmts` as `lang`'s local definitions, slots named by `name`.
pub fn statements(lang: Lang, stmts: &[(usize, Sx)], name: &dyn Fn(usize) -> String) -> String {
    let syn = lang.syntax();
    let mut s = String::new();
    for (slot, sx) in stmts {
        let v = render(sx, true, name);
        s += &format!(
            "    {}\n",
            syn.local(&name(*slot), Ty::Float, Binding::Inferred, &v)
        );
    }
    s
}

/// The helper's source in shading language `lang`; `None` for those the shading languages need
/// no helper for (their own `max` and `min`; no range test).
pub fn helper(lang: Lang, h: Helper) -> Option<String> {
    let (doc, name, args, cond, then, otherwise) = match h {
        Helper::Max | Helper::Min | Helper::Within => return None,
        Helper::Div => (
            "gplearn's protected division: x1 / x2 where |x2| > 0.001, else 1.",
            "normfit_pdiv",
            2,
            "abs(x2) > 0.001",
            "x1 / x2",
            "1.0",
        ),
        Helper::Log => (
            "gplearn's protected logarithm: ln|x1| where |x1| > 0.001, else 0.",
            "normfit_plog",
            1,
            "abs(x1) > 0.001",
            "log(abs(x1))",
            "0.0",
        ),
        Helper::Inv => (
            "gplearn's protected inverse: 1 / x1 where |x1| > 0.001, else 0.",
            "normfit_pinv",
            1,
            "abs(x1) > 0.001",
            "1.0 / x1",
            "0.0",
        ),
        Helper::Exp => (
            "normfit's protected exponential: exp(min(x1, 100)) (in f32 it overflows above 88.7).",
            "normfit_pexp",
            1,
            "x1 < 100.0",
            "exp(x1)",
            "exp(100.0)",
        ),
        Helper::Pow => (
            "normfit's protected power: |x1|^x2 where |x1| > 0.001, else 1 (f64 also gives 1 where\n/// the power overflows; f32 overflows to inf).",
            "normfit_ppow",
            2,
            "abs(x1) > 0.001",
            "pow(abs(x1), x2)",
            "1.0",
        ),
        Helper::Expm1 => (
            "exp(x1) - 1 without the cancellation near 0 (shading languages have no expm1): its\n/// degree-11 Taylor polynomial where |x1| < 0.5 (truncation below 1.1e-12), else exp(x1) - 1.",
            "normfit_expm1",
            1,
            "abs(x1) < 0.5",
            "",
            "exp(x1) - 1.0",
        ),
    };
    let then = if h == Helper::Expm1 {
        // Horner: x1 * (1 + x1 * (c2 + x1 * (c3 + ... + x1 * c11))).
        let mut inner = literal32(EXPM1_C[EXPM1_C.len() - 1]).unwrap_or_default();
        for c in EXPM1_C.iter().rev().skip(1) {
            inner = format!("{} + x1 * {inner}", literal32(*c).unwrap_or_default());
            inner = format!("({inner})");
        }
        format!("x1 * (1.0 + x1 * {inner})")
    } else {
        then.to_string()
    };
    let syn = lang.syntax();
    let params: Vec<String> = (1..=args)
        .map(|i| syn.param(&format!("x{i}"), Ty::Float))
        .collect();
    let open = syn.function_open(name, &params, syn.ty(Ty::Float), &[]);
    let body = syn.guarded_return(cond, &then, otherwise);
    Some(format!("/// {doc}\n{open}{body}}}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::dag::Input;
    use crate::gp::Program;

    #[test]
    fn the_expm1_helper_is_accurate_in_f32_where_exp_minus_one_is_not() {
        for x in [-0.499f64, -0.099, -0.0023, -1e-5, 1e-6, 0.05, 0.4] {
            let want = x.exp_m1();
            let got = f64::from(apply_f32(Op::Expm1, x as f32, 0.0));
            assert!(((got - want) / want).abs() < 3e-7, "{x}: {got} vs {want}");
        }
        // What it replaces: exp(x) - 1 in f32 loses digits at small x.
        let x = -1e-5f32;
        let naive = f64::from(x.exp() - 1.0);
        assert!(((naive - (-1e-5f64).exp_m1()) / 1e-5).abs() > 1e-3);
    }

    #[test]
    fn the_expm1_helper_in_f64_is_expm1_to_12_digits() {
        for x in [-2.3f64, -0.5, -0.4999, -0.1, -1e-3, 1e-8, 0.3] {
            let got = super::super::ir::apply_f64(Op::Expm1, x, 0.0);
            assert!(((got - x.exp_m1()) / x.exp_m1()).abs() < 2e-12, "{x}");
        }
    }

    #[test]
    fn lowering_keeps_the_dags_value() {
        let p = Program::parse("add(div(X0, sub(X1, 2.0)), mul(sqrt(X2), -3.0))", None).unwrap();
        let inputs = [Input::Param(0), Input::Param(1), Input::Param(2)];
        let (dag, root) = Dag::build(&p, &inputs);
        let l = lower(&dag, root, [None; 3]);
        for x in [[1.0, 3.0, 0.5], [2.0, 2.0005, 4.0], [-1.0, 7.0, 0.25]] {
            assert_eq!(l.eval_f64(x), dag.eval(root, &x), "{x:?}");
        }
        assert!(l.helpers().contains(&Helper::Div));
    }

    #[test]
    fn literals_are_f32_and_infinite_ones_refused() {
        assert_eq!(literal32(0.1).unwrap(), "0.1");
        assert_eq!(literal32(-2.5).unwrap(), "(-2.5)");
        assert_eq!(literal32(1e20).unwrap(), "1e20");
        assert!(literal32(1e300).is_err());
        assert!(literal32(f64::NAN).is_err());
        // At the edge of f32: a decimal not above f32::MAX that still rounds to it.
        for v in [f64::from(f32::MAX), -f64::from(f32::MAX)] {
            let s = literal32(v).unwrap();
            let d: f64 = s.trim_matches(|c| c == '(' || c == ')').parse().unwrap();
            assert!(d.abs() <= f64::from(f32::MAX), "{s}");
            assert_eq!(d as f32, v as f32, "{s}");
        }
    }

    #[test]
    fn the_f32_formula_evaluated_in_rust_stays_close_to_the_f64_program() {
        use crate::record::Fit;
        for path in ["paper_low", "paper_high", "best_full"] {
            let file = format!("{}/fits/{path}.json", env!("CARGO_MANIFEST_DIR"));
            let fit = Fit::load(std::path::Path::new(&file)).unwrap();
            let inputs: Vec<Input> = fit
                .record
                .columns
                .iter()
                .map(|c| {
                    let i = ["n", "k", "Q", "a", "a2", "s"]
                        .iter()
                        .position(|v| v == c)
                        .unwrap();
                    Input::Param(i)
                })
                .collect();
            let (dag, root) = Dag::build(&fit.program, &inputs);
            let low = lower(&dag, root, [None; 3]);
            let pts = fit.random_points(2000, 3);
            let want = fit.eval(&pts).unwrap();
            let mut worst32 = 0.0f64;
            for (&crate::Material { n, k, q }, w) in pts.iter().zip(&want) {
                // The same statements in f64: the engine's value, up to the expm1 helper's 1e-12.
                let v64 = low.eval_f64([n, k, q]);
                assert!(
                    ((v64 - w) / w).abs() < 1e-11,
                    "{path} at {n} {k} {q}: {v64} vs {w}"
                );
                worst32 = worst32.max(((low.eval_f32([n, k, q]) - w) / w).abs());
            }
            assert!(worst32 < 1e-4, "{path}: f32 error {worst32}");
            assert!(
                worst32 > 1e-9,
                "{path}: f32 cannot be this exact: {worst32}"
            );
        }
    }
}
