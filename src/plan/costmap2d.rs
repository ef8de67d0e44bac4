//! The costmap Nav2's followers see, with Nav2's cost meaning: 0 free, 1–252 inflated (falling
//! off exponentially with the distance beyond the robot's inscribed radius), 253 inscribed (the
//! robot's centre here puts its body on a wall), 254 lethal (a wall), 255 no information (off
//! the map). Built from the plan's grid at a finer resolution, inflated exactly as Nav2's
//! inflation layer does.

use super::costmap::squared_distance_to_walls;
use super::grid::{Cell, Grid};
use crate::planar::{Point, Pose2, distance_to_segment};
use crate::scenario::{CostmapParams, GlobalCostmapParams};

/// Nav2's free cell.
pub const FREE_SPACE: u8 = 0;
/// Nav2's cost where the robot's inscribed circle reaches a wall.
pub const INSCRIBED_INFLATED_OBSTACLE: u8 = 253;
/// Nav2's wall cell.
pub const LETHAL_OBSTACLE: u8 = 254;
/// Nav2's unknown cell (here: off the map).
pub const NO_INFORMATION: u8 = 255;

/// The most cells a costmap may have (the article's map at 5 cm has 360,000).
pub const MAX_COSTMAP_CELLS: usize = 64 << 20;

/// The robot's outline as the costmap sees it.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotShape {
    /// A circle of this radius (m): Nav2's `robot_radius`.
    Circle(f64),
    /// A polygon around the robot's centre, in its frame (m): Nav2's `footprint`.
    Polygon(Vec<Point>),
}

impl RobotShape {
    /// The radius of the largest circle inside the outline, around the centre (m).
    pub fn inscribed_radius(&self) -> f64 {
        match self {
            RobotShape::Circle(r) => *r,
            RobotShape::Polygon(points) => edges(points)
                .map(|(a, b)| distance_to_segment([0.0, 0.0], a, b))
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// The radius of the smallest circle around the centre holding the outline (m).
    pub fn circumscribed_radius(&self) -> f64 {
        match self {
            RobotShape::Circle(r) => *r,
            RobotShape::Polygon(points) => {
                points.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max)
            }
        }
    }

    /// A rectangle `[length, width]` centred on the robot.
    pub fn rectangle([length, width]: [f64; 2]) -> Self {
        let (x, y) = (length / 2.0, width / 2.0);
        RobotShape::Polygon(vec![[x, y], [-x, y], [-x, -y], [x, -y]])
    }
}

fn edges(points: &[Point]) -> impl Iterator<Item = (Point, Point)> + '_ {
    let n = points.len();
    (0..n).map(move |i| (points[i], points[(i + 1) % n]))
}

/// A grid of Nav2 costs over the map, row 0 at the map's lower edge (as Nav2's).
#[derive(Debug, Clone, PartialEq)]
pub struct Costmap2d {
    /// Side of one cell (m).
    pub resolution_m: f64,
    /// The lower-left corner of cell (0, 0) in the map frame (m).
    pub origin_m: Point,
    /// Cells along x.
    pub size_x: usize,
    /// Cells along y.
    pub size_y: usize,
    /// Costs, row-major from the lower edge: `costs[y * size_x + x]`.
    pub costs: Vec<u8>,
    /// The robot's outline.
    pub shape: RobotShape,
    /// Nav2's `cost_scaling_factor` (1/m).
    pub cost_scaling_factor: f64,
    /// Whether the walls under the robot's outline now are no obstacle to its next move
    /// ([`Self::footprint_cost_from`]): Nav2's obstacle layer's `footprint_clearing_enabled`.
    pub footprint_clearing: bool,
}

impl Costmap2d {
    /// The costmap of `grid` (cells of `cell_size_m`) for a robot of `shape`, each map cell
    /// split into whole cells no larger than `params.resolution`; `Err` says why it cannot be
    /// (too many cells).
    pub fn new(
        grid: &Grid,
        cell_size_m: f64,
        params: &CostmapParams,
        shape: RobotShape,
    ) -> Result<Self, String> {
        let inflation = Inflation {
            resolution: params.resolution,
            radius: params.inflation_radius,
            cost_scaling_factor: params.cost_scaling_factor,
            resolution_key: "control.costmap.resolution",
        };
        let mut map = Self::build(
            grid,
            cell_size_m,
            &inflation,
            shape,
            Unknown::AsTheGridHasThem,
        )?;
        map.footprint_clearing = params.footprint_clearing;
        Ok(map)
    }

