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
        }
    }

    /// The function called `name`, or a typed error listing the valid names.
    pub fn from_name(name: &str) -> Result<Function> {
        Function::ALL
            .into_iter()
            .find(|f| f.name() == name)
            .ok_or_else(|| {
                Error::param(
                    "function_set",
                    name,
                    "add, sub, mul, div, sqrt, log, abs, neg, inv, max, min, sin, cos, tan",
                )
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
            | Function::Min => 2,
            _ => 1,
        }
    }

    /// The function applied to one value (unary functions ignore `b`). The vectorized
    /// evaluator ([`crate::gp::eval`]) uses exactly these closures.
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
        }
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
    fn names_round_trip() {
        for f in Function::ALL {
            assert_eq!(Function::from_name(f.name()).unwrap(), f);
        }
        assert!(Function::from_name("pow").is_err());
    }
}
