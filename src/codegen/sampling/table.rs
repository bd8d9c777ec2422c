//! The sampler's table design: how many pieces and rows a material's tables take, the axes a
//! textured material's rows lie on, and the tables themselves (the exact lobe density at the
//! knots, normalized by the trapezoid rule).

use super::*;

/// Pieces of a textured material's rows, and the fewest of a fixed material's table (a power of
/// two: the binary search is unrolled).
pub const PIECES: usize = 64;
/// The most pieces of a fixed material's table.
pub(super) const MAX_PIECES: usize = 512;
/// The largest row counts.
pub(super) const MAX_S_ROWS: usize = 17;
pub(super) const MAX_K_ROWS: usize = 17;
/// The most rows of a textured material: a table of 31 rows holds 2015 numbers, within WGSL's
/// (naga's) 2047 elements of an array constructor.
pub(super) const MAX_ROWS: usize = 31;
/// Pieces and rows are added until the total variation distance is below this.
pub const TARGET_TV: f64 = 2e-4;
/// The fewest points of `z` a layout is measured on while its pieces and rows are chosen, over
/// the whole cap.
pub(super) const Z_POINTS: usize = 4096;
/// The fewest points of `z` per piece a layout is measured on (a power of two: the knots and
/// midpoints are among them).
pub(super) const PIECE_POINTS: usize = 32;

/// Points of `z` a layout of `pieces` is measured on while pieces and rows are chosen.
pub(super) fn search_points(pieces: usize) -> usize {
    pieces * (Z_POINTS / pieces).max(PIECE_POINTS)
}

/// Points of `z` the stated figures are measured on: four times the search's (the total
/// variation's trapezoid rule is then within about 0.03% where a lobe of `k < 1` falls to 0
/// like a square root, 0.3% at the search's).
pub(super) fn stated_points(pieces: usize) -> usize {
    4 * search_points(pieces)
}
/// The largest points of the relative difference refined (golden section around each).
pub(super) const REFINED_PEAKS: usize = 8;
/// Random material points a textured material's errors are measured on.
pub(super) const MATERIAL_POINTS: usize = 48;
/// Random samples of the f32 comparison.
pub(super) const F32_SAMPLES: usize = 10_000;

/// `1 - cos(theta_max)` of a lobe, without cancellation.
pub(super) fn cap(lobe: &Lobe) -> f64 {
    2.0 * (0.5 * lobe.upper()).sin().powi(2)
}

/// One row: the piecewise-linear density in `z` of the lobe shape `(k, a)`, normalized, and its
/// CDF at the knots.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Row {
    pub(super) cdf: Vec<f64>,
    pub(super) pdf: Vec<f64>,
}

pub(super) fn row(k: f64, a: f64, pieces: usize) -> Result<Row> {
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
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) count: usize,
}

impl Axis {
    pub(super) fn at(&self, i: usize) -> f64 {
        if i + 1 >= self.count {
            self.hi
        } else {
            self.lo + (self.hi - self.lo) * i as f64 / (self.count - 1) as f64
        }
    }
}

/// How a material's tables are laid out: pieces per row, and the rows' grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Layout {
    pub(super) pieces: usize,
    pub(super) k_axis: Option<Axis>,
    pub(super) s_axis: Option<Axis>,
}

impl Layout {
    pub(super) fn knots(&self) -> usize {
        self.pieces + 1
    }

    pub(super) fn rows(&self) -> usize {
        self.k_axis.map_or(1, |a| a.count) * self.s_axis.map_or(1, |a| a.count)
    }
}

/// The rows' shape coordinate of `a`: `r = 1 / a^2` for `a >= 1` (a narrow lobe's shape in `z`
/// changes like `theta_max^2`, so like `1 / a^2`), `r = 2 - a^2` below (the horizon cuts the lobe
/// at `theta = pi/2` and its shape changes like `a^2`); continuous and increasing, in `(0, 2)`.
pub(super) fn r_of_a(a: f64) -> f64 {
    if a >= 1.0 { 1.0 / (a * a) } else { 2.0 - a * a }
}

/// The `a` of a shape coordinate.
pub(super) fn a_of_r(r: f64) -> f64 {
    if r <= 1.0 {
        1.0 / r.sqrt()
    } else {
        (2.0 - r).max(0.0).sqrt()
    }
}

/// The shape coordinate of a material point.
pub(super) fn s_of(n: f64, k: f64, q: f64) -> Result<f64> {
    Ok(r_of_a(Lobe::new(n, k, q)?.a))
}

pub(super) fn tables_for(m: &SceneMaterial, layout: Layout) -> Result<Vec<Table>> {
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
