//! `pathreel render` and `pathreel frame`: the comparison clip, or one frame of it, and the view
//! options both take.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::*;

/// What the frame looks like.
#[derive(Args, Clone)]
pub(super) struct ViewArgs {
    /// Frame width (pixels). Default: 480 per panel of the widest row (1440 for the default
    /// three panels, 960 for one run, 1440 × 960 for four or five runs, 1920 × 960 for six).
    #[arg(long)]
    width: Option<u32>,
    /// Frame height (pixels). Default: 480 per row of panels.
    #[arg(long)]
    height: Option<u32>,
    /// Panels: auto (by the number of chase panels: 1 → chase,map; 2 → chase,map,chase; 3 →
    /// chase,map/chase,chase; 4 → chase,map,chase/chase,plot,chase; 5 → chase,map,chase/
    /// chase,chase,chase; 6 → chase,chase,map,chase/chase,chase,plot,chase), or rows
    /// separated by '/' of panels separated by ',', each chase (the next chase run), map or
    /// plot (distance to the path over time; plot:heading for the heading error). three, two and map are chase,map,chase,
    /// chase,chase and map.
    #[arg(long, default_value = "auto", value_parser = Layout::parse)]
    layout: Layout,
    /// software (lavapipe/llvmpipe, the default), gpu, or auto.
    #[arg(long, value_enum, default_value = "software")]
    adapter: AdapterArg,
    /// Edge smoothing: fxaa (fast), msaa (4× multisampling, best edges, slower), off.
    #[arg(long, value_enum, default_value = "fxaa")]
    antialias: AntialiasArg,
    /// Labels of the runs that get chase panels, in panel order (1 to 6), e.g.
    /// --chase "open loop,closed loop". Default: every run of [[runs]] when there are at most
    /// 6. Every run (up to 16) is drawn on the map either way.
    #[arg(long, value_delimiter = ',', conflicts_with_all = ["left", "right"])]
    chase: Option<Vec<String>>,
    /// Shorthand for two chase panels: the left one's run (default: the first of [[runs]]).
    #[arg(long)]
    left: Option<String>,
    /// Shorthand for two chase panels: the right one's run (default: the second of [[runs]]).
    #[arg(long)]
    right: Option<String>,
    /// Draw rows of a sweep from the traces it wrote (`sweep --traces DIR`) instead of the
    /// scenario's [[runs]], without simulating; give the sweep's --scenario and --set.
    #[arg(long, value_name = "DIR", requires = "rows")]
    from_traces: Option<PathBuf>,
    /// The sweep rows to draw with --from-traces, e.g. 3,7.
    #[arg(long, value_delimiter = ',', requires = "from_traces")]
    rows: Option<Vec<usize>>,
}

impl ViewArgs {
    /// The render options for `comparison` of `scenario`: the frame size follows the layout
    /// unless given; the scenario's `[render]` says the rest.
    fn options(&self, scenario: &Scenario, comparison: &Comparison) -> RenderOptions {
        let (width, height) = comparison.size_for(&self.layout, self.width, self.height);
        RenderOptions {
            width,
            height,
            layout: self.layout.clone(),
            adapter: self.adapter.into(),
            antialias: self.antialias.into(),
            ..RenderOptions::for_scenario(scenario)
        }
    }

    fn comparison(&self, scenario: &Scenario) -> pathreel::Result<Comparison> {
        if let (Some(dir), Some(rows)) = (&self.from_traces, &self.rows) {
            return Comparison::new(pathreel::sweep::load_traced_rows(dir, scenario, rows)?);
        }
        let (specs, chase) = self.runs(scenario)?;
        Comparison::with_chase(run_all(scenario, &specs)?, chase)
    }

    /// The runs to simulate, those with chase panels first, and how many have one.
    fn runs(&self, scenario: &Scenario) -> pathreel::Result<(Vec<RunSpec>, usize)> {
        let max = pathreel::render::MAX_CHASE_PANELS;
        let labels: Vec<(&str, &str)> = match (&self.chase, &self.left, &self.right) {
            (Some(labels), _, _) => labels.iter().map(|l| ("--chase", l.as_str())).collect(),
            (None, None, None) => {
                if scenario.runs.len() > max {
                    return Err(pathreel::Error::Usage(format!(
                        "the scenario has {} runs: pick at most {max} for chase panels with \
                         --chase LABEL,LABEL… (labels: {})",
                        scenario.runs.len(),
                        labels_of(scenario)
                    )));
                }
                scenario
                    .runs
                    .iter()
                    .map(|r| ("[[runs]]", r.label.as_str()))
                    .collect()
            }
            (None, left, right) => {
                let nth = |i: usize| scenario.runs.get(i).map_or("", |r| r.label.as_str());
                let left = left.as_deref().unwrap_or(nth(0));
                let right = right.as_deref().unwrap_or(nth(1));
                vec![("--left", left), ("--right", right)]
            }
        };
        if labels.is_empty() || labels.len() > max {
            return Err(pathreel::Error::Usage(format!(
                "{} chase panels asked for: pick 1 to {max}",
                labels.len()
            )));
        }
        let mut chase = Vec::new();
        for (flag, label) in labels {
            let spec = scenario
                .runs
                .iter()
                .find(|r| r.label == label)
                .ok_or_else(|| {
                    pathreel::Error::Usage(format!(
                        "{flag} {label:?}: no run has that label in [[runs]] (labels: {})",
                        labels_of(scenario)
                    ))
                })?;
            chase.push(spec.clone());
        }
        let count = chase.len();
        // Every other run is drawn on the map (and in view of the chase cameras) too.
        let others: Vec<RunSpec> = scenario
            .runs
            .iter()
            .filter(|r| chase.iter().all(|c| c.label != r.label))
            .cloned()
            .collect();
        chase.extend(others);
        Ok((chase, count))
    }
}

