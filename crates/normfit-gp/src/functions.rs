//! gplearn's function set, with gplearn's (numpy's) semantics, closures included.
//!
//! | name | arity | value |
//! |---|---|---|
//! | add, sub, mul | 2 | `x1 + x2`, `x1 - x2`, `x1 * x2` |
//! | div | 2 | `x1 / x2` where `|x2| > 0.001`, else `1` (so `div(x, NaN) = 1`) |
//! | sqrt | 1 | `sqrt(|x1|)` |
//! | log | 1 | `ln|x1|` where `|x1| > 0.001`, else `0` |
//! | inv | 1 | `1 / x1` where `|x1| > 0.001`, else `0` |
//! | abs, neg | 1 | `|x1|`, `-x1` |
//! | max, min | 2 | numpy's `maximum` / `minimum`: NaN if either argument is NaN |
//! | sin, cos, tan | 1 | the usual |
//!
//! The protected functions compare `|x| > 0.001` exactly as numpy does, so `div(x, 0.001)` is `1`
//! and `div(x, 0.0010000000000000002)` divides.
//!
//! Beyond gplearn, opt-in (only in a `function_set` that names them): `exp` (`exp(x1)` with `x1`
//! clamped at 100, so it never overflows) and `pow` (`|x1|^x2` where `|x1| > 0.001` and the
//! result is finite, else `1`), and functions registered at run time ([`register`], Python's
//! `make_function`): a callable evaluated over whole blocks of rows.

use crate::error::{Error, Result};

/// The threshold of gplearn's protected functions.
pub const PROTECT: f64 = 0.001;

/// One of gplearn's functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Function {
    /// `x1 + x2`
    Add,
    /// `x1 - x2`
    Sub,
    /// `x1 * x2`
    Mul,
    /// protected division
    Div,
    /// `sqrt(|x|)`
    Sqrt,
    /// protected `ln|x|`
    Log,
    /// `|x|`
    Abs,
    /// `-x`
    Neg,
    /// protected `1/x`
    Inv,
    /// NaN-propagating maximum
    Max,
    /// NaN-propagating minimum
    Min,
    /// `sin x`
    Sin,
    /// `cos x`
    Cos,
    /// `tan x`
    Tan,
    /// Beyond gplearn: `exp(min(x1, 100))`.
    Exp,
    /// Beyond gplearn: `|x1|^x2` where `|x1| > 0.001` and finite, else `1`.
    Pow,
    /// Beyond gplearn: a function registered at run time ([`register`]).
    Custom(u16),
}

/// A function registered at run time: its name, arity and the callable that evaluates it over a
/// block of rows (`args[i][r]` -> `out[r]`).
pub type CustomCall = std::sync::Arc<dyn Fn(&[&[f64]], &mut [f64]) + Send + Sync>;

struct Registered {
    name: &'static str,
    arity: usize,
    call: CustomCall,
}

fn registry() -> &'static std::sync::RwLock<Vec<Registered>> {
    static R: std::sync::OnceLock<std::sync::RwLock<Vec<Registered>>> = std::sync::OnceLock::new();
    R.get_or_init(|| std::sync::RwLock::new(Vec::new()))
}

/// Most functions registered in one process.
pub const MAX_CUSTOM: usize = 1000;

/// Registers a function `name` of `arity` (1 or 2) evaluated by `call`: a new function every
/// time, so two registrations under one name are two functions, each program keeping the one it
/// was built with (gplearn keeps each estimator's functions with it); a typed error for a name
/// that is a built-in function, not an identifier, or one too many. It prints by its name and
/// draws like any function of a set that names it; parsing a name finds, of the registrations
/// under it, the one in scope ([`with_functions`]), else the latest. The constant optimizer
/// leaves programs that use it as they are (it has no derivative), and code generation and
/// `formula` refuse them.
pub fn register(name: &str, arity: usize, call: CustomCall) -> Result<Function> {
    let ident = !name.is_empty()
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !name.starts_with(|c: char| c.is_ascii_digit());
    // gplearn's own names stay theirs (a program prints and parses by name); normfit's extras
    // (exp, pow) are not gplearn's, so a function made under one of those names takes it, as
    // gplearn lets a script name its function `exp`.
    if !ident || Function::ALL.iter().any(|f| f.name() == name) {
        return Err(Error::param(
            "name",
            crate::text::short(name),
            "an identifier (ASCII letters, digits, '_') that is not one of gplearn's function names",
        ));
    }
    if !(1..=2).contains(&arity) {
        return Err(Error::param("arity", arity, "1 or 2"));
    }
    let mut r = registry().write().unwrap_or_else(|e| e.into_inner());
    if r.len() >= MAX_CUSTOM {
        return Err(Error::param(
            "make_function",
            r.len(),
            "at most 1000 functions registered in one process",
        ));
    }
    r.push(Registered {
        name: Box::leak(name.to_string().into_boxed_str()),
        arity,
        call,
    });
    Ok(Function::Custom((r.len() - 1) as u16))
}

