//! `pathreel bench control`: what one control cycle of every follower costs, on the Husky's
//! closed loop of the scenario (one thread). Each follower drives the whole run; the time
//! inside its `step` is summed over the run's cycles. The same cost is shown from outside too:
//! the wall time a run takes beyond the heading follower's, divided by its control steps.

use std::time::{Duration, Instant};

use anyhow::Result;
use pathreel::control::{self, Command, Controller};
use pathreel::planar::Pose2;
use pathreel::run::Prepared;
use pathreel::{Mode, RobotKind, RunSpec, Scenario};

use super::write_out;

/// The followers, in the order of the table.
const FOLLOWERS: [&str; 5] = [
    "heading",
    "pure_pursuit",
    "stanley",
    "regulated_pure_pursuit",
    "mppi",
];

/// A controller whose every step is timed.
struct Timed {
    inner: Box<dyn Controller>,
    spent: Duration,
    cycles: usize,
}

impl Controller for Timed {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn step(&mut self, t_s: f64, pose: Pose2) -> Command {
        let started = Instant::now();
        let command = self.inner.step(t_s, pose);
        self.spent += started.elapsed();
        self.cycles += 1;
        command
    }

    fn done(&self) -> bool {
        self.inner.done()
    }

    fn done_means_arrived(&self) -> bool {
        self.inner.done_means_arrived()
    }

    fn target(&self) -> Option<usize> {
        self.inner.target()
    }

    fn set_position_sigma(&mut self, sigma_m: f64) {
        self.inner.set_position_sigma(sigma_m);
    }
}

/// One follower's best run of `repeat`.
#[derive(serde::Serialize)]
struct ControlTiming {
    follower: String,
    cycles: usize,
    us_per_cycle: f64,
    run_wall_s: f64,
    us_per_step_over_heading: Option<f64>,
    reached: bool,
    time_s: f64,
    max_deviation_m: f64,
    wall_contact_steps: usize,
}

pub(super) fn bench_control(scenario: &Scenario, repeat: usize, json: bool) -> Result<()> {
    if !json {
        outln!("µs per control cycle of each follower on the Husky's closed loop (1 thread,");
        outln!(
            "best of {repeat}, interleaved); MPPI with [control.mppi] as given (Nav2's defaults:"
        );
        outln!(
            "batch {} × {} steps, {} critics)",
            scenario.control.mppi.batch_size,
            scenario.control.mppi.time_steps,
            scenario.control.mppi.critics.len()
        );
    }
    let mut best: Vec<Option<ControlTiming>> = FOLLOWERS.iter().map(|_| None).collect();
    for _ in 0..repeat {
        for (i, follower) in FOLLOWERS.iter().enumerate() {
            let timing = time_follower(scenario, follower)?;
            if best[i]
                .as_ref()
                .is_none_or(|b| timing.us_per_cycle < b.us_per_cycle)
            {
                best[i] = Some(timing);
            }
        }
    }
    let mut timings: Vec<ControlTiming> = best.into_iter().flatten().collect();
    let heading_wall = timings[0].run_wall_s;
    for t in &mut timings[1..] {
        t.us_per_step_over_heading = Some((t.run_wall_s - heading_wall) / t.cycles as f64 * 1e6);
    }
    if json {
        outln!("{}", serde_json::to_string_pretty(&timings)?);
        return Ok(());
    }
    outln!(
        "{:<24} {:>7} {:>12} {:>10} {:>14}  {}",
        "follower",
        "cycles",
        "µs/cycle",
        "wall s",
        "µs/step extra",
        "reached, time, max deviation, contacts"
    );
    for t in &timings {
        let extra = t
            .us_per_step_over_heading
            .map_or("–".to_string(), |u| format!("{u:.1}"));
        outln!(
            "{:<24} {:>7} {:>12.2} {:>10.2} {:>14}  {}, {:.2} s, {:.3} m, {}",
            t.follower,
            t.cycles,
            t.us_per_cycle,
            t.run_wall_s,
            extra,
            t.reached,
            t.time_s,
            t.max_deviation_m,
            t.wall_contact_steps
        );
    }
    Ok(())
}

fn time_follower(scenario: &Scenario, follower: &str) -> Result<ControlTiming> {
    let set = format!("control.follower={follower}");
    let spec = RunSpec::new(follower, RobotKind::Husky, Mode::Closed, &[set.as_str()]);
    let started = Instant::now();
    let prepared = Prepared::new(&spec, scenario)?;
    let run = prepared.scenario();
    let shape = control::costmap_shape(run);
    let inner = control::for_mode(Mode::Closed, prepared.plan(), &run.control, shape)?;
    let mut timed = Timed {
        inner,
        spent: Duration::ZERO,
        cycles: 0,
    };
    let record = prepared.execute(Some(&mut timed))?;
    let run_wall_s = started.elapsed().as_secs_f64();
    let m = &record.trace.metrics;
    Ok(ControlTiming {
        follower: follower.to_string(),
        cycles: timed.cycles,
        us_per_cycle: timed.spent.as_secs_f64() / timed.cycles.max(1) as f64 * 1e6,
        run_wall_s,
        us_per_step_over_heading: None,
        reached: m.reached,
        time_s: m.time_s,
        max_deviation_m: m.max_deviation_m,
        wall_contact_steps: m.wall_contact_steps,
    })
}
