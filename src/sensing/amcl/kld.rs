//! KLD-sampling (Fox 2003) as nav2_amcl has it: particles are binned on a 0.5 m × 0.5 m × 10°
//! grid, and a resampled set is large enough once it has `(k − 1) / 2ε · (1 − 2/9(k−1) +
//! √(2/9(k−1)) · z)³` particles for `k` occupied bins (`pf_err` ε, `pf_z` z; Nav2 uses its
//! `pf_z` of 0.99 as z itself), within `[min_particles, max_particles]`.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use crate::planar::Pose2;

/// Nav2's bin sides: x and y (m), heading (rad).
pub const BIN_SIZE: [f64; 3] = [0.5, 0.5, 10.0 * std::f64::consts::PI / 180.0];

/// A bin: its x, y and heading steps.
pub type Bin = (i64, i64, i64);

/// The bin holding `pose` (Nav2's `pf_kdtree` key: each coordinate over its side, floored).
pub fn bin(pose: Pose2) -> Bin {
    (
        floor(pose.x / BIN_SIZE[0]),
        floor(pose.y / BIN_SIZE[1]),
        floor(pose.yaw / BIN_SIZE[2]),
    )
}

/// `v.floor() as i64`, without the library call `floor` is on a processor without SSE4.1:
/// the truncation, one less where that rounded a negative value up.
#[inline]
fn floor(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v { t - 1 } else { t }
}

/// How many particles are enough for `k` occupied bins (Nav2's `pf_resample_limit`).
pub fn limit(k: usize, err: f64, z: f64, (min, max): (usize, usize)) -> usize {
    if k <= 1 {
        return max;
    }
    let k1 = (k - 1) as f64;
    let b = 2.0 / (9.0 * k1);
    let x = 1.0 - b + b.sqrt() * z;
    let n = (k1 / (2.0 * err) * x * x * x).ceil() as usize;
    n.clamp(min, max)
}

/// A hasher for bin keys: small integers, hashed by a multiply and a rotate per word
/// (SipHash's resistance to chosen keys buys nothing here, and costs an update a tenth).
#[derive(Debug, Default, Clone, Copy)]
pub struct BinHasher(u64);

