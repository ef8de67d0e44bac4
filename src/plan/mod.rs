//! Grid map, A* and waypoints: pure arithmetic, no physics and no rendering.
//!
//! The files are layered one way, each using only those before it: `grid` (cells, ASCII rows,
//! where a cell stands; it reads nothing) ← `costmap` (the clearance from walls; and
//! [`costmap2d`], the Nav2 costmap the controllers see) ← `astar` (the
//! search) ← [`map_file`] (map files, and [`load_map`]: a scenario's `[map]`, its rows or its
//! file, as a grid; the scenario loader calls it to check a map). This file turns a search into
//! the waypoints and says where every run starts ([`Plan::start_pose`]).

mod astar;
pub mod bench;
mod costmap;
pub mod costmap2d;
mod footprint;
mod grid;
pub mod map_file;
pub mod navfn;

use std::path::Path as FsPath;

pub use astar::{Path, astar, octile, search};
pub use costmap::{Clearance, Costmap, line_of_sight, squared_distance_to_walls, supercover};
pub use costmap2d::{Costmap2d, RobotShape};
pub use footprint::Footprint;
pub use grid::{Cell, CellIndex, Grid};
pub use map_file::load_map;

use crate::error::{Error, Result};
pub use crate::planar::Point;
use crate::planar::{Pose2, distance_to_polyline, heading};
use crate::scenario::{MapParams, PlannerAlgorithm, PlannerParams, Scenario, Smoothing};

/// The plan every run follows: the grid, the A* path and the waypoints derived from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The grid planned on.
    pub grid: Grid,
    /// The cell path A* found.
    pub path: Path,
    /// Path cell centres where the direction of travel changes (or the corners of the
    /// shortcut path), plus the first and the last: the start and goal themselves where they
    /// are given in metres.
    pub waypoints: Vec<Point>,
    /// Side of one cell (m).
    pub cell_size_m: f64,
    /// The heading runs start with (rad); `None`: facing waypoint 1.
    pub start_yaw_rad: Option<f64>,
}

impl Plan {
    /// Reads the map (a file relative to `base_dir`) and plans on it with the planner's options.
    pub fn new(map: &MapParams, planner: &PlannerParams, base_dir: &FsPath) -> Result<Self> {
        let (grid, cell_size_m) = load_map(map, base_dir)?;
        let (clearance, smoothing) = Clearance::of(planner, map.file.is_some());
        let inflation_radius_m = clearance.inflation_radius_m;
        let costmap = Costmap::new(&grid, cell_size_m, &clearance);
        for (key, cell, given) in [
            ("map.start", grid.start, map.start),
            ("map.goal", grid.goal, map.goal),
        ] {
            if !costmap.passable(cell) {
                let p = given.unwrap_or_else(|| grid.cell_centre(cell, cell_size_m));
                let nearest = grid.nearest(p, cell_size_m, |c| costmap.passable(c));
                let why = format!(
                    "is within {inflation_radius_m} m of a wall, where \
                     `planner.inflation_radius_m` forbids the robot to stand"
                );
                return Err(Error::scenario(
                    format!("`{key}`"),
                    grid.describe_point(p, Some(cell), &why, nearest, cell_size_m),
                ));
            }
        }
        let path = astar(&grid, &costmap, planner.cut_corners).map_err(|e| {
            // Where the ends were given in metres, or clearance narrows the map, say so in the
            // user's terms.
            if map.start.is_none() && map.goal.is_none() && inflation_radius_m == 0.0 {
                return e;
            }
            let end = |p: Option<Point>, cell: CellIndex| {
                let [x, y] = p.unwrap_or_else(|| grid.cell_centre(cell, cell_size_m));
                format!("[{x}, {y}] (cell row {}, col {})", cell.0, cell.1)
            };
            Error::scenario(
                "`map.start` and `map.goal`",
                format!(
                    "no path from {} to {}: walls{} separate them; move one of them or lower \
                     the clearance",
                    end(map.start, grid.start),
                    end(map.goal, grid.goal),
                    if inflation_radius_m > 0.0 {
                        format!(
                            ", or the {inflation_radius_m} m that `planner.inflation_radius_m` \
                             keeps from them,"
                        )
                    } else {
                        String::new()
                    }
                ),
            )
        })?;
        let mut waypoints = match smoothing {
            Smoothing::None => waypoints(&grid, &path.cells, cell_size_m),
            Smoothing::LineOfSight => line_of_sight(&path.cells, &costmap)
                .into_iter()
                .map(|cell| grid.cell_centre(cell, cell_size_m))
                .collect(),
        };
        if let Some(start) = map.start {
            waypoints[0] = start;
        }
        if let Some(goal) = map.goal {
            let last = waypoints.len() - 1;
            if last == 0 {
                waypoints.push(goal);
            } else {
                waypoints[last] = goal;
            }
        }
        Ok(Plan {
            grid,
            path,
            waypoints,
            cell_size_m,
            start_yaw_rad: map.start_yaw_deg.map(f64::to_radians),
        })
    }

