//! The navigator above the follower: what nav2_bringup's default behaviour tree
//! (`navigate_to_pose_w_replanning_and_recovery.xml`) does around Nav2's controller.
//!
//! - **Replanning**: the path planned again from where the robot is at the tree's rate
//!   (`nav2.replan_hz`), with NavFn on the global costmap, until the goal is within
//!   `nav2.goal_nearby_m` along a path that is still clear (the tree's `IsGoalNearby` and
//!   `ValidatePath`). With the article's A* the path is kept.
//! - **The progress checker**: the robot must move `required_movement_radius` within
//!   `movement_time_allowance`, else the controller has failed.
//! - **Recoveries**: a controller failure (the progress checker, RPP's collision ahead, MPPI's
//!   no valid trajectory) or a planner failure is retried once after clearing its costmap (the
//!   tree's context recoveries; pathreel's costmaps hold only the map, so clearing changes
//!   nothing); failing again, the round robin of the tree's recoveries runs its next: clear
//!   both costmaps, Spin, Wait, BackUp ([`behaviours`]). After `number_of_retries` of them the
//!   run fails, saying why.
//!
//! The navigator is a [`Controller`] that wraps the follower: the run loop drives it as any
//! other, and it answers with the follower's commands or a behaviour's.

pub mod behaviours;

use std::sync::Arc;

use behaviours::{Behaviour, Cycle};

use crate::control::{
    Command, Controller, MppiSamples, Navigation, RECOVERY_KINDS, RecoveryEvent, inverse, limit,
};
use crate::plan::costmap2d::LETHAL_OBSTACLE;
use crate::plan::{Costmap2d, navfn};
use crate::planar::{Point, Pose2, WheelSpeeds, polyline_length};
use crate::scenario::{ControlParams, Nav2Params, NavfnParams};

/// The round robin of the tree's recoveries, in its order.
const RECOVERIES: [&str; 4] = RECOVERY_KINDS;

/// What the navigator replans with: NavFn on the global costmap, to the goal.
pub struct Replanner {
    /// The global costmap.
    pub costmap: Arc<Costmap2d>,
    /// NavFn's parameters.
    pub navfn: NavfnParams,
}

/// What the navigator is doing.
enum Phase {
    Following,
    Recovering {
        behaviour: Behaviour,
        started_s: f64,
        event: usize,
    },
    Failed,
}

/// Nav2's progress checker (`SimpleProgressChecker`).
#[derive(Debug, Clone, Copy)]
struct ProgressChecker {
    baseline: Option<(f64, Pose2)>,
    radius_m: f64,
    allowance_s: f64,
}

impl ProgressChecker {
    /// False once the robot has stayed within the radius of its baseline for longer than the
    /// allowance; moving beyond the radius sets a new baseline.
    fn check(&mut self, t_s: f64, pose: Pose2) -> bool {
        match self.baseline {
            Some((t0, p0)) if pose.distance_to(p0.position()) <= self.radius_m => {
                t_s - t0 <= self.allowance_s
            }
            _ => {
                self.baseline = Some((t_s, pose));
                true
            }
        }
    }

    fn reset(&mut self) {
        self.baseline = None;
    }
}

/// The follower with Nav2's navigator above it.
pub struct Navigator {
    follower: Box<dyn Controller>,
    replanner: Option<Replanner>,
    /// The costmap the behaviours check their motions on (the followers').
    local: Arc<Costmap2d>,
    params: Nav2Params,
    goal: Point,
    path: Vec<Point>,
    period_s: f64,
    tread_m: f64,
    v_max: f64,
    next_replan_s: f64,
    progress: ProgressChecker,
    /// Failures of the current attempt (the context recovery retries once).
    failures: u32,
    /// Recoveries run (the tree's `NavigateRecovery` retries).
    retries: u32,
    /// The round robin's next recovery.
    next_recovery: usize,
    /// Recoveries that failed since the last that succeeded.
    failed_recoveries: usize,
    phase: Phase,
    log: Navigation,
}

