//! `codegen --sampling`: importance samplers of a scene's lobes, for each material and only for
//! the uses its materials have.
//!
//! A generated sampler draws from a **piecewise-linear density** in the solid-angle variable
//! `z = (1 - cos theta) / (1 - cos theta_max)` (uniform in `z` is uniform over the lobe's cap),
//! on equal pieces ([`PIECES`] for a textured material; for a fixed one up to 512 until the
//! density is within [`TARGET_TV`] of the lobe's) whose knots hold the exact lobe density `F(theta) cos(theta)`,
//! normalized by the trapezoid rule. Sampling inverts that piecewise-quadratic CDF exactly
//! (a binary search over the knots, then the stable root of one quadratic), so **the pdf a
//! function returns is the density of the directions it returns**, by construction: an
//! importance sampler, unbiased for any estimator, whose only approximation is how closely the
//! piecewise-linear density follows the lobe. Each function's comment states that (the total
//! variation distance and the largest relative difference from the exact density), and for
//! WGSL and GLSL the f32 arithmetic's difference from f64.
//!
//! Fixed materials get one table. A textured material's lobe depends on its parameters only
//! through `k` and `s = 1 / a^2`: its tables are rows on a grid over `s` (and over `k` when `k`
//! is a range), and the density at a pixel is the bilinear mixture of the four (or two)
//! neighbouring rows, sampled by picking a row with the mixture's weights (the first random
//! number rescaled), so again exactly the density returned. Rows are added until the mixture's
//! measured distance from the exact density stops improving or the tables reach 31 rows (2015
//! numbers: WGSL's array constructors take at most 2047).
//!
//! The functions are [`super::kernel`] kernels: printed in Rust (f64), WGSL and GLSL (f32), and
//! run here in f32 and f64 for the measured figures and the chi-square tests.

use super::kernel::{Cmp, E, Kernel, Ret, Table, Ty, Un, b::*};
use super::scene::{ParamValue, SceneMaterial};
use super::shader::Lang;
use crate::error::{Error, Result};
use crate::furnace::Use;
use crate::io::fmt_f64;
use crate::lobe::Lobe;
use crate::material::Material;
use crate::sampling::Sampler;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt::Write as _;

mod kernels;
mod table;

use kernels::*;
use table::*;
pub use table::{PIECES, TARGET_TV};

/// A material's sampler: its tables and kernels.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialSampler {
    /// The material's identifier.
    pub ident: String,
    /// Its use.
    pub use_: Use,
    /// The tables (CDF, then density), rows one after another.
    pub(crate) tables: Vec<Table>,
    /// `<name>_sample(..., u1, u2) -> (direction, pdf)`.
    pub(crate) sample: Kernel,
    /// `<name>_pdf(..., cos_theta) -> pdf`.
    pub(crate) pdf: Kernel,
    /// What the doc comments state.
    pub figures: SamplerFigures,
    /// The material's parameter ranges, in words.
    pub over: String,
    layout: Layout,
}

/// The measured figures of a sampler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplerFigures {
    /// Pieces of each row.
    pub pieces: usize,
    /// Rows of its tables.
    pub rows: usize,
    /// Largest total variation distance (half the L1 distance) from the exact density.
    pub tv: f64,
    /// Largest relative difference from the exact density where that is at least 1% of its
    /// peak.
    pub max_rel: f64,
    /// Material points measured (1 for a fixed material).
    pub points: usize,
}

/// How far the f32 functions are from the f64 ones: 99.9th percentiles over random samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F32Error {
    /// The pdf `_sample` returns (relative, where at least 1% of its peak).
    pub sample_pdf: f64,
    /// The direction's components.
    pub direction: f64,
    /// `_pdf(cos_theta)` at the f64 sample's `cos(theta)`, rounded to f32 (relative): large
    /// where the lobe is only a few f32 ulps of `cos(theta)` wide.
    pub pdf_at_cos: f64,
}

/// The exact density per solid angle of the material point at `cos_theta`.
fn exact_pdf(s: &Sampler, cos_theta: f64) -> f64 {
    s.pdf(cos_theta)
}

