//! Nav2's MPPI (Model Predictive Path Integral) controller: each control cycle it samples
//! `batch_size` noisy copies of its control sequence (Gaussian noise on the forward speed and
//! the yaw rate), rolls each out `time_steps` × `model_dt` through the diff-drive motion model
//! with its acceleration limits, scores the trajectories with Nav2's critics, and moves the
//! sequence to the softmax-weighted average of the samples; the first command is driven and the
//! sequence shifts by one step. Keys: `[control.mppi]` and a table per critic, by Nav2's names.
//!
//! The samples are laid out time-major (`[t * batch + b]`) in `f32`, as Nav2's, relative to the
//! robot's position, so that every pass over them is a straight loop over the batch. The noise
//! comes from a seeded xoshiro256++ stream: the same scenario, the same run, to the bit.

use std::sync::Arc;

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::kinematics::{inverse, limit};
use super::local_plan::{LocalPlan, SpeedEstimate};
use super::{Arrival, TickFollower};
use crate::plan::Costmap2d;
use crate::plan::costmap2d::{
    INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION, inflation_cost,
};
use crate::planar::{Point, Pose2, WheelSpeeds};
use crate::scenario::{
    ControlParams, CostCriticParams, CriticParams, MppiParams, PathCriticParams,
};

/// The sampled trajectories of the last cycle, for drawing: `batch` rows of `steps` points in
/// the map frame, and the optimal one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MppiSamples {
    /// Points per trajectory.
    pub steps: usize,
    /// The first `n` sampled trajectories' points, row after row (map frame, m).
    pub sampled: Vec<[f32; 2]>,
    /// The optimal trajectory's points (map frame, m).
    pub optimal: Vec<[f32; 2]>,
}

/// One cycle's working arrays, time-major: `[t * batch + b]`.
#[derive(Debug, Clone)]
struct Rollouts {
    /// Noised controls.
    cvx: Vec<f32>,
    cwz: Vec<f32>,
    /// Velocities after the motion model's limits.
    vx: Vec<f32>,
    wz: Vec<f32>,
    /// Poses, relative to the robot's position.
    x: Vec<f32>,
    y: Vec<f32>,
    yaw: Vec<f32>,
    /// Each trajectory's cost.
    costs: Vec<f32>,
}

impl Rollouts {
    fn new(states: usize, batch: usize) -> Self {
        let v = || vec![0.0f32; states];
        Rollouts {
            cvx: v(),
            cwz: v(),
            vx: v(),
            wz: v(),
            x: v(),
            y: v(),
            yaw: v(),
            costs: vec![0.0; batch],
        }
    }
}

/// The pruned plan as the critics see it, relative to the robot.
#[derive(Debug, Clone, Default)]
struct CriticPath {
    x: Vec<f32>,
    y: Vec<f32>,
    yaw: Vec<f32>,
    /// Arc length at each point.
    along: Vec<f32>,
    /// Whether each point is clear of walls (Nav2's `path_pts_valid`).
    valid: Vec<bool>,
    /// The remaining path length (Nav2's `local_path_length`).
    length: f32,
}

/// Nav2's MPPI follower.
#[derive(Debug, Clone)]
pub struct Mppi {
    plan: LocalPlan,
    p: MppiParams,
    batch: usize,
    steps: usize,
    dt: f32,
    period_s: f32,
    shift: bool,
    tread_m: f64,
    v_max: f64,
    goal_tolerance_m: f64,
    costmap: Arc<Costmap2d>,
    circumscribed_cost: f32,
    arrival: Arrival,
    speed: SpeedEstimate,
    rng: Xoshiro256PlusPlus,
    sequence_vx: Vec<f32>,
    sequence_wz: Vec<f32>,
    history: [[f32; 2]; 4],
    last_command: [f32; 2],
    rollouts: Rollouts,
    path: CriticPath,
    cos: Vec<f32>,
    sin: Vec<f32>,
    scratch: Vec<f32>,
    keep_samples: usize,
    samples: MppiSamples,
    done: bool,
}

