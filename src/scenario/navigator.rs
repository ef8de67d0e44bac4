//! `[nav2]`: a Nav2 user's params file, and the navigator above Nav2's followers: replanning at
//! the behaviour tree's rate, the progress checker, and the recoveries of nav2_bringup's default
//! tree (`navigate_to_pose_w_replanning_and_recovery.xml`) with the `behavior_server`'s
//! parameters, by Nav2's names.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[nav2]`: the params file, and the navigator that replans and recovers.
    Nav2Params, NavigatorPatch, "nav2" {
        /// The controller of the params file's `controller_server` to use (Nav2's
        /// `controller_plugins` name). Default FollowPath.
        controller: String,
        /// How often the path is planned again from where the robot is (Hz; the tree's
        /// `RateController`). Default 1.0.
        replan_hz: f64,
        /// Replanning stops once the goal is this near along the path (m; the tree's
        /// `IsGoalNearby` `proximity_threshold`). Default 4.0.
        goal_nearby_m: f64,
        /// The progress checker: the robot must move this far (m)… Default 0.5.
        required_movement_radius: f64,
        /// … within this long (s), or the controller has failed. Default 10.0.
        movement_time_allowance: f64,
        /// Recoveries the tree tries before the run fails (its `NavigateRecovery`
        /// `number_of_retries`). Default 6.
        number_of_retries: u32,
        /// Spin: the turn (rad). Default 1.57.
        spin_dist: f64,
        /// Wait: how long (s). Default 5.0.
        wait_duration: f64,
        /// BackUp: how far (m). Default 0.30.
        backup_dist: f64,
        /// BackUp: how fast (m/s). Default 0.15.
        backup_speed: f64,
        /// Spin's fastest yaw rate (rad/s; `behavior_server.max_rotational_vel`). Default 1.0.
        max_rotational_vel: f64,
        /// Spin's slowest yaw rate (rad/s). Default 0.4.
        min_rotational_vel: f64,
        /// Spin's yaw acceleration (rad/s²). Default 3.2.
        rotational_acc_lim: f64,
        /// A behaviour stops where its motion would touch a wall within this long (s). Default
        /// 2.0.
        simulate_ahead_time: f64,
        /// A behaviour gives up after this long (s; the behaviours' `time_allowance`). Default
        /// 10.0.
        time_allowance: f64,
    } optional {
        /// A Nav2 params file (YAML, relative to the scenario): its planner server, global
        /// costmap, controller server (the follower, its costmap, goal and progress checkers)
        /// and behaviour server configure the run; keys given in the scenario win. Absent: none.
        params: String,
        /// Replan and recover as Nav2's behaviour tree does. Absent: on for Nav2's followers
        /// (`regulated_pure_pursuit`, `mppi`), off for the others.
        recoveries: bool,
    }
}