/// The distances of the kernel's density from the exact one at a material point: (total
/// variation, largest relative difference where the exact density is >= 1% of its peak).
///
/// Both are measured where they are largest: on `count` equally spaced points of `z`, a
/// multiple of the pieces so that the knots are among them (a convex lobe's largest relative
/// difference is at a knot, where the trapezoid normalization shows; elsewhere it is
/// mid-piece), the total variation by the trapezoid rule over them; then the relative
/// difference is maximized around the largest of those points (golden section between their
/// neighbours) and at the ends of the region where the density is >= 1% of its peak
/// (bisection), where a lobe of `k < 1` falls to 0 faster than a linear piece.
fn distance(
    pdf: &Kernel,
    tables: &[Table],
    args: &[f64],
    exact: &Sampler,
    count: usize,
) -> (f64, f64) {
    let c = cap(exact.lobe());
    let floor = 0.01 * exact_pdf(exact, 1.0);
    let mut a = args.to_vec();
    a.push(0.0);
    let last = args.len();
    let mut at = |z: f64| {
        let ct = 1.0 - z * c;
        a[last] = ct;
        (pdf.run::<f64>(tables, &a)[0], exact_pdf(exact, ct))
    };
    let rel = |(got, want): (f64, f64)| (want >= floor).then(|| ((got - want) / want).abs());
    let z_of = |i: usize| i as f64 / count as f64;
    let vals: Vec<(f64, f64)> = (0..=count).map(|i| at(z_of(i))).collect();
    let diff = |v: &(f64, f64)| (v.0 - v.1).abs();
    let tv = vals
        .windows(2)
        .map(|w| diff(&w[0]) + diff(&w[1]))
        .sum::<f64>()
        * 0.5
        * (2.0 * PI * c / count as f64);
    let rels: Vec<Option<f64>> = vals.iter().map(|&v| rel(v)).collect();
    let mut best = rels.iter().flatten().fold(0.0f64, |m, &r| m.max(r));
    // The largest points' neighbourhoods.
    let mut peaks: Vec<(f64, usize)> = (0..=count)
        .filter_map(|i| rels[i].map(|r| (r, i)))
        .filter(|&(r, i)| {
            let left = i.checked_sub(1).and_then(|j| rels[j]).unwrap_or(0.0);
            let right = rels.get(i + 1).copied().flatten().unwrap_or(0.0);
            r >= left && r >= right
        })
        .collect();
    peaks.sort_by(|x, y| y.0.total_cmp(&x.0));
    for &(_, i) in peaks.iter().take(REFINED_PEAKS) {
        let (mut lo, mut hi) = (z_of(i.saturating_sub(1)), z_of((i + 1).min(count)));
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            let (r1, r2) = (rel(at(x1)).unwrap_or(0.0), rel(at(x2)).unwrap_or(0.0));
            best = best.max(r1).max(r2);
            if r1 >= r2 {
                hi = x2;
            } else {
                lo = x1;
            }
        }
    }
    // The ends of the region >= 1% of the peak, between grid points on either side of one.
    for i in 0..count {
        let (inside, outside) = match (rels[i].is_some(), rels[i + 1].is_some()) {
            (true, false) => (z_of(i), z_of(i + 1)),
            (false, true) => (z_of(i + 1), z_of(i)),
            _ => continue,
        };
        let (mut lo, mut hi) = (inside, outside);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            match rel(at(mid)) {
                Some(r) => {
                    best = best.max(r);
                    lo = mid;
                }
                None => hi = mid,
            }
        }
    }
    (0.5 * tv, best)
}

/// The material's arguments at a point (its ranges, in order).
fn point_args(m: &SceneMaterial, p: Material) -> Vec<f64> {
    [(m.n, p.n), (m.k, p.k), (m.q, p.q)]
        .into_iter()
        .filter(|(p, _)| p.fixed().is_none())
        .map(|(_, v)| v)
        .collect()
}

