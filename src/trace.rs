//! What a run produced: the one record every consumer (reports, figures, renderer) reads, and
//! the metrics computed from it.

use std::fmt::Write as _;

use serde::Serialize;

use crate::control::{MppiSamples, Navigation, RECOVERY_KINDS, RecoveryEvent, SegmentKind};
use crate::plan::{Footprint, Plan};
pub use crate::planar::LinkPose;
use crate::planar::{Pose2, WheelSpeeds, wrap};
pub use crate::scenario::Mode;
use crate::scenario::{ControlParams, Scenario};

/// The robot at one instant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Time since the run started (s).
    pub t_s: f64,
    /// The true pose.
    pub pose: Pose2,
    /// Wheel speeds commanded from this instant on.
    pub wheels: WheelSpeeds,
    /// Wall-contact steps so far (the robot's own steps: see [`crate::sim::Contact`]).
    pub contact_steps: usize,
    /// Seconds in wall contact so far.
    pub contact_s: f64,
    /// The pose the controller was given, where it was not the truth.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate: Option<Pose2>,
    /// A pose fix that arrived at this sample (fixes and fused sensing).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fix: Option<Pose2>,
    /// World pose of every link, for drawing (empty for robots without a model).
    #[serde(skip)]
    pub links: Vec<LinkPose>,
}

/// The end of one open-loop segment, like the reference printout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentEnd {
    /// The segment's index in the plan.
    pub index: usize,
    /// A turn or a straight.
    pub kind: SegmentKind,
    /// Commanded duration (s).
    pub commanded_s: f64,
    /// When it ended (s).
    pub t_s: f64,
    /// The pose it ended at.
    pub pose: Pose2,
    /// Wall-contact steps during it.
    pub contact_steps: usize,
}

/// The figures a run is judged by.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Metrics {
    /// Whether the goal was truly reached.
    pub reached: bool,
    /// Simulated time (s).
    pub time_s: f64,
    /// Control ticks.
    pub control_steps: usize,
    /// Distance from the goal at the end (m).
    pub goal_error_m: f64,
    /// Largest distance from the planned path (m).
    pub max_deviation_m: f64,
    /// The robot's own steps in contact with a wall (physics steps for the Husky, control ticks for the ideal robot).
    pub wall_contact_steps: usize,
    /// Seconds in wall contact, measured the same way for every robot.
    pub wall_contact_s: f64,
    /// The pose at the end.
    pub final_pose: Pose2,
    /// The final heading (degrees, in [-180, 180)).
    pub final_yaw_deg: f64,
    /// How far the final heading is from `control.goal_heading_deg` (degrees); null when no
    /// goal heading was asked for.
    pub goal_heading_error_deg: Option<f64>,
    /// Closed-loop runs: whether the follower believed it reached the goal.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub believed_reached: Option<bool>,
    /// Closed-loop runs: distance from the believed final position to the goal (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub believed_goal_error_m: Option<f64>,
    /// The pose the controller was given against the truth, over every sample: root mean
    /// square and largest position error (m), largest heading error (degrees). 0 on the truth.
    pub estimate_error_rms_m: f64,
    /// Largest error of the pose the follower was given (m).
    pub estimate_error_max_m: f64,
    /// Largest heading error of the pose the follower was given (degrees).
    pub estimate_yaw_error_max_deg: f64,
    /// Root mean square heading error of the pose the follower was given (degrees).
    pub estimate_yaw_error_rms_deg: f64,
    /// A particle filter's runs (AMCL): when its convergence flag was first set (s), null if
    /// it never was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate_converged_s: Option<Option<f64>>,
    /// A particle filter's runs: its particle count at the first estimate, the fewest, the
    /// most and at the end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particles: Option<ParticleCounts>,
    /// Yaw change over the first in-place turn (degrees), where the run had one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_turn_deg: Option<f64>,
    /// Seconds the robot's footprint box overlaps a wall cell, sampled at the physics step along
    /// the trace's poses: the one contact measure that simulated and logged runs share.
    pub footprint_contact_s: f64,
    /// Logged runs: how many gaps (no pose for longer than the run's `log_gap_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log_gaps: Option<usize>,
    /// Logged runs: the longest time between two poses (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log_longest_gap_s: Option<f64>,
}

