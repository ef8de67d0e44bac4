//! `[planner]`: A*'s options and the clearance from walls.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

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
