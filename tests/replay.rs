//! The scene outside the clip: the animated glTF binary (`export --gltf`) read back by the
//! `gltf` crate and checked by the Khronos glTF-Validator (npm, installed by the test).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{input_error, pathreel};
use gltf::animation::util::ReadOutputs;

fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("out/tests-replay")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `pathreel export --gltf DIR/scene.glb` on the default scenario.
fn export_default_gltf(dir: &Path) -> PathBuf {
    let glb = dir.join("scene.glb");
    let out = pathreel(&["export", "--gltf", glb.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    glb
}

fn default_records() -> Vec<pathreel::Record> {
    let scenario = pathreel::run::load_scenario(None, &[]).unwrap();
    pathreel::run::run_all(&scenario, &scenario.runs).unwrap()
}

#[test]
fn the_gltf_mirrors_each_robot_and_puts_it_where_its_trace_does() {
    let records = default_records();
    let traces: Vec<pathreel::Trace> = records.iter().map(|r| r.trace.clone()).collect();
    let labels: Vec<String> = records.iter().map(|r| r.label().to_string()).collect();
    let scene = pathreel::replay::Scene::new(records, 30.0).unwrap();
    let (bytes, written) = pathreel::replay::gltf::glb(&scene).unwrap();
    let (again, _) = pathreel::replay::gltf::glb(&scene).unwrap();
    assert!(bytes == again, "the same scene gives the same bytes");
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = gltf.blob.as_deref();
    let doc = &gltf.document;
    let scene_root = doc.default_scene().unwrap().nodes().next().unwrap();
    assert_eq!(scene_root.name(), Some("pathreel"));
    let r = scene_root.transform().decomposed().1;
    // −90° about x: the map's up (z) is glTF's up (y).
    let s = std::f32::consts::FRAC_1_SQRT_2;
    assert!((r[0] + s).abs() < 1e-6 && r[1] == 0.0 && r[2] == 0.0 && (r[3] - s).abs() < 1e-6);
    let children: Vec<String> = scene_root
        .children()
        .map(|n| n.name().unwrap_or("").to_string())
        .collect();
    assert_eq!(children[0], "world");
    assert_eq!(&children[1..], labels.as_slice());
    let end = traces
        .iter()
        .map(|t| t.samples.last().unwrap().t_s)
        .fold(0.0, f64::max);
    assert_eq!(doc.animations().count(), 1, "one animation for every run");
    let animation = doc.animations().next().unwrap();
    assert_eq!(animation.channels().count(), written.channels);
    for (run, label) in labels.iter().enumerate() {
        let node = scene_root.children().nth(1 + run).unwrap();
        let extras: serde_json::Value =
            serde_json::from_str(node.extras().as_ref().unwrap().get()).unwrap();
        assert_eq!(extras["label"], label.as_str());
        assert_eq!(extras["follower"], traces[run].controller.as_str());
        assert_eq!(extras["figures"]["reached"], traces[run].metrics.reached);
        // Its trace, then its robot's root link with the wheels under it.
        let mut kids = node.children();
        assert_eq!(
            kids.next().unwrap().name(),
            Some(format!("{label} trace").as_str())
        );
        let base = kids.next().unwrap();
        assert_eq!(base.name(), Some("base_footprint"));
        // The Husky's tree: base_footprint → base_link → its four wheels (and fixed parts).
        let chassis = base.children().next().unwrap();
        assert_eq!(chassis.name(), Some("base_link"));
        let wheels: Vec<usize> = chassis
            .children()
            .filter(|n| n.name().is_some_and(|n| n.ends_with("_wheel_link")))
            .map(|n| n.index())
            .collect();
        assert_eq!(
            wheels.len(),
            4,
            "{label}: the wheels hang under the chassis"
        );
        let mut translations = None;
        let mut turning_children = 0;
        for channel in animation.channels() {
            let target = channel.target().node();
            let reader = channel.reader(|_| blob);
            let times: Vec<f32> = reader.read_inputs().unwrap().collect();
            assert_eq!(times.len(), written.keys);
            assert!((f64::from(*times.last().unwrap()) - end).abs() < 1e-4);
            assert!(times.windows(2).all(|w| w[1] >= w[0]));
            match reader.read_outputs().unwrap() {
                ReadOutputs::Rotations(q) => {
                    let q: Vec<[f32; 4]> = q.into_f32().collect();
                    for pair in q.windows(2) {
                        let dot: f32 = pair[0].iter().zip(&pair[1]).map(|(a, b)| a * b).sum();
                        assert!(dot >= 0.0, "keys on one hemisphere");
                    }
                    for k in &q {
                        let n: f32 = k.iter().map(|v| v * v).sum();
                        // Quantised to 16 bits: unit within their rounding.
                        assert!((n - 1.0).abs() < 1e-3, "unit quaternions");
                    }
                    if wheels.contains(&target.index()) {
                        turning_children += 1;
                        // A wheel turns about its axle only: it stays where its joint holds it.
                        assert!(target.transform().decomposed().0 != [0.0; 3]);
                    }
                }
                ReadOutputs::Translations(t) if target.index() == base.index() => {
                    translations = Some((times, t.collect::<Vec<_>>()));
                }
                _ => {}
            }
        }
        assert_eq!(turning_children, 4, "{label}: the wheels turn");
        let (times, positions) = translations.expect("the root link moves");
        for t in [0.0, 25.0, 40.0] {
            let k = times.iter().position(|&tk| f64::from(tk) >= t).unwrap();
            let [x, y, _] = positions[k];
            let pose = traces[run].pose_at(f64::from(times[k]));
            let off = (f64::from(x) - pose.x).hypot(f64::from(y) - pose.y);
            assert!(off < 0.02, "{label} at {t} s: {off} m from its trace");
        }
    }
}

#[test]
fn export_gltf_writes_a_file_the_khronos_validator_passes() {
    let dir = out_dir("validator");
    let glb = dir.join("scene.glb");
    let out = pathreel(&["export", "--gltf", glb.to_str().unwrap(), "--fps", "24"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("KB, 2 runs") && stdout.contains("at 24 a second"),
        "{stdout}"
    );
    let Some(tools) =
        common::js::packages_or_skip("export_gltf_writes_a_file_the_khronos_validator_passes")
    else {
        return;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/validate_gltf.cjs");
    let out = Command::new("node")
        .arg(script)
        .arg(&tools)
        .arg(&glb)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["errors"], 0, "{report}");
    assert_eq!(report["warnings"], 0, "{report}");
    assert_eq!(report["animations"], 1, "{report}");
}

#[test]
fn bad_export_input_is_exit_2() {
    let stderr = input_error(&["export", "--gltf", "out/x.glb", "--fps", "0"]);
    assert!(stderr.contains("--fps 0"), "{stderr}");
    let stderr = input_error(&["export"]);
    assert!(
        stderr.contains("--mcap") && stderr.contains("--gltf"),
        "{stderr}"
    );
}

/// What the page says about itself once its 3D view has drawn for a second (or after 10 s).
const STATE: &str = r#"new Promise((resolve) => {
  const scene = document.getElementById('scene');
  const start = performance.now();
  (function poll() {
    const ready = scene.dataset.fps || scene.dataset.webgl2 === 'false';
    if (!(ready && document.body.dataset.t) && performance.now() - start < 10000) {
      setTimeout(poll, 50);
      return;
    }
    const rect = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; };
    resolve(JSON.stringify({
      webgl2: scene.dataset.webgl2 || null,
      fps: parseFloat(scene.dataset.fps || '0'),
      first_frame_ms: parseFloat(scene.dataset.firstFrameMs || 'NaN'),
      no_webgl_shown: !document.getElementById('no-webgl').hidden,
      t: parseFloat(document.body.dataset.t),
      hash: location.hash,
      scene: rect(scene),
      map: rect(document.getElementById('map')),
      map_transform: JSON.parse(document.getElementById('map').dataset.transform || 'null'),
      plots: [...document.querySelectorAll('#plots canvas')].map((c) => c.dataset.plot),
      rows: [...document.querySelectorAll('#readout tbody tr')].map((tr) => ({
        run: tr.dataset.run, t: +tr.dataset.t, x: +tr.dataset.x, y: +tr.dataset.y, yaw: +tr.dataset.yaw,
        hidden: tr.classList.contains('hidden-run') })),
    }));
  })();
})"#;

