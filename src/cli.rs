//! Command-line interface: thin wrappers over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use pathreel::output::write_atomic;
use pathreel::sim::{RobotKind, build_robot};
use pathreel::{Mode, Plan, Scenario, Trace};

/// Plan a path with A*, drive a simulated Husky along it open loop and closed loop, and compare.
#[derive(Parser)]
#[command(name = "pathreel", version, about, long_about = None)]
struct Cli {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(subcommand)]
    command: Command,
}

/// Which scenario to use; every command takes these.
#[derive(Args)]
struct ScenarioArgs {
    /// Scenario TOML read on top of the embedded default (keys it leaves out keep their default).
    #[arg(long, global = true, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override one scenario key, e.g. --set control.k_omega=5.0 (repeatable).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl ScenarioArgs {
    fn load(&self) -> pathreel::Result<Scenario> {
        Scenario::load(self.scenario.as_deref(), &self.overrides)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Plan the path with A* and print cells, cost, expansions and waypoints.
    Plan {
        /// Print JSON: cells, cost, expanded, path ([row, col]), waypoints ([x, y] m).
        #[arg(long)]
        json: bool,
    },
    /// Drive one robot along the plan and print the run's metrics.
    Run(RunArgs),
    /// Print the effective scenario (defaults, file and --set overrides applied) as TOML.
    Scenario,
    /// Run the whole article (Husky and ideal robot, open, closed, odometry, both parameter
    /// experiments) and print one table, the straight-line check and the fidelity verdicts.
    Experiments {
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure performance: `physics` times the Husky closed-loop run.
    Bench {
        #[arg(value_enum)]
        what: BenchTarget,
        /// Timed repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum BenchTarget {
    /// The Husky closed-loop run, contact counting included.
    Physics,
}

#[derive(Args)]
struct RunArgs {
    /// Robot to drive.
    #[arg(long, value_enum, default_value_t = RobotKind::Husky)]
    robot: RobotKind,
    /// open: replay the plan as timed commands; closed: follower on the true pose; odometry:
    /// follower on a dead-reckoned pose.
    #[arg(long, value_enum, default_value_t = Mode::Closed)]
    mode: Mode,
    /// Print the metrics as JSON.
    #[arg(long)]
    json: bool,
    /// Also write every sample of the run to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

pub fn main() -> Result<ExitCode> {
    let cli = Cli::parse();
    let scenario = cli.scenario.load()?;
    match cli.command {
        Command::Plan { json } => plan(&scenario, json)?,
        Command::Run(args) => run(&scenario, &args)?,
        Command::Scenario => print!("{}", scenario.to_toml()),
        Command::Experiments { json } => experiments(&scenario, json)?,
        Command::Bench { what, repeat } => match what {
            BenchTarget::Physics => bench_physics(&scenario, repeat.max(1))?,
        },
    }
    Ok(ExitCode::SUCCESS)
}

fn plan(scenario: &Scenario, json: bool) -> Result<()> {
    let plan = Plan::from_scenario(scenario)?;
    if json {
        let value = serde_json::json!({
            "cells": plan.path.cells.len(),
            "cost": plan.path.cost,
            "expanded": plan.path.expanded,
            "path": plan.path.cells.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>(),
            "waypoints": plan.waypoints,
            "cell_size_m": plan.cell_size_m,
            "rows": plan.grid.rows(),
            "walls": plan.grid.cells_of(pathreel::plan::Cell::Wall).map(|(r, c)| [r, c]).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    let (start, goal) = (plan.grid.start, plan.grid.goal);
    println!(
        "A* from (row {}, col {}) to (row {}, col {}), cut_corners = {}",
        start.0, start.1, goal.0, goal.1, scenario.planner.cut_corners
    );
    println!("cells:    {}", plan.path.cells.len());
    println!("cost:     {:.2}", plan.path.cost);
    println!("expanded: {}", plan.path.expanded);
    println!("waypoints ({}):", plan.waypoints.len());
    for [x, y] in &plan.waypoints {
        println!("  ({x:.2}, {y:.2})");
    }
    Ok(())
}

fn run(scenario: &Scenario, args: &RunArgs) -> Result<()> {
    let plan = Plan::from_scenario(scenario)?;
    let mut robot = build_robot(args.robot, scenario, &plan)?;
    let trace = pathreel::run(robot.as_mut(), &plan, &scenario.control, args.mode);
    if let Some(path) = &args.trace {
        write_atomic(path, trace.to_csv().as_bytes())
            .with_context(|| format!("writing the trace to {}", path.display()))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&trace.report())?);
    } else {
        print_summary(&trace);
    }
    Ok(())
}

fn print_summary(trace: &Trace) {
    let m = &trace.metrics;
    println!("{} robot, {} loop", trace.robot, trace.mode.as_str());
    for end in &trace.segment_ends {
        println!(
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
    println!("reached:            {}", m.reached);
    println!(
        "time:               {:.2} s ({} control steps)",
        m.time_s, m.control_steps
    );
    println!("goal error:         {:.3} m", m.goal_error_m);
    println!("max deviation:      {:.3} m", m.max_deviation_m);
    println!("wall-contact steps: {}", m.wall_contact_steps);
    println!(
        "final pose:         ({:.3}, {:.3}) yaw {:.2}°",
        m.final_pose.x,
        m.final_pose.y,
        m.final_pose.yaw.to_degrees()
    );
    if let Some(turn) = m.first_turn_deg {
        println!("first turn:         {turn:.1}°");
    }
    if let (Some(reached), Some(error)) = (m.believed_reached, m.believed_goal_error_m) {
        println!("believed reached:   {reached} ({error:.3} m from the goal in its own estimate)");
    }
}

fn experiments(scenario: &Scenario, json: bool) -> Result<()> {
    let report = pathreel::experiments::article_report(scenario)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

fn bench_physics(scenario: &Scenario, repeat: usize) -> Result<()> {
    use std::time::Instant;
    let plan = Plan::from_scenario(scenario)?;
    let mut timings = Vec::with_capacity(repeat);
    let mut steps = 0;
    for _ in 0..repeat + 1 {
        let started = Instant::now();
        let mut robot = build_robot(RobotKind::Husky, scenario, &plan)?;
        let trace = pathreel::run(robot.as_mut(), &plan, &scenario.control, Mode::Closed);
        timings.push(started.elapsed().as_secs_f64());
        let physics_s = scenario.physics.settle_s + trace.metrics.time_s;
        steps = (physics_s * scenario.physics.rate_hz).round() as usize;
    }
    // The first run warms caches and the allocator; it is not counted.
    timings.remove(0);
    timings.sort_by(f64::total_cmp);
    let median = timings[timings.len() / 2];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!("husky closed-loop run, contact check every step ({cores} cores visible, 1 used)");
    println!("physics steps:  {steps} (settling included)");
    println!(
        "wall time:      {:.1} ms median of {repeat} (min {:.1}, max {:.1})",
        median * 1e3,
        timings[0] * 1e3,
        timings[timings.len() - 1] * 1e3
    );
    println!("steps/second:   {:.0}", steps as f64 / median);
    println!("µs/step:        {:.1}", median / steps as f64 * 1e6);
    Ok(())
}
