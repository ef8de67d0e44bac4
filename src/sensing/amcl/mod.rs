//! Nav2's AMCL (nav2_amcl): a particle filter on the map, a laser scan and wheel odometry, in
//! small pieces each tested against its formula — the motion model ([`motion`]), the
//! likelihood-field and beam sensor models ([`likelihood`], [`beam`]), KLD-sampling's bins and
//! limit ([`kld`]) —
//! and [`Amcl`], which runs them as amcl_node does: an update once the odometry has moved
//! `update_min_d` or turned `update_min_a`, a resample every `resample_interval` updates with
//! random particles injected by the `recovery_alpha_slow` / `_fast` averages, and the estimate
//! as the heaviest cluster's mean, carried between updates by the odometry (map → odom).
//! Seeded: the same inputs give the same particles to the bit.

pub mod beam;
pub mod kld;
pub mod likelihood;
mod localizer;
pub mod motion;

pub use localizer::AmclLocalizer;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::plan::{Cell, Grid};
use crate::planar::{Point, Pose2, wrap};
use crate::sensing::lidar::RayGrid;
use beam::BeamModel;
use likelihood::{Beams, LikelihoodField, Scores, SensorModel};
use motion::{Motion, MotionNoise};

/// The filter's keys, by Nav2's names (nav2_bringup's values in [`FilterParams::nav2`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterParams {
    /// Fewest particles.
    pub min_particles: usize,
    /// Most particles.
    pub max_particles: usize,
    /// The motion model's noise.
    pub noise: MotionNoise,
    /// The sensor model: the likelihood field's keys (and the beams both models use).
    pub sensor: SensorModel,
    /// Nav2's beam model in the likelihood field's place (`laser_model_type = "beam"`).
    pub beam: Option<BeamModel>,
    /// The likelihood field's distance cap (m).
    pub laser_likelihood_max_dist: f64,
    /// Update after this much travel (m)…
    pub update_min_d: f64,
    /// …or this much turn (rad).
    pub update_min_a: f64,
    /// Resample every this many updates.
    pub resample_interval: usize,
    /// The slow average's rate (0: no random particles).
    pub recovery_alpha_slow: f64,
    /// The fast average's rate.
    pub recovery_alpha_fast: f64,
    /// KLD's ε.
    pub pf_err: f64,
    /// KLD's z.
    pub pf_z: f64,
}

impl FilterParams {
    /// The scenario's `[sensing.amcl]`, for a scanner reaching `range_max`.
    pub fn from_keys(k: &crate::scenario::AmclParams, range_max: f64) -> Self {
        FilterParams {
            min_particles: k.min_particles as usize,
            max_particles: k.max_particles as usize,
            noise: MotionNoise {
                alpha1: k.alpha1,
                alpha2: k.alpha2,
                alpha3: k.alpha3,
                alpha4: k.alpha4,
            },
            sensor: SensorModel {
                z_hit: k.z_hit,
                z_rand: k.z_rand,
                sigma_hit: k.sigma_hit,
                max_beams: k.max_beams as usize,
                range_max,
            },
            beam: (k.laser_model_type == "beam").then_some(BeamModel {
                z_hit: k.z_hit,
                z_short: k.z_short,
                z_max: k.z_max,
                z_rand: k.z_rand,
                sigma_hit: k.sigma_hit,
                lambda_short: k.lambda_short,
                range_max,
            }),
            laser_likelihood_max_dist: k.laser_likelihood_max_dist,
            update_min_d: k.update_min_d,
            update_min_a: k.update_min_a,
            resample_interval: k.resample_interval as usize,
            recovery_alpha_slow: k.recovery_alpha_slow,
            recovery_alpha_fast: k.recovery_alpha_fast,
            pf_err: k.pf_err,
            pf_z: k.pf_z,
        }
    }

    /// nav2_bringup's `amcl` section (`nav2_params.yaml`), for a scanner reaching `range_max`.
    pub fn nav2(range_max: f64) -> Self {
        FilterParams {
            min_particles: 500,
            max_particles: 2000,
            noise: MotionNoise {
                alpha1: 0.2,
                alpha2: 0.2,
                alpha3: 0.2,
                alpha4: 0.2,
            },
            sensor: SensorModel {
                z_hit: 0.5,
                z_rand: 0.5,
                sigma_hit: 0.2,
                max_beams: 60,
                range_max,
            },
            beam: None,
            laser_likelihood_max_dist: 2.0,
            update_min_d: 0.25,
            update_min_a: 0.2,
            resample_interval: 1,
            recovery_alpha_slow: 0.0,
            recovery_alpha_fast: 0.0,
            pf_err: 0.05,
            pf_z: 0.99,
        }
    }
}

