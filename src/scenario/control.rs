//! `[control]`: the kinematics and the controllers' parameters, and which follower drives.

use serde::{Deserialize, Serialize};

use super::nav2::{CostmapParams, CostmapPatch, MppiParams, MppiPatch, RppParams, RppPatch};
use super::{Result, ScenarioError};

section! {
    /// `[control]`: the kinematics and the controllers, shared by every robot.
    ControlParams, ControlPatch, "control" {
        /// Wheel surface-speed limit (m/s). Default 1.0.
        v_max: f64,
        /// Forward speed on straights (m/s). Default 0.8.
        v_cruise: f64,
        /// Open-loop in-place turn rate (rad/s). Default 1.0.
        omega_turn: f64,
        /// Follower yaw-rate gain on the heading error (1/s). Default 2.0.
        k_omega: f64,
        /// Follower drives forward only below this heading error (degrees). Default 30.
        angle_gate_deg: f64,
        /// Follower waypoint switch radius (m). Default 0.5.
        r_switch_m: f64,
        /// Goal tolerance (m). Default 0.1.
        goal_tolerance_m: f64,
        /// A follower fed an uncertain pose stops once within the goal tolerance less this many
        /// of the pose source's position σ (never less than half the tolerance). Default 1.
        arrival_margin_sigma: f64,
        /// Control and pose-measurement rate (Hz). Default 20.
        rate_hz: f64,
        /// Closed-loop run timeout (s). Default 120.
        timeout_s: f64,
        /// The closed-loop path follower: `heading` (the article's), `pure_pursuit`, `stanley`,
        /// or Nav2's `regulated_pure_pursuit` and `mppi`. Default heading.
        follower: FollowerKind,
        /// Nav2's followers see the path from the robot's progress this far ahead (m; Nav2's
        /// `PathHandler.prune_distance`). Default 2.0.
        prune_distance_m: f64,
        /// The controller of a Nav2 params file's `controller_server` that
        /// `nav2_params` reads (Nav2's `controller_plugins` name). Default FollowPath.
        nav2_controller: String,
        /// Pure pursuit: distance along the path from the robot's progress to the point it
        /// steers for (m). Default 0.4.
        lookahead_m: f64,
        /// Pure pursuit: rotate in place while the lookahead point is further off the heading
        /// than this (degrees; Nav2's is 45). Default 30.
        rotate_to_heading_deg: f64,
        /// Pure pursuit: slow down where the path's radius of curvature to the lookahead point
        /// is below this (m; Nav2's 0.9). Default 0.9.
        regulated_min_radius_m: f64,
        /// Pure pursuit and Stanley: slow down linearly within this distance of the goal (m;
        /// Nav2's 0.6). Default 0.6.
        approach_distance_m: f64,
        /// Pure pursuit and Stanley: the slowest forward speed of the slow-downs (m/s).
        /// Default 0.1.
        min_speed: f64,
        /// Stanley: gain on the cross-track error in atan(k·e / (v + ε)) (1/s). Default 2.0.
        k_cross: f64,
        /// Stanley: slow down within this distance of a corner that needs an in-place turn (m).
        /// Default 1.0.
        corner_slowdown_m: f64,
        /// Stanley: take the next segment as the line this far before its corner (m). Default
        /// 0.15.
        corner_switch_m: f64,
        /// Goal heading: done once within this of `goal_heading_deg` (degrees). Default 2.
        heading_tolerance_deg: f64,
    } optional {
        /// Distance between the left and right wheel contact lines the controllers, the open
        /// loop and dead reckoning work with (m). Absent (the default): the robot's own, the
        /// distance between its left and right drive wheels' joints (for `builtin:husky` the
        /// article's 0.555).
        tread_m: f64,
        /// Nav2's twists (its followers' and the behaviours') become wheel speeds as a robot's
        /// base controller makes them (ros2_control's diff_drive_controller): over the tread
        /// times this factor, which a skid-steered robot's controller raises so that it turns as
        /// commanded. Absent (the default): the robot's own: 1.875 for the rapier
        /// `builtin:husky` (Clearpath's Husky A200 `control.yaml`, with its `wheel_separation`
        /// of 0.555), 1.0 for the ideal robot and a robot description (the controller's
        /// default). The article's followers drive their wheels over the tread itself.
        wheel_separation_multiplier: f64,
        /// Heading to turn to, closed loop and in place, once at the goal (degrees
        /// counter-clockwise from +x). Absent (the default): the article's behaviour, no final turn.
        goal_heading_deg: f64,
        /// A Nav2 params file (YAML, relative to the scenario) whose `controller_server` sets
        /// the follower, its parameters, the rate, the goal tolerance and the costmap; keys given
        /// in the scenario win. Absent: none.
        nav2_params: String,
    } nested {
        /// `[control.costmap]`: the costmap Nav2's followers see.
        costmap: CostmapParams => CostmapPatch,
        /// `[control.regulated_pure_pursuit]`: Nav2's Regulated Pure Pursuit.
        regulated_pure_pursuit: RppParams => RppPatch,
        /// `[control.mppi]`: Nav2's MPPI.
        mppi: MppiParams => MppiPatch,
    }
}

/// The tread of `builtin:husky` (m): what the article's controllers drive it with (its wheel
/// joints stand 0.5708 m apart).
pub const BUILTIN_HUSKY_TREAD_M: f64 = 0.555;

impl ControlParams {
    /// The tread to work with (m): `tread_m`, which a run fills in with its robot's own where
    /// the scenario leaves it out; [`BUILTIN_HUSKY_TREAD_M`] before that.
    pub fn tread(&self) -> f64 {
        self.tread_m.unwrap_or(BUILTIN_HUSKY_TREAD_M)
    }

    /// The tread a Nav2 twist becomes wheel speeds over (m): [`Self::tread`] times
    /// `wheel_separation_multiplier` (1 where absent).
    pub fn twist_tread(&self) -> f64 {
        self.tread() * self.wheel_separation_multiplier.unwrap_or(1.0)
    }
}

/// Clearpath's Husky A200 base controller's `wheel_separation_multiplier` (its
/// `clearpath_control/config/a200/control.yaml`): what the rapier `builtin:husky` turns Nav2's
/// twists into wheel speeds with.
pub const BUILTIN_HUSKY_WHEEL_SEPARATION_MULTIPLIER: f64 = 1.875;

/// Which path follower a closed-loop run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FollowerKind {
    /// The article's: steer at the next waypoint, switch within `r_switch_m`.
    Heading,
    /// Regulated pure pursuit of a lookahead point on the path.
    PurePursuit,
    /// Stanley: heading error to the segment plus atan of the cross-track error.
    Stanley,
    /// Nav2's Regulated Pure Pursuit, `[control.regulated_pure_pursuit]`.
    RegulatedPurePursuit,
    /// Nav2's MPPI, `[control.mppi]`.
    Mppi,
}

impl FollowerKind {
    /// The name used in scenario files.
    pub fn as_str(&self) -> &'static str {
        match self {
            FollowerKind::Heading => "heading",
            FollowerKind::PurePursuit => "pure_pursuit",
            FollowerKind::Stanley => "stanley",
            FollowerKind::RegulatedPurePursuit => "regulated_pure_pursuit",
            FollowerKind::Mppi => "mppi",
        }
    }
}