/// One run: every sample at control rate (and at open-loop segment ends), plus its metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// The robot's name.
    pub robot: String,
    /// How it was driven.
    pub mode: Mode,
    /// The controller that drove it ("open_loop", "heading").
    pub controller: String,
    /// Where its pose came from ("truth", "odometry").
    pub sensing: String,
    /// Whether the controller said it was done (at the goal, or its plan played out).
    pub finished: bool,
    /// Names of the links in each sample's `links`.
    #[serde(skip)]
    pub link_names: Vec<String>,
    /// A sample per control tick.
    pub samples: Vec<Sample>,
    /// Open loop: where each segment ended.
    pub segment_ends: Vec<SegmentEnd>,
    /// Logged runs: the samples that start a stretch after a gap (drawn as a break).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub breaks: Vec<usize>,
    /// What the run measured.
    pub metrics: Metrics,
    /// The planner its path came from (`astar`, `navfn`; `log` for a logged run).
    pub planner: String,
    /// What the navigator above the follower did (nothing, where none ran).
    pub navigation: Navigation,
    /// What a sampling follower (MPPI) considered at each control tick, where the scenario asks
    /// to draw it (`render.mppi_samples`): not in the CSV.
    #[serde(skip)]
    pub predictions: Vec<Prediction>,
    /// What the particle filter that gave the run its poses did, where one did (AMCL).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub filter: Option<FilterRecord>,
}

/// What a particle filter (AMCL) did over a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct FilterRecord {
    /// Its particle count, from each time it changed on: (t_s, particles).
    pub particles: Vec<(f64, usize)>,
    /// When its convergence flag was first set (s), if it ever was.
    pub converged_s: Option<f64>,
    /// The scans its scanner took: when, and each one's number (which draws its noise).
    #[serde(skip)]
    pub scans: Vec<(f64, u64)>,
    /// Each update: when, the estimate, and the set's covariance (x–x, x–y, y–y in m², the
    /// heading's in rad²).
    #[serde(skip)]
    pub updates: Vec<(f64, Pose2, [f64; 4])>,
    /// The particles' positions after each update, for drawing (not in a trace file).
    #[serde(skip)]
    pub clouds: Vec<(f64, Vec<[f32; 2]>)>,
}

impl FilterRecord {
    /// Notes the filter's state at `t_s`: its particles, its convergence flag, the scan its
    /// scanner took and the update it made, if any.
    pub fn note(
        &mut self,
        t_s: f64,
        (particles, converged): (usize, bool),
        scan: Option<u64>,
        update: Option<(Pose2, [f64; 4])>,
    ) {
        if let Some(k) = scan {
            self.scans.push((t_s, k));
        }
        if let Some((pose, covariance)) = update {
            self.updates.push((t_s, pose, covariance));
        }
        if self.particles.last().is_none_or(|&(_, n)| n != particles) {
            self.particles.push((t_s, particles));
        }
        if converged && self.converged_s.is_none() {
            self.converged_s = Some(t_s);
        }
    }

    /// The particle cloud of the last update at or before `t_s`.
    pub fn cloud_at(&self, t_s: f64) -> Option<&[[f32; 2]]> {
        last_at(&self.clouds, t_s).map(|(_, cloud)| cloud.as_slice())
    }

    /// The number of the last scan taken at or before `t_s`, and when it was taken.
    pub fn scan_at(&self, t_s: f64) -> Option<(f64, u64)> {
        last_at(&self.scans, t_s).copied()
    }

    /// The particle count in force at `t_s` (the first one before any change).
    pub fn particles_at(&self, t_s: f64) -> Option<usize> {
        last_at(&self.particles, t_s)
            .or(self.particles.first())
            .map(|&(_, n)| n)
    }

    /// The counts at the first estimate, the fewest, the most, and at the end.
    pub fn counts(&self) -> Option<ParticleCounts> {
        let (first, last) = (self.particles.first()?.1, self.particles.last()?.1);
        let counts = self.particles.iter().map(|&(_, n)| n);
        Some(ParticleCounts {
            first,
            min: counts.clone().min().unwrap_or(first),
            max: counts.max().unwrap_or(first),
            last,
        })
    }
}