/// A pose hypothesis and its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Where it puts the robot.
    pub pose: Pose2,
    /// Its weight (the set's sum to 1 after each update).
    pub weight: f64,
}

/// How near the particles' mean, in x and in y, every particle must be for the filter to count
/// as converged (m): Nav2's `dist_threshold`, fixed at 0.5 in its `pf_alloc`.
pub const CONVERGED_WITHIN_M: f64 = 0.5;

/// Nav2's `pf_update_converged`: every particle within [`CONVERGED_WITHIN_M`] of the particles'
/// unweighted mean, in x and in y.
fn converged(particles: &[Particle]) -> bool {
    if particles.is_empty() {
        return false;
    }
    let n = particles.len() as f64;
    let mean_x = particles.iter().map(|p| p.pose.x).sum::<f64>() / n;
    let mean_y = particles.iter().map(|p| p.pose.y).sum::<f64>() / n;
    particles.iter().all(|p| {
        (p.pose.x - mean_x).abs() <= CONVERGED_WITHIN_M
            && (p.pose.y - mean_y).abs() <= CONVERGED_WITHIN_M
    })
}

/// The particle filter.
#[derive(Debug, Clone)]
pub struct Amcl {
    params: FilterParams,
    scores: Scores,
    /// The map's walls for the beam model's rays, where it is the sensor model.
    world: Option<RayGrid>,
    /// The map, for its free cells' centres (where random particles go), listed the first
    /// time the filter injects any.
    grid: Grid,
    cell_size_m: f64,
    free: Option<Vec<Point>>,
    particles: Vec<Particle>,
    rng: ChaCha8Rng,
    w_slow: f64,
    w_fast: f64,
    /// The odometry's pose at the last update.
    odom_at_update: Option<Pose2>,
    updates: usize,
    /// The estimate at the last update.
    estimate: Pose2,
    /// Nav2's convergence flag, as its last resampling left it.
    converged: bool,
    /// Each particle's sensor factor in an update (kept to reuse its memory).
    factors: Vec<f64>,
    /// Each particle's KLD bin, as the last resampling drew it (empty once they have moved).
    bins: Vec<kld::Bin>,
    /// Each particle's heading's sine and cosine, as the last sensor update worked them out
    /// (empty once they have moved, or where the beam model was the sensor model).
    headings: Vec<(f64, f64)>,
}

impl Amcl {
    /// A filter on `grid`'s walls (cells of `cell_size_m`, the likelihood field at
    /// `field_resolution_m`), its particles spread around `initial` with Nav2's σ (0.5 m,
    /// 0.5 m, π/12), drawn from `seed`.
    pub fn new(
        grid: &Grid,
        cell_size_m: f64,
        field_resolution_m: f64,
        params: FilterParams,
        initial: Pose2,
        seed: u64,
    ) -> Self {
        let field = LikelihoodField::new(
            grid,
            cell_size_m,
            field_resolution_m,
            params.laser_likelihood_max_dist,
        );
        let scores = params.sensor.scores(&field);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = params.max_particles.max(1);
        let sigma = [0.5, 0.5, std::f64::consts::PI / 12.0];
        let particles = (0..n)
            .map(|_| {
                let mut g = |s: f64| -> f64 {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    s * z
                };
                Particle {
                    pose: Pose2::new(
                        initial.x + g(sigma[0]),
                        initial.y + g(sigma[1]),
                        wrap(initial.yaw + g(sigma[2])),
                    ),
                    weight: 1.0 / n as f64,
                }
            })
            .collect();
        Amcl {
            world: params.beam.map(|_| RayGrid::new(grid, cell_size_m)),
            params,
            scores,
            grid: grid.clone(),
            cell_size_m,
            free: None,
            particles,
            rng,
            w_slow: 0.0,
            w_fast: 0.0,
            odom_at_update: None,
            updates: 0,
            estimate: initial,
            converged: false,
            factors: Vec::new(),
            bins: Vec::new(),
            headings: Vec::new(),
        }
    }

