//! The white-furnace test: the directional albedo of a normalized lobe used as a BRDF,
//! `A(theta_i) = integral over the hemisphere of f(i, o) cos(theta_o) d omega_o`, for the three
//! ways a renderer uses it ([`Use`]).
//!
//! Each albedo is reduced to a one-dimensional integral whose azimuthal part is taken in closed
//! form, then integrated by tanh-sinh quadrature (`quadrature`) on the pieces between
//! the integrand's kinks, so the result is deterministic and carries an error estimate:
//!
//! * `phong`, `f = coef F(angle(r, o))` with `r` the mirror direction of `i`: in coordinates
//!   around `r` (angle `alpha`, azimuth `beta`), `cos theta_o = A + B cos beta` with
//!   `A = cos alpha cos theta_i`, `B = sin alpha sin theta_i`, and
//!   `A(theta_i) = coef integral F(alpha) g(alpha) sin alpha d alpha`,
//!   `g = integral max(0, A + B cos beta) d beta` (kinks at `alpha = pi/2 -+ theta_i`).
//! * `microfacet`, `f = D(h) / (4 cos theta_i cos theta_o)`, `D = coef F(theta_h)`, `G = F = 1`:
//!   with `d omega_o = 4 (i.h) d omega_h`,
//!   `A(theta_i) = integral D(h) (i.h) / cos theta_i d omega_h` over the half vectors whose
//!   reflection `o = 2 (i.h) h - i` is above the horizon, i.e. `i.h > cos theta_i / (2 cos theta_h)`
//!   (kinks at `theta_h = pi/4 -+ theta_i / 2`). At normal incidence this is `integral D cos
//!   theta_h` up to `theta_h = pi/4`: exactly 1 when the lobe ends before 45 degrees
//!   (`gran <= pi/4`); beyond, the part of `D` past 45 degrees reflects below the horizon.
//! * `blinn-brdf`, `f = c F(theta_h)` (no microfacet factors): the same change of variables,
//!   `A = c integral F(theta_h) (o.n) 4 (i.h) d omega_h` over the same region.

use crate::error::{Error, Result};
use crate::integral::Normalization;
use crate::lobe::Lobe;
use crate::material::{Coefficient, Material};
use crate::quadrature::tanh_sinh;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

mod render;
pub use render::to_text;

/// How the normalized lobe is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Use {
    /// A Phong lobe around the mirror direction: `f = coef F(angle(r, o))`.
    Phong,
    /// The NDF of a microfacet BRDF: `f = D(h) / (4 cos theta_i cos theta_o)`, `D = coef F(theta_h)`.
    Microfacet,
    /// The plain BRDF `f = c F(theta_h)`, with `c` of [`Normalization::BlinnBrdf`].
    BlinnBrdf,
}

impl Use {
    /// Every use.
    pub const ALL: [Use; 3] = [Use::Phong, Use::Microfacet, Use::BlinnBrdf];

    /// `phong`, `microfacet` or `blinn-brdf`.
    pub fn name(self) -> &'static str {
        match self {
            Use::Phong => "phong",
            Use::Microfacet => "microfacet",
            Use::BlinnBrdf => "blinn-brdf",
        }
    }

    /// The use called `name`.
    pub fn from_name(name: &str) -> Result<Use> {
        Use::ALL
            .into_iter()
            .find(|u| u.name() == name)
            .ok_or_else(|| {
                Error::param(
                    "use",
                    crate::io::short(name),
                    "phong, microfacet or blinn-brdf",
                )
            })
    }

    /// The coefficient this use needs: the paper's for `phong` and `microfacet`.
    pub fn normalization(self) -> Normalization {
        match self {
            Use::Phong | Use::Microfacet => Normalization::Paper,
            Use::BlinnBrdf => Normalization::BlinnBrdf,
        }
    }
}

impl std::str::FromStr for Use {
    type Err = Error;
    fn from_str(s: &str) -> Result<Use> {
        Use::from_name(s.trim())
    }
}

/// An albedo with an estimate of its absolute error (fields in the order of `furnace --json`'s
/// keys).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Albedo {
    /// The directional albedo.
    pub albedo: f64,
    /// An estimate (meant as a bound) of its absolute error.
    pub albedo_err: f64,
    /// Incidence angle, degrees.
    pub theta_i_deg: f64,
}

/// The white furnace of one material and use at several incidence angles: what `normfit
/// furnace` prints, computed once ([`furnace`]) and rendered by [`to_text`] or serde (fields in
/// the order of the JSON's keys).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Furnace {
    /// The level Q.
    #[serde(rename = "Q")]
    pub q: f64,
    /// The coefficient the lobe is normalized with.
    pub coef: f64,
    /// The degree k.
    pub k: f64,
    /// How the coefficient was obtained: `exact`, `paper` or `fit`.
    pub method: &'static str,
    /// The exponent n.
    pub n: f64,
    /// One albedo per incidence angle, in the order asked.
    pub rows: Vec<Albedo>,
    /// The use.
    #[serde(rename = "use", serialize_with = "use_name")]
    pub use_: Use,
    /// What the text names as the coefficient's source.
    #[serde(skip)]
    pub source: String,
}

