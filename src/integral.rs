//! The energy integral `Int(n, k, Q)` and the normalization coefficient `coef(n, k, Q)`.
//!
//! ```text
//! Int(n, k, Q) = integral_0^L cos^k(a t) cos(t) sin(t) dt,   L = min(gran, pi/2)
//! coef(n, k, Q) = 1 / (2 pi Int)
//! ```
//!
//! Everything is computed in the lobe's own angle `u = a t`, which removes the stiffness of
//! narrow lobes (the width of `F` in `t` shrinks like `1/sqrt(n)`, but in `u` the domain is always
//! `[0, U]`, `U = min(pi/2, a pi/2)`):
//!
//! ```text
//! Int = J / (2 a),   J = integral_0^U cos^k(u) sin(beta u) du,   beta = 2 / a
//! ```
//!
//! **Closed form** (integer `k <= 50`): `cos^k u = 2^-k sum_j C(k, j) cos((k - 2j) u)`, and each
//! term integrates in closed form, `S(m) = integral_0^U cos(m u) sin(beta u) du`:
//!
//! * `m = 0`: `S = 2 sin^2(beta U / 2) / beta`;
//! * `m` near `beta` (the frequencies `beta - m` nearly coincide):
//!   `S = sin^2((beta+m) U/2)/(beta+m) + sin^2((beta-m) U/2)/(beta-m)`, whose second term tends
//!   to 0 smoothly as `beta - m -> 0`;
//! * otherwise the two halves of that form cancel for narrow lobes (`beta -> 0`), so they are
//!   combined analytically:
//!   `S = [beta (1 - cos(beta U) cos(m U)) - m sin(beta U) sin(m U)] / (beta^2 - m^2)`, with
//!   `1 - cos cos` written as `2 sin^2(beta U/2) + cos(beta U) 2 sin^2(m U/2)`.
//!
//! The binomial sum itself cancels mildly (the terms alternate in sign, the result is
//! `O(1/k)` of the largest one). A running rounding bound over every term measures that loss;
//! where it exceeds [`CLOSED_FORM_MAX_REL_ERR`], [`int`] falls back to quadrature.
//!
//! **Quadrature** (any real `k`): tanh-sinh (`quadrature`) on `J`, with `cos u`
//! evaluated as `sin` of the distance to `pi/2` so that `cos^k` stays accurate at the cut-off,
//! where for real `k` it has an algebraic singularity.

use crate::error::{Error, Result};
use crate::lobe::Lobe;
use crate::quadrature::{self, Node};
use std::f64::consts::{FRAC_PI_2, PI};

const EPS: f64 = f64::EPSILON;
/// The closed form is used where its rounding bound is below this relative error.
pub const CLOSED_FORM_MAX_REL_ERR: f64 = 1e-13;
/// Largest integer `k` for the closed form: `C(50, 25) < 2^53`, so every binomial weight is exact.
pub const CLOSED_FORM_MAX_K: f64 = 50.0;
/// Relative error of `Int` caused by the rounding of `a` itself (a few ulps, amplified by
/// `|d ln Int / d ln a| <= ~3`): part of every error bound.
const INPUT_REL_ERR: f64 = 64.0 * EPS;

/// Which normalization: the integral a coefficient makes equal to 1.
///
/// * [`Normalization::Paper`]: `Int = integral_0^min(gran, pi/2) F(t) cos t sin t dt`, the
///   paper's coefficient. It is the projected-area normalization of the lobe around its axis,
///   `integral coef F(theta) cos(theta) d omega = 1`, so it serves a Phong lobe around the mirror
///   direction and the NDF `D(h) = coef F(theta_h)` of a microfacet BRDF.
/// * [`Normalization::BlinnBrdf`]: `Int_b = integral_0^(pi/2) F(theta/2) cos theta sin theta
///   d theta`, the normalization of the plain BRDF `f = c F(theta_h)` with the view along the
///   normal (`theta_h = theta_o / 2`), so that its albedo is 1 at normal incidence.
///
/// Either way `coef = 1 / (2 pi Int)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Normalization {
    /// The paper's coefficient (Phong lobe, microfacet NDF).
    #[default]
    Paper,
    /// The plain Blinn BRDF `c F(theta_h)`.
    BlinnBrdf,
}