    /// The global costmap Nav2's planner sees: the static layer from `grid` (its walls lethal; a
    /// map file's unknown cells [`NO_INFORMATION`] with `track_unknown_space`, else free) and
    /// the inflation layer around a robot of `shape`.
    pub fn global(
        grid: &Grid,
        cell_size_m: f64,
        params: &GlobalCostmapParams,
        shape: RobotShape,
    ) -> Result<Self, String> {
        let inflation = Inflation {
            resolution: params.resolution,
            radius: params.inflation_radius,
            cost_scaling_factor: params.cost_scaling_factor,
            resolution_key: "planner.global_costmap.resolution",
        };
        let unknown = if params.track_unknown_space {
            Unknown::NoInformation
        } else {
            Unknown::Free
        };
        Self::build(grid, cell_size_m, &inflation, shape, unknown)
    }

    fn build(
        grid: &Grid,
        cell_size_m: f64,
        inflation: &Inflation,
        shape: RobotShape,
        unknown: Unknown,
    ) -> Result<Self, String> {
        let split = split_into(cell_size_m, inflation.resolution);
        let resolution_m = cell_size_m / split as f64;
        let (size_x, size_y) = (grid.cols() * split, grid.rows() * split);
        if size_x.saturating_mul(size_y) > MAX_COSTMAP_CELLS {
            return Err(format!(
                "the costmap of a {} × {} map at {resolution_m} m would have {size_x} × {size_y} \
                 cells, more than {MAX_COSTMAP_CELLS}: raise `{}`",
                grid.cols(),
                grid.rows(),
                inflation.resolution_key
            ));
        }
        let mut walls = vec![false; size_x * size_y];
        let mut unknown_cells = Vec::new();
        for (y, row) in walls.chunks_exact_mut(size_x).enumerate() {
            let grid_row = grid.rows() - 1 - y / split;
            for (x, wall) in row.iter_mut().enumerate() {
                let cell = (grid_row, x / split);
                if unknown != Unknown::AsTheGridHasThem && grid.is_unknown(cell) {
                    if unknown == Unknown::NoInformation {
                        unknown_cells.push(y * size_x + x);
                    }
                } else {
                    *wall = grid.cell(cell) == Cell::Wall;
                }
            }
        }
        let inflation_cells = (inflation.radius / resolution_m).ceil() as u64 + 1;
        let cap = inflation_cells * inflation_cells;
        let squared = squared_distance_to_walls(&walls, size_y, size_x, cap);
        let inscribed = shape.inscribed_radius();
        let scaling = inflation.cost_scaling_factor;
        let mut costs: Vec<u8> = squared
            .iter()
            .map(|&d2| {
                let d = (d2 as f64).sqrt() * resolution_m;
                if d2 >= cap || d > inflation.radius + 1e-9 {
                    FREE_SPACE
                } else {
                    inflation_cost(d, d2 == 0, inscribed, scaling)
                }
            })
            .collect();
        // Nav2's inflation layer leaves an unknown cell unknown unless it is inscribed.
        for i in unknown_cells {
            if costs[i] < INSCRIBED_INFLATED_OBSTACLE {
                costs[i] = NO_INFORMATION;
            }
        }
        Ok(Costmap2d {
            resolution_m,
            origin_m: grid.origin_m(),
            size_x,
            size_y,
            costs,
            shape,
            cost_scaling_factor: scaling,
            footprint_clearing: false,
        })
    }

    /// The cell holding `p`, if it is on the map.
    #[inline]
    pub fn world_to_map(&self, p: Point) -> Option<(usize, usize)> {
        let x = (p[0] - self.origin_m[0]) / self.resolution_m;
        let y = (p[1] - self.origin_m[1]) / self.resolution_m;
        (x >= 0.0 && y >= 0.0 && x < self.size_x as f64 && y < self.size_y as f64)
            .then_some((x as usize, y as usize))
    }

    /// The cost at `p`: [`NO_INFORMATION`] off the map.
    #[inline]
    pub fn cost_at(&self, p: Point) -> u8 {
        self.world_to_map(p)
            .map_or(NO_INFORMATION, |(x, y)| self.costs[y * self.size_x + x])
    }

    /// The highest cost under the robot's outline at `pose` (x, y, yaw): its centre's cost for
    /// a circle, the cells along its polygon's edges otherwise (Nav2's footprint cost).
    pub fn footprint_cost(&self, x: f64, y: f64, yaw: f64) -> u8 {
        self.outline_cost(Pose2::new(x, y, yaw), |_| false)
    }