fn use_name<S: serde::Serializer>(u: &Use, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(u.name())
}

/// The furnace of the material `m` used as `use_` with the coefficient `c`, at each incidence
/// angle in degrees.
pub fn furnace(m: Material, use_: Use, c: Coefficient, angles_deg: &[f64]) -> Result<Furnace> {
    let rows = angles_deg
        .iter()
        .map(|&deg| albedo(m.n, m.k, m.q, use_, c.coef, deg))
        .collect::<Result<Vec<_>>>()?;
    Ok(Furnace {
        q: m.q,
        coef: c.coef,
        k: m.k,
        method: c.method,
        n: m.n,
        rows,
        use_,
        source: c.source,
    })
}

/// The incidence angles the albedo is defined for: `0 <= theta_i < 90` degrees.
pub fn check_angle(deg: f64) -> Result<f64> {
    if (0.0..90.0).contains(&deg) {
        Ok(deg)
    } else {
        Err(Error::param(
            "angles",
            crate::io::fmt_f64(deg),
            "incidence angles 0 <= theta_i < 90 (degrees)",
        ))
    }
}

/// `integral_{|phi| < phi0} (a + b cos phi) d phi` and `... (a + b cos phi)^2 d phi` over the
/// azimuths where `a + b cos phi > t` (`b >= 0`).
fn azimuthal(a: f64, b: f64, t: f64) -> (f64, f64) {
    let full = |phi0: f64| {
        let (s, s2) = (phi0.sin(), (2.0 * phi0).sin());
        (
            2.0 * (a * phi0 + b * s),
            2.0 * (a * a * phi0 + 2.0 * a * b * s + b * b * (0.5 * phi0 + 0.25 * s2)),
        )
    };
    if b <= 0.0 {
        return if a > t { full(PI) } else { (0.0, 0.0) };
    }
    let c = (t - a) / b;
    if c <= -1.0 {
        full(PI)
    } else if c >= 1.0 {
        (0.0, 0.0)
    } else {
        full(c.acos())
    }
}

/// `integral_lo^hi f` over the pieces between `breaks`, by tanh-sinh: (value, error).
fn piecewise(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, breaks: &[f64]) -> (f64, f64) {
    let mut pts: Vec<f64> = vec![lo];
    pts.extend(breaks.iter().copied().filter(|&b| b > lo && b < hi));
    pts.push(hi);
    pts.sort_by(f64::total_cmp);
    let (mut v, mut e) = (0.0, 0.0);
    for w in pts.windows(2) {
        if w[1] - w[0] <= 0.0 {
            continue;
        }
        let est = tanh_sinh(|p| f(p.x), w[0], w[1], 1e-13, 16.0);
        v += est.value;
        e += est.err;
    }
    (v, e)
}