impl Mppi {
    /// A follower of `waypoints` seeing `costmap`, with `params.mppi`.
    pub fn new(waypoints: &[Point], params: &ControlParams, costmap: Arc<Costmap2d>) -> Self {
        let p = params.mppi.clone();
        let (batch, steps) = (p.batch_size as usize, p.time_steps as usize);
        let period_s = (1.0 / params.rate_hz) as f32;
        let circumscribed = costmap.shape.circumscribed_radius();
        let circumscribed_cost = inflation_cost(
            circumscribed,
            false,
            costmap.shape.inscribed_radius(),
            costmap.cost_scaling_factor,
        );
        Mppi {
            plan: LocalPlan::new(waypoints, costmap.resolution_m, params.prune_distance_m),
            batch,
            steps,
            dt: p.model_dt as f32,
            period_s,
            shift: (params.rate_hz.recip() - p.model_dt).abs() < 1e-6,
            tread_m: params.tread_m,
            v_max: params.v_max,
            goal_tolerance_m: params.goal_tolerance_m,
            circumscribed_cost: if circumscribed > 0.0 {
                f32::from(circumscribed_cost)
            } else {
                0.0
            },
            costmap,
            arrival: Arrival::new(params),
            speed: SpeedEstimate::default(),
            rng: Xoshiro256PlusPlus::seed_from_u64(p.seed),
            sequence_vx: vec![0.0; steps],
            sequence_wz: vec![0.0; steps],
            history: [[0.0; 2]; 4],
            last_command: [0.0; 2],
            rollouts: Rollouts::new(batch * steps, batch),
            path: CriticPath::default(),
            cos: vec![0.0; batch],
            sin: vec![0.0; batch],
            scratch: vec![0.0; batch],
            keep_samples: 0,
            samples: MppiSamples::default(),
            done: waypoints.len() < 2,
            p,
        }
    }

    /// One control cycle at `pose`: the body speed and yaw rate to command.
    pub fn cycle(&mut self, pose: Pose2) -> (f64, f64) {
        self.plan.update(pose);
        self.prepare_path(pose);
        // Nav2's `prepare`: the speed the rollouts start from, the last command within what the
        // measured speed can reach in one period.
        let (ax_min, ax_max, az) = (
            self.p.ax_min as f32,
            self.p.ax_max as f32,
            self.p.az_max as f32,
        );
        let (vx, wz) = (self.speed.vx as f32, self.speed.wz as f32);
        let start = [
            self.last_command[0].clamp(vx + self.period_s * ax_min, vx + self.period_s * ax_max),
            self.last_command[1].clamp(wz - self.period_s * az, wz + self.period_s * az),
        ];
        // Nav2's fallback: where every trajectory collides, start the sequence afresh and try
        // once more; failing again, stand still this cycle and start afresh the next.
        if self.optimize(pose, start) {
            self.reset();
            if self.optimize(pose, start) {
                self.reset();
                return (0.0, 0.0);
            }
        }
        let offset = usize::from(self.shift);
        let command = [self.sequence_vx[offset], self.sequence_wz[offset]];
        self.keep_optimal(pose);
        self.last_command = command;
        if self.shift {
            self.sequence_vx.rotate_left(1);
            self.sequence_wz.rotate_left(1);
            let n = self.steps;
            self.sequence_vx[n - 1] = self.sequence_vx[n - 2];
            self.sequence_wz[n - 1] = self.sequence_wz[n - 2];
        }
        (f64::from(command[0]), f64::from(command[1]))
    }

    fn reset(&mut self) {
        self.sequence_vx.fill(0.0);
        self.sequence_wz.fill(0.0);
        self.history = [[0.0; 2]; 4];
        self.last_command = [0.0; 2];
    }