thread_local! {
    static SCOPE: std::cell::RefCell<Vec<Function>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Runs `f` with `functions` (registered ones) in scope on this thread: while it runs, parsing
/// a name that one of them has finds that one, whatever was registered under the name since.
/// An estimator parses its programs and its function set this way, so one estimator's
/// functions never answer for another's of the same name.
pub fn with_functions<R>(functions: &[Function], f: impl FnOnce() -> R) -> R {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            SCOPE.with(|s| s.borrow_mut().truncate(self.0));
        }
    }
    let _restore = SCOPE.with(|s| {
        let mut s = s.borrow_mut();
        let before = s.len();
        s.extend(functions.iter().copied().filter(|f| f.is_custom()));
        Restore(before)
    });
    f()
}

/// The registered function named `name` in scope (the innermost), else the latest registered.
fn custom_named(name: &str) -> Option<Function> {
    let r = registry().read().unwrap_or_else(|e| e.into_inner());
    let named = |f: &Function| match f {
        Function::Custom(id) => r.get(*id as usize).is_some_and(|g| g.name == name),
        _ => false,
    };
    SCOPE
        .with(|s| s.borrow().iter().rev().copied().find(named))
        .or_else(|| {
            r.iter()
                .rposition(|f| f.name == name)
                .map(|i| Function::Custom(i as u16))
        })
}

/// Evaluates registered function `id` over a block: `args` (one slice per argument) into `out`.
pub fn call_custom(id: u16, args: &[&[f64]], out: &mut [f64]) {
    let call = {
        let r = registry().read().unwrap_or_else(|e| e.into_inner());
        r.get(id as usize).map(|f| f.call.clone())
    };
    match call {
        Some(c) => c(args, out),
        None => out.fill(f64::NAN),
    }
}

impl Function {
    /// Every function, in gplearn's `_function_map` order.
    pub const ALL: [Function; 14] = [
        Function::Add,
        Function::Sub,
        Function::Mul,
        Function::Div,
        Function::Sqrt,
        Function::Log,
        Function::Abs,
        Function::Neg,
        Function::Inv,
        Function::Max,
        Function::Min,
        Function::Sin,
        Function::Cos,
        Function::Tan,
    ];

    /// The functions beyond gplearn's, opt-in.
    pub const EXTRA: [Function; 2] = [Function::Exp, Function::Pow];

    /// Whether it is registered at run time (no derivative, no code generation).
    pub fn is_custom(self) -> bool {
        matches!(self, Function::Custom(_))
    }

    /// The built-in function called `name` (gplearn's and the opt-in ones).
    fn builtin(name: &str) -> Option<Function> {
        Function::ALL
            .into_iter()
            .chain(Function::EXTRA)
            .find(|f| f.name() == name)
    }

