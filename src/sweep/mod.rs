//! Parameter sweeps: the product of varied scenario keys, robots and modes as rows, run on every
//! core, split into shards by index for CI matrices or batch arrays, and merged back into
//! exactly the unsharded result.
//!
//! A sweep is a [`SweepSpec`]; [`SweepSpec::rows`] lists its rows, [`run`] runs those of one
//! shard into a [`SweepDoc`] (the JSON document `pathreel sweep --json` prints), and [`merge`]
//! joins shards. The document's `digest` names the sweep (its scenario and what it varies), so
//! shards of different sweeps are never merged.

mod rows;
mod varied;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use rows::RowsFile;
pub use rows::{ROWS_FILE, StreamedRows, SweepFiles};
pub use varied::{Values, Varied};

use std::path::Path;

use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::plan::Plan;
use crate::run::Record;
use crate::scenario::{Mode, RobotKind, RunSpec, Scenario};
use crate::trace::{Metrics, Trace};

/// The most rows a sweep may have unless `--max-rows` says otherwise.
pub const DEFAULT_MAX_ROWS: usize = 10_000;

/// What a sweep varies: keys, robots, modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The keys varied, in order.
    pub varied: Vec<Varied>,
    /// The robots each combination runs on.
    pub robots: Vec<RobotKind>,
    /// The modes each combination runs in.
    pub modes: Vec<Mode>,
}

/// One row: its index, the values of the varied keys, robot and mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowSpec {
    /// The row's place in the sweep.
    pub index: usize,
    /// The varied keys' values, in order.
    pub values: Vec<String>,
    /// Which robot.
    pub robot: RobotKind,
    /// Which mode.
    pub mode: Mode,
}

impl SweepSpec {
    /// Every row, in index order: the first varied key changes slowest, the mode fastest.
    pub fn rows(&self) -> Vec<RowSpec> {
        (0..self.row_count()).map(|i| self.row(i)).collect()
    }

    /// Row `index` (below [`SweepSpec::row_count`]), worked out from the index alone.
    pub fn row(&self, index: usize) -> RowSpec {
        let mut rest = index;
        let mode = self.modes[rest % self.modes.len()];
        rest /= self.modes.len();
        let robot = self.robots[rest % self.robots.len()];
        rest /= self.robots.len();
        let mut values = vec![String::new(); self.varied.len()];
        for (slot, varied) in values.iter_mut().zip(&self.varied).rev() {
            let at = rest % varied.values.len();
            *slot = varied.values.get(at).unwrap_or_default().into_owned();
            rest /= varied.values.len();
        }
        RowSpec {
            index,
            values,
            robot,
            mode,
        }
    }

    /// The varied keys, in order.
    pub fn keys(&self) -> Vec<&str> {
        self.varied.iter().map(|v| v.key.as_str()).collect()
    }

    /// How many rows without listing them.
    pub fn row_count(&self) -> usize {
        self.varied
            .iter()
            .map(|v| v.values.len())
            .product::<usize>()
            .saturating_mul(self.robots.len() * self.modes.len())
    }

    /// The run of one row: its robot and mode, the varied keys set.
    pub fn run_spec(&self, row: &RowSpec) -> RunSpec {
        let sets: Vec<String> = self
            .varied
            .iter()
            .zip(&row.values)
            .map(|(varied, value)| format!("{}={value}", varied.key))
            .collect();
        let set: Vec<&str> = sets.iter().map(String::as_str).collect();
        RunSpec::new(&format!("row {}", row.index), row.robot, row.mode, &set)
    }

