//! Importance sampling of the normalized lobe: the exact sampler a renderer needs beside the
//! coefficient.
//!
//! The paper's coefficient is exactly the normalization of a sampling density. With
//! `F(t) = cos^k(a t)` (0 beyond `gran`) and `Int(T) = integral_0^T F(t) cos t sin t dt`,
//!
//! ```text
//! p(w) = coef F(theta) cos(theta)        (per solid angle, theta from the lobe's axis)
//! ```
//!
//! integrates to 1 over the cap `theta <= theta_max = min(gran, pi/2)`, its distribution in
//! `theta` is `C(theta) = Int(theta) / Int(theta_max)` and `phi` is uniform. The same density
//! serves every use ([`Use`]): for `phong` the axis is the mirror direction of the incoming
//! direction and the sample is the outgoing direction; for `microfacet` (and `blinn-brdf`) the
//! axis is the normal and the sample is the half vector `h`, whose outgoing direction
//! `o = reflect(i, h)` has the density [`reflected_pdf`] `= p(h) / (4 |i.h|)` (Walter et al.
//! 2007).
//!
//! `C` is computed in the lobe's own angle `u = a t` ([`crate::integral`]'s scaling, which
//! removes the stiffness of narrow lobes): `Int(theta) = J(a theta) / (2a)`,
//! `J(v) = integral_0^v cos^k(u) sin(2u/a) du`.
//!
//! * **Closed form** for integer `k <= 50`: [`crate::integral`]'s expansion with a variable upper
//!   limit, with its running rounding bound; used where that bound is below `1e-13` of `J(v)`
//!   (near `v = 0` the bound is pessimistic and the quadrature takes over).
//! * **Quadrature** otherwise: `[0, U]` is cut into panels whose masses are integrated once by
//!   tanh-sinh; a panel is split until 20-point Gauss-Legendre agrees with tanh-sinh on it to
//!   `1e-14` of its mass, so that a partial panel `[lo, v]` is one Gauss-Legendre sum. The last
//!   panel, where real `k` puts an algebraic singularity `(U - u)^k`, integrates the tail
//!   `[v, U]` by tanh-sinh instead (so `1 - C` keeps its digits there).
//!
//! [`Sampler::inverse_cdf`] inverts `C` by Newton's method, safeguarded by bisection inside a
//! bracket that starts as one panel: below the panel holding half the mass it solves
//! `J(v) = u J(U)` for `v`; from that panel on it solves `J(U) - J(v) = (1 - u) J(U)` for the
//! distance `d = U - v` to the end (`1 - u` is exact there, and the last panel's mass is
//! integrated in that distance), so the upper tail keeps its digits up to `u = 1 - 2^-53`. It
//! stops when a step or the bracket is within 2 ulps of the unknown. The two sides meet at a panel
//! boundary and pick their panels in order of `u`, so `theta` never decreases as `u` grows.
//! [`Sampler::sample`] computes the density from `d` where the end is near (a direction inside
//! the cap never gets density 0 because `theta` rounded to `theta_max`). Against an independent
//! mpmath inversion (`scripts/reference_extremes.py`, materials down to `k = 1e-9` and up to
//! `n = 1e9`, `u` from `1e-12` to `1 - 2^-53`) `theta` is within `1e-15 theta_max` of the root
//! and the density within `1e-14` of its value there (the tests check `1e-9` and `1e-6`; the
//! scipy inversion `scripts/reference_sampling.py` checks `1e-9` over 10^4 points).
//! `u <= 0` gives `theta = 0` and `u >= 1` gives `theta_max`, exactly.
use crate::error::{Error, Result};
use crate::furnace::Use;
use crate::integral::{self, Normalization, Scaled};
use crate::lobe::Lobe;
use crate::quadrature::tanh_sinh;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// The closed form is used where its rounding bound is below this fraction of `J(v)`.
const CLOSED_FORM_REL: f64 = 1e-13;
/// Initial panels over `[0, U]`.
const PANELS: usize = 16;
/// Splits of a panel at most (a panel then keeps tanh-sinh).
const MAX_SPLITS: u32 = 12;
/// Gauss-Legendre points per partial panel.
const GAUSS_POINTS: usize = 20;
/// Newton iterations at most (each failed step bisects, so the bracket shrinks anyway).
const MAX_ITERATIONS: usize = 200;

