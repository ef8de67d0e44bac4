//! Command-line interface: thin wrappers over the library.
//!
//! This file holds the command line itself (the global options, every command's clap definition,
//! and `main`, which dispatches) and what the commands share; each command's work is in a file
//! named after it (`plan`, `run`, `experiments`, `render` with `frame`, `sweep` with `merge`,
//! `doctor`, `compare`, `bench`, `help`), and the short ones (`scenario`, `figures`, `export`,
//! `report`) are done in `main`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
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

mod bench;
mod bench_control;
mod bench_sensing;
mod compare;
mod doctor;
mod experiments;
mod help;
mod plan;
mod render;
mod run;
mod sweep;

use bench::BenchTarget;
use render::{RenderArgs, ViewArgs};
use run::RunArgs;
use sweep::{SweepArgs, SweepOutput};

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
    /// The same as on (the MP4 is made in-process).
    Auto,
    /// Write the MP4.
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
        for warning in &scenario.warnings {
            eprintln!("warning: {warning}");
        }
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
    /// Render the side-by-side comparison clip: PNG frames, a GIF and an MP4.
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
    /// /runs/LABEL/odom (Odometry at every sample) and /runs/LABEL/path (Path), for a run whose
    /// navigator recovered /runs/LABEL/recovery (String, each recovery as it starts), for a run
    /// on AMCL /runs/LABEL/scan (LaserScan, each scan taken) and /runs/LABEL/amcl_pose
    /// (PoseWithCovarianceStamped, each update), and /tf (map → LABEL/base_link). Prints the
    /// message count of each topic. With --gltf, the world and every run as one animated glTF
    /// 2.0 binary for Blender, three.js or any glTF viewer (each robot's links as a node tree,
    /// one animation for all runs, the traces as ribbons): prints its size and key frames.
    #[command(group(clap::ArgGroup::new("format").required(true).multiple(true).args(["mcap", "gltf"])))]
    Export {
        /// The MCAP file to write (replaced whole; never left half-written).
        #[arg(long, value_name = "FILE.mcap")]
        mcap: Option<PathBuf>,
        /// The glTF binary to write (replaced whole; never left half-written).
        #[arg(long, value_name = "FILE.glb")]
        gltf: Option<PathBuf>,
        /// The glTF animation's key frames a second (1 to 240).
        #[arg(long, default_value_t = pathreel::replay::DEFAULT_FPS)]
        fps: f64,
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
    /// Write an HTML report of the scenario's runs: the clip (MP4, or the GIF with --mp4 off), the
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
        /// The clip as an MP4 (H.264, encoded in-process): auto (= on), on, off.
        #[arg(long, value_enum, default_value = "auto")]
        mp4: Mp4Arg,
    },
    /// Write one self-contained HTML page that plays every run of the scenario's [[runs]] in 3D
    /// (orbit, pan and zoom it, follow a robot, look from the top), on the map and in the plots,
    /// all from one slider; it works opened from disk, with no network and no server. The state
    /// is in the URL's # (t, runs, follow, view=top, cam), so a link opens where it was left.
    /// With `replay.video = true` the clip's MP4 (from `pathreel render`) plays beside it.
    /// Prints the page's size; over `replay.max_mb` nothing is written (exit 2).
    Replay {
        /// The page to write (replaced whole; never left half-written).
        #[arg(long, default_value = "out/replay.html")]
        out: PathBuf,
        /// Only these runs, by label (repeat the option; all of them when absent).
        #[arg(long = "run", value_name = "LABEL")]
        runs: Vec<String>,
        /// Key frames a second of the 3D view's poses and of the plots (1 to 240).
        #[arg(long, default_value_t = pathreel::replay::DEFAULT_FPS)]
        fps: f64,
        /// The clip's MP4 to put beside the 3D view, where `replay.video = true`.
        #[arg(long, value_name = "FILE.mp4", default_value = "out/comparison.mp4")]
        video: PathBuf,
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
        } => return plan::check_scen(&scen, scenario.planner.cut_corners, json),
        Command::Plan { json, scen: None } => plan::exec(&scenario, json)?,
        Command::Run(args) => run::exec(&scenario, &args)?,
        Command::Scenario => out!("{}", scenario.to_toml()),
        Command::Experiments { json } => experiments::exec(&scenario, json)?,
        Command::Render(args) => render::exec(&scenario, &args)?,
        Command::Frame { time, out, view } => render::frame(&scenario, time, &out, &view)?,
        Command::Doctor { adapter } => doctor::exec(adapter.into())?,
        Command::Sweep(args) => sweep::exec(&scenario, &args)?,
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
        Command::Merge { files, output } => sweep::merge(&files, &output)?,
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
            return compare::exec(&expected, &actual, &tolerance);
        }
        Command::HelpMarkdown => outln!("{}", help::help_markdown()),
        Command::Replay {
            out,
            runs,
            fps,
            video,
        } => replay(&scenario, &out, &runs, fps, &video)?,
        Command::Export { mcap, gltf, fps } => {
            pathreel::replay::check_fps(fps)?;
            let records = run_all(&scenario, &scenario.runs)?;
            if let Some(mcap) = mcap {
                let counts = pathreel::export::mcap(&records, &mcap)?;
                let total: u64 = counts.values().sum();
                outln!("{}: {total} messages", mcap.display());
                for (topic, n) in counts {
                    outln!("  {topic:<40} {n}");
                }
            }
            if let Some(gltf) = gltf {
                let runs = records.len();
                let scene = pathreel::replay::Scene::new(records, fps)?;
                for warning in &scene.warnings {
                    eprintln!("warning: {warning}");
                }
                let written = pathreel::replay::gltf::write(&scene, &gltf)?;
                outln!(
                    "{}: {} KB, {runs} runs, {} key frames at {fps} a second ({} channels), {} triangles",
                    gltf.display(),
                    written.bytes / 1000,
                    written.keys,
                    written.channels,
                    written.triangles
                );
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
            BenchTarget::Control => bench_control::bench_control(&scenario, repeat.max(1), json)?,
            BenchTarget::Sensing => bench_sensing::bench_sensing(&scenario, repeat.max(1), json)?,
        },
    }
    Ok(ExitCode::SUCCESS)
}

