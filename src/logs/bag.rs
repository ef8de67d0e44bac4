//! ROS 2 bags: a bag folder (its `metadata.yaml` names the storage files), or one `.mcap` file
//! (read with the `mcap` crate) or `.db3` file (rosbag2's SQLite storage, read with a bundled
//! SQLite, so nothing needs installing).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A topic of a bag: its name, message type (`pkg/msg/Name`) and message count.
#[derive(Debug, Clone, PartialEq)]
pub struct Topic {
    /// The topic's name, e.g. `/odom`.
    pub name: String,
    /// Its message type, e.g. `nav_msgs/msg/Odometry`.
    pub type_name: String,
    /// How many messages it has.
    pub count: u64,
    /// The `ros2msg` definition the bag carries for the type, where it carries one.
    pub schema: Option<String>,
}

#[derive(Debug, Clone)]
enum Storage {
    Mcap(PathBuf),
    Db3(PathBuf),
}

impl Storage {
    fn path(&self) -> &Path {
        match self {
            Storage::Mcap(p) | Storage::Db3(p) => p,
        }
    }
}

/// An opened bag: its storage files, in recording order.
#[derive(Debug, Clone)]
pub struct Bag {
    files: Vec<Storage>,
}

pub(crate) fn log_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Log {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// A failure to open or read a file the scenario names: missing is the input's fault (exit 2),
/// any other failure a failure while working.
fn input_error(path: &Path, e: std::io::Error) -> Error {
    match e.kind() {
        std::io::ErrorKind::NotFound => log_error(
            path,
            "no such file: `log` is taken relative to the scenario file",
        ),
        _ => Error::io(path, e),
    }
}

/// Reads a file the scenario names (see [`input_error`]).
pub(crate) fn read_input(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| input_error(path, e))
}

/// Fails as [`read_input`] would when `path` is missing, without reading it.
fn must_exist(path: &Path) -> Result<()> {
    std::fs::metadata(path)
        .map(drop)
        .map_err(|e| input_error(path, e))
}

impl Bag {
    /// Opens a bag folder (with `metadata.yaml`) or a lone `.mcap` / `.db3` file.
    pub fn open(path: &Path) -> Result<Bag> {
        if path.is_dir() {
            return Self::open_folder(path);
        }
        let storage = match path.extension().and_then(|e| e.to_str()) {
            Some("mcap") => Storage::Mcap(path.to_path_buf()),
            Some("db3") => Storage::Db3(path.to_path_buf()),
            _ => {
                return Err(log_error(
                    path,
                    "not a ROS 2 bag: a bag is a folder with metadata.yaml, a .mcap or a .db3 \
                     file (a CSV log ends in .csv)",
                ));
            }
        };
        must_exist(path)?;
        Ok(Bag {
            files: vec![storage],
        })
    }