/// One sample of the lobe: the direction in the lobe's frame (`z` along the axis) and its
/// density per solid angle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Polar angle from the axis, radians.
    pub theta: f64,
    /// Azimuth, radians: `2 pi u2`.
    pub phi: f64,
    /// `(sin theta cos phi, sin theta sin phi, cos theta)`.
    pub dir: [f64; 3],
    /// The density per solid angle at `dir`: `coef F(theta) cos(theta)`.
    pub pdf: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Method {
    /// A partial panel `[lo, v]` by Gauss-Legendre.
    Gauss,
    /// A partial panel `[lo, v]` by tanh-sinh (where Gauss-Legendre did not settle).
    TanhSinh,
    /// The last panel: the tail `[v, U]` by tanh-sinh.
    Tail,
}

#[derive(Debug, Clone, Copy)]
struct Panel {
    lo: f64,
    hi: f64,
    /// `U - lo`, without cancellation.
    lo_to_upper: f64,
    /// `J(lo)`.
    before: f64,
    /// `J(hi) - J(lo)`.
    mass: f64,
    /// `J(U) - J(hi)`: the masses of the panels after it, summed from the end (so it keeps its
    /// digits where it is small).
    after: f64,
    method: Method,
}

/// The exact sampler of one material's lobe, for one use.
#[derive(Debug, Clone)]
pub struct Sampler {
    lobe: Lobe,
    use_: Use,
    scaled: Scaled,
    theta_max: f64,
    coef: f64,
    /// `J(U)`: the panels' masses summed.
    total: f64,
    /// `J(U)` by the closed form, where it holds.
    closed_total: Option<f64>,
    panels: Vec<Panel>,
    /// The panel holding half the mass: from it on, `u` is inverted from the upper end.
    mid: usize,
}

/// 20-point Gauss-Legendre nodes and weights on `[-1, 1]`.
fn gauss() -> &'static ([f64; GAUSS_POINTS], [f64; GAUSS_POINTS]) {
    static GL: OnceLock<([f64; GAUSS_POINTS], [f64; GAUSS_POINTS])> = OnceLock::new();
    GL.get_or_init(|| {
        let n = GAUSS_POINTS;
        let (mut x, mut w) = ([0.0; GAUSS_POINTS], [0.0; GAUSS_POINTS]);
        for i in 0..n {
            // Newton on P_n from Tricomi's initial guess.
            let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, z);
                for j in 2..=n {
                    let j = j as f64;
                    let p2 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
                let dz = p1 / dp;
                z -= dz;
                if dz.abs() < 1e-17 {
                    break;
                }
            }
            x[i] = z;
            w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        }
        (x, w)
    })
}

impl Sampler {
    /// The sampler of `(n, k, Q)` for `use_`; a typed error names any parameter normfit does
    /// not accept (`n > 0`, `k > 0`, `0 < Q < 1`, a representable coefficient).
    pub fn new(n: f64, k: f64, q: f64, use_: Use) -> Result<Sampler> {
        let lobe = Lobe::new(n, k, q)?;
        let coef = integral::coef_for(n, k, q, Normalization::Paper)?.coef;
        let mut s = Sampler::of_lobe(lobe, use_)?;
        s.coef = coef;
        Ok(s)
    }

    fn of_lobe(lobe: Lobe, use_: Use) -> Result<Sampler> {
        let scaled = Scaled::new(&lobe, Normalization::Paper);
        let closed_total = scaled
            .closed_form_to(scaled.upper)
            .filter(|&(j, e)| j > 0.0 && e <= CLOSED_FORM_REL * j)
            .map(|(j, _)| j);
        let mut s = Sampler {
            lobe,
            use_,
            theta_max: lobe.upper(),
            coef: f64::NAN,
            total: 0.0,
            closed_total,
            scaled,
            panels: Vec::new(),
            mid: 0,
        };
        s.build_panels();
        // coef = 1 / (2 pi Int), Int = J(U) / (2a).
        s.coef = lobe.a / (PI * s.closed_total.unwrap_or(s.total));
        if !(s.total.is_finite() && s.total > 0.0 && s.coef.is_finite()) {
            return Err(Error::param(
                "n",
                crate::io::fmt_f64(lobe.n),
                "a material whose lobe has a finite, positive mass",
            ));
        }
        Ok(s)
    }

