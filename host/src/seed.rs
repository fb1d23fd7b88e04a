//! Seeds: every random draw of a learning run comes from the run seed through
//! one fixed mixing function, never from thread or arrival order.
//!
//! A trial's seed is `trial_seed(run, stream, generation, individual)`; the
//! genetic algorithm's generator for generation `g` is
//! [`generation_rng`]`(run, g)`. Both are pure functions of their arguments,
//! so a run can be repeated (or resumed) on any machine, with any number of
//! threads, and give the same bits.
//!
//! The mixing function is SplitMix64's finaliser applied after each word
//! (with a distinct odd multiplier per position), which is a bijection per
//! step and passes the usual avalanche tests; it is pinned by a golden test
//! below, because changing it changes every run.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Which kind of draw a seed is for, so that the simulated and the real trial
/// of the same individual (and the GA's own generator) never share a seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The genetic algorithm's selection, crossover and mutation.
    Genetic,
    /// A simulated trial (F_S).
    Simulated,
    /// A real trial (F_R), on the robot or a reality profile.
    Real,
}

impl Stream {
    const fn tag(self) -> u64 {
        match self {
            Stream::Genetic => 0x6761_2d67_656e_6574,   // "ga-genet"
            Stream::Simulated => 0x7369_6d75_6c61_7465, // "simulate"
            Stream::Real => 0x7265_616c_2d74_7269,      // "real-tri"
        }
    }
}

/// SplitMix64's output function: a bijection on `u64` with full avalanche.
const fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Mixes a sequence of words into one 64-bit seed; the order of the words
/// matters (`mix(&[a, b]) != mix(&[b, a])` in general).
pub const fn mix(words: &[u64]) -> u64 {
    let mut h = 0x243f_6a88_85a3_08d3; // pi's fraction: nothing up the sleeve
    let mut i = 0;
    while i < words.len() {
        let position = (i as u64).wrapping_mul(2).wrapping_add(1);
        h = splitmix64(h ^ words[i].wrapping_mul(0xff51_afd7_ed55_8ccd ^ position));
        i += 1;
    }
    h
}

/// The seed of one trial: individual `individual` of generation (or
/// iteration) `generation` of the run seeded `run`, on `stream`.
pub const fn trial_seed(run: u64, stream: Stream, generation: u64, individual: u64) -> u64 {
    mix(&[run, stream.tag(), generation, individual])
}

/// The genetic algorithm's generator for producing generation `generation`
/// (generation 0 is the initial population).
pub fn generation_rng(run: u64, generation: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(mix(&[run, Stream::Genetic.tag(), generation]))
}

#[cfg(test)]
mod tests {
    use rand::Rng;

    use super::*;

    /// Pins the mixing function and ChaCha8's stream: if this changes, every
    /// recorded run (journal, experiment table) stops being reproducible.
    #[test]
    fn golden_seeds_are_stable() {
        assert_eq!(
            trial_seed(0, Stream::Simulated, 0, 0),
            0xab8f_0735_f8dc_f4aa
        );
        assert_eq!(trial_seed(42, Stream::Real, 3, 7), 0xb6b3_57be_8042_6a59);
        assert_eq!(generation_rng(42, 3).random::<u64>(), 0x9878_6080_3cb6_e361);
    }

    #[test]
    fn seeds_differ_by_every_argument() {
        let base = trial_seed(1, Stream::Simulated, 2, 3);
        assert_ne!(base, trial_seed(0, Stream::Simulated, 2, 3));
        assert_ne!(base, trial_seed(1, Stream::Real, 2, 3));
        assert_ne!(base, trial_seed(1, Stream::Simulated, 3, 2));
        assert_ne!(base, trial_seed(1, Stream::Simulated, 2, 4));
        assert_ne!(mix(&[1, 2]), mix(&[2, 1]));
    }
}
