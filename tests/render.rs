//! The renderer and the clip: determinism, sizes (odd widths included), frame counts, and the
//! error paths a user meets. Frames are small so the software adapter renders them quickly.

use std::path::Path;
use std::process::{Command, Output};

use pathreel::Scenario;
use pathreel::render::{Antialias, Comparison, ComparisonRenderer, Layout, RenderOptions};
use pathreel::run::run_all;

fn comparison() -> &'static Comparison {
    static COMPARISON: std::sync::OnceLock<Comparison> = std::sync::OnceLock::new();
    COMPARISON.get_or_init(|| {
        let scenario = Scenario::article().unwrap();
        Comparison::new(run_all(&scenario, &scenario.runs[..2]).unwrap()).unwrap()
    })
}

fn small(width: u32, height: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        ..Default::default()
    }
}

fn pathreel(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the pathreel binary runs")
}

/// Runs the binary and checks it succeeded (its stderr is the failure's message).
fn pathreel_ok(args: &[&str], env: &[(&str, &str)]) -> Output {
    let output = pathreel(args, env);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn png_size(path: &Path) -> (u32, u32) {
    image::image_dimensions(path).unwrap()
}

#[test]
fn the_same_frame_twice_is_byte_identical() {
    let mut a = ComparisonRenderer::new(comparison(), small(320, 107)).unwrap();
    let first = a.render(25.0).unwrap();
    let again = a.render(25.0).unwrap();
    let mut b = ComparisonRenderer::new(comparison(), small(320, 107)).unwrap();
    let other_renderer = b.render(25.0).unwrap();
    assert_eq!(first, again);
    assert_eq!(first, other_renderer);
    assert_eq!(first.rgba.len(), 320 * 107 * 4);
    // Frames in another order: still the same bytes (the cameras depend on time only).
    b.render(50.0).unwrap();
    assert_eq!(b.render(25.0).unwrap(), first);
}

/// The map panels' world drawn once and copied in gives the very pixels of drawing it on every
/// frame: at the start, mid-run with robots near walls, and after the end marks appear.
#[test]
fn the_backdrop_changes_no_pixel() {
    let mut with = ComparisonRenderer::new(comparison(), small(480, 160)).unwrap();
    let options = RenderOptions {
        backdrop: false,
        ..small(480, 160)
    };
    let mut without = ComparisonRenderer::new(comparison(), options).unwrap();
    // On GL too (tests/gl.rs), which copies only the colour.
    assert!(with.uses_backdrop());
    assert!(!without.uses_backdrop());
    for t in [0.0, 22.0, 40.0, 80.0] {
        assert!(
            with.render(t).unwrap() == without.render(t).unwrap(),
            "t = {t} s"
        );
    }
}

#[test]
fn frames_change_with_time() {
    let mut r = ComparisonRenderer::new(comparison(), small(240, 80)).unwrap();
    assert_ne!(r.render(5.0).unwrap(), r.render(30.0).unwrap());
}

#[test]
fn odd_widths_read_back_without_padding_bytes() {
    let mut r = ComparisonRenderer::new(comparison(), small(1000, 60)).unwrap();
    let frame = r.render(10.0).unwrap();
    assert_eq!(frame.rgba.len(), 1000 * 60 * 4);
    // The last column is scene (sky or ground), not padding: fully opaque, not black.
    for y in 0..60 {
        let i = (y * 1000 + 999) * 4;
        let px = &frame.rgba[i..i + 4];
        assert_eq!(px[3], 255, "row {y}");
        assert!(px[0] > 100, "row {y}: {px:?}");
    }
}

#[test]
fn every_antialias_mode_and_layout_renders() {
    for antialias in [Antialias::Fxaa, Antialias::Msaa, Antialias::Off] {
        for layout in [
            "three",
            "two",
            "map",
            "auto",
            "chase,plot/map",
            "plot:heading,map",
        ] {
            let options = RenderOptions {
                antialias,
                layout: Layout::parse(layout).unwrap(),
                ..small(150, 50)
            };
            let mut r = ComparisonRenderer::new(comparison(), options).unwrap();
            assert_eq!(r.render(12.0).unwrap().rgba.len(), 150 * 50 * 4);
        }
    }
}

#[test]
fn map_panel_shows_the_scene_colours() {
    let options = RenderOptions {
        layout: Layout::parse("map").unwrap(),
        antialias: Antialias::Off,
        ..small(300, 300)
    };
    let mut r = ComparisonRenderer::new(comparison(), options).unwrap();
    let frame = r.render(60.0).unwrap();
    let count = |rgb: [u8; 3]| frame.rgba.chunks(4).filter(|p| p[..3] == rgb).count();
    let red_trace = comparison().runs[0].record.colour;
    let blue_trace = comparison().runs[1].record.colour;
    assert!(
        count(red_trace) > 10,
        "open-loop trace drawn in its exact colour"
    );
    assert!(
        count(blue_trace) > 50,
        "closed-loop trace drawn in its exact colour"
    );
    assert!(count([255, 140, 0]) > 10, "planned path");
    assert!(count([220, 30, 30]) > 20, "goal square");
}

#[test]
fn a_short_clip_has_the_right_frames() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().display().to_string();
    // 59.05 s at 60× and 5 fps: frames 0..=4 play, 0.4 s hold = 2 more.
    let output = pathreel_ok(
        &[
            "render", "--width", "200", "--height", "67", "--fps", "5", "--speed", "60", "--hold",
            "0.4", "--out", &out, "--mp4", "off", "--quiet",
        ],
        &[],
    );
    let summary = String::from_utf8_lossy(&output.stdout);
    assert!(summary.contains("rendered 7 frames"), "{summary}");
    let mut frames: Vec<_> = std::fs::read_dir(dir.path().join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    frames.sort();
    let expected: Vec<String> = (0..7).map(pathreel::video::frame_name).collect();
    assert_eq!(frames, expected, "only complete, numbered frames");
    for name in &frames {
        assert_eq!(png_size(&dir.path().join("frames").join(name)), (200, 67));
    }
    let gif = std::fs::File::open(dir.path().join("comparison.gif")).unwrap();
    let mut decoder = gif::DecodeOptions::new().read_info(gif).unwrap();
    assert_eq!((decoder.width(), decoder.height()), (200, 67));
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        delays.push(frame.delay);
    }
    assert_eq!(
        delays,
        vec![20, 20, 20, 20, 60],
        "5 fps, the last held 0.4 s longer"
    );
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// At 10 fps with --gif-fps 5 the GIF takes every other frame and the last: 59.05 s at 60×
/// plays frames 0..=9 (0.1 s each); the GIF shows 0, 2, 4, 6, 8 for 0.2 s, and 9, the last, for
/// 0.1 s plus the 0.5 s hold.
#[test]
fn the_gif_takes_every_other_frame_at_half_the_rate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().display().to_string();
    pathreel_ok(
        &[
            "render",
            "--width",
            "120",
            "--height",
            "40",
            "--fps",
            "10",
            "--speed",
            "60",
            "--hold",
            "0.5",
            "--gif-fps",
            "5",
            "--out",
            &out,
            "--mp4",
            "off",
            "--quiet",
        ],
        &[],
    );
    let frames = std::fs::read_dir(dir.path().join("frames"))
        .unwrap()
        .count();
    assert_eq!(frames, 15, "the PNG frames keep every frame and the hold");
    let gif = std::fs::File::open(dir.path().join("comparison.gif")).unwrap();
    let mut decoder = gif::DecodeOptions::new().read_info(gif).unwrap();
    let mut delays = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        delays.push(frame.delay);
    }
    assert_eq!(delays, vec![20, 20, 20, 20, 10, 60]);
    let bad = pathreel(&["render", "--gif-fps", "0", "--out", &out], &[]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--gif-fps 0"));
}