    /// `integral_lo^hi` of the scaled density by tanh-sinh, `lo_to_upper = U - lo`.
    fn tanh_sinh_mass(&self, lo: f64, hi: f64, lo_to_upper: f64) -> f64 {
        let hi_to_upper = lo_to_upper - (hi - lo);
        tanh_sinh(
            |p| {
                self.scaled
                    .density(lo + p.from_lo, hi_to_upper.max(0.0) + p.from_hi)
            },
            lo,
            hi,
            1e-15,
            48.0,
        )
        .value
    }

    /// `J(U) - J(U - d)` by tanh-sinh in the distance `x = U - u` from the end, `x` in
    /// `[0, d]`: the integrand sees `U - u` as the node's own distance to 0, never as a difference
    /// of two nearly equal angles, so the mass keeps its digits however small `d` is (where real
    /// `k` makes the density `(U - u)^k`).
    fn end_mass(&self, d: f64) -> f64 {
        let up = self.scaled.upper;
        tanh_sinh(
            |p| self.scaled.density(up - p.from_lo, p.from_lo),
            0.0,
            d,
            1e-15,
            48.0,
        )
        .value
    }

    /// `integral_lo^v` of the scaled density by Gauss-Legendre.
    fn gauss_mass(&self, lo: f64, v: f64, lo_to_upper: f64) -> f64 {
        let (x, w) = gauss();
        let half = 0.5 * (v - lo);
        let mut sum = 0.0;
        for i in 0..GAUSS_POINTS {
            let d = half * (1.0 + x[i]);
            sum += w[i] * self.scaled.density(lo + d, lo_to_upper - d);
        }
        sum * half
    }

    fn build_panels(&mut self) {
        let up = self.scaled.upper;
        let mut panels = Vec::new();
        // Reference scale for the agreement test: J(U) by one tanh-sinh pass.
        let scale = self.tanh_sinh_mass(0.0, up, up).abs();
        let mut stack: Vec<(f64, f64, f64, u32)> = (0..PANELS)
            .rev()
            .map(|j| {
                let (t0, t1) = (j as f64 / PANELS as f64, (j + 1) as f64 / PANELS as f64);
                (up * t0, up * t1, up * (1.0 - t0), 0)
            })
            .collect();
        while let Some((lo, hi, lo_to_upper, depth)) = stack.pop() {
            let last = hi >= up;
            let ts = self.tanh_sinh_mass(lo, hi, lo_to_upper);
            let method = if last {
                Method::Tail
            } else {
                let gl = self.gauss_mass(lo, hi, lo_to_upper);
                if (gl - ts).abs() <= 1e-14 * ts.abs() + 1e-17 * scale {
                    Method::Gauss
                } else if depth < MAX_SPLITS {
                    let mid = 0.5 * (lo + hi);
                    stack.push((mid, hi, lo_to_upper - (mid - lo), depth + 1));
                    stack.push((lo, mid, lo_to_upper, depth + 1));
                    continue;
                } else {
                    Method::TanhSinh
                }
            };
            panels.push(Panel {
                lo,
                hi,
                lo_to_upper,
                before: 0.0,
                mass: ts,
                after: 0.0,
                method,
            });
        }
        let mut before = 0.0;
        for p in &mut panels {
            p.before = before;
            before += p.mass;
        }
        let mut after = 0.0;
        for p in panels.iter_mut().rev() {
            p.after = after;
            after += p.mass;
        }
        self.total = before;
        self.mid = panels
            .partition_point(|p| p.before + p.mass <= 0.5 * before)
            .min(panels.len().saturating_sub(1));
        self.panels = panels;
    }

    /// The material's lobe.
    pub fn lobe(&self) -> &Lobe {
        &self.lobe
    }

    /// The use it samples for.
    pub fn use_(&self) -> Use {
        self.use_
    }

