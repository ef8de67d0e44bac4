//! A structure-aware fuzz harness on stable Rust: mutated scenario TOML, `--set` strings, URDF
//! XML, mesh files (OBJ, binary and ASCII STL), map files (ROS YAML, PGM, MovingAI `.map`) and
//! robot logs (CSV, MCAP with and without compressed chunks, rosbag2 SQLite) fed to pathreel's
//! entry points, each case with a time limit. Shared by `cargo run --release
//! --example fuzz` and the test suite.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use pathreel::model::{LoadOptions, RobotModel};
use pathreel::sim::build_robot;
use pathreel::{Mode, Plan, RobotKind, RunSpec, Scenario};
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a run of the harness found.
#[derive(Debug, Default)]
pub struct Findings {
    pub cases: usize,
    pub panics: usize,
    pub hangs: usize,
    /// Inputs the entry points accepted (and so went on to plan, run or build).
    pub accepted: usize,
    /// Where each offending input was saved.
    pub saved: Vec<PathBuf>,
}

/// The kinds of input, taken in turn.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Scenario,
    Set,
    Urdf,
    Obj,
    StlBinary,
    StlAscii,
    RosYaml,
    Pgm,
    MovingAi,
    CsvLog,
    McapLog,
    Db3Log,
}

const KINDS: [Kind; 12] = [
    Kind::Scenario,
    Kind::Set,
    Kind::Urdf,
    Kind::Obj,
    Kind::StlBinary,
    Kind::StlAscii,
    Kind::RosYaml,
    Kind::Pgm,
    Kind::MovingAi,
    Kind::CsvLog,
    Kind::McapLog,
    Kind::Db3Log,
];

/// One input: its kind and bytes.
struct Case {
    kind: Kind,
    bytes: Vec<u8>,
}

/// Runs `cases` cases from `seed`, each limited to `limit`; offending inputs go to `out`.
pub fn run(cases: usize, seed: u64, limit: Duration, out: &Path) -> Findings {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let seeds = Seeds::load();
    let mut findings = Findings::default();
    let scratch = tempfile::tempdir().expect("a temporary folder for mesh cases");
    // The panics are counted here, not printed by the default hook.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for index in 0..cases {
        let kind = KINDS[index % KINDS.len()];
        let case = Case {
            kind,
            bytes: seeds.mutate(kind, &mut rng),
        };
        findings.cases += 1;
        let dir = scratch.path().to_path_buf();
        let bytes = case.bytes.clone();
        let (sender, receiver) = mpsc::channel();
        std::thread::spawn(move || {
            let outcome = std::panic::catch_unwind(|| feed(kind, &bytes, &dir, index));
            let _ = sender.send(outcome.map_err(|payload| panic_message(payload.as_ref())));
        });
        let verdict = match receiver.recv_timeout(limit) {
            Ok(Ok(accepted)) => {
                findings.accepted += usize::from(accepted);
                None
            }
            Ok(Err(message)) => {
                findings.panics += 1;
                Some(format!("panic: {message}"))
            }
            Err(_) => {
                findings.hangs += 1;
                Some(format!("no answer in {limit:?}"))
            }
        };
        if let Some(why) = verdict {
            if let Some(path) = save(out, index, &case, &why) {
                findings.saved.push(path);
            }
            if findings.hangs >= 5 {
                break;
            }
        }
    }
    std::panic::set_hook(hook);
    findings
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

fn save(out: &Path, index: usize, case: &Case, why: &str) -> Option<PathBuf> {
    std::fs::create_dir_all(out).ok()?;
    let extension = match case.kind {
        Kind::Scenario => "toml",
        Kind::Set => "set.txt",
        Kind::Urdf => "urdf",
        Kind::Obj => "obj",
        Kind::StlBinary | Kind::StlAscii => "stl",
        Kind::RosYaml => "yaml",
        Kind::Pgm => "pgm",
        Kind::MovingAi => "map",
        Kind::CsvLog => "csv",
        Kind::McapLog => "mcap",
        Kind::Db3Log => "db3",
    };
    let path = out.join(format!("case_{index:06}.{extension}"));
    std::fs::write(&path, &case.bytes).ok()?;
    std::fs::write(path.with_extension("why.txt"), why).ok()?;
    Some(path)
}

