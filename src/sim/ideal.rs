//! The ideal differential-drive robot: the kinematic model, integrated exactly.

use super::Robot;
use crate::control::{Pose2, WheelSpeeds, arc_step, forward};
use crate::plan::{Cell, Plan};

/// Moves along exact arcs of the commanded (v, ω): what the no-side-slip model promises.
#[derive(Debug, Clone)]
pub struct IdealRobot {
    pose: Pose2,
    wheels: WheelSpeeds,
    tread_m: f64,
    /// Half length and half width of the footprint box (m).
    half_extent_m: [f64; 2],
    /// Wall cells as axis-aligned boxes: centre x, centre y, half side.
    walls: Vec<[f64; 3]>,
}

impl IdealRobot {
    /// An ideal robot at `pose`, on `plan`'s map, with a `footprint_m` (length, width) box.
    pub fn new(pose: Pose2, tread_m: f64, footprint_m: [f64; 2], plan: &Plan) -> Self {
        let half = plan.cell_size_m / 2.0;
        let walls = plan
            .grid
            .cells_of(Cell::Wall)
            .map(|cell| {
                let [x, y] = plan.grid.cell_centre(cell, plan.cell_size_m);
                [x, y, half]
            })
            .collect();
        IdealRobot {
            pose,
            wheels: WheelSpeeds::STOP,
            tread_m,
            half_extent_m: [footprint_m[0] / 2.0, footprint_m[1] / 2.0],
            walls,
        }
    }

    /// True when the footprint box overlaps any wall cell (separating-axis test).
    pub fn touches_wall(&self) -> bool {
        let (sin, cos) = self.pose.yaw.sin_cos();
        let [hl, hw] = self.half_extent_m;
        // Half the footprint's projection on the world x and y axes.
        let reach_x = hl * cos.abs() + hw * sin.abs();
        let reach_y = hl * sin.abs() + hw * cos.abs();
        self.walls.iter().any(|&[wx, wy, half]| {
            let (dx, dy) = (wx - self.pose.x, wy - self.pose.y);
            if dx.abs() > reach_x + half || dy.abs() > reach_y + half {
                return false;
            }
            // The robot's own axes: the wall square projects to half·(|cos| + |sin|) on each.
            let wall_reach = half * (cos.abs() + sin.abs());
            let along = dx * cos + dy * sin;
            let across = -dx * sin + dy * cos;
            along.abs() <= hl + wall_reach && across.abs() <= hw + wall_reach
        })
    }
}

impl Robot for IdealRobot {
    fn name(&self) -> &str {
        "ideal"
    }

    fn pose(&self) -> Pose2 {
        self.pose
    }

    fn set_wheels(&mut self, wheels: WheelSpeeds) {
        self.wheels = wheels;
    }

    fn advance(&mut self, dt_s: f64) -> usize {
        let (v, omega) = forward(self.wheels, self.tread_m);
        self.pose = arc_step(self.pose, v, omega, dt_s);
        usize::from(self.touches_wall())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn robot_at(x: f64, y: f64, yaw: f64) -> IdealRobot {
        let plan = Plan::from_scenario(&Scenario::article().unwrap()).unwrap();
        IdealRobot::new(Pose2::new(x, y, yaw), 0.555, [1.0, 0.69], &plan)
    }

    #[test]
    fn contact_with_the_wall_column() {
        // The wall column 10 spans x 15.0..16.5.
        assert!(
            !robot_at(14.25, 14.25, 0.0).touches_wall(),
            "0.25 m of clearance"
        );
        assert!(
            robot_at(14.6, 14.25, 0.0).touches_wall(),
            "nose 0.1 m into the wall"
        );
        assert!(!robot_at(14.6, 14.25, std::f64::consts::FRAC_PI_2).touches_wall());
        assert!(robot_at(14.75, 14.25, std::f64::consts::FRAC_PI_2).touches_wall());
        // In the gap (row 8 → y 16.5..18.0), facing along it, centred: clear.
        assert!(!robot_at(15.75, 17.25, 0.0).touches_wall());
        assert!(!robot_at(15.75, 17.25, std::f64::consts::FRAC_PI_2).touches_wall());
        assert!(robot_at(15.75, 16.9, std::f64::consts::FRAC_PI_2).touches_wall());
    }

    #[test]
    fn diagonal_corner_contact() {
        // At 45° the footprint's half diagonal reaches 0.60 m along x.
        assert!(!robot_at(14.3, 14.25, std::f64::consts::FRAC_PI_4).touches_wall());
        assert!(robot_at(14.45, 14.25, std::f64::consts::FRAC_PI_4).touches_wall());
    }

    #[test]
    fn drives_exact_arcs() {
        let mut r = robot_at(2.25, 2.25, 0.0);
        r.set_wheels(WheelSpeeds {
            left: 0.8,
            right: 0.8,
        });
        r.advance(2.5);
        assert!((r.pose().x - 4.25).abs() < 1e-12 && r.pose().y == 2.25);
    }
}
