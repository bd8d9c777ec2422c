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
pub use super::individual::{Individual, Lineage};
use super::init::Primitives;
use super::operators::{crossover_at, hoist_mutation_at, point_mutation_at, subtree_mutation_at};
use super::optimize::{ConstOpt, optimize};
use super::params::Params;
use super::problem::Problem;
use super::program::Program;
use super::random::{Rng, unit};
use super::selection::tournament;

/// A child: its program, the parent it equals (when unchanged) and how it was made.
pub struct Child<'a> {
    /// The program.
    pub program: Program,
    /// `Some(parent)` when the child is that parent unchanged.
    pub reuse: Option<&'a Individual>,
    /// How it was made.
    pub lineage: Lineage,
}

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

    /// One child of `parents` (whose penalized fitness is `pen`), with the parent it equals when
    /// unchanged (reproduction, or a point mutation that drew no node). Under `max_length`, an
    /// offspring longer than that is replaced by its parent (after every draw, so the random
    /// streams are the same with and without the limit).
    pub fn breed<'a>(&self, parents: &'a [Individual], pen: &[f64], rng: &mut Rng) -> Child<'a> {
        let (child, reuse, parent, lineage) = self.breed_raw(parents, pen, rng);
        match self.params.max_length {
            Some(m) if child.len() > m => Child {
                program: parents[parent].program.clone(),
                reuse: Some(&parents[parent]),
                lineage: Lineage::Reproduction { parent },
            },
            _ => Child {
                program: child,
                reuse,
                lineage,
            },
        }
    }

    /// gplearn's variation: the child, whether it is the parent unchanged, the parent's index
    /// and the lineage.
    fn breed_raw<'a>(
        &self,
        parents: &'a [Individual],
        pen: &[f64],
        rng: &mut Rng,
    ) -> (Program, Option<&'a Individual>, usize, Lineage) {
        let p = self.params;
        let probs = self.probs;
        let gib = p.metric.greater_is_better();
        let method = unit(rng);
        let pi = tournament(pen, p.tournament_size, gib, rng);
        let parent = &parents[pi];
        if method < probs[0] {
            let di = tournament(pen, p.tournament_size, gib, rng);
            let (child, removed, donated) =
                crossover_at(&parent.program, &parents[di].program, rng);
            let lineage = Lineage::Crossover {
                parent: pi,
                removed,
                donor: di,
                donated,
            };
            (child, None, pi, lineage)
        } else if method < probs[1] {
            let (child, removed) = subtree_mutation_at(
                &parent.program,
                self.prims,
                p.init_depth,
                p.init_method,
                rng,
            );
            (
                child,
                None,
                pi,
                Lineage::SubtreeMutation {
                    parent: pi,
                    removed,
                },
            )
        } else if method < probs[2] {
            let (child, removed) = hoist_mutation_at(&parent.program, rng);
            (
                child,
                None,
                pi,
                Lineage::HoistMutation {
                    parent: pi,
                    removed,
                },
            )
        } else if method < probs[3] {
            let (child, mutated) =
                point_mutation_at(&parent.program, self.prims, p.p_point_replace, rng);
            let reuse = mutated.is_empty().then_some(parent);
            (
                child,
                reuse,
                pi,
                Lineage::PointMutation {
                    parent: pi,
                    mutated,
                },
            )
        } else {
            (
                parent.program.clone(),
                Some(parent),
                pi,
                Lineage::Reproduction { parent: pi },
            )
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
