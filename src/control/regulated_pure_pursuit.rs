//! Nav2's Regulated Pure Pursuit: steer along the arc to a carrot on the pruned plan, rotate in
//! place while it lies far off the heading, slow down on tight curvature, near walls (by the
//! costmap's cost at the robot) and approaching the goal, and stop rather than drive into a wall
//! along the arc. Keys: `[control.regulated_pure_pursuit]`, by Nav2's names.

use std::sync::Arc;

use super::local_plan::{Nav2Follower, Nav2Tracking};
use crate::plan::Costmap2d;
use crate::plan::costmap2d::{
    FREE_SPACE, INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION,
};
use crate::planar::{Point, Pose2};
use crate::scenario::{ControlParams, RppParams};

/// Nav2's Regulated Pure Pursuit follower.
#[derive(Debug, Clone)]
pub struct RegulatedPurePursuit {
    tracking: Nav2Tracking,
    params: RppParams,
    period_s: f64,
    costmap: Arc<Costmap2d>,
}

impl RegulatedPurePursuit {
    /// A follower of `waypoints` seeing `costmap`.
    pub fn new(waypoints: &[Point], params: &ControlParams, costmap: Arc<Costmap2d>) -> Self {
        RegulatedPurePursuit {
            tracking: Nav2Tracking::new(waypoints, params, costmap.resolution_m),
            params: params.regulated_pure_pursuit.clone(),
            period_s: 1.0 / params.rate_hz,
            costmap,
        }
    }

    /// The body speed and yaw rate for `pose`: Nav2's regulated pure pursuit.
    fn regulated_twist(&mut self, pose: Pose2) -> (f64, f64) {
        let p = &self.params;
        self.tracking.plan.update(pose);
        let speed_x = self.tracking.speed.vx;
        let lookahead = if p.use_velocity_scaled_lookahead_dist {
            (speed_x.abs() * p.lookahead_time).clamp(p.min_lookahead_dist, p.max_lookahead_dist)
        } else {
            p.lookahead_dist
        };
        let carrot = pose.local(lookahead_point(&self.tracking.plan.points, pose, lookahead));
        let mut curvature = curvature_to(carrot);
        let mut rotate_target = carrot;
        if p.use_fixed_curvature_lookahead {
            let fixed = pose.local(lookahead_point(
                &self.tracking.plan.points,
                pose,
                p.curvature_lookahead_dist,
            ));
            curvature = curvature_to(fixed);
            rotate_target = fixed;
        }
        let angle = rotate_target[1].atan2(rotate_target[0]);
        let (v, w) = if p.use_rotate_to_heading && angle.abs() > p.rotate_to_heading_min_angle {
            (0.0, self.rotation(angle))
        } else {
            let v = self.regulated_speed(curvature, pose);
            (v, v * curvature)
        };
        let carrot_dist = carrot[0].hypot(carrot[1]);
        if p.use_collision_detection && self.collision_imminent(pose, v, w, carrot_dist) {
            self.tracking.failure = Some("collision ahead");
            return (0.0, 0.0);
        }
        (v, w)
    }

    /// Nav2's rotate-to-heading: the yaw rate toward `angle`, within the acceleration limit of
    /// the measured rate and slow enough to stop at it.
    fn rotation(&self, angle: f64) -> f64 {
        let p = &self.params;
        let sign = if angle > 0.0 { 1.0 } else { -1.0 };
        let now = self.tracking.speed.wz;
        let step = p.max_angular_accel * self.period_s;
        let w = (sign * p.rotate_to_heading_angular_vel).clamp(now - step, now + step);
        let to_stop = (2.0 * p.max_angular_accel * angle.abs()).sqrt();
        if w.abs() > to_stop { sign * to_stop } else { w }
    }

    /// Nav2's `applyConstraints`: the curvature and cost regulations, the floor, the approach.
    fn regulated_speed(&self, curvature: f64, pose: Pose2) -> f64 {
        let p = &self.params;
        let raw = p.max_linear_vel;
        let mut curvature_vel = raw;
        if p.use_regulated_linear_velocity_scaling {
            let radius = (1.0 / curvature).abs();
            let min_radius = p.regulated_linear_scaling_min_radius;
            if radius < min_radius {
                curvature_vel = raw * (1.0 - (radius - min_radius).abs() / min_radius);
            }
        }
        let mut cost_vel = raw;
        let cost = self.costmap.cost_at(pose.position());
        if p.use_cost_regulated_linear_velocity_scaling
            && cost != NO_INFORMATION
            && cost != FREE_SPACE
        {
            let k = p.inflation_cost_scaling_factor;
            let inscribed = self.costmap.shape.inscribed_radius();
            let distance = (k * inscribed - f64::from(cost).ln()
                + f64::from(INSCRIBED_INFLATED_OBSTACLE).ln())
                / k;
            if distance < p.cost_scaling_dist {
                cost_vel = raw * (p.cost_scaling_gain * distance / p.cost_scaling_dist);
            }
        }
        let mut v = cost_vel
            .min(curvature_vel)
            .max(p.regulated_linear_scaling_min_speed);
        let remaining = self.tracking.plan.length();
        if remaining < p.approach_velocity_scaling_dist {
            let last = pose.local(self.tracking.plan.points[self.tracking.plan.points.len() - 1]);
            let scaling = last[0].hypot(last[1]) / p.approach_velocity_scaling_dist;
            let approach = (v * scaling).max(p.min_approach_linear_velocity);
            v = v.min(approach);
        }
        v.clamp(0.0, p.max_linear_vel)
    }

