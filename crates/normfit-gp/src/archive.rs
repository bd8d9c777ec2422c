//! Beyond gplearn (off by default): the Pareto archive of error against size.
//!
//! The archive keeps the best program of every size seen over the run (a hall of fame by size,
//! as PySR keeps one per complexity); at the end its non-dominated members, optionally with
//! their constants optimized, are rescored on all rows: no smaller program of the front has a
//! better raw fitness. Size is the node count (`pareto`), or with `nsga2` the operations as
//! evaluated ([`Individual::ops`]), the search's own size objective.

use super::fitness::{self, Metric};
use super::individual::Individual;
use super::optimize::{ConstOpt, optimize};
use super::problem::Problem;
use super::program::Program;
use super::score::{Buffers, Scorer};
use std::collections::BTreeMap;

/// One member of the Pareto front: no smaller program has a better error.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEntry {
    /// The program (linear scaling, if any, written into it).
    pub program: Program,
    /// Raw fitness on all rows.
    pub raw_fitness: f64,
    /// R^2 on all rows.
    pub r2: f64,
    /// Operations as the program is evaluated ([`Program::ops`], its scaling included).
    pub ops: usize,
    /// With `nsga2` and `polish`: the largest residual on all rows after the member's minimax
    /// polish (the polish's measure), by which the front is then non-dominated.
    pub max_residual: Option<f64>,
}

/// What the archive counts as a program's size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Size {
    /// Nodes, as gplearn's `length_` (`pareto`).
    #[default]
    Nodes,
    /// Operations as evaluated, scaling included (`nsga2`).
    Ops,
}

impl Size {
    /// The size of `ind` by this measure.
    pub fn of(self, ind: &Individual) -> usize {
        match self {
            Size::Nodes => ind.program.len(),
            Size::Ops => ind.ops(),
        }
    }

    /// The size of a program as it predicts (scaling written into it).
    fn of_program(self, p: &Program) -> usize {
        match self {
            Size::Nodes => p.len(),
            Size::Ops => p.ops(),
        }
    }
}

/// The best program of each size seen.
#[derive(Debug, Clone, Default)]
pub struct ParetoArchive {
    size: Size,
    best: BTreeMap<usize, Individual>,
}

impl ParetoArchive {
    /// An empty archive keyed by `size`.
    pub fn new(size: Size) -> ParetoArchive {
        ParetoArchive {
            size,
            best: BTreeMap::new(),
        }
    }

    /// Offers a generation's programs (those with a finite raw fitness take part).
    pub fn observe(&mut self, population: &[Individual], metric: Metric) {
        for ind in population.iter().filter(|i| i.raw_fitness.is_finite()) {
            let slot = self
                .best
                .entry(self.size.of(ind))
                .or_insert_with(|| ind.clone());
            if metric.better(ind.raw_fitness, slot.raw_fitness) {
                *slot = ind.clone();
            }
        }
    }

    /// The non-dominated programs, smallest first, rescored on all rows of `problem` by the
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
        let mut b = Buffers::default();
        let scored: Vec<FrontEntry> = self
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
                let program = match s.scale {
                    Some(sc) => super::scaling::wrap(&program, sc),
                    None => program,
                };
                FrontEntry {
                    raw_fitness: s.raw,
                    r2: fitness::r2_score(y, &b.pred, None),
                    ops: program.ops(),
                    max_residual: None,
                    program,
                }
            })
            .collect();
        non_dominated(scored, self.size, |a, b| {
            scorer.metric.better(a.raw_fitness, b.raw_fitness)
        })
    }
}

/// The members of `entries` that no smaller one (by `size`) beats, smallest first, where
/// `better(a, b)` says `a` is strictly better than `b` (ties in size: the first listed).
pub fn non_dominated(
    mut entries: Vec<FrontEntry>,
    size: Size,
    better: impl Fn(&FrontEntry, &FrontEntry) -> bool,
) -> Vec<FrontEntry> {
    entries.sort_by_key(|e| size.of_program(&e.program));
    let mut front: Vec<FrontEntry> = Vec::new();
    for e in entries {
        if front.last().is_none_or(|l| better(&e, l)) {
            front.push(e);
        }
    }
    front
}
