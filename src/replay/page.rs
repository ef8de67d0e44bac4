//! The replay page: one self-contained HTML file (its code, the scene as an embedded glTF
//! binary, each run's figures on the scene's time base, the map as a PNG; optionally the clip's
//! MP4) that plays every run in 3D, on the map and in the plots, from one slider; it works opened
//! from disk, with no network and no server.
//!
//! The page's code (WebGL2 and plain JavaScript, no library) is in `page/`, built into the
//! binary; this module writes the data it reads.

use std::path::{Path, PathBuf};

use base64::Engine;
use serde_json::{Value, json};

use super::Scene;
use crate::error::{Error, Result};
use crate::plan::Cell;
use crate::render::plot::heading_error_deg;

const TEMPLATE: &str = include_str!("page/replay.html");
const STYLE: &str = include_str!("page/replay.css");
const SCRIPT: &str = include_str!("page/replay.js");

/// What the page carries beside the scene.
#[derive(Debug, Clone, Default)]
pub struct PageOptions {
    /// The clip's MP4 to put beside the 3D view, kept in step with the slider, and the sim
    /// seconds one second of it shows.
    pub video: Option<(PathBuf, f64)>,
    /// The most the page may weigh (bytes).
    pub max_bytes: u64,
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    /// The whole page.
    pub bytes: u64,
    /// Of which the embedded glTF scene (its base64).
    pub scene_bytes: u64,
    /// Of which the MP4 (its base64), where it has one.
    pub video_bytes: u64,
}

fn base64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn floats(values: impl Iterator<Item = f64>) -> String {
    let v: Vec<f32> = values.map(|v| v as f32).collect();
    base64(bytemuck::cast_slice(&v))
}

/// The map as a PNG, one pixel a cell, row 0 at the top: walls dark, mud brown, free light,
/// what the map file left unknown mid grey (as RViz draws it).
fn map_png(scene: &Scene) -> Result<Vec<u8>> {
    let grid = &scene.comparison.plan.grid;
    let mut rgb = Vec::with_capacity(grid.cells().len() * 3);
    for (i, cell) in grid.cells().iter().enumerate() {
        let at = (i / grid.cols(), i % grid.cols());
        rgb.extend(match cell {
            _ if grid.is_unknown(at) => [190, 190, 194],
            Cell::Wall => [96, 96, 102],
            Cell::Mud => [205, 170, 125],
            Cell::Free => [246, 246, 240],
        });
    }
    crate::output::encode_png(
        grid.cols() as u32,
        grid.rows() as u32,
        &rgb,
        image::ExtendedColorType::Rgb8,
    )
}

