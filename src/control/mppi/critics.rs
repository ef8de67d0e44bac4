//! MPPI's critics, by Nav2's names: each adds its cost to every sampled trajectory's, reading the
//! rollouts time-major (`[t * batch + b]`) and the pruned plan, both relative to the robot.

use super::CriticPath;
use crate::plan::Costmap2d;
use crate::plan::costmap2d::{INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION};
use crate::planar::Pose2;
use crate::scenario::{CostCriticParams, CriticParams, MppiParams, PathCriticParams};

/// Angle `to − from` wrapped into [−π, π).
#[inline]
pub(super) fn angular_distance(from: f32, to: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let d = (to - from + PI).rem_euclid(TAU) - PI;
    if d < -PI { d + TAU } else { d }
}

/// The rollouts as the critics read them.
pub(super) struct Rollout<'a> {
    pub(super) b: usize,
    pub(super) t: usize,
    pub(super) dt: f32,
    pub(super) vx: &'a [f32],
    pub(super) wz: &'a [f32],
    pub(super) x: &'a [f32],
    pub(super) y: &'a [f32],
    pub(super) yaw: &'a [f32],
}

impl Rollout<'_> {
    /// Each trajectory's sum of `f` over its steps of `data` (one of the rollout's arrays).
    fn sum_steps(&self, data: &[f32], f: impl Fn(f32) -> f32) -> Vec<f32> {
        let mut sums = vec![0.0f32; self.b];
        for t in 0..self.t {
            for (s, &v) in sums.iter_mut().zip(&data[t * self.b..(t + 1) * self.b]) {
                *s += f(v);
            }
        }
        sums
    }
}

/// Adds `weight · value` raised to `power` to each cost.
pub(super) fn add_weighted(costs: &mut [f32], values: &[f32], weight: f32, power: u32) {
    for (c, &v) in costs.iter_mut().zip(values) {
        let w = v * weight;
        *c += if power > 1 { w.powi(power as i32) } else { w };
    }
}

pub(super) fn constraint(p: &MppiParams, view: &Rollout, costs: &mut [f32]) {
    let c = &p.ConstraintCritic;
    if !c.enabled {
        return;
    }
    let (max, min) = (p.vx_max as f32, p.vx_min as f32);
    let sums = view.sum_steps(view.vx, |v| {
        ((v - max).max(0.0) + (min - v).max(0.0)) * view.dt
    });
    add_weighted(costs, &sums, c.cost_weight as f32, c.cost_power);
}

#[allow(clippy::too_many_arguments)]
pub(super) fn cost(
    c: &CostCriticParams,
    view: &Rollout,
    path: &CriticPath,
    map: &Costmap2d,
    pose: Pose2,
    circumscribed_cost: f32,
    costs: &mut [f32],
    scratch: &mut [f32],
) -> bool {
    if !c.enabled {
        return false;
    }
    let near_goal = path.length < c.near_goal_distance as f32;
    let step = c.trajectory_point_step.max(1) as usize;
    let strided = (view.t - 1) / step + 1;
    let repulsive = scratch;
    repulsive.fill(0.0);
    // A trajectory's cost becomes the collision cost at its first colliding point: NaN marks
    // one done.
    let (ox, oy) = (
        ((pose.x - map.origin_m[0]) / map.resolution_m) as f32,
        ((pose.y - map.origin_m[1]) / map.resolution_m) as f32,
    );
    let inverse_resolution = (1.0 / map.resolution_m) as f32;
    let (size_x, size_y) = (map.size_x as f32, map.size_y as f32);
    let near_collision = c.near_collision_cost as f32;
    let critical = c.critical_cost as f32;
    let collision = c.collision_cost as f32;
    let mut collided = vec![false; view.b];
    for t in (0..view.t).step_by(step) {
        let row = t * view.b..(t + 1) * view.b;
        for (b, (&x, &y)) in view.x[row.clone()]
            .iter()
            .zip(&view.y[row.clone()])
            .enumerate()
        {
            if collided[b] {
                continue;
            }
            let mx = x * inverse_resolution + ox;
            let my = y * inverse_resolution + oy;
            let pose_cost = if mx >= 0.0 && my >= 0.0 && mx < size_x && my < size_y {
                f32::from(map.costs[my as usize * map.size_x + mx as usize])
            } else {
                f32::from(NO_INFORMATION)
            };
            if pose_cost < 1.0 {
                continue;
            }
            let mut score_cost = pose_cost;
            if c.consider_footprint && (pose_cost >= circumscribed_cost || circumscribed_cost < 1.0)
            {
                let yaw = view.yaw[row.start + b];
                let at = Pose2::new(f64::from(x) + pose.x, f64::from(y) + pose.y, f64::from(yaw));
                score_cost = f32::from(map.footprint_cost_from(at, pose));
            }
            let hits = match score_cost as u8 {
                LETHAL_OBSTACLE | NO_INFORMATION => true,
                INSCRIBED_INFLATED_OBSTACLE => !c.consider_footprint,
                _ => false,
            };
            if hits {
                repulsive[b] = collision;
                collided[b] = true;
                continue;
            }
            if pose_cost >= near_collision {
                repulsive[b] += critical;
            } else if !near_goal {
                repulsive[b] += pose_cost;
            }
        }
    }
    let weight = c.cost_weight as f32 / 254.0 / strided as f32;
    add_weighted(costs, repulsive, weight, c.cost_power);
    collided.iter().all(|&c| c)
}

