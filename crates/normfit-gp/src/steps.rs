//! The steps a run composes, in Operon's shape: a [`Creator`] for the first generation, a
//! [`Variation`] (with the [`Selector`](crate::selection::Selector) it calls) for every later
//! child, the [`OffspringStep`]s (local search) on each child, the evaluator that scores it
//! ([`Scorer`]) and the [`Survivors`] step that makes the next generation (Operon's reinserter). The loop (`regressor`) knows only these objects; what [`Params`] asks for is
//! turned into them once, here ([`Steps::from_params`]), so a feature beyond gplearn is a step
//! the loop calls, not a flag tested inside it.
//!
//! A caller replaces or adds steps through [`Hooks::steps`](crate::Hooks::steps): e.g. another
//! selector ([`GplearnVariation::with_selector`] over [`Steps::primitives`]) or a local search
//! of its own (`examples/custom_step.rs`).

use crate::init::{Creator, GplearnCreator, Primitives};
use crate::params::Params;
use crate::score::Scorer;
use crate::survivors::{GplearnReplacement, Survivors};
use crate::variation::{ConstantOptimization, GplearnVariation, OffspringStep, Variation};

/// The steps of one run.
pub struct Steps {
    /// What the run's programs are made of (the function set, the features, the constants),
    /// for a step built by the caller (e.g. [`GplearnVariation::with_selector`]).
    pub primitives: Primitives,
    /// Makes the first generation's programs.
    pub creator: Box<dyn Creator>,
    /// Makes every later child from the previous generation.
    pub variation: Box<dyn Variation>,
    /// Runs on every child after variation, before it is scored, in this order.
    pub local_search: Vec<Box<dyn OffspringStep>>,
    /// Scores children (and the final programs).
    pub evaluator: Scorer,
    /// Makes the next generation from the parents and the scored children (gplearn's
    /// replacement with parsimony, or NSGA-II's survivors).
    pub survivors: Box<dyn Survivors>,
}

impl Steps {
    /// The steps `params` asks for over `n_features` feature columns: gplearn's creator and
    /// variation with its tournament, constant optimization with `optimize_constants`, the
    /// scorer with `metric` and `linear_scaling`, gplearn's replacement with
    /// `parsimony_coefficient` (NSGA-II's survivors with `nsga2`).
    pub fn from_params(params: &Params, n_features: usize) -> Steps {
        let prims = Primitives {
            functions: params.function_set.clone(),
            n_features,
            const_range: params.const_range,
            weighted: params.weighted_variables,
        };
        let mut local_search: Vec<Box<dyn OffspringStep>> = Vec::new();
        if let Some(o) = params.optimize_constants {
            local_search.push(Box::new(ConstantOptimization(o)));
        }
        Steps {
            creator: Box::new(GplearnCreator {
                prims: prims.clone(),
                init_depth: params.init_depth,
                method: params.init_method,
            }),
            variation: Box::new(GplearnVariation::new(params, prims.clone())),
            primitives: prims,
            local_search,
            evaluator: Scorer {
                metric: params.metric,
                linear_scaling: params.linear_scaling,
            },
            survivors: if params.nsga2 {
                Box::new(crate::nsga2::Nsga2 {
                    population_size: params.population_size,
                })
            } else {
                Box::new(GplearnReplacement {
                    parsimony: params.parsimony_coefficient,
                })
            },
        }
    }
}
