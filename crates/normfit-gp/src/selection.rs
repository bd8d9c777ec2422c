//! Tournament selection on penalized fitness, as gplearn's `_tournament`.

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