/// The data the page reads: the scene, the map and each run's figures at each key time.
fn data(scene: &Scene, glb: &[u8], video: Option<(&[u8], f64)>) -> Result<Value> {
    let plan = &scene.comparison.plan;
    let times = &scene.times;
    let mut runs = Vec::new();
    for compared in &scene.comparison.runs {
        let record = &compared.record;
        let trace = &record.trace;
        let end = trace.samples.last().map_or(0.0, |s| s.t_s);
        let poses: Vec<_> = times.iter().map(|&t| trace.pose_at(t)).collect();
        let samples: Vec<_> = times.iter().map(|&t| trace.sample_at(t)).collect();
        let speeds = (0..poses.len()).map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(poses.len() - 1));
            let dt = times[b] - times[a];
            if dt > 0.0 && times[k] < end {
                (poses[b].x - poses[a].x).hypot(poses[b].y - poses[a].y) / dt
            } else {
                0.0
            }
        });
        let waypoints = &record.plan.waypoints;
        let estimated = trace.samples.iter().any(|s| s.estimate.is_some());
        let [r, g, b] = record.colour;
        let mut run = json!({
            "label": record.label(),
            "scale": scene.comparison.robot_scale(),
            "colour": format!("#{r:02x}{g:02x}{b:02x}"),
            "robot": trace.robot,
            "mode": trace.mode,
            "follower": trace.controller,
            "sensing": trace.sensing,
            "end_s": end,
            "reached": trace.metrics.reached,
            "path": waypoints,
            "x": floats(poses.iter().map(|p| p.x)),
            "y": floats(poses.iter().map(|p| p.y)),
            "yaw": floats(poses.iter().map(|p| p.yaw)),
            "distance": floats(poses.iter().map(|p| record.plan.deviation(p.position()))),
            "heading": floats(poses.iter().map(|p| heading_error_deg(waypoints, p.position(), p.yaw))),
            "speed": floats(speeds),
            "contact": floats(samples.iter().map(|s| s.contact_s)),
            "recoveries": trace.navigation.recoveries.iter().map(|e| json!([e.t_s, e.kind])).collect::<Vec<_>>(),
        });
        if estimated {
            run["localisation"] = floats(samples.iter().map(|s| {
                s.estimate
                    .map_or(0.0, |e| (e.x - s.pose.x).hypot(e.y - s.pose.y))
            }))
            .into();
        }
        runs.push(run);
    }
    let [x0, y0, x1, y1] = plan.bounds_m();
    Ok(json!({
        "version": env!("CARGO_PKG_VERSION"),
        "fps": scene.fps,
        "keys": times.len(),
        "duration_s": times.last().copied().unwrap_or(0.0),
        "map": {
            "bounds": [x0, y0, x1, y1],
            // What the map view and the top view frame: the clip's map panel's region.
            "region": scene.comparison.map_region_m(),
            "cell_m": plan.cell_size_m,
            "png": base64(&map_png(scene)?),
            "start": plan.waypoints.first(),
            "goal": plan.goal(),
        },
        "runs": runs,
        "glb": base64(glb),
        "video": video.map(|(mp4, speed)| json!({ "mp4": base64(mp4), "sim_s_per_s": speed })),
    }))
}

/// The page's HTML, and how much of it the scene and the MP4 take.
pub fn html(scene: &Scene, options: &PageOptions) -> Result<(String, Written)> {
    let (glb, _) = super::gltf::glb(scene)?;
    let video = match &options.video {
        Some((path, speed)) => Some((std::fs::read(path).map_err(|e| Error::io(path, e))?, *speed)),
        None => None,
    };
    let data = data(scene, &glb, video.as_ref().map(|(b, s)| (b.as_slice(), *s)))?;
    // JSON in a script element: no `<` may close it early.
    let json = serde_json::to_string(&data)
        .map_err(|e| Error::Export(format!("replay data: {e}")))?
        .replace('<', "\\u003c");
    let title = scene
        .records()
        .map(|r| r.label().to_string())
        .collect::<Vec<_>>()
        .join(" · ");
    let page = TEMPLATE
        .replace("{{title}}", &html_escape(&title))
        .replace("/*{{style}}*/", STYLE)
        .replace("{{data}}", &json)
        .replace("/*{{script}}*/", SCRIPT);
    let written = Written {
        bytes: page.len() as u64,
        scene_bytes: glb.len().div_ceil(3) as u64 * 4,
        video_bytes: video.map_or(0, |(b, _)| b.len().div_ceil(3) as u64 * 4),
    };
    if written.bytes > options.max_bytes {
        return Err(Error::Usage(format!(
            "the replay would weigh {:.1} MB (the scene {:.1} MB{}), over replay.max_mb = {:.1}: \
             raise it (--set replay.max_mb={:.0}) or replay fewer runs",
            written.bytes as f64 / 1e6,
            written.scene_bytes as f64 / 1e6,
            if written.video_bytes > 0 {
                format!(", the MP4 {:.1} MB", written.video_bytes as f64 / 1e6)
            } else {
                String::new()
            },
            options.max_bytes as f64 / 1e6,
            (written.bytes as f64 / 1e6).ceil()
        )));
    }
    Ok((page, written))
}

fn html_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes the page to `path` (replaced whole; never half-written; nothing written past the
/// cap).
pub fn write(scene: &Scene, path: &Path, options: &PageOptions) -> Result<Written> {
    let (page, written) = html(scene, options)?;
    crate::output::write_atomic(path, page.as_bytes())?;
    Ok(written)
}