    /// The particles now.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// The particle set's weighted covariance as Nav2's `pf_cluster_stats` works it out for the
    /// whole set (what its `amcl_pose` carries): x–x, x–y, y–y (m²) and the heading's circular
    /// variance `−2 ln |mean of (cos θ, sin θ)|` (rad²).
    pub fn covariance(&self) -> [f64; 4] {
        let (mut w, mut x, mut y, mut xx, mut xy, mut yy, mut c, mut s) =
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        for p in &self.particles {
            let q = p.weight;
            w += q;
            x += q * p.pose.x;
            y += q * p.pose.y;
            xx += q * p.pose.x * p.pose.x;
            xy += q * p.pose.x * p.pose.y;
            yy += q * p.pose.y * p.pose.y;
            c += q * p.pose.yaw.cos();
            s += q * p.pose.yaw.sin();
        }
        if w <= 0.0 {
            return [0.0; 4];
        }
        let (mx, my) = (x / w, y / w);
        [
            xx / w - mx * mx,
            xy / w - mx * my,
            yy / w - my * my,
            -2.0 * ((c / w).hypot(s / w)).ln(),
        ]
    }

    /// Nav2's convergence flag: set by a resampling after which every particle lies within
    /// [`CONVERGED_WITHIN_M`] of the particles' (unweighted) mean in x and in y, cleared by one
    /// after which any does not; false until the first resampling.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// The pose estimate for the odometry's pose `odom`: the last update's estimate carried by
    /// the odometry since (Nav2's map → odom transform with live odometry).
    pub fn pose(&self, odom: Pose2) -> Pose2 {
        match self.odom_at_update {
            Some(then) => self.estimate.compose(then.relative(odom)),
            None => self.estimate,
        }
    }

    /// Whether a scan offered with the odometry's pose `odom` would update the filter: it never
    /// updated, or the odometry moved `update_min_d` or turned `update_min_a` since it last did.
    pub fn wants_update(&self, odom: Pose2) -> bool {
        self.odom_at_update.is_none_or(|then| {
            let moved = then.relative(odom);
            moved.x.hypot(moved.y) >= self.params.update_min_d
                || moved.yaw.abs() >= self.params.update_min_a
        })
    }

    /// The beams the sensor model uses of a scan whose rays point at `angles`.
    pub fn beams_of(&self, angles: &[f64]) -> Beams {
        self.params.sensor.beams_of(angles)
    }

    /// Offers a scan (`ranges`, of which the filter reads `beams`, from a scanner at `mount` in
    /// the robot's frame) with the odometry's pose `odom`; the filter updates where
    /// [`Amcl::wants_update`], and says whether it did.
    pub fn offer(&mut self, odom: Pose2, ranges: &[f64], beams: &Beams, mount: Pose2) -> bool {
        if !self.wants_update(odom) {
            return false;
        }
        let Some(then) = self.odom_at_update else {
            self.odom_at_update = Some(odom);
            self.update_sensor(ranges, beams, mount);
            return true;
        };
        let motion = Motion::between(then, odom);
        let sigmas = motion.sigmas(&self.params.noise);
        // The particles move: the bins they were drawn in and their headings' sines and
        // cosines no longer hold.
        self.bins.clear();
        self.headings.clear();
        for p in &mut self.particles {
            // The odometry's motion in its own frame, applied in each particle's.
            p.pose = motion.sample(p.pose, sigmas, &mut self.rng);
        }
        self.odom_at_update = Some(odom);
        self.update_sensor(ranges, beams, mount);
        true
    }

