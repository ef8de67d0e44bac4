//! The final turn: once a follower is at the goal, rotate in place, closed loop on the measured
//! heading, until within `heading_tolerance_deg` of `goal_heading_deg`. Closed loop, not a timed
//! turn, so a slipping skid-steer robot still ends up facing the right way.

use super::kinematics::{inverse, limit};
use super::{Command, Controller};
use crate::planar::{Pose2, WheelSpeeds, wrap};
use crate::scenario::ControlParams;

/// The slowest in-place turn (rad/s): near the tolerance the proportional command alone would
/// be too weak to turn a robot whose tyres grip.
const MIN_TURN_RATE_RAD_S: f64 = 0.2;

/// Any follower, then a turn in place to the goal heading.
pub struct GoalHeading {
    follower: Box<dyn Controller>,
    goal_yaw_rad: f64,
    params: ControlParams,
    done: bool,
}

impl GoalHeading {
    /// A turn to `goal_deg`, done within `tolerance_deg`.
    pub fn new(
        follower: Box<dyn Controller>,
        goal_heading_deg: f64,
        params: &ControlParams,
    ) -> Self {
        GoalHeading {
            follower,
            goal_yaw_rad: goal_heading_deg.to_radians(),
            params: params.clone(),
            done: false,
        }
    }
}

impl Controller for GoalHeading {
    fn name(&self) -> &'static str {
        self.follower.name()
    }

    fn step(&mut self, t_s: f64, pose: Pose2) -> Command {
        if self.done {
            return Command::tick(WheelSpeeds::STOP);
        }
        if !self.follower.done() {
            let command = self.follower.step(t_s, pose);
            if !self.follower.done() {
                return command;
            }
        }
        let error = wrap(self.goal_yaw_rad - pose.yaw);
        if error.abs() < self.params.heading_tolerance_deg.to_radians() {
            self.done = true;
            return Command::tick(WheelSpeeds::STOP);
        }
        let rate = self.params.k_omega * error;
        let rate = rate.signum() * rate.abs().max(MIN_TURN_RATE_RAD_S);
        Command::tick(limit(
            inverse(0.0, rate, self.params.tread()),
            self.params.v_max,
        ))
    }

    fn done(&self) -> bool {
        self.done
    }

    fn target(&self) -> Option<usize> {
        self.follower.target()
    }

    fn set_position_sigma(&mut self, sigma_m: f64) {
        self.follower.set_position_sigma(sigma_m);
    }

    fn keep_samples(&mut self, n: usize) {
        self.follower.keep_samples(n);
    }

    fn samples(&self) -> Option<&super::MppiSamples> {
        self.follower.samples()
    }

    fn replan(&mut self, path: &[crate::planar::Point]) -> bool {
        self.follower.replan(path)
    }

    fn failure(&self) -> Option<&'static str> {
        self.follower.failure()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::HeadingFollower;
    use crate::scenario::Scenario;

    #[test]
    fn turns_in_place_at_the_goal_until_within_tolerance() {
        let params = Scenario::article().unwrap().control;
        let follower = HeadingFollower::new(vec![[0.0, 0.0], [10.0, 0.0]], params.clone());
        let mut c = GoalHeading::new(Box::new(follower), 90.0, &params);
        // At the goal facing +x: the follower is done, the turn starts in the same tick.
        let w = c.step(0.0, Pose2::new(9.95, 0.0, 0.0)).wheels;
        assert!(w.right > 0.0 && (w.left + w.right).abs() < 1e-12, "{w:?}");
        assert!(!c.done());
        // Close to the tolerance the turn keeps a minimum rate.
        let w = c
            .step(0.05, Pose2::new(9.95, 0.0, 87f64.to_radians()))
            .wheels;
        assert!((w.right - 0.2 * 0.555 / 2.0).abs() < 1e-12, "{w:?}");
        let w = c
            .step(0.1, Pose2::new(9.95, 0.0, 89f64.to_radians()))
            .wheels;
        assert_eq!(w, WheelSpeeds::STOP);
        assert!(c.done());
    }
}