impl Hasher for BinHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_i64(&mut self, word: i64) {
        self.write_u64(word as u64);
    }

    fn write_u64(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// Building [`BinHasher`]s, for the maps and sets keyed by bins.
pub type BinHashing = BuildHasherDefault<BinHasher>;

/// The least and the greatest of `bins` on each axis (none for no bins).
fn bounds(bins: &[Bin]) -> Option<(Bin, Bin)> {
    let &first = bins.first()?;
    Some(bins.iter().fold((first, first), |(lo, hi), &(x, y, a)| {
        (
            (lo.0.min(x), lo.1.min(y), lo.2.min(a)),
            (hi.0.max(x), hi.1.max(y), hi.2.max(a)),
        )
    }))
}

/// The indices of `bins` in bin order (the order of their keys), equal bins in index order.
pub fn sorted(bins: &[Bin]) -> Vec<u32> {
    let Some((min, max)) = bounds(bins) else {
        return Vec::new();
    };
    if max.0 - min.0 >= 1 << 24 || max.1 - min.1 >= 1 << 24 || max.2 - min.2 >= 1 << 16 {
        let mut order: Vec<u32> = (0..bins.len() as u32).collect();
        order.sort_unstable_by_key(|&i| (bins[i as usize], i));
        return order;
    }
    // Each key as one number in the same order: 24 bits of x, 24 of y and 16 of heading from
    // the least, then the index.
    let mut packed: Vec<u128> = bins
        .iter()
        .enumerate()
        .map(|(i, &(x, y, a))| {
            let key =
                ((x - min.0) as u128) << 40 | ((y - min.1) as u128) << 16 | (a - min.2) as u128;
            key << 32 | i as u128
        })
        .collect();
    packed.sort_unstable();
    packed.iter().map(|&k| k as u32).collect()
}

/// Where each of a set of bins is in their list, looked up by bin: an array over the bins'
/// bounding box where that is small (a cloud's), a hash map where it is not (particles strewn
/// over a large map).
#[derive(Debug)]
pub enum BinIndex {
    /// Positions in a box of bins.
    Dense {
        /// The box's least bin.
        min: Bin,
        /// Bins a side.
        size: (i64, i64, i64),
        /// Each bin's position, x then y then heading (`u32::MAX`: not one of them).
        at: Vec<u32>,
    },
    /// Positions by bin.
    Sparse(HashMap<Bin, usize, BinHashing>),
}

impl BinIndex {
    /// The largest box held as an array.
    const DENSE_MAX: i64 = 1 << 20;

    /// The index of `keys` (each bin once).
    pub fn new(keys: &[Bin]) -> Self {
        let Some((min, max)) = bounds(keys) else {
            return BinIndex::Sparse(HashMap::default());
        };
        let size = (max.0 - min.0 + 1, max.1 - min.1 + 1, max.2 - min.2 + 1);
        let cells = size.0.saturating_mul(size.1).saturating_mul(size.2);
        if cells > Self::DENSE_MAX {
            return BinIndex::Sparse(keys.iter().enumerate().map(|(k, &b)| (b, k)).collect());
        }
        let mut at = vec![u32::MAX; cells as usize];
        for (k, &(x, y, a)) in keys.iter().enumerate() {
            at[(((x - min.0) * size.1 + (y - min.1)) * size.2 + (a - min.2)) as usize] = k as u32;
        }
        BinIndex::Dense { min, size, at }
    }

    /// The position of bin `key`, if it is one of them.
    #[inline]
    pub fn get(&self, (x, y, a): Bin) -> Option<usize> {
        match self {
            BinIndex::Dense { min, size, at } => {
                let (x, y, a) = (x - min.0, y - min.1, a - min.2);
                if x < 0 || y < 0 || a < 0 || x >= size.0 || y >= size.1 || a >= size.2 {
                    return None;
                }
                let k = at[((x * size.1 + y) * size.2 + a) as usize];
                (k != u32::MAX).then_some(k as usize)
            }
            BinIndex::Sparse(map) => map.get(&(x, y, a)).copied(),
        }
    }
}

/// The occupied bins, counted as particles are added.
#[derive(Debug, Default, Clone)]
pub struct Bins {
    occupied: HashSet<(i64, i64, i64), BinHashing>,
}

impl Bins {
    /// Room for `n` bins.
    pub fn with_capacity(n: usize) -> Self {
        Bins {
            occupied: HashSet::with_capacity_and_hasher(n, BinHashing::default()),
        }
    }

    /// Counts the bin of `pose`, and says which it is.
    pub fn add(&mut self, pose: Pose2) -> Bin {
        let key = bin(pose);
        self.occupied.insert(key);
        key
    }

    /// Bins with a particle.
    pub fn count(&self) -> usize {
        self.occupied.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bins from a small generator: clustered, with a few far away.
    fn some_bins(n: usize, spread: i64) -> Vec<(i64, i64, i64)> {
        let mut s = 7u64;
        let mut next = |m: i64| {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (s >> 33) as i64 % m - m / 2
        };
        (0..n)
            .map(|k| {
                let far = if k % 97 == 0 { spread } else { 1 };
                (next(6) * far, next(6) * far, next(36))
            })
            .collect()
    }

    #[test]
    fn sorted_is_bin_order_then_index_order() {
        for spread in [1, 1 << 30] {
            let bins = some_bins(500, spread);
            let mut expected: Vec<u32> = (0..bins.len() as u32).collect();
            expected.sort_by_key(|&i| (bins[i as usize], i));
            assert_eq!(sorted(&bins), expected, "spread {spread}");
        }
        assert!(sorted(&[]).is_empty());
    }

    #[test]
    fn the_index_finds_each_bin_and_nothing_else_dense_or_sparse() {
        for spread in [1, 1 << 30] {
            let mut keys = some_bins(300, spread);
            keys.sort_unstable();
            keys.dedup();
            let index = BinIndex::new(&keys);
            assert_eq!(matches!(index, BinIndex::Dense { .. }), spread == 1);
            for (k, &key) in keys.iter().enumerate() {
                assert_eq!(index.get(key), Some(k));
                let beside = (key.0, key.1, key.2 + 100);
                assert_eq!(index.get(beside), None);
            }
        }
    }

    #[test]
    fn the_limit_is_fox_s_bound_within_the_particle_range() {
        // k = 10, ε = 0.05, z = 0.99: b = 2/81, x = 1 − b + √b · 0.99.
        let b: f64 = 2.0 / 81.0;
        let x = 1.0 - b + b.sqrt() * 0.99;
        let expected = (9.0 / 0.1 * x * x * x).ceil() as usize;
        assert_eq!(limit(10, 0.05, 0.99, (1, 100_000)), expected);
        assert_eq!(expected, 131);
        assert_eq!(limit(10, 0.05, 0.99, (500, 2000)), 500);
        assert_eq!(limit(1, 0.05, 0.99, (500, 2000)), 2000);
        assert_eq!(limit(1000, 0.05, 0.99, (500, 2000)), 2000);
        // It grows with the bins.
        assert!(limit(100, 0.05, 0.99, (1, 100_000)) > limit(50, 0.05, 0.99, (1, 100_000)));
    }

    #[test]
    fn bins_are_half_metres_and_ten_degrees() {
        assert_eq!(bin(Pose2::new(0.49, -0.01, 0.17)), (0, -1, 0));
        assert_eq!(bin(Pose2::new(0.5, 1.0, 0.18)), (1, 2, 1));
        let mut bins = Bins::default();
        for x in [0.1, 0.2, 0.6, 1.1] {
            bins.add(Pose2::new(x, 0.0, 0.0));
        }
        assert_eq!(bins.count(), 3);
    }
}