/// Of entries in time order, each `(when, what)`, the last at or before `t_s`.
fn last_at<T>(entries: &[(f64, T)], t_s: f64) -> Option<&(f64, T)> {
    let i = entries.partition_point(|(t, _)| *t <= t_s);
    i.checked_sub(1).map(|i| &entries[i])
}

/// A particle filter's particle counts over a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ParticleCounts {
    /// At its first estimate.
    pub first: usize,
    /// The fewest it had.
    pub min: usize,
    /// The most it had.
    pub max: usize,
    /// At the end of the run.
    pub last: usize,
}

/// Some of the trajectories a sampling follower rolled out at one control tick, and its optimal
/// one.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The tick (s).
    pub t_s: f64,
    /// The trajectories.
    pub samples: MppiSamples,
}

/// The JSON report of a run: robot, mode and the metrics, flat.
#[derive(Debug, Serialize)]
pub struct Report<'a> {
    /// The robot's name.
    pub robot: &'a str,
    /// How it was driven.
    pub mode: Mode,
    /// The controller that drove it: the follower (`heading`, `mppi`, …) or `open_loop`.
    pub follower: &'a str,
    /// What the run measured.
    #[serde(flatten)]
    pub metrics: &'a Metrics,
    /// The planner its path came from.
    pub planner: &'a str,
    /// The navigator's recoveries (`{"t_s", "kind"}`), in time order.
    pub recoveries: &'a [RecoveryEvent],
    /// Where the navigator gave up: why.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub navigation_failure: Option<&'a str>,
}

impl Metrics {
    /// The metrics of `trace` on `plan`, from the samples alone, so a saved trace gives the same
    /// numbers. The control rate counts the periods; the goal tolerance judges open-loop and
    /// estimated-pose runs by where they truly ended.
    pub fn from_trace(trace: &Trace, plan: &Plan, control: &ControlParams) -> Metrics {
        let (control_rate_hz, goal_tolerance_m) = (control.rate_hz, control.goal_tolerance_m);
        let Some(last) = trace.samples.last() else {
            return Metrics::default();
        };
        let goal = plan.goal();
        let goal_error_m = last.pose.distance_to(goal);
        let truly_there = goal_error_m < goal_tolerance_m;
        let believed = last.estimate.unwrap_or(last.pose);
        let (reached, believed_reached, believed_goal_error_m) = match (trace.mode, last.estimate) {
            (Mode::Open | Mode::Log, _) => (truly_there, None, None),
            (_, Some(_)) => (
                truly_there,
                Some(trace.finished),
                Some(believed.distance_to(goal)),
            ),
            (_, None) => (
                trace.finished,
                Some(trace.finished),
                Some(believed.distance_to(goal)),
            ),
        };
        let (mut square_sum, mut largest, mut largest_yaw) = (0.0, 0.0_f64, 0.0_f64);
        let mut yaw_square_sum = 0.0;
        for sample in &trace.samples {
            let estimate = sample.estimate.unwrap_or(sample.pose);
            let error = estimate.distance_to(sample.pose.position());
            square_sum += error * error;
            largest = largest.max(error);
            let yaw_error = wrap(estimate.yaw - sample.pose.yaw).abs();
            yaw_square_sum += yaw_error * yaw_error;
            largest_yaw = largest_yaw.max(yaw_error);
        }
        let samples = trace.samples.len() as f64;
        Metrics {
            reached,
            time_s: last.t_s,
            control_steps: (last.t_s * control_rate_hz).round() as usize,
            goal_error_m,
            max_deviation_m: trace
                .samples
                .iter()
                .map(|s| plan.deviation(s.pose.position()))
                .fold(0.0, f64::max),
            wall_contact_steps: last.contact_steps,
            wall_contact_s: last.contact_s,
            final_pose: last.pose,
            final_yaw_deg: last.pose.yaw.to_degrees(),
            goal_heading_error_deg: control
                .goal_heading_deg
                .map(|goal| wrap(goal.to_radians() - last.pose.yaw).to_degrees()),
            believed_reached,
            believed_goal_error_m,
            estimate_error_rms_m: (square_sum / samples).sqrt(),
            estimate_error_max_m: largest,
            estimate_yaw_error_max_deg: largest_yaw.to_degrees(),
            estimate_yaw_error_rms_deg: (yaw_square_sum / samples).sqrt().to_degrees(),
            estimate_converged_s: trace.filter.as_ref().map(|f| f.converged_s),
            particles: trace.filter.as_ref().and_then(FilterRecord::counts),
            first_turn_deg: trace.first_turn_deg(),
            footprint_contact_s: 0.0,
            log_gaps: (trace.mode == Mode::Log).then_some(trace.breaks.len()),
            log_longest_gap_s: (trace.mode == Mode::Log).then(|| {
                trace
                    .samples
                    .windows(2)
                    .map(|w| w[1].t_s - w[0].t_s)
                    .fold(0.0, f64::max)
            }),
        }
    }
}

