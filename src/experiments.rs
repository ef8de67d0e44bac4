//! The article's whole experiment: every run, the straight-line check, and the fidelity verdicts.

use serde::Serialize;

use crate::control::{Pose2, WheelSpeeds};
use crate::error::Result;
use crate::model::RobotModel;
use crate::plan::{Grid, Path, Plan};
use crate::scenario::{RunSpec, Scenario};
use crate::sim::{HuskyRobot, Robot, RobotKind, build_robot};
use crate::trace::{Metrics, Mode, Trace};

/// The article's runs, in report order.
pub fn article_runs() -> Vec<RunSpec> {
    use Mode::*;
    use RobotKind::*;
    vec![
        RunSpec::new("husky open", Husky, Open, &[]),
        RunSpec::new("husky closed", Husky, Closed, &[]),
        RunSpec::new("husky odometry", Husky, Odometry, &[]),
        RunSpec::new("ideal open", Ideal, Open, &[]),
        RunSpec::new("ideal closed", Ideal, Closed, &[]),
        RunSpec::new(
            "husky closed r_switch 0.2",
            Husky,
            Closed,
            &["control.r_switch_m=0.2"],
        ),
        RunSpec::new(
            "ideal closed r_switch 0.2",
            Ideal,
            Closed,
            &["control.r_switch_m=0.2"],
        ),
        RunSpec::new(
            "husky closed k_omega 5",
            Husky,
            Closed,
            &["control.k_omega=5.0"],
        ),
        RunSpec::new(
            "ideal closed k_omega 5",
            Ideal,
            Closed,
            &["control.k_omega=5.0"],
        ),
    ]
}

/// Plans and drives one run on `base` with the run's overrides applied.
pub fn execute(spec: &RunSpec, base: &Scenario) -> Result<Trace> {
    let scenario = spec.scenario(base)?;
    let plan = Plan::from_scenario(&scenario)?;
    let mut robot = build_robot(spec.robot, &scenario, &plan)?;
    Ok(crate::run(
        robot.as_mut(),
        &plan,
        &scenario.control,
        spec.mode,
    ))
}

/// Runs every spec, spread over the available cores; results keep the specs' order and do not
/// depend on the thread count (each run has its own world).
pub fn run_all(base: &Scenario, specs: &[RunSpec]) -> Result<Vec<Trace>> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(specs.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut finished: Vec<(usize, Result<Trace>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(spec) = specs.get(i) else { break };
                        done.push((i, execute(spec, base)));
                    }
                    done
                })
            })
            .collect();
        // A worker that panicked leaves its runs missing, which the count below reports.
        workers
            .into_iter()
            .flat_map(|worker| worker.join().unwrap_or_default())
            .collect()
    });
    if finished.len() != specs.len() {
        return Err(crate::Error::Simulation("a run did not finish".into()));
    }
    finished.sort_by_key(|(i, _)| *i);
    finished.into_iter().map(|(_, trace)| trace).collect()
}

/// The straight-line check: the Husky's landing error after a straight at cruise speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StraightCheck {
    pub distance_m: f64,
    pub speed_m_s: f64,
    /// Distance from where the plan says it lands to where it lands (m).
    pub landing_error_m: f64,
    /// Heading drift over the straight (degrees).
    pub heading_drift_deg: f64,
}

/// Drives the scenario's robot straight for `distance_m` at cruise speed on an open floor.
pub fn straight_check(scenario: &Scenario, distance_m: f64) -> Result<StraightCheck> {
    let rows: Vec<String> = (0..3)
        .map(|r| match r {
            1 => format!("S{}G", ".".repeat(18)),
            _ => ".".repeat(20),
        })
        .collect();
    let grid = Grid::parse(&rows, 1.0).map_err(crate::Error::Simulation)?;
    let plan = Plan {
        grid,
        path: Path {
            cells: Vec::new(),
            cost: 0.0,
            expanded: 0,
        },
        waypoints: vec![[2.0, 2.0], [2.0 + distance_m, 2.0]],
        cell_size_m: scenario.map.cell_size_m,
    };
    let model = RobotModel::for_scenario(scenario)?;
    let mut robot = HuskyRobot::new(&model, &plan, scenario, Pose2::new(2.0, 2.0, 0.0))?;
    let start = robot.pose();
    let speed = scenario.control.v_cruise;
    robot.set_wheels(WheelSpeeds {
        left: speed,
        right: speed,
    });
    robot.advance(robot.hold_duration(distance_m / speed));
    let end = robot.pose();
    let planned = [
        start.x + distance_m * start.yaw.cos(),
        start.y + distance_m * start.yaw.sin(),
    ];
    Ok(StraightCheck {
        distance_m,
        speed_m_s: speed,
        landing_error_m: end.distance_to(planned),
        heading_drift_deg: crate::control::wrap(end.yaw - start.yaw).to_degrees(),
    })
}

/// One row of the experiments table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub label: String,
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Time of the first wall contact (s), if any.
    pub first_contact_s: Option<f64>,
    /// Position at the first wall contact (m), if any.
    pub first_contact_at: Option<[f64; 2]>,
}

