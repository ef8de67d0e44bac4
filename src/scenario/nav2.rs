//! Nav2's controllers' parameters, by Nav2's names: `[control.regulated_pure_pursuit]`,
//! `[control.mppi]` (with a table per critic, `[control.mppi.CostCritic]`) and the costmap they
//! see, `[control.costmap]`. The defaults are nav2_bringup's `nav2_params.yaml` (and, for keys it
//! does not set, the plugins' own).

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[control.costmap]`: the costmap Nav2's followers see, with Nav2's cost meaning (0 free …
    /// 253 inscribed, 254 lethal), inflated as Nav2's inflation layer does.
    CostmapParams, CostmapPatch, "control.costmap" {
        /// Side of one costmap cell (m); a map cell is split into whole cells no larger. Default
        /// 0.05.
        resolution: f64,
        /// Cells within this distance of a wall are inflated (m; Nav2's `inflation_radius`).
        /// Default 0.7.
        inflation_radius: f64,
        /// How fast the inflated cost falls off beyond the inscribed radius (1/m; Nav2's
        /// `cost_scaling_factor`). Default 3.0.
        cost_scaling_factor: f64,
        /// Whether the walls under the robot's outline are no obstacle to its next move (Nav2's
        /// `footprint_clearing_enabled`: nav2_bringup's local costmap sees the walls through its
        /// voxel layer, which clears the cells under the footprint). Default true.
        footprint_clearing: bool,
    } optional {
        /// The robot as a circle of this radius (m; Nav2's `robot_radius`). Absent: the
        /// rectangle `robot.footprint_m`, as Nav2's `footprint`.
        robot_radius: f64,
    }
}

section! {
    /// `[control.regulated_pure_pursuit]`: Nav2's Regulated Pure Pursuit.
    RppParams, RppPatch, "control.regulated_pure_pursuit" {
        /// The fastest forward speed (m/s). Default 0.5.
        max_linear_vel: f64,
        /// Lookahead distance to the carrot (m), when not velocity scaled. Default 0.6.
        lookahead_dist: f64,
        /// Velocity-scaled lookahead's lower bound (m). Default 0.3.
        min_lookahead_dist: f64,
        /// Velocity-scaled lookahead's upper bound (m). Default 0.9.
        max_lookahead_dist: f64,
        /// Velocity-scaled lookahead: speed times this (s). Default 1.5.
        lookahead_time: f64,
        /// Scale the lookahead with the speed (`lookahead_time`, clamped to the bounds). Default
        /// false.
        use_velocity_scaled_lookahead_dist: bool,
        /// Rotating in place: this yaw rate (rad/s). Default 1.8.
        rotate_to_heading_angular_vel: f64,
        /// Rotate in place while the carrot is further off the heading than this (rad). Default
        /// 0.785.
        rotate_to_heading_min_angle: f64,
        /// Rotate in place when the path turns away (else steer along the arc). Default true.
        use_rotate_to_heading: bool,
        /// Yaw acceleration limit of the in-place rotation (rad/s²). Default 3.2.
        max_angular_accel: f64,
        /// The slowest speed approaching the goal (m/s). Default 0.05.
        min_approach_linear_velocity: f64,
        /// Slow down in proportion within this distance of the path's end (m). Default 0.6.
        approach_velocity_scaling_dist: f64,
        /// Slow down where the carrot's radius of curvature is below
        /// `regulated_linear_scaling_min_radius`. Default true.
        use_regulated_linear_velocity_scaling: bool,
        /// The radius of curvature below which the speed is scaled down (m). Default 0.9.
        regulated_linear_scaling_min_radius: f64,
        /// The regulations' slowest speed (m/s). Default 0.25.
        regulated_linear_scaling_min_speed: f64,
        /// Take the curvature at `curvature_lookahead_dist`, not at the carrot. Default false.
        use_fixed_curvature_lookahead: bool,
        /// The fixed curvature lookahead (m). Default 0.6.
        curvature_lookahead_dist: f64,
        /// Slow down near walls, by the costmap's cost at the robot. Default true.
        use_cost_regulated_linear_velocity_scaling: bool,
        /// Slow down where the nearest wall is closer than this (m). Default 0.6.
        cost_scaling_dist: f64,
        /// The near-wall slow-down's gain (≤ 1). Default 1.0.
        cost_scaling_gain: f64,
        /// The costmap's `cost_scaling_factor`, to turn a cost back into a distance (1/m).
        /// Default 3.0.
        inflation_cost_scaling_factor: f64,
        /// Stop if the footprint would touch a wall along the command's arc towards the carrot.
        /// Default true.
        use_collision_detection: bool,
        /// How far ahead, in time, the arc is checked (s). Default 1.0.
        max_allowed_time_to_collision_up_to_carrot: f64,
    }
}

section! {
    /// `[control.mppi]`: Nav2's Model Predictive Path Integral controller.
    MppiParams, MppiPatch, "control.mppi" {
        /// Steps of each sampled trajectory. Default 56.
        time_steps: u32,
        /// The step of the motion model (s); the control period must equal it for the control
        /// sequence to shift. Default 0.05.
        model_dt: f64,
        /// Trajectories sampled each iteration. Default 2000.
        batch_size: u32,
        /// Optimisation iterations each control cycle. Default 1.
        iteration_count: u32,
        /// Softmax temperature of the trajectories' weights. Default 0.3.
        temperature: f64,
        /// The control cost's weight (as Nav2's `gamma`). Default 0.015.
        gamma: f64,
        /// Sampling noise on the forward speed (m/s). Default 0.2.
        vx_std: f64,
        /// Sampling noise on the yaw rate (rad/s). Default 0.4.
        wz_std: f64,
        /// The fastest forward speed (m/s). Default 0.5.
        vx_max: f64,
        /// The fastest backward speed, negative (m/s). Default -0.35.
        vx_min: f64,
        /// The fastest yaw rate (rad/s). Default 1.9.
        wz_max: f64,
        /// Forward acceleration limit (m/s²). Default 3.0.
        ax_max: f64,
        /// Deceleration limit, negative (m/s²). Default -3.0.
        ax_min: f64,
        /// Yaw acceleration limit (rad/s²). Default 3.5.
        az_max: f64,
        /// The Savitzky–Golay smoothing of the control sequence: order 1 or 2. Default 2.
        sgf_order: u32,
        /// The critics scoring the trajectories, by Nav2's names: ConstraintCritic, CostCritic,
        /// GoalCritic, GoalAngleCritic, PathAlignCritic, PathFollowCritic, PathAngleCritic,
        /// PreferForwardCritic, TwirlingCritic. nav2_bringup's eight (all but TwirlingCritic)
        /// by default.
        critics: Vec<String>,
        /// Seed of the sampling noise: the same seed, the same run, to the bit. Default 1.
        seed: u64,
    } nested {
        /// ConstraintCritic: penalises speeds beyond the limits.
        ConstraintCritic: CriticParams => CriticPatch,
        /// CostCritic: the costmap's cost along each trajectory, collisions excluded.
        CostCritic: CostCriticParams => CostCriticPatch,
        /// GoalCritic: distance to the goal, near it.
        GoalCritic: CriticParams => CriticPatch,
        /// GoalAngleCritic: heading error to the goal's heading, near it.
        GoalAngleCritic: CriticParams => CriticPatch,
        /// PathAlignCritic: distance from the path along each trajectory.
        PathAlignCritic: PathCriticParams => PathCriticPatch,
        /// PathFollowCritic: drive the trajectory's end toward a point ahead on the path.
        PathFollowCritic: PathCriticParams => PathCriticPatch,
        /// PathAngleCritic: point the trajectory's end toward the path ahead.
        PathAngleCritic: PathCriticParams => PathCriticPatch,
        /// PreferForwardCritic: penalises driving backwards.
        PreferForwardCritic: CriticParams => CriticPatch,
        /// TwirlingCritic: penalises yaw rate.
        TwirlingCritic: CriticParams => CriticPatch,
    }
}

section! {
    /// A critic's weight: the common keys, and `threshold_to_consider` for those that have one.
    CriticParams, CriticPatch, "control.mppi.CRITIC" {
        /// Whether the critic scores at all. Default true.
        enabled: bool,
        /// The critic's cost is raised to this power. Default 1.
        cost_power: u32,
        /// The critic's cost is multiplied by this.
        cost_weight: f64,
        /// Goal critics act within this path length of the goal; path and forward critics
        /// beyond it (m).
        threshold_to_consider: f64,
    }
}

section! {
    /// CostCritic's keys.
    CostCriticParams, CostCriticPatch, "control.mppi.CostCritic" {
        /// Whether the critic scores at all. Default true.
        enabled: bool,
        /// The cost is raised to this power. Default 1.
        cost_power: u32,
        /// The cost's weight (divided by 254, as Nav2 does). Default 3.81.
        cost_weight: f64,
        /// Check the footprint's outline, not only its centre. Default false.
        consider_footprint: bool,
        /// A pose costing at least `near_collision_cost` adds this (not its cost). Default 300.
        critical_cost: f64,
        /// From this cost on a pose is near a collision. Default 253.
        near_collision_cost: u32,
        /// The cost of a trajectory that collides. Default 1000000.
        collision_cost: f64,
        /// Within this path length of the goal, only collisions and near collisions count (m).
        /// Default 1.0.
        near_goal_distance: f64,
        /// Every this many trajectory points are checked. Default 2.
        trajectory_point_step: u32,
    }
}

section! {
    /// The path critics' keys (PathAlignCritic, PathFollowCritic, PathAngleCritic).
    PathCriticParams, PathCriticPatch, "control.mppi.PATH_CRITIC" {
        /// Whether the critic scores at all. Default true.
        enabled: bool,
        /// The cost is raised to this power. Default 1.
        cost_power: u32,
        /// The cost's weight.
        cost_weight: f64,
        /// The critic acts while the remaining path is longer than this (m).
        threshold_to_consider: f64,
        /// Path points past the furthest one any trajectory reaches.
        offset_from_furthest: u32,
        /// PathAlignCritic: every this many trajectory points are compared with the path.
        trajectory_point_step: u32,
        /// PathAlignCritic: skip scoring when more than this share of the path is in collision.
        max_path_occupancy_ratio: f64,
        /// PathAngleCritic: act only when the path ahead is further off the heading than this
        /// (rad).
        max_angle_to_furthest: f64,
    }
}

/// The critics Nav2's MPPI has and pathreel implements, by Nav2's names.
pub const MPPI_CRITICS: [&str; 9] = [
    "ConstraintCritic",
    "CostCritic",
    "GoalCritic",
    "GoalAngleCritic",
    "PathAlignCritic",
    "PathFollowCritic",
    "PathAngleCritic",
    "PreferForwardCritic",
    "TwirlingCritic",
];

/// The most states (`batch_size` × `time_steps`) one MPPI iteration may sample: 16× Nav2's
/// default, about 80 MB of working arrays.
pub const MPPI_MAX_STATES: u64 = 1_792_000;

impl MppiParams {
    /// The critics scoring each trajectory, each with its keys: the `critics` list in its order.
    pub fn critic_names(&self) -> impl Iterator<Item = &str> {
        self.critics.iter().map(String::as_str)
    }
}

/// Every Nav2 follower key's range (key, value, low, high, whether low itself is allowed), as
/// [`super::Scenario::numeric_ranges`] lists them.
pub(super) fn nav2_ranges(
    costmap: &CostmapParams,
    rpp: &RppParams,
    mppi: &MppiParams,
) -> Vec<(&'static str, f64, f64, f64, bool)> {
    let mut ranges = vec![
        (
            "control.costmap.resolution",
            costmap.resolution,
            0.005,
            10.0,
            true,
        ),
        (
            "control.costmap.inflation_radius",
            costmap.inflation_radius,
            0.0,
            100.0,
            true,
        ),
        (
            "control.costmap.cost_scaling_factor",
            costmap.cost_scaling_factor,
            0.0,
            1000.0,
            true,
        ),
        (
            "control.costmap.robot_radius",
            costmap.robot_radius.unwrap_or(1.0),
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.max_linear_vel",
            rpp.max_linear_vel,
            0.0,
            10.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.lookahead_dist",
            rpp.lookahead_dist,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.min_lookahead_dist",
            rpp.min_lookahead_dist,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.max_lookahead_dist",
            rpp.max_lookahead_dist,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.lookahead_time",
            rpp.lookahead_time,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.rotate_to_heading_angular_vel",
            rpp.rotate_to_heading_angular_vel,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.rotate_to_heading_min_angle",
            rpp.rotate_to_heading_min_angle,
            0.0,
            3.15,
            true,
        ),
        (
            "control.regulated_pure_pursuit.max_angular_accel",
            rpp.max_angular_accel,
            0.0,
            1000.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.min_approach_linear_velocity",
            rpp.min_approach_linear_velocity,
            0.0,
            10.0,
            true,
        ),
        (
            "control.regulated_pure_pursuit.approach_velocity_scaling_dist",
            rpp.approach_velocity_scaling_dist,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.regulated_linear_scaling_min_radius",
            rpp.regulated_linear_scaling_min_radius,
            0.0,
            1000.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.regulated_linear_scaling_min_speed",
            rpp.regulated_linear_scaling_min_speed,
            0.0,
            10.0,
            true,
        ),
        (
            "control.regulated_pure_pursuit.curvature_lookahead_dist",
            rpp.curvature_lookahead_dist,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.cost_scaling_dist",
            rpp.cost_scaling_dist,
            0.0,
            100.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.cost_scaling_gain",
            rpp.cost_scaling_gain,
            0.0,
            1.0,
            true,
        ),
        (
            "control.regulated_pure_pursuit.inflation_cost_scaling_factor",
            rpp.inflation_cost_scaling_factor,
            0.0,
            1000.0,
            false,
        ),
        (
            "control.regulated_pure_pursuit.max_allowed_time_to_collision_up_to_carrot",
            rpp.max_allowed_time_to_collision_up_to_carrot,
            0.0,
            100.0,
            true,
        ),
        (
            "control.mppi.time_steps",
            f64::from(mppi.time_steps),
            2.0,
            10_000.0,
            true,
        ),
        ("control.mppi.model_dt", mppi.model_dt, 0.0, 10.0, false),
        (
            "control.mppi.batch_size",
            f64::from(mppi.batch_size),
            1.0,
            1e6,
            true,
        ),
        (
            "control.mppi.iteration_count",
            f64::from(mppi.iteration_count),
            1.0,
            100.0,
            true,
        ),
        (
            "control.mppi.temperature",
            mppi.temperature,
            0.0,
            1e6,
            false,
        ),
        ("control.mppi.gamma", mppi.gamma, 0.0, 1e6, true),
        ("control.mppi.vx_std", mppi.vx_std, 0.0, 100.0, true),
        ("control.mppi.wz_std", mppi.wz_std, 0.0, 100.0, true),
        ("control.mppi.vx_max", mppi.vx_max, 0.0, 100.0, true),
        ("control.mppi.vx_min", mppi.vx_min, -100.0, 0.0, true),
        ("control.mppi.wz_max", mppi.wz_max, 0.0, 100.0, true),
        ("control.mppi.ax_max", mppi.ax_max, 0.0, 1000.0, false),
        ("control.mppi.ax_min", mppi.ax_min, -1000.0, 0.0, true),
        ("control.mppi.az_max", mppi.az_max, 0.0, 1000.0, false),
        (
            "control.mppi.sgf_order",
            f64::from(mppi.sgf_order),
            1.0,
            2.0,
            true,
        ),
    ];
    let critics: [(&'static str, &CriticParams); 5] = [
        (
            "control.mppi.ConstraintCritic.cost_weight",
            &mppi.ConstraintCritic,
        ),
        ("control.mppi.GoalCritic.cost_weight", &mppi.GoalCritic),
        (
            "control.mppi.GoalAngleCritic.cost_weight",
            &mppi.GoalAngleCritic,
        ),
        (
            "control.mppi.PreferForwardCritic.cost_weight",
            &mppi.PreferForwardCritic,
        ),
        (
            "control.mppi.TwirlingCritic.cost_weight",
            &mppi.TwirlingCritic,
        ),
    ];
    for (key, c) in critics {
        ranges.push((key, c.cost_weight, 0.0, 1e9, true));
    }
    for (key, c) in [
        (
            "control.mppi.PathAlignCritic.trajectory_point_step",
            &mppi.PathAlignCritic,
        ),
        (
            "control.mppi.PathFollowCritic.trajectory_point_step",
            &mppi.PathFollowCritic,
        ),
        (
            "control.mppi.PathAngleCritic.trajectory_point_step",
            &mppi.PathAngleCritic,
        ),
    ] {
        ranges.push((key, f64::from(c.trajectory_point_step), 1.0, 10_000.0, true));
    }
    ranges.push((
        "control.mppi.CostCritic.trajectory_point_step",
        f64::from(mppi.CostCritic.trajectory_point_step),
        1.0,
        10_000.0,
        true,
    ));
    ranges.push((
        "control.mppi.CostCritic.near_collision_cost",
        f64::from(mppi.CostCritic.near_collision_cost),
        1.0,
        255.0,
        true,
    ));
    ranges
}

/// The checks across MPPI's keys: known critics, a bounded batch, a control period within
/// `model_dt` (`rate_hz`, when MPPI drives).
pub(super) fn check_mppi(mppi: &MppiParams, rate_hz: f64, drives: bool) -> Result<(), String> {
    for name in mppi.critic_names() {
        if !MPPI_CRITICS.contains(&name) {
            return Err(format!(
                "`control.mppi.critics` names {name:?}, which pathreel does not have: it has {}",
                MPPI_CRITICS.join(", ")
            ));
        }
    }
    let states = u64::from(mppi.batch_size) * u64::from(mppi.time_steps);
    if states > MPPI_MAX_STATES {
        return Err(format!(
            "`control.mppi.batch_size` × `control.mppi.time_steps` = {states}: at most \
             {MPPI_MAX_STATES} states an iteration; lower one of them"
        ));
    }
    if drives && 1.0 / rate_hz > mppi.model_dt + 1e-6 {
        return Err(format!(
            "the control period 1 / `control.rate_hz` = {} s is longer than `control.mppi.model_dt` \
             = {} s: MPPI shifts its control sequence by one model step a cycle, so set them \
             equal (as Nav2 requires)",
            1.0 / rate_hz,
            mppi.model_dt
        ));
    }
    if mppi.PathAngleCritic.enabled && mppi.PathAngleCritic.max_angle_to_furthest < 0.0 {
        return Err("`control.mppi.PathAngleCritic.max_angle_to_furthest` must be ≥ 0".into());
    }
    Ok(())
}
