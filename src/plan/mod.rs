//! Grid map, A* and waypoints: pure arithmetic, no physics and no rendering.
//!
//! Owns the map text → [`Grid`] conversion (the scenario loader calls it to check a map), the
//! search, the waypoints and where every run starts ([`Plan::start_pose`]).

mod astar;
mod grid;

pub use astar::{Path, astar, octile};
pub use grid::{Cell, CellIndex, Grid};

use crate::error::Result;
pub use crate::planar::Point;
use crate::planar::{Pose2, distance_to_polyline, heading};
use crate::scenario::{MapParams, PlannerParams, Scenario};

/// The plan every run follows: the grid, the A* path and the waypoints derived from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub grid: Grid,
    pub path: Path,
    /// Path cell centres where the direction of travel changes, plus the first and the last.
    pub waypoints: Vec<Point>,
    pub cell_size_m: f64,
}

impl Plan {
    /// Parses the map and plans on it with the planner's options.
    pub fn new(map: &MapParams, planner: &PlannerParams) -> Result<Self> {
        let grid = Grid::from_map(map)?;
        let path = astar(&grid, planner.cut_corners)?;
        let waypoints = waypoints(&grid, &path.cells, map.cell_size_m);
        Ok(Plan {
            grid,
            path,
            waypoints,
            cell_size_m: map.cell_size_m,
        })
    }

    /// [`Plan::new`] on a scenario's map and planner.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self> {
        Self::new(&scenario.map, &scenario.planner)
    }

    /// Where every run starts: on waypoint 0, facing waypoint 1.
    pub fn start_pose(&self) -> Pose2 {
        let w = &self.waypoints;
        let yaw = w.get(1).map_or(0.0, |next| heading(w[0], *next));
        Pose2::new(w[0][0], w[0][1], yaw)
    }

    /// The goal: the last waypoint.
    pub fn goal(&self) -> Point {
        self.waypoints[self.waypoints.len() - 1]
    }

    /// Map size in metres (width, height).
    pub fn extent_m(&self) -> [f64; 2] {
        [
            self.grid.cols() as f64 * self.cell_size_m,
            self.grid.rows() as f64 * self.cell_size_m,
        ]
    }

    /// Distance from `p` to the waypoint polyline.
    pub fn deviation(&self, p: Point) -> f64 {
        distance_to_polyline(p, &self.waypoints)
    }
}

/// Keeps the first cell, the last, and every cell where the step direction changes.
pub fn waypoints(grid: &Grid, cells: &[CellIndex], cell_size_m: f64) -> Vec<Point> {
    let direction =
        |a: CellIndex, b: CellIndex| (b.0 as isize - a.0 as isize, b.1 as isize - a.1 as isize);
    let mut kept = Vec::new();
    for (i, &cell) in cells.iter().enumerate() {
        let turn = i > 0
            && i + 1 < cells.len()
            && direction(cells[i - 1], cell) != direction(cell, cells[i + 1]);
        if i == 0 || i + 1 == cells.len() || turn {
            kept.push(grid.cell_centre(cell, cell_size_m));
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn article_waypoints_are_exact() {
        let plan = Plan::from_scenario(&Scenario::article().unwrap()).unwrap();
        let expected = [
            [2.25, 2.25],
            [14.25, 14.25],
            [14.25, 17.25],
            [17.25, 17.25],
            [17.25, 24.75],
            [18.75, 26.25],
            [26.25, 26.25],
            [27.75, 27.75],
        ];
        assert_eq!(plan.waypoints, expected);
        assert_eq!(plan.extent_m(), [30.0, 30.0]);
    }

    #[test]
    fn runs_start_on_waypoint_0_facing_waypoint_1() {
        let plan = Plan::from_scenario(&Scenario::article().unwrap()).unwrap();
        let start = plan.start_pose();
        assert_eq!((start.x, start.y), (2.25, 2.25));
        assert!((start.yaw - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }

    #[test]
    fn a_bad_map_names_its_file_and_cell() {
        let mut scenario = Scenario::article().unwrap();
        scenario.map.rows[3] = "S".into();
        let e = Plan::from_scenario(&scenario).unwrap_err().to_string();
        assert!(e.contains("map.rows") && e.contains("row 3 has 1"), "{e}");
    }
}
