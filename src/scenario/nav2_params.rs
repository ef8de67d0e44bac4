//! `nav2.params` (or the older `control.nav2_params`): a Nav2 params file (YAML) read as it is.
//! Its `controller_server`'s controller (`nav2.controller`, Nav2's `FollowPath` by default)
//! picks the follower by its `plugin` and fills `[control.mppi]` or
//! `[control.regulated_pure_pursuit]`; `controller_frequency` is `control.rate_hz`, the goal
//! checker's `xy_goal_tolerance` `control.goal_tolerance_m`, the path handler's `prune_distance`
//! `control.prune_distance_m`, the progress checker's keys `[nav2]`'s, and the local costmap's
//! `robot_radius`, `resolution`, inflation layer and footprint clearing `[control.costmap]`.
//! The `planner_server`'s first planner picks `planner.algorithm` by its plugin and fills
//! `[planner.navfn]`; the global costmap fills `[planner.global_costmap]`; the
//! `behavior_server` the behaviours' keys of `[nav2]`; the `amcl` node `[sensing.amcl]`. The
//! result is a TOML patch the scenario reads *before* its own keys, so those win.

use serde_yaml::Value;

use super::nav2::{CostCriticParams, CriticParams, MppiParams, PathCriticParams, RppParams};

/// Nav2's plugin names of the followers pathreel has, and the follower each is.
pub const NAV2_PLUGINS: [(&str, &str); 2] = [
    ("nav2_mppi_controller::MPPIController", "mppi"),
    (
        "nav2_regulated_pure_pursuit_controller::RegulatedPurePursuitController",
        "regulated_pure_pursuit",
    ),
];

/// Nav2's planner plugins pathreel has, and the `planner.algorithm` each is.
pub const NAV2_PLANNER_PLUGINS: [(&str, &str); 1] = [("nav2_navfn_planner::NavfnPlanner", "navfn")];

/// What a params file gives: the TOML patch and the keys no follower uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Nav2Patch {
    /// TOML text of `[control]` and its tables.
    pub toml: String,
    /// The controller's keys pathreel does not use, as `controller_server.….KEY`.
    pub unused: Vec<String>,
}