    /// Whether the sample is the half vector (`microfacet`, `blinn-brdf`) rather than the
    /// outgoing direction (`phong`).
    pub fn half_vector(&self) -> bool {
        self.use_ != Use::Phong
    }

    /// `theta_max = min(gran, pi/2)`: where the lobe (or the horizon) ends.
    pub fn theta_max(&self) -> f64 {
        self.theta_max
    }

    /// The density's normalization: the paper's exact coefficient `1 / (2 pi Int)`.
    pub fn coef(&self) -> f64 {
        self.coef
    }

    /// The normalized lobe `coef F(theta)` at `cos_theta` (0 outside the cap).
    pub fn eval(&self, cos_theta: f64) -> f64 {
        self.eval_theta(theta_of(cos_theta))
    }

    /// The normalized lobe `coef F(theta)` (0 outside the cap `0 <= theta <= theta_max`).
    pub fn eval_theta(&self, theta: f64) -> f64 {
        if (0.0..=self.theta_max).contains(&theta) {
            self.coef * self.lobe.eval(theta)
        } else {
            0.0
        }
    }

    /// The density per solid angle at `cos_theta`: `coef F(theta) cos(theta)` inside the cap,
    /// 0 outside it.
    pub fn pdf(&self, cos_theta: f64) -> f64 {
        if cos_theta.is_nan() {
            return f64::NAN;
        }
        let c = cos_theta.min(1.0);
        self.eval_theta(theta_of(c)) * c.max(0.0)
    }

    /// [`Sampler::pdf`] from the polar angle (more accurate than from its cosine for narrow
    /// lobes).
    pub fn pdf_theta(&self, theta: f64) -> f64 {
        self.eval_theta(theta) * theta.cos().max(0.0)
    }

    /// `J(v)` from the panels.
    fn j_panels(&self, v: f64) -> f64 {
        let i = self.panels.partition_point(|p| p.hi <= v);
        let Some(p) = self.panels.get(i) else {
            return self.total;
        };
        match p.method {
            Method::Gauss => p.before + self.gauss_mass(p.lo, v, p.lo_to_upper),
            Method::TanhSinh => p.before + self.tanh_sinh_mass(p.lo, v, p.lo_to_upper),
            Method::Tail => {
                let to_upper = p.lo_to_upper - (v - p.lo);
                let tail = self.tanh_sinh_mass(v, self.scaled.upper, to_upper.max(0.0));
                self.total - tail
            }
        }
    }

    /// `J(U) - J(v)` from the panels, given `to_upper = U - v`: the panels after `v`'s own
    /// summed from the end, and the rest of its own integrated from `v` (never a difference of
    /// two large masses, so `1 - C` keeps its digits as `C -> 1`).
    fn tail_panels(&self, v: f64, to_upper: f64) -> f64 {
        let i = self.panels.partition_point(|p| p.hi <= v);
        let Some(p) = self.panels.get(i) else {
            return 0.0;
        };
        let hi = p.hi.min(self.scaled.upper);
        let rest = match p.method {
            Method::Gauss => self.gauss_mass(v, hi, to_upper),
            Method::TanhSinh => self.tanh_sinh_mass(v, hi, to_upper),
            Method::Tail => self.end_mass(to_upper),
        };
        p.after + rest
    }

    /// `C(v)` in the scaled angle.
    fn cdf_v(&self, v: f64) -> f64 {
        if v.is_nan() || v <= 0.0 {
            return 0.0;
        }
        if v >= self.scaled.upper {
            return 1.0;
        }
        if let (Some(t), Some((j, e))) = (self.closed_total, self.scaled.closed_form_to(v))
            && j > 0.0
            && e <= CLOSED_FORM_REL * j
        {
            return (j / t).min(1.0);
        }
        (self.j_panels(v) / self.total).clamp(0.0, 1.0)
    }

    /// `C(theta) = Int(theta) / Int(theta_max)`: 0 at and below 0, 1 at and beyond
    /// `theta_max`.
    pub fn cdf(&self, theta: f64) -> f64 {
        if theta >= self.theta_max {
            return 1.0;
        }
        self.cdf_v(self.lobe.a * theta)
    }

