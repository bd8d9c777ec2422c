//! Code for the fits of an integral family ([`crate::family`]) other than the lobe: one f32
//! function per output, named after the family and the output (`ggx_dfg_a(n_dot_v,
//! roughness)`), computing the derived inputs it reads (`alpha = roughness * roughness`) and
//! then the fit's simplified formula ([`crate::formula`], checked against the program); for
//! `ggx-dfg` with both outputs, `F_AB(perceptual_roughness, NoV) -> vec2<f32>` in the shape of
//! Bevy's `F_AB`, so it drops in where Karis's approximation was: both formulas over the derived
//! inputs computed once (a derived input another reads, `alpha` for `alpha_share`, too).
//!
//! Each function's comment states its error against the exact integral over the part of the
//! family's report domain its fit covers ([`crate::family::measure`]): the formula in f64 and
//! as written in f32 (evaluated here in IEEE f32 operations, as a GPU does; a GPU's `sqrt` may
//! differ by an ulp). Names in the code are the family's own (static); a fit's file name
//! appears only in comments, escaped ([`super::names::doc_text`]).

use super::names::doc_text;
use super::syntax::{Lang, literal32};
use crate::error::{Error, Result};
use crate::family::measure::{Errors, Sample};
use crate::family::{DIV_FLOOR, Derived, Family, FamilyRef, Src, Step};
use crate::formula::{self, Formula};
use crate::gp::Function;
use crate::io::fmt_f64;
use crate::record::Fit;
use crate::simplify::Expr;

/// Grid levels per parameter on which generated code states its error.
pub const CODEGEN_GRID: usize = 33;

/// One fit of the family, with its formula and its errors.
#[derive(Debug, Clone)]
pub struct Served {
    /// The fit.
    pub fit: Fit,
    /// Its output's position in the family.
    pub output: usize,
    /// Its simplified formula.
    pub formula: Formula,
    /// Its error in f64.
    pub f64_errors: Errors,
    /// Its error as written in f32.
    pub f32_errors: Errors,
}

/// The family the fits share, refused unless they all name the same one (with the same
/// options) and each a different output.
pub fn family_of(fits: &[Fit]) -> Result<FamilyRef> {
    let first = fits
        .first()
        .and_then(Fit::family)
        .ok_or_else(|| Error::param("fits", "none of a family", "fits of one family"))?;
    let mut seen = Vec::new();
    for f in fits {
        if f.family() != Some(first) {
            return Err(Error::data(
                f.path.display(),
                format!(
                    "family {} where the first fit's is {}: one family per file",
                    f.family()
                        .map_or(crate::family::lobe().name.into(), |x| x.text()),
                    first.text()
                ),
            ));
        }
        if seen.contains(&f.record.target) {
            return Err(Error::data(
                f.path.display(),
                format!(
                    "a second fit of output {}: one fit per output",
                    f.record.target
                ),
            ));
        }
        seen.push(f.record.target.clone());
    }
    Ok(first)
}

/// The f32 value of `e` at inputs `x`, with gplearn's protected functions in f32.
pub fn eval_f32(e: &Expr, x: &[f32]) -> f32 {
    let ev = |a: &Expr| eval_f32(a, x);
    match e {
        Expr::Const(c) => *c as f32,
        Expr::Var(i) => x.get(*i).copied().unwrap_or(f32::NAN),
        Expr::Add(a, b) => ev(a) + ev(b),
        Expr::Sub(a, b) => ev(a) - ev(b),
        Expr::Mul(a, b) => ev(a) * ev(b),
        Expr::Div(a, b) => ev(a) / ev(b),
        Expr::Pow(a, n) => {
            let v = ev(a);
            (1..*n).fold(v, |acc, _| acc * v)
        }
        Expr::Neg(a) => -ev(a),
        Expr::Func(g, args) => {
            let a = args.first().map_or(f32::NAN, &ev);
            let b = args.get(1).map_or(0.0, &ev);
            match g {
                Function::Div => {
                    if b.abs() > 0.001 {
                        a / b
                    } else {
                        1.0
                    }
                }
                Function::Sqrt => a.abs().sqrt(),
                Function::Log => {
                    if a.abs() > 0.001 {
                        a.abs().ln()
                    } else {
                        0.0
                    }
                }
                Function::Inv => {
                    if a.abs() > 0.001 {
                        1.0 / a
                    } else {
                        0.0
                    }
                }
                Function::Abs => a.abs(),
                Function::Neg => -a,
                Function::Max => a.max(b),
                Function::Min => a.min(b),
                Function::Sin => a.sin(),
                Function::Cos => a.cos(),
                Function::Tan => a.tan(),
                Function::Add => a + b,
                Function::Sub => a - b,
                Function::Mul => a * b,
                _ => f32::NAN,
            }
        }
    }
}

