//! AMCL as a pose source: the scanner's scans of the world (the map's walls) at its rate from
//! the true pose, the encoders' dead reckoning as the odometry, and the filter's estimate
//! carried by that odometry between its updates.

use super::likelihood::Beams;
use super::{Amcl, FilterParams};
use crate::plan::{Grid, Plan};
use crate::planar::{Pose2, WheelSpeeds};
use crate::sensing::lidar::Scanner;
use crate::sensing::{DeadReckoning, FilterState, Localizer};

/// The likelihood field's cells (m): fine enough that a beam's end point lands in the cell it
/// hit, whatever the map's own cells are.
const FIELD_RESOLUTION_M: f64 = 0.05;

/// Nav2's AMCL fed a simulated scanner.
pub struct AmclLocalizer {
    filter: Option<Amcl>,
    params: FilterParams,
    initial: Option<Pose2>,
    grid: Grid,
    cell_size_m: f64,
    scanner: Scanner,
    beams: Beams,
    odometry: DeadReckoning,
    seed: u64,
    /// The scanner's scans so far, and when the next one is due.
    scans: u64,
    next_scan_s: f64,
    /// What the last estimate did: the scan it took, and where the filter updated, its pose
    /// and covariance.
    took_scan: Option<u64>,
    update: Option<(Pose2, [f64; 4])>,
    /// [`Localizer::position_sigma_m`] of the particles as they are (they change only at an
    /// update; the controller asks every tick).
    position_sigma: f64,
}

impl AmclLocalizer {
    /// AMCL with `params` on `plan`'s map reading `scanner`, the odometry over `tread_m`, the
    /// filter seeded by `seed`; the particles start around `initial`, or where absent the first
    /// pose it is asked for (the run's start).
    pub fn new(
        plan: &Plan,
        (params, initial): (FilterParams, Option<Pose2>),
        scanner: Scanner,
        tread_m: f64,
        seed: u64,
    ) -> Self {
        let spec = &scanner.spec;
        let angles: Vec<f64> = (0..spec.samples).map(|i| spec.angle(i)).collect();
        AmclLocalizer {
            filter: None,
            initial,
            grid: plan.grid.clone(),
            cell_size_m: plan.cell_size_m,
            beams: params.sensor.beams_of(&angles),
            params,
            scanner,
            odometry: DeadReckoning::encoders(tread_m),
            seed,
            scans: 0,
            next_scan_s: 0.0,
            took_scan: None,
            update: None,
            position_sigma: 0.0,
        }
    }

    /// The particles now (none before the first estimate).
    pub fn particles(&self) -> &[super::Particle] {
        self.filter.as_ref().map_or(&[], |f| f.particles())
    }
}

impl Localizer for AmclLocalizer {
    fn name(&self) -> &'static str {
        "amcl"
    }

    fn estimate(&mut self, t_s: f64, truth: Pose2) -> Pose2 {
        let odom = self.odometry.estimate(t_s, truth);
        let fresh = self.filter.is_none();
        let filter = self.filter.get_or_insert_with(|| {
            Amcl::new(
                &self.grid,
                self.cell_size_m,
                FIELD_RESOLUTION_M,
                self.params.clone(),
                self.initial.unwrap_or(truth),
                self.seed,
            )
        });
        self.took_scan = None;
        self.update = None;
        if t_s + 1e-9 >= self.next_scan_s {
            self.next_scan_s += 1.0 / self.scanner.spec.rate_hz;
            let number = self.scans;
            self.took_scan = Some(number);
            self.scans += 1;
            // Only the beams the filter reads, and only for a scan it takes: every reading is
            // the one the whole scan would have given.
            if filter.wants_update(odom) {
                let rays = self.beams.indices();
                let ranges = self.scanner.scan_rays(truth, rays, number);
                if filter.offer(odom, &ranges, &self.beams, self.scanner.mount) {
                    self.update = Some((filter.pose(odom), filter.covariance()));
                }
            }
        }
        let pose = filter.pose(odom);
        if fresh || self.update.is_some() {
            self.position_sigma = spread(self.particles());
        }
        pose
    }

    fn advanced(&mut self, commanded: WheelSpeeds, measured: Option<WheelSpeeds>, dt_s: f64) {
        self.odometry.advanced(commanded, measured, dt_s);
    }

    fn filter_state(&self) -> Option<FilterState> {
        self.filter.as_ref().map(|f| FilterState {
            particles: f.particles().len(),
            converged: f.converged(),
            scan: self.took_scan,
            update: self.update,
        })
    }

    fn particle_positions(&self) -> Vec<[f32; 2]> {
        let particles = self.particles();
        particles
            .iter()
            .map(|p| [p.pose.x as f32, p.pose.y as f32])
            .collect()
    }

    fn position_sigma_m(&self) -> f64 {
        self.position_sigma
    }
}

/// The particles' weighted spread about their mean, as a σ per axis (m; 0 for none).
fn spread(particles: &[super::Particle]) -> f64 {
    if particles.is_empty() {
        return 0.0;
    }
    let (mut x, mut y) = (0.0, 0.0);
    for p in particles {
        x += p.weight * p.pose.x;
        y += p.weight * p.pose.y;
    }
    let spread: f64 = particles
        .iter()
        .map(|p| p.weight * ((p.pose.x - x).powi(2) + (p.pose.y - y).powi(2)))
        .sum();
    (spread / 2.0).sqrt()
}
