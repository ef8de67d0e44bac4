//! Stanley steering adapted to a differential drive: the yaw rate is the gain `k_omega` times
//! the heading error to the current segment plus atan(k·e / (v + ε)) of the signed cross-track
//! error e; the robot turns in place where the heading error exceeds the angle gate (at the
//! waypoints whose turn is sharper than that) and slows down before such corners and near the
//! goal.
//!
//! Keys (documented with their defaults in `assets/scenarios/article.toml`): `k_cross`,
//! `corner_slowdown_m`, `corner_switch_m`, `approach_distance_m`, `min_speed`, and the shared `k_omega`,
//! `angle_gate_deg`, `v_cruise`, `v_max`, `goal_tolerance_m`.

use super::kinematics::{inverse, limit};
use super::path::PathProgress;
use super::{Arrival, TickFollower};
use crate::planar::{Point, Pose2, WheelSpeeds, heading, wrap};
use crate::scenario::ControlParams;

/// ε of the cross-track term: keeps atan(k·e / (v + ε)) finite at low speed (m/s).
const SOFTENING_M_S: f64 = 0.1;
/// An in-place turn ends once the heading error is below this fraction of the angle gate; the
/// rest of the turn is driven, as an arc. (Turning fully in place beside a wall swings a long
/// robot's corners into it; measured on the narrow gap, fractions 0.6–0.8 keep both robots off
/// the walls.)
const TURN_DONE_FRACTION: f64 = 0.8;

/// Tracks the current segment's line; turns in place at sharp corners.
#[derive(Debug, Clone)]
pub struct Stanley {
    path: PathProgress,
    params: ControlParams,
    arrival: Arrival,
    turning: bool,
    done: bool,
}

impl Stanley {
    /// A Stanley follower of `waypoints` with the gains of `params`.
    pub fn new(waypoints: &[Point], params: &ControlParams) -> Self {
        Stanley {
            done: waypoints.len() < 2,
            path: PathProgress::new(waypoints),
            params: params.clone(),
            arrival: Arrival::new(params),
            turning: false,
        }
    }

    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        let p = &self.params;
        let position = pose.position();
        let goal = self.path.waypoints()[self.path.waypoints().len() - 1];
        let to_goal = pose.distance_to(goal);
        if self.arrival.reached(to_goal) {
            self.done = true;
            return WheelSpeeds::STOP;
        }
        let mut projection = self.path.update(position, p.corner_slowdown_m + 1.0);
        // Past the end of a segment, or within `corner_switch_m` of it: the next one is the line
        // to track (turning a little early keeps a long robot's corners off walls beside the
        // corner).
        while (projection.t >= 1.0 || self.path.remaining_in_segment() < p.corner_switch_m)
            && !self.path.is_last_segment()
        {
            self.path.advance_segment();
            projection = self.path.project(position, self.path.segment());
        }
        let segment = self.path.segment();
        let past_the_end = self.path.is_last_segment() && projection.t >= 1.0;
        let (line_heading, cross_track) = if past_the_end {
            (heading(position, goal), 0.0)
        } else {
            (self.path.segment_heading(segment), -projection.offset_m)
        };
        let heading_error = wrap(line_heading - pose.yaw);
        let gate = p.angle_gate_deg.to_radians();
        if heading_error.abs() > gate {
            self.turning = true;
        } else if heading_error.abs() < gate * TURN_DONE_FRACTION {
            self.turning = false;
        }
        if self.turning {
            return limit(inverse(0.0, p.k_omega * heading_error, p.tread()), p.v_max);
        }
        let mut v = p.v_cruise;
        if !self.path.is_last_segment() {
            let turn = wrap(self.path.segment_heading(segment + 1) - line_heading);
            let remaining = self.path.remaining_in_segment();
            if turn.abs() > gate && remaining < p.corner_slowdown_m {
                v *= remaining / p.corner_slowdown_m;
            }
        }
        if to_goal < p.approach_distance_m {
            v *= to_goal / p.approach_distance_m;
        }
        let v = v.max(p.min_speed.min(p.v_cruise));
        let steer = heading_error + (p.k_cross * cross_track / (v + SOFTENING_M_S)).atan();
        limit(inverse(v, p.k_omega * steer, p.tread()), p.v_max)
    }
}

impl TickFollower for Stanley {
    const NAME: &'static str = "stanley";

    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        Stanley::wheels(self, pose)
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

    fn stanley() -> Stanley {
        let params = Scenario::article().unwrap().control;
        Stanley::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], &params)
    }

    #[test]
    fn corrects_a_cross_track_error_towards_the_line() {
        let mut s = stanley();
        // Right of the line (y < 0), facing along it: steer left.
        let w = s.wheels(Pose2::new(2.0, -0.3, 0.0));
        assert!(w.right > w.left, "{w:?}");
        let mut s = stanley();
        let w = s.wheels(Pose2::new(2.0, 0.0, 0.0));
        assert_eq!((w.left, w.right), (0.8, 0.8));
    }

    #[test]
    fn slows_before_a_sharp_corner_then_turns_in_place_there() {
        let mut s = stanley();
        let w = s.wheels(Pose2::new(9.5, 0.0, 0.0));
        assert!(
            (w.left - 0.4).abs() < 1e-12,
            "half speed 0.5 m before: {w:?}"
        );
        // At the corner: the next segment is the line, 90° to the left: turn in place.
        let w = s.wheels(Pose2::new(9.9, 0.0, 0.0));
        assert_eq!(s.path.segment(), 1);
        assert!((w.left + w.right).abs() < 1e-12 && w.right > 0.0, "{w:?}");
        // Keeps turning until inside the gate by a margin (hysteresis), then drives.
        let w = s.wheels(Pose2::new(10.02, 0.0, 62f64.to_radians()));
        assert!((w.left + w.right).abs() < 1e-12, "{w:?}");
        let w = s.wheels(Pose2::new(10.0, 0.05, 85f64.to_radians()));
        assert!(w.left + w.right > 0.0, "{w:?}");
    }

    #[test]
    fn finishes_at_the_goal() {
        let mut s = stanley();
        s.wheels(Pose2::new(9.9, 0.0, 0.0));
        assert_eq!(s.wheels(Pose2::new(10.0, 9.95, 1.57)), WheelSpeeds::STOP);
        assert!(s.done);
    }
}
