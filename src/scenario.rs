//! Scenario files: the map, the planner, controller and physics parameters of one experiment.
//!
//! The article's experiment is compiled in (`assets/scenarios/article.toml`) and is the base of every
//! other scenario: a file or a `--set KEY=VALUE` override changes only the keys it names, so a file
//! with just `[control] k_omega = 5.0` is a complete scenario. Every constant of the experiment lives
//! in that one file.
//!
//! This module owns every input type and checks every value's range; it imports nothing of the
//! rest of the crate. The map's text is turned into a grid (and checked cell by cell) by
//! [`crate::plan`], which the loader calls for validation.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// A scenario (file, embedded default or `--set` override) that cannot be used: where the values
/// came from, and what is wrong with them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {message}")]
pub struct ScenarioError {
    /// Where the bad value came from: a file, `--set`, or the embedded default.
    pub origin: String,
    /// What is wrong and what to do.
    pub message: String,
}

impl ScenarioError {
    /// An error from `origin`.
    pub fn new(origin: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError {
            origin: origin.into(),
            message: message.into(),
        }
    }
}

/// Result with a [`ScenarioError`].
pub type Result<T, E = ScenarioError> = std::result::Result<T, E>;

/// Which robot a run drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotKind {
    /// The exact kinematic model.
    Ideal,
    /// The rapier Husky of the scenario's URDF.
    Husky,
}

impl RobotKind {
    /// The name used in scenario files and on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            RobotKind::Ideal => "ideal",
            RobotKind::Husky => "husky",
        }
    }
}

/// How a run is driven: which controller, and where its pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// The plan replayed as timed wheel commands.
    Open,
    /// The follower fed the true pose every control tick.
    Closed,
    /// The follower fed a pose dead-reckoned from its own commands.
    Odometry,
    /// Not simulated: the poses a real robot logged (a CSV or a ROS 2 bag, `log = "PATH"`).
    Log,
}

impl Mode {
    /// The name used in scenario files and on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Open => "open",
            Mode::Closed => "closed",
            Mode::Odometry => "odometry",
            Mode::Log => "log",
        }
    }
}

/// The longest run (s): a day of simulated time.
pub const MAX_SIM_S: f64 = 86_400.0;
/// The most physics steps one run may take: a day at 240 Hz.
pub const MAX_PHYSICS_STEPS: f64 = 86_400.0 * 240.0;
/// The most rows, and the most columns, a map may have.
pub const MAX_MAP_SIDE: usize = 4096;

/// The embedded default scenario, as TOML text.
pub const ARTICLE_TOML: &str = include_str!("../assets/scenarios/article.toml");

