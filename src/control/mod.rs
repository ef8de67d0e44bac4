//! Kinematics and the two controllers: pure arithmetic, blind to which robot runs them.

mod follower;
mod kinematics;
mod open_loop;

pub use follower::Follower;
pub use kinematics::{Pose2, WheelSpeeds, arc_step, forward, inverse, limit, pose_at_time, wrap};
pub use open_loop::{Segment, SegmentKind, heading, open_loop_segments};
