//! A fast, deterministic hasher for integer keys (the multiply–rotate scheme of rustc's
//! `FxHasher`). Not resistant to adversarial keys, which is fine for mesh indices and
//! coordinates: it only affects speed, never results.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// The hasher state.
#[derive(Default, Clone, Copy)]
pub(crate) struct FxHasher(u64);

const K: u64 = 0xf135_7aea_2e62_a9c5;

impl FxHasher {
    #[inline]
    fn add(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(26) ^ x).wrapping_mul(K);
    }
}

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for c in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..c.len()].copy_from_slice(c);
            self.add(u64::from_le_bytes(b));
        }
    }
    #[inline]
    fn write_u32(&mut self, x: u32) {
        self.add(u64::from(x));
    }
    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.add(x);
    }
    #[inline]
    fn write_usize(&mut self, x: usize) {
        self.add(x as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        // Final avalanche so that the low bits (used by hashbrown) depend on all input bits.
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h
    }
}

/// `HashMap` with [`FxHasher`].
pub(crate) type FxHashMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;
/// `HashSet` with [`FxHasher`].
pub(crate) type FxHashSet<K> = HashSet<K, BuildHasherDefault<FxHasher>>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_and_maps_work_with_mesh_keys() {
        let mut s: FxHashSet<[u32; 3]> = FxHashSet::default();
        for a in 0..50u32 {
            for b in 0..50u32 {
                assert!(s.insert([a, b, a ^ b]));
            }
        }
        assert_eq!(s.len(), 2500);
        assert!(!s.insert([3, 4, 7]));
        let mut m: FxHashMap<[u64; 3], u32> = FxHashMap::default();
        m.insert([1.5f64.to_bits(), 0, 0], 7);
        assert_eq!(m.get(&[1.5f64.to_bits(), 0, 0]), Some(&7));
    }
}
