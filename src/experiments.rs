//! The article's whole experiment: every run, the straight-line check, and the fidelity verdicts.

use serde::Serialize;

use crate::error::Result;
use crate::model::RobotModel;
use crate::plan::{Grid, Path, Plan};
use crate::planar::{Pose2, WheelSpeeds, wrap};
use crate::run::{Record, run_all};
use crate::scenario::{FollowerKind, Mode, RobotKind, RunSpec, Scenario};
use crate::sim::{HuskyRobot, Robot};
use crate::trace::{Metrics, Trace};

/// The article's runs, then each follower on the article's map and on the narrow gap, in
/// report order.
pub fn article_runs() -> Vec<RunSpec> {
    use Mode::*;
    use RobotKind::*;
    let mut runs = vec![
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
    ];
    let followers = [FollowerKind::PurePursuit, FollowerKind::Stanley];
    for follower in followers {
        for robot in [Husky, Ideal] {
            let set = format!("control.follower={}", follower.as_str());
            let label = format!("{} closed {}", robot.as_str(), follower.as_str());
            runs.push(RunSpec::new(&label, robot, Closed, &[&set]));
        }
    }
    for follower in [FollowerKind::Heading].into_iter().chain(followers) {
        for robot in [Husky, Ideal] {
            let set = format!("control.follower={}", follower.as_str());
            let label = format!("{} narrow {}", robot.as_str(), follower.as_str());
            runs.push(RunSpec::new(
                &label,
                robot,
                Closed,
                &[&set, NARROW_GAP_CELL_SIZE],
            ));
        }
    }
    runs
}

/// The narrow-gap experiment's one change to the article: cells of 1.09 m leave 0.2 m each side
/// of the Husky's 0.69 m body in the one-cell gap (`assets/scenarios/narrow_gap.toml`).
pub const NARROW_GAP_CELL_SIZE: &str = "map.cell_size_m=1.09";

/// The straight-line check: the Husky's landing error after a straight at cruise speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StraightCheck {
    /// Length of the straight (m).
    pub distance_m: f64,
    /// Commanded speed (m/s).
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
        start_yaw_rad: None,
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
        heading_drift_deg: wrap(end.yaw - start.yaw).to_degrees(),
    })
}

/// One row of the experiments table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The run's label.
    pub label: String,
    /// The run's metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Time of the first wall contact (s), if any.
    pub first_contact_s: Option<f64>,
    /// Position at the first wall contact (m), if any.
    pub first_contact_at: Option<[f64; 2]>,
    /// Recoveries its navigator ran (clearing, Spin, Wait, BackUp), in order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub recoveries: Vec<&'static str>,
}

impl Row {
    /// The row of one run's record.
    pub fn of(record: &Record) -> Self {
        Self::new(record.label(), &record.trace)
    }

    /// The row of a labelled trace.
    pub fn new(label: &str, trace: &Trace) -> Self {
        let first = trace.samples.iter().find(|s| s.contact_steps > 0);
        Row {
            label: label.into(),
            metrics: trace.metrics.clone(),
            first_contact_s: first.map(|s| s.t_s),
            first_contact_at: first.map(|s| s.pose.position()),
            recoveries: trace.navigation.recoveries.iter().map(|r| r.kind).collect(),
        }
    }
}

/// A fidelity target and whether the runs meet it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// What is required, in words.
    pub target: String,
    /// What was measured, in words.
    pub measured: String,
    /// Whether the target is met.
    pub pass: bool,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// One row per run.
    pub rows: Vec<Row>,
    /// The 17 m straight-line check.
    pub straight: StraightCheck,
    /// The fidelity verdicts.
    pub fidelity: Vec<Verdict>,
}

/// Runs the article's experiment on `base` and judges the Husky against SPEC's fidelity targets.
pub fn article_report(base: &Scenario) -> Result<Report> {
    runs_report(base, &article_runs())
}

/// Runs `specs` on `base` and judges them like the article's runs: verdicts apply to the runs
/// labelled as the article's are, on the article's map.
pub fn runs_report(base: &Scenario, specs: &[RunSpec]) -> Result<Report> {
    let records = run_all(base, specs)?;
    let rows: Vec<Row> = records.iter().map(Row::of).collect();
    let straight = straight_check(base, 17.0)?;
    let fidelity = judge(base, &rows, &straight);
    Ok(Report {
        rows,
        straight,
        fidelity,
    })
}

/// Whether `scenario` names runs of its own: `[[runs]]` other than the embedded default's.
/// Then the table and the figures are of those runs; else they are the article's.
pub fn has_own_runs(scenario: &Scenario) -> bool {
    Scenario::article().map_or(true, |article| article.runs != scenario.runs)
}

/// The report of `base`: of its own runs (see [`has_own_runs`]), else the article's.
pub fn report(base: &Scenario) -> Result<Report> {
    if has_own_runs(base) {
        runs_report(base, &base.runs)
    } else {
        article_report(base)
    }
}

/// Whether `scenario` has the article's map (its rows and cell size): the verdicts about the
/// wall column, the gap and the first corner only make sense there.
pub fn is_article_map(scenario: &Scenario) -> bool {
    Scenario::article().is_ok_and(|article| {
        article.map.rows == scenario.map.rows && article.map.cell_size_m == scenario.map.cell_size_m
    })
}

