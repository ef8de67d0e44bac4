//! Snapshot tests: small rendered frames, the three figures, and the article's traces and metrics,
//! against goldens in tests/snapshots/. A missing golden is written (and the test says so), except
//! under `CI`, where it fails the test; `PATHREEL_BLESS=1 cargo test` rewrites them. Frames are kept per backend (Vulkan and GL differ
//! by a few levels); figures are drawn on the CPU and shared.

use std::path::{Path, PathBuf};

use pathreel::render::{Comparison, ComparisonRenderer, RenderOptions};
use pathreel::run::run_all;
use pathreel::snapshot::{
    GoldenPolicy, Image, SnapshotOutcome, Tolerance, check, missing_golden_message,
};
use pathreel::{Scenario, figures};

/// Says so on the terminal even when the test harness captures output.
fn note(message: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "note: {message}");
}

fn snapshots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

fn assert_snapshot(golden: &Path, actual: &Image) {
    match check(golden, actual, &Tolerance::default()).unwrap() {
        SnapshotOutcome::Matched(_) => {}
        SnapshotOutcome::Written(path) => {
            note(&format!(
                "golden {} was missing (or PATHREEL_BLESS=1): written",
                path.display()
            ));
        }
        SnapshotOutcome::Missing(path) => panic!("{}", missing_golden_message(&path)),
        SnapshotOutcome::Mismatch {
            difference,
            actual,
            diff,
        } => panic!(
            "{} differs: {difference}; see {} and {}",
            golden.display(),
            actual.display(),
            diff.display()
        ),
    }
}

/// The small comparison frame the snapshots use.
fn snapshot_options() -> RenderOptions {
    RenderOptions {
        width: 320,
        height: 107,
        ..Default::default()
    }
}

/// The scenario's first two runs, simulated: the default left and right panels.
fn comparison(scenario: &Scenario) -> Comparison {
    Comparison::new(run_all(scenario, &scenario.runs[..2]).unwrap()).unwrap()
}

fn frame_image(scenario: &Scenario, t: f64) -> Image {
    let comparison = comparison(scenario);
    let mut renderer = ComparisonRenderer::new(&comparison, snapshot_options()).unwrap();
    renderer.render(t).unwrap().into()
}

#[test]
fn comparison_frames_match_their_goldens() {
    let scenario = Scenario::article().unwrap();
    let comparison = comparison(&scenario);
    let mut renderer = ComparisonRenderer::new(&comparison, snapshot_options()).unwrap();
    let backend = format!("{:?}", renderer.adapter_info().backend).to_lowercase();
    for t in [10.0, 26.0, 45.0] {
        let image: Image = renderer.render(t).unwrap().into();
        let golden = snapshots()
            .join("frames")
            .join(&backend)
            .join(format!("frame_t{t:02}.png"));
        assert_snapshot(&golden, &image);
    }
}

#[test]
fn a_changed_wall_fails_its_snapshot_with_a_diff_image() {
    let dir = tempfile::tempdir().unwrap();
    let golden = dir.path().join("frame_t10.png");
    let reference = frame_image(&Scenario::article().unwrap(), 10.0);
    std::fs::write(&golden, reference.png().unwrap()).unwrap();
    // One more wall cell beside the diagonal, off the path: the plan is the same, the picture not.
    let mut rows = Scenario::article().unwrap().map.rows;
    rows[15].replace_range(6..7, "#");
    let mut walled = Scenario::article().unwrap();
    walled.map.rows = rows;
    let actual = frame_image(&walled, 10.0);
    match check(&golden, &actual, &Tolerance::default()).unwrap() {
        SnapshotOutcome::Mismatch {
            difference,
            actual,
            diff,
        } => {
            assert!(!difference.pass);
            assert!(
                actual.is_file() && diff.is_file(),
                "the -actual and -diff images are written"
            );
            assert_eq!(image::image_dimensions(&diff).unwrap(), (320, 107));
        }
        other => panic!("a moved wall passed its snapshot: {other:?}"),
    }
}

#[test]
fn figures_match_their_goldens() {
    let scenario = Scenario::article().unwrap();
    let runs = figures::FigureRuns::simulate(&scenario).unwrap();
    for (name, png) in [
        ("trajectories", figures::trajectories(&runs).unwrap()),
        (
            "heading_first_corner",
            figures::heading_first_corner(&runs).unwrap(),
        ),
        ("deviation", figures::deviation(&runs).unwrap()),
    ] {
        let decoded = image::load_from_memory(&png).unwrap().to_rgba8();
        let image = Image {
            width: decoded.width(),
            height: decoded.height(),
            rgba: decoded.into_raw(),
        };
        assert_snapshot(
            &snapshots().join("figures").join(format!("{name}.png")),
            &image,
        );
    }
}

/// Text snapshots match exactly.
fn assert_text_snapshot(golden: &Path, actual: &str) {
    let policy = GoldenPolicy::from_env();
    let bless = policy.bless;
    match std::fs::read_to_string(golden) {
        Err(_) if !bless && policy.missing_fails => panic!("{}", missing_golden_message(golden)),
        Ok(expected) if !bless => assert!(
            expected == actual,
            "{} differs from this run (PATHREEL_BLESS=1 rewrites it)",
            golden.display()
        ),
        _ => {
            std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
            std::fs::write(golden, actual).unwrap();
            note(&format!(
                "golden {} was missing (or PATHREEL_BLESS=1): written",
                golden.display()
            ));
        }
    }
}

#[test]
fn traces_and_metrics_match_exactly() {
    let scenario = Scenario::article().unwrap();
    let report = pathreel::experiments::article_report(&scenario).unwrap();
    let json = serde_json::to_string_pretty(&report).unwrap() + "\n";
    assert_text_snapshot(&snapshots().join("traces/experiments.json"), &json);
    let runs = figures::FigureRuns::simulate(&scenario).unwrap();
    assert_text_snapshot(
        &snapshots().join("traces/husky_open.csv"),
        &runs.runs[0].trace.to_csv(),
    );
    assert_text_snapshot(
        &snapshots().join("traces/husky_closed.csv"),
        &runs.runs[1].trace.to_csv(),
    );
    assert_text_snapshot(
        &snapshots().join("traces/ideal_closed.csv"),
        &runs.runs[2].trace.to_csv(),
    );
}
