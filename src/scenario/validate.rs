//! The validator: every number's range (the key reference quotes them) and the checks that
//! span keys.

use super::*;

impl Scenario {
    /// Every number's range, as the validator checks it: (key, value, low, high, whether low
    /// itself is allowed). NaN and infinities fail every range. An optional key that is absent
    /// is checked as 0.
    pub fn numeric_ranges(&self) -> Vec<(&'static str, f64, f64, f64, bool)> {
        let c = &self.control;
        let sensing = &self.sensing;
        let mut ranges = vec![
            (
                "sensing.fix_rate_hz",
                sensing.fix_rate_hz,
                0.0,
                1000.0,
                false,
            ),
            (
                "sensing.position_sigma_m",
                sensing.position_sigma_m,
                0.0,
                100.0,
                true,
            ),
            (
                "sensing.yaw_sigma_deg",
                sensing.yaw_sigma_deg,
                0.0,
                180.0,
                true,
            ),
            ("sensing.latency_s", sensing.latency_s, 0.0, 10.0, true),
            (
                "sensing.process_position_sigma_m",
                sensing.process_position_sigma_m,
                0.0,
                100.0,
                false,
            ),
            (
                "sensing.process_yaw_sigma_deg",
                sensing.process_yaw_sigma_deg,
                0.0,
                180.0,
                false,
            ),
            ("map.cell_size_m", self.map.cell_size_m, 0.05, 1000.0, true),
            ("map.mud_weight", self.map.mud_weight, 1.0, 1000.0, true),
            ("control.tread_m", c.tread(), 0.01, 10.0, true),
            (
                "control.wheel_separation_multiplier",
                c.wheel_separation_multiplier.unwrap_or(1.0),
                0.1,
                10.0,
                true,
            ),
            ("control.v_max", c.v_max, 0.01, 10.0, true),
            ("control.v_cruise", c.v_cruise, 0.01, 10.0, true),
            ("control.omega_turn", c.omega_turn, 0.01, 100.0, true),
            ("control.k_omega", c.k_omega, 0.0, 1000.0, false),
            (
                "control.angle_gate_deg",
                c.angle_gate_deg,
                0.0,
                180.0,
                false,
            ),
            ("control.r_switch_m", c.r_switch_m, 0.0, 1000.0, false),
            (
                "control.goal_tolerance_m",
                c.goal_tolerance_m,
                0.0,
                100.0,
                false,
            ),
            (
                "control.arrival_margin_sigma",
                c.arrival_margin_sigma,
                0.0,
                10.0,
                true,
            ),
            ("control.rate_hz", c.rate_hz, 0.1, 1000.0, true),
            ("control.timeout_s", c.timeout_s, 0.0, MAX_SIM_S, false),
            ("control.lookahead_m", c.lookahead_m, 0.0, 1000.0, false),
            (
                "control.rotate_to_heading_deg",
                c.rotate_to_heading_deg,
                0.0,
                180.0,
                false,
            ),
            (
                "control.regulated_min_radius_m",
                c.regulated_min_radius_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "control.approach_distance_m",
                c.approach_distance_m,
                0.0,
                1000.0,
                false,
            ),
            ("control.min_speed", c.min_speed, 0.001, 10.0, true),
            ("control.k_cross", c.k_cross, 0.0, 1000.0, true),
            (
                "control.corner_slowdown_m",
                c.corner_slowdown_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "control.corner_switch_m",
                c.corner_switch_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "control.heading_tolerance_deg",
                c.heading_tolerance_deg,
                0.0,
                180.0,
                false,
            ),
            (
                "control.goal_heading_deg",
                c.goal_heading_deg.unwrap_or(0.0),
                -360.0,
                360.0,
                true,
            ),
            ("physics.rate_hz", self.physics.rate_hz, 1.0, 10_000.0, true),
            ("physics.settle_s", self.physics.settle_s, 0.0, 60.0, true),
            (
                "physics.solver_iterations",
                self.physics.solver_iterations as f64,
                1.0,
                100.0,
                true,
            ),
            (
                "physics.pgs_iterations",
                self.physics.pgs_iterations as f64,
                1.0,
                100.0,
                true,
            ),
            (
                "robot.footprint_m[0]",
                self.robot.footprint()[0],
                0.0,
                100.0,
                false,
            ),
            (
                "robot.footprint_m[1]",
                self.robot.footprint()[1],
                0.0,
                100.0,
                false,
            ),
            ("map.wall_below", self.map.wall_below, 0.0, 255.0, true),
            (
                "planner.cost_scaling",
                self.planner.cost_scaling,
                0.0,
                1000.0,
                true,
            ),
            (
                "planner.cost_weight",
                self.planner.cost_weight,
                0.0,
                1000.0,
                true,
            ),
            (
                "planner.inflation_radius_m",
                self.planner.inflation_radius_m.unwrap_or(0.0),
                0.0,
                100.0,
                true,
            ),
            (
                "planner.cost_radius_m",
                self.planner.cost_radius_m.unwrap_or(0.0),
                0.0,
                100.0,
                true,
            ),
            (
                "map.start_yaw_deg",
                self.map.start_yaw_deg.unwrap_or(0.0),
                -360.0,
                360.0,
                true,
            ),
            (
                "render.scale",
                self.render.scale.unwrap_or(1.0),
                0.01,
                100.0,
                true,
            ),
            ("replay.max_mb", self.replay.max_mb, 0.1, 2000.0, true),
            (
                "render.mppi_samples",
                f64::from(self.render.mppi_samples),
                0.0,
                200.0,
                true,
            ),
            (
                "control.prune_distance_m",
                c.prune_distance_m,
                0.0,
                1000.0,
                false,
            ),
        ];
        let (navfn, global, n) = (
            &self.planner.navfn,
            &self.planner.global_costmap,
            &self.nav2,
        );
        ranges.extend([
            ("planner.navfn.tolerance", navfn.tolerance, 0.0, 100.0, true),
            (
                "planner.global_costmap.resolution",
                global.resolution,
                0.0,
                100.0,
                false,
            ),
            (
                "planner.global_costmap.inflation_radius",
                global.inflation_radius,
                0.0,
                100.0,
                true,
            ),
            (
                "planner.global_costmap.cost_scaling_factor",
                global.cost_scaling_factor,
                0.0,
                1000.0,
                true,
            ),
            (
                "planner.global_costmap.robot_radius",
                global.robot_radius.unwrap_or(1.0),
                0.0,
                100.0,
                false,
            ),
            ("nav2.replan_hz", n.replan_hz, 0.0, 100.0, false),
            ("nav2.goal_nearby_m", n.goal_nearby_m, 0.0, 1000.0, true),
            (
                "nav2.required_movement_radius",
                n.required_movement_radius,
                0.0,
                100.0,
                true,
            ),
            (
                "nav2.movement_time_allowance",
                n.movement_time_allowance,
                0.0,
                3600.0,
                false,
            ),
            (
                "nav2.number_of_retries",
                f64::from(n.number_of_retries),
                0.0,
                1000.0,
                true,
            ),
            ("nav2.spin_dist", n.spin_dist, 0.0, 100.0, false),
            ("nav2.wait_duration", n.wait_duration, 0.0, 3600.0, true),
            ("nav2.backup_dist", n.backup_dist, 0.0, 100.0, false),
            ("nav2.backup_speed", n.backup_speed, 0.0, 10.0, false),
            (
                "nav2.max_rotational_vel",
                n.max_rotational_vel,
                0.0,
                100.0,
                false,
            ),
            (
                "nav2.min_rotational_vel",
                n.min_rotational_vel,
                0.0,
                100.0,
                true,
            ),
            (
                "nav2.rotational_acc_lim",
                n.rotational_acc_lim,
                0.0,
                1000.0,
                false,
            ),
            (
                "nav2.simulate_ahead_time",
                n.simulate_ahead_time,
                0.0,
                100.0,
                true,
            ),
            ("nav2.time_allowance", n.time_allowance, 0.0, 3600.0, false),
        ]);
        ranges.extend(self.sensing.lidar.ranges());
        ranges.extend(self.sensing.amcl.ranges());
        ranges.extend(nav2::nav2_ranges(
            &c.costmap,
            &c.regulated_pure_pursuit,
            &c.mppi,
        ));
        ranges
    }

