//! Inputs a hurried user gives: every one bounded, every failure clean (exit 2 for bad input,
//! 1 for a failure while working, never a panic), nothing half-written, messages that say where.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};

use common::{fails, pathreel};

#[test]
fn runaway_numbers_are_refused_before_any_work() {
    for (set, key) in [
        ("physics.rate_hz=1e9", "physics.rate_hz"),
        ("control.v_cruise=1e-320", "control.v_cruise"),
        ("control.timeout_s=1e12", "control.timeout_s"),
        ("control.rate_hz=inf", "control.rate_hz"),
        ("control.k_omega=nan", "control.k_omega"),
        ("map.cell_size_m=1e-9", "map.cell_size_m"),
    ] {
        let e = fails(2, &["run", "--robot", "ideal", "--set", set]);
        assert!(e.contains(key), "{set}: {e}");
        assert!(e.lines().all(|l| l.len() < 400), "a short message: {e}");
    }
    let e = fails(
        2,
        &[
            "run",
            "--set",
            "physics.rate_hz=4800",
            "--set",
            "control.timeout_s=86400",
        ],
    );
    assert!(e.contains("physics steps"), "{e}");
}

#[test]
fn clip_flags_are_bounded_and_negative_numbers_parse() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip");
    let out = out.to_str().unwrap();
    for (flag, value) in [
        ("--hold", "1e9"),
        ("--speed", "-2"),
        ("--fps", "0"),
        ("--fps", "nan"),
    ] {
        let e = fails(2, &["render", flag, value, "--out", out]);
        assert!(e.contains(flag), "{flag} {value}: {e}");
        assert!(!e.contains("unexpected argument"), "{e}");
    }
    // 240 fps at a hundredth of real time: far more frames than allowed.
    let e = fails(
        2,
        &[
            "render",
            "--fps",
            "240",
            "--speed",
            "0.01",
            "--max-frames",
            "1000",
            "--out",
            out,
        ],
    );
    assert!(e.contains("--max-frames"), "{e}");
    assert!(
        !Path::new(out).exists(),
        "nothing was created for a refused clip"
    );
    let e = fails(2, &["compare", "a.png", "b.png", "--mean", "-1"]);
    assert!(e.contains("--mean -1"), "{e}");
}

#[test]
fn a_failed_render_creates_no_folders() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip");
    let out = out.to_str().unwrap();
    fails(2, &["render", "--width", "0", "--out", out]);
    fails(2, &["render", "--left", "zz", "--out", out]);
    fails(2, &["render", "--fps", "0", "--mp4", "on", "--out", out]);
    assert!(!Path::new(out).exists(), "no empty frames/ left behind");
}

#[test]
fn frame_times_and_outputs_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("f.png");
    let png = png.to_str().unwrap();
    for time in ["nan", "-5", "inf"] {
        let e = fails(2, &["frame", "--time", time, "--out", png]);
        assert!(e.contains("--time"), "{time}: {e}");
    }
    let jpg = dir.path().join("f.jpg");
    let e = fails(2, &["frame", "--out", jpg.to_str().unwrap()]);
    assert!(e.contains(".png"), "{e}");
    let e = fails(1, &["frame", "--out", "/proc/x.png"]);
    assert!(e.contains("/proc") && e.contains("cannot"), "{e}");
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args(["run", "--robot", "ideal"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end at once, as `| head -0` would.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
}

#[test]
fn messages_say_where_and_what_to_do() {
    let e = fails(2, &["--scenario", "nonexist.toml", "plan"]);
    assert!(e.contains("nonexist.toml: no such file"), "{e}");
    assert_eq!(e.matches("os error").count(), 0, "{e}");
    let e = fails(
        2,
        &[
            "run",
            "--set",
            "robot.urdf=tests/fixtures/robots/missing_collision_mesh.urdf",
        ],
    );
    assert!(
        e.contains("missing_collision_mesh.urdf:"),
        "the URDF is named: {e}"
    );
    // Revolute wheels are not found by themselves: the message says how to name them.
    let urdf = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/husky/husky.urdf"),
    )
    .unwrap()
    .replace("type=\"continuous\"", "type=\"revolute\"");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("revolute.urdf");
    std::fs::write(&file, urdf).unwrap();
    let set = format!("robot.urdf={}", file.display());
    let e = fails(2, &["run", "--set", &set]);
    assert!(
        e.contains("robot.left_wheels") && e.contains("rear_left_wheel"),
        "{e}"
    );
}

