//! Command-line interface: thin wrappers over the library.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, CommandFactory, Parser, Subcommand};

use pathreel::output::write_atomic;
use pathreel::render::{
    AdapterChoice, Antialias, Comparison, ComparisonRenderer, Layout, RenderOptions,
};
use pathreel::run::run_all;
use pathreel::video::{ClipOptions, Mp4};
use pathreel::{Mode, Plan, RobotKind, RunSpec, Scenario, Trace};

/// `println!` that ends the program quietly (exit 0) when stdout is closed, as a pipe into
/// `head` does, instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {
        write_out(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` with the same care as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {
        write_out(format_args!($($arg)*))
    };
}

fn write_out(text: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(text).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to standard output: {e}");
        std::process::exit(1);
    }
}

/// A command-line spelling of a library enum: clap's derive stays here, the library's types stay
/// free of the command line.
macro_rules! value_enum {
    ($(#[$meta:meta])* $name:ident => $target:ty { $($(#[$variant_meta:meta])* $variant:ident),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
        enum $name {
            $($(#[$variant_meta])* $variant,)*
        }

        impl From<$name> for $target {
            fn from(value: $name) -> Self {
                match value {
                    $($name::$variant => <$target>::$variant,)*
                }
            }
        }
    };
}

value_enum!(RobotArg => RobotKind {
    /// The exact kinematic model.
    Ideal,
    /// The rapier Husky of the scenario's URDF.
    Husky,
});

value_enum!(ModeArg => Mode {
    /// The plan replayed as timed wheel commands.
    Open,
    /// The follower fed the true pose every control tick.
    Closed,
    /// The follower fed a pose dead-reckoned from its own commands.
    Odometry,
});

mod bench;

value_enum!(AntialiasArg => Antialias {
    /// FXAA on the read-back frame (fast on a CPU adapter).
    Fxaa,
    /// 4× multisampling where supported: the best edges, about twice as slow on lavapipe.
    Msaa,
    /// None.
    Off,
});

value_enum!(AdapterArg => AdapterChoice {
    /// A CPU adapter (Mesa lavapipe through Vulkan, or llvmpipe through GL).
    Software,
    /// A hardware GPU.
    Gpu,
    /// Whatever wgpu prefers (a GPU if there is one).
    Auto,
});

/// Whether the PNG frames are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FramesArg {
    /// Numbered PNG frames in DIR/frames/.
    Png,
    /// No frames on disk: only the GIF and MP4.
    None,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum OnOff {
    On,
    Off,
}

value_enum!(Mp4Arg => Mp4 {
    /// When ffmpeg is on the PATH.
    Auto,
    /// Always; fail without ffmpeg.
    On,
    /// Never.
    Off,
});

const EXIT_CODES: &str = "Exit codes: 0 done; 1 failed while working (I/O, full disk, graphics \
adapter, simulation); 2 bad input (command line, scenario, URDF, meshes, images to compare).";

/// Plan a path with A*, drive a simulated Husky along it open loop and closed loop, and compare.
#[derive(Parser)]
#[command(name = "pathreel", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(subcommand)]
    command: Command,
}

/// Which scenario to use; every command takes these.
#[derive(Args)]
struct ScenarioArgs {
    /// Scenario TOML read on top of the embedded default (keys it leaves out keep their default).
    #[arg(long, global = true, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override one scenario key, e.g. --set control.k_omega=5.0 (repeatable). It applies to every
    /// run, except where a run's own `set` in [[runs]] names the same key: the run's wins (a
    /// warning says so).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl ScenarioArgs {
    fn load(&self) -> pathreel::Result<Scenario> {
        let scenario = pathreel::run::load_scenario(self.scenario.as_deref(), &self.overrides)?;
        for warning in pathreel::run::shadowed_overrides(&scenario, &self.overrides) {
            eprintln!("warning: {warning}");
        }
        Ok(scenario)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Plan the path with A* and print cells, cost, expansions and waypoints.
    Plan {
        /// Print JSON: cells, cost, expanded, path ([row, col]), waypoints ([x, y] m).
        #[arg(long)]
        json: bool,
        /// Instead: check A* against a MovingAI benchmark's problems. Plans each line of the
        /// `.scen` on the map it names (beside the file) with the scenario's
        /// `planner.cut_corners` and no clearance, and compares the costs with the published
        /// optimal lengths; exit 1 when any differs by more than 1e-4.
        #[arg(long, value_name = "FILE.scen")]
        scen: Option<PathBuf>,
    },
    /// Drive one robot along the plan and print the run's metrics.
    Run(RunArgs),
    /// Print the effective scenario (defaults, file and --set overrides applied) as TOML.
    Scenario,
    /// Run the whole article (Husky and ideal robot, open, closed, odometry, both parameter
    /// experiments, the followers on the article map and the narrow gap) and print one table, the
    /// straight-line check and the fidelity verdicts. With a scenario that has [[runs]] of its
    /// own: the table of those runs.
    Experiments {
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Render the side-by-side comparison clip: PNG frames, a GIF and (with ffmpeg) an MP4.
    Render(RenderArgs),
    /// Render the comparison frame at one sim time to a PNG.
    Frame {
        /// Sim time (s, 0 or more; past the end shows the end).
        #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
        time: f64,
        /// Output PNG (a .png path).
        #[arg(long, default_value = "out/frame.png")]
        out: PathBuf,
        #[command(flatten)]
        view: ViewArgs,
    },
    /// Write the figures (trajectories, heading at the first corner, deviation) of the article's
    /// runs, or of the scenario's own [[runs]] when it has them, metrics.json (every run by
    /// label) and a
    /// CSV per trace.
    Figures {
        /// Output folder.
        #[arg(long, default_value = "out/figures")]
        out: PathBuf,
    },
    /// Write every run of the scenario's [[runs]] (simulated and logged) to one MCAP file for
    /// Foxglove or `ros2 bag play`: /map (OccupancyGrid, latched), /plan (Path), per run
    /// /runs/LABEL/odom (Odometry at every sample) and /runs/LABEL/path (Path), and /tf (map →
    /// LABEL/base_link). Prints the message count of each topic.
    Export {
        /// The MCAP file to write (replaced whole; never left half-written).
        #[arg(long, value_name = "FILE.mcap")]
        mcap: PathBuf,
    },
    /// Compare two images with the FLIP perceptual metric; exit code 1 when they differ beyond the
    /// tolerance, with EXPECTED-actual.png and EXPECTED-diff.png written beside EXPECTED.
    Compare {
        /// The reference image.
        expected: PathBuf,
        /// The image to check.
        actual: PathBuf,
        /// Largest mean FLIP error (0–1).
        #[arg(long, default_value_t = 0.005, allow_negative_numbers = true)]
        mean: f32,
        /// Which percentile of per-pixel errors is bounded (0–1).
        #[arg(long, default_value_t = 0.99, allow_negative_numbers = true)]
        percentile: f32,
        /// Largest error at that percentile (0–1).
        #[arg(long, default_value_t = 0.15, allow_negative_numbers = true)]
        percentile_max: f32,
    },
    /// Run a parameter sweep: the product of the --vary lists, robots and modes, one row each,
    /// on every core (results in row order, as a sequential run gives them). --shard K/N runs
    /// only the rows whose index is K − 1 modulo N; `merge` joins the shards.
    Sweep(SweepArgs),
    /// Join sweep shards (their --json documents) into exactly the unsharded result; refuses
    /// shards of different sweeps and missing or repeated rows, naming them.
    Merge {
        /// The shards' JSON files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        #[command(flatten)]
        output: SweepOutput,
    },
    /// Write an HTML report of the scenario's runs: the clip (MP4 with ffmpeg, else GIF), the
    /// figures, a row per run, the fidelity verdicts (for the article), the scenario and its
    /// provenance; optionally a sweep and the snapshot images that changed.
    Report {
        /// Output folder (index.html and its files).
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
        /// Inline every image and the clip, so index.html works moved alone.
        #[arg(long)]
        self_contained: bool,
        /// Add a sweep's table and figure (a `sweep --json` or `merge` document).
        #[arg(long, value_name = "FILE")]
        sweep: Option<PathBuf>,
        /// Show failed snapshot comparisons found below this folder (NAME-actual.png and
        /// NAME-diff.png beside the golden NAME.png), with their FLIP figures.
        #[arg(long, value_name = "DIR")]
        snapshots: Option<PathBuf>,
        /// MP4 via ffmpeg: auto, on, off.
        #[arg(long, value_enum, default_value = "auto")]
        mp4: Mp4Arg,
    },
    /// Print every command's --help as Markdown (docs/cli.md is this, checked by a test).
    #[command(hide = true)]
    HelpMarkdown,
    /// List the graphics adapters and say which one rendering would use.
    Doctor {
        #[arg(long, value_enum, default_value = "software")]
        adapter: AdapterArg,
    },
    /// Measure performance: `physics` times the Husky closed-loop run, `render` a comparison frame
    /// (split into its stages) and the whole default clip, `plan` A* against the `pathfinding`
    /// crate and the warehouse world against the article's.
    Bench {
        #[arg(value_enum)]
        what: BenchTarget,
        /// Timed repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// render: edge smoothing.
        #[arg(long, value_enum, default_value = "fxaa")]
        antialias: AntialiasArg,
        /// render: skip timing the whole clip.
        #[arg(long)]
        frames_only: bool,
        /// plan: print JSON (per map: cells, expanded, pathreel_ms, reference_ms, ratio,
        /// same_cost; per world: physics steps/s and frame ms).
        #[arg(long)]
        json: bool,
    },
}

/// What the frame looks like.
#[derive(Args, Clone)]
struct ViewArgs {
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
    /// The render options for `comparison`: the frame size follows the layout unless given.
    fn options(&self, comparison: &Comparison) -> RenderOptions {
        let (width, height) = comparison.size_for(&self.layout, self.width, self.height);
        RenderOptions {
            width,
            height,
            layout: self.layout.clone(),
            adapter: self.adapter.into(),
            antialias: self.antialias.into(),
            ..Default::default()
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

fn labels_of(scenario: &Scenario) -> String {
    let labels: Vec<&str> = scenario.runs.iter().map(|r| r.label.as_str()).collect();
    labels.join(", ")
}

#[derive(Args)]
struct SweepArgs {
    /// Robots, comma-separated: ideal, husky.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "husky")]
    robot: Vec<RobotArg>,
    /// Modes, comma-separated: open, closed, odometry.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "closed")]
    mode: Vec<ModeArg>,
    /// KEY=VALUES: a scenario key and a comma list (control.k_omega=1,2,5,
    /// control.follower=heading,stanley) or an inclusive range START:STOP:STEP
    /// (control.k_omega=1:5:1). Repeatable: the rows are the product.
    #[arg(long = "vary", value_name = "KEY=VALUES")]
    vary: Vec<String>,
    /// Run only shard K of N (1-based): the rows whose index is K − 1 modulo N.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Refuse a sweep of more rows than this.
    #[arg(long, default_value_t = pathreel::sweep::DEFAULT_MAX_ROWS)]
    max_rows: usize,
    /// Threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Also write each row's trace (row_NNNNN.csv, link poses included) and the sweep's
    /// document here, so a row can be rendered later without simulating again
    /// (`render --from-traces DIR --rows 3,7`).
    #[arg(long, value_name = "DIR")]
    traces: Option<PathBuf>,
    /// With --out: finish the sweep whose rows DIR/rows.jsonl already holds, running only the
    /// rows it lacks (a torn last line is run again); another sweep's file is refused.
    #[arg(long, requires = "out")]
    resume: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    output: SweepOutput,
}

/// Where a sweep's result goes (a table on the terminal when none is given).
#[derive(Args)]
struct SweepOutput {
    /// Print the JSON document: {"sweep": {…what was varied, digest…}, "rows": […]}.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print one CSV row per sweep row.
    #[arg(long)]
    csv: bool,
    /// Write sweep.json, sweep.csv and sweep.png into this folder (for `sweep`: each row is
    /// appended to DIR/rows.jsonl as it finishes, and the three files are written from it).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct RenderArgs {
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
    /// MP4 via ffmpeg (encoded while the frames are drawn): auto (when on the PATH), on, off.
    #[arg(long, value_enum, default_value = "auto")]
    mp4: Mp4Arg,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum BenchTarget {
    /// The Husky closed-loop run, contact counting included.
    Physics,
    /// One comparison frame split into render, readback, labels and PNG encode; then the whole
    /// default clip.
    Render,
    /// A* against the `pathfinding` crate on a 2048² random map and a ROS map; the warehouse
    /// world's physics and frame cost against the article's.
    Plan,
}

#[derive(Args)]
struct RunArgs {
    /// Robot to drive.
    #[arg(long, value_enum, default_value = "husky")]
    robot: RobotArg,
    /// open: replay the plan as timed commands; closed: follower on the true pose; odometry:
    /// follower on a dead-reckoned pose.
    #[arg(long, value_enum, default_value = "closed")]
    mode: ModeArg,
    /// Print the metrics as JSON.
    #[arg(long)]
    json: bool,
    /// Also write every sample of the run to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
}

pub fn main() -> Result<ExitCode> {
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: set before any other thread exists. Silences Mesa's device-select layer, which
        // complains about XDG_RUNTIME_DIR on headless machines and selects nothing we use.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
    let cli = Cli::parse();
    if matches!(
        cli.command,
        Command::Render(_) | Command::Frame { .. } | Command::Report { .. } | Command::Bench { .. }
    ) {
        crate::keep_freed_memory();
    }
    if matches!(cli.command, Command::Sweep(_)) {
        crate::share_one_heap();
    }
    let scenario = cli.scenario.load()?;
    match cli.command {
        Command::Plan {
            json,
            scen: Some(scen),
        } => return check_scen(&scen, scenario.planner.cut_corners, json),
        Command::Plan { json, scen: None } => plan(&scenario, json)?,
        Command::Run(args) => run(&scenario, &args)?,
        Command::Scenario => out!("{}", scenario.to_toml()),
        Command::Experiments { json } => experiments(&scenario, json)?,
        Command::Render(args) => render(&scenario, &args)?,
        Command::Frame { time, out, view } => frame(&scenario, time, &out, &view)?,
        Command::Doctor { adapter } => doctor(adapter.into())?,
        Command::Sweep(args) => sweep(&scenario, &args)?,
        Command::Report {
            out,
            self_contained,
            sweep,
            snapshots,
            mp4,
        } => {
            let options = pathreel::report::ReportOptions {
                out_dir: out,
                self_contained,
                sweep,
                snapshots,
                mp4: mp4.into(),
            };
            let summary = pathreel::report::write(&scenario, &options)?;
            outln!(
                "{} ({} runs, {} KB{})",
                summary.index.display(),
                summary.runs,
                summary.bytes / 1000,
                if self_contained {
                    ", self-contained"
                } else {
                    ""
                }
            );
        }
        Command::Merge { files, output } => merge(&files, &output)?,
        Command::Compare {
            expected,
            actual,
            mean,
            percentile,
            percentile_max,
        } => {
            let tolerance = pathreel::snapshot::Tolerance {
                mean,
                percentile,
                percentile_max,
            };
            return compare(&expected, &actual, &tolerance);
        }
        Command::HelpMarkdown => outln!("{}", help_markdown()),
        Command::Export { mcap } => {
            let records = run_all(&scenario, &scenario.runs)?;
            let counts = pathreel::export::mcap(&records, &mcap)?;
            let total: u64 = counts.values().sum();
            outln!("{}: {total} messages", mcap.display());
            for (topic, n) in counts {
                outln!("  {topic:<40} {n}");
            }
        }
        Command::Figures { out } => {
            for path in pathreel::figures::write_all(&scenario, &out)? {
                outln!("{}", path.display());
            }
        }
        Command::Bench {
            what,
            repeat,
            antialias,
            frames_only,
            json,
        } => match what {
            BenchTarget::Physics => bench::bench_physics(&scenario, repeat.max(1))?,
            BenchTarget::Render => {
                bench::bench_render(&scenario, repeat.max(1), antialias.into(), frames_only)?
            }
            BenchTarget::Plan => bench::bench_plan(repeat.max(1), json)?,
        },
    }
    Ok(ExitCode::SUCCESS)
}

/// The command line's reference: `pathreel --help` and each command's, as clap renders them.
fn help_markdown() -> String {
    let mut top = Cli::command();
    // Built, each command's usage line names it as `pathreel NAME`.
    top.build();
    let mut text = String::from(
        "# Command line\n\nEvery command and option, as `--help` prints them (generated by \
         `pathreel help-markdown`; a test fails when this file differs).\n\n",
    );
    text.push_str(&format!(
        "## pathreel\n\n```text\n{}\n```\n",
        top.render_long_help().to_string().trim_end()
    ));
    for sub in top
        .get_subcommands_mut()
        .filter(|s| !s.is_hide_set() && s.get_name() != "help")
    {
        let name = sub.get_name().to_string();
        let help = sub.render_long_help().to_string();
        text.push_str(&format!(
            "\n## pathreel {name}\n\n```text\n{}\n```\n",
            help.trim_end()
        ));
    }
    text
}

fn check_scen(scen: &std::path::Path, cut_corners: bool, json: bool) -> Result<ExitCode> {
    let check = pathreel::plan::map_file::check_scen(scen, cut_corners)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&check)?);
    } else {
        outln!(
            "{}: {} problems on {}, cut_corners = {cut_corners}",
            scen.display(),
            check.problems,
            check.maps.join(", ")
        );
        outln!(
            "cost equals the published optimal length (within 1e-4): {} of {}; largest \
             difference {:.2e}",
            check.matched,
            check.problems,
            check.worst_difference
        );
        for (map, start, goal, cost, optimal) in check.mismatches.iter().take(10) {
            let cost = cost.map_or("no path".to_string(), |c| format!("{c:.8}"));
            outln!("  differs: {map} {start:?} → {goal:?}: {cost}, published {optimal:.8}");
        }
    }
    Ok(if check.matched == check.problems {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn plan(scenario: &Scenario, json: bool) -> Result<()> {
    let plan = Plan::from_scenario(scenario)?;
    if json {
        let value = serde_json::json!({
            "cells": plan.path.cells.len(),
            "cost": plan.path.cost,
            "expanded": plan.path.expanded,
            "path": plan.path.cells.iter().map(|&(r, c)| [r, c]).collect::<Vec<_>>(),
            "waypoints": plan.waypoints,
            "cell_size_m": plan.cell_size_m,
            "rows": plan.grid.rows(),
            "walls": plan.grid.cells_of(pathreel::plan::Cell::Wall).map(|(r, c)| [r, c]).collect::<Vec<_>>(),
        });
        outln!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    let (start, goal) = (plan.grid.start, plan.grid.goal);
    outln!(
        "A* from (row {}, col {}) to (row {}, col {}), cut_corners = {}",
        start.0,
        start.1,
        goal.0,
        goal.1,
        scenario.planner.cut_corners
    );
    outln!("cells:    {}", plan.path.cells.len());
    outln!("cost:     {:.2}", plan.path.cost);
    outln!("expanded: {}", plan.path.expanded);
    outln!("waypoints ({}):", plan.waypoints.len());
    for [x, y] in &plan.waypoints {
        outln!("  ({x:.2}, {y:.2})");
    }
    Ok(())
}

fn run(scenario: &Scenario, args: &RunArgs) -> Result<()> {
    let spec = RunSpec::new("run", args.robot.into(), args.mode.into(), &[]);
    if spec.robot == RobotKind::Husky && !args.json {
        describe_robot(scenario)?;
    }
    let trace = pathreel::run::execute(&spec, scenario)?.trace;
    if let Some(path) = &args.trace {
        write_atomic(path, trace.to_csv().as_bytes())
            .with_context(|| format!("writing the trace to {}", path.display()))?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&trace.report())?);
    } else {
        print_summary(&trace);
    }
    Ok(())
}

/// Which robot a run loads: its URDF's name and path, and the joints that drive it.
fn describe_robot(scenario: &Scenario) -> Result<()> {
    let model = pathreel::model::RobotModel::for_scenario(scenario)?;
    let wheels = model.drive_wheels_of(&scenario.robot)?;
    let joints = |js: &[usize]| -> String {
        let names: Vec<&str> = js.iter().map(|&j| model.joints[j].name.as_str()).collect();
        names.join(", ")
    };
    outln!(
        "robot `{}` from {}: drive wheels left [{}], right [{}], radius {} m",
        model.name,
        model.source.display(),
        joints(&wheels.left),
        joints(&wheels.right),
        wheels.radius_m
    );
    Ok(())
}

fn print_summary(trace: &Trace) {
    let m = &trace.metrics;
    outln!("{} robot, {} mode", trace.robot, trace.mode.as_str());
    for end in &trace.segment_ends {
        outln!(
            "  segment {:2} {:8} {:6.2} s → t {:6.2} s  ({:6.2}, {:6.2}) yaw {:7.2}°  contacts {}",
            end.index,
            format!("{:?}", end.kind).to_lowercase(),
            end.commanded_s,
            end.t_s,
            end.pose.x,
            end.pose.y,
            end.pose.yaw.to_degrees(),
            end.contact_steps
        );
    }
    outln!("reached:            {}", m.reached);
    outln!(
        "time:               {:.2} s ({} control steps)",
        m.time_s,
        m.control_steps
    );
    outln!("goal error:         {:.3} m", m.goal_error_m);
    outln!("max deviation:      {:.3} m", m.max_deviation_m);
    outln!("wall-contact steps: {}", m.wall_contact_steps);
    outln!("wall contact:       {:.3} s", m.wall_contact_s);
    outln!(
        "final pose:         ({:.3}, {:.3}) yaw {:.2}°",
        m.final_pose.x,
        m.final_pose.y,
        m.final_pose.yaw.to_degrees()
    );
    if let Some(turn) = m.first_turn_deg {
        outln!("first turn:         {turn:.1}°");
    }
    if let (Some(reached), Some(error)) = (m.believed_reached, m.believed_goal_error_m) {
        outln!("believed reached:   {reached} ({error:.3} m from the goal in its own estimate)");
    }
}

fn experiments(scenario: &Scenario, json: bool) -> Result<()> {
    let report = pathreel::experiments::report(scenario)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        out!("{}", report.to_text());
    }
    Ok(())
}

fn render(scenario: &Scenario, args: &RenderArgs) -> Result<()> {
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
        args.view.options(&comparison),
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

fn frame(scenario: &Scenario, time: f64, out: &std::path::Path, view: &ViewArgs) -> Result<()> {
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
    let mut renderer = ComparisonRenderer::new(&comparison, view.options(&comparison))?;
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

fn sweep(scenario: &Scenario, args: &SweepArgs) -> Result<()> {
    use pathreel::sweep::{Shard, SweepSpec, Varied};
    let spec = SweepSpec {
        varied: args
            .vary
            .iter()
            .map(|v| Varied::parse(v))
            .collect::<pathreel::Result<_>>()?,
        robots: args.robot.iter().map(|&r| r.into()).collect(),
        modes: args.mode.iter().map(|&m| m.into()).collect(),
    };
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    spec.check(scenario, args.max_rows)?;
    if let Some(dir) = &args.output.out {
        pathreel::output::check_writable_target(dir)?;
    }
    let bar = progress_bar(
        args.quiet,
        "sweeping [{bar:40}] {pos}/{len} rows, {per_sec}, {eta} left",
    );
    let traces = args.traces.as_deref();
    let progress = |done: usize, total: usize| {
        if let Some(bar) = &bar {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
    };
    if let Some(dir) = &args.output.out {
        let written = pathreel::sweep::run_into(
            dir,
            scenario,
            &spec,
            shard,
            args.jobs,
            traces,
            args.resume,
            progress,
        )?;
        if let Some(bar) = bar {
            bar.finish_and_clear();
        }
        let print = |path: &std::path::Path| -> Result<()> {
            let text = std::fs::read_to_string(path).map_err(|e| pathreel::Error::io(path, e))?;
            out!("{text}");
            Ok(())
        };
        let png = dir.join("sweep.png");
        write_atomic(&png, &pathreel::figures::sweep_plot(&written.doc)?)?;
        if args.output.json {
            return print(&written.json);
        }
        if args.output.csv {
            return print(&written.csv);
        }
        for path in [&written.json, &written.csv, &png] {
            outln!("{}", path.display());
        }
        return Ok(());
    }
    let doc = pathreel::sweep::run(scenario, &spec, shard, args.jobs, traces, progress)?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    emit_sweep(&doc, &args.output)
}

fn merge(files: &[PathBuf], output: &SweepOutput) -> Result<()> {
    let mut docs = Vec::new();
    for path in files {
        let doc = pathreel::sweep::SweepDoc::read(path)?;
        docs.push((path.display().to_string(), doc));
    }
    let merged = pathreel::sweep::merge(&docs)?;
    emit_sweep(&merged, output)
}

/// Prints or writes a sweep document as `output` asks.
fn emit_sweep(doc: &pathreel::sweep::SweepDoc, output: &SweepOutput) -> Result<()> {
    let json = serde_json::to_string_pretty(doc)? + "\n";
    if let Some(dir) = &output.out {
        pathreel::output::ensure_writable_dir(dir)?;
        write_atomic(&dir.join("sweep.json"), json.as_bytes())?;
        write_atomic(&dir.join("sweep.csv"), doc.to_csv().as_bytes())?;
        write_atomic(&dir.join("sweep.png"), &pathreel::figures::sweep_plot(doc)?)?;
        for name in ["sweep.json", "sweep.csv", "sweep.png"] {
            outln!("{}", dir.join(name).display());
        }
    }
    if output.json {
        out!("{json}");
    } else if output.csv {
        out!("{}", doc.to_csv());
    } else if output.out.is_none() {
        let keys = doc.sweep.spec.keys();
        outln!(
            "{:>5}  {:<28} {:<6} {:<8} {:>7} {:>8} {:>8} {:>8} {:>9}",
            "row",
            keys.join(" "),
            "robot",
            "mode",
            "reached",
            "time s",
            "goal m",
            "max dev",
            "contact s"
        );
        for r in &doc.rows {
            let m = &r.metrics;
            outln!(
                "{:>5}  {:<28} {:<6} {:<8} {:>7} {:>8.2} {:>8.3} {:>8.3} {:>9.2}",
                r.row.index,
                r.row.values.join(" "),
                r.row.robot.as_str(),
                r.row.mode.as_str(),
                if m.reached { "yes" } else { "no" },
                m.time_s,
                m.goal_error_m,
                m.max_deviation_m,
                m.wall_contact_s
            );
        }
    }
    Ok(())
}

/// A progress bar on a terminal (none when quiet or redirected).
fn progress_bar(quiet: bool, template: &str) -> Option<indicatif::ProgressBar> {
    (!quiet && std::io::IsTerminal::is_terminal(&std::io::stderr())).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar
    })
}

fn doctor(choice: AdapterChoice) -> Result<()> {
    let adapters = pathreel::render::gpu::list_adapters();
    outln!("adapters found: {}", adapters.len());
    for adapter in &adapters {
        outln!("  {adapter}");
    }
    match pathreel::render::Gpu::new(choice) {
        Ok(gpu) => {
            outln!(
                "--adapter {choice:?} would use: {}",
                pathreel::render::gpu::describe(&gpu.info)
            );
            Ok(())
        }
        Err(e) => Err(e.into()),
    }
}

fn compare(
    expected: &std::path::Path,
    actual: &std::path::Path,
    tolerance: &pathreel::snapshot::Tolerance,
) -> Result<ExitCode> {
    use pathreel::snapshot::{Image, compare, write_failure};
    tolerance.validate()?;
    let (expected_image, actual_image) = (Image::read(expected)?, Image::read(actual)?);
    let difference = compare(&expected_image, &actual_image, tolerance)?;
    if difference.pass {
        // A match clears the images an earlier mismatch left.
        let (stale_actual, stale_diff) = pathreel::snapshot::failure_paths(expected);
        let _ = std::fs::remove_file(stale_actual);
        let _ = std::fs::remove_file(stale_diff);
        outln!("match: {difference}");
        return Ok(ExitCode::SUCCESS);
    }
    let (actual_path, diff_path) = write_failure(expected, &actual_image, &difference)?;
    outln!(
        "MISMATCH: {difference} (tolerance: mean ≤ {}, {}th percentile ≤ {}); wrote {} and {}",
        tolerance.mean,
        tolerance.percentile * 100.0,
        tolerance.percentile_max,
        actual_path.display(),
        diff_path.display()
    );
    Ok(ExitCode::from(1))
}
