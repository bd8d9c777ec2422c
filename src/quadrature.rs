//! Adaptive tanh-sinh (double-exponential) quadrature with an error estimate.
//!
//! Why tanh-sinh and not Gauss-Kronrod: for real `k` the energy integrand behaves like
//! `(gran - t)^k` at the lobe's cut-off, an algebraic endpoint singularity. Tanh-sinh keeps its
//! double-exponential convergence for such integrands (the substitution
//! `x = tanh(pi/2 sinh t)` crushes endpoint behaviour), while Gauss-Kronrod has to bisect
//! towards the endpoint many times. The integrand also receives each node's distances to both
//! ends, computed without cancellation, so it can evaluate `cos` near a zero as `sin` of the
//! small complement (see [`Node`]).
//!
//! The estimate is deliberately conservative: the difference between the last two levels
//! (whose error is much larger than the finer level's, as the error squares with each halving of
//! the step), plus a bound on rounding, plus the size of the truncated tails.

/// One quadrature node: the abscissa and its distances to the ends of `[lo, hi]`, each accurate
/// to a few ulps of itself (not of `x`), which matters where the integrand has a zero or a
/// singularity at an end.
#[derive(Debug, Clone, Copy)]
pub struct Node {
    /// The abscissa, `lo + from_lo`.
    pub x: f64,
    /// `x - lo`.
    pub from_lo: f64,
    /// `hi - x`.
    pub from_hi: f64,
}

/// The value of an integral with an estimate of its absolute error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The integral.
    pub value: f64,
    /// An estimate (meant as a bound) of `|value - exact|`.
    pub err: f64,
    /// How many times the integrand was evaluated.
    pub evals: usize,
}

/// Largest step parameter: `t` runs over `[-T_MAX, T_MAX]`; at `t = 6.2` the distance of a node
/// to its end is ~1e-300, so nothing representable is lost beyond it.
const T_MAX: f64 = 6.2;
/// Levels of step halving (step `2^-level`).
const MAX_LEVEL: u32 = 9;

/// Integrates `f` over `[lo, hi]` to relative tolerance `rel_tol` (relative to the value) by
/// tanh-sinh quadrature. `f` is given each node with its distances to both ends; it may assume
/// `from_lo > 0` and `from_hi > 0`. `err_per_eval` is the relative rounding error of one
/// evaluation of `f` in units of the machine epsilon (used in the rounding bound).
pub fn tanh_sinh(
    f: impl Fn(Node) -> f64,
    lo: f64,
    hi: f64,
    rel_tol: f64,
    err_per_eval: f64,
) -> Estimate {
    let half = 0.5 * (hi - lo);
    let mut evals = 0usize;
    // Sum of w f over the nodes with t = j h; `abs` tracks sum of |w f| for the rounding bound,
    // `edge` the largest |w f| at the outermost nodes (truncation of the tails).
    let mut eval_pair = |t: f64, sum: &mut f64, abs: &mut f64, edge: &mut f64| {
        let s = std::f64::consts::FRAC_PI_2 * t.sinh();
        let cosh_s = s.cosh();
        let w = std::f64::consts::FRAC_PI_2 * t.cosh() / (cosh_s * cosh_s);
        // 1 - x and 1 + x for x = tanh(s), without cancellation.
        let one_minus = 1.0 / (s.exp() * cosh_s);
        let one_plus = 2.0 - one_minus;
        let points: &[(f64, f64)] = if t == 0.0 {
            &[(1.0, 1.0)]
        } else {
            &[(one_plus, one_minus), (one_minus, one_plus)]
        };
        for &(p, m) in points {
            let from_lo = half * p;
            let from_hi = half * m;
            if from_lo <= 0.0 || from_hi <= 0.0 || !w.is_finite() || w == 0.0 {
                continue;
            }
            let x = if from_lo <= from_hi {
                lo + from_lo
            } else {
                hi - from_hi
            };
            let v = w * f(Node {
                x,
                from_lo,
                from_hi,
            });
            evals += 1;
            *sum += v;
            *abs += v.abs();
            if t.abs() > T_MAX - 0.5 {
                *edge = edge.max(v.abs());
            }
        }
    };

    let (mut sum, mut abs, mut edge) = (0.0, 0.0, 0.0f64);
    let mut j = 0.0;
    while j <= T_MAX {
        eval_pair(j, &mut sum, &mut abs, &mut edge);
        j += 1.0;
    }
    let mut h = 1.0;
    let mut prev = sum * h * half;
    let mut diff = f64::INFINITY;
    let mut value = prev;
    for level in 1..=MAX_LEVEL {
        h *= 0.5;
        let mut t = h;
        while t <= T_MAX {
            eval_pair(t, &mut sum, &mut abs, &mut edge);
            t += 2.0 * h;
        }
        value = sum * h * half;
        diff = (value - prev).abs();
        prev = value;
        if level >= 3 && diff <= rel_tol * value.abs() {
            break;
        }
    }
    let rounding = (err_per_eval + 4.0) * f64::EPSILON * abs * h * half.abs();
    let tails = 4.0 * edge * half.abs();
    Estimate {
        value,
        err: diff + rounding + tails,
        evals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_and_singular_integrands() {
        // int_0^1 x^2 = 1/3
        let e = tanh_sinh(|p| p.x * p.x, 0.0, 1.0, 1e-15, 2.0);
        assert!((e.value - 1.0 / 3.0).abs() < 1e-15, "{e:?}");
        assert!(e.err >= (e.value - 1.0 / 3.0).abs());
        // int_0^1 sqrt(1 - x) = 2/3: endpoint singularity evaluated via from_hi.
        let e = tanh_sinh(|p| p.from_hi.sqrt(), 0.0, 1.0, 1e-15, 2.0);
        assert!((e.value - 2.0 / 3.0).abs() < 1e-15, "{e:?}");
        // int_0^{pi/2} cos^0.5 = sqrt(pi) Gamma(3/4) / (2 Gamma(5/4)) = 1.19814023473559220744...
        let e = tanh_sinh(
            |p| p.from_hi.sin().sqrt(),
            0.0,
            std::f64::consts::FRAC_PI_2,
            1e-15,
            3.0,
        );
        let exact = 1.198_140_234_735_592_2;
        assert!((e.value - exact).abs() < 2e-15, "{e:?}");
        assert!(e.err >= (e.value - exact).abs());
    }
}
