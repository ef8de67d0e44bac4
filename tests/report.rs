//! The HTML report as a reader sees it, in a real browser: headless Chromium (Debian's
//! `chromium`, driven by the headless_chrome crate, never a browser it downloads). Every image
//! decodes, the clip plays (or its GIF shows), the table has a row per run, the console stays
//! clean, and screenshots at desktop and phone width are kept for a person to look at. Without
//! Chromium the test says it did not run; under CI (where `.ci/run` installs it) it fails.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};

use headless_chrome::protocol::cdp::Emulation;
use headless_chrome::protocol::cdp::Page::CaptureScreenshotFormatOption;
use headless_chrome::protocol::cdp::types::Event;
use headless_chrome::{Browser, LaunchOptions};

fn chromium() -> Option<PathBuf> {
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .iter()
    .map(PathBuf::from)
    .find(|p| p.is_file())
}

fn browser_or_skip(test: &str) -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        if std::env::var_os("CI").is_some() {
            panic!("{test}: Chromium is not installed, and CI is set: this test must run there");
        }
        eprintln!("note: {test} did not run: Chromium (Debian's `chromium`) is not installed");
    }
    found
}

fn report(args: &[&str], out: &Path) {
    let output = Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args(args)
        .args(["report", "--out"])
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// What the page shows, as the page's own script measures it.
const CHECKS: &str = r#"(async () => {
  await Promise.all([...document.images].map(i => i.complete ? 0 :
      new Promise(r => { i.addEventListener('load', r); i.addEventListener('error', r); })));
  const images = [...document.images].map(i => i.naturalWidth > 0);
  const v = document.querySelector('video');
  let video = null;
  if (v) {
    if (v.readyState < 2) {
      await new Promise(r => { v.addEventListener('loadeddata', r, { once: true });
                               v.addEventListener('error', r, { once: true });
                               setTimeout(r, 10000); });
    }
    video = { ready: v.readyState, duration: v.duration || 0 };
  }
  const gif = document.querySelector('#clip-gif');
  const rows = [...document.querySelectorAll('#runs-table tbody tr')]
      .map(tr => tr.cells[0].textContent.trim());
  return JSON.stringify({ images, video, gif: gif ? gif.naturalWidth : null, rows,
                          width: document.documentElement.scrollWidth,
                          viewport: window.innerWidth });
})()"#;

/// Opens `page` at `width` × `height`, checks it, and saves a screenshot as `shot`.
fn check_page(chromium: &Path, page: &Path, size: (u32, u32), shot: &Path) -> serde_json::Value {
    let options = LaunchOptions::default_builder()
        .path(Some(chromium.to_path_buf()))
        .headless(true)
        .sandbox(false)
        .window_size(Some(size))
        .args(vec![
            OsStr::new("--disable-gpu"),
            OsStr::new("--disable-background-networking"),
            OsStr::new("--disable-component-update"),
            OsStr::new("--no-first-run"),
            OsStr::new("--autoplay-policy=no-user-gesture-required"),
        ])
        .build()
        .unwrap();
    let browser = Browser::new(options).expect("Chromium starts");
    let tab = browser.new_tab().unwrap();
    let errors = Arc::new(Mutex::new(Vec::<String>::new()));
    let seen = errors.clone();
    tab.enable_log().unwrap();
    tab.add_event_listener(Arc::new(move |event: &Event| {
        let message = match event {
            Event::LogEntryAdded(e) if format!("{:?}", e.params.entry.level).contains("Error") => {
                Some(e.params.entry.text.clone())
            }
            Event::RuntimeExceptionThrown(e) => Some(e.params.exception_details.text.clone()),
            _ => None,
        };
        if let Some(message) = message {
            seen.lock().unwrap().push(message);
        }
    }))
    .unwrap();
    // A phone's width, emulated: a headless window is never narrower than 500 pixels.
    if size.0 < 500 {
        tab.call_method(Emulation::SetDeviceMetricsOverride {
            width: size.0,
            height: size.1,
            device_scale_factor: 1.0,
            mobile: true,
            scale: None,
            screen_width: None,
            screen_height: None,
            position_x: None,
            position_y: None,
            dont_set_visible_size: None,
            screen_orientation: None,
            viewport: None,
            display_feature: None,
            device_posture: None,
        })
        .unwrap();
    }
    let url = format!("file://{}", page.display());
    tab.navigate_to(&url)
        .unwrap()
        .wait_until_navigated()
        .unwrap();
    let result = tab.evaluate(CHECKS, true).unwrap();
    let text = result
        .value
        .and_then(|v| v.as_str().map(String::from))
        .unwrap();
    let png = tab
        .capture_screenshot(CaptureScreenshotFormatOption::Png, None, None, true)
        .unwrap();
    std::fs::write(shot, png).unwrap();
    let mut checks: serde_json::Value = serde_json::from_str(&text).unwrap();
    checks["errors"] = serde_json::json!(*errors.lock().unwrap());
    checks
}