    /// gplearn's name.
    pub fn name(self) -> &'static str {
        match self {
            Function::Add => "add",
            Function::Sub => "sub",
            Function::Mul => "mul",
            Function::Div => "div",
            Function::Sqrt => "sqrt",
            Function::Log => "log",
            Function::Abs => "abs",
            Function::Neg => "neg",
            Function::Inv => "inv",
            Function::Max => "max",
            Function::Min => "min",
            Function::Sin => "sin",
            Function::Cos => "cos",
            Function::Tan => "tan",
            Function::Exp => "exp",
            Function::Pow => "pow",
            Function::Custom(id) => registry()
                .read()
                .unwrap_or_else(|e| e.into_inner())
                .get(id as usize)
                .map_or("unregistered", |f| f.name),
        }
    }

    /// The function called `name`, or a typed error listing the valid names.
    pub fn from_name(name: &str) -> Result<Function> {
        if let Some(f) = Function::ALL.into_iter().find(|f| f.name() == name) {
            return Ok(f);
        }
        custom_named(name)
            .or_else(|| Function::builtin(name))
            .ok_or_else(|| {
                Error::UnknownName {
                    what: crate::error::Named::Function,
                    name: name.to_string(),
                    allowed: "add, sub, mul, div, sqrt, log, abs, neg, inv, max, min, sin, cos, tan (and beyond gplearn: exp, pow, or a function made by make_function)".into(),
                }
            })
    }

    /// Number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Function::Add
            | Function::Sub
            | Function::Mul
            | Function::Div
            | Function::Max
            | Function::Min
            | Function::Pow => 2,
            Function::Custom(id) => registry()
                .read()
                .unwrap_or_else(|e| e.into_inner())
                .get(id as usize)
                .map_or(1, |f| f.arity),
            _ => 1,
        }
    }

    /// The function applied to one value (unary functions ignore `b`). The vectorized
    /// evaluator ([`crate::eval`]) uses exactly these closures.
    #[inline(always)]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Function::Add => a + b,
            Function::Sub => a - b,
            Function::Mul => a * b,
            Function::Div => div(a, b),
            Function::Sqrt => a.abs().sqrt(),
            Function::Log => log(a),
            Function::Abs => a.abs(),
            Function::Neg => -a,
            Function::Inv => inv(a),
            Function::Max => max(a, b),
            Function::Min => min(a, b),
            Function::Sin => a.sin(),
            Function::Cos => a.cos(),
            Function::Tan => a.tan(),
            Function::Exp => exp(a),
            Function::Pow => pow(a, b),
            Function::Custom(id) => {
                let mut out = [0.0];
                call_custom(id, &[&[a], &[b]], &mut out);
                out[0]
            }
        }
    }
}

/// The opt-in protected exponential: `exp(min(a, 100))`.
#[inline(always)]
pub fn exp(a: f64) -> f64 {
    a.min(100.0).exp()
}

/// The opt-in protected power: `|a|^b` where `|a| > 0.001` and the result is finite, else 1.
#[inline(always)]
pub fn pow(a: f64, b: f64) -> f64 {
    if a.abs() > PROTECT {
        let r = a.abs().powf(b);
        if r.is_finite() { r } else { 1.0 }
    } else {
        1.0
    }
}

/// gplearn's protected division.
#[inline(always)]
pub fn div(a: f64, b: f64) -> f64 {
    if b.abs() > PROTECT { a / b } else { 1.0 }
}

/// gplearn's protected logarithm.
#[inline(always)]
pub fn log(a: f64) -> f64 {
    if a.abs() > PROTECT { a.abs().ln() } else { 0.0 }
}

/// gplearn's protected inverse.
#[inline(always)]
pub fn inv(a: f64) -> f64 {
    if a.abs() > PROTECT { 1.0 / a } else { 0.0 }
}

/// numpy's `maximum`: NaN if either is NaN.
#[inline(always)]
pub fn max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if a >= b {
        a
    } else {
        b
    }
}