    /// The pruned plan relative to the robot, with its arc lengths and clear points.
    fn prepare_path(&mut self, pose: Pose2) {
        let path = &mut self.path;
        path.x.clear();
        path.y.clear();
        path.yaw.clear();
        path.along.clear();
        path.valid.clear();
        let mut along = 0.0f32;
        for (i, (&p, &yaw)) in self.plan.points.iter().zip(&self.plan.yaws).enumerate() {
            let (x, y) = ((p[0] - pose.x) as f32, (p[1] - pose.y) as f32);
            if i > 0 {
                along += (x - path.x[i - 1]).hypot(y - path.y[i - 1]);
            }
            path.x.push(x);
            path.y.push(y);
            path.yaw.push(yaw as f32);
            path.along.push(along);
            let cost = self.costmap.cost_at(p);
            path.valid.push(
                cost != LETHAL_OBSTACLE
                    && cost != INSCRIBED_INFLATED_OBSTACLE
                    && cost != NO_INFORMATION,
            );
        }
        path.length = along;
    }

    /// The cycle's `iteration_count` iterations; true when every trajectory of the last collides.
    fn optimize(&mut self, pose: Pose2, start: [f32; 2]) -> bool {
        let mut failed = false;
        for _ in 0..self.p.iteration_count {
            failed = self.iterate(pose, start);
        }
        failed
    }

    /// One optimisation iteration; true when every trajectory collides.
    fn iterate(&mut self, pose: Pose2, start: [f32; 2]) -> bool {
        self.constrain_first(start);
        self.sample();
        self.roll_out(pose, start);
        let failed = self.score(pose);
        self.update_sequence(start);
        failed
    }

    /// Nav2's inter-iteration constraint: the sequence starts at the rollouts' starting speed.
    fn constrain_first(&mut self, start: [f32; 2]) {
        if self.shift {
            self.sequence_vx[0] = start[0];
            self.sequence_wz[0] = start[1];
        } else {
            let (dv_min, dv_max) = (
                self.period_s * self.p.ax_min as f32,
                self.period_s * self.p.ax_max as f32,
            );
            let dw = self.period_s * self.p.az_max as f32;
            self.sequence_vx[0] = clamp_by_accel(start[0], self.sequence_vx[0], dv_min, dv_max);
            self.sequence_wz[0] = clamp_by_accel(start[1], self.sequence_wz[0], -dw, dw);
        }
    }

    /// The noised controls: the sequence plus Gaussian noise of `vx_std` and `wz_std`.
    fn sample(&mut self) {
        let (sx, sw) = (self.p.vx_std as f32, self.p.wz_std as f32);
        let b = self.batch;
        let r = &mut self.rollouts;
        for t in 0..self.steps {
            let (cv, cw) = (self.sequence_vx[t], self.sequence_wz[t]);
            for v in &mut r.cvx[t * b..(t + 1) * b] {
                let n: f32 = StandardNormal.sample(&mut self.rng);
                *v = cv + sx * n;
            }
            for w in &mut r.cwz[t * b..(t + 1) * b] {
                let n: f32 = StandardNormal.sample(&mut self.rng);
                *w = cw + sw * n;
            }
        }
    }

