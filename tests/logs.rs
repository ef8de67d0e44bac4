//! Logged runs: a robot's trajectory from a CSV or a ROS 2 bag beside the simulated runs, and
//! every run out as MCAP. The tests marked "Python" read and write bags with tools pathreel did
//! not write (rosbags, and Foxglove's mcap and mcap-ros2-support): `.ci/run` installs them into
//! `target/pyvenv`; without them those tests say plainly that they did not run (under `CI` they
//! fail).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{input_error, pathreel};
use pathreel::render::{Comparison, ComparisonRenderer, PanelKind, RenderOptions};
use pathreel::run::{execute, load_scenario, run_all};
use pathreel::{Mode, Record, RobotKind, RunSpec, Scenario};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The Husky's closed-loop run on the article's map.
fn husky_closed() -> Record {
    let scenario = Scenario::article().unwrap();
    let spec = RunSpec::new("husky closed", RobotKind::Husky, Mode::Closed, &[]);
    execute(&spec, &scenario).unwrap()
}

/// The comparison frame of `records` at `t_s`, and where its panels are.
fn frame_of(
    records: Vec<Record>,
    [width, height]: [u32; 2],
    t_s: f64,
) -> (pathreel::render::Frame, Vec<(PanelKind, [u32; 4])>) {
    let comparison = Comparison::new(records).unwrap();
    let options = RenderOptions {
        width,
        height,
        ..RenderOptions::default()
    };
    let mut renderer = ComparisonRenderer::new(&comparison, options).unwrap();
    (renderer.render(t_s).unwrap(), renderer.panels().to_vec())
}

/// A scenario file in `dir` with these `[[runs]]` tables (TOML text) on the article.
fn scenario_file(dir: &Path, runs: &str) -> PathBuf {
    let path = dir.join("scenario.toml");
    std::fs::write(&path, runs).unwrap();
    path
}

fn simulated_and(log_runs: &str) -> String {
    format!(
        "[[runs]]\nlabel = \"husky closed\"\nrobot = \"husky\"\nmode = \"closed\"\n\n{log_runs}"
    )
}

fn log_run(label: &str, log: &str, extra: &str) -> String {
    format!(
        "[[runs]]\nlabel = \"{label}\"\nrobot = \"husky\"\nmode = \"log\"\nlog = \"{log}\"\n{extra}\n"
    )
}

/// The metrics of a logged copy of a run match the run's: reached, time within 0.05 s, goal
/// error and largest deviation within 5 mm, and the same footprint contact.
fn assert_same_run(simulated: &Record, logged: &Record) {
    let (s, l) = (&simulated.trace.metrics, &logged.trace.metrics);
    let label = logged.label();
    assert_eq!(logged.trace.mode, Mode::Log);
    assert_eq!(s.reached, l.reached, "{label}");
    assert!(
        (s.time_s - l.time_s).abs() < 0.05,
        "{label}: {} vs {}",
        s.time_s,
        l.time_s
    );
    assert!((s.goal_error_m - l.goal_error_m).abs() < 0.005, "{label}");
    assert!(
        (s.max_deviation_m - l.max_deviation_m).abs() < 0.005,
        "{label}"
    );
    assert!(
        (s.footprint_contact_s - l.footprint_contact_s).abs() < 0.05,
        "{label}"
    );
    assert_eq!(l.log_gaps, Some(0), "{label}");
}