    fn update_sensor(&mut self, ranges: &[f64], beams: &Beams, mount: Pose2) {
        let sensor = self.params.sensor;
        let mut total = 0.0;
        if let (Some(model), Some(world)) = (&self.params.beam, &self.world) {
            self.headings.clear();
            for p in &mut self.particles {
                p.weight *= model.weight(world, p.pose.compose(mount), ranges, beams);
                total += p.weight;
            }
        } else {
            // Each particle's heading's sine and cosine, kept for the estimate. A scanner at
            // the robot's own frame sits where the particle does (its heading wrapped as a
            // composition wraps it, which mostly leaves it as it is) and turns with it.
            self.headings = self
                .particles
                .iter()
                .map(|p| p.pose.yaw.sin_cos())
                .collect();
            let at_robot = mount == Pose2::default();
            let (lasers, turns): (Vec<Pose2>, Vec<(f64, f64)>) = self
                .particles
                .iter()
                .zip(&self.headings)
                .map(|(p, &turn)| {
                    let laser = if at_robot {
                        Pose2::new(p.pose.x, p.pose.y, wrap(p.pose.yaw))
                    } else {
                        p.pose.compose(mount)
                    };
                    if laser.yaw.to_bits() == p.pose.yaw.to_bits() {
                        (laser, turn)
                    } else {
                        (laser, laser.yaw.sin_cos())
                    }
                })
                .unzip();
            sensor.weights(
                &self.scores,
                (&lasers, &turns),
                ranges,
                beams,
                &mut self.factors,
            );
            for (p, factor) in self.particles.iter_mut().zip(&self.factors) {
                p.weight *= factor;
                total += p.weight;
            }
        }
        if total > 0.0 && total.is_finite() {
            let n = self.particles.len() as f64;
            let w_avg = total / n;
            for p in &mut self.particles {
                p.weight /= total;
            }
            let (slow, fast) = (
                self.params.recovery_alpha_slow,
                self.params.recovery_alpha_fast,
            );
            if self.w_slow == 0.0 {
                self.w_slow = w_avg;
            } else {
                self.w_slow += slow * (w_avg - self.w_slow);
            }
            if self.w_fast == 0.0 {
                self.w_fast = w_avg;
            } else {
                self.w_fast += fast * (w_avg - self.w_fast);
            }
        } else {
            let n = self.particles.len() as f64;
            for p in &mut self.particles {
                p.weight = 1.0 / n;
            }
        }
        self.updates += 1;
        if self
            .updates
            .is_multiple_of(self.params.resample_interval.max(1))
        {
            self.resample();
        }
        self.estimate = self.heaviest_cluster_mean();
    }

    /// Nav2's resampling: each new particle a random free pose with probability
    /// `1 − w_fast / w_slow`, else drawn by weight (by bisection of the cumulative weights:
    /// the same distribution as Nav2's linear search), until KLD's limit for the bins filled
    /// so far is reached.
    fn resample(&mut self) {
        let p = &self.params;
        let w_diff = if self.w_slow > 0.0 {
            (1.0 - self.w_fast / self.w_slow).max(0.0)
        } else {
            0.0
        };
        let mut cumulative = Vec::with_capacity(self.particles.len());
        let mut sum = 0.0;
        for q in &self.particles {
            sum += q.weight;
            cumulative.push(sum);
        }
        if w_diff > 0.0 && self.free.is_none() {
            let grid = &self.grid;
            self.free = Some(
                (0..grid.rows())
                    .flat_map(|r| (0..grid.cols()).map(move |c| (r, c)))
                    .filter(|&cell| grid.cell(cell) != Cell::Wall && !grid.is_unknown(cell))
                    .map(|cell| grid.cell_centre(cell, self.cell_size_m))
                    .collect(),
            );
        }
        let free = self.free.as_deref().unwrap_or(&[]);
        let mut next = Vec::with_capacity(p.max_particles);
        let mut bins = kld::Bins::with_capacity(p.max_particles);
        self.bins.clear();
        // The drawn particles' headings' sines and cosines, where the set's are known.
        let carry = self.headings.len() == self.particles.len();
        let mut headings = Vec::with_capacity(if carry { p.max_particles } else { 0 });
        let (mut limit_bins, mut limit) = (usize::MAX, p.max_particles);
        while next.len() < p.max_particles {
            let pose = if w_diff > 0.0 && self.rng.random::<f64>() < w_diff && !free.is_empty() {
                let at = free[self.rng.random_range(0..free.len())];
                let yaw = self
                    .rng
                    .random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let pose = Pose2::new(at[0], at[1], yaw);
                if carry {
                    headings.push(pose.yaw.sin_cos());
                }
                pose
            } else {
                let r = self.rng.random::<f64>() * sum;
                let i = cumulative
                    .partition_point(|&c| c <= r)
                    .min(cumulative.len() - 1);
                if carry {
                    headings.push(self.headings[i]);
                }
                self.particles[i].pose
            };
            next.push(Particle { pose, weight: 1.0 });
            self.bins.push(bins.add(pose));
            // The limit moves only when a bin is newly occupied.
            if bins.count() != limit_bins {
                limit_bins = bins.count();
                limit = kld::limit(
                    limit_bins,
                    p.pf_err,
                    p.pf_z,
                    (p.min_particles, p.max_particles),
                );
            }
            if next.len() >= limit {
                break;
            }
        }
        if w_diff > 0.0 {
            // Nav2 starts the averages afresh once it injects.
            self.w_slow = 0.0;
            self.w_fast = 0.0;
        }
        let n = next.len() as f64;
        for q in &mut next {
            q.weight = 1.0 / n;
        }
        self.particles = next;
        self.headings = headings;
        self.converged = converged(&self.particles);
    }