    /// The motion model (acceleration limits from one step to the next) and the integration of
    /// the poses, relative to the robot's position.
    fn roll_out(&mut self, pose: Pose2, start: [f32; 2]) {
        let b = self.batch;
        let dt = self.dt;
        let (dv_min, dv_max) = (dt * self.p.ax_min as f32, dt * self.p.ax_max as f32);
        let dw = dt * self.p.az_max as f32;
        let r = &mut self.rollouts;
        r.vx[..b].fill(start[0]);
        r.wz[..b].fill(start[1]);
        for t in 1..self.steps {
            let (before, now) = r.vx.split_at_mut(t * b);
            let previous = &before[(t - 1) * b..];
            let controls = &r.cvx[(t - 1) * b..t * b];
            for ((v, &last), &c) in now[..b].iter_mut().zip(previous).zip(controls) {
                let (low, high) = if last > 0.0 {
                    (last + dv_min, last + dv_max)
                } else {
                    (last - dv_max, last - dv_min)
                };
                *v = c.max(low).min(high);
            }
            let (before, now) = r.wz.split_at_mut(t * b);
            let previous = &before[(t - 1) * b..];
            let controls = &r.cwz[(t - 1) * b..t * b];
            for ((w, &last), &c) in now[..b].iter_mut().zip(previous).zip(controls) {
                *w = c.max(last - dw).min(last + dw);
            }
        }
        // Integration: yaw_t = yaw_{t−1} + wz_t·dt; x_t = x_{t−1} + vx_t·cos(yaw_{t−1})·dt. The
        // cosines and sines turn step by step by wz_t·dt (a polynomial, exact in f32 while the
        // step stays within ±0.6 rad; beyond it, the functions themselves).
        let yaw0 = pose.yaw as f32;
        self.cos.fill(yaw0.cos());
        self.sin.fill(yaw0.sin());
        // |wz_t| ≤ |wz_0| + t·dw, so every step turns by at most this.
        let largest_turn = (start[1].abs() + (self.steps - 1) as f32 * dw) * dt;
        let polynomial = largest_turn <= 0.6;
        for t in 0..self.steps {
            let row = t * b..(t + 1) * b;
            let (vx, wz) = (&r.vx[row.clone()], &r.wz[row.clone()]);
            let (cos, sin) = (&self.cos[..b], &self.sin[..b]);
            if t == 0 {
                for ((((x, y), yaw), &v), &w) in r.x[..b]
                    .iter_mut()
                    .zip(&mut r.y[..b])
                    .zip(&mut r.yaw[..b])
                    .zip(vx)
                    .zip(wz)
                {
                    *x = v * cos[0] * dt;
                    *y = v * sin[0] * dt;
                    *yaw = yaw0 + w * dt;
                }
            } else {
                let previous = (t - 1) * b..t * b;
                for (now, before) in [(&mut r.x, cos), (&mut r.y, sin)] {
                    let (done, ahead) = now.split_at_mut(t * b);
                    let last = &done[previous.clone()];
                    for (((p, &l), &v), &c) in ahead[..b].iter_mut().zip(last).zip(vx).zip(before) {
                        *p = l + v * c * dt;
                    }
                }
                let (done, ahead) = r.yaw.split_at_mut(t * b);
                for ((p, &l), &w) in ahead[..b].iter_mut().zip(&done[previous]).zip(wz) {
                    *p = l + w * dt;
                }
            }
            if polynomial {
                for ((c, s), &w) in self.cos.iter_mut().zip(self.sin.iter_mut()).zip(wz) {
                    let (sd, cd) = small_sin_cos(w * dt);
                    let (c0, s0) = (*c, *s);
                    *c = c0 * cd - s0 * sd;
                    *s = s0 * cd + c0 * sd;
                }
            } else {
                for ((c, s), &yaw) in self
                    .cos
                    .iter_mut()
                    .zip(self.sin.iter_mut())
                    .zip(&r.yaw[row])
                {
                    (*s, *c) = yaw.sin_cos();
                }
            }
        }
    }

    /// Every critic's cost added to each trajectory's; true when every trajectory collides.
    fn score(&mut self, pose: Pose2) -> bool {
        let r = &mut self.rollouts;
        r.costs.fill(0.0);
        let view = Rollout {
            b: self.batch,
            t: self.steps,
            dt: self.dt,
            vx: &r.vx,
            wz: &r.wz,
            x: &r.x,
            y: &r.y,
            yaw: &r.yaw,
        };
        let path = &self.path;
        let mut furthest = None;
        let mut failed = false;
        for name in &self.p.critics {
            let costs = &mut r.costs;
            match name.as_str() {
                "ConstraintCritic" => constraint(&self.p, &view, costs),
                "CostCritic" => {
                    failed = cost(
                        &self.p.CostCritic,
                        &view,
                        path,
                        &self.costmap,
                        pose,
                        self.circumscribed_cost,
                        costs,
                        &mut self.scratch,
                    )
                }
                "GoalCritic" => goal(&self.p.GoalCritic, &view, path, costs),
                "GoalAngleCritic" => goal_angle(&self.p.GoalAngleCritic, &view, path, costs),
                "PathAlignCritic" => {
                    let f = *furthest.get_or_insert_with(|| furthest_reached(&view, path));
                    path_align(&self.p.PathAlignCritic, &view, path, f, costs);
                }
                "PathFollowCritic" => {
                    let f = *furthest.get_or_insert_with(|| furthest_reached(&view, path));
                    path_follow(&self.p.PathFollowCritic, &view, path, f, costs);
                }
                "PathAngleCritic" => {
                    let f = *furthest.get_or_insert_with(|| furthest_reached(&view, path));
                    path_angle(&self.p.PathAngleCritic, &view, path, f, pose, costs);
                }
                "PreferForwardCritic" => {
                    prefer_forward(&self.p.PreferForwardCritic, &view, path, costs)
                }
                "TwirlingCritic" => twirling(
                    &self.p.TwirlingCritic,
                    &view,
                    path,
                    self.goal_tolerance_m as f32,
                    costs,
                ),
                _ => {}
            }
        }
        failed
    }

