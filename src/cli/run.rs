//! `pathreel run`: one robot driven along the plan, and its metrics.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use super::*;

#[derive(Args)]
pub(super) struct RunArgs {
    /// Robot to drive.
    #[arg(long, value_enum, default_value = "husky")]
    robot: RobotArg,
    /// open: replay the plan as timed commands; closed: follower on the true pose; odometry:
    /// follower on a dead-reckoned pose.
    #[arg(long, value_enum, default_value = "closed")]
    mode: ModeArg,
    /// Print the metrics as JSON.
    #[arg(long)]
    json: bool,
    /// Also write every sample of the run to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

pub(super) fn exec(scenario: &Scenario, args: &RunArgs) -> Result<()> {
    let spec = RunSpec::new("run", args.robot.into(), args.mode.into(), &[]);
    if spec.robot == RobotKind::Husky && !args.json {
        describe_robot(scenario)?;
    }
    let trace = pathreel::run::execute(&spec, scenario)?.trace;
    if let Some(path) = &args.trace {
        write_atomic(path, trace.to_csv().as_bytes())
            .with_context(|| format!("writing the trace to {}", path.display()))?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&trace.report())?);
    } else {
        print_summary(&trace);
    }
    Ok(())
}

/// Which robot a run loads: its URDF's name and path, and the joints that drive it.
pub(super) fn describe_robot(scenario: &Scenario) -> Result<()> {
    let model = pathreel::model::RobotModel::for_scenario(scenario)?;
    let wheels = model.drive_wheels_of(&scenario.robot)?;
    let joints = |js: &[usize]| -> String {
        let names: Vec<&str> = js.iter().map(|&j| model.joints[j].name.as_str()).collect();
        names.join(", ")
    };
    outln!(
        "robot `{}` from {}: drive wheels left [{}], right [{}], radius {} m",
        model.name,
        model.source.display(),
        joints(&wheels.left),
        joints(&wheels.right),
        wheels.radius_m
    );
    Ok(())
}

pub(super) fn print_summary(trace: &Trace) {
    let m = &trace.metrics;
    outln!("{} robot, {} mode", trace.robot, trace.mode.as_str());
    for end in &trace.segment_ends {
        outln!(
            "  segment {:2} {:8} {:6.2} s → t {:6.2} s  ({:6.2}, {:6.2}) yaw {:7.2}°  contacts {}",
            end.index,
            format!("{:?}", end.kind).to_lowercase(),
            end.commanded_s,
            end.t_s,
            end.pose.x,
            end.pose.y,
            end.pose.yaw.to_degrees(),
            end.contact_steps
        );
    }
    outln!("reached:            {}", m.reached);
    outln!(
        "time:               {:.2} s ({} control steps)",
        m.time_s,
        m.control_steps
    );
    outln!("goal error:         {:.3} m", m.goal_error_m);
    outln!("max deviation:      {:.3} m", m.max_deviation_m);
    outln!("wall-contact steps: {}", m.wall_contact_steps);
    outln!("wall contact:       {:.3} s", m.wall_contact_s);
    outln!(
        "final pose:         ({:.3}, {:.3}) yaw {:.2}°",
        m.final_pose.x,
        m.final_pose.y,
        m.final_pose.yaw.to_degrees()
    );
    if let Some(turn) = m.first_turn_deg {
        outln!("first turn:         {turn:.1}°");
    }
    if let (Some(reached), Some(error)) = (m.believed_reached, m.believed_goal_error_m) {
        outln!("believed reached:   {reached} ({error:.3} m from the goal in its own estimate)");
    }
}
