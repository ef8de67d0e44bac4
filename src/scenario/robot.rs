//! `[robot]`: the robot description and its footprint.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[robot]`: the robot description.
    RobotParams, RobotPatch, "robot" {
        /// `builtin:husky` or a URDF path, relative to the scenario file's folder.
        urdf: String,
        /// Joint names of the left drive wheels; empty (the default) finds them from the URDF's
        /// continuous joints by the sign of their y offset.
        left_wheels: Vec<String>,
        /// Joint names of the right drive wheels; empty by default, as `left_wheels`.
        right_wheels: Vec<String>,
        /// Folders (relative to the scenario file's) searched for the packages that the URDF's
        /// `package://NAME/…` paths name: a folder `NAME` holding a `package.xml`, a few levels
        /// down (a ROS workspace's `src`); then `ROS_PACKAGE_PATH`, `AMENT_PREFIX_PATH`'s
        /// `share/NAME`, and the URDF's folders. Empty by default.
        package_path: Vec<String>,
        /// The arguments a xacro description is expanded with, as `{ name = "value" }` (ROS's
        /// `xacro robot.urdf.xacro name:=value`). Empty by default.
        xacro_args: std::collections::BTreeMap<String, String>,
    } optional {
        /// Length and width of the box, centred on the robot's frame, that stands for the robot:
        /// the ideal robot's in wall-contact checks, every run's in `footprint_contact_s`, a Nav2
        /// follower's footprint, and the robot on the map panel (m). Absent (the default): the
        /// robot's own, the smallest such box holding its collision shapes at rest (for
        /// `builtin:husky` the article's outline, [1.0, 0.69]).
        footprint_m: [f64; 2],
    }
}

/// The footprint of `builtin:husky` (m): the article's outline of the Husky.
pub const BUILTIN_HUSKY_FOOTPRINT_M: [f64; 2] = [1.0, 0.69];

impl RobotParams {
    /// The footprint to work with (m): `footprint_m`, which a run fills in with its robot's own
    /// where the scenario leaves it out; [`BUILTIN_HUSKY_FOOTPRINT_M`] before that.
    pub fn footprint(&self) -> [f64; 2] {
        self.footprint_m.unwrap_or(BUILTIN_HUSKY_FOOTPRINT_M)
    }
}