/// Declares a scenario section twice: the complete struct, and a private patch where every key is
/// optional. Patches are what TOML text deserialises into, so unknown keys and wrong types are
/// reported by the TOML parser with their line and column. Keys listed under `optional` may be
/// absent from the embedded default too (TOML has no null): absent means "not asked for".
macro_rules! section {
    ($(#[$meta:meta])* $name:ident, $patch:ident, $key:literal {
        $($(#[doc = $doc:literal])* $field:ident : $ty:ty),* $(,)?
    } $(optional {
        $($(#[doc = $opt_doc:literal])* $opt:ident : $opt_ty:ty),* $(,)?
    })?) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize)]
        pub struct $name {
            $($(#[doc = $doc])* pub $field: $ty,)*
            $($(
                $(#[doc = $opt_doc])*
                #[serde(skip_serializing_if = "Option::is_none")]
                pub $opt: Option<$opt_ty>,
            )*)?
        }

        impl $name {
            /// This section's keys as (`section.key`, its doc comment), in declaration order:
            /// the source of the key reference in docs/scenarios.md.
            pub const KEYS: &'static [(&'static str, &'static str)] = &[
                $((concat!($key, ".", stringify!($field)), concat!($($doc, "\n"),*)),)*
                $($((concat!($key, ".", stringify!($opt)), concat!($($opt_doc, "\n"),*)),)*)?
            ];
        }

        #[derive(Debug, Default, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct $patch {
            $(#[serde(default)] $field: Option<$ty>,)*
            $($(#[serde(default)] $opt: Option<$opt_ty>,)*)?
        }

        impl $patch {
            fn apply(self, to: &mut $name) {
                $(if let Some(value) = self.$field { to.$field = value; })*
                $($(if let Some(value) = self.$opt { to.$opt = Some(value); })*)?
            }

            fn complete(self) -> Result<$name> {
                Ok($name {
                    $($field: self.$field.ok_or_else(|| ScenarioError::new(
                        "embedded default scenario",
                        format!("missing key `{}.{}`", $key, stringify!($field)),
                    ))?,)*
                    $($($opt: self.$opt,)*)?
                })
            }
        }
    };
}

section! {
    /// `[map]`: the grid, as ASCII art or read from a map file, and its scale.
    MapParams, MapPatch, "map" {
        /// One string per row, top row first: `.` free, `#` wall, `~` mud, `S` start, `G` goal.
        /// Empty when the map is read from `file`.
        rows: Vec<String>,
        /// Side of one square cell (m). Default 1.5. A ROS map's YAML sets its own resolution.
        cell_size_m: f64,
        /// Cost multiplier for entering a mud cell. Default 3.0.
        mud_weight: f64,
        /// What a file map's unknown cells are: `wall` (the default) or `free`.
        unknown: UnknownCells,
        /// An image map: a pixel darker than this (0–255) is a wall. Default 128.
        wall_below: f64,
    } optional {
        /// A map file, relative to the scenario file: a ROS map_server YAML, a MovingAI `.map`
        /// or a PNG image. Absent (the default): the map is `rows`.
        file: String,
        /// The file's format; absent: from its extension (`.yaml`/`.yml`, `.map`, `.png`).
        format: MapFormat,
        /// Where the runs start, in the map frame (m): overrides the `S` cell.
        start: [f64; 2],
        /// The heading the runs start with (degrees, counter-clockwise from +x); absent:
        /// facing the first waypoint.
        start_yaw_deg: f64,
        /// The goal, in the map frame (m): overrides the `G` cell.
        goal: [f64; 2],
    }
}

/// The format of a map file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapFormat {
    /// A ROS map_server YAML beside its PGM or PNG image.
    Ros,
    /// A MovingAI benchmark `.map` (`type octile`).
    Movingai,
    /// A PNG: dark pixels are walls.
    Image,
}

/// What a file map's unknown cells (neither free nor occupied) become.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UnknownCells {
    /// Unknown cells are walls.
    Wall,
    /// Unknown cells are free.
    Free,
}

section! {
    /// `[planner]`: A* options, clearance from walls and smoothing.
    PlannerParams, PlannerPatch, "planner" {
        /// Allow diagonal moves past a wall corner. Default false.
        cut_corners: bool,
        /// How fast the cost near walls decays with distance, as Nav2's `cost_scaling_factor`
        /// (1/m). Default 3.0.
        cost_scaling: f64,
        /// The extra cost factor of a cell at the forbidden zone's edge: its weight is
        /// multiplied by 1 + cost_weight·e^(−cost_scaling·(d − inflation_radius_m)). Default 4.0.
        cost_weight: f64,
    } optional {
        /// Cells nearer a wall than this (m, centre to centre) are forbidden. Absent: 0 for
        /// `map.rows`, [`FILE_MAP_INFLATION_M`] for a map file.
        inflation_radius_m: f64,
        /// Within this distance of a wall (m) the cost of a cell rises toward the wall. Absent:
        /// 0 for `map.rows`, [`FILE_MAP_COST_RADIUS_M`] for a map file.
        cost_radius_m: f64,
        /// `none` (every cell where the direction changes is a waypoint) or `line_of_sight`
        /// (the cell path shortcut wherever a straight segment stays clear). Absent: `none` for
        /// `map.rows`, `line_of_sight` for a map file.
        smoothing: Smoothing,
    }
}

/// A file map's default forbidden zone (m): the Husky's half width (0.345 m) and 0.105 m to
/// spare.
pub const FILE_MAP_INFLATION_M: f64 = 0.45;
/// A file map's default reach of the wall cost (m): far enough to keep to an aisle's middle.
pub const FILE_MAP_COST_RADIUS_M: f64 = 1.5;

/// How the cell path becomes waypoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Smoothing {
    /// A waypoint wherever the cell path changes direction.
    None,
    /// The cell path shortcut wherever a straight segment stays clear.
    LineOfSight,
}

impl PlannerParams {
    /// The clearance and smoothing in force: the keys given, else the defaults for the kind of
    /// map (`from_file`): the article's ASCII map keeps every number of the article.
    pub fn effective(&self, from_file: bool) -> (f64, f64, Smoothing) {
        let (inflation, cost, smoothing) = if from_file {
            (
                FILE_MAP_INFLATION_M,
                FILE_MAP_COST_RADIUS_M,
                Smoothing::LineOfSight,
            )
        } else {
            (0.0, 0.0, Smoothing::None)
        };
        (
            self.inflation_radius_m.unwrap_or(inflation),
            self.cost_radius_m.unwrap_or(cost),
            self.smoothing.unwrap_or(smoothing),
        )
    }
}

impl MapParams {
    /// The map file, resolved against `base_dir` (None for an ASCII map).
    pub fn file_path(&self, base_dir: &Path) -> Option<PathBuf> {
        self.file.as_ref().map(|f| base_dir.join(f))
    }
}

section! {
    /// `[control]`: the kinematics and the controllers, shared by every robot.
    ControlParams, ControlPatch, "control" {
        /// Distance between the left and right wheel contact lines (m). Default 0.555.
        tread_m: f64,
        /// Wheel surface-speed limit (m/s). Default 1.0.
        v_max: f64,
        /// Forward speed on straights (m/s). Default 0.8.
        v_cruise: f64,
        /// Open-loop in-place turn rate (rad/s). Default 1.0.
        omega_turn: f64,
        /// Follower yaw-rate gain on the heading error (1/s). Default 2.0.
        k_omega: f64,
        /// Follower drives forward only below this heading error (degrees). Default 30.
        angle_gate_deg: f64,
        /// Follower waypoint switch radius (m). Default 0.5.
        r_switch_m: f64,
        /// Goal tolerance (m). Default 0.1.
        goal_tolerance_m: f64,
        /// A follower fed an uncertain pose stops once within the goal tolerance less this many
        /// of the pose source's position σ (never less than half the tolerance). Default 1.
        arrival_margin_sigma: f64,
        /// Control and pose-measurement rate (Hz). Default 20.
        rate_hz: f64,
        /// Closed-loop run timeout (s). Default 120.
        timeout_s: f64,
        /// The closed-loop path follower: `heading` (the article's), `pure_pursuit` or `stanley`.
        /// Default heading.
        follower: FollowerKind,
        /// Pure pursuit: distance along the path from the robot's progress to the point it
        /// steers for (m). Default 0.4.
        lookahead_m: f64,
        /// Pure pursuit: rotate in place while the lookahead point is further off the heading
        /// than this (degrees; Nav2's is 45). Default 30.
        rotate_to_heading_deg: f64,
        /// Pure pursuit: slow down where the path's radius of curvature to the lookahead point
        /// is below this (m; Nav2's 0.9). Default 0.9.
        regulated_min_radius_m: f64,
        /// Pure pursuit and Stanley: slow down linearly within this distance of the goal (m;
        /// Nav2's 0.6). Default 0.6.
        approach_distance_m: f64,
        /// Pure pursuit and Stanley: the slowest forward speed of the slow-downs (m/s).
        /// Default 0.1.
        min_speed: f64,
        /// Stanley: gain on the cross-track error in atan(k·e / (v + ε)) (1/s). Default 2.0.
        k_cross: f64,
        /// Stanley: slow down within this distance of a corner that needs an in-place turn (m).
        /// Default 1.0.
        corner_slowdown_m: f64,
        /// Stanley: take the next segment as the line this far before its corner (m). Default
        /// 0.15.
        corner_switch_m: f64,
        /// Goal heading: done once within this of `goal_heading_deg` (degrees). Default 2.
        heading_tolerance_deg: f64,
    } optional {
        /// Heading to turn to, closed loop and in place, once at the goal (degrees
        /// counter-clockwise from +x). Absent (the default): the article's behaviour, no final turn.
        goal_heading_deg: f64,
    }
}

/// Which path follower a closed-loop run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FollowerKind {
    /// The article's: steer at the next waypoint, switch within `r_switch_m`.
    Heading,
    /// Regulated pure pursuit of a lookahead point on the path.
    PurePursuit,
    /// Stanley: heading error to the segment plus atan of the cross-track error.
    Stanley,
}

impl FollowerKind {
    /// The name used in scenario files.
    pub fn as_str(&self) -> &'static str {
        match self {
            FollowerKind::Heading => "heading",
            FollowerKind::PurePursuit => "pure_pursuit",
            FollowerKind::Stanley => "stanley",
        }
    }
}

