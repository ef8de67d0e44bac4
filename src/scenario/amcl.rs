//! `[sensing.amcl]`: Nav2's AMCL, by Nav2's names, nav2_bringup's values as defaults.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[sensing.amcl]`: Nav2's AMCL (`sensing.source = "amcl"`).
    AmclParams, AmclPatch, "sensing.amcl" {
        /// Fewest particles. Default 500.
        min_particles: u32,
        /// Most particles (and the number it starts with). Default 2000.
        max_particles: u32,
        /// Rotation noise from rotation. Default 0.2.
        alpha1: f64,
        /// Rotation noise from translation. Default 0.2.
        alpha2: f64,
        /// Translation noise from translation. Default 0.2.
        alpha3: f64,
        /// Translation noise from rotation. Default 0.2.
        alpha4: f64,
        /// The sensor model: `likelihood_field` or `beam` (each beam against the map's range
        /// along it). Default likelihood_field.
        laser_model_type: String,
        /// Weight of the sensor model's hit term. Default 0.5.
        z_hit: f64,
        /// Weight of its random term. Default 0.5.
        z_rand: f64,
        /// The beam model's weight of a short reading. Default 0.05.
        z_short: f64,
        /// The beam model's weight of a max-range reading. Default 0.05.
        z_max: f64,
        /// The beam model's λ of a short reading's exponential (1/m). Default 0.1.
        lambda_short: f64,
        /// σ of the hit term (m). Default 0.2.
        sigma_hit: f64,
        /// Beams used per update. Default 60.
        max_beams: u32,
        /// The likelihood field's distance cap (m). Default 2.0.
        laser_likelihood_max_dist: f64,
        /// Update once the odometry moved this far (m). Default 0.25.
        update_min_d: f64,
        /// …or turned this much (rad). Default 0.2.
        update_min_a: f64,
        /// Resample every this many updates. Default 1.
        resample_interval: u32,
        /// The slow average's rate of the random-particle injection (0: none). Default 0.0.
        recovery_alpha_slow: f64,
        /// The fast average's rate. Default 0.0.
        recovery_alpha_fast: f64,
        /// KLD-sampling's error bound. Default 0.05.
        pf_err: f64,
        /// KLD-sampling's z (Nav2 uses the value itself). Default 0.99.
        pf_z: f64,
    } optional {
        /// Where the particles start, `[x, y, yaw]` (m, m, rad; Nav2's `initial_pose` with
        /// `set_initial_pose`), spread by Nav2's initial covariance. Absent: the run's start.
        initial_pose: [f64; 3],
    }
}

/// The sensor models pathreel has.
pub const LASER_MODELS: [&str; 2] = ["likelihood_field", "beam"];

impl AmclParams {
    /// Every key's range (key, value, low, high, whether low itself is allowed).
    pub(super) fn ranges(&self) -> Vec<(&'static str, f64, f64, f64, bool)> {
        vec![
            (
                "sensing.amcl.min_particles",
                f64::from(self.min_particles),
                1.0,
                1e6,
                true,
            ),
            (
                "sensing.amcl.max_particles",
                f64::from(self.max_particles),
                1.0,
                1e6,
                true,
            ),
            ("sensing.amcl.alpha1", self.alpha1, 0.0, 100.0, true),
            ("sensing.amcl.alpha2", self.alpha2, 0.0, 100.0, true),
            ("sensing.amcl.alpha3", self.alpha3, 0.0, 100.0, true),
            ("sensing.amcl.alpha4", self.alpha4, 0.0, 100.0, true),
            ("sensing.amcl.z_hit", self.z_hit, 0.0, 1.0, true),
            ("sensing.amcl.z_short", self.z_short, 0.0, 1.0, true),
            ("sensing.amcl.z_max", self.z_max, 0.0, 1.0, true),
            (
                "sensing.amcl.lambda_short",
                self.lambda_short,
                0.0,
                100.0,
                false,
            ),
            ("sensing.amcl.z_rand", self.z_rand, 0.0, 1.0, true),
            ("sensing.amcl.sigma_hit", self.sigma_hit, 0.0, 10.0, false),
            (
                "sensing.amcl.max_beams",
                f64::from(self.max_beams),
                1.0,
                1e5,
                true,
            ),
            (
                "sensing.amcl.laser_likelihood_max_dist",
                self.laser_likelihood_max_dist,
                0.0,
                100.0,
                false,
            ),
            (
                "sensing.amcl.update_min_d",
                self.update_min_d,
                0.0,
                100.0,
                true,
            ),
            (
                "sensing.amcl.update_min_a",
                self.update_min_a,
                0.0,
                10.0,
                true,
            ),
            (
                "sensing.amcl.resample_interval",
                f64::from(self.resample_interval),
                1.0,
                1e6,
                true,
            ),
            (
                "sensing.amcl.recovery_alpha_slow",
                self.recovery_alpha_slow,
                0.0,
                1.0,
                true,
            ),
            (
                "sensing.amcl.recovery_alpha_fast",
                self.recovery_alpha_fast,
                0.0,
                1.0,
                true,
            ),
            ("sensing.amcl.pf_err", self.pf_err, 0.0, 1.0, false),
            ("sensing.amcl.pf_z", self.pf_z, 0.0, 10.0, false),
        ]
    }

    /// What the ranges do not say: the particle counts in order, a sensor model pathreel has.
    pub(super) fn check(&self) -> std::result::Result<(), String> {
        if let Some(p) = self.initial_pose
            && !p.iter().all(|v| v.is_finite())
        {
            return Err(format!(
                "`sensing.amcl.initial_pose` = {p:?}: must be three finite numbers [x, y, yaw]"
            ));
        }
        if self.min_particles > self.max_particles {
            return Err(format!(
                "`sensing.amcl.min_particles` = {} is more than `sensing.amcl.max_particles` = {}",
                self.min_particles, self.max_particles
            ));
        }
        if !LASER_MODELS.contains(&self.laser_model_type.as_str()) {
            return Err(format!(
                "`sensing.amcl.laser_model_type` = \"{}\": not a sensor model; pathreel has {}",
                self.laser_model_type,
                LASER_MODELS.join(", ")
            ));
        }
        Ok(())
    }
}
