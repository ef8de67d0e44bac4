//! Where the follower's pose comes from: seeded fixes are repeatable, dead reckoning is the
//! article's odometry run to the digit, the filter beats the fixes it fuses, and the
//! localization experiment tells its story.

use pathreel::run::{Record, run_all};
use pathreel::{Mode, RobotKind, RunSpec, Scenario};

fn closed(label: &str, robot: RobotKind, set: &[&str]) -> RunSpec {
    RunSpec::new(label, robot, Mode::Closed, set)
}

/// The metrics of the run labelled `label`.
fn metrics_of<'a>(runs: &'a [Record], label: &str) -> &'a pathreel::trace::Metrics {
    &runs
        .iter()
        .find(|r| r.label() == label)
        .unwrap_or_else(|| panic!("no run {label:?}"))
        .trace
        .metrics
}

fn simulate(scenario: &Scenario, specs: &[RunSpec]) -> Vec<Record> {
    run_all(scenario, specs).unwrap()
}

#[test]
fn a_seed_gives_the_same_trace_and_another_seed_another() {
    let scenario = Scenario::article().unwrap();
    let spec = |seed: &str| {
        closed(
            seed,
            RobotKind::Ideal,
            &["sensing.source=fixes", &format!("sensing.seed={seed}")],
        )
    };
    let runs = simulate(&scenario, &[spec("1"), spec("2")]);
    let again = simulate(&scenario, &[spec("1")]);
    assert_eq!(runs[0].trace.to_csv(), again[0].trace.to_csv());
    assert_ne!(runs[0].trace.to_csv(), runs[1].trace.to_csv());
}

#[test]
fn odometry_sensing_is_the_odometry_mode_to_the_digit() {
    let scenario = Scenario::article().unwrap();
    let runs = simulate(
        &scenario,
        &[
            RunSpec::new("mode", RobotKind::Husky, Mode::Odometry, &[]),
            closed("source", RobotKind::Husky, &["sensing.source=odometry"]),
        ],
    );
    assert_eq!(runs[0].trace.to_csv(), runs[1].trace.to_csv());
    assert_eq!(runs[0].trace.metrics, runs[1].trace.metrics);
}

#[test]
fn the_filter_beats_the_fixes_it_fuses_on_both_robots() {
    let scenario = Scenario::article().unwrap();
    let mut specs = Vec::new();
    for robot in [RobotKind::Ideal, RobotKind::Husky] {
        for source in ["fixes", "fused"] {
            let set = format!("sensing.source={source}");
            specs.push(closed(&format!("{robot:?} {source}"), robot, &[&set]));
        }
    }
    let runs = simulate(&scenario, &specs);
    for pair in runs.chunks(2) {
        let (fixes, fused) = (&pair[0].trace.metrics, &pair[1].trace.metrics);
        assert!(
            fused.estimate_error_rms_m < fixes.estimate_error_rms_m,
            "{}: fused {} vs fixes {}",
            pair[0].label(),
            fused.estimate_error_rms_m,
            fixes.estimate_error_rms_m
        );
        assert!(fused.reached && fused.wall_contact_steps == 0, "{fused:?}");
    }
}

