//! Grid map, A* and waypoints: pure arithmetic, no physics and no rendering.

mod astar;
mod grid;

pub use astar::{Path, astar, octile};
pub use grid::{Cell, CellIndex, Grid};

use crate::error::Result;
use crate::scenario::Scenario;

/// A point in world metres (x right, y up).
pub type Point = [f64; 2];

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
    /// Parses the scenario's map and plans on it.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self> {
        let grid = scenario.grid()?;
        let path = astar(&grid, scenario.planner.cut_corners)?;
        let waypoints = waypoints(&grid, &path.cells, scenario.map.cell_size_m);
        Ok(Plan {
            grid,
            path,
            waypoints,
            cell_size_m: scenario.map.cell_size_m,
        })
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

/// Shortest distance from `p` to a polyline (to the single point if it has one vertex).
pub fn distance_to_polyline(p: Point, line: &[Point]) -> f64 {
    if line.len() == 1 {
        return (p[0] - line[0][0]).hypot(p[1] - line[0][1]);
    }
    line.windows(2)
        .map(|w| distance_to_segment(p, w[0], w[1]))
        .fold(f64::INFINITY, f64::min)
}

fn distance_to_segment(p: Point, a: Point, b: Point) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let length2 = dx * dx + dy * dy;
    let t = if length2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - (a[0] + t * dx)).hypot(p[1] - (a[1] + t * dy))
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
    fn polyline_distance() {
        let line = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(distance_to_polyline([5.0, 3.0], &line), 3.0);
        assert_eq!(distance_to_polyline([-3.0, -4.0], &line), 5.0);
        assert_eq!(distance_to_polyline([12.0, 5.0], &line), 2.0);
        assert_eq!(distance_to_polyline([1.0, 1.0], &[[1.0, 4.0]]), 3.0);
    }
}