    /// The plan of a scenario's map by its planner: [`Plan::new`] (A*) or [`Plan::navfn`].
    pub fn from_scenario(scenario: &Scenario) -> Result<Self> {
        match scenario.planner.algorithm() {
            PlannerAlgorithm::Astar => {
                Self::new(&scenario.map, &scenario.planner, &scenario.base_dir)
            }
            PlannerAlgorithm::Navfn => {
                let (grid, cell_size_m) = load_map(&scenario.map, &scenario.base_dir)?;
                Self::navfn(grid, cell_size_m, scenario)
            }
        }
    }

    /// Nav2's NavFn on the global costmap of `grid` (`[planner.global_costmap]`, for the robot
    /// as [`global_shape`] gives it): the path from the start to the goal, a point every half
    /// costmap cell.
    pub fn navfn(grid: Grid, cell_size_m: f64, scenario: &Scenario) -> Result<Self> {
        let (map, planner) = (&scenario.map, &scenario.planner);
        let costmap = Costmap2d::global(
            &grid,
            cell_size_m,
            &planner.global_costmap,
            global_shape(scenario),
        )
        .map_err(|why| Error::scenario("`planner.global_costmap.resolution`", why))?;
        let start = map
            .start
            .unwrap_or_else(|| grid.cell_centre(grid.start, cell_size_m));
        let goal = map
            .goal
            .unwrap_or_else(|| grid.cell_centre(grid.goal, cell_size_m));
        let found = navfn::plan(&costmap, start, goal, &planner.navfn).map_err(|why| {
            Error::scenario(
                "`map.start` and `map.goal`",
                format!(
                    "NavFn found no path from [{}, {}] to [{}, {}]: {why} (its global costmap \
                     keeps the robot's inscribed radius, {} m, from walls; \
                     `planner.global_costmap`, `planner.navfn.tolerance`)",
                    start[0],
                    start[1],
                    goal[0],
                    goal[1],
                    costmap.shape.inscribed_radius()
                ),
            )
        })?;
        let mut cells: Vec<CellIndex> = found
            .points
            .iter()
            .filter_map(|&p| grid.cell_at(p, cell_size_m))
            .collect();
        cells.dedup();
        Ok(Plan {
            path: Path {
                cells,
                cost: found.cost,
                expanded: found.updated,
            },
            grid,
            waypoints: found.points,
            cell_size_m,
            start_yaw_rad: map.start_yaw_deg.map(f64::to_radians),
        })
    }

    /// Where every run starts: on waypoint 0, facing waypoint 1 (or `map.start_yaw_deg`).
    pub fn start_pose(&self) -> Pose2 {
        let w = &self.waypoints;
        let facing = w.get(1).map_or(0.0, |next| heading(w[0], *next));
        Pose2::new(w[0][0], w[0][1], self.start_yaw_rad.unwrap_or(facing))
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

    /// The map's rectangle in the map frame: min x, min y, max x, max y (m).
    pub fn bounds_m(&self) -> [f64; 4] {
        self.grid.bounds_m(self.cell_size_m)
    }

    /// Distance from `p` to the waypoint polyline.
    pub fn deviation(&self, p: Point) -> f64 {
        distance_to_polyline(p, &self.waypoints)
    }
}

/// The robot's outline as the global costmap sees it: `planner.global_costmap.robot_radius`,
/// else the rectangle `robot.footprint_m`.
pub fn global_shape(scenario: &Scenario) -> RobotShape {
    match scenario.planner.global_costmap.robot_radius {
        Some(radius) => RobotShape::Circle(radius),
        None => RobotShape::rectangle(scenario.robot.footprint()),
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
