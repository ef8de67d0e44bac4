//! The rapier Husky: SPEC §3's fidelity bands, determinism, and the URDF loader on fixtures that
//! carry the quirks of real-world files.

use std::path::{Path, PathBuf};
use std::process::Command;

use pathreel::experiments::{Report, article_report};
use pathreel::model::{Geometry, LoadOptions, RobotModel, mesh::load_mesh};
use pathreel::sim::build_robot;
use pathreel::{Mode, Plan, RobotKind, Scenario};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robots")
        .join(name)
}

fn report() -> &'static Report {
    static REPORT: std::sync::OnceLock<Report> = std::sync::OnceLock::new();
    REPORT.get_or_init(|| article_report(&Scenario::article().unwrap()).unwrap())
}

fn row(label: &str) -> &'static pathreel::experiments::Row {
    report().rows.iter().find(|r| r.label == label).unwrap()
}

#[test]
fn straight_line_lands_within_5_cm() {
    let s = &report().straight;
    assert!(s.landing_error_m < 0.05, "{s:?}");
    assert!(s.heading_drift_deg.abs() < 0.5, "{s:?}");
}

#[test]
fn open_loop_under_rotates_hits_the_wall_and_ends_far_off() {
    let open = row("husky open");
    let turn = open.metrics.first_turn_deg.unwrap();
    assert!(turn > 5.0 && turn < 40.0, "first 45° turn turned {turn}°");
    let [x, _] = open.first_contact_at.expect("the open loop touches a wall");
    assert!(x < 15.0, "first contact before the wall column, at x {x}");
    assert!(open.metrics.wall_contact_steps > 0);
    assert!(open.metrics.goal_error_m > 10.0, "{:?}", open.metrics);
    assert!(!open.metrics.reached);
}

#[test]
fn closed_loop_threads_the_gap() {
    let m = &row("husky closed").metrics;
    assert!(m.reached, "{m:?}");
    assert!(m.goal_error_m < 0.1);
    assert_eq!(m.wall_contact_steps, 0);
    assert!(m.time_s < 75.0);
}

#[test]
fn odometry_believes_it_arrived_while_stuck() {
    let m = &row("husky odometry").metrics;
    assert_eq!(m.believed_reached, Some(true));
    assert!(m.believed_goal_error_m.unwrap() < 0.1);
    assert!(!m.reached);
    assert!(m.goal_error_m > 1.0, "{m:?}");
}

#[test]
fn parameter_experiments_reach_on_both_robots() {
    for label in [
        "husky closed r_switch 0.2",
        "ideal closed r_switch 0.2",
        "husky closed k_omega 5",
        "ideal closed k_omega 5",
    ] {
        let m = &row(label).metrics;
        assert!(m.reached && m.wall_contact_steps == 0, "{label}: {m:?}");
    }
    assert!(
        report().fidelity.iter().all(|v| v.pass),
        "{:#?}",
        report().fidelity
    );
}

#[test]
fn husky_runs_are_bit_identical() {
    let scenario = Scenario::article().unwrap();
    let plan = Plan::from_scenario(&scenario).unwrap();
    for mode in [Mode::Open, Mode::Closed] {
        let traces: Vec<_> = (0..2)
            .map(|_| {
                let mut robot = build_robot(RobotKind::Husky, &scenario, &plan).unwrap();
                pathreel::run(robot.as_mut(), &plan, &scenario, mode).unwrap()
            })
            .collect();
        assert_eq!(traces[0].to_csv(), traces[1].to_csv(), "{mode:?}");
        assert_eq!(traces[0], traces[1], "{mode:?}: link poses differ");
        assert!(!traces[0].samples[5].links.is_empty());
    }
}