    /// [`Self::footprint_cost`] at `at` for a robot standing at `now`: with
    /// [`Self::footprint_clearing`], the cells its outline at `now` covers count as free, as
    /// Nav2's obstacle layer clears them (a wall the robot already touches stops only a move
    /// onto further wall cells, and never the robot where it stands).
    pub fn footprint_cost_from(&self, at: Pose2, now: Pose2) -> u8 {
        if !self.footprint_clearing {
            return self.outline_cost(at, |_| false);
        }
        let half = 0.5 * self.resolution_m;
        match &self.shape {
            RobotShape::Circle(r) => self.outline_cost(at, |c| {
                let dx = ((c[0] - now.x).abs() - half).max(0.0);
                let dy = ((c[1] - now.y).abs() - half).max(0.0);
                dx.hypot(dy) <= *r
            }),
            RobotShape::Polygon(points) => {
                let outline: Vec<Point> = points.iter().map(|&p| world(now, p)).collect();
                self.outline_cost(at, |c| square_meets_polygon(c, half, &outline))
            }
        }
    }

    /// The highest cost under the outline at `pose`, the lethal cells whose centre `cleared`
    /// accepts counted as free.
    fn outline_cost(&self, pose: Pose2, cleared: impl Fn(Point) -> bool) -> u8 {
        let cost_of = |p: Point| -> u8 {
            let Some((cx, cy)) = self.world_to_map(p) else {
                return NO_INFORMATION;
            };
            let cost = self.costs[cy * self.size_x + cx];
            if cost == LETHAL_OBSTACLE && cleared(self.cell_centre(cx, cy)) {
                FREE_SPACE
            } else {
                cost
            }
        };
        let RobotShape::Polygon(points) = &self.shape else {
            return cost_of(pose.position());
        };
        let mut worst = FREE_SPACE;
        for (a, b) in edges(points) {
            let (a, b) = (world(pose, a), world(pose, b));
            let steps =
                ((b[0] - a[0]).hypot(b[1] - a[1]) / (0.5 * self.resolution_m)).ceil() as usize;
            for i in 0..=steps.max(1) {
                let t = i as f64 / steps.max(1) as f64;
                let cost = cost_of([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                if cost == LETHAL_OBSTACLE || cost == NO_INFORMATION {
                    return cost;
                }
                worst = worst.max(cost);
            }
        }
        worst
    }

    /// The centre of cell (`x`, `y`) in the map frame (m).
    fn cell_centre(&self, x: usize, y: usize) -> Point {
        [
            self.origin_m[0] + (x as f64 + 0.5) * self.resolution_m,
            self.origin_m[1] + (y as f64 + 0.5) * self.resolution_m,
        ]
    }
}

/// `p`, in the robot's frame at `pose`, in the map frame.
fn world(pose: Pose2, p: Point) -> Point {
    let (sin, cos) = pose.yaw.sin_cos();
    [
        pose.x + cos * p[0] - sin * p[1],
        pose.y + sin * p[0] + cos * p[1],
    ]
}

/// Whether the axis-aligned square of half side `half` around `centre` and the convex
/// `polygon` overlap (separating axes: the square's two, each edge's normal).
fn square_meets_polygon(centre: Point, half: f64, polygon: &[Point]) -> bool {
    let apart = |axis: Point| {
        let (lo, hi) = polygon
            .iter()
            .map(|p| (p[0] - centre[0]) * axis[0] + (p[1] - centre[1]) * axis[1])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
                (lo.min(d), hi.max(d))
            });
        let reach = half * (axis[0].abs() + axis[1].abs());
        lo > reach || hi < -reach
    };
    if apart([1.0, 0.0]) || apart([0.0, 1.0]) {
        return false;
    }
    !edges(polygon).any(|(a, b)| apart([a[1] - b[1], b[0] - a[0]]))
}

/// Into how many whole cells a side each map cell of `cell_size_m` splits so that they are no
/// larger than `resolution_m` (at least 1).
pub fn split_into(cell_size_m: f64, resolution_m: f64) -> usize {
    (cell_size_m / resolution_m - 1e-9).ceil().max(1.0) as usize
}

/// An inflation layer's settings, and the key that sets its resolution (for errors).
struct Inflation {
    resolution: f64,
    radius: f64,
    cost_scaling_factor: f64,
    resolution_key: &'static str,
}

/// What a map file's unknown cells are in a costmap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unknown {
    /// What `map.unknown` made of them (the followers' costmap).
    AsTheGridHasThem,
    /// [`NO_INFORMATION`] where no wall's inscribed radius reaches, not inflated around (Nav2's
    /// `track_unknown_space`).
    NoInformation,
    /// Free.
    Free,
}

