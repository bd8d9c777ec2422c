//! The training grid: `coef(n, k, Q)` over the paper's Fig. 4 grids, as CSV.
//!
//! The paper's grids take `n` in {1, 2, 3, 4, 5, 7, 10, 20, 50, 100, 200, 500, 1000},
//! `k` in {1..5}, and `Q` in {0.1..0.4} (the low range) or {0.5..0.9} (the high range). Rows with
//! `n <= k` are included: there `a <= 1`, `gran >= pi/2`, and the integral stops at the horizon.
//! Rows are ordered by `n`, then `k`, then `Q`.

use crate::error::{Error, Result};
use crate::integral::{self, Coef, Normalization};
use crate::io::fmt_f64;
use crate::material::Material;
use rayon::prelude::*;

/// The paper's exponents `n`.
pub const PAPER_N: [f64; 13] = [
    1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0,
];
/// The paper's degrees `k`.
pub const PAPER_K: [f64; 5] = [1.0, 2.0, 3.0, 4.0, 5.0];
/// The low range's levels `Q`.
pub const LOW_Q: [f64; 4] = [0.1, 0.2, 0.3, 0.4];
/// The high range's levels `Q`.
pub const HIGH_Q: [f64; 5] = [0.5, 0.6, 0.7, 0.8, 0.9];

/// The ends of a level list (the paper's are sorted).
const fn ends<const N: usize>(levels: [f64; N]) -> (f64, f64) {
    (levels[0], levels[N - 1])
}

/// The paper's `n` from its first level to its last: the bounds of a record that states none.
pub const PAPER_N_BOUNDS: (f64, f64) = ends(PAPER_N);
/// The paper's `k` bounds.
pub const PAPER_K_BOUNDS: (f64, f64) = ends(PAPER_K);
/// The paper's `Q` bounds, both ranges together.
pub const PAPER_Q_BOUNDS: (f64, f64) = (LOW_Q[0], ends(HIGH_Q).1);

/// One of the paper's two `Q` ranges.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Range {
    /// `Q` in [0.1, 0.4]: `data/grid_low.csv`.
    Low,
    /// `Q` in [0.5, 0.9]: `data/grid_high.csv`.
    High,
}

impl Range {
    /// The range's `Q` levels.
    pub fn q_values(self) -> &'static [f64] {
        match self {
            Range::Low => &LOW_Q,
            Range::High => &HIGH_Q,
        }
    }

    /// The range's lowest and highest `Q`.
    pub const fn q_bounds(self) -> (f64, f64) {
        match self {
            Range::Low => ends(LOW_Q),
            Range::High => ends(HIGH_Q),
        }
    }

    /// The range whose `Q` levels cover `(lo, hi)` (within 1e-9), if one does.
    pub fn covering(lo: f64, hi: f64) -> Option<Range> {
        [Range::Low, Range::High].into_iter().find(|r| {
            let (a, b) = r.q_bounds();
            lo >= a - 1e-9 && hi <= b + 1e-9
        })
    }

    /// `low` or `high`.
    pub fn name(self) -> &'static str {
        match self {
            Range::Low => "low",
            Range::High => "high",
        }
    }
}

/// A grid: the Cartesian product of its `n`, `k` and `Q` lists.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Exponents.
    pub n: Vec<f64>,
    /// Degrees.
    pub k: Vec<f64>,
    /// Levels.
    pub q: Vec<f64>,
}

impl Spec {
    /// The paper's grid for one range.
    pub fn paper(range: Range) -> Spec {
        Spec {
            n: PAPER_N.to_vec(),
            k: PAPER_K.to_vec(),
            q: range.q_values().to_vec(),
        }
    }

    /// The points `(n, k, Q)` in file order.
    pub fn points(&self) -> Vec<Material> {
        let mut pts = Vec::with_capacity(self.n.len() * self.k.len() * self.q.len());
        for &n in &self.n {
            for &k in &self.k {
                for &q in &self.q {
                    pts.push(Material { n, k, q });
                }
            }
        }
        pts
    }
}

/// Most points of one grid or random sample (10^7: about 2 GiB of rows and text).
pub const MAX_POINTS: usize = 10_000_000;