    /// Nav2's collision check: the footprint at the robot, then along the command's arc in
    /// steps of one costmap cell, up to the carrot's distance or the time limit.
    fn collision_imminent(&self, pose: Pose2, v: f64, w: f64, carrot_dist: f64) -> bool {
        let map = &self.costmap;
        let lethal = |x: f64, y: f64, yaw: f64| {
            map.footprint_cost_from(Pose2::new(x, y, yaw), pose) >= LETHAL_OBSTACLE
        };
        if lethal(pose.x, pose.y, pose.yaw) {
            return true;
        }
        let projection_time = if v.abs() < 0.01 && w.abs() > 0.01 {
            let radius = map.shape.circumscribed_radius();
            2.0 * ((map.resolution_m / 2.0) / radius).sin() / w.abs()
        } else if v.abs() >= 0.01 {
            map.resolution_m / v.abs()
        } else {
            return false;
        };
        let (mut x, mut y, mut yaw) = (pose.x, pose.y, pose.yaw);
        let mut i = 1;
        while f64::from(i) * projection_time
            < self.params.max_allowed_time_to_collision_up_to_carrot
        {
            i += 1;
            x += projection_time * v * yaw.cos();
            y += projection_time * v * yaw.sin();
            yaw += projection_time * w;
            if (x - pose.x).hypot(y - pose.y) > carrot_dist {
                break;
            }
            if lethal(x, y, yaw) {
                return true;
            }
        }
        false
    }
}

/// The curvature of the arc from the robot to a point in its frame (Nav2's).
fn curvature_to(p: Point) -> f64 {
    let d2 = p[0] * p[0] + p[1] * p[1];
    if d2 > 0.001 { 2.0 * p[1] / d2 } else { 0.0 }
}

/// Nav2's lookahead point: where the plan first leaves the circle of `distance` around the
/// robot (between the last pose inside and the first outside), else the plan's end.
fn lookahead_point(points: &[Point], pose: Pose2, distance: f64) -> Point {
    let centre = pose.position();
    let d = |p: Point| (p[0] - centre[0]).hypot(p[1] - centre[1]);
    let Some(k) = points.iter().position(|&p| d(p) >= distance) else {
        return points[points.len() - 1];
    };
    if k == 0 {
        return points[0];
    }
    let (a, b) = (points[k - 1], points[k]);
    // |a + t(b − a) − centre| = distance, the root in [0, 1].
    let (fx, fy) = (a[0] - centre[0], a[1] - centre[1]);
    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
    let qa = ex * ex + ey * ey;
    let qb = 2.0 * (fx * ex + fy * ey);
    let qc = fx * fx + fy * fy - distance * distance;
    let t = if qa > 0.0 {
        ((-qb + (qb * qb - 4.0 * qa * qc).max(0.0).sqrt()) / (2.0 * qa)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + t * ex, a[1] + t * ey]
}

impl Nav2Follower for RegulatedPurePursuit {
    const NAME: &'static str = "regulated_pure_pursuit";

    fn tracking(&self) -> &Nav2Tracking {
        &self.tracking
    }

    fn tracking_mut(&mut self) -> &mut Nav2Tracking {
        &mut self.tracking
    }

    fn twist(&mut self, pose: Pose2) -> (f64, f64) {
        self.regulated_twist(pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lookahead_point_lies_on_the_circle() {
        let points: Vec<Point> = (0..=20).map(|i| [i as f64 * 0.1, 0.0]).collect();
        let pose = Pose2 {
            x: 0.0,
            y: 0.3,
            yaw: 0.0,
        };
        let p = lookahead_point(&points, pose, 0.5);
        assert!((p[0] - 0.4).abs() < 1e-12 && p[1] == 0.0, "{p:?}");
        assert_eq!(lookahead_point(&points, pose, 5.0), [2.0, 0.0]);
        assert_eq!(curvature_to([0.4, -0.3]), 2.0 * -0.3 / 0.25);
    }
}