    /// The `theta` with `C(theta) = u` (see the module documentation for the tolerance);
    /// `u <= 0` gives 0 and `u >= 1` gives `theta_max` exactly; NaN gives NaN.
    pub fn inverse_cdf(&self, u: f64) -> f64 {
        self.invert(u).theta
    }

    /// The root of `C = u` as `theta`, its scaled angle `v = a theta` and `U - v` (each
    /// accurate to a few ulps of itself). Below the panel holding half the mass it solves
    /// `J(v) = u J(U)`; from that panel on it solves `J(U) - J(v) = (1 - u) J(U)` for the
    /// distance `d = U - v` (`1 - u` is exact there), so near the end `d` keeps its digits where
    /// `theta` rounds to `theta_max`. Each side brackets the root inside one panel, the panels
    /// are picked in order of `u` and the two sides meet at a panel boundary, so `theta` never
    /// decreases as `u` grows.
    fn invert(&self, u: f64) -> Root {
        let up = self.scaled.upper;
        if u.is_nan() {
            return Root::nan();
        }
        if u <= 0.0 {
            return Root {
                theta: 0.0,
                v: 0.0,
                to_upper: up,
            };
        }
        if u >= 1.0 {
            return Root {
                theta: self.theta_max,
                v: up,
                to_upper: 0.0,
            };
        }
        let from_top = self
            .panels
            .get(self.mid)
            .is_some_and(|p| u * self.total >= p.before);
        let density_scale = 1.0 / self.closed_total.unwrap_or(self.total);
        // Newton in the unknown x (v from below, d = U - v from above; g increases with x
        // either way), safeguarded by bisection.
        let newton = |mut lo: f64, mut hi: f64, mut x: f64, g: &dyn Fn(f64) -> f64, top: bool| {
            for _ in 0..MAX_ITERATIONS {
                let gx = g(x);
                if gx == 0.0 {
                    break;
                }
                if gx > 0.0 {
                    hi = x;
                } else {
                    lo = x;
                }
                let (v, d) = if top { (up - x, x) } else { (x, up - x) };
                let slope = self.scaled.density(v, d) * density_scale;
                let mut next = x - gx / slope;
                if !(next > lo && next < hi) {
                    next = 0.5 * (lo + hi);
                }
                let done = (next - x).abs() <= 2.0 * f64::EPSILON * next.abs()
                    || hi - lo <= 2.0 * f64::EPSILON * hi;
                x = next;
                if done {
                    break;
                }
            }
            x
        };
        if !from_top {
            let target = u * self.total;
            let i = self
                .panels
                .partition_point(|p| p.before + p.mass <= target)
                .min(self.mid.saturating_sub(1));
            let (lo, hi, v0) = match self.panels.get(i) {
                Some(p) => {
                    let t = ((target - p.before) / p.mass).clamp(0.0, 1.0);
                    (p.lo, p.hi.min(up), p.lo + t * (p.hi - p.lo))
                }
                None => (0.0, up, 0.5 * up),
            };
            let v = newton(lo, hi, v0, &|v| self.cdf_v(v) - u, false);
            return Root {
                theta: (v / self.lobe.a).clamp(0.0, self.theta_max),
                v,
                to_upper: up - v,
            };
        }
        let w = 1.0 - u;
        let target = w * self.total;
        // The last panel (from the end) whose tail reaches the mass w J(U), at or after `mid`.
        let i = self
            .panels
            .iter()
            .rposition(|p| p.after + p.mass >= target)
            .unwrap_or(0)
            .max(self.mid);
        let (dlo, dhi, d0) = match self.panels.get(i) {
            Some(p) => {
                let hi_to_upper = (p.lo_to_upper - (p.hi - p.lo)).max(0.0);
                let t = ((target - p.after) / p.mass).clamp(0.0, 1.0);
                (
                    hi_to_upper,
                    p.lo_to_upper,
                    hi_to_upper + t * (p.lo_to_upper - hi_to_upper),
                )
            }
            None => (0.0, up, 0.5 * up),
        };
        let tail = |d: f64| self.tail_panels(up - d, d) / self.total - w;
        let d = newton(dlo, dhi, d0, &tail, true);
        let v = up - d;
        Root {
            theta: (v / self.lobe.a).clamp(0.0, self.theta_max),
            v,
            to_upper: d,
        }
    }