pub(super) fn goal(c: &CriticParams, view: &Rollout, path: &CriticPath, costs: &mut [f32]) {
    if !c.enabled || path.length > c.threshold_to_consider as f32 || path.x.is_empty() {
        return;
    }
    let (gx, gy) = (path.x[path.x.len() - 1], path.y[path.y.len() - 1]);
    let mut sums = vec![0.0f32; view.b];
    for t in 0..view.t {
        let row = t * view.b..(t + 1) * view.b;
        for ((s, &x), &y) in sums.iter_mut().zip(&view.x[row.clone()]).zip(&view.y[row]) {
            *s += (x - gx).hypot(y - gy);
        }
    }
    add_weighted(
        costs,
        &sums,
        c.cost_weight as f32 / view.t as f32,
        c.cost_power,
    );
}

pub(super) fn goal_angle(c: &CriticParams, view: &Rollout, path: &CriticPath, costs: &mut [f32]) {
    if !c.enabled || path.length > c.threshold_to_consider as f32 || path.yaw.is_empty() {
        return;
    }
    let goal_yaw = path.yaw[path.yaw.len() - 1];
    let sums = view.sum_steps(view.yaw, |yaw| angular_distance(goal_yaw, yaw).abs());
    add_weighted(
        costs,
        &sums,
        c.cost_weight as f32 / view.t as f32,
        c.cost_power,
    );
}

pub(super) fn prefer_forward(
    c: &CriticParams,
    view: &Rollout,
    path: &CriticPath,
    costs: &mut [f32],
) {
    if !c.enabled || path.length < c.threshold_to_consider as f32 {
        return;
    }
    let sums = view.sum_steps(view.vx, |v| (-v).max(0.0) * view.dt);
    add_weighted(costs, &sums, c.cost_weight as f32, c.cost_power);
}

pub(super) fn twirling(
    c: &CriticParams,
    view: &Rollout,
    path: &CriticPath,
    tolerance: f32,
    costs: &mut [f32],
) {
    if !c.enabled || path.length < tolerance {
        return;
    }
    let sums = view.sum_steps(view.wz, f32::abs);
    add_weighted(
        costs,
        &sums,
        c.cost_weight as f32 / view.t as f32,
        c.cost_power,
    );
}

/// Nav2's furthest path point any trajectory reaches: for each, the path point nearest its end
/// among those no further along the path than the trajectory is long.
pub(super) fn furthest_reached(view: &Rollout, path: &CriticPath) -> usize {
    let n = path.x.len();
    if n == 0 {
        return 0;
    }
    let mut lengths = vec![0.0f32; view.b];
    for t in 1..view.t {
        let (row, previous) = (t * view.b..(t + 1) * view.b, (t - 1) * view.b..t * view.b);
        let (x, y) = (&view.x[row.clone()], &view.y[row]);
        let (px, py) = (&view.x[previous.clone()], &view.y[previous]);
        for (i, l) in lengths.iter_mut().enumerate() {
            let (dx, dy) = (x[i] - px[i], y[i] - py[i]);
            *l += (dx * dx + dy * dy).sqrt();
        }
    }
    let last = (view.t - 1) * view.b..view.t * view.b;
    let (ex, ey) = (&view.x[last.clone()], &view.y[last]);
    let mut furthest = 0;
    for (b, &length) in lengths.iter().enumerate() {
        let reachable = path.along.partition_point(|&d| d < length).min(n - 1);
        let mut best = (f32::INFINITY, 0);
        for i in 0..=reachable {
            let (dx, dy) = (path.x[i] - ex[b], path.y[i] - ey[b]);
            let d = dx * dx + dy * dy;
            if d < best.0 {
                best = (d, i);
            }
        }
        furthest = furthest.max(best.1);
        if furthest == n - 1 {
            break;
        }
    }
    furthest
}

