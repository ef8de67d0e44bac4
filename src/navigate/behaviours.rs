//! Nav2's behaviours (nav2_behaviors) that get a stuck robot going: Spin, Wait and BackUp. Each
//! is one small object with a start, a per-cycle update and a stop reason; the navigator decides
//! which runs. Their motions are checked for walls ahead on the costmap, as Nav2's collision
//! checker does (the footprint's cost lethal or off the map is a collision; the cells under the
//! robot now cleared with the costmap's `footprint_clearing`).

use crate::plan::Costmap2d;
use crate::plan::costmap2d::LETHAL_OBSTACLE;
use crate::planar::{Pose2, wrap};
use crate::scenario::Nav2Params;

/// BackUp's acceleration and deceleration limits (m/s²) and slowest speed (m/s):
/// nav2_bringup's `behavior_server.backup`.
const BACKUP_ACCELERATION: f64 = 2.5;
const BACKUP_DECELERATION: f64 = -2.5;
const BACKUP_MINIMUM_SPEED: f64 = 0.10;

/// What one cycle of a behaviour says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cycle {
    /// Go on with this body speed (m/s) and yaw rate (rad/s).
    Drive(f64, f64),
    /// Done.
    Succeeded,
    /// Stopped before its end.
    Failed(&'static str),
}

/// Which behaviour, with its own state.
#[derive(Debug, Clone, PartialEq)]
pub enum Behaviour {
    /// Turn in place by `spin_dist`.
    Spin {
        /// The yaw turned so far (rad).
        turned: f64,
        /// The yaw last seen (rad).
        last_yaw: f64,
    },
    /// Stand still for `wait_duration`.
    Wait,
    /// Drive backwards `backup_dist` at `backup_speed`.
    BackUp {
        /// Where it started.
        from: Pose2,
        /// The speed last commanded (m/s, negative).
        last_speed: f64,
    },
}

impl Behaviour {
    /// Its name in reports: `spin`, `wait` or `back_up`.
    pub fn kind(&self) -> &'static str {
        match self {
            Behaviour::Spin { .. } => "spin",
            Behaviour::Wait => "wait",
            Behaviour::BackUp { .. } => "back_up",
        }
    }

    /// A spin starting at `pose`.
    pub fn spin(pose: Pose2) -> Self {
        Behaviour::Spin {
            turned: 0.0,
            last_yaw: pose.yaw,
        }
    }

    /// A back-up starting at `pose`.
    pub fn back_up(pose: Pose2) -> Self {
        Behaviour::BackUp {
            from: pose,
            last_speed: 0.0,
        }
    }

    /// One cycle at `pose`, `elapsed_s` after the start, `period_s` after the last.
    pub fn cycle(
        &mut self,
        pose: Pose2,
        elapsed_s: f64,
        period_s: f64,
        p: &Nav2Params,
        costmap: &Costmap2d,
    ) -> Cycle {
        let limit = match self {
            Behaviour::Wait => p.wait_duration,
            _ => p.time_allowance,
        };
        if elapsed_s >= limit - 1e-9 {
            return match self {
                Behaviour::Wait => Cycle::Succeeded,
                _ => Cycle::Failed("it ran out of time"),
            };
        }
        match self {
            Behaviour::Wait => Cycle::Drive(0.0, 0.0),
            Behaviour::Spin { turned, last_yaw } => {
                *turned += wrap(pose.yaw - *last_yaw);
                *last_yaw = pose.yaw;
                let remaining = p.spin_dist.abs() - turned.abs();
                if remaining < 1e-6 {
                    return Cycle::Succeeded;
                }
                let speed = (2.0 * p.rotational_acc_lim * remaining)
                    .sqrt()
                    .clamp(p.min_rotational_vel, p.max_rotational_vel)
                    .copysign(p.spin_dist);
                if spin_collides(pose, speed, remaining, p, period_s, costmap) {
                    return Cycle::Failed("a wall is in the way of the turn");
                }
                Cycle::Drive(0.0, speed)
            }
            Behaviour::BackUp { from, last_speed } => {
                let travelled = pose.distance_to(from.position());
                let remaining = p.backup_dist - travelled;
                if remaining <= 0.0 {
                    return Cycle::Succeeded;
                }
                // Nav2's DriveOnHeading, backwards: the command within the acceleration limits
                // of the last, slow enough to stop at the end, at least the slowest speed.
                let command = -p.backup_speed.abs();
                let (low, high) = (
                    *last_speed - BACKUP_ACCELERATION * period_s,
                    *last_speed - BACKUP_DECELERATION * period_s,
                );
                let mut speed = command.clamp(low, high);
                let to_stop = (-2.0 * BACKUP_DECELERATION * remaining).sqrt();
                if to_stop < speed.abs() {
                    speed = -to_stop;
                }
                if speed.abs() < BACKUP_MINIMUM_SPEED {
                    speed = -BACKUP_MINIMUM_SPEED;
                }
                *last_speed = speed;
                if drive_collides(pose, speed, travelled, p, period_s, costmap) {
                    return Cycle::Failed("a wall is behind the robot");
                }
                Cycle::Drive(speed, 0.0)
            }
        }
    }
}