/// Nav2's inflation layer's cost at `d` metres from the nearest wall cell's centre (`on_wall`:
/// the cell is a wall), for a robot whose inscribed radius is `inscribed` (m).
pub fn inflation_cost(d: f64, on_wall: bool, inscribed: f64, cost_scaling_factor: f64) -> u8 {
    if on_wall {
        LETHAL_OBSTACLE
    } else if d <= inscribed {
        INSCRIBED_INFLATED_OBSTACLE
    } else {
        let factor = (-cost_scaling_factor * (d - inscribed)).exp();
        (f64::from(INSCRIBED_INFLATED_OBSTACLE - 1) * factor) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(resolution: f64) -> CostmapParams {
        CostmapParams {
            resolution,
            inflation_radius: 0.7,
            cost_scaling_factor: 3.0,
            footprint_clearing: true,
            robot_radius: None,
        }
    }

    #[test]
    fn costs_follow_nav2s_inflation_layer() {
        let rows: Vec<String> = ["S....", ".....", "..#..", ".....", "....G"]
            .iter()
            .map(|r| r.to_string())
            .collect();
        let grid = Grid::parse(&rows, 3.0).unwrap();
        let map = Costmap2d::new(&grid, 1.0, &params(0.25), RobotShape::Circle(0.3)).unwrap();
        assert_eq!((map.size_x, map.size_y, map.resolution_m), (20, 20, 0.25));
        // The wall is cells 8..12 on both axes (2 m to 3 m).
        assert_eq!(map.cost_at([2.5, 2.5]), LETHAL_OBSTACLE);
        // One cell beside the wall: 0.25 m from its nearest wall cell's centre, inside 0.3.
        assert_eq!(map.cost_at([1.9, 2.5]), INSCRIBED_INFLATED_OBSTACLE);
        // Two cells off: 0.5 m, 252·e^(−3·0.2) = 138.3.
        assert_eq!(map.cost_at([1.6, 2.5]), 138);
        // Beyond the inflation radius: free; off the map: no information.
        assert_eq!(map.cost_at([0.1, 0.1]), FREE_SPACE);
        assert_eq!(map.cost_at([-0.1, 0.1]), NO_INFORMATION);
        assert_eq!(inflation_cost(0.7, false, 0.3, 3.0), 75);
    }

    /// A 4 × 3 m map at 0.1 m with one wall cell, x 3–4 m, y 1–2 m.
    fn one_wall_cell(shape: RobotShape) -> Costmap2d {
        let rows: Vec<String> = ["S...", "....", "...G"]
            .iter()
            .map(|r| r.to_string())
            .collect();
        let mut grid = Grid::parse(&rows, 3.0).unwrap();
        grid.set((1, 3), Cell::Wall);
        Costmap2d::new(&grid, 1.0, &params(0.1), shape).unwrap()
    }

    #[test]
    fn a_rectangles_radii_and_outline_cost() {
        let shape = RobotShape::rectangle([1.0, 0.69]);
        assert!((shape.inscribed_radius() - 0.345).abs() < 1e-12);
        assert!((shape.circumscribed_radius() - 0.5f64.hypot(0.345)).abs() < 1e-12);
        let map = one_wall_cell(shape);
        // Facing the wall 0.45 m before it, the front edge lies on it; turned 90°, it does not.
        assert_eq!(map.footprint_cost(2.55, 1.5, 0.0), LETHAL_OBSTACLE);
        assert!(map.footprint_cost(2.55, 1.5, std::f64::consts::FRAC_PI_2) < LETHAL_OBSTACLE);
    }

    #[test]
    fn footprint_clearing_frees_the_cells_under_the_robot_now_only() {
        let mut map = one_wall_cell(RobotShape::rectangle([1.0, 0.69]));
        // The front edge 0.05 m into the wall (x from 3 m).
        let now = Pose2::new(2.55, 1.5, 0.0);
        assert_eq!(map.footprint_cost(2.55, 1.5, 0.0), LETHAL_OBSTACLE);
        assert!(map.footprint_cost_from(now, now) < LETHAL_OBSTACLE);
        // Backing off is free; turned on the spot the corners sweep cells it does not cover now.
        assert!(map.footprint_cost_from(Pose2::new(2.4, 1.5, 0.0), now) < LETHAL_OBSTACLE);
        assert_eq!(
            map.footprint_cost_from(Pose2::new(2.75, 1.5, 0.0), now),
            LETHAL_OBSTACLE
        );
        assert_eq!(
            map.footprint_cost_from(Pose2::new(2.55, 1.5, 0.3), now),
            LETHAL_OBSTACLE
        );
        map.footprint_clearing = false;
        assert_eq!(map.footprint_cost_from(now, now), LETHAL_OBSTACLE);
        // A circle clears the cells its disc covers.
        map.shape = RobotShape::Circle(0.3);
        map.footprint_clearing = true;
        let at_wall = Pose2::new(3.05, 1.5, 0.0);
        assert_eq!(map.footprint_cost(3.05, 1.5, 0.0), LETHAL_OBSTACLE);
        assert!(map.footprint_cost_from(at_wall, at_wall) < LETHAL_OBSTACLE);
        assert_eq!(
            map.footprint_cost_from(Pose2::new(3.5, 1.5, 0.0), at_wall),
            LETHAL_OBSTACLE
        );
    }
}