    /// Checks the sweep against `scenario` before any run: every key and value applies, and
    /// there are at most `max_rows` rows.
    pub fn check(&self, scenario: &Scenario, max_rows: usize) -> Result<()> {
        if self.robots.is_empty() || self.modes.is_empty() {
            return Err(Error::Usage(
                "a sweep needs at least one robot and one mode".into(),
            ));
        }
        let count = self.row_count();
        if count > max_rows {
            return Err(Error::Usage(format!(
                "the sweep has {count} rows: more than --max-rows {max_rows}"
            )));
        }
        for varied in &self.varied {
            for value in varied.values.iter() {
                let mut trial = scenario.clone();
                trial.set_from(
                    &format!("--vary {}={value}", varied.key),
                    &format!("{}={value}", varied.key),
                )?;
            }
        }
        Ok(())
    }

    /// A name for this sweep on `scenario`: SHA-256 of the effective scenario and of what varies.
    pub fn digest(&self, scenario: &Scenario) -> String {
        let mut hasher = Sha256::new();
        hasher.update(scenario.to_toml().as_bytes());
        hasher.update(serde_json::to_string(self).unwrap_or_default().as_bytes());
        hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }
}

/// Which rows a shard runs: `K/N` (1-based) runs the rows whose index is K − 1 modulo N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard's number, from 1.
    pub k: usize,
    /// How many shards.
    pub n: usize,
}

impl Shard {
    /// Parses `K/N` with 1 ≤ K ≤ N.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            Error::Usage(format!(
                "--shard {text:?}: expected K/N with 1 ≤ K ≤ N, e.g. 1/4 (as test runners count)"
            ))
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// Whether the row at `index` belongs to this shard.
    pub fn holds(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// The rows one run of a sweep covers, in index order, without listing them: every row, or
/// those of one shard. A row's slot is its place among them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowSet {
    /// Rows of the whole sweep.
    pub total: usize,
    /// The shard, or `None` for every row.
    pub shard: Option<Shard>,
}

impl RowSet {
    /// How many rows the set holds.
    pub fn len(&self) -> usize {
        match self.shard {
            None => self.total,
            Some(s) if self.total >= s.k => (self.total - s.k) / s.n + 1,
            Some(_) => 0,
        }
    }

    /// Whether the set holds no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The place of row `index` among the set's rows, if it is one of them.
    pub fn slot(&self, index: usize) -> Option<usize> {
        if index >= self.total {
            return None;
        }
        match self.shard {
            None => Some(index),
            Some(s) => s.holds(index).then_some(index / s.n),
        }
    }

    /// The set's row indices, in order.
    pub fn indices(&self) -> impl Iterator<Item = usize> + Send + use<> {
        let (first, step) = self.shard.map_or((0, 1), |s| (s.k - 1, s.n));
        (first..self.total).step_by(step)
    }
}

/// A sweep's rows in row order, read as often as a consumer needs (the figure reads them
/// twice): a document in memory, or the rows streamed from a sweep's rows file.
pub trait SweepRows {
    /// What was swept.
    fn info(&self) -> &SweepInfo;

    /// Hands every row to `each`, in row order; the first error stops and is returned.
    fn for_each_row(&self, each: &mut dyn FnMut(&RowResult) -> Result<()>) -> Result<()>;
}

impl SweepRows for SweepDoc {
    fn info(&self) -> &SweepInfo {
        &self.sweep
    }

    fn for_each_row(&self, each: &mut dyn FnMut(&RowResult) -> Result<()>) -> Result<()> {
        self.rows.iter().try_for_each(each)
    }
}

/// What a sweep (or a shard of it) produced: the JSON document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepDoc {
    /// What was swept.
    pub sweep: SweepInfo,
    /// The rows, in row order.
    pub rows: Vec<RowResult>,
}

/// The sweep a document belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepInfo {
    /// The sweep.
    #[serde(flatten)]
    pub spec: SweepSpec,
    /// SHA-256 of the scenario and the spec: shards merge only with their own sweep.
    pub digest: String,
    /// Rows of the whole sweep.
    pub rows_total: usize,
    /// The shard this document holds, or null for the whole sweep.
    pub shard: Option<Shard>,
}

/// One row's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowResult {
    /// The row.
    #[serde(flatten)]
    pub row: RowSpec,
    /// What it measured.
    #[serde(flatten)]
    pub metrics: RowMetrics,
}