/// The directional albedo at `theta_i_deg` of the lobe of `(n, k, Q)` scaled by `coef`, used as
/// `use_` says.
pub fn albedo(n: f64, k: f64, q: f64, use_: Use, coef: f64, theta_i_deg: f64) -> Result<Albedo> {
    let lobe = Lobe::new(n, k, q)?;
    let ti = check_angle(theta_i_deg)?.to_radians();
    let (sin_i, cos_i) = ti.sin_cos();
    let f = |x: f64| lobe.eval(x);
    let (value, err) = match use_ {
        Use::Phong => {
            let top = lobe.gran().min(PI);
            let g = |alpha: f64| {
                let (sa, ca) = alpha.sin_cos();
                azimuthal(ca * cos_i, sa * sin_i, 0.0).0
            };
            piecewise(
                &|alpha| f(alpha) * g(alpha) * alpha.sin(),
                0.0,
                top,
                &[FRAC_PI_2 - ti, FRAC_PI_2 + ti],
            )
        }
        Use::Microfacet | Use::BlinnBrdf => {
            let top = lobe.gran().min(FRAC_PI_2);
            let blinn = use_ == Use::BlinnBrdf;
            let w = move |th: f64| {
                let (sh, ch) = th.sin_cos();
                let t = cos_i / (2.0 * ch);
                let (m1, m2) = azimuthal(cos_i * ch, sin_i * sh, t);
                if blinn {
                    8.0 * ch * m2 - 4.0 * cos_i * m1
                } else {
                    m1 / cos_i
                }
            };
            piecewise(
                &|th| f(th) * w(th) * th.sin(),
                0.0,
                top,
                &[FRAC_PI_4 - 0.5 * ti, FRAC_PI_4 + 0.5 * ti],
            )
        }
    };
    let albedo = coef * value;
    Ok(Albedo {
        theta_i_deg,
        albedo,
        albedo_err: coef.abs() * err + 16.0 * f64::EPSILON * albedo.abs(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integral::coef_for;

    #[test]
    fn the_furnace_report_has_one_row_per_angle_in_order_and_renders_the_commands_keys_and_rows() {
        let m = Material {
            n: 100.0,
            k: 2.0,
            q: 0.5,
        };
        let c = Coefficient {
            coef: coef_for(m.n, m.k, m.q, Normalization::Paper).unwrap().coef,
            method: "exact",
            source: "exact".into(),
        };
        let f = furnace(m, Use::Microfacet, c, &[60.0, 0.0]).unwrap();
        let degs: Vec<f64> = f.rows.iter().map(|r| r.theta_i_deg).collect();
        assert_eq!(degs, [60.0, 0.0]);
        assert!((f.rows[1].albedo - 1.0).abs() < 1e-9);
        let json = serde_json::to_string(&f).unwrap();
        assert!(json.starts_with(r#"{"Q":0.5,"coef":"#), "{json}");
        assert!(
            json.ends_with(r#""theta_i_deg":0.0}],"use":"microfacet"}"#),
            "{json}"
        );
        assert!(!json.contains("source"));
        let text = to_text(&f);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 4, "{text}");
        assert!(lines[0].ends_with("microfacet use, coef = 19.51590426476907 (exact)"));
        assert_eq!(lines[1], "theta_i_deg,albedo,albedo_err");
        assert!(lines[3].starts_with("0,1,") || lines[3].starts_with("0,0.99999"));
        // A bad angle is a typed error, not a row.
        let c = Coefficient {
            coef: 1.0,
            method: "exact",
            source: "exact".into(),
        };
        assert!(furnace(m, Use::Phong, c, &[0.0, 90.0]).is_err());
    }

    #[test]
    fn normal_incidence_gives_albedo_one_where_the_use_is_energy_correct() {
        for &(n, k, q) in &[(50.0, 3.0, 0.5), (200.0, 1.0, 0.1), (10.0, 2.5, 0.8)] {
            let c = coef_for(n, k, q, Normalization::Paper).unwrap().coef;
            let cb = coef_for(n, k, q, Normalization::BlinnBrdf).unwrap().coef;
            let p = albedo(n, k, q, Use::Phong, c, 0.0).unwrap();
            assert!((p.albedo - 1.0).abs() < 1e-10, "{p:?}");
            let b = albedo(n, k, q, Use::BlinnBrdf, cb, 0.0).unwrap();
            assert!((b.albedo - 1.0).abs() < 1e-10, "{b:?}");
            // The microfacet NDF: 1 when the lobe ends before 45 degrees.
            if Lobe::new(n, k, q).unwrap().gran() <= FRAC_PI_4 {
                let m = albedo(n, k, q, Use::Microfacet, c, 0.0).unwrap();
                assert!((m.albedo - 1.0).abs() < 1e-10, "{m:?}");
            }
        }
    }

    #[test]
    fn the_plain_brdf_with_the_papers_coefficient_creates_energy() {
        // The documented example: albedo 3.77 at normal incidence for n = 50, k = 3, Q = 0.5.
        let c = coef_for(50.0, 3.0, 0.5, Normalization::Paper).unwrap().coef;
        let b = albedo(50.0, 3.0, 0.5, Use::BlinnBrdf, c, 0.0).unwrap();
        assert!((b.albedo - 3.77).abs() < 0.01, "{b:?}");
    }

    #[test]
    fn a_wide_microfacet_lobe_loses_what_reflects_below_the_horizon() {
        let (n, k, q) = (1.0, 1.0, 0.5);
        let c = coef_for(n, k, q, Normalization::Paper).unwrap().coef;
        let m = albedo(n, k, q, Use::Microfacet, c, 0.0).unwrap();
        // n = k = 1: F = cos, coef = 3 / (2 pi); at normal incidence only theta_h < 45 degrees
        // reflects above the horizon: 2 pi coef integral_0^{pi/4} cos^2 sin = 1 - 2^{-3/2}.
        let exact = 1.0 - 0.5f64.powf(1.5);
        assert!((m.albedo - exact).abs() < 1e-12, "{m:?} vs {exact}");
    }

    #[test]
    fn bad_angles_and_uses_are_typed_errors() {
        assert!(albedo(50.0, 3.0, 0.5, Use::Phong, 1.0, 90.0).is_err());
        assert!(albedo(50.0, 3.0, 0.5, Use::Phong, 1.0, -1.0).is_err());
        assert!(Use::from_name("blinn").is_err());
    }
}