    /// The density per solid angle at a root of the inverse: `coef F(theta) cos(theta)` with
    /// `F` and `cos(theta)` from the distance to the end where that is small, so a direction
    /// the sampler returns inside the cap never gets density 0 from the rounding of `theta`.
    fn pdf_at(&self, r: &Root) -> f64 {
        if r.theta.is_nan() {
            return f64::NAN;
        }
        if r.to_upper <= 0.0 || r.v <= 0.0 && r.theta > 0.0 {
            return self.pdf_theta(r.theta);
        }
        let f = (self.lobe.k * self.scaled.ln_cos(r.v, r.to_upper)).exp();
        let cos_theta = if self.scaled.clipped() {
            // theta_max = pi / 2 = U / a: cos(theta) = sin((U - v) / a).
            (r.to_upper / self.lobe.a).sin()
        } else {
            r.theta.cos()
        };
        self.coef * f * cos_theta.max(0.0)
    }

    /// A sample from `(u1, u2)` in `[0, 1]^2` (values outside are clamped): `theta` by
    /// [`Sampler::inverse_cdf`]`(u1)`, `phi = 2 pi u2`, and the density there.
    pub fn sample(&self, u1: f64, u2: f64) -> Sample {
        let root = self.invert(clamp01(u1));
        let theta = root.theta;
        let phi = 2.0 * PI * clamp01(u2);
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        Sample {
            theta,
            phi,
            dir: [st * cp, st * sp, ct],
            pdf: self.pdf_at(&root),
        }
    }
}

/// A root of the inverse CDF: `theta`, `v = a theta` and `U - v`.
#[derive(Debug, Clone, Copy)]
struct Root {
    theta: f64,
    v: f64,
    to_upper: f64,
}

impl Root {
    fn nan() -> Root {
        Root {
            theta: f64::NAN,
            v: f64::NAN,
            to_upper: f64::NAN,
        }
    }
}

/// `u` clamped into `[0, 1]` (NaN stays NaN).
fn clamp01(u: f64) -> f64 {
    if u.is_nan() { u } else { u.clamp(0.0, 1.0) }
}

/// `theta = arccos(c)`, with `c` clamped into `[-1, 1]`.
fn theta_of(cos_theta: f64) -> f64 {
    cos_theta.clamp(-1.0, 1.0).acos()
}

/// The density per solid angle of the reflected direction `o = reflect(i, h)` when the half
/// vector `h` has density `pdf_h`: `pdf_h / (4 |i.h|)` (0 where `i.h = 0`).
pub fn reflected_pdf(pdf_h: f64, i_dot_h: f64) -> f64 {
    let d = 4.0 * i_dot_h.abs();
    if d > 0.0 { pdf_h / d } else { 0.0 }
}

