//! The followers beyond the article, on both robots and both maps: what issue-level claims they
//! must meet, pinned. Every run goes through the library as `pathreel run --set …` would.

use pathreel::run::{Record, run_all};
use pathreel::trace::Metrics;
use pathreel::{Mode, RobotKind, RunSpec, Scenario};

const NARROW: &str = "map.cell_size_m=1.09";

fn spec(robot: RobotKind, follower: &str, extra: &[&str]) -> RunSpec {
    let set = format!("control.follower={follower}");
    let mut sets = vec![set.as_str()];
    sets.extend_from_slice(extra);
    let label = format!("{} {follower} {}", robot.as_str(), extra.join(" "));
    RunSpec::new(&label, robot, Mode::Closed, &sets)
}

fn simulate(specs: &[RunSpec]) -> Vec<Record> {
    run_all(&Scenario::article().unwrap(), specs).unwrap()
}

fn metrics<'a>(records: &'a [Record], label: &str) -> &'a Metrics {
    &records
        .iter()
        .find(|r| r.label() == label)
        .unwrap_or_else(|| panic!("no run {label}"))
        .trace
        .metrics
}

#[test]
fn line_followers_beat_the_heading_follower_on_both_robots_and_pass_the_narrow_gap() {
    use RobotKind::*;
    let mut specs = Vec::new();
    for robot in [Ideal, Husky] {
        for follower in ["heading", "pure_pursuit", "stanley"] {
            specs.push(spec(robot, follower, &[]));
            specs.push(spec(robot, follower, &[NARROW]));
        }
    }
    let records = simulate(&specs);
    for robot in [Ideal, Husky] {
        let heading = metrics(&records, &spec(robot, "heading", &[]).label);
        // The article's follower, unchanged: 0.331 m (ideal) and 0.302 m (Husky).
        assert!(heading.reached && heading.wall_contact_steps == 0);
        for follower in ["pure_pursuit", "stanley"] {
            let m = metrics(&records, &spec(robot, follower, &[]).label);
            assert!(m.reached, "{robot:?} {follower}: {m:?}");
            assert_eq!(m.wall_contact_steps, 0, "{robot:?} {follower}");
            assert!(m.goal_error_m < 0.1, "{robot:?} {follower}: {m:?}");
            assert!(
                m.max_deviation_m < heading.max_deviation_m,
                "{robot:?} {follower}: {} vs heading {}",
                m.max_deviation_m,
                heading.max_deviation_m
            );
            let narrow = metrics(&records, &spec(robot, follower, &[NARROW]).label);
            assert!(narrow.reached, "{robot:?} {follower} narrow: {narrow:?}");
            assert_eq!(
                narrow.wall_contact_steps, 0,
                "{robot:?} {follower} narrow: {narrow:?}"
            );
        }
        let narrow_heading = metrics(&records, &spec(robot, "heading", &[NARROW]).label);
        assert!(
            narrow_heading.wall_contact_steps > 0,
            "the heading follower touches in the narrow gap: {narrow_heading:?}"
        );
    }
}

#[test]
fn a_goal_heading_is_reached_closed_loop_on_both_robots() {
    use RobotKind::*;
    let mut specs = Vec::new();
    for robot in [Ideal, Husky] {
        for follower in ["heading", "pure_pursuit", "stanley"] {
            specs.push(spec(robot, follower, &["control.goal_heading_deg=180"]));
        }
    }
    for record in simulate(&specs) {
        let m = &record.trace.metrics;
        assert!(m.reached, "{}: {m:?}", record.label());
        let error = m
            .goal_heading_error_deg
            .expect("a goal heading was asked for");
        assert!(error.abs() < 2.0, "{}: {error}°", record.label());
        assert!((m.final_yaw_deg.abs() - 180.0).abs() < 2.0, "{m:?}");
    }
    let plain = simulate(&[spec(Ideal, "heading", &[])]);
    assert_eq!(plain[0].trace.metrics.goal_heading_error_deg, None);
}

#[test]
fn the_ideal_robot_results_are_pinned_to_the_bit() {
    // Pure arithmetic: the same numbers on every run (and rerun here to show it).
    let specs = [
        spec(RobotKind::Ideal, "pure_pursuit", &[]),
        spec(RobotKind::Ideal, "stanley", &[]),
        spec(RobotKind::Ideal, "pure_pursuit", &[NARROW]),
        spec(RobotKind::Ideal, "stanley", &[NARROW]),
    ];
    let first = simulate(&specs);
    let again = simulate(&specs);
    for (a, b) in first.iter().zip(&again) {
        assert_eq!(a.trace.to_csv(), b.trace.to_csv(), "{}", a.label());
    }
    let pinned: Vec<String> = first
        .iter()
        .map(|r| {
            let m = &r.trace.metrics;
            format!(
                "{} {} {:?} {:?}",
                r.label().trim(),
                m.control_steps,
                m.goal_error_m,
                m.max_deviation_m
            )
        })
        .collect();
    assert_eq!(
        pinned,
        [
            "ideal pure_pursuit 1099 0.09835537604596344 0.08210854178129878",
            "ideal stanley 1265 0.09429417469791294 0.10317709366632499",
            "ideal pure_pursuit map.cell_size_m=1.09 811 0.09386332426040271 0.08218456461060697",
            "ideal stanley map.cell_size_m=1.09 975 0.0982793413654048 0.10326687268382706",
        ]
    );
}