#[test]
fn no_adapter_names_the_package() {
    // No DirectX on Linux: wgpu finds no adapter at all.
    let out = pathreel(
        &["frame", "--out", "/tmp/never-written.png"],
        &[("WGPU_BACKEND", "dx12")],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Not the input's fault: the machine lacks an adapter, so it failed while working.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert!(!stderr.contains("panicked"));
}

fn input_error(args: &[&str]) -> String {
    let out = pathreel(args, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    stderr
}

#[test]
fn bad_render_options_are_explained() {
    let e = input_error(&["frame", "--width", "0", "--out", "/tmp/x.png"]);
    assert!(e.contains("at least 1 pixel"), "{e}");
    let e = input_error(&["frame", "--width", "100000", "--out", "/tmp/x.png"]);
    assert!(e.contains("texture limit"), "{e}");
    let e = input_error(&["render", "--fps", "0", "--out", "/tmp/pathreel-never"]);
    assert!(e.contains("--fps"), "{e}");
    let e = input_error(&["render", "--speed=-5", "--out", "/tmp/pathreel-never"]);
    assert!(e.contains("--speed"), "{e}");
    // An output folder that cannot be made fails while working: exit 1, the error said once.
    let out = pathreel(&["render", "--out", "/proc/pathreel-cannot-write"], &[]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("/proc/pathreel-cannot-write"), "{e}");
    assert_eq!(e.matches("os error").count(), 1, "{e}");
    let e = input_error(&[
        "render",
        "--left",
        "no such run",
        "--out",
        "/tmp/pathreel-never",
    ]);
    assert!(e.contains("no such run") && e.contains("open loop"), "{e}");
}

#[test]
fn a_missing_visual_mesh_renders_as_a_placeholder() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robots/missing_visual_mesh.urdf");
    let set = format!("robot.urdf={}", fixture.display());
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("f.png").display().to_string();
    let out = pathreel(
        &[
            "frame", "--set", &set, "--width", "120", "--height", "40", "--out", &png,
        ],
        &[],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning") && stderr.contains("not_there.stl"),
        "{stderr}"
    );
    assert_eq!(png_size(Path::new(&png)), (120, 40));
}

#[test]
fn figures_command_writes_everything() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().display().to_string();
    let output = pathreel(&["figures", "--out", &out], &[]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for name in [
        "trajectories.png",
        "heading_first_corner.png",
        "deviation.png",
    ] {
        let (w, h) = png_size(&dir.path().join(name));
        assert!(w >= 800 && h >= 400, "{name}: {w}×{h}");
    }
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap())
            .unwrap();
    let runs = metrics["runs"].as_array().unwrap();
    let labels: Vec<&str> = runs.iter().map(|r| r["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["husky open", "husky closed", "ideal closed"]);
    assert_eq!(runs[1]["reached"], true);
    assert_eq!(runs[0]["reached"], false);
    for csv in ["husky_open.csv", "husky_closed.csv", "ideal_closed.csv"] {
        let text = std::fs::read_to_string(dir.path().join(csv)).unwrap();
        assert!(
            text.starts_with("t_s,x_m,y_m") && text.lines().count() > 1000,
            "{csv}"
        );
    }
}

#[test]
fn compare_command_exit_codes_and_failure_images() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let render = |scenario_rows: Option<&str>, out: &str| {
        let mut args = vec![
            "frame", "--time", "10", "--width", "160", "--height", "54", "--out", out,
        ];
        let set;
        if let Some(rows) = scenario_rows {
            set = format!("map.rows={rows}");
            args.extend(["--set", set.as_str()]);
        }
        assert!(pathreel(&args, &[]).status.success());
    };
    render(None, &path("a.png"));
    render(None, &path("same.png"));
    let mut rows = Scenario::article().unwrap().map.rows;
    rows[15].replace_range(6..7, "#");
    let rows_toml = format!(
        "[{}]",
        rows.iter()
            .map(|r| format!("\"{r}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    render(Some(&rows_toml), &path("walled.png"));

    let same = pathreel(&["compare", &path("a.png"), &path("same.png")], &[]);
    assert_eq!(
        same.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&same.stdout)
    );
    assert!(String::from_utf8_lossy(&same.stdout).contains("match"));

    let differs = pathreel(&["compare", &path("a.png"), &path("walled.png")], &[]);
    assert_eq!(
        differs.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&differs.stdout)
    );
    assert!(dir.path().join("a-actual.png").is_file() && dir.path().join("a-diff.png").is_file());

    // Bad input: exit 2 with a clear message.
    std::fs::write(dir.path().join("not.png"), b"not an image").unwrap();
    let e = input_error(&["compare", &path("a.png"), &path("not.png")]);
    assert!(
        e.contains("not.png") && e.contains("not a readable image"),
        "{e}"
    );
    render(None, &path("a.png"));
    assert!(
        pathreel(
            &[
                "frame",
                "--width",
                "100",
                "--height",
                "54",
                "--out",
                &path("narrow.png")
            ],
            &[]
        )
        .status
        .success()
    );
    let e = input_error(&["compare", &path("a.png"), &path("narrow.png")]);
    assert!(
        e.contains("differ in size") && e.contains("160×54") && e.contains("100×54"),
        "{e}"
    );
    let e = input_error(&["compare", &path("a.png"), &path("same.png"), "--mean", "3"]);
    assert!(e.contains("--mean"), "{e}");
    let e = input_error(&["compare", &path("a.png"), &path("no-such.png")]);
    assert!(e.contains("no-such.png"), "{e}");
}

/// Without ffmpeg anywhere: the MP4 is made in-process, every PNG frame (the hold's copies too) is
/// a sample, its duration is frames / fps, and each frame decodes within 2 dB PSNR of what the
/// same frame loses by 4:2:0 alone.
#[test]
fn the_mp4_is_made_without_ffmpeg_and_decodes_to_its_frames() {
    let dir = tempfile::tempdir().unwrap();
    let empty_path = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip");
    pathreel_ok(
        &[
            "render",
            "--mp4",
            "on",
            "--width",
            "721",
            "--height",
            "241",
            "--fps",
            "6",
            "--speed",
            "30",
            "--hold",
            "0.5",
            "--gif",
            "off",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        &[("PATH", &empty_path.path().display().to_string())],
    );
    let pngs = std::fs::read_dir(out.join("frames")).unwrap().count();
    let png = |k: usize| {
        let image = image::open(out.join("frames").join(format!("frame_{k:05}.png")))
            .unwrap()
            .to_rgba8();
        pathreel::render::Frame {
            width: image.width(),
            height: image.height(),
            rgba: image.into_raw(),
        }
    };
    let checked = [0, pngs / 2, pngs - 1];
    let mut shown = Vec::new();
    let info = pathreel::video::decode_mp4(&out.join("comparison.mp4"), |k, frame| {
        if checked.contains(&k) {
            shown.push((k, pathreel::video::psnr(&png(k), frame)));
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(
        (info.width, info.height),
        (722, 242),
        "odd sides padded to even"
    );
    assert_eq!(info.frames, pngs, "one frame a PNG frame");
    assert!(
        (info.duration_s - pngs as f64 / 6.0).abs() < 1e-3,
        "{} s for {pngs} frames at 6 fps",
        info.duration_s
    );
    assert_eq!(shown.len(), checked.len());
    for (k, shown) in shown {
        let ceiling = pathreel::video::chroma_ceiling_psnr(&png(k)).unwrap();
        eprintln!("frame {k}: {shown:.2} dB, its 4:2:0 ceiling {ceiling:.2} dB");
        assert!(
            shown > ceiling - 2.0,
            "frame {k}: {shown:.2} dB against the 4:2:0 ceiling {ceiling:.2} dB"
        );
    }
}

/// Pixels of `frame` inside `rect` (x, y, w, h) within `tolerance` of `rgb` in every channel.
fn colour_mask(
    frame: &pathreel::render::Frame,
    rect: [u32; 4],
    rgb: [u8; 3],
    tolerance: u8,
) -> Vec<(u32, u32)> {
    let [x0, y0, w, h] = rect;
    let mut found = Vec::new();
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            let i = ((y * frame.width + x) * 4) as usize;
            let close = (0..3).all(|k| frame.rgba[i + k].abs_diff(rgb[k]) <= tolerance);
            if close {
                found.push((x, y));
            }
        }
    }
    found
}

/// The share of `pixels` in their largest 8-connected component.
fn largest_component_share(pixels: &[(u32, u32)]) -> f64 {
    use std::collections::{HashSet, VecDeque};
    let set: HashSet<(u32, u32)> = pixels.iter().copied().collect();
    let mut seen = HashSet::new();
    let mut largest = 0;
    for &start in pixels {
        if !seen.insert(start) {
            continue;
        }
        let mut size = 0;
        let mut queue = VecDeque::from([start]);
        while let Some((x, y)) = queue.pop_front() {
            size += 1;
            for dx in -1i64..=1 {
                for dy in -1i64..=1 {
                    let n = ((x as i64 + dx) as u32, (y as i64 + dy) as u32);
                    if set.contains(&n) && seen.insert(n) {
                        queue.push_back(n);
                    }
                }
            }
        }
        largest = largest.max(size);
    }
    largest as f64 / pixels.len().max(1) as f64
}

fn one_run_comparison(scenario: &Scenario, spec: pathreel::RunSpec) -> Comparison {
    Comparison::new(run_all(scenario, &[spec]).unwrap()).unwrap()
}

fn coloured(
    label: &str,
    robot: pathreel::RobotKind,
    mode: pathreel::Mode,
    colour: &str,
) -> pathreel::RunSpec {
    let mut spec = pathreel::RunSpec::new(label, robot, mode, &[]);
    spec.colour = Some(colour.into());
    spec
}

#[test]
fn every_run_wears_its_colour_in_its_chase_panel() {
    let scenario = Scenario::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/four_runs.toml"),
    )
    .unwrap();
    let comparison = Comparison::new(run_all(&scenario, &scenario.runs).unwrap()).unwrap();
    assert_eq!(comparison.chase, 4);
    let (w, h) = comparison.default_size(&Layout::Auto);
    assert_eq!((w, h), (1440, 960));
    let mut r = ComparisonRenderer::new(&comparison, small(w / 2, h / 2)).unwrap();
    let frame = r.render(30.0).unwrap();
    let panels = r.panels().to_vec();
    assert_eq!(panels.len(), 6, "four chase panels, the map and the plot");
    for (kind, rect) in panels {
        if let pathreel::render::PanelKind::Chase(i) = kind {
            let colour = comparison.runs[i].record.colour;
            let pixels = colour_mask(&frame, rect, colour, 6);
            assert!(
                pixels.len() > 60,
                "run {i}: {} pixels of {colour:?}",
                pixels.len()
            );
        }
    }
}

#[test]
fn one_run_renders_beside_the_map() {
    let scenario = Scenario::article().unwrap();
    let comparison = one_run_comparison(&scenario, scenario.runs[1].clone());
    let (w, h) = comparison.default_size(&Layout::Auto);
    assert_eq!((w, h), (960, 480));
    let mut r = ComparisonRenderer::new(&comparison, small(240, 120)).unwrap();
    assert_eq!(r.panels().len(), 2);
    assert_eq!(r.render(20.0).unwrap().rgba.len(), 240 * 120 * 4);
}

#[test]
fn traces_stay_connected_lines_in_a_small_map_panel() {
    let scenario = Scenario::article().unwrap();
    for spec in [
        coloured(
            "open",
            pathreel::RobotKind::Husky,
            pathreel::Mode::Open,
            "#0072b2",
        ),
        coloured(
            "closed",
            pathreel::RobotKind::Husky,
            pathreel::Mode::Closed,
            "#0072b2",
        ),
    ] {
        let label = spec.label.clone();
        let comparison = one_run_comparison(&scenario, spec);
        let options = RenderOptions {
            layout: Layout::parse("map").unwrap(),
            ..small(214, 214)
        };
        let mut r = ComparisonRenderer::new(&comparison, options).unwrap();
        let frame = r.render(40.0).unwrap();
        let pixels = colour_mask(&frame, [0, 0, 214, 214], [0x00, 0x72, 0xb2], 24);
        let share = largest_component_share(&pixels);
        assert!(pixels.len() > 200, "{label}: {} pixels", pixels.len());
        assert!(
            share >= 0.9,
            "{label}: the largest piece holds {share:.2} of the trace"
        );
    }
}

#[test]
fn a_large_map_keeps_its_trace_whole_and_its_walls_cheap() {
    // 120 × 120 cells, 180 m a side, with a wall across most of the map.
    let n = 120;
    let mut rows: Vec<String> = (0..n).map(|_| ".".repeat(n)).collect();
    rows[n - 3].replace_range(2..3, "S");
    rows[2].replace_range(n - 3..n - 2, "G");
    rows[60].replace_range(0..100, &"#".repeat(100));
    let mut scenario = Scenario::article().unwrap();
    scenario.map.rows = rows;
    scenario.control.timeout_s = 900.0;
    let spec = coloured(
        "ideal",
        pathreel::RobotKind::Ideal,
        pathreel::Mode::Closed,
        "#0072b2",
    );
    let comparison = one_run_comparison(&scenario, spec);
    assert!(comparison.runs[0].record.trace.metrics.reached);
    assert_eq!(
        comparison
            .plan
            .grid
            .rects_of(pathreel::plan::Cell::Wall)
            .len(),
        1
    );
    for size in [214, 480] {
        let options = RenderOptions {
            layout: Layout::parse("map").unwrap(),
            ..small(size, size)
        };
        let mut r = ComparisonRenderer::new(&comparison, options).unwrap();
        let frame = r.render(1e6).unwrap();
        // The trace, without the ring of the robot standing on the goal at the end (the goal
        // square, drawn above it, parts the ring from the trace's last stretch).
        let goal = colour_mask(&frame, [0, 0, size, size], [220, 30, 30], 0);
        let near_goal = |&(x, y): &(u32, u32)| {
            goal.iter()
                .any(|&(gx, gy)| gx.abs_diff(x) <= 16 && gy.abs_diff(y) <= 16)
        };
        let pixels: Vec<(u32, u32)> =
            colour_mask(&frame, [0, 0, size, size], [0x00, 0x72, 0xb2], 24)
                .into_iter()
                .filter(|p| !near_goal(p))
                .collect();
        assert!(!goal.is_empty(), "{size}: the goal is in sight");
        let share = largest_component_share(&pixels);
        assert!(pixels.len() > 300, "{size}: {} pixels", pixels.len());
        assert!(
            share >= 0.9,
            "{size}: the largest piece holds {share:.2} of the trace"
        );
    }
}

#[test]
fn chase_picks_and_layouts_are_checked() {
    let e = input_error(&[
        "frame",
        "--chase",
        "open loop,nobody",
        "--out",
        "/tmp/x.png",
    ]);
    assert!(e.contains("nobody") && e.contains("closed loop"), "{e}");
    let e = input_error(&["frame", "--layout", "chase,camera", "--out", "/tmp/x.png"]);
    assert!(
        e.contains("camera") && e.contains("chase, map and plot"),
        "{e}"
    );
    let e = input_error(&[
        "frame",
        "--layout",
        "chase,chase,chase",
        "--out",
        "/tmp/x.png",
    ]);
    assert!(e.contains("3 chase panels"), "{e}");
    let seven = ["open loop"; 7];
    let e = input_error(&["frame", "--chase", &seven.join(","), "--out", "/tmp/x.png"]);
    assert!(e.contains("1 to 6"), "{e}");
}

/// ffmpeg on the PATH, or why the MP4 tests cannot run (a failure under CI, where `.ci/run`
/// installs it).
fn ffmpeg_or_skip(test: &str) -> bool {
    let found = Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        if std::env::var_os("CI").is_some() {
            panic!("{test}: ffmpeg is not on the PATH, and CI is set: this test must run there");
        }
        eprintln!("note: {test} did not run: ffmpeg is not on the PATH");
    }
    found
}

/// ffprobe's `entries` (comma-separated) of the video stream of `mp4`, its frames counted.
fn probe_stream(mp4: &Path, entries: &str) -> String {
    let probe = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .arg("-show_entries")
        .arg(format!("stream={entries}"))
        .args(["-of", "csv=p=0"])
        .arg(mp4)
        .output()
        .unwrap();
    String::from_utf8_lossy(&probe.stdout).trim().to_string()
}

#[test]
fn the_mp4_is_encoded_while_rendering_with_every_frame() {
    if !ffmpeg_or_skip("the_mp4_is_encoded_while_rendering_with_every_frame") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip");
    // 59.05 s at 30× and 5 fps: 10 frames play, 1 s of hold = 5 more.
    pathreel_ok(
        &[
            "render",
            "--width",
            "201",
            "--height",
            "67",
            "--fps",
            "5",
            "--speed",
            "30",
            "--hold",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--mp4",
            "on",
            "--frames",
            "none",
            "--gif",
            "off",
            "--quiet",
        ],
        &[],
    );
    assert!(!out.join("frames").exists() && !out.join("comparison.gif").exists());
    let text = probe_stream(&out.join("comparison.mp4"), "nb_read_frames,width,height");
    assert_eq!(
        text, "202,68,15",
        "odd sizes padded to even, every frame: {text}"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty());
}

/// The MP4's frames, decoded as its tags say, show the rendered colours: the conversion's matrix,
/// range and planes agree with the tags, and an odd side's padding stays outside the picture.
#[test]
fn the_mp4_shows_the_frames_colours() {
    if !ffmpeg_or_skip("the_mp4_shows_the_frames_colours") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip");
    let (width, height) = (241usize, 81usize);
    pathreel_ok(
        &[
            "render",
            "--width",
            "241",
            "--height",
            "81",
            "--fps",
            "5",
            "--speed",
            "30",
            "--hold",
            "0",
            "--gif",
            "off",
            "--mp4",
            "on",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let mp4 = out.join("comparison.mp4");
    assert_eq!(
        probe_stream(&mp4, "color_range,color_space,color_primaries"),
        "tv,bt709,bt709"
    );
    let png = image::open(out.join("frames").join("frame_00006.png"))
        .unwrap()
        .to_rgb8();
    // Flat, saturated pixels (their 5 × 5 neighbourhood one colour): there 4:2:0 and x264 blur
    // nothing, and a wrong matrix or range shows.
    let flat: Vec<(usize, usize)> = (2..height - 2)
        .flat_map(|y| (2..width - 2).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = png.get_pixel(x as u32, y as u32).0;
            let saturated = p.iter().max().unwrap() - p.iter().min().unwrap() > 60;
            saturated
                && (y - 2..=y + 2)
                    .all(|ny| (x - 2..=x + 2).all(|nx| png.get_pixel(nx as u32, ny as u32).0 == p))
        })
        .collect();
    assert!(
        flat.len() > 200,
        "only {} flat saturated pixels",
        flat.len()
    );
    // Frame 6 of the clip, decoded with the given matrix and range: the mean |error| per
    // channel over all pixels and over the flat saturated ones.
    let errors = |matrix: &str, range: &str| {
        let decoded = Command::new("ffmpeg")
            .args(["-loglevel", "error", "-i"])
            .arg(&mp4)
            .arg("-vf")
            .arg(format!(
                "select=eq(n\\,6),scale=in_color_matrix={matrix}:in_range={range},format=rgb24"
            ))
            .args(["-frames:v", "1", "-f", "rawvideo", "-"])
            .output()
            .unwrap();
        assert!(decoded.status.success(), "{decoded:?}");
        let padded = width + 1;
        assert_eq!(decoded.stdout.len(), padded * (height + 1) * 3);
        let error = |x: usize, y: usize| -> f64 {
            let rendered = png.get_pixel(x as u32, y as u32).0;
            let shown = &decoded.stdout[(y * padded + x) * 3..][..3];
            (0..3)
                .map(|c| f64::from(shown[c].abs_diff(rendered[c])))
                .sum::<f64>()
                / 3.0
        };
        let all = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| error(x, y))
            .sum::<f64>()
            / (width * height) as f64;
        let saturated = flat.iter().map(|&(x, y)| error(x, y)).sum::<f64>() / flat.len() as f64;
        (all, saturated)
    };
    let (all, saturated) = errors("bt709", "tv");
    assert!(all < 5.0, "mean |error| {all:.2} per channel");
    assert!(saturated < 2.5, "flat saturated pixels: {saturated:.2}");
    let (_, other_matrix) = errors("bt601", "tv");
    let (_, other_range) = errors("bt709", "pc");
    assert!(
        saturated < other_matrix && saturated < other_range,
        "the tags decode best: {saturated:.2} against {other_matrix:.2} (BT.601) and \
         {other_range:.2} (full range)"
    );
}

#[test]
fn writing_nothing_is_refused() {
    let e = input_error(&[
        "render",
        "--frames",
        "none",
        "--gif",
        "off",
        "--mp4",
        "off",
        "--out",
        "/tmp/pathreel-never",
    ]);
    assert!(e.contains("write nothing"), "{e}");
}

/// A straight drive: in the chase view nothing of the run's colour is wider than its trace (no
/// arrow reaching out from under the robot), and on the map the robot itself shows where it
/// stands, in its own colours, above its trace.
#[test]
fn a_robot_reads_in_the_chase_view_and_on_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("straight.toml");
    std::fs::write(
        &scenario,
        "[map]\nrows = [\"S..........G\"]\n\n[[runs]]\nlabel = \"straight\"\nrobot = \"ideal\"\nmode = \"closed\"\n",
    )
    .unwrap();
    let png = dir.path().join("frame.png");
    pathreel_ok(
        &[
            "--scenario",
            scenario.to_str().unwrap(),
            "frame",
            "--time",
            "4",
            "--layout",
            "chase,map",
            "--out",
            png.to_str().unwrap(),
        ],
        &[],
    );
    let image = image::open(&png).unwrap().to_rgb8();
    let (w, h) = image.dimensions();
    let near = |p: [u8; 3], q: [u8; 3], t: u8| p.iter().zip(q).all(|(a, b)| a.abs_diff(b) <= t);
    let run_colour = pathreel::scenario::RUN_PALETTE[0];
    // The chase panel (square, on the left): the run colour's span in each row of its lower
    // half.
    let span = |y: u32| {
        let xs: Vec<u32> = (0..h)
            .filter(|&x| near(image.get_pixel(x, y).0, run_colour, 40))
            .collect();
        xs.last().map_or(0, |last| last - xs[0] + 1)
    };
    let bottom = span(h - 2);
    assert!(bottom > 0, "the trace reaches the bottom of the chase view");
    let widest = (h / 2..h - 1).map(span).max().unwrap();
    assert!(
        widest <= bottom,
        "the run's colour spans {widest} px in a row, its trace {bottom} px at the bottom"
    );
    // The map panel (the rest): the robot's chassis and top plate.
    let count = |rgb: [u8; 3]| {
        (0..h)
            .flat_map(|y| (h..w).map(move |x| (x, y)))
            .filter(|&(x, y)| near(image.get_pixel(x, y).0, rgb, 24))
            .count()
    };
    let (body, plate) = (count([20, 20, 24]), count([242, 200, 30]));
    assert!(
        body >= 50 && plate >= 50,
        "the robot on the map: {body} chassis and {plate} top-plate pixels"
    );
}

/// `render.shadows`: on, the sun's shadows darken the ground of the chase view beside the robot
/// and the walls, and nothing gets lighter; the map panel has none; off, the frame is as if
/// there were no shadows at all.
#[test]
fn shadows_darken_the_ground_beside_robots_and_walls_and_only_there() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("walls.toml");
    std::fs::write(
        &scenario,
        "[map]\nrows = [\"######\", \"S....G\", \"######\", \"......\", \"......\", \"......\"]\n\n\
         [[runs]]\nlabel = \"straight\"\nrobot = \"ideal\"\nmode = \"closed\"\n",
    )
    .unwrap();
    let frame = |shadows: &str| {
        let png = dir.path().join(format!("shadows-{shadows}.png"));
        pathreel_ok(
            &[
                "--scenario",
                scenario.to_str().unwrap(),
                "frame",
                "--time",
                "3",
                "--layout",
                "chase,map",
                "--width",
                "480",
                "--height",
                "240",
                "--set",
                &format!("render.shadows={shadows}"),
                "--out",
                png.to_str().unwrap(),
            ],
            &[],
        );
        image::open(&png).unwrap().to_rgb8()
    };
    let (on, off) = (frame("true"), frame("false"));
    let (w, h) = on.dimensions();
    let luma = |p: &image::Rgb<u8>| p.0.iter().map(|&c| u32::from(c)).sum::<u32>();
    // A square map: the chase view is the left half, the map the right.
    let (mut darker, mut lighter, mut map_changed) = (0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (luma(on.get_pixel(x, y)), luma(off.get_pixel(x, y)));
            if x >= h {
                map_changed += usize::from(a != b);
            } else if a + 30 < b {
                darker += 1;
            } else if a > b + 30 {
                lighter += 1;
            }
        }
    }
    assert!(
        darker > 1500,
        "shadows darken {darker} px of the {h}×{h} chase view"
    );
    // FXAA, which smooths the frame after, may lighten a pixel or two along a shadow's edge.
    assert!(
        lighter * 100 <= darker,
        "shadows only darken: {lighter} px lighter, {darker} darker"
    );
    assert_eq!(map_changed, 0, "the map panel has no shadows");
}

