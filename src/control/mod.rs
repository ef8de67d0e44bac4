//! Kinematics and the controllers: pure arithmetic, blind to which robot runs them and to where
//! the measured pose comes from.
//!
//! A [`Controller`] is given the time and a measured pose and answers with wheel speeds and how
//! long to hold them. The open loop ([`OpenLoop`]) is a timed controller that ignores the pose;
//! the article's heading follower ([`HeadingFollower`]) is a feedback one. A new controller is one
//! new file here plus one line in [`for_mode`].

mod arrival;
mod goal_heading;
mod heading;
mod kinematics;
mod local_plan;
mod mppi;
mod open_loop;
mod path;
mod pure_pursuit;
mod regulated_pure_pursuit;
mod stanley;

pub use arrival::Arrival;
pub use goal_heading::GoalHeading;
pub use heading::HeadingFollower;
pub use kinematics::{arc_step, forward, inverse, limit};
pub use local_plan::SpeedEstimate;
pub use mppi::{Mppi, MppiSamples};
pub use open_loop::{OpenLoop, Segment, SegmentKind, open_loop_segments};
pub use path::{PathProgress, Projection};
pub use pure_pursuit::PurePursuit;
pub use regulated_pure_pursuit::RegulatedPurePursuit;
pub use stanley::Stanley;

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::plan::{Costmap2d, Plan, RobotShape};
use crate::planar::{Point, Pose2, WheelSpeeds};
use crate::scenario::{ControlParams, FollowerKind, Mode, Scenario};

/// How long a command is held before the controller is asked again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hold {
    /// One control period: feedback controllers decide again at the next tick.
    Tick,
    /// A planned segment, held for its commanded duration (a stepped simulation holds it for a
    /// whole number of its steps).
    Segment {
        /// The segment's index in the plan.
        index: usize,
        /// A turn in place or a straight.
        kind: SegmentKind,
        /// How long it is commanded (s).
        duration_s: f64,
    },
}

/// Wheel speeds and how long to hold them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The wheel surface speeds to command.
    pub wheels: WheelSpeeds,
    /// How long to hold them.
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

    /// Whether being [`done`](Controller::done) means it arrived, as every built-in follower
    /// stops only at its goal. A controller that may stop anywhere says no, and its run is
    /// reached only where the robot truly ends within the goal tolerance.
    fn done_means_arrived(&self) -> bool {
        true
    }

    /// The waypoint it is heading for, where it steers for one.
    fn target(&self) -> Option<usize> {
        None
    }

    /// How uncertain the poses it is given are, as their position σ per axis (m): a follower
    /// stops that much further inside its goal tolerance (see [`Arrival`]).
    fn set_position_sigma(&mut self, _sigma_m: f64) {}

    /// Keeps `n` of the trajectories it samples each cycle, for drawing (a sampling follower,
    /// MPPI; the others have none).
    fn keep_samples(&mut self, _n: usize) {}

    /// The trajectories kept from its last cycle (see [`Controller::keep_samples`]).
    fn samples(&self) -> Option<&MppiSamples> {
        None
    }

    /// Follows `path` (the map frame's points, from the robot on) from now on instead of the
    /// one it was given: a navigator's new plan. False where the controller cannot.
    fn replan(&mut self, _path: &[Point]) -> bool {
        false
    }

    /// Why its last command failed, where it did (Nav2's controller errors: a collision ahead,
    /// no valid trajectory); `None` while it follows.
    fn failure(&self) -> Option<&'static str> {
        None
    }

    /// What a navigator above the follower did: its recoveries and why it gave up.
    fn navigation(&self) -> Option<&Navigation> {
        None
    }
}

/// What a navigator did over a run: the recoveries it ran and, where it gave up, why.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Navigation {
    /// The recoveries, in time order.
    pub recoveries: Vec<RecoveryEvent>,
    /// Where it gave up: why (the run failed).
    pub failure: Option<String>,
    /// How many times it planned again from where the robot was.
    pub replans: usize,
}

/// One recovery: when it started and ended, and which.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RecoveryEvent {
    /// When it started (s).
    pub t_s: f64,
    /// When it ended (s): the start for an instant one.
    #[serde(skip)]
    pub end_s: f64,
    /// `clear_costmaps`, `spin`, `wait` or `back_up`.
    pub kind: &'static str,
}

/// The recoveries a navigator runs, by their names in reports.
pub const RECOVERY_KINDS: [&str; 4] = ["clear_costmaps", "spin", "wait", "back_up"];

