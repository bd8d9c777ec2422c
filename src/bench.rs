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