/// numpy's `minimum`: NaN if either is NaN.
#[inline(always)]
pub fn min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if a <= b {
        a
    } else {
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protected_corner_cases() {
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        assert_eq!(div(2.0, 0.001), 1.0);
        assert_eq!(div(2.0, -0.001), 1.0);
        assert_eq!(div(2.0, 0.0), 1.0);
        assert_eq!(div(2.0, -0.0), 1.0);
        assert_eq!(div(2.0, nan), 1.0);
        assert_eq!(div(2.0, 0.0010000000000000002), 2.0 / 0.0010000000000000002);
        assert_eq!(div(2.0, inf), 0.0);
        assert!(div(nan, 2.0).is_nan());
        assert_eq!(log(0.001), 0.0);
        assert_eq!(log(-0.001), 0.0);
        assert_eq!(log(0.0), 0.0);
        assert_eq!(log(nan), 0.0);
        assert_eq!(log(-std::f64::consts::E), 1.0);
        assert_eq!(log(inf), inf);
        assert_eq!(inv(0.001), 0.0);
        assert_eq!(inv(-0.001), 0.0);
        assert_eq!(inv(nan), 0.0);
        assert_eq!(inv(-4.0), -0.25);
        assert_eq!(inv(inf), 0.0);
        assert_eq!(Function::Sqrt.apply(-4.0, 0.0), 2.0);
        assert!(max(nan, 1.0).is_nan() && max(1.0, nan).is_nan());
        assert!(min(nan, 1.0).is_nan() && min(1.0, nan).is_nan());
        assert_eq!(max(-inf, 3.0), 3.0);
        assert_eq!(min(-inf, 3.0), -inf);
    }

    #[test]
    fn the_opt_in_functions_are_protected() {
        assert_eq!(exp(200.0), 100f64.exp());
        assert_eq!(exp(-1000.0), 0.0);
        assert_eq!(exp(1.0), 1f64.exp());
        assert_eq!(pow(0.0005, 2.0), 1.0);
        assert_eq!(pow(-2.0, 2.0), 4.0);
        assert_eq!(pow(10.0, 400.0), 1.0);
        assert_eq!(pow(4.0, 0.5), 2.0);
        assert!(Function::ALL.iter().all(|f| !Function::EXTRA.contains(f)));
    }

    #[test]
    fn a_registered_function_evaluates_over_blocks_and_parses_by_name() {
        let cube = register(
            "test_cube",
            1,
            std::sync::Arc::new(|args: &[&[f64]], out: &mut [f64]| {
                for (o, &x) in out.iter_mut().zip(args[0]) {
                    *o = x * x * x;
                }
            }),
        )
        .unwrap();
        assert!(cube.is_custom() && cube.arity() == 1 && cube.name() == "test_cube");
        assert_eq!(Function::from_name("test_cube").unwrap(), cube);
        let p = crate::Program::parse("add(test_cube(X0), 1.0)", None).unwrap();
        assert!(p.has_custom());
        let x: Vec<f64> = (0..300).map(|i| i as f64 / 100.0).collect();
        let cols = [x.as_slice()];
        let c = crate::Columns::from_slices(&cols, x.len()).unwrap();
        let got = crate::Evaluator::new().eval(&p, c);
        for (g, v) in got.iter().zip(&x) {
            assert_eq!(*g, v * v * v + 1.0);
        }
        // No derivative: the constant optimizer leaves such a program as it is.
        let y: Vec<f64> = x.iter().map(|v| v * v * v + 5.0).collect();
        assert_eq!(crate::optimize::optimize(&p, c, &y, None, 10), p);
        assert!(
            register(
                "add",
                1,
                std::sync::Arc::new(|_: &[&[f64]], _: &mut [f64]| {})
            )
            .is_err()
        );
        assert!(
            register(
                "f3",
                3,
                std::sync::Arc::new(|_: &[&[f64]], _: &mut [f64]| {})
            )
            .is_err()
        );
        assert!(
            register(
                "9x",
                1,
                std::sync::Arc::new(|_: &[&[f64]], _: &mut [f64]| {})
            )
            .is_err()
        );
    }

    #[test]
    fn two_functions_registered_under_one_name_stay_two_and_scope_picks_one_when_parsing() {
        let scaled = |c: f64| -> CustomCall {
            std::sync::Arc::new(move |args: &[&[f64]], out: &mut [f64]| {
                for (o, &x) in out.iter_mut().zip(args[0]) {
                    *o = c * x;
                }
            })
        };
        let first = register("test_twice", 1, scaled(2.0)).unwrap();
        let second = register("test_twice", 1, scaled(3.0)).unwrap();
        assert_ne!(first, second);
        let x = [1.0, 2.0];
        let cols = [x.as_slice()];
        let c = crate::Columns::from_slices(&cols, 2).unwrap();
        let eval = |f: Function| {
            let p = with_functions(&[f], || crate::Program::parse("test_twice(X0)", None)).unwrap();
            crate::Evaluator::new().eval(&p, c)
        };
        // Each parses, in its own scope, to itself and computes its own body, whatever was
        // registered under the name after it.
        assert_eq!(eval(first), vec![2.0, 4.0]);
        assert_eq!(eval(second), vec![3.0, 6.0]);
        // Without a scope, the name is the latest registration's; a scope ends with its call.
        assert_eq!(Function::from_name("test_twice").unwrap(), second);
        with_functions(&[first], || {
            assert_eq!(Function::from_name("test_twice").unwrap(), first);
            with_functions(&[second], || {
                assert_eq!(Function::from_name("test_twice").unwrap(), second)
            });
            assert_eq!(Function::from_name("test_twice").unwrap(), first);
        });
        assert_eq!(Function::from_name("test_twice").unwrap(), second);
    }

    #[test]
    fn names_round_trip() {
        for f in Function::ALL {
            assert_eq!(Function::from_name(f.name()).unwrap(), f);
        }
        assert!(Function::from_name("cube").is_err());
        assert_eq!(Function::from_name("exp").unwrap(), Function::Exp);
    }
}
