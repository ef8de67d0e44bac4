//! Sweeps: the reference rows, shards that merge into exactly the unsharded result, files
//! written, and bad input refused.

mod common;

use common::pathreel;

fn stdout(args: &[&str]) -> String {
    let out = pathreel(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout(args)).unwrap()
}

#[test]
fn the_reference_rows_come_out() {
    let v = json(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=1,2,5",
        "--json",
    ]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[1]["values"][0], "2");
    assert_eq!(rows[1]["control_steps"], 1057);
    assert_eq!(
        format!("{:.3}", rows[1]["max_deviation_m"].as_f64().unwrap()),
        "0.331"
    );
    assert_eq!(
        format!("{:.3}", rows[2]["max_deviation_m"].as_f64().unwrap()),
        "0.381"
    );
    let v = json(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=2,5",
        "--vary",
        "control.r_switch_m=0.2,0.5",
        "--json",
    ]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0]["values"], serde_json::json!(["2", "0.2"]));
    assert_eq!(
        format!("{:.3}", rows[0]["max_deviation_m"].as_f64().unwrap()),
        "0.126"
    );
    assert_eq!(v["sweep"]["rows_total"], 4);
    assert!(v["sweep"]["digest"].as_str().unwrap().len() == 64);
}

#[test]
fn three_shards_merge_into_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "sweep",
        "--robot",
        "ideal",
        "--mode",
        "open,closed",
        "--vary",
        "control.k_omega=1:4:1",
        "--vary",
        "control.follower=heading,stanley",
    ];
    let whole = stdout(&[&base[..], &["--json"]].concat());
    let mut files = Vec::new();
    for k in 1..=3 {
        let shard = format!("{k}/3");
        let text = stdout(&[&base[..], &["--json", "--shard", &shard]].concat());
        let path = dir.path().join(format!("shard{k}.json"));
        std::fs::write(&path, text).unwrap();
        files.push(path.display().to_string());
    }
    let mut merge: Vec<&str> = vec!["merge"];
    merge.extend(files.iter().map(String::as_str));
    let merged = stdout(&[&merge[..], &["--json"]].concat());
    assert_eq!(
        merged, whole,
        "merged shards are the unsharded document, byte for byte"
    );
    let whole_csv = stdout(&[&base[..], &["--csv"]].concat());
    assert_eq!(stdout(&[&merge[..], &["--csv"]].concat()), whole_csv);
    assert_eq!(whole_csv.lines().count(), 1 + 16);
    // A missing shard and a repeated one are named.
    let out = pathreel(&["merge", &files[0], &files[1]]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));
    let out = pathreel(&["merge", &files[0], &files[1], &files[2], &files[0]]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("in both"));
    // A shard of another sweep is refused.
    let other = stdout(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=1,2",
        "--json",
    ]);
    let other_path = dir.path().join("other.json");
    std::fs::write(&other_path, other).unwrap();
    let out = pathreel(&["merge", &files[0], other_path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another sweep"));
}

#[test]
fn rows_are_the_same_on_one_thread_and_on_every_core() {
    let base = [
        "sweep",
        "--robot",
        "ideal,husky",
        "--vary",
        "control.k_omega=2,5",
        "--json",
    ];
    let one = stdout(&[&base[..], &["--jobs", "1"]].concat());
    let all = stdout(&base);
    assert_eq!(one, all);
}

#[test]
fn a_sweep_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    stdout(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=1,2,5",
        "--out",
        out.to_str().unwrap(),
    ]);
    for name in ["sweep.json", "sweep.csv", "sweep.png"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let (w, h) = image::image_dimensions(out.join("sweep.png")).unwrap();
    assert!(w >= 800 && h >= 600);
    let two = dir.path().join("two");
    stdout(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=2,5",
        "--vary",
        "control.r_switch_m=0.2,0.5",
        "--out",
        two.to_str().unwrap(),
    ]);
    assert!(two.join("sweep.png").is_file());
}

#[test]
fn bad_sweeps_are_refused_with_the_reason() {
    for (args, expected) in [
        (vec!["--vary", "control.k_omeg=1,2"], "k_omeg"),
        (vec!["--vary", "control.k_omega=fast"], "k_omega"),
        (vec!["--vary", "control.k_omega=5:1:1"], "backwards"),
        (vec!["--vary", "control.k_omega=1:5:0"], "step"),
        (
            vec!["--vary", "control.k_omega=1:100:1", "--max-rows", "50"],
            "--max-rows 50",
        ),
        (vec!["--shard", "0/2"], "--shard"),
        (vec!["--shard", "3/2"], "--shard"),
    ] {
        let mut full = vec!["sweep", "--robot", "ideal"];
        full.extend(args.iter());
        let out = pathreel(&full);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn a_trace_file_reads_back_exactly() {
    let scenario = pathreel::Scenario::article().unwrap();
    let specs = [
        pathreel::RunSpec::new(
            "husky",
            pathreel::RobotKind::Husky,
            pathreel::Mode::Open,
            &[],
        ),
        pathreel::RunSpec::new(
            "fused",
            pathreel::RobotKind::Ideal,
            pathreel::Mode::Closed,
            &["sensing.source=fused"],
        ),
    ];
    for record in pathreel::run::run_all(&scenario, &specs).unwrap() {
        let text = record.trace.to_file();
        let back = pathreel::Trace::from_file(&text, &record.plan, &record.scenario).unwrap();
        assert_eq!(back, record.trace, "{}", record.label());
    }
    let plan = pathreel::Plan::from_scenario(&scenario).unwrap();
    assert!(pathreel::Trace::from_file("t_s,x\n1,2\n", &plan, &scenario).is_err());
}

#[test]
fn rows_render_later_from_their_traces() {
    let dir = tempfile::tempdir().unwrap();
    let traces = dir.path().join("traces");
    let traces = traces.to_str().unwrap();
    stdout(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=2,5",
        "--traces",
        traces,
        "--quiet",
    ]);
    let png = dir.path().join("f.png");
    stdout(&[
        "frame",
        "--from-traces",
        traces,
        "--rows",
        "0,1",
        "--width",
        "300",
        "--height",
        "100",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(image::image_dimensions(&png).unwrap(), (300, 100));
    let out = pathreel(&[
        "--set",
        "control.v_cruise=0.5",
        "frame",
        "--from-traces",
        traces,
        "--rows",
        "0",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another scenario"));
}
