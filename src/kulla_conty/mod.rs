//! The white furnace of GGX with Kulla-Conty multiple-scattering compensation (Kulla and Conty,
//! "Revisiting Physically Based Shading at Imageworks", 2017), built from fits of the directional
//! albedo E(mu, roughness) (`ggx-albedo`) and its average E_avg(roughness) (`ggx-albedo-avg`):
//! the check that the fits serve their use.
//!
//! The compensation lobe is `f_ms(mu_o, mu_i) = (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - E_avg))`.
//! Under a white furnace with F = 1, the light reflected towards mu_o is the single-scattering
//! albedo of the real BRDF, exact (the integral, not a fit), plus the compensation's albedo:
//!
//! `albedo(mu_o) = E_exact(mu_o) + (1 - E_fit(mu_o)) (1 - 2 int_0^1 E_fit(mu) mu dmu) / (1 - E_avg_fit)`
//!
//! which is 1 when the fits are exact. The fitted E is held in [0, 1], as a renderer holds an
//! albedo (above 1 the lobe `1 - E` would turn negative). The integral over mu uses it as a
//! renderer would, by composite Simpson's rule on 1024 intervals of the fit's mu range; below the
//! fit's lowest mu (where the fit was never trained), E is held at its value there, as a renderer
//! clamps NoV. Every point measured lies in both fits' domains.
//!
//! E_avg is either a fit of ggx-albedo-avg ([`Average::Fit`]) or the average of the held fitted
//! E itself ([`Average::OfE`], what a renderer bakes into a 1D table when its E is a formula).
//! The second makes the compensation lobe's albedo exactly `1 - E_fit(mu_o)`, so the furnace
//! measures E's own error; the first also measures how far the fitted E_avg is from the fitted
//! E's average, which at low roughness, where 1 - E_avg is 4e-5, outweighs everything.
//!
//! Per roughness level ([`Level`]) the furnace also says why: the held E's own largest error
//! (the floor no E_avg can lower), the E_avg used against the held E's average, and the band of
//! E_avg values for which every mu of the level would be within a tolerance. The compensated
//! albedo is `single + (1 - E_fit) q` with `q = escaped / (1 - E_avg)`, linear in `q`, so each
//! point bounds `q` to an interval, the level's band is their intersection, mapped back through
//! `E_avg = 1 - escaped / q`. Where it is empty no E_avg passes the level: the E must improve.

use crate::error::{Error, Result};
use crate::family::{FamilyRef, Tolerance, compute_to, lin};
use crate::record::Fit;

mod render;
pub use render::to_text;

/// One point of the furnace.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Row {
    /// Perceptual roughness (alpha = roughness^2).
    pub roughness: f64,
    /// The cosine of the view angle.
    pub mu: f64,
    /// The exact single-scattering albedo E(mu) (F = 1).
    pub single: f64,
    /// The compensated albedo with the fitted E and E_avg (1 when they are exact).
    pub compensated: f64,
}

/// One roughness level of the furnace: how far it is from 1, and what E_avg would pass it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Level {
    /// Perceptual roughness.
    pub roughness: f64,
    /// The E_avg the compensation used: the fit's, or the held E's average.
    pub e_avg: f64,
    /// The average `2 int E mu dmu` of the held fitted E (the furnace's Simpson's rule).
    pub e_avg_of_e: f64,
    /// The largest `|E_fit - E_exact|` over the level's mu (E held in [0, 1]): with E_avg the
    /// held E's average the furnace is off by exactly this.
    pub e_error: f64,
    /// The largest `|compensated - 1|` over the level's mu.
    pub worst: f64,
    /// The E_avg values in [0, 1] for which every mu of the level is within the tolerance
    /// (`[lo, hi]`); `None` where none is (then only a better E passes the level).
    pub pass: Option<(f64, f64)>,
}