/// Reads the params file text `yaml` for the controller `controller`; `planner_chosen`: the
/// scenario names its planner itself, so the file's planner plugin is not needed.
pub fn read(yaml: &str, controller: &str, planner_chosen: bool) -> Result<Nav2Patch, String> {
    let root: Value = serde_yaml::from_str(yaml).map_err(|e| format!("not YAML: {e}"))?;
    let server = root
        .get("controller_server")
        .and_then(|s| s.get("ros__parameters"))
        .ok_or("has no `controller_server.ros__parameters`: not a Nav2 params file with a controller server")?;
    let Some(follow) = server.get(controller) else {
        let names = listed(server.get("controller_plugins"));
        return Err(format!(
            "its controller_server has no controller `{controller}` (`control.nav2_controller`); \
             its controller_plugins: {}",
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        ));
    };
    let plugin = follow.get("plugin").and_then(Value::as_str).unwrap_or("");
    let Some(&(_, follower)) = NAV2_PLUGINS.iter().find(|(name, _)| *name == plugin) else {
        return Err(format!(
            "`controller_server.{controller}.plugin` is {plugin:?}, which pathreel does not \
             implement: it has {}",
            NAV2_PLUGINS.map(|(name, _)| name).join(" and ")
        ));
    };
    let mut control = vec![format!("follower = {}", toml_string(follower))];
    if let Some(rate) = server.get("controller_frequency").and_then(number) {
        control.push(format!("rate_hz = {rate}"));
    }
    for checker in listed(server.get("goal_checker_plugins")) {
        if let Some(tolerance) = server
            .get(&checker)
            .and_then(|c| c.get("xy_goal_tolerance"))
            .and_then(number)
        {
            control.push(format!("goal_tolerance_m = {tolerance}"));
            break;
        }
    }
    for handler in listed(server.get("path_handler_plugins")) {
        if let Some(d) = server
            .get(&handler)
            .and_then(|h| h.get("prune_distance"))
            .and_then(number)
        {
            control.push(format!("prune_distance_m = {d}"));
        }
    }
    let mut navigator = Vec::new();
    let checkers = listed(
        server
            .get("progress_checker_plugins")
            .or_else(|| server.get("progress_checker_plugin")),
    );
    if let Some(checker) = checkers.first().and_then(|name| server.get(name)) {
        numbers(
            checker,
            &[
                ("required_movement_radius", "required_movement_radius"),
                ("movement_time_allowance", "movement_time_allowance"),
            ],
            &mut navigator,
        );
    }
    if let Some(behaviours) = parameters(&root, &["behavior_server"]) {
        numbers(
            behaviours,
            &[
                ("max_rotational_vel", "max_rotational_vel"),
                ("min_rotational_vel", "min_rotational_vel"),
                ("rotational_acc_lim", "rotational_acc_lim"),
                ("simulate_ahead_time", "simulate_ahead_time"),
            ],
            &mut navigator,
        );
    }
    let mut toml = format!("[control]\n{}\n", control.join("\n"));
    toml.push_str(&format!("[nav2]\n{}\n", navigator.join("\n")));
    let mut unused = Vec::new();
    toml.push_str(&planner(&root, planner_chosen, &mut unused)?);
    toml.push_str(&global_costmap(&root));
    toml.push_str(&costmap(&root));
    toml.push_str(&amcl(&root));
    let prefix = format!("controller_server.{controller}");
    let Value::Mapping(keys) = follow else {
        return Err(format!("`{prefix}` is not a table of parameters"));
    };
    if follower == "mppi" {
        toml.push_str("[control.mppi]\n");
        let mut critics = String::new();
        for (key, value) in keys {
            let key = key.as_str().unwrap_or("");
            if key == "plugin" {
                continue;
            }
            if let Some(keys) = critic_keys(key) {
                critics.push_str(&format!("[control.mppi.{key}]\n"));
                table(
                    value,
                    keys,
                    &format!("{prefix}.{key}"),
                    &mut critics,
                    &mut unused,
                );
            } else {
                entry(
                    key,
                    value,
                    field_names(MppiParams::KEYS),
                    &prefix,
                    &mut toml,
                    &mut unused,
                );
            }
        }
        toml.push_str(&critics);
    } else {
        toml.push_str("[control.regulated_pure_pursuit]\n");
        table(
            follow,
            field_names(RppParams::KEYS),
            &prefix,
            &mut toml,
            &mut unused,
        );
    }
    Ok(Nav2Patch { toml, unused })
}

/// `ros__parameters` of the node at `path` (`global_costmap` nests its node in its namespace).
fn parameters<'a>(root: &'a Value, path: &[&str]) -> Option<&'a Value> {
    path.iter()
        .try_fold(root, |v, key| v.get(*key))?
        .get("ros__parameters")
}

/// `TO = value` for each `(FROM, TO)` whose number `table` has.
fn numbers(table: &Value, keys: &[(&str, &str)], out: &mut Vec<String>) {
    for (from, to) in keys {
        if let Some(v) = table.get(*from).and_then(number) {
            out.push(format!("{to} = {v}"));
        }
    }
}

