//! A simulated 2D LiDAR: rays from a mount on the robot, cast through the map's grid to the
//! first wall cell (the world's walls are the grid's wall cells as boxes, so the distance is
//! exact), with Gaussian range noise. A reading outside `[range_min, range_max]` is +∞ (REP 117,
//! as Gazebo's ray sensor gives them). Pure maths: the robot's own body is never hit.

use crate::plan::Grid;
use crate::planar::{Point, Pose2};
use crate::scenario::LidarModel;

/// What a scanner measures and how: the scenario's figures.
pub use crate::scenario::LidarFigures as LidarSpec;

impl LidarSpec {
    /// ROBOTIS' LDS-01 as turtlebot3_gazebo simulates it.
    pub fn lds_01() -> Self {
        LidarModel::Lds01.figures()
    }

    /// Clearpath's SICK LMS1xx.
    pub fn lms1xx() -> Self {
        LidarModel::Lms1xx.figures()
    }

    /// The angle between two neighbouring rays (rad; 0 for a scanner of one ray).
    pub fn angle_increment(&self) -> f64 {
        if self.samples < 2 {
            return 0.0;
        }
        (self.angle_max - self.angle_min) / f64::from(self.samples - 1)
    }

    /// The angle of ray `i` in the scanner's frame (rad).
    pub fn angle(&self, i: u32) -> f64 {
        if self.samples < 2 {
            return self.angle_min;
        }
        self.angle_min + self.angle_increment() * f64::from(i)
    }

    /// One scan from the scanner at `sensor` (its pose in the map frame) in `world`: a range per
    /// ray, +∞ where nothing is within range, with the noise of `noise`.
    pub fn scan(&self, world: &RayGrid, sensor: Pose2, noise: ScanNoise) -> Vec<f64> {
        self.scan_rays(world, sensor, 0..self.samples as usize, noise)
    }

    /// The readings of `rays` only, each what [`LidarSpec::scan`] reads for it (the noise is
    /// drawn per ray); the rays not taken are NaN.
    pub fn scan_rays(
        &self,
        world: &RayGrid,
        sensor: Pose2,
        rays: impl IntoIterator<Item = usize>,
        noise: ScanNoise,
    ) -> Vec<f64> {
        let mut ranges = vec![f64::NAN; self.samples as usize];
        for i in rays {
            let exact = world.cast(
                sensor.position(),
                sensor.yaw + self.angle(i as u32),
                self.range_max,
            );
            let reading = match exact {
                Some(d) if self.noise_sigma_m > 0.0 => d + self.noise_sigma_m * noise.normal(i),
                Some(d) => d,
                None => f64::INFINITY,
            };
            ranges[i] = if reading < self.range_min || reading > self.range_max {
                f64::INFINITY
            } else {
                reading
            };
        }
        ranges
    }
}

/// Which scan's noise: each reading's is a standard normal drawn from the run's seed, the
/// scan's number and the ray's, so any of a scan's rays reads the same whether or not the
/// others were cast.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanNoise {
    key: u64,
}

impl ScanNoise {
    /// The noise of scan number `scan` of a run seeded with `seed`.
    pub fn new(seed: u64, scan: u64) -> Self {
        ScanNoise {
            key: split_mix(split_mix(seed ^ 0x1fda_5ca9) ^ scan),
        }
    }

