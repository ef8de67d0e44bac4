//! `pathreel bench`: the physics step, the render pipeline and the planner, each timed against
//! a baseline measured in the same go.

use anyhow::Result;

use super::write_out;
use pathreel::plan::bench::{PlanTiming, random_grid, time_plan, wall_share};
use pathreel::plan::{Clearance, Costmap};
use pathreel::render::{Antialias, Comparison, ComparisonRenderer, RenderOptions};
use pathreel::run::run_all;
use pathreel::sim::build_robot;
use pathreel::video::{ClipOptions, Mp4};
use pathreel::{Mode, Plan, RobotKind, Scenario};

/// The warehouse scenario and its ROS map, compiled in so that the bench runs anywhere.
const WAREHOUSE_TOML: &str = include_str!("../../assets/scenarios/warehouse.toml");
const WAREHOUSE_YAML: &str = include_str!("../../assets/maps/warehouse.yaml");
const WAREHOUSE_PGM: &[u8] = include_bytes!("../../assets/maps/warehouse.pgm");

/// The Husky's closed-loop run on `plan`, timed: wall seconds (robot built and run) and the
/// physics steps it took, settling included.
fn timed_closed_run(scenario: &Scenario, plan: &Plan) -> Result<(f64, usize)> {
    let started = std::time::Instant::now();
    let mut robot = build_robot(RobotKind::Husky, scenario, plan)?;
    let trace = pathreel::run(robot.as_mut(), plan, scenario, Mode::Closed)?;
    let seconds = started.elapsed().as_secs_f64();
    let physics_s = scenario.physics.settle_s + trace.metrics.time_s;
    Ok((
        seconds,
        (physics_s * scenario.physics.rate_hz).round() as usize,
    ))
}

/// A renderer for `comparison`, warmed up: the first frames compile shaders and fill caches.
fn warmed_renderer<'a>(
    comparison: &'a Comparison,
    options: RenderOptions,
) -> Result<ComparisonRenderer<'a>> {
    let mut renderer = ComparisonRenderer::new(comparison, options)?;
    for t in [0.0, 10.0, 20.0] {
        renderer.render(t)?;
    }
    Ok(renderer)
}

pub(super) fn bench_physics(scenario: &Scenario, repeat: usize) -> Result<()> {
    let plan = Plan::from_scenario(scenario)?;
    let mut timings = Vec::with_capacity(repeat);
    let mut steps = 0;
    for _ in 0..repeat + 1 {
        let (seconds, run_steps) = timed_closed_run(scenario, &plan)?;
        timings.push(seconds);
        steps = run_steps;
    }
    // The first run warms caches and the allocator; it is not counted.
    timings.remove(0);
    timings.sort_by(f64::total_cmp);
    let median = timings[timings.len() / 2];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    outln!("husky closed-loop run, contact check every step ({cores} cores visible, 1 used)");
    outln!(
        "world:          {} × {} cells, {} wall boxes",
        plan.grid.cols(),
        plan.grid.rows(),
        pathreel::sim::wall_boxes(&plan, scenario).len()
    );
    outln!("physics steps:  {steps} (settling included)");
    outln!(
        "wall time:      {:.1} ms median of {repeat} (min {:.1}, max {:.1})",
        median * 1e3,
        timings[0] * 1e3,
        timings[timings.len() - 1] * 1e3
    );
    outln!("steps/second:   {:.0}", steps as f64 / median);
    outln!("µs/step:        {:.1}", median / steps as f64 * 1e6);
    Ok(())
}

