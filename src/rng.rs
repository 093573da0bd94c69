//! Random streams keyed by (seed, cell, batch).
//!
//! A trial's random numbers depend only on the master seed, the cell's
//! index in the study grid and the index of its batch of
//! [`BATCH`] trials, never on threads, so a run gives the same numbers to
//! the last bit on any number of threads and under any split into shards.
//! The generator is xoshiro256++ (Blackman & Vigna), named and portable;
//! its state is filled by SplitMix64 from the key.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;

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

/// The generator of one batch of one cell.
pub fn batch_rng(seed: u64, cell: u64, batch: u64) -> Xoshiro256PlusPlus {
    let st = state(key(seed, cell, batch, 0));
    let mut bytes = [0u8; 32];
    for (i, w) in st.iter().enumerate() {
        bytes[8 * i..8 * i + 8].copy_from_slice(&w.to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_differ_by_every_part_of_the_key() {
        let a = batch_rng(1, 2, 3).next_u64();
        assert_ne!(a, batch_rng(2, 2, 3).next_u64());
        assert_ne!(a, batch_rng(1, 3, 3).next_u64());
        assert_ne!(a, batch_rng(1, 2, 4).next_u64());
        assert_eq!(a, batch_rng(1, 2, 3).next_u64());
    }

    #[test]
    fn golden_value() {
        // Pins the stream: a change here changes every published number.
        assert_eq!(key(42, 0, 0, 0), 0xc161_29ec_d0dc_5b93);
    }
}
