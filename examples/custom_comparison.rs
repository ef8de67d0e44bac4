//! A scenario built in code — a map of its own, three runs — and three frames of its comparison
//! written as PNGs.
//!
//! `cargo run --release --example custom_comparison [OUT_DIR]` (default
//! `out/examples/custom_comparison`).

use std::path::PathBuf;

use pathreel::render::{Comparison, ComparisonRenderer, RenderOptions};
use pathreel::run::run_all;
use pathreel::{Mode, RobotKind, RunSpec, Scenario};

fn main() -> anyhow::Result<()> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/examples/custom_comparison".into()),
    );
    // The embedded default gives every key a value; change what this experiment is about.
    let mut scenario = Scenario::article()?;
    scenario.map.rows = [
        "..............",
        ".S.....#......",
        ".......#......",
        ".......#...~~.",
        "...........~~.",
        ".......#...G..",
        "..............",
    ]
    .map(String::from)
    .to_vec();
    scenario.set("control.follower=pure_pursuit")?;
    scenario.runs = vec![
        RunSpec::new("husky open loop", RobotKind::Husky, Mode::Open, &[]),
        RunSpec::new("husky pure pursuit", RobotKind::Husky, Mode::Closed, &[]),
        RunSpec::new(
            "ideal heading",
            RobotKind::Ideal,
            Mode::Closed,
            &["control.follower=heading"],
        ),
    ];
    scenario.validate("custom_comparison")?;

    // Simulate every run into a record, then draw the records.
    let records = run_all(&scenario, &scenario.runs)?;
    for record in &records {
        let m = &record.trace.metrics;
        println!(
            "{:<20} reached {:<5} in {:6.2} s, {:.3} m from the goal, {} wall-contact steps",
            record.label(),
            m.reached,
            m.time_s,
            m.goal_error_m,
            m.wall_contact_steps
        );
    }
    let comparison = Comparison::new(records)?;
    let options = RenderOptions {
        width: 720,
        height: 480,
        ..Default::default()
    };
    let mut renderer = ComparisonRenderer::new(&comparison, options)?;
    std::fs::create_dir_all(&out)?;
    let duration = comparison.duration_s();
    for (k, t) in [0.0, duration / 2.0, duration].into_iter().enumerate() {
        let frame = renderer.render(t)?;
        let path = out.join(format!("frame_{k}.png"));
        image::save_buffer(
            &path,
            &frame.rgba,
            frame.width,
            frame.height,
            image::ExtendedColorType::Rgba8,
        )?;
        println!("t = {t:5.1} s → {}", path.display());
    }
    Ok(())
}
