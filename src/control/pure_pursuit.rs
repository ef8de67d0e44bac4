//! Regulated pure pursuit, after Nav2's controller of that name: steer along the arc to a
//! lookahead point on the planned path, rotate in place when that point is far off the heading,
//! slow down on tight curvature and near the goal.
//!
//! Keys (documented with their defaults in `assets/scenarios/article.toml`): `lookahead_m`,
//! `rotate_to_heading_deg`, `regulated_min_radius_m`, `approach_distance_m`, `min_speed`, and the
//! shared `v_cruise`, `v_max`, `k_omega` (the in-place turn's gain), `goal_tolerance_m`.

use super::kinematics::{inverse, limit};
use super::path::PathProgress;
use super::{Arrival, TickFollower};
use crate::planar::{Point, Pose2, WheelSpeeds};
use crate::scenario::ControlParams;

/// Follows the polyline by pursuing a point `lookahead_m` ahead of the robot's progress.
#[derive(Debug, Clone)]
pub struct PurePursuit {
    path: PathProgress,
    params: ControlParams,
    arrival: Arrival,
    done: bool,
}

impl PurePursuit {
    /// A pure-pursuit follower of `waypoints` with the gains of `params`.
    pub fn new(waypoints: &[Point], params: &ControlParams) -> Self {
        PurePursuit {
            done: waypoints.len() < 2,
            path: PathProgress::new(waypoints),
            params: params.clone(),
            arrival: Arrival::new(params),
        }
    }

    /// The command for `pose`, and whether the goal is reached.
    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        let p = &self.params;
        let goal = self.path.waypoints()[self.path.waypoints().len() - 1];
        let to_goal = pose.distance_to(goal);
        if self.arrival.reached(to_goal) {
            self.done = true;
            return WheelSpeeds::STOP;
        }
        self.path.update(pose.position(), 2.0 * p.lookahead_m + 1.0);
        let target = self.path.point_at(self.path.s() + p.lookahead_m);
        let [x, y] = pose.local(target);
        let angle = y.atan2(x);
        if angle.abs() > p.rotate_to_heading_deg.to_radians() {
            return limit(inverse(0.0, p.k_omega * angle, p.tread()), p.v_max);
        }
        let d2 = x * x + y * y;
        let curvature = if d2 > 1e-12 { 2.0 * y / d2 } else { 0.0 };
        let v = regulated_speed(p, curvature, to_goal);
        limit(inverse(v, v * curvature, p.tread()), p.v_max)
    }
}

/// Cruise speed, scaled down where the radius of curvature is below `regulated_min_radius_m`
/// and within `approach_distance_m` of the goal, never below `min_speed`.
fn regulated_speed(p: &ControlParams, curvature: f64, to_goal_m: f64) -> f64 {
    let mut v = p.v_cruise;
    let radius = 1.0 / curvature.abs().max(1e-9);
    if radius < p.regulated_min_radius_m {
        v *= radius / p.regulated_min_radius_m;
    }
    if to_goal_m < p.approach_distance_m {
        v *= to_goal_m / p.approach_distance_m;
    }
    v.max(p.min_speed.min(p.v_cruise))
}

impl TickFollower for PurePursuit {
    const NAME: &'static str = "pure_pursuit";

    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        PurePursuit::wheels(self, pose)
    }

    fn finished(&self) -> bool {
        self.done
    }

    fn heading_for(&self) -> usize {
        self.path.segment() + 1
    }

    fn arrival(&mut self) -> &mut Arrival {
        &mut self.arrival
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn params() -> ControlParams {
        Scenario::article().unwrap().control
    }

    #[test]
    fn steers_back_to_the_line_along_an_arc() {
        let mut pp = PurePursuit::new(&[[0.0, 0.0], [10.0, 0.0]], &params());
        // 0.1 m left of the line, facing along it: the arc bends right, back to the line.
        let w = pp.wheels(Pose2::new(2.0, 0.1, 0.0));
        assert!(w.left > w.right, "{w:?}");
        // On the line: straight at cruise speed.
        let w = pp.wheels(Pose2::new(3.0, 0.0, 0.0));
        assert_eq!((w.left, w.right), (0.8, 0.8));
    }

    #[test]
    fn rotates_in_place_when_the_path_is_behind() {
        let mut pp = PurePursuit::new(&[[0.0, 0.0], [10.0, 0.0]], &params());
        let w = pp.wheels(Pose2::new(1.0, 0.0, std::f64::consts::PI));
        assert!((w.left + w.right).abs() < 1e-12, "in place: {w:?}");
    }

    #[test]
    fn slows_on_tight_curves_and_near_the_goal_and_finishes_at_the_goal() {
        let p = params();
        assert_eq!(regulated_speed(&p, 0.0, 10.0), 0.8);
        assert!((regulated_speed(&p, 1.0 / 0.45, 10.0) - 0.4).abs() < 1e-12);
        assert!((regulated_speed(&p, 0.0, 0.3) - 0.4).abs() < 1e-12);
        assert_eq!(regulated_speed(&p, 0.0, 0.01), 0.1, "never below min_speed");
        let mut pp = PurePursuit::new(&[[0.0, 0.0], [10.0, 0.0]], &p);
        assert_eq!(pp.wheels(Pose2::new(9.95, 0.0, 0.0)), WheelSpeeds::STOP);
        assert!(pp.done);
    }
}
