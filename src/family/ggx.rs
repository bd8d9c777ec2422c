//! The GGX integrals a real-time renderer tabulates or fits: the split-sum environment BRDF's
//! scale and bias `A(NoV, r)`, `B(NoV, r)` (Karis 2013), the directional albedo `E(mu, r)` and
//! its cosine-weighted average `E_avg(r)` (Kulla and Conty 2017).
//!
//! With perceptual roughness `r`, `alpha = r^2`, the GGX distribution
//! `D(h) = alpha^2 / (pi ((alpha^2 - 1) NoH^2 + 1)^2)` and Schlick's Fresnel
//! `F = F0 + (1 - F0) (1 - VoH)^5`, the specular BRDF `D G F / (4 NoL NoV)` integrated against
//! `NoL` over the hemisphere is `F0 A + B`:
//!
//! ```text
//! A = integral D G / (4 NoL NoV) (1 - (1 - VoH)^5) NoL dl,   B = same with (1 - VoH)^5,
//! E = A + B (F = 1),   E_avg = 2 integral_0^1 E(mu) mu dmu.
//! ```
//!
//! **The substitution that removes the stiffness.** Written over the half vector
//! (`dl = 4 VoH dh`) and in the variable of GGX's own importance sampling, the integral has no
//! peak left however small `alpha` is: `omega = 1 - xi` in `(0, 1]`, where `xi` is the GGX
//! cumulative distribution of `theta_h`, gives
//! `cos^2 theta_h = omega / (alpha^2 + omega (1 - alpha^2))` (accurate for small `omega`, where
//! the half vector leaves the normal) and the measure `D NoH dh = d omega d phi / (2 pi)`, so
//!
//! ```text
//! A = (1 / pi) integral_0^1 d omega integral_0^phi_max(omega) G VoH / (NoH NoV) (1 - (1 - VoH)^5) d phi
//! ```
//!
//! (the integrand is even in `phi`). `phi_max` is where `NoL = 2 VoH NoH - NoV` reaches 0:
//! `cos phi_max = NoV (1 - 2 NoH^2) / (2 NoH sin theta_v sin theta_h)`, clamped to `[-1, 1]`. The
//! two `omega` where it reaches `-1` (every `phi` reflects above the horizon) and `+1` (none
//! does) are found by bisection and split the outer integral, so every piece is smooth. The
//! main piece runs in `ln omega` (the integrand changes on the scale of `alpha^2` near its
//! lower end). Both levels are tanh-sinh (`crate::quadrature`); the error bound is the outer
//! estimate plus the largest inner estimate (the rings' measure in `omega` is at most 1), over
//! `pi`.
//!
//! **Visibility.** `schlick` is UE4's `G = G1(NoL) G1(NoV)`, `G1(x) = x / (x (1 - k) + k)`,
//! `k = alpha / 2` (the model Karis's fits target); `smith-correlated` is the height-correlated
//! Smith term of Heitz 2014 in the form Filament and Bevy evaluate,
//! `G = 2 NoL NoV / (NoL sqrt(NoV^2 (1 - alpha^2) + alpha^2) + NoV sqrt(NoL^2 (1 - alpha^2) + alpha^2))`.
//!
//! At `alpha = 0` the half vector is the normal: `A = 1 - (1 - NoV)^5`, `B = (1 - NoV)^5`, `E = 1`
//! (the substitution gives exactly that; no special case).

use crate::quadrature::{Estimate, tanh_sinh};
use std::f64::consts::PI;

/// Relative tolerance of each tanh-sinh level.
const REL_TOL: f64 = 1e-12;
/// Relative tolerance of each level of `E_avg`'s three (its value needs 1e-6, not 1e-12).
const AVG_TOL: f64 = 1e-9;
/// The rounding allowance per integrand evaluation (units of the machine epsilon).
const ERR_PER_EVAL: f64 = 64.0;

/// Which masking-shadowing term `G`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Visibility {
    /// UE4's separable Schlick-GGX with `k = alpha / 2`.
    Schlick,
    /// The height-correlated Smith term (Heitz 2014; Filament's and Bevy's
    /// `V_SmithGGXCorrelated`).
    SmithCorrelated,
}

impl Visibility {
    /// The two, in the order their names are listed.
    pub const ALL: [Visibility; 2] = [Visibility::Schlick, Visibility::SmithCorrelated];

    /// `schlick` or `smith-correlated`.
    pub fn name(self) -> &'static str {
        match self {
            Visibility::Schlick => "schlick",
            Visibility::SmithCorrelated => "smith-correlated",
        }
    }

    /// `G(NoL, NoV)` at `alpha`.
    pub fn g(self, nol: f64, nov: f64, alpha: f64) -> f64 {
        match self {
            Visibility::Schlick => {
                let k = 0.5 * alpha;
                let g1 = |x: f64| x / (x * (1.0 - k) + k);
                g1(nol) * g1(nov)
            }
            Visibility::SmithCorrelated => {
                let a2 = alpha * alpha;
                let lv = nol * (nov * nov * (1.0 - a2) + a2).sqrt();
                let ll = nov * (nol * nol * (1.0 - a2) + a2).sqrt();
                2.0 * nol * nov / (lv + ll)
            }
        }
    }
}