/// Measures a layout over the material's points on `count` points of `z` each: (largest TV,
/// largest relative difference, the tables, the pdf kernel).
fn measure(
    m: &SceneMaterial,
    layout: Layout,
    points: &[Material],
    count: usize,
) -> Result<(f64, f64, Vec<Table>, Kernel)> {
    let tables = tables_for(m, layout)?;
    let pdf = pdf_kernel(m, layout);
    // The points in parallel: their largest figures do not depend on the order.
    let each = points
        .par_iter()
        .map(|&p| {
            let exact = Sampler::new(p.n, p.k, p.q, m.use_)?;
            Ok(distance(&pdf, &tables, &point_args(m, p), &exact, count))
        })
        .collect::<Result<Vec<(f64, f64)>>>()?;
    let (tv, rel) = each
        .into_iter()
        .fold((0.0f64, 0.0f64), |(tv, rel), (t, r)| {
            (tv.max(t), rel.max(r))
        });
    Ok((tv, rel, tables, pdf))
}

/// The smallest `1 - cos(theta_max)` a generated sampler serves: its `_pdf` takes
/// `cos(theta)`, whose f64 rounding (1.1e-16) moves a direction within the lobe by that over
/// `1 - cos(theta_max)`; at 1e-9 the `_pdf` of a returned direction is the pdf returned with it
/// to 1e-6 (measured), narrower lobes (`n` above about 1e9 at `k = 3`, `Q = 0.5`) are refused.
pub const MIN_CAP: f64 = 1e-9;

/// A typed error where the lobe of `(n, k, q)` is narrower than [`MIN_CAP`].
fn check_cap(n: f64, k: f64, q: f64) -> Result<()> {
    let theta_max = Lobe::new(n, k, q)?.upper();
    let cap = 2.0 * (0.5 * theta_max).sin().powi(2);
    if cap >= MIN_CAP {
        return Ok(());
    }
    Err(Error::data(
        "codegen",
        format!(
            "at n = {}, k = {}, Q = {} its lobe is too narrow for a sampler whose pdf takes \
             cos(theta): 1 - cos(theta_max) = {cap:.2e}, allowed at least {MIN_CAP:e} (a \
             smaller n, or the library's exact sampler, normfit::sampling::Sampler)",
            fmt_f64(n),
            fmt_f64(k),
            fmt_f64(q)
        ),
    ))
}