/// Nav2's `findClosestPathPt`: the path point whose arc length is nearest `distance`, searching
/// on from `from`.
pub(super) fn closest_path_point(along: &[f32], distance: f32, from: usize) -> usize {
    let mut previous = if from != 0 { along[from] } else { 0.0 };
    for (i, &d) in along.iter().enumerate().skip(from + 1) {
        if d > distance {
            return if distance - previous < d - distance {
                i - 1
            } else {
                i
            };
        }
        previous = d;
    }
    along.len() - 1
}

pub(super) fn path_align(
    c: &PathCriticParams,
    view: &Rollout,
    path: &CriticPath,
    furthest: usize,
    costs: &mut [f32],
) {
    if !c.enabled || path.length < c.threshold_to_consider as f32 {
        return;
    }
    let segments = furthest;
    if segments < c.offset_from_furthest as usize || segments == 0 {
        return;
    }
    let mut invalid = 0.0f32;
    for &valid in &path.valid[..segments] {
        if !valid {
            invalid += 1.0;
        }
        if invalid / segments as f32 > c.max_path_occupancy_ratio as f32 && invalid > 2.0 {
            return;
        }
    }
    let along = &path.along[..segments];
    let step = c.trajectory_point_step.max(1) as usize;
    let strided = (view.t - 1) / step + 1;
    let b = view.b;
    let mut travelled = vec![0.0f32; b];
    let mut point = vec![0usize; b];
    let mut summed = vec![0.0f32; b];
    let mut samples = vec![0u32; b];
    for p in 1..strided {
        let (t, tp) = (p * step, (p - 1) * step);
        for i in 0..b {
            let (x, y) = (view.x[t * b + i], view.y[t * b + i]);
            let (dx, dy) = (x - view.x[tp * b + i], y - view.y[tp * b + i]);
            travelled[i] += (dx * dx + dy * dy).sqrt();
            point[i] = closest_path_point(along, travelled[i], point[i]);
            if path.valid[point[i]] {
                let (ex, ey) = (path.x[point[i]] - x, path.y[point[i]] - y);
                samples[i] += 1;
                summed[i] += (ex * ex + ey * ey).sqrt();
            }
        }
    }
    let mean: Vec<f32> = summed
        .iter()
        .zip(&samples)
        .map(|(&s, &n)| if n > 0 { s / n as f32 } else { 0.0 })
        .collect();
    add_weighted(costs, &mean, c.cost_weight as f32, c.cost_power);
}

pub(super) fn path_follow(
    c: &PathCriticParams,
    view: &Rollout,
    path: &CriticPath,
    furthest: usize,
    costs: &mut [f32],
) {
    if !c.enabled || path.x.len() < 2 || path.length < c.threshold_to_consider as f32 {
        return;
    }
    let size = path.x.len() - 1;
    let mut index = (furthest + c.offset_from_furthest as usize).min(size);
    while index + 1 < size && !path.valid[index] {
        index += 1;
    }
    let (px, py) = (path.x[index], path.y[index]);
    let last = (view.t - 1) * view.b..view.t * view.b;
    let distances: Vec<f32> = view.x[last.clone()]
        .iter()
        .zip(&view.y[last])
        .map(|(&x, &y)| (x - px).hypot(y - py))
        .collect();
    add_weighted(costs, &distances, c.cost_weight as f32, c.cost_power);
}

pub(super) fn path_angle(
    c: &PathCriticParams,
    view: &Rollout,
    path: &CriticPath,
    furthest: usize,
    pose: Pose2,
    costs: &mut [f32],
) {
    if !c.enabled || path.length < c.threshold_to_consider as f32 || path.x.is_empty() {
        return;
    }
    let index = (furthest + c.offset_from_furthest as usize).min(path.x.len() - 1);
    let (gx, gy) = (path.x[index], path.y[index]);
    // The robot sits at the origin of the relative frame.
    let to_point = gy.atan2(gx);
    if angular_distance(to_point, pose.yaw as f32).abs() < c.max_angle_to_furthest as f32 {
        return;
    }
    let last = (view.t - 1) * view.b..view.t * view.b;
    let errors: Vec<f32> = view.x[last.clone()]
        .iter()
        .zip(&view.y[last.clone()])
        .zip(&view.yaw[last])
        .map(|((&x, &y), &yaw)| angular_distance(yaw, (gy - y).atan2(gx - x)).abs())
        .collect();
    add_weighted(costs, &errors, c.cost_weight as f32, c.cost_power);
}
