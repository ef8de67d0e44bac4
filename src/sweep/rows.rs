//! A sweep's rows on disk as they finish: `DIR/rows.jsonl`, a header line naming the sweep,
//! then one JSON line per finished row in finishing order, each flushed and synced before the
//! next. A killed sweep loses at most the rows that were running; `--resume` reads the file,
//! drops a torn last line, and runs only the rows it lacks. `sweep.json`, `sweep.csv` and
//! `sweep.png` are written from the file at the end, in row order, streamed: what a sweep keeps
//! per row is the offset of the row's line, eight bytes.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{RowResult, RowSet, SweepInfo, SweepRows, csv_header, csv_row};
use crate::error::{Error, Result};
use crate::output::temporary_path;

/// The rows file in a sweep's output folder.
pub const ROWS_FILE: &str = "rows.jsonl";

/// The first line of a rows file: read with the sweep it names, written borrowing it.
#[derive(Debug, Serialize, Deserialize)]
struct Header<S = SweepInfo> {
    pathreel_sweep_rows: u32,
    sweep: S,
}

/// An open rows file, appended to as rows finish.
pub struct RowsFile {
    file: File,
    path: PathBuf,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| Error::io(path, e)
}

/// What differs between two sweeps, for the refusal to resume one into the other's folder.
fn difference(theirs: &SweepInfo, ours: &SweepInfo) -> String {
    let (a, b) = (&theirs.spec, &ours.spec);
    let keys = |s: &super::SweepSpec| -> Vec<String> {
        s.varied
            .iter()
            .map(|v| format!("{}={}", v.key, v.values.to_vec().join(",")))
            .collect()
    };
    if keys(a) != keys(b) {
        format!(
            "it varies [{}], this sweep [{}]",
            keys(a).join(" "),
            keys(b).join(" ")
        )
    } else if a.robots != b.robots || a.modes != b.modes {
        format!(
            "its robots and modes are {:?} {:?}, this sweep's {:?} {:?}",
            a.robots, a.modes, b.robots, b.modes
        )
    } else if theirs.shard != ours.shard {
        format!(
            "it is shard {}, this sweep {}",
            shard_name(theirs),
            shard_name(ours)
        )
    } else {
        format!(
            "its scenario differs (digest {} against {}): give the same --scenario and --set",
            &theirs.digest[..12.min(theirs.digest.len())],
            &ours.digest[..12.min(ours.digest.len())]
        )
    }
}

fn shard_name(info: &SweepInfo) -> String {
    info.shard.map_or("none (the whole sweep)".into(), |s| {
        format!("{}/{}", s.k, s.n)
    })
}

/// Where each row of a [`RowSet`] is in a rows file: the offset of its line, by the row's slot.
/// Eight bytes a row, the only thing a sweep keeps per row.
pub(super) struct RowIndex {
    offsets: Vec<u64>,
    count: usize,
}

impl RowIndex {
    const MISSING: u64 = u64::MAX;

    /// Whether the row in `slot` is in the file.
    pub(super) fn has(&self, slot: usize) -> bool {
        self.offsets.get(slot).is_some_and(|&o| o != Self::MISSING)
    }

    /// How many of the set's rows the file holds.
    pub(super) fn count(&self) -> usize {
        self.count
    }
}

/// Reads an existing rows file: its header, where each row of `set` is (the first line of a
/// row repeated wins), and where the last complete line ends.
fn scan(path: &Path, set: RowSet) -> Result<(Header, RowIndex, u64)> {
    let file = File::open(path).map_err(io(path))?;
    let mut reader = BufReader::new(file);
    let mut line = String::new();
    let mut at = 0u64;
    let read = reader.read_line(&mut line).map_err(io(path))?;
    let header: Header = match (line.ends_with('\n'), serde_json::from_str(line.trim_end())) {
        (true, Ok(header)) => header,
        _ => {
            return Err(Error::Usage(format!(
                "{}: its first line is not a pathreel sweep's header (remove the file to start \
                 over)",
                path.display()
            )));
        }
    };
    at += read as u64;
    let mut index = RowIndex {
        offsets: vec![RowIndex::MISSING; set.len()],
        count: 0,
    };
    loop {
        line.clear();
        let read = reader.read_line(&mut line).map_err(io(path))?;
        if read == 0 {
            break;
        }
        // A torn line (no newline, or cut inside its JSON): the row that was being written.
        let Ok(row) = serde_json::from_str::<RowResult>(line.trim_end()) else {
            break;
        };
        if !line.ends_with('\n') {
            break;
        }
        if let Some(slot) = set.slot(row.row.index)
            && index.offsets[slot] == RowIndex::MISSING
        {
            index.offsets[slot] = at;
            index.count += 1;
        }
        at += read as u64;
    }
    Ok((header, index, at))
}