section! {
    /// `[physics]`: the rigid-body simulation of the Husky.
    PhysicsParams, PhysicsPatch, "physics" {
        /// Physics steps per second (Hz). Default 240.
        rate_hz: f64,
        /// Settling time on the ground before a run (s). Default 1.0.
        settle_s: f64,
        /// Solver substeps per physics step, each a velocity solve of the joints and contacts.
        /// Default 1.
        solver_iterations: usize,
        /// Gauss–Seidel passes over the joints and contacts in each substep's velocity solve.
        /// Default 2.
        pgs_iterations: usize,
    } optional {
        /// `cells` (one box per wall cell, the article's world) or `merged` (one box per
        /// rectangle of wall cells). Absent: `cells` for `map.rows`, `merged` for a map file.
        walls: WallBoxes,
    }
}

/// How the walls become rigid boxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallBoxes {
    /// One box per wall cell: a robot scraping a wall catches on the seams between boxes, as
    /// in the article's PyBullet world.
    Cells,
    /// One box per rectangle of wall cells: thousands of cells become a few boxes, and a wall
    /// has no seams.
    Merged,
}

impl PhysicsParams {
    /// The wall boxes in force: the key, else by the kind of map.
    pub fn effective_walls(&self, from_file: bool) -> WallBoxes {
        self.walls.unwrap_or(if from_file {
            WallBoxes::Merged
        } else {
            WallBoxes::Cells
        })
    }
}

section! {
    /// `[sensing]`: where a closed-loop run's pose comes from (`--mode odometry` is the shorthand
    /// for `source = "odometry"`).
    SensingParams, SensingPatch, "sensing" {
        /// `truth` (the default: the simulator's pose), `odometry` (commands integrated),
        /// `encoders` (measured wheel speeds integrated), `fixes` (noisy absolute fixes, held
        /// between them) or `fused` (an EKF: odometry or encoders corrected by the fixes).
        source: SensingSource,
        /// Fixes a second (Hz). Default 10.
        fix_rate_hz: f64,
        /// Standard deviation of a fix's position, per axis (m). Default 0.05.
        position_sigma_m: f64,
        /// Standard deviation of a fix's heading (degrees). Default 2.
        yaw_sigma_deg: f64,
        /// How old a fix is when it arrives (s). Default 0.
        latency_s: f64,
        /// Seed of the fixes' noise (ChaCha8: the same numbers on every machine). Default 1.
        seed: u64,
        /// What the filter predicts with: `odometry` or `encoders`. Default odometry.
        predict: PredictSource,
        /// The filter's process noise on position (m per √s). Default 0.05.
        process_position_sigma_m: f64,
        /// The filter's process noise on heading (degrees per √s). Default 20.
        process_yaw_sigma_deg: f64,
    }
}

/// Where a closed-loop run's pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensingSource {
    /// The simulator's pose.
    Truth,
    /// The commands integrated.
    Odometry,
    /// The measured wheel speeds integrated.
    Encoders,
    /// Noisy absolute fixes, held between them.
    Fixes,
    /// An EKF: a prediction corrected by the fixes.
    Fused,
}

impl SensingSource {
    /// The name used in scenario files.
    pub fn as_str(&self) -> &'static str {
        match self {
            SensingSource::Truth => "truth",
            SensingSource::Odometry => "odometry",
            SensingSource::Encoders => "encoders",
            SensingSource::Fixes => "fixes",
            SensingSource::Fused => "fused",
        }
    }
}

/// What the filter of `fused` predicts with between fixes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictSource {
    /// Predict with the commands.
    Odometry,
    /// Predict with the measured wheel speeds.
    Encoders,
}

section! {
    /// `[robot]`: the robot description.
    RobotParams, RobotPatch, "robot" {
        /// `builtin:husky` or a URDF path, relative to the scenario file's folder.
        urdf: String,
        /// Length and width of the box that stands for the ideal robot in wall-contact checks, and
        /// for every run in `footprint_contact_s` (m; the Husky's outline). Default [1.0, 0.69].
        footprint_m: [f64; 2],
        /// Joint names of the left drive wheels; empty (the default) finds them from the URDF's
        /// continuous joints by the sign of their y offset.
        left_wheels: Vec<String>,
        /// Joint names of the right drive wheels; empty by default, as `left_wheels`.
        right_wheels: Vec<String>,
    }
}

/// One run to compare (`[[runs]]`): which robot, how it is driven, and how it is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Name shown on its panel and used by `--left` / `--right`.
    pub label: String,
    /// Which robot.
    pub robot: RobotKind,
    /// How it is driven.
    pub mode: Mode,
    /// `KEY=VALUE` overrides for this run only, e.g. `["control.r_switch_m=0.2"]`.
    #[serde(default)]
    pub set: Vec<String>,
    /// Trace colour, `#rrggbb`; absent: the next colour of [`RUN_PALETTE`] by the run's place in
    /// `[[runs]]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour: Option<String>,
    /// The log: a CSV, a ROS 2 bag folder (with `metadata.yaml`), or one `.mcap` or `.db3`
    /// file; relative to the scenario file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log: Option<String>,
    /// The bag topic to read; absent: the bag's one topic of a pose type.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub topic: Option<String>,
    /// For `/tf`: the frame the poses are in (default `map`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_frame: Option<String>,
    /// For `/tf`: the robot's frame (default `base_link`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_child_frame: Option<String>,
    /// Where the log's frame sits in the map's frame: `[x_m, y_m, yaw_deg]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_offset: Option<[f64; 3]>,
    /// The window kept, in seconds from the log's first pose: `[start_s, end_s]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_time: Option<[f64; 2]>,
    /// No pose for longer than this is a gap (s, default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_gap_s: Option<f64>,
}

/// The default `log_gap_s`.
pub const DEFAULT_LOG_GAP_S: f64 = 0.5;

