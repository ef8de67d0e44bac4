//! The HTML report a reader opens first: the clip, the figures, a row per run, the fidelity
//! verdicts, the scenario and where it all came from, and, on request, a sweep and the snapshot
//! images that changed, under the replay player ([`crate::replay::page`]) at its top. One page
//! from a template compiled into the binary; no JavaScript is needed to read it but the
//! player's, nothing is fetched from the network.

use std::path::{Path, PathBuf};

use base64::Engine;
use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::output::{ensure_writable_dir, write_atomic};
use crate::render::{Comparison, Layout, RenderOptions};
use crate::run::{Record, run_all};
use crate::scenario::Scenario;
use crate::video::{ClipOptions, Mp4};

const TEMPLATE: &str = include_str!("../assets/report/report.html");

/// What a report holds beyond the scenario's runs. Every field's default is in its comment.
#[derive(Debug, Clone, Default)]
pub struct ReportOptions {
    /// The folder `index.html` and its files go to. Default `out/report` (set by the caller).
    pub out_dir: PathBuf,
    /// Inline every image and the clip as data URIs, so the one file works alone. Default off.
    pub self_contained: bool,
    /// A sweep document (`sweep --json` or `merge`) to add. Default none.
    pub sweep: Option<PathBuf>,
    /// A folder of snapshot goldens to search for failed comparisons (`*-actual.png` and
    /// `*-diff.png` beside a golden). Default none.
    pub snapshots: Option<PathBuf>,
    /// Whether to make an MP4. Default auto (= on).
    pub mp4: Mp4,
}

/// What a report wrote.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    /// The page written.
    pub index: PathBuf,
    /// Its size (bytes).
    pub bytes: usize,
    /// How many runs it shows.
    pub runs: usize,
}

#[derive(Serialize)]
struct RunRow {
    label: String,
    colour: String,
    robot: String,
    follower: String,
    mode: String,
    sensing: String,
    reached: bool,
    believed: bool,
    time: String,
    goal_error: String,
    max_deviation: String,
    contact_steps: usize,
    contact_s: String,
}

impl RunRow {
    fn of(record: &Record) -> Self {
        let m = &record.trace.metrics;
        let [r, g, b] = record.colour;
        RunRow {
            label: record.label().to_string(),
            colour: format!("#{r:02x}{g:02x}{b:02x}"),
            robot: record.spec.robot.as_str().into(),
            follower: match record.spec.mode {
                crate::scenario::Mode::Open => "—".into(),
                _ => record.trace.controller.clone(),
            },
            mode: record.spec.mode.as_str().into(),
            sensing: record.trace.sensing.clone(),
            reached: m.reached,
            believed: !m.reached && m.believed_reached == Some(true),
            time: format!("{:.2}", m.time_s),
            goal_error: format!("{:.3}", m.goal_error_m),
            max_deviation: format!("{:.3}", m.max_deviation_m),
            contact_steps: m.wall_contact_steps,
            contact_s: format!("{:.2}", m.wall_contact_s),
        }
    }
}

#[derive(Serialize)]
struct FigureEntry {
    src: String,
    caption: String,
}

#[derive(Serialize)]
struct SnapshotEntry {
    name: String,
    difference: String,
    expected: String,
    actual: String,
    diff: String,
}

/// Where the page's files go, and how it refers to them: by relative name, or inline.
struct Assets<'a> {
    dir: &'a Path,
    inline: bool,
}

