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

#[test]
fn nav2s_followers_reach_without_touching_on_the_article_map_and_through_the_narrow_gap() {
    use RobotKind::Husky;
    // Nav2's defaults at Nav2's goal tolerance, through the gap of 0.2 m each side of the Husky,
    // its twists turned into wheel speeds as Clearpath's base controller does.
    let narrow = [NARROW, "control.goal_tolerance_m=0.25"];
    let specs = [
        spec(Husky, "regulated_pure_pursuit", &[]),
        spec(Husky, "mppi", &[]),
        spec(Husky, "regulated_pure_pursuit", &narrow),
        spec(Husky, "mppi", &narrow),
    ];
    let records = simulate(&specs);
    for (spec, record) in specs.iter().zip(&records) {
        let m = &record.trace.metrics;
        assert!(m.reached, "{}: {m:?}", spec.label);
        assert_eq!(m.wall_contact_steps, 0, "{}: {m:?}", spec.label);
        assert_eq!(
            record.trace.controller,
            spec.label.split(' ').nth(1).unwrap()
        );
    }
    // Driven over the bare tread, the skid-steered Husky turns less than RPP commands, and at
    // the gap's first corner its footprint comes onto the wall.
    let bare = [
        NARROW,
        "control.goal_tolerance_m=0.25",
        "control.wheel_separation_multiplier=1",
    ];
    let bare = simulate(&[spec(Husky, "regulated_pure_pursuit", &bare)]);
    assert!(
        !bare[0].trace.metrics.reached,
        "{:?}",
        bare[0].trace.metrics
    );
}

#[test]
fn mppi_is_seeded_the_same_seed_the_same_run() {
    let short = ["control.timeout_s=8"];
    let seeded = |seed: &str| {
        let set = [short[0], seed];
        simulate(&[spec(RobotKind::Ideal, "mppi", &set)]).remove(0)
    };
    let (a, b) = (seeded("control.mppi.seed=1"), seeded("control.mppi.seed=1"));
    assert_eq!(a.trace.to_csv(), b.trace.to_csv());
    let c = seeded("control.mppi.seed=2");
    assert_ne!(
        a.trace.to_csv(),
        c.trace.to_csv(),
        "another seed, other samples"
    );
    assert!(a.trace.metrics.control_steps == 160 && !a.trace.metrics.reached);
}

#[test]
fn a_nav2_params_file_sets_the_follower_and_the_scenario_wins() {
    let fixture = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/nav2/nav2_params.yaml"
    );
    let set = |extra: &[&str]| {
        let mut sets = vec![format!("control.nav2_params={fixture}")];
        sets.extend(extra.iter().map(|s| s.to_string()));
        Scenario::load(None, &sets).unwrap()
    };
    let s = set(&[]);
    let c = &s.control;
    assert_eq!(c.follower, pathreel::scenario::FollowerKind::Mppi);
    assert_eq!(
        (c.rate_hz, c.goal_tolerance_m, c.prune_distance_m),
        (20.0, 0.2, 1.8)
    );
    assert_eq!(
        (c.mppi.time_steps, c.mppi.batch_size, c.mppi.vx_max),
        (40, 500, 0.6)
    );
    assert_eq!(c.mppi.critics.len(), 4);
    assert_eq!(c.mppi.CostCritic.cost_weight, 4.0);
    assert_eq!(c.mppi.GoalCritic.threshold_to_consider, 1.2);
    // Keys the file leaves out keep pathreel's (nav2_bringup's) defaults.
    assert_eq!(c.mppi.vx_std, 0.2);
    assert_eq!(c.costmap.robot_radius, Some(0.4));
    assert_eq!(
        (c.costmap.inflation_radius, c.costmap.cost_scaling_factor),
        (0.8, 4.0)
    );
    for unused in ["FollowPath.visualize", "CostCritic.inflation_layer_name"] {
        assert!(
            s.warnings.iter().any(|w| w.contains(unused)),
            "{unused} not listed: {:?}",
            s.warnings
        );
    }
    let s = set(&[
        "control.mppi.batch_size=300",
        "control.goal_tolerance_m=0.1",
    ]);
    assert_eq!(
        (s.control.mppi.batch_size, s.control.goal_tolerance_m),
        (300, 0.1)
    );
    let s = set(&["control.nav2_controller=Precise"]);
    let c = &s.control;
    assert_eq!(
        c.follower,
        pathreel::scenario::FollowerKind::RegulatedPurePursuit
    );
    assert_eq!(c.regulated_pure_pursuit.max_linear_vel, 0.4);
    assert_eq!(c.regulated_pure_pursuit.lookahead_dist, 0.5);
}