struct Page {
    path: PathBuf,
    traces: Vec<(String, pathreel::Trace, [u8; 3])>,
    bounds: [f64; 4],
}

/// The default scenario's replay, written by the command a user types.
fn default_page(name: &str) -> Page {
    let dir = out_dir(name);
    let path = dir.join("replay.html");
    let out = pathreel(&["replay", "--out", path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("MB (2 runs"), "{stdout}");
    let records = default_records();
    let bounds = records[0].plan.bounds_m();
    let traces = records
        .into_iter()
        .map(|r| (r.label().to_string(), r.trace.clone(), r.colour))
        .collect();
    Page {
        path,
        traces,
        bounds,
    }
}

/// Chromium at 1280 × 720 with `switches`, its network events on (so [`open`] can take the
/// network away); `None` where `test` cannot run (see `chromium_or_skip`).
fn offline_browser(test: &str, switches: &[&str]) -> Option<common::browser::Browser> {
    let chromium = common::browser::chromium_or_skip(test)?;
    let mut browser = common::browser::Browser::start_with(&chromium, (1280, 720), switches);
    browser.call("Network.enable", serde_json::json!({}));
    Some(browser)
}

fn open(browser: &mut common::browser::Browser, page: &Path, hash: &str) -> serde_json::Value {
    // A viewport of exactly 1280 × 720 (a headless window's own is a little shorter).
    browser.call(
        "Emulation.setDeviceMetricsOverride",
        serde_json::json!({ "width": 1280, "height": 720, "deviceScaleFactor": 1.0, "mobile": false }),
    );
    browser.call(
        "Network.emulateNetworkConditions",
        serde_json::json!({
            "offline": true, "latency": 0, "downloadThroughput": 0, "uploadThroughput": 0
        }),
    );
    let url = format!("file://{}{hash}", page.display());
    browser.call("Page.navigate", serde_json::json!({ "url": url }));
    browser.wait_for("Page.loadEventFired");
    state(browser)
}

fn assert_no_console_errors(browser: &common::browser::Browser) {
    assert!(
        browser.errors.is_empty(),
        "console errors: {:?}",
        browser.errors
    );
}

fn state(browser: &mut common::browser::Browser) -> serde_json::Value {
    serde_json::from_str(browser.evaluate(STATE).as_str().unwrap()).unwrap()
}

fn screenshot(browser: &mut common::browser::Browser, path: &Path) -> image::RgbaImage {
    let png = browser.screenshot();
    std::fs::write(path, &png).unwrap();
    image::load_from_memory(&png).unwrap().to_rgba8()
}

/// The centroid of the pixels within `radius` of `centre` that `wanted` picks, and how many.
fn centroid(
    shot: &image::RgbaImage,
    centre: [f64; 2],
    radius: f64,
    wanted: impl Fn([u8; 3]) -> bool,
) -> ([f64; 2], usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0);
    let r = radius.ceil() as i64;
    for dy in -r..=r {
        for dx in -r..=r {
            let (x, y) = (centre[0] as i64 + dx, centre[1] as i64 + dy);
            if (dx * dx + dy * dy) as f64 > radius * radius
                || x < 0
                || y < 0
                || x >= i64::from(shot.width())
                || y >= i64::from(shot.height())
            {
                continue;
            }
            let p = shot.get_pixel(x as u32, y as u32).0;
            if wanted([p[0], p[1], p[2]]) {
                sx += x as f64 + 0.5;
                sy += y as f64 + 0.5;
                n += 1;
            }
        }
    }
    ([sx / n.max(1) as f64, sy / n.max(1) as f64], n)
}