impl Assets<'_> {
    /// Writes `bytes` as `name` (unless inlined) and returns how the page refers to it.
    fn put(&self, name: &str, bytes: &[u8], mime: &str) -> Result<String> {
        if self.inline {
            let data = base64::engine::general_purpose::STANDARD.encode(bytes);
            return Ok(format!("data:{mime};base64,{data}"));
        }
        let path = self.dir.join(name);
        if let Some(parent) = path.parent() {
            ensure_writable_dir(parent)?;
        }
        write_atomic(&path, bytes)?;
        Ok(name.to_string())
    }
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Simulates the scenario's runs, renders their clip and figures, and writes `index.html`.
pub fn write(scenario: &Scenario, options: &ReportOptions) -> Result<ReportSummary> {
    let dir = &options.out_dir;
    crate::output::check_writable_target(dir)?;
    let records = run_all(scenario, &scenario.runs)?;
    let runs: Vec<RunRow> = records.iter().map(RunRow::of).collect();
    let map = records.first().map(|r| r.plan.grid.clone());
    let comparison = Comparison::new(records)?;
    let (width, height) = comparison.default_size(&Layout::Auto);
    // The clip goes to a working folder; the page refers to it or inlines it.
    ensure_writable_dir(dir)?;
    let work = dir.join(".clip");
    let clip = ClipOptions {
        out_dir: work.clone(),
        png_frames: false,
        mp4: options.mp4,
        ..Default::default()
    };
    let render = RenderOptions {
        width,
        height,
        ..RenderOptions::for_scenario(scenario)
    };
    let summary = crate::video::render_clip(&comparison, render.clone(), &clip, |_, _| {})?;
    let assets = Assets {
        dir,
        inline: options.self_contained,
    };
    let video = match &summary.mp4 {
        Some(path) => Some(assets.put("comparison.mp4", &read(path)?, "video/mp4")?),
        None => None,
    };
    // Inlined beside a video, the GIF would only double the file: it stays a link then.
    let gif = if options.self_contained && video.is_some() {
        String::new()
    } else {
        assets.put(
            "comparison.gif",
            &read(&work.join("comparison.gif"))?,
            "image/gif",
        )?
    };
    let mut renderer = crate::render::ComparisonRenderer::new(&comparison, render)?;
    let poster = renderer.render(comparison.duration_s() * 0.5)?;
    let poster = assets.put(
        "poster.png",
        &crate::video::encode_png(&poster)?,
        "image/png",
    )?;
    drop(renderer);
    let _ = std::fs::remove_dir_all(&work);
    let run_count = comparison.runs.len();
    // The replay player at the top: a page of its own beside index.html, or inlined.
    let scene = crate::replay::Scene::from_comparison(comparison, crate::replay::DEFAULT_FPS)?;
    let page_options = crate::replay::page::PageOptions {
        video: None,
        max_bytes: (scenario.replay.max_mb * 1e6) as u64,
    };
    let (replay_page, _) = crate::replay::page::html(&scene, &page_options)?;
    let (replay_src, replay_doc) = if options.self_contained {
        (String::new(), replay_page)
    } else {
        write_atomic(&dir.join("replay.html"), replay_page.as_bytes())?;
        ("replay.html".to_string(), String::new())
    };

    // Figures.
    let figure_dir = dir.join(".figures");
    let mut figures = Vec::new();
    let captions = [
        (
            "trajectories.png",
            "Trajectories on the map, the planned path orange",
        ),
        (
            "heading_first_corner.png",
            "Heading through the first corner",
        ),
        ("deviation.png", "Distance to the planned path over time"),
        (
            "estimate_error.png",
            "Estimate error: believed against true position",
        ),
    ];
    let written = crate::figures::write_all(scenario, &figure_dir)?;
    for (name, caption) in captions {
        let path = figure_dir.join(name);
        if written.contains(&path) {
            figures.push(FigureEntry {
                src: assets.put(&format!("figures/{name}"), &read(&path)?, "image/png")?,
                caption: caption.into(),
            });
        }
    }
    if !options.self_contained {
        let metrics = read(&figure_dir.join("metrics.json"))?;
        write_atomic(&dir.join("metrics.json"), &metrics)?;
    }
    let _ = std::fs::remove_dir_all(&figure_dir);

    let verdicts = if crate::experiments::has_own_runs(scenario) {
        Vec::new()
    } else {
        crate::experiments::article_report(scenario)?.fidelity
    };
    let sweep = options
        .sweep
        .as_deref()
        .map(|path| sweep_section(path, &assets))
        .transpose()?;
    let snapshots = match &options.snapshots {
        Some(folder) => snapshot_section(folder, &assets)?,
        None => Vec::new(),
    };

    let toml = scenario.to_toml();
    let digest: String = Sha256::digest(toml.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let date = time::OffsetDateTime::now_utc()
        .format(&time::format_description::well_known::Rfc3339)
        .unwrap_or_default();
    let title = match &scenario.source {
        Some(path) => format!("pathreel: {}", path.display()),
        None => "pathreel: the article's experiment".to_string(),
    };
    let map_size = map.map_or(String::new(), |g| format!("{} × {}", g.cols(), g.rows()));
    let mut env = minijinja::Environment::new();
    env.add_template("report.html", TEMPLATE)
        .map_err(|e| Error::Render(format!("the report template: {e}")))?;
    let page = env
        .get_template("report.html")
        .and_then(|t| {
            t.render(minijinja::context! {
                title, map_size, runs, verdicts, figures, sweep, snapshots, video, gif, poster,
                replay_src, replay_doc,
                clip_width => width, clip_height => height,
                scenario_toml => toml, version => env!("CARGO_PKG_VERSION"),
                adapter => summary.adapter, date, digest,
            })
        })
        .map_err(|e| Error::Render(format!("the report template: {e}")))?;
    let index = dir.join("index.html");
    write_atomic(&index, page.as_bytes())?;
    Ok(ReportSummary {
        index,
        bytes: page.len(),
        runs: run_count,
    })
}

#[derive(Serialize)]
struct SweepSection {
    keys: String,
    plot: String,
    rows: Vec<serde_json::Value>,
}

fn sweep_section(path: &Path, assets: &Assets<'_>) -> Result<SweepSection> {
    let doc = crate::sweep::SweepDoc::read(path)?;
    let plot = assets.put("sweep.png", &crate::figures::sweep_plot(&doc)?, "image/png")?;
    let keys = doc.sweep.spec.keys();
    let rows = doc
        .rows
        .iter()
        .map(|r| {
            let m = &r.metrics;
            serde_json::json!({
                "index": r.row.index,
                "values": r.row.values.join(", "),
                "robot": r.row.robot.as_str(),
                "mode": r.row.mode.as_str(),
                "reached": m.reached,
                "time": format!("{:.2}", m.time_s),
                "goal_error": format!("{:.3}", m.goal_error_m),
                "max_deviation": format!("{:.3}", m.max_deviation_m),
                "contact_s": format!("{:.2}", m.wall_contact_s),
            })
        })
        .collect();
    Ok(SweepSection {
        keys: keys.join(", "),
        plot,
        rows,
    })
}

/// Every `NAME-actual.png` below `folder` whose golden `NAME.png` is beside it: the golden, the
/// actual image, the difference map, and the FLIP figures, measured again.
fn snapshot_section(folder: &Path, assets: &Assets<'_>) -> Result<Vec<SnapshotEntry>> {
    let mut found = Vec::new();
    let mut stack = vec![folder.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries = std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))?;
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.to_string_lossy().ends_with("-actual.png") {
                found.push(path);
            }
        }
    }
    found.sort();
    let mut entries = Vec::new();
    for (n, actual) in found.into_iter().enumerate() {
        let name = actual.to_string_lossy().replace("-actual.png", ".png");
        let golden = PathBuf::from(&name);
        let diff = PathBuf::from(name.replace(".png", "-diff.png"));
        if !golden.is_file() {
            continue;
        }
        let tolerance = crate::snapshot::Tolerance::default();
        let difference = crate::snapshot::compare(
            &crate::snapshot::Image::read(&golden)?,
            &crate::snapshot::Image::read(&actual)?,
            &tolerance,
        )?;
        let shown = |path: &Path, which: &str| -> Result<String> {
            assets.put(
                &format!("snapshots/{n}-{which}.png"),
                &read(path)?,
                "image/png",
            )
        };
        entries.push(SnapshotEntry {
            name: golden
                .strip_prefix(folder)
                .unwrap_or(&golden)
                .display()
                .to_string(),
            difference: difference.to_string(),
            expected: shown(&golden, "expected")?,
            actual: shown(&actual, "actual")?,
            diff: if diff.is_file() {
                shown(&diff, "diff")?
            } else {
                shown(&actual, "actual")?
            },
        });
    }
    Ok(entries)
}