/// The Husky on a good localizer (10 Hz, 0.05 m, 2°): at the default seed it reaches with no
/// contact; over ten seeds it never touches a wall and reaches in most. The follower stops only
/// once its fix is within the tolerance less the fixes' σ: without that margin the default seed
/// stops on a fix that falls inside the tolerance while the robot is outside it.
#[test]
fn a_good_localizer_keeps_the_husky_off_the_walls() {
    let scenario = Scenario::article().unwrap();
    let seeded = |seed: u64, extra: &[&str]| {
        let seed = format!("sensing.seed={seed}");
        let mut set = vec!["sensing.source=fixes", seed.as_str()];
        set.extend_from_slice(extra);
        closed(&format!("{seed} {extra:?}"), RobotKind::Husky, &set)
    };
    let mut specs: Vec<RunSpec> = (1..=10).map(|seed| seeded(seed, &[])).collect();
    specs.push(seeded(1, &["control.arrival_margin_sigma=0"]));
    let runs = simulate(&scenario, &specs);
    let (without_margin, runs) = runs.split_last().unwrap();
    let default_seed = &runs[0].trace.metrics;
    assert!(
        default_seed.reached && default_seed.wall_contact_steps == 0,
        "{default_seed:?}"
    );
    assert!(runs.iter().all(|r| r.trace.metrics.wall_contact_steps == 0));
    let reached = runs.iter().filter(|r| r.trace.metrics.reached).count();
    assert!(reached >= 7, "reached in {reached} of 10 seeds");
    assert!(
        runs.iter()
            .all(|r| r.trace.metrics.believed_reached == Some(true))
    );
    let without_margin = &without_margin.trace.metrics;
    assert_eq!(without_margin.believed_reached, Some(true));
    assert!(!without_margin.reached, "{without_margin:?}");
}

#[test]
fn the_localization_experiment_tells_its_story() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/localization.toml");
    let scenario = pathreel::run::load_scenario(Some(&path), &[]).unwrap();
    let runs = simulate(&scenario, &scenario.runs);
    let m = |label: &str| metrics_of(&runs, label);
    assert!(m("truth").reached);
    for fooled in ["odometry", "encoders", "poor fixes"] {
        let metrics = m(fooled);
        assert_eq!(metrics.believed_reached, Some(true), "{fooled}");
        assert!(!metrics.reached, "{fooled}: {metrics:?}");
    }
    assert!(m("odometry").goal_error_m > 10.0 && m("encoders").goal_error_m > 5.0);
    let fused = m("poor fixes + odometry");
    assert!(fused.reached && fused.wall_contact_steps == 0, "{fused:?}");
    assert!(fused.estimate_error_rms_m < m("poor fixes").estimate_error_rms_m);
}

#[test]
fn the_amcl_scenario_sets_amcl_beside_the_truth_and_dead_reckoning() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/amcl.toml");
    let scenario = pathreel::run::load_scenario(Some(&path), &[]).unwrap();
    let runs = simulate(&scenario, &scenario.runs);
    let m = |label: &str| metrics_of(&runs, label);
    assert!(m("truth").reached);
    let dead = m("encoders");
    assert!(!dead.reached && dead.wall_contact_steps > 0, "{dead:?}");
    let amcl = m("AMCL on the LMS1xx");
    assert!(amcl.reached && amcl.wall_contact_steps == 0, "{amcl:?}");
    assert!(amcl.estimate_error_rms_m < 0.25, "{amcl:?}");
    assert!(amcl.estimate_yaw_error_rms_deg < 3.0, "{amcl:?}");
    let counts = amcl.particles.expect("a particle filter's counts");
    assert!(counts.min >= 500 && counts.max <= 2000, "{counts:?}");
    // The trace's CSV carries the particle count; the truth's has no such column.
    let csv = runs[2].trace.to_csv();
    assert!(
        csv.lines().next().unwrap().ends_with(",particles"),
        "{csv:.200}"
    );
    assert!(!runs[0].trace.to_csv().contains("particles"));
    // A trace file keeps the filter's record, all but the particle clouds drawn in the clip.
    let record = &runs[2];
    let back = pathreel::Trace::from_file(&record.trace.to_file(), &record.plan, &record.scenario)
        .unwrap();
    let (mut kept, read) = (
        record.trace.filter.clone().unwrap(),
        back.filter.clone().unwrap(),
    );
    assert!(!kept.clouds.is_empty() && read.clouds.is_empty());
    kept.clouds.clear();
    assert_eq!(read, kept);
    assert_eq!(back.metrics.particles, amcl.particles);
}

