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
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt::Write as _;

/// Pieces of a textured material's rows, and the fewest of a fixed material's table (a power of
/// two: the binary search is unrolled).
pub const PIECES: usize = 64;
/// The most pieces of a fixed material's table.
const MAX_PIECES: usize = 512;
/// The largest row counts.
const MAX_S_ROWS: usize = 17;
const MAX_K_ROWS: usize = 17;
/// The most rows of a textured material: a table of 31 rows holds 2015 numbers, within WGSL's
/// (naga's) 2047 elements of an array constructor.
const MAX_ROWS: usize = 31;
/// Pieces and rows are added until the total variation distance is below this.
pub const TARGET_TV: f64 = 2e-4;
/// Points of `z` the errors are measured on.
const Z_POINTS: usize = 4096;
/// Random material points a textured material's errors are measured on.
const MATERIAL_POINTS: usize = 48;
/// Random samples of the f32 comparison.
const F32_SAMPLES: usize = 10_000;

/// `1 - cos(theta_max)` of a lobe, without cancellation.
fn cap(lobe: &Lobe) -> f64 {
    2.0 * (0.5 * lobe.upper()).sin().powi(2)
}

/// One row: the piecewise-linear density in `z` of the lobe shape `(k, a)`, normalized, and its
/// CDF at the knots.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    cdf: Vec<f64>,
    pdf: Vec<f64>,
}

fn row(k: f64, a: f64, pieces: usize) -> Result<Row> {
    let lobe = Lobe::from_shape(k, a)?;
    let c = cap(&lobe);
    let mut pdf: Vec<f64> = (0..=pieces)
        .map(|i| {
            let z = i as f64 / pieces as f64;
            let theta = 2.0 * (0.5 * z * c).sqrt().asin();
            (lobe.eval(theta) * theta.cos()).max(0.0)
        })
        .collect();
    let h = 1.0 / pieces as f64;
    let total: f64 = pdf.windows(2).map(|w| 0.5 * h * (w[0] + w[1])).sum();
    if !(total.is_finite() && total > 0.0) {
        return Err(Error::param(
            "k",
            fmt_f64(k),
            "a lobe whose tabulated density has a positive mass",
        ));
    }
    for d in &mut pdf {
        *d /= total;
    }
    let mut cdf = vec![0.0; pdf.len()];
    for i in 1..pdf.len() {
        cdf[i] = cdf[i - 1] + 0.5 * h * (pdf[i - 1] + pdf[i]);
    }
    cdf[pieces] = 1.0;
    Ok(Row { cdf, pdf })
}

/// A uniform grid axis: `count >= 2` rows from `lo` to `hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    count: usize,
}

impl Axis {
    fn at(&self, i: usize) -> f64 {
        if i + 1 >= self.count {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * i as f64 / (self.count - 1) as f64
        }
    }
}

/// How a material's tables are laid out: pieces per row, and the rows' grid.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Layout {
    pieces: usize,
    k_axis: Option<Axis>,
    s_axis: Option<Axis>,
}

impl Layout {
    fn knots(&self) -> usize {
        self.pieces + 1
    }

    fn rows(&self) -> usize {
        self.k_axis.map_or(1, |a| a.count) * self.s_axis.map_or(1, |a| a.count)
    }
}

/// The rows' shape coordinate of `a`: `r = 1 / a^2` for `a >= 1` (a narrow lobe's shape in `z`
/// changes like `theta_max^2`, so like `1 / a^2`), `r = 2 - a^2` below (the horizon cuts the lobe
/// at `theta = pi/2` and its shape changes like `a^2`); continuous and increasing, in `(0, 2)`.
fn r_of_a(a: f64) -> f64 {
    if a >= 1.0 { 1.0 / (a * a) } else { 2.0 - a * a }
}

/// The `a` of a shape coordinate.
fn a_of_r(r: f64) -> f64 {
    if r <= 1.0 {
        1.0 / r.sqrt()
    } else {
        (2.0 - r).max(0.0).sqrt()
    }
}

