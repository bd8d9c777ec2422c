//! How a generation's children are made: the [`Variation`] step (gplearn's by default), then
//! the optional [`OffspringStep`]s (local search) that the loop composes.
//!
//! [`GplearnVariation`] is gplearn's `_parallel_evolve` per slot: a method draw `u`, a parent
//! by the [`Selector`] (gplearn's tournament), then crossover (with a second selection for the
//! donor) if `u < p_crossover`, else subtree, hoist or point mutation by the cumulative
//! probabilities, else reproduction.
//!
//! An [`OffspringStep`] runs on every child after variation and before scoring, with the
//! child's own random stream; the only one `Params` asks for is [`ConstantOptimization`] (beyond
//! gplearn). A step draws from the stream only when it exists, so gplearn-mirror runs keep
//! gplearn's random streams and results.

use super::eval::Columns;
pub use super::individual::{Individual, Lineage};
use super::init::{InitMethod, Primitives};
use super::operators::{crossover_at, hoist_mutation_at, point_mutation_at, subtree_mutation_at};
use super::optimize::{ConstOpt, optimize};
use super::params::Params;
use super::problem::Problem;
use super::program::Program;
use super::random::{Rng, unit};
use super::selection::{Selector, Tournament};

/// A child: its program, the parent it equals (when unchanged) and how it was made.
pub struct Child<'a> {
    /// The program.
    pub program: Program,
    /// `Some(parent)` when the child is that parent unchanged.
    pub reuse: Option<&'a Individual>,
    /// How it was made.
    pub lineage: Lineage,
}

/// The step that makes a child from the previous generation (Operon's crossover and mutation,
/// with the selection they call).
pub trait Variation: Send + Sync {
    /// One child of `parents`, whose penalized fitness is `fitness`.
    fn breed<'a>(&self, parents: &'a [Individual], fitness: &[f64], rng: &mut Rng) -> Child<'a>;
}

/// gplearn's variation operators with their probabilities.
pub struct GplearnVariation {
    selector: Box<dyn Selector>,
    prims: Primitives,
    probs: [f64; 4],
    init_depth: (usize, usize),
    init_method: InitMethod,
    p_point_replace: f64,
    max_length: Option<usize>,
}

impl GplearnVariation {
    /// The operators configured by `params` over `prims`, with gplearn's tournament.
    pub fn new(params: &Params, prims: Primitives) -> GplearnVariation {
        GplearnVariation::with_selector(
            params,
            prims,
            Box::new(Tournament {
                size: params.tournament_size,
                greater_is_better: params.metric.greater_is_better(),
            }),
        )
    }

    /// The operators configured by `params` over `prims`, choosing parents with `selector`.
    pub fn with_selector(
        params: &Params,
        prims: Primitives,
        selector: Box<dyn Selector>,
    ) -> GplearnVariation {
        GplearnVariation {
            selector,
            prims,
            probs: params.method_probs(),
            init_depth: params.init_depth,
            init_method: params.init_method,
            p_point_replace: params.p_point_replace,
            max_length: params.max_length,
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
        let probs = self.probs;
        let method = unit(rng);
        let pi = self.selector.select(pen, rng);
        let parent = &parents[pi];
        if method < probs[0] {
            let di = self.selector.select(pen, rng);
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
                &self.prims,
                self.init_depth,
                self.init_method,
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
                point_mutation_at(&parent.program, &self.prims, self.p_point_replace, rng);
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

impl Variation for GplearnVariation {
    /// One child of `parents` (whose penalized fitness is `pen`), with the parent it equals when
    /// unchanged (reproduction, or a point mutation that drew no node). Under `max_length`, an
    /// offspring longer than that is replaced by its parent (after every draw, so the random
    /// streams are the same with and without the limit).
    fn breed<'a>(&self, parents: &'a [Individual], pen: &[f64], rng: &mut Rng) -> Child<'a> {
        let (child, reuse, parent, lineage) = self.breed_raw(parents, pen, rng);
        match self.max_length {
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
