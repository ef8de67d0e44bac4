//! Nav2's beam sensor model (nav2_amcl's `BeamModel`): each used beam's reading `z` is set
//! against the range the map gives along it from the particle (`z*`, cast through the grid up
//! to the range limit) and scored as a mix of a noisy hit, a short reading, a max-range failure
//! and a random reading:
//!
//! `p(z) = z_hit · exp(−(z − z*)² / 2σ²) + [z < z*] z_short · λ · exp(−λ z)
//!        + [z = z_max] z_max + [z < z_max] z_rand / z_max`,
//!
//! and a particle's weight is multiplied by 1 + Σ p(z)³ (Nav2's cubic sum, as in the likelihood
//! field). A reading with no return (none, or at or past the limit) counts as one at the limit.

use super::likelihood::Beams;
use crate::planar::Pose2;
use crate::sensing::lidar::RayGrid;

/// Nav2's beam-model keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamModel {
    /// Weight of the Gaussian hit term.
    pub z_hit: f64,
    /// Weight of the short-reading term.
    pub z_short: f64,
    /// Weight of the max-range term.
    pub z_max: f64,
    /// Weight of the uniform random term.
    pub z_rand: f64,
    /// σ of the hit term (m).
    pub sigma_hit: f64,
    /// λ of the short-reading term's exponential (1/m).
    pub lambda_short: f64,
    /// The range limit (m).
    pub range_max: f64,
}

impl BeamModel {
    /// `p(z)` of a reading `z` where the map gives `expected` (both at most the limit).
    pub fn probability(&self, z: f64, expected: f64) -> f64 {
        let error = z - expected;
        let mut p = self.z_hit * (-(error * error) / (2.0 * self.sigma_hit * self.sigma_hit)).exp();
        if error < 0.0 {
            p += self.z_short * self.lambda_short * (-self.lambda_short * z).exp();
        }
        if z == self.range_max {
            p += self.z_max;
        }
        if z < self.range_max {
            p += self.z_rand / self.range_max;
        }
        p
    }

    /// The factor a particle's weight is multiplied by for a scan seen from `laser` (the
    /// scanner's pose in the map frame, by the particle): `ranges`, of which `beams` are used,
    /// each against the map's range along it in `world`.
    pub fn weight(&self, world: &RayGrid, laser: Pose2, ranges: &[f64], beams: &Beams) -> f64 {
        let mut p = 1.0;
        for (i, angle) in beams.angles() {
            let reading = ranges[i];
            let z = if reading.is_nan() || reading >= self.range_max {
                self.range_max
            } else {
                reading
            };
            let expected = world
                .cast(laser.position(), laser.yaw + angle, self.range_max)
                .map_or(self.range_max, |d| d.min(self.range_max));
            let pz = self.probability(z, expected);
            p += pz * pz * pz;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Grid;

    fn nav2() -> BeamModel {
        // nav2_bringup's nav2_params.yaml.
        BeamModel {
            z_hit: 0.5,
            z_short: 0.05,
            z_max: 0.05,
            z_rand: 0.5,
            sigma_hit: 0.2,
            lambda_short: 0.1,
            range_max: 3.5,
        }
    }

    fn near(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} against {b}");
    }

    #[test]
    fn each_term_is_its_formula() {
        let m = nav2();
        let hit = |e: f64| 0.5 * (-(e * e) / (2.0 * 0.04)).exp();
        let rand = 0.5 / 3.5;
        // On the map's range: the whole hit term and the random term.
        near(m.probability(2.0, 2.0), hit(0.0) + rand);
        // Longer than the map says: no short term.
        near(m.probability(2.3, 2.0), hit(0.3) + rand);
        // Shorter: the short term joins, λ e^(−λ z) weighted by z_short.
        let short = 0.05 * 0.1 * (-0.1_f64 * 1.5).exp();
        near(m.probability(1.5, 2.0), hit(-0.5) + short + rand);
        // At the limit: the max term, no random term.
        near(m.probability(3.5, 3.5), hit(0.0) + 0.05);
        near(m.probability(3.5, 1.0), hit(2.5) + 0.05);
    }

    #[test]
    fn a_scan_that_fits_the_map_outweighs_one_that_does_not() {
        // A wall 2 m ahead (x = 3 .. 3.1) across a free room.
        let rows: Vec<String> = (0..40)
            .map(|r| {
                (0..40)
                    .map(|c| match (r, c) {
                        (_, 30) => '#',
                        (0, 0) => 'S',
                        (0, 39) => 'G',
                        _ => '.',
                    })
                    .collect()
            })
            .collect();
        let grid = Grid::parse(&rows, 1.0).unwrap();
        let world = RayGrid::new(&grid, 0.1);
        let m = nav2();
        let beams = Beams::new(&[0.0]);
        let laser = Pose2::new(1.0, 2.0, 0.0);
        let fits = m.weight(&world, laser, &[2.0], &beams);
        let pz = m.probability(2.0, 2.0);
        assert!((fits - (1.0 + pz * pz * pz)).abs() < 1e-12);
        let off = m.weight(&world, laser, &[1.0], &beams);
        assert!(fits > off, "{fits} against {off}");
        // No return where the map has a wall 2 m ahead: a max reading, scored as one.
        let none = m.weight(&world, laser, &[f64::NAN], &beams);
        let pz = m.probability(3.5, 2.0);
        assert!((none - (1.0 + pz * pz * pz)).abs() < 1e-12);
    }
}
