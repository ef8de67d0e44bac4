//! The ideal differential-drive robot: the kinematic model, integrated exactly.

use super::{Contact, Robot};
use crate::control::{arc_step, forward};
use crate::plan::{Footprint, Plan};
use crate::planar::{Pose2, WheelSpeeds};

/// Moves along exact arcs of the commanded (v, ω): what the no-side-slip model promises.
#[derive(Debug, Clone)]
pub struct IdealRobot {
    pose: Pose2,
    wheels: WheelSpeeds,
    tread_m: f64,
    /// Its footprint box on the map's walls.
    footprint: Footprint,
    /// Longest sub-interval over which contact time is sampled (s); `None`: whole advances.
    contact_step_s: Option<f64>,
}

impl IdealRobot {
    /// An ideal robot at `pose`, on `plan`'s map, with a `footprint_m` (length, width) box.
    pub fn new(pose: Pose2, tread_m: f64, footprint_m: [f64; 2], plan: &Plan) -> Self {
        IdealRobot {
            pose,
            wheels: WheelSpeeds::STOP,
            tread_m,
            footprint: Footprint::new(footprint_m, plan),
            contact_step_s: None,
        }
    }

    /// Samples contact time at sub-intervals of at most `step_s` (the physics step, so that
    /// seconds in contact mean the same as the Husky's).
    pub fn with_contact_step_s(mut self, step_s: f64) -> Self {
        self.contact_step_s = (step_s.is_finite() && step_s > 0.0).then_some(step_s);
        self
    }

    /// True when the footprint box overlaps any wall cell (separating-axis test).
    pub fn touches_wall(&self) -> bool {
        self.touches_wall_at(self.pose)
    }

    fn touches_wall_at(&self, pose: Pose2) -> bool {
        self.footprint.touches_wall(pose)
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

    /// Its wheels turn exactly as commanded.
    fn measured_wheels(&self) -> Option<WheelSpeeds> {
        Some(self.wheels)
    }

    fn advance(&mut self, dt_s: f64) -> Contact {
        let start = self.pose;
        let (v, omega) = forward(self.wheels, self.tread_m);
        self.pose = arc_step(start, v, omega, dt_s);
        let touching = self.touches_wall();
        // Contact time on the same grid as the physics step: the pose itself is one exact arc,
        // the sub-interval poses only feed the contact check.
        let pieces = self
            .contact_step_s
            .map_or(1, |step| ((dt_s / step) - 1e-9).ceil().max(1.0) as usize);
        let piece_s = dt_s / pieces as f64;
        let touching_pieces = (1..pieces)
            .filter(|&k| self.touches_wall_at(arc_step(start, v, omega, piece_s * k as f64)))
            .count()
            + usize::from(touching);
        Contact {
            steps: usize::from(touching),
            seconds: touching_pieces as f64 * piece_s,
        }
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

    #[test]
    fn contact_time_is_sampled_at_the_physics_step() {
        // Driving into the wall column (x 15.0..16.5) from 0.05 m short of touching it: the nose
        // (0.5 m ahead) meets it after 0.0625 s at 0.8 m/s.
        let forward = WheelSpeeds {
            left: 0.8,
            right: 0.8,
        };
        let mut coarse = robot_at(14.45, 14.25, 0.0);
        coarse.set_wheels(forward);
        let c = coarse.advance(0.25);
        assert_eq!(c.steps, 1);
        assert_eq!(c.seconds, 0.25, "without a step: the whole advance");
        let mut fine = robot_at(14.45, 14.25, 0.0).with_contact_step_s(0.05);
        fine.set_wheels(forward);
        let c = fine.advance(0.25);
        assert_eq!(c.steps, 1);
        assert!(
            (c.seconds - 0.2).abs() < 1e-12,
            "4 of 5 pieces touch: {}",
            c.seconds
        );
        assert_eq!(fine.pose(), coarse.pose(), "the pose is the same exact arc");
    }
}
