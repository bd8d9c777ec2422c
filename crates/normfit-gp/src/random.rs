//! Random streams: one independent ChaCha8 stream per (seed, generation, program index).
//!
//! gplearn draws one seed per program from a single generator; we derive each program's stream
//! from `(random_state, generation, index)` directly, so the result cannot depend on which
//! thread made which program, or on how many threads there are.

use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generator type of the engine.
pub type Rng = ChaCha8Rng;

/// SplitMix64 finalizer: decorrelates nearby seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream of program `index` in generation `generation` of a run seeded `seed`.
pub fn program_rng(seed: u64, generation: usize, index: usize) -> Rng {
    let mut key = [0u8; 32];
    let mut s = seed;
    for chunk in key.chunks_mut(8) {
        s = mix(s);
        chunk.copy_from_slice(&s.to_le_bytes());
    }
    let mut rng = ChaCha8Rng::from_seed(key);
    rng.set_stream(((generation as u64) << 32) | index as u64);
    rng
}

/// numpy's `randint(n)`: uniform on `0..n`.
pub fn randint(rng: &mut Rng, n: usize) -> usize {
    rng.random_range(0..n)
}

/// numpy's `uniform(lo, hi)`: `lo + (hi - lo) * U[0, 1)`.
pub fn uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// `U[0, 1)`.
pub fn unit(rng: &mut Rng) -> f64 {
    rng.random::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| program_rng(7, 3, 5).random()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut r1 = program_rng(7, 3, 5);
        let mut r2 = program_rng(7, 3, 6);
        let mut r3 = program_rng(7, 4, 5);
        let mut r4 = program_rng(8, 3, 5);
        let x: u64 = r1.random();
        assert_ne!(x, r2.random::<u64>());
        assert_ne!(x, r3.random::<u64>());
        assert_ne!(x, r4.random::<u64>());
    }
}