    /// Ray `ray`'s standard normal (Box–Muller on two uniforms from the key and the ray).
    pub fn normal(&self, ray: usize) -> f64 {
        let a = split_mix(self.key ^ (ray as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let b = split_mix(a);
        // 53-bit uniforms; the first in (0, 1] so that its logarithm is finite.
        let u1 = ((a >> 11) + 1) as f64 / (1u64 << 53) as f64;
        let u2 = (b >> 11) as f64 / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// A run's scanner: its figures as mounted, where it sits on the robot, the world its rays hit
/// and the run's seed for its noise. The run scans with it, and the export and the clip build
/// the same one from the run's record to read any scan it took again, ray for ray, from its
/// number and the robot's true pose then.
#[derive(Debug, Clone)]
pub struct Scanner {
    /// The scanner's figures, as mounted ([`crate::scenario::LidarParams::mounted`]).
    pub spec: LidarSpec,
    /// Where it sits in the robot's frame.
    pub mount: Pose2,
    world: RayGrid,
    seed: u64,
}

impl Scanner {
    /// The scanner of `sensing` on `grid` (cells of `cell_size_m`).
    pub fn new(sensing: &crate::scenario::SensingParams, grid: &Grid, cell_size_m: f64) -> Self {
        let (spec, [x, y, yaw]) = sensing.lidar.mounted();
        Scanner {
            spec,
            mount: Pose2::new(x, y, yaw),
            world: RayGrid::new(grid, cell_size_m),
            seed: sensing.seed,
        }
    }

    /// Whether it sits at the robot's own frame.
    pub fn at_robot_frame(&self) -> bool {
        self.mount == Pose2::default()
    }

    /// Scan number `number`, taken with the robot at `robot`: its readings.
    pub fn scan(&self, robot: Pose2, number: u64) -> Vec<f64> {
        self.scan_rays(robot, 0..self.spec.samples as usize, number)
    }

    /// The readings of `rays` only of that scan, each as the whole scan reads it; the rays not
    /// taken are NaN.
    pub fn scan_rays(
        &self,
        robot: Pose2,
        rays: impl IntoIterator<Item = usize>,
        number: u64,
    ) -> Vec<f64> {
        let sensor = robot.compose(self.mount);
        let noise = ScanNoise::new(self.seed, number);
        self.spec.scan_rays(&self.world, sensor, rays, noise)
    }

    /// The same scan's returns as points in the map frame (the rays with a reading).
    pub fn returns(&self, robot: Pose2, number: u64) -> Vec<Point> {
        let readings = self.scan(robot, number);
        let sensor = robot.compose(self.mount);
        readings
            .iter()
            .enumerate()
            .filter(|(_, r)| r.is_finite())
            .map(|(i, r)| {
                let bearing = sensor.yaw + self.spec.angle(i as u32);
                [sensor.x + r * bearing.cos(), sensor.y + r * bearing.sin()]
            })
            .collect()
    }
}

/// SplitMix64's finaliser: a well-mixed 64-bit word from any other.
fn split_mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The map's walls as rays see them.
#[derive(Debug, Clone)]
pub struct RayGrid {
    walls: Vec<bool>,
    rows: usize,
    cols: usize,
    cell_m: f64,
    origin_m: Point,
}

impl RayGrid {
    /// The wall cells of `grid` (cells of `cell_size_m`).
    pub fn new(grid: &Grid, cell_size_m: f64) -> Self {
        // Stored from the lower edge up, so that row index grows with y.
        RayGrid {
            walls: grid.walls_from_bottom(1),
            rows: grid.rows(),
            cols: grid.cols(),
            cell_m: cell_size_m,
            origin_m: grid.origin_m(),
        }
    }

    /// The distance from `from` along `angle` to the first wall cell, if one is within
    /// `max_m`; a ray that starts inside a wall is 0, one that leaves the map meets nothing.
    /// Cell by cell through the grid (Amanatides and Woo's traversal).
    pub fn cast(&self, from: Point, angle: f64, max_m: f64) -> Option<f64> {
        let (dx, dy) = (angle.cos(), angle.sin());
        let gx = (from[0] - self.origin_m[0]) / self.cell_m;
        let gy = (from[1] - self.origin_m[1]) / self.cell_m;
        let (mut cx, mut cy) = (gx.floor() as i64, gy.floor() as i64);
        let inside = |x: i64, y: i64| {
            x >= 0 && y >= 0 && (x as usize) < self.cols && (y as usize) < self.rows
        };
        let wall = |x: i64, y: i64| self.walls[y as usize * self.cols + x as usize];
        if !inside(cx, cy) {
            return None;
        }
        if wall(cx, cy) {
            return Some(0.0);
        }
        let (step_x, step_y) = (dx.signum() as i64, dy.signum() as i64);
        // Distance (in cells) along the ray to the next vertical and horizontal grid line.
        let next = |g: f64, c: i64, d: f64| {
            if d > 0.0 {
                ((c + 1) as f64 - g) / d
            } else if d < 0.0 {
                (c as f64 - g) / d
            } else {
                f64::INFINITY
            }
        };
        let (mut t_x, mut t_y) = (next(gx, cx, dx), next(gy, cy, dy));
        let (delta_x, delta_y) = (
            if dx != 0.0 {
                1.0 / dx.abs()
            } else {
                f64::INFINITY
            },
            if dy != 0.0 {
                1.0 / dy.abs()
            } else {
                f64::INFINITY
            },
        );
        let max_cells = max_m / self.cell_m;
        loop {
            let t = if t_x < t_y {
                cx += step_x;
                let t = t_x;
                t_x += delta_x;
                t
            } else {
                cy += step_y;
                let t = t_y;
                t_y += delta_y;
                t
            };
            if t > max_cells || !inside(cx, cy) {
                return None;
            }
            if wall(cx, cy) {
                return Some(t * self.cell_m);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 × 10 m room of 1 m cells, walls all round (so the inside is x, y in 1–9 m).
    fn room() -> RayGrid {
        let rows: Vec<String> = (0..10)
            .map(|r| {
                (0..10)
                    .map(|c| {
                        if r == 0 || c == 0 || r == 9 || c == 9 {
                            '#'
                        } else if (r, c) == (8, 1) {
                            'S'
                        } else if (r, c) == (1, 8) {
                            'G'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        RayGrid::new(&Grid::parse(&rows, 3.0).unwrap(), 1.0)
    }

    #[test]
    fn a_ray_stops_at_the_first_wall_face() {
        let world = room();
        let d = |x: f64, y: f64, deg: f64| world.cast([x, y], deg.to_radians(), 100.0);
        assert!((d(5.0, 5.0, 0.0).unwrap() - 4.0).abs() < 1e-12);
        assert!((d(5.0, 5.0, 180.0).unwrap() - 4.0).abs() < 1e-12);
        assert!((d(5.0, 2.5, 90.0).unwrap() - 6.5).abs() < 1e-12);
        // 45° from (5, 5): the corner wall cells meet the diagonal at x = y = 9.
        assert!((d(5.0, 5.0, 45.0).unwrap() - 4.0 * 2f64.sqrt()).abs() < 1e-9);
        // Beyond the range: nothing; inside a wall: 0.
        assert_eq!(world.cast([5.0, 5.0], 0.0, 3.9), None);
        assert_eq!(d(0.5, 5.0, 0.0), Some(0.0));
    }

    #[test]
    fn readings_outside_the_range_are_infinite_and_the_noise_has_its_sigma() {
        let world = room();
        let spec = LidarSpec {
            samples: 4,
            angle_min: 0.0,
            angle_max: 4.712_388_980_384_69,
            range_min: 0.12,
            range_max: 3.5,
            rate_hz: 5.0,
            noise_sigma_m: 0.0,
        };
        // At (7, 5): 2 m to +x, 4 m to +y (beyond 3.5), 6 m to −x, 4 m to −y.
        let scan = spec.scan(&world, Pose2::new(7.0, 5.0, 0.0), ScanNoise::new(1, 0));
        assert!((scan[0] - 2.0).abs() < 1e-9, "{scan:?}");
        assert!(scan[1..].iter().all(|r| r.is_infinite()), "{scan:?}");
        let noisy = LidarSpec {
            samples: 2000,
            angle_min: -0.01,
            angle_max: 0.01,
            noise_sigma_m: 0.05,
            ..spec
        };
        let readings = noisy.scan(&world, Pose2::new(7.0, 5.0, 0.0), ScanNoise::new(1, 4));
        let n = readings.len() as f64;
        let mean = readings.iter().sum::<f64>() / n;
        let var = readings.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert!((mean - 2.0).abs() < 0.01, "{mean}");
        assert!((var.sqrt() - 0.05).abs() < 0.005, "{}", var.sqrt());
        // A ray reads the same cast alone; another scan's noise is another draw.
        let alone = noisy.scan_rays(
            &world,
            Pose2::new(7.0, 5.0, 0.0),
            [17],
            ScanNoise::new(1, 4),
        );
        assert_eq!(alone[17], readings[17]);
        assert!(alone[16].is_nan());
        let next = noisy.scan(&world, Pose2::new(7.0, 5.0, 0.0), ScanNoise::new(1, 5));
        assert_ne!(next[17], readings[17]);
    }

    #[test]
    fn the_scan_noise_is_a_standard_normal() {
        // Mean 0, variance 1, and the share within one σ a normal's 68.3 %, over 10^5 draws.
        let n = 100_000;
        let draws: Vec<f64> = (0..n)
            .map(|i| ScanNoise::new(7, (i / 720) as u64).normal(i % 720))
            .collect();
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let within = draws.iter().filter(|d| d.abs() < 1.0).count() as f64 / n as f64;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
        assert!((within - 0.6827).abs() < 0.005, "{within}");
    }

    #[test]
    fn an_upside_down_scanner_off_the_robots_frame_sees_the_walls_where_they_are() {
        let sensing: crate::scenario::SensingParams = {
            let scenario = crate::scenario::Scenario::load(
                None,
                &[
                    "sensing.lidar.mount=[0.3, -0.2, 0.5]".into(),
                    "sensing.lidar.upside_down=true".into(),
                    "sensing.lidar.noise_sigma_m=0".into(),
                ],
            )
            .unwrap();
            scenario.sensing
        };
        let (spec, _) = sensing.lidar.mounted();
        // Its rays turn clockwise: the angles negated.
        assert_eq!(spec.angle(0), 2.356_194_490_192_345);
        assert_eq!(spec.angle(719), -2.356_194_490_192_345);
        let rows: Vec<String> = (0..10)
            .map(|r| {
                (0..10)
                    .map(|c| match (r, c) {
                        (0 | 9, _) | (_, 0 | 9) => '#',
                        (8, 1) => 'S',
                        (1, 8) => 'G',
                        _ => '.',
                    })
                    .collect()
            })
            .collect();
        let grid = Grid::parse(&rows, 3.0).unwrap();
        let scanner = Scanner::new(&sensing, &grid, 1.0);
        // From anywhere in the room, every return lies on a wall's inner face (x or y = 1 or 9).
        let robot = Pose2::new(4.2, 3.7, 2.0);
        let returns = scanner.returns(robot, 0);
        assert_eq!(returns.len(), 720);
        for [x, y] in returns {
            let on_face = [x - 1.0, x - 9.0, y - 1.0, y - 9.0]
                .iter()
                .any(|d| d.abs() < 1e-6);
            assert!(on_face, "({x}, {y})");
        }
        // Ray 0, at the scanner's own angle_min of −2.356, points at +2.356 from the mount's
        // heading upside down.
        let sensor = robot.compose(Pose2::new(0.3, -0.2, 0.5));
        let first = scanner.returns(robot, 0)[0];
        let bearing = (first[1] - sensor.y).atan2(first[0] - sensor.x);
        assert!(crate::planar::wrap(bearing - (sensor.yaw + 2.356_194_490_192_345)).abs() < 1e-9);
    }

    #[test]
    fn the_presets_are_the_makers_figures() {
        let lds = LidarSpec::lds_01();
        assert_eq!(
            (lds.samples, lds.range_min, lds.range_max),
            (360, 0.12, 3.5)
        );
        assert!((lds.angle(1) - 1f64.to_radians()).abs() < 1e-12);
        let sick = LidarSpec::lms1xx();
        assert_eq!(
            (sick.samples, sick.range_max, sick.rate_hz),
            (720, 30.0, 50.0)
        );
        assert!((sick.angle(719) - 2.356_194_490_192_345).abs() < 1e-12);
    }
}
