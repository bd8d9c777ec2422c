//! How a generation's children are made: gplearn's variation (the default), then the optional
//! offspring steps that the loop composes.
//!
//! [`GplearnVariation`] is gplearn's `_parallel_evolve` per slot: a method draw `u`, a parent
//! by tournament, then crossover (with a second tournament for the donor) if `u < p_crossover`,
//! else subtree, hoist or point mutation by the cumulative probabilities, else reproduction.
//!
//! An [`OffspringStep`] runs on every child after variation and before scoring, with the
//! child's own random stream; the only one today is [`ConstantOptimization`] (beyond gplearn).
//! A step draws from the stream only when it exists, so gplearn-mirror runs keep gplearn's
//! random streams and results.

use super::eval::Columns;
use super::init::Primitives;
use super::operators::{crossover, hoist_mutation, point_mutation, subtree_mutation};
use super::optimize::{ConstOpt, optimize};
use super::params::Params;
use super::problem::Problem;
use super::program::Program;
use super::random::{Rng, unit};
use super::regressor::Individual;
use super::selection::tournament;

/// gplearn's variation operators with their probabilities.
#[derive(Debug, Clone)]
pub struct GplearnVariation<'p> {
    params: &'p Params,
    prims: &'p Primitives,
    probs: [f64; 4],
}

impl<'p> GplearnVariation<'p> {
    /// The operators configured by `params` over `prims`.
    pub fn new(params: &'p Params, prims: &'p Primitives) -> GplearnVariation<'p> {
        GplearnVariation {
            params,
            prims,
            probs: params.method_probs(),
        }
    }

    /// One child of `parents` (whose penalized fitness is `pen`); `Some(parent)` when the child
    /// is that parent unchanged (reproduction, or a point mutation that drew no node). Under
    /// `max_length`, an offspring longer than that is replaced by its parent (after every draw,
    /// so the random streams are the same with and without the limit).
    pub fn breed<'a>(
        &self,
        parents: &'a [Individual],
        pen: &[f64],
        rng: &mut Rng,
    ) -> (Program, Option<&'a Individual>) {
        let (child, reuse, parent) = self.breed_raw(parents, pen, rng);
        match self.params.max_length {
            Some(m) if child.len() > m => (parent.program.clone(), Some(parent)),
            _ => (child, reuse),
        }
    }

    /// gplearn's variation: the child, whether it is the parent unchanged, and the parent.
    fn breed_raw<'a>(
        &self,
        parents: &'a [Individual],
        pen: &[f64],
        rng: &mut Rng,
    ) -> (Program, Option<&'a Individual>, &'a Individual) {
        let p = self.params;
        let probs = self.probs;
        let gib = p.metric.greater_is_better();
        let method = unit(rng);
        let parent = &parents[tournament(pen, p.tournament_size, gib, rng)];
        if method < probs[0] {
            let donor = &parents[tournament(pen, p.tournament_size, gib, rng)];
            (
                crossover(&parent.program, &donor.program, rng),
                None,
                parent,
            )
        } else if method < probs[1] {
            let child = subtree_mutation(
                &parent.program,
                self.prims,
                p.init_depth,
                p.init_method,
                rng,
            );
            (child, None, parent)
        } else if method < probs[2] {
            (hoist_mutation(&parent.program, rng), None, parent)
        } else if method < probs[3] {
            let (child, changed) =
                point_mutation(&parent.program, self.prims, p.p_point_replace, rng);
            (child, (!changed).then_some(parent), parent)
        } else {
            (parent.program.clone(), Some(parent), parent)
        }
    }
}

/// A step applied to each child after variation, before it is scored.
pub trait OffspringStep: Send + Sync {
    /// May replace `child`; returns whether it did (a changed child is scored afresh).
    fn apply(&self, child: &mut Program, problem: &Problem<'_>, rng: &mut Rng) -> bool;
}

/// Beyond gplearn: with probability `probability`, Levenberg-Marquardt on the child's constants
/// (Lamarckian: the optimized constants are written into the child).
#[derive(Debug, Clone, Copy)]
pub struct ConstantOptimization(pub ConstOpt);

impl OffspringStep for ConstantOptimization {
    fn apply(&self, child: &mut Program, problem: &Problem<'_>, rng: &mut Rng) -> bool {
        if unit(rng) < self.0.probability {
            let x: Columns<'_> = problem.x();
            *child = optimize(child, x, problem.y(), problem.w(), self.0.iterations);
            true
        } else {
            false
        }
    }
}

/// The offspring steps `params` asks for, in the order they run.
pub fn offspring_steps(params: &Params) -> Vec<Box<dyn OffspringStep>> {
    let mut steps: Vec<Box<dyn OffspringStep>> = Vec::new();
    if let Some(o) = params.optimize_constants {
        steps.push(Box::new(ConstantOptimization(o)));
    }
    steps
}