/// Feeds one input to the entry points a user's input reaches; true when they accepted it.
/// Errors are fine; panics and hangs are not.
fn feed(kind: Kind, bytes: &[u8], dir: &Path, index: usize) -> bool {
    match kind {
        Kind::Scenario => {
            let text = String::from_utf8_lossy(bytes);
            let mut scenario = Scenario::article().expect("the default scenario loads");
            let accepted = scenario.merge_toml("fuzz.toml", &text).is_ok();
            if accepted {
                exercise(&scenario);
            }
            accepted
        }
        Kind::Set => {
            let text = String::from_utf8_lossy(bytes).into_owned();
            match Scenario::load(None, &[text]) {
                Ok(scenario) => {
                    exercise(&scenario);
                    true
                }
                Err(_) => false,
            }
        }
        Kind::Urdf => {
            let text = String::from_utf8_lossy(bytes);
            let path = dir.join("robot.urdf");
            let Ok(model) = RobotModel::from_str(&text, &path, &LoadOptions::default()) else {
                return false;
            };
            {
                let _ = model.drive_wheels(None);
                let _ = model.missing_visual_meshes();
                let mut scenario = Scenario::article().expect("the default scenario loads");
                scenario.physics.settle_s = 0.05;
                if let Ok(plan) = Plan::from_scenario(&scenario) {
                    let start = plan.start_pose();
                    if let Ok(mut robot) =
                        pathreel::sim::HuskyRobot::new(&model, &plan, &scenario, start)
                    {
                        use pathreel::sim::Robot;
                        robot.set_wheels(pathreel::planar::WheelSpeeds {
                            left: 0.5,
                            right: -0.5,
                        });
                        let _ = robot.advance(0.05);
                        let _ = robot.pose();
                    }
                }
            }
            true
        }
        Kind::Obj | Kind::StlBinary | Kind::StlAscii => {
            let extension = if matches!(kind, Kind::Obj) {
                "obj"
            } else {
                "stl"
            };
            let path = dir.join(format!("mesh_{index}.{extension}"));
            let accepted = std::fs::write(&path, bytes).is_ok()
                && pathreel::model::mesh::load_mesh(&path).is_ok();
            let _ = std::fs::remove_file(&path);
            accepted
        }
        Kind::RosYaml | Kind::Pgm => {
            // A folder per case: the YAML and the image it names side by side.
            let case_dir = dir.join(format!("map_{index}"));
            let (yaml, pgm) = match kind {
                Kind::RosYaml => (bytes.to_vec(), seed_pgm(index.is_multiple_of(2))),
                _ => (SEED_YAML.as_bytes().to_vec(), bytes.to_vec()),
            };
            let written = std::fs::create_dir_all(&case_dir).is_ok()
                && std::fs::write(case_dir.join("map.yaml"), yaml).is_ok()
                && std::fs::write(case_dir.join("map.pgm"), pgm).is_ok();
            let accepted = written && plan_on_map_file(&case_dir.join("map.yaml"));
            let _ = std::fs::remove_dir_all(&case_dir);
            accepted
        }
        Kind::MovingAi => {
            let path = dir.join(format!("grid_{index}.map"));
            let accepted = std::fs::write(&path, bytes).is_ok() && plan_on_map_file(&path);
            let _ = std::fs::remove_file(&path);
            accepted
        }
        Kind::CsvLog | Kind::McapLog | Kind::Db3Log => {
            let (extension, topic) = match kind {
                Kind::CsvLog => ("csv", None),
                Kind::McapLog => ("mcap", Some(SEED_MCAP_TOPIC)),
                _ => ("db3", Some("/odom")),
            };
            let path = dir.join(format!("log_{index}.{extension}"));
            let accepted = std::fs::write(&path, bytes).is_ok() && replay_log(&path, topic);
            let _ = std::fs::remove_file(&path);
            accepted
        }
    }
}

