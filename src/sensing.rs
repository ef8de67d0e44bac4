//! Where the controller's pose comes from: the simulator's truth, or the robot's own estimate.
//!
//! A [`Localizer`] is asked for the pose at each decision and told what was commanded after each
//! advance; the controller never learns which one fed it. A new pose source is one new type here
//! (or one new file beside it) plus one line in [`for_mode`].

use crate::control::{arc_step, forward};
use crate::planar::{Pose2, WheelSpeeds};
use crate::scenario::Mode;

/// A source of the pose the controller is given.
pub trait Localizer {
    /// Short name for reports ("truth", "odometry").
    fn name(&self) -> &'static str;

    /// The pose the controller is given at `t_s`; `truth` is the simulator's pose then.
    fn estimate(&mut self, t_s: f64, truth: Pose2) -> Pose2;

    /// Whether [`Localizer::estimate`] is the truth (then traces need not store it).
    fn is_truth(&self) -> bool {
        false
    }

    /// Told after each advance: the wheel speeds held and for how long.
    fn advanced(&mut self, _wheels: WheelSpeeds, _dt_s: f64) {}
}

/// The simulator's true pose: what the article's closed loop measures.
#[derive(Debug, Clone, Copy, Default)]
pub struct Truth;

impl Localizer for Truth {
    fn name(&self) -> &'static str {
        "truth"
    }

    fn estimate(&mut self, _t_s: f64, truth: Pose2) -> Pose2 {
        truth
    }

    fn is_truth(&self) -> bool {
        true
    }
}

/// Dead reckoning: the commanded (v, ω) integrated exactly from the first pose it was given.
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    tread_m: f64,
    belief: Option<Pose2>,
}

impl DeadReckoning {
    pub fn new(tread_m: f64) -> Self {
        DeadReckoning {
            tread_m,
            belief: None,
        }
    }
}

impl Localizer for DeadReckoning {
    fn name(&self) -> &'static str {
        "odometry"
    }

    fn estimate(&mut self, _t_s: f64, truth: Pose2) -> Pose2 {
        *self.belief.get_or_insert(truth)
    }

    fn advanced(&mut self, wheels: WheelSpeeds, dt_s: f64) {
        if let Some(belief) = &mut self.belief {
            let (v, omega) = forward(wheels, self.tread_m);
            *belief = arc_step(*belief, v, omega, dt_s);
        }
    }
}

/// The pose source a run of `mode` uses.
pub fn for_mode(mode: Mode, tread_m: f64) -> Box<dyn Localizer> {
    match mode {
        Mode::Open | Mode::Closed => Box::new(Truth),
        Mode::Odometry => Box::new(DeadReckoning::new(tread_m)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_reckoning_starts_from_the_first_pose_and_ignores_the_truth_after() {
        let mut odometry = DeadReckoning::new(0.5);
        let start = Pose2::new(1.0, 2.0, 0.0);
        assert_eq!(odometry.estimate(0.0, start), start);
        odometry.advanced(
            WheelSpeeds {
                left: 1.0,
                right: 1.0,
            },
            2.0,
        );
        let believed = odometry.estimate(2.0, Pose2::new(-5.0, -5.0, 1.0));
        assert_eq!(believed, Pose2::new(3.0, 2.0, 0.0));
        assert!(!odometry.is_truth());
    }

    #[test]
    fn truth_is_the_truth() {
        let pose = Pose2::new(1.0, 2.0, 3.0);
        assert_eq!(Truth.estimate(0.0, pose), pose);
        assert!(Truth.is_truth());
    }
}