/// The fit's inputs at a point in f32, as the generated function computes them.
fn inputs_f32(fit: &Fit, fam: &FamilyRef, point: &[f64]) -> Vec<f32> {
    let f = fam.family();
    fit.record
        .columns
        .iter()
        .map(|c| {
            if let Some(i) = f.param_index(c) {
                return point[i] as f32;
            }
            f.derived_named(c)
                .map_or(f32::NAN, |d| d.value_in::<f32>(f, point))
        })
        .collect()
}

/// The statements computing a derived input, `(local, value)` in order, the last one named
/// `name` (one statement for a one-step input: `alpha = roughness * roughness`).
fn derived_statements(
    d: Derived,
    f: &Family,
    name: &str,
    sp: &Spell,
) -> Result<Vec<(String, String)>> {
    let steps = d.steps(f);
    let local = |i: usize| {
        if i + 1 == steps.len() {
            name.to_string()
        } else {
            format!("{name}_{i}")
        }
    };
    let src = |s: Src| match s {
        Src::Param(p) => p.to_string(),
        Src::Step(i) => local(i),
        Src::Derived(d) => d.name().to_string(),
    };
    steps
        .iter()
        .enumerate()
        .map(|(i, step)| {
            let v = match *step {
                Step::Mul(x, y) => format!("{} * {}", src(x), src(y)),
                Step::OneMinus(x) => format!("1.0 - {}", src(x)),
                Step::Add(x, y) => format!("{} + {}", src(x), src(y)),
                Step::Div(x, y) => format!(
                    "{} / {}",
                    src(x),
                    sp.call("max", &[src(y), sp.lit(DIV_FLOOR)?])
                ),
            };
            Ok((local(i), v))
        })
        .collect()
}

/// The part of the family's report domain every fit covers.
pub fn common_domain(fam: &FamilyRef, fits: &[&Fit]) -> Vec<(f64, f64)> {
    let f = fam.family();
    (0..f.params.len())
        .map(|i| {
            let (mut lo, mut hi) = f
                .report_domain
                .get(i)
                .copied()
                .unwrap_or((f.params[i].lo, f.params[i].hi));
            for fit in fits {
                let (a, b) = fit.param_range(f, i);
                lo = lo.max(a);
                hi = hi.min(b);
            }
            (lo, hi.max(lo))
        })
        .collect()
}

/// Each fit served: its formula (checked against its program) and its errors on `sample`.
pub fn serve(fits: &[Fit], fam: &FamilyRef, sample: &Sample) -> Result<Vec<Served>> {
    let f = fam.family();
    fits.iter()
        .map(|fit| {
            let output = f.output_index(&fit.record.target).ok_or_else(|| {
                Error::data(
                    fit.path.display(),
                    "its target is not an output of its family",
                )
            })?;
            let formula = formula::formula(fit)?;
            formula.check(fit)?;
            let f64_values = fit.family_eval(f, &sample.points)?;
            let f32_values: Vec<f64> = sample
                .points
                .iter()
                .map(|p| f64::from(eval_f32(&formula.expr, &inputs_f32(fit, fam, p))))
                .collect();
            Ok(Served {
                fit: fit.clone(),
                output,
                f64_errors: sample.errors(&f64_values, output),
                f32_errors: sample.errors(&f32_values, output),
                formula,
            })
        })
        .collect()
}

/// `s` without the parentheses the printer put around the whole of it: a call's
/// argument, a `let`'s value or a return value needs none (Rust's `unused_parens`).
fn bare(s: &str) -> &str {
    let Some(inner) = s.strip_prefix('(').and_then(|r| r.strip_suffix(')')) else {
        return s;
    };
    // The outer pair encloses the whole text only if the depth never returns to 0 inside.
    let mut depth = 0i32;
    for c in inner.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            _ => {}
        }
        if depth < 0 {
            return s;
        }
    }
    inner
}

/// A target language's spelling of what the functions need.
struct Spell {
    lang: Lang,
}

impl Spell {
    fn lit(&self, v: f64) -> Result<String> {
        literal32(v)
    }

