//! How your own crate snapshot-tests a rendered frame with `pathreel::snapshot`: the first check
//! writes the golden, the next matches it, and a changed scenario fails with the actual and
//! difference images written beside the golden. In a test of your own, the same calls go in a
//! `#[test]` and a mismatch panics (see docs/ci.md).
//!
//! `cargo run --release --example snapshot_test [GOLDEN_DIR]` (default
//! `out/examples/snapshot_test`).

use std::path::PathBuf;

use pathreel::render::{Comparison, ComparisonRenderer, RenderOptions};
use pathreel::snapshot::{GoldenPolicy, Image, SnapshotOutcome, Tolerance, check_with};
use pathreel::{Scenario, run::run_all};

/// The comparison frame of `scenario` at `t_s`, small: snapshot frames need not be large.
fn frame(scenario: &Scenario, t_s: f64) -> anyhow::Result<Image> {
    let comparison = Comparison::new(run_all(scenario, &scenario.runs)?)?;
    let options = RenderOptions {
        width: 240,
        height: 80,
        ..Default::default()
    };
    let frame = ComparisonRenderer::new(&comparison, options)?.render(t_s)?;
    Ok(Image {
        width: frame.width,
        height: frame.height,
        rgba: frame.rgba,
    })
}

/// One line about a check's outcome.
fn describe(outcome: &SnapshotOutcome) -> String {
    match outcome {
        SnapshotOutcome::Matched(d) => format!("matched (FLIP mean {:.4})", d.mean),
        SnapshotOutcome::Written(path) => format!("golden written: {}", path.display()),
        SnapshotOutcome::Missing(path) => format!("golden missing: {}", path.display()),
        SnapshotOutcome::Mismatch { difference, .. } => {
            format!("mismatch (FLIP mean {:.4})", difference.mean)
        }
    }
}

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/examples/snapshot_test".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let golden = dir.join("frame_t30.png");
    let _ = std::fs::remove_file(&golden);
    let tolerance = Tolerance::default();
    // On a developer's machine a missing golden is written; under CI it is a failure.
    let policy = GoldenPolicy {
        bless: false,
        missing_fails: false,
    };
    let scenario = Scenario::article()?;
    let first = check_with(&golden, &frame(&scenario, 30.0)?, &tolerance, policy)?;
    println!("first check: {}", describe(&first));
    anyhow::ensure!(
        matches!(first, SnapshotOutcome::Written(_)),
        "expected the golden written"
    );

    let second = check_with(&golden, &frame(&scenario, 30.0)?, &tolerance, policy)?;
    println!("same scenario again: {}", describe(&second));
    anyhow::ensure!(
        matches!(second, SnapshotOutcome::Matched(_)),
        "expected a match"
    );

    let mut changed = scenario.clone();
    changed.set("control.k_omega=6.0")?;
    match check_with(&golden, &frame(&changed, 30.0)?, &tolerance, policy)? {
        SnapshotOutcome::Mismatch {
            difference,
            actual,
            diff,
        } => println!(
            "k_omega = 6: mismatch, FLIP mean {:.4}; see {} and {}",
            difference.mean,
            actual.display(),
            diff.display()
        ),
        other => anyhow::bail!("expected a mismatch, got {}", describe(&other)),
    }
    Ok(())
}
