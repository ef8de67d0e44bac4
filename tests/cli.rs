//! The command line, end to end: exact numbers, JSON fields and error paths with exit code 2.

mod common;

use common::{input_error, pathreel};

fn stdout(args: &[&str]) -> String {
    let out = pathreel(args);
    assert!(
        out.status.success(),
        "pathreel {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout(args)).expect("valid JSON")
}

fn scenario_file(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn plan_prints_the_spec_numbers() {
    let text = stdout(&["plan"]);
    assert!(text.contains("cells:    25"), "{text}");
    assert!(text.contains("cost:     28.14"), "{text}");
    assert!(text.contains("expanded: 142"), "{text}");
    assert!(text.contains("(18.75, 26.25)"), "{text}");
    let text = stdout(&["plan", "--set", "planner.cut_corners=true"]);
    assert!(
        text.contains("cells:    23") && text.contains("cost:     26.97"),
        "{text}"
    );
    assert!(text.contains("expanded: 113"), "{text}");
}

#[test]
fn plan_json_fields() {
    let v = json(&["plan", "--json"]);
    assert_eq!(v["cells"], 25);
    assert_eq!(v["expanded"], 142);
    assert_eq!(format!("{:.2}", v["cost"].as_f64().unwrap()), "28.14");
    assert_eq!(v["path"][0], serde_json::json!([18, 1]));
    assert_eq!(v["path"].as_array().unwrap().len(), 25);
    let waypoints = v["waypoints"].as_array().unwrap();
    assert_eq!(waypoints.len(), 8);
    assert_eq!(waypoints[0], serde_json::json!([2.25, 2.25]));
    assert_eq!(waypoints[7], serde_json::json!([27.75, 27.75]));
}

#[test]
fn run_json_fields_for_every_mode() {
    for mode in ["open", "closed", "odometry"] {
        let v = json(&["run", "--robot", "ideal", "--mode", mode, "--json"]);
        for key in [
            "robot",
            "mode",
            "reached",
            "time_s",
            "control_steps",
            "goal_error_m",
            "max_deviation_m",
            "wall_contact_steps",
        ] {
            assert!(!v[key].is_null(), "{mode}: missing {key} in {v}");
        }
        assert!(v["final_pose"]["x"].is_f64() && v["final_pose"]["yaw_rad"].is_f64());
        assert_eq!(v["mode"], mode);
        assert_eq!(v["reached"], true, "{v}");
        // Every closed-loop run says what its follower believed; the open loop has none.
        assert_eq!(v["believed_reached"].is_null(), mode == "open", "{v}");
        assert!(v["estimate_error_rms_m"].is_f64(), "{v}");
    }
}

#[test]
fn ideal_open_loop_lands_on_the_goal() {
    let v = json(&["run", "--robot", "ideal", "--mode", "open", "--json"]);
    assert!(v["goal_error_m"].as_f64().unwrap() < 1e-6, "{v}");
}

#[test]
fn runs_and_traces_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.csv").display().to_string();
    let b = dir.path().join("b.csv").display().to_string();
    let first = stdout(&["run", "--robot", "ideal", "--json", "--trace", &a]);
    let second = stdout(&["run", "--robot", "ideal", "--json", "--trace", &b]);
    assert_eq!(first, second);
    let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    assert!(a.starts_with(b"t_s,x_m,y_m,yaw_rad"));
    assert!(a.len() > 10_000);
    assert_eq!(a, b);
}

#[test]
fn experiment_scenarios_change_the_run() {
    let base = json(&["run", "--robot", "ideal", "--json"]);
    for file in [
        "assets/scenarios/r_switch_0.2.toml",
        "assets/scenarios/k_omega_5.toml",
    ] {
        let v = json(&["--scenario", file, "run", "--robot", "ideal", "--json"]);
        assert_eq!(v["reached"], true, "{file}: {v}");
        assert_ne!(v["time_s"], base["time_s"], "{file}");
    }
}

#[test]
fn scenario_prints_effective_toml() {
    let text = stdout(&["scenario", "--set", "control.k_omega=5.0"]);
    assert!(text.contains("k_omega = 5.0"), "{text}");
    assert!(text.contains("cell_size_m = 1.5"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(&dir, "printed.toml", &text);
    let again = stdout(&["--scenario", &file, "scenario"]);
    assert_eq!(text, again);
}

#[test]
fn bad_toml_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(&dir, "bad.toml", "[control]\nk_omega = 5.0\nv_max = = 1\n");
    let e = input_error(&["--scenario", &file, "plan"]);
    assert!(e.contains("bad.toml") && e.contains("line 3"), "{e}");
}

#[test]
fn unknown_key_and_wrong_type() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(&dir, "k.toml", "[control]\nk_omegaa = 5.0\n");
    let e = input_error(&["--scenario", &file, "plan"]);
    assert!(e.contains("k_omegaa") && e.contains("line 2"), "{e}");
    let file = scenario_file(&dir, "t.toml", "[planner]\ncut_corners = \"yes\"\n");
    let e = input_error(&["--scenario", &file, "plan"]);
    assert!(e.contains("cut_corners") || e.contains("bool"), "{e}");
    let e = input_error(&["plan", "--set", "control.nope=1"]);
    assert!(e.contains("nope"), "{e}");
}

#[test]
fn out_of_range_values() {
    for (set, key) in [
        ("map.cell_size_m=0", "map.cell_size_m"),
        ("control.rate_hz=0", "control.rate_hz"),
        ("control.tread_m=-0.5", "control.tread_m"),
        ("control.v_cruise=0", "control.v_cruise"),
        ("control.angle_gate_deg=200", "control.angle_gate_deg"),
    ] {
        let e = input_error(&["plan", "--set", set]);
        assert!(e.contains(key), "{set}: {e}");
    }
}

#[test]
fn bad_maps() {
    let cases: [(&str, &str); 6] = [
        (r#"rows = ["S..", "..", "..G"]"#, "row 1 has 2"),
        (r#"rows = ["S.x", "..G"]"#, "row 0, column 2"),
        (r#"rows = ["...", "..G"]"#, "no start"),
        (r#"rows = ["S.S", "..G"]"#, "2 start"),
        (r#"rows = ["S..", "..."]"#, "no goal"),
        (r#"rows = ["SG.", "..G"]"#, "2 goal"),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (i, (rows, expected)) in cases.iter().enumerate() {
        let file = scenario_file(&dir, &format!("m{i}.toml"), &format!("[map]\n{rows}\n"));
        let e = input_error(&["--scenario", &file, "plan"]);
        assert!(e.contains(expected), "{rows}: {e}");
    }
}

#[test]
fn unreachable_goal_names_both_cells() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(
        &dir,
        "walled.toml",
        "[map]\nrows = [\"S#.\", \"##.\", \"..G\"]\n",
    );
    let e = input_error(&["--scenario", &file, "plan"]);
    assert!(
        e.contains("row 0, col 0") && e.contains("row 2, col 2"),
        "{e}"
    );
}

#[test]
fn missing_scenario_file() {
    let e = input_error(&["--scenario", "no/such/file.toml", "plan"]);
    assert!(e.contains("no/such/file.toml"), "{e}");
}

#[test]
fn husky_runs_through_the_cli() {
    let v = json(&["run", "--mode", "closed", "--json"]);
    assert_eq!(v["robot"], "husky");
    assert_eq!(v["reached"], true, "{v}");
    assert_eq!(v["wall_contact_steps"], 0);
}

#[test]
fn experiments_report_passes_every_fidelity_target() {
    let v = json(&["experiments", "--json"]);
    assert_eq!(v["rows"].as_array().unwrap().len(), 19);
    let fidelity = v["fidelity"].as_array().unwrap();
    assert!(fidelity.len() >= 6);
    assert!(fidelity.iter().all(|f| f["pass"] == true), "{fidelity:?}");
    let text = stdout(&["experiments"]);
    assert!(
        text.contains("husky open") && text.contains("straight 17 m"),
        "{text}"
    );
}

#[test]
fn a_fixed_joint_named_as_a_wheel_is_an_input_error() {
    let e = input_error(&[
        "--set",
        r#"robot.left_wheels=["rear_left_wheel"]"#,
        "--set",
        r#"robot.right_wheels=["top_plate"]"#,
        "run",
        "--robot",
        "husky",
    ]);
    assert!(e.contains("`top_plate`") && e.contains("fixed"), "{e}");
}

#[test]
fn physics_rate_must_be_a_whole_multiple_of_the_control_rate() {
    let e = input_error(&["run", "--robot", "ideal", "--set", "physics.rate_hz=50"]);
    assert!(
        e.contains("physics.rate_hz") && e.contains("control.rate_hz"),
        "{e}"
    );
    let e = input_error(&["plan", "--set", "control.rate_hz=7"]);
    assert!(e.contains("whole multiple"), "{e}");
    // 480 Hz physics at 20 Hz control is fine, and the clock stays the simulated time.
    let v = json(&[
        "run",
        "--robot",
        "ideal",
        "--set",
        "physics.rate_hz=480",
        "--json",
    ]);
    assert_eq!(v["control_steps"], 1057);
    assert_eq!(v["time_s"], 52.85);
}

#[test]
fn duplicate_run_labels_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = "[[runs]]\nlabel = \"twin\"\nrobot = \"ideal\"\nmode = \"closed\"\n";
    let file = scenario_file(&dir, "twins.toml", &format!("{run}{run}"));
    let e = input_error(&["--scenario", &file, "scenario"]);
    assert!(e.contains("twins.toml") && e.contains("\"twin\""), "{e}");
}

#[test]
fn a_typo_in_a_runs_set_names_the_file_and_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(
        &dir,
        "typo.toml",
        "[[runs]]\nlabel = \"fast\"\nrobot = \"ideal\"\nmode = \"closed\"\nset = [\"control.k_omga=1\"]\n",
    );
    let e = input_error(&["--scenario", &file, "plan"]);
    assert!(
        e.contains("typo.toml") && e.contains("`fast`") && e.contains("k_omga"),
        "{e}"
    );
}

#[test]
fn wall_contact_seconds_are_reported_for_every_run() {
    let v = json(&["run", "--robot", "ideal", "--json"]);
    assert_eq!(v["wall_contact_s"], 0.0);
    let v = json(&[
        "run",
        "--robot",
        "ideal",
        "--set",
        "map.cell_size_m=1.09",
        "--json",
    ]);
    let steps = v["wall_contact_steps"].as_u64().unwrap();
    let seconds = v["wall_contact_s"].as_f64().unwrap();
    assert!(steps > 0 && seconds > 0.0, "{v}");
    assert!(seconds <= steps as f64 * 0.05 + 1e-9, "{v}");
}

#[test]
fn a_custom_map_prints_the_table_without_the_article_verdicts() {
    let v = json(&["experiments", "--json", "--set", "map.cell_size_m=2.0"]);
    let fidelity = v["fidelity"].as_array().unwrap();
    assert_eq!(fidelity.len(), 1, "{fidelity:?}");
    assert!(fidelity[0]["target"].as_str().unwrap().contains("straight"));
}

#[test]
fn help_lists_the_exit_codes() {
    let text = stdout(&["--help"]);
    assert!(
        text.contains("Exit codes") && text.contains("2 bad input"),
        "{text}"
    );
}

#[test]
fn bad_follower_keys_are_named() {
    let e = input_error(&["plan", "--set", "control.follower=carrot"]);
    assert!(
        e.contains("carrot") && e.contains("pure_pursuit") && e.contains("stanley"),
        "{e}"
    );
    for (set, key) in [
        ("control.lookahead_m=0", "control.lookahead_m"),
        ("control.lookahead_m=100", "control.lookahead_m"),
        ("control.k_cross=-1", "control.k_cross"),
        (
            "control.heading_tolerance_deg=0",
            "control.heading_tolerance_deg",
        ),
        (
            "control.heading_tolerance_deg=181",
            "control.heading_tolerance_deg",
        ),
        (
            "control.rotate_to_heading_deg=-5",
            "control.rotate_to_heading_deg",
        ),
        ("control.goal_heading_deg=nan", "control.goal_heading_deg"),
    ] {
        let e = input_error(&["plan", "--set", set]);
        assert!(e.contains(key), "{set}: {e}");
    }
}

#[test]
fn followers_run_from_the_cli_and_report_the_final_heading() {
    let v = json(&[
        "run",
        "--robot",
        "ideal",
        "--set",
        "control.follower=stanley",
        "--set",
        "control.goal_heading_deg=180",
        "--json",
    ]);
    assert_eq!(v["reached"], true, "{v}");
    assert!(
        v["goal_heading_error_deg"].as_f64().unwrap().abs() < 2.0,
        "{v}"
    );
    assert!(v["final_yaw_deg"].as_f64().is_some());
    let v = json(&["run", "--robot", "ideal", "--json"]);
    assert!(v["goal_heading_error_deg"].is_null(), "{v}");
}

#[test]
fn bad_sensing_keys_are_named() {
    let e = input_error(&["plan", "--set", "sensing.source=gps"]);
    assert!(e.contains("gps") && e.contains("fused"), "{e}");
    for (set, key) in [
        ("sensing.fix_rate_hz=0", "sensing.fix_rate_hz"),
        ("sensing.position_sigma_m=-1", "sensing.position_sigma_m"),
        ("sensing.latency_s=nan", "sensing.latency_s"),
        (
            "sensing.process_yaw_sigma_deg=0",
            "sensing.process_yaw_sigma_deg",
        ),
    ] {
        let e = input_error(&["plan", "--set", set]);
        assert!(e.contains(key), "{set}: {e}");
    }
}

/// docs/cli.md is `pathreel help-markdown`: every command's --help as clap renders it, so the
/// reference cannot drift from the program (PATHREEL_BLESS=1 rewrites it).
#[test]
fn the_command_line_reference_is_the_programs_help() {
    let out = pathreel(&["help-markdown"]);
    assert!(out.status.success());
    let generated = String::from_utf8(out.stdout).unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/cli.md");
    if std::env::var_os("PATHREEL_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let written = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        written == generated,
        "docs/cli.md differs from `pathreel help-markdown`: run it with PATHREEL_BLESS=1 \
         cargo test --release --test cli, or `pathreel help-markdown > docs/cli.md`"
    );
    for command in [
        "plan", "run", "render", "export", "sweep", "merge", "report", "bench",
    ] {
        assert!(
            written.contains(&format!("\n## pathreel {command}\n")),
            "{command}"
        );
    }
    assert!(written.contains("--resume") && written.contains("--mcap <FILE.mcap>"));
}

#[test]
fn bad_nav2_follower_input_names_the_key() {
    for (sets, key) in [
        (
            &["control.mppi.batch_size=0"][..],
            "control.mppi.batch_size",
        ),
        (&["control.mppi.vx_std=-0.1"][..], "control.mppi.vx_std"),
        (&["control.mppi.wz_std=-1"][..], "control.mppi.wz_std"),
        (
            &["control.mppi.critics=[\"GoalCritic\",\"ObstacleCritic\"]"][..],
            "ObstacleCritic",
        ),
        (
            &["control.mppi.batch_size=40000"][..],
            "control.mppi.time_steps",
        ),
        (
            &["control.follower=mppi", "control.rate_hz=10"][..],
            "control.mppi.model_dt",
        ),
    ] {
        let mut args = vec!["plan"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let e = input_error(&args);
        assert!(e.contains(key), "{sets:?}: {e}");
    }
    let dir = tempfile::tempdir().unwrap();
    let not_yaml = scenario_file(&dir, "p.yaml", "controller_server: [\n");
    let e = input_error(&["plan", "--set", &format!("control.nav2_params={not_yaml}")]);
    assert!(e.contains("p.yaml") && e.contains("YAML"), "{e}");
    let other = scenario_file(&dir, "q.yaml", "planner_server:\n  ros__parameters: {}\n");
    let e = input_error(&["plan", "--set", &format!("control.nav2_params={other}")]);
    assert!(e.contains("controller_server"), "{e}");
    let dwb = "controller_server:\n  ros__parameters:\n    FollowPath:\n      plugin: \"dwb_core::DWBLocalPlanner\"\n";
    let dwb = scenario_file(&dir, "d.yaml", dwb);
    let e = input_error(&["plan", "--set", &format!("control.nav2_params={dwb}")]);
    assert!(
        e.contains("dwb_core::DWBLocalPlanner") && e.contains("MPPIController"),
        "{e}"
    );
}