impl Normalization {
    /// `paper` or `blinn-brdf`.
    pub fn name(self) -> &'static str {
        match self {
            Normalization::Paper => "paper",
            Normalization::BlinnBrdf => "blinn-brdf",
        }
    }

    /// The frequency multiplier `m` of the scaled integral (`beta = 2 m / a`).
    fn multiplier(self) -> f64 {
        match self {
            Normalization::Paper => 1.0,
            Normalization::BlinnBrdf => 2.0,
        }
    }
}

/// How a value of `Int` was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The closed form for integer `k`.
    ClosedForm,
    /// Tanh-sinh quadrature.
    Quadrature,
}

impl Method {
    /// `closed_form` or `quadrature`.
    pub fn name(self) -> &'static str {
        match self {
            Method::ClosedForm => "closed_form",
            Method::Quadrature => "quadrature",
        }
    }
}

/// `Int(n, k, Q)` with a bound on its absolute error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integral {
    /// The value of `Int` (subnormal for the narrowest lobes, `n` near `f64::MAX` with `Q`
    /// near 1: [`Integral::rel_err`] and the coefficient are computed without it).
    pub value: f64,
    /// A bound on `|value - Int| / Int`, from the scaled integral's own bound (never from the
    /// subnormal `value`).
    pub rel_err: f64,
    /// `1 / (2 pi Int)`; where `Int` is subnormal, computed from the scaled integral as
    /// `a / (pi J m)`, so it keeps its digits.
    coef: f64,
    /// A bound on `|value - Int|` (rounding, truncation and the rounding of `a`).
    pub err: f64,
    /// How it was computed.
    pub method: Method,
}

/// The integral in the lobe's angle: `J = integral_0^U cos^k(u) sin(beta u) du`, with
/// `beta = 2 m / a` and `U = min(pi/2, a pi / (2 m))`: `m = 1` for the paper's `Int = J / (2a)`
/// (the integrand `cos t sin t = sin(2t) / 2`), `m = 2` for the Blinn BRDF's
/// `Int_b = J / a` (in `t = theta / 2` the integrand is `2 F(t) cos 2t sin 2t = F(t) sin 4t`, up to
/// `t = pi/4`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scaled {
    pub(crate) k: f64,
    pub(crate) beta: f64,
    /// `U = min(pi/2, a pi/2)`.
    pub(crate) upper: f64,
    /// `pi/2 - U` computed without cancellation (0 when `a >= 1`).
    gap: f64,
    /// `a < 1`: then `beta U = pi` and `sin(beta u) = sin(beta (U - u))`.
    clipped: bool,
}

impl Scaled {
    pub(crate) fn new(lobe: &Lobe, norm: Normalization) -> Scaled {
        let m = norm.multiplier();
        let a = lobe.a;
        let clipped = a < m;
        Scaled {
            k: lobe.k,
            beta: 2.0 * m / a,
            upper: if clipped {
                FRAC_PI_2 * a / m
            } else {
                FRAC_PI_2
            },
            gap: if clipped {
                FRAC_PI_2 * (1.0 - a / m)
            } else {
                0.0
            },
            clipped,
        }
    }

    /// The integrand at one node, accurate near both ends.
    fn integrand(&self, p: Node) -> f64 {
        self.density(p.from_lo, p.from_hi)
    }

    /// `ln cos u` at `u`, given also `to_upper = U - u`: accurate near both ends (see
    /// [`Scaled::density`]).
    pub(crate) fn ln_cos(&self, u: f64, to_upper: f64) -> f64 {
        if u < 0.7 {
            (-2.0 * (0.5 * u).sin().powi(2)).ln_1p()
        } else {
            (self.gap + to_upper).sin().ln()
        }
    }

    /// Whether `a < 1`: the horizon, not the lobe, ends the integral (`U = a pi / 2`).
    pub(crate) fn clipped(&self) -> bool {
        self.clipped
    }

    /// The integrand `cos^k(u) sin(beta u)` at `u`, given also its distance `to_upper = U - u`
    /// to the upper limit (each accurate to a few ulps of itself), accurate near both ends.
    pub(crate) fn density(&self, u: f64, to_upper: f64) -> f64 {
        // cos^k u = exp(k ln cos u), with ln cos u = ln(1 - 2 sin^2(u/2)) near u = 0 (so huge k
        // still see the curvature of cos) and cos u = sin(pi/2 - u) = sin(gap + (U - u)) near
        // the cut-off (so cos^k keeps its digits where it vanishes).
        let ln_c = self.ln_cos(u, to_upper);
        let s = if self.clipped && to_upper < u {
            (self.beta * to_upper).sin()
        } else {
            (self.beta * u).sin()
        };
        (self.k * ln_c).exp() * s
    }

