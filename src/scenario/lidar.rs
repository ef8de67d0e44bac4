//! `[sensing.lidar]`: the scanner AMCL reads, a maker's model with any of its figures changed.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[sensing.lidar]`: the scanner AMCL reads (`sensing.source = "amcl"`) and where it sits;
    /// each figure left out is the model's.
    LidarParams, LidarPatch, "sensing.lidar" {
        /// `lms1xx` (Clearpath's SICK LMS1xx: 720 rays over ±2.356 rad, 0.1–30 m, 50 Hz, σ
        /// 0.01 m) or `lds-01` (the TurtleBot3's, as turtlebot3_gazebo simulates it: 360 rays
        /// over a full turn, 0.12–3.5 m, 5 Hz, σ 0.01 m), or `description`: the Gazebo ray
        /// sensor (`ray`, `gpu_ray`, `gpu_lidar`) the robot's description carries, on `link`
        /// where given, its figures and its link (a figure it leaves out is the LMS1xx's).
        /// Default lms1xx.
        model: LidarModel,
    } optional {
        /// Rays per scan.
        samples: u32,
        /// The first ray's angle (rad).
        angle_min: f64,
        /// The last ray's angle (rad).
        angle_max: f64,
        /// Nearest reading (m); nearer is +∞.
        range_min: f64,
        /// Farthest reading (m); farther is +∞.
        range_max: f64,
        /// Scans a second (Hz).
        rate_hz: f64,
        /// Standard deviation of a reading (m).
        noise_sigma_m: f64,
        /// The link of the robot's description the scanner sits at (the TurtleBot3's
        /// `base_scan`): its pose at rest in the robot's frame, an upside-down mount (rolled π)
        /// included. Absent: `mount`.
        link: String,
        /// Where the scanner sits in the robot's frame, `[x, y, yaw]` (m, m, rad), where no
        /// `link` is given. Absent: at the robot's frame.
        mount: [f64; 3],
        /// The scanner is mounted upside down (rolled π): its rays turn clockwise seen from
        /// above. Absent: false, or as `link` is.
        upside_down: bool,
    }
}

/// A scanner's maker's figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LidarModel {
    /// Clearpath's SICK LMS1xx.
    #[serde(rename = "lms1xx")]
    Lms1xx,
    /// ROBOTIS' LDS-01 (TurtleBot3), as turtlebot3_gazebo simulates it.
    #[serde(rename = "lds-01")]
    Lds01,
    /// The Gazebo ray sensor of the robot's description, read when a run is prepared; until
    /// then (and for any figure the sensor leaves out) the LMS1xx's figures.
    #[serde(rename = "description")]
    Description,
}

/// What a scanner measures and how, every figure given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarFigures {
    /// Rays per scan, evenly spread from `angle_min` to `angle_max` (both included).
    pub samples: u32,
    /// The first ray's angle (rad).
    pub angle_min: f64,
    /// The last ray's angle (rad).
    pub angle_max: f64,
    /// Nearest reading (m).
    pub range_min: f64,
    /// Farthest reading (m).
    pub range_max: f64,
    /// Scans a second (Hz).
    pub rate_hz: f64,
    /// Standard deviation of a reading (m).
    pub noise_sigma_m: f64,
}

impl LidarModel {
    /// The maker's figures.
    pub fn figures(self) -> LidarFigures {
        match self {
            LidarModel::Lms1xx | LidarModel::Description => LidarFigures {
                samples: 720,
                angle_min: -2.356_194_490_192_345,
                angle_max: 2.356_194_490_192_345,
                range_min: 0.1,
                range_max: 30.0,
                rate_hz: 50.0,
                noise_sigma_m: 0.01,
            },
            LidarModel::Lds01 => {
                let step = std::f64::consts::TAU / 360.0;
                LidarFigures {
                    samples: 360,
                    angle_min: 0.0,
                    angle_max: std::f64::consts::TAU - step,
                    range_min: 0.12,
                    range_max: 3.5,
                    rate_hz: 5.0,
                    noise_sigma_m: 0.01,
                }
            }
        }
    }
}

impl LidarParams {
    /// The model's figures with the ones this table gives.
    pub fn figures(&self) -> LidarFigures {
        let m = self.model.figures();
        LidarFigures {
            samples: self.samples.unwrap_or(m.samples),
            angle_min: self.angle_min.unwrap_or(m.angle_min),
            angle_max: self.angle_max.unwrap_or(m.angle_max),
            range_min: self.range_min.unwrap_or(m.range_min),
            range_max: self.range_max.unwrap_or(m.range_max),
            rate_hz: self.rate_hz.unwrap_or(m.rate_hz),
            noise_sigma_m: self.noise_sigma_m.unwrap_or(m.noise_sigma_m),
        }
    }

    /// The scanner as the robot carries it: its figures with an upside-down mount's rays
    /// turning the other way (the angles negated, as Nav2 reads such a scan in the robot's
    /// frame), and where it sits (`[x, y, yaw]` in the robot's frame).
    pub fn mounted(&self) -> (LidarFigures, [f64; 3]) {
        let mut figures = self.figures();
        if self.upside_down == Some(true) {
            (figures.angle_min, figures.angle_max) = (-figures.angle_min, -figures.angle_max);
        }
        (figures, self.mount.unwrap_or([0.0; 3]))
    }

    /// Every figure's range (key, value, low, high, whether low itself is allowed).
    pub(super) fn ranges(&self) -> Vec<(&'static str, f64, f64, f64, bool)> {
        let f = self.figures();
        let [mount_x, mount_y, mount_yaw] = self.mount.unwrap_or([0.0; 3]);
        vec![
            ("sensing.lidar.mount[0]", mount_x, -100.0, 100.0, true),
            ("sensing.lidar.mount[1]", mount_y, -100.0, 100.0, true),
            ("sensing.lidar.mount[2]", mount_yaw, -10.0, 10.0, true),
            (
                "sensing.lidar.samples",
                f64::from(f.samples),
                1.0,
                1e5,
                true,
            ),
            ("sensing.lidar.angle_min", f.angle_min, -10.0, 10.0, true),
            ("sensing.lidar.angle_max", f.angle_max, -10.0, 10.0, true),
            ("sensing.lidar.range_min", f.range_min, 0.0, 1e4, true),
            ("sensing.lidar.range_max", f.range_max, 0.0, 1e4, false),
            ("sensing.lidar.rate_hz", f.rate_hz, 0.0, 1000.0, false),
            (
                "sensing.lidar.noise_sigma_m",
                f.noise_sigma_m,
                0.0,
                10.0,
                true,
            ),
        ]
    }

    /// What the ranges do not say: a reading range that is one, rays in order.
    pub fn check(&self) -> std::result::Result<(), String> {
        let f = self.figures();
        if f.range_min >= f.range_max {
            return Err(format!(
                "`sensing.lidar.range_min` = {} is not below `sensing.lidar.range_max` = {}",
                f.range_min, f.range_max
            ));
        }
        if f.angle_min > f.angle_max {
            return Err(format!(
                "`sensing.lidar.angle_min` = {} is above `sensing.lidar.angle_max` = {}",
                f.angle_min, f.angle_max
            ));
        }
        Ok(())
    }
}