    /// The weighted mean of the heaviest cluster of occupied bins (bins touching in any of x,
    /// y and heading are one cluster, as Nav2's k-d tree clusters them).
    fn heaviest_cluster_mean(&self) -> Pose2 {
        // The particles by bin, in bin order and within a bin in the set's order; each
        // occupied bin once, with where its particles start.
        let drawn;
        let bins = if self.bins.len() == self.particles.len() {
            &self.bins
        } else {
            drawn = self.particles.iter().map(|q| kld::bin(q.pose)).collect();
            &drawn
        };
        let by_bin = kld::sorted(bins);
        let mut keys: Vec<kld::Bin> = Vec::new();
        let mut starts: Vec<usize> = Vec::new();
        for (k, &i) in by_bin.iter().enumerate() {
            let key = bins[i as usize];
            if keys.last() != Some(&key) {
                keys.push(key);
                starts.push(k);
            }
        }
        starts.push(by_bin.len());
        let index = kld::BinIndex::new(&keys);
        // Clusters: the bins linked through their 26 neighbours, each grown breadth first
        // from its lowest bin.
        let mut label = vec![usize::MAX; keys.len()];
        let mut clusters: Vec<Vec<usize>> = Vec::new();
        for first in 0..keys.len() {
            if label[first] != usize::MAX {
                continue;
            }
            let id = clusters.len();
            let mut members = vec![first];
            label[first] = id;
            let mut k = 0;
            while k < members.len() {
                let (x, y, a) = keys[members[k]];
                for (dx, dy, da) in neighbours() {
                    if let Some(n) = index.get((x + dx, y + dy, a + da))
                        && label[n] == usize::MAX
                    {
                        label[n] = id;
                        members.push(n);
                    }
                }
                k += 1;
            }
            clusters.push(members);
        }
        fn of<'a>(
            members: &'a [usize],
            by_bin: &'a [u32],
            starts: &'a [usize],
        ) -> impl Iterator<Item = usize> + 'a {
            members
                .iter()
                .flat_map(move |&b| by_bin[starts[b]..starts[b + 1]].iter().map(|&i| i as usize))
        }
        let particles = |members| of(members, &by_bin, &starts);
        // The heaviest (the first of equals), then its weighted mean.
        let mut best: Option<(f64, &[usize])> = None;
        for members in &clusters {
            let w: f64 = particles(members).fold(0.0, |w, i| w + self.particles[i].weight);
            if best.is_none_or(|(b, _)| w > b) {
                best = Some((w, members));
            }
        }
        match best {
            Some((w, members)) if w > 0.0 => {
                let (mut x, mut y, mut c, mut s) = (0.0, 0.0, 0.0, 0.0);
                let known = self.headings.len() == self.particles.len();
                for i in particles(members) {
                    let q = &self.particles[i];
                    let (sin, cos) = if known {
                        self.headings[i]
                    } else {
                        q.pose.yaw.sin_cos()
                    };
                    x += q.weight * q.pose.x;
                    y += q.weight * q.pose.y;
                    c += q.weight * cos;
                    s += q.weight * sin;
                }
                Pose2::new(x / w, y / w, s.atan2(c))
            }
            _ => self.estimate,
        }
    }
}

/// The 26 neighbouring bins' offsets.
fn neighbours() -> impl Iterator<Item = (i64, i64, i64)> {
    (-1..=1)
        .flat_map(|dx| (-1..=1).flat_map(move |dy| (-1..=1).map(move |da| (dx, dy, da))))
        .filter(|&d| d != (0, 0, 0))
}