    fn quadrature(&self) -> (f64, f64) {
        let est = quadrature::tanh_sinh(
            |p| self.integrand(p),
            0.0,
            self.upper,
            1e-15,
            // exp(k ln cos u) errs by ~|k ln cos u| EPS, and |k ln cos u| <= ~36 wherever the
            // integrand is above 1e-16 of its peak.
            48.0,
        );
        (est.value, est.err)
    }

    /// The closed form for integer `k` with its rounding bound, or `None` where it does not apply.
    fn closed_form(&self) -> Option<(f64, f64)> {
        self.closed_form_to(self.upper)
    }

    /// The closed form of `integral_0^up cos^k(u) sin(beta u) du` (`0 <= up <= U`) for integer
    /// `k` with its rounding bound, or `None` where it does not apply: the same expansion with a
    /// variable upper limit (the cumulative distribution of [`crate::sampling`]).
    pub(crate) fn closed_form_to(&self, up: f64) -> Option<(f64, f64)> {
        let k = self.k;
        if k.fract() != 0.0 || k > CLOSED_FORM_MAX_K {
            return None;
        }
        let kk = k as u32;
        let beta = self.beta;
        let bu = beta * up;
        let (sin_bu, cos_bu) = bu.sin_cos();
        let sin2_half_bu = (0.5 * bu).sin().powi(2);
        // Weighted sum and its error bound; weights w_j = C(k, j) 2^-k are exact.
        let scale = 0.5f64.powi(kk as i32);
        let (mut sum, mut abs_sum, mut err) = (0.0, 0.0, 0.0);
        let mut binom = 1.0f64; // C(k, j)
        for j in 0..=kk {
            let m = (kk as i64 - 2 * j as i64) as f64;
            if m >= 0.0 {
                // Pair j with k - j: same |m|, so weight twice (once for m = 0).
                let w = if m == 0.0 { binom } else { 2.0 * binom } * scale;
                let (s, e) = if m == 0.0 {
                    let s = 2.0 * sin2_half_bu / beta;
                    (s, 4.0 * EPS * s.abs())
                } else if (beta - m).abs() < 0.25 * m {
                    let g = |nu: f64| {
                        if nu == 0.0 {
                            0.0
                        } else {
                            (0.5 * nu * up).sin().powi(2) / nu
                        }
                    };
                    let (gp, gm) = (g(beta + m), g(beta - m));
                    let s = gp + gm;
                    (
                        s,
                        8.0 * EPS * (gp.abs() + gm.abs()) + 2.0 * EPS * (beta + m) * up * up,
                    )
                } else {
                    let mu = m * up;
                    let sin_mu = mu.sin();
                    let one_minus_cc = 2.0 * sin2_half_bu + cos_bu * 2.0 * (0.5 * mu).sin().powi(2);
                    let (p1, p2) = (beta * one_minus_cc, m * sin_bu * sin_mu);
                    let den = beta * beta - m * m;
                    let s = (p1 - p2) / den;
                    // Relative rounding of both parts, the absolute rounding of sin and cos at
                    // m U (which is of the size of m U times EPS), and that of the denominator.
                    let e = (8.0 * EPS * (p1.abs() + p2.abs())
                        + 2.0 * EPS * mu * (beta + m * sin_bu.abs()))
                        / den.abs()
                        + 8.0 * EPS * (beta * beta + m * m) / den.abs() * s.abs();
                    (s, e)
                };
                sum += w * s;
                abs_sum += (w * s).abs();
                err += w * e;
            }
            binom = binom * (kk - j) as f64 / (j + 1) as f64;
        }
        err += (kk as f64 + 2.0) * EPS * abs_sum;
        Some((sum, err))
    }
}

/// `Int(n, k, Q)` with an error bound: the closed form where `k` is an integer and its rounding
/// bound is below [`CLOSED_FORM_MAX_REL_ERR`], tanh-sinh quadrature otherwise.
pub fn int(n: f64, k: f64, q: f64) -> Result<Integral> {
    int_for(n, k, q, Normalization::Paper)
}