#[test]
fn a_csv_log_of_the_husky_is_a_run_like_the_others_and_its_wheels_turn() {
    let dir = tempfile::tempdir().unwrap();
    let simulated = husky_closed();
    std::fs::write(dir.path().join("husky.csv"), simulated.trace.to_csv()).unwrap();
    let path = scenario_file(
        dir.path(),
        &simulated_and(&log_run("logged", "husky.csv", "")),
    );
    let scenario = load_scenario(Some(&path), &[]).unwrap();
    let records = run_all(&scenario, &scenario.runs).unwrap();
    assert_same_run(&records[0], &records[1]);
    let logged = &records[1].trace;
    assert_eq!(logged.samples.len(), simulated.trace.samples.len());
    for (a, b) in logged.samples.iter().zip(&simulated.trace.samples) {
        assert_eq!((a.t_s, a.pose), (b.t_s, b.pose));
    }
    // The wheels turn with the distance each side drove: the left front wheel's rotation about
    // its axle after the run is its side's distance over the radius (mod a turn).
    let model = pathreel::model::RobotModel::for_scenario(&scenario).unwrap();
    let wheels = model.drive_wheels_of(&scenario.robot).unwrap();
    let joint = &model.joints[wheels.left[0]];
    let link = joint.child;
    let (first, last) = (&logged.samples[0], logged.samples.last().unwrap());
    let rotation = |s: &pathreel::trace::Sample| {
        let [x, y, z, w] = s.links[link].rotation;
        glam::Quat::from_xyzw(x, y, z, w)
    };
    let chassis = |s: &pathreel::trace::Sample| glam::Quat::from_rotation_z(s.pose.yaw as f32);
    let spin = |s| (chassis(s).inverse() * rotation(s)).to_axis_angle();
    let (_, start_angle) = spin(first);
    let (axis, end_angle) = spin(last);
    assert!(
        start_angle.abs() < 1e-3,
        "at rest at the start: {start_angle}"
    );
    assert!(axis.y.abs() > 0.99, "about the axle: {axis}");
    let mut left = 0.0;
    for pair in logged.samples.windows(2) {
        left += pair[0].wheels.left * (pair[1].t_s - pair[0].t_s);
    }
    let expected = (left / f64::from(wheels.radius_m)).rem_euclid(std::f64::consts::TAU);
    let got = f64::from(if axis.y > 0.0 { end_angle } else { -end_angle })
        .rem_euclid(std::f64::consts::TAU);
    let apart = (expected - got).abs();
    assert!(
        apart.min(std::f64::consts::TAU - apart) < 0.05,
        "wheel angle {got} rad, distance says {expected} rad"
    );
}

/// `pathreel export --mcap OUT` of the four-run scenario; what it printed.
fn export_four_runs(out: &Path) -> String {
    export(&root().join("assets/scenarios/four_runs.toml"), out)
}

/// `pathreel --scenario SCENARIO export --mcap OUT`; what it printed.
fn export(scenario: &Path, out: &Path) -> String {
    let done = pathreel(&[
        "--scenario",
        scenario.to_str().unwrap(),
        "export",
        "--mcap",
        out.to_str().unwrap(),
    ]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    String::from_utf8(done.stdout).unwrap()
}

#[test]
fn the_export_reads_back_as_logged_runs_within_float_precision_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let four = root().join("assets/scenarios/four_runs.toml");
    let out = dir.path().join("runs.mcap");
    let printed = export_four_runs(&out);
    assert!(printed.contains("/runs/closed_loop/odom"), "{printed}");
    let scenario = load_scenario(Some(&four), &[]).unwrap();
    let records = run_all(&scenario, &scenario.runs).unwrap();
    let names =
        pathreel::export::topic_names(&records.iter().map(Record::label).collect::<Vec<_>>());
    let mut runs = String::new();
    for name in &names {
        runs.push_str(&log_run(
            &format!("{name} odom"),
            "runs.mcap",
            &format!("topic = \"/runs/{name}/odom\""),
        ));
        runs.push_str(&log_run(
            &format!("{name} tf"),
            "runs.mcap",
            &format!("topic = \"/tf\"\nlog_child_frame = \"{name}/base_link\""),
        ));
    }
    let back = load_scenario(Some(&scenario_file(dir.path(), &runs)), &[]).unwrap();
    let logged = run_all(&back, &back.runs).unwrap();
    for (i, record) in records.iter().enumerate() {
        for copy in &logged[2 * i..2 * i + 2] {
            let (a, b) = (&record.trace.samples, &copy.trace.samples);
            assert_eq!(a.len(), b.len(), "{}", copy.label());
            for (a, b) in a.iter().zip(b) {
                assert!((a.t_s - b.t_s).abs() < 1e-9, "{}", copy.label());
                assert!((a.pose.x - b.pose.x).abs() < 1e-9 && (a.pose.y - b.pose.y).abs() < 1e-9);
                let yaw = pathreel::planar::wrap(a.pose.yaw - b.pose.yaw);
                assert!(yaw.abs() < 1e-9, "{}: yaw {yaw}", copy.label());
            }
            assert_same_run(record, copy);
        }
    }
    // The same runs give the same file, byte for byte.
    let again = pathreel::export::mcap_bytes(&records, true).unwrap().0;
    assert_eq!(std::fs::read(&out).unwrap(), again);
}