/// The topic of the seed MCAP's one run.
const SEED_MCAP_TOPIC: &str = "/runs/fuzz/odom";

/// Replays a log file as a logged run on the article's map (and as a `/tf` run where it is a
/// bag); true when it replayed.
fn replay_log(path: &Path, topic: Option<&str>) -> bool {
    let scenario = Scenario::article().expect("the default scenario loads");
    let mut spec = RunSpec::new("fuzz", RobotKind::Ideal, Mode::Log, &[]);
    spec.log = Some(path.display().to_string());
    spec.topic = topic.map(String::from);
    spec.log_gap_s = Some(0.2);
    let accepted = pathreel::run::execute(&spec, &scenario).is_ok();
    if topic.is_some() {
        spec.topic = Some("/tf".into());
        spec.log_child_frame = Some("fuzz/base_link".into());
        let _ = pathreel::run::execute(&spec, &scenario);
    }
    accepted
}

/// A short closed-loop run of the ideal robot on the article's map, as a record labelled
/// `fuzz`.
fn seed_record() -> pathreel::Record {
    let scenario = Scenario::article().expect("the default scenario loads");
    let spec = RunSpec::new("fuzz", RobotKind::Ideal, Mode::Closed, &[]);
    let mut record = pathreel::run::execute(&spec, &scenario).expect("the article runs");
    record.trace.samples.truncate(30);
    record
}

/// A CSV log: a pose a line, columns in a user's order.
fn seed_csv(record: &pathreel::Record) -> Vec<u8> {
    let mut text = String::from("# a robot's log\nstamp,x,y,yaw_deg,t,extra\n");
    for s in &record.trace.samples {
        text.push_str(&format!(
            "{},{},{},{},{},z\n",
            s.t_s + 1.7e9,
            s.pose.x,
            s.pose.y,
            s.pose.yaw.to_degrees(),
            s.t_s
        ));
    }
    text.into_bytes()
}

/// A rosbag2 SQLite file (schema version 4) with the record's poses as Odometry on /odom and
/// the definitions table.
fn seed_db3(record: &pathreel::Record) -> Vec<u8> {
    let file = tempfile::NamedTempFile::new().expect("a temporary file");
    {
        let db = rusqlite::Connection::open(file.path()).expect("SQLite opens a new file");
        db.execute_batch(
            "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
             INSERT INTO schema VALUES (4, 'humble');
             CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
               serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
               type_description_hash TEXT NOT NULL);
             CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
               encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL,
               type_description_hash TEXT NOT NULL);
             CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
               timestamp INTEGER NOT NULL, data BLOB NOT NULL);",
        )
        .expect("the rosbag2 tables");
        let odometry = pathreel::logs::msgs::ODOMETRY;
        db.execute(
            "INSERT INTO topics VALUES (1, '/odom', ?1, 'cdr', '', '')",
            [odometry],
        )
        .expect("a topic");
        db.execute(
            "INSERT INTO message_definitions VALUES (1, ?1, 'ros2msg', ?2, '')",
            [odometry, &pathreel::logs::msgs::schema(odometry)],
        )
        .expect("a definition");
        for s in &record.trace.samples {
            let ns = (s.t_s * 1e9).round() as i64;
            let data =
                pathreel::logs::msgs::encode_odometry(ns, "odom", "base_link", s.pose, [0.0, 0.0]);
            db.execute(
                "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)",
                rusqlite::params![ns, data],
            )
            .expect("a message");
        }
    }
    std::fs::read(file.path()).expect("the SQLite file reads back")
}