/// The furnace over a grid of roughness and mu.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Furnace {
    /// The points, roughness slowest.
    pub rows: Vec<Row>,
    /// The largest `|compensated - 1|` and where.
    pub worst: Row,
    /// The largest energy loss of the uncompensated BRDF, `1 - E_exact`.
    pub worst_loss: f64,
    /// The tolerance on `|compensated - 1|` that [`Level::pass`] is for.
    pub tolerance: f64,
    /// Per roughness level, in order.
    pub by_roughness: Vec<Level>,
    /// Whether E_avg was a fit ([`Average::Fit`]) rather than the held E's average.
    pub e_avg_fitted: bool,
    /// The levels whose E_avg lies in their pass band: within the tolerance at every mu.
    pub levels_within: usize,
    /// The levels with no pass band: no E_avg would bring them within the tolerance.
    pub levels_without_band: usize,
}

/// The tolerance on `|compensated albedo - 1|`: `0 < tolerance < 1`.
pub fn check_tolerance(t: f64) -> Result<f64> {
    if t > 0.0 && t < 1.0 {
        Ok(t)
    } else {
        Err(Error::param(
            "tolerance",
            crate::io::fmt_f64(t),
            "a tolerance on |albedo - 1| with 0 < tolerance < 1",
        ))
    }
}