#[test]
fn loads_a_ros_style_urdf() {
    let path = fixture("husky_like/urdf/robot.urdf");
    let model = RobotModel::from_file(&path, &LoadOptions::default()).unwrap();
    let base = &model.links[model.link_index("base_link").unwrap()];
    let meshes: Vec<&Geometry> = base.visuals.iter().map(|v| &v.geometry).collect();
    let Geometry::Mesh { path: stl, .. } = meshes[0] else {
        panic!("{meshes:?}")
    };
    assert!(
        stl.is_file() && stl.ends_with("meshes/part.stl"),
        "package:// → {stl:?}"
    );
    let Geometry::Mesh { path: obj, scale } = meshes[1] else {
        panic!("{meshes:?}")
    };
    assert!(obj.is_file(), "relative path → {obj:?}");
    assert_eq!(*scale, [2.0; 3]);
    assert!(matches!(meshes[2], Geometry::Sphere { .. }));
    assert_eq!(
        base.visuals[0].colour,
        [0.8, 0.8, 0.0, 1.0],
        "named material"
    );
    assert_eq!(
        base.visuals[1].colour,
        [0.9, 0.1, 0.1, 1.0],
        "inline material"
    );
    assert_eq!(
        base.visuals[2].colour,
        [0.7, 0.7, 0.7, 1.0],
        "no material: grey"
    );
    // The xacro leftover in the IMU joint was expanded to its default.
    let imu = model.joints.iter().find(|j| j.name == "imu_joint").unwrap();
    assert!((imu.origin.translation.x - 0.19).abs() < 1e-6);
    assert!((imu.origin.translation.z - 0.149).abs() < 1e-6);
    let wheels = model.drive_wheels(None).unwrap();
    assert_eq!(
        (wheels.left.len(), wheels.right.len(), wheels.radius_m),
        (2, 2, 0.17)
    );
    assert_eq!(load_mesh(stl).unwrap().triangle_count(), 4);
    let tetra = load_mesh(obj).unwrap();
    assert_eq!(tetra.triangle_count(), 4);
    assert_eq!(
        tetra.normals.len(),
        tetra.positions.len(),
        "flat normals made"
    );
}

#[test]
fn a_loaded_urdf_drives() {
    let mut scenario = Scenario::article().unwrap();
    scenario.robot.urdf = fixture("husky_like/urdf/robot.urdf").display().to_string();
    let plan = Plan::from_scenario(&scenario).unwrap();
    let mut robot = build_robot(RobotKind::Husky, &scenario, &plan).unwrap();
    let trace = pathreel::run(robot.as_mut(), &plan, &scenario, Mode::Closed).unwrap();
    let start = trace.samples[0].pose;
    assert!(
        trace.metrics.final_pose.distance_to(start.position()) > 5.0,
        "{:?}",
        trace.metrics
    );
}

