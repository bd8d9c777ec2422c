//! Kernels: small typed straight-line functions (floats, non-negative indices, table lookups,
//! selects) written once and printed in every target language, or run here in f32 or f64.
//!
//! The sampling functions of `codegen --sampling` ([`super::sampling`]) are kernels: the same
//! statements become Rust (f64), WGSL and GLSL (f32), and [`Kernel::run`] executes them with
//! IEEE f32 or f64 operations, so that the chi-square tests and the measured errors in the
//! generated comments are about the code the languages run, not about a second implementation.
//!
//! Integers are table indices only: they come from [`E::ToInt`] (a float truncated, as Rust's
//! saturating `as usize`: negative and NaN give 0; every kernel clamps the result before it
//! indexes), and take `+`, `*`, `min` and `max`; no subtraction, so Rust's `usize` never wraps.

use super::syntax::{Binding, Cast, Lang, Math, Select, Syntax};
pub use super::syntax::{Ty, Un};
use crate::error::Result;
use std::fmt::Write as _;

/// A binary operation (floats; `Add`, `Mul`, `Min`, `Max` also on indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bin {
    /// `a + b`.
    Add,
    /// `a - b` (floats only).
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b` (floats only).
    Div,
    /// `min(a, b)`.
    Min,
    /// `max(a, b)`.
    Max,
}

/// A comparison of two floats (false when either is NaN).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    /// `a < b`.
    Lt,
    /// `a <= b`.
    Le,
}

/// An expression.
#[derive(Debug, Clone, PartialEq)]
pub enum E {
    /// Variable `i` of the kernel.
    Var(usize),
    /// A float literal.
    Float(f64),
    /// An index literal.
    Int(u32),
    /// A function of a float.
    Un(Un, Box<E>),
    /// A binary operation.
    Bin(Bin, Box<E>, Box<E>),
    /// `if lhs cmp rhs { then } else { other }` (both branches evaluated in the shading
    /// languages' `select`).
    Select(Box<E>, Cmp, Box<E>, Box<E>, Box<E>),
    /// `TABLE[i]`: table `t` of the module at an index.
    Index(usize, Box<E>),
    /// A float truncated to an index (negative and NaN give 0).
    ToInt(Box<E>),
    /// An index as a float.
    ToFloat(Box<E>),
    /// `clamp(x, lo, hi)` of a float between literal bounds (NaN stays NaN in Rust; the
    /// shading languages leave it open).
    Clamp(Box<E>, f64, f64),
}

/// Builders, so kernels read as formulas.
pub mod b {
    use super::*;
    /// A float literal.
    pub fn f(v: f64) -> E {
        E::Float(v)
    }
    /// An index literal.
    pub fn i(v: u32) -> E {
        E::Int(v)
    }
    fn bin(o: Bin, a: E, b: E) -> E {
        E::Bin(o, Box::new(a), Box::new(b))
    }
    /// `a + b` (`0 + b` is `b`: no identity operations in the printed code).
    pub fn add(a: E, b: E) -> E {
        match (&a, &b) {
            (E::Int(x), E::Int(y)) => E::Int(x + y),
            (E::Int(0), _) => b,
            (_, E::Int(0)) => a,
            _ => bin(Bin::Add, a, b),
        }
    }
    /// `a - b`.
    pub fn sub(a: E, b: E) -> E {
        bin(Bin::Sub, a, b)
    }
    /// `a * b` (`1 * b` is `b`).
    pub fn mul(a: E, b: E) -> E {
        match (&a, &b) {
            (E::Int(x), E::Int(y)) => E::Int(x * y),
            (E::Int(0), _) | (_, E::Int(0)) => E::Int(0),
            (E::Int(1), _) => b,
            (_, E::Int(1)) => a,
            _ => bin(Bin::Mul, a, b),
        }
    }
    /// `a / b`.
    pub fn div(a: E, b: E) -> E {
        bin(Bin::Div, a, b)
    }
    /// `min(a, b)`.
    pub fn min(a: E, b: E) -> E {
        bin(Bin::Min, a, b)
    }
    /// `max(a, b)`.
    pub fn max(a: E, b: E) -> E {
        bin(Bin::Max, a, b)
    }
    /// A function of a float.
    pub fn un(o: Un, a: E) -> E {
        E::Un(o, Box::new(a))
    }
    /// `if a cmp b { t } else { o }`.
    pub fn select(a: E, c: Cmp, b: E, t: E, o: E) -> E {
        E::Select(Box::new(a), c, Box::new(b), Box::new(t), Box::new(o))
    }
    /// `TABLE[i]`.
    pub fn index(t: usize, i: E) -> E {
        E::Index(t, Box::new(i))
    }
    /// A float truncated to an index.
    pub fn to_int(a: E) -> E {
        E::ToInt(Box::new(a))
    }
    /// An index as a float.
    pub fn to_float(a: E) -> E {
        E::ToFloat(Box::new(a))
    }
    /// `clamp(a, lo, hi)`.
    pub fn clamp(a: E, lo: f64, hi: f64) -> E {
        E::Clamp(Box::new(a), lo, hi)
    }
}

/// A statement: a new variable, or a new value of a mutable one.
#[derive(Debug, Clone, PartialEq)]
pub struct Stmt {
    /// The variable.
    pub var: usize,
    /// Its value.
    pub value: E,
    /// Whether this assigns a variable declared before.
    pub assign: bool,
}

/// A variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Var {
    /// Its name (an identifier in every language).
    pub name: String,
    /// Its type.
    pub ty: Ty,
    /// Whether it is assigned after its declaration.
    pub mutable: bool,
}

/// What a kernel returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ret {
    /// One float.
    Scalar,
    /// A direction and its density: Rust `([f64; 3], f64)`, WGSL `vec4<f32>`, GLSL `vec4`
    /// (`xyz` the direction, `w` the density).
    Sample,
}

/// A kernel: float parameters, statements, results.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    /// Its function name.
    pub name: String,
    /// Variables; the first `params` are the parameters (floats).
    pub vars: Vec<Var>,
    /// How many of `vars` are parameters.
    pub params: usize,
    /// The statements.
    pub body: Vec<Stmt>,
    /// The returned values (1 for [`Ret::Scalar`], 4 for [`Ret::Sample`]).
    pub ret: Vec<E>,
    /// What it returns.
    pub ret_kind: Ret,
}

/// A constant table of the module.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Its name (an upper-case identifier).
    pub name: String,
    /// The short name a Rust function binds it to (`let cdf = &NAME;`), so that statements
    /// stay short whatever the table's name.
    pub alias: String,
    /// Its values.
    pub values: Vec<f64>,
}

impl Kernel {
    /// A kernel with float parameters `params`.
    pub fn new(name: &str, params: &[&str], ret_kind: Ret) -> Kernel {
        Kernel {
            name: name.to_string(),
            vars: params
                .iter()
                .map(|p| Var {
                    name: (*p).to_string(),
                    ty: Ty::Float,
                    mutable: false,
                })
                .collect(),
            params: params.len(),
            body: Vec::new(),
            ret: Vec::new(),
            ret_kind,
        }
    }

    /// The variable of parameter `i`.
    pub fn param(&self, i: usize) -> E {
        E::Var(i)
    }

    /// Declares `name = value` and returns the variable.
    pub fn let_(&mut self, name: &str, ty: Ty, value: E) -> E {
        let var = self.vars.len();
        self.vars.push(Var {
            name: name.to_string(),
            ty,
            mutable: false,
        });
        self.body.push(Stmt {
            var,
            value,
            assign: false,
        });
        E::Var(var)
    }

    /// Assigns a new value to a declared variable (which becomes mutable).
    pub fn set(&mut self, var: &E, value: E) {
        if let E::Var(i) = var {
            if let Some(v) = self.vars.get_mut(*i) {
                v.mutable = true;
            }
            self.body.push(Stmt {
                var: *i,
                value,
                assign: true,
            });
        }
    }

    /// Calls `f` on every expression of the kernel, outermost first.
    fn visit(&self, f: &mut dyn FnMut(&E)) {
        fn walk(e: &E, f: &mut dyn FnMut(&E)) {
            f(e);
            match e {
                E::Var(_) | E::Int(_) | E::Float(_) => {}
                E::Un(_, a) | E::Index(_, a) | E::ToInt(a) | E::ToFloat(a) | E::Clamp(a, ..) => {
                    walk(a, f)
                }
                E::Bin(_, a, b) => {
                    walk(a, f);
                    walk(b, f);
                }
                E::Select(a, _, b, t, o) => {
                    for x in [a, b, t, o] {
                        walk(x, f);
                    }
                }
            }
        }
        for s in &self.body {
            walk(&s.value, f);
        }
        for r in &self.ret {
            walk(r, f);
        }
    }

    /// Every float literal (for the f32 range check).
    pub fn literals(&self) -> Vec<f64> {
        let mut out = Vec::new();
        self.visit(&mut |e| match e {
            E::Float(v) => out.push(*v),
            E::Clamp(_, lo, hi) => out.extend([*lo, *hi]),
            _ => {}
        });
        out
    }

    /// The tables it reads, in order.
    pub fn tables_used(&self) -> Vec<usize> {
        let mut out = Vec::new();
        self.visit(&mut |e| {
            if let E::Index(t, _) = e {
                out.push(*t);
            }
        });
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Whether it calls `exp(x) - 1` (a helper in the shading languages).
    pub fn uses_expm1(&self) -> bool {
        let mut found = false;
        self.visit(&mut |e| found |= matches!(e, E::Un(Un::Expm1, _)));
        found
    }
}

/// Arithmetic a kernel runs in.
pub trait Float: Copy + PartialOrd + std::fmt::Debug {
    /// From f64, rounded.
    fn of(v: f64) -> Self;
    /// To f64, exactly.
    fn to(self) -> f64;
    /// One float function.
    fn un(self, o: Un) -> Self;
    /// One binary operation.
    fn bin(self, o: Bin, b: Self) -> Self;
}

macro_rules! float_impl {
    ($t:ty, $expm1:expr) => {
        impl Float for $t {
            fn of(v: f64) -> $t {
                v as $t
            }
            fn to(self) -> f64 {
                self as f64
            }
            fn un(self, o: Un) -> $t {
                match o {
                    Un::Abs => self.abs(),
                    Un::Sqrt => self.sqrt(),
                    Un::Sin => self.sin(),
                    Un::Cos => self.cos(),
                    Un::Asin => self.asin(),
                    Un::Ln => self.ln(),
                    Un::Expm1 => $expm1(self),
                }
            }
            fn bin(self, o: Bin, b: $t) -> $t {
                match o {
                    Bin::Add => self + b,
                    Bin::Sub => self - b,
                    Bin::Mul => self * b,
                    Bin::Div => self / b,
                    Bin::Min => self.min(b),
                    Bin::Max => self.max(b),
                }
            }
        }
    };
}
// f32 is what the shading languages run (with normfit_expm1), f64 what the Rust runs.
float_impl!(f32, super::ir::expm1_f32);
float_impl!(f64, f64::exp_m1);

#[derive(Debug, Clone, Copy)]
enum Val<T> {
    F(T),
    I(u64),
}

impl Kernel {
    /// Runs the kernel in `T` arithmetic with `tables` (as the module holds them, rounded to
    /// `T`): its returned values as f64.
    pub fn run<T: Float>(&self, tables: &[Table], args: &[f64]) -> Vec<f64> {
        let mut vals: Vec<Val<T>> = vec![Val::F(T::of(f64::NAN)); self.vars.len()];
        for (i, a) in args.iter().enumerate().take(self.params) {
            vals[i] = Val::F(T::of(*a));
        }
        for s in &self.body {
            let v = eval(&s.value, &vals, tables);
            if let Some(slot) = vals.get_mut(s.var) {
                *slot = v;
            }
        }
        self.ret
            .iter()
            .map(|r| match eval::<T>(r, &vals, tables) {
                Val::F(x) => x.to(),
                Val::I(i) => i as f64,
            })
            .collect()
    }
}

fn eval<T: Float>(e: &E, vals: &[Val<T>], tables: &[Table]) -> Val<T> {
    let float = |e: &E| match eval(e, vals, tables) {
        Val::F(x) => x,
        Val::I(i) => T::of(i as f64),
    };
    let int = |e: &E| match eval(e, vals, tables) {
        Val::I(i) => i,
        Val::F(_) => u64::MAX,
    };
    match e {
        E::Var(i) => vals.get(*i).copied().unwrap_or(Val::F(T::of(f64::NAN))),
        E::Float(v) => Val::F(T::of(*v)),
        E::Int(v) => Val::I(u64::from(*v)),
        E::Un(o, a) => Val::F(float(a).un(*o)),
        E::Bin(o, a, b) => match (eval(a, vals, tables), eval(b, vals, tables)) {
            (Val::I(x), Val::I(y)) => Val::I(match o {
                Bin::Add => x.saturating_add(y),
                Bin::Mul => x.saturating_mul(y),
                Bin::Min => x.min(y),
                Bin::Max => x.max(y),
                Bin::Sub => x.saturating_sub(y),
                Bin::Div => x.checked_div(y).unwrap_or(0),
            }),
            (x, y) => {
                let f = |v: Val<T>| match v {
                    Val::F(x) => x,
                    Val::I(i) => T::of(i as f64),
                };
                Val::F(f(x).bin(*o, f(y)))
            }
        },
        E::Select(a, c, b, t, o) => {
            let (x, y) = (float(a), float(b));
            let yes = match c {
                Cmp::Lt => x < y,
                Cmp::Le => x <= y,
            };
            eval(if yes { t } else { o }, vals, tables)
        }
        E::Index(t, i) => {
            let v = tables
                .get(*t)
                .and_then(|t| usize::try_from(int(i)).ok().and_then(|i| t.values.get(i)))
                .copied()
                .unwrap_or(f64::NAN);
            Val::F(T::of(v))
        }
        E::ToInt(a) => {
            let x = float(a).to();
            // Rust's saturating `as`: negative and NaN give 0.
            Val::I(if x.is_nan() || x <= 0.0 { 0 } else { x as u64 })
        }
        E::ToFloat(a) => Val::F(T::of(int(a) as f64)),
        // Rust's clamp: NaN stays NaN.
        E::Clamp(a, lo, hi) => {
            let x = float(a);
            let (lo, hi) = (T::of(*lo), T::of(*hi));
            Val::F(if x < lo {
                lo
            } else if x > hi {
                hi
            } else {
                x
            })
        }
    }
}

/// The type of an expression.
fn ty_of(e: &E, vars: &[Var]) -> Ty {
    match e {
        E::Var(i) => vars.get(*i).map_or(Ty::Float, |v| v.ty),
        E::Int(_) | E::ToInt(_) => Ty::Int,
        E::Float(_) | E::Un(..) | E::Index(..) | E::ToFloat(_) | E::Clamp(..) => Ty::Float,
        E::Bin(_, a, _) => ty_of(a, vars),
        E::Select(_, _, _, t, _) => ty_of(t, vars),
    }
}

/// Prints kernels in one language's syntax.
struct Printer<'a> {
    syn: &'static dyn Syntax,
    vars: &'a [Var],
    tables: &'a [Table],
}

impl Printer<'_> {
    fn float(&self, v: f64) -> String {
        // Literals were checked by `check_literals`.
        self.syn.literal(v).unwrap_or_else(|_| "0.0".into())
    }

    /// `e` printed; `top`: in a position that needs no parentheses (a statement's value, a
    /// call's argument, an index), so that no language warns of unneeded ones.
    fn expr(&self, e: &E, top: bool) -> String {
        let wrap = |s: String| if top { s } else { format!("({s})") };
        let call = |f: Math, t: Ty, args: &[String]| {
            format!("{}({})", self.syn.math(f, t), args.join(", "))
        };
        let cast = |a: &E, to: Ty| match self.syn.cast(to) {
            Cast::Suffix(s) => wrap(format!("{}{s}", self.expr(a, false))),
            Cast::Call(f) => format!("{f}({})", self.expr(a, true)),
        };
        match e {
            E::Var(i) => self
                .vars
                .get(*i)
                .map_or("_", |v| v.name.as_str())
                .to_string(),
            E::Float(v) => {
                let s = self.float(*v);
                if *v < 0.0 && !s.starts_with('(') {
                    wrap(s)
                } else {
                    s
                }
            }
            E::Int(v) => v.to_string(),
            E::Un(o, a) => format!("{}({})", self.syn.unary(*o), self.expr(a, true)),
            E::Bin(o, a, b) => {
                let sym = match o {
                    Bin::Add => "+",
                    Bin::Sub => "-",
                    Bin::Mul => "*",
                    Bin::Div => "/",
                    Bin::Min | Bin::Max => {
                        let f = if *o == Bin::Min { Math::Min } else { Math::Max };
                        let args = [self.expr(a, true), self.expr(b, true)];
                        return call(f, ty_of(a, self.vars), &args);
                    }
                };
                wrap(format!(
                    "{} {sym} {}",
                    self.expr(a, false),
                    self.expr(b, false)
                ))
            }
            E::Select(a, c, b, t, o) => {
                let cmp = format!(
                    "{} {} {}",
                    self.expr(a, false),
                    if *c == Cmp::Lt { "<" } else { "<=" },
                    self.expr(b, false)
                );
                match self.syn.select() {
                    Select::CondFirst => format!(
                        "select({cmp}, {}, {})",
                        self.expr(t, true),
                        self.expr(o, true)
                    ),
                    Select::CondLast => format!(
                        "select({}, {}, {cmp})",
                        self.expr(o, true),
                        self.expr(t, true)
                    ),
                    Select::Ternary => wrap(format!(
                        "{cmp} ? {} : {}",
                        self.expr(t, false),
                        self.expr(o, false)
                    )),
                }
            }
            E::Index(t, i) => format!(
                "{}[{}]",
                self.tables
                    .get(*t)
                    .map_or("_", |t| if self.syn.table_aliases() {
                        t.alias.as_str()
                    } else {
                        t.name.as_str()
                    }),
                self.expr(i, true)
            ),
            E::ToInt(a) => cast(a, Ty::Int),
            E::Clamp(a, lo, hi) => {
                let args = [self.expr(a, true), self.float(*lo), self.float(*hi)];
                call(Math::Clamp, Ty::Float, &args)
            }
            E::ToFloat(a) => cast(a, Ty::Float),
        }
    }
}

/// The kernel as a function in `lang`, `doc` (comment lines) before it.
pub fn function(lang: Lang, k: &Kernel, tables: &[Table], doc: &str) -> String {
    let syn = lang.syntax();
    let p = Printer {
        syn,
        vars: &k.vars,
        tables,
    };
    let params: Vec<String> = k.vars[..k.params]
        .iter()
        .map(|v| syn.param(&v.name, Ty::Float))
        .collect();
    let ret = match k.ret_kind {
        Ret::Scalar => syn.ty(Ty::Float),
        Ret::Sample => syn.sample_ty(),
    };
    let mut s = String::from(doc);
    s += &syn.function_open(&k.name, &params, ret, &["clippy::approx_constant"]);
    if syn.table_aliases() {
        for t in k.tables_used() {
            if let Some(t) = tables.get(t) {
                let _ = writeln!(s, "    let {} = &{};", t.alias, t.name);
            }
        }
    }
    for st in &k.body {
        let v = &k.vars[st.var];
        let value = p.expr(&st.value, true);
        let line = if st.assign {
            format!("{} = {value};", v.name)
        } else {
            let binding = if v.mutable {
                Binding::Mutable
            } else {
                Binding::Typed
            };
            syn.local(&v.name, v.ty, binding, &value)
        };
        let _ = writeln!(s, "    {line}");
    }
    let r: Vec<String> = k.ret.iter().map(|e| p.expr(e, true)).collect();
    let value = match k.ret_kind {
        Ret::Scalar => r.first().cloned().unwrap_or_default(),
        Ret::Sample => syn.sample(&r),
    };
    let _ = writeln!(s, "    {}\n}}", syn.ret(&value));
    s
}

/// The table as a constant array in `lang`, `doc` before it; a typed error where a value is
/// not a finite f32 in a shading language.
pub fn table(lang: Lang, t: &Table, doc: &str) -> Result<String> {
    let syn = lang.syntax();
    let vals: Vec<String> = t
        .values
        .iter()
        .map(|v| syn.literal(*v))
        .collect::<Result<_>>()?;
    Ok(syn.array(doc, &t.name, &vals))
}

#[cfg(test)]
mod tests {
    use super::b::*;
    use super::*;

    fn demo() -> (Kernel, Vec<Table>) {
        let mut k = Kernel::new("demo", &["x"], Ret::Scalar);
        let x = k.param(0);
        let i = k.let_("i", Ty::Int, min(to_int(mul(x.clone(), f(4.0))), i(3)));
        let acc = k.let_("acc", Ty::Float, index(0, i.clone()));
        k.set(
            &acc,
            select(
                x.clone(),
                Cmp::Lt,
                f(0.5),
                add(acc.clone(), f(1.0)),
                acc.clone(),
            ),
        );
        k.ret = vec![add(acc, to_float(i))];
        let t = Table {
            name: "DEMO".into(),
            alias: "demo".into(),
            values: vec![10.0, 20.0, 30.0, 40.0],
        };
        (k, vec![t])
    }

    #[test]
    fn kernels_run_as_written() {
        let (k, t) = demo();
        assert_eq!(k.run::<f64>(&t, &[0.3]), vec![22.0]);
        assert_eq!(k.run::<f64>(&t, &[0.9]), vec![43.0]);
        // Negative and NaN indices clamp to 0, as Rust's `as usize` does.
        assert_eq!(k.run::<f32>(&t, &[-5.0]), vec![11.0]);
        assert_eq!(k.run::<f32>(&t, &[f64::NAN]), vec![10.0]);
        assert_eq!(k.run::<f64>(&t, &[1e30]), vec![43.0]);
    }

    #[test]
    fn kernels_print_in_every_language() {
        let (k, t) = demo();
        let rust = function(Lang::Rust, &k, &t, "");
        assert!(rust.contains("let demo = &DEMO;\n"), "{rust}");
        assert!(rust.contains("let mut acc = demo[i];"), "{rust}");
        assert!(rust.contains("usize::min((x * 4.0) as usize, 3)"), "{rust}");
        assert!(
            rust.contains("acc = select(x < 0.5, acc + 1.0, acc);"),
            "{rust}"
        );
        assert!(rust.contains("    acc + (i as f64)\n}"), "{rust}");
        let wgsl = function(Lang::Wgsl, &k, &t, "");
        assert!(wgsl.contains("var acc: f32 = DEMO[i];"), "{wgsl}");
        assert!(wgsl.contains("select(acc, acc + 1.0, x < 0.5)"), "{wgsl}");
        let glsl = function(Lang::Glsl, &k, &t, "");
        assert!(glsl.contains("int i = min(int(x * 4.0), 3);"), "{glsl}");
        let tab = table(Lang::Glsl, &t[0], "").unwrap();
        assert!(
            tab.contains("const float DEMO[4] = float[4](\n    10.0, 20.0, 30.0, 40.0\n);"),
            "{tab}"
        );
        let big = Table {
            name: "X".into(),
            alias: "x".into(),
            values: vec![1e300],
        };
        assert!(table(Lang::Wgsl, &big, "").is_err());
    }
}