/// A 10 × 10 m room of 1 m cells, walls all round, a 2 × 2 m pillar at x, y in [4, 6] × [5, 7].
#[cfg(test)]
pub(crate) fn room() -> Grid {
    let rows: Vec<String> = [
        "##########",
        "#S.......#",
        "#........#",
        "#...##...#",
        "#...##...#",
        "#........#",
        "#........#",
        "#.......G#",
        "#........#",
        "##########",
    ]
    .iter()
    .map(|r| r.to_string())
    .collect();
    Grid::parse(&rows, 3.0).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensing::lidar::{LidarSpec, RayGrid, ScanNoise};

    /// Drives a robot through `leg_ends` (turning on the spot to each, then straight there in
    /// 0.1 m steps) on odometry 2 % long that drifts 0.2° a step to the left, scanning with the
    /// LMS1xx every step: the filter's RMS position error, the
    /// odometry's final error, the filter's last particle count and whether it ended converged.
    fn track(grid: &Grid, cell: f64, start: Pose2, leg_ends: &[Point]) -> (f64, f64, usize, bool) {
        let spec = LidarSpec::lms1xx();
        let world = RayGrid::new(grid, cell);
        let angles: Vec<f64> = (0..spec.samples).map(|i| spec.angle(i)).collect();
        let beams = FilterParams::nav2(spec.range_max).sensor.beams_of(&angles);
        let mut amcl = Amcl::new(
            grid,
            cell,
            0.05,
            FilterParams::nav2(spec.range_max),
            start,
            1,
        );
        let mut scans = 0;
        let (mut truth, mut odom) = (start, start);
        let mut errors = Vec::new();
        for &end in leg_ends {
            // Turn on the spot to face the leg's end, 0.05 rad a step, then drive to it.
            let turn = wrap((end[1] - truth.y).atan2(end[0] - truth.x) - truth.yaw);
            let turns = (turn.abs() / 0.05).ceil() as usize;
            let mut steps = vec![Pose2::new(0.0, 0.0, turn / turns.max(1) as f64); turns];
            let n = (truth.distance_to(end) / 0.1).floor() as usize;
            steps.extend(std::iter::repeat_n(Pose2::new(0.1, 0.0, 0.0), n));
            for step in steps {
                truth = truth.compose(step);
                let drift = Pose2::new(step.x * 1.02, 0.0, step.yaw + 0.2f64.to_radians());
                odom = odom.compose(drift);
                let ranges = spec.scan(&world, truth, ScanNoise::new(9, scans));
                scans += 1;
                amcl.offer(odom, &ranges, &beams, Pose2::default());
                errors.push(amcl.pose(odom).distance_to(truth.position()));
            }
        }
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        (
            rms,
            odom.distance_to(truth.position()),
            amcl.particles().len(),
            amcl.converged(),
        )
    }

    #[test]
    fn it_tracks_a_robot_on_drifting_odometry_in_a_room() {
        // A 10 × 10 m room of 1 m cells with a pillar, driven round a loop.
        let grid = room();
        let start = Pose2::new(2.0, 2.0, 0.0);
        let (rms, dead, particles, converged) = track(
            &grid,
            1.0,
            start,
            &[[8.0, 2.0], [8.0, 8.0], [2.0, 8.0], [2.0, 2.0]],
        );
        assert!(rms < 0.10, "rms {rms} m");
        assert!(dead > 1.0, "the odometry alone ends {dead} m off");
        // KLD shrank the set once it converged.
        assert!(particles < 2000, "{particles}");
        // Nav2's flag wants every particle within 0.5 m of their mean: with nav2_bringup's
        // alphas (0.2) the likelihood field's flat cubic sum leaves a few further out.
        assert!(!converged);
    }

    #[test]
    fn converged_is_navs_box_around_the_mean() {
        let at = |x: f64, y: f64| Particle {
            pose: Pose2::new(x, y, 0.0),
            weight: 0.5,
        };
        // Two particles 0.98 m apart: each 0.49 m from their mean, inside the 0.5 m box.
        assert!(converged(&[at(1.0, 2.0), at(1.98, 2.0)]));
        assert!(!converged(&[at(1.0, 2.0), at(2.02, 2.0)]));
        // The box is per axis, not a circle: 0.49 m off in x and in y (0.69 m away) holds.
        assert!(converged(&[at(0.0, 0.0), at(0.98, 0.98)]));
        assert!(!converged(&[]));
    }

    #[test]
    fn the_same_seed_gives_the_same_particles() {
        let scenario = crate::scenario::Scenario::article().unwrap();
        let plan = crate::plan::Plan::from_scenario(&scenario).unwrap();
        let make = |seed| {
            let mut a = Amcl::new(
                &plan.grid,
                plan.cell_size_m,
                0.1,
                FilterParams::nav2(30.0),
                Pose2::new(2.0, 2.0, 0.0),
                seed,
            );
            let beams = a.beams_of(&[0.0; 10]);
            a.offer(Pose2::default(), &[5.0; 10], &beams, Pose2::default());
            a.particles().to_vec()
        };
        assert_eq!(make(1), make(1));
        assert_ne!(make(1), make(2));
    }
}
