//! The run loops: a robot driven open loop, closed loop, or closed loop on dead reckoning.

use crate::control::{
    Follower, Pose2, SegmentKind, WheelSpeeds, arc_step, forward, heading, inverse,
    open_loop_segments, wrap,
};
use crate::plan::Plan;
use crate::scenario::ControlParams;
use crate::sim::Robot;
use crate::trace::{Metrics, Mode, Sample, SegmentEnd, Trace};

/// Where every run starts: on waypoint 0, facing waypoint 1.
pub fn start_pose(plan: &Plan) -> Pose2 {
    let w = &plan.waypoints;
    let yaw = w.get(1).map_or(0.0, |next| heading(w[0], *next));
    Pose2::new(w[0][0], w[0][1], yaw)
}

/// Drives `robot` along `plan` in `mode` and records what happened.
pub fn run(robot: &mut dyn Robot, plan: &Plan, control: &ControlParams, mode: Mode) -> Trace {
    let mut recorder = Recorder::new(robot, mode);
    match mode {
        Mode::Open => open_loop(&mut recorder, robot, plan, control),
        Mode::Closed | Mode::Odometry => closed_loop(&mut recorder, robot, plan, control, mode),
    }
    recorder.finish(robot, plan, control)
}

/// Collects samples and contact counts as a run goes.
struct Recorder {
    trace: Trace,
    contact_steps: usize,
    control_steps: usize,
    belief: Option<(bool, Pose2)>,
}

impl Recorder {
    fn new(robot: &dyn Robot, mode: Mode) -> Self {
        Recorder {
            trace: Trace {
                robot: robot.name().to_string(),
                mode,
                link_names: robot.link_names(),
                samples: Vec::new(),
                segment_ends: Vec::new(),
                metrics: Metrics::default(),
            },
            contact_steps: 0,
            control_steps: 0,
            belief: None,
        }
    }

    fn sample(&mut self, robot: &dyn Robot, t_s: f64, wheels: WheelSpeeds) {
        self.trace.samples.push(Sample {
            t_s,
            pose: robot.pose(),
            wheels,
            contact_steps: self.contact_steps,
            links: robot.link_poses(),
        });
    }

    fn advance(&mut self, robot: &mut dyn Robot, dt_s: f64) {
        self.contact_steps += robot.advance(dt_s);
    }

    fn finish(mut self, robot: &dyn Robot, plan: &Plan, control: &ControlParams) -> Trace {
        let final_pose = robot.pose();
        let goal = plan.goal();
        let goal_error_m = final_pose.distance_to(goal);
        let m = &mut self.trace.metrics;
        m.final_pose = final_pose;
        m.goal_error_m = goal_error_m;
        m.wall_contact_steps = self.contact_steps;
        m.control_steps = self.control_steps;
        m.time_s = self.trace.samples.last().map_or(0.0, |s| s.t_s);
        m.max_deviation_m = self
            .trace
            .samples
            .iter()
            .map(|s| plan.deviation(s.pose.position()))
            .fold(0.0, f64::max);
        match (self.trace.mode, self.belief) {
            (Mode::Open, _) => m.reached = goal_error_m < control.goal_tolerance_m,
            (Mode::Odometry, Some((done, believed))) => {
                m.reached = goal_error_m < control.goal_tolerance_m;
                m.believed_reached = Some(done);
                m.believed_goal_error_m = Some(believed.distance_to(goal));
            }
            (_, belief) => m.reached = belief.is_some_and(|(done, _)| done),
        }
        self.trace.metrics.first_turn_deg = first_turn_deg(&self.trace);
        self.trace
    }
}

/// The yaw change over the first open-loop turn segment, in degrees.
fn first_turn_deg(trace: &Trace) -> Option<f64> {
    let ends = &trace.segment_ends;
    let turn = ends.iter().position(|e| e.kind == SegmentKind::Turn)?;
    let before = match turn {
        0 => trace.samples.first()?.pose.yaw,
        i => ends[i - 1].pose.yaw,
    };
    Some(wrap(ends[turn].pose.yaw - before).to_degrees())
}

/// Replays the open-loop segments, sampling at control rate and at each segment's end.
fn open_loop(recorder: &mut Recorder, robot: &mut dyn Robot, plan: &Plan, control: &ControlParams) {
    let period = 1.0 / control.rate_hz;
    let segments = open_loop_segments(&plan.waypoints, control);
    let mut t = 0.0;
    let mut tick = 1usize;
    let mut segment_start = 0.0;
    recorder.sample(robot, 0.0, WheelSpeeds::STOP);
    for (index, segment) in segments.iter().enumerate() {
        let wheels = inverse(segment.v, segment.omega, control.tread_m);
        robot.set_wheels(wheels);
        if let Some(last) = recorder.trace.samples.last_mut() {
            last.wheels = wheels;
        }
        let end = segment_start + robot.hold_duration(segment.duration_s);
        loop {
            let next_tick = tick as f64 * period;
            if next_tick >= end - 1e-9 {
                break;
            }
            recorder.advance(robot, next_tick - t);
            t = next_tick;
            tick += 1;
            recorder.sample(robot, t, wheels);
        }
        recorder.advance(robot, end - t);
        t = end;
        segment_start = end;
        while (tick as f64 * period) <= t + 1e-9 {
            tick += 1;
        }
        recorder.sample(robot, t, wheels);
        recorder.trace.segment_ends.push(SegmentEnd {
            index,
            kind: segment.kind,
            commanded_s: segment.duration_s,
            t_s: t,
            pose: robot.pose(),
            contact_steps: recorder.contact_steps,
        });
    }
    robot.set_wheels(WheelSpeeds::STOP);
    if let Some(last) = recorder.trace.samples.last_mut() {
        last.wheels = WheelSpeeds::STOP;
    }
    recorder.control_steps = (t * control.rate_hz).round() as usize;
}

