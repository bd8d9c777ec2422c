//! Survivor selection: the [`Survivors`] step that turns a generation's parents and children
//! into the next generation and gives each member the fitness the next selections read
//! (Operon's reinserter).
//!
//! [`GplearnReplacement`] is gplearn's: the children are the next generation, each with the
//! penalized fitness `raw - c * length * sign` under the parsimony coefficient `c` (fixed, or
//! `auto`: `cov(length, fitness) / var(length)` of the children, Poli and McPhee's covariant
//! parsimony). [`Nsga2`](crate::nsga2::Nsga2) (beyond gplearn) keeps the best of parents and
//! children by non-dominated rank and crowding.

use super::fitness::{self, Metric};
use super::individual::Individual;
use super::params::Parsimony;

/// The next generation and the parsimony coefficient its fitness carries (0 where none).
pub struct Survived {
    /// The next generation, each member's `fitness` set for the next selections.
    pub population: Vec<Individual>,
    /// The parsimony coefficient of the penalized fitness (the generation's log records it).
    pub parsimony: f64,
}

/// The step that makes the next generation from `parents` (empty for the first) and their
/// `children` (scored, in slot order).
pub trait Survivors: Send + Sync {
    /// The next generation.
    fn survive(
        &self,
        parents: Vec<Individual>,
        children: Vec<Individual>,
        metric: Metric,
    ) -> Survived;
}

/// gplearn's generational replacement with its parsimony pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GplearnReplacement {
    /// The parsimony coefficient (gplearn's `parsimony_coefficient`).
    pub parsimony: Parsimony,
}

impl Survivors for GplearnReplacement {
    fn survive(&self, _: Vec<Individual>, mut children: Vec<Individual>, m: Metric) -> Survived {
        let c = match self.parsimony {
            Parsimony::Fixed(c) => c,
            Parsimony::Auto => auto_parsimony(&children),
        };
        for ind in &mut children {
            ind.fitness = m.penalized(ind.raw_fitness, c, ind.program.len());
        }
        Survived {
            population: children,
            parsimony: c,
        }
    }
}

/// gplearn's `auto` parsimony over the programs with finite fitness
/// ([`fitness::covariant_parsimony`]).
fn auto_parsimony(pop: &[Individual]) -> f64 {
    let (len, fit): (Vec<f64>, Vec<f64>) = pop
        .iter()
        .filter(|i| i.raw_fitness.is_finite())
        .map(|i| (i.program.len() as f64, i.raw_fitness))
        .unzip();
    fitness::covariant_parsimony(&len, &fit)
}