pub(super) fn bench_render(
    scenario: &Scenario,
    repeat: usize,
    antialias: Antialias,
    frames_only: bool,
) -> Result<()> {
    use std::time::{Duration, Instant};
    let comparison = Comparison::new(run_all(scenario, &scenario.runs)?)?;
    let (width, height) = comparison.default_size(&pathreel::render::Layout::Auto);
    let options = RenderOptions {
        width,
        height,
        antialias,
        ..RenderOptions::for_scenario(scenario)
    };
    let warmed = |options: RenderOptions| warmed_renderer(&comparison, options);
    let mut renderer = warmed(options.clone())?;
    let frames = 30 * repeat;
    let duration = comparison.duration_s();
    let mut render = Vec::new();
    let mut readback = Vec::new();
    let mut finish = Vec::new();
    let mut encode = Vec::new();
    let mut yuv = Vec::new();
    let mut total = Vec::new();
    let mut planes = pathreel::video::Yuv420::new(width, height);
    // Where frames start from the backdrop, the same frames drawn from scratch too, one after
    // each: what the backdrop saves, measured in the same go.
    let mut scratch = None;
    if renderer.uses_backdrop() {
        let without = RenderOptions {
            backdrop: false,
            ..options.clone()
        };
        scratch = Some((warmed(without)?, Vec::new()));
    }
    // A scenario of the user's is timed against the article's frame, interleaved in the same go
    // (the machines are noisy: the ratio is what to trust).
    let article = if scenario.source.is_some() || scenario.runs != Scenario::article()?.runs {
        let article = Scenario::article()?;
        Some(Comparison::new(run_all(&article, &article.runs)?)?)
    } else {
        None
    };
    let mut article_renderer = match &article {
        Some(c) => {
            let (width, height) = c.default_size(&pathreel::render::Layout::Auto);
            let options = RenderOptions {
                width,
                height,
                antialias,
                ..RenderOptions::default()
            };
            Some((warmed_renderer(c, options)?, c.duration_s(), Vec::new()))
        }
        None => None,
    };
    for k in 0..frames {
        let t = duration * k as f64 / frames as f64;
        let started = Instant::now();
        let (frame, timing) = renderer.render_timed(t)?;
        let encode_started = Instant::now();
        let png = pathreel::video::encode_png(&frame)?;
        encode.push(encode_started.elapsed());
        total.push(started.elapsed());
        std::hint::black_box(png);
        let yuv_started = Instant::now();
        std::hint::black_box(planes.convert(&frame)?);
        yuv.push(yuv_started.elapsed());
        if let Some((r, times)) = &mut scratch {
            times.push(r.render_timed(t)?.1.render);
        }
        if let Some((r, article_s, times)) = &mut article_renderer {
            let t = *article_s * k as f64 / frames as f64;
            times.push(r.render_timed(t)?.1.render);
        }
        render.push(timing.render);
        readback.push(timing.readback);
        finish.push(timing.finish);
    }
    let median = |v: &mut Vec<Duration>| {
        v.sort();
        v[v.len() / 2].as_secs_f64() * 1e3
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    outln!(
        "adapter: {}, antialias {antialias:?} ({} samples), {}x{} frame, {cores} cores",
        pathreel::render::gpu::describe(renderer.adapter_info()),
        renderer.sample_count(),
        options.width,
        options.height
    );
    outln!("median of {frames} frames (ms):");
    let render_ms = median(&mut render);
    outln!("  render    {render_ms:7.2}");
    if let Some((_, _, times)) = &mut article_renderer {
        let article_ms = median(times);
        outln!(
            "  render    {article_ms:7.2}  the article's frame, interleaved: this one is {:.2}× it",
            render_ms / article_ms
        );
    }
    outln!("  readback  {:7.2}", median(&mut readback));
    outln!("  fxaa+text {:7.2}", median(&mut finish));
    outln!("  png       {:7.2}", median(&mut encode));
    outln!(
        "  frame     {:7.2}  (sequential sum; the clip overlaps encoding with rendering)",
        median(&mut total)
    );
    outln!(
        "  yuv420    {:7.2}  (the MP4's frame conversion, in its writer thread)",
        median(&mut yuv)
    );
    if let Some(scratch) = &mut scratch {
        outln!(
            "  render    {:7.2}  without the backdrop (each frame draws the map's world)",
            median(&mut scratch.1)
        );
    }
    drop(renderer);
    if frames_only {
        return Ok(());
    }
    let scratch_dir = tempfile::Builder::new()
        .prefix("pathreel-bench-")
        .tempdir()?;
    let dir = scratch_dir.path().join("clip");
    // The whole clip as `render` makes it: without the MP4, then with it.
    let mut without_mp4 = None;
    for mp4 in [Mp4::Off, Mp4::On] {
        let clip = ClipOptions {
            out_dir: dir.clone(),
            mp4,
            ..Default::default()
        };
        let cpu_before = cpu_seconds();
        let summary = pathreel::video::render_clip(&comparison, options.clone(), &clip, |_, _| {});
        let cpu = cpu_before.zip(cpu_seconds()).map(|(a, b)| b - a);
        let mp4_quality = match &summary {
            Ok(summary) => summary.mp4.as_deref().map(|mp4| mp4_quality(&dir, mp4)),
            Err(_) => None,
        };
        let _ = std::fs::remove_dir_all(&dir);
        let summary = summary?;
        let (playing, holding) = clip.frame_counts(duration);
        let plays_s = (playing + holding) as f64 / clip.fps;
        let what = if mp4 == Mp4::Off {
            "PNG + GIF"
        } else {
            "PNG + GIF + MP4"
        };
        out!(
            "whole clip, {what}: {} frames in {:.2} s = {:.1} ms/frame; the clip plays {:.2} s ({:.2}x real time)",
            summary.frames,
            summary.seconds,
            summary.seconds * 1e3 / summary.frames as f64,
            plays_s,
            plays_s / summary.seconds
        );
        match without_mp4 {
            Some(off) => out!(
                "; the MP4 adds {:.0} %",
                (summary.seconds / off - 1.0) * 100.0
            ),
            None => without_mp4 = Some(summary.seconds),
        }
        match cpu {
            Some(cpu) => outln!(
                "; cores busy {:.2} of {cores} (CPU {:.2} s)",
                cpu / summary.seconds,
                cpu
            ),
            None => outln!(""),
        }
        if let Some(quality) = mp4_quality {
            outln!("{}", quality?);
        }
    }
    Ok(())
}

/// The MP4 against the GIF beside it and against its PNG frames: sizes, and the PSNR of a frame
/// (the 200th, or the last of a shorter clip) decoded, beside what 4:2:0 alone leaves of it.
fn mp4_quality(dir: &std::path::Path, mp4: &std::path::Path) -> Result<String> {
    let size = |path: &std::path::Path| std::fs::metadata(path).map(|m| m.len() as f64 / 1e6);
    let (mp4_mb, gif_mb) = (size(mp4)?, size(&dir.join("comparison.gif"))?);
    let frames = std::fs::read_dir(dir.join("frames"))?.count();
    let k = 200.min(frames.saturating_sub(1));
    let png = image::open(dir.join("frames").join(pathreel::video::frame_name(k)))?.to_rgba8();
    let rendered = pathreel::render::Frame {
        width: png.width(),
        height: png.height(),
        rgba: png.into_raw(),
    };
    let mut shown = None;
    let info = pathreel::video::decode_mp4(mp4, |i, frame| {
        if i == k {
            shown = Some(pathreel::video::psnr(&rendered, frame));
        }
        Ok(())
    })?;
    let ceiling = pathreel::video::chroma_ceiling_psnr(&rendered)?;
    Ok(format!(
        "  MP4 (H.264 at QP {}): {mp4_mb:.2} MB against the GIF's {gif_mb:.2} MB ({:.2}×); {} frames \
         for {frames} PNGs, {:.2} s; frame {k} at {:.2} dB PSNR, its 4:2:0 ceiling {ceiling:.2} dB",
        pathreel::video::MP4_QP,
        mp4_mb / gif_mb,
        info.frames,
        info.duration_s,
        shown.unwrap_or(f64::NAN),
    ))
}

/// A world's cost at scale: physics steps a second on one core and the frame's render time.
#[derive(serde::Serialize)]
struct WorldCost {
    world: String,
    cells: usize,
    wall_boxes: usize,
    physics_steps_per_s: f64,
    frame_ms: f64,
}

/// `bench plan`: A* against the `pathfinding` crate on a seeded 2048² random map and on our
/// ROS warehouse map (with the clearance costs a file map plans with), then the article's world
/// against the warehouse's in physics steps a second and frame time.
pub(super) fn bench_plan(repeat: usize, json: bool) -> Result<()> {
    // A scratch folder of its own, removed however the bench ends.
    let dir = tempfile::Builder::new()
        .prefix("pathreel-bench-")
        .tempdir()?;
    let warehouse = warehouse_scenario(dir.path())?;
    bench_plan_on(&warehouse, repeat, json)
}

fn bench_plan_on(warehouse: &Scenario, repeat: usize, json: bool) -> Result<()> {
    if !json {
        outln!("A*: pathreel against the `pathfinding` crate's astar, same grid, same costs");
        outln!("(best of {repeat} runs each, interleaved; 1 core)");
    }
    let mut timings: Vec<PlanTiming> = Vec::new();
    let random = random_grid(2048, 0.2, 1);
    let random_costs = Costmap::new(&random, 1.0, &Clearance::NONE);
    let cut = warehouse.planner.cut_corners;
    timings.extend(time_plan(
        &format!(
            "random 2048 × 2048, {:.1} % walls (seed 1)",
            wall_share(&random) * 100.0
        ),
        &random_costs,
        random.start,
        random.goal,
        cut,
        repeat,
    ));
    let (grid, cell_size_m) = pathreel::plan::load_map(&warehouse.map, &warehouse.base_dir)?;
    let (clearance, _) = Clearance::of(&warehouse.planner, true);
    let costs = Costmap::new(&grid, cell_size_m, &clearance);
    timings.extend(time_plan(
        &format!(
            "ROS warehouse {} × {} at {cell_size_m} m, clearance costs",
            grid.cols(),
            grid.rows(),
        ),
        &costs,
        grid.start,
        grid.goal,
        cut,
        repeat,
    ));
    let mut planners = Vec::new();
    for (name, scenario) in [
        ("article", Scenario::article()?),
        ("warehouse", warehouse.clone()),
    ] {
        planners.push((
            name,
            pathreel::plan::bench::compare_planners(&scenario, repeat)?,
        ));
    }
    if !json {
        outln!(
            "NavFn beside A* (best of {repeat} runs each; 1 core; clearance to wall cells' centres):"
        );
        for (name, rows) in &planners {
            for row in rows {
                outln!(
                    "  {name:<10} {:<6} {:>8.1} ms  length {:>7.2} m  clearance {:.2} m",
                    row.planner,
                    row.ms,
                    row.length_m,
                    row.clearance_m
                );
            }
        }
        for t in &timings {
            outln!("{}", t.map);
            outln!(
                "  cells {}, path {} cells, cost {:.4}, expanded {}",
                t.cells,
                t.path_cells,
                t.cost,
                t.expanded
            );
            match (t.reference_ms, t.ratio, t.same_cost) {
                (Some(r), Some(ratio), Some(same)) => outln!(
                    "  pathreel {:.1} ms, pathfinding {:.1} ms: {ratio:.2}× ; same cost: {}",
                    t.pathreel_ms,
                    r,
                    if same { "yes" } else { "NO" }
                ),
                _ => outln!(
                    "  pathreel {:.1} ms; no reference: built without the `reference-planner` feature",
                    t.pathreel_ms
                ),
            }
        }
        outln!("");
        outln!("the article's world against the warehouse's (closed loop, the Husky):");
    }
    let article = Scenario::article()?;
    let worlds = [
        world_cost("article", &article, repeat)?,
        world_cost("warehouse", warehouse, repeat)?,
    ];
    let frame_ratio = worlds[1].frame_ms / worlds[0].frame_ms;
    let physics_ratio = worlds[1].physics_steps_per_s / worlds[0].physics_steps_per_s;
    if json {
        let planners: serde_json::Map<String, serde_json::Value> = planners
            .iter()
            .map(|(name, rows)| Ok((name.to_string(), serde_json::to_value(rows)?)))
            .collect::<Result<_>>()?;
        let value = serde_json::json!({
            "maps": timings,
            "planners": planners,
            "worlds": worlds,
            "frame_ratio": frame_ratio,
            "physics_ratio": physics_ratio,
        });
        outln!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    for w in &worlds {
        outln!(
            "  {:<10} {:>9} cells {:>5} wall boxes  {:>8.0} physics steps/s  frame {:.1} ms",
            w.world,
            w.cells,
            w.wall_boxes,
            w.physics_steps_per_s,
            w.frame_ms
        );
    }
    outln!(
        "  warehouse / article: frame time {frame_ratio:.2}×, physics steps/s {physics_ratio:.2}×"
    );
    Ok(())
}

/// Physics steps a second of the closed-loop Husky run (median of `repeat`) and the median
/// render time of 30 frames of the scenario's comparison at its default size.
fn world_cost(name: &str, scenario: &Scenario, repeat: usize) -> Result<WorldCost> {
    use std::time::Instant;
    let plan = Plan::from_scenario(scenario)?;
    let mut rates = Vec::new();
    for _ in 0..repeat.max(1) {
        let (seconds, steps) = timed_closed_run(scenario, &plan)?;
        rates.push(steps as f64 / seconds);
    }
    rates.sort_by(f64::total_cmp);
    let comparison = Comparison::new(run_all(scenario, &scenario.runs)?)?;
    let (width, height) = comparison.default_size(&pathreel::render::Layout::Auto);
    let options = RenderOptions {
        width,
        height,
        ..RenderOptions::for_scenario(scenario)
    };
    let mut renderer = warmed_renderer(&comparison, options)?;
    let duration = comparison.duration_s();
    let mut frames = Vec::new();
    for k in 0..30 {
        let started = Instant::now();
        std::hint::black_box(renderer.render(duration * k as f64 / 30.0)?);
        frames.push(started.elapsed().as_secs_f64() * 1e3);
    }
    frames.sort_by(f64::total_cmp);
    Ok(WorldCost {
        world: name.to_string(),
        cells: plan.grid.rows() * plan.grid.cols(),
        wall_boxes: pathreel::sim::wall_boxes(&plan, scenario).len(),
        physics_steps_per_s: rates[rates.len() / 2],
        frame_ms: frames[frames.len() / 2],
    })
}

/// The compiled-in warehouse, written where its scenario finds its map, and loaded.
fn warehouse_scenario(dir: &std::path::Path) -> Result<Scenario> {
    std::fs::create_dir_all(dir.join("scenarios"))?;
    std::fs::create_dir_all(dir.join("maps"))?;
    std::fs::write(dir.join("maps/warehouse.yaml"), WAREHOUSE_YAML)?;
    std::fs::write(dir.join("maps/warehouse.pgm"), WAREHOUSE_PGM)?;
    let path = dir.join("scenarios/warehouse.toml");
    std::fs::write(&path, WAREHOUSE_TOML)?;
    Ok(pathreel::run::load_scenario(Some(&path), &[])?)
}

/// CPU seconds this process and its waited-for children have used, where the system
/// says (Linux's /proc/self/stat, in its usual 100 ticks a second); None elsewhere.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name in parentheses: utime, stime, cutime and cstime are
    // the 12th to 15th of them.
    let after = stat.rsplit_once(')')?.1;
    let ticks: Vec<f64> = after
        .split_whitespace()
        .skip(11)
        .take(4)
        .map(|field| field.parse().ok())
        .collect::<Option<_>>()?;
    (ticks.len() == 4).then(|| ticks.iter().sum::<f64>() / 100.0)
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(super) enum BenchTarget {
    /// The Husky closed-loop run, contact counting included.
    Physics,
    /// One comparison frame split into render, readback, labels and PNG encode; then the whole
    /// default clip.
    Render,
    /// A* against the `pathfinding` crate on a 2048² random map and a ROS map; the warehouse
    /// world's physics and frame cost against the article's.
    Plan,
    /// µs per control cycle of every follower on the Husky's closed loop, MPPI with Nav2's
    /// defaults (batch 2000 × 56 steps, eight critics).
    Control,
    /// A 720-ray LiDAR scan, a full AMCL update of 2000 particles × 60 beams (one thread), and
    /// the Husky's closed loop on AMCL against the same run on the truth.
    Sensing,
}
