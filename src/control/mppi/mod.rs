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

mod critics;

use critics::{
    Rollout, constraint, cost, furthest_reached, goal, goal_angle, path_align, path_angle,
    path_follow, prefer_forward, twirling,
};

use super::local_plan::{Nav2Follower, Nav2Tracking};
use crate::plan::Costmap2d;
use crate::plan::costmap2d::{
    INSCRIBED_INFLATED_OBSTACLE, LETHAL_OBSTACLE, NO_INFORMATION, inflation_cost,
};
use crate::planar::{Point, Pose2};
use crate::scenario::{ControlParams, MppiParams};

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
    tracking: Nav2Tracking,
    p: MppiParams,
    batch: usize,
    steps: usize,
    dt: f32,
    period_s: f32,
    shift: bool,
    goal_tolerance_m: f64,
    costmap: Arc<Costmap2d>,
    circumscribed_cost: f32,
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
            tracking: Nav2Tracking::new(waypoints, params, costmap.resolution_m),
            batch,
            steps,
            dt: p.model_dt as f32,
            period_s,
            shift: (params.rate_hz.recip() - p.model_dt).abs() < 1e-6,
            goal_tolerance_m: params.goal_tolerance_m,
            circumscribed_cost: if circumscribed > 0.0 {
                f32::from(circumscribed_cost)
            } else {
                0.0
            },
            costmap,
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
            p,
        }
    }

    /// One control cycle at `pose`: the body speed and yaw rate to command.
    pub fn cycle(&mut self, pose: Pose2) -> (f64, f64) {
        self.tracking.plan.update(pose);
        self.prepare_path(pose);
        // Nav2's `prepare`: the speed the rollouts start from, the last command within what the
        // measured speed can reach in one period.
        let (ax_min, ax_max, az) = (
            self.p.ax_min as f32,
            self.p.ax_max as f32,
            self.p.az_max as f32,
        );
        let (vx, wz) = (self.tracking.speed.vx as f32, self.tracking.speed.wz as f32);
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
                self.tracking.failure = Some("no valid trajectory");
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
        for (i, (&p, &yaw)) in self
            .tracking
            .plan
            .points
            .iter()
            .zip(&self.tracking.plan.yaws)
            .enumerate()
        {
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

impl Nav2Follower for Mppi {
    const NAME: &'static str = "mppi";

    fn tracking(&self) -> &Nav2Tracking {
        &self.tracking
    }

    fn tracking_mut(&mut self) -> &mut Nav2Tracking {
        &mut self.tracking
    }

    fn twist(&mut self, pose: Pose2) -> (f64, f64) {
        self.cycle(pose)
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
    use super::critics::{angular_distance, closest_path_point};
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
