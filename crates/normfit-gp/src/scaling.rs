//! Beyond gplearn (off by default): linear scaling, as Operon and Keijzer (2003) do it.
//!
//! Each program `f` is scored as `alpha + beta f(x)` with `alpha`, `beta` the weighted least
//! squares solution in closed form, so the search looks for the shape of the target and never
//! spends nodes on its offset and scale. Guarded: where `f` is not finite the prediction stays as
//! it is (the worst fitness); where `f` is constant (no variance) `beta = 0` and `alpha` is the
//! weighted mean of the target. The program a fit returns carries the scaling as nodes,
//! `add(alpha, mul(beta, f))`, which evaluate to exactly `alpha + beta * f`.

use super::functions::Function;
use super::program::{Node, Program};

/// `(alpha, beta)` minimizing `sum w (alpha + beta f - y)^2`, or `None` where `f` is not finite.
pub fn fit(f: &[f64], y: &[f64], w: Option<&[f64]>) -> Option<(f64, f64)> {
    let weight = |i: usize| w.map_or(1.0, |w| w[i]);
    let (mut sw, mut sf, mut sy) = (0.0, 0.0, 0.0);
    for i in 0..f.len() {
        if !f[i].is_finite() {
            return None;
        }
        let wi = weight(i);
        sw += wi;
        sf += wi * f[i];
        sy += wi * y[i];
    }
    if sw <= 0.0 {
        return None;
    }
    let (mf, my) = (sf / sw, sy / sw);
    let (mut sff, mut sfy) = (0.0, 0.0);
    for i in 0..f.len() {
        let (df, dy) = (f[i] - mf, y[i] - my);
        sff += weight(i) * df * df;
        sfy += weight(i) * df * dy;
    }
    let beta = sfy / sff;
    if sff > 0.0 && beta.is_finite() {
        let alpha = my - beta * mf;
        alpha.is_finite().then_some((alpha, beta))
    } else {
        Some((my, 0.0))
    }
}

/// `pred[i] = alpha + beta * pred[i]`, exactly as the wrapped program computes it.
pub fn apply(pred: &mut [f64], (alpha, beta): (f64, f64)) {
    for p in pred {
        *p = alpha + beta * *p;
    }
}

/// The program `add(alpha, mul(beta, program))`.
pub fn wrap(program: &Program, (alpha, beta): (f64, f64)) -> Program {
    let mut nodes = Vec::with_capacity(program.len() + 4);
    nodes.extend([
        Node::Func(Function::Add),
        Node::Const(alpha),
        Node::Func(Function::Mul),
        Node::Const(beta),
    ]);
    nodes.extend_from_slice(program.nodes());
    Program::from_valid(nodes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_and_beta_solve_the_weighted_least_squares_problem() {
        // Against the 2 x 2 normal equations solved directly.
        let f: Vec<f64> = (0..50)
            .map(|i| (i as f64 * 0.37).sin() + 0.1 * i as f64)
            .collect();
        let y: Vec<f64> = (0..50)
            .map(|i| 3.0 - 2.0 * f[i] + 0.01 * (i as f64).cos())
            .collect();
        let w: Vec<f64> = (0..50).map(|i| 0.5 + (i % 3) as f64).collect();
        let (a, b) = fit(&f, &y, Some(&w)).unwrap();
        let (mut s0, mut s1, mut s2, mut t0, mut t1) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..50 {
            s0 += w[i];
            s1 += w[i] * f[i];
            s2 += w[i] * f[i] * f[i];
            t0 += w[i] * y[i];
            t1 += w[i] * f[i] * y[i];
        }
        let det = s0 * s2 - s1 * s1;
        let (a_ref, b_ref) = ((t0 * s2 - s1 * t1) / det, (s0 * t1 - s1 * t0) / det);
        assert!(
            (a - a_ref).abs() < 1e-10 && (b - b_ref).abs() < 1e-10,
            "{a} {b} vs {a_ref} {b_ref}"
        );
        // The wrapped program computes exactly alpha + beta f.
        let prog = Program::parse("X0", None).unwrap();
        let cols = vec![f.clone()];
        let x = super::super::Columns::new(&cols, 50).unwrap();
        let got = super::super::Evaluator::new().eval(&wrap(&prog, (a, b)), x);
        let mut want = f.clone();
        apply(&mut want, (a, b));
        assert_eq!(got, want);
    }

    #[test]
    fn constant_and_non_finite_programs_are_guarded() {
        let y = [1.0, 2.0, 4.0];
        assert_eq!(fit(&[3.0, 3.0, 3.0], &y, None), Some((7.0 / 3.0, 0.0)));
        assert_eq!(fit(&[1.0, f64::NAN, 2.0], &y, None), None);
        assert_eq!(fit(&[1.0, 2.0, 3.0], &y, Some(&[0.0, 0.0, 0.0])), None);
    }
}
