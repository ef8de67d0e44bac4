//! Nav2's likelihood-field sensor model (nav2_amcl's `LikelihoodFieldModel`): each used beam's
//! end point is looked up in the map's distance-to-the-nearest-wall field (capped at
//! `laser_likelihood_max_dist`), scored `z_hit · exp(−d² / 2σ²) + z_rand / range_max`, and a
//! particle's weight is multiplied by 1 + Σ score³ (Nav2's cubic sum). Readings at or past the
//! range limit are skipped; `max_beams` are taken evenly strided over the scan.

use crate::plan::Grid;
use crate::plan::costmap2d::split_into;
use crate::planar::{Point, Pose2};

/// Nav2's sensor-model keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorModel {
    /// Weight of the Gaussian hit term.
    pub z_hit: f64,
    /// Weight of the uniform random term.
    pub z_rand: f64,
    /// σ of the hit term (m).
    pub sigma_hit: f64,
    /// Beams used per update.
    pub max_beams: usize,
    /// Readings at or beyond this are skipped (m).
    pub range_max: f64,
}

/// The field's cells: how many, how wide, where they start; row by row from the bottom.
#[derive(Debug, Clone, Copy)]
struct Cells {
    size_x: usize,
    size_y: usize,
    resolution_m: f64,
    origin_m: Point,
}

impl Cells {
    /// The index of the cell holding `p`, if it is on the field.
    #[inline]
    fn index(&self, p: Point) -> Option<usize> {
        let x = (p[0] - self.origin_m[0]) / self.resolution_m;
        let y = (p[1] - self.origin_m[1]) / self.resolution_m;
        (x >= 0.0 && y >= 0.0 && x < self.size_x as f64 && y < self.size_y as f64)
            .then(|| y as usize * self.size_x + x as usize)
    }
}

/// The distance from each cell to the nearest wall-surface cell (m), capped.
#[derive(Debug, Clone)]
pub struct LikelihoodField {
    /// Each cell's squared distance in cells (capped), from which its distance in metres
    /// ([`LikelihoodField::metres`]): few distinct values, so a model scores each once.
    squared: Vec<u32>,
    cells: Cells,
    max_dist_m: f64,
}

impl LikelihoodField {
    /// The field of `grid` (cells of `cell_size_m`), each map cell split into whole cells no
    /// larger than `resolution_m`, distances to the walls' surface cells (those beside a free
    /// cell) capped at `max_dist_m` (Nav2's `laser_likelihood_max_dist`). Off the map a point
    /// is `max_dist_m` from a wall.
    pub fn new(grid: &Grid, cell_size_m: f64, resolution_m: f64, max_dist_m: f64) -> Self {
        let split = split_into(cell_size_m, resolution_m);
        let resolution = cell_size_m / split as f64;
        let (size_x, size_y) = (grid.cols() * split, grid.rows() * split);
        let fine = grid.walls_from_bottom(split);
        let wall = |x: usize, y: usize| fine[y * size_x + x];
        // A wall's surface: what a scan sees of it, and what a map made by scanning holds (a
        // thick wall's inside is never seen, so the end point of a beam that reads too long is
        // as far from a wall as it is behind the face).
        let surface = |x: usize, y: usize| {
            wall(x, y)
                && ((x > 0 && !wall(x - 1, y))
                    || (x + 1 < size_x && !wall(x + 1, y))
                    || (y > 0 && !wall(x, y - 1))
                    || (y + 1 < size_y && !wall(x, y + 1)))
        };
        let walls: Vec<bool> = (0..size_y)
            .flat_map(|y| (0..size_x).map(move |x| (y, x)))
            .map(|(y, x)| surface(x, y))
            .collect();
        let cap_cells = (max_dist_m / resolution).ceil() as u64 + 1;
        let squared =
            crate::plan::squared_distance_to_walls(&walls, size_y, size_x, cap_cells * cap_cells);
        LikelihoodField {
            // A cap past 65,535 cells (a u32 of squared cells) reads as the cap anyway.
            squared: squared
                .iter()
                .map(|&d2| u32::try_from(d2).unwrap_or(u32::MAX))
                .collect(),
            cells: Cells {
                size_x,
                size_y,
                resolution_m: resolution,
                origin_m: grid.origin_m(),
            },
            max_dist_m,
        }
    }