impl Navigator {
    /// A navigator driving `follower` along `path` (to its last point), with `params`; it
    /// replans with `replanner` where given, and checks the behaviours' motions on `local`.
    pub fn new(
        follower: Box<dyn Controller>,
        path: &[Point],
        replanner: Option<Replanner>,
        local: Arc<Costmap2d>,
        params: &Nav2Params,
        control: &ControlParams,
    ) -> Self {
        Navigator {
            follower,
            replanner,
            local,
            goal: path[path.len() - 1],
            path: path.to_vec(),
            period_s: 1.0 / control.rate_hz,
            tread_m: control.twist_tread(),
            v_max: control.v_max,
            next_replan_s: 1.0 / params.replan_hz,
            progress: ProgressChecker {
                baseline: None,
                radius_m: params.required_movement_radius,
                allowance_s: params.movement_time_allowance,
            },
            params: params.clone(),
            failures: 0,
            retries: 0,
            next_recovery: 0,
            failed_recoveries: 0,
            phase: Phase::Following,
            log: Navigation::default(),
        }
    }

    /// The wheels for a body twist.
    fn wheels(&self, v: f64, w: f64) -> WheelSpeeds {
        limit(inverse(v, w, self.tread_m), self.v_max)
    }

    /// The tree's replanning: at its rate, unless the goal is near along a path still clear.
    fn maybe_replan(&mut self, t_s: f64, pose: Pose2) -> Result<(), String> {
        let Some(replanner) = &self.replanner else {
            return Ok(());
        };
        if t_s + 1e-9 < self.next_replan_s {
            return Ok(());
        }
        self.next_replan_s = t_s + 1.0 / self.params.replan_hz;
        let remaining = remaining_path(&self.path, pose.position());
        let length = polyline_length(remaining);
        let clear = remaining
            .iter()
            .all(|&p| replanner.costmap.cost_at(p) < LETHAL_OBSTACLE);
        if clear && length < self.params.goal_nearby_m {
            return Ok(());
        }
        let found = navfn::plan(
            &replanner.costmap,
            pose.position(),
            self.goal,
            &replanner.navfn,
        )
        .map_err(|e| format!("the planner found no path: {e}"))?;
        self.log.replans += 1;
        self.path = found.points;
        self.follower.replan(&self.path);
        Ok(())
    }

    /// A failure of the current attempt: retried once after its context recovery, then the
    /// round robin's next recovery starts (or, past the retries, the run fails).
    fn failed(&mut self, t_s: f64, pose: Pose2, why: &str) {
        self.progress.reset();
        self.failures += 1;
        if self.failures < 2 {
            return;
        }
        self.failures = 0;
        if self.retries >= self.params.number_of_retries {
            self.log.failure = Some(format!(
                "navigation failed after {} recoveries: {why}",
                self.retries
            ));
            self.phase = Phase::Failed;
            return;
        }
        self.retries += 1;
        self.start_recovery(t_s, pose);
    }

    /// Starts the round robin's next recovery; an instant one (clearing) is over at once.
    fn start_recovery(&mut self, t_s: f64, pose: Pose2) {
        let kind = RECOVERIES[self.next_recovery % RECOVERIES.len()];
        self.next_recovery += 1;
        self.log.recoveries.push(RecoveryEvent {
            t_s,
            end_s: t_s,
            kind,
        });
        let behaviour = match kind {
            "spin" => Behaviour::spin(pose),
            "wait" => Behaviour::Wait,
            "back_up" => Behaviour::back_up(pose),
            _ => {
                self.failed_recoveries = 0;
                self.resume(t_s);
                return;
            }
        };
        self.phase = Phase::Recovering {
            behaviour,
            started_s: t_s,
            event: self.log.recoveries.len() - 1,
        };
    }