#[test]
fn mppis_samples_are_drawn_ahead_of_its_robot_and_nowhere_else() {
    // The ideal robot driven by MPPI for 12 s; the frame at 10 s with and without its samples.
    let frame = |samples: u32| {
        let mut scenario = Scenario::article().unwrap();
        for set in [
            format!("render.mppi_samples={samples}"),
            "control.timeout_s=12".into(),
        ] {
            scenario.set(&set).unwrap();
        }
        let spec = pathreel::RunSpec::new(
            "mppi",
            pathreel::RobotKind::Ideal,
            pathreel::Mode::Closed,
            &["control.follower=mppi"],
        );
        let comparison = one_run_comparison(&scenario, spec);
        let kept = &comparison.runs[0].record.trace.predictions;
        assert_eq!(kept.is_empty(), samples == 0, "{} ticks kept", kept.len());
        if let Some(p) = kept.first() {
            assert_eq!(p.samples.sampled.len(), samples as usize * p.samples.steps);
            assert_eq!(p.samples.optimal.len(), p.samples.steps);
        }
        let mut r = ComparisonRenderer::new(&comparison, small(960, 480)).unwrap();
        (r.render(10.0).unwrap(), r.panels().to_vec())
    };
    let ((with, panels), (without, _)) = (frame(20), frame(0));
    // The pixels the samples change in a panel, and the box around them.
    let changed = |[x0, y0, w, h]: [u32; 4]| {
        let (mut n, mut bbox) = (0, [u32::MAX, u32::MAX, 0, 0]);
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                let i = ((y * with.width + x) * 4) as usize;
                let d: i32 = (0..3)
                    .map(|c| (i32::from(with.rgba[i + c]) - i32::from(without.rgba[i + c])).abs())
                    .sum();
                if d > 30 {
                    n += 1;
                    bbox = [
                        bbox[0].min(x),
                        bbox[1].min(y),
                        bbox[2].max(x),
                        bbox[3].max(y),
                    ];
                }
            }
        }
        (
            n,
            [
                bbox[2].saturating_sub(bbox[0]),
                bbox[3].saturating_sub(bbox[1]),
            ],
        )
    };
    for (kind, rect) in panels {
        // Just ahead of the robot in its chase view and on the map (MPPI's horizon is 2.8 s,
        // 1.4 m at its 0.5 m/s): some pixels, all within a small part of the panel.
        let (n, [bw, bh]) = changed(rect);
        assert!(n > 10, "{kind:?}: {n} pixels");
        assert!(
            bw < rect[2] / 4 && bh < rect[3] / 4,
            "{kind:?}: spread over {bw} × {bh}"
        );
    }
}

