//! Seed derivation. There is no global RNG: every random stream is a Xoshiro256++ seeded
//! from (run seed, generation, epoch, stream), where the stream is an agent id or one of the
//! named streams below. Streams are independent of thread count and of each other's use.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The generator used throughout (portable, reproducible across platforms and releases).
pub type SimRng = Xoshiro256PlusPlus;

/// Stream ids for non-agent randomness; agent streams use the agent id (< 2^32).
pub mod stream {
    /// World generation (centroids, valued rocks).
    pub const WORLD: u64 = 1 << 40;
    /// Per-iteration agent update order.
    pub const SCHEDULE: u64 = (1 << 40) + 1;
    /// Initial neuro-evolution population.
    pub const INIT: u64 = (1 << 40) + 2;
    /// Selection, crossover and mutation of a generation.
    pub const EVOLUTION: u64 = (1 << 40) + 3;
    /// Which genotypes form the controllers of an epoch (conventional NE).
    pub const TEAM: u64 = (1 << 40) + 4;
    /// Deployed-team draws of a generation.
    pub const DEPLOY: u64 = (1 << 40) + 5;
    /// CONE neuron schedule of sub-population `i` is stream `CONE_SCHEDULE + i`.
    pub const CONE_SCHEDULE: u64 = 1 << 41;
}

/// `SplitMix64` finaliser: a bijective 64-bit mix.
#[must_use]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit seed for (run seed, generation, epoch, stream).
#[must_use]
pub fn derive_seed(run_seed: u64, generation: u64, epoch: u64, stream: u64) -> u64 {
    let mut h = mix64(run_seed);
    h = mix64(h ^ generation);
    h = mix64(h ^ epoch.rotate_left(17));
    mix64(h ^ stream.rotate_left(31))
}

/// A generator for (run seed, generation, epoch, stream).
#[must_use]
pub fn rng_for(run_seed: u64, generation: u64, epoch: u64, stream: u64) -> SimRng {
    SimRng::seed_from_u64(derive_seed(run_seed, generation, epoch, stream))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_by_every_component() {
        let base = derive_seed(1, 0, 0, 0);
        assert_ne!(base, derive_seed(2, 0, 0, 0));
        assert_ne!(base, derive_seed(1, 1, 0, 0));
        assert_ne!(base, derive_seed(1, 0, 1, 0));
        assert_ne!(base, derive_seed(1, 0, 0, 1));
        assert_ne!(derive_seed(1, 1, 0, 0), derive_seed(1, 0, 1, 0));
        assert_eq!(base, derive_seed(1, 0, 0, 0));
    }
}