/// Wall contact of a footprint along a trace's poses: for each sample, the physics steps (of
/// `step_s`) and seconds so far whose end the footprint overlaps a wall, poses interpolated
/// between samples. A gap (a sample in `breaks`) counts nothing: there is no pose in it.
pub fn footprint_contact(
    samples: &[Sample],
    breaks: &[usize],
    footprint: &Footprint,
    step_s: f64,
) -> Vec<(usize, f64)> {
    let mut totals = Vec::with_capacity(samples.len());
    let (mut steps, mut seconds) = (0usize, 0.0);
    for (i, sample) in samples.iter().enumerate() {
        if i > 0 && breaks.binary_search(&i).is_err() {
            let before = &samples[i - 1];
            let dt = sample.t_s - before.t_s;
            let pieces = ((dt / step_s) - 1e-9).ceil().max(1.0) as usize;
            let piece_s = dt / pieces as f64;
            let touching = (1..=pieces)
                .filter(|&k| {
                    footprint.touches_wall(before.pose.lerp(sample.pose, k as f64 / pieces as f64))
                })
                .count();
            steps += touching;
            seconds += touching as f64 * piece_s;
        } else if i == 0 && footprint.touches_wall(sample.pose) {
            steps += 1;
        }
        totals.push((steps, seconds));
    }
    totals
}

impl Trace {
    /// The yaw change over the first open-loop turn segment, in degrees.
    pub fn first_turn_deg(&self) -> Option<f64> {
        let ends = &self.segment_ends;
        let turn = ends.iter().position(|e| e.kind == SegmentKind::Turn)?;
        let before = match turn {
            0 => self.samples.first()?.pose.yaw,
            i => ends[i - 1].pose.yaw,
        };
        Some(wrap(ends[turn].pose.yaw - before).to_degrees())
    }