/// Whether the footprint touches a wall at `pose` turned on at `speed` (rad/s), simulated ahead
/// for `simulate_ahead_time` but not beyond the `remaining` turn.
fn spin_collides(
    pose: Pose2,
    speed: f64,
    remaining: f64,
    p: &Nav2Params,
    period_s: f64,
    costmap: &Costmap2d,
) -> bool {
    let cycles = (p.simulate_ahead_time / period_s).floor() as usize;
    (0..cycles)
        .map(|i| speed * i as f64 * period_s)
        .take_while(|turn| turn.abs() <= remaining)
        .any(|turn| collides(costmap, Pose2::new(pose.x, pose.y, pose.yaw + turn), pose))
}

/// Whether the footprint touches a wall along a straight drive at `speed` (m/s) from `pose`,
/// simulated ahead for `simulate_ahead_time` but not beyond `backup_dist` from its start.
fn drive_collides(
    pose: Pose2,
    speed: f64,
    travelled: f64,
    p: &Nav2Params,
    period_s: f64,
    costmap: &Costmap2d,
) -> bool {
    let cycles = (p.simulate_ahead_time / period_s).floor() as usize;
    let (sin, cos) = pose.yaw.sin_cos();
    (1..cycles)
        .map(|i| speed * i as f64 * period_s)
        .take_while(|d| travelled + d.abs() < p.backup_dist)
        .any(|d| {
            collides(
                costmap,
                Pose2::new(pose.x + d * cos, pose.y + d * sin, pose.yaw),
                pose,
            )
        })
}

/// Whether the footprint at `at` touches a wall, for a robot standing at `now` (the cells under
/// it cleared as the costmap says).
fn collides(costmap: &Costmap2d, at: Pose2, now: Pose2) -> bool {
    costmap.footprint_cost_from(at, now) >= LETHAL_OBSTACLE
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{Cell, Grid, RobotShape};
    use crate::scenario::Scenario;

    fn open_map() -> Costmap2d {
        let mut grid = Grid::from_cells(40, 40, vec![Cell::Free; 1600], 1.0, [0.0; 2]);
        for r in 0..40 {
            grid.set((r, 25), Cell::Wall);
        }
        let params = Scenario::article().unwrap().control.costmap;
        Costmap2d::new(&grid, 0.1, &params, RobotShape::rectangle([0.4, 0.3])).unwrap()
    }

    #[test]
    fn spin_slows_to_its_end_and_stops_there() {
        let p = Scenario::article().unwrap().nav2;
        let map = open_map();
        let mut spin = Behaviour::spin(Pose2::new(1.0, 2.0, 0.0));
        // At the start: the fastest rate (√(2·3.2·1.57) = 3.2 > 1.0).
        let first = spin.cycle(Pose2::new(1.0, 2.0, 0.0), 0.0, 0.05, &p, &map);
        assert_eq!(first, Cycle::Drive(0.0, 1.0));
        // 0.01 rad before the end: √(2·3.2·0.01) = 0.253, raised to the slowest 0.4.
        let near = spin.cycle(Pose2::new(1.0, 2.0, 1.56), 1.0, 0.05, &p, &map);
        assert!(matches!(near, Cycle::Drive(v, w) if v == 0.0 && (w - 0.4).abs() < 1e-12));
        let end = spin.cycle(Pose2::new(1.0, 2.0, 1.5701), 1.1, 0.05, &p, &map);
        assert_eq!(end, Cycle::Succeeded);
        assert_eq!(
            Behaviour::spin(Pose2::default()).cycle(Pose2::default(), 10.0, 0.05, &p, &map),
            Cycle::Failed("it ran out of time")
        );
    }

    #[test]
    fn back_up_ramps_and_stops_at_a_wall_behind() {
        let p = Scenario::article().unwrap().nav2;
        let map = open_map();
        let start = Pose2::new(1.0, 2.0, 0.0);
        let mut back = Behaviour::back_up(start);
        // From standing, within 2.5 m/s² for 0.05 s: 0.125 m/s, then the asked 0.15.
        let first = back.cycle(start, 0.0, 0.05, &p, &map);
        assert!(matches!(first, Cycle::Drive(v, _) if (v + 0.125).abs() < 1e-12));
        let second = back.cycle(start, 0.05, 0.05, &p, &map);
        assert!(matches!(second, Cycle::Drive(v, _) if (v + 0.15).abs() < 1e-12));
        let done = back.cycle(Pose2::new(0.69, 2.0, 0.0), 2.0, 0.05, &p, &map);
        assert_eq!(done, Cycle::Succeeded);
        // Facing away from the wall at x = 2.5–2.6 m, 0.25 m in front of it: backing up hits it.
        let mut blocked = Behaviour::back_up(Pose2::new(2.15, 2.0, std::f64::consts::PI));
        let hit = blocked.cycle(
            Pose2::new(2.15, 2.0, std::f64::consts::PI),
            0.0,
            0.05,
            &p,
            &map,
        );
        assert_eq!(hit, Cycle::Failed("a wall is behind the robot"));
        assert_eq!(
            Behaviour::Wait.cycle(start, 5.0, 0.05, &p, &map),
            Cycle::Succeeded
        );
    }
}