/// Which Fresnel weight the integral carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weight {
    /// `1 - (1 - VoH)^5`: the split sum's scale `A`.
    Scale,
    /// `(1 - VoH)^5`: the split sum's bias `B`.
    Bias,
    /// `1`: the albedo `E`.
    One,
}

impl Weight {
    fn at(self, voh: f64) -> f64 {
        let f = (1.0 - voh).clamp(0.0, 1.0).powi(5);
        match self {
            Weight::Scale => 1.0 - f,
            Weight::Bias => f,
            Weight::One => 1.0,
        }
    }
}

/// The geometry of one half-vector ring: `NoH = c`, `sin theta_h = s` at `omega`.
fn ring(omega: f64, a2: f64) -> (f64, f64) {
    let c2 = (omega / (a2 + omega * (1.0 - a2))).min(1.0);
    // 1 - c2 = a2 (1 - omega) / (a2 + omega (1 - a2)), without cancellation.
    let s2 = (a2 * (1.0 - omega) / (a2 + omega * (1.0 - a2))).max(0.0);
    (c2.sqrt(), s2.sqrt())
}

/// `omega` of the ring at `NoH = c` (the inverse of [`ring`]).
fn omega_at(c: f64, a2: f64) -> f64 {
    let c2 = c * c;
    let d = 1.0 - c2 + a2 * c2;
    if d <= 0.0 {
        1.0
    } else {
        (a2 * c2 / d).min(1.0)
    }
}

/// `cos phi_max` of the ring `(c, s)` seen from `(sin theta_v, NoV)` (may lie outside [-1, 1]).
fn cos_phi_max(c: f64, s: f64, sv: f64, nov: f64) -> f64 {
    let den = 2.0 * c * sv * s;
    let num = nov * (1.0 - 2.0 * c * c);
    if den > 0.0 {
        num / den
    } else if num > 0.0 {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    }
}