#[test]
fn a_small_robot_is_drawn_at_its_own_scale() {
    // The builtin Husky is the measure: exactly 1, so its frames are the Husky's sizes.
    assert_eq!(comparison().robot_scale(), 1.0);
    // A robot of TurtleBot3's size (tread 0.16 m, wheels 0.033 m): its width over the wheels
    // against the builtin Husky's.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robots/caster_bot/caster_bot.urdf");
    let scenario = |scale: Option<&str>| {
        let mut set = vec![
            format!("robot.urdf={}", fixture.display()),
            "map.cell_size_m=0.3".to_string(),
            "control.v_cruise=0.2".to_string(),
            "physics.solver_iterations=8".to_string(),
            "physics.pgs_iterations=4".to_string(),
        ];
        set.extend(scale.map(|s| format!("render.scale={s}")));
        Scenario::load(None, &set).unwrap()
    };
    let spec = pathreel::RunSpec::new(
        "small",
        pathreel::RobotKind::Husky,
        pathreel::Mode::Open,
        &[],
    );
    let own = one_run_comparison(&scenario(None), spec.clone());
    let scale = own.robot_scale();
    assert!((scale - (0.16 + 0.066) / 0.9263).abs() < 1e-4, "{scale}");
    let frame = |comparison: &Comparison, scenario: &Scenario| {
        let options = RenderOptions {
            width: 240,
            height: 120,
            ..RenderOptions::for_scenario(scenario)
        };
        let mut renderer = ComparisonRenderer::new(comparison, options).unwrap();
        renderer.render(10.0).unwrap().rgba
    };
    let at_own = frame(&own, &scenario(None));
    // `render.scale` set to the same number draws the same frame; set to the Husky's, another.
    let same = scenario(Some(&format!("{:?}", f64::from(scale))));
    assert!(frame(&one_run_comparison(&same, spec.clone()), &same) == at_own);
    let husky_sized = scenario(Some("1.0"));
    assert!(frame(&one_run_comparison(&husky_sized, spec), &husky_sized) != at_own);
}
