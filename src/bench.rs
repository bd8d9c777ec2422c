//! Measurements for `normfit bench`: evaluation throughput, fit speed, integrals per second.
//! Figures are meant as ratios within one run (machines are shared and noisy).

use crate::gp::init::{InitMethod, Primitives, build_program};
use crate::gp::random::program_rng;
use crate::gp::{Columns, Evaluator, Function, Program};
use rayon::prelude::*;
use std::time::Instant;

/// `count` random programs as gplearn's initial population makes them (half and half,
/// init_depth (2, 6), add/sub/mul/div, 3 features, constants in (-1, 1)).
pub fn programs(count: usize, seed: u64) -> Vec<Program> {
    let prims = Primitives {
        functions: vec![Function::Add, Function::Sub, Function::Mul, Function::Div],
        n_features: 3,
        const_range: Some((-1.0, 1.0)),
        weighted: false,
    };
    (0..count)
        .map(|i| {
            build_program(
                &prims,
                (2, 6),
                InitMethod::HalfAndHalf,
                &mut program_rng(seed, 0, i),
            )
        })
        .collect()
}

/// Deterministic pseudo-random feature columns in [0.5, 2).
pub fn columns(rows: usize) -> Vec<Vec<f64>> {
    (0..3)
        .map(|j| {
            (0..rows)
                .map(|i| {
                    let h =
                        (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64 * 0x632B_E59B);
                    0.5 + 1.5 * ((h >> 11) as f64 / (1u64 << 53) as f64)
                })
                .collect()
        })
        .collect()
}

/// Node-row evaluations per second of `progs` over `cols`, in the current rayon pool: each
/// program evaluated into a per-thread output buffer (as the engine does). Repeats until at
/// least `min_secs` have passed; returns (evaluations per second, seconds measured).
pub fn eval_throughput(progs: &[Program], cols: &[Vec<f64>], min_secs: f64) -> (f64, f64) {
    let rows = cols.first().map_or(0, Vec::len);
    let Ok(x) = Columns::new(cols, rows) else {
        return (0.0, 0.0);
    };
    let work: f64 = progs.iter().map(|p| (p.len() * rows) as f64).sum();
    let t0 = Instant::now();
    let mut reps = 0usize;
    let mut sink = 0.0;
    loop {
        sink += progs
            .par_iter()
            .map_init(
                || (Evaluator::new(), vec![0.0; rows]),
                |(ev, out), p| {
                    ev.eval_into(p, x, out);
                    out[rows / 2]
                },
            )
            .sum::<f64>();
        reps += 1;
        let secs = t0.elapsed().as_secs_f64();
        if secs >= min_secs {
            std::hint::black_box(sink);
            return (work * reps as f64 / secs, secs);
        }
    }
}

/// The constant optimizer's speed: calls of `optimize` (10 Levenberg-Marquardt iterations at
/// most) per second and Jacobian-row evaluations per second, on a 30-node program with 10
/// constants over 256 rows, for the reverse-mode tape and for the forward-mode reference.
/// Returns `[(name, calls/s, node-row derivative evaluations/s)]`.
pub fn lm_speed(min_secs: f64) -> Vec<(&'static str, f64, f64)> {
    let text = "add(mul(0.5, X0), add(div(1.2, add(X1, 0.3)), sub(mul(X2, 0.7), add(mul(0.2, \
                mul(X0, X1)), div(sub(X2, 0.9), add(1.1, add(mul(0.4, X0), mul(0.8, X2))))))))";
    let Ok(program) = Program::parse(text, None) else {
        return Vec::new();
    };
    let cols = columns(256);
    let Ok(x) = Columns::new(&cols, 256) else {
        return Vec::new();
    };
    let y: Vec<f64> = (0..256)
        .map(|i| (cols[0][i] * 1.3).sin() + cols[1][i] / (1.0 + cols[2][i]))
        .collect();
    let runs: [(&'static str, crate::gp::optimize::Optimizer); 2] = [
        ("reverse-mode tape", crate::gp::optimize::optimize),
        (
            "forward-mode reference (before)",
            crate::gp::optimize::optimize_forward,
        ),
    ];
    runs.iter()
        .map(|&(name, f)| {
            let t0 = Instant::now();
            let mut calls = 0usize;
            while t0.elapsed().as_secs_f64() < min_secs {
                std::hint::black_box(f(&program, x, &y, None, 10));
                calls += 1;
            }
            let rate = calls as f64 / t0.elapsed().as_secs_f64();
            (name, rate, rate * (program.len() * 256 * 10) as f64)
        })
        .collect()
}
