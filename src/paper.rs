//! The paper's two fitted formulas for `coef(n, k, Q)` (Zavalniuk et al., 2023), as decoded in
//! the paper notes and confirmed there by recomputing the paper's Table 2 from them.
//!
//! ```text
//! Q in [0.1, 0.4]:  coef = 0.608 n (Q - 0.193) / (2 Q + 2 k) + 0.161 n + 0.284
//! Q in [0.5, 0.9]:  coef = 0.743 Q (0.167 n - 0.0133 k n) / k + 0.167 n + 0.245
//! ```
//!
//! Nothing is given for `Q` in `(0.4, 0.5)`.

use crate::error::{Error, Result};
use crate::lobe::{check_k, check_n, check_q};

/// The `Q` range of the low-range formula.
pub const LOW_RANGE: (f64, f64) = crate::grid::Range::Low.q_bounds();
/// The `Q` range of the high-range formula.
pub const HIGH_RANGE: (f64, f64) = crate::grid::Range::High.q_bounds();
/// The paper's reported R^2 of the low-range fit.
pub const R2_LOW: f64 = 0.99977;
/// The paper's reported R^2 of the high-range fit.
pub const R2_HIGH: f64 = 0.99999;

/// The paper's run settings: gplearn's `SymbolicRegressor` with its defaults but for the
/// population (300 on the low range, 400 on the high) and 1000 generations.
pub const GENERATIONS: usize = 1000;

/// The paper's population size on `range` ([`GENERATIONS`] generations).
pub fn population(range: crate::grid::Range) -> usize {
    match range {
        crate::grid::Range::Low => 300,
        crate::grid::Range::High => 400,
    }
}

/// The paper's low-range formula, without a range check.
pub fn coef_low(n: f64, k: f64, q: f64) -> f64 {
    0.608 * n * (q - 0.193) / (2.0 * q + 2.0 * k) + 0.161 * n + 0.284
}

/// The paper's high-range formula, without a range check.
pub fn coef_high(n: f64, k: f64, q: f64) -> f64 {
    0.743 * q * (0.167 * n - 0.0133 * k * n) / k + 0.167 * n + 0.245
}

/// The paper's coefficient: the formula whose `Q` range holds `q`; a typed error outside both.
pub fn paper_coef(n: f64, k: f64, q: f64) -> Result<f64> {
    let (n, k, q) = (check_n(n)?, check_k(k)?, check_q(q)?);
    if (LOW_RANGE.0..=LOW_RANGE.1).contains(&q) {
        Ok(coef_low(n, k, q))
    } else if (HIGH_RANGE.0..=HIGH_RANGE.1).contains(&q) {
        Ok(coef_high(n, k, q))
    } else {
        Err(Error::param(
            "Q",
            crate::io::fmt_f64(q),
            "0.1 <= Q <= 0.4 or 0.5 <= Q <= 0.9 for the paper's formulas",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_values() {
        assert!((paper_coef(50.0, 5.0, 0.5).unwrap() - coef_high(50.0, 5.0, 0.5)).abs() == 0.0);
        assert_eq!(
            paper_coef(10.0, 2.0, 0.1).unwrap(),
            coef_low(10.0, 2.0, 0.1)
        );
        assert_eq!(
            paper_coef(10.0, 2.0, 0.4).unwrap(),
            coef_low(10.0, 2.0, 0.4)
        );
        assert_eq!(
            paper_coef(10.0, 2.0, 0.9).unwrap(),
            coef_high(10.0, 2.0, 0.9)
        );
        for q in [0.05, 0.45, 0.95] {
            let e = paper_coef(10.0, 2.0, q).unwrap_err();
            assert!(
                e.to_string().contains("0.1 <= Q <= 0.4 or 0.5 <= Q <= 0.9"),
                "{e}"
            );
        }
        // Hand value: n=50, k=5, Q=0.5: 0.743*0.5*(8.35-3.325)/5 + 8.35 + 0.245
        let hand = 0.743 * 0.5 * (0.167 * 50.0 - 0.0133 * 250.0) / 5.0 + 0.167 * 50.0 + 0.245;
        assert!((coef_high(50.0, 5.0, 0.5) - hand).abs() < 1e-12);
    }
}