/// A CSV log of a run with a gap of `gap_s` after `before` seconds.
fn csv_with_gap(before: f64, gap_s: f64) -> String {
    let mut text = String::from("t,x,y,yaw\n");
    for k in 0..=200 {
        let t = f64::from(k) / 10.0;
        if t > before + 1e-9 && t < before + gap_s - 1e-9 {
            continue;
        }
        let x = 2.25 + 0.5 * t;
        text.push_str(&format!("{t},{x},2.25,0\n"));
    }
    text
}

#[test]
fn gaps_are_counted_and_break_the_trace_and_a_frame_in_one_renders() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("gap.csv"), csv_with_gap(5.0, 2.0)).unwrap();
    let path = scenario_file(
        dir.path(),
        &(log_run("gap", "gap.csv", "") + &log_run("strict", "gap.csv", "log_gap_s = 3.0")),
    );
    let scenario = load_scenario(Some(&path), &[]).unwrap();
    let records = run_all(&scenario, &scenario.runs).unwrap();
    let (gap, strict) = (&records[0].trace, &records[1].trace);
    assert_eq!(gap.metrics.log_gaps, Some(1));
    assert_eq!(
        strict.metrics.log_gaps,
        Some(0),
        "2 s is no gap at log_gap_s = 3"
    );
    assert!((gap.metrics.log_longest_gap_s.unwrap() - 2.0).abs() < 1e-6);
    let b = gap.breaks[0];
    assert!((gap.samples[b].t_s - gap.samples[b - 1].t_s - 2.0).abs() < 1e-6);
    assert_eq!(gap.stretches(), vec![0..b, b..gap.samples.len()]);
    assert!(gap.in_gap(6.0) && !gap.in_gap(4.0) && !gap.in_gap(8.0));
    let (inside, _) = frame_of(records.clone(), [480, 160], 6.0);
    assert_eq!(inside.rgba.len(), 480 * 160 * 4);
    // The trace file keeps the breaks.
    let file = gap.to_file();
    assert!(file.contains(&format!("# breaks: {b}\n")));
    let back = pathreel::Trace::from_file(&file, &records[0].plan, &records[0].scenario).unwrap();
    assert_eq!(
        (back.breaks.clone(), back.mode),
        (gap.breaks.clone(), Mode::Log)
    );
}