    /// The run's JSON report.
    pub fn report(&self) -> Report<'_> {
        Report {
            robot: &self.robot,
            mode: self.mode,
            follower: &self.controller,
            metrics: &self.metrics,
            planner: &self.planner,
            recoveries: &self.navigation.recoveries,
            navigation_failure: self.navigation.failure.as_deref(),
        }
    }

    /// Fills in [`Metrics::footprint_contact_s`]: the scenario's footprint against `plan`'s
    /// walls at its physics step, along the samples.
    pub fn measure_footprint_contact(&mut self, scenario: &Scenario, plan: &Plan) {
        let footprint = Footprint::new(scenario.robot.footprint(), plan);
        let step_s = 1.0 / scenario.physics.rate_hz;
        let totals = footprint_contact(&self.samples, &self.breaks, &footprint, step_s);
        self.metrics.footprint_contact_s = totals.last().map_or(0.0, |t| t.1);
    }

    /// The runs of samples between gaps (one, the whole trace, without gaps).
    pub fn stretches(&self) -> Vec<std::ops::Range<usize>> {
        let mut starts = vec![0];
        starts.extend(self.breaks.iter().copied());
        starts.push(self.samples.len());
        starts
            .windows(2)
            .map(|w| w[0]..w[1])
            .filter(|r| !r.is_empty())
            .collect()
    }

    /// Whether `t_s` falls in a gap (after the last pose before a break, before the break).
    pub fn in_gap(&self, t_s: f64) -> bool {
        let next = self.samples.partition_point(|s| s.t_s <= t_s);
        self.breaks.binary_search(&next).is_ok()
    }

    /// Duration of the run (s).
    pub fn duration_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t_s)
    }

    /// The sample in force at time `t_s` (the last one at or before it).
    pub fn sample_at(&self, t_s: f64) -> &Sample {
        let i = self.samples.partition_point(|s| s.t_s <= t_s);
        &self.samples[i.saturating_sub(1)]
    }

    /// The pose at `t_s`, interpolated between samples (yaw along the shorter way).
    pub fn pose_at(&self, t_s: f64) -> Pose2 {
        crate::planar::pose_at_time(&self.samples, t_s, |s| (s.t_s, s.pose))
    }

    /// The samples as CSV: one row per sample, full precision; the estimate columns repeat the
    /// truth where the controller was given the truth.
    pub fn to_csv(&self) -> String {
        // A run whose navigator recovered has a column saying which recovery runs.
        let recoveries = !self.navigation.recoveries.is_empty();
        let mut csv = String::from(
            "t_s,x_m,y_m,yaw_rad,v_left,v_right,contact_steps,est_x_m,est_y_m,est_yaw_rad",
        );
        if recoveries {
            csv.push_str(",recovery");
        }
        // A particle filter's runs have a column with its particle count.
        if self.filter.is_some() {
            csv.push_str(",particles");
        }
        csv.push('\n');
        for s in &self.samples {
            let estimate = s.estimate.unwrap_or(s.pose);
            let _ = write!(
                csv,
                "{},{},{},{},{},{},{},{},{},{}",
                s.t_s,
                s.pose.x,
                s.pose.y,
                s.pose.yaw,
                s.wheels.left,
                s.wheels.right,
                s.contact_steps,
                estimate.x,
                estimate.y,
                estimate.yaw
            );
            if recoveries {
                let now = self.navigation.recovery_at(s.t_s).map_or("", |r| r.kind);
                let _ = write!(csv, ",{now}");
            }
            if let Some(filter) = &self.filter {
                let n = filter
                    .particles_at(s.t_s)
                    .map_or(String::new(), |n| n.to_string());
                let _ = write!(csv, ",{n}");
            }
            csv.push('\n');
        }
        csv
    }
}

/// The header of a trace file, before its comment lines and columns.
const TRACE_FILE_MAGIC: &str = "# pathreel trace 1";

impl Trace {
    /// The whole trace as a file that [`Trace::from_file`] reads back exactly: what ran (robot,
    /// mode, controller, pose source, whether it finished, the link names), the open-loop
    /// segment ends, and every sample with its estimate, fix and link poses.
    pub fn to_file(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{TRACE_FILE_MAGIC}");
        let _ = writeln!(out, "# robot: {}", self.robot);
        let _ = writeln!(out, "# mode: {}", self.mode.as_str());
        let _ = writeln!(out, "# controller: {}", self.controller);
        let _ = writeln!(out, "# sensing: {}", self.sensing);
        let _ = writeln!(out, "# finished: {}", self.finished);
        let _ = writeln!(out, "# links: {}", self.link_names.join(","));
        if !self.breaks.is_empty() {
            let breaks: Vec<String> = self.breaks.iter().map(usize::to_string).collect();
            let _ = writeln!(out, "# breaks: {}", breaks.join(","));
        }
        if !self.planner.is_empty() {
            let _ = writeln!(out, "# planner: {}", self.planner);
        }
        for r in &self.navigation.recoveries {
            let _ = writeln!(out, "# recovery: {},{},{}", r.t_s, r.end_s, r.kind);
        }
        if let Some(why) = &self.navigation.failure {
            let _ = writeln!(out, "# navigation_failure: {why}");
        }
        if let Some(filter) = &self.filter {
            let converged = filter
                .converged_s
                .map_or("never".to_string(), |t| t.to_string());
            let _ = writeln!(out, "# filter_converged_s: {converged}");
            for (t, n) in &filter.particles {
                let _ = writeln!(out, "# particles: {t},{n}");
            }
            for (t, k) in &filter.scans {
                let _ = writeln!(out, "# scan: {t},{k}");
            }
            for (t, p, [xx, xy, yy, aa]) in &filter.updates {
                let _ = writeln!(
                    out,
                    "# amcl_pose: {t},{},{},{},{xx},{xy},{yy},{aa}",
                    p.x, p.y, p.yaw
                );
            }
        }
        for e in &self.segment_ends {
            let kind = match e.kind {
                SegmentKind::Turn => "turn",
                SegmentKind::Straight => "straight",
            };
            let _ = writeln!(
                out,
                "# segment: {},{kind},{},{},{},{},{},{}",
                e.index, e.commanded_s, e.t_s, e.pose.x, e.pose.y, e.pose.yaw, e.contact_steps
            );
        }
        out.push_str(
            "t_s,x_m,y_m,yaw_rad,v_left,v_right,contact_steps,contact_s,est_x_m,est_y_m,\
             est_yaw_rad,fix_x_m,fix_y_m,fix_yaw_rad,links\n",
        );
        let pose =
            |p: Option<Pose2>| p.map_or(",,".to_string(), |p| format!("{},{},{}", p.x, p.y, p.yaw));
        for s in &self.samples {
            let _ = write!(
                out,
                "{},{},{},{},{},{},{},{},{},{}",
                s.t_s,
                s.pose.x,
                s.pose.y,
                s.pose.yaw,
                s.wheels.left,
                s.wheels.right,
                s.contact_steps,
                s.contact_s,
                pose(s.estimate),
                pose(s.fix)
            );
            for l in &s.links {
                let [x, y, z] = l.translation;
                let [qx, qy, qz, qw] = l.rotation;
                let _ = write!(out, ",{x},{y},{z},{qx},{qy},{qz},{qw}");
            }
            out.push('\n');
        }
        out
    }