impl MaterialSampler {
    /// The sampler of a scene material (a typed error where its lobe has no mass to sample).
    pub fn new(m: &SceneMaterial) -> Result<MaterialSampler> {
        let textured = m.textured();
        let corners = m.corners();
        for c in &corners {
            check_cap(c.n, c.k, c.q)?;
        }
        // A textured material is measured at random points and its ranges' corners, where the
        // mixture of rows and the lobe's shape are at their extremes (the stated figures are the
        // largest over all of them); a fixed one at its one point.
        let mut points = corners;
        if textured {
            points.extend(m.random_points(MATERIAL_POINTS, 21));
        }
        // The s range over the material's corners and points.
        let (mut s_lo, mut s_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &points {
            let s = s_of(p.n, p.k, p.q)?;
            s_lo = s_lo.min(s);
            s_hi = s_hi.max(s);
        }
        let k_range = match m.k {
            ParamValue::Range(lo, hi) if hi > lo => Some((lo, hi)),
            _ => None,
        };
        let s_range = (textured && s_hi > s_lo).then_some((s_lo, s_hi));
        let axes = |kc: usize, sc: usize, pieces: usize| Layout {
            pieces,
            k_axis: k_range.map(|(lo, hi)| Axis { lo, hi, count: kc }),
            s_axis: s_range.map(|(lo, hi)| Axis { lo, hi, count: sc }),
        };
        let mut layout = axes(2, 2, PIECES);
        let mut best = measure(m, layout, &points, search_points(layout.pieces))?;
        if textured {
            // Rows are added along the axis that helps more, while the distance from the exact
            // density is above the target and the tables stay within their budget.
            while best.0 > TARGET_TV {
                let (kc, sc) = (
                    layout.k_axis.map_or(2, |a| a.count),
                    layout.s_axis.map_or(2, |a| a.count),
                );
                let mut tries = Vec::new();
                // Double an axis's rows, or fill what the budget leaves.
                let grow =
                    |c: usize, other: usize, cap: usize| (2 * c - 1).min(cap).min(MAX_ROWS / other);
                let (other_k, other_s) = (
                    if s_range.is_some() { sc } else { 1 },
                    if k_range.is_some() { kc } else { 1 },
                );
                for (nk, ns) in [
                    (kc, grow(sc, other_s, MAX_S_ROWS)),
                    (grow(kc, other_k, MAX_K_ROWS), sc),
                ] {
                    let grows_s = ns > sc && s_range.is_some();
                    let grows_k = nk > kc && k_range.is_some();
                    let next = axes(nk, ns, PIECES);
                    if (grows_s || grows_k) && next.rows() <= MAX_ROWS {
                        tries.push((next, measure(m, next, &points, search_points(next.pieces))?));
                    }
                }
                let Some((next, got)) = tries.into_iter().min_by(|a, b| a.1.0.total_cmp(&b.1.0))
                else {
                    break;
                };
                if got.0 > 0.8 * best.0 {
                    break;
                }
                layout = next;
                best = got;
            }
        } else {
            // A fixed material's table is one row: more pieces until the target.
            while best.0 > TARGET_TV && layout.pieces < MAX_PIECES {
                let next = axes(2, 2, 2 * layout.pieces);
                best = measure(m, next, &points, search_points(next.pieces))?;
                layout = next;
            }
        }
        // The stated figures, measured finer than the search's.
        let (tv, max_rel, tables, pdf) = measure(m, layout, &points, stated_points(layout.pieces))?;
        Ok(MaterialSampler {
            ident: m.ident.clone(),
            use_: m.use_,
            sample: sample_kernel(m, layout),
            pdf,
            tables,
            figures: SamplerFigures {
                pieces: layout.pieces,
                rows: layout.rows(),
                tv,
                max_rel,
                points: points.len(),
            },
            over: if textured {
                format!(
                    "its ranges (n = {}, k = {}, Q = {})",
                    m.n.text(),
                    m.k.text(),
                    m.q.text()
                )
            } else {
                format!("n = {}, k = {}, Q = {}", m.n.text(), m.k.text(), m.q.text())
            },
            layout,
        })
    }

    /// `(direction, pdf)` of the f32 or f64 kernel at a material point (its ranges' values in
    /// order, as the generated function takes them) and `(u1, u2)`.
    pub fn sample_in<T: super::kernel::Float>(
        &self,
        point: &[f64],
        u1: f64,
        u2: f64,
    ) -> ([f64; 3], f64) {
        let mut a = point.to_vec();
        a.extend([u1, u2]);
        let r = self.sample.run::<T>(&self.tables, &a);
        ([r[0], r[1], r[2]], r[3])
    }

    /// The f32 or f64 kernel's pdf at a material point and `cos_theta`.
    pub fn pdf_in<T: super::kernel::Float>(&self, point: &[f64], cos_theta: f64) -> f64 {
        let mut a = point.to_vec();
        a.push(cos_theta);
        self.pdf.run::<T>(&self.tables, &a)[0]
    }

    /// The differences of the f32 kernels from the f64 ones over random samples (and material
    /// points): the 99.9th percentiles of the relative pdf difference (where the pdf is at least
    /// 1% of its peak) and of the largest direction component difference. (Of a textured
    /// material, a sample within rounding of a row pick's boundary picks the other row in f32:
    /// another direction from the same distribution, so the largest differences say nothing.)
    pub fn f32_error(&self, m: &SceneMaterial) -> F32Error {
        use rand::{Rng as _, SeedableRng as _};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(33);
        let points = m.random_points(F32_SAMPLES, 34);
        let (mut pdf_err, mut dir_err, mut lookup_err) = (Vec::new(), Vec::new(), Vec::new());
        for &p in &points {
            let args = point_args(m, p);
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let (d32, p32) = self.sample_in::<f32>(&args, u1, u2);
            let (d64, p64) = self.sample_in::<f64>(&args, u1, u2);
            let peak = self.pdf_in::<f64>(&args, 1.0);
            if p64 >= 0.01 * peak {
                pdf_err.push(((p32 - p64) / p64).abs());
                // The pdf function at the f64 sample's cos(theta), which f32 rounds.
                let q32 = self.pdf_in::<f32>(&args, d64[2]);
                lookup_err.push(((q32 - p64) / p64).abs());
            }
            dir_err.push((0..3).map(|i| (d32[i] - d64[i]).abs()).fold(0.0, f64::max));
        }
        F32Error {
            sample_pdf: quantile(pdf_err, 0.999),
            direction: quantile(dir_err, 0.999),
            pdf_at_cos: quantile(lookup_err, 0.999),
        }
    }

    /// The doc comment of the sample or pdf function in `lang`.
    fn doc(
        &self,
        lang: Lang,
        m: &SceneMaterial,
        sample: bool,
        f32_err: Option<F32Error>,
    ) -> String {
        let what = if self.use_ == Use::Phong {
            "the outgoing direction around the mirror direction r of the incoming one (phong use: \
             f = coef F(angle(r, o)))"
        } else {
            "the half vector h around the normal (microfacet use: D = coef F(theta_h)); the \
             outgoing direction reflect(i, h) has the density pdf / (4 |i.h|) \
             (normfit_reflected_pdf)"
        };
        let name = super::names::doc_text(&m.name);
        let mut paras = Vec::new();
        if sample {
            paras.push(format!(
                "Importance sampling of the lobe of `{name}` ({}): {what}.",
                self.over
            ));
            paras.push(format!(
                "Returns the direction in the lobe's frame (z along the axis) and its density per \
                 solid angle{}. (u1, u2) in [0, 1]^2: theta from u1 (0: the axis, 1: the cap's \
                 edge theta_max), phi = 2 pi u2.",
                lang.syntax().sample_doc()
            ));
        } else {
            paras.push(format!(
                "The density per solid angle of `{}_sample` at cos(theta) from the lobe's axis \
                 (`{name}`, {}); 0 outside the cap theta <= theta_max. It is the density of {what}.",
                m.ident, self.over
            ));
        }
        let f = &self.figures;
        paras.push(format!(
            "The density is piecewise linear in z = (1 - cos theta) / (1 - cos theta_max) on \
             {} pieces{} (knots: the exact density coef F(theta) cos(theta)) and sampled \
             exactly, so the pdf returned is the density of the directions returned. Against the \
             exact density{}: total variation distance {}, largest relative difference {} \
             where it is at least 1% of its peak.",
            f.pieces,
            if f.rows > 1 {
                format!(
                    ", {} rows mixed bilinearly over the lobe's shape (1/a^2{})",
                    f.rows,
                    if self.layout.k_axis.is_some() {
                        " and k"
                    } else {
                        ""
                    }
                )
            } else {
                String::new()
            },
            if f.points > 1 {
                format!(
                    " (the largest over {} points of its ranges: its corners and random ones)",
                    f.points
                )
            } else {
                String::new()
            },
            up(f.tv),
            up(f.max_rel)
        ));
        if let Some(e) = f32_err {
            paras.push(format!(
                "f32 (IEEE, measured in Rust; a GPU's sin, cos and sqrt may add a few ulps): for \
                 99.9% of {F32_SAMPLES} random samples, the pdf `_sample` returns is within \
                 {} of the f64 function's (relative, where at least 1% of its peak) and the \
                 direction's components within {}; `_pdf` at the sample's cos(theta) in f32 \
                 is within {}{}.",
                up(e.sample_pdf),
                up(e.direction),
                up(e.pdf_at_cos),
                if e.pdf_at_cos > 1e-2 {
                    " (this lobe is too narrow for f32's cos(theta): prefer the pdf that \
                     `_sample` returns)"
                } else {
                    ""
                }
            ));
        }
        if self.layout.k_axis.is_some() || self.layout.s_axis.is_some() {
            paras.push(
                "Only meaningful inside its ranges (outside them the nearest rows are used)."
                    .to_string(),
            );
        }
        doc_paragraphs(&paras)
    }

    /// The tables and functions in `lang`.
    pub fn source(&self, lang: Lang, m: &SceneMaterial) -> Result<String> {
        let syn = lang.syntax();
        let f32_err = syn.is_f32().then(|| self.f32_error(m));
        for v in self
            .sample
            .literals()
            .into_iter()
            .chain(self.pdf.literals())
        {
            syn.literal(v)?;
        }
        let mut out = String::new();
        let docs = [
            format!(
                "/// Sampling table of `{}`: the CDF at the knots z = i / {} ({}).\n",
                m.ident,
                self.layout.pieces,
                rows_text(self.layout)
            ),
            format!(
                "/// Sampling table of `{}`: the normalized density in z at the knots ({}).\n",
                m.ident,
                rows_text(self.layout)
            ),
        ];
        for (t, doc) in self.tables.iter().zip(&docs) {
            out += &super::kernel::table(lang, t, doc)?;
            out.push('\n');
        }
        out += &super::kernel::function(
            lang,
            &self.sample,
            &self.tables,
            &self.doc(lang, m, true, f32_err),
        );
        out.push('\n');
        out += &super::kernel::function(
            lang,
            &self.pdf,
            &self.tables,
            &self.doc(lang, m, false, f32_err),
        );
        Ok(out)
    }
}

fn rows_text(layout: Layout) -> String {
    let (rows, knots) = (layout.rows(), layout.knots());
    if rows == 1 {
        format!("{knots} values")
    } else {
        format!("{rows} rows of {knots}")
    }
}

/// Doc-comment lines of paragraphs, wrapped at 96 columns.
fn doc_paragraphs(paras: &[String]) -> String {
    let mut out = String::new();
    for (i, p) in paras.iter().enumerate() {
        if i > 0 {
            out += "///\n";
        }
        let mut line = String::new();
        for word in p.split_whitespace() {
            if !line.is_empty() && line.len() + 1 + word.len() > 92 {
                let _ = writeln!(out, "/// {line}");
                line.clear();
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line += word;
        }
        if !line.is_empty() {
            let _ = writeln!(out, "/// {line}");
        }
    }
    out
}

/// A measured figure in two significant digits, rounded up (`1.61e-4` is `1.7e-4`): a stated
/// figure is never below what was measured.
fn up(x: f64) -> String {
    let s = format!("{x:.1e}");
    let parts = s
        .split_once('e')
        .and_then(|(m, e)| Some((m.parse::<f64>().ok()?, e.parse::<i32>().ok()?)));
    match parts {
        Some((m, e)) if x.is_finite() && s.parse::<f64>().is_ok_and(|r| r < x) => {
            let (m, e) = if m + 0.1 >= 9.95 {
                (1.0, e + 1)
            } else {
                (m + 0.1, e)
            };
            format!("{m:.1}e{e}")
        }
        _ => s,
    }
}

/// The `q`-quantile of `v` (NaN for none).
fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i.min(v.len() - 1)]
}