/// `[planner]` and `[planner.navfn]` from the planner server's first planner: its plugin picks
/// the algorithm (one pathreel lacks is an error unless `chosen`), NavFn's keys fill the table.
fn planner(root: &Value, chosen: bool, unused: &mut Vec<String>) -> Result<String, String> {
    let Some(server) = parameters(root, &["planner_server"]) else {
        return Ok(String::new());
    };
    let names = listed(server.get("planner_plugins"));
    let name = names.first().map_or("GridBased", String::as_str);
    let Some(entry) = server.get(name) else {
        return Ok(String::new());
    };
    let plugin = entry.get("plugin").and_then(Value::as_str).unwrap_or("");
    let Some(&(_, algorithm)) = NAV2_PLANNER_PLUGINS.iter().find(|(p, _)| *p == plugin) else {
        if chosen {
            return Ok(String::new());
        }
        return Err(format!(
            "`planner_server.{name}.plugin` is {plugin:?}, which pathreel does not implement: \
             it has {} (set `planner.algorithm` to plan with pathreel's own instead)",
            NAV2_PLANNER_PLUGINS.map(|(p, _)| p).join(", ")
        ));
    };
    let mut toml = if chosen {
        String::from("[planner]\n")
    } else {
        format!("[planner]\nalgorithm = {}\n", toml_string(algorithm))
    };
    toml.push_str("[planner.navfn]\n");
    table(
        entry,
        vec!["tolerance", "use_astar", "allow_unknown"],
        &format!("planner_server.{name}"),
        &mut toml,
        unused,
    );
    Ok(toml)
}

/// `[planner.global_costmap]` from the global costmap: its `robot_radius`, `resolution`,
/// `track_unknown_space` and the first inflation layer's radius and scaling.
fn global_costmap(root: &Value) -> String {
    let Some(global) = parameters(root, &["global_costmap", "global_costmap"]) else {
        return String::new();
    };
    let mut lines = Vec::new();
    numbers(
        global,
        &[
            ("robot_radius", "robot_radius"),
            ("resolution", "resolution"),
        ],
        &mut lines,
    );
    if let Some(track) = global.get("track_unknown_space").and_then(Value::as_bool) {
        lines.push(format!("track_unknown_space = {track}"));
    }
    inflation(global, &mut lines);
    format!("[planner.global_costmap]\n{}\n", lines.join("\n"))
}

/// The first inflation layer's radius and scaling of a costmap's parameters.
fn inflation(costmap: &Value, lines: &mut Vec<String>) {
    for layer in listed(costmap.get("plugins")) {
        let Some(l) = costmap.get(&layer) else {
            continue;
        };
        if l.get("plugin").and_then(Value::as_str) == Some("nav2_costmap_2d::InflationLayer") {
            numbers(
                l,
                &[
                    ("inflation_radius", "inflation_radius"),
                    ("cost_scaling_factor", "cost_scaling_factor"),
                ],
                lines,
            );
            return;
        }
    }
}

/// `[control.costmap]` from the local costmap: its `robot_radius`, `resolution` and the first
/// inflation layer's radius and scaling.
fn costmap(root: &Value) -> String {
    let Some(local) = parameters(root, &["local_costmap", "local_costmap"]) else {
        return String::new();
    };
    let mut lines = Vec::new();
    numbers(
        local,
        &[
            ("robot_radius", "robot_radius"),
            ("resolution", "resolution"),
        ],
        &mut lines,
    );
    inflation(local, &mut lines);
    if let Some(clearing) = footprint_clearing(local) {
        lines.push(format!("footprint_clearing = {clearing}"));
    }
    format!("[control.costmap]\n{}\n", lines.join("\n"))
}

/// `[sensing.amcl]` from the `amcl` node's parameters: every key pathreel's AMCL has.
fn amcl(root: &Value) -> String {
    let Some(amcl) = parameters(root, &["amcl"]) else {
        return String::new();
    };
    let mut lines = Vec::new();
    let keys: Vec<(&str, &str)> = super::AmclParams::KEYS
        .iter()
        .map(|(key, _)| key.rsplit('.').next().unwrap_or(key))
        .filter(|&key| key != "laser_model_type")
        .map(|key| (key, key))
        .collect();
    numbers(amcl, &keys, &mut lines);
    if let Some(model) = amcl.get("laser_model_type").and_then(Value::as_str) {
        lines.push(format!("laser_model_type = {model:?}"));
    }
    format!("[sensing.amcl]\n{}\n", lines.join("\n"))
}