impl Row {
    pub fn new(label: &str, trace: &Trace) -> Self {
        let first = trace.samples.iter().find(|s| s.contact_steps > 0);
        Row {
            label: label.into(),
            metrics: trace.metrics.clone(),
            first_contact_s: first.map(|s| s.t_s),
            first_contact_at: first.map(|s| s.pose.position()),
        }
    }
}

/// A fidelity target and whether the runs meet it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    pub target: String,
    pub measured: String,
    pub pass: bool,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub rows: Vec<Row>,
    pub straight: StraightCheck,
    pub fidelity: Vec<Verdict>,
}

/// Runs the article's experiment on `base` and judges the Husky against SPEC's fidelity targets.
pub fn article_report(base: &Scenario) -> Result<Report> {
    let specs = article_runs();
    let traces = run_all(base, &specs)?;
    let rows: Vec<Row> = specs
        .iter()
        .zip(&traces)
        .map(|(spec, trace)| Row::new(&spec.label, trace))
        .collect();
    let straight = straight_check(base, 17.0)?;
    let fidelity = judge(base, &rows, &straight);
    Ok(Report {
        rows,
        straight,
        fidelity,
    })
}

fn judge(base: &Scenario, rows: &[Row], straight: &StraightCheck) -> Vec<Verdict> {
    let row = |label: &str| rows.iter().find(|r| r.label == label);
    let mut verdicts = vec![Verdict {
        target: "straight 17 m at 0.8 m/s lands within 0.05 m".into(),
        measured: format!("{:.4} m", straight.landing_error_m),
        pass: straight.landing_error_m < 0.05,
    }];
    if let Some(open) = row("husky open") {
        let turn = open.metrics.first_turn_deg.unwrap_or(f64::NAN);
        verdicts.push(Verdict {
            target: "first 45° open-loop turn clearly short (< 40°)".into(),
            measured: format!("{turn:.1}°"),
            pass: turn < 40.0,
        });
        // The wall column's near face: the gap is in the wall, so touching before x reaches it
        // means touching before the gap.
        let gap_x = base.map.cell_size_m * 10.0;
        let before_gap = open.first_contact_at.is_some_and(|[x, _]| x < gap_x);
        verdicts.push(Verdict {
            target: "open loop touches the wall before the gap".into(),
            measured: match (open.first_contact_s, open.first_contact_at) {
                (Some(t), Some([x, y])) => format!("first contact at {t:.2} s, ({x:.2}, {y:.2})"),
                _ => "no contact".into(),
            },
            pass: before_gap,
        });
        verdicts.push(Verdict {
            target: "open loop ends more than 10 m from the goal".into(),
            measured: format!("{:.2} m", open.metrics.goal_error_m),
            pass: open.metrics.goal_error_m > 10.0,
        });
    }
    if let Some(closed) = row("husky closed") {
        let m = &closed.metrics;
        verdicts.push(Verdict {
            target: "closed loop reaches the goal, < 0.1 m, 0 contact steps, < 75 s".into(),
            measured: format!(
                "reached {}, {:.3} m, {} contact steps, {:.2} s",
                m.reached, m.goal_error_m, m.wall_contact_steps, m.time_s
            ),
            pass: m.reached && m.goal_error_m < 0.1 && m.wall_contact_steps == 0 && m.time_s < 75.0,
        });
    }
    if let Some(odometry) = row("husky odometry") {
        let m = &odometry.metrics;
        verdicts.push(Verdict {
            target: "odometry run believes it reached while truly far off".into(),
            measured: format!(
                "believed reached {}, truly {:.2} m off",
                m.believed_reached.unwrap_or(false),
                m.goal_error_m
            ),
            pass: m.believed_reached == Some(true) && !m.reached && m.goal_error_m > 1.0,
        });
    }
    verdicts
}

impl Report {
    /// The table as text.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "{:<27} {:>7} {:>7} {:>9} {:>9} {:>8} {:>10}\n",
            "run", "reached", "time s", "goal m", "max dev", "contacts", "1st turn"
        ));
        for r in &self.rows {
            let m = &r.metrics;
            let reached = match m.believed_reached {
                Some(believed) => format!("{}/{}", yes_no(m.reached), yes_no(believed)),
                None => yes_no(m.reached).to_string(),
            };
            out.push_str(&format!(
                "{:<27} {:>7} {:>7.2} {:>9.3} {:>9.3} {:>8} {:>10}\n",
                r.label,
                reached,
                m.time_s,
                m.goal_error_m,
                m.max_deviation_m,
                m.wall_contact_steps,
                m.first_turn_deg.map_or("-".into(), |t| format!("{t:.1}°"))
            ));
        }
        out.push_str("(odometry: reached truly / in its own belief)\n\n");
        out.push_str(&format!(
            "straight {:.0} m at {:.1} m/s: landing error {:.4} m, heading drift {:.3}°\n\n",
            self.straight.distance_m,
            self.straight.speed_m_s,
            self.straight.landing_error_m,
            self.straight.heading_drift_deg
        ));
        out.push_str("fidelity:\n");
        for v in &self.fidelity {
            out.push_str(&format!(
                "  [{}] {} — {}\n",
                if v.pass { "pass" } else { "FAIL" },
                v.target,
                v.measured
            ));
        }
        out
    }
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}