#[test]
fn bad_logs_are_input_errors_naming_the_file_and_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let exported = d.join("runs.mcap");
    let records = vec![husky_closed()];
    pathreel::export::mcap(&records, &exported).unwrap();
    let bytes = std::fs::read(&exported).unwrap();
    std::fs::write(d.join("cut.mcap"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(
        d.join("junk.db3"),
        b"not a database at all, but long enough",
    )
    .unwrap();
    std::fs::write(
        d.join("back.csv"),
        "t,x,y,yaw\n0,1,1,0\n1,2,1,0\n0.5,3,1,0\n",
    )
    .unwrap();
    std::fs::write(d.join("noyaw.csv"), "t,x,y\n0,1,1\n").unwrap();
    let odom = format!(
        "/runs/husky_closed/odom (nav_msgs/msg/Odometry, {} messages)",
        records[0].trace.samples.len()
    );
    let cases: [(&str, &[&str]); 8] = [
        (
            &log_run("a", "runs.mcap", "topic = \"/odom\""),
            &[
                "runs.mcap",
                "no topic /odom",
                &odom,
                "/map (nav_msgs/msg/OccupancyGrid",
            ],
        ),
        (
            &log_run("a", "runs.mcap", "topic = \"/map\""),
            &[
                "topic /map is nav_msgs/msg/OccupancyGrid",
                "a logged run reads",
            ],
        ),
        (
            &log_run("a", "runs.mcap", ""),
            &["2 topics of a pose type", "name one with `topic`"],
        ),
        (&log_run("a", "cut.mcap", ""), &["cut.mcap", "truncated"]),
        (
            &log_run("a", "junk.db3", ""),
            &["junk.db3", "not a readable rosbag2 SQLite file"],
        ),
        (
            &log_run("a", "back.csv", ""),
            &["back.csv", "line 4: t = 0.5 is not after"],
        ),
        (
            &log_run("a", "noyaw.csv", ""),
            &["noyaw.csv", "no yaw or yaw_deg column"],
        ),
        (
            &log_run("a", "nothere.csv", ""),
            &["nothere.csv", "no such file"],
        ),
    ];
    for (runs, wanted) in cases {
        let path = scenario_file(d, runs);
        let e = input_error(&["--scenario", path.to_str().unwrap(), "experiments"]);
        for w in wanted {
            assert!(e.contains(w), "{runs}\nwanted {w:?} in: {e}");
        }
    }
    // Keys that belong to a logged run, on a simulated one; a logged run without its log.
    let path = scenario_file(
        d,
        "[[runs]]\nlabel = \"a\"\nrobot = \"husky\"\nmode = \"closed\"\ntopic = \"/odom\"\n",
    );
    let e = input_error(&["--scenario", path.to_str().unwrap(), "scenario"]);
    assert!(e.contains("has mode \"closed\" but gives topic"), "{e}");
    let path = scenario_file(
        d,
        "[[runs]]\nlabel = \"a\"\nrobot = \"husky\"\nmode = \"log\"\n",
    );
    let e = input_error(&["--scenario", path.to_str().unwrap(), "scenario"]);
    assert!(e.contains("no `log`"), "{e}");
    let path = scenario_file(d, &log_run("a", "x.csv", "log_time = [5.0, 1.0]"));
    let e = input_error(&["--scenario", path.to_str().unwrap(), "scenario"]);
    assert!(e.contains("`log_time` = [5, 1]"), "{e}");
}

#[test]
fn the_window_and_the_offset_place_the_log() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("gap.csv"), csv_with_gap(5.0, 0.1)).unwrap();
    let path = scenario_file(
        dir.path(),
        &log_run(
            "placed",
            "gap.csv",
            "log_time = [2.0, 4.0]\nlog_offset = [1.0, 2.0, 90.0]",
        ),
    );
    let scenario = load_scenario(Some(&path), &[]).unwrap();
    let record = execute(&scenario.runs[0], &scenario).unwrap();
    let samples = &record.trace.samples;
    assert_eq!(
        samples[0].t_s, 0.0,
        "time starts at the window's first pose"
    );
    assert!((samples.last().unwrap().t_s - 2.0).abs() < 1e-9);
    // The log's (3.25, 2.25, 0) at 2 s, turned 90° about the origin and moved by (1, 2).
    let p = samples[0].pose;
    assert!(
        (p.x - (1.0 - 2.25)).abs() < 1e-9 && (p.y - (2.0 + 3.25)).abs() < 1e-9,
        "{p:?}"
    );
    assert!((p.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
}

#[test]
fn an_hour_at_50_hz_loads_and_renders_a_frame() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("t,x,y,yaw\n");
    for i in 0..180_000 {
        let t = i as f64 / 50.0;
        let angle = t * 0.1;
        let (x, y) = (7.0 + 4.0 * angle.cos(), 7.0 + 4.0 * angle.sin());
        text.push_str(&format!(
            "{t},{x},{y},{}\n",
            angle + std::f64::consts::FRAC_PI_2
        ));
    }
    std::fs::write(dir.path().join("hour.csv"), text).unwrap();
    let path = scenario_file(dir.path(), &log_run("an hour", "hour.csv", ""));
    let scenario = load_scenario(Some(&path), &[]).unwrap();
    let record = execute(&scenario.runs[0], &scenario).unwrap();
    let m = &record.trace.metrics;
    assert_eq!(record.trace.samples.len(), 180_000);
    assert!((m.time_s - 3599.98).abs() < 1e-6, "{}", m.time_s);
    assert_eq!((m.log_gaps, m.footprint_contact_s), (Some(0), 0.0));
    let (frame, _) = frame_of(vec![record], [320, 160], 1800.0);
    assert_eq!((frame.width, frame.height), (320, 160));
}

