//! The lowered IR every code printer shares: operations ([`Op`]) on values ([`Sx`]: slots,
//! literals, operations), the helpers a module may need ([`Helper`]), and the operations as the
//! shading languages compute them in f32 ([`apply_f32`]), so a function's stated f32 error is
//! measured on what the shader runs. Slot numbering belongs to the printer that fills the slots
//! (`quantities::slot_name` for the lobe). It imports no other code module.

/// An operation of the lowered code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// Plain `a / b`.
    Quot,
    /// `-a`.
    Neg,
    /// `|a|`.
    Abs,
    /// `sqrt(|a|)` (gplearn's protected square root).
    SqrtAbs,
    /// `sqrt(a)`.
    Sqrt,
    /// `ln a`.
    Ln,
    /// `asin a`.
    Asin,
    /// `sin a`.
    Sin,
    /// `cos a`.
    Cos,
    /// `tan a`.
    Tan,
    /// The language's `max`.
    Max,
    /// The language's `min`.
    Min,
    /// Helper: protected division.
    PDiv,
    /// Helper: protected logarithm.
    PLog,
    /// Helper: protected inverse.
    PInv,
    /// Helper: `exp(a) - 1` without cancellation.
    Expm1,
    /// Helper: normfit's protected `exp(min(a, 100))`.
    PExp,
    /// Helper: normfit's protected power.
    PPow,
}

/// The helpers a module's functions may call, in every target: one set per module, printed once
/// after (Rust) or before (shaders) its functions. Not every target needs every helper: Rust has
/// `exp_m1`, the shading languages have NaN-ignoring `max`/`min` of their own and no range test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Helper {
    /// gplearn's protected division (`pdiv`, `normfit_pdiv`).
    Div,
    /// gplearn's protected logarithm.
    Log,
    /// gplearn's protected inverse.
    Inv,
    /// numpy's NaN-propagating maximum (Rust).
    Max,
    /// numpy's NaN-propagating minimum (Rust).
    Min,
    /// The dispatcher's range test (Rust).
    Within,
    /// `exp(a) - 1` without cancellation (shaders).
    Expm1,
    /// normfit's opt-in protected exponential.
    Exp,
    /// normfit's opt-in protected power.
    Pow,
}

impl Op {
    /// The helper function the operation needs, if any.
    pub fn helper(self) -> Option<Helper> {
        match self {
            Op::PDiv => Some(Helper::Div),
            Op::PLog => Some(Helper::Log),
            Op::PInv => Some(Helper::Inv),
            Op::Expm1 => Some(Helper::Expm1),
            Op::PExp => Some(Helper::Exp),
            Op::PPow => Some(Helper::Pow),
            _ => None,
        }
    }
}

/// A value: a named slot (parameter, derived quantity, temporary), a literal, an operation.
#[derive(Debug, Clone, PartialEq)]
pub enum Sx {
    /// Slot `i` (named by the printer).
    Slot(usize),
    /// A literal.
    Lit(f64),
    /// An operation of values.
    Op(Op, Vec<Sx>),
}

macro_rules! apply_in {
    ($t:ty, $o:expr, $a:expr, $b:expr) => {{
        let (a, b): ($t, $t) = ($a, $b);
        let lim: $t = 0.001;
        match $o {
            Op::Add => a + b,
            Op::Sub => a - b,
            Op::Mul => a * b,
            Op::Quot => a / b,
            Op::Neg => -a,
            Op::Abs => a.abs(),
            Op::SqrtAbs => a.abs().sqrt(),
            Op::Sqrt => a.sqrt(),
            Op::Ln => a.ln(),
            Op::Asin => a.asin(),
            Op::Sin => a.sin(),
            Op::Cos => a.cos(),
            Op::Tan => a.tan(),
            Op::Max => a.max(b),
            Op::Min => a.min(b),
            Op::PDiv => {
                if b.abs() > lim {
                    a / b
                } else {
                    1.0
                }
            }
            Op::PLog => {
                if a.abs() > lim {
                    a.abs().ln()
                } else {
                    0.0
                }
            }
            Op::PInv => {
                if a.abs() > lim {
                    1.0 / a
                } else {
                    0.0
                }
            }
            Op::PExp => a.min(100.0).exp(),
            // As the emitted helper computes it (no overflow guard in the shader).
            Op::PPow => {
                if a.abs() > lim {
                    a.abs().powf(b)
                } else {
                    1.0
                }
            }
            // As the emitted helper computes it.
            Op::Expm1 => {
                if a.abs() < EXPM1_TAYLOR as $t {
                    let inner = EXPM1_C
                        .iter()
                        .rev()
                        .fold(0.0 as $t, |acc, c| *c as $t + a * acc);
                    a * (1.0 + a * inner)
                } else {
                    a.exp() - 1.0
                }
            }
        }
    }};
}

/// Where the `expm1` helper uses its Taylor polynomial: `|x| < 0.5`.
pub const EXPM1_TAYLOR: f64 = 0.5;
/// Its coefficients `1/2!, ..., 1/11!` (degree 11: relative truncation error below 1.1e-12 at
/// `|x| = 0.5`; beyond, `exp(x) - 1` loses at most a factor 2.5 of f32 precision).
pub const EXPM1_C: [f64; 10] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
];

/// `normfit_expm1` as the shading languages run it, in f32.
pub(crate) fn expm1_f32(x: f32) -> f32 {
    apply_f32(Op::Expm1, x, 0.0)
}

pub fn apply_f32(o: Op, a: f32, b: f32) -> f32 {
    apply_in!(f32, o, a, b)
}

#[cfg(test)]
pub fn apply_f64(o: Op, a: f64, b: f64) -> f64 {
    apply_in!(f64, o, a, b)
}