/// A typed error naming `name` unless `count` points fit under [`MAX_POINTS`].
pub fn check_count(name: &str, count: u128) -> Result<()> {
    if count == 0 || count > MAX_POINTS as u128 {
        return Err(Error::param(
            name,
            count,
            &format!(
                "1 ..= {MAX_POINTS} points (a grid's size is the product of its n, k and Q lists)"
            ),
        ));
    }
    Ok(())
}

impl Spec {
    /// The number of points, checked against [`MAX_POINTS`] before any is made.
    pub fn checked_size(&self) -> Result<usize> {
        let size = self.n.len() as u128 * self.k.len() as u128 * self.q.len() as u128;
        check_count("grid size", size)?;
        Ok(size as usize)
    }
}

/// One computed row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Exponent.
    pub n: f64,
    /// Degree.
    pub k: f64,
    /// Level.
    pub q: f64,
    /// The coefficient with its integral.
    pub coef: Coef,
    /// Which normalization `coef` is.
    pub normalization: Normalization,
}

/// The target column of a grid of `norm`: `coef` for the paper's coefficient, `coef_blinn` for
/// the Blinn BRDF's (so a fit on it records which one it fits).
pub fn target_column(norm: Normalization) -> &'static str {
    match norm {
        Normalization::Paper => "coef",
        Normalization::BlinnBrdf => "coef_blinn",
    }
}

/// The normalization whose grid names its target `column` (the paper's for any other name).
pub fn normalization_of(column: &str) -> Normalization {
    if column == target_column(Normalization::BlinnBrdf) {
        Normalization::BlinnBrdf
    } else {
        Normalization::Paper
    }
}

/// Computes every point of `points` (in parallel; the order is kept). The first invalid point
/// is reported.
pub fn compute(points: &[Material]) -> Result<Vec<Row>> {
    compute_for(points, Normalization::Paper)
}

/// [`compute`] for either normalization.
pub fn compute_for(points: &[Material], norm: Normalization) -> Result<Vec<Row>> {
    points
        .par_iter()
        .map(|&Material { n, k, q }| {
            integral::coef_for(n, k, q, norm).map(|coef| Row {
                n,
                k,
                q,
                coef,
                normalization: norm,
            })
        })
        .collect()
}

/// The columns of a grid's CSV beside its parameters and its target (the default, neither: the
/// committed grids' layout).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Layout {
    /// Each value's integral and error estimate after it (`int,int_err`; a family's
    /// `<output>_err`).
    pub detail: bool,
    /// The derived inputs ([`crate::derived::column_names`], a family's `derived`) before the
    /// target, so the target stays the last column, the default one.
    pub derived: bool,
}

/// Writes the rows as CSV ([`to_csv`]) to `path` through the one atomic writer, creating its
/// folder.
pub fn save(path: &std::path::Path, rows: &[Row], layout: Layout) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::io::ensure_dir(dir)?;
    }
    crate::io::write_atomic(path, to_csv(rows, layout)?.as_bytes())
}

/// The rows as CSV: `n,k,Q,coef` and the columns `layout` adds. Values are written as the
/// shortest decimals that round-trip.
pub fn to_csv(rows: &[Row], layout: Layout) -> Result<String> {
    let Layout { detail, derived } = layout;
    // Without derived columns: n,k,Q,coef[,int,int_err] (the committed grids' layout); with
    // them: n,k,Q,<derived>[,int,int_err],coef.
    let target = target_column(
        rows.first()
            .map_or(Normalization::Paper, |r| r.normalization),
    );
    if rows
        .iter()
        .any(|r| target_column(r.normalization) != target)
    {
        return Err(crate::Error::data(
            "grid",
            "rows of two normalizations in one table",
        ));
    }
    let mut names: Vec<&str> = vec!["n", "k", "Q"];
    if derived {
        names.extend(crate::derived::column_names());
    } else {
        names.push(target);
    }
    if detail {
        names.extend(["int", "int_err"]);
    }
    if derived {
        names.push(target);
    }
    let mut table: Vec<Vec<String>> = Vec::with_capacity(rows.len());
    for r in rows {
        let mut v = vec![r.n, r.k, r.q];
        if derived {
            v.extend(crate::derived::row(r.n, r.k, r.q, r.coef.coef)?);
        } else {
            v.push(r.coef.coef);
        }
        if detail {
            v.extend([r.coef.int.value, r.coef.int.err]);
        }
        if derived {
            v.push(r.coef.coef);
        }
        table.push(v.into_iter().map(fmt_f64).collect());
    }
    crate::io::csv_text(&names, &table)
}

