//! Kinematics and the controllers: pure arithmetic, blind to which robot runs them and to where
//! the measured pose comes from.
//!
//! A [`Controller`] is given the time and a measured pose and answers with wheel speeds and how
//! long to hold them. The open loop ([`OpenLoop`]) is a timed controller that ignores the pose;
//! the article's heading follower ([`HeadingFollower`]) is a feedback one. A new controller is one
//! new file here plus one line in [`for_mode`].

mod heading;
mod kinematics;
mod open_loop;

pub use heading::HeadingFollower;
pub use kinematics::{arc_step, forward, inverse, limit};
pub use open_loop::{OpenLoop, Segment, SegmentKind, open_loop_segments};

use crate::planar::{Point, Pose2, WheelSpeeds};
use crate::scenario::{ControlParams, Mode};

/// How long a command is held before the controller is asked again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hold {
    /// One control period: feedback controllers decide again at the next tick.
    Tick,
    /// A planned segment, held for its commanded duration (a stepped simulation holds it for a
    /// whole number of its steps).
    Segment {
        index: usize,
        kind: SegmentKind,
        duration_s: f64,
    },
}

/// Wheel speeds and how long to hold them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub wheels: WheelSpeeds,
    pub hold: Hold,
}

impl Command {
    /// Wheel speeds held until the next control tick.
    pub fn tick(wheels: WheelSpeeds) -> Self {
        Command {
            wheels,
            hold: Hold::Tick,
        }
    }
}

/// Drives a robot along the waypoints, one decision at a time.
pub trait Controller {
    /// Short name for reports and labels ("open_loop", "heading").
    fn name(&self) -> &'static str;

    /// The command from `t_s` on, given the measured `pose`.
    fn step(&mut self, t_s: f64, pose: Pose2) -> Command;

    /// True once it has finished: at the goal, or with its plan played out.
    fn done(&self) -> bool;

    /// The waypoint it is heading for, where it steers for one.
    fn target(&self) -> Option<usize> {
        None
    }
}

/// The controller a run of `mode` uses: the open loop, or the heading follower (whatever the
/// pose source).
pub fn for_mode(mode: Mode, waypoints: &[Point], params: &ControlParams) -> Box<dyn Controller> {
    match mode {
        Mode::Open => Box::new(OpenLoop::new(waypoints, params)),
        Mode::Closed | Mode::Odometry => {
            Box::new(HeadingFollower::new(waypoints.to_vec(), params.clone()))
        }
    }
}