    /// The distance to the nearest wall from the cell holding `p` (m).
    #[inline]
    pub fn distance(&self, p: Point) -> f64 {
        self.cells
            .index(p)
            .map_or(self.max_dist_m, |i| f64::from(self.metres(self.squared[i])))
    }

    /// The distance of a squared distance in cells (m, in single precision, capped).
    fn metres(&self, squared: u32) -> f32 {
        ((f64::from(squared)).sqrt() * self.cells.resolution_m).min(self.max_dist_m) as f32
    }
}

impl SensorModel {
    /// The indices of the beams used out of `count` (Nav2's stride).
    pub fn beams(&self, count: usize) -> impl Iterator<Item = usize> + use<> {
        let step = if self.max_beams > 1 && count > 1 {
            ((count - 1) / (self.max_beams - 1)).max(1)
        } else {
            count.max(1)
        };
        (0..count).step_by(step)
    }

    /// The beams used of a scan whose rays point at `angles` (rad, in the scanner's frame).
    pub fn beams_of(&self, angles: &[f64]) -> Beams {
        Beams::of(angles, self.beams(angles.len()))
    }

    /// What a beam ending in each cell of `field` adds to a weight: its score
    /// `z_hit · exp(−d² / 2σ²) + z_rand / range_max`, cubed (in single precision). Worked out
    /// once per cell, so an update looks each beam's score up rather than working out an
    /// exponential.
    pub fn scores(&self, field: &LikelihoodField) -> Scores {
        let denominator = 2.0 * self.sigma_hit * self.sigma_hit;
        let random = self.z_rand / self.range_max;
        let cube = |z: f64| {
            let pz = self.z_hit * (-(z * z) / denominator).exp() + random;
            pz * pz * pz
        };
        let off_map = cube(field.max_dist_m) as f32;
        // Each distance scored once, the first time a cell has it (where the table of them
        // is no larger than the field; a long cap on fine cells is scored cell by cell).
        let largest = field.squared.iter().copied().max().unwrap_or(0) as usize;
        let mut by_squared = vec![
            f32::NAN;
            if largest < field.squared.len() {
                largest + 1
            } else {
                0
            }
        ];
        let mut score = |d2: u32| {
            let Some(known) = by_squared.get_mut(d2 as usize) else {
                return cube(f64::from(field.metres(d2))) as f32;
            };
            if known.is_nan() {
                *known = cube(f64::from(field.metres(d2))) as f32;
            }
            *known
        };
        Scores {
            // In single precision: half the memory an update reads at random. One more cell
            // after the field's own: off the map.
            cubes: field
                .squared
                .iter()
                .map(|&d2| score(d2))
                .chain([off_map])
                .collect(),
            off_map,
            cells: field.cells,
        }
    }

    /// The factor a particle's weight is multiplied by for a scan seen from `laser` (the
    /// scanner's pose in the map frame, by the particle): `ranges`, of which `beams` are used
    /// (a reading at or past the range limit, or not taken, is skipped).
    pub fn weight(&self, scores: &Scores, laser: Pose2, ranges: &[f64], beams: &Beams) -> f64 {
        let (cos, sin) = (laser.yaw.cos(), laser.yaw.sin());
        let mut p = 1.0;
        for &(i, beam_cos, beam_sin) in &beams.used {
            let range = ranges[i];
            if range.is_nan() || range >= self.range_max {
                continue;
            }
            // The beam's bearing in the map frame, by the angle-sum identities.
            let (bearing_cos, bearing_sin) = (
                cos * beam_cos - sin * beam_sin,
                sin * beam_cos + cos * beam_sin,
            );
            p += scores.at([laser.x + range * bearing_cos, laser.y + range * bearing_sin]);
        }
        p
    }