/// The metrics of `run --json` a row reports (those that read back as numbers).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RowMetrics {
    /// Whether the goal was truly reached.
    pub reached: bool,
    /// Simulated time (s).
    pub time_s: f64,
    /// Control ticks.
    pub control_steps: usize,
    /// Distance from the goal at the end (m).
    pub goal_error_m: f64,
    /// Largest distance from the planned path (m).
    pub max_deviation_m: f64,
    /// Steps in contact with a wall.
    pub wall_contact_steps: usize,
    /// Seconds in contact with a wall.
    pub wall_contact_s: f64,
    /// Heading at the end (degrees).
    pub final_yaw_deg: f64,
    /// How far the final heading is from `control.goal_heading_deg` (degrees), when set.
    pub goal_heading_error_deg: Option<f64>,
    /// Whether the follower believed it reached, where its pose was an estimate.
    pub believed_reached: Option<bool>,
    /// RMS error of the pose the follower was given (m).
    pub estimate_error_rms_m: f64,
    /// Largest error of the pose the follower was given (m).
    pub estimate_error_max_m: f64,
}

impl From<&Metrics> for RowMetrics {
    fn from(m: &Metrics) -> Self {
        RowMetrics {
            reached: m.reached,
            time_s: m.time_s,
            control_steps: m.control_steps,
            goal_error_m: m.goal_error_m,
            max_deviation_m: m.max_deviation_m,
            wall_contact_steps: m.wall_contact_steps,
            wall_contact_s: m.wall_contact_s,
            final_yaw_deg: m.final_yaw_deg,
            goal_heading_error_deg: m.goal_heading_error_deg,
            believed_reached: m.believed_reached,
            estimate_error_rms_m: m.estimate_error_rms_m,
            estimate_error_max_m: m.estimate_error_max_m,
        }
    }
}

/// Runs the rows of `shard` (all rows without one) on `jobs` threads (0: one per core);
/// `progress(done, total)` after each row. Results are in index order and do not depend on
/// the number of threads.
pub fn run(
    scenario: &Scenario,
    spec: &SweepSpec,
    shard: Option<Shard>,
    jobs: usize,
    traces: Option<&Path>,
    mut progress: impl FnMut(usize, usize),
) -> Result<SweepDoc> {
    if let Some(dir) = traces {
        crate::output::ensure_writable_dir(dir)?;
    }
    let set = RowSet {
        total: spec.row_count(),
        shard,
    };
    let mut results = Vec::with_capacity(set.len());
    for_each_finished(
        scenario,
        spec,
        set.indices(),
        set.len(),
        jobs,
        traces,
        |row| {
            results.push(row);
            progress(results.len(), set.len());
            Ok(())
        },
    )?;
    results.sort_by_key(|r| r.row.index);
    let doc = SweepDoc {
        sweep: info(scenario, spec, shard),
        rows: results,
    };
    if let Some(dir) = traces {
        let json = serde_json::to_string_pretty(&doc).map_err(|e| Error::Usage(e.to_string()))?;
        write_atomic(&dir.join(TRACES_DOC), format!("{json}\n").as_bytes())?;
    }
    Ok(doc)
}