/// Checks a random number `name` (`u1`, `u2`): `0 <= u <= 1`.
pub fn check_unit(name: &str, u: f64) -> Result<f64> {
    if (0.0..=1.0).contains(&u) {
        Ok(u)
    } else {
        Err(Error::param(name, crate::io::fmt_f64(u), "0 <= u <= 1"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integral::Method as IntMethod;
    use std::f64::consts::FRAC_PI_2;

    fn stiff() -> Vec<(f64, f64, f64)> {
        vec![
            (50.0, 3.0, 0.5),
            (1000.0, 3.0, 0.9),
            (50.0, 2.5, 0.5),
            (2.0, 4.0, 0.3),
            (1.0, 1.0, 0.5),
            (1e6, 0.5, 1.0 - 1e-9),
            (1e6, 3.0, 0.5),
            (3.0, 3.0, 0.4),
            (0.01, 20.0, 1e-6),
            (200.0, 0.5, 0.2),
            (500.0, 40.0, 0.1),
            (5.0, 1e3, 0.5),
        ]
    }

    #[test]
    fn the_cdf_ends_at_one_and_its_total_is_the_integral() {
        for (n, k, q) in stiff() {
            let s = Sampler::new(n, k, q, Use::Phong).unwrap();
            assert_eq!(s.cdf(0.0), 0.0);
            assert_eq!(s.cdf(s.theta_max()), 1.0);
            // J(U) / (2a) is the paper's Int.
            let int = integral::int(n, k, q).unwrap().value;
            let ours = s.total / (2.0 * s.lobe.a);
            assert!(
                (ours / int - 1.0).abs() < 1e-12,
                "{n} {k} {q}: {ours} {int}"
            );
        }
    }

    #[test]
    fn closed_form_and_quadrature_cdfs_agree() {
        for &(n, k, q) in &[
            (50.0, 3.0, 0.5),
            (1000.0, 5.0, 0.9),
            (2.0, 4.0, 0.3),
            (1.0, 1.0, 0.5),
        ] {
            let s = Sampler::new(n, k, q, Use::Phong).unwrap();
            assert!(s.closed_total.is_some());
            assert!(
                integral::int_with(n, k, q, IntMethod::ClosedForm)
                    .unwrap()
                    .is_some()
            );
            for i in 1..200 {
                let v = s.scaled.upper * i as f64 / 200.0;
                let panels = s.j_panels(v) / s.total;
                let cf = s.cdf_v(v);
                assert!(
                    (panels - cf).abs() < 1e-13,
                    "{n} {k} {q} v={v}: {panels} {cf}"
                );
            }
        }
    }

    #[test]
    fn the_inverse_is_exact_at_the_ends_and_inverts_the_cdf() {
        for (n, k, q) in stiff() {
            let s = Sampler::new(n, k, q, Use::Microfacet).unwrap();
            assert_eq!(s.inverse_cdf(0.0), 0.0);
            assert_eq!(s.inverse_cdf(1.0), s.theta_max());
            for i in 1..100 {
                let u = i as f64 / 100.0;
                let t = s.inverse_cdf(u);
                assert!(
                    t.is_finite() && t > 0.0 && t < s.theta_max(),
                    "{n} {k} {q} {u}: {t}"
                );
                assert!(
                    (s.cdf(t) - u).abs() < 1e-12,
                    "{n} {k} {q} {u}: {}",
                    s.cdf(t)
                );
            }
            for u in [1e-300, 1e-12, 1.0 - 1e-12, 1.0 - f64::EPSILON] {
                let t = s.inverse_cdf(u);
                assert!(
                    t.is_finite() && (0.0..=s.theta_max()).contains(&t),
                    "{u}: {t}"
                );
            }
        }
    }

    #[test]
    fn the_pdf_integrates_to_one_and_is_the_cdfs_derivative() {
        for (n, k, q) in stiff() {
            let s = Sampler::new(n, k, q, Use::Phong).unwrap();
            let tm = s.theta_max();
            // integral of pdf over the cap = 2 pi integral pdf(theta) sin(theta) d theta.
            let total =
                tanh_sinh(|p| s.pdf_theta(p.x) * p.x.sin(), 0.0, tm, 1e-14, 64.0).value * 2.0 * PI;
            assert!((total - 1.0).abs() < 1e-10, "{n} {k} {q}: {total}");
            for i in 1..20 {
                let t = tm * i as f64 / 20.0;
                let h = 1e-6 * tm;
                let d = (s.cdf(t + h) - s.cdf(t - h)) / (2.0 * h);
                let want = 2.0 * PI * s.pdf_theta(t) * t.sin();
                assert!(
                    (d - want).abs() <= 1e-5 * want.abs() + 1e-9 / tm,
                    "{n} {k} {q} t={t}: {d} {want}"
                );
            }
        }
    }

    #[test]
    fn samples_are_unit_directions_with_their_density() {
        let s = Sampler::new(50.0, 3.0, 0.5, Use::Phong).unwrap();
        let x = s.sample(0.3, 0.25);
        let norm = x.dir.iter().map(|c| c * c).sum::<f64>();
        assert!((norm - 1.0).abs() < 1e-15);
        assert!((x.phi - FRAC_PI_2).abs() < 1e-15);
        assert!((x.pdf - s.pdf(x.dir[2])).abs() < 1e-9 * x.pdf);
        assert_eq!(s.sample(1.5, -1.0).theta, s.theta_max());
        assert_eq!(reflected_pdf(2.0, -0.5), 1.0);
        assert_eq!(reflected_pdf(2.0, 0.0), 0.0);
    }
}
