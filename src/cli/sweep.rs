//! `pathreel sweep` and `pathreel merge`: parameter sweeps, their shards joined, and how a sweep
//! document is printed or written.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::*;

#[derive(Args)]
pub(super) struct SweepArgs {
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
pub(super) struct SweepOutput {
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

pub(super) fn exec(scenario: &Scenario, args: &SweepArgs) -> Result<()> {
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
        write_atomic(&png, &pathreel::figures::sweep_plot(&written.rows)?)?;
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

pub(super) fn merge(files: &[PathBuf], output: &SweepOutput) -> Result<()> {
    let mut docs = Vec::new();
    for path in files {
        let doc = pathreel::sweep::SweepDoc::read(path)?;
        docs.push((path.display().to_string(), doc));
    }
    let merged = pathreel::sweep::merge(&docs)?;
    emit_sweep(&merged, output)
}

/// Prints or writes a sweep document as `output` asks.
pub(super) fn emit_sweep(doc: &pathreel::sweep::SweepDoc, output: &SweepOutput) -> Result<()> {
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
