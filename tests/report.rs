//! The HTML report as a reader sees it, in a real browser: headless Chromium (Debian's
//! `chromium`, driven over its DevTools pipe, never a browser a crate downloads). Every image
//! decodes, the clip plays (or its GIF shows), the table has a row per run, the console stays
//! clean, and screenshots at desktop and phone width are kept for a person to look at. Without
//! Chromium the test says it did not run; under CI (where `.ci/run` installs it) it fails.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::browser::{Browser, chromium_or_skip};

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
  // The replay player at the top: its page's readout, once it has drawn.
  const frame = document.getElementById('replay-player');
  let player = null;
  if (frame) {
    for (let i = 0; i < 100; i++) {
      const doc = frame.contentDocument;
      if (doc && doc.body && doc.body.dataset.t) {
        player = [...doc.querySelectorAll('#readout tbody tr')].map(tr => tr.dataset.run);
        break;
      }
      await new Promise(r => setTimeout(r, 100));
    }
  }
  const gif = document.querySelector('#clip-gif');
  const rows = [...document.querySelectorAll('#runs-table tbody tr')]
      .map(tr => tr.cells[0].textContent.trim());
  return JSON.stringify({ images, video, gif: gif ? gif.naturalWidth : null, rows, player,
                          width: document.documentElement.scrollWidth,
                          viewport: window.innerWidth });
})()"#;

/// Opens `page` at `width` × `height`, checks it, and saves a screenshot as `shot`.
fn check_page(chromium: &Path, page: &Path, size: (u32, u32), shot: &Path) -> serde_json::Value {
    // File pages as one origin, so the check can read the replay player's frame.
    let mut browser = Browser::start_with(chromium, size, &["--allow-file-access-from-files"]);
    // A phone's width, emulated: a headless window is never narrower than 500 pixels.
    if size.0 < 500 {
        browser.call(
            "Emulation.setDeviceMetricsOverride",
            serde_json::json!({
                "width": size.0, "height": size.1, "deviceScaleFactor": 1.0, "mobile": true
            }),
        );
    }
    browser.open(page);
    let text = browser.evaluate(CHECKS);
    std::fs::write(shot, browser.screenshot()).unwrap();
    let mut checks: serde_json::Value = serde_json::from_str(text.as_str().unwrap()).unwrap();
    checks["errors"] = serde_json::json!(browser.errors);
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
    assert_eq!(
        checks["player"],
        serde_json::json!(labels),
        "{what}: the replay player"
    );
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
        chromium_or_skip("the_report_reads_in_a_browser_at_desktop_and_phone_width")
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
    let Some(chromium) = chromium_or_skip("a_self_contained_report_works_moved_alone") else {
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

/// The harness itself: a page's console error and uncaught exception reach `errors`, and its
/// script's value comes back.
#[test]
fn the_browser_harness_hears_a_pages_errors() {
    let Some(chromium) = chromium_or_skip("the_browser_harness_hears_a_pages_errors") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("noisy.html");
    std::fs::write(
        &page,
        "<!doctype html><title>noisy</title><script>console.error('said aloud');\
         setTimeout(() => { throw new Error('thrown late'); }, 0);</script>",
    )
    .unwrap();
    let mut browser = Browser::start(&chromium, (800, 600));
    browser.open(&page);
    let title = browser.evaluate("new Promise(r => setTimeout(() => r(document.title), 50))");
    assert_eq!(title, "noisy");
    let errors = browser.errors.join(" | ");
    assert!(
        errors.contains("said aloud") && errors.contains("thrown late"),
        "{errors}"
    );
    assert!(!browser.screenshot().is_empty());
}

/// The clip's MP4 in Chromium's own player: it loads, lasts its frames / fps, and seeks.
#[test]
fn chromium_plays_and_seeks_the_mp4() {
    let Some(chromium) = chromium_or_skip("chromium_plays_and_seeks_the_mp4") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("clip");
    let output = common::pathreel(&[
        "render",
        "--width",
        "360",
        "--height",
        "120",
        "--fps",
        "10",
        "--speed",
        "10",
        "--gif",
        "off",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let frames = std::fs::read_dir(out.join("frames")).unwrap().count();
    let page = out.join("play.html");
    std::fs::write(
        &page,
        "<!doctype html><video id=v src=comparison.mp4 muted preload=auto></video>",
    )
    .unwrap();
    let mut browser = Browser::start(&chromium, (800, 600));
    browser.open(&page);
    let played = browser.evaluate(
        r#"(async () => {
  const v = document.getElementById('v');
  const when = (event) => new Promise(r => {
    v.addEventListener(event, () => r(event), { once: true });
    v.addEventListener('error', () => r('error'), { once: true });
    setTimeout(() => r('timeout'), 10000);
  });
  if (v.readyState < 2) await when('loadeddata');
  const loaded = v.readyState;
  const duration = v.duration;
  v.currentTime = duration / 2;
  const seek = await when('seeked');
  return JSON.stringify({ loaded, duration, seek, at: v.currentTime, ready: v.readyState,
                          error: v.error ? v.error.message || String(v.error.code) : null });
})()"#,
    );
    let played: serde_json::Value = serde_json::from_str(played.as_str().unwrap()).unwrap();
    assert!(
        played["error"].is_null(),
        "Chromium's media error: {played}"
    );
    assert!(played["loaded"].as_i64().unwrap() >= 2, "{played}");
    let duration = played["duration"].as_f64().unwrap();
    assert!(
        (duration - frames as f64 / 10.0).abs() < 0.1 + 1e-9,
        "{duration} s for {frames} frames at 10 fps: {played}"
    );
    assert_eq!(played["seek"], "seeked", "{played}");
    assert!(
        (played["at"].as_f64().unwrap() - duration / 2.0).abs() < 0.2,
        "{played}"
    );
    assert!(browser.errors.is_empty(), "{:?}", browser.errors);
}