/// `pathreel replay`: the chosen runs (every one by default) as one HTML page.
fn replay(
    scenario: &Scenario,
    out: &std::path::Path,
    labels: &[String],
    fps: f64,
    video: &std::path::Path,
) -> Result<()> {
    let specs: Vec<pathreel::RunSpec> = if labels.is_empty() {
        scenario.runs.clone()
    } else {
        let known: Vec<String> = scenario.runs.iter().map(|r| r.label.clone()).collect();
        labels
            .iter()
            .map(|label| {
                scenario
                    .runs
                    .iter()
                    .find(|r| &r.label == label)
                    .cloned()
                    .ok_or_else(|| {
                        pathreel::Error::Usage(format!(
                            "--run {label}: the scenario has no run of that label; its runs are: {}",
                            known.join(", ")
                        ))
                    })
            })
            .collect::<std::result::Result<_, _>>()?
    };
    pathreel::replay::check_fps(fps)?;
    let video = if scenario.replay.video {
        if !video.is_file() {
            return Err(pathreel::Error::Usage(format!(
                "replay.video = true but {} is not there: make it with `pathreel render` first, \
                 or name it with --video",
                video.display()
            ))
            .into());
        }
        Some((
            video.to_path_buf(),
            pathreel::video::ClipOptions::default().speed,
        ))
    } else {
        None
    };
    let records = run_all(scenario, &specs)?;
    let runs = records.len();
    let scene = pathreel::replay::Scene::new(records, fps)?;
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
    let options = pathreel::replay::page::PageOptions {
        video,
        max_bytes: (scenario.replay.max_mb * 1e6) as u64,
    };
    let written = pathreel::replay::page::write(&scene, out, &options)?;
    let mb = |b: u64| b as f64 / 1e6;
    outln!(
        "{}: {:.2} MB ({runs} run{}; the scene {:.2} MB{}), {} key frames at {fps} a second",
        out.display(),
        mb(written.bytes),
        if runs == 1 { "" } else { "s" },
        mb(written.scene_bytes),
        if written.video_bytes > 0 {
            format!(", the MP4 {:.2} MB", mb(written.video_bytes))
        } else {
            String::new()
        },
        scene.times.len()
    );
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
