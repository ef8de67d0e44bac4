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

/// A 200-row ideal-robot sweep, as arguments.
const TWO_HUNDRED: [&str; 7] = [
    "sweep",
    "--robot",
    "ideal",
    "--vary",
    "control.k_omega=0.5:10:0.5",
    "--vary",
    "control.r_switch_m=0.1:1:0.1",
];

fn files_of(dir: &std::path::Path) -> Vec<Vec<u8>> {
    ["sweep.json", "sweep.csv", "sweep.png"]
        .iter()
        .map(|name| std::fs::read(dir.join(name)).unwrap())
        .collect()
}

#[test]
fn rows_stream_to_rows_jsonl_and_the_files_are_the_documents() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let args = [&TWO_HUNDRED[..], &["--quiet"]].concat();
    stdout(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    let rows = std::fs::read_to_string(out.join("rows.jsonl")).unwrap();
    let lines: Vec<&str> = rows.lines().collect();
    assert_eq!(lines.len(), 201, "a header and 200 rows");
    assert!(
        lines[0].contains("\"pathreel_sweep_rows\":1"),
        "{}",
        lines[0]
    );
    let mut indices: Vec<u64> = lines[1..]
        .iter()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["index"]
                .as_u64()
                .unwrap()
        })
        .collect();
    indices.sort();
    assert_eq!(indices, (0..200).collect::<Vec<u64>>());
    // The files written from the rows are the documents a sweep prints.
    let printed = stdout(&[&args[..], &["--json"]].concat());
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.json")).unwrap(),
        printed
    );
    let printed = stdout(&[&args[..], &["--csv"]].concat());
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.csv")).unwrap(),
        printed
    );
}

/// `kill -9` at several moments of a 200-row sweep, then `--resume`: the same files as an
/// uninterrupted run, byte for byte.
#[test]
fn a_killed_sweep_resumes_into_the_same_files() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let quiet = [&TWO_HUNDRED[..], &["--quiet"]].concat();
    stdout(&[&quiet[..], &["--out", whole.to_str().unwrap()]].concat());
    let expected = files_of(&whole);
    let mut interrupted = 0;
    for (n, kill_ms) in [40u64, 150, 300, 450].into_iter().enumerate() {
        let out = dir.path().join(format!("killed_{n}"));
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pathreel"))
            .args(&quiet)
            .args(["--out", out.to_str().unwrap()])
            .env("NODEVICE_SELECT", "1")
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(kill_ms));
        // SIGKILL: nothing of the sweep runs after it.
        let _ = child.kill();
        let status = child.wait().unwrap();
        let kept = std::fs::read_to_string(out.join("rows.jsonl"))
            .map_or(0, |t| t.lines().count().saturating_sub(1));
        if !status.success() && kept < 200 {
            interrupted += 1;
        }
        stdout(&[&quiet[..], &["--out", out.to_str().unwrap(), "--resume"]].concat());
        assert_eq!(
            files_of(&out),
            expected,
            "killed after {kill_ms} ms ({kept} rows kept)"
        );
    }
    assert!(interrupted >= 1, "no kill landed mid-sweep");
}

#[test]
fn a_torn_last_line_is_run_again_and_another_sweep_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let small = [
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=1:6:1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    stdout(&small);
    let expected = files_of(&out);
    let rows_file = out.join("rows.jsonl");
    let text = std::fs::read_to_string(&rows_file).unwrap();
    // Cut the file inside its last row, and drop the documents: a kill mid-write.
    std::fs::write(&rows_file, &text[..text.len() - 20]).unwrap();
    for name in ["sweep.json", "sweep.csv", "sweep.png"] {
        std::fs::remove_file(out.join(name)).unwrap();
    }
    stdout(&[&small[..], &["--resume"]].concat());
    assert_eq!(files_of(&out), expected);
    assert_eq!(
        std::fs::read_to_string(&rows_file).unwrap().lines().count(),
        7
    );
    // Another sweep into the same folder: refused, saying what differs.
    let out_arg = out.to_str().unwrap();
    let e = common::input_error(&[
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=1,2",
        "--quiet",
        "--out",
        out_arg,
        "--resume",
    ]);
    assert!(e.contains("holds rows of another sweep"), "{e}");
    assert!(e.contains("this sweep [control.k_omega=1,2]"), "{e}");
    let e = common::input_error(&[
        "--set",
        "control.v_cruise=0.5",
        "sweep",
        "--robot",
        "ideal",
        "--vary",
        "control.k_omega=1:6:1",
        "--quiet",
        "--out",
        out_arg,
        "--resume",
    ]);
    assert!(e.contains("its scenario differs"), "{e}");
}
