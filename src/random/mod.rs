//! Random streams keyed by (seed, cell, batch, stream).
//!
//! A trial's random numbers depend only on the master seed, the cell's
//! index in the study grid, the index of its batch of [`BATCH`] trials and
//! the stream (one per reading), never on threads, so a run gives the same
//! numbers to the last bit on any number of threads and under any split
//! into shards. Keys are mixed by SplitMix64; the generators are
//! xoshiro256++ (Blackman & Vigna) lanes in [`crate::random::normal`], seeded from
//! the key by SplitMix64 and tested against rand's reference implementation.

#![deny(clippy::undocumented_unsafe_blocks)]

pub mod isa;
pub mod normal;

/// Trials per batch: the unit of seeding and of parallel work.
pub const BATCH: u64 = 8192;

/// One step of SplitMix64 (Steele, Lea & Flood 2014).
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit key for (seed, cell, batch, stream).
pub fn key(seed: u64, cell: u64, batch: u64, stream: u64) -> u64 {
    let mut s = seed;
    let mut h = splitmix64(&mut s);
    for part in [cell, batch, stream] {
        let mut t = h ^ part;
        h = splitmix64(&mut t);
    }
    h
}

/// xoshiro256++ state words for a key (never all zero).
pub fn state(key: u64) -> [u64; 4] {
    let mut s = key;
    let st = [
        splitmix64(&mut s),
        splitmix64(&mut s),
        splitmix64(&mut s),
        splitmix64(&mut s),
    ];
    if st == [0; 4] { [1, 0, 0, 0] } else { st }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_every_part_of_the_key() {
        let a = key(1, 2, 3, 4);
        for other in [
            key(2, 2, 3, 4),
            key(1, 3, 3, 4),
            key(1, 2, 4, 4),
            key(1, 2, 3, 5),
            key(1, 3, 2, 4),
        ] {
            assert_ne!(a, other);
        }
        assert_eq!(a, key(1, 2, 3, 4));
        assert_ne!(state(a), state(key(1, 2, 3, 5)));
    }

    #[test]
    fn golden_value() {
        // Pins the stream: a change here changes every published number.
        assert_eq!(key(42, 0, 0, 0), 0xc161_29ec_d0dc_5b93);
    }
}
