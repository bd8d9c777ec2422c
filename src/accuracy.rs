//! How accurate a fit is where it claims to be: the energy error `|coef * 2 pi Int - 1|` over
//! Table 2's cells inside the fit's own domain (its degrees, its levels with the range's ends,
//! `n` from `k+1` to the top of its own `n` range). The report's Table 2 and the doc comments of
//! generated code both read their figures here.

use crate::error::Result;
use crate::gp::Program;
use crate::integral::{self, Normalization};
use crate::material::Material;
use crate::record::Fit;
use rayon::prelude::*;

/// A level or degree as a report prints it: six significant digits (a random domain's edge
/// 1.000050288638973 reads 1.00005), the paper's levels as they are (0.1, 2).
pub fn fmt_level(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return crate::io::fmt_f64(v);
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 17) as usize;
    let text = format!("{v:.digits$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    // Read back, the rounded text must be the value to six digits (never "0" for 1e-300).
    match text.parse::<f64>() {
        Ok(r) if r != 0.0 => text,
        _ => format!("{v:.5e}"),
    }
}

/// A max energy error above this (5% of the energy a lobe should reflect) is large for a
/// renderer's normalization: `codegen` and `report` warn ([`large_error_warning`]).
pub const LARGE_ENERGY_ERROR: f64 = 0.05;

/// A warning for fit `name` whose max energy error over its domain is `max_energy_error`, when
/// that is above [`LARGE_ENERGY_ERROR`] (or not a number: nothing was measured); `None` otherwise.
pub fn large_error_warning(name: &str, max_energy_error: f64) -> Option<String> {
    if max_energy_error.is_nan() {
        return None;
    }
    (max_energy_error > LARGE_ENERGY_ERROR).then(|| {
        format!(
            "warning: fit '{}' has a max energy error of {:.3} over its domain (above {}): a renderer using it gains or loses that share of energy; refit it (a preset with relative residuals, derived inputs) or serve its materials from another fit",
            crate::io::short(name),
            max_energy_error,
            LARGE_ENERGY_ERROR
        )
    })
}

/// The paper's published Table 2 (`Q,k,max_abs_energy_error`).
pub const TABLE2_PAPER: &str = include_str!("../data/table2_paper.csv");
/// Parses a small numeric CSV with a header into rows of fields.
pub fn parse_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
        .collect()
}

/// A published value looked up by `(Q, k)`.
pub fn published(table: &str, q: f64, k: f64) -> Option<f64> {
    parse_rows(table).into_iter().find_map(|r| {
        let (rq, rk): (f64, f64) = (r[0].parse().ok()?, r[1].parse().ok()?);
        ((rq - q).abs() < 1e-9 && rk == k)
            .then(|| r[2].parse().ok())
            .flatten()
    })
}

/// The paper's `Q` levels 0.1 ..= 0.9 inside `[lo, hi]`.
pub fn q_levels(lo: f64, hi: f64) -> Vec<f64> {
    (1..=9)
        .map(|i| i as f64 / 10.0)
        .filter(|q| *q >= lo - 1e-12 && *q <= hi + 1e-12)
        .collect()
}

/// The energy-error set of one `(Q, k)` cell: exponents `n` with the integral of the
/// normalization there.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Level.
    pub q: f64,
    /// Degree.
    pub k: f64,
    /// Exponents.
    pub n: Vec<f64>,
    /// The normalization's integral for each (`coef * 2 pi * int = 1` exactly).
    pub int: Vec<f64>,
    /// Which normalization.
    pub normalization: Normalization,
}

impl Cell {
    /// The paper's cell for `(q, k)`: the integers `n` from `n_lo` to 1000.
    pub fn new(q: f64, k: f64, n_lo: f64) -> Result<Cell> {
        Cell::span(q, k, n_lo, 1000.0, Normalization::Paper)
    }

    /// The cell for `(q, k)` over the integers `n` in `[n_lo, n_hi]` (the two ends when there
    /// is no integer between them), for `norm`.
    pub fn span(q: f64, k: f64, n_lo: f64, n_hi: f64, norm: Normalization) -> Result<Cell> {
        Cell::span_at_most(q, k, n_lo, n_hi, norm, CELL_INTEGERS)
    }

    /// [`Cell::span`] with at most `cap` values of `n` (every integer up to `cap` of them, else
    /// the first tenth of them and then log-spaced ones), and the span's ends where they are not
    /// integers (a domain that starts at n = 1.02 is measured there too).
    pub fn span_at_most(
        q: f64,
        k: f64,
        n_lo: f64,
        n_hi: f64,
        norm: Normalization,
        cap: usize,
    ) -> Result<Cell> {
        let (lo, hi) = (n_lo.ceil(), n_hi.floor());
        let mut n: Vec<f64> = if lo <= hi {
            let mut v = cell_integers(lo, hi, cap.max(10));
            if n_lo < lo {
                v.insert(0, n_lo);
            }
            if n_hi > hi {
                v.push(n_hi);
            }
            v
        } else {
            vec![n_lo, n_hi]
        };
        n.dedup();
        let int = n
            .iter()
            .map(|&n| integral::int_for(n, k, q, norm).map(|i| i.value))
            .collect::<Result<Vec<_>>>()?;
        Ok(Cell {
            q,
            k,
            n,
            int,
            normalization: norm,
        })
    }