/// The shape coordinate of a material point.
fn s_of(n: f64, k: f64, q: f64) -> Result<f64> {
    Ok(r_of_a(Lobe::new(n, k, q)?.a))
}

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

/// The kernels' shared steps.
struct Build<'a> {
    k: &'a mut Kernel,
    m: &'a SceneMaterial,
    layout: Layout,
}

/// Where a kernel's row weights come from.
struct Rows {
    /// Base index of the (k, s) lower row and the fractions `tk`, `ts`.
    ik: Option<(E, E)>,
    is: Option<(E, E)>,
    /// `1 - cos theta_max`.
    c: E,
}

impl Build<'_> {
    /// A parameter of the material: the kernel's argument where it is a range, else its value.
    fn param(&self, p: ParamValue, arg: Option<usize>) -> E {
        match (p, arg) {
            (ParamValue::Fixed(v), _) => f(v),
            (_, Some(i)) => self.k.param(i),
            (_, None) => f(f64::NAN),
        }
    }

    /// `i, t` of `x` on `axis`: the lower row and the fraction towards the next.
    fn locate(&mut self, x: E, axis: Axis, tag: &str) -> (E, E) {
        let scale = (axis.count - 1) as f64 / (axis.hi - axis.lo);
        let d = self.k.let_(
            &format!("d{tag}"),
            Ty::Float,
            mul(sub(x, f(axis.lo)), f(scale)),
        );
        let pos = self.k.let_(
            &format!("pos_{tag}"),
            Ty::Float,
            clamp(d, 0.0, (axis.count - 1) as f64),
        );
        // Two rows: the lower is row 0.
        let i = if axis.count == 2 {
            i(0)
        } else {
            self.k.let_(
                &format!("i{tag}"),
                Ty::Int,
                min(to_int(pos.clone()), i((axis.count - 2) as u32)),
            )
        };
        let t = self.k.let_(
            &format!("t{tag}"),
            Ty::Float,
            min(sub(pos, to_float(i.clone())), f(1.0)),
        );
        (i, t)
    }

    /// The cap and the row coordinates at the kernel's material point.
    fn rows(&mut self, args: [Option<usize>; 3]) -> Rows {
        let m = self.m;
        if let (Some(n), Some(k), Some(q)) = (m.n.fixed(), m.k.fixed(), m.q.fixed()) {
            let c = Lobe::new(n, k, q).map_or(f64::NAN, |l| cap(&l));
            return Rows {
                ik: None,
                is: None,
                c: f(c),
            };
        }
        let (n, kk, q) = (
            self.param(m.n, args[0]),
            self.param(m.k, args[1]),
            self.param(m.q, args[2]),
        );
        // a = arccos(Q^(1/k)) / arccos(Q^(1/n)) as crate::derived computes it.
        let lnq = self.k.let_("lnq", Ty::Float, un(Un::Ln, q));
        let half = |k: &mut Kernel, name: &str, x: E| {
            k.let_(
                name,
                Ty::Float,
                un(
                    Un::Asin,
                    un(Un::Sqrt, mul(un(Un::Expm1, div(lnq.clone(), x)), f(-0.5))),
                ),
            )
        };
        let hk = half(self.k, "hk", kk.clone());
        let hn = half(self.k, "hn", n);
        let a = self.k.let_("a", Ty::Float, div(hk, hn));
        let tmax = self.k.let_(
            "theta_max",
            Ty::Float,
            min(f(FRAC_PI_2), div(f(FRAC_PI_2), a.clone())),
        );
        let sh = self.k.let_("sh", Ty::Float, un(Un::Sin, mul(tmax, f(0.5))));
        let c = self
            .k
            .let_("c", Ty::Float, mul(mul(sh.clone(), sh), f(2.0)));
        let ik = self.layout.k_axis.map(|ax| self.locate(kk, ax, "k"));
        let is = match self.layout.s_axis {
            Some(ax) => {
                let a2 = self.k.let_("a2", Ty::Float, mul(a.clone(), a));
                let r = self.k.let_(
                    "r",
                    Ty::Float,
                    select(
                        f(1.0),
                        Cmp::Le,
                        a2.clone(),
                        div(f(1.0), a2.clone()),
                        sub(f(2.0), a2),
                    ),
                );
                Some(self.locate(r, ax, "s"))
            }
            None => None,
        };
        Rows { ik, is, c }
    }

    /// Row stride of the `k` axis.
    fn k_stride(&self) -> u32 {
        (self.layout.s_axis.map_or(1, |a| a.count) * self.layout.knots()) as u32
    }

    /// The mixture density in `z` (the table's units) at `z in [0, 1]`.
    fn density(&mut self, rows: &Rows, z: E) -> E {
        let pieces = self.layout.pieces;
        let knots = self.layout.knots() as u32;
        let zn = self.k.let_("zn", Ty::Float, mul(z, f(pieces as f64)));
        let j = self.k.let_(
            "j",
            Ty::Int,
            min(to_int(zn.clone()), i((pieces - 1) as u32)),
        );
        let t = self.k.let_("tz", Ty::Float, sub(zn, to_float(j.clone())));
        // (base offset, weight) of each row of the mixture.
        let mut parts: Vec<(E, Option<E>)> = vec![(i(0), None)];
        let one_minus = |t: &E| sub(f(1.0), t.clone());
        let times = |w: Option<E>, x: E| Some(w.map_or(x.clone(), |w| mul(w, x)));
        if let Some((ik, tk)) = &rows.ik {
            let stride = self.k_stride();
            parts = parts
                .into_iter()
                .flat_map(|(b, w)| {
                    let lo = add(b.clone(), mul(ik.clone(), i(stride)));
                    let hi = add(b, mul(add(ik.clone(), i(1)), i(stride)));
                    [
                        (lo, times(w.clone(), one_minus(tk))),
                        (hi, times(w, tk.clone())),
                    ]
                })
                .collect();
        }
        if let Some((is, ts)) = &rows.is {
            parts = parts
                .into_iter()
                .flat_map(|(b, w)| {
                    let lo = add(b.clone(), mul(is.clone(), i(knots)));
                    let hi = add(b, mul(add(is.clone(), i(1)), i(knots)));
                    [
                        (lo, times(w.clone(), one_minus(ts))),
                        (hi, times(w, ts.clone())),
                    ]
                })
                .collect();
        }
        let mut acc: Option<E> = None;
        let single = parts.len() == 1;
        for (r, (base, w)) in parts.into_iter().enumerate() {
            let tag = if single { String::new() } else { r.to_string() };
            let at = self.k.let_(&format!("b{r}"), Ty::Int, add(base, j.clone()));
            let p0 = self
                .k
                .let_(&format!("p0{tag}"), Ty::Float, index(1, at.clone()));
            let p1 = self
                .k
                .let_(&format!("p1{tag}"), Ty::Float, index(1, add(at, i(1))));
            let lerp = add(p0.clone(), mul(sub(p1, p0), t.clone()));
            let term = match w {
                None => lerp,
                Some(w) => {
                    let wv = self.k.let_(&format!("w{r}"), Ty::Float, w);
                    let d = self.k.let_(&format!("dr{r}"), Ty::Float, lerp);
                    mul(wv, d)
                }
            };
            acc = Some(match acc {
                None => term,
                Some(a) => add(a, term),
            });
        }
        self.k
            .let_("density", Ty::Float, acc.unwrap_or_else(|| f(0.0)))
    }
}