/// Whether a costmap's walls are cleared under the footprint: a static layer's
/// `footprint_clearing_enabled` (Nav2's default false) where one is listed, for the map's walls
/// are then its; else the first obstacle or voxel layer's (default true); neither: not said.
fn footprint_clearing(costmap: &Value) -> Option<bool> {
    let layers: Vec<(&Value, &str)> = listed(costmap.get("plugins"))
        .iter()
        .filter_map(|name| costmap.get(name.as_str()))
        .filter_map(|l| Some((l, l.get("plugin")?.as_str()?)))
        .collect();
    let flag = |l: &Value, default: bool| {
        l.get("footprint_clearing_enabled")
            .and_then(Value::as_bool)
            .unwrap_or(default)
    };
    if let Some((l, _)) = layers
        .iter()
        .find(|(_, p)| *p == "nav2_costmap_2d::StaticLayer")
    {
        return Some(flag(l, false));
    }
    layers
        .iter()
        .find(|(_, p)| {
            matches!(
                *p,
                "nav2_costmap_2d::ObstacleLayer" | "nav2_costmap_2d::VoxelLayer"
            )
        })
        .map(|(l, _)| flag(l, true))
}

/// The keys of a critic's table, for a critic pathreel has.
fn critic_keys(name: &str) -> Option<Vec<&'static str>> {
    let keys = match name {
        "CostCritic" => CostCriticParams::KEYS,
        "PathAlignCritic" | "PathFollowCritic" | "PathAngleCritic" => PathCriticParams::KEYS,
        "ConstraintCritic"
        | "GoalCritic"
        | "GoalAngleCritic"
        | "PreferForwardCritic"
        | "TwirlingCritic" => CriticParams::KEYS,
        _ => return None,
    };
    Some(field_names(keys))
}