/// Where [`random_points_in`] draws: `k` and `Q` uniform in their ranges, `n` log-uniform in its
/// range, or, without one, log-uniform in `[k + 1, 1000]` for the drawn `k` (the paper's domain
/// rule). [`RandomDomain::default`] is the paper's full domain: `k` in [1, 5], `Q` in [0.1, 0.9].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomDomain {
    /// `n`'s range `(lo, hi)`; `None`: `[k + 1, 1000]`.
    pub n: Option<(f64, f64)>,
    /// `k`'s range.
    pub k: (f64, f64),
    /// `Q`'s range.
    pub q: (f64, f64),
}

impl Default for RandomDomain {
    fn default() -> RandomDomain {
        RandomDomain {
            n: None,
            k: PAPER_K_BOUNDS,
            q: PAPER_Q_BOUNDS,
        }
    }
}

impl RandomDomain {
    /// The domain with each range checked: both ends inside the parameter's own range
    /// ([`Material::new`]'s checks), `lo <= hi`; a typed error naming the parameter.
    pub fn new(n: Option<(f64, f64)>, k: (f64, f64), q: (f64, f64)) -> Result<RandomDomain> {
        let check = |name: &str, (lo, hi): (f64, f64), one: &dyn Fn(f64) -> Result<f64>| {
            one(lo)?;
            one(hi)?;
            if lo > hi {
                return Err(Error::param(
                    name,
                    format!("{},{}", fmt_f64(lo), fmt_f64(hi)),
                    "a range LO,HI with LO <= HI",
                ));
            }
            Ok((lo, hi))
        };
        Ok(RandomDomain {
            n: n.map(|r| check("n", r, &crate::lobe::check_n))
                .transpose()?,
            k: check("k", k, &crate::lobe::check_k)?,
            q: check("Q", q, &crate::lobe::check_q)?,
        })
    }
}

/// `count` random points of the paper's full domain ([`RandomDomain::default`]), reproducible
/// by `seed`.
pub fn random_points(count: usize, seed: u64) -> Vec<Material> {
    random_points_in(count, seed, &RandomDomain::default())
}

/// `count` random points of `domain`, reproducible by `seed` (ChaCha8; per point `k`, then `Q`,
/// then `n`).
pub fn random_points_in(count: usize, seed: u64, domain: &RandomDomain) -> Vec<Material> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let k: f64 = rng.random_range(domain.k.0..=domain.k.1);
            let q: f64 = rng.random_range(domain.q.0..=domain.q.1);
            let (lo, hi) = domain.n.unwrap_or((k + 1.0, 1000.0));
            let n = rng.random_range(lo.ln()..=hi.ln()).exp().clamp(lo, hi);
            Material { n, k, q }
        })
        .collect()
}

/// Parses a comma-separated list of numbers for the parameter `name` (`--n 1,2,3`).
pub fn parse_list(name: &str, text: &str) -> Result<Vec<f64>> {
    let vals: Vec<f64> = text
        .split(',')
        .map(crate::io::parse_number)
        .collect::<Option<_>>()
        .ok_or_else(|| {
            Error::param(
                name,
                text,
                "a comma-separated list of numbers, each representable in f64",
            )
        })?;
    if vals.is_empty() {
        return Err(Error::param(name, text, "a non-empty list of numbers"));
    }
    Ok(vals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grids_have_the_papers_size() {
        assert_eq!(Spec::paper(Range::Low).points().len(), 260);
        assert_eq!(Spec::paper(Range::High).points().len(), 325);
    }

    #[test]
    fn csv_round_trips() {
        let pts = [(50.0, 5.0, 0.5), (1.0, 3.0, 0.2)].map(Material::from);
        let rows = compute(&pts).unwrap();
        let text = to_csv(
            &rows,
            Layout {
                detail: true,
                derived: false,
            },
        )
        .unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("n,k,Q,coef,int,int_err"));
        let f: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(f[3], rows[0].coef.coef);
        assert_eq!(f[4], rows[0].coef.int.value);
    }

    #[test]
    fn lists_parse_or_name_the_parameter() {
        assert_eq!(parse_list("n", "1, 2.5,3").unwrap(), vec![1.0, 2.5, 3.0]);
        let e = parse_list("k", "1,x").unwrap_err().to_string();
        assert!(e.contains("k"), "{e}");
    }
}