fn judge(base: &Scenario, rows: &[Row], straight: &StraightCheck) -> Vec<Verdict> {
    let row = |label: &str| rows.iter().find(|r| r.label == label);
    let mut verdicts = vec![Verdict {
        target: format!(
            "straight {:.0} m at {:.1} m/s lands within 0.05 m",
            straight.distance_m, straight.speed_m_s
        ),
        measured: format!("{:.4} m", straight.landing_error_m),
        pass: straight.landing_error_m < 0.05,
    }];
    if !is_article_map(base) {
        return verdicts;
    }
    if let Some(open) = row("husky open") {
        let turn = open.metrics.first_turn_deg.unwrap_or(f64::NAN);
        verdicts.push(Verdict {
            target: "first 45° open-loop turn clearly short (< 40°)".into(),
            measured: format!("{turn:.1}°"),
            pass: first_turn_clearly_short(turn),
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

/// The first turn is commanded at 45°: "clearly short" is under 40° of turning, either way round
/// (a clockwise turn reports a negative angle).
fn first_turn_clearly_short(turn_deg: f64) -> bool {
    turn_deg.abs() < 40.0
}

impl Report {
    /// The table as text.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "{:<27} {:>7} {:>7} {:>9} {:>9} {:>8} {:>9} {:>8} {:>10}\n",
            "run",
            "reached",
            "time s",
            "goal m",
            "max dev",
            "contacts",
            "contact s",
            "est rms",
            "1st turn"
        ));
        // Where a navigator recovered, the table gains a column of its recoveries.
        let recovered = self.rows.iter().any(|r| !r.recoveries.is_empty());
        if recovered {
            out.insert_str(out.len() - 1, "  recoveries");
        }
        for r in &self.rows {
            let m = &r.metrics;
            let reached = match m.believed_reached {
                Some(believed) if believed != m.reached => {
                    format!("{}/{}", yes_no(m.reached), yes_no(believed))
                }
                _ => yes_no(m.reached).to_string(),
            };
            out.push_str(&format!(
                "{:<27} {:>7} {:>7.2} {:>9.3} {:>9.3} {:>8} {:>9.2} {:>8.3} {:>10}\n",
                r.label,
                reached,
                m.time_s,
                m.goal_error_m,
                m.max_deviation_m,
                m.wall_contact_steps,
                m.wall_contact_s,
                m.estimate_error_rms_m,
                m.first_turn_deg.map_or("-".into(), |t| format!("{t:.1}°"))
            ));
            if recovered {
                let list = if r.recoveries.is_empty() {
                    "-".to_string()
                } else {
                    r.recoveries.join(", ")
                };
                out.insert_str(out.len() - 1, &format!("  {list}"));
            }
        }
        out.push_str(
            "(reached truly / in its own belief, where they differ; contacts: physics steps for \
             the Husky, control ticks for the ideal robot; contact s: seconds touching a wall, \
             for both; est rms: the pose the follower was given against the truth)\n\n",
        );
        out.push_str(&format!(
            "straight {:.0} m at {:.1} m/s: landing error {:.4} m, heading drift {:.3}°\n\n",
            self.straight.distance_m,
            self.straight.speed_m_s,
            self.straight.landing_error_m,
            self.straight.heading_drift_deg
        ));
        out.push_str("fidelity:\n");
        if self.fidelity.len() == 1 {
            out.push_str(
                "  (the wall, gap and first-corner verdicts are for the article's runs on the \
                 article's map)\n",
            );
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clockwise_short_turn_is_short_too() {
        assert!(first_turn_clearly_short(17.2));
        assert!(first_turn_clearly_short(-17.2));
        assert!(!first_turn_clearly_short(45.0));
        assert!(!first_turn_clearly_short(-45.0));
        assert!(!first_turn_clearly_short(f64::NAN));
    }

    #[test]
    fn map_verdicts_only_on_the_article_map() {
        let article = Scenario::article().unwrap();
        assert!(is_article_map(&article));
        let wider = Scenario::load(None, &["map.cell_size_m=2.0".into()]).unwrap();
        assert!(!is_article_map(&wider));
        let straight = StraightCheck {
            distance_m: 17.0,
            speed_m_s: 0.8,
            landing_error_m: 0.01,
            heading_drift_deg: 0.0,
        };
        let open = Row {
            label: "husky open".into(),
            metrics: Metrics {
                first_turn_deg: Some(-17.0),
                goal_error_m: 17.0,
                ..Default::default()
            },
            first_contact_s: Some(20.0),
            first_contact_at: Some([14.0, 14.0]),
            recoveries: Vec::new(),
        };
        let rows = [open];
        let all = judge(&article, &rows, &straight);
        assert!(all.len() > 1 && all[1].pass, "{all:?}");
        let custom = judge(&wider, &rows, &straight);
        assert_eq!(custom.len(), 1, "only the straight check: {custom:?}");
        let report = Report {
            rows: rows.to_vec(),
            straight,
            fidelity: custom,
        };
        assert!(
            report
                .to_text()
                .contains("article's runs on the article's map")
        );
    }
}