    /// [`SensorModel::weight`] for many scanner poses at once, into `out` (one factor a pose,
    /// to the bit what `weight` gives it). Beam by beam over all the poses, in two passes a
    /// beam: every pose's end-point cell (plain arithmetic over arrays, which the compiler
    /// turns into vector instructions), then every pose's score looked up and added. Each
    /// pose's sum still adds its beams in the scan's order. `headings`: each pose's heading's
    /// sine and cosine (`yaw.sin_cos()`), which the caller often has already.
    pub fn weights(
        &self,
        scores: &Scores,
        (lasers, headings): (&[Pose2], &[(f64, f64)]),
        ranges: &[f64],
        beams: &Beams,
        out: &mut Vec<f64>,
    ) {
        let n = lasers.len();
        let c = scores.cells;
        if c.size_x
            .checked_mul(c.size_y)
            .is_none_or(|cells| cells >= i32::MAX as usize)
        {
            // A field too large for 32-bit cell numbers: one pose at a time.
            out.clear();
            out.extend(
                lasers
                    .iter()
                    .map(|&l| self.weight(scores, l, ranges, beams)),
            );
            return;
        }
        let xs: Vec<f64> = lasers.iter().map(|l| l.x).collect();
        let ys: Vec<f64> = lasers.iter().map(|l| l.y).collect();
        let coss: Vec<f64> = headings.iter().map(|h| h.1).collect();
        let sins: Vec<f64> = headings.iter().map(|h| h.0).collect();
        let mut cells = vec![0u32; n];
        out.clear();
        out.resize(n, 1.0);
        let scan = PosedScan {
            scores,
            ranges,
            beams,
            xs: &xs,
            ys: &ys,
            coss: &coss,
            sins: &sins,
        };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked on the line above.
            unsafe { self.sum_avx2(&scan, &mut cells, out) };
            return;
        }
        self.sum(&scan, &mut cells, out);
    }

    /// [`SensorModel::sum`] compiled for AVX2 (four lanes a vector instead of SSE2's two; the
    /// same operations in the same order, so the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn sum_avx2(&self, scan: &PosedScan, cells: &mut [u32], out: &mut [f64]) {
        self.sum(scan, cells, out);
    }

    /// Adds each used beam's score to each pose's factor in `out` (`cells`: room for the
    /// poses' end-point cells). For a field of fewer than `i32::MAX` cells.
    #[inline(always)]
    fn sum(&self, scan: &PosedScan, cells: &mut [u32], out: &mut [f64]) {
        let PosedScan {
            scores,
            ranges,
            beams,
            xs,
            ys,
            coss,
            sins,
        } = *scan;
        let n = out.len();
        let c = scores.cells;
        let (size_x, size_y) = (c.size_x as f64, c.size_y as f64);
        let off_map = scores.off_map_index();
        for &(i, beam_cos, beam_sin) in &beams.used {
            let range = ranges[i];
            if range.is_nan() || range >= self.range_max {
                continue;
            }
            for j in 0..n {
                let (cos, sin) = (coss[j], sins[j]);
                let (bearing_cos, bearing_sin) = (
                    cos * beam_cos - sin * beam_sin,
                    sin * beam_cos + cos * beam_sin,
                );
                let x = (xs[j] + range * bearing_cos - c.origin_m[0]) / c.resolution_m;
                let y = (ys[j] + range * bearing_sin - c.origin_m[1]) / c.resolution_m;
                let inside = x >= 0.0 && y >= 0.0 && x < size_x && y < size_y;
                // Clamped to the field's sides, a value truncates like itself where it is
                // on the field (the cell taken) and is a valid i32 where it is not.
                let (cx, cy) = (x.max(0.0).min(size_x), y.max(0.0).min(size_y));
                // SAFETY: `cx` and `cy` are finite and in [0, size], and `weights` comes here
                // only for a field of fewer than i32::MAX cells.
                let (ix, iy) =
                    unsafe { (cx.to_int_unchecked::<i32>(), cy.to_int_unchecked::<i32>()) };
                cells[j] = if inside {
                    (iy * c.size_x as i32 + ix) as u32
                } else {
                    off_map
                };
            }
            for (p, &cell) in out.iter_mut().zip(cells.iter()) {
                *p += f64::from(scores.cubes[cell as usize]);
            }
        }
    }
}

