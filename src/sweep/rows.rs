//! A sweep's rows on disk as they finish: `DIR/rows.jsonl`, a header line naming the sweep,
//! then one JSON line per finished row in finishing order, each flushed and synced before the
//! next. A killed sweep loses at most the rows that were running; `--resume` reads the file,
//! drops a torn last line, and runs only the rows it lacks. `sweep.json`, `sweep.csv` and
//! `sweep.png` are written from the file at the end, in row order, streamed, so the rows are
//! never all in memory as documents.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{RowResult, SweepDoc, SweepInfo, csv_header, csv_row};
use crate::error::{Error, Result};
use crate::output::temporary_path;

/// The rows file in a sweep's output folder.
pub const ROWS_FILE: &str = "rows.jsonl";

/// The first line of a rows file.
#[derive(Debug, Serialize, Deserialize)]
struct Header {
    pathreel_sweep_rows: u32,
    sweep: SweepInfo,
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
            .map(|v| format!("{}={}", v.key, v.values.join(",")))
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

/// Where a row's line is in the rows file: (row index, offset, length).
type Line = (usize, u64, usize);

/// The rows of an existing rows file: each complete line's row index, offset and length, and
/// where the last complete line ends.
fn scan(path: &Path) -> Result<(Header, Vec<Line>, u64)> {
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
    let mut rows = Vec::new();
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
        rows.push((row.row.index, at, read));
        at += read as u64;
    }
    Ok((header, rows, at))
}

impl RowsFile {
    /// Opens `dir/rows.jsonl` for the sweep `info`: with `resume`, the rows it already holds
    /// (refusing another sweep's file, dropping a torn last line); without, a new file.
    pub fn open(dir: &Path, info: &SweepInfo, resume: bool) -> Result<(RowsFile, HashSet<usize>)> {
        crate::output::ensure_writable_dir(dir)?;
        let path = dir.join(ROWS_FILE);
        let mut done = HashSet::new();
        if resume && path.exists() {
            let (header, rows, end) = scan(&path)?;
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
            done.extend(rows.iter().map(|r| r.0));
            let mut file = file;
            file.seek(SeekFrom::End(0)).map_err(io(&path))?;
            return Ok((RowsFile { file, path }, done));
        }
        let header = serde_json::to_string(&Header {
            pathreel_sweep_rows: 1,
            sweep: info.clone(),
        })
        .map_err(|e| Error::Usage(e.to_string()))?;
        let mut file = File::create(&path).map_err(io(&path))?;
        file.write_all(format!("{header}\n").as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(io(&path))?;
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

/// The rows of `dir/rows.jsonl`, read back one at a time in row order.
struct Rows {
    file: File,
    /// Sorted by row index.
    lines: Vec<Line>,
    path: PathBuf,
}

impl Rows {
    fn read(&self, (_, offset, len): Line) -> Result<RowResult> {
        let mut buffer = vec![0; len];
        let mut file = &self.file;
        file.seek(SeekFrom::Start(offset))
            .and_then(|_| file.read_exact(&mut buffer))
            .map_err(io(&self.path))?;
        serde_json::from_slice(&buffer).map_err(|e| {
            Error::Usage(format!(
                "{}: a row cannot be read back: {e}",
                self.path.display()
            ))
        })
    }
}

impl Serialize for Rows {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::{Error as _, SerializeSeq};
        let mut seq = serializer.serialize_seq(Some(self.lines.len()))?;
        for &line in &self.lines {
            seq.serialize_element(&self.read(line).map_err(S::Error::custom)?)?;
        }
        seq.end()
    }
}

/// The document `sweep --json` prints, with its rows streamed from the rows file.
#[derive(Serialize)]
struct StreamedDoc<'a> {
    sweep: &'a SweepInfo,
    rows: &'a Rows,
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
/// byte-identical to writing the whole document (every row of `expected` must be there), and
/// returns the document for the figure (`sweep.png`, which the caller draws).
pub fn write_outputs(dir: &Path, info: &SweepInfo, expected: &[usize]) -> Result<SweepFiles> {
    let path = dir.join(ROWS_FILE);
    let (_, mut lines, _) = scan(&path)?;
    lines.sort_by_key(|l| l.0);
    lines.dedup_by_key(|l| l.0);
    let have: Vec<usize> = lines.iter().map(|l| l.0).collect();
    if have != expected {
        let missing = expected
            .iter()
            .filter(|i| have.binary_search(i).is_err())
            .count();
        return Err(Error::Usage(format!(
            "{}: {missing} of the sweep's {} rows are missing",
            path.display(),
            expected.len()
        )));
    }
    let rows = Rows {
        file: File::open(&path).map_err(io(&path))?,
        lines,
        path: path.clone(),
    };
    let json = dir.join("sweep.json");
    write_streamed(&json, |w| {
        serde_json::to_writer_pretty(
            &mut *w,
            &StreamedDoc {
                sweep: info,
                rows: &rows,
            },
        )
        .map_err(|e| Error::Usage(format!("{}: {e}", json.display())))?;
        w.write_all(b"\n").map_err(io(&json))
    })?;
    let csv = dir.join("sweep.csv");
    write_streamed(&csv, |w| {
        w.write_all(csv_header(&info.spec).as_bytes())
            .map_err(io(&csv))?;
        for &line in &rows.lines {
            w.write_all(csv_row(&rows.read(line)?).as_bytes())
                .map_err(io(&csv))?;
        }
        Ok(())
    })?;
    // The figure needs every row at once (its values and metrics, a few hundred bytes each).
    let mut all = Vec::with_capacity(rows.lines.len());
    for &line in &rows.lines {
        all.push(rows.read(line)?);
    }
    Ok(SweepFiles {
        json,
        csv,
        doc: SweepDoc {
            sweep: info.clone(),
            rows: all,
        },
    })
}

/// What a sweep into a folder wrote, and its document for the figure.
pub struct SweepFiles {
    /// `sweep.json`.
    pub json: PathBuf,
    /// `sweep.csv`.
    pub csv: PathBuf,
    /// The document both hold.
    pub doc: SweepDoc,
}
