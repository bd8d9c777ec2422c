//! A chi-square goodness-of-fit test of a direction sampler against the pdf it claims, as
//! renderers test theirs (Mitsuba's `chi2.ChiSquareTest`, PBRT's sampling tests), written here
//! independently of normfit's samplers: cells over `(cos theta, phi)` of the cap the samples
//! should lie in, expected counts from integrating the claimed pdf over each cell
//! (Gauss-Legendre), cells expected below 5 pooled (smallest first), the statistic's p-value
//! from the chi-square distribution (statrs). A sample outside the cap, or where the claimed pdf
//! is zero, makes the statistic infinite.

use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::PI;

/// The outcome of one test.
#[derive(Debug, Clone, Copy)]
pub struct Outcome {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// The claimed pdf's integral over the cap (1 for a normalized pdf).
    pub integral: f64,
    /// Samples outside the cap.
    pub outside: usize,
}

/// 8-point Gauss-Legendre on [-1, 1].
const GL_X: [f64; 8] = [
    -0.960_289_856_497_536_2,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_2,
];
const GL_W: [f64; 8] = [
    0.101_228_536_290_376_26,
    0.222_381_034_453_374_47,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_47,
    0.101_228_536_290_376_26,
];

/// Tests `dirs` (unit directions, z along the lobe's axis) against `pdf(cos_theta)` (per solid
/// angle, symmetric in phi) on the cap `cos_theta >= cos_max`, with `n_mu` cells uniform in
/// `cos_theta` (uniform in solid angle) and `n_phi` in phi. A direction within `tol` (in units
/// of the cap's width in `cos_theta`) outside the cap counts in its edge cell (the rounding of
/// f32 samplers).
pub fn test(
    dirs: &[[f64; 3]],
    pdf: &dyn Fn(f64) -> f64,
    cos_max: f64,
    n_mu: usize,
    n_phi: usize,
    tol: f64,
) -> Outcome {
    let width = 1.0 - cos_max;
    let mut observed = vec![0.0f64; n_mu * n_phi];
    let mut outside = 0usize;
    for d in dirs {
        // 1 - cos(theta) = sin^2 / (1 + cos), accurate for narrow lobes (whose cos rounds).
        let norm2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let mu = d[2] / norm2.sqrt();
        let one_minus = if mu > 0.0 {
            (d[0] * d[0] + d[1] * d[1]) / norm2 / (1.0 + mu)
        } else {
            1.0 - mu
        };
        let z = one_minus / width;
        if !(z.is_finite() && (-tol..=1.0 + tol).contains(&z)) {
            outside += 1;
            continue;
        }
        let z = z.clamp(0.0, 1.0);
        let phi = d[1].atan2(d[0]).rem_euclid(2.0 * PI);
        let i = ((z * n_mu as f64) as usize).min(n_mu - 1);
        let j = ((phi / (2.0 * PI) * n_phi as f64) as usize).min(n_phi - 1);
        observed[i * n_phi + j] += 1.0;
    }
    // The claimed probability of each cos-theta band: 2 pi integral pdf d mu.
    let sub = 32;
    let mut band = vec![0.0f64; n_mu];
    for (i, b) in band.iter_mut().enumerate() {
        let (z0, z1) = (i as f64 / n_mu as f64, (i + 1) as f64 / n_mu as f64);
        let h = (z1 - z0) / sub as f64;
        let mut s = 0.0;
        for k in 0..sub {
            let mid = z0 + (k as f64 + 0.5) * h;
            for (x, w) in GL_X.iter().zip(GL_W) {
                let z = mid + 0.5 * h * x;
                s += w * 0.5 * h * pdf(1.0 - z * width);
            }
        }
        *b = 2.0 * PI * width * s;
    }
    let integral: f64 = band.iter().sum();
    let total = dirs.len() as f64;
    let mut cells: Vec<(f64, f64)> = (0..n_mu * n_phi)
        .map(|c| (band[c / n_phi] / n_phi as f64 * total, observed[c]))
        .collect();
    if outside > 0 || cells.iter().any(|&(e, o)| e <= 0.0 && o > 0.0) {
        return Outcome {
            statistic: f64::INFINITY,
            dof: 0,
            p_value: 0.0,
            integral,
            outside,
        };
    }
    // Pool the cells expected below 5, smallest first.
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut pooled: Vec<(f64, f64)> = Vec::new();
    let (mut pe, mut po) = (0.0, 0.0);
    for (e, o) in cells {
        if e >= 5.0 && pe == 0.0 {
            pooled.push((e, o));
            continue;
        }
        pe += e;
        po += o;
        if pe >= 5.0 {
            pooled.push((pe, po));
            pe = 0.0;
            po = 0.0;
        }
    }
    if pe > 0.0 {
        match pooled.last_mut() {
            Some(last) => {
                last.0 += pe;
                last.1 += po;
            }
            None => pooled.push((pe, po)),
        }
    }
    let statistic: f64 = pooled.iter().map(|&(e, o)| (o - e) * (o - e) / e).sum();
    let dof = pooled.len().saturating_sub(1).max(1);
    let p_value = ChiSquared::new(dof as f64).map_or(0.0, |d| d.sf(statistic));
    Outcome {
        statistic,
        dof,
        p_value,
        integral,
        outside,
    }
}

/// The per-test significance of `tests` tests at a family-wise significance `alpha` (Sidak).
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests as f64)
}
