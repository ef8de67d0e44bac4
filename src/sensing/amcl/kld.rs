//! KLD-sampling (Fox 2003) as nav2_amcl has it: particles are binned on a 0.5 m × 0.5 m × 10°
//! grid, and a resampled set is large enough once it has `(k − 1) / 2ε · (1 − 2/9(k−1) +
//! √(2/9(k−1)) · z)³` particles for `k` occupied bins (`pf_err` ε, `pf_z` z; Nav2 uses its
//! `pf_z` of 0.99 as z itself), within `[min_particles, max_particles]`.

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};

use crate::planar::Pose2;

/// Nav2's bin sides: x and y (m), heading (rad).
pub const BIN_SIZE: [f64; 3] = [0.5, 0.5, 10.0 * std::f64::consts::PI / 180.0];

/// The bin holding `pose` (Nav2's `pf_kdtree` key: each coordinate over its side, floored).
pub fn bin(pose: Pose2) -> (i64, i64, i64) {
    (
        (pose.x / BIN_SIZE[0]).floor() as i64,
        (pose.y / BIN_SIZE[1]).floor() as i64,
        (pose.yaw / BIN_SIZE[2]).floor() as i64,
    )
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

/// The occupied bins, counted as particles are added.
#[derive(Debug, Default, Clone)]
pub struct Bins {
    occupied: HashSet<(i64, i64, i64), BinHashing>,
}

impl Bins {
    /// Counts the bin of `pose`.
    pub fn add(&mut self, pose: Pose2) {
        self.occupied.insert(bin(pose));
    }

    /// Bins with a particle.
    pub fn count(&self) -> usize {
        self.occupied.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
