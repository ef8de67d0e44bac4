//! When a follower counts itself at the goal. Fed the true pose it stops within
//! `goal_tolerance_m`; fed an uncertain one (noisy fixes, a filter) it asks for a margin of
//! `arrival_margin_sigma` times the estimate's position σ, so that one fix that happens to fall
//! inside the tolerance does not end a run that is truly short of it.

use crate::scenario::ControlParams;

/// The stop radius never shrinks below this fraction of the tolerance: a localizer noisier than
/// the tolerance still lets the follower stop.
const MIN_RADIUS_FRACTION: f64 = 0.5;

/// The goal check of a follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    tolerance_m: f64,
    margin_sigma: f64,
    position_sigma_m: f64,
}

impl Arrival {
    /// The check for `params`, with a pose taken as exact until told otherwise.
    pub fn new(params: &ControlParams) -> Self {
        Arrival {
            tolerance_m: params.goal_tolerance_m,
            margin_sigma: params.arrival_margin_sigma,
            position_sigma_m: 0.0,
        }
    }

    /// How uncertain the pose the follower is given is: its position σ per axis (m).
    pub fn set_position_sigma(&mut self, sigma_m: f64) {
        self.position_sigma_m = sigma_m;
    }

    /// The distance from the goal within which the follower stops (m).
    pub fn radius_m(&self) -> f64 {
        let margin = self.margin_sigma * self.position_sigma_m;
        (self.tolerance_m - margin).max(MIN_RADIUS_FRACTION * self.tolerance_m)
    }

    /// Whether a pose `distance_m` from the goal counts as arrived.
    pub fn reached(&self, distance_m: f64) -> bool {
        distance_m < self.radius_m()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn an_exact_pose_stops_at_the_tolerance_an_uncertain_one_inside_it() {
        let mut params = Scenario::article().unwrap().control;
        let mut arrival = Arrival::new(&params);
        assert_eq!(arrival.radius_m(), params.goal_tolerance_m);
        assert!(arrival.reached(0.099) && !arrival.reached(0.1));
        arrival.set_position_sigma(0.03);
        assert!((arrival.radius_m() - 0.07).abs() < 1e-12);
        assert!(!arrival.reached(0.08));
        // Noisier than the tolerance: the floor at half of it.
        arrival.set_position_sigma(0.15);
        assert_eq!(arrival.radius_m(), 0.05);
        // No margin asked for: the tolerance whatever the noise.
        params.arrival_margin_sigma = 0.0;
        let mut arrival = Arrival::new(&params);
        arrival.set_position_sigma(0.15);
        assert_eq!(arrival.radius_m(), params.goal_tolerance_m);
    }
}