/// Whether each unmutated log seed replays (CSV, both MCAPs, SQLite).
pub fn log_seeds_replay(dir: &Path) -> Vec<bool> {
    let seeds = LogSeeds::make();
    let mut all = vec![feed(Kind::CsvLog, &seeds.csv, dir, 0)];
    all.extend(seeds.mcaps.iter().map(|m| feed(Kind::McapLog, m, dir, 1)));
    all.push(feed(Kind::Db3Log, &seeds.db3, dir, 2));
    all
}

/// The log inputs mutations start from.
struct LogSeeds {
    csv: Vec<u8>,
    /// Uncompressed and zstd chunks.
    mcaps: Vec<Vec<u8>>,
    db3: Vec<u8>,
}

impl LogSeeds {
    fn make() -> Self {
        let record = seed_record();
        let records = std::slice::from_ref(&record);
        let mcaps = [false, true]
            .into_iter()
            .map(|compressed| {
                pathreel::export::mcap_bytes(records, compressed)
                    .expect("the seed exports")
                    .0
            })
            .collect();
        LogSeeds {
            csv: seed_csv(&record),
            mcaps,
            db3: seed_db3(&record),
        }
    }
}

/// Plans on a map file: the file as written, the article's other keys, a start and goal in
/// metres that are free on the seed maps, no forbidden zone and a little wall cost (the seeds
/// are small); true when it planned.
fn plan_on_map_file(path: &Path) -> bool {
    let mut scenario = Scenario::article().expect("the default scenario loads");
    scenario.map.file = Some(path.display().to_string());
    scenario.map.rows.clear();
    scenario.map.start = Some([0.05, 0.05]);
    scenario.map.goal = Some([1.45, 0.65]);
    scenario.map.cell_size_m = 0.1;
    scenario.planner.inflation_radius_m = Some(0.0);
    scenario.planner.cost_radius_m = Some(0.3);
    match Plan::from_scenario(&scenario) {
        Ok(plan) => {
            let _ = plan.start_pose();
            true
        }
        Err(_) => false,
    }
}

/// A small valid PGM, P5 or P2: a free floor with a wall across it.
fn seed_pgm(ascii: bool) -> Vec<u8> {
    let (w, h) = (24, 16);
    let value = |r: usize, c: usize| if c == 12 && r > 3 { 0u8 } else { 254 };
    if ascii {
        let mut text = format!("P2\n# a comment\n{w} {h}\n255\n");
        for r in 0..h {
            let row: Vec<String> = (0..w).map(|c| value(r, c).to_string()).collect();
            text.push_str(&row.join(" "));
            text.push('\n');
        }
        text.into_bytes()
    } else {
        let mut bytes = format!("P5\n{w} {h}\n255\n").into_bytes();
        bytes.extend((0..h).flat_map(|r| (0..w).map(move |c| value(r, c))));
        bytes
    }
}

/// Whether each unmutated map seed plans (a YAML beside a P2 and a P5 image, each image under
/// the seed YAML, the MovingAI map): the mutations start from inputs that get through.
pub fn map_seeds_plan(dir: &Path) -> Vec<bool> {
    vec![
        feed(Kind::RosYaml, SEED_YAML.as_bytes(), dir, 0),
        feed(Kind::RosYaml, SEED_YAML.as_bytes(), dir, 1),
        feed(Kind::Pgm, &seed_pgm(false), dir, 2),
        feed(Kind::Pgm, &seed_pgm(true), dir, 3),
        feed(Kind::MovingAi, SEED_MOVINGAI.as_bytes(), dir, 4),
    ]
}

const SEED_YAML: &str = "image: map.pgm\nmode: trinary\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n\
    negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

const SEED_MOVINGAI: &str = "type octile\nheight 8\nwidth 16\nmap\n\
    ................\n........@@......\n..T.....@@......\n........@@..S...\n\
    ....W...........\n.......G........\nOOOO............\n................\n";