impl RunSpec {
    /// The names of the log keys given, for messages.
    fn log_keys_given(&self) -> Vec<&'static str> {
        let mut keys = Vec::new();
        let mut note = |present: bool, key: &'static str| {
            if present {
                keys.push(key);
            }
        };
        note(self.log.is_some(), "log");
        note(self.topic.is_some(), "topic");
        note(self.log_frame.is_some(), "log_frame");
        note(self.log_child_frame.is_some(), "log_child_frame");
        note(self.log_offset.is_some(), "log_offset");
        note(self.log_time.is_some(), "log_time");
        note(self.log_gap_s.is_some(), "log_gap_s");
        keys
    }

    /// The gap threshold in force (s).
    pub fn gap_s(&self) -> f64 {
        self.log_gap_s.unwrap_or(DEFAULT_LOG_GAP_S)
    }

    fn validate_log(&self) -> std::result::Result<(), String> {
        let (run, mode) = (&self.label, self.mode);
        if mode != Mode::Log {
            let given = self.log_keys_given();
            if !given.is_empty() {
                return Err(format!(
                    "run `{run}` has mode {:?} but gives {}: those keys are for `mode = \"log\"`",
                    mode.as_str(),
                    given.join(", ")
                ));
            }
            return Ok(());
        }
        if self.log.as_deref().is_none_or(str::is_empty) {
            return Err(format!(
                "run `{run}` has mode \"log\" but no `log`: name the CSV or ROS 2 bag it replays, \
                 e.g. log = \"robot.mcap\""
            ));
        }
        if let Some(gap) = self.log_gap_s
            && !(gap > 0.0 && gap <= MAX_SIM_S)
        {
            return Err(format!(
                "run `{run}`: `log_gap_s` = {gap}: a gap threshold is more than 0 and at most \
                 {MAX_SIM_S} s"
            ));
        }
        if let Some(offset) = self.log_offset
            && offset.iter().any(|v| !v.is_finite() || v.abs() > 1e7)
        {
            return Err(format!(
                "run `{run}`: `log_offset` = {offset:?}: [x_m, y_m, yaw_deg], each finite and \
                 within ±1e7"
            ));
        }
        if let Some([start, end]) = self.log_time
            && !(start >= 0.0 && end > start && end.is_finite())
        {
            return Err(format!(
                "run `{run}`: `log_time` = [{start}, {end}]: a window [start_s, end_s] in seconds \
                 from the log's first pose, 0 ≤ start < end"
            ));
        }
        Ok(())
    }
}

/// Colours for runs that name none: distinct for colour-blind viewers (Okabe and Ito's palette
/// without its orange and yellow, which the planned path and the Husky wear, then Paul Tol's
/// muted and bright ones), and none of them grey. The `n`-th run without a colour gets the
/// `n % 16`-th.
pub const RUN_PALETTE: [[u8; 3]; 16] = [
    [0x00, 0x72, 0xb2],
    [0xd5, 0x5e, 0x00],
    [0x00, 0x9e, 0x73],
    [0xcc, 0x79, 0xa7],
    [0x56, 0xb4, 0xe9],
    [0x33, 0x22, 0x88],
    [0x11, 0x77, 0x33],
    [0x88, 0x22, 0x55],
    [0x44, 0xaa, 0x99],
    [0x99, 0x99, 0x33],
    [0xaa, 0x44, 0x99],
    [0xcc, 0x66, 0x77],
    [0xdd, 0xcc, 0x77],
    [0x88, 0xcc, 0xee],
    [0x44, 0x77, 0xaa],
    [0xee, 0x66, 0x77],
];

impl RunSpec {
    /// A simulated run with `set` overrides of its own.
    pub fn new(label: &str, robot: RobotKind, mode: Mode, set: &[&str]) -> Self {
        RunSpec {
            label: label.into(),
            robot,
            mode,
            set: set.iter().map(|s| s.to_string()).collect(),
            colour: None,
            log: None,
            topic: None,
            log_frame: None,
            log_child_frame: None,
            log_offset: None,
            log_time: None,
            log_gap_s: None,
        }
    }

    /// The colour it names, as sRGB bytes (None when it names none).
    pub fn rgb(&self) -> Result<Option<[u8; 3]>> {
        self.colour
            .as_deref()
            .map(|colour| {
                parse_colour(colour).ok_or_else(|| {
                    ScenarioError::new(
                        format!("run `{}`", self.label),
                        format!("colour {colour:?} is not #rrggbb"),
                    )
                })
            })
            .transpose()
    }

    /// The scenario this run sees: `base` with the run's overrides. An error names the run and,
    /// where the run came from a file, that file.
    pub fn scenario(&self, base: &Scenario) -> Result<Scenario> {
        let mut scenario = base.clone();
        let file = base
            .source
            .as_ref()
            .map_or(String::new(), |p| format!("{}: ", p.display()));
        for assignment in &self.set {
            let origin = format!("{file}[[runs]] `{}`: set {assignment:?}", self.label);
            scenario.set_from(&origin, assignment)?;
        }
        Ok(scenario)
    }
}

