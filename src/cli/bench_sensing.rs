//! `pathreel bench sensing`: what the LiDAR and AMCL cost on the scenario's map, one thread: a
//! 720-ray LMS1xx scan, a full AMCL update (motion, sensor, resampling) of 2000 particles × 60
//! beams, and the Husky's closed loop on AMCL against the same run on the truth.

use std::time::Instant;

use anyhow::Result;
use pathreel::plan::Plan;
use pathreel::planar::Pose2;
use pathreel::run::Prepared;
use pathreel::sensing::amcl::{Amcl, FilterParams};
use pathreel::sensing::lidar::{LidarSpec, RayGrid, ScanNoise};
use pathreel::{Mode, RobotKind, RunSpec, Scenario};

use super::write_out;

/// Scans and updates timed per repetition.
const SCANS: usize = 400;
const UPDATES: usize = 60;
/// How far the robot moves between two timed updates (m).
const STEP_M: f64 = 0.3;

#[derive(serde::Serialize)]
struct SensingTiming {
    /// µs per 720-ray scan (median of the repetitions' means).
    scan_us: f64,
    /// µs per full AMCL update, 2000 particles × 60 beams.
    amcl_update_us: f64,
    /// The Husky's closed loop on the truth and on AMCL (s, best of the repetitions).
    truth_run_s: f64,
    amcl_run_s: f64,
    /// The median over the repetitions of each one's AMCL run over its truth run (the two
    /// run back to back, so that a slow minute on a shared machine slows both).
    amcl_over_truth: f64,
    /// How the AMCL run went.
    reached: bool,
    estimate_error_rms_m: f64,
}

pub(super) fn bench_sensing(scenario: &Scenario, repeat: usize, json: bool) -> Result<()> {
    let plan = Plan::from_scenario(scenario)?;
    // Poses 0.3 m apart along the plan's path (past Nav2's 0.25 m between updates), each
    // facing the next waypoint.
    let mut poses = Vec::new();
    for w in plan.waypoints.windows(2) {
        let length = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        let yaw = (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]);
        let steps = (length / STEP_M).floor() as usize;
        poses.extend((0..steps).map(|k| {
            let f = k as f64 * STEP_M / length;
            Pose2::new(
                w[0][0] + f * (w[1][0] - w[0][0]),
                w[0][1] + f * (w[1][1] - w[0][1]),
                yaw,
            )
        }));
    }
    anyhow::ensure!(
        !poses.is_empty(),
        "the scenario's plan has no path to scan along"
    );
    let spec = LidarSpec::lms1xx();
    let world = RayGrid::new(&plan.grid, plan.cell_size_m);
    let mut scan_us = Vec::new();
    let mut update_us = Vec::new();
    let mut runs: Option<(f64, f64, bool, f64)> = None;
    let mut ratios = Vec::new();
    for round in 0..repeat {
        let started = Instant::now();
        let mut hits = 0usize;
        for k in 0..SCANS {
            let pose = poses[k % poses.len()];
            let noise = ScanNoise::new(1, (round * SCANS + k) as u64);
            let scan = spec.scan(&world, pose, noise);
            hits += scan.iter().filter(|r| r.is_finite()).count();
        }
        scan_us.push(started.elapsed().as_secs_f64() / SCANS as f64 * 1e6);
        std::hint::black_box(hits);
        update_us.push(time_updates(&plan, &spec, &world, &poses, round as u64));
        let (truth_s, _, _) = time_run(scenario, &[])?;
        let (amcl_s, reached, rms) = time_run(scenario, &["sensing.source=amcl"])?;
        ratios.push(amcl_s / truth_s);
        runs = Some(match runs {
            Some((t, a, r, e)) => (t.min(truth_s), a.min(amcl_s), r, e),
            None => (truth_s, amcl_s, reached, rms),
        });
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (truth_run_s, amcl_run_s, reached, estimate_error_rms_m) =
        runs.expect("at least one repetition");
    let timing = SensingTiming {
        scan_us: median(scan_us),
        amcl_update_us: median(update_us),
        truth_run_s,
        amcl_run_s,
        amcl_over_truth: median(ratios),
        reached,
        estimate_error_rms_m,
    };
    if json {
        outln!("{}", serde_json::to_string_pretty(&timing)?);
        return Ok(());
    }
    outln!("the LiDAR and AMCL on the scenario's map (1 thread, median / best of {repeat}):");
    outln!(
        "  scan, 720 rays (LMS1xx)           {:>9.1} µs",
        timing.scan_us
    );
    outln!(
        "  AMCL update, 2000 particles × 60  {:>9.1} µs  (motion, sensor, resampling, estimate)",
        timing.amcl_update_us
    );
    outln!(
        "  Husky closed loop: truth {:.3} s, AMCL {:.3} s (best): {:.2}× (median of pairs; AMCL {}, estimate RMS {:.3} m)",
        timing.truth_run_s,
        timing.amcl_run_s,
        timing.amcl_over_truth,
        if reached { "reached" } else { "did not reach" },
        timing.estimate_error_rms_m
    );
    Ok(())
}

/// µs per full update: 2000 particles kept (the minimum raised to the maximum, so that KLD
/// does not shrink the set), the robot [`STEP_M`] along the path between updates on exact
/// odometry, a 720-ray scan each.
fn time_updates(plan: &Plan, spec: &LidarSpec, world: &RayGrid, poses: &[Pose2], seed: u64) -> f64 {
    let mut params = FilterParams::nav2(spec.range_max);
    params.min_particles = params.max_particles;
    let mut amcl = Amcl::new(&plan.grid, plan.cell_size_m, 0.05, params, poses[0], seed);
    let angles: Vec<f64> = (0..spec.samples).map(|i| spec.angle(i)).collect();
    let beams = amcl.beams_of(&angles);
    let scans: Vec<(Pose2, Vec<f64>)> = (0..UPDATES)
        .map(|k| {
            let truth = poses[k % poses.len()];
            (
                truth,
                spec.scan(world, truth, ScanNoise::new(seed, k as u64)),
            )
        })
        .collect();
    let started = Instant::now();
    for (odom, ranges) in &scans {
        amcl.offer(*odom, ranges, &beams, Pose2::default());
    }
    let spent = started.elapsed().as_secs_f64();
    std::hint::black_box(amcl.particles().len());
    spent / UPDATES as f64 * 1e6
}

/// The Husky's closed loop with `sets`: its wall time, whether it reached, its estimate's RMS.
fn time_run(scenario: &Scenario, sets: &[&str]) -> Result<(f64, bool, f64)> {
    let spec = RunSpec::new("bench", RobotKind::Husky, Mode::Closed, sets);
    let started = Instant::now();
    let record = Prepared::new(&spec, scenario)?.execute(None)?;
    let m = &record.trace.metrics;
    Ok((
        started.elapsed().as_secs_f64(),
        m.reached,
        m.estimate_error_rms_m,
    ))
}