    /// Nav2's `updateControlSequence`: the control cost, the softmax weights, the weighted mean
    /// of the samples, the Savitzky–Golay smoothing and the limits.
    fn update_sequence(&mut self, start: [f32; 2]) {
        let b = self.batch;
        let r = &mut self.rollouts;
        let gamma = self.p.gamma as f32;
        for (sequence, controls, std) in [
            (&self.sequence_vx, &r.cvx, self.p.vx_std as f32),
            (&self.sequence_wz, &r.cwz, self.p.wz_std as f32),
        ] {
            if std <= 0.0 {
                continue;
            }
            let g = gamma / (std * std);
            for (t, &u) in sequence.iter().enumerate() {
                let gu = g * u;
                for (c, &v) in r.costs.iter_mut().zip(&controls[t * b..(t + 1) * b]) {
                    *c += gu * (v - u);
                }
            }
        }
        let min = r.costs.iter().copied().fold(f32::INFINITY, f32::min);
        let inverse_temperature = 1.0 / self.p.temperature as f32;
        let mut sum = 0.0f32;
        for c in r.costs.iter_mut() {
            *c = (-inverse_temperature * (*c - min)).exp();
            sum += *c;
        }
        for c in r.costs.iter_mut() {
            *c /= sum;
        }
        for t in 0..self.steps {
            let weights = &r.costs;
            let row = t * b..(t + 1) * b;
            self.sequence_vx[t] = dot(weights, &r.cvx[row.clone()]);
            self.sequence_wz[t] = dot(weights, &r.cwz[row]);
        }
        self.smooth();
        self.constrain_sequence(start);
    }

    /// Nav2's Savitzky–Golay filter over the sequence, with the last four commands before it.
    fn smooth(&mut self) {
        let n = self.steps - 1;
        if n < 20 {
            return;
        }
        let filter: [f32; 9] = if self.p.sgf_order == 1 {
            [1.0 / 9.0; 9]
        } else {
            [-21.0, 14.0, 39.0, 54.0, 59.0, 54.0, 39.0, 14.0, -21.0].map(|c| c / 231.0)
        };
        for (axis, sequence) in [&mut self.sequence_vx, &mut self.sequence_wz]
            .into_iter()
            .enumerate()
        {
            let initial = sequence.clone();
            let mut window = [
                self.history[0][axis],
                self.history[1][axis],
                self.history[2][axis],
                self.history[3][axis],
                initial[0],
                initial[1],
                initial[2],
                initial[3],
                initial[4],
            ];
            for idx in 0..n {
                sequence[idx] = window.iter().zip(&filter).map(|(a, f)| a * f).sum();
                window.rotate_left(1);
                window[8] = initial[(idx + 5).min(n)];
            }
        }
        let offset = usize::from(self.shift);
        self.history.rotate_left(1);
        self.history[3] = [self.sequence_vx[offset], self.sequence_wz[offset]];
    }