/// `#rrggbb` → bytes.
pub fn parse_colour(text: &str) -> Option<[u8; 3]> {
    let hex = text.strip_prefix('#')?;
    if hex.len() != 6 || !hex.is_ascii() {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

impl Scenario {
    /// The colour `spec` is drawn in: its own, or the palette's by its place among this
    /// scenario's runs without a colour (a run not among them gets the first).
    pub fn colour_of(&self, spec: &RunSpec) -> Result<[u8; 3]> {
        if let Some(rgb) = spec.rgb()? {
            return Ok(rgb);
        }
        let uncoloured = self.runs.iter().filter(|r| r.colour.is_none());
        let n = uncoloured.take_while(|r| r.label != spec.label).count();
        let n = if self.runs.iter().any(|r| r.label == spec.label) {
            n
        } else {
            0
        };
        Ok(RUN_PALETTE[n % RUN_PALETTE.len()])
    }
}

/// One experiment: everything a plan, a run and a render need.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// `[map]`.
    pub map: MapParams,
    /// `[planner]`.
    pub planner: PlannerParams,
    /// `[control]`.
    pub control: ControlParams,
    /// `[physics]`.
    pub physics: PhysicsParams,
    /// `[sensing]`.
    pub sensing: SensingParams,
    /// `[robot]`.
    pub robot: RobotParams,
    /// The runs a comparison shows: the first two are the left and right panels by default.
    pub runs: Vec<RunSpec>,
    /// The folder relative paths in the scenario are taken from (the file's folder; the current
    /// directory for the embedded default).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The scenario file read on top of the embedded default, if any.
    #[serde(skip)]
    pub source: Option<PathBuf>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioPatch {
    #[serde(default)]
    map: Option<MapPatch>,
    #[serde(default)]
    planner: Option<PlannerPatch>,
    #[serde(default)]
    control: Option<ControlPatch>,
    #[serde(default)]
    physics: Option<PhysicsPatch>,
    #[serde(default)]
    sensing: Option<SensingPatch>,
    #[serde(default)]
    robot: Option<RobotPatch>,
    #[serde(default)]
    runs: Option<Vec<RunSpec>>,
}

impl ScenarioPatch {
    fn parse(origin: &str, text: &str) -> Result<Self> {
        let patch: Self = toml::from_str(text)
            .map_err(|e| ScenarioError::new(origin, e.to_string().trim_end()))?;
        if let Some(map) = &patch.map
            && map.file.is_some()
            && map.rows.as_ref().is_some_and(|rows| !rows.is_empty())
        {
            return Err(ScenarioError::new(
                origin,
                "`map.rows` and `map.file` are both given: a map is drawn in `rows` or read from \
                 `file`, not both; remove one",
            ));
        }
        Ok(patch)
    }

    fn apply(self, to: &mut Scenario) {
        if let Some(p) = self.map {
            // A map is either drawn in `rows` or read from `file`: giving one replaces the other.
            let (file_given, rows_given) = (p.file.is_some(), p.rows.is_some());
            p.apply(&mut to.map);
            if file_given {
                to.map.rows.clear();
            } else if rows_given {
                to.map.file = None;
            }
        }
        if let Some(p) = self.planner {
            p.apply(&mut to.planner);
        }
        if let Some(p) = self.control {
            p.apply(&mut to.control);
        }
        if let Some(p) = self.physics {
            p.apply(&mut to.physics);
        }
        if let Some(p) = self.sensing {
            p.apply(&mut to.sensing);
        }
        if let Some(p) = self.robot {
            p.apply(&mut to.robot);
        }
        if let Some(runs) = self.runs {
            to.runs = runs;
        }
    }
}

impl Scenario {
    /// The article's experiment, as compiled in.
    pub fn article() -> Result<Self> {
        let origin = "embedded default scenario";
        let patch = ScenarioPatch::parse(origin, ARTICLE_TOML)?;
        let missing = |name: &str| ScenarioError::new(origin, format!("missing section [{name}]"));
        let scenario = Scenario {
            map: patch.map.ok_or_else(|| missing("map"))?.complete()?,
            planner: patch
                .planner
                .ok_or_else(|| missing("planner"))?
                .complete()?,
            control: patch
                .control
                .ok_or_else(|| missing("control"))?
                .complete()?,
            physics: patch
                .physics
                .ok_or_else(|| missing("physics"))?
                .complete()?,
            sensing: patch
                .sensing
                .ok_or_else(|| missing("sensing"))?
                .complete()?,
            robot: patch.robot.ok_or_else(|| missing("robot"))?.complete()?,
            runs: patch.runs.ok_or_else(|| missing("runs"))?,
            base_dir: PathBuf::from("."),
            source: None,
        };
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// The article's experiment with a scenario file read on top of it.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            let why = match e.kind() {
                std::io::ErrorKind::NotFound => "no such file".to_string(),
                _ => format!("cannot read the scenario: {e}"),
            };
            ScenarioError::new(path.display().to_string(), why)
        })?;
        let mut scenario = Self::article()?;
        scenario.merge_toml(&path.display().to_string(), &text)?;
        scenario.base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from("."));
        scenario.source = Some(path.to_path_buf());
        Ok(scenario)
    }

    /// Loads `path` if given, else the embedded default, then applies `overrides` (`KEY=VALUE`).
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Self> {
        let mut scenario = match path {
            Some(path) => Self::from_file(path)?,
            None => Self::article()?,
        };
        for assignment in overrides {
            scenario.set(assignment)?;
        }
        Ok(scenario)
    }

    /// Reads TOML text on top of this scenario and checks the result.
    pub fn merge_toml(&mut self, origin: &str, text: &str) -> Result<()> {
        let mut merged = self.clone();
        ScenarioPatch::parse(origin, text)?.apply(&mut merged);
        merged.validate(origin)?;
        *self = merged;
        Ok(())
    }

    /// Applies one `KEY=VALUE` override, e.g. `control.k_omega=5.0`. The value is TOML (`true`,
    /// `0.2`, `["..#"]`); anything that does not parse as TOML is taken as a string.
    pub fn set(&mut self, assignment: &str) -> Result<()> {
        self.set_from(&format!("--set {assignment}"), assignment)
    }

    /// [`Scenario::set`], with errors reported against `origin`.
    pub fn set_from(&mut self, origin: &str, assignment: &str) -> Result<()> {
        let origin = origin.to_string();
        let Some((key, value)) = assignment.split_once('=') else {
            return Err(ScenarioError::new(
                origin,
                "expected KEY=VALUE, e.g. control.k_omega=5.0",
            ));
        };
        let key = key.trim();
        let Some((section, field)) = key.split_once('.') else {
            return Err(ScenarioError::new(
                origin,
                format!("`{key}` is not a key: keys are SECTION.NAME, e.g. control.k_omega"),
            ));
        };
        let value = value.trim();
        let literal = if toml::from_str::<toml::Table>(&format!("v = {value}")).is_ok() {
            value.to_string()
        } else {
            toml::Value::String(value.to_string()).to_string()
        };
        self.merge_toml(&origin, &format!("[{section}]\n{field} = {literal}\n"))
    }

    /// The effective scenario as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot print scenario: {e}\n"))
    }

    /// Every number's range, as the validator checks it: (key, value, low, high, whether low
    /// itself is allowed). NaN and infinities fail every range. An optional key that is absent
    /// is checked as 0.
    pub fn numeric_ranges(&self) -> [(&'static str, f64, f64, f64, bool); 41] {
        let c = &self.control;
        let sensing = &self.sensing;
        [
            (
                "sensing.fix_rate_hz",
                sensing.fix_rate_hz,
                0.0,
                1000.0,
                false,
            ),
            (
                "sensing.position_sigma_m",
                sensing.position_sigma_m,
                0.0,
                100.0,
                true,
            ),
            (
                "sensing.yaw_sigma_deg",
                sensing.yaw_sigma_deg,
                0.0,
                180.0,
                true,
            ),
            ("sensing.latency_s", sensing.latency_s, 0.0, 10.0, true),
            (
                "sensing.process_position_sigma_m",
                sensing.process_position_sigma_m,
                0.0,
                100.0,
                false,
            ),
            (
                "sensing.process_yaw_sigma_deg",
                sensing.process_yaw_sigma_deg,
                0.0,
                180.0,
                false,
            ),
            ("map.cell_size_m", self.map.cell_size_m, 0.05, 1000.0, true),
            ("map.mud_weight", self.map.mud_weight, 1.0, 1000.0, true),
            ("control.tread_m", c.tread_m, 0.01, 10.0, true),
            ("control.v_max", c.v_max, 0.01, 10.0, true),
            ("control.v_cruise", c.v_cruise, 0.01, 10.0, true),
            ("control.omega_turn", c.omega_turn, 0.01, 100.0, true),
            ("control.k_omega", c.k_omega, 0.0, 1000.0, false),
            (
                "control.angle_gate_deg",
                c.angle_gate_deg,
                0.0,
                180.0,
                false,
            ),
            ("control.r_switch_m", c.r_switch_m, 0.0, 1000.0, false),
            (
                "control.goal_tolerance_m",
                c.goal_tolerance_m,
                0.0,
                100.0,
                false,
            ),
            (
                "control.arrival_margin_sigma",
                c.arrival_margin_sigma,
                0.0,
                10.0,
                true,
            ),
            ("control.rate_hz", c.rate_hz, 0.1, 1000.0, true),
            ("control.timeout_s", c.timeout_s, 0.0, MAX_SIM_S, false),
            ("control.lookahead_m", c.lookahead_m, 0.0, 1000.0, false),
            (
                "control.rotate_to_heading_deg",
                c.rotate_to_heading_deg,
                0.0,
                180.0,
                false,
            ),
            (
                "control.regulated_min_radius_m",
                c.regulated_min_radius_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "control.approach_distance_m",
                c.approach_distance_m,
                0.0,
                1000.0,
                false,
            ),
            ("control.min_speed", c.min_speed, 0.001, 10.0, true),
            ("control.k_cross", c.k_cross, 0.0, 1000.0, true),
            (
                "control.corner_slowdown_m",
                c.corner_slowdown_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "control.corner_switch_m",
                c.corner_switch_m,
                0.0,
                1000.0,
                false,
            ),
            (
                "control.heading_tolerance_deg",
                c.heading_tolerance_deg,
                0.0,
                180.0,
                false,
            ),
            (
                "control.goal_heading_deg",
                c.goal_heading_deg.unwrap_or(0.0),
                -360.0,
                360.0,
                true,
            ),
            ("physics.rate_hz", self.physics.rate_hz, 1.0, 10_000.0, true),
            ("physics.settle_s", self.physics.settle_s, 0.0, 60.0, true),
            (
                "physics.solver_iterations",
                self.physics.solver_iterations as f64,
                1.0,
                100.0,
                true,
            ),
            (
                "physics.pgs_iterations",
                self.physics.pgs_iterations as f64,
                1.0,
                100.0,
                true,
            ),
            (
                "robot.footprint_m[0]",
                self.robot.footprint_m[0],
                0.0,
                100.0,
                false,
            ),
            (
                "robot.footprint_m[1]",
                self.robot.footprint_m[1],
                0.0,
                100.0,
                false,
            ),
            ("map.wall_below", self.map.wall_below, 0.0, 255.0, true),
            (
                "planner.cost_scaling",
                self.planner.cost_scaling,
                0.0,
                1000.0,
                true,
            ),
            (
                "planner.cost_weight",
                self.planner.cost_weight,
                0.0,
                1000.0,
                true,
            ),
            (
                "planner.inflation_radius_m",
                self.planner.inflation_radius_m.unwrap_or(0.0),
                0.0,
                100.0,
                true,
            ),
            (
                "planner.cost_radius_m",
                self.planner.cost_radius_m.unwrap_or(0.0),
                0.0,
                100.0,
                true,
            ),
            (
                "map.start_yaw_deg",
                self.map.start_yaw_deg.unwrap_or(0.0),
                -360.0,
                360.0,
                true,
            ),
        ]
    }

    /// Checks every value's range; `origin` names where the values came from.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let err = |key: &str, value: f64, why: &str| {
            // Tiny and huge numbers in scientific notation, not hundreds of digits.
            let shown = if value != 0.0 && !(1e-4..1e9).contains(&value.abs()) {
                format!("{value:e}")
            } else {
                format!("{value}")
            };
            Err(ScenarioError::new(
                origin,
                format!("`{key}` = {shown}: {why}"),
            ))
        };
        for (key, value, low, high, low_allowed) in self.numeric_ranges() {
            let above = if low_allowed {
                value >= low
            } else {
                value > low
            };
            if !(above && value <= high) {
                let open = if low_allowed { '[' } else { '(' };
                return err(key, value, &format!("must be in {open}{low}, {high}]"));
            }
        }
        let physics_steps = (self.control.timeout_s + self.physics.settle_s) * self.physics.rate_hz;
        if physics_steps > MAX_PHYSICS_STEPS {
            return Err(ScenarioError::new(
                origin,
                format!(
                    "`control.timeout_s` × `physics.rate_hz` = {physics_steps:.0} physics steps a \
                     run: at most {MAX_PHYSICS_STEPS:.0} (a day of simulated time at 240 Hz); \
                     lower one of them"
                ),
            ));
        }
        for (key, point) in [("map.start", self.map.start), ("map.goal", self.map.goal)] {
            if let Some(p) = point
                && !p.iter().all(|v| v.is_finite())
            {
                return Err(ScenarioError::new(
                    origin,
                    format!("`{key}` = {p:?}: must be two finite numbers [x, y] in metres"),
                ));
            }
        }
        let cols = self.map.rows.first().map_or(0, |r| r.chars().count());
        if self.map.file.is_none() {
            for (what, n) in [("rows", self.map.rows.len()), ("columns", cols)] {
                if !(1..=MAX_MAP_SIDE).contains(&n) {
                    return Err(ScenarioError::new(
                        origin,
                        format!("`map.rows`: the map has {n} {what}: it needs 1 to {MAX_MAP_SIDE}"),
                    ));
                }
            }
        }
        let extent_m = self.map.rows.len().max(cols) as f64 * self.map.cell_size_m;
        if self.map.file.is_none() && self.control.lookahead_m > extent_m {
            return err(
                "control.lookahead_m",
                self.control.lookahead_m,
                &format!("is larger than the map ({extent_m} m across)"),
            );
        }
        // The Husky is stepped a whole number of physics steps per control tick: any other ratio
        // would stretch simulated time against the reported clock.
        let ratio = self.physics.rate_hz / self.control.rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(ScenarioError::new(
                origin,
                format!(
                    "`physics.rate_hz` = {} is not a whole multiple of `control.rate_hz` = {}: \
                     each control tick must be a whole number of physics steps (e.g. 240 and 20)",
                    self.physics.rate_hz, self.control.rate_hz
                ),
            ));
        }
        for (i, run) in self.runs.iter().enumerate() {
            run.rgb()
                .map_err(|e| ScenarioError::new(origin, format!("[[runs]]: {e}")))?;
            run.validate_log()
                .map_err(|e| ScenarioError::new(origin, format!("[[runs]]: {e}")))?;
            if let Some(first) = self.runs[..i].iter().position(|r| r.label == run.label) {
                return Err(ScenarioError::new(
                    origin,
                    format!(
                        "[[runs]] {} and {} are both labelled {:?}: labels pick runs, so each \
                         must be unique",
                        first + 1,
                        i + 1,
                        run.label
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The robot description path, resolved against the scenario's folder (None for built-ins).
    pub fn urdf_path(&self) -> Option<PathBuf> {
        let urdf = &self.robot.urdf;
        (!urdf.starts_with("builtin:")).then(|| self.base_dir.join(urdf))
    }
}

/// One scenario key as docs/scenarios.md lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyDoc {
    /// `section.key`.
    pub key: String,
    /// The embedded default's value as TOML, or `absent`.
    pub default: String,
    /// The numeric range the validator checks, as `[low, high]` or `(low, high]`; empty for a
    /// key without one.
    pub range: String,
    /// The field's doc comment, without its `Default …` sentence.
    pub meaning: String,
    /// The value the doc comment's `Default …` sentence names, if it has one.
    pub doc_default: Option<String>,
}

/// Every key of every section, from the section types' doc comments, the embedded default and
/// [`Scenario::numeric_ranges`]: the one source of the key reference.
pub fn key_reference() -> Result<Vec<KeyDoc>> {
    let article = Scenario::article()?;
    let values = toml::Value::try_from(&article)
        .map_err(|e| ScenarioError::new("embedded default scenario", e.to_string()))?;
    let ranges = article.numeric_ranges();
    let sections = [
        MapParams::KEYS,
        PlannerParams::KEYS,
        ControlParams::KEYS,
        PhysicsParams::KEYS,
        SensingParams::KEYS,
        RobotParams::KEYS,
    ];
    let mut keys = Vec::new();
    for &(key, doc) in sections.iter().flat_map(|s| s.iter()) {
        let (section, name) = key.split_once('.').unwrap_or((key, ""));
        let default = values
            .get(section)
            .and_then(|s| s.get(name))
            .map_or_else(|| "absent".to_string(), shown_default);
        let range = ranges
            .iter()
            .find(|r| r.0 == key || r.0.strip_prefix(key).is_some_and(|i| i.starts_with('[')))
            .map(|&(name, _, low, high, low_allowed)| {
                let open = if low_allowed { '[' } else { '(' };
                let each = if name == key { "" } else { "each " };
                format!("{each}{open}{low}, {high}]")
            })
            .unwrap_or_default();
        let (meaning, doc_default) = split_default(doc);
        keys.push(KeyDoc {
            key: key.to_string(),
            default,
            range,
            meaning,
            doc_default,
        });
    }
    Ok(keys)
}

/// A default as the table shows it: TOML, with a long list of strings (the article's map rows)
/// summarised.
fn shown_default(value: &toml::Value) -> String {
    match value {
        toml::Value::Array(items) if items.len() > 4 => {
            format!("the article's {} rows", items.len())
        }
        other => other.to_string(),
    }
}

/// A doc comment as one line, and the value of its `Default X.` sentence taken out.
fn split_default(doc: &str) -> (String, Option<String>) {
    let text = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    let Some(at) = text.find("Default ") else {
        return (text, None);
    };
    let rest = &text[at + "Default ".len()..];
    let end = rest.find(". ").map_or(rest.len(), |e| e + 1);
    let value = rest[..end].trim_end_matches('.').to_string();
    let meaning = format!("{}{}", &text[..at], rest[end..].trim_start());
    (meaning.trim().to_string(), Some(value))
}

/// The key reference as a Markdown table: key, default, range, meaning.
pub fn key_table_markdown() -> Result<String> {
    let mut out = String::from("| key | default | range | meaning |\n| --- | --- | --- | --- |\n");
    let cell = |s: &str| s.replace('|', "\\|");
    for k in key_reference()? {
        let range = if k.range.is_empty() {
            "–".to_string()
        } else {
            k.range.clone()
        };
        out.push_str(&format!(
            "| `{}` | `{}` | {} | {} |\n",
            k.key,
            cell(&k.default),
            range,
            cell(&k.meaning)
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(result: Result<Scenario>) -> String {
        result.expect_err("expected an error").to_string()
    }

    #[test]
    fn article_loads_with_spec_constants() {
        let s = Scenario::article().unwrap();
        assert_eq!(s.map.rows.len(), 20);
        assert_eq!(s.map.cell_size_m, 1.5);
        assert_eq!(s.control.tread_m, 0.555);
        assert_eq!(s.control.rate_hz, 20.0);
        assert_eq!(s.physics.rate_hz, 240.0);
        assert!(!s.planner.cut_corners);
    }

    #[test]
    fn set_overrides_one_key() {
        let s = Scenario::load(None, &["control.k_omega=5.0".into()]).unwrap();
        assert_eq!(s.control.k_omega, 5.0);
        assert_eq!(s.control.r_switch_m, 0.5);
        let s = Scenario::load(None, &["planner.cut_corners=true".into()]).unwrap();
        assert!(s.planner.cut_corners);
        let s = Scenario::load(None, &["robot.urdf=my/robot.urdf".into()]).unwrap();
        assert_eq!(s.robot.urdf, "my/robot.urdf");
    }

    #[test]
    fn set_accepts_integers_for_floats() {
        let s = Scenario::load(None, &["control.k_omega=5".into()]).unwrap();
        assert_eq!(s.control.k_omega, 5.0);
    }

    #[test]
    fn unknown_set_key_is_named() {
        let m = message(Scenario::load(None, &["control.k_omeg=5.0".into()]));
        assert!(m.contains("k_omeg"), "{m}");
        assert!(m.contains("--set"), "{m}");
        let m = message(Scenario::load(None, &["nosuch.key=1".into()]));
        assert!(m.contains("nosuch"), "{m}");
        let m = message(Scenario::load(None, &["k_omega".into()]));
        assert!(m.contains("KEY=VALUE"), "{m}");
    }

    #[test]
    fn wrong_type_is_reported() {
        let m = message(Scenario::load(None, &["control.k_omega=fast".into()]));
        assert!(m.contains("k_omega"), "{m}");
    }

    #[test]
    fn malformed_toml_names_the_line() {
        let mut s = Scenario::article().unwrap();
        let e = s
            .merge_toml("bad.toml", "[control]\nk_omega = 5.0\nv_max = = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.toml"), "{e}");
        assert!(e.contains("line 3"), "{e}");
    }

    #[test]
    fn unknown_key_in_file_names_line_and_key() {
        let mut s = Scenario::article().unwrap();
        let e = s
            .merge_toml("x.toml", "[control]\n\nspeed = 1.0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("speed"), "{e}");
    }

    #[test]
    fn out_of_range_values_are_rejected() {
        for (set, key) in [
            ("map.cell_size_m=0", "map.cell_size_m"),
            ("control.rate_hz=-20", "control.rate_hz"),
            ("control.tread_m=0", "control.tread_m"),
            ("control.v_max=0", "control.v_max"),
            ("control.v_cruise=-1", "control.v_cruise"),
            ("control.angle_gate_deg=0", "control.angle_gate_deg"),
            ("control.angle_gate_deg=180.5", "control.angle_gate_deg"),
            ("physics.rate_hz=0", "physics.rate_hz"),
        ] {
            let m = message(Scenario::load(None, &[set.into()]));
            assert!(m.contains(key), "{set}: {m}");
        }
        assert!(Scenario::load(None, &["control.angle_gate_deg=180".into()]).is_ok());
    }

    #[test]
    fn a_failed_merge_leaves_the_scenario_unchanged() {
        let mut s = Scenario::article().unwrap();
        let before = s.clone();
        assert!(
            s.merge_toml("x", "[control]\nk_omega = 9.0\nv_max = 0\n")
                .is_err()
        );
        assert_eq!(s, before);
    }

    #[test]
    fn printed_scenario_reads_back_identically() {
        let s = Scenario::load(None, &["control.k_omega=5.0".into()]).unwrap();
        let mut back = Scenario::article().unwrap();
        back.merge_toml("printed", &s.to_toml()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn shipped_experiment_scenarios_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
        let s = Scenario::from_file(&dir.join("r_switch_0.2.toml")).unwrap();
        assert_eq!(s.control.r_switch_m, 0.2);
        let s = Scenario::from_file(&dir.join("k_omega_5.toml")).unwrap();
        assert_eq!(s.control.k_omega, 5.0);
        let s = Scenario::from_file(&dir.join("narrow_gap.toml")).unwrap();
        assert_eq!(s.map.cell_size_m, 1.09);
        let article = Scenario::article().unwrap();
        assert_eq!(
            (&s.control, &s.map.rows, &s.robot),
            (&article.control, &article.map.rows, &article.robot),
            "the narrow gap changes only the cell size"
        );
        let s = Scenario::from_file(&dir.join("pure_pursuit.toml")).unwrap();
        assert_eq!(s.control.follower, FollowerKind::PurePursuit);
        let s = Scenario::from_file(&dir.join("stanley.toml")).unwrap();
        assert_eq!(s.control.follower, FollowerKind::Stanley);
        let s = Scenario::from_file(&dir.join("followers.toml")).unwrap();
        assert_eq!(s.runs.len(), 3);
        let s = Scenario::from_file(&dir.join("four_runs.toml")).unwrap();
        assert_eq!(s.runs.len(), 4);
        assert!(s.runs.iter().all(|r| r.colour.is_some()));
        assert_eq!(s.control.goal_heading_deg, None);
    }

    #[test]
    fn runs_table_is_read_and_checked() {
        let s = Scenario::article().unwrap();
        assert_eq!(s.runs.len(), 2);
        assert_eq!(
            (s.runs[0].robot, s.runs[0].mode),
            (RobotKind::Husky, Mode::Open)
        );
        assert_eq!(s.runs[1].mode, Mode::Closed);
        let mut s = Scenario::article().unwrap();
        s.merge_toml(
            "r.toml",
            "[[runs]]\nlabel = \"a\"\nrobot = \"ideal\"\nmode = \"closed\"\nset = [\"control.k_omega=5\"]\n",
        )
        .unwrap();
        assert_eq!(s.runs.len(), 1);
        assert_eq!(s.runs[0].scenario(&s).unwrap().control.k_omega, 5.0);
        let e = s
            .merge_toml(
                "r.toml",
                "[[runs]]\nlabel = \"a\"\nrobot = \"ideal\"\nmode = \"closed\"\ncolour = \"red\"\n",
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("red") && e.contains("#rrggbb"), "{e}");
        assert_eq!(parse_colour("#ff8000"), Some([255, 128, 0]));
        // Runs without a colour take the palette's in their order; named colours stay.
        let mut s = Scenario::article().unwrap();
        s.merge_toml(
            "r.toml",
            "[[runs]]\nlabel = \"a\"\nrobot = \"ideal\"\nmode = \"closed\"\n\
             [[runs]]\nlabel = \"b\"\nrobot = \"ideal\"\nmode = \"open\"\ncolour = \"#102030\"\n\
             [[runs]]\nlabel = \"c\"\nrobot = \"husky\"\nmode = \"closed\"\n",
        )
        .unwrap();
        let colours: Vec<[u8; 3]> = s.runs.iter().map(|r| s.colour_of(r).unwrap()).collect();
        assert_eq!(
            colours,
            [RUN_PALETTE[0], [0x10, 0x20, 0x30], RUN_PALETTE[1]]
        );
        assert_eq!(parse_colour("ff8000"), None);
    }

    #[test]
    fn missing_file_is_named() {
        let e = Scenario::from_file(Path::new("no/such.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such.toml"), "{e}");
    }
}