/// `normfit_reflected_pdf(pdf_h, i_dot_h)`: the density of `o = reflect(i, h)` from that of
/// the half vector (emitted when a material samples half vectors).
pub fn reflected_pdf(lang: Lang) -> String {
    let doc = "/// The density per solid angle of the reflected direction o = reflect(i, h) when the half\n/// vector h has density pdf_h (Walter et al. 2007): pdf_h / (4 |i.h|), 0 where i.h = 0.\n";
    super::kernel::function(lang, &reflected_pdf_kernel(), &[], doc)
}

/// The kernel of [`reflected_pdf`].
fn reflected_pdf_kernel() -> Kernel {
    let mut k = Kernel::new("normfit_reflected_pdf", &["pdf_h", "i_dot_h"], Ret::Scalar);
    let (pdf_h, i_dot_h) = (k.param(0), k.param(1));
    let d = k.let_("d", Ty::Float, mul(f(4.0), un(Un::Abs, i_dot_h)));
    k.ret = vec![select(f(0.0), Cmp::Lt, d.clone(), div(pdf_h, d), f(0.0))];
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(n: f64, k: f64, q: f64) -> SceneMaterial {
        SceneMaterial {
            name: "m".into(),
            ident: "m".into(),
            n: ParamValue::Fixed(n),
            k: ParamValue::Fixed(k),
            q: ParamValue::Fixed(q),
            use_: Use::Phong,
        }
    }

    #[test]
    fn a_row_is_a_normalized_density_with_its_cdf() {
        let r = row(3.0, 4.0, PIECES).unwrap();
        assert_eq!(r.cdf[0], 0.0);
        assert_eq!(r.cdf[PIECES], 1.0);
        assert!(r.cdf.windows(2).all(|w| w[1] >= w[0]));
        assert!(r.pdf.iter().all(|&d| d >= 0.0));
        // The lobe ends at theta_max (a > 1): zero density at z = 1.
        assert!(r.pdf[PIECES].abs() < 1e-12);
    }

    #[test]
    fn the_sampled_density_is_close_to_the_lobe_and_returned_exactly() {
        for (n, k, q) in [
            (50.0, 3.0, 0.5),
            (1000.0, 3.0, 0.9),
            (2.0, 4.0, 0.3),
            (200.0, 0.5, 0.2),
        ] {
            let m = fixed(n, k, q);
            let s = MaterialSampler::new(&m).unwrap();
            assert!(s.figures.tv < TARGET_TV, "{n} {k} {q}: {:?}", s.figures);
            // Returned pdf = the pdf function at the returned direction.
            for (u1, u2) in [(0.0, 0.0), (0.3, 0.7), (0.999, 0.1), (1.0, 1.0)] {
                let (d, p) = s.sample_in::<f64>(&[], u1, u2);
                let again = s.pdf_in::<f64>(&[], d[2]);
                let peak = s.pdf_in::<f64>(&[], 1.0);
                assert!((p - again).abs() <= 1e-9 * peak, "{u1}: {p} {again}");
                assert!(p > 0.0 || u1 == 1.0);
            }
        }
    }

    #[test]
    fn textured_samplers_add_rows_until_they_follow_the_lobe() {
        for (n, k, q, tv) in [
            (
                ParamValue::Range(20.0, 400.0),
                ParamValue::Fixed(2.0),
                ParamValue::Range(0.5, 0.7),
                2e-4,
            ),
            (
                ParamValue::Range(1.0, 30.0),
                ParamValue::Fixed(3.0),
                ParamValue::Fixed(0.5),
                // Through n = k, where the horizon starts cutting the lobe: rows run out first.
                1.5e-3,
            ),
            (
                ParamValue::Range(10.0, 1000.0),
                ParamValue::Range(1.0, 5.0),
                ParamValue::Range(0.1, 0.9),
                2e-3,
            ),
        ] {
            let m = SceneMaterial {
                name: "t".into(),
                ident: "t".into(),
                n,
                k,
                q,
                use_: Use::Microfacet,
            };
            let s = MaterialSampler::new(&m).unwrap();
            assert!(
                s.figures.tv < tv && s.figures.rows <= MAX_ROWS,
                "{:?}",
                s.figures
            );
            let e = s.f32_error(&m);
            assert!(e.sample_pdf < 2e-3 && e.direction < 2e-4, "{e:?}");
            assert!(e.pdf_at_cos < 2e-3, "{e:?}");
        }
    }

    #[test]
    fn stated_figures_are_rounded_up_to_two_digits() {
        assert_eq!(up(1.61e-4), "1.7e-4");
        assert_eq!(up(1.6e-4), "1.6e-4");
        assert_eq!(up(1.64e-4), "1.7e-4");
        assert_eq!(up(9.96e-3), "1.0e-2");
        assert_eq!(up(9.91e-3), "1.0e-2");
        assert_eq!(up(0.0), "0.0e0");
        assert_eq!(up(f64::NAN), "NaN");
    }

    #[test]
    fn the_reflected_pdf_is_the_half_vector_density_over_four_i_dot_h_and_zero_at_grazing() {
        let k = reflected_pdf_kernel();
        for (pdf_h, i_dot_h) in [(2.0, 0.5), (7.5, -0.25), (1.0, 1.0)] {
            let want = pdf_h / (4.0 * f64::abs(i_dot_h));
            assert_eq!(k.run::<f64>(&[], &[pdf_h, i_dot_h]), [want]);
            assert_eq!(k.run::<f32>(&[], &[pdf_h, i_dot_h]), [want]);
        }
        assert_eq!(k.run::<f64>(&[], &[3.0, 0.0]), [0.0]);
        assert_eq!(k.run::<f32>(&[], &[3.0, -0.0]), [0.0]);
        let glsl = reflected_pdf(Lang::Glsl);
        assert!(glsl.contains("float normfit_reflected_pdf(float pdf_h, float i_dot_h) {"));
        assert!(
            glsl.contains("return 0.0 < d ? (pdf_h / d) : 0.0;"),
            "{glsl}"
        );
    }
}