    fn call(&self, name: &str, args: &[String]) -> String {
        let a = args.iter().map(|s| bare(s)).collect::<Vec<_>>().join(", ");
        match self.lang {
            Lang::Rust => match name {
                "abs" | "sqrt" | "max" | "min" | "sin" | "cos" | "tan" => {
                    format!("f32::{name}({a})")
                }
                _ => format!("{name}({a})"),
            },
            Lang::Wgsl | Lang::Glsl => format!("{name}({a})"),
        }
    }

    fn local(&self, name: &str, value: &str) -> String {
        match self.lang {
            Lang::Rust | Lang::Wgsl => format!("    let {name} = {};\n", bare(value)),
            Lang::Glsl => format!("    float {name} = {};\n", bare(value)),
        }
    }

    fn signature(&self, name: &str, params: &[&str], ret: &str) -> String {
        let list = match self.lang {
            Lang::Rust | Lang::Wgsl => params
                .iter()
                .map(|p| format!("{p}: f32"))
                .collect::<Vec<_>>()
                .join(", "),
            Lang::Glsl => params
                .iter()
                .map(|p| format!("float {p}"))
                .collect::<Vec<_>>()
                .join(", "),
        };
        match self.lang {
            Lang::Rust => {
                format!("#[allow(unused_variables)]\npub fn {name}({list}) -> {ret} {{\n")
            }
            Lang::Wgsl => format!("fn {name}({list}) -> {ret} {{\n"),
            Lang::Glsl => format!("{ret} {name}({list}) {{\n"),
        }
    }

    fn ret(&self, value: &str) -> String {
        let value = bare(value);
        match self.lang {
            Lang::Rust => format!("    {value}\n}}\n"),
            Lang::Wgsl | Lang::Glsl => format!("    return {value};\n}}\n"),
        }
    }

    fn scalar(&self) -> &'static str {
        match self.lang {
            Lang::Rust | Lang::Wgsl => "f32",
            Lang::Glsl => "float",
        }
    }

    /// The protected helpers, each a small function.
    fn helper(&self, func: Function) -> String {
        let (name, params, body): (&str, &[&str], [&str; 3]) = match func {
            // [rust, wgsl, glsl]
            Function::Div => (
                "normfit_pdiv",
                &["a", "b"],
                [
                    "if b.abs() > 0.001 { a / b } else { 1.0 }",
                    "select(1.0, a / b, abs(b) > 0.001)",
                    "abs(b) > 0.001 ? a / b : 1.0",
                ],
            ),
            Function::Log => (
                "normfit_plog",
                &["a"],
                [
                    "if a.abs() > 0.001 { a.abs().ln() } else { 0.0 }",
                    "select(0.0, log(abs(a)), abs(a) > 0.001)",
                    "abs(a) > 0.001 ? log(abs(a)) : 0.0",
                ],
            ),
            Function::Inv => (
                "normfit_pinv",
                &["a"],
                [
                    "if a.abs() > 0.001 { 1.0 / a } else { 0.0 }",
                    "select(0.0, 1.0 / a, abs(a) > 0.001)",
                    "abs(a) > 0.001 ? 1.0 / a : 0.0",
                ],
            ),
            _ => return String::new(),
        };
        let i = match self.lang {
            Lang::Rust => 0,
            Lang::Wgsl => 1,
            Lang::Glsl => 2,
        };
        let sig = self.signature(name, params, self.scalar());
        let sig = sig.replace("#[allow(unused_variables)]\npub fn", "fn");
        format!("{sig}{}", self.ret(body[i]))
    }
}