/// A scan to weigh from many scanner poses: its scored field, readings and beams, and the
/// poses as arrays (positions, and the cosine and sine of each heading).
#[derive(Clone, Copy)]
struct PosedScan<'a> {
    scores: &'a Scores,
    ranges: &'a [f64],
    beams: &'a Beams,
    xs: &'a [f64],
    ys: &'a [f64],
    coss: &'a [f64],
    sins: &'a [f64],
}

/// The beams a sensor model uses of a scan: each one's index and its angle's cosine and sine
/// (and the angles themselves, for a model that casts rays).
#[derive(Debug, Clone, PartialEq)]
pub struct Beams {
    used: Vec<(usize, f64, f64)>,
    angles: Vec<f64>,
}

impl Beams {
    /// Every ray of a scan whose rays point at `angles` (rad, in the scanner's frame).
    pub fn new(angles: &[f64]) -> Self {
        Self::of(angles, 0..angles.len())
    }

    fn of(angles: &[f64], used: impl Iterator<Item = usize>) -> Self {
        let used: Vec<(usize, f64, f64)> = used
            .map(|i| (i, angles[i].cos(), angles[i].sin()))
            .collect();
        Beams {
            angles: used.iter().map(|&(i, _, _)| angles[i]).collect(),
            used,
        }
    }

    /// Each used ray's index and angle.
    pub fn angles(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.used
            .iter()
            .zip(&self.angles)
            .map(|(&(i, _, _), &a)| (i, a))
    }

    /// The indices of the rays used.
    pub fn indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.used.iter().map(|&(i, _, _)| i)
    }
}

/// A likelihood field's cells scored for one sensor model ([`SensorModel::scores`]).
#[derive(Debug, Clone)]
pub struct Scores {
    cubes: Vec<f32>,
    off_map: f32,
    cells: Cells,
}

impl Scores {
    /// The cell after the field's own, which holds the score off the map.
    fn off_map_index(&self) -> u32 {
        (self.cubes.len() - 1) as u32
    }

