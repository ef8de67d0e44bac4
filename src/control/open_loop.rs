//! The open-loop plan: the waypoints replayed as timed turn-in-place and straight commands.

use serde::Serialize;

use super::kinematics::inverse;
use super::{Command, Controller, Hold};
use crate::planar::{Point, Pose2, WheelSpeeds, heading, wrap};
use crate::scenario::ControlParams;

/// What a segment does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// A turn in place.
    Turn,
    /// A straight drive.
    Straight,
}

/// One constant command held for a duration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Segment {
    /// A turn or a straight.
    pub kind: SegmentKind,
    /// Body speed (m/s).
    pub v: f64,
    /// Yaw rate (rad/s).
    pub omega: f64,
    /// How long the command is held (s).
    pub duration_s: f64,
}

/// Turns then straights that drive the waypoint polyline, starting aligned with the first leg.
pub fn open_loop_segments(waypoints: &[Point], params: &ControlParams) -> Vec<Segment> {
    let mut segments = Vec::new();
    let Some(first_leg) = waypoints.get(..2) else {
        return segments;
    };
    let mut yaw = heading(first_leg[0], first_leg[1]);
    for pair in waypoints.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let target = heading(a, b);
        let turn = wrap(target - yaw);
        if turn.abs() > 1e-9 {
            segments.push(Segment {
                kind: SegmentKind::Turn,
                v: 0.0,
                omega: params.omega_turn * turn.signum(),
                duration_s: turn.abs() / params.omega_turn,
            });
        }
        segments.push(Segment {
            kind: SegmentKind::Straight,
            v: params.v_cruise,
            omega: 0.0,
            duration_s: (b[0] - a[0]).hypot(b[1] - a[1]) / params.v_cruise,
        });
        yaw = target;
    }
    segments
}

/// The open loop as a controller: each segment's wheel speeds (inverse kinematics, no limit),
/// held for the segment's duration whatever the pose.
#[derive(Debug, Clone)]
pub struct OpenLoop {
    segments: Vec<Segment>,
    tread_m: f64,
    next: usize,
}

impl OpenLoop {
    /// The plan's segments as timed commands, at the rates of `params`.
    pub fn new(waypoints: &[Point], params: &ControlParams) -> Self {
        OpenLoop {
            segments: open_loop_segments(waypoints, params),
            tread_m: params.tread(),
            next: 0,
        }
    }
}

impl Controller for OpenLoop {
    fn name(&self) -> &'static str {
        "open_loop"
    }

    fn step(&mut self, _t_s: f64, _pose: Pose2) -> Command {
        let Some(segment) = self.segments.get(self.next) else {
            return Command::tick(WheelSpeeds::STOP);
        };
        let index = self.next;
        self.next += 1;
        Command {
            wheels: inverse(segment.v, segment.omega, self.tread_m),
            hold: Hold::Segment {
                index,
                kind: segment.kind,
                duration_s: segment.duration_s,
            },
        }
    }

    fn done(&self) -> bool {
        self.next >= self.segments.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Plan;
    use crate::scenario::Scenario;
    use std::f64::consts::FRAC_PI_4;

    #[test]
    fn article_open_loop_plan() {
        let scenario = Scenario::article().unwrap();
        let plan = Plan::from_scenario(&scenario).unwrap();
        let segments = open_loop_segments(&plan.waypoints, &scenario.control);
        assert_eq!(segments.len(), 13);
        let total: f64 = segments.iter().map(|s| s.duration_s).sum();
        assert_eq!(format!("{total:.2}"), "59.05");
        assert_eq!(segments[0].kind, SegmentKind::Straight);
        assert!((segments[0].duration_s - 12.0 * 2f64.sqrt() / 0.8).abs() < 1e-12);
        // The first corner: 45° → 90°, a left turn of π/4 at 1 rad/s.
        assert_eq!(segments[1].kind, SegmentKind::Turn);
        assert!((segments[1].duration_s - FRAC_PI_4).abs() < 1e-12);
        assert_eq!(segments[1].omega, 1.0);
        // The second corner, 90° → 0°, turns right.
        assert_eq!(segments[3].omega, -1.0);
    }

    #[test]
    fn straight_line_has_no_turn() {
        let params = Scenario::article().unwrap().control;
        let segments = open_loop_segments(&[[0.0, 0.0], [4.0, 0.0], [8.0, 0.0]], &params);
        assert_eq!(segments.len(), 2);
        assert!(segments.iter().all(|s| s.kind == SegmentKind::Straight));
        assert!(open_loop_segments(&[[0.0, 0.0]], &params).is_empty());
    }

    #[test]
    fn the_controller_plays_each_segment_once_then_is_done() {
        let params = Scenario::article().unwrap().control;
        let mut open = OpenLoop::new(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]], &params);
        let pose = Pose2::default();
        let first = open.step(0.0, pose);
        assert_eq!((first.wheels.left, first.wheels.right), (0.8, 0.8));
        assert!(
            matches!(first.hold, Hold::Segment { index: 0, duration_s, .. } if duration_s == 5.0)
        );
        let turn = open.step(5.0, pose);
        assert_eq!(turn.wheels.left, -turn.wheels.right);
        assert!(!open.done());
        open.step(6.0, pose);
        assert!(open.done());
        assert_eq!(open.step(7.0, pose), Command::tick(WheelSpeeds::STOP));
    }
}