/// The follower at control rate, fed the true pose (closed) or a dead-reckoned one (odometry).
fn closed_loop(
    recorder: &mut Recorder,
    robot: &mut dyn Robot,
    plan: &Plan,
    control: &ControlParams,
    mode: Mode,
) {
    let period = 1.0 / control.rate_hz;
    let max_steps = (control.timeout_s * control.rate_hz).round() as usize;
    let mut follower = Follower::new(plan.waypoints.clone(), control.clone());
    let mut belief = robot.pose();
    let mut steps = 0;
    while !follower.done() && steps < max_steps {
        let measured = match mode {
            Mode::Odometry => belief,
            _ => robot.pose(),
        };
        let wheels = follower.step(measured);
        recorder.sample(robot, steps as f64 * period, wheels);
        robot.set_wheels(wheels);
        recorder.advance(robot, period);
        let (v, omega) = forward(wheels, control.tread_m);
        belief = arc_step(belief, v, omega, period);
        steps += 1;
    }
    robot.set_wheels(WheelSpeeds::STOP);
    recorder.sample(robot, steps as f64 * period, WheelSpeeds::STOP);
    recorder.control_steps = steps;
    recorder.belief = Some((follower.done(), belief));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::sim::IdealRobot;

    fn setup(overrides: &[&str]) -> (Scenario, Plan, IdealRobot) {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scenario = Scenario::load(None, &overrides).unwrap();
        let plan = Plan::from_scenario(&scenario).unwrap();
        let robot = IdealRobot::new(
            start_pose(&plan),
            scenario.control.tread_m,
            scenario.robot.footprint_m,
            &plan,
        );
        (scenario, plan, robot)
    }

    #[test]
    fn ideal_open_loop_ends_on_the_goal() {
        let (scenario, plan, mut robot) = setup(&[]);
        let trace = run(&mut robot, &plan, &scenario.control, Mode::Open);
        assert!(trace.metrics.goal_error_m < 1e-6, "{:?}", trace.metrics);
        assert!(trace.metrics.reached);
        assert_eq!(trace.segment_ends.len(), 13);
        assert!((trace.metrics.time_s - 59.05).abs() < 0.005);
        assert_eq!(trace.metrics.wall_contact_steps, 0);
        assert!(trace.metrics.max_deviation_m < 1e-6);
        let first = trace.metrics.first_turn_deg.unwrap();
        assert!((first - 45.0).abs() < 1e-9, "{first}");
    }

    #[test]
    fn ideal_closed_loop_reaches_the_goal() {
        let (scenario, plan, mut robot) = setup(&[]);
        let trace = run(&mut robot, &plan, &scenario.control, Mode::Closed);
        let m = &trace.metrics;
        assert!(m.reached);
        assert!(m.goal_error_m < 0.1);
        assert_eq!(m.wall_contact_steps, 0);
        assert!(m.time_s < 75.0);
        assert_eq!(trace.samples.len(), m.control_steps + 1);
        assert_eq!(m.time_s, m.control_steps as f64 / 20.0);
    }

    #[test]
    fn odometry_on_the_ideal_robot_believes_the_truth() {
        let (scenario, plan, mut robot) = setup(&[]);
        let trace = run(&mut robot, &plan, &scenario.control, Mode::Odometry);
        let m = &trace.metrics;
        assert_eq!(m.believed_reached, Some(true));
        assert!(m.reached);
        assert!((m.believed_goal_error_m.unwrap() - m.goal_error_m).abs() < 1e-9);
    }

    #[test]
    fn timeout_stops_the_run() {
        let (scenario, plan, mut robot) = setup(&["control.timeout_s=10"]);
        let trace = run(&mut robot, &plan, &scenario.control, Mode::Closed);
        assert!(!trace.metrics.reached);
        assert_eq!(trace.metrics.control_steps, 200);
    }

    #[test]
    fn runs_are_deterministic() {
        let (scenario, plan, robot) = setup(&[]);
        for mode in [Mode::Open, Mode::Closed, Mode::Odometry] {
            let a = run(&mut robot.clone(), &plan, &scenario.control, mode);
            let b = run(&mut robot.clone(), &plan, &scenario.control, mode);
            assert_eq!(a.to_csv(), b.to_csv());
            assert_eq!(a, b);
        }
    }
}