/// A Python with rosbags, mcap and mcap-ros2-support: `PATHREEL_PYTHON`, or `.ci/run`'s
/// virtualenv in target/pyvenv. None (and a plain note) where there is none, except under `CI`.
fn python(test: &str) -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("PATHREEL_PYTHON").map(PathBuf::from),
        Some(root().join("target/pyvenv/bin/python")),
    ];
    for python in candidates.into_iter().flatten() {
        let works = Command::new(&python)
            .args(["-c", "import rosbags, mcap, mcap_ros2"])
            .output()
            .is_ok_and(|o| o.status.success());
        if works {
            return Some(python);
        }
    }
    let why = "no Python with rosbags, mcap and mcap-ros2-support (set PATHREEL_PYTHON, or run \
               .ci/run, which installs them into target/pyvenv)";
    assert!(
        std::env::var_os("CI").is_none(),
        "{test}: CI is set but there is {why}"
    );
    eprintln!("{test}: did not run: {why}");
    None
}

fn run_python(python: &Path, script: &str, args: &[&str]) -> String {
    let out = Command::new(python)
        .arg(root().join("tests/python").join(script))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{script}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Python: the Husky closed loop's own trace, written by rosbags as Odometry at 20 Hz into an
/// MCAP bag and an SQLite bag (epoch stamps, two messages received out of stamp order), comes
/// back as logged runs with the simulated run's metrics, from the bag folders, the bare files,
/// the AMCL pose topic and `/tf` composed through `odom`; rendered side by side with it.
#[test]
fn bags_written_by_rosbags_come_back_as_the_husky_run() {
    let Some(python) = python("bags_written_by_rosbags_come_back_as_the_husky_run") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let simulated = husky_closed();
    let csv = d.join("husky.csv");
    std::fs::write(&csv, simulated.trace.to_csv()).unwrap();
    let bags = d.join("bags");
    run_python(
        &python,
        "bag_from_csv.py",
        &[
            csv.to_str().unwrap(),
            bags.to_str().unwrap(),
            "--stamp-offset",
            "1700000000",
            "--swap",
            "100",
            "--odom-offset",
            "1.5",
        ],
    );
    let runs = [
        log_run("mcap", "bags/odom_mcap", "topic = \"/odom\""),
        log_run("db3", "bags/odom_sqlite3", "topic = \"/odom\""),
        log_run(
            "mcap file",
            "bags/odom_mcap/odom_mcap.mcap",
            "topic = \"/odom\"",
        ),
        log_run(
            "db3 file",
            "bags/odom_sqlite3/odom_sqlite3.db3",
            "topic = \"/odom\"",
        ),
        log_run(
            "tf",
            "bags/odom_mcap",
            "topic = \"/tf\"\nlog_frame = \"map\"\nlog_child_frame = \"base_link\"",
        ),
        log_run("tf db3", "bags/odom_sqlite3", "topic = \"/tf\""),
        log_run("amcl", "bags/odom_sqlite3", "topic = \"/amcl_pose\""),
    ];
    let path = scenario_file(d, &simulated_and(&runs.concat()));
    let scenario = load_scenario(Some(&path), &[]).unwrap();
    let records = run_all(&scenario, &scenario.runs).unwrap();
    for logged in &records[1..7] {
        assert_same_run(&records[0], logged);
        assert_eq!(
            logged.trace.samples.len(),
            simulated.trace.samples.len(),
            "{}",
            logged.label()
        );
    }
    // AMCL at 5 Hz: the same path, its last pose up to 0.15 s before the end.
    let amcl = &records[7].trace;
    assert_eq!(
        amcl.samples.len(),
        simulated.trace.samples.len().div_ceil(4)
    );
    assert!((amcl.metrics.max_deviation_m - simulated.trace.metrics.max_deviation_m).abs() < 0.02);
    // The out-of-order messages were sorted, and the command says so.
    let out = pathreel(&["--scenario", path.to_str().unwrap(), "experiments"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("message 102 on /odom is stamped 0.050 s before"),
        "{stderr}"
    );
    assert!(stderr.contains("sorted by their stamps"), "{stderr}");
    // Side by side with the simulated run: the two chase panels show the same scene.
    let (frame, panels) = frame_of(records[..2].to_vec(), [720, 240], 30.0);
    let crop = |[x, y, w, h]: [u32; 4]| {
        let mut rgba = Vec::new();
        // Below the label box: the scene alone.
        for row in y + h / 3..y + h {
            let start = ((row * frame.width + x) * 4) as usize;
            rgba.extend_from_slice(&frame.rgba[start..start + (w * 4) as usize]);
        }
        pathreel::snapshot::Image {
            width: w,
            height: h - h / 3,
            rgba,
        }
    };
    let chase: Vec<[u32; 4]> = panels
        .iter()
        .filter(|(kind, _)| matches!(kind, PanelKind::Chase(_)))
        .map(|(_, rect)| *rect)
        .collect();
    assert_eq!(chase.len(), 2);
    let tolerance = pathreel::snapshot::Tolerance::default();
    let difference =
        pathreel::snapshot::compare(&crop(chase[0]), &crop(chase[1]), &tolerance).unwrap();
    assert!(difference.mean < 0.05, "the panels differ: {difference}");
}

/// Python: `export --mcap` of the four-run scenario, read by Foxglove's readers with every
/// message decoded; the counts are the ones the command printed.
#[test]
fn the_export_is_read_by_foxglove_readers() {
    let Some(python) = python("the_export_is_read_by_foxglove_readers") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("four.mcap");
    let printed = export_four_runs(&out);
    let json: serde_json::Value = serde_json::from_str(&run_python(
        &python,
        "read_mcap.py",
        &[out.to_str().unwrap()],
    ))
    .unwrap();
    assert_eq!(json["profile"], "ros2");
    let topics = json["topics"].as_object().unwrap();
    assert_eq!(topics.len(), 3 + 2 * 4, "{topics:?}");
    for line in printed.lines().skip(1) {
        let mut words = line.split_whitespace();
        let (topic, count) = (words.next().unwrap(), words.next().unwrap());
        assert_eq!(topics[topic]["count"].to_string(), count, "{topic}");
    }
    assert_eq!(topics["/map"]["type"], "nav_msgs/msg/OccupancyGrid");
    assert_eq!(topics["/map"]["first"]["cells"], 400);
    assert!(
        topics["/map"]["qos"]
            .as_str()
            .unwrap()
            .contains("durability: 1")
    );
    assert_eq!(topics["/plan"]["first"]["poses"], 8);
    let odom = &topics["/runs/closed_loop/odom"];
    assert_eq!(odom["type"], "nav_msgs/msg/Odometry");
    assert_eq!(odom["first"]["child"], "closed_loop/base_link");
    assert_eq!(odom["first"]["t"], 0.0);
    assert_eq!(topics["/runs/ideal_robot/path"]["count"], 1);
    assert_eq!(topics["/tf"]["type"], "tf2_msgs/msg/TFMessage");
}

/// Python: an AMCL run's scans and estimates, exported, read by Foxglove's readers as
/// sensor_msgs/msg/LaserScan and geometry_msgs/msg/PoseWithCovarianceStamped.
#[test]
fn amcl_scans_and_estimates_are_read_by_foxglove_readers() {
    let Some(python) = python("amcl_scans_and_estimates_are_read_by_foxglove_readers") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("amcl.mcap");
    let printed = export(&root().join("assets/scenarios/amcl.toml"), &out);
    let json: serde_json::Value = serde_json::from_str(&run_python(
        &python,
        "read_mcap.py",
        &[out.to_str().unwrap()],
    ))
    .unwrap();
    let topics = json["topics"].as_object().unwrap();
    let scan = &topics["/runs/AMCL_on_the_LMS1xx/scan"];
    assert_eq!(scan["type"], "sensor_msgs/msg/LaserScan");
    assert_eq!(scan["first"]["rays"], 720);
    assert_eq!(scan["first"]["frame"], "AMCL_on_the_LMS1xx/base_link");
    assert_eq!(scan["first"]["range_max"], 30.0);
    assert!(scan["last"]["finite"].as_u64().unwrap() > 0, "{scan}");
    let estimate = &topics["/runs/AMCL_on_the_LMS1xx/amcl_pose"];
    assert_eq!(
        estimate["type"],
        "geometry_msgs/msg/PoseWithCovarianceStamped"
    );
    assert_eq!(estimate["first"]["frame"], "map");
    assert!(estimate["last"]["xx"].as_f64().unwrap() > 0.0, "{estimate}");
    for topic in ["scan", "amcl_pose"] {
        let topic = format!("/runs/AMCL_on_the_LMS1xx/{topic}");
        let line = printed
            .lines()
            .find(|l| l.trim_start().starts_with(&topic))
            .unwrap();
        let count = line.split_whitespace().nth(1).unwrap();
        assert_eq!(topics[&topic]["count"].to_string(), count, "{topic}");
    }
    // The runs on the truth and the encoders have no scanner.
    assert!(!topics.contains_key("/runs/truth/scan"));
}

/// An MCAP file whose zstd chunk holds a record claiming 2^62 bytes, a corruption the fuzz
/// harness once found to abort the process inside the MCAP reader: now a clean input error
/// naming the file.
#[test]
fn a_chunk_record_claiming_exabytes_is_a_clean_error() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::article().unwrap();
    let spec = RunSpec::new("ideal", RobotKind::Ideal, Mode::Closed, &[]);
    let record = execute(&spec, &scenario).unwrap();
    let bytes = pathreel::export::mcap_bytes(&[record], true).unwrap().0;
    let u64_at = |b: &[u8], at: usize| u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    // Records after the 8-byte magic: opcode, u64 length, body; a chunk is opcode 6.
    let mut at = 8;
    while bytes[at] != 6 {
        at += 9 + u64_at(&bytes, at + 1) as usize;
    }
    let body = &bytes[at + 9..at + 9 + u64_at(&bytes, at + 1) as usize];
    // start, end, uncompressed size (8 each), CRC (4), compression (u32 length + name).
    let name_len = u32::from_le_bytes(body[28..32].try_into().unwrap()) as usize;
    let records_at = 32 + name_len + 8;
    assert_eq!(&body[32..32 + name_len], b"zstd");
    let mut records = zstd::decode_all(&body[records_at..]).unwrap();
    records[1..9].copy_from_slice(&(1u64 << 62).to_le_bytes());
    let packed = zstd::encode_all(&records[..], 3).unwrap();
    let mut chunk = body[..24].to_vec();
    chunk.extend_from_slice(&0u32.to_le_bytes());
    chunk.extend_from_slice(&body[28..32 + name_len]);
    chunk.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    chunk.extend_from_slice(&packed);
    let mut corrupt = bytes[..at].to_vec();
    corrupt.push(6);
    corrupt.extend_from_slice(&(chunk.len() as u64).to_le_bytes());
    corrupt.extend_from_slice(&chunk);
    corrupt.extend_from_slice(&bytes[at + 9 + body.len()..]);
    std::fs::write(dir.path().join("bomb.mcap"), corrupt).unwrap();
    let path = scenario_file(dir.path(), &log_run("a", "bomb.mcap", ""));
    let e = input_error(&["--scenario", path.to_str().unwrap(), "experiments"]);
    assert!(e.contains("bomb.mcap: corrupt MCAP"), "{e}");
}

/// The shipped log-vs-simulation scenario: its bag reads, and it is the export of the run that
/// `assets/logs/make_husky_log.toml` describes, to the digit.
#[test]
fn the_shipped_log_is_the_run_its_recipe_makes() {
    let shipped =
        load_scenario(Some(&root().join("assets/scenarios/log_vs_sim.toml")), &[]).unwrap();
    let records = run_all(&shipped, &shipped.runs).unwrap();
    assert_eq!(records[1].trace.mode, Mode::Log);
    assert!(records[1].trace.metrics.reached);
    let recipe = load_scenario(Some(&root().join("assets/logs/make_husky_log.toml")), &[]).unwrap();
    let made = run_all(&recipe, &recipe.runs).unwrap();
    let (logged, simulated) = (&records[1].trace.samples, &made[0].trace.samples);
    assert_eq!(logged.len(), simulated.len());
    for (a, b) in logged.iter().zip(simulated) {
        assert!((a.pose.x - b.pose.x).abs() < 1e-9 && (a.pose.y - b.pose.y).abs() < 1e-9);
    }
}