fn assert_reads(checks: &serde_json::Value, labels: &[&str], what: &str) {
    let images = checks["images"].as_array().unwrap();
    assert!(
        !images.is_empty() && images.iter().all(|ok| ok == true),
        "{what}: {checks}"
    );
    let plays = checks["video"]["ready"].as_i64().unwrap_or(0) >= 2
        && checks["video"]["duration"].as_f64().unwrap_or(0.0) > 0.0;
    let gif_shows = checks["gif"].as_i64().unwrap_or(0) > 0;
    assert!(
        plays || gif_shows,
        "{what}: the clip neither plays nor shows: {checks}"
    );
    let rows: Vec<&str> = checks["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_str().unwrap())
        .collect();
    assert_eq!(rows, labels, "{what}");
    assert!(
        checks["errors"].as_array().unwrap().is_empty(),
        "{what}: console errors: {checks}"
    );
}

fn shots_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("out/report-screenshots");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_report_reads_in_a_browser_at_desktop_and_phone_width() {
    let Some(chromium) =
        browser_or_skip("the_report_reads_in_a_browser_at_desktop_and_phone_width")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    report(&[], &out);
    let page = out.join("index.html");
    let shots = shots_dir();
    let desktop = check_page(
        &chromium,
        &page,
        (1280, 1000),
        &shots.join("article-desktop.png"),
    );
    assert_reads(&desktop, &["open loop", "closed loop"], "desktop");
    let phone = check_page(
        &chromium,
        &page,
        (390, 844),
        &shots.join("article-phone.png"),
    );
    assert_reads(&phone, &["open loop", "closed loop"], "phone");
    assert_eq!(phone["viewport"], 390, "{phone}");
    assert!(
        phone["width"].as_i64().unwrap() <= 390,
        "no sideways scrolling on a phone: {phone}"
    );
}

#[test]
fn a_self_contained_report_works_moved_alone() {
    let Some(chromium) = browser_or_skip("a_self_contained_report_works_moved_alone") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    report(&["--scenario", "assets/scenarios/followers.toml"], &out);
    let sc = dir.path().join("self-contained");
    let output = Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args([
            "--scenario",
            "assets/scenarios/followers.toml",
            "report",
            "--self-contained",
            "--out",
        ])
        .arg(&sc)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // Alone in an empty folder.
    let alone = dir.path().join("alone");
    std::fs::create_dir(&alone).unwrap();
    std::fs::copy(sc.join("index.html"), alone.join("moved.html")).unwrap();
    assert_eq!(std::fs::read_dir(&alone).unwrap().count(), 1);
    let labels = ["heading", "pure pursuit", "stanley"];
    let checks = check_page(
        &chromium,
        &out.join("index.html"),
        (1280, 1000),
        &shots_dir().join("followers-desktop.png"),
    );
    assert_reads(&checks, &labels, "three runs");
    let checks = check_page(
        &chromium,
        &alone.join("moved.html"),
        (1280, 1000),
        &shots_dir().join("followers-self-contained.png"),
    );
    assert_reads(&checks, &labels, "self-contained, moved alone");
}

/// A sweep and a failed snapshot in the page (read as text: this needs no browser).
#[test]
fn the_report_shows_a_sweep_and_the_snapshots_that_changed() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("one.toml");
    std::fs::write(
        &scenario,
        "[[runs]]\nlabel = \"solo\"\nrobot = \"ideal\"\nmode = \"closed\"\n",
    )
    .unwrap();
    let sweep = Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .args([
            "sweep",
            "--robot",
            "ideal",
            "--vary",
            "control.k_omega=2,5",
            "--json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let sweep_file = dir.path().join("sweep.json");
    std::fs::write(&sweep_file, &sweep.stdout).unwrap();
    // A golden and a differing image beside it, as a failed snapshot test leaves them.
    let snaps = dir.path().join("snaps");
    std::fs::create_dir(&snaps).unwrap();
    let image = |value: u8| image::RgbaImage::from_pixel(16, 16, image::Rgba([value, 40, 40, 255]));
    image(10).save(snaps.join("frame.png")).unwrap();
    image(250).save(snaps.join("frame-actual.png")).unwrap();
    image(128).save(snaps.join("frame-diff.png")).unwrap();
    let out = dir.path().join("report");
    let output = Command::new(env!("CARGO_BIN_EXE_pathreel"))
        .arg("--scenario")
        .arg(&scenario)
        .args(["report", "--mp4", "off", "--sweep"])
        .arg(&sweep_file)
        .arg("--snapshots")
        .arg(&snaps)
        .arg("--out")
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NODEVICE_SELECT", "1")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("id=\"sweep-table\"") && page.contains("control.k_omega"));
    assert_eq!(
        page.matches("<tr><td>").count(),
        1 + 2,
        "one run row, two sweep rows"
    );
    assert!(page.contains("Snapshot changes") && page.contains("FLIP mean"));
    assert!(
        page.contains("id=\"clip-gif\""),
        "no MP4 asked for: the GIF is the clip"
    );
    assert!(!page.contains("Fidelity"), "verdicts only for the article");
    for file in [
        "comparison.gif",
        "sweep.png",
        "snapshots/0-expected.png",
        "snapshots/0-diff.png",
    ] {
        assert!(out.join(file).is_file(), "{file}");
    }
}
