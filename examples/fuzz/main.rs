//! `cargo run --release --example fuzz -- --cases N --seed S [--limit-ms MS] [--out DIR]`:
//! structure-aware fuzzing of pathreel's inputs; prints `N cases, P panics, H hangs` and keeps
//! each offending input under `out/fuzz/` (default). Exits 1 when it found any.

mod harness;

use std::path::PathBuf;
use std::time::Duration;

fn main() -> std::process::ExitCode {
    let mut cases = 10_000usize;
    let mut seed = 1u64;
    let mut limit_ms = 10_000u64;
    let mut out = PathBuf::from("out/fuzz");
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next();
        let parsed = match (flag.as_str(), value.as_deref()) {
            ("--cases", Some(v)) => v.parse().map(|n| cases = n).is_ok(),
            ("--seed", Some(v)) => v.parse().map(|n| seed = n).is_ok(),
            ("--limit-ms", Some(v)) => v.parse().map(|n| limit_ms = n).is_ok(),
            ("--out", Some(v)) => {
                out = PathBuf::from(v);
                true
            }
            _ => false,
        };
        if !parsed {
            eprintln!(
                "usage: fuzz [--cases N] [--seed S] [--limit-ms MS] [--out DIR] (bad: {flag})"
            );
            return std::process::ExitCode::from(2);
        }
    }
    if let Ok(scratch) = tempfile::tempdir() {
        let seeds = harness::map_seeds_plan(scratch.path());
        if seeds.contains(&false) {
            eprintln!("warning: some map seeds do not plan unmutated: {seeds:?}");
        }
        let logs = harness::log_seeds_replay(scratch.path());
        if logs.contains(&false) {
            eprintln!("warning: some log seeds do not replay unmutated: {logs:?}");
        }
    }
    let (findings, took) =
        harness::timed(|| harness::run(cases, seed, Duration::from_millis(limit_ms), &out));
    println!(
        "{} cases, {} panics, {} hangs in {:.1} s (seed {seed}; {} accepted by the loaders)",
        findings.cases,
        findings.panics,
        findings.hangs,
        took.as_secs_f64(),
        findings.accepted
    );
    for path in &findings.saved {
        println!("  kept {}", path.display());
    }
    if findings.panics + findings.hangs > 0 {
        std::process::ExitCode::from(1)
    } else {
        std::process::ExitCode::SUCCESS
    }
}
