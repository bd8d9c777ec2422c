//! The simplified formula: a tree of plain arithmetic, integer powers and the engine functions
//! kept as they are; its operation count, its value, and its infix and LaTeX text.

use crate::gp::Function;
use crate::gp::functions as f;

/// A formula over features `0..n`.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A constant.
    Const(f64),
    /// Feature `i`.
    Var(usize),
    /// `a + b`.
    Add(Box<Expr>, Box<Expr>),
    /// `a - b`.
    Sub(Box<Expr>, Box<Expr>),
    /// `a * b`.
    Mul(Box<Expr>, Box<Expr>),
    /// `a / b`, plain: the denominator is proven farther than 0.001 from 0 on the domain.
    Div(Box<Expr>, Box<Expr>),
    /// `a^e`, `e >= 2`: `e - 1` multiplications.
    Pow(Box<Expr>, u32),
    /// `-a`.
    Neg(Box<Expr>),
    /// An engine function with gplearn's semantics (protected division where the denominator
    /// may reach `|x| <= 0.001`, the protected logarithm, ...), arguments simplified.
    Func(Function, Vec<Expr>),
}

/// The name a kept engine function prints as (the protected ones are marked `p`).
pub fn func_name(func: Function) -> &'static str {
    match func {
        Function::Div => "pdiv",
        Function::Sqrt => "psqrt",
        Function::Log => "plog",
        Function::Inv => "pinv",
        other => other.name(),
    }
}

/// What each protected name means, for a legend.
pub fn func_legend(func: Function) -> Option<&'static str> {
    match func {
        Function::Div => Some("pdiv(a, b) = a / b where |b| > 0.001, else 1"),
        Function::Sqrt => Some("psqrt(a) = sqrt(|a|)"),
        Function::Log => Some("plog(a) = ln|a| where |a| > 0.001, else 0"),
        Function::Inv => Some("pinv(a) = 1 / a where |a| > 0.001, else 0"),
        Function::Max => Some("max, min: NaN if either argument is NaN"),
        Function::Min => Some("max, min: NaN if either argument is NaN"),
        _ => None,
    }
}

impl Expr {
    /// Boxed `a + b` and friends, for building.
    pub fn bin(op: fn(Box<Expr>, Box<Expr>) -> Expr, a: Expr, b: Expr) -> Expr {
        op(Box::new(a), Box::new(b))
    }