    /// The points `(n, k, Q)`.
    pub fn points(&self) -> Vec<Material> {
        let (k, q) = (self.k, self.q);
        self.n.iter().map(|&n| Material { n, k, q }).collect()
    }

    /// Whether this is the paper's Table 2 cell: its normalization, `n` over every integer in
    /// `[k+1, 1000]`, `k` and `Q` of the paper's table.
    pub fn is_papers(&self) -> bool {
        self.normalization == Normalization::Paper
            && self.n.first() == Some(&(self.k + 1.0))
            && self.n.last() == Some(&1000.0)
            && published(TABLE2_PAPER, self.q, self.k).is_some()
    }

    /// `max_n |coef_n * 2 pi Int_n - 1|` for the coefficients `coef` (one per `n`); infinite if any
    /// is not finite.
    pub fn max_energy_error(&self, coef: &[f64]) -> f64 {
        coef.iter()
            .zip(&self.int)
            .map(|(c, i)| {
                let e = (c * 2.0 * std::f64::consts::PI * i - 1.0).abs();
                if e.is_finite() { e } else { f64::INFINITY }
            })
            .fold(0.0, f64::max)
    }
}

/// Every integer of `[lo, hi]` up to [`CELL_INTEGERS`] of them; beyond, the first
/// `CELL_INTEGERS / 10` and then log-spaced integers up to `hi` (`hi` always included), so a
/// cell over `n` up to 10^12 stays bounded.
fn cell_integers(lo: f64, hi: f64, cap: usize) -> Vec<f64> {
    if hi - lo < cap as f64 {
        return (lo as i64..=hi as i64).map(|v| v as f64).collect();
    }
    let head = cap / 10;
    let mut v: Vec<f64> = (0..head).map(|i| lo + i as f64).collect();
    let from = lo + head as f64;
    let steps = cap - head;
    let ratio = (hi / from).powf(1.0 / steps as f64);
    v.extend((0..=steps).map(|i| (from * ratio.powi(i as i32)).round().min(hi)));
    v.push(hi);
    v.dedup();
    v
}

/// The most integers a Table 2 cell takes in full (beyond, a log-spaced sample).
pub const CELL_INTEGERS: usize = 20_000;

/// The most integrals a fit's domain-wide check ([`domain_cells`]) computes: past it (a
/// record whose domain says `n` up to 1e12 at a hundred levels of `k`), each cell takes an equal
/// share, the first tenth of it consecutive integers and the rest log-spaced, and the domain's
/// text says so ([`cells_text`]).
pub const DOMAIN_INTEGRALS: usize = 200_000;

/// The integers among a cell's `n` (its ends may not be).
fn integers(c: &Cell) -> impl Iterator<Item = f64> + '_ {
    c.n.iter().copied().filter(|v| v.fract() == 0.0)
}

/// Whether a cell's `n` hold every integer of their span (else a log-spaced sample).
fn every_integer(c: &Cell) -> bool {
    match (c.n.first(), c.n.last()) {
        (Some(a), Some(b)) if a.ceil() <= b.floor() => {
            (b.floor() - a.ceil() + 1.0) as usize == integers(c).count()
        }
        _ => true,
    }
}

/// Whether a cell's span has an end that is not an integer (measured there too).
fn real_ends(c: &Cell) -> bool {
    c.n.first().is_some_and(|v| v.fract() != 0.0) || c.n.last().is_some_and(|v| v.fract() != 0.0)
}

/// The energy-error cells of a fit's whole domain, what every stated max energy error is over:
/// its degrees and levels ([`Fit::k_samples`], [`Fit::q_samples`], the range's ends included),
/// `n` over the fit's own `n` span at each `k` ([`Fit::n_span`]: from `k+1` where the fit was
/// trained on `n >= k+1` only, else from the bottom of its `n` range, below `k+1` too), its
/// ends and the integers between, its normalization.
pub fn domain_cells(fit: &Fit) -> Result<Vec<Cell>> {
    cells(fit, false)
}

/// The fit's Table 2 cells, the paper's definition: [`domain_cells`] with `n` from `k+1` (where
/// the domain starts below it, that part is left out: the report's Table 2 compares with the
/// paper's, and says so; the domain-wide figure is [`domain_cells`]'s).
pub fn table2_cells(fit: &Fit) -> Result<Vec<Cell>> {
    cells(fit, true)
}

/// Whether [`table2_cells`] leave part of the fit's domain out (some `k` whose `n` span starts
/// below `k+1`).
pub fn table2_leaves_out(fit: &Fit) -> bool {
    fit.k_samples()
        .into_iter()
        .any(|k| fit.n_span(k).is_some_and(|(lo, _)| lo < k + 1.0))
}