    /// What a beam ending at `p` adds.
    #[inline]
    pub fn at(&self, p: Point) -> f64 {
        f64::from(self.cells.index(p).map_or(self.off_map, |i| self.cubes[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::super::room;
    use super::*;
    use crate::sensing::lidar::{LidarSpec, RayGrid, ScanNoise};

    const MODEL: SensorModel = SensorModel {
        z_hit: 0.5,
        z_rand: 0.5,
        sigma_hit: 0.2,
        max_beams: 60,
        range_max: 30.0,
    };

    #[test]
    fn the_field_is_the_capped_distance_to_the_nearest_wall() {
        let field = LikelihoodField::new(&room(), 1.0, 0.1, 2.0);
        // Cells of 0.1 m, distances between their centres: the cell of (1.55, 3.05) is 0.6 m
        // from the left wall's nearest cell (centre x = 0.95).
        let d = field.distance([1.55, 3.05]);
        assert!((d - 0.6).abs() < 1e-6, "{d}");
        // The left wall's surface (the cells beside the free ones) is 0; its inside, never seen
        // by a scan, is as far as the surface.
        assert_eq!(field.distance([0.97, 5.0]), 0.0);
        assert!((field.distance([0.55, 5.05]) - 0.4).abs() < 1e-6);
        assert_eq!(field.distance([-3.0, 5.0]), 2.0);
        // The pillar (x in [4, 6], y in [5, 7]): its nearest cell centre 1 m from (3.05, 5.55).
        assert!((field.distance([3.05, 5.55]) - 1.0).abs() < 1e-6);
    }

    /// The room's field scored by [`MODEL`], an LMS1xx scan from `truth` in it, its beams.
    fn room_scan() -> (Scores, Vec<f64>, Beams, Pose2, LikelihoodField) {
        let grid = room();
        let field = LikelihoodField::new(&grid, 1.0, 0.05, 2.0);
        let spec = LidarSpec::lms1xx();
        let truth = Pose2::new(2.6, 6.3, 0.4);
        let ranges = spec.scan(&RayGrid::new(&grid, 1.0), truth, ScanNoise::new(3, 0));
        let angles: Vec<f64> = (0..spec.samples).map(|i| spec.angle(i)).collect();
        let (scores, beams) = (MODEL.scores(&field), MODEL.beams_of(&angles));
        (scores, ranges, beams, truth, field)
    }

    #[test]
    fn many_poses_at_once_weigh_what_each_does_alone_to_the_bit() {
        let (scores, ranges, beams, ..) = room_scan();
        // 1003 poses (not a whole number of vectors), some off the map.
        let poses: Vec<Pose2> = (0..1003)
            .map(|k| {
                let f = k as f64;
                Pose2::new(
                    2.6 + (f * 0.37).sin() * 4.0,
                    6.3 + (f * 0.11).cos() * 6.0,
                    f * 0.013,
                )
            })
            .collect();
        let mut all = Vec::new();
        let headings: Vec<(f64, f64)> = poses.iter().map(|p| p.yaw.sin_cos()).collect();
        MODEL.weights(&scores, (&poses, &headings), &ranges, &beams, &mut all);
        // And the build for processors without AVX2 (the plain one).
        let column = |f: fn(&Pose2) -> f64| poses.iter().map(f).collect::<Vec<f64>>();
        let (xs, ys) = (column(|p| p.x), column(|p| p.y));
        let (coss, sins) = (column(|p| p.yaw.cos()), column(|p| p.yaw.sin()));
        let scan = PosedScan {
            scores: &scores,
            ranges: &ranges,
            beams: &beams,
            xs: &xs,
            ys: &ys,
            coss: &coss,
            sins: &sins,
        };
        let mut plain = vec![1.0; poses.len()];
        let mut cells = vec![0; poses.len()];
        MODEL.sum(&scan, &mut cells, &mut plain);
        for ((pose, w), p) in poses.iter().zip(&all).zip(&plain) {
            let alone = MODEL.weight(&scores, *pose, &ranges, &beams);
            assert_eq!(alone.to_bits(), w.to_bits(), "{pose:?}");
            assert_eq!(alone.to_bits(), p.to_bits(), "{pose:?}");
        }
    }

    #[test]
    fn the_true_pose_scores_highest() {
        let (scores, ranges, beams, truth, field) = room_scan();
        let score = |p: Pose2| MODEL.weight(&scores, p, &ranges, &beams);
        let best = score(truth);
        for (dx, dy, dyaw) in [
            (0.1, 0.0, 0.0),
            (-0.1, 0.0, 0.0),
            (0.0, 0.1, 0.0),
            (0.0, -0.1, 0.0),
            (0.0, 0.0, 0.05),
            (0.0, 0.0, -0.05),
            (0.3, -0.2, 0.1),
        ] {
            let off = Pose2::new(truth.x + dx, truth.y + dy, truth.yaw + dyaw);
            assert!(score(off) < best, "{off:?}: {} ≥ {best}", score(off));
        }
        // 60 beams of 720: every 12th.
        assert_eq!(MODEL.beams(720).count(), 60);
        // The formula: one beam ending on a wall scores 1 + (0.5 + 0.5/30)³.
        let one = SensorModel {
            max_beams: 1,
            ..MODEL
        };
        let on_wall = one.weight(
            &one.scores(&field),
            Pose2::new(2.5, 5.0, 0.0),
            &[1.55],
            &one.beams_of(&[0.0]),
        );
        assert!(
            (on_wall - (1.0 + (0.5f64 + 0.5 / 30.0).powi(3))).abs() < 1e-7,
            "{on_wall}"
        );
    }
}
