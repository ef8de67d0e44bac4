//! Robots the run loop can drive: the ideal differential drive and the rapier Husky.
//!
//! A robot takes wheel surface speeds, advances in time and reports its pose and wall contacts;
//! the controllers never learn which robot produced a pose.

mod husky;
mod ideal;

pub use husky::{HuskyRobot, collision_footprint_m, wall_boxes};
pub use ideal::IdealRobot;

use crate::error::Result;
use crate::model::RobotModel;
use crate::plan::Plan;
use crate::planar::{LinkPose, Pose2, WheelSpeeds};
pub use crate::scenario::RobotKind;
use crate::scenario::Scenario;

/// Wall contact during one advance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    /// The robot's own steps that ended touching a wall: 240 Hz physics steps for the Husky,
    /// advances (control ticks) for the ideal robot.
    pub steps: usize,
    /// Simulated time in contact (s), the same measure for every robot: the sub-intervals of at
    /// most one physics step that end touching a wall.
    pub seconds: f64,
}

/// A robot the run loop can drive.
pub trait Robot {
    /// Short name used in reports ("ideal", "husky").
    fn name(&self) -> &str;

    /// The true planar pose now.
    fn pose(&self) -> Pose2;

    /// Sets the wheel surface speeds held from now on (m/s).
    fn set_wheels(&mut self, wheels: WheelSpeeds);

    /// Advances the simulation by `dt_s` and reports the wall contact on the way.
    fn advance(&mut self, dt_s: f64) -> Contact;

    /// How long a command meant for `duration_s` is really held: the ideal robot holds it exactly,
    /// a stepped simulation for a whole number of steps.
    fn hold_duration(&self, duration_s: f64) -> f64 {
        duration_s
    }

    /// The wheel surface speeds the robot measures now (its encoders), where it has any.
    fn measured_wheels(&self) -> Option<WheelSpeeds> {
        None
    }

    /// The world pose of each link, in the order of [`Robot::link_names`], for drawing.
    fn link_poses(&self) -> Vec<LinkPose> {
        Vec::new()
    }

    /// Names of the links [`Robot::link_poses`] reports.
    fn link_names(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Says once per robot description (on stderr) which of its visual meshes are missing: they are
/// drawn as placeholders, and every command that loads the robot should say so.
fn warn_missing_meshes(model: &RobotModel) {
    static WARNED: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    let Ok(mut warned) = WARNED.lock() else {
        return;
    };
    if warned.contains(&model.source) {
        return;
    }
    warned.push(model.source.clone());
    for warning in model.missing_visual_meshes() {
        eprintln!("warning: {warning}");
    }
}

/// Builds the robot of `kind` at the plan's start pose.
pub fn build_robot(
    kind: RobotKind,
    scenario: &Scenario,
    plan: &Plan,
) -> Result<Box<dyn Robot + Send>> {
    build_robot_from(kind, None, scenario, plan)
}

/// [`build_robot`] from the scenario's robot description when `model` is it already read; else
/// it reads it.
pub fn build_robot_from(
    kind: RobotKind,
    model: Option<&RobotModel>,
    scenario: &Scenario,
    plan: &Plan,
) -> Result<Box<dyn Robot + Send>> {
    let start = plan.start_pose();
    match kind {
        RobotKind::Ideal => Ok(Box::new(
            IdealRobot::new(
                start,
                scenario.control.tread(),
                scenario.robot.footprint(),
                plan,
            )
            .with_contact_step_s(1.0 / scenario.physics.rate_hz),
        )),
        RobotKind::Husky => {
            let read;
            let model = match model {
                Some(model) => model,
                None => {
                    read = RobotModel::for_scenario(scenario)?;
                    &read
                }
            };
            warn_missing_meshes(model);
            Ok(Box::new(HuskyRobot::new(model, plan, scenario, start)?))
        }
    }
}
