//! What Nav2's controller server hands its controllers each cycle: the plan pruned to the part
//! from the robot's progress on to `prune_distance` ahead, as dense poses (one every costmap
//! cell, as a Nav2 planner's), and the robot's speed (from its last two poses, as odometry).

use super::kinematics::{inverse, limit};
use super::path::PathProgress;
use super::{Arrival, MppiSamples, TickFollower};
use crate::planar::{Point, Pose2, WheelSpeeds, heading, polyline_length, wrap};
use crate::scenario::ControlParams;

/// The plan as poses `spacing_m` apart, with the robot's progress along it.
#[derive(Debug, Clone)]
pub struct LocalPlan {
    progress: PathProgress,
    spacing_m: f64,
    prune_m: f64,
    /// The pruned plan's points and headings (the heading of the segment each lies on).
    pub points: Vec<Point>,
    /// The heading of the plan at each point (rad).
    pub yaws: Vec<f64>,
}

impl LocalPlan {
    /// The plan of `waypoints`, sampled every `spacing_m`, seen `prune_m` ahead.
    pub fn new(waypoints: &[Point], spacing_m: f64, prune_m: f64) -> Self {
        LocalPlan {
            progress: PathProgress::new(waypoints),
            spacing_m,
            prune_m,
            points: Vec::new(),
            yaws: Vec::new(),
        }
    }

    /// The last waypoint.
    pub fn goal(&self) -> Point {
        let w = self.progress.waypoints();
        w[w.len() - 1]
    }

    /// The segment the progress is on.
    pub fn segment(&self) -> usize {
        self.progress.segment()
    }

    /// Moves the progress to `pose` and prunes the plan from there: `points` and `yaws` are the
    /// poses from the progress to `prune_m` ahead (or the plan's end, always included).
    pub fn update(&mut self, pose: Pose2) {
        self.progress.update(pose.position(), self.prune_m + 1.0);
        let start = self.progress.s();
        let end = (start + self.prune_m).min(self.progress.length());
        self.points.clear();
        self.yaws.clear();
        let steps = ((end - start) / self.spacing_m).ceil().max(0.0) as usize;
        for i in 0..=steps {
            let s = (start + i as f64 * self.spacing_m).min(end);
            self.points.push(self.progress.point_at(s));
            self.yaws.push(self.heading_at(s));
        }
    }

    fn heading_at(&self, s: f64) -> f64 {
        let w = self.progress.waypoints();
        let ahead = self.progress.point_at(s + 1e-6);
        let behind = self.progress.point_at(s - 1e-6);
        if ahead == behind {
            heading(w[w.len() - 2], w[w.len() - 1])
        } else {
            heading(behind, ahead)
        }
    }

    /// The pruned plan's length (m): Nav2's remaining path length.
    pub fn length(&self) -> f64 {
        polyline_length(&self.points)
    }
}

/// The robot's forward speed and yaw rate, from consecutive measured poses.
#[derive(Debug, Clone, Copy, Default)]
pub struct SpeedEstimate {
    last: Option<(f64, Pose2)>,
    /// Forward speed (m/s).
    pub vx: f64,
    /// Yaw rate (rad/s).
    pub wz: f64,
}

impl SpeedEstimate {
    /// Takes the pose measured at `t_s`; the first gives zero speed.
    pub fn update(&mut self, t_s: f64, pose: Pose2) {
        if let Some((t0, p0)) = self.last
            && t_s > t0
        {
            let dt = t_s - t0;
            let (sin, cos) = p0.yaw.sin_cos();
            self.vx = ((pose.x - p0.x) * cos + (pose.y - p0.y) * sin) / dt;
            self.wz = wrap(pose.yaw - p0.yaw) / dt;
        }
        self.last = Some((t_s, pose));
    }
}

/// What Nav2's followers share around their own twist: the pruned plan, the speed estimate, the
/// goal check, and the wheels a twist asks for.
#[derive(Debug, Clone)]
pub struct Nav2Tracking {
    /// The plan as the controller server hands it over.
    pub plan: LocalPlan,
    /// The robot's speed from its poses.
    pub speed: SpeedEstimate,
    arrival: Arrival,
    done: bool,
    tread_m: f64,
    v_max: f64,
    spacing_m: f64,
    prune_m: f64,
    /// Why the last twist failed (Nav2's controller error), if it did.
    pub failure: Option<&'static str>,
}

impl Nav2Tracking {
    /// Tracking `waypoints` with `params`, the plan sampled every `spacing_m` (the costmap's
    /// resolution).
    pub fn new(waypoints: &[Point], params: &ControlParams, spacing_m: f64) -> Self {
        Nav2Tracking {
            plan: LocalPlan::new(waypoints, spacing_m, params.prune_distance_m),
            speed: SpeedEstimate::default(),
            arrival: Arrival::new(params),
            done: waypoints.len() < 2,
            tread_m: params.twist_tread(),
            v_max: params.v_max,
            spacing_m,
            prune_m: params.prune_distance_m,
            failure: None,
        }
    }

    /// Tracks `path` from now on: a new plan from the robot's position (its progress starts
    /// at the new plan's start).
    pub fn replan(&mut self, path: &[Point]) {
        if path.len() >= 2 {
            self.plan = LocalPlan::new(path, self.spacing_m, self.prune_m);
        }
    }
}

/// A Nav2 follower: its own twist for a pose; the rest of a [`TickFollower`] is its
/// [`Nav2Tracking`]'s.
pub(super) trait Nav2Follower {
    const NAME: &'static str;

    fn tracking(&self) -> &Nav2Tracking;

    fn tracking_mut(&mut self) -> &mut Nav2Tracking;

    /// The body speed and yaw rate for `pose`.
    fn twist(&mut self, pose: Pose2) -> (f64, f64);

    /// See [`super::Controller::keep_samples`].
    fn keep_samples(&mut self, _n: usize) {}

    /// See [`super::Controller::samples`].
    fn samples(&self) -> Option<&MppiSamples> {
        None
    }
}

impl<T: Nav2Follower> TickFollower for T {
    const NAME: &'static str = <T as Nav2Follower>::NAME;

    fn observe(&mut self, t_s: f64, pose: Pose2) {
        self.tracking_mut().speed.update(t_s, pose);
    }

    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        let tracking = self.tracking_mut();
        tracking.failure = None;
        if tracking
            .arrival
            .reached(pose.distance_to(tracking.plan.goal()))
        {
            tracking.done = true;
            return WheelSpeeds::STOP;
        }
        let (v, w) = self.twist(pose);
        let tracking = self.tracking();
        limit(inverse(v, w, tracking.tread_m), tracking.v_max)
    }

    fn finished(&self) -> bool {
        self.tracking().done
    }

    fn heading_for(&self) -> usize {
        self.tracking().plan.segment() + 1
    }

    fn arrival(&mut self) -> &mut Arrival {
        &mut self.tracking_mut().arrival
    }

    fn keep_samples(&mut self, n: usize) {
        Nav2Follower::keep_samples(self, n);
    }

    fn samples(&self) -> Option<&MppiSamples> {
        Nav2Follower::samples(self)
    }

    fn replan(&mut self, path: &[Point]) -> bool {
        self.tracking_mut().replan(path);
        true
    }

    fn failure(&self) -> Option<&'static str> {
        self.tracking().failure
    }
}
