//! The article's closed-loop waypoint follower: heading-error feedback on the same kinematic
//! formulas.

use super::kinematics::{inverse, limit};
use super::{Arrival, TickFollower};
use crate::planar::{Point, Pose2, WheelSpeeds, heading, wrap};
use crate::scenario::ControlParams;

/// Steers towards one waypoint at a time and advances when close enough.
#[derive(Debug, Clone)]
pub struct HeadingFollower {
    waypoints: Vec<Point>,
    target: usize,
    done: bool,
    arrival: Arrival,
    params: ControlParams,
}

impl HeadingFollower {
    /// A follower that starts heading for waypoint 1 (waypoint 0 is the start).
    pub fn new(waypoints: Vec<Point>, params: ControlParams) -> Self {
        let done = waypoints.len() < 2;
        HeadingFollower {
            waypoints,
            target: 1,
            done,
            arrival: Arrival::new(&params),
            params,
        }
    }

    /// The waypoint it is heading for.
    pub fn target(&self) -> usize {
        self.target
    }

    /// True once it has come within the goal tolerance of the last waypoint.
    pub fn done(&self) -> bool {
        self.done
    }

    /// One control tick: the wheel speeds for the measured `pose`.
    pub fn step(&mut self, pose: Pose2) -> WheelSpeeds {
        if self.done {
            return WheelSpeeds::STOP;
        }
        let last = self.waypoints.len() - 1;
        let distance = pose.distance_to(self.waypoints[self.target]);
        if self.target == last {
            if self.arrival.reached(distance) {
                self.done = true;
                return WheelSpeeds::STOP;
            }
        } else if distance < self.params.r_switch_m {
            self.target += 1;
        }
        let heading_err = wrap(heading(pose.position(), self.waypoints[self.target]) - pose.yaw);
        let omega = self.params.k_omega * heading_err;
        let v = if heading_err.abs() < self.params.angle_gate_deg.to_radians() {
            self.params.v_cruise
        } else {
            0.0
        };
        limit(inverse(v, omega, self.params.tread()), self.params.v_max)
    }
}

impl TickFollower for HeadingFollower {
    const NAME: &'static str = "heading";

    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        self.step(pose)
    }

    fn finished(&self) -> bool {
        self.done
    }

    fn heading_for(&self) -> usize {
        self.target
    }

    fn arrival(&mut self) -> &mut Arrival {
        &mut self.arrival
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn follower() -> HeadingFollower {
        let params = Scenario::article().unwrap().control;
        HeadingFollower::new(vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], params)
    }

    #[test]
    fn drives_straight_when_aligned() {
        let mut f = follower();
        let w = f.step(Pose2::new(0.0, 0.0, 0.0));
        assert_eq!((w.left, w.right), (0.8, 0.8));
    }

    #[test]
    fn turns_in_place_outside_the_gate_and_limits() {
        let mut f = follower();
        // Facing +y, target straight ahead along +x: heading error -90°.
        let w = f.step(Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        // ω = 2·(-π/2) = -π; wheels ∓0.8718 are inside the 1.0 limit; v = 0 (gate).
        assert!((w.left - std::f64::consts::PI * 0.2775).abs() < 1e-12);
        assert!((w.right + std::f64::consts::PI * 0.2775).abs() < 1e-12);
    }

    #[test]
    fn limit_scales_when_driving_and_turning() {
        let mut f = follower();
        // 25° left of the target: v = 0.8, ω = -2·25° ⇒ left 0.8 + 0.242 > 1: scaled down.
        let w = f.step(Pose2::new(0.0, 0.0, 25f64.to_radians()));
        let omega = -2.0 * 25f64.to_radians();
        let raw = inverse(0.8, omega, 0.555);
        assert!(raw.left > 1.0);
        assert!((w.left - 1.0).abs() < 1e-12);
        assert!((w.right - raw.right / raw.left).abs() < 1e-12);
    }

    #[test]
    fn switching_and_done() {
        let mut f = follower();
        f.step(Pose2::new(9.45, 0.0, 0.0));
        assert_eq!(f.target(), 1, "0.55 m away: outside R_SWITCH");
        let w = f.step(Pose2::new(9.55, 0.0, 0.0));
        assert_eq!(f.target(), 2, "0.45 m away: switched");
        // Now heading for (10, 10), 90° to the left: turn in place.
        assert!(w.right > 0.0 && w.left < 0.0);
        f.step(Pose2::new(10.0, 9.85, std::f64::consts::FRAC_PI_2));
        assert!(
            !f.done(),
            "0.15 m from the goal: outside the 0.1 m tolerance"
        );
        let w = f.step(Pose2::new(10.0, 9.95, std::f64::consts::FRAC_PI_2));
        assert!(f.done());
        assert_eq!(w, WheelSpeeds::STOP);
        assert_eq!(f.step(Pose2::new(0.0, 0.0, 0.0)), WheelSpeeds::STOP);
    }
}
