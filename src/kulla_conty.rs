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

use crate::error::{Error, Result};
use crate::family::{FamilyRef, Tolerance, compute_to};
use crate::record::Fit;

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

/// The furnace over a grid of roughness and mu.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Furnace {
    /// The points, roughness slowest.
    pub rows: Vec<Row>,
    /// The largest `|compensated - 1|` and where.
    pub worst: Row,
    /// The largest energy loss of the uncompensated BRDF, `1 - E_exact`.
    pub worst_loss: f64,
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

fn expect_family(fit: &Fit, name: &str) -> Result<FamilyRef> {
    match fit.family() {
        Some(f) if f.family().name == name => Ok(f),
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
/// fits' domains.
pub fn furnace(e: &Fit, e_avg: Average, levels: usize) -> Result<Furnace> {
    let fe = expect_family(e, "ggx-albedo")?;
    let (mu_lo, mu_hi) = range_of(e, &fe, "mu")?;
    let (r_lo_e, r_hi_e) = range_of(e, &fe, "roughness")?;
    let fitted = match e_avg {
        Average::Fit(fit) => {
            let fa = expect_family(fit, "ggx-albedo-avg")?;
            let range = range_of(fit, &fa, "roughness")?;
            Some((fit, fa, range))
        }
        Average::OfE => None,
    };
    let (r_lo_a, r_hi_a) = fitted.as_ref().map_or((r_lo_e, r_hi_e), |f| f.2);
    let (r_lo, r_hi) = (r_lo_e.max(r_lo_a), r_hi_e.min(r_hi_a));
    if r_lo >= r_hi || mu_hi < 1.0 {
        return Err(Error::data(
            e.path.display(),
            format!(
                "field 'domain': the fits share no roughness range with mu up to 1 (roughness [{r_lo}, {r_hi}], mu [{mu_lo}, {mu_hi}])"
            ),
        ));
    }
    let grid = Grid {
        mu: (mu_lo, mu_hi),
        roughness: (r_lo, r_hi),
        levels: levels.clamp(2, 200),
        intervals: INTERVALS,
    };
    let e_at = |p: &[Vec<f64>]| e.family_eval(fe.family(), p);
    let avg_at = fitted
        .as_ref()
        .map(|(fit, fa, _)| move |p: &[Vec<f64>]| fit.family_eval(fa.family(), p));
    compensated(&fe, &grid, e_at, avg_at.as_ref().map(|f| f as &EvalFn))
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
    let e = |p: &[Vec<f64>]| -> Result<Vec<f64>> {
        Ok(e(p)?.into_iter().map(|v| v.clamp(0.0, 1.0)).collect())
    };
    let Grid {
        mu: (mu_lo, mu_hi),
        roughness: (r_lo, r_hi),
        levels,
        intervals,
    } = *grid;
    let intervals = (intervals.max(2) / 2) * 2;
    let level = |lo: f64, hi: f64, i: usize| {
        if i + 1 == levels {
            hi
        } else {
            lo + (hi - lo) * i as f64 / (levels - 1) as f64
        }
    };
    let roughness: Vec<f64> = (0..levels).map(|i| level(r_lo, r_hi, i)).collect();
    let mus: Vec<f64> = (0..levels).map(|i| level(mu_lo, mu_hi, i)).collect();
    // The exact single-scattering albedo at every point.
    let points: Vec<Vec<f64>> = roughness
        .iter()
        .flat_map(|&r| mus.iter().map(move |&m| vec![m, r]))
        .collect();
    let exact = compute_to(fe, &points, Tolerance::Measure)?;
    // The fitted E at the points and at Simpson's nodes; the fitted E_avg per roughness.
    let e_at = e(&points)?;
    let h = (mu_hi - mu_lo) / intervals as f64;
    let nodes: Vec<Vec<f64>> = roughness
        .iter()
        .flat_map(|&r| (0..=intervals).map(move |j| vec![mu_lo + h * j as f64, r]))
        .collect();
    let e_nodes = e(&nodes)?;
    let avg_points: Vec<Vec<f64>> = roughness.iter().map(|&r| vec![r]).collect();
    let e_avg_at = e_avg.map(|f| f(&avg_points)).transpose()?;
    let mut rows = Vec::with_capacity(points.len());
    for (ri, &r) in roughness.iter().enumerate() {
        let ev = &e_nodes[ri * (intervals + 1)..(ri + 1) * (intervals + 1)];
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
        let below = ev[0] * mu_lo * mu_lo / 2.0;
        let escaped = 1.0 - 2.0 * (simpson + below);
        // The average of the held E: the lobe's albedo is then 1 - E(mu) itself, and where E is
        // 1 at every mu (nothing escapes) the lobe is 0.
        let lost_avg = e_avg_at.as_ref().map_or(escaped, |v| 1.0 - v[ri]);
        let ratio = if e_avg_at.is_none() && escaped <= 0.0 {
            0.0
        } else {
            escaped / lost_avg
        };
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
    Ok(Furnace {
        rows,
        worst,
        worst_loss,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::{Visibility, by_name};

    /// The smith-correlated family named `name`.
    fn family(name: &str) -> FamilyRef {
        FamilyRef::new(by_name(name).unwrap(), Some(Visibility::SmithCorrelated)).unwrap()
    }

    /// The family's exact first output at points.
    fn exact(f: &FamilyRef, p: &[Vec<f64>]) -> Result<Vec<f64>> {
        Ok(compute_to(f, p, Tolerance::Measure)?
            .into_iter()
            .map(|v| v[0].0)
            .collect())
    }

    #[test]
    fn exact_albedos_pass_the_compensated_furnace() {
        let (fe, fa) = (family("ggx-albedo"), family("ggx-albedo-avg"));
        let grid = Grid {
            mu: (1e-3, 1.0),
            roughness: (0.3, 1.0),
            levels: 2,
            intervals: 64,
        };
        let f = compensated(
            &fe,
            &grid,
            |p| exact(&fe, p),
            Some(&|p: &[Vec<f64>]| exact(&fa, p)),
        )
        .unwrap();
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
        let fe = family("ggx-albedo");
        let grid = Grid {
            mu: (0.02, 1.0),
            roughness: (0.05, 1.0),
            levels: 4,
            intervals: 64,
        };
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
}