    fn open_folder(dir: &Path) -> Result<Bag> {
        let metadata = dir.join("metadata.yaml");
        let text = String::from_utf8(read_input(&metadata)?)
            .map_err(|_| log_error(&metadata, "not UTF-8 text"))?;
        let yaml: serde_yaml::Value = serde_yaml::from_str(&text)
            .map_err(|e| log_error(&metadata, format!("not YAML: {e}")))?;
        let info = &yaml["rosbag2_bagfile_information"];
        if info.is_null() {
            return Err(log_error(
                &metadata,
                "no `rosbag2_bagfile_information`: not a rosbag2 metadata file",
            ));
        }
        if let Some(mode) = info["compression_mode"].as_str()
            && !mode.is_empty()
        {
            return Err(log_error(
                &metadata,
                format!(
                    "the bag is compressed as a whole ({mode}, {}): decompress it first, e.g. \
                     `ros2 bag convert`; chunk-compressed MCAP is read as it is",
                    info["compression_format"].as_str().unwrap_or("?")
                ),
            ));
        }
        let storage = info["storage_identifier"].as_str().unwrap_or("");
        let files: Vec<String> = info["relative_file_paths"]
            .as_sequence()
            .map(|s| {
                s.iter()
                    .filter_map(|f| f.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        if files.is_empty() {
            return Err(log_error(
                &metadata,
                "`relative_file_paths` lists no storage file",
            ));
        }
        let files = files
            .iter()
            .map(|name| {
                let path = dir.join(name);
                match (storage, path.extension().and_then(|e| e.to_str())) {
                    ("mcap", _) | (_, Some("mcap")) => Ok(Storage::Mcap(path)),
                    ("sqlite3", _) | (_, Some("db3")) => Ok(Storage::Db3(path)),
                    _ => Err(log_error(
                        &metadata,
                        format!(
                            "storage {storage:?} of {name}: pathreel reads mcap and sqlite3 bags"
                        ),
                    )),
                }
            })
            .collect::<Result<_>>()?;
        Ok(Bag { files })
    }

    /// Every topic of the bag, in name order, with its type and message count.
    pub fn topics(&self) -> Result<Vec<Topic>> {
        let mut topics: Vec<Topic> = Vec::new();
        for file in &self.files {
            let found = match file {
                Storage::Mcap(path) => mcap_topics(path)?,
                Storage::Db3(path) => db3_topics(path)?,
            };
            for topic in found {
                match topics.iter_mut().find(|t| t.name == topic.name) {
                    Some(known) => known.count += topic.count,
                    None => topics.push(topic),
                }
            }
        }
        topics.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(topics)
    }

    /// Calls `each` with the receive time (ns) and CDR bytes of every message on `topic`, in
    /// the order the bag stores them. An error from `each` is reported with the file and the
    /// message's place.
    pub fn messages(
        &self,
        topic: &str,
        mut each: impl FnMut(i64, &[u8]) -> std::result::Result<(), String>,
    ) -> Result<()> {
        for file in &self.files {
            let path = file.path();
            let mut n = 0usize;
            let mut call = |time: i64, data: &[u8]| {
                n += 1;
                each(time, data).map_err(|e| format!("message {n} on {topic}: {e}"))
            };
            match file {
                Storage::Mcap(_) => mcap_messages(path, topic, &mut call)?,
                Storage::Db3(_) => db3_messages(path, topic, &mut call)?,
            }
        }
        Ok(())
    }
}

/// What a reader calls for each message: its receive time (ns) and CDR bytes.
type OnMessage<'a> = dyn FnMut(i64, &[u8]) -> std::result::Result<(), String> + 'a;

/// The longest record pathreel reads from an MCAP file, compressed chunks' records included:
/// far above any pose message or map, low enough that a corrupt length cannot ask for more
/// memory than a machine has.
const MAX_RECORD_BYTES: usize = 1 << 30;

fn mcap_error(path: &Path, e: &mcap::McapError, records: usize) -> Error {
    let what = match e {
        mcap::McapError::UnexpectedEof | mcap::McapError::BadFooter => {
            "truncated: it ends in the middle of a record (a recording cut off?)".to_string()
        }
        mcap::McapError::BadMagic => "not an MCAP file (its magic bytes are wrong)".to_string(),
        other => format!("corrupt MCAP: {other}"),
    };
    log_error(path, format!("{what}, after {records} records"))
}

/// A schema or channel of an MCAP file, as its records declared it.
#[derive(Default)]
struct McapTables {
    /// id → (name, encoding, definition)
    schemas: std::collections::HashMap<u16, (String, String, Vec<u8>)>,
    /// id → (topic, schema id, message encoding)
    channels: std::collections::HashMap<u16, (String, u16, String)>,
}

/// Reads an MCAP file from start to end (streamed, chunks decompressed with their CRCs
/// checked) and calls `each` with the tables so far and every message record: channel id,
/// log time (ns) and data.
fn mcap_records(
    path: &Path,
    mut each: impl FnMut(&McapTables, u16, u64, &[u8]) -> Result<()>,
) -> Result<()> {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| input_error(path, e))?;
    let mut file = std::io::BufReader::new(file);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD_BYTES)
            .with_validate_chunk_crcs(true),
    );
    let mut tables = McapTables::default();
    let mut n = 0;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| mcap_error(path, &e, n))? {
            LinearReadEvent::ReadRequest(need) => {
                let read = file
                    .read(reader.insert(need))
                    .map_err(|e| Error::io(path, e))?;
                reader.notify_read(read);
            }
            LinearReadEvent::Record { data, opcode } => {
                n += 1;
                match mcap::parse_record(opcode, data).map_err(|e| mcap_error(path, &e, n))? {
                    mcap::records::Record::Schema { header, data } => {
                        tables
                            .schemas
                            .insert(header.id, (header.name, header.encoding, data.into_owned()));
                    }
                    mcap::records::Record::Channel(channel) => {
                        tables.channels.insert(
                            channel.id,
                            (channel.topic, channel.schema_id, channel.message_encoding),
                        );
                    }
                    mcap::records::Record::Message { header, data } => {
                        if !tables.channels.contains_key(&header.channel_id) {
                            return Err(log_error(
                                path,
                                format!(
                                    "corrupt MCAP: record {n} is a message on channel {}, which \
                                     no channel record declared",
                                    header.channel_id
                                ),
                            ));
                        }
                        each(&tables, header.channel_id, header.log_time, &data)?;
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

fn mcap_topics(path: &Path) -> Result<Vec<Topic>> {
    let mut topics: Vec<Topic> = Vec::new();
    mcap_records(path, |tables, channel, _, _| {
        let (topic, schema_id, _) = &tables.channels[&channel];
        match topics.iter_mut().find(|t| &t.name == topic) {
            Some(known) => known.count += 1,
            None => {
                let schema = tables.schemas.get(schema_id);
                topics.push(Topic {
                    name: topic.clone(),
                    type_name: schema.map_or(String::new(), |s| s.0.clone()),
                    count: 1,
                    schema: schema
                        .filter(|s| s.1 == "ros2msg")
                        .map(|s| String::from_utf8_lossy(&s.2).into_owned()),
                })
            }
        }
        Ok(())
    })?;
    Ok(topics)
}

fn mcap_messages(path: &Path, topic: &str, each: &mut OnMessage) -> Result<()> {
    mcap_records(path, |tables, channel, time, data| {
        let (name, _, encoding) = &tables.channels[&channel];
        if name != topic {
            return Ok(());
        }
        if encoding != "cdr" {
            return Err(log_error(
                path,
                format!("{topic} is encoded as {encoding:?}: pathreel reads ROS 2's cdr"),
            ));
        }
        let time = i64::try_from(time).unwrap_or(i64::MAX);
        each(time, data).map_err(|e| log_error(path, e))
    })
}

fn db3_open(path: &Path) -> Result<rusqlite::Connection> {
    // SQLite opening read-only reports a missing file as a generic error: say it plainly.
    must_exist(path)?;
    rusqlite::Connection::open_with_flags(
        path,
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| db3_error(path, &e))
}

fn db3_error(path: &Path, e: &rusqlite::Error) -> Error {
    log_error(path, format!("not a readable rosbag2 SQLite file: {e}"))
}

fn db3_topics(path: &Path) -> Result<Vec<Topic>> {
    let db = db3_open(path)?;
    let fail = |e: rusqlite::Error| db3_error(path, &e);
    let has_definitions: bool = db
        .query_row(
            "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = \
             'message_definitions'",
            [],
            |row| row.get::<_, i64>(0),
        )
        .map_err(fail)?
        > 0;
    let mut statement = db
        .prepare(
            "SELECT topics.name, topics.type, topics.serialization_format, \
             (SELECT COUNT(*) FROM messages WHERE messages.topic_id = topics.id) FROM topics",
        )
        .map_err(fail)?;
    let rows = statement
        .query_map([], |row| {
            Ok((
                row.get::<_, String>(0)?,
                row.get::<_, String>(1)?,
                row.get::<_, String>(2)?,
                row.get::<_, i64>(3)?,
            ))
        })
        .map_err(fail)?;
    let mut topics = Vec::new();
    for row in rows {
        let (name, type_name, format, count) = row.map_err(fail)?;
        if format != "cdr" {
            return Err(log_error(
                path,
                format!("{name} is serialised as {format:?}: pathreel reads ROS 2's cdr"),
            ));
        }
        let schema = if has_definitions {
            db.query_row(
                "SELECT encoded_message_definition FROM message_definitions WHERE topic_type = \
                 ?1 AND encoding = 'ros2msg'",
                [&type_name],
                |row| row.get::<_, String>(0),
            )
            .ok()
            .filter(|s| !s.is_empty())
        } else {
            None
        };
        topics.push(Topic {
            name,
            type_name,
            count: count.max(0) as u64,
            schema,
        });
    }
    Ok(topics)
}

fn db3_messages(path: &Path, topic: &str, each: &mut OnMessage) -> Result<()> {
    let db = db3_open(path)?;
    let fail = |e: rusqlite::Error| db3_error(path, &e);
    let mut statement = db
        .prepare(
            "SELECT messages.timestamp, messages.data FROM messages JOIN topics ON \
             messages.topic_id = topics.id WHERE topics.name = ?1 ORDER BY messages.id",
        )
        .map_err(fail)?;
    let mut rows = statement.query([topic]).map_err(fail)?;
    while let Some(row) = rows.next().map_err(fail)? {
        let time: i64 = row.get(0).map_err(fail)?;
        let data = row.get_ref(1).map_err(fail)?;
        let data = data
            .as_blob()
            .map_err(|_| log_error(path, format!("a message on {topic} is not a blob")))?;
        each(time, data).map_err(|e| log_error(path, e))?;
    }
    Ok(())
}
