//! `[sensing]`: where a closed-loop run's pose comes from, and the noise of its fixes.

use serde::{Deserialize, Serialize};

use super::amcl::{AmclParams, AmclPatch};
use super::lidar::{LidarParams, LidarPatch};
use super::{Result, ScenarioError};

section! {
    /// `[sensing]`: where a closed-loop run's pose comes from (`--mode odometry` is the shorthand
    /// for `source = "odometry"`).
    SensingParams, SensingPatch, "sensing" {
        /// `truth` (the default: the simulator's pose), `odometry` (commands integrated),
        /// `encoders` (measured wheel speeds integrated), `fixes` (noisy absolute fixes, held
        /// between them), `fused` (an EKF: odometry or encoders corrected by the fixes) or
        /// `amcl` (Nav2's AMCL on `[sensing.lidar]`'s scans and the encoders' odometry).
        source: SensingSource,
        /// Fixes a second (Hz). Default 10.
        fix_rate_hz: f64,
        /// Standard deviation of a fix's position, per axis (m). Default 0.05.
        position_sigma_m: f64,
        /// Standard deviation of a fix's heading (degrees). Default 2.
        yaw_sigma_deg: f64,
        /// How old a fix is when it arrives (s). Default 0.
        latency_s: f64,
        /// Seed of the fixes' noise (ChaCha8: the same numbers on every machine). Default 1.
        seed: u64,
        /// What the filter predicts with: `odometry` or `encoders`. Default odometry.
        predict: PredictSource,
        /// The filter's process noise on position (m per √s). Default 0.05.
        process_position_sigma_m: f64,
        /// The filter's process noise on heading (degrees per √s). Default 20.
        process_yaw_sigma_deg: f64,
    } nested {
        /// `[sensing.lidar]`: the scanner AMCL reads.
        lidar: LidarParams => LidarPatch,
        /// `[sensing.amcl]`: Nav2's AMCL.
        amcl: AmclParams => AmclPatch,
    }
}

/// Where a closed-loop run's pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensingSource {
    /// The simulator's pose.
    Truth,
    /// The commands integrated.
    Odometry,
    /// The measured wheel speeds integrated.
    Encoders,
    /// Noisy absolute fixes, held between them.
    Fixes,
    /// An EKF: a prediction corrected by the fixes.
    Fused,
    /// Nav2's AMCL: a particle filter on the map, a LiDAR's scans and the encoders' odometry.
    Amcl,
}

impl SensingSource {
    /// The name used in scenario files.
    pub fn as_str(&self) -> &'static str {
        match self {
            SensingSource::Truth => "truth",
            SensingSource::Odometry => "odometry",
            SensingSource::Encoders => "encoders",
            SensingSource::Fixes => "fixes",
            SensingSource::Fused => "fused",
            SensingSource::Amcl => "amcl",
        }
    }
}

/// What the filter of `fused` predicts with between fixes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictSource {
    /// Predict with the commands.
    Odometry,
    /// Predict with the measured wheel speeds.
    Encoders,
}
