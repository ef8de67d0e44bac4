//! `[[runs]]`: the runs a comparison shows, their colours and logs.

use serde::{Deserialize, Serialize};

use super::*;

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

    pub(super) fn validate_log(&self) -> std::result::Result<(), String> {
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