impl RowsFile {
    /// Opens `dir/rows.jsonl` for the sweep `info`, whose rows are `set`: with `resume`, the
    /// rows it already holds (refusing another sweep's file, dropping a torn last line);
    /// without, a new file.
    pub(super) fn open(
        dir: &Path,
        info: &SweepInfo,
        set: RowSet,
        resume: bool,
    ) -> Result<(RowsFile, RowIndex)> {
        crate::output::ensure_writable_dir(dir)?;
        let path = dir.join(ROWS_FILE);
        if resume && path.exists() {
            let (header, done, end) = scan(&path, set)?;
            if header.sweep.digest != info.digest || header.sweep.shard != info.shard {
                return Err(Error::Usage(format!(
                    "--resume: {} holds rows of another sweep: {}",
                    path.display(),
                    difference(&header.sweep, info)
                )));
            }
            let file = OpenOptions::new()
                .write(true)
                .open(&path)
                .map_err(io(&path))?;
            file.set_len(end).map_err(io(&path))?;
            file.sync_all().map_err(io(&path))?;
            let mut file = file;
            file.seek(SeekFrom::End(0)).map_err(io(&path))?;
            return Ok((RowsFile { file, path }, done));
        }
        let header = serde_json::to_string(&Header {
            pathreel_sweep_rows: 1,
            sweep: info,
        })
        .map_err(|e| Error::Usage(e.to_string()))?;
        let mut file = File::create(&path).map_err(io(&path))?;
        file.write_all(format!("{header}\n").as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(io(&path))?;
        let done = RowIndex {
            offsets: Vec::new(),
            count: 0,
        };
        Ok((RowsFile { file, path }, done))
    }

    /// Appends one finished row, flushed and synced.
    pub fn append(&mut self, row: &RowResult) -> Result<()> {
        let line = serde_json::to_string(row).map_err(|e| Error::Usage(e.to_string()))?;
        self.file
            .write_all(format!("{line}\n").as_bytes())
            .and_then(|()| self.file.sync_data())
            .map_err(io(&self.path))
    }
}

/// A sweep's rows read back from its rows file one at a time, in row order, as often as asked:
/// what a sweep into a folder hands to the figure instead of a document in memory.
pub struct StreamedRows {
    info: SweepInfo,
    index: RowIndex,
    path: PathBuf,
}

impl SweepRows for StreamedRows {
    fn info(&self) -> &SweepInfo {
        &self.info
    }

    fn for_each_row(&self, each: &mut dyn FnMut(&RowResult) -> Result<()>) -> Result<()> {
        let file = File::open(&self.path).map_err(io(&self.path))?;
        let mut reader = BufReader::new(file);
        let (mut at, mut line) = (0u64, String::new());
        for &offset in &self.index.offsets {
            // Rows finish nearly in order: most lines follow the one before, in the buffer.
            if offset != at {
                let jump = offset as i64 - at as i64;
                reader.seek_relative(jump).map_err(io(&self.path))?;
            }
            line.clear();
            let read = reader.read_line(&mut line).map_err(io(&self.path))?;
            at = offset + read as u64;
            let row = serde_json::from_str(line.trim_end()).map_err(|e| {
                Error::Usage(format!(
                    "{}: a row cannot be read back: {e}",
                    self.path.display()
                ))
            })?;
            each(&row)?;
        }
        Ok(())
    }
}

impl Serialize for StreamedRows {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::{Error as _, SerializeSeq};
        let mut seq = serializer.serialize_seq(Some(self.index.count))?;
        let mut failed = None;
        let read = self.for_each_row(&mut |row| {
            seq.serialize_element(row).map_err(|e| {
                let message = e.to_string();
                failed = Some(e);
                Error::Usage(message)
            })
        });
        if let Some(e) = failed {
            return Err(e);
        }
        read.map_err(S::Error::custom)?;
        seq.end()
    }
}

/// The document `sweep --json` prints, with its rows streamed from the rows file.
#[derive(Serialize)]
struct StreamedDoc<'a> {
    sweep: &'a SweepInfo,
    rows: &'a StreamedRows,
}

/// Writes `path` whole through a temporary file: what `write` puts in a buffered writer.
fn write_streamed(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let temporary = temporary_path(path);
    let file = File::create(&temporary).map_err(io(&temporary))?;
    let mut writer = BufWriter::new(file);
    let written = write(&mut writer).and_then(|()| {
        let file = writer
            .into_inner()
            .map_err(|e| Error::io(&temporary, e.into_error()))?;
        file.sync_all().map_err(io(&temporary))
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&temporary);
        return Err(e);
    }
    std::fs::rename(&temporary, path).map_err(io(path))
}

/// Writes `sweep.json` and `sweep.csv` into `dir` from its rows file, in row order,
/// byte-identical to writing the whole document (every row of `set` must be there), and returns
/// the rows, streamed from the file, for the figure (`sweep.png`, which the caller draws).
pub(super) fn write_outputs(dir: &Path, info: SweepInfo, set: RowSet) -> Result<SweepFiles> {
    let path = dir.join(ROWS_FILE);
    let (_, index, _) = scan(&path, set)?;
    if index.count() != set.len() {
        return Err(Error::Usage(format!(
            "{}: {} of the sweep's {} rows are missing",
            path.display(),
            set.len() - index.count(),
            set.len()
        )));
    }
    let rows = StreamedRows { info, index, path };
    let json = dir.join("sweep.json");
    write_streamed(&json, |w| {
        serde_json::to_writer_pretty(
            &mut *w,
            &StreamedDoc {
                sweep: &rows.info,
                rows: &rows,
            },
        )
        .map_err(|e| Error::Usage(format!("{}: {e}", json.display())))?;
        w.write_all(b"\n").map_err(io(&json))
    })?;
    let csv = dir.join("sweep.csv");
    write_streamed(&csv, |w| {
        w.write_all(csv_header(&rows.info.spec).as_bytes())
            .map_err(io(&csv))?;
        rows.for_each_row(&mut |row| w.write_all(csv_row(row).as_bytes()).map_err(io(&csv)))
    })?;
    Ok(SweepFiles { json, csv, rows })
}

/// What a sweep into a folder wrote, and its rows for the figure.
pub struct SweepFiles {
    /// `sweep.json`.
    pub json: PathBuf,
    /// `sweep.csv`.
    pub csv: PathBuf,
    /// The rows both hold, streamed from `rows.jsonl`.
    pub rows: StreamedRows,
}
