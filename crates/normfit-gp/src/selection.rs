//! Selection: the [`Selector`] step that picks parents, and gplearn's `_tournament` on
//! penalized fitness ([`Tournament`], [`tournament`]).

use super::random::{Rng, randint};

/// Draws `size` contenders uniformly with replacement and returns the index of the best by
/// `fitness` (penalized); ties go to the contender drawn first (numpy's argmin / argmax).
pub fn tournament(fitness: &[f64], size: usize, greater_is_better: bool, rng: &mut Rng) -> usize {
    let mut best = randint(rng, fitness.len());
    for _ in 1..size {
        let c = randint(rng, fitness.len());
        let better = if greater_is_better {
            fitness[c] > fitness[best]
        } else {
            fitness[c] < fitness[best]
        };
        if better {
            best = c;
        }
    }
    best
}

/// The step that picks a parent from a generation by its penalized fitness (Operon's selector).
pub trait Selector: Send + Sync {
    /// The index of the chosen parent in `fitness` (one entry per program, penalized).
    fn select(&self, fitness: &[f64], rng: &mut Rng) -> usize;
}

/// gplearn's tournament ([`tournament`]) of `size` contenders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tournament {
    /// Contenders per tournament (gplearn's `tournament_size`).
    pub size: usize,
    /// Whether the metric's larger values are better.
    pub greater_is_better: bool,
}

impl Selector for Tournament {
    fn select(&self, fitness: &[f64], rng: &mut Rng) -> usize {
        tournament(fitness, self.size, self.greater_is_better, rng)
    }
}