#[test]
fn run_says_which_robot_it_loaded_and_warns_of_missing_meshes() {
    let out = pathreel(&[
        "run",
        "--set",
        "robot.urdf=tests/fixtures/robots/missing_visual_mesh.urdf",
        "--set",
        "control.timeout_s=1",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stdout.contains("missing_visual_mesh.urdf") && stdout.contains("drive wheels left"),
        "{stdout}"
    );
    assert!(
        stderr.contains("warning") && stderr.contains("not_there.stl"),
        "{stderr}"
    );
}

#[test]
fn a_match_clears_the_images_of_an_earlier_mismatch() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, value: u8| {
        let path = dir.path().join(name);
        image::RgbaImage::from_pixel(8, 8, image::Rgba([value, value, value, 255]))
            .save(&path)
            .unwrap();
        path.display().to_string()
    };
    let golden = write("g.png", 10);
    let other = write("o.png", 250);
    let same = write("s.png", 10);
    fails(1, &["compare", &golden, &other]);
    assert!(dir.path().join("g-actual.png").exists());
    let out = pathreel(&["compare", &golden, &same]);
    assert!(out.status.success());
    assert!(!dir.path().join("g-actual.png").exists() && !dir.path().join("g-diff.png").exists());
}

/// A render onto a 20 MB disk: refused up front by its size estimate, and, told to try anyway,
/// it fails when the disk fills with exit 1, a message naming the full disk, only complete
/// frames and no partial file. Needs root to mount a tmpfs; says so when it cannot (and fails
/// under CI, where it must run).
#[test]
fn a_full_disk_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let mount = dir.path().join("disk");
    std::fs::create_dir(&mount).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=20m", "tmpfs"])
        .arg(&mount)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        let why = "mounting a 20 MB tmpfs failed (it needs root)";
        if std::env::var_os("CI").is_some() {
            panic!("{why}, and CI is set: this test must run there");
        }
        eprintln!("note: a_full_disk_fails_cleanly did not run: {why}");
        return;
    }
    let out = mount.join("clip");
    let out_str = out.to_str().unwrap();
    let refused = pathreel(&["render", "--out", out_str, "--mp4", "off", "--quiet"]);
    let refused_err = String::from_utf8_lossy(&refused.stderr).into_owned();
    let tried = pathreel(&[
        "render",
        "--out",
        out_str,
        "--mp4",
        "off",
        "--quiet",
        "--ignore-free-space",
    ]);
    let tried_err = String::from_utf8_lossy(&tried.stderr).into_owned();
    let frames: Vec<std::path::PathBuf> = std::fs::read_dir(out.join("frames"))
        .map(|entries| entries.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    let partial: Vec<&std::path::PathBuf> = frames
        .iter()
        .filter(|p| p.to_string_lossy().ends_with(".partial"))
        .collect();
    let complete_pngs = frames
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .all(|p| image::open(p).is_ok());
    let gif_partial = out.join(".comparison.gif.partial").exists();
    // The GIF alone onto the disk the frames filled: its writer meets the full disk itself.
    let gif_out = mount.join("gif-only");
    let gif_only = pathreel(&[
        "render",
        "--out",
        gif_out.to_str().unwrap(),
        "--mp4",
        "off",
        "--frames",
        "none",
        "--quiet",
        "--ignore-free-space",
    ]);
    let gif_only_err = String::from_utf8_lossy(&gif_only.stderr).into_owned();
    let gif_only_left: Vec<String> = std::fs::read_dir(&gif_out)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    let _ = Command::new("umount").arg(&mount).status();
    assert_eq!(refused.status.code(), Some(2), "{refused_err}");
    assert!(refused_err.contains("MB free"), "{refused_err}");
    assert_eq!(tried.status.code(), Some(1), "{tried_err}");
    assert!(tried_err.contains("disk holding it is full"), "{tried_err}");
    assert!(
        partial.is_empty() && !gif_partial,
        "partial files left: {partial:?}"
    );
    assert!(complete_pngs, "every frame left is a whole PNG");
    assert!(!tried_err.contains("panicked"), "{tried_err}");
    assert_eq!(gif_only.status.code(), Some(1), "{gif_only_err}");
    assert!(
        gif_only_err.contains("disk holding it is full"),
        "{gif_only_err}"
    );
    assert!(gif_only_left.is_empty(), "left behind: {gif_only_left:?}");
}
