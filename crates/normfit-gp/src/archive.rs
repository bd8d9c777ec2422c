//! Beyond gplearn (off by default): the Pareto archive of error against length.
//!
//! The archive keeps the best program of every length seen over the run (a hall of fame by
//! length); at the end its non-dominated members, optionally with their constants optimized,
//! are rescored on all rows: no shorter program of the front has a better raw fitness.

use super::fitness::{self, Metric};
use super::individual::Individual;
use super::optimize::{ConstOpt, optimize};
use super::problem::Problem;
use super::program::Program;
use super::score::{Buffers, Scorer};
use std::collections::BTreeMap;

/// One member of the Pareto front: no shorter program has a better raw fitness.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEntry {
    /// The program.
    pub program: Program,
    /// Raw fitness on all rows.
    pub raw_fitness: f64,
    /// R^2 on all rows.
    pub r2: f64,
}

/// The best program of each length seen.
#[derive(Debug, Clone, Default)]
pub struct ParetoArchive {
    best: BTreeMap<usize, Individual>,
}

impl ParetoArchive {
    /// An empty archive.
    pub fn new() -> ParetoArchive {
        ParetoArchive::default()
    }

    /// Offers a generation's programs (those with a finite raw fitness take part).
    pub fn observe(&mut self, population: &[Individual], metric: Metric) {
        for ind in population.iter().filter(|i| i.raw_fitness.is_finite()) {
            let slot = self
                .best
                .entry(ind.program.len())
                .or_insert_with(|| ind.clone());
            if metric.better(ind.raw_fitness, slot.raw_fitness) {
                *slot = ind.clone();
            }
        }
    }

    /// The non-dominated programs, shortest first, rescored on all rows of `problem` by the
    /// run's evaluator `scorer` (their constants first optimized with five times the offspring
    /// budget when `optimize` is set).
    pub fn front(
        &self,
        problem: &Problem<'_>,
        scorer: Scorer,
        optimize_constants: Option<ConstOpt>,
        stop: &super::budget::Stop<'_>,
    ) -> Vec<FrontEntry> {
        let (x, y, w) = (problem.x(), problem.y(), problem.w());
        let metric = scorer.metric;
        let mut b = Buffers::default();
        let mut scored: Vec<FrontEntry> = self
            .best
            .values()
            .map(|ind| {
                // The constants are optimized while the budget lasts.
                let program = match optimize_constants {
                    Some(o) if !stop.now() => optimize(&ind.program, x, y, w, 5 * o.iterations),
                    _ => ind.program.clone(),
                };
                // With linear scaling, rescaled on all rows and the scaling kept as nodes.
                let s = scorer.score(&mut b, &program, (x, y, w));
                FrontEntry {
                    raw_fitness: s.raw,
                    r2: fitness::r2_score(y, &b.pred, None),
                    program: match s.scale {
                        Some(sc) => super::scaling::wrap(&program, sc),
                        None => program,
                    },
                }
            })
            .collect();
        scored.sort_by_key(|e| e.program.len());
        let mut front: Vec<FrontEntry> = Vec::new();
        for e in scored {
            if front
                .last()
                .is_none_or(|l| metric.better(e.raw_fitness, l.raw_fitness))
            {
                front.push(e);
            }
        }
        front
    }
}