    /// Operations: one per `+ - * /`, unary minus and engine function, `e - 1` per power.
    pub fn ops(&self) -> usize {
        match self {
            Expr::Const(_) | Expr::Var(_) => 0,
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                1 + a.ops() + b.ops()
            }
            Expr::Pow(a, e) => (*e as usize).saturating_sub(1) + a.ops(),
            Expr::Neg(a) => 1 + a.ops(),
            Expr::Func(_, args) => 1 + args.iter().map(Expr::ops).sum::<usize>(),
        }
    }

    /// Whether it reads feature `i`.
    pub fn reads(&self, i: usize) -> bool {
        let mut found = false;
        self.visit(&mut |e| found |= matches!(e, Expr::Var(j) if *j == i));
        found
    }

    /// The kept engine functions, each once, in order of first use.
    pub fn functions(&self) -> Vec<Function> {
        let mut out = Vec::new();
        self.visit(&mut |e| {
            if let Expr::Func(g, _) = e
                && !out.contains(g)
            {
                out.push(*g);
            }
        });
        out
    }

    fn visit(&self, fun: &mut dyn FnMut(&Expr)) {
        fun(self);
        match self {
            Expr::Const(_) | Expr::Var(_) => {}
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                a.visit(fun);
                b.visit(fun);
            }
            Expr::Pow(a, _) | Expr::Neg(a) => a.visit(fun),
            Expr::Func(_, args) => args.iter().for_each(|a| a.visit(fun)),
        }
    }

    /// The value at feature values `x`, in f64.
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Expr::Const(c) => *c,
            Expr::Var(i) => x.get(*i).copied().unwrap_or(f64::NAN),
            Expr::Add(a, b) => a.eval(x) + b.eval(x),
            Expr::Sub(a, b) => a.eval(x) - b.eval(x),
            Expr::Mul(a, b) => a.eval(x) * b.eval(x),
            Expr::Div(a, b) => a.eval(x) / b.eval(x),
            Expr::Pow(a, e) => {
                let v = a.eval(x);
                (1..*e).fold(v, |acc, _| acc * v)
            }
            Expr::Neg(a) => -a.eval(x),
            Expr::Func(g, args) => {
                let a = args.first().map_or(f64::NAN, |a| a.eval(x));
                let b = args.get(1).map_or(0.0, |b| b.eval(x));
                match g {
                    Function::Div => f::div(a, b),
                    other => other.apply(a, b),
                }
            }
        }
    }

    fn prec(&self) -> i8 {
        match self {
            Expr::Add(..) | Expr::Sub(..) => 1,
            Expr::Mul(..) | Expr::Div(..) => 2,
            Expr::Neg(_) => 3,
            Expr::Const(c) if *c < 0.0 || (*c == 0.0 && c.is_sign_negative()) => 3,
            Expr::Pow(..) => 4,
            _ => 5,
        }
    }

    /// Whether this operand needs parentheses where precedence `min.abs()` is needed (`min`
    /// negative: a right operand, where a negative number or a negation is parenthesized too).
    fn needs_parens(&self, min: i8) -> bool {
        self.prec() < min.abs() || (min < 0 && self.prec() == 3)
    }

    /// Plain infix in the feature names: `+ - * /`, `^` for integer powers, the kept engine
    /// functions by name (`func_name`); constants print so that they parse back exactly.
    pub fn infix(&self, names: &[String]) -> String {
        let wrap = |e: &Expr, min: i8| {
            let s = e.infix(names);
            if e.needs_parens(min) {
                format!("({s})")
            } else {
                s
            }
        };
        match self {
            Expr::Const(c) => format!("{c:?}"),
            Expr::Var(i) => names.get(*i).cloned().unwrap_or_else(|| format!("X{i}")),
            // a + (b + c) prints as a + b + c: the same sum, rounded in another order.
            Expr::Add(a, b) => format!("{} + {}", wrap(a, 0), wrap(b, -1)),
            Expr::Sub(a, b) => format!("{} - {}", wrap(a, 0), wrap(b, -2)),
            Expr::Mul(a, b) => format!("{}*{}", wrap(a, 2), wrap(b, -3)),
            Expr::Div(a, b) => format!("{}/{}", wrap(a, 2), wrap(b, -4)),
            Expr::Pow(a, e) => format!("{}^{e}", wrap(a, 5)),
            Expr::Neg(a) => format!("-{}", wrap(a, -4)),
            Expr::Func(g, args) => format!(
                "{}({})",
                func_name(*g),
                args.iter()
                    .map(|a| a.infix(names))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// LaTeX (math mode): `\frac` for division, `\cdot` for products, `\operatorname` for the
    /// kept engine functions.
    pub fn latex(&self, names: &[String]) -> String {
        let wrap = |e: &Expr, min: i8| {
            let s = e.latex(names);
            if e.needs_parens(min) {
                format!("\\left({s}\\right)")
            } else {
                s
            }
        };
        match self {
            Expr::Const(c) => latex_number(*c),
            Expr::Var(i) => latex_name(names.get(*i).map_or("X", String::as_str)),
            Expr::Add(a, b) => format!("{} + {}", wrap(a, 0), wrap(b, -1)),
            Expr::Sub(a, b) => format!("{} - {}", wrap(a, 0), wrap(b, -2)),
            Expr::Mul(a, b) => format!("{} \\cdot {}", wrap(a, 2), wrap(b, -3)),
            Expr::Div(a, b) => format!("\\frac{{{}}}{{{}}}", a.latex(names), b.latex(names)),
            Expr::Pow(a, e) => format!("{{{}}}^{{{e}}}", wrap(a, 5)),
            Expr::Neg(a) => format!("-{}", wrap(a, -4)),
            Expr::Func(g, args) => format!(
                "\\operatorname{{{}}}\\left({}\\right)",
                func_name(*g),
                args.iter()
                    .map(|a| a.latex(names))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// A number in LaTeX: `1.5 \times 10^{-3}` for exponent notation.
fn latex_number(c: f64) -> String {
    let s = format!("{c:?}");
    match s.split_once('e') {
        Some((m, e)) => format!("{m} \\times 10^{{{e}}}"),
        None if s == "NaN" || s.ends_with("inf") => format!("\\mathrm{{{s}}}"),
        None => s,
    }
}

/// A feature name in LaTeX: one letter as it is, longer names upright, `_` escaped, anything
/// but ASCII letters, digits and `_` dropped (a name from input never becomes markup).
fn latex_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    if clean.len() == 1 {
        clean
    } else {
        format!("\\mathrm{{{}}}", clean.replace('_', "\\_"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["n".into(), "k".into(), "Q".into()]
    }

    #[test]
    fn infix_parenthesizes_only_where_precedence_needs_it() {
        let n = || Expr::Var(0);
        let k = || Expr::Var(1);
        let e = Expr::bin(
            Expr::Div,
            Expr::bin(Expr::Sub, n(), k()),
            Expr::bin(Expr::Mul, k(), Expr::Const(-2.0)),
        );
        assert_eq!(e.infix(&names()), "(n - k)/(k*(-2.0))");
        assert_eq!(e.ops(), 3);
        let e = Expr::bin(Expr::Sub, n(), Expr::bin(Expr::Sub, k(), n()));
        assert_eq!(e.infix(&names()), "n - (k - n)");
        let p = Expr::Pow(Box::new(Expr::bin(Expr::Add, n(), k())), 3);
        assert_eq!(p.infix(&names()), "(n + k)^3");
        assert_eq!(p.ops(), 3);
        assert_eq!(p.eval(&[1.0, 2.0, 0.0]), 27.0);
    }

    #[test]
    fn latex_escapes_names_and_writes_exponents() {
        let e = Expr::bin(Expr::Mul, Expr::Const(1.5e-7), Expr::Var(0));
        assert_eq!(
            e.latex(&["a_2}\\x".into()]),
            "1.5 \\times 10^{-7} \\cdot \\mathrm{a\\_2x}"
        );
    }

    #[test]
    fn kept_functions_keep_the_engine_semantics() {
        let e = Expr::Func(Function::Div, vec![Expr::Var(0), Expr::Var(1)]);
        assert_eq!(e.eval(&[3.0, 0.0005]), 1.0);
        assert_eq!(e.eval(&[3.0, 2.0]), 1.5);
        assert_eq!(e.infix(&names()), "pdiv(n, k)");
    }
}