/// What a loaded scenario leads to: its plan, each run's scenario, and a short drive of the
/// ideal robot (open and closed loop, bounded to a few thousand control ticks).
fn exercise(scenario: &Scenario) {
    let Ok(plan) = Plan::from_scenario(scenario) else {
        return;
    };
    for spec in &scenario.runs {
        let _ = spec.scenario(scenario).map(|s| Plan::from_scenario(&s));
        let _ = scenario.colour_of(spec);
    }
    let mut bounded = scenario.clone();
    bounded.control.timeout_s = bounded
        .control
        .timeout_s
        .min(4000.0 / bounded.control.rate_hz);
    for mode in [Mode::Open, Mode::Closed, Mode::Odometry] {
        if let Ok(mut robot) = build_robot(RobotKind::Ideal, &bounded, &plan) {
            let _ = pathreel::run(robot.as_mut(), &plan, &bounded, mode);
        }
    }
    let _ = RunSpec::new("fuzz", RobotKind::Ideal, Mode::Closed, &[]);
}

/// The inputs mutations start from.
struct Seeds {
    scenarios: Vec<String>,
    urdfs: Vec<String>,
    objs: Vec<String>,
    keys: Vec<String>,
    logs: LogSeeds,
}

impl Seeds {
    fn load() -> Self {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let read_all = |dir: &str, ext: &str| -> Vec<String> {
            let mut texts: Vec<(PathBuf, String)> = std::fs::read_dir(root.join(dir))
                .map(|entries| {
                    entries
                        .flatten()
                        .map(|e| e.path())
                        .filter(|p| p.extension().is_some_and(|e| e == ext))
                        .filter_map(|p| std::fs::read_to_string(&p).ok().map(|t| (p, t)))
                        .collect()
                })
                .unwrap_or_default();
            texts.sort();
            texts.into_iter().map(|(_, t)| t).collect()
        };
        let scenarios = read_all("assets/scenarios", "toml");
        let mut urdfs = read_all("tests/fixtures/robots", "urdf");
        urdfs.push(pathreel::model::BUILTIN_HUSKY_URDF.to_string());
        let objs = read_all("assets/husky/meshes", "obj");
        let keys = Scenario::article()
            .map(|s| {
                s.to_toml()
                    .lines()
                    .scan(String::new(), |section, line| {
                        if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']'))
                        {
                            *section = name.to_string();
                            return Some(None);
                        }
                        Some(
                            line.split_once(" = ")
                                .map(|(k, _)| format!("{section}.{k}")),
                        )
                    })
                    .flatten()
                    .collect()
            })
            .unwrap_or_default();
        Seeds {
            scenarios,
            urdfs,
            objs,
            keys,
            logs: LogSeeds::make(),
        }
    }

    fn mutate(&self, kind: Kind, rng: &mut ChaCha8Rng) -> Vec<u8> {
        match kind {
            Kind::Scenario => {
                mutate_text(pick::<String>(&self.scenarios, rng), rng, TOML_TOKENS).into_bytes()
            }
            Kind::Set => self.set_string(rng).into_bytes(),
            Kind::Urdf => {
                mutate_text(pick::<String>(&self.urdfs, rng), rng, XML_TOKENS).into_bytes()
            }
            Kind::Obj => mutate_text(pick::<String>(&self.objs, rng), rng, OBJ_TOKENS).into_bytes(),
            Kind::StlBinary => binary_stl(rng),
            Kind::StlAscii => ascii_stl(rng).into_bytes(),
            Kind::RosYaml => mutate_text(SEED_YAML, rng, YAML_TOKENS).into_bytes(),
            Kind::Pgm => mutate_bytes(&seed_pgm(rng.random_range(0..2) == 0), rng),
            Kind::MovingAi => mutate_text(SEED_MOVINGAI, rng, MOVINGAI_TOKENS).into_bytes(),
            Kind::CsvLog => {
                mutate_text(&String::from_utf8_lossy(&self.logs.csv), rng, CSV_TOKENS).into_bytes()
            }
            Kind::McapLog => mutate_bytes(pick::<Vec<u8>>(&self.logs.mcaps, rng), rng),
            Kind::Db3Log => mutate_bytes(&self.logs.db3, rng),
        }
    }

    fn set_string(&self, rng: &mut ChaCha8Rng) -> String {
        let key = match rng.random_range(0..10) {
            0 => "control.nosuch".to_string(),
            1 => "nodot".to_string(),
            2 => String::new(),
            _ => pick(self.keys.as_slice(), rng).clone(),
        };
        let value = random_value(rng);
        match rng.random_range(0..12) {
            0 => key,
            1 => format!("{key}=={value}"),
            _ => format!("{key}={value}"),
        }
    }
}