fn cells(fit: &Fit, from_k_plus_one: bool) -> Result<Vec<Cell>> {
    let mut specs = Vec::new();
    for q in fit.q_samples() {
        for k in fit.k_samples() {
            if let Some((lo, hi)) = fit.n_span(k) {
                let lo = if from_k_plus_one { lo.max(k + 1.0) } else { lo };
                if lo <= hi {
                    specs.push((q, k, lo, hi));
                }
            }
        }
    }
    let norm = fit.record.normalization;
    let wanted: f64 = specs
        .iter()
        .map(|&(_, _, lo, hi)| (hi.floor() - lo.ceil() + 1.0).clamp(1.0, CELL_INTEGERS as f64))
        .sum();
    let cap = if wanted > DOMAIN_INTEGRALS as f64 {
        (DOMAIN_INTEGRALS / specs.len().max(1)).max(100)
    } else {
        CELL_INTEGERS
    };
    specs
        .par_iter()
        .map(|&(q, k, lo, hi)| Cell::span_at_most(q, k, lo, hi, norm, cap))
        .collect()
}

/// The domain of `cells` in words: `k = 1..5, Q = 0.1..0.4, integer n in [k+1, 1000]`.
pub fn cells_text(cells: &[Cell]) -> String {
    let list = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v.iter()
            .map(|x| fmt_level(*x))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let n_lo: Vec<String> = cells
        .iter()
        .filter_map(|c| c.n.first().map(|n| n - c.k))
        .map(|d| d.to_string())
        .collect();
    let bottom = cells
        .iter()
        .filter_map(|c| c.n.first().copied())
        .fold(f64::INFINITY, f64::min);
    let n_from = if !n_lo.is_empty() && n_lo.iter().all(|d| d == "1") {
        "k+1".to_string()
    } else if cells
        .iter()
        .all(|c| c.n.first() == Some(&(c.k + 1.0).max(bottom)))
    {
        // From k+1, but not below the data's smallest n.
        format!("max(k+1, {})", crate::io::fmt_f64(bottom))
    } else {
        crate::io::fmt_f64(bottom)
    };
    let n_to = cells
        .iter()
        .filter_map(|c| c.n.last().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    let sampled = if cells.iter().all(every_integer) {
        String::new()
    } else {
        // The leading run of consecutive integers of the sampled cells.
        let head = cells
            .iter()
            .filter(|c| !every_integer(c))
            .map(|c| {
                let v: Vec<f64> = integers(c).collect();
                v.windows(2).take_while(|w| w[1] - w[0] == 1.0).count() + 1
            })
            .min()
            .unwrap_or(0);
        format!(" (the first {head} integers, then log-spaced ones)")
    };
    let (what, ends) = if cells.iter().any(real_ends) {
        ("n", ": its ends and the integers between")
    } else {
        ("integer n", "")
    };
    format!(
        "k = {}; Q = {}; {what} in [{n_from}, {}]{ends}{sampled}",
        list(cells.iter().map(|c| c.k).collect()),
        list(cells.iter().map(|c| c.q).collect()),
        crate::io::fmt_f64(n_to)
    )
}

/// The largest of the cells' energy errors `errors` (a NaN cell is skipped; NaN, shown as "-",
/// when there is no cell: never a 0 that reads as a perfect fit). The one rule every max energy
/// error follows.
pub fn worst(errors: impl IntoIterator<Item = f64>) -> f64 {
    errors
        .into_iter()
        .reduce(f64::max)
        .map_or(f64::NAN, |w| w.max(0.0))
}

/// The largest energy error of `program` (over `fit`'s features) on `cells` ([`worst`]).
pub fn program_max_energy_error(fit: &Fit, program: &Program, cells: &[Cell]) -> Result<f64> {
    let errors = cells
        .iter()
        .map(|c| Ok(c.max_energy_error(&fit.eval_points(program, &c.points())?)))
        .collect::<Result<Vec<f64>>>()?;
    Ok(worst(errors))
}

/// The largest energy error of `fit` over `cells` (infinite where one is not finite; NaN when
/// there is no cell).
pub fn max_energy_error(fit: &Fit, cells: &[Cell]) -> Result<f64> {
    program_max_energy_error(fit, &fit.program, cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worst_cell_is_nan_without_cells_and_infinite_with_a_non_finite_one() {
        assert!(worst([]).is_nan());
        assert_eq!(worst([0.01, 0.3, 0.2]), 0.3);
        assert_eq!(worst([0.01, f64::INFINITY]), f64::INFINITY);
    }

    #[test]
    fn levels_print_to_six_significant_digits() {
        assert_eq!(fmt_level(1.000050288638973), "1.00005");
        assert_eq!(fmt_level(0.05108246081168031), "0.0510825");
        assert_eq!(fmt_level(9.996993129502556), "9.99699");
        assert_eq!(fmt_level(0.1), "0.1");
        assert_eq!(fmt_level(2.0), "2");
        assert_eq!(fmt_level(4998.0), "4998");
        assert_eq!(fmt_level(1e-300), "1.00000e-300");
    }

    #[test]
    fn a_large_energy_error_warns_and_a_small_or_unmeasured_one_does_not() {
        assert!(large_error_warning("f", 13.0).unwrap().contains("'f'"));
        assert!(large_error_warning("f", 0.01).is_none());
        assert!(large_error_warning("f", f64::NAN).is_none());
    }
}
