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
    /// The random team drawn from the initial population before any selection.
    pub const RANDOM_TEAM: u64 = (1 << 40) + 6;
    /// The Cauchy noise of a burst of unit `u` is stream `BURST + u` (epoch 0 of the
    /// generation that stagnated).
    pub const BURST: u64 = 1 << 42;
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

/// `x % d` for a fixed divisor `d` in `1..2^32`, by multiplication (Lemire, Kaser and Kurz,
/// "Faster remainder by direct computation", 2019, with `M = ceil(2^128 / d)`, exact for
/// every 64-bit `x`). The update-order shuffle takes one remainder of a 64-bit draw per
/// explorer per iteration: five multiplications instead of a 64-bit `div` (tens of cycles).
#[derive(Debug, Clone, Copy)]
pub struct FastRem {
    m: u128,
    d: u64,
}

impl FastRem {
    /// The remainder by `d`.
    ///
    /// # Panics
    /// If `d` is 0.
    #[must_use]
    pub fn new(d: u32) -> Self {
        assert!(d > 0, "remainder by zero");
        // ceil(2^128 / d) = floor((2^128 - 1) / d) + 1 for d > 1; d = 1 is special-cased.
        let m = if d == 1 {
            0
        } else {
            u128::MAX / u128::from(d) + 1
        };
        Self { m, d: u64::from(d) }
    }

    /// `x % d` (named `of` so that it is not taken for `Rem::rem`).
    #[must_use]
    #[allow(clippy::cast_possible_truncation, reason = "the halves of a u128")]
    pub fn of(self, x: u64) -> u64 {
        let low = self.m.wrapping_mul(u128::from(x));
        // (low * d) >> 128, from the halves of `low`.
        let lo = (low as u64, (low >> 64) as u64);
        let carry = (u128::from(lo.0) * u128::from(self.d)) >> 64;
        ((u128::from(lo.1) * u128::from(self.d) + carry) >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the `%` operator: every divisor up to 4096, powers of two and their
    /// neighbours up to 2^32 - 1, random divisors; edge and random dividends.
    #[test]
    fn fast_remainder_is_the_remainder() {
        use rand::RngExt;
        let mut rng = rng_for(31, 0, 0, 0);
        let mut divisors: Vec<u32> = (1..=4096).collect();
        for k in 1..32 {
            divisors.extend([(1u32 << k) - 1, 1 << k, (1 << k) + 1]);
        }
        divisors.push(u32::MAX);
        divisors.extend((0..2000).map(|_| rng.random_range(1..=u32::MAX)));
        for d in divisors {
            let f = FastRem::new(d);
            let d64 = u64::from(d);
            let mut xs = vec![0, 1, d64 - 1, d64, d64 + 1, u64::MAX, u64::MAX - 1, 1 << 63];
            xs.extend((1..4).map(|k| u64::MAX / d64 * d64 - k));
            xs.extend((0..200).map(|_| rng.random::<u64>()));
            for x in xs {
                assert_eq!(f.of(x), x % d64, "{x} % {d}");
            }
        }
    }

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