/// The `NoH` in `(0, 1)` where `cos phi_max` crosses `target`, by bisection (it decreases from
/// `+inf` at `NoH -> 0` to `-inf` at `NoH -> 1`).
fn crossing(target: f64, sv: f64, nov: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let s = ((1.0 - mid) * (1.0 + mid)).sqrt();
        if cos_phi_max(mid, s, sv, nov) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The inner integral over `phi` at one ring, `integral_0^phi_max G VoH / (NoH NoV) w(VoH)`.
fn inner(
    omega: f64,
    nov: f64,
    sv: f64,
    alpha: f64,
    vis: Visibility,
    w: Weight,
    tol: f64,
) -> Estimate {
    let a2 = alpha * alpha;
    let (c, s) = ring(omega, a2);
    let cpm = cos_phi_max(c, s, sv, nov);
    if cpm >= 1.0 || c <= 0.0 {
        return Estimate {
            value: 0.0,
            err: 0.0,
            evals: 0,
        };
    }
    let phi_max = if cpm <= -1.0 { PI } else { cpm.acos() };
    let f = |phi: f64| {
        let voh = sv * s * phi.cos() + nov * c;
        let nol = 2.0 * voh * c - nov;
        if nol <= 0.0 || voh <= 0.0 {
            return 0.0;
        }
        vis.g(nol, nov, alpha) * voh / (c * nov) * w.at(voh)
    };
    // Where the whole ring reflects above the horizon and barely varies in phi, three nodes do.
    if s * sv < 1e-9 && cpm <= -1.0 {
        let v = f(0.5 * PI);
        return Estimate {
            value: PI * v,
            err: 1e-9 * PI * v.abs(),
            evals: 1,
        };
    }
    tanh_sinh(|p| f(p.x), 0.0, phi_max, tol, ERR_PER_EVAL)
}

/// One of the split-sum integrals (or the albedo) at `NoV` in `(0, 1]` and `alpha` in `[0, 1]`,
/// with its error bound. The caller has checked the ranges.
pub fn dfg(nov: f64, alpha: f64, vis: Visibility, w: Weight) -> Estimate {
    dfg_to(nov, alpha, vis, w, REL_TOL)
}

/// [`dfg`] to relative tolerance `tol` at each level (1e-12 for grids; a measurement of a
/// fit's error takes 1e-8, about five times faster).
pub fn dfg_to(nov: f64, alpha: f64, vis: Visibility, w: Weight, tol: f64) -> Estimate {
    if alpha == 0.0 {
        // The half vector is the normal; the mirror direction is inside the hemisphere.
        let f = (1.0 - nov).powi(5);
        let value = match w {
            Weight::Scale => 1.0 - f,
            Weight::Bias => f,
            Weight::One => 1.0,
        };
        return Estimate {
            value,
            err: 4.0 * f64::EPSILON,
            evals: 1,
        };
    }
    let a2 = alpha * alpha;
    let sv = ((1.0 - nov) * (1.0 + nov)).max(0.0).sqrt();
    // The rings where every phi, and where no phi, reflects above the horizon.
    let (c_full, c_none) = if sv == 0.0 {
        (
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        )
    } else {
        (crossing(-1.0, sv, nov), crossing(1.0, sv, nov))
    };
    let (w_full, w_none) = (omega_at(c_full, a2), omega_at(c_none, a2));
    let worst_inner = std::cell::Cell::new(0.0f64);
    let ring_value = |omega: f64| {
        let e = inner(omega, nov, sv, alpha, vis, w, tol);
        worst_inner.set(worst_inner.get().max(e.err));
        e.value
    };
    let mut total = Estimate {
        value: 0.0,
        err: 0.0,
        evals: 0,
    };
    let mut add = |e: Estimate| {
        total.value += e.value;
        total.err += e.err;
        total.evals += e.evals;
    };
    // The main piece, every phi above the horizon down to w_full, in ln omega.
    if w_full < 1.0 {
        add(tanh_sinh(
            |p| {
                let omega = p.x.exp();
                omega * ring_value(omega)
            },
            w_full.ln(),
            0.0,
            tol,
            ERR_PER_EVAL,
        ));
    }
    // The piece where the ring is cut by the horizon.
    if w_none < w_full {
        add(tanh_sinh(
            |p| ring_value(p.x),
            w_none,
            w_full,
            tol,
            ERR_PER_EVAL,
        ));
    }
    let value = total.value / PI;
    Estimate {
        value,
        // The rings' own errors integrate to at most the worst of them times the measure of
        // omega in (0, 1], over pi.
        err: (total.err + worst_inner.get()) / PI + 8.0 * f64::EPSILON * value.abs(),
        evals: total.evals,
    }
}

/// `E_avg(alpha) = 2 integral_0^1 E(mu) mu dmu`, with its error bound.
pub fn albedo_avg(alpha: f64, vis: Visibility) -> Estimate {
    albedo_avg_to(alpha, vis, AVG_TOL)
}

/// [`albedo_avg`] to relative tolerance `tol` at each level.
pub fn albedo_avg_to(alpha: f64, vis: Visibility, tol: f64) -> Estimate {
    if alpha == 0.0 {
        // A mirror: E = 1 at every angle.
        return Estimate {
            value: 1.0,
            err: 0.0,
            evals: 1,
        };
    }
    let worst = std::cell::Cell::new(0.0f64);
    let e = tanh_sinh(
        |p| {
            let mu = p.x;
            // E <= 1, so below 1e-9 the integrand's share is under 1e-18.
            if mu < 1e-9 {
                return 0.0;
            }
            let inner = dfg_to(mu, alpha, vis, Weight::One, tol);
            // The inner errors weigh mu each, over a measure of 1.
            worst.set(worst.get().max(inner.err * mu));
            inner.value * mu
        },
        0.0,
        1.0,
        tol,
        ERR_PER_EVAL,
    );
    Estimate {
        value: 2.0 * e.value,
        err: 2.0 * (e.err + worst.get() + 1e-18),
        evals: e.evals,
    }
}

/// Karis 2014's `EnvBRDFApprox` ("Physically Based Shading on Mobile"), the published fit of
/// `(A, B)` for Schlick visibility: `r = roughness * c0 + c1`,
/// `a004 = min(r.x^2, 2^(-9.28 NoV)) r.x + r.y`, `AB = (-1.04, 1.04) a004 + r.zw`.
pub fn karis_2014(nov: f64, roughness: f64) -> [f64; 2] {
    let c0 = [-1.0, -0.0275, -0.572, 0.022];
    let c1 = [1.0, 0.0425, 1.04, -0.04];
    let r: Vec<f64> = (0..4).map(|i| roughness * c0[i] + c1[i]).collect();
    let a004 = (r[0] * r[0]).min((-9.28 * nov).exp2()) * r[0] + r[1];
    [-1.04 * a004 + r[2], 1.04 * a004 + r[3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_albedo_of_a_mirror_is_one_and_the_split_sum_adds_up() {
        for &nov in &[0.02, 0.3, 1.0] {
            for &alpha in &[0.0, 1e-4, 0.05, 0.5, 1.0] {
                let a = dfg(nov, alpha, Visibility::Schlick, Weight::Scale);
                let b = dfg(nov, alpha, Visibility::Schlick, Weight::Bias);
                let e = dfg(nov, alpha, Visibility::Schlick, Weight::One);
                assert!(
                    (a.value + b.value - e.value).abs() <= a.err + b.err + e.err + 1e-14,
                    "{nov} {alpha}: {a:?} {b:?} {e:?}"
                );
                assert!(a.err < 1e-8 && b.err < 1e-8, "{nov} {alpha}: {a:?} {b:?}");
            }
        }
        // A nearly smooth surface reflects everything.
        let e = dfg(0.5, 1e-6, Visibility::SmithCorrelated, Weight::One);
        assert!((e.value - 1.0).abs() < 1e-6, "{e:?}");
    }

    #[test]
    fn karis_approximation_is_near_the_integral() {
        let a = dfg(0.5, 0.25, Visibility::Schlick, Weight::Scale).value;
        let k = karis_2014(0.5, 0.5);
        assert!((a - k[0]).abs() < 0.1, "{a} {k:?}");
    }
}