#[test]
fn amcl_on_a_lidar_localizes_the_robot_through_the_warehouse() {
    // pathreel's warehouse (walls all round and between the shelves), the LMS1xx, Nav2's
    // settings; the particles start around the true start.
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/warehouse.toml"
    );
    let scenario = Scenario::load(Some(std::path::Path::new(file)), &[]).unwrap();
    let amcl = ["sensing.source=amcl"];
    let runs = simulate(
        &scenario,
        &[
            closed("amcl", RobotKind::Ideal, &amcl),
            closed("again", RobotKind::Ideal, &amcl),
            closed("seed", RobotKind::Ideal, &[amcl[0], "sensing.seed=2"]),
        ],
    );
    let m = &runs[0].trace.metrics;
    assert!(m.reached && m.wall_contact_steps == 0, "{m:?}");
    // Nav2's own localisation system test accepts 0.25 m.
    assert!(m.estimate_error_rms_m > 0.0, "{m:?}");
    assert!(m.estimate_error_rms_m < 0.25, "{m:?}");
    assert_eq!(runs[0].trace.to_csv(), runs[1].trace.to_csv(), "seeded");
    assert_ne!(runs[0].trace.to_csv(), runs[2].trace.to_csv());
}

#[test]
fn nav2s_beam_model_localizes_the_robot_through_the_warehouse_too() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/warehouse.toml"
    );
    let scenario = Scenario::load(Some(std::path::Path::new(file)), &[]).unwrap();
    let field = ["sensing.source=amcl"];
    let beam = [field[0], "sensing.amcl.laser_model_type=\"beam\""];
    let runs = simulate(
        &scenario,
        &[
            closed("field", RobotKind::Ideal, &field),
            closed("beam", RobotKind::Ideal, &beam),
        ],
    );
    let (f, b) = (&runs[0].trace.metrics, &runs[1].trace.metrics);
    assert!(b.reached && b.wall_contact_steps == 0, "{b:?}");
    assert!(
        b.estimate_error_rms_m > 0.0 && b.estimate_error_rms_m < 0.25,
        "{b:?}"
    );
    // Another model: another estimate.
    assert_ne!(b.estimate_error_rms_m, f.estimate_error_rms_m);
    eprintln!(
        "warehouse, AMCL: likelihood field {:.3} m RMS, beam model {:.3} m RMS",
        f.estimate_error_rms_m, b.estimate_error_rms_m
    );
}

