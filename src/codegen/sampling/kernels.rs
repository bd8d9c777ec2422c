//! The sampler's kernels: the straight-line sample and pdf functions over a material's tables
//! (row pick, binary search, the quadratic root), printed by [`super::super::kernel`] in every
//! language.

use super::*;

/// The kernels' shared steps.
pub(super) struct Build<'a> {
    pub(super) k: &'a mut Kernel,
    pub(super) m: &'a SceneMaterial,
    pub(super) layout: Layout,
}

/// Where a kernel's row weights come from.
pub(super) struct Rows {
    /// Base index of the (k, s) lower row and the fractions `tk`, `ts`.
    pub(super) ik: Option<(E, E)>,
    pub(super) is: Option<(E, E)>,
    /// `1 - cos theta_max`.
    pub(super) c: E,
}

impl Build<'_> {
    /// A parameter of the material: the kernel's argument where it is a range, else its value.
    pub(super) fn param(&self, p: ParamValue, arg: Option<usize>) -> E {
        match (p, arg) {
            (ParamValue::Fixed(v), _) => f(v),
            (_, Some(i)) => self.k.param(i),
            (_, None) => f(f64::NAN),
        }
    }

    /// `i, t` of `x` on `axis`: the lower row and the fraction towards the next.
    pub(super) fn locate(&mut self, x: E, axis: Axis, tag: &str) -> (E, E) {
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
    pub(super) fn rows(&mut self, args: [Option<usize>; 3]) -> Rows {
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
    pub(super) fn k_stride(&self) -> u32 {
        (self.layout.s_axis.map_or(1, |a| a.count) * self.layout.knots()) as u32
    }

    /// The mixture density in `z` (the table's units) at `z in [0, 1]`.
    pub(super) fn density(&mut self, rows: &Rows, z: E) -> E {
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

/// The largest f32 below 1, `1 - 2^-24`: the top of a rescaled random number.
const ONE_BELOW: f64 = 1.0 - 1.0 / 16_777_216.0;

/// `u` picks the upper of two rows with probability `t`; returns whether it did (as an index
/// 0 or 1) and rescales `u` into `[0, 1]` within the pick.
pub(super) fn pick(k: &mut Kernel, u: &E, t: &E, tag: &str) -> E {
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
    // Below 1: where `u / lo_w` rounds to 1 (f32, u just under lo_w) the sample would be
    // theta_max, whose density is 0. 1 - 2^-24 is the largest f32 below 1 (an f64 kernel gives
    // up the last 6e-8 of the range, where the density vanishes anyway).
    k.set(u, clamp(rescaled, 0.0, ONE_BELOW));
    up
}

/// The params of a material's kernels: its ranges (n, k, q in order), then `extra`.
pub(super) fn params(
    m: &SceneMaterial,
    extra: &[&'static str],
) -> (Vec<&'static str>, [Option<usize>; 3]) {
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

pub(super) fn sample_kernel(m: &SceneMaterial, layout: Layout) -> Kernel {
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

pub(super) fn pdf_kernel(m: &SceneMaterial, layout: Layout) -> Kernel {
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
