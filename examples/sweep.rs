//! A parameter sweep from code: the heading gain and the switch radius on both robots, closed
//! loop, on every core, one row each, printed.
//!
//! `cargo run --release --example sweep`

use pathreel::sweep::{SweepSpec, Varied, run};
use pathreel::{Mode, RobotKind, Scenario};

fn main() -> anyhow::Result<()> {
    let scenario = Scenario::article()?;
    let spec = SweepSpec {
        varied: vec![
            Varied::parse("control.k_omega=1:4:1")?,
            Varied::parse("control.r_switch_m=0.3,0.5")?,
        ],
        robots: vec![RobotKind::Ideal, RobotKind::Husky],
        modes: vec![Mode::Closed],
    };
    spec.check(&scenario, 1000)?;
    // 0 jobs: one thread per core. The rows come back in row order whatever the threads did.
    let doc = run(&scenario, &spec, None, 0, None, |done, total| {
        eprint!("\r{done}/{total} rows");
    })?;
    eprintln!();
    println!(
        "{:>3}  {:>7} {:>10}  {:<5}  {:>7}  {:>7}  {:>7}  {:>8}",
        "row", "k_omega", "r_switch_m", "robot", "reached", "time s", "goal m", "max dev"
    );
    for row in &doc.rows {
        let m = &row.metrics;
        println!(
            "{:>3}  {:>7} {:>10}  {:<5}  {:>7}  {:>7.2}  {:>7.3}  {:>8.3}",
            row.row.index,
            row.row.values[0],
            row.row.values[1],
            row.row.robot.as_str(),
            m.reached,
            m.time_s,
            m.goal_error_m,
            m.max_deviation_m
        );
    }
    Ok(())
}
