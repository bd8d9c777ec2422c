//! A step of one's own in the engine's loop: truncation selection (a parent drawn uniformly from
//! the best fifth of the generation) in place of gplearn's tournament, through `Hooks::steps`.
//! `cargo run --release --example custom_step`.
//!
//! The loop composes its steps (creator, variation with its selector, local search, evaluator;
//! `normfit::gp::Steps`); a hook may replace any of them before the first generation. Everything
//! else (the parameters, the determinism for any thread count, the record) is unchanged.

use normfit::gp::random::{Rng, randint};
use normfit::gp::selection::Selector;
use normfit::gp::variation::GplearnVariation;
use normfit::prelude::*;

/// Picks uniformly among the best `fraction` of the generation (lower penalized fitness is
/// better, as for the error metrics).
struct Truncation {
    fraction: f64,
}

impl Selector for Truncation {
    fn select(&self, fitness: &[f64], rng: &mut Rng) -> usize {
        let mut order: Vec<usize> = (0..fitness.len()).collect();
        order.sort_by(|&a, &b| fitness[a].total_cmp(&fitness[b]));
        let keep = ((fitness.len() as f64 * self.fraction) as usize).clamp(1, fitness.len());
        order[randint(rng, keep)]
    }
}

fn main() -> Result<()> {
    // y = x0 * x1 + 0.5 x0 on 120 rows.
    let x0: Vec<f64> = (0..120).map(|i| f64::from(i) / 10.0).collect();
    let x1: Vec<f64> = (0..120).map(|i| f64::from((i * 7) % 13) / 4.0).collect();
    let y: Vec<f64> = x0.iter().zip(&x1).map(|(a, b)| a * b + 0.5 * a).collect();
    let cols: Vec<&[f64]> = vec![&x0, &x1];
    let x = Columns::from_slices(&cols, y.len())?;
    let params = Params {
        population_size: 300,
        generations: 15,
        random_state: Some(1),
        ..Params::default()
    };
    for truncation in [false, true] {
        let p = params.clone();
        let replace = move |s: &mut normfit::gp::Steps| {
            if truncation {
                let selector = Box::new(Truncation { fraction: 0.2 });
                s.variation = Box::new(GplearnVariation::with_selector(
                    &p,
                    s.primitives.clone(),
                    selector,
                ));
            }
        };
        let hooks = Hooks {
            steps: Some(&replace),
            ..Hooks::default()
        };
        let mut reg = SymbolicRegressor::new(params.clone());
        reg.fit_problem(&Problem::new(x, &y, None)?, hooks)?;
        let best = reg.program()?;
        println!(
            "{}: raw fitness {:.4} ({} nodes): {}",
            if truncation {
                "truncation selection"
            } else {
                "gplearn's tournament"
            },
            best.raw_fitness,
            best.program.len(),
            best.program
        );
    }
    Ok(())
}