fn pick<'a, T>(items: &'a [T], rng: &mut ChaCha8Rng) -> &'a T {
    items.choose(rng).expect("seed inputs exist")
}

const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "0.5",
    "-0.5",
    "1e-320",
    "1e308",
    "-1e308",
    "inf",
    "-inf",
    "nan",
    "1e9",
    "86400",
    "86401",
    "9999999999999999999",
    "-9999999999999999999",
    "240",
    "20",
    "7",
    "0.05",
    "1000",
    "1e-9",
    "3.0",
    "180",
    "181",
    "360",
    "4294967296",
];
const TOML_TOKENS: &[&str] = &[
    "[[runs]]",
    "[control]",
    "[map]",
    "[physics]",
    "[robot]",
    "=",
    "\"",
    "[",
    "]",
    ",",
    "#",
    "label = \"x\"",
    "robot = \"husky\"",
    "robot = \"ideal\"",
    "mode = \"open\"",
    "mode = \"odometry\"",
    "set = [\"control.k_omega=5\"]",
    "colour = \"#123456\"",
    "follower = \"stanley\"",
    "follower = \"pure_pursuit\"",
    "goal_heading_deg = 90",
    "rows = [\"SG\"]",
    "rows = [\"S#G\"]",
    "rows = []",
    "cell_size_m = 0.05",
    "\"S..G\"",
    "~",
    "\n",
    "true",
    "false",
];
const XML_TOKENS: &[&str] = &[
    "<",
    ">",
    "/>",
    "</link>",
    "</joint>",
    "<link name=\"x\"/>",
    "type=\"continuous\"",
    "type=\"revolute\"",
    "type=\"fixed\"",
    "type=\"prismatic\"",
    "<axis xyz=\"0 0 0\"/>",
    "<origin xyz=\"nan 0 0\"/>",
    "<mass value=\"0\"/>",
    "<mass value=\"-1\"/>",
    "<cylinder radius=\"0\" length=\"0\"/>",
    "<box size=\"0 0 0\"/>",
    "<sphere radius=\"-1\"/>",
    "<mesh filename=\"package://x/y.stl\"/>",
    "<mesh filename=\"missing.obj\"/>",
    "$(optenv X 1 2 3)",
    "$(env NOPE)",
    "rgba=\"1 1 1\"",
    "\"",
    "=",
    "&amp;",
    "&bogus;",
];
const OBJ_TOKENS: &[&str] = &[
    "v 0 0 0",
    "v nan 1 2",
    "v 1e308 1e308 1e308",
    "f 1 2 3",
    "f 1 2",
    "f -1 -2 -3",
    "f 99999 1 2",
    "f 0 0 0",
    "vn 0 0 1",
    "vt 0 0",
    "f 1/1/1 2/2/2 3/3/3",
    "o x",
    "g",
    "#",
    "mtllib x.mtl",
    "usemtl x",
    "\n",
];