    /// Back to following: replanned at once, the progress checker afresh.
    fn resume(&mut self, t_s: f64) {
        self.phase = Phase::Following;
        self.next_replan_s = t_s;
        self.progress.reset();
    }

    fn follow(&mut self, t_s: f64, pose: Pose2) -> Command {
        if let Err(why) = self.maybe_replan(t_s, pose) {
            self.failed(t_s, pose, &why);
            if !matches!(self.phase, Phase::Following) {
                return self.step(t_s, pose);
            }
        }
        let command = self.follower.step(t_s, pose);
        if self.follower.done() {
            return command;
        }
        let why = match self.follower.failure() {
            Some(why) => Some(format!("the controller failed: {why}")),
            None if !self.progress.check(t_s, pose) => Some(format!(
                "the robot moved less than {} m in {} s",
                self.params.required_movement_radius, self.params.movement_time_allowance
            )),
            None => None,
        };
        if let Some(why) = why {
            self.failed(t_s, pose, &why);
            if !matches!(self.phase, Phase::Following) {
                return Command::tick(WheelSpeeds::STOP);
            }
        }
        command
    }
}

/// The part of `path` from the point nearest `p` on.
fn remaining_path(path: &[Point], p: Point) -> &[Point] {
    let nearest = path
        .iter()
        .enumerate()
        .min_by(|a, b| {
            let d = |q: &Point| (q[0] - p[0]).hypot(q[1] - p[1]);
            d(a.1).total_cmp(&d(b.1))
        })
        .map_or(0, |(i, _)| i);
    &path[nearest..]
}

impl Controller for Navigator {
    fn name(&self) -> &'static str {
        self.follower.name()
    }

    fn step(&mut self, t_s: f64, pose: Pose2) -> Command {
        match &mut self.phase {
            Phase::Failed => Command::tick(WheelSpeeds::STOP),
            Phase::Following => self.follow(t_s, pose),
            Phase::Recovering {
                behaviour,
                started_s,
                event,
            } => {
                let (started_s, event) = (*started_s, *event);
                let cycle = behaviour.cycle(
                    pose,
                    t_s - started_s,
                    self.period_s,
                    &self.params,
                    &self.local,
                );
                match cycle {
                    Cycle::Drive(v, w) => Command::tick(self.wheels(v, w)),
                    Cycle::Succeeded => {
                        self.log.recoveries[event].end_s = t_s;
                        self.failed_recoveries = 0;
                        self.resume(t_s);
                        self.follow(t_s, pose)
                    }
                    Cycle::Failed(why) => {
                        // The round robin tries its next at once (the same retry); all of
                        // them failing in a row ends the run.
                        self.log.recoveries[event].end_s = t_s;
                        self.failed_recoveries += 1;
                        if self.failed_recoveries >= RECOVERIES.len() {
                            let kind = self.log.recoveries[event].kind;
                            self.log.failure = Some(format!(
                                "navigation failed after {} recoveries: every recovery failed, \
                                 the last ({kind}) as {why}",
                                self.retries
                            ));
                            self.phase = Phase::Failed;
                            return Command::tick(WheelSpeeds::STOP);
                        }
                        self.start_recovery(t_s, pose);
                        self.step(t_s, pose)
                    }
                }
            }
        }
    }

    fn done(&self) -> bool {
        matches!(self.phase, Phase::Failed) || self.follower.done()
    }

    fn done_means_arrived(&self) -> bool {
        !matches!(self.phase, Phase::Failed) && self.follower.done_means_arrived()
    }

    fn target(&self) -> Option<usize> {
        self.follower.target()
    }

    fn set_position_sigma(&mut self, sigma_m: f64) {
        self.follower.set_position_sigma(sigma_m);
    }

    fn keep_samples(&mut self, n: usize) {
        self.follower.keep_samples(n);
    }

    fn samples(&self) -> Option<&MppiSamples> {
        self.follower.samples()
    }

    fn navigation(&self) -> Option<&Navigation> {
        Some(&self.log)
    }
}