#[test]
fn bad_amcl_keys_are_named() {
    let error = |set: &str| {
        Scenario::load(None, &[set.to_string()])
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = error("sensing.amcl.min_particles=3000");
    assert!(
        e.contains("sensing.amcl.min_particles") && e.contains("max_particles"),
        "{e}"
    );
    let e = error("sensing.amcl.max_beams=0");
    assert!(e.contains("sensing.amcl.max_beams"), "{e}");
    let e = error("sensing.amcl.laser_model_type=\"gaussian\"");
    assert!(
        e.contains("laser_model_type") && e.contains("likelihood_field") && e.contains("beam"),
        "{e}"
    );
    let e = error("sensing.lidar.model=\"velodyne\"");
    assert!(e.contains("lms1xx") && e.contains("lds-01"), "{e}");
    let e = error("sensing.lidar.range_min=40");
    assert!(
        e.contains("sensing.lidar.range_min") && e.contains("range_max"),
        "{e}"
    );
}

#[test]
fn amcl_runs_go_out_in_the_mcap_with_their_scans_and_estimates() {
    use pathreel::logs::msgs;
    use pathreel::sensing::lidar::{RayGrid, ScanNoise};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/amcl.toml");
    let scenario = pathreel::run::load_scenario(Some(&path), &[]).unwrap();
    let amcl: Vec<RunSpec> = scenario.runs.iter().skip(2).cloned().collect();
    let record = simulate(&scenario, &amcl).remove(0);
    let filter = record.trace.filter.as_ref().unwrap();
    let bytes = pathreel::export::mcap_bytes(std::slice::from_ref(&record), false)
        .unwrap()
        .0;
    let (mut scans, mut estimates) = (Vec::new(), Vec::new());
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message.channel.schema.as_ref().unwrap().name.clone();
        match message.channel.topic.as_str() {
            "/runs/AMCL_on_the_LMS1xx/scan" => {
                assert_eq!(schema, msgs::LASER_SCAN);
                scans.push(msgs::decode_laser_scan(&message.data).unwrap());
            }
            "/runs/AMCL_on_the_LMS1xx/amcl_pose" => {
                assert_eq!(schema, msgs::POSE_COVARIANCE_STAMPED);
                estimates.push(msgs::decode_pose(&schema, &message.data).unwrap());
            }
            _ => {}
        }
    }
    // A scan for every one the run's scanner took, each of the LMS1xx's 720 rays.
    assert_eq!(scans.len(), filter.scans.len());
    let spec = record.scenario.sensing.lidar.figures();
    let world = RayGrid::new(&record.plan.grid, record.plan.cell_size_m);
    for (k, (stamp, frame, ranges)) in scans.iter().enumerate().step_by(97) {
        let (t, number) = filter.scans[k];
        assert_eq!(frame, "AMCL_on_the_LMS1xx/base_link");
        // A zero stamp reads back as none.
        assert_eq!(stamp.unwrap_or(0), (t * 1e9).round() as i64);
        assert_eq!(ranges.len(), 720);
        // The readings the scanner gave: its noise from the run's seed and the scan's number.
        let truth = record.trace.sample_at(t).pose;
        let again = spec.scan(
            &world,
            truth,
            ScanNoise::new(record.scenario.sensing.seed, number),
        );
        for (sent, read) in ranges.iter().zip(&again) {
            assert_eq!(*sent, *read as f32, "scan {k}");
        }
        // The warehouse is walled all round, within the LMS1xx's 30 m: most rays return.
        assert!(
            ranges.iter().filter(|r| r.is_finite()).count() > 360,
            "scan {k}"
        );
    }
    // An estimate at each update, in the map frame, near the truth then.
    assert_eq!(estimates.len(), filter.updates.len());
    for (sent, &(t, pose, _)) in estimates.iter().zip(&filter.updates) {
        assert_eq!(sent.frame, "map");
        assert!(sent.pose.distance_to(pose.position()) < 1e-9);
        assert!(
            sent.pose
                .distance_to(record.trace.sample_at(t).pose.position())
                < 0.5
        );
    }
    assert!(
        filter
            .updates
            .iter()
            .all(|(_, _, c)| c[0] > 0.0 && c[2] > 0.0 && c[3] > 0.0)
    );
}

#[test]
fn the_clip_draws_the_scan_returns_and_the_particles_where_asked() {
    use pathreel::render::{Comparison, ComparisonRenderer, RenderOptions};
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/warehouse.toml"
    );
    let frame = |sets: &[&str]| {
        let mut all = vec!["sensing.source=amcl"];
        all.extend_from_slice(sets);
        let sets: Vec<String> = all.iter().map(|s| s.to_string()).collect();
        let scenario = Scenario::load(Some(std::path::Path::new(file)), &sets).unwrap();
        let records = simulate(&scenario, &[closed("amcl", RobotKind::Ideal, &[])]);
        let comparison = Comparison::new(records).unwrap();
        let options = RenderOptions {
            width: 480,
            height: 240,
            ..RenderOptions::default()
        };
        let mut renderer = ComparisonRenderer::new(&comparison, options).unwrap();
        renderer.render(20.0).unwrap().rgba
    };
    // The returns' red (228, 26, 28), nearly opaque: the goal's mark on the map is the only
    // other red.
    let red = |rgba: &[u8]| {
        rgba.chunks(4)
            .filter(|p| p[0] > 170 && p[1] < 90 && p[2] < 90)
            .count()
    };
    let both = frame(&[]);
    let particles_only = frame(&["render.lidar=false"]);
    let neither = frame(&["render.lidar=false", "render.particles=false"]);
    assert!(
        red(&both) > red(&particles_only) + 100,
        "{} red pixels with the returns, {} without",
        red(&both),
        red(&particles_only)
    );
    assert_eq!(red(&particles_only), red(&neither));
    let changed = particles_only
        .chunks(4)
        .zip(neither.chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed > 50, "the particles change {changed} pixels");
}
