//! A family fit's error, measured where it means something: on the points of the family's
//! report domain that lie inside the fit's own training domain (never beyond it), against the
//! exact integrals. The points are a regular grid (its ends included) and a held-out random
//! sample that no fit trains on (its own seed); the exact values are computed once and shared
//! by every fit, approximation and table measured on them.

use super::{FamilyRef, Tolerance, compute_to};
use crate::error::Result;

/// The seed of the held-out points (training grids draw with other seeds).
pub const HELD_OUT_SEED: u64 = 0x6767_7831;

/// Points of a family with their exact outputs.
#[derive(Debug, Clone)]
pub struct Sample {
    /// The family and its options.
    pub family: FamilyRef,
    /// The ranges measured, one per parameter.
    pub domain: Vec<(f64, f64)>,
    /// Grid levels per parameter (the grid's points come first in `points`).
    pub grid: usize,
    /// The points: the grid (first parameter slowest), then the held-out ones.
    pub points: Vec<Vec<f64>>,
    /// The exact outputs at each point.
    pub exact: Vec<Vec<f64>>,
}

/// The largest errors of one approximation of one output.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Errors {
    /// Largest `|approx - exact|`.
    pub max_abs: f64,
    /// Largest `|approx - exact| / |exact|` where `|exact| >= 1e-3` (an energy below that is
    /// dark; its relative error says nothing).
    pub max_rel: f64,
    /// Root mean square of `approx - exact`.
    pub rms: f64,
    /// The point of the largest absolute error (first parameter, second).
    pub at: [f64; 2],
}

impl Sample {
    /// `grid` levels per parameter over `domain` and `held_out` random points in it.
    pub fn new(
        family: FamilyRef,
        domain: Vec<(f64, f64)>,
        grid: usize,
        held_out: usize,
    ) -> Result<Sample> {
        use rand::{Rng as _, SeedableRng as _};
        let grid = grid.max(2);
        let axes: Vec<Vec<f64>> = domain
            .iter()
            .map(|&(lo, hi)| {
                (0..grid)
                    .map(|i| {
                        if i + 1 == grid {
                            hi
                        } else {
                            lo + (hi - lo) * i as f64 / (grid - 1) as f64
                        }
                    })
                    .collect()
            })
            .collect();
        let mut points: Vec<Vec<f64>> = match axes.as_slice() {
            [a] => a.iter().map(|x| vec![*x]).collect(),
            [a, b] => a
                .iter()
                .flat_map(|x| b.iter().map(move |y| vec![*x, *y]))
                .collect(),
            _ => Vec::new(),
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(HELD_OUT_SEED);
        points.extend((0..held_out).map(|_| {
            domain
                .iter()
                .map(|&(lo, hi)| {
                    if hi > lo {
                        rng.random_range(lo..=hi)
                    } else {
                        lo
                    }
                })
                .collect::<Vec<f64>>()
        }));
        let exact = compute_to(&family, &points, Tolerance::Measure)?
            .into_iter()
            .map(|v| v.into_iter().map(|(x, _)| x).collect())
            .collect();
        Ok(Sample {
            family,
            domain,
            grid,
            points,
            exact,
        })
    }

    /// The errors of `approx` (one value per point) against output `output`.
    pub fn errors(&self, approx: &[f64], output: usize) -> Errors {
        let mut e = Errors {
            max_abs: 0.0,
            max_rel: 0.0,
            rms: 0.0,
            at: [f64::NAN; 2],
        };
        let mut sum = 0.0;
        for ((p, want), got) in self.points.iter().zip(&self.exact).zip(approx) {
            let want = want[output];
            let d = (got - want).abs();
            // A non-finite prediction is the worst error there is.
            let d = if d.is_finite() { d } else { f64::INFINITY };
            if d > e.max_abs || e.at[0].is_nan() {
                e.max_abs = e.max_abs.max(d);
                e.at = [p[0], p.get(1).copied().unwrap_or(f64::NAN)];
            }
            if want.abs() >= 1e-3 {
                e.max_rel = e.max_rel.max(d / want.abs());
            }
            sum += d * d;
        }
        e.rms = (sum / approx.len().max(1) as f64).sqrt();
        e
    }

    /// The absolute error of `approx` on the grid, `[i][j]` at level `i` of the first
    /// parameter and `j` of the second (a one-parameter family: one row).
    pub fn grid_errors(&self, approx: &[f64], output: usize) -> Vec<Vec<f64>> {
        let cells = if self.domain.len() == 2 {
            self.grid * self.grid
        } else {
            self.grid
        };
        let d: Vec<f64> = (0..cells.min(approx.len()))
            .map(|i| (approx[i] - self.exact[i][output]).abs())
            .collect();
        if self.domain.len() == 2 {
            d.chunks(self.grid).map(<[f64]>::to_vec).collect()
        } else {
            vec![d]
        }
    }
}
