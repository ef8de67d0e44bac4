//! `[planner]`: which planner, A*'s options and the clearance from walls; Nav2's NavFn
//! (`[planner.navfn]`) and the global costmap it plans on (`[planner.global_costmap]`).

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[planner]`: the planner, A* options, clearance from walls and smoothing.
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
        /// `astar` (the article's) or `navfn` (Nav2's NavFn on the global costmap). Absent:
        /// `astar`, or what a Nav2 params file's `planner_server` plugin names.
        algorithm: PlannerAlgorithm,
    } nested {
        /// `[planner.navfn]`: Nav2's NavFn.
        navfn: NavfnParams => NavfnPatch,
        /// `[planner.global_costmap]`: the costmap NavFn plans on.
        global_costmap: GlobalCostmapParams => GlobalCostmapPatch,
    }
}

section! {
    /// `[planner.navfn]`: Nav2's NavFn planner, by nav2_navfn_planner's names.
    NavfnParams, NavfnPatch, "planner.navfn" {
        /// A goal in an obstacle is moved to the nearest reachable cell within this (m).
        /// Default 0.5.
        tolerance: f64,
        /// A* on the navigation function instead of Dijkstra. Default false.
        use_astar: bool,
        /// Plan through unknown cells. Default true.
        allow_unknown: bool,
    }
}

section! {
    /// `[planner.global_costmap]`: the global costmap as Nav2 builds it: a static layer from the
    /// map and an inflation layer around the robot.
    GlobalCostmapParams, GlobalCostmapPatch, "planner.global_costmap" {
        /// Side of one costmap cell (m); a map cell is split into whole cells no larger.
        /// Default 0.05.
        resolution: f64,
        /// Cells within this distance of a wall are inflated (m; Nav2's `inflation_radius`).
        /// Default 0.7.
        inflation_radius: f64,
        /// How fast the inflated cost falls off beyond the inscribed radius (1/m). Default 3.0.
        cost_scaling_factor: f64,
        /// Keep a map's unknown cells unknown (Nav2's `track_unknown_space`); false: free.
        /// Default true.
        track_unknown_space: bool,
    } optional {
        /// The robot as a circle of this radius (m; Nav2's `robot_radius`). Absent: the
        /// rectangle `robot.footprint_m`, as Nav2's `footprint`.
        robot_radius: f64,
    }
}

/// Which planner turns the map into a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerAlgorithm {
    /// The article's A* over the grid's cells.
    Astar,
    /// Nav2's NavFn: the navigation function over the global costmap, the path by its gradient.
    Navfn,
}

impl PlannerAlgorithm {
    /// The name used in scenario files and reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlannerAlgorithm::Astar => "astar",
            PlannerAlgorithm::Navfn => "navfn",
        }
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
    /// The planner in force: `algorithm`, else A*.
    pub fn algorithm(&self) -> PlannerAlgorithm {
        self.algorithm.unwrap_or(PlannerAlgorithm::Astar)
    }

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
