//! The paper's lobes and the geometry of the angle-based lobe.
//!
//! * Blinn-Phong / Phong: `BF(x) = cos^n(x)`.
//! * Schlick's rational approximation: `sF(t) = t / (n - n t + t)`, `t = cos x`.
//! * The angle-based lobe: `F(x) = cos^k(a x)` for `0 <= x <= gran`, `0` beyond, with
//!   `a = arccos(Q^(1/k)) / arccos(Q^(1/n))` (so that `F(x_Q) = BF(x_Q) = Q` at
//!   `x_Q = arccos(Q^(1/n))`) and `gran = pi / (2 a)`, the first zero of `F`.
//!
//! The one delicate quantity is `arccos(Q^(1/m))` for `m = n` or `k`. For large `m` or `Q`
//! near 1, `Q^(1/m)` rounds to a value within a few ulps of 1 and a naive `acos` loses every
//! digit. We never form `Q^(1/m)`: with `e = 1 - Q^(1/m) = -expm1(ln Q / m)`, computed without
//! cancellation, `arccos(1 - e) = 2 asin(sqrt(e / 2))` is accurate to a few ulps for every
//! `e` in `[0, 1]`. As `Q -> 1` this gives `a -> sqrt(n / k)` continuously, with no special case.

use crate::error::{Error, Result};
use std::f64::consts::FRAC_PI_2;

/// `arccos(Q^(1/m))` from `ln Q`, without cancellation (see the module documentation). Where
/// `ln Q / m` is so small that `expm1` of it is itself (below 1e-17 in size), `sqrt(e / 2)` is
/// `sqrt(-ln Q / 2) / sqrt(m)`, never forming the quotient, which for `m` near `f64::MAX` and
/// `Q` near 1 is subnormal and has lost its digits.
pub fn acos_root(ln_q: f64, m: f64) -> f64 {
    let t = ln_q / m;
    let half_e_sqrt = if t.abs() < 1e-17 {
        (-0.5 * ln_q).sqrt() / m.sqrt()
    } else {
        (-0.5 * t.exp_m1()).sqrt()
    };
    2.0 * half_e_sqrt.asin()
}

/// Checks `n > 0` finite: the specular exponent.
pub fn check_n(n: f64) -> Result<f64> {
    if n.is_finite() && n > 0.0 {
        Ok(n)
    } else {
        Err(Error::param("n", crate::io::fmt_f64(n), "0 < n < infinity"))
    }
}

/// Checks `k > 0` finite: the degree of the angle-based lobe.
pub fn check_k(k: f64) -> Result<f64> {
    if k.is_finite() && k > 0.0 {
        Ok(k)
    } else {
        Err(Error::param("k", crate::io::fmt_f64(k), "0 < k < infinity"))
    }
}

/// Checks `0 < Q < 1`: the level at which `F` and `BF` coincide.
pub fn check_q(q: f64) -> Result<f64> {
    if q > 0.0 && q < 1.0 {
        Ok(q)
    } else {
        Err(Error::param("Q", crate::io::fmt_f64(q), "0 < Q < 1"))
    }
}

/// The Phong / Blinn-Phong lobe `BF(x) = cos^n(x)`, zero below the horizon (`cos x <= 0`).
pub fn blinn_phong(n: f64, x: f64) -> f64 {
    let c = x.cos();
    if c > 0.0 { c.powf(n) } else { 0.0 }
}

/// Schlick's rational approximation of `cos^n(x)`: `sF(t) = t / (n - n t + t)`, `t = cos x`,
/// zero below the horizon.
pub fn schlick(n: f64, x: f64) -> f64 {
    let t = x.cos();
    if t > 0.0 { t / (n - n * t + t) } else { 0.0 }
}

/// The angle-based lobe `F(x) = cos^k(a x)` of one material `(n, k, Q)`, with its geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lobe {
    /// Specular exponent of the Blinn-Phong lobe being approximated.
    pub n: f64,
    /// Degree of the angle-based lobe.
    pub k: f64,
    /// Level at which `F` and `BF` coincide.
    pub q: f64,
    /// `x_Q = arccos(Q^(1/n))`: the angle where `BF = Q`.
    pub x_q: f64,
    /// `arccos(Q^(1/k))`: the angle where `cos^k = Q`.
    pub acos_k: f64,
    /// `a = arccos(Q^(1/k)) / arccos(Q^(1/n))`: the angular scale of `F`.
    pub a: f64,
}