const YAML_TOKENS: &[&str] = &[
    "image: missing.pgm\n",
    "image: map.yaml\n",
    "image: /dev/null\n",
    "image:\n",
    "resolution: 0\n",
    "resolution: -0.05\n",
    "origin: [1, 2]\n",
    "origin: [0, 0, 1.57]\n",
    "origin: [nan, 0, 0]\n",
    "negate: 1\n",
    "negate: true\n",
    "negate: maybe\n",
    "mode: scale\n",
    "mode: raw\n",
    "mode: other\n",
    "occupied_thresh: 2\n",
    "free_thresh: 0.9\n",
    ":",
    "- ",
    "[",
    "]",
    "{",
    "&a",
    "*a",
    "\n",
    "\"",
];
const CSV_TOKENS: &[&str] = &[
    ",",
    "\n",
    "t,x,y,yaw\n",
    "yaw",
    "nan",
    "inf",
    "-1e308",
    "1e309",
    "\"",
    "#",
    "0",
    "-0.5",
    "t_s,x_m,y_m,yaw_rad\n",
    "\r\n",
];

const MOVINGAI_TOKENS: &[&str] = &[
    "type octile\n",
    "type hex\n",
    "height 0\n",
    "height 99999\n",
    "width 3\n",
    "map\n",
    "@",
    "T",
    "S",
    "W",
    "G",
    ".",
    "?",
    "\n",
    "\r\n",
];

/// Bytes flipped, cut, repeated or overwritten with header-like text: broken images.
fn mutate_bytes(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut bytes = seed.to_vec();
    for _ in 0..rng.random_range(1..6) {
        if bytes.is_empty() {
            bytes.extend_from_slice(b"P5\n");
        }
        let at = rng.random_range(0..bytes.len());
        match rng.random_range(0..6) {
            0 => bytes[at] = rng.random(),
            1 => bytes.truncate(at),
            2 => {
                let tail = bytes[at..].to_vec();
                bytes.extend_from_slice(&tail);
            }
            3 => {
                let text: &[u8] = [
                    b"P5\n".as_slice(),
                    b"P2\n",
                    b"P6\n",
                    b"65535\n",
                    b"99999 99999\n",
                    b"0 0\n",
                    b"-1\n",
                    b"# c\n",
                ][rng.random_range(0..8)];
                bytes.splice(at..at, text.iter().copied());
            }
            4 => bytes
                .drain(at..(at + rng.random_range(1..16)).min(bytes.len()))
                .for_each(drop),
            _ => bytes.insert(at, b' '),
        }
    }
    bytes
}

fn random_value(rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..8) {
        0 => format!(
            "{}",
            rng.random::<f64>() * 10f64.powi(rng.random_range(-6..12))
        ),
        1 => format!("-{}", rng.random::<u32>()),
        2 => format!("\"{}\"", pick(TOML_TOKENS, rng)),
        3 => format!("[{}, {}]", pick(NUMBERS, rng), pick(NUMBERS, rng)),
        4 => pick(TOML_TOKENS, rng).to_string(),
        5 => "[\"S.\", \".G\"]".to_string(),
        _ => pick(NUMBERS, rng).to_string(),
    }
}

