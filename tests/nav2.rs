//! A Nav2 user's setup end to end, on files the test makes: a sandbox map with unknown space
//! around it, a params file in Nav2's layout, and a robot of the TurtleBot3's size and masses.

mod common;

use common::{input_error, pathreel};

/// A 6 m × 6 m known sandbox (0.05 m cells) with a wall around it and four pillars, inside a
/// 10 m × 10 m image whose rest is unknown (ROS grey), written as a ROS map with its YAML.
fn sandbox(dir: &std::path::Path) -> String {
    let side = 200usize;
    let mut pixels = vec![205u8; side * side];
    for row in 0..side {
        for col in 0..side {
            let inside = (40..160).contains(&row) && (40..160).contains(&col);
            let border = (40..44).contains(&row)
                || (156..160).contains(&row)
                || (40..44).contains(&col)
                || (156..160).contains(&col);
            // Pillars of 0.3 m at (±0.8, ±0.8) m from the centre.
            let pillar = [(84, 84), (84, 110), (110, 84), (110, 110)]
                .iter()
                .any(|&(r, c)| (r..r + 6).contains(&row) && (c..c + 6).contains(&col));
            if inside {
                pixels[row * side + col] = if border || pillar { 0 } else { 254 };
            }
        }
    }
    let mut pgm = format!("P5\n{side} {side}\n255\n").into_bytes();
    pgm.extend_from_slice(&pixels);
    std::fs::write(dir.join("sandbox.pgm"), pgm).unwrap();
    let yaml = "image: sandbox.pgm\nresolution: 0.05\norigin: [-5.0, -5.0, 0.0]\nnegate: 0\n\
                occupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let path = dir.join("sandbox.yaml");
    std::fs::write(&path, yaml).unwrap();
    path.display().to_string()
}

/// A params file in nav2_bringup's layout: NavFn, the global and local costmaps, MPPI as
/// `FollowPath` with a few keys, the progress and goal checkers, the behaviour server.
fn params(dir: &std::path::Path, planner_plugin: &str, allowance: f64) -> String {
    let yaml = format!(
        "planner_server:\n  ros__parameters:\n    planner_plugins: [\"GridBased\"]\n    \
         GridBased:\n      plugin: \"{planner_plugin}\"\n      tolerance: 0.5\n      \
         use_astar: false\n      allow_unknown: true\n\
         global_costmap:\n  global_costmap:\n    ros__parameters:\n      robot_radius: 0.15\n      \
         resolution: 0.05\n      track_unknown_space: true\n      plugins: [\"static_layer\", \
         \"inflation_layer\"]\n      inflation_layer:\n        plugin: \
         \"nav2_costmap_2d::InflationLayer\"\n        cost_scaling_factor: 3.0\n        \
         inflation_radius: 0.55\n\
         local_costmap:\n  local_costmap:\n    ros__parameters:\n      robot_radius: 0.15\n      \
         resolution: 0.05\n      plugins: [\"inflation_layer\"]\n      inflation_layer:\n        \
         plugin: \"nav2_costmap_2d::InflationLayer\"\n        cost_scaling_factor: 3.0\n        \
         inflation_radius: 0.55\n\
         controller_server:\n  ros__parameters:\n    controller_frequency: 20.0\n    \
         progress_checker_plugins: [\"progress_checker\"]\n    goal_checker_plugins: \
         [\"general_goal_checker\"]\n    controller_plugins: [\"FollowPath\"]\n    \
         progress_checker:\n      plugin: \"nav2_controller::SimpleProgressChecker\"\n      \
         required_movement_radius: 0.5\n      movement_time_allowance: {allowance}\n    \
         general_goal_checker:\n      plugin: \"nav2_controller::SimpleGoalChecker\"\n      \
         xy_goal_tolerance: 0.25\n    FollowPath:\n      plugin: \
         \"nav2_mppi_controller::MPPIController\"\n      vx_max: 0.22\n      batch_size: 1000\n\
         behavior_server:\n  ros__parameters:\n    max_rotational_vel: 1.0\n    \
         simulate_ahead_time: 2.0\n"
    );
    let path = dir.join("nav2_params.yaml");
    std::fs::write(&path, yaml).unwrap();
    path.display().to_string()
}