fn field_names(keys: &'static [(&'static str, &'static str)]) -> Vec<&'static str> {
    keys.iter()
        .map(|(key, _)| key.rsplit('.').next().unwrap_or(key))
        .collect()
}

/// Every `KEY: value` of `value` (a mapping) that `known` names, as TOML lines; the others into
/// `unused`.
fn table(
    value: &Value,
    known: Vec<&str>,
    prefix: &str,
    out: &mut String,
    unused: &mut Vec<String>,
) {
    let Value::Mapping(keys) = value else {
        unused.push(prefix.to_string());
        return;
    };
    for (key, value) in keys {
        let key = key.as_str().unwrap_or("");
        if key != "plugin" {
            entry(key, value, known.clone(), prefix, out, unused);
        }
    }
}

fn entry(
    key: &str,
    value: &Value,
    known: Vec<&str>,
    prefix: &str,
    out: &mut String,
    unused: &mut Vec<String>,
) {
    match (known.contains(&key), toml_value(value)) {
        (true, Some(v)) => out.push_str(&format!("{key} = {v}\n")),
        _ => unused.push(format!("{prefix}.{key}")),
    }
}

/// A YAML scalar or list of scalars as TOML.
fn toml_value(value: &Value) -> Option<String> {
    match value {
        Value::Bool(b) => Some(b.to_string()),
        Value::Number(n) => Some(n.to_string()),
        Value::String(s) => Some(toml_string(s)),
        Value::Sequence(items) => {
            let items: Option<Vec<String>> = items.iter().map(toml_value).collect();
            Some(format!("[{}]", items?.join(", ")))
        }
        _ => None,
    }
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

fn number(value: &Value) -> Option<f64> {
    value.as_f64().or_else(|| value.as_i64().map(|i| i as f64))
}

/// A list of names, or one name alone (Nav2 takes both).
fn listed(value: Option<&Value>) -> Vec<String> {
    match value {
        Some(Value::Sequence(items)) => items
            .iter()
            .filter_map(|v| v.as_str().map(String::from))
            .collect(),
        Some(Value::String(s)) => vec![s.clone()],
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_are_named() {
        assert!(
            read("a: [", "FollowPath", false)
                .unwrap_err()
                .contains("not YAML")
        );
        assert!(
            read("planner_server: {}", "FollowPath", false)
                .unwrap_err()
                .contains("controller_server")
        );
        let dwb = "controller_server:\n  ros__parameters:\n    FollowPath:\n      plugin: dwb_core::DWBLocalPlanner\n";
        let e = read(dwb, "FollowPath", false).unwrap_err();
        assert!(
            e.contains("dwb_core::DWBLocalPlanner") && e.contains("MPPIController"),
            "{e}"
        );
        let e = read(dwb, "Other", false).unwrap_err();
        assert!(e.contains("`Other`"), "{e}");
    }

    const MPPI: &str = "controller_server:\n  ros__parameters:\n    FollowPath:\n      plugin: nav2_mppi_controller::MPPIController\n";

    #[test]
    fn the_planner_server_picks_the_planner() {
        let smac = format!(
            "{MPPI}planner_server:\n  ros__parameters:\n    planner_plugins: [GridBased]\n    \
             GridBased:\n      plugin: nav2_smac_planner::SmacPlanner2D\n"
        );
        let e = read(&smac, "FollowPath", false).unwrap_err();
        assert!(
            e.contains("planner_server.GridBased.plugin")
                && e.contains("SmacPlanner2D")
                && e.contains("NavfnPlanner")
                && e.contains("planner.algorithm"),
            "{e}"
        );
        // A scenario that names its planner does not need the file's.
        let patch = read(&smac, "FollowPath", true).unwrap();
        assert!(!patch.toml.contains("algorithm"), "{}", patch.toml);
        let navfn = format!(
            "{MPPI}planner_server:\n  ros__parameters:\n    planner_plugins: [GridBased]\n    \
             GridBased:\n      plugin: nav2_navfn_planner::NavfnPlanner\n      tolerance: 0.25\n      \
             max_cycles_factor: 4\nglobal_costmap:\n  global_costmap:\n    ros__parameters:\n      \
             robot_radius: 0.22\n      plugins: [inflation_layer]\n      inflation_layer:\n        \
             plugin: nav2_costmap_2d::InflationLayer\n        inflation_radius: 0.55\n"
        );
        let patch = read(&navfn, "FollowPath", false).unwrap();
        for line in [
            "algorithm = \"navfn\"",
            "tolerance = 0.25",
            "robot_radius = 0.22",
            "inflation_radius = 0.55",
        ] {
            assert!(patch.toml.contains(line), "{line} in {}", patch.toml);
        }
        assert_eq!(patch.unused, ["planner_server.GridBased.max_cycles_factor"]);
    }

    #[test]
    fn the_local_costmaps_layers_say_whether_the_footprint_clears() {
        let local = |layers: &str| {
            format!(
                "{MPPI}local_costmap:\n  local_costmap:\n    ros__parameters:\n      {layers}\n      \
                 voxel_layer:\n        plugin: nav2_costmap_2d::VoxelLayer\n      \
                 static_layer:\n        plugin: nav2_costmap_2d::StaticLayer\n      \
                 off:\n        plugin: nav2_costmap_2d::ObstacleLayer\n        \
                 footprint_clearing_enabled: false\n"
            )
        };
        let clearing = |layers: &str| read(&local(layers), "FollowPath", false).unwrap().toml;
        assert!(clearing("plugins: [voxel_layer]").contains("footprint_clearing = true"));
        assert!(
            clearing("plugins: [voxel_layer, static_layer]").contains("footprint_clearing = false")
        );
        assert!(clearing("plugins: [off]").contains("footprint_clearing = false"));
        assert!(!clearing("plugins: []").contains("footprint_clearing"));
    }

    #[test]
    fn the_amcl_node_fills_sensing_amcl() {
        let file = format!(
            "{MPPI}amcl:\n  ros__parameters:\n    alpha1: 0.3\n    max_particles: 1500\n    \
             laser_model_type: \"beam\"\n    base_frame_id: base_footprint\n"
        );
        let toml = read(&file, "FollowPath", false).unwrap().toml;
        for line in [
            "[sensing.amcl]",
            "alpha1 = 0.3",
            "max_particles = 1500",
            "laser_model_type = \"beam\"",
        ] {
            assert!(toml.contains(line), "{line} in {toml}");
        }
        assert!(!toml.contains("base_frame_id"), "{toml}");
    }
}