/// The integral of `norm` with an error bound, computed as [`int`] computes the paper's.
pub fn int_for(n: f64, k: f64, q: f64, norm: Normalization) -> Result<Integral> {
    let lobe = Lobe::new(n, k, q)?;
    let scaled = Scaled::new(&lobe, norm);
    let (j, j_err, method) = match scaled.closed_form() {
        Some((j, e)) if j > 0.0 && e <= CLOSED_FORM_MAX_REL_ERR * j => (j, e, Method::ClosedForm),
        _ => {
            let (j, e) = scaled.quadrature();
            (j, e, Method::Quadrature)
        }
    };
    finish(&lobe, norm, j, j_err, method)
}

/// `Int` by one method only (for cross-checks): `None` where the closed form does not apply.
pub fn int_with(n: f64, k: f64, q: f64, method: Method) -> Result<Option<Integral>> {
    int_for_with(n, k, q, Normalization::Paper, method)
}

/// [`int_with`] for either normalization.
pub fn int_for_with(
    n: f64,
    k: f64,
    q: f64,
    norm: Normalization,
    method: Method,
) -> Result<Option<Integral>> {
    let lobe = Lobe::new(n, k, q)?;
    let scaled = Scaled::new(&lobe, norm);
    let jj = match method {
        Method::ClosedForm => scaled.closed_form(),
        Method::Quadrature => Some(scaled.quadrature()),
    };
    jj.map(|(j, e)| finish(&lobe, norm, j, e, method))
        .transpose()
}

fn finish(
    lobe: &Lobe,
    norm: Normalization,
    j: f64,
    j_err: f64,
    method: Method,
) -> Result<Integral> {
    // (j m) / (2a): for the paper's m = 1 exactly the old j / (2a), bit for bit.
    let m = norm.multiplier();
    let value = j * m / (2.0 * lobe.a);
    // 1 / (2 pi value) as ever where `value` is normal (bit for bit the coefficients of every
    // committed grid and record); from the scaled integral where `value` is subnormal and has
    // lost digits.
    let coef = if value >= f64::MIN_POSITIVE {
        1.0 / (2.0 * PI * value)
    } else {
        lobe.a / (PI * j * m)
    };
    if !(value.is_finite() && value > 0.0 && coef.is_finite() && coef > 0.0) {
        return Err(Error::param(
            "n",
            crate::io::fmt_f64(lobe.n),
            "a value whose coefficient is representable in f64 (n up to about 1e290)",
        ));
    }
    let (err, rel_err) = if value >= f64::MIN_POSITIVE {
        let err = j_err * m / (2.0 * lobe.a) + (INPUT_REL_ERR + 2.0 * EPS) * value;
        (err, err / value)
    } else {
        let rel_err = j_err / j + INPUT_REL_ERR + 2.0 * EPS;
        (rel_err * value, rel_err)
    };
    Ok(Integral {
        value,
        rel_err,
        coef,
        err,
        method,
    })
}

/// The exact normalization coefficient and its error bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coef {
    /// `coef = 1 / (2 pi Int)`.
    pub coef: f64,
    /// A bound on `|coef - exact|`.
    pub coef_err: f64,
    /// The integral it came from.
    pub int: Integral,
}

/// `coef(n, k, Q) = 1 / (2 pi Int(n, k, Q))`, the factor that makes the lobe's directional
/// albedo exactly 1 at normal incidence (light along the normal, Phong geometry).
pub fn coef(n: f64, k: f64, q: f64) -> Result<Coef> {
    let int = int(n, k, q)?;
    Ok(coef_from(int))
}

/// The coefficient of `norm`: `1 / (2 pi Int)` of that normalization's integral.
pub fn coef_for(n: f64, k: f64, q: f64, norm: Normalization) -> Result<Coef> {
    Ok(coef_from(int_for(n, k, q, norm)?))
}