/// [`run`] into the folder `out`: each row appended to `out/rows.jsonl` as it finishes
/// (flushed and synced), then `sweep.json` and `sweep.csv` streamed from it in row order. With
/// `resume`, the rows the file already holds are not run again (a file of another sweep is
/// refused, naming what differs). Returns the files written and the rows, streamed from the
/// file, for the figure. What it holds per row is the offset of the row's line.
#[allow(clippy::too_many_arguments)] // the sweep command's options, one each
pub fn run_into(
    out: &Path,
    scenario: &Scenario,
    spec: &SweepSpec,
    shard: Option<Shard>,
    jobs: usize,
    traces: Option<&Path>,
    resume: bool,
    mut progress: impl FnMut(usize, usize),
) -> Result<SweepFiles> {
    if let Some(dir) = traces {
        crate::output::ensure_writable_dir(dir)?;
    }
    let sweep = info(scenario, spec, shard);
    let set = RowSet {
        total: sweep.rows_total,
        shard,
    };
    let (mut file, done) = RowsFile::open(out, &sweep, set, resume)?;
    let mut finished = done.count();
    let todo = set
        .indices()
        .filter(move |&i| set.slot(i).is_none_or(|slot| !done.has(slot)));
    progress(finished, set.len());
    for_each_finished(
        scenario,
        spec,
        todo,
        set.len() - finished,
        jobs,
        traces,
        |row| {
            file.append(&row)?;
            finished += 1;
            progress(finished, set.len());
            Ok(())
        },
    )?;
    drop(file);
    let written = rows::write_outputs(out, sweep, set)?;
    if let Some(dir) = traces {
        let json = std::fs::read(&written.json).map_err(|e| Error::io(&written.json, e))?;
        write_atomic(&dir.join(TRACES_DOC), &json)?;
    }
    Ok(written)
}

/// What names a sweep (or a shard of it) in its documents.
fn info(scenario: &Scenario, spec: &SweepSpec, shard: Option<Shard>) -> SweepInfo {
    SweepInfo {
        spec: spec.clone(),
        digest: spec.digest(scenario),
        rows_total: spec.row_count(),
        shard,
    }
}

/// One row run: its record's metrics (and its trace written, with `traces`).
fn run_row(
    scenario: &Scenario,
    spec: &SweepSpec,
    row: &RowSpec,
    traces: Option<&Path>,
) -> Result<RowResult> {
    let record = crate::run::execute(&spec.run_spec(row), scenario)?;
    if let Some(dir) = traces {
        write_atomic(
            &dir.join(trace_file_name(row.index)),
            record.trace.to_file().as_bytes(),
        )?;
    }
    Ok(RowResult {
        row: row.clone(),
        metrics: RowMetrics::from(&record.trace.metrics),
    })
}

/// Runs the `count` rows of `indices` on `jobs` threads (0: one per core) and hands each result
/// to `each`, on this thread, as it finishes. The first error (a row's, or `each`'s) stops the
/// rows not yet started and is returned once the running ones end; a row that panics is an
/// error naming it.
fn for_each_finished(
    scenario: &Scenario,
    spec: &SweepSpec,
    indices: impl Iterator<Item = usize> + Send,
    count: usize,
    jobs: usize,
    traces: Option<&Path>,
    mut each: impl FnMut(RowResult) -> Result<()>,
) -> Result<()> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = if jobs == 0 { cores } else { jobs }.min(count.max(1));
    let (next, stop) = (std::sync::Mutex::new(indices), AtomicBool::new(false));
    // Bounded: a writer slower than the rows (a synced line each) holds the workers back
    // instead of letting finished rows pile up in memory.
    let (sender, receiver) = std::sync::mpsc::sync_channel::<Result<RowResult>>(threads * 2);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let sender = sender.clone();
            let (next, stop) = (&next, &stop);
            scope.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    // A worker that panicked holding the lock left the iterator as it was.
                    let index = next.lock().unwrap_or_else(|e| e.into_inner()).next();
                    let Some(index) = index else {
                        break;
                    };
                    let row = &spec.row(index);
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        run_row(scenario, spec, row, traces)
                    }))
                    .unwrap_or_else(|payload| {
                        Err(Error::from_panic(
                            format!("sweep row {}", row.index),
                            payload.as_ref(),
                        ))
                    });
                    if sender.send(result).is_err() {
                        break;
                    }
                }
            });
        }
        drop(sender);
        let mut first_error = None;
        for result in receiver {
            if let Err(e) = result.and_then(&mut each) {
                stop.store(true, Ordering::Relaxed);
                first_error.get_or_insert(e);
            }
        }
        first_error.map_or(Ok(()), Err)
    })
}

