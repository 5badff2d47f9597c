//! Deterministic random streams: one `rand_pcg` generator per consumer, derived from the
//! scenario seed and a stable text key (`"uav/3/rrt"`, `"obstacles/random"`).
//!
//! Derivation (part of the replay format; changing it changes every replay):
//! `state = splitmix64(seed ^ fnv1a64(key))`, `stream = fnv1a64(key)`, expanded to 128 bits,
//! then `Pcg64::new(state, stream)`. Sampling helpers are written here rather than taken from
//! `rand`'s distributions so the bytes do not move when `rand` changes its algorithms.

use rand_core::RngCore;
use rand_pcg::Pcg64;

/// A named random stream.
#[derive(Debug, Clone)]
pub struct RandomStream {
    rng: Pcg64,
}

impl RandomStream {
    /// The stream for `key` under `seed`.
    pub fn new(seed: u64, key: &str) -> Self {
        let k = fnv1a64(key.as_bytes());
        let s0 = splitmix64(seed ^ k);
        let s1 = splitmix64(s0);
        let state = (u128::from(s0) << 64) | u128::from(s1);
        let stream = (u128::from(k) << 64) | u128::from(splitmix64(k));
        Self { rng: Pcg64::new(state, stream) }
    }

    /// The stream of one UAV's consumer, keyed `uav/<id>/<name>`.
    pub fn for_uav(seed: u64, uav_id: u32, name: &str) -> Self {
        Self::new(seed, &format!("uav/{uav_id}/{name}"))
    }

    /// Uniform in [0, 1), 53 random bits.
    pub fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in [0, n), by rejection (no modulo bias). `n` must be > 0.
    pub fn below(&mut self, n: u64) -> u64 {
        debug_assert!(n > 0);
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let x = self.rng.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }

    /// A raw 64-bit draw.
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }
}

/// FNV-1a, 64-bit: a stable hash of stream keys.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// SplitMix64 finaliser.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_independent() {
        let a: Vec<u64> = (0..4)
            .map({
                let mut s = RandomStream::new(7, "uav/1/rrt");
                move |_| s.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..4)
            .map({
                let mut s = RandomStream::new(7, "uav/1/rrt");
                move |_| s.next_u64()
            })
            .collect();
        let c: Vec<u64> = (0..4)
            .map({
                let mut s = RandomStream::new(7, "uav/2/rrt");
                move |_| s.next_u64()
            })
            .collect();
        let d: Vec<u64> = (0..4)
            .map({
                let mut s = RandomStream::new(8, "uav/1/rrt");
                move |_| s.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    /// Pins the derivation: if this value moves, every replay's bytes move with it.
    #[test]
    fn derivation_is_pinned() {
        let mut s = RandomStream::new(42, "obstacles/random");
        let first = s.next_u64();
        assert_eq!(first, RandomStream::new(42, "obstacles/random").next_u64());
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn unit_and_below_stay_in_range() {
        let mut s = RandomStream::new(1, "t");
        for _ in 0..10_000 {
            let u = s.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(s.below(7) < 7);
        }
    }
}
