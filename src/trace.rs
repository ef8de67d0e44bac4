//! What a run produced: the one record every consumer (reports, figures, renderer) reads.

use std::fmt::Write as _;

use serde::Serialize;

use crate::control::{Pose2, SegmentKind, WheelSpeeds};

/// How a run was driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The plan replayed as timed wheel commands.
    Open,
    /// The follower fed the true pose every control tick.
    Closed,
    /// The follower fed a pose dead-reckoned from its own commands.
    Odometry,
}

impl Mode {
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Open => "open",
            Mode::Closed => "closed",
            Mode::Odometry => "odometry",
        }
    }
}

/// A rigid pose in the world: translation (m) and unit quaternion (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LinkPose {
    pub translation: [f32; 3],
    pub rotation: [f32; 4],
}

/// The robot at one instant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    pub t_s: f64,
    pub pose: Pose2,
    /// Wheel speeds commanded from this instant on.
    pub wheels: WheelSpeeds,
    /// Wall-contact steps so far.
    pub contact_steps: usize,
    /// World pose of every link, for drawing (empty for robots without a model).
    #[serde(skip)]
    pub links: Vec<LinkPose>,
}

/// The end of one open-loop segment, like the reference printout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentEnd {
    pub index: usize,
    pub kind: SegmentKind,
    /// Commanded duration (s).
    pub commanded_s: f64,
    pub t_s: f64,
    pub pose: Pose2,
    pub contact_steps: usize,
}

/// The figures a run is judged by.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Metrics {
    pub reached: bool,
    pub time_s: f64,
    pub control_steps: usize,
    pub goal_error_m: f64,
    pub max_deviation_m: f64,
    pub wall_contact_steps: usize,
    pub final_pose: Pose2,
    /// Odometry mode: whether the follower believed it reached the goal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub believed_reached: Option<bool>,
    /// Odometry mode: distance from the believed final position to the goal (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub believed_goal_error_m: Option<f64>,
    /// Yaw change over the first in-place turn (degrees), where the run had one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_turn_deg: Option<f64>,
}

/// One run: every sample at control rate (and at open-loop segment ends), plus its metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    pub robot: String,
    pub mode: Mode,
    /// Names of the links in each sample's `links`.
    #[serde(skip)]
    pub link_names: Vec<String>,
    pub samples: Vec<Sample>,
    pub segment_ends: Vec<SegmentEnd>,
    pub metrics: Metrics,
}

/// The JSON report of a run: robot, mode and the metrics, flat.
#[derive(Debug, Serialize)]
pub struct Report<'a> {
    pub robot: &'a str,
    pub mode: Mode,
    #[serde(flatten)]
    pub metrics: &'a Metrics,
}

impl Trace {
    pub fn report(&self) -> Report<'_> {
        Report {
            robot: &self.robot,
            mode: self.mode,
            metrics: &self.metrics,
        }
    }

    /// Duration of the run (s).
    pub fn duration_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t_s)
    }

    /// The sample in force at time `t_s` (the last one at or before it).
    pub fn sample_at(&self, t_s: f64) -> &Sample {
        let i = self.samples.partition_point(|s| s.t_s <= t_s);
        &self.samples[i.saturating_sub(1)]
    }

    /// The pose at `t_s`, interpolated between samples (yaw along the shorter way).
    pub fn pose_at(&self, t_s: f64) -> Pose2 {
        crate::control::pose_at_time(&self.samples, t_s, |s| (s.t_s, s.pose))
    }

    /// The samples as CSV: one row per sample, full precision.
    pub fn to_csv(&self) -> String {
        let mut csv = String::from("t_s,x_m,y_m,yaw_rad,v_left,v_right,contact_steps\n");
        for s in &self.samples {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{}",
                s.t_s,
                s.pose.x,
                s.pose.y,
                s.pose.yaw,
                s.wheels.left,
                s.wheels.right,
                s.contact_steps
            );
        }
        csv
    }
}