fn load_error(name: &str) -> String {
    let mut scenario = Scenario::article().unwrap();
    scenario.robot.urdf = fixture(name).display().to_string();
    // A robot that tips says so, rather than being settled again at a steadier solver.
    scenario.physics.steady_retry = false;
    let plan = Plan::from_scenario(&scenario).unwrap();
    match build_robot(RobotKind::Husky, &scenario, &plan) {
        Ok(_) => panic!("{name} should not load"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_robot_descriptions_are_reported() {
    let e = load_error("no_such_robot.urdf");
    assert!(
        e.contains("no_such_robot.urdf") && e.contains("cannot read"),
        "{e}"
    );
    let e = load_error("broken.urdf");
    assert!(
        e.contains("broken.urdf") && e.contains("not a valid URDF"),
        "{e}"
    );
    let e = load_error("missing_collision_mesh.urdf");
    assert!(
        e.contains("not_there.stl") && e.contains("collision"),
        "{e}"
    );
    let e = load_error("no_wheels.urdf");
    assert!(e.contains("no drive wheels"), "{e}");
    let e = load_error("zero_mass.urdf");
    assert!(e.contains("mass"), "{e}");
    let e = load_error("tipping.urdf");
    assert!(e.contains("tipped over"), "{e}");
}

#[test]
fn a_missing_visual_mesh_is_not_fatal() {
    let path = fixture("missing_visual_mesh.urdf");
    let model = RobotModel::from_file(&path, &LoadOptions::default()).unwrap();
    let base = &model.links[model.link_index("base_link").unwrap()];
    let Geometry::Mesh { path: missing, .. } = &base.visuals[0].geometry else {
        panic!()
    };
    let e = load_mesh(missing).unwrap_err().to_string();
    assert!(e.contains("not_there.stl"), "{e}");
    let mut scenario = Scenario::article().unwrap();
    scenario.robot.urdf = path.display().to_string();
    let plan = Plan::from_scenario(&scenario).unwrap();
    assert!(build_robot(RobotKind::Husky, &scenario, &plan).is_ok());
}

#[test]
fn drive_wheels_can_be_named_in_the_scenario() {
    let mut scenario = Scenario::load(
        None,
        &[
            r#"robot.left_wheels=["rear_left_wheel"]"#.into(),
            r#"robot.right_wheels=["rear_right_wheel"]"#.into(),
        ],
    )
    .unwrap();
    let plan = Plan::from_scenario(&scenario).unwrap();
    let mut robot = build_robot(RobotKind::Husky, &scenario, &plan).unwrap();
    let trace = pathreel::run(robot.as_mut(), &plan, &scenario, Mode::Closed).unwrap();
    assert!(
        trace
            .metrics
            .final_pose
            .distance_to(trace.samples[0].pose.position())
            > 5.0
    );
    scenario.robot.left_wheels = vec!["no_such_joint".into()];
    let e = build_robot(RobotKind::Husky, &scenario, &plan)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("no_such_joint"), "{e}");
    scenario.robot.right_wheels.clear();
    let e = build_robot(RobotKind::Husky, &scenario, &plan)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("both sides"), "{e}");
}

/// An expanded URDF as ROS's xacro writes it keeps the source's comments, `$(find …)` in them
/// included: it loads as it is, the same robot as without the comments.
#[test]
fn an_expanded_urdf_with_xacro_in_its_comments_loads_unchanged() {
    let path = fixture("husky_like/urdf/robot.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    let at = text.find("<link").unwrap();
    let commented = format!(
        "{}<!-- <xacro:include filename=\"$(find husky_description)/urdf/decorations.urdf.xacro\"/> -->\n  <!-- $(arg laser_enabled) -->\n{}",
        &text[..at],
        &text[at..]
    );
    let options = LoadOptions::default();
    let plain = RobotModel::from_str(&text, &path, &options).unwrap();
    let with_comments = RobotModel::from_str(&commented, &path, &options).unwrap();
    assert_eq!(with_comments.links.len(), plain.links.len());
    assert_eq!(with_comments.joints.len(), plain.joints.len());
    // Outside a comment the same text is still refused, naming what to do.
    let bare = format!(
        "{}<!-- x --> $(find husky_description)\n{}",
        &text[..at],
        &text[at..]
    );
    let e = RobotModel::from_str(&bare, &path, &options).unwrap_err();
    assert!(e.to_string().contains("xacro"), "{e}");
}

#[test]
fn a_collada_mesh_through_package_path_is_drawn_in_its_own_colour() {
    // The URDF lies outside its package: without robot.package_path the package is not found.
    let urdf =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/urdf_elsewhere/dae_bot.urdf");
    let out = Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args(["--set", &format!("robot.urdf={}", urdf.display())])
        .args(["--set", "control.timeout_s=5", "run"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{e}");
    let e = pathreel::run::load_scenario(None, &[format!("robot.urdf={}", urdf.display())])
        .and_then(|s| pathreel::sim::build_robot(RobotKind::Husky, &s, &Plan::from_scenario(&s)?))
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("`dae_bot`") && e.contains("robot.package_path"),
        "{e}"
    );
    // With it, the box is drawn in its COLLADA material's colour (the URDF says yellow): the
    // same frame with the material turned green turns those pixels green.
    let dir = tempfile::tempdir().unwrap();
    let copy = |colour: &str, name: &str| {
        let package = dir.path().join(name).join("dae_bot");
        std::fs::create_dir_all(package.join("meshes")).unwrap();
        let robots = fixture("dae_bot");
        std::fs::copy(robots.join("package.xml"), package.join("package.xml")).unwrap();
        let dae = std::fs::read_to_string(robots.join("meshes/body.dae")).unwrap();
        std::fs::write(
            package.join("meshes/body.dae"),
            dae.replace("0.8 0.1 0.1 1", colour),
        )
        .unwrap();
        package.parent().unwrap().to_path_buf()
    };
    let frame = |packages: &Path| {
        let png = packages.join("frame.png");
        let out = Command::new(env!("CARGO_BIN_EXE_pathreel"))
            .args(["--set", &format!("robot.urdf={}", urdf.display())])
            .args([
                "--set",
                &format!("robot.package_path=[{:?}]", packages.display().to_string()),
            ])
            .args([
                "frame", "--time", "4", "--layout", "chase", "--width", "320", "--height",
            ])
            .args(["240", "--out", png.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        image::open(&png).unwrap().to_rgb8()
    };
    let (red, green) = (
        frame(&copy("0.8 0.1 0.1 1", "red")),
        frame(&copy("0.1 0.8 0.1 1", "green")),
    );
    let turned = red
        .pixels()
        .zip(green.pixels())
        .filter(|(r, g)| {
            let (r, g) = (r.0.map(i32::from), g.0.map(i32::from));
            r[0] > r[1] + 60 && g[1] > g[0] + 60
        })
        .count();
    assert!(turned > 300, "{turned} pixels turned from red to green");
}

#[test]
fn a_xacro_description_expands_with_its_arguments_and_packages_and_drives() {
    let xacro = fixture("dae_bot/urdf/dae_bot.urdf.xacro");
    let scenario = |args: &str| {
        Scenario::load(
            None,
            &[
                format!("robot.urdf={}", xacro.display()),
                format!("robot.xacro_args={{{args}}}"),
            ],
        )
        .unwrap()
    };
    let model = RobotModel::for_scenario(&scenario("")).unwrap();
    let wheels = model.drive_wheels_of(&scenario("").robot).unwrap();
    assert_eq!((wheels.left.len(), wheels.right.len()), (2, 2));
    assert!((wheels.radius_m - 0.17).abs() < 1e-6, "{}", wheels.radius_m);
    assert!(model.link_index("mast").is_none());
    let with = scenario("wheel_radius = \"0.2\", with_mast = \"true\"");
    let model = RobotModel::for_scenario(&with).unwrap();
    let wheels = model.drive_wheels_of(&with.robot).unwrap();
    assert!((wheels.radius_m - 0.2).abs() < 1e-6, "{}", wheels.radius_m);
    assert!(model.link_index("mast").is_some());
    // The body is the package's COLLADA box, found through $(find) and package:// alike.
    let base = &model.links[model.link_index("base_link").unwrap()];
    let Geometry::Mesh { path, .. } = &base.visuals[0].geometry else {
        panic!("{:?}", base.visuals)
    };
    assert!(
        path.is_file() && path.ends_with("dae_bot/meshes/body.dae"),
        "{path:?}"
    );
    // And it drives: the Husky's closed loop on the article's map, on this description.
    let s = scenario("");
    let plan = Plan::from_scenario(&s).unwrap();
    let mut robot = build_robot(RobotKind::Husky, &s, &plan).unwrap();
    let trace = pathreel::run(robot.as_mut(), &plan, &s, Mode::Closed).unwrap();
    assert!(trace.metrics.reached, "{:?}", trace.metrics);
    // A bad argument is the file's error, named.
    let e = RobotModel::for_scenario(&scenario("with_mast = \"maybe\""))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dae_bot.urdf.xacro") && e.contains("xacro"),
        "{e}"
    );
}

/// The scenario an ideal open-loop run of `base` with `set` drives on, its robot's geometry
/// filled in.
fn prepared_scenario(base: &Scenario, set: &[&str]) -> Scenario {
    let spec = pathreel::RunSpec::new("prepared", RobotKind::Ideal, Mode::Open, set);
    pathreel::run::Prepared::new(&spec, base)
        .unwrap()
        .scenario()
        .clone()
}

#[test]
fn the_footprint_is_the_descriptions_unless_the_scenario_sets_it() {
    let footprint =
        |base: &Scenario, set: &[&str]| prepared_scenario(base, set).robot.footprint_m.unwrap();
    // The builtin Husky keeps the article's outline.
    let article = Scenario::load(None, &[]).unwrap();
    assert_eq!(article.robot.footprint_m, None);
    assert_eq!(footprint(&article, &[]), [1.0, 0.69]);
    // A description's own: the caster robot's chassis box reaches 0.102 m behind its frame and
    // its wheels 0.089 m to each side, so the box centred on its frame is 0.204 × 0.178 m.
    let caster = fixture("caster_bot/caster_bot.urdf");
    let small = Scenario::load(None, &[format!("robot.urdf={}", caster.display())]).unwrap();
    let [length, width] = footprint(&small, &[]);
    assert!((length - 0.204).abs() < 1e-5, "{length}");
    assert!((width - 0.178).abs() < 1e-4, "{width}");
    assert_eq!(
        pathreel::run::robot_footprint_m(&small).unwrap(),
        [length, width]
    );
    // The scenario's key wins.
    assert_eq!(
        footprint(&small, &["robot.footprint_m=[0.3, 0.2]"]),
        [0.3, 0.2]
    );
}

#[test]
fn the_tread_is_the_descriptions_unless_the_scenario_sets_it() {
    use pathreel::RunSpec;
    use pathreel::run::Prepared;
    let spec = |set: &[&str]| RunSpec::new("t", RobotKind::Ideal, Mode::Open, set);
    let tread =
        |base: &Scenario, set: &[&str]| prepared_scenario(base, set).control.tread_m.unwrap();
    // The builtin Husky keeps the article's 0.555, though its wheel joints stand 0.5708 apart.
    let article = Scenario::load(None, &[]).unwrap();
    assert_eq!(article.control.tread_m, None);
    assert_eq!(tread(&article, &[]), 0.555);
    let husky = RobotModel::builtin_husky().unwrap();
    let wheels = husky.drive_wheels_of(&article.robot).unwrap();
    assert!((wheels.tread_m - 0.5708).abs() < 1e-6, "{}", wheels.tread_m);
    // A description's own: the fixture's wheels are 0.56 m apart; the scenario's key wins.
    let xacro = fixture("dae_bot/urdf/dae_bot.urdf.xacro");
    let dae_bot = Scenario::load(None, &[format!("robot.urdf={}", xacro.display())]).unwrap();
    assert!((tread(&dae_bot, &[]) - 0.56).abs() < 1e-6);
    assert_eq!(tread(&dae_bot, &["control.tread_m=0.5"]), 0.5);
    assert_eq!(tread(&article, &["control.tread_m=0.5"]), 0.5);
    // The open loop's in-place turns are worked out with it: the wheels differ by the turn rate
    // times the tread.
    let turn_tread = |set: &[&str]| {
        let record = Prepared::new(&spec(set), &dae_bot)
            .unwrap()
            .execute(None)
            .unwrap();
        let turn = record
            .trace
            .samples
            .iter()
            .find(|s| (s.wheels.left + s.wheels.right).abs() < 1e-9 && s.wheels.left != 0.0)
            .expect("an in-place turn");
        (turn.wheels.right - turn.wheels.left).abs() / record.scenario.control.omega_turn
    };
    assert!((turn_tread(&[]) - 0.56).abs() < 1e-6);
    assert!((turn_tread(&["control.tread_m=0.555"]) - 0.555).abs() < 1e-9);
}

#[test]
fn a_caster_robot_of_turtlebot3_size_settles_and_reaches_at_eight_substeps() {
    // TurtleBot3 Burger's size and masses (28.5 g wheels on a 0.94 kg body), as published robots
    // of that size are: at the default one substep of two passes it tips over while settling (a
    // chassis 33 times its wheels, dropped three wheel radii: docs/robots.md); at eight of four
    // it settles, and pure pursuit, or the heading follower at a switch radius of the map's
    // scale, takes it through the gap.
    let scenario = |set: &[&str]| {
        let mut all = vec![
            format!(
                "robot.urdf={}",
                fixture("caster_bot/caster_bot.urdf").display()
            ),
            "map.cell_size_m=0.3".to_string(),
            "control.v_cruise=0.2".to_string(),
            "control.v_max=0.22".to_string(),
        ];
        all.extend(set.iter().map(|s| s.to_string()));
        Scenario::load(None, &all).unwrap()
    };
    let spec = pathreel::RunSpec::new("caster", RobotKind::Husky, Mode::Closed, &[]);
    // Why it tips, and what to set, in the error (with the retry at a steadier solver off).
    let tipped = pathreel::run::execute(&spec, &scenario(&["physics.steady_retry=false"]))
        .unwrap_err()
        .to_string();
    for part in [
        "tipped over while settling",
        "is 33× its lightest wheel (28.5 g)",
        "(3.0 wheel radii)",
        "set them to 8 and 4",
    ] {
        assert!(tipped.contains(part), "{part:?} not in {tipped:?}");
    }
    let s = scenario(&[
        "physics.solver_iterations=8",
        "physics.pgs_iterations=4",
        "control.follower=\"pure_pursuit\"",
        "control.lookahead_m=0.2",
    ]);
    let model = RobotModel::for_scenario(&s).unwrap();
    let wheels = model.drive_wheels_of(&s.robot).unwrap();
    assert!((wheels.tread_m - 0.16).abs() < 1e-6, "{}", wheels.tread_m);
    assert!(
        (wheels.radius_m - 0.033).abs() < 1e-6,
        "{}",
        wheels.radius_m
    );
    let record = pathreel::run::execute(&spec, &s).unwrap();
    assert_eq!(
        record.scenario.control.tread_m,
        Some(f64::from(wheels.tread_m))
    );
    let m = &record.trace.metrics;
    assert!(m.reached && m.wall_contact_steps == 0, "{m:?}");
    // The article's heading follower too, with its switch radius scaled to the 0.3 m cells.
    let heading = scenario(&[
        "physics.solver_iterations=8",
        "physics.pgs_iterations=4",
        "control.r_switch_m=0.05",
    ]);
    let m = pathreel::run::execute(&spec, &heading)
        .unwrap()
        .trace
        .metrics;
    assert!(m.reached && m.wall_contact_steps == 0, "{m:?}");
    // With no physics key it tips at the default solver, is settled again at 8 × 4 and runs
    // exactly as the run that asked for 8 × 4.
    let by_default = pathreel::run::execute(&spec, &scenario(&["control.r_switch_m=0.05"]))
        .unwrap()
        .trace;
    assert_eq!(by_default.metrics, m);
    assert_eq!(
        pathreel::run::execute(&spec, &heading)
            .unwrap()
            .trace
            .samples,
        by_default.samples
    );
    // Its caster slides on the ground (a fixed link, friction 1.0) without braking the open
    // loop's in-place turns: the first one turns 40.9° of the 45° commanded (41.2° with a
    // frictionless caster, docs/robots.md).
    let open = pathreel::run::execute(
        &pathreel::RunSpec::new("caster open", RobotKind::Husky, Mode::Open, &[]),
        &s,
    )
    .unwrap();
    let turn = open.trace.metrics.first_turn_deg.unwrap();
    assert!((40.0..46.0).contains(&turn), "{turn}");
}

#[test]
fn swapped_wheel_sides_are_refused_naming_the_keys() {
    let caster = fixture("caster_bot/caster_bot.urdf");
    let scenario = Scenario::load(
        None,
        &[
            format!("robot.urdf={}", caster.display()),
            r#"robot.left_wheels=["wheel_right_joint"]"#.to_string(),
            r#"robot.right_wheels=["wheel_left_joint"]"#.to_string(),
        ],
    )
    .unwrap();
    let model = RobotModel::for_scenario(&scenario).unwrap();
    let error = model
        .drive_wheels_of(&scenario.robot)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains(
            "stand -0.1600 m from the right ones: the left (+y) side's wheels must be left"
        ),
        "{error}"
    );
    assert!(
        error.contains("robot.left_wheels / robot.right_wheels"),
        "{error}"
    );
}