    /// Nav2's `applyControlSequenceConstraints`: speed limits and, step to step, acceleration
    /// limits from the starting speed.
    fn constrain_sequence(&mut self, start: [f32; 2]) {
        let p = &self.p;
        let (mut vx_last, mut wz_last) = (start[0], start[1]);
        if self.shift {
            self.sequence_vx[0] = vx_last;
            self.sequence_wz[0] = wz_last;
        }
        let mut dt = self.period_s;
        for i in 0..self.steps {
            if i == 1 {
                dt = self.dt;
            }
            let (dv_min, dv_max, dw) = (
                dt * p.ax_min as f32,
                dt * p.ax_max as f32,
                dt * p.az_max as f32,
            );
            let vx = self.sequence_vx[i].clamp(p.vx_min as f32, p.vx_max as f32);
            let vx = clamp_by_accel(vx_last, vx, dv_min, dv_max);
            self.sequence_vx[i] = vx;
            vx_last = vx;
            let wz = self.sequence_wz[i].clamp(-p.wz_max as f32, p.wz_max as f32);
            let wz = clamp_by_accel(wz_last, wz, -dw, dw);
            self.sequence_wz[i] = wz;
            wz_last = wz;
        }
    }

    /// Keeps the trajectories to draw: the first sampled ones and the optimal.
    fn keep_optimal(&mut self, pose: Pose2) {
        if self.keep_samples == 0 {
            return;
        }
        let (b, t) = (self.batch, self.steps);
        let (x0, y0) = (pose.x as f32, pose.y as f32);
        let r = &self.rollouts;
        self.samples.steps = t;
        self.samples.sampled.clear();
        for row in 0..self.keep_samples {
            for step in 0..t {
                let i = step * b + row;
                self.samples.sampled.push([r.x[i] + x0, r.y[i] + y0]);
            }
        }
        self.samples.optimal.clear();
        let (mut x, mut y, mut yaw) = (0.0f32, 0.0f32, pose.yaw as f32);
        for step in 0..t {
            let (vx, wz) = (self.sequence_vx[step], self.sequence_wz[step]);
            x += vx * yaw.cos() * self.dt;
            y += vx * yaw.sin() * self.dt;
            yaw += wz * self.dt;
            self.samples.optimal.push([x + x0, y + y0]);
        }
    }
}

/// Nav2's `clampVelocityByAccel`.
fn clamp_by_accel(last: f32, current: f32, min_delta: f32, max_delta: f32) -> f32 {
    if last >= 0.0 {
        current.max(last + min_delta).min(last + max_delta)
    } else {
        current.max(last - max_delta).min(last - min_delta)
    }
}

/// sin and cos of a small angle (|a| ≤ 0.6): Taylor series to the 13th power, exact in f32.
#[inline]
fn small_sin_cos(a: f32) -> (f32, f32) {
    let a2 = a * a;
    let sin = a
        * (1.0
            + a2 * (-1.0 / 6.0
                + a2 * (1.0 / 120.0
                    + a2 * (-1.0 / 5040.0 + a2 * (1.0 / 362_880.0 - a2 * (1.0 / 39_916_800.0))))));
    let cos = 1.0
        + a2 * (-0.5
            + a2 * (1.0 / 24.0
                + a2 * (-1.0 / 720.0
                    + a2 * (1.0 / 40_320.0
                        + a2 * (-1.0 / 3_628_800.0 + a2 * (1.0 / 479_001_600.0))))));
    (sin, cos)
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    // Eight partial sums: vectorised, and the same order on every run.
    let mut partial = [0.0f32; 8];
    let chunks = a.len() / 8 * 8;
    for (ca, cb) in a[..chunks].chunks_exact(8).zip(b[..chunks].chunks_exact(8)) {
        for k in 0..8 {
            partial[k] += ca[k] * cb[k];
        }
    }
    let tail: f32 = a[chunks..]
        .iter()
        .zip(&b[chunks..])
        .map(|(x, y)| x * y)
        .sum();
    partial.iter().sum::<f32>() + tail
}

