//! `[robot]`: the robot description and its footprint.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[robot]`: the robot description.
    RobotParams, RobotPatch, "robot" {
        /// `builtin:husky` or a URDF path, relative to the scenario file's folder.
        urdf: String,
        /// Length and width of the box that stands for the ideal robot in wall-contact checks, and
        /// for every run in `footprint_contact_s` (m; the Husky's outline). Default [1.0, 0.69].
        footprint_m: [f64; 2],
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
    }
}
