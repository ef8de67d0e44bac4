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
//!
//! This file holds the [`Scenario`], its loading and overrides; each section's keys are in a file
//! of its own (`map`, `planner`, `control`, `physics`, `sensing`, `robot`, declared with the
//! `section!` macro of `section`), the runs in `runs`, the value checks in `validate` and the key
//! reference in `keys`.

#[macro_use]
mod section;
mod amcl;
mod control;
mod keys;
mod lidar;
mod map;
mod nav2;
mod nav2_params;
mod navigator;
mod physics;
mod planner;
mod render;
mod replay;
mod robot;
mod runs;
mod sensing;
mod validate;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use amcl::{AmclParams, LASER_MODELS};
use control::ControlPatch;
pub use control::{
    BUILTIN_HUSKY_TREAD_M, BUILTIN_HUSKY_WHEEL_SEPARATION_MULTIPLIER, ControlParams, FollowerKind,
};
pub use keys::{KeyDoc, key_reference, key_table_markdown};
pub use lidar::{LidarFigures, LidarModel, LidarParams};
use map::MapPatch;
pub use map::{MapFormat, MapParams, UnknownCells};
pub use nav2::{
    CostCriticParams, CostmapParams, CriticParams, MPPI_CRITICS, MPPI_MAX_STATES, MppiParams,
    PathCriticParams, RppParams,
};
pub use nav2_params::{NAV2_PLANNER_PLUGINS, NAV2_PLUGINS};
pub use navigator::Nav2Params;
use navigator::NavigatorPatch;
use physics::PhysicsPatch;
pub use physics::{PhysicsParams, WallBoxes};
use planner::PlannerPatch;
pub use planner::{
    FILE_MAP_COST_RADIUS_M, FILE_MAP_INFLATION_M, GlobalCostmapParams, NavfnParams,
    PlannerAlgorithm, PlannerParams, Smoothing,
};
use render::RenderPatch;
pub use render::{MapRegion, RegionName, RenderParams};
pub use replay::ReplayParams;
use replay::ReplayPatch;
use robot::RobotPatch;
pub use robot::{BUILTIN_HUSKY_FOOTPRINT_M, RobotParams};
pub use runs::{DEFAULT_LOG_GAP_S, RUN_PALETTE, RunSpec, parse_colour};
use sensing::SensingPatch;
pub use sensing::{PredictSource, SensingParams, SensingSource};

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

/// The controller a Nav2 params file is read for when no key names one: Nav2's own default.
pub const DEFAULT_NAV2_CONTROLLER: &str = "FollowPath";

/// The embedded default scenario, as TOML text.
pub const ARTICLE_TOML: &str = include_str!("../../assets/scenarios/article.toml");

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
    /// `[render]`.
    pub render: RenderParams,
    /// `[replay]`.
    pub replay: ReplayParams,
    /// `[nav2]`.
    pub nav2: Nav2Params,
    /// The runs a comparison shows: the first two are the left and right panels by default.
    pub runs: Vec<RunSpec>,
    /// The folder relative paths in the scenario are taken from (the file's folder; the current
    /// directory for the embedded default).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// The scenario file read on top of the embedded default, if any.
    #[serde(skip)]
    pub source: Option<PathBuf>,
    /// What loading noticed but did not refuse: the keys of a Nav2 params file that no follower
    /// uses.
    #[serde(skip)]
    pub warnings: Vec<String>,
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
    render: Option<RenderPatch>,
    #[serde(default)]
    replay: Option<ReplayPatch>,
    #[serde(default)]
    nav2: Option<NavigatorPatch>,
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
        if let Some(p) = self.render {
            p.apply(&mut to.render);
        }
        if let Some(p) = self.replay {
            p.apply(&mut to.replay);
        }
        if let Some(p) = self.nav2 {
            p.apply(&mut to.nav2);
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
            render: patch.render.ok_or_else(|| missing("render"))?.complete()?,
            replay: patch.replay.ok_or_else(|| missing("replay"))?.complete()?,
            nav2: patch.nav2.ok_or_else(|| missing("nav2"))?.complete()?,
            runs: patch.runs.ok_or_else(|| missing("runs"))?,
            base_dir: PathBuf::from("."),
            source: None,
            warnings: Vec::new(),
        };
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// The article's experiment with a scenario file read on top of it.
    pub fn from_file(path: &Path) -> Result<Self> {
        let mut scenario = Self::article()?;
        scenario.read_file(path)?;
        Ok(scenario)
    }

    /// Reads the scenario file `path` on top of this scenario; its folder becomes the base of
    /// relative paths.
    fn read_file(&mut self, path: &Path) -> Result<()> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            let why = match e.kind() {
                std::io::ErrorKind::NotFound => "no such file".to_string(),
                _ => format!("cannot read the scenario: {e}"),
            };
            ScenarioError::new(path.display().to_string(), why)
        })?;
        self.merge_toml(&path.display().to_string(), &text)?;
        self.base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from("."));
        self.source = Some(path.to_path_buf());
        Ok(())
    }

    /// Loads `path` if given, else the embedded default, then applies `overrides` (`KEY=VALUE`).
    /// Where the result names a Nav2 params file (`control.nav2_params`), that file is read
    /// first and the scenario and the overrides on top of it, so that their keys win.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Self> {
        let load = |nav2: Option<(&str, &str)>| -> Result<Self> {
            let mut scenario = Self::article()?;
            if let Some((origin, toml)) = nav2 {
                scenario.merge_toml(origin, toml)?;
            }
            if let Some(path) = path {
                scenario.read_file(path)?;
            }
            for assignment in overrides {
                scenario.set(assignment)?;
            }
            Ok(scenario)
        };
        let scenario = load(None)?;
        // `nav2.params` and `nav2.controller`; `control.nav2_params` and
        // `control.nav2_controller` are the older spelling.
        let (key, file) = match (&scenario.nav2.params, &scenario.control.nav2_params) {
            (Some(file), _) => ("nav2.params", file),
            (None, Some(file)) => ("control.nav2_params", file),
            (None, None) => return Ok(scenario),
        };
        let yaml_path = scenario.base_dir.join(file);
        let shown = yaml_path.display().to_string();
        let text = std::fs::read_to_string(&yaml_path).map_err(|e| {
            ScenarioError::new(
                format!("`{key}`"),
                format!("cannot read the Nav2 params file {shown}: {e}"),
            )
        })?;
        let controller = if scenario.nav2.controller != DEFAULT_NAV2_CONTROLLER {
            &scenario.nav2.controller
        } else {
            &scenario.control.nav2_controller
        };
        let planner_chosen = scenario.planner.algorithm.is_some();
        let patch = nav2_params::read(&text, controller, planner_chosen)
            .map_err(|why| ScenarioError::new(&shown, why))?;
        let origin = format!("{shown}: controller_server.{controller}");
        let mut scenario = load(Some((&origin, &patch.toml)))?;
        scenario.warnings = patch
            .unused
            .iter()
            .map(|key| format!("{shown}: `{key}` is not used by pathreel"))
            .collect();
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

    /// The robot description path, resolved against the scenario's folder (None for built-ins).
    pub fn urdf_path(&self) -> Option<PathBuf> {
        let urdf = &self.robot.urdf;
        (!urdf.starts_with("builtin:")).then(|| self.base_dir.join(urdf))
    }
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
        assert_eq!(s.control.tread_m, None);
        assert_eq!(s.control.tread(), 0.555);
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
