//! Per-material quantities that a fit may take as extra input columns (`normfit grid --derived`).
//!
//! With `theta(m) = arccos(Q^(1/m)) = 2 asin(sqrt(-expm1(ln Q / m) / 2))` (see [`crate::lobe`]):
//!
//! | column | value | why |
//! |---|---|---|
//! | `a` | `theta(k) / theta(n)` | the lobe's angular scale |
//! | `a2` | `a^2` | coef grows like `A(k) a^2` for narrow lobes |
//! | `s` | `1 / a^2` | the expansion variable of `coef / a^2 = A(k) + B(k) s + ...` |
//! | `lnq` | `ln Q` | |
//! | `acos_k` | `theta(k)` | |
//! | `w_rel` | `1 / coef^2` | a sample weight that makes squared error relative |
//!
//! The large-n behaviour: in the lobe's angle `u = a t`, `Int = J / (2a)` with
//! `J = integral_0^(pi/2) cos^k(u) sin(2u/a) du = (2/a) M1(k) + O(a^-3)`, `M1(k) = integral u cos^k u`,
//! so `coef = a / (pi J) = a^2 / (2 pi M1(k)) + O(1)`, and since `theta(n)^2 ~ -2 ln Q / n`, `coef` is
//! linear in `n` with slope `theta(k)^2 / (-4 pi M1(k) ln Q)`.
//!
//! Each quantity's operation count (for "operations" of a formula that uses it) is in
//! [`OPS`]; they are computed here with exactly the operations codegen emits, so both agree bit for
//! bit.

use crate::Result;
use crate::lobe::{check_k, check_n, check_q};

/// Names of the derived columns, in file order.
pub const NAMES: [&str; 6] = ["a", "a2", "s", "lnq", "acos_k", "w_rel"];

/// Operations to compute each derived quantity from `n, k, Q` (shared parts counted once in a
/// formula that uses several: `a2` includes `a`, `s` includes `a2`).
pub const OPS: [(&str, usize); 5] = [("lnq", 1), ("acos_k", 6), ("a", 12), ("a2", 13), ("s", 14)];

/// `asin(sqrt(-expm1(ln Q / m) / 2))`: half of `arccos(Q^(1/m))` (the factor 2 cancels in `a`).
/// Five operations; codegen emits exactly these.
#[inline]
pub fn half_theta(lnq: f64, m: f64) -> f64 {
    ((lnq / m).exp_m1() * -0.5).sqrt().asin()
}

/// The derived quantities of `(n, k, Q)` by name (without `w_rel`, which needs `coef`).
pub fn quantity(name: &str, n: f64, k: f64, q: f64) -> Option<f64> {
    let lnq = q.ln();
    let a = || half_theta(lnq, k) / half_theta(lnq, n);
    Some(match name {
        "lnq" => lnq,
        "acos_k" => 2.0 * half_theta(lnq, k),
        "a" => a(),
        "a2" => {
            let a = a();
            a * a
        }
        "s" => {
            let a = a();
            1.0 / (a * a)
        }
        _ => return None,
    })
}

/// Every derived column for one row (`coef` for `w_rel`), validated.
pub fn row(n: f64, k: f64, q: f64, coef: f64) -> Result<[f64; 6]> {
    let (n, k, q) = (check_n(n)?, check_k(k)?, check_q(q)?);
    // The names below are the known ones, so every quantity exists.
    let g = |s: &str| quantity(s, n, k, q).unwrap_or(f64::NAN);
    Ok([
        g("a"),
        g("a2"),
        g("s"),
        g("lnq"),
        g("acos_k"),
        1.0 / (coef * coef),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_match_the_lobe() {
        let l = crate::lobe::Lobe::new(50.0, 3.0, 0.5).unwrap();
        let r = row(50.0, 3.0, 0.5, 2.0).unwrap();
        assert!((r[0] / l.a - 1.0).abs() < 1e-15);
        assert!((r[1] * r[2] - 1.0).abs() < 1e-15);
        assert!((r[4] - l.acos_k).abs() < 1e-15);
        assert_eq!(r[5], 0.25);
    }
}