/// Prints `e` over input names `names`; powers of a compound base get a local each.
fn print(
    e: &Expr,
    names: &[String],
    sp: &Spell,
    locals: &mut Vec<(String, String)>,
) -> Result<String> {
    let p = |a: &Expr, locals: &mut Vec<(String, String)>| print(a, names, sp, locals);
    Ok(match e {
        Expr::Const(c) => sp.lit(*c)?,
        Expr::Var(i) => names
            .get(*i)
            .cloned()
            .ok_or_else(|| Error::data("codegen", "a feature the fit does not have"))?,
        Expr::Add(a, b) => format!("({} + {})", p(a, locals)?, p(b, locals)?),
        Expr::Sub(a, b) => format!("({} - {})", p(a, locals)?, p(b, locals)?),
        Expr::Mul(a, b) => format!("({} * {})", p(a, locals)?, p(b, locals)?),
        Expr::Div(a, b) => format!("({} / {})", p(a, locals)?, p(b, locals)?),
        Expr::Neg(a) => format!("(-{})", p(a, locals)?),
        Expr::Pow(a, n) => {
            let base = match a.as_ref() {
                Expr::Var(_) => p(a, locals)?,
                _ => {
                    let v = p(a, locals)?;
                    let name = format!("t{}", locals.len());
                    locals.push((name.clone(), v));
                    name
                }
            };
            format!("({})", vec![base; *n as usize].join(" * "))
        }
        Expr::Func(g, args) => {
            let a: Vec<String> = args.iter().map(|x| p(x, locals)).collect::<Result<_>>()?;
            match g {
                Function::Div => sp.call("normfit_pdiv", &a),
                Function::Log => sp.call("normfit_plog", &a),
                Function::Inv => sp.call("normfit_pinv", &a),
                Function::Sqrt => sp.call("sqrt", &[sp.call("abs", &a)]),
                Function::Neg => format!("(-{})", a.first().cloned().unwrap_or_default()),
                Function::Abs | Function::Max | Function::Min => sp.call(g.name(), &a),
                Function::Sin | Function::Cos | Function::Tan => sp.call(g.name(), &a),
                Function::Add | Function::Sub | Function::Mul => {
                    let op = match g {
                        Function::Add => "+",
                        Function::Sub => "-",
                        _ => "*",
                    };
                    format!("({} {op} {})", a[0], a.get(1).cloned().unwrap_or_default())
                }
                other => {
                    return Err(Error::data(
                        "codegen",
                        format!(
                            "the function {} has no code for a family's fit",
                            other.name()
                        ),
                    ));
                }
            }
        }
    })
}

/// The statements of a function computing the formulas of `served` (the derived inputs they
/// read, each once, then the powers' locals), the formulas' expressions, and the operations of
/// those derived inputs.
fn shared_body(f: &Family, served: &[&Served], sp: &Spell) -> Result<(String, Vec<String>, usize)> {
    let mut locals = Vec::new();
    let mut exprs = Vec::new();
    let mut used: Vec<Derived> = Vec::new();
    for s in served {
        let names = &s.fit.record.columns;
        exprs.push(print(&s.formula.expr, names, sp, &mut locals)?);
        used.extend(f.derived_read(names, |i| s.formula.expr.reads(i)));
    }
    let mut out = String::new();
    for d in f.derived_closure(&used) {
        for (local, v) in derived_statements(d, f, d.name(), sp)? {
            out += &sp.local(&local, &v);
        }
    }
    for (n, v) in &locals {
        out += &sp.local(n, v);
    }
    Ok((out, exprs, f.derived_ops(&used)))
}

/// The function name of output `output` of the family: `ggx_dfg_a`.
pub fn function_name(fam: &FamilyRef, output: usize) -> String {
    let f = fam.family();
    format!(
        "{}_{}",
        f.name.replace('-', "_"),
        f.outputs[output].to_ascii_lowercase()
    )
}

fn range_text(fam: &FamilyRef, domain: &[(f64, f64)]) -> String {
    fam.family()
        .params
        .iter()
        .zip(domain)
        .map(|(p, (lo, hi))| format!("{} in [{}, {}]", p.name, fmt_f64(*lo), fmt_f64(*hi)))
        .collect::<Vec<_>>()
        .join(" x ")
}