/// The E_avg values in [0, 1] for which `|single + (1 - e) escaped / (1 - E_avg) - 1| <= tol`
/// at every `(single, e)` of a level; `None` where none is.
pub fn pass_band(points: &[(f64, f64)], escaped: f64, tol: f64) -> Option<(f64, f64)> {
    // The ratio q = escaped / (1 - E_avg) each point allows: (1 - e) q in [1 - tol - s, 1 + tol - s].
    let (mut q_lo, mut q_hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for &(single, e) in points {
        let lost = 1.0 - e;
        let (lo, hi) = (1.0 - tol - single, 1.0 + tol - single);
        if lost > 0.0 {
            q_lo = q_lo.max(lo / lost);
            q_hi = q_hi.min(hi / lost);
        } else if !(lo <= 0.0 && 0.0 <= hi) {
            return None;
        }
    }
    if escaped <= 0.0 {
        // Nothing escapes: the lobe is 0 for every E_avg.
        return (q_lo <= 0.0 && 0.0 <= q_hi).then_some((0.0, 1.0));
    }
    // E_avg = 1 - escaped / q, increasing in q > 0; E_avg < 1 means q < infinity.
    if q_hi <= 0.0 || q_lo > q_hi {
        return None;
    }
    let lo = if q_lo <= 0.0 {
        0.0
    } else {
        (1.0 - escaped / q_lo).max(0.0)
    };
    let hi = if q_hi.is_infinite() {
        1.0
    } else {
        1.0 - escaped / q_hi
    };
    (hi >= 0.0 && lo <= hi).then_some((lo, hi))
}

/// Simpson's rule intervals for the integral over mu.
const INTERVALS: usize = 1024;

fn range_of(fit: &Fit, family: &FamilyRef, name: &str) -> Result<(f64, f64)> {
    let f = family.family();
    let i = f.param_index(name).ok_or_else(|| {
        Error::data(
            fit.path.display(),
            format!("family {}: no parameter '{name}'", f.name),
        )
    })?;
    Ok(fit.param_range(f, i))
}

fn expect_family(fit: &Fit, want: &'static crate::family::Family) -> Result<FamilyRef> {
    let name = want.name;
    match fit.family() {
        Some(f) if std::ptr::eq(f.family(), want) => Ok(f),
        other => Err(Error::data(
            fit.path.display(),
            format!(
                "field 'family': {} (expected {name})",
                other.map_or("none (a lobe fit)".to_string(), |f| f.text())
            ),
        )),
    }
}

/// Where the furnace's E_avg comes from.
#[derive(Debug, Clone, Copy)]
pub enum Average<'a> {
    /// A fit of ggx-albedo-avg.
    Fit(&'a Fit),
    /// The average `2 int E mu dmu` of the held fitted E, by the furnace's Simpson's rule.
    OfE,
}

/// The compensated white furnace at `levels` x `levels` points of roughness and mu inside the
/// fits' domains; [`Level::pass`] for `|albedo - 1| <= tolerance`.
pub fn furnace(e: &Fit, e_avg: Average, levels: usize, tolerance: f64) -> Result<Furnace> {
    let AlbedoFit {
        family: fe,
        mu: (mu_lo, mu_hi),
        roughness: (r_lo_e, r_hi_e),
    } = albedo_ranges(e)?;
    let fitted = match e_avg {
        Average::Fit(fit) => {
            let fa = expect_family(fit, crate::family::albedo_avg())?;
            let range = range_of(fit, &fa, "roughness")?;
            Some((fit, fa, range))
        }
        Average::OfE => None,
    };
    let (r_lo_a, r_hi_a) = fitted.as_ref().map_or((r_lo_e, r_hi_e), |f| f.2);
    let (r_lo, r_hi) = (r_lo_e.max(r_lo_a), r_hi_e.min(r_hi_a));
    if r_lo >= r_hi {
        return Err(Error::data(
            e.path.display(),
            format!(
                "field 'domain': the fits share no roughness range (E [{r_lo_e}, {r_hi_e}], E_avg [{r_lo_a}, {r_hi_a}])"
            ),
        ));
    }
    let grid = Grid {
        mu: (mu_lo, mu_hi),
        roughness: (r_lo, r_hi),
        levels: levels.clamp(2, 200),
        intervals: INTERVALS,
        tolerance,
    };
    let e_at = |p: &[Vec<f64>]| e.family_eval(fe.family(), p);
    let avg_at = fitted
        .as_ref()
        .map(|(fit, fa, _)| move |p: &[Vec<f64>]| fit.family_eval(fa.family(), p));
    compensated(&fe, &grid, e_at, avg_at.as_ref().map(|f| f as &EvalFn))
}

/// The averages `2 int_0^1 E mu dmu` of a held E (values at points `[mu, roughness]`) at each
/// roughness, by composite Simpson's rule on `intervals` (even) intervals of `mu`, E held at its
/// value at the lower end below it.
fn held_averages(
    e: &EvalFn,
    roughness: &[f64],
    (mu_lo, mu_hi): (f64, f64),
    intervals: usize,
) -> Result<Vec<f64>> {
    let h = (mu_hi - mu_lo) / intervals as f64;
    let nodes: Vec<Vec<f64>> = roughness
        .iter()
        .flat_map(|&r| (0..=intervals).map(move |j| vec![mu_lo + h * j as f64, r]))
        .collect();
    let values = e(&nodes)?;
    Ok(values
        .chunks(intervals + 1)
        .map(|ev| {
            let simpson: f64 = ev
                .iter()
                .enumerate()
                .map(|(j, &v)| {
                    let w = if j == 0 || j == intervals {
                        1.0
                    } else if j % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * v * (mu_lo + h * j as f64)
                })
                .sum::<f64>()
                * h
                / 3.0;
            // Held at its value at mu_lo below the fit's range: int_0^mu_lo E(mu_lo) mu dmu.
            2.0 * (simpson + ev[0] * mu_lo * mu_lo / 2.0)
        })
        .collect())
}

/// An albedo held in [0, 1], as a renderer holds it (above 1 the lobe `1 - E` would turn
/// negative).
fn hold(values: Vec<f64>) -> Vec<f64> {
    values.into_iter().map(|v| v.clamp(0.0, 1.0)).collect()
}

/// A fit of ggx-albedo's family and domain.
struct AlbedoFit {
    family: FamilyRef,
    mu: (f64, f64),
    roughness: (f64, f64),
}

/// A fit of ggx-albedo whose mu range reaches 1 (an average over mu needs it): its family and
/// its mu and roughness ranges.
fn albedo_ranges(e: &Fit) -> Result<AlbedoFit> {
    let fe = expect_family(e, crate::family::albedo())?;
    let (mu_lo, mu_hi) = range_of(e, &fe, "mu")?;
    let roughness = range_of(e, &fe, "roughness")?;
    if mu_hi < 1.0 {
        return Err(Error::data(
            e.path.display(),
            format!("field 'domain': mu up to {mu_hi}, and its average needs mu up to 1"),
        ));
    }
    Ok(AlbedoFit {
        family: fe,
        mu: (mu_lo, mu_hi),
        roughness,
    })
}

/// The levels of mu at which [`average_table`] finds the pass bands (of the E's mu range).
pub const BAND_MU_LEVELS: usize = 96;

/// The default tolerance on `|compensated albedo - 1|`: the 0.5% of a white furnace check.
pub const DEFAULT_TOLERANCE: f64 = 5e-3;

/// How far an E_avg training value may be held from the exact E_avg: `0 < within`.
pub fn check_within(d: f64) -> Result<f64> {
    if d > 0.0 && d.is_finite() {
        Ok(d)
    } else {
        Err(Error::param(
            "within",
            crate::io::fmt_f64(d),
            "a distance from the exact E_avg with 0 < within (finite)",
        ))
    }
}

/// A training table for an E_avg fit that goes with a fit of E ([`average_table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AverageTable {
    /// E_avg at each roughness: the held fitted E's average, held within `within` of the exact
    /// E_avg where that was given.
    pub e_avg: Vec<f64>,
    /// Sample weights per roughness, where asked for.
    pub weights: Option<Vec<f64>>,
}