/// The sweep document written beside a sweep's traces.
pub const TRACES_DOC: &str = "sweep.json";

/// The file of row `index`'s trace in a traces folder.
pub fn trace_file_name(index: usize) -> String {
    format!("row_{index:05}.csv")
}

/// The records of `rows` of a sweep whose traces are in `dir` (written by `--traces`), on
/// `scenario` (the one the sweep ran on: its digest must match), without simulating again.
pub fn load_traced_rows(dir: &Path, scenario: &Scenario, rows: &[usize]) -> Result<Vec<Record>> {
    let doc = SweepDoc::read(&dir.join(TRACES_DOC))?;
    if doc.sweep.spec.digest(scenario) != doc.sweep.digest {
        return Err(Error::Usage(format!(
            "{}: the traces were made on another scenario (give the same --scenario and --set \
             as the sweep)",
            dir.display()
        )));
    }
    let mut records = Vec::new();
    for (n, &index) in rows.iter().enumerate() {
        let row = doc
            .rows
            .iter()
            .find(|r| r.row.index == index)
            .ok_or_else(|| {
                Error::Usage(format!(
                    "--rows {index}: the sweep in {} has no such row",
                    dir.display()
                ))
            })?;
        let mut spec = doc.sweep.spec.run_spec(&row.row);
        spec.label = format!("row {index} ({})", row.row.values.join(", "));
        let run_scenario = spec.scenario(scenario)?;
        let plan = Plan::from_scenario(&run_scenario)?;
        let path = dir.join(trace_file_name(index));
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let trace = Trace::from_file(&text, &plan, &run_scenario)
            .map_err(|e| Error::Usage(format!("{}: {e}", path.display())))?;
        records.push(Record {
            colour: crate::scenario::RUN_PALETTE[n % crate::scenario::RUN_PALETTE.len()],
            spec,
            scenario: run_scenario,
            plan,
            trace,
        });
    }
    Ok(records)
}

/// Joins shard documents (`origins` name them in errors) into the unsharded document: the same
/// sweep (digest), every row exactly once.
pub fn merge(docs: &[(String, SweepDoc)]) -> Result<SweepDoc> {
    let Some((first_origin, first)) = docs.first() else {
        return Err(Error::Usage("merge needs at least one shard".into()));
    };
    for (origin, doc) in docs {
        if doc.sweep.digest != first.sweep.digest || doc.sweep.spec != first.sweep.spec {
            return Err(Error::Usage(format!(
                "{origin} is a shard of another sweep than {first_origin} (digest {} against {})",
                &doc.sweep.digest[..12.min(doc.sweep.digest.len())],
                &first.sweep.digest[..12.min(first.sweep.digest.len())]
            )));
        }
    }
    let total = first.sweep.rows_total;
    let mut rows: Vec<Option<(RowResult, &str)>> = vec![None; total];
    for (origin, doc) in docs {
        for row in &doc.rows {
            let index = row.row.index;
            let Some(slot) = rows.get_mut(index) else {
                return Err(Error::Usage(format!(
                    "{origin}: row {index} is beyond the sweep's {total} rows"
                )));
            };
            if let Some((_, earlier)) = slot {
                return Err(Error::Usage(format!(
                    "row {index} is in both {earlier} and {origin}"
                )));
            }
            *slot = Some((row.clone(), origin.as_str()));
        }
    }
    let missing: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_none())
        .map(|(i, _)| i)
        .collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        return Err(Error::Usage(format!(
            "{} rows are missing (a shard not given?): {}{}",
            missing.len(),
            shown.join(", "),
            if missing.len() > 10 { ", …" } else { "" }
        )));
    }
    Ok(SweepDoc {
        sweep: SweepInfo {
            shard: None,
            ..first.sweep.clone()
        },
        rows: rows.into_iter().flatten().map(|(row, _)| row).collect(),
    })
}