impl Navigation {
    /// The recovery running at `t_s`, if one is (not an instant one).
    pub fn recovery_at(&self, t_s: f64) -> Option<&RecoveryEvent> {
        self.recoveries
            .iter()
            .find(|r| r.end_s > r.t_s && r.t_s <= t_s && t_s < r.end_s)
    }
}

/// A feedback follower that decides anew at every control tick: its wheel speeds for a measured
/// pose. Every such follower is a [`Controller`] through this.
trait TickFollower {
    const NAME: &'static str;

    /// Takes the pose measured at `t_s` before anything else is asked (for a follower that
    /// estimates the robot's speed from its poses).
    fn observe(&mut self, _t_s: f64, _pose: Pose2) {}

    /// The wheel speeds for `pose` (stop, once finished).
    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds;

    /// True once at the goal.
    fn finished(&self) -> bool;

    /// The waypoint it heads for.
    fn heading_for(&self) -> usize;

    /// Its goal check.
    fn arrival(&mut self) -> &mut Arrival;

    /// See [`Controller::keep_samples`].
    fn keep_samples(&mut self, _n: usize) {}

    /// See [`Controller::samples`].
    fn samples(&self) -> Option<&MppiSamples> {
        None
    }

    /// See [`Controller::replan`].
    fn replan(&mut self, _path: &[Point]) -> bool {
        false
    }

    /// See [`Controller::failure`].
    fn failure(&self) -> Option<&'static str> {
        None
    }
}

impl<T: TickFollower> Controller for T {
    fn name(&self) -> &'static str {
        T::NAME
    }

    fn step(&mut self, t_s: f64, pose: Pose2) -> Command {
        self.observe(t_s, pose);
        if self.finished() {
            return Command::tick(WheelSpeeds::STOP);
        }
        Command::tick(self.wheels(pose))
    }

    fn done(&self) -> bool {
        self.finished()
    }

    fn target(&self) -> Option<usize> {
        Some(self.heading_for())
    }

    fn set_position_sigma(&mut self, sigma_m: f64) {
        self.arrival().set_position_sigma(sigma_m);
    }

    fn keep_samples(&mut self, n: usize) {
        TickFollower::keep_samples(self, n);
    }

    fn samples(&self) -> Option<&MppiSamples> {
        TickFollower::samples(self)
    }

    fn replan(&mut self, path: &[Point]) -> bool {
        TickFollower::replan(self, path)
    }

    fn failure(&self) -> Option<&'static str> {
        TickFollower::failure(self)
    }
}

/// The controller a run of `mode` uses: the open loop, or the scenario's follower (whatever the
/// pose source), with the final turn when a goal heading is asked for. Nav2's followers are
/// given the costmap of `plan`'s walls for a robot of `shape`.
pub fn for_mode(
    mode: Mode,
    plan: &Plan,
    params: &ControlParams,
    shape: RobotShape,
) -> Result<Box<dyn Controller>> {
    let waypoints = &plan.waypoints;
    if mode == Mode::Open {
        return Ok(Box::new(OpenLoop::new(waypoints, params)));
    }
    let costmap = || -> Result<Arc<Costmap2d>> {
        Costmap2d::new(&plan.grid, plan.cell_size_m, &params.costmap, shape.clone())
            .map(Arc::new)
            .map_err(|why| Error::scenario("`control.costmap.resolution`", why))
    };
    let follower: Box<dyn Controller> = match params.follower {
        FollowerKind::Heading => Box::new(HeadingFollower::new(waypoints.to_vec(), params.clone())),
        FollowerKind::PurePursuit => Box::new(PurePursuit::new(waypoints, params)),
        FollowerKind::Stanley => Box::new(Stanley::new(waypoints, params)),
        FollowerKind::RegulatedPurePursuit => {
            Box::new(RegulatedPurePursuit::new(waypoints, params, costmap()?))
        }
        FollowerKind::Mppi => Box::new(Mppi::new(waypoints, params, costmap()?)),
    };
    Ok(match params.goal_heading_deg {
        Some(degrees) => Box::new(GoalHeading::new(follower, degrees, params)),
        None => follower,
    })
}

/// The robot's outline as the costmap of `scenario` sees it: `control.costmap.robot_radius`,
/// else the rectangle `robot.footprint_m`.
pub fn costmap_shape(scenario: &Scenario) -> RobotShape {
    match scenario.control.costmap.robot_radius {
        Some(radius) => RobotShape::Circle(radius),
        None => RobotShape::rectangle(scenario.robot.footprint()),
    }
}