/// The table an E_avg fit meant to go with the fit `e` of ggx-albedo is trained on (`grid
/// --family ggx-albedo-avg --average-of`): at each roughness the average `2 int E mu dmu` of
/// the fitted E, held in [0, 1] and integrated as the furnace does (what the compensation built
/// from this E needs), held within `within` of the exact E_avg `exact` where given (so that the
/// fit can stay close to the truth where the E's own average strays). `fam` is the table's
/// ggx-albedo-avg family; its visibility must be the E's; roughness outside E's domain, or an E
/// whose mu range does not reach 1, is refused.
///
/// With `band` (a tolerance), sample weights for an E_avg fit with loss residuals (`fit
/// --residuals loss`) that measure its residuals in units of the furnace's pass band: at each
/// roughness `(clamp(1 - y, 1e-4, 1e-2) / h)^2`, where `clamp(...)` is the residual's own unit
/// and `h` the distance from the table's value `y` to the nearer end of the band of E_avg for
/// which the compensation with `e` keeps every mu (at [`BAND_MU_LEVELS`] levels) within the
/// tolerance ([`pass_band`]). A residual of 1 is then the step that leaves the band. Refused
/// where the band is empty (no E_avg passes: the E must improve) or the value lies outside it.
pub fn average_table(
    e: &Fit,
    fam: &FamilyRef,
    roughness: &[f64],
    exact: &[f64],
    within: Option<f64>,
    band: Option<f64>,
) -> Result<AverageTable> {
    let AlbedoFit {
        family: fe,
        mu: (mu_lo, mu_hi),
        roughness: (r_lo, r_hi),
    } = albedo_ranges(e)?;
    if !std::ptr::eq(fam.family(), crate::family::albedo_avg()) || fam.visibility != fe.visibility {
        return Err(Error::data(
            e.path.display(),
            format!(
                "field 'family': {} (the table is of {}; an average of E is a table of ggx-albedo-avg with the same visibility)",
                fe.text(),
                fam.text()
            ),
        ));
    }
    if let Some(r) = roughness.iter().find(|r| !(r_lo..=r_hi).contains(*r)) {
        return Err(Error::data(
            e.path.display(),
            format!("field 'domain': roughness {r} is outside the fit's [{r_lo}, {r_hi}]"),
        ));
    }
    let within = within.map(check_within).transpose()?;
    let band = band.map(check_tolerance).transpose()?;
    let held = |p: &[Vec<f64>]| Ok(hold(e.family_eval(fe.family(), p)?));
    let averages = held_averages(&held, roughness, (mu_lo, mu_hi), INTERVALS)?;
    let e_avg: Vec<f64> = averages
        .iter()
        .zip(exact)
        .map(|(&a, &x)| within.map_or(a, |d| a.clamp(x - d, x + d)))
        .collect();
    let Some(tolerance) = band else {
        return Ok(AverageTable {
            e_avg,
            weights: None,
        });
    };
    let mus = lin(mu_lo, mu_hi, BAND_MU_LEVELS);
    let points: Vec<Vec<f64>> = roughness
        .iter()
        .flat_map(|&r| mus.iter().map(move |&m| vec![m, r]))
        .collect();
    let single = compute_to(&fe, &points, Tolerance::Measure)?;
    let e_at = held(&points)?;
    let n = mus.len();
    let weights = roughness
        .iter()
        .zip(&e_avg)
        .enumerate()
        .map(|(ri, (&r, &y))| {
            let pairs: Vec<(f64, f64)> = (ri * n..(ri + 1) * n)
                .map(|k| (single[k][0].0, e_at[k]))
                .collect();
            let (lo, hi) = pass_band(&pairs, 1.0 - averages[ri], tolerance).ok_or_else(|| {
                Error::data(
                    e.path.display(),
                    format!(
                        "no E_avg passes the furnace within {tolerance} at roughness {r}: this E must improve first"
                    ),
                )
            })?;
            let h = (y - lo).min(hi - y);
            if h <= 0.0 {
                return Err(Error::data(
                    e.path.display(),
                    format!(
                        "the target E_avg {y} at roughness {r} is outside the furnace's band [{lo}, {hi}] (a larger --within?)"
                    ),
                ));
            }
            let rel = h / (1.0 - y).clamp(1e-4, 1e-2);
            Ok(1.0 / (rel * rel))
        })
        .collect::<Result<Vec<f64>>>()?;
    Ok(AverageTable {
        e_avg,
        weights: Some(weights),
    })
}