pub(super) fn labels_of(scenario: &Scenario) -> String {
    let labels: Vec<&str> = scenario.runs.iter().map(|r| r.label.as_str()).collect();
    labels.join(", ")
}

#[derive(Args)]
pub(super) struct RenderArgs {
    #[command(flatten)]
    view: ViewArgs,
    /// Clip frames per second, in (0, 240].
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    fps: f64,
    /// Sim seconds per clip second, in (0, 1000].
    #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
    speed: f64,
    /// Seconds the last frame is held, 0 to 3600.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    hold: f64,
    /// Refuse a clip of more frames than this (checked, with the bytes it would write against
    /// the disk's free space, before the first frame).
    #[arg(long, default_value_t = pathreel::video::DEFAULT_MAX_FRAMES)]
    max_frames: usize,
    /// Render even when the clip's estimated size is beyond the output disk's free space.
    #[arg(long)]
    ignore_free_space: bool,
    /// Output folder (frames/, comparison.gif, comparison.mp4).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// The numbered PNG frames: png (write them into DIR/frames/) or none (only the clips).
    #[arg(long, value_enum, default_value = "png")]
    frames: FramesArg,
    /// The GIF: on or off.
    #[arg(long, value_enum, default_value = "on")]
    gif: OnOff,
    /// The GIF's highest frame rate, in (0, 240]: it takes every round(fps / gif-fps)-th frame
    /// and the last (all of them where --fps is not above it); the PNG frames and the MP4 keep
    /// every frame.
    #[arg(long, default_value_t = 15.0, allow_negative_numbers = true)]
    gif_fps: f64,
    /// H.264 MP4, encoded in-process while the frames are drawn: auto (= on), on, off.
    #[arg(long, value_enum, default_value = "auto")]
    mp4: Mp4Arg,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub(super) fn exec(scenario: &Scenario, args: &RenderArgs) -> Result<()> {
    let clip = ClipOptions {
        fps: args.fps,
        speed: args.speed,
        hold_s: args.hold,
        out_dir: args.out.clone(),
        mp4: args.mp4.into(),
        gif: args.gif == OnOff::On,
        gif_fps: args.gif_fps,
        png_frames: args.frames == FramesArg::Png,
        max_frames: args.max_frames,
        check_free_space: !args.ignore_free_space,
    };
    clip.validate()?;
    if args.frames == FramesArg::None && args.gif == OnOff::Off && args.mp4 == Mp4Arg::Off {
        return Err(pathreel::Error::Usage(
            "--frames none --gif off --mp4 off would write nothing: keep one of them".into(),
        )
        .into());
    }
    pathreel::output::check_writable_target(&args.out.join("frames"))?;
    let comparison = args.view.comparison(scenario)?;
    let bar = (!args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} rendering [{bar:40}] {pos}/{len} frames, {per_sec}, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar
    });
    let summary = pathreel::video::render_clip(
        &comparison,
        args.view.options(scenario, &comparison),
        &clip,
        |done, total| {
            if let Some(bar) = &bar {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            }
        },
    )?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let mut outputs: Vec<String> = summary
        .frames_dir
        .iter()
        .map(|d| format!("{}/", d.display()))
        .collect();
    outputs.extend(summary.gif.iter().map(|p| p.display().to_string()));
    outputs.extend(summary.mp4.iter().map(|p| p.display().to_string()));
    outln!(
        "rendered {} frames in {:.1} s ({:.1} fps) on {} ({} samples per pixel): {}",
        summary.frames,
        summary.seconds,
        summary.frames as f64 / summary.seconds,
        summary.adapter,
        summary.samples,
        outputs.join(", ")
    );
    Ok(())
}

pub(super) fn frame(
    scenario: &Scenario,
    time: f64,
    out: &std::path::Path,
    view: &ViewArgs,
) -> Result<()> {
    if !(time.is_finite() && time >= 0.0) {
        return Err(pathreel::Error::Usage(format!(
            "--time {time}: must be a number of seconds, 0 or more"
        ))
        .into());
    }
    let is_png = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(pathreel::Error::Usage(format!(
            "--out {}: a frame is written as PNG; give a path ending in .png",
            out.display()
        ))
        .into());
    }
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    pathreel::output::check_writable_target(dir)?;
    let comparison = view.comparison(scenario)?;
    let mut renderer = ComparisonRenderer::new(&comparison, view.options(scenario, &comparison))?;
    let frame = renderer.render(time)?;
    pathreel::output::ensure_writable_dir(dir)?;
    write_atomic(out, &pathreel::video::encode_png(&frame)?)?;
    outln!(
        "{} ({}x{}, t = {time} s)",
        out.display(),
        frame.width,
        frame.height
    );
    Ok(())
}