/// 1 to 4 mutations of `text`: numbers replaced by edge cases, lines dropped, doubled or
/// swapped, tokens of the format inserted, a character replaced, or the text cut short.
fn mutate_text(text: &str, rng: &mut ChaCha8Rng, tokens: &[&str]) -> String {
    let mut text = text.to_string();
    for _ in 0..rng.random_range(1..=4) {
        text = match rng.random_range(0..8) {
            0 | 1 => replace_number(&text, rng),
            2 => {
                let mut lines: Vec<&str> = text.lines().collect();
                if !lines.is_empty() {
                    let i = rng.random_range(0..lines.len());
                    lines.remove(i);
                }
                lines.join("\n")
            }
            3 => {
                let mut lines: Vec<&str> = text.lines().collect();
                if !lines.is_empty() {
                    let i = rng.random_range(0..lines.len());
                    let line = lines[i];
                    lines.insert(i, line);
                }
                lines.join("\n")
            }
            4 => {
                let mut lines: Vec<&str> = text.lines().collect();
                if lines.len() > 1 {
                    let (a, b) = (
                        rng.random_range(0..lines.len()),
                        rng.random_range(0..lines.len()),
                    );
                    lines.swap(a, b);
                }
                lines.join("\n")
            }
            5 => {
                let at = char_boundary(&text, rng.random_range(0..=text.len()));
                let mut t = text.clone();
                t.insert_str(at, pick::<&str>(tokens, rng));
                t
            }
            6 => {
                let at = char_boundary(&text, rng.random_range(0..=text.len()));
                text[..at].to_string()
            }
            _ => {
                let at = char_boundary(&text, rng.random_range(0..=text.len()));
                let mut t = text.clone();
                if at < t.len() {
                    let end = char_boundary(&t, at + 1);
                    t.replace_range(
                        at..end.max(at),
                        &char::from(rng.random_range(32u8..127)).to_string(),
                    );
                }
                t
            }
        };
    }
    text
}

fn char_boundary(text: &str, mut at: usize) -> usize {
    at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    at
}

/// Replaces one number in `text` (a run of digits, signs, dots and exponents) with an edge case.
fn replace_number(text: &str, rng: &mut ChaCha8Rng) -> String {
    let starts: Vec<usize> = text
        .char_indices()
        .filter(|&(i, c)| {
            c.is_ascii_digit() && (i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
        })
        .map(|(i, _)| i)
        .collect();
    let Some(&start) = starts.choose(rng) else {
        return text.to_string();
    };
    let end = text[start..]
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-' || c == '+'))
        .map_or(text.len(), |n| start + n);
    format!("{}{}{}", &text[..start], pick(NUMBERS, rng), &text[end..])
}

fn random_f32(rng: &mut ChaCha8Rng) -> f32 {
    match rng.random_range(0..10) {
        0 => f32::NAN,
        1 => f32::INFINITY,
        2 => 0.0,
        3 => 1e30,
        _ => rng.random_range(-2.0..2.0),
    }
}

/// A binary STL: a header, a triangle count that may lie, and random triangles, maybe cut short.
fn binary_stl(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let triangles = rng.random_range(0..20u32);
    let claimed = if rng.random_bool(0.2) {
        rng.random::<u32>()
    } else {
        triangles
    };
    let mut bytes = vec![0u8; 80];
    bytes.extend_from_slice(&claimed.to_le_bytes());
    for _ in 0..triangles {
        for _ in 0..12 {
            bytes.extend_from_slice(&random_f32(rng).to_le_bytes());
        }
        bytes.extend_from_slice(&[0, 0]);
    }
    if rng.random_bool(0.2) {
        let cut = rng.random_range(0..=bytes.len());
        bytes.truncate(cut);
    }
    bytes
}

/// An ASCII STL with random facets, sometimes missing keywords or numbers.
fn ascii_stl(rng: &mut ChaCha8Rng) -> String {
    let mut text = String::from("solid fuzz\n");
    for _ in 0..rng.random_range(0..10) {
        text.push_str(&format!(
            "facet normal {} {} {}\n outer loop\n",
            random_f32(rng),
            random_f32(rng),
            random_f32(rng)
        ));
        for _ in 0..rng.random_range(0..5) {
            text.push_str(&format!(
                "  vertex {} {} {}\n",
                random_f32(rng),
                random_f32(rng),
                random_f32(rng)
            ));
        }
        text.push_str(" endloop\nendfacet\n");
    }
    if rng.random_bool(0.8) {
        text.push_str("endsolid fuzz\n");
    }
    if rng.random_bool(0.3) {
        text = mutate_text(&text, rng, &["facet", "vertex", "endloop", "nan", "\n"]);
    }
    text
}

#[allow(dead_code)]
/// Wall time of a run (for the example's summary).
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, Duration) {
    let started = Instant::now();
    let value = f();
    (value, started.elapsed())
}