/// `u` picks the upper of two rows with probability `t`; returns whether it did (as an index
/// 0 or 1) and rescales `u` into `[0, 1]` within the pick.
fn pick(k: &mut Kernel, u: &E, t: &E, tag: &str) -> E {
    let lo_w = k.let_(&format!("w{tag}"), Ty::Float, sub(f(1.0), t.clone()));
    let up = k.let_(
        &format!("up_{tag}"),
        Ty::Int,
        select(u.clone(), Cmp::Le, lo_w.clone(), i(0), i(1)),
    );
    let below = k.let_(
        &format!("u_lo{tag}"),
        Ty::Float,
        div(u.clone(), max(lo_w.clone(), f(1e-30))),
    );
    let above = k.let_(
        &format!("u_hi{tag}"),
        Ty::Float,
        div(sub(u.clone(), lo_w.clone()), max(t.clone(), f(1e-30))),
    );
    let rescaled = select(u.clone(), Cmp::Le, lo_w, below, above);
    k.set(u, clamp(rescaled, 0.0, 1.0));
    up
}

/// The params of a material's kernels: its ranges (n, k, q in order), then `extra`.
fn params(m: &SceneMaterial, extra: &[&'static str]) -> (Vec<&'static str>, [Option<usize>; 3]) {
    let mut names = Vec::new();
    let mut args = [None; 3];
    for (i, (p, name)) in [(m.n, "n"), (m.k, "k"), (m.q, "q")].into_iter().enumerate() {
        if p.fixed().is_none() {
            args[i] = Some(names.len());
            names.push(name);
        }
    }
    names.extend_from_slice(extra);
    (names, args)
}

fn sample_kernel(m: &SceneMaterial, layout: Layout) -> Kernel {
    let (names, args) = params(m, &["u1", "u2"]);
    let mut k = Kernel::new(&format!("{}_sample", m.ident), &names, Ret::Sample);
    let (u1, u2) = (k.param(names.len() - 2), k.param(names.len() - 1));
    let mut b = Build {
        k: &mut k,
        m,
        layout,
    };
    let rows = b.rows(args);
    let u = b.k.let_("u", Ty::Float, clamp(u1, 0.0, 1.0));
    let mut base: E = i(0);
    if let Some((ik, tk)) = &rows.ik {
        let up = pick(b.k, &u, tk, "k");
        let stride = b.k_stride();
        base = add(base, mul(add(ik.clone(), up), i(stride)));
    }
    if let Some((is, ts)) = &rows.is {
        let up = pick(b.k, &u, ts, "s");
        base = add(base, mul(add(is.clone(), up), i(layout.knots() as u32)));
    }
    let base = if matches!(base, E::Int(0)) {
        base
    } else {
        b.k.let_("row", Ty::Int, base)
    };
    // The largest knot whose CDF is <= u: an unrolled binary search.
    let lo = b.k.let_("lo", Ty::Int, i(0));
    let pieces = layout.pieces as f64;
    let mut step = layout.pieces / 2;
    while step >= 1 {
        let at = add(add(base.clone(), lo.clone()), i(step as u32));
        b.k.set(
            &lo,
            select(
                index(0, at),
                Cmp::Le,
                u.clone(),
                add(lo.clone(), i(step as u32)),
                lo.clone(),
            ),
        );
        step /= 2;
    }
    let at = b.k.let_("at", Ty::Int, add(base, lo.clone()));
    let p0 = index(0, at.clone());
    let d0 = b.k.let_("d0", Ty::Float, index(1, at.clone()));
    let d1 = index(1, add(at, i(1)));
    let mass = b.k.let_("mass", Ty::Float, max(sub(u, p0), f(0.0)));
    let slope =
        b.k.let_("slope", Ty::Float, mul(sub(d1, d0.clone()), f(pieces)));
    let disc = b.k.let_(
        "disc",
        Ty::Float,
        max(
            add(
                mul(d0.clone(), d0.clone()),
                mul(mul(slope, f(2.0)), mass.clone()),
            ),
            f(0.0),
        ),
    );
    let den = b.k.let_("den", Ty::Float, add(d0, un(Un::Sqrt, disc)));
    // The stable root t = 2 m / (d0 + sqrt(d0^2 + 2 slope m)) of the piece's quadratic.
    let t = b.k.let_(
        "t",
        Ty::Float,
        select(
            f(0.0),
            Cmp::Lt,
            den.clone(),
            div(mul(mass, f(2.0)), den),
            f(0.0),
        ),
    );
    let z = b.k.let_(
        "z",
        Ty::Float,
        min(
            div(add(to_float(lo), min(mul(t, f(pieces)), f(1.0))), f(pieces)),
            f(1.0),
        ),
    );
    let density = b.density(&rows, z.clone());
    let zc = b.k.let_("zc", Ty::Float, mul(z, rows.c.clone()));
    let st = b.k.let_(
        "sin_theta",
        Ty::Float,
        un(
            Un::Sqrt,
            max(mul(zc.clone(), sub(f(2.0), zc.clone())), f(0.0)),
        ),
    );
    let phi =
        b.k.let_("phi", Ty::Float, mul(clamp(u2, 0.0, 1.0), f(2.0 * PI)));
    let x = b.k.let_(
        "dir_x",
        Ty::Float,
        mul(st.clone(), un(Un::Cos, phi.clone())),
    );
    let y = b.k.let_("dir_y", Ty::Float, mul(st, un(Un::Sin, phi)));
    let z = b.k.let_("dir_z", Ty::Float, sub(f(1.0), zc));
    let pdf =
        b.k.let_("pdf", Ty::Float, div(density, mul(rows.c, f(2.0 * PI))));
    k.ret = vec![x, y, z, pdf];
    k
}

fn pdf_kernel(m: &SceneMaterial, layout: Layout) -> Kernel {
    let (names, args) = params(m, &["cos_theta"]);
    let mut k = Kernel::new(&format!("{}_pdf", m.ident), &names, Ret::Scalar);
    let cos_theta = k.param(names.len() - 1);
    let mut b = Build {
        k: &mut k,
        m,
        layout,
    };
    let rows = b.rows(args);
    let z =
        b.k.let_("z", Ty::Float, div(sub(f(1.0), cos_theta), rows.c.clone()));
    let zc = b.k.let_("z_in", Ty::Float, clamp(z.clone(), 0.0, 1.0));
    let density = b.density(&rows, zc);
    let value =
        b.k.let_("inside", Ty::Float, div(density, mul(rows.c, f(2.0 * PI))));
    // Zero outside the cap (and for NaN).
    let above = b.k.let_(
        "pdf",
        Ty::Float,
        select(f(0.0), Cmp::Le, z.clone(), value, f(0.0)),
    );
    k.ret = vec![select(z, Cmp::Le, f(1.0), above, f(0.0))];
    k
}

/// The exact density per solid angle of the material point at `cos_theta`.
fn exact_pdf(s: &Sampler, cos_theta: f64) -> f64 {
    s.pdf(cos_theta)
}

/// The distances of the kernel's density from the exact one at a material point: (total
/// variation, largest relative difference where the exact density is >= 1% of its peak).
fn distance(pdf: &Kernel, tables: &[Table], args: &[f64], exact: &Sampler) -> (f64, f64) {
    let c = cap(exact.lobe());
    let peak = exact_pdf(exact, 1.0);
    let (mut tv, mut rel) = (0.0, 0.0f64);
    let dz = 1.0 / Z_POINTS as f64;
    for i in 0..Z_POINTS {
        let z = (i as f64 + 0.5) * dz;
        let ct = 1.0 - z * c;
        let mut a = args.to_vec();
        a.push(ct);
        let got = pdf.run::<f64>(tables, &a)[0];
        let want = exact_pdf(exact, ct);
        tv += (got - want).abs() * 2.0 * PI * c * dz;
        if want >= 0.01 * peak {
            rel = rel.max(((got - want) / want).abs());
        }
    }
    (0.5 * tv, rel)
}

/// The material's arguments at a point (its ranges, in order).
fn point_args(m: &SceneMaterial, p: Material) -> Vec<f64> {
    [(m.n, p.n), (m.k, p.k), (m.q, p.q)]
        .into_iter()
        .filter(|(p, _)| p.fixed().is_none())
        .map(|(_, v)| v)
        .collect()
}

fn tables_for(m: &SceneMaterial, layout: Layout) -> Result<Vec<Table>> {
    let (k_axis, s_axis) = (layout.k_axis, layout.s_axis);
    let mut cdf = Vec::new();
    let mut pdf = Vec::new();
    let ks: Vec<f64> = match (k_axis, m.k) {
        (Some(ax), _) => (0..ax.count).map(|i| ax.at(i)).collect(),
        (None, p) => vec![p.bounds().0],
    };
    for &k in &ks {
        let a_list: Vec<f64> = match s_axis {
            Some(ax) => (0..ax.count).map(|i| a_of_r(ax.at(i))).collect(),
            None => {
                // A single shape: a of the material's one point in (n, Q) at this k.
                let (n, q) = (m.n.bounds().0, m.q.bounds().0);
                vec![Lobe::new(n, k, q)?.a]
            }
        };
        for a in a_list {
            let r = row(k, a, layout.pieces)?;
            cdf.extend(r.cdf);
            pdf.extend(r.pdf);
        }
    }
    let up = m.ident.to_ascii_uppercase();
    Ok(vec![
        Table {
            name: format!("{up}_SAMPLING_CDF"),
            alias: "cdf".into(),
            values: cdf,
        },
        Table {
            name: format!("{up}_SAMPLING_PDF"),
            alias: "pdf".into(),
            values: pdf,
        },
    ])
}

/// Measures a layout over the material's points: (largest TV, largest relative difference).
fn measure(
    m: &SceneMaterial,
    layout: Layout,
    points: &[Material],
) -> Result<(f64, f64, Vec<Table>, Kernel)> {
    let tables = tables_for(m, layout)?;
    let pdf = pdf_kernel(m, layout);
    let (mut tv, mut rel) = (0.0f64, 0.0f64);
    for &p in points {
        let exact = Sampler::new(p.n, p.k, p.q, m.use_)?;
        let (t, r) = distance(&pdf, &tables, &point_args(m, p), &exact);
        tv = tv.max(t);
        rel = rel.max(r);
    }
    Ok((tv, rel, tables, pdf))
}

impl MaterialSampler {
    /// The sampler of a scene material (a typed error where its lobe has no mass to sample).
    pub fn new(m: &SceneMaterial) -> Result<MaterialSampler> {
        let textured = m.textured();
        let points: Vec<Material> = if textured {
            m.random_points(MATERIAL_POINTS, 21)
        } else {
            vec![Material {
                n: m.n.bounds().0,
                k: m.k.bounds().0,
                q: m.q.bounds().0,
            }]
        };
        // The s range over the material's corners and points.
        let (mut s_lo, mut s_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let corner = |p: ParamValue, hi: bool| if hi { p.bounds().1 } else { p.bounds().0 };
        for bits in 0..8u32 {
            let (n, k, q) = (
                corner(m.n, bits & 1 == 1),
                corner(m.k, bits & 2 == 2),
                corner(m.q, bits & 4 == 4),
            );
            let s = s_of(n, k, q)?;
            s_lo = s_lo.min(s);
            s_hi = s_hi.max(s);
        }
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
        let mut best = measure(m, layout, &points)?;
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
                        tries.push((next, measure(m, next, &points)?));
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
                best = measure(m, next, &points)?;
                layout = next;
            }
        }
        let (tv, max_rel, tables, pdf) = best;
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
             exact density{}: total variation distance {:.1e}, largest relative difference {:.1e} \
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
                    " (the largest over {} random points of its ranges)",
                    f.points
                )
            } else {
                String::new()
            },
            f.tv,
            f.max_rel
        ));
        if let Some(e) = f32_err {
            paras.push(format!(
                "f32 (IEEE, measured in Rust; a GPU's sin, cos and sqrt may add a few ulps): for \
                 99.9% of {F32_SAMPLES} random samples, the pdf `_sample` returns is within \
                 {:.1e} of the f64 function's (relative, where at least 1% of its peak) and the \
                 direction's components within {:.1e}; `_pdf` at the sample's cos(theta) in f32 \
                 is within {:.1e}{}.",
                e.sample_pdf,
                e.direction,
                e.pdf_at_cos,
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
