//! Robots the run loop can drive: the ideal differential drive and the rapier Husky.
//!
//! A robot takes wheel surface speeds, advances in time and reports its pose and wall contacts;
//! the controllers never learn which robot produced a pose.

mod husky;
mod ideal;

pub use husky::HuskyRobot;
pub use ideal::IdealRobot;

use crate::control::{Pose2, WheelSpeeds};

/// A robot the run loop can drive.
pub trait Robot {
    /// Short name used in reports ("ideal", "husky").
    fn name(&self) -> &str;

    /// The true planar pose now.
    fn pose(&self) -> Pose2;

    /// Sets the wheel surface speeds held from now on (m/s).
    fn set_wheels(&mut self, wheels: WheelSpeeds);

    /// Advances the simulation by `dt_s`, returning how many of its steps ended touching a wall.
    fn advance(&mut self, dt_s: f64) -> usize;

    /// How long a command meant for `duration_s` is really held: the ideal robot holds it exactly,
    /// a stepped simulation for a whole number of steps.
    fn hold_duration(&self, duration_s: f64) -> f64 {
        duration_s
    }

    /// The world pose of each link, in the order of [`Robot::link_names`], for drawing.
    fn link_poses(&self) -> Vec<crate::trace::LinkPose> {
        Vec::new()
    }

    /// Names of the links [`Robot::link_poses`] reports.
    fn link_names(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Which robot a run drives.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum RobotKind {
    /// The exact kinematic model.
    Ideal,
    /// The rapier Husky of the scenario's URDF.
    Husky,
}

/// Builds the robot of `kind` at the plan's start pose.
pub fn build_robot(
    kind: RobotKind,
    scenario: &crate::Scenario,
    plan: &crate::Plan,
) -> crate::Result<Box<dyn Robot + Send>> {
    let start = crate::run::start_pose(plan);
    match kind {
        RobotKind::Ideal => Ok(Box::new(IdealRobot::new(
            start,
            scenario.control.tread_m,
            scenario.robot.footprint_m,
            plan,
        ))),
        RobotKind::Husky => {
            let model = crate::model::RobotModel::for_scenario(scenario)?;
            Ok(Box::new(HuskyRobot::new(&model, plan, scenario, start)?))
        }
    }
}