fn near(a: [u8; 3], b: [u8; 3], tolerance: i32) -> bool {
    a.iter()
        .zip(&b)
        .all(|(&x, &y)| (i32::from(x) - i32::from(y)).abs() <= tolerance)
}

/// Where the map view draws map point (x, y), in the screenshot's pixels.
fn on_map(state: &serde_json::Value, [x, y]: [f64; 2]) -> [f64; 2] {
    let m = &state["map_transform"];
    let f = |k: &str| m[k].as_f64().unwrap();
    let rect = state["map"].as_array().unwrap();
    let px = f("px0") + (x - f("x0")) / (f("x1") - f("x0")) * (f("px1") - f("px0"));
    let py = f("py0") + (y - f("y0")) / (f("y1") - f("y0")) * (f("py1") - f("py0"));
    [
        rect[0].as_f64().unwrap() + px,
        rect[1].as_f64().unwrap() + py,
    ]
}

/// Where the 3D view's top-down camera (orthographic, the map's region fitted with 5 % to
/// spare, centred) puts map point (x, y), in the screenshot's pixels.
fn on_top_view(
    state: &serde_json::Value,
    [x0, y0, x1, y1]: [f64; 4],
    [x, y]: [f64; 2],
) -> [f64; 2] {
    let rect: Vec<f64> = state["scene"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let (w, h) = (rect[2], rect[3]);
    let aspect = w / h;
    let half_h = ((x1 - x0) / aspect).max(y1 - y0) / 2.0 * 1.05;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    [
        rect[0] + w / 2.0 + (x - cx) / (half_h * aspect) * w / 2.0,
        rect[1] + h / 2.0 - (y - cy) / half_h * h / 2.0,
    ]
}

/// The builtin Husky's yellow, lit (brighter in green than the planned path's orange, even
/// where that blends with the ground).
fn husky_yellow([r, g, b]: [u8; 3]) -> bool {
    r > 200 && g > 195 && b < 120
}

fn shots_dir() -> PathBuf {
    out_dir("screenshots")
}

#[test]
fn the_replay_plays_every_run_from_disk_with_the_network_off() {
    let Some(mut browser) = offline_browser(
        "the_replay_plays_every_run_from_disk_with_the_network_off",
        &[],
    ) else {
        return;
    };
    let page = default_page("browser");
    let s = open(&mut browser, &page.path, "#t=25");
    eprintln!(
        "replay in headless Chromium at 1280 x 720: first 3D frame {} ms after navigation, {} \
         frames a second",
        s["first_frame_ms"], s["fps"]
    );
    assert_no_console_errors(&browser);
    assert_eq!(s["webgl2"], "true", "{s}");
    // It drew (how soon is a figure, printed above: the machines are too noisy for a bound).
    assert!(s["first_frame_ms"].as_f64().unwrap() > 0.0, "{s}");
    assert!(s["fps"].as_f64().unwrap() > 0.0, "{s}");
    assert_eq!(
        s["plots"],
        serde_json::json!(["distance", "heading", "speed"])
    );
    // At 25 s, each run's readout is where its trace puts it.
    let rows = s["rows"].as_array().unwrap();
    assert_eq!(rows.len(), page.traces.len());
    for (row, (label, trace, _)) in rows.iter().zip(&page.traces) {
        assert_eq!(row["run"], label.as_str());
        let pose = trace.pose_at(25.0);
        let (x, y) = (row["x"].as_f64().unwrap(), row["y"].as_f64().unwrap());
        assert!(
            (x - pose.x).abs() < 1e-3 && (y - pose.y).abs() < 1e-3,
            "{label}: {row} against {pose:?}"
        );
        let yaw = row["yaw"].as_f64().unwrap();
        assert!(
            pathreel::planar::wrap(yaw - pose.yaw).abs() < 1e-3,
            "{label}: {row}"
        );
    }
    // On the screenshot: each run's marker on the map where its trace is at 25 s.
    let shot = screenshot(&mut browser, &shots_dir().join("replay-t25.png"));
    for (label, trace, colour) in &page.traces {
        let at = on_map(&s, trace.pose_at(25.0).position());
        let (_, n) = centroid(&shot, at, 5.0, |p| near(p, *colour, 40));
        assert!(
            n >= 40,
            "{label}: {n} pixels of its colour around {at:?} on the map"
        );
    }
    // The slider: moved to 40 s, every view follows.
    browser.evaluate(
        "(() => { const s = document.getElementById('time'); s.value = 40; \
         s.dispatchEvent(new Event('input')); })()",
    );
    let s = state(&mut browser);
    for (row, (label, trace, _)) in s["rows"].as_array().unwrap().iter().zip(&page.traces) {
        let pose = trace.pose_at(40.0_f64.min(trace.samples.last().unwrap().t_s));
        assert!(
            (row["x"].as_f64().unwrap() - pose.x).abs() < 1e-3,
            "{label}: {row}"
        );
        assert!(
            (row["y"].as_f64().unwrap() - pose.y).abs() < 1e-3,
            "{label}: {row}"
        );
    }
    assert!((s["t"].as_f64().unwrap() - 40.0).abs() < 1e-6, "{s}");
    // Solo the second run: the first is hidden on the map and in the readout, and the URL says
    // so (after its short delay).
    browser
        .evaluate("document.querySelectorAll('#readout tbody tr')[1].cells[2].firstChild.click()");
    browser.evaluate("new Promise((r) => setTimeout(r, 400))");
    let s = state(&mut browser);
    let hidden: Vec<bool> = s["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["hidden"].as_bool().unwrap())
        .collect();
    assert_eq!(hidden, [true, false], "{s}");
    assert!(s["hash"].as_str().unwrap().contains("runs=1"), "{s}");
    assert!(s["hash"].as_str().unwrap().contains("t=40.00"), "{s}");
    let shot = screenshot(&mut browser, &shots_dir().join("replay-solo.png"));
    let (label, trace, colour) = &page.traces[0];
    let at = on_map(&s, trace.pose_at(40.0).position());
    let (_, n) = centroid(&shot, at, 5.0, |p| near(p, *colour, 40));
    assert!(
        n < 10,
        "{label}: hidden, yet {n} pixels of its colour on the map"
    );
    // The hash: a link opens where its sender was (hashchange, as a pasted link).
    browser.evaluate("location.hash = '#t=10&follow=1'");
    browser.evaluate("new Promise((r) => setTimeout(r, 200))");
    let s = state(&mut browser);
    assert!((s["t"].as_f64().unwrap() - 10.0).abs() < 1e-6, "{s}");
    assert!(browser.evaluate("document.getElementById('follow').value") == "1");
    assert_no_console_errors(&browser);
}

#[test]
fn the_replay_top_view_puts_each_robot_where_its_trace_is() {
    let Some(mut browser) = offline_browser(
        "the_replay_top_view_puts_each_robot_where_its_trace_is",
        &[],
    ) else {
        return;
    };
    let page = default_page("top-view");
    for (i, (label, trace, _)) in page.traces.iter().enumerate() {
        let s = open(
            &mut browser,
            &page.path,
            &format!("#t=25&view=top&runs={i}"),
        );
        assert_eq!(s["webgl2"], "true", "{s}");
        let shot = screenshot(
            &mut browser,
            &shots_dir().join(format!("replay-top-{i}.png")),
        );
        let m = &s["map_transform"];
        let region = ["x0", "y0", "x1", "y1"].map(|k| m[k].as_f64().unwrap());
        assert_eq!(
            region, page.bounds,
            "the article's map is all known: its whole rectangle"
        );
        let expected = on_top_view(&s, region, trace.pose_at(25.0).position());
        let (seen, n) = centroid(&shot, expected, 30.0, husky_yellow);
        let off = (seen[0] - expected[0]).hypot(seen[1] - expected[1]);
        assert!(
            n >= 8 && off < 4.0,
            "{label}: the Husky's yellow ({n} pixels) centred at {seen:?}, {off:.1} px from \
             {expected:?}, where its trace is"
        );
    }
    // The 3D view alone at 1280 × 720, orbiting: its frame rate, as the page measures it.
    open(&mut browser, &page.path, "#t=25");
    let fps = browser.evaluate(
        "new Promise((resolve) => { \
           const v = document.getElementById('view-3d'); \
           v.style.position = 'fixed'; v.style.inset = '0'; v.style.zIndex = '10'; \
           setTimeout(() => resolve(parseFloat(document.getElementById('scene').dataset.fps)), 3500); })",
    );
    eprintln!("replay's 3D view at 1280 x 720 in headless Chromium: {fps} frames a second");
    assert!(fps.as_f64().unwrap() > 0.0, "{fps}");
    assert_no_console_errors(&browser);
}

#[test]
fn without_webgl2_the_replay_still_draws_its_map_and_plots() {
    let Some(mut browser) = offline_browser(
        "without_webgl2_the_replay_still_draws_its_map_and_plots",
        &["--disable-3d-apis"],
    ) else {
        return;
    };
    let page = default_page("no-webgl");
    let s = open(&mut browser, &page.path, "#t=25");
    assert_eq!(s["webgl2"], "false", "{s}");
    assert_eq!(s["no_webgl_shown"], true, "{s}");
    assert_no_console_errors(&browser);
    let shot = screenshot(&mut browser, &shots_dir().join("replay-no-webgl.png"));
    for (label, trace, colour) in &page.traces {
        let at = on_map(&s, trace.pose_at(25.0).position());
        let (_, n) = centroid(&shot, at, 5.0, |p| near(p, *colour, 40));
        assert!(
            n >= 40,
            "{label}: {n} pixels of its colour on the map without WebGL2"
        );
    }
    assert_eq!(s["rows"].as_array().unwrap().len(), 2);
}

#[test]
fn three_js_loads_the_gltf_and_its_animation_puts_the_robots_where_pathreel_does() {
    let test = "three_js_loads_the_gltf_and_its_animation_puts_the_robots_where_pathreel_does";
    let Some(chromium) = common::browser::chromium_or_skip(test) else {
        return;
    };
    let Some(tools) = common::js::packages_or_skip(test) else {
        return;
    };
    use base64::Engine;
    let dir = out_dir("three");
    let glb = export_default_gltf(&dir);
    let records = default_records();
    let labels: Vec<&str> = records.iter().map(|r| r.label()).collect();
    let three = tools.join("node_modules/three");
    let template = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/js/three_gltf.html"),
    )
    .unwrap();
    let page = template
        .replace(
            "THREE_BUILD",
            &format!("file://{}", three.join("build/three.module.js").display()),
        )
        .replace(
            "THREE_ADDONS",
            &format!("file://{}/", three.join("examples/jsm").display()),
        )
        .replace(
            "GLB_BASE64",
            &base64::engine::general_purpose::STANDARD.encode(std::fs::read(&glb).unwrap()),
        )
        .replace("LABELS", &serde_json::to_string(&labels).unwrap())
        .replace("TIME", "25");
    let page_path = dir.join("three.html");
    std::fs::write(&page_path, page).unwrap();
    let mut browser = common::browser::Browser::start_with(
        &chromium,
        (800, 600),
        &["--allow-file-access-from-files"],
    );
    browser.open(&page_path);
    let result = browser.evaluate(
        "new Promise((resolve) => { const start = performance.now(); (function poll() { \
           const r = document.body.dataset.result; \
           if (r || performance.now() - start > 20000) resolve(r || 'null'); \
           else setTimeout(poll, 50); })(); })",
    );
    let result: serde_json::Value = serde_json::from_str(result.as_str().unwrap()).unwrap();
    assert_no_console_errors(&browser);
    assert!(result.get("error").is_none(), "{result}");
    assert_eq!(result["animations"], 1, "{result}");
    let end = records
        .iter()
        .map(|r| r.trace.samples.last().unwrap().t_s)
        .fold(0.0, f64::max);
    assert!(
        (result["duration"].as_f64().unwrap() - end).abs() < 1e-3,
        "{result}"
    );
    for record in &records {
        let label = record.label();
        let p = &result["positions"][label];
        let [x, y, z] = [0, 1, 2].map(|i| p[i].as_f64().unwrap_or(f64::NAN));
        // glTF's Y-up: the map's (x, y) is three.js's (x, −z), its up is y.
        let pose = record.trace.pose_at(25.0);
        let off = (x - pose.x).hypot(-z - pose.y);
        assert!(
            off < 0.02,
            "{label}: three.js puts it {off} m from its trace ({result})"
        );
        assert!(y.abs() < 0.5, "{label}: {y} m up");
    }
}

/// Blender (Debian's, headless), or `None` after saying plainly that `test` did not run; under
/// CI (where `.ci/run` installs it) a missing Blender fails the test.
fn blender_or_skip(test: &str) -> Option<PathBuf> {
    let found = ["/usr/bin/blender", "/usr/local/bin/blender"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file());
    if found.is_none() {
        if std::env::var_os("CI").is_some() {
            panic!("{test}: Blender is not installed, and CI is set: this test must run there");
        }
        eprintln!("note: {test} did not run: Blender (Debian's `blender`) is not installed");
    }
    found
}

#[test]
fn blender_imports_the_gltf_with_the_runs_frame_range() {
    let test = "blender_imports_the_gltf_with_the_runs_frame_range";
    let Some(blender) = blender_or_skip(test) else {
        return;
    };
    let dir = out_dir("blender");
    let glb = export_default_gltf(&dir);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/blender/import_gltf.py");
    let out = Command::new(blender)
        .args(["-b", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&glb)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("RESULT "))
        .unwrap_or_else(|| {
            panic!(
                "Blender printed no result: {stdout}{}",
                String::from_utf8_lossy(&out.stderr)
            )
        });
    let result: serde_json::Value = serde_json::from_str(line).unwrap();
    let records = default_records();
    let end = records
        .iter()
        .map(|r| r.trace.samples.last().unwrap().t_s)
        .fold(0.0, f64::max);
    let objects: Vec<&str> = result["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o.as_str().unwrap())
        .collect();
    for record in &records {
        assert!(objects.contains(&record.label()), "{result}");
    }
    assert!(objects.contains(&"world"), "{result}");
    let fps = result["fps"].as_f64().unwrap();
    let ranges = result["ranges"].as_array().unwrap();
    assert!(!ranges.is_empty(), "{result}");
    for range in ranges {
        let (start, stop) = (range[0].as_f64().unwrap(), range[1].as_f64().unwrap());
        assert!(start.abs() < 1e-3, "{result}");
        assert!(
            (stop / fps - end).abs() < 1.0 / fps,
            "an action ends at frame {stop} ({} s at {fps} a second), the runs at {end} s",
            stop / fps
        );
    }
}

#[test]
fn the_replay_keeps_to_its_budget_and_refuses_bad_input() {
    let dir = out_dir("budget");
    let page = dir.join("replay.html");
    let out = pathreel(&["replay", "--out", page.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::metadata(&page).unwrap().len();
    assert!(
        bytes <= 1_500_000,
        "the default replay weighs {bytes} bytes"
    );
    // Over the cap: nothing written, and the error names the key that raises it.
    let capped = dir.join("capped.html");
    let stderr = input_error(&[
        "replay",
        "--out",
        capped.to_str().unwrap(),
        "--set",
        "replay.max_mb=0.5",
    ]);
    assert!(stderr.contains("replay.max_mb"), "{stderr}");
    assert!(!capped.exists());
    let stderr = input_error(&["replay", "--out", capped.to_str().unwrap(), "--run", "nope"]);
    assert!(
        stderr.contains("--run nope") && stderr.contains("open loop"),
        "{stderr}"
    );
    let stderr = input_error(&[
        "replay",
        "--out",
        capped.to_str().unwrap(),
        "--set",
        "replay.video=true",
        "--video",
        "out/no-such-clip.mp4",
    ]);
    assert!(stderr.contains("pathreel render"), "{stderr}");
    // One run alone.
    let one = dir.join("one.html");
    let out = pathreel(&[
        "replay",
        "--out",
        one.to_str().unwrap(),
        "--run",
        "closed loop",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("(1 run;"),
        "{stdout}"
    );
    assert!(!capped.exists());
}

#[test]
fn the_clips_mp4_plays_beside_the_replay_in_step_with_the_slider() {
    let test = "the_clips_mp4_plays_beside_the_replay_in_step_with_the_slider";
    let Some(mut browser) = offline_browser(test, &[]) else {
        return;
    };
    let dir = out_dir("video");
    let out = pathreel(&[
        "render",
        "--width",
        "320",
        "--height",
        "180",
        "--fps",
        "10",
        "--frames",
        "none",
        "--gif",
        "off",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = dir.join("replay.html");
    let mp4 = dir.join("comparison.mp4");
    let out = pathreel(&[
        "replay",
        "--out",
        page.to_str().unwrap(),
        "--set",
        "replay.video=true",
        "--video",
        mp4.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("the MP4"),
        "{stdout}"
    );
    open(&mut browser, &page, "#t=25");
    // The clip plays the runs at 5x: 25 s of the runs is 5 s into it.
    let at = browser.evaluate(
        "new Promise((resolve) => { const v = document.getElementById('clip'); \
           const done = () => resolve(JSON.stringify({ t: v.currentTime, ready: v.readyState, \
             shown: !document.getElementById('view-video').hidden })); \
           if (v.readyState >= 1) setTimeout(done, 300); \
           else { v.addEventListener('loadedmetadata', () => setTimeout(done, 300)); setTimeout(done, 10000); } })",
    );
    let at: serde_json::Value = serde_json::from_str(at.as_str().unwrap()).unwrap();
    assert_eq!(at["shown"], true, "{at}");
    assert!(at["ready"].as_i64().unwrap() >= 1, "{at}");
    assert!((at["t"].as_f64().unwrap() - 5.0).abs() < 0.05, "{at}");
    assert_no_console_errors(&browser);
}

#[test]
fn six_runs_on_the_warehouse_keep_to_the_replays_budget() {
    let dir = out_dir("warehouse");
    let warehouse = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/maps/warehouse.yaml");
    let mut toml = format!(
        "[map]\nfile = {:?}\nstart = [1.5, 1.5]\nstart_yaw_deg = 90.0\ngoal = [28.0, 38.2]\n\n\
         [control]\nfollower = \"pure_pursuit\"\ntimeout_s = 300.0\n",
        warehouse.display().to_string()
    );
    for (label, robot, mode, follower) in [
        ("open loop", "husky", "open", "pure_pursuit"),
        ("heading", "husky", "closed", "heading"),
        ("pure pursuit", "husky", "closed", "pure_pursuit"),
        ("stanley", "husky", "closed", "stanley"),
        ("ideal pure pursuit", "ideal", "closed", "pure_pursuit"),
        ("ideal open loop", "ideal", "open", "pure_pursuit"),
    ] {
        toml.push_str(&format!(
            "\n[[runs]]\nlabel = {label:?}\nrobot = {robot:?}\nmode = {mode:?}\n\
             set = [\"control.follower={follower}\"]\n"
        ));
    }
    let scenario = dir.join("six.toml");
    std::fs::write(&scenario, toml).unwrap();
    let page = dir.join("replay.html");
    let out = pathreel(&[
        "replay",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("(6 runs"), "{stdout}");
    let bytes = std::fs::metadata(&page).unwrap().len();
    assert!(
        bytes <= 8_000_000,
        "six runs on the warehouse: {bytes} bytes"
    );
}