/// Angle `to − from` wrapped into [−π, π).
#[inline]
fn angular_distance(from: f32, to: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let d = (to - from + PI).rem_euclid(TAU) - PI;
    if d < -PI { d + TAU } else { d }
}

/// The rollouts as the critics read them.
struct Rollout<'a> {
    b: usize,
    t: usize,
    dt: f32,
    vx: &'a [f32],
    wz: &'a [f32],
    x: &'a [f32],
    y: &'a [f32],
    yaw: &'a [f32],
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
fn add_weighted(costs: &mut [f32], values: &[f32], weight: f32, power: u32) {
    for (c, &v) in costs.iter_mut().zip(values) {
        let w = v * weight;
        *c += if power > 1 { w.powi(power as i32) } else { w };
    }
}

fn constraint(p: &MppiParams, view: &Rollout, costs: &mut [f32]) {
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
fn cost(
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
                score_cost = f32::from(map.footprint_cost(
                    f64::from(x) + pose.x,
                    f64::from(y) + pose.y,
                    f64::from(yaw),
                ));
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

fn goal(c: &CriticParams, view: &Rollout, path: &CriticPath, costs: &mut [f32]) {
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

fn goal_angle(c: &CriticParams, view: &Rollout, path: &CriticPath, costs: &mut [f32]) {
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

fn prefer_forward(c: &CriticParams, view: &Rollout, path: &CriticPath, costs: &mut [f32]) {
    if !c.enabled || path.length < c.threshold_to_consider as f32 {
        return;
    }
    let sums = view.sum_steps(view.vx, |v| (-v).max(0.0) * view.dt);
    add_weighted(costs, &sums, c.cost_weight as f32, c.cost_power);
}

fn twirling(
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
fn furthest_reached(view: &Rollout, path: &CriticPath) -> usize {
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
fn closest_path_point(along: &[f32], distance: f32, from: usize) -> usize {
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

fn path_align(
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

fn path_follow(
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

fn path_angle(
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

impl TickFollower for Mppi {
    const NAME: &'static str = "mppi";

    fn observe(&mut self, t_s: f64, pose: Pose2) {
        self.speed.update(t_s, pose);
    }

    fn wheels(&mut self, pose: Pose2) -> WheelSpeeds {
        if self.arrival.reached(pose.distance_to(self.plan.goal())) {
            self.done = true;
            return WheelSpeeds::STOP;
        }
        let (v, w) = self.cycle(pose);
        limit(inverse(v, w, self.tread_m), self.v_max)
    }

    fn finished(&self) -> bool {
        self.done
    }

    fn heading_for(&self) -> usize {
        self.plan.segment() + 1
    }

    fn arrival(&mut self) -> &mut Arrival {
        &mut self.arrival
    }

    fn keep_samples(&mut self, n: usize) {
        self.keep_samples = n.min(self.batch);
    }

    fn samples(&self) -> Option<&MppiSamples> {
        (self.keep_samples > 0 && !self.samples.optimal.is_empty()).then_some(&self.samples)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_angle_series_matches_the_functions() {
        for i in -600..=600 {
            let a = i as f32 / 1000.0;
            let (s, c) = small_sin_cos(a);
            assert!(
                (s - a.sin()).abs() < 2e-7 && (c - a.cos()).abs() < 2e-7,
                "{a}"
            );
        }
        assert!((angular_distance(3.0, -3.0) - (std::f32::consts::TAU - 6.0)).abs() < 1e-6);
        assert_eq!(closest_path_point(&[0.0, 1.0, 2.0, 3.0], 1.4, 0), 1);
        assert_eq!(closest_path_point(&[0.0, 1.0, 2.0, 3.0], 1.6, 0), 2);
        assert_eq!(closest_path_point(&[0.0, 1.0, 2.0, 3.0], 9.0, 0), 3);
        assert_eq!(clamp_by_accel(0.5, 2.0, -0.15, 0.15), 0.65);
        assert_eq!(clamp_by_accel(-0.5, -2.0, -0.15, 0.15), -0.65);
    }
}