/// The coefficient from a computed integral.
pub fn coef_from(int: Integral) -> Coef {
    let coef = int.coef;
    let rel = int.rel_err;
    Coef {
        coef,
        coef_err: coef * (rel / (1.0 - rel).max(f64::MIN_POSITIVE) + 2.0 * EPS),
        int,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blinn_closed_form_and_quadrature_agree() {
        for &(n, k, q) in &[
            (50.0, 3.0, 0.5),
            (1000.0, 5.0, 0.9),
            (3.0, 4.0, 0.2),
            (1.0, 1.0, 0.5),
            (2.0, 20.0, 0.1),
        ] {
            let cf = int_for_with(n, k, q, Normalization::BlinnBrdf, Method::ClosedForm)
                .unwrap()
                .unwrap();
            let qd = int_for_with(n, k, q, Normalization::BlinnBrdf, Method::Quadrature)
                .unwrap()
                .unwrap();
            assert!(
                (cf.value - qd.value).abs() <= 1e-12 * cf.value,
                "{n} {k} {q}: {cf:?} {qd:?}"
            );
        }
        // n = k = 1, Q any: F = cos, Int_b = integral_0^(pi/2) cos(t/2) cos t sin t dt
        // = (1/4) integral (sin(5t/2) + sin(3t/2)) dt = (4 + 2 sqrt 2) / 15.
        let v = int_for(1.0, 1.0, 0.5, Normalization::BlinnBrdf)
            .unwrap()
            .value;
        let exact = (4.0 + 2.0 * 2f64.sqrt()) / 15.0;
        assert!((v - exact).abs() < 1e-14, "{v} {exact}");
    }

    /// Independent check: direct quadrature in the original angle t.
    fn int_in_t(n: f64, k: f64, q: f64) -> f64 {
        let lobe = Lobe::new(n, k, q).unwrap();
        let l = lobe.upper();
        quadrature::tanh_sinh(
            |p| lobe.eval(p.x) * p.x.cos() * p.x.sin(),
            0.0,
            l,
            1e-15,
            k + 8.0,
        )
        .value
    }

    #[test]
    fn closed_form_agrees_with_quadrature() {
        for &n in &[1.0, 2.0, 3.0, 5.0, 7.0, 20.0, 100.0, 1000.0, 1e5] {
            for k in 1..=8 {
                for &q in &[0.01, 0.1, 0.5, 0.9, 0.999] {
                    let k = k as f64;
                    let cf = int_with(n, k, q, Method::ClosedForm).unwrap().unwrap();
                    let qu = int_with(n, k, q, Method::Quadrature).unwrap().unwrap();
                    let rel = (cf.value / qu.value - 1.0).abs();
                    assert!(rel < 1e-12, "n={n} k={k} q={q}: {cf:?} vs {qu:?}");
                    assert!((cf.value - qu.value).abs() <= cf.err + qu.err);
                }
            }
        }
    }

    #[test]
    fn u_substitution_matches_t_form() {
        for &(n, k, q) in &[
            (50.0, 5.0, 0.5),
            (3.0, 2.5, 0.3),
            (1.0, 4.0, 0.7),
            (200.0, 0.5, 0.2),
        ] {
            let ours = int(n, k, q).unwrap().value;
            let direct = int_in_t(n, k, q);
            assert!(
                (ours / direct - 1.0).abs() < 1e-12,
                "{n} {k} {q}: {ours} {direct}"
            );
        }
    }

    #[test]
    fn n_equal_k_has_the_blinn_phong_value() {
        // a = 1: Int = integral_0^{pi/2} cos^(k+1) sin = 1 / (k + 2).
        for k in [1.0, 2.0, 3.5, 5.0] {
            let v = int(k, k, 0.37).unwrap().value;
            assert!((v * (k + 2.0) - 1.0).abs() < 1e-13, "k={k}: {v}");
        }
    }

    #[test]
    fn extremes_are_finite_or_typed_errors() {
        for n in [1e-300, 1e-3, 1e6, 1e300, f64::MAX] {
            for k in [1e-300, 0.5, 3.0, 1e3, 1e300] {
                for q in [1e-300, 1e-6, 0.5, 1.0 - 1e-9, 1.0 - f64::EPSILON / 2.0] {
                    let c = match coef(n, k, q) {
                        Err(Error::Param { name, .. }) if n >= 1e300 && name == "n" => continue,
                        other => other.unwrap(),
                    };
                    assert!(c.coef.is_finite() && c.coef > 0.0, "{n} {k} {q}: {c:?}");
                    assert!(c.coef_err < 1e-10 * c.coef, "{n} {k} {q}: {c:?}");
                }
            }
        }
    }
}