impl Lobe {
    /// The lobe for `(n, k, Q)`; a typed error names any parameter outside
    /// `n > 0`, `k > 0`, `0 < Q < 1`.
    pub fn new(n: f64, k: f64, q: f64) -> Result<Lobe> {
        let (n, k, q) = (check_n(n)?, check_k(k)?, check_q(q)?);
        let ln_q = q.ln();
        let x_q = acos_root(ln_q, n);
        let acos_k = acos_root(ln_q, k);
        let a = acos_k / x_q;
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::param(
                "n",
                crate::io::fmt_f64(n),
                "a value for which a = arccos(Q^(1/k)) / arccos(Q^(1/n)) is finite",
            ));
        }
        Ok(Lobe {
            n,
            k,
            q,
            x_q,
            acos_k,
            a,
        })
    }

    /// The lobe's shape alone: `F(x) = cos^k(a x)` for a given `a` (its `n`, `Q`, `x_Q` and
    /// `arccos(Q^(1/k))` are unknown, NaN). The shape is all that sampling tables need: two
    /// materials with the same `k` and `a` have the same lobe.
    pub(crate) fn from_shape(k: f64, a: f64) -> Result<Lobe> {
        let k = check_k(k)?;
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::param("a", crate::io::fmt_f64(a), "0 < a < infinity"));
        }
        Ok(Lobe {
            n: f64::NAN,
            k,
            q: f64::NAN,
            x_q: f64::NAN,
            acos_k: f64::NAN,
            a,
        })
    }

    /// `gran = pi / (2 a)`: the first zero of `F`, where the lobe is cut off.
    pub fn gran(&self) -> f64 {
        FRAC_PI_2 / self.a
    }

    /// The upper limit of the energy integral: `min(gran, pi / 2)` (the horizon clips the lobe
    /// when `n <= k`, i.e. `a <= 1`).
    pub fn upper(&self) -> f64 {
        if self.a >= 1.0 {
            self.gran()
        } else {
            FRAC_PI_2
        }
    }

    /// `F(x) = cos^k(a x)` for `0 <= x <= gran`, `0` beyond (and for negative `x`, by symmetry
    /// the same as `|x|`).
    pub fn eval(&self, x: f64) -> f64 {
        let u = self.a * x.abs();
        if u >= FRAC_PI_2 {
            0.0
        } else {
            u.cos().powf(self.k)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lobe_matches_blinn_phong_at_x_q() {
        for &(n, k, q) in &[(50.0, 5.0, 0.5), (1000.0, 1.0, 0.1), (7.0, 3.0, 0.9)] {
            let l = Lobe::new(n, k, q).unwrap();
            assert!((blinn_phong(n, l.x_q) - q).abs() < 1e-13);
            assert!((l.eval(l.x_q) - q).abs() < 1e-13);
            assert!(l.a > 1.0 && l.gran() < FRAC_PI_2);
            assert_eq!(l.eval(l.gran() * 1.0001), 0.0);
        }
    }

    #[test]
    fn n_equal_k_is_blinn_phong() {
        let l = Lobe::new(3.0, 3.0, 0.4).unwrap();
        assert!((l.a - 1.0).abs() < 1e-15);
        for i in 0..10 {
            let x = i as f64 * 0.15;
            assert!((l.eval(x) - blinn_phong(3.0, x)).abs() < 1e-14);
        }
    }

    #[test]
    fn acos_root_is_stable_near_one() {
        // Q = 1 - 1e-9, n = 1e6: Q^(1/n) = 1 - 1e-15 and the naive form keeps ~1 digit.
        let q: f64 = 1.0 - 1e-9;
        let stable = acos_root(q.ln(), 1e6);
        // arccos(1 - e) ~ sqrt(2 e) (1 + e / 12) with e = -expm1(ln Q / n).
        let e = -(q.ln() / 1e6).exp_m1();
        let series = (2.0 * e).sqrt() * (1.0 + e / 12.0);
        assert!((stable / series - 1.0).abs() < 1e-15);
        // a -> sqrt(n / k) as Q -> 1.
        let l = Lobe::new(1e6, 4.0, q).unwrap();
        assert!((l.a / (1e6f64 / 4.0).sqrt() - 1.0).abs() < 1e-8);
    }

    #[test]
    fn bad_parameters_are_typed_errors() {
        for (n, k, q, name) in [
            (0.0, 1.0, 0.5, "n"),
            (f64::NAN, 1.0, 0.5, "n"),
            (1.0, -1.0, 0.5, "k"),
            (1.0, f64::INFINITY, 0.5, "k"),
            (1.0, 1.0, 1.0, "Q"),
            (1.0, 1.0, 0.0, "Q"),
            (1.0, 1.0, f64::NAN, "Q"),
        ] {
            match Lobe::new(n, k, q) {
                Err(Error::Param { name: got, .. }) => assert_eq!(got, name),
                other => panic!("expected a parameter error for {name}, got {other:?}"),
            }
        }
    }

    #[test]
    fn schlick_is_one_at_normal_and_q_like() {
        assert!((schlick(50.0, 0.0) - 1.0).abs() < 1e-15);
        assert!(schlick(50.0, 0.3) < 1.0 && schlick(50.0, 2.0) == 0.0);
    }
}