    /// Checks every value's range; `origin` names where the values came from.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let err = |key: &str, value: f64, why: &str| {
            // Tiny and huge numbers in scientific notation, not hundreds of digits.
            let shown = if value != 0.0 && !(1e-4..1e9).contains(&value.abs()) {
                format!("{value:e}")
            } else {
                format!("{value}")
            };
            Err(ScenarioError::new(
                origin,
                format!("`{key}` = {shown}: {why}"),
            ))
        };
        for (key, value, low, high, low_allowed) in self.numeric_ranges() {
            let above = if low_allowed {
                value >= low
            } else {
                value > low
            };
            if !(above && value <= high) {
                let open = if low_allowed { '[' } else { '(' };
                return err(key, value, &format!("must be in {open}{low}, {high}]"));
            }
        }
        if let MapRegion::Rect([x0, y0, x1, y1]) = self.render.map_region
            && !(x1 > x0 && y1 > y0 && [x0, y0, x1, y1].iter().all(|v| v.is_finite()))
        {
            return Err(ScenarioError::new(
                origin,
                format!(
                    "`render.map_region` = [{x0}, {y0}, {x1}, {y1}]: a rectangle [x0, y0, x1, y1] \
                     in metres needs x1 > x0 and y1 > y0; or give \"auto\" or \"all\""
                ),
            ));
        }
        self.sensing
            .lidar
            .check()
            .and_then(|()| self.sensing.amcl.check())
            .map_err(|why| ScenarioError::new(origin, why))?;
        // A run's own `set` is checked when its scenario is made.
        let mppi_drives = self.control.follower == FollowerKind::Mppi;
        nav2::check_mppi(&self.control.mppi, self.control.rate_hz, mppi_drives)
            .map_err(|why| ScenarioError::new(origin, why))?;
        let physics_steps = (self.control.timeout_s + self.physics.settle_s) * self.physics.rate_hz;
        if physics_steps > MAX_PHYSICS_STEPS {
            return Err(ScenarioError::new(
                origin,
                format!(
                    "`control.timeout_s` × `physics.rate_hz` = {physics_steps:.0} physics steps a \
                     run: at most {MAX_PHYSICS_STEPS:.0} (a day of simulated time at 240 Hz); \
                     lower one of them"
                ),
            ));
        }
        for (key, point) in [("map.start", self.map.start), ("map.goal", self.map.goal)] {
            if let Some(p) = point
                && !p.iter().all(|v| v.is_finite())
            {
                return Err(ScenarioError::new(
                    origin,
                    format!("`{key}` = {p:?}: must be two finite numbers [x, y] in metres"),
                ));
            }
        }
        let cols = self.map.rows.first().map_or(0, |r| r.chars().count());
        if self.map.file.is_none() {
            for (what, n) in [("rows", self.map.rows.len()), ("columns", cols)] {
                if !(1..=MAX_MAP_SIDE).contains(&n) {
                    return Err(ScenarioError::new(
                        origin,
                        format!("`map.rows`: the map has {n} {what}: it needs 1 to {MAX_MAP_SIDE}"),
                    ));
                }
            }
        }
        let extent_m = self.map.rows.len().max(cols) as f64 * self.map.cell_size_m;
        if self.map.file.is_none() && self.control.lookahead_m > extent_m {
            return err(
                "control.lookahead_m",
                self.control.lookahead_m,
                &format!("is larger than the map ({extent_m} m across)"),
            );
        }
        // The Husky is stepped a whole number of physics steps per control tick: any other ratio
        // would stretch simulated time against the reported clock.
        let ratio = self.physics.rate_hz / self.control.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(ScenarioError::new(
                origin,
                format!(
                    "`physics.rate_hz` = {} is not a whole multiple of `control.rate_hz` = {}: \
                     each control tick must be a whole number of physics steps (e.g. 240 and 20)",
                    self.physics.rate_hz, self.control.rate_hz
                ),
            ));
        }
        for (i, run) in self.runs.iter().enumerate() {
            run.rgb()
                .map_err(|e| ScenarioError::new(origin, format!("[[runs]]: {e}")))?;
            run.validate_log()
                .map_err(|e| ScenarioError::new(origin, format!("[[runs]]: {e}")))?;
            if let Some(first) = self.runs[..i].iter().position(|r| r.label == run.label) {
                return Err(ScenarioError::new(
                    origin,
                    format!(
                        "[[runs]] {} and {} are both labelled {:?}: labels pick runs, so each \
                         must be unique",
                        first + 1,
                        i + 1,
                        run.label
                    ),
                ));
            }
        }
        Ok(())
    }
}