impl SweepDoc {
    /// Reads a sweep document (`sweep --json`, `merge --json`, or the one `--traces` writes);
    /// the error names the file.
    pub fn read(path: &Path) -> Result<SweepDoc> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            Error::Usage(format!(
                "{}: cannot read the sweep document: {e}",
                path.display()
            ))
        })?;
        serde_json::from_str(&text)
            .map_err(|e| Error::Usage(format!("{}: not a sweep document: {e}", path.display())))
    }

    /// One line per row: index, the varied keys' values, robot, mode, then the metrics.
    pub fn to_csv(&self) -> String {
        let mut csv = csv_header(&self.sweep.spec);
        for r in &self.rows {
            csv.push_str(&csv_row(r));
        }
        csv
    }
}

/// The CSV's header line: index, the varied keys, robot, mode, the metrics.
fn csv_header(spec: &SweepSpec) -> String {
    let mut csv = String::from("index,");
    for key in spec.keys() {
        csv.push_str(key);
        csv.push(',');
    }
    csv.push_str(
        "robot,mode,reached,time_s,control_steps,goal_error_m,max_deviation_m,\
         wall_contact_steps,wall_contact_s,final_yaw_deg,goal_heading_error_deg,\
         believed_reached,estimate_error_rms_m,estimate_error_max_m\n",
    );
    csv
}

/// One row of the CSV, its line end included.
fn csv_row(r: &RowResult) -> String {
    let opt = |v: Option<String>| v.unwrap_or_default();
    let m = &r.metrics;
    let mut fields = vec![r.row.index.to_string()];
    fields.extend(r.row.values.iter().map(|v| csv_field(v)));
    fields.extend([
        r.row.robot.as_str().to_string(),
        r.row.mode.as_str().to_string(),
        m.reached.to_string(),
        m.time_s.to_string(),
        m.control_steps.to_string(),
        m.goal_error_m.to_string(),
        m.max_deviation_m.to_string(),
        m.wall_contact_steps.to_string(),
        m.wall_contact_s.to_string(),
        m.final_yaw_deg.to_string(),
        opt(m.goal_heading_error_deg.map(|v| v.to_string())),
        opt(m.believed_reached.map(|v| v.to_string())),
        m.estimate_error_rms_m.to_string(),
        m.estimate_error_max_m.to_string(),
    ]);
    format!("{}\n", fields.join(","))
}

/// A CSV field, quoted when it holds a comma or a quote.
fn csv_field(value: &str) -> String {
    if value.contains([',', '"', '\n']) {
        format!("\"{}\"", value.replace('"', "\"\""))
    } else {
        value.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_the_product_and_shards_split_them_stably() {
        let spec = SweepSpec {
            varied: vec![
                Varied::parse("control.k_omega=2,5").unwrap(),
                Varied::parse("control.r_switch_m=0.2,0.5").unwrap(),
            ],
            robots: vec![RobotKind::Ideal],
            modes: vec![Mode::Closed, Mode::Open],
        };
        let rows = spec.rows();
        assert_eq!(rows.len(), 8);
        assert_eq!(spec.row_count(), 8);
        assert_eq!(rows[0].values, ["2", "0.2"]);
        assert_eq!(
            (rows[1].values.clone(), rows[1].mode),
            (vec!["2".to_string(), "0.2".into()], Mode::Open)
        );
        assert_eq!(rows[7].values, ["5", "0.5"]);
        assert!(rows.iter().enumerate().all(|(i, r)| r.index == i));
        let shards: Vec<Shard> = (1..=3)
            .map(|k| Shard::parse(&format!("{k}/3")).unwrap())
            .collect();
        for row in &rows {
            assert_eq!(shards.iter().filter(|s| s.holds(row.index)).count(), 1);
        }
        assert!(shards[0].holds(0) && shards[0].holds(3) && shards[2].holds(2));
        for bad in ["0/2", "3/2", "1", "a/b", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let run = spec.run_spec(&rows[5]);
        assert_eq!(run.set, ["control.k_omega=5", "control.r_switch_m=0.2"]);
    }
}