    /// Reads a trace written by [`Trace::to_file`] and recomputes its metrics on `plan` with
    /// the scenario it ran in.
    pub fn from_file(text: &str, plan: &Plan, scenario: &Scenario) -> Result<Trace, String> {
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, first)) if first == TRACE_FILE_MAGIC => {}
            _ => {
                return Err(format!(
                    "not a pathreel trace (its first line is not {TRACE_FILE_MAGIC:?})"
                ));
            }
        }
        let mut trace = Trace {
            robot: String::new(),
            mode: Mode::Closed,
            controller: String::new(),
            sensing: String::new(),
            finished: false,
            link_names: Vec::new(),
            samples: Vec::new(),
            segment_ends: Vec::new(),
            breaks: Vec::new(),
            predictions: Vec::new(),
            filter: None,
            metrics: Metrics::default(),
            planner: String::new(),
            navigation: Navigation::default(),
        };
        let number = |line: usize, field: &str| -> Result<f64, String> {
            field
                .parse::<f64>()
                .map_err(|_| format!("line {}: {field:?} is not a number", line + 1))
        };
        for (n, line) in lines {
            if let Some(comment) = line.strip_prefix("# ") {
                let (key, value) = comment.split_once(": ").unwrap_or((comment, ""));
                match key {
                    "robot" => trace.robot = value.into(),
                    "mode" => {
                        trace.mode = match value {
                            "open" => Mode::Open,
                            "closed" => Mode::Closed,
                            "odometry" => Mode::Odometry,
                            "log" => Mode::Log,
                            other => return Err(format!("line {}: unknown mode {other:?}", n + 1)),
                        }
                    }
                    "controller" => trace.controller = value.into(),
                    "sensing" => trace.sensing = value.into(),
                    "finished" => trace.finished = value == "true",
                    "links" => {
                        trace.link_names = value
                            .split(',')
                            .filter(|s| !s.is_empty())
                            .map(String::from)
                            .collect()
                    }
                    "planner" => trace.planner = value.into(),
                    "navigation_failure" => trace.navigation.failure = Some(value.into()),
                    "filter_converged_s" => {
                        let filter = trace.filter.get_or_insert_with(Default::default);
                        filter.converged_s = match value {
                            "never" => None,
                            t => Some(number(n, t)?),
                        };
                    }
                    "particles" => {
                        let (t, count) = value
                            .split_once(',')
                            .ok_or_else(|| format!("line {}: particles are `t,count`", n + 1))?;
                        let filter = trace.filter.get_or_insert_with(Default::default);
                        filter
                            .particles
                            .push((number(n, t)?, number(n, count)? as usize));
                    }
                    "scan" => {
                        let (t, k) = value
                            .split_once(',')
                            .ok_or_else(|| format!("line {}: a scan is `t,number`", n + 1))?;
                        let k = k
                            .parse::<u64>()
                            .map_err(|_| format!("line {}: {k:?} is not a scan number", n + 1))?;
                        let filter = trace.filter.get_or_insert_with(Default::default);
                        filter.scans.push((number(n, t)?, k));
                    }
                    "amcl_pose" => {
                        let f = value
                            .split(',')
                            .map(|v| number(n, v))
                            .collect::<Result<Vec<f64>, String>>()?;
                        let [t, x, y, yaw, xx, xy, yy, aa] = f[..] else {
                            return Err(format!("line {}: an amcl_pose has 8 fields", n + 1));
                        };
                        let filter = trace.filter.get_or_insert_with(Default::default);
                        filter
                            .updates
                            .push((t, Pose2::new(x, y, yaw), [xx, xy, yy, aa]));
                    }
                    "recovery" => {
                        let f: Vec<&str> = value.split(',').collect();
                        let kind = RECOVERY_KINDS
                            .into_iter()
                            .find(|k| f.get(2) == Some(k))
                            .ok_or_else(|| format!("line {}: not a recovery: {value:?}", n + 1))?;
                        trace.navigation.recoveries.push(RecoveryEvent {
                            t_s: number(n, f[0])?,
                            end_s: number(n, f[1])?,
                            kind,
                        });
                    }
                    "breaks" => {
                        trace.breaks = value
                            .split(',')
                            .map(|b| number(n, b).map(|b| b as usize))
                            .collect::<Result<_, _>>()?;
                    }
                    "segment" => {
                        let f: Vec<&str> = value.split(',').collect();
                        if f.len() != 8 {
                            return Err(format!("line {}: a segment has 8 fields", n + 1));
                        }
                        trace.segment_ends.push(SegmentEnd {
                            index: number(n, f[0])? as usize,
                            kind: if f[1] == "turn" {
                                SegmentKind::Turn
                            } else {
                                SegmentKind::Straight
                            },
                            commanded_s: number(n, f[2])?,
                            t_s: number(n, f[3])?,
                            pose: Pose2::new(number(n, f[4])?, number(n, f[5])?, number(n, f[6])?),
                            contact_steps: number(n, f[7])? as usize,
                        });
                    }
                    _ => {}
                }
                continue;
            }
            if line.starts_with("t_s,") || line.is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            let expected = 14 + 7 * trace.link_names.len();
            if f.len() != expected {
                return Err(format!(
                    "line {}: {} fields, expected {expected}",
                    n + 1,
                    f.len()
                ));
            }
            let optional_pose = |a: usize| -> Result<Option<Pose2>, String> {
                if f[a].is_empty() {
                    return Ok(None);
                }
                Ok(Some(Pose2::new(
                    number(n, f[a])?,
                    number(n, f[a + 1])?,
                    number(n, f[a + 2])?,
                )))
            };
            let mut links = Vec::with_capacity(trace.link_names.len());
            for chunk in f[14..].chunks(7) {
                let v: Vec<f32> = chunk
                    .iter()
                    .map(|x| {
                        x.parse::<f32>()
                            .map_err(|_| format!("line {}: {x:?} is not a number", n + 1))
                    })
                    .collect::<Result<_, _>>()?;
                links.push(LinkPose {
                    translation: [v[0], v[1], v[2]],
                    rotation: [v[3], v[4], v[5], v[6]],
                });
            }
            trace.samples.push(Sample {
                t_s: number(n, f[0])?,
                pose: Pose2::new(number(n, f[1])?, number(n, f[2])?, number(n, f[3])?),
                wheels: WheelSpeeds {
                    left: number(n, f[4])?,
                    right: number(n, f[5])?,
                },
                contact_steps: number(n, f[6])? as usize,
                contact_s: number(n, f[7])?,
                estimate: optional_pose(8)?,
                fix: optional_pose(11)?,
                links,
            });
        }
        if trace.samples.is_empty() {
            return Err("the trace has no samples".into());
        }
        trace.metrics = Metrics::from_trace(&trace, plan, &scenario.control);
        trace.measure_footprint_contact(scenario, plan);
        Ok(trace)
    }
}