/// The source of the family fits `fits` in `lang`.
pub fn generate(fits: &[Fit], lang: Lang) -> Result<(String, Vec<Served>)> {
    let fam = family_of(fits)?;
    let f = fam.family();
    let refs: Vec<&Fit> = fits.iter().collect();
    let domain = common_domain(&fam, &refs);
    let sample = Sample::new(fam, domain.clone(), CODEGEN_GRID, 0)?;
    let served = serve(fits, &fam, &sample)?;
    let sp = Spell { lang };
    let mut helpers: Vec<Function> = Vec::new();
    let mut body = String::new();
    for s in &served {
        for g in s.formula.expr.functions() {
            if matches!(g, Function::Div | Function::Log | Function::Inv) && !helpers.contains(&g) {
                helpers.push(g);
            }
        }
        let params: Vec<&str> = f.params.iter().map(|p| p.name).collect();
        let name = function_name(&fam, s.output);
        let inputs_ops = s.formula.ops_inputs.unwrap_or(0);
        let doc = [
            format!(
                "{}: {} of {}, from {}.",
                name,
                f.outputs[s.output],
                fam.text(),
                doc_text(&s.fit.shown_path())
            ),
            format!(
                "{} operations ({} in the formula, {} for its derived inputs).",
                s.formula.ops + inputs_ops,
                s.formula.ops,
                inputs_ops
            ),
            format!(
                "Largest |error| against the exact integral over {} ({}): {} in f64, {} as written in f32 (at {}).",
                range_text(&fam, &domain),
                if domain.len() == 2 {
                    format!("{} x {} grid", sample.grid, sample.grid)
                } else {
                    format!("{} points", sample.grid)
                },
                fmt_err(s.f64_errors.max_abs),
                fmt_err(s.f32_errors.max_abs),
                // A point has one coordinate per parameter: no placeholder for a missing one.
                s.f32_errors.at[..domain.len()]
                    .iter()
                    .map(|v| fmt_f64(*v))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
        ];
        let chosen = s.fit.chosen.map(|c| c.text());
        for line in doc.iter().chain(chosen.iter()) {
            body += &format!("// {line}\n");
        }
        body += &sp.signature(&name, &params, sp.scalar());
        let (statements, exprs, _) = shared_body(f, &[s], &sp)?;
        body += &statements;
        body += &sp.ret(&exprs[0]);
        body.push('\n');
    }
    // The split sum in the shape of Bevy's F_AB: both formulas, their inputs computed once.
    if f.shapes().contains(&crate::family::CodeShape::SplitSum) && served.len() == 2 {
        body += &f_ab(&fam, &served, &domain, &sp)?;
    }
    let mut out = format!(
        "// Generated by normfit codegen ({}): {}, {}.\n// Do not edit; regenerate with normfit codegen.\n\n",
        lang.name(),
        fam.text(),
        f.about
    );
    for g in helpers {
        out += &sp.helper(g);
        out.push('\n');
    }
    out += body.trim_end();
    out.push('\n');
    Ok((out, served))
}

/// `F_AB(perceptual_roughness, NoV)` in the shape of Bevy's: ggx-dfg's two formulas over the
/// derived inputs they share, computed once, with its domain, both outputs' errors and what
/// happens outside the domain in its comment.
fn f_ab(fam: &FamilyRef, served: &[Served], domain: &[(f64, f64)], sp: &Spell) -> Result<String> {
    let f = fam.family();
    let lang = sp.lang;
    let mut body = String::new();
    let mut pair: Vec<&Served> = served.iter().collect();
    pair.sort_by_key(|s| s.output);
    let (statements, exprs, inputs_ops) = shared_body(f, &pair, sp)?;
    let formula_ops: usize = pair.iter().map(|s| s.formula.ops).sum();
    body += &format!(
        "// The split sum's scale and bias (F0 * A + B), in the shape of Bevy's F_AB: {} operations\n// ({formula_ops} in the two formulas, {inputs_ops} for the derived inputs they share).\n",
        formula_ops + inputs_ops
    );
    body += &format!("// Domain: {}.\n", range_text(fam, domain));
    for s in &pair {
        body += &format!(
            "// {}: largest |error| against the exact integral there {} in f64, {} as written in f32 ({}).\n",
            f.outputs[s.output],
            fmt_err(s.f64_errors.max_abs),
            fmt_err(s.f32_errors.max_abs),
            function_name(fam, s.output)
        );
    }
    body += "// Outside the domain the formulas extrapolate and no error is stated: clamp NoV and\n// perceptual_roughness into it before the call.\n";
    let (head, ret) = match lang {
        Lang::Rust => (
            "#[allow(non_snake_case, unused_variables)]\npub fn F_AB(perceptual_roughness: f32, NoV: f32) -> [f32; 2] {\n",
            format!("    [{}, {}]\n}}\n", bare(&exprs[0]), bare(&exprs[1])),
        ),
        Lang::Wgsl => (
            "fn F_AB(perceptual_roughness: f32, NoV: f32) -> vec2<f32> {\n",
            format!(
                "    return vec2<f32>({}, {});\n}}\n",
                bare(&exprs[0]),
                bare(&exprs[1])
            ),
        ),
        Lang::Glsl => (
            "vec2 F_AB(float perceptual_roughness, float NoV) {\n",
            format!(
                "    return vec2({}, {});\n}}\n",
                bare(&exprs[0]),
                bare(&exprs[1])
            ),
        ),
    };
    body += head;
    // Bevy's names for the family's parameters (NoV, then roughness).
    for (p, bevy) in f.params.iter().zip(["NoV", "perceptual_roughness"]) {
        body += &sp.local(p.name, bevy);
    }
    body += &statements;
    body += &ret;
    Ok(body)
}

fn fmt_err(v: f64) -> String {
    format!("{v:.3e}")
}