fn robot() -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robots/caster_bot/caster_bot.urdf")
        .display()
        .to_string()
}

fn run_json(args: &[String]) -> serde_json::Value {
    json_of(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// The JSON a command that must succeed prints.
fn json_of(args: &[&str]) -> serde_json::Value {
    let out = pathreel(args);
    assert!(
        out.status.success(),
        "pathreel {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn setup(dir: &std::path::Path, start: &str, goal: &str, follower: Option<&str>) -> Vec<String> {
    let mut args = vec![
        "run".to_string(),
        "--json".to_string(),
        format!("--set=robot.urdf={}", robot()),
        format!("--set=map.file={}", sandbox(dir)),
        format!("--set=map.start={start}"),
        format!("--set=map.goal={goal}"),
        format!(
            "--set=nav2.params={}",
            params(dir, "nav2_navfn_planner::NavfnPlanner", 10.0)
        ),
    ];
    if let Some(f) = follower {
        args.push(format!("--set=control.follower={f}"));
    }
    args
}

#[test]
fn the_params_file_alone_plans_with_navfn_and_reaches_with_mppi_and_rpp() {
    let dir = tempfile::tempdir().unwrap();
    for (start, goal) in [("[-2.0,-0.5]", "[1.8,0.5]"), ("[1.5,-1.5]", "[-1.5,1.5]")] {
        for follower in [None, Some("regulated_pure_pursuit")] {
            let report = run_json(&setup(dir.path(), start, goal, follower));
            let what = format!("{start} → {goal} {follower:?}: {report}");
            assert_eq!(report["planner"], "navfn", "{what}");
            assert_eq!(report["follower"], follower.unwrap_or("mppi"), "{what}");
            // No physics key: the light-wheeled robot is settled again at a steadier solver.
            assert_eq!(report["reached"], true, "{what}");
            assert_eq!(report["wall_contact_steps"], 0, "{what}");
            assert!(report["goal_error_m"].as_f64().unwrap() < 0.25, "{what}");
            assert!(report["recoveries"].is_array(), "{what}");
        }
    }
}

/// RPP through the article's narrow gap on the Husky, its twists over `multiplier` × the tread.
fn narrow_gap_rpp(multiplier: &str) -> serde_json::Value {
    json_of(&[
        "run",
        "--json",
        "--scenario",
        "assets/scenarios/narrow_gap.toml",
        "--set",
        "control.follower=regulated_pure_pursuit",
        "--set",
        "control.goal_tolerance_m=0.25",
        "--set",
        &format!("control.wheel_separation_multiplier={multiplier}"),
    ])
}

fn recovery_kinds(report: &serde_json::Value) -> Vec<&str> {
    report["recoveries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["kind"].as_str().unwrap())
        .collect()
}

#[test]
fn a_stuck_controller_recovers_as_the_tree_does_and_says_why_it_gave_up() {
    // Below Clearpath's 1.875 the Husky turns less than RPP asks, and its footprint meets the
    // gap's walls: at 1.4 the round robin's BackUp gets it through.
    let report = narrow_gap_rpp("1.4");
    assert_eq!(report["reached"], true, "{report}");
    assert_eq!(report["wall_contact_steps"], 0, "{report}");
    assert_eq!(
        recovery_kinds(&report),
        ["clear_costmaps", "spin", "wait", "back_up"]
    );
    // At 1 (the bare tread) it comes onto the walls again after each BackUp, until the
    // tree's retries run out.
    let report = narrow_gap_rpp("1");
    assert_eq!(
        &recovery_kinds(&report)[..4],
        ["clear_costmaps", "spin", "wait", "back_up"]
    );
    let why = report["navigation_failure"].as_str().unwrap();
    assert!(
        why.contains("after 6 recoveries") && why.contains("collision ahead"),
        "{why}"
    );
    assert_eq!(report["reached"], false);
    // The article's follower has no navigator: nothing recovered, its keys as before.
    let report = json_of(&["run", "--json"]);
    assert_eq!(report["recoveries"], serde_json::json!([]));
    assert_eq!(report["planner"], "astar");
    assert!(report.get("navigation_failure").is_none());
}

#[test]
fn bad_nav2_input_names_the_key_or_the_entry() {
    let dir = tempfile::tempdir().unwrap();
    let smac = params(dir.path(), "nav2_smac_planner::SmacPlanner2D", 10.0);
    let e = input_error(&["run", "--set", &format!("nav2.params={smac}")]);
    assert!(
        e.contains("planner_server.GridBased.plugin")
            && e.contains("SmacPlanner2D")
            && e.contains("NavfnPlanner"),
        "{e}"
    );
    // A scenario that names its planner does not need the file's.
    let out = pathreel(&[
        "plan",
        "--set",
        &format!("nav2.params={smac}"),
        "--set",
        "planner.algorithm=astar",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let negative = params(dir.path(), "nav2_navfn_planner::NavfnPlanner", -1.0);
    let e = input_error(&["run", "--set", &format!("nav2.params={negative}")]);
    assert!(e.contains("nav2.movement_time_allowance"), "{e}");
    let e = input_error(&["run", "--set", "render.map_region=[5, 0, 2, 10]"]);
    assert!(
        e.contains("render.map_region") && e.contains("x1 > x0"),
        "{e}"
    );
    let e = input_error(&["run", "--set", "planner.algorithm=dijkstra"]);
    assert!(e.contains("algorithm"), "{e}");
}

#[test]
fn recoveries_go_out_in_the_mcap_as_text() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("runs.mcap");
    let out = pathreel(&[
        "export",
        "--scenario",
        "assets/scenarios/narrow_gap.toml",
        "--set",
        "control.follower=regulated_pure_pursuit",
        "--set",
        "control.goal_tolerance_m=0.25",
        "--set",
        "control.wheel_separation_multiplier=1",
        "--mcap",
        &file.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&file).unwrap();
    let mut kinds = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic != "/runs/closed_loop/recovery" {
            continue;
        }
        let schema = message.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, "std_msgs/msg/String");
        // CDR: the 4-byte encapsulation, the length with its NUL, the text.
        let data = &message.data;
        let len = u32::from_le_bytes(data[4..8].try_into().unwrap()) as usize;
        kinds.push(String::from_utf8(data[8..8 + len - 1].to_vec()).unwrap());
    }
    assert_eq!(&kinds[..4], ["clear_costmaps", "spin", "wait", "back_up"]);
}

#[test]
fn nav2s_followers_take_the_zigzag_corridor_and_rpp_over_the_bare_tread_gives_up() {
    let rows = |extra: &[&str]| {
        let mut args = vec![
            "experiments",
            "--json",
            "--scenario",
            "assets/scenarios/zigzag.toml",
        ];
        args.extend_from_slice(extra);
        json_of(&args)["rows"].as_array().unwrap().clone()
    };
    let row = |rows: &[serde_json::Value], label: &str| {
        rows.iter().find(|r| r["label"] == label).unwrap().clone()
    };
    let rows_default = rows(&[]);
    for label in ["Nav2 MPPI", "Nav2 RPP"] {
        let run = row(&rows_default, label);
        assert_eq!(run["reached"], true, "{run}");
        assert_eq!(run["wall_contact_steps"], 0, "{run}");
    }
    let bare = rows(&["--set", "control.wheel_separation_multiplier=1"]);
    let rpp = row(&bare, "Nav2 RPP");
    assert_eq!(rpp["reached"], false, "{rpp}");
    assert_eq!(rpp["believed_reached"], false, "{rpp}");
    assert_eq!(rpp["recoveries"][1], "spin", "{rpp}");
}

#[test]
fn the_map_panel_frames_the_known_part_and_the_runs() {
    use pathreel::Scenario;
    use pathreel::render::Comparison;
    let dir = tempfile::tempdir().unwrap();
    let map = sandbox(dir.path());
    let ideal = |region: &str| {
        let mut scenario = Scenario::load(
            None,
            &[
                format!("map.file={map}"),
                "map.start=[-2.0,-0.5]".into(),
                "map.goal=[1.8,0.5]".into(),
                format!("render.map_region={region}"),
            ],
        )
        .unwrap();
        for run in &mut scenario.runs {
            run.robot = pathreel::RobotKind::Ideal;
        }
        let records = pathreel::run::run_all(&scenario, &scenario.runs).unwrap();
        Comparison::new(records).unwrap()
    };
    // The known sandbox is x, y in [-3, 3] m of a [-5, 5] m image; the runs lie inside it.
    let [x0, y0, x1, y1] = ideal("\"auto\"").map_region_m();
    assert!(
        x0 < -2.9 && x0 > -4.1 && y0 < -2.9 && y0 > -4.1,
        "{x0} {y0}"
    );
    assert!(x1 > 2.9 && x1 < 4.1 && y1 > 2.9 && y1 < 4.1, "{x1} {y1}");
    assert_eq!(ideal("\"all\"").map_region_m(), [-5.0, -5.0, 5.0, 5.0]);
    assert_eq!(
        ideal("[-1, -2, 1, 2]").map_region_m(),
        [-1.0, -2.0, 1.0, 2.0]
    );
    // Where every cell is known (the article's map), auto is the whole map.
    let article = Scenario::article().unwrap();
    let records = pathreel::run::run_all(&article, &article.runs).unwrap();
    let comparison = Comparison::new(records).unwrap();
    assert_eq!(comparison.map_region_m(), comparison.plan.bounds_m());
}

#[test]
fn amcl_on_the_lds01_localizes_the_small_robot_in_the_sandbox() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = setup(dir.path(), "[-2.0,-0.5]", "[1.8,0.5]", None);
    args.push("--set=sensing.source=amcl".into());
    args.push("--set=sensing.lidar.model=lds-01".into());
    let report = run_json(&args);
    assert_eq!(report["reached"], true, "{report}");
    assert_eq!(report["wall_contact_steps"], 0, "{report}");
    let rms = report["estimate_error_rms_m"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 0.10, "{report}");
    assert!(
        report["estimate_yaw_error_max_deg"].as_f64().unwrap() < 5.0,
        "{report}"
    );
    let yaw_rms = report["estimate_yaw_error_rms_deg"].as_f64().unwrap();
    assert!(yaw_rms > 0.0 && yaw_rms <= 3.0, "{report}");
    // The filter starts from nav2_bringup's 2000 particles and KLD shrinks the set as the
    // cloud gathers, never below its 500 (the first count is after the first update).
    let particles = &report["particles"];
    let count = |k: &str| particles[k].as_u64().unwrap();
    assert!(
        count("max") <= 2000 && count("first") <= count("max"),
        "{report}"
    );
    assert!(
        count("min") >= 500 && count("min") < count("first"),
        "{report}"
    );
    assert!(count("last") >= count("min"), "{report}");
    // Nav2's flag asks every particle within 0.5 m of their mean: the sandbox's look-alike
    // corners keep a few particles further out, so the run says it never converged.
    assert!(report["estimate_converged_s"].is_null(), "{report}");
}

#[test]
fn amcl_started_off_the_truth_pulls_back_to_it() {
    // The particles spread around a pose 0.3 m beside the true start (its heading as the
    // start's, towards the first waypoint).
    let dir = tempfile::tempdir().unwrap();
    let mut args = setup(dir.path(), "[-2.0,-0.5]", "[1.8,0.5]", None);
    args.insert(1, "--robot=ideal".into());
    args.push("--set=sensing.source=amcl".into());
    args.push("--set=sensing.lidar.model=lds-01".into());
    let on_truth = run_json(&args);
    args.push("--set=sensing.amcl.initial_pose=[-1.7,-0.5,1.119]".into());
    let off = run_json(&args);
    assert_eq!(off["reached"], true, "{off}");
    let max = off["estimate_error_max_m"].as_f64().unwrap();
    let rms = off["estimate_error_rms_m"].as_f64().unwrap();
    // The first update (at the start, on the first scan) already pulls the cloud's heaviest
    // cluster within 0.25 m; it never strays further, and the rest of the run is on track.
    assert!(max < 0.25 && rms < 0.15, "{off}");
    let from_truth = on_truth["estimate_error_max_m"].as_f64().unwrap();
    assert!(
        max > from_truth,
        "started off: {max} against {from_truth} from the truth"
    );
}

#[test]
fn amcl_reads_the_scanner_where_the_description_puts_it() {
    // The small robot's scan_link sits 3.2 cm behind and 17.2 cm above its frame.
    let dir = tempfile::tempdir().unwrap();
    let mut args = setup(dir.path(), "[-2.0,-0.5]", "[1.8,0.5]", None);
    args.push("--set=sensing.source=amcl".into());
    args.push("--set=sensing.lidar.model=lds-01".into());
    args.push("--set=sensing.lidar.link=scan_link".into());
    let report = run_json(&args);
    assert_eq!(report["reached"], true, "{report}");
    assert_eq!(report["wall_contact_steps"], 0, "{report}");
    let rms = report["estimate_error_rms_m"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 0.10, "{report}");
    // A link the description does not have is named, with the ones it has.
    args.pop();
    args.push("--set=sensing.lidar.link=laser".into());
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let e = input_error(&args);
    assert!(
        e.contains("sensing.lidar.link") && e.contains("\"laser\"") && e.contains("scan_link"),
        "{e}"
    );
}

#[test]
fn the_descriptions_gazebo_ray_sensor_is_the_scanner() {
    use pathreel::run::Prepared;
    use pathreel::{Mode, RobotKind, RunSpec, Scenario};
    // The small robot with a Gazebo ray sensor on its scan link, as turtlebot3_gazebo gives its
    // LDS-01 but 180 rays, 0.1–3 m and 10 Hz.
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(robot()).unwrap().replace(
        "</robot>",
        r#"<gazebo reference="scan_link"><sensor type="ray" name="lds">
             <update_rate>10</update_rate>
             <ray><scan><horizontal><samples>180</samples><min_angle>0.0</min_angle>
               <max_angle>6.1</max_angle></horizontal></scan>
               <range><min>0.1</min><max>3.0</max></range>
               <noise><type>gaussian</type><stddev>0.02</stddev></noise></ray>
           </sensor></gazebo></robot>"#,
    );
    let with_sensor = dir.path().join("with_sensor.urdf");
    std::fs::write(&with_sensor, urdf).unwrap();
    let mut args = setup(dir.path(), "[-2.0,-0.5]", "[1.8,0.5]", None);
    args[2] = format!("--set=robot.urdf={}", with_sensor.display());
    args.push("--set=sensing.source=amcl".into());
    args.push("--set=sensing.lidar.model=description".into());
    let sets: Vec<String> = args[2..]
        .iter()
        .map(|a| a.trim_start_matches("--set=").to_string())
        .collect();
    let scenario = Scenario::load(None, &sets).unwrap();
    let spec = RunSpec::new("amcl", RobotKind::Husky, Mode::Closed, &[]);
    let prepared = Prepared::new(&spec, &scenario).unwrap();
    let lidar = &prepared.scenario().sensing.lidar;
    let f = lidar.figures();
    assert_eq!((f.samples, f.range_min, f.range_max), (180, 0.1, 3.0));
    assert_eq!((f.rate_hz, f.noise_sigma_m, f.angle_max), (10.0, 0.02, 6.1));
    // On its link: 3.2 cm behind the robot's frame.
    assert_eq!(lidar.link.as_deref(), Some("scan_link"));
    let mount = lidar.mount.unwrap();
    assert!(
        (mount[0] + 0.032).abs() < 1e-6 && mount[1].abs() < 1e-6,
        "{mount:?}"
    );
    let report = run_json(&args);
    assert_eq!(report["reached"], true, "{report}");
    assert!(
        report["estimate_error_rms_m"].as_f64().unwrap() < 0.10,
        "{report}"
    );
    // A description without one is exit 2 naming the key.
    args[2] = format!("--set=robot.urdf={}", robot());
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let e = input_error(&args);
    assert!(
        e.contains("sensing.lidar.model") && e.contains("ray sensor"),
        "{e}"
    );
}