/// Values at points: E at `[mu, roughness]`, E_avg at `[roughness]`.
pub type EvalFn<'a> = dyn Fn(&[Vec<f64>]) -> Result<Vec<f64>> + 'a;

/// Where the furnace is measured.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    /// The range of mu (the fitted E is held at its value at the lower end below it).
    pub mu: (f64, f64),
    /// The range of roughness.
    pub roughness: (f64, f64),
    /// Levels of each.
    pub levels: usize,
    /// Simpson's intervals over mu (even).
    pub intervals: usize,
    /// The tolerance on `|compensated - 1|` the pass bands are for (`0 < tolerance < 1`).
    pub tolerance: f64,
}

/// The furnace of any E and E_avg: `e` gives E at points `[mu, roughness]` (held in [0, 1]),
/// `e_avg` gives E_avg at points `[roughness]` (`None`: the average of the held E);
/// `fe` is the ggx-albedo family whose exact E is the single scattering.
pub fn compensated(
    fe: &FamilyRef,
    grid: &Grid,
    e: impl Fn(&[Vec<f64>]) -> Result<Vec<f64>>,
    e_avg: Option<&EvalFn>,
) -> Result<Furnace> {
    let e = |p: &[Vec<f64>]| -> Result<Vec<f64>> { Ok(hold(e(p)?)) };
    let Grid {
        mu: (mu_lo, mu_hi),
        roughness: (r_lo, r_hi),
        levels,
        intervals,
        tolerance,
    } = *grid;
    let tolerance = check_tolerance(tolerance)?;
    let intervals = (intervals.max(2) / 2) * 2;
    let roughness = lin(r_lo, r_hi, levels);
    let mus = lin(mu_lo, mu_hi, levels);
    // The exact single-scattering albedo at every point.
    let points: Vec<Vec<f64>> = roughness
        .iter()
        .flat_map(|&r| mus.iter().map(move |&m| vec![m, r]))
        .collect();
    let exact = compute_to(fe, &points, Tolerance::Measure)?;
    // The fitted E at the points and at Simpson's nodes; the fitted E_avg per roughness.
    let e_at = e(&points)?;
    let averages = held_averages(&e, &roughness, (mu_lo, mu_hi), intervals)?;
    let avg_points: Vec<Vec<f64>> = roughness.iter().map(|&r| vec![r]).collect();
    let e_avg_at = e_avg.map(|f| f(&avg_points)).transpose()?;
    let mut rows = Vec::with_capacity(points.len());
    let mut by_roughness = Vec::with_capacity(levels);
    for (ri, &r) in roughness.iter().enumerate() {
        let escaped = 1.0 - averages[ri];
        // The average of the held E: the lobe's albedo is then 1 - E(mu) itself, and where E is
        // 1 at every mu (nothing escapes) the lobe is 0.
        let lost_avg = e_avg_at.as_ref().map_or(escaped, |v| 1.0 - v[ri]);
        let ratio = if e_avg_at.is_none() && escaped <= 0.0 {
            0.0
        } else {
            escaped / lost_avg
        };
        let first = rows.len();
        for (mi, &mu) in mus.iter().enumerate() {
            let k = ri * levels + mi;
            let single = exact[k][0].0;
            let compensated = single + (1.0 - e_at[k]) * ratio;
            rows.push(Row {
                roughness: r,
                mu,
                single,
                compensated,
            });
        }
        let level = &rows[first..];
        let held = &e_at[ri * levels..(ri + 1) * levels];
        let pairs: Vec<(f64, f64)> = level
            .iter()
            .zip(held)
            .map(|(p, &e)| (p.single, e))
            .collect();
        let largest = |f: &dyn Fn(&Row, f64) -> f64| {
            level
                .iter()
                .zip(held)
                .map(|(p, &e)| f(p, e))
                .fold(0.0, f64::max)
        };
        by_roughness.push(Level {
            roughness: r,
            e_avg: 1.0 - lost_avg,
            e_avg_of_e: 1.0 - escaped,
            e_error: largest(&|p, e| (e - p.single).abs()),
            worst: largest(&|p, _| (p.compensated - 1.0).abs()),
            pass: pass_band(&pairs, escaped, tolerance),
        });
    }
    let worst = rows
        .iter()
        .copied()
        .max_by(|a, b| {
            (a.compensated - 1.0)
                .abs()
                .total_cmp(&(b.compensated - 1.0).abs())
        })
        .ok_or_else(|| Error::data("kulla-conty", "no points"))?;
    let worst_loss = rows.iter().map(|r| 1.0 - r.single).fold(0.0, f64::max);
    let levels_within = by_roughness
        .iter()
        .filter(|l| {
            l.pass
                .is_some_and(|(lo, hi)| lo <= l.e_avg && l.e_avg <= hi)
        })
        .count();
    let levels_without_band = by_roughness.iter().filter(|l| l.pass.is_none()).count();
    Ok(Furnace {
        rows,
        worst,
        worst_loss,
        tolerance,
        by_roughness,
        e_avg_fitted: e_avg.is_some(),
        levels_within,
        levels_without_band,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::Visibility;

    /// The smith-correlated family named `name`.
    fn family(f: &'static crate::family::Family) -> FamilyRef {
        FamilyRef::new(f, Some(Visibility::SmithCorrelated)).unwrap()
    }

    /// The family's exact first output at points.
    fn exact(f: &FamilyRef, p: &[Vec<f64>]) -> Result<Vec<f64>> {
        Ok(compute_to(f, p, Tolerance::Measure)?
            .into_iter()
            .map(|v| v[0].0)
            .collect())
    }

    /// `levels` x `levels` points over the report's domain, 64 Simpson intervals, 0.5%.
    fn report_domain(levels: usize) -> Grid {
        Grid {
            mu: (0.02, 1.0),
            roughness: (0.05, 1.0),
            levels,
            intervals: 64,
            tolerance: 5e-3,
        }
    }

    /// The furnace with exact E and exact E_avg over `grid`.
    fn exact_pair(grid: &Grid) -> Furnace {
        let (fe, fa) = (
            family(crate::family::albedo()),
            family(crate::family::albedo_avg()),
        );
        compensated(
            &fe,
            grid,
            |p| exact(&fe, p),
            Some(&|p: &[Vec<f64>]| exact(&fa, p)),
        )
        .unwrap()
    }

    #[test]
    fn exact_albedos_pass_the_compensated_furnace() {
        let (fe, fa) = (
            family(crate::family::albedo()),
            family(crate::family::albedo_avg()),
        );
        let grid = Grid {
            mu: (1e-3, 1.0),
            roughness: (0.3, 1.0),
            levels: 2,
            intervals: 64,
            tolerance: 5e-3,
        };
        let f = exact_pair(&grid);
        // The uncompensated BRDF loses energy; compensated with exact tables it loses none.
        assert!(f.worst_loss > 0.3, "{f:?}");
        assert!((f.worst.compensated - 1.0).abs() < 1e-3, "{f:?}");
        // A wrong E_avg (10% too high) breaks the balance: the check can fail.
        let wrong = compensated(
            &fe,
            &grid,
            |p| exact(&fe, p),
            Some(&|p: &[Vec<f64>]| Ok(exact(&fa, p)?.into_iter().map(|v| v * 1.1).collect())),
        )
        .unwrap();
        assert!((wrong.worst.compensated - 1.0).abs() > 1e-2, "{wrong:?}");
        // E_avg as the average of E: exact E passes too.
        let of_e = compensated(&fe, &grid, |p| exact(&fe, p), None).unwrap();
        assert!((of_e.worst.compensated - 1.0).abs() < 1e-3, "{of_e:?}");
    }

    #[test]
    fn with_the_average_of_e_the_furnace_measures_the_held_e_and_nothing_else() {
        let fe = family(crate::family::albedo());
        let grid = report_domain(4);
        // E off by +3e-3 (above 1 at low roughness, as a fit can be): held at 1, the
        // compensation's albedo is 1 - min(E + 3e-3, 1), so the furnace is off by at most 3e-3.
        let f = compensated(
            &fe,
            &grid,
            |p| Ok(exact(&fe, p)?.into_iter().map(|v| v + 3e-3).collect()),
            None,
        )
        .unwrap();
        for r in &f.rows {
            let held = (r.single + 3e-3).min(1.0);
            assert!(
                (r.compensated - (1.0 + r.single - held)).abs() < 1e-12,
                "{r:?}"
            );
        }
        assert!((f.worst.compensated - 1.0).abs() <= 3e-3 + 1e-12, "{f:?}");
        assert!((f.worst.compensated - 1.0).abs() > 2e-3, "{f:?}");
        // An E held at 1 everywhere lets nothing escape: no compensation, no division by 0.
        let one = compensated(&fe, &grid, |p| Ok(vec![1.0; p.len()]), None).unwrap();
        assert!(
            one.rows.iter().all(|r| r.compensated == r.single),
            "{one:?}"
        );
    }

    #[test]
    fn the_pass_band_holds_exactly_the_e_avg_that_keep_every_mu_of_a_level_within_the_tolerance() {
        let fe = family(crate::family::albedo());
        let grid = report_domain(4);
        // An E off by +2e-3: its own average passes (off by at most 2e-3); the band says which
        // other E_avg would.
        let off = |p: &[Vec<f64>]| Ok(exact(&fe, p)?.into_iter().map(|v| v + 2e-3).collect());
        let f = compensated(&fe, &grid, off, None).unwrap();
        assert_eq!(f.by_roughness.len(), 4);
        for l in &f.by_roughness {
            let (lo, hi) = l.pass.unwrap_or_else(|| panic!("{l:?}"));
            assert!(lo <= l.e_avg && l.e_avg <= hi, "{l:?}");
            assert!(
                l.e_error <= 2e-3 + 1e-12 && l.worst <= l.e_error + 1e-12,
                "{l:?}"
            );
        }
        // Each band's ends pass and just outside them fails, level by level.
        let with = |pick: &dyn Fn(&Level) -> f64| {
            let table: Vec<(f64, f64)> = f
                .by_roughness
                .iter()
                .map(|l| (l.roughness, pick(l)))
                .collect();
            let avg = move |p: &[Vec<f64>]| -> Result<Vec<f64>> {
                Ok(p.iter()
                    .map(|x| table.iter().find(|t| t.0 == x[0]).map_or(f64::NAN, |t| t.1))
                    .collect())
            };
            compensated(&fe, &grid, off, Some(&avg))
                .unwrap()
                .by_roughness
        };
        let band = |l: &Level| l.pass.unwrap();
        for (pick, passes) in [
            (&(|l: &Level| band(l).0) as &dyn Fn(&Level) -> f64, true),
            (&|l: &Level| band(l).1, true),
            (&|l: &Level| band(l).0 - 1e-4 * (1.0 - band(l).0), false),
            (&|l: &Level| band(l).1 + 1e-4 * (1.0 - band(l).1), false),
        ] {
            for (l, m) in f.by_roughness.iter().zip(with(pick)) {
                if !passes && (band(l).0 == 0.0 || band(l).1 == 1.0) {
                    continue;
                }
                assert_eq!(m.worst <= 5e-3 + 1e-12, passes, "{l:?} {m:?}");
            }
        }
        // The exact E_avg lies in every band of the exact E.
        let ex = exact_pair(&grid);
        assert!(
            ex.by_roughness.iter().all(|l| l
                .pass
                .is_some_and(|(lo, hi)| lo <= l.e_avg && l.e_avg <= hi)),
            "{ex:?}"
        );
        // An E held at 1 lets nothing escape, so nothing compensates a level that loses more
        // than the tolerance (every level here: 9e-3 at roughness 0.05, grazing).
        let one = compensated(&fe, &grid, |p| Ok(vec![1.0; p.len()]), None).unwrap();
        assert!(one.by_roughness.iter().all(|l| l.pass.is_none()), "{one:?}");
        // An E too high towards grazing and too low towards the normal: where the band is empty,
        // no E_avg on a fine scan passes either.
        let skew = |p: &[Vec<f64>]| -> Result<Vec<f64>> {
            Ok(exact(&fe, p)?
                .into_iter()
                .zip(p)
                .map(|(v, x)| if x[0] < 0.5 { v + 6e-3 } else { v - 6e-3 })
                .collect())
        };
        let sk = compensated(&fe, &grid, skew, None).unwrap();
        assert!(sk.by_roughness.iter().any(|l| l.pass.is_none()), "{sk:?}");
        for (li, l) in sk.by_roughness.iter().enumerate() {
            let rows = &sk.rows[li * 4..(li + 1) * 4];
            let points: Vec<Vec<f64>> = rows.iter().map(|r| vec![r.mu, r.roughness]).collect();
            let held: Vec<f64> = skew(&points)
                .unwrap()
                .into_iter()
                .map(|v| v.clamp(0.0, 1.0))
                .collect();
            let escaped = 1.0 - l.e_avg_of_e;
            let passes = (0..20_000).map(|i| i as f64 / 20_000.0).any(|ea| {
                rows.iter()
                    .zip(&held)
                    .all(|(r, e)| (r.single + (1.0 - e) * escaped / (1.0 - ea) - 1.0).abs() <= 5e-3)
            });
            if l.pass.is_none() {
                assert!(!passes, "{l:?}");
            }
        }
        // The tolerance is checked: a typed error, not a band of nothing.
        let bad = Grid {
            tolerance: 0.0,
            ..grid
        };
        assert!(compensated(&fe, &bad, |p| exact(&fe, p), None).is_err());
    }
}
