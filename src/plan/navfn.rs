//! Nav2's NavFn planner (nav2_navfn_planner), in its three steps: the **cost array** from the
//! global costmap, the **potential** (the navigation function) spread from the robot by
//! Dijkstra (or A*) with NavFn's planar-wave update and its threshold-bucketed priority
//! buffers, and the **path** by descending the potential's interpolated gradient from the goal.
//!
//! Differences from Nav2, stated: the path's points are cell centres (Nav2's `mapToWorld` drops
//! the half cell, shifting its path half a cell towards the map's origin); a goal outside the
//! costmap is an error, not a silent clamp.

use super::costmap2d::{Costmap2d, INSCRIBED_INFLATED_OBSTACLE, NO_INFORMATION};
use crate::planar::Point;
use crate::scenario::NavfnParams;

/// NavFn's cost of open space: a free cell costs this, an inflated one more.
pub const COST_NEUTRAL: u8 = 50;
/// NavFn's cost of a cell it never enters.
pub const COST_OBS: u8 = 254;
/// How much of a costmap cost NavFn adds to [`COST_NEUTRAL`].
const COST_FACTOR: f32 = 0.8;
/// A cell's potential before the wave reaches it.
pub const POT_HIGH: f32 = 1.0e10;
/// Each priority buffer's capacity: NavFn drops pushes past it.
const PRIORITY_BUF_SIZE: usize = 10_000;
/// The priority threshold's step (NavFn's `priInc`).
const PRIORITY_INCREMENT: f32 = 2.0 * COST_NEUTRAL as f32;
/// The gradient descent's step (cells).
const PATH_STEP: f32 = 0.5;
/// The path's extraction stops after the longer side times this (Nav2's `max_cycles_factor`).
const MAX_CYCLES_FACTOR: usize = 4;

/// A path NavFn found.
#[derive(Debug, Clone, PartialEq)]
pub struct NavfnPath {
    /// From the robot to the goal (or the reachable point nearest it within the tolerance), in
    /// the map frame (m), half a cell apart.
    pub points: Vec<Point>,
    /// The potential at the goal: the path's cost in NavFn's units.
    pub cost: f64,
    /// Cells the propagation updated.
    pub updated: usize,
}

/// Why NavFn found no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavfnError {
    /// The start or the goal lies off the costmap (or the start on its outermost cells).
    #[error("the {0} is off the map")]
    OffMap(&'static str),
    /// No cell within the tolerance of the goal is reachable.
    #[error("no free cell within {tolerance_m} m of the goal is reachable from the start")]
    Unreachable {
        /// `planner.navfn.tolerance` (m).
        tolerance_m: f64,
    },
    /// The gradient descent did not reach the robot (NavFn's "no path from potential").
    #[error("the potential's gradient did not lead back to the start")]
    Descent,
}

/// NavFn's cost array for `costmap`: free and inflated cells `COST_NEUTRAL + 0.8·cost`,
/// inscribed and lethal cells [`COST_OBS`], unknown cells passable at the highest cost where
/// `allow_unknown`, the outermost cells [`COST_OBS`].
pub fn cost_array(costmap: &Costmap2d, allow_unknown: bool) -> Vec<u8> {
    let (nx, ny) = (costmap.size_x, costmap.size_y);
    let mut costs: Vec<u8> = costmap
        .costs
        .iter()
        .map(|&c| {
            if c < INSCRIBED_INFLATED_OBSTACLE {
                (f32::from(COST_NEUTRAL) + COST_FACTOR * f32::from(c)).min(f32::from(COST_OBS - 1))
                    as u8
            } else if c == NO_INFORMATION && allow_unknown {
                COST_OBS - 1
            } else {
                COST_OBS
            }
        })
        .collect();
    for x in 0..nx {
        costs[x] = COST_OBS;
        costs[(ny - 1) * nx + x] = COST_OBS;
    }
    for y in 0..ny {
        costs[y * nx] = COST_OBS;
        costs[y * nx + nx - 1] = COST_OBS;
    }
    costs
}

/// The navigation function over `costs` (`nx` wide): the potential, 0 at `from`, spread until
/// it reaches `until` (or everywhere it can), as NavFn's `propNavFnDijkstra` (or, with
/// `use_astar`, `propNavFnAstar`, its priorities raised by the distance to `until`). Returns
/// the potentials and how many cells were updated.
pub fn potential(
    costs: &[u8],
    nx: usize,
    from: usize,
    until: usize,
    use_astar: bool,
) -> (Vec<f32>, usize) {
    let ns = costs.len();
    let ny = ns / nx;
    let mut pot = vec![POT_HIGH; ns];
    let mut pending = vec![false; ns];
    let (mut cur, mut next, mut over) = (Vec::new(), Vec::new(), Vec::new());
    let push = |buf: &mut Vec<usize>, pending: &mut [bool], n: usize| {
        if !pending[n] && costs[n] < COST_OBS && buf.len() < PRIORITY_BUF_SIZE {
            buf.push(n);
            pending[n] = true;
        }
    };
    let (ux, uy) = ((until % nx) as f32, (until / nx) as f32);
    let distance = |n: usize| {
        let (x, y) = ((n % nx) as f32, (n / nx) as f32);
        (x - ux).hypot(y - uy) * f32::from(COST_NEUTRAL)
    };
    let mut threshold = f32::from(COST_OBS);
    if use_astar {
        threshold += distance(from);
    }
    pot[from] = 0.0;
    for n in [from + 1, from - 1, from - nx, from + nx] {
        push(&mut cur, &mut pending, n);
    }
    let cycles = (nx * ny / 20).max(nx + ny);
    let mut updated = 0;
    for _ in 0..cycles {
        if cur.is_empty() && next.is_empty() {
            break;
        }
        updated += cur.len();
        for &n in &cur {
            pending[n] = false;
        }
        for &n in &cur {
            let Some(value) = update_cell(&pot, costs, nx, n) else {
                continue;
            };
            pot[n] = value;
            let priority = if use_astar {
                value + distance(n)
            } else {
                value
            };
            let buf = if priority < threshold {
                &mut next
            } else {
                &mut over
            };
            for m in [n - 1, n + 1, n - nx, n + nx] {
                let edge = std::f32::consts::FRAC_1_SQRT_2 * f32::from(costs[m]);
                if pot[m] > priority + edge {
                    push(buf, &mut pending, m);
                }
            }
        }
        std::mem::swap(&mut cur, &mut next);
        next.clear();
        if cur.is_empty() {
            threshold += PRIORITY_INCREMENT;
            std::mem::swap(&mut cur, &mut over);
        }
        if pot[until] < POT_HIGH {
            break;
        }
    }
    (pot, updated)
}

/// NavFn's planar-wave update of cell `n`: its new potential from its two lowest 4-neighbours
/// (a quadratic approximation of the wave's arrival), where that lowers it.
fn update_cell(pot: &[f32], costs: &[u8], nx: usize, n: usize) -> Option<f32> {
    if costs[n] >= COST_OBS {
        return None;
    }
    let (l, r, u, d) = (pot[n - 1], pot[n + 1], pot[n - nx], pot[n + nx]);
    let tc = if l < r { l } else { r };
    let mut ta = if u < d { u } else { d };
    let hf = f32::from(costs[n]);
    let mut dc = tc - ta;
    if dc < 0.0 {
        dc = -dc;
        ta = tc;
    }
    let value = if dc >= hf {
        ta + hf
    } else {
        let div = dc / hf;
        ta + hf * (-0.2301 * div * div + 0.5307 * div + 0.7040)
    };
    (value < pot[n]).then_some(value)
}

/// The path from cell `goal` down the potential to where it is below [`COST_NEUTRAL`] (the
/// robot's cell), as NavFn's `calcPath`: steps of half a cell along the interpolated gradient,
/// and to the lowest of the eight neighbours where the potential's edge is near or the descent
/// oscillates. Points in cells (x, y), from the goal to the robot; `None` where it fails.
pub fn descend(pot: &[f32], nx: usize, goal: usize, robot: usize) -> Option<Vec<[f32; 2]>> {
    let ns = pot.len();
    let max_cycles = nx.max(ns / nx) * MAX_CYCLES_FACTOR;
    let mut grad = vec![[0.0f32; 2]; ns];
    let mut done = vec![false; ns];
    let mut gradient = |n: usize| -> [f32; 2] {
        if !done[n] {
            grad[n] = cell_gradient(pot, nx, n);
            done[n] = true;
        }
        grad[n]
    };
    let mut stc = goal;
    let (mut dx, mut dy) = (0.0f32, 0.0f32);
    let mut path: Vec<[f32; 2]> = Vec::new();
    for _ in 0..max_cycles {
        let nearest = (stc as isize + dx.round() as isize + nx as isize * dy.round() as isize)
            .clamp(0, ns as isize - 1) as usize;
        if pot[nearest] < f32::from(COST_NEUTRAL) {
            path.push([(robot % nx) as f32, (robot / nx) as f32]);
            return Some(path);
        }
        let x = stc % nx;
        if stc < nx + 1 || stc + nx + 1 >= ns || x == 0 || x == nx - 1 {
            return None;
        }
        path.push([(stc % nx) as f32 + dx, (stc / nx) as f32 + dy]);
        let k = path.len();
        let oscillation = k > 2 && path[k - 1] == path[k - 3];
        let around = [
            stc - nx - 1,
            stc - nx,
            stc - nx + 1,
            stc - 1,
            stc + 1,
            stc + nx - 1,
            stc + nx,
            stc + nx + 1,
        ];
        if oscillation || pot[stc] >= POT_HIGH || around.iter().any(|&n| pot[n] >= POT_HIGH) {
            // Follow the grid: to the lowest neighbour (NavFn compares integer potentials).
            let (mut min_cell, mut min_pot) = (stc, pot[stc] as i64);
            for n in around {
                if (pot[n] as i64) < min_pot {
                    (min_cell, min_pot) = (n, pot[n] as i64);
                }
            }
            stc = min_cell;
            (dx, dy) = (0.0, 0.0);
            if pot[stc] >= POT_HIGH {
                return None;
            }
        } else {
            let [g00, g10, g01, g11] = [stc, stc + 1, stc + nx, stc + nx + 1].map(&mut gradient);
            let x = (1.0 - dy) * ((1.0 - dx) * g00[0] + dx * g10[0])
                + dy * ((1.0 - dx) * g01[0] + dx * g11[0]);
            let y = (1.0 - dy) * ((1.0 - dx) * g00[1] + dx * g10[1])
                + dy * ((1.0 - dx) * g01[1] + dx * g11[1]);
            if x == 0.0 && y == 0.0 {
                return None;
            }
            let step = PATH_STEP / x.hypot(y);
            dx += x * step;
            dy += y * step;
            if dx > 1.0 {
                stc += 1;
                dx -= 1.0;
            }
            if dx < -1.0 {
                stc -= 1;
                dx += 1.0;
            }
            if dy > 1.0 {
                stc += nx;
                dy -= 1.0;
            }
            if dy < -1.0 {
                stc -= nx;
                dy += 1.0;
            }
        }
    }
    None
}

/// NavFn's `gradCell`: the potential's downhill direction at cell `n`, normalised (pointing out
/// of an obstacle towards a reached neighbour where `n` was never reached).
fn cell_gradient(pot: &[f32], nx: usize, n: usize) -> [f32; 2] {
    if n < nx || n > pot.len() - nx - 1 {
        return [0.0, 0.0];
    }
    let cv = pot[n];
    let (l, r, u, d) = (pot[n - 1], pot[n + 1], pot[n - nx], pot[n + nx]);
    let (mut dx, mut dy) = (0.0f32, 0.0f32);
    if cv >= POT_HIGH {
        let obs = f32::from(COST_OBS);
        if l < POT_HIGH {
            dx = -obs;
        } else if r < POT_HIGH {
            dx = obs;
        }
        if u < POT_HIGH {
            dy = -obs;
        } else if d < POT_HIGH {
            dy = obs;
        }
    } else {
        if l < POT_HIGH {
            dx += l - cv;
        }
        if r < POT_HIGH {
            dx += cv - r;
        }
        if u < POT_HIGH {
            dy += u - cv;
        }
        if d < POT_HIGH {
            dy += cv - d;
        }
    }
    let norm = dx.hypot(dy);
    if norm > 0.0 {
        [dx / norm, dy / norm]
    } else {
        [0.0, 0.0]
    }
}

/// Plans from `start` to `goal` (map frame, m) on `costmap` as Nav2's NavfnPlanner does: the
/// robot's own cell cleared, the potential spread from it, a goal that the wave did not reach
/// moved to the nearest reached point within `tolerance`, and the path descended from there
/// and ended on the goal itself (Nav2's `smoothApproachToGoal`).
pub fn plan(
    costmap: &Costmap2d,
    start: Point,
    goal: Point,
    params: &NavfnParams,
) -> Result<NavfnPath, NavfnError> {
    let nx = costmap.size_x;
    let index = |p: Point| costmap.world_to_map(p).map(|(x, y)| y * nx + x);
    // The outermost cells are NavFn's border: never entered.
    let inside = |n: usize| {
        let (x, y) = (n % nx, n / nx);
        x > 0 && y > 0 && x < nx - 1 && y < costmap.size_y - 1
    };
    let from = index(start)
        .filter(|&n| inside(n))
        .ok_or(NavfnError::OffMap("start"))?;
    let to = index(goal).ok_or(NavfnError::OffMap("goal"))?;
    let mut costs = cost_array(costmap, params.allow_unknown);
    // Nav2's clearRobotCell: the robot's cell is free whatever the costmap says.
    costs[from] = COST_NEUTRAL;
    let (pot, updated) = potential(&costs, nx, from, to, params.use_astar);
    let res = costmap.resolution_m;
    let target = if pot[to] < POT_HIGH {
        Some((goal, to))
    } else {
        // The point nearest the goal, on a grid of the costmap's resolution around it, whose
        // cell the wave reached.
        let tolerance = params.tolerance;
        let mut best: Option<(f64, Point, usize)> = None;
        let steps = (2.0 * tolerance / res + 1e-9).floor() as usize;
        for iy in 0..=steps {
            for ix in 0..=steps {
                let p = [
                    goal[0] - tolerance + ix as f64 * res,
                    goal[1] - tolerance + iy as f64 * res,
                ];
                let Some(n) = index(p) else { continue };
                let d2 = (p[0] - goal[0]).powi(2) + (p[1] - goal[1]).powi(2);
                if pot[n] < POT_HIGH && best.is_none_or(|(b, _, _)| d2 < b) {
                    best = Some((d2, p, n));
                }
            }
        }
        best.map(|(_, p, n)| (p, n))
    };
    let Some((end, end_cell)) = target else {
        return Err(NavfnError::Unreachable {
            tolerance_m: params.tolerance,
        });
    };
    let cells = descend(&pot, nx, end_cell, from).ok_or(NavfnError::Descent)?;
    let [ox, oy] = costmap.origin_m;
    let mut points: Vec<Point> = cells
        .iter()
        .rev()
        .map(|&[x, y]| {
            [
                ox + (f64::from(x) + 0.5) * res,
                oy + (f64::from(y) + 0.5) * res,
            ]
        })
        .collect();
    points[0] = start;
    points.push(end);
    // Nav2's smoothApproachToGoal: the last descended point is dropped where the goal is
    // nearer the one before it.
    let k = points.len();
    if k >= 3 {
        let d2 = |a: Point, b: Point| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        if d2(points[k - 2], points[k - 3]) > d2(end, points[k - 3]) {
            points.remove(k - 2);
        }
    }
    points.dedup();
    Ok(NavfnPath {
        points,
        cost: f64::from(pot[end_cell]),
        updated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::costmap2d::RobotShape;
    use crate::plan::grid::{Cell, Grid};
    use crate::scenario::GlobalCostmapParams;

    fn params() -> NavfnParams {
        NavfnParams {
            tolerance: 0.5,
            use_astar: false,
            allow_unknown: true,
        }
    }

    fn open_costmap(rows: usize, cols: usize, walls: &[(usize, usize)]) -> Costmap2d {
        let mut grid = Grid::from_cells(rows, cols, vec![Cell::Free; rows * cols], 1.0, [0.0; 2]);
        for &w in walls {
            grid.set(w, Cell::Wall);
        }
        let global = GlobalCostmapParams {
            resolution: 0.1,
            inflation_radius: 0.0,
            cost_scaling_factor: 3.0,
            track_unknown_space: true,
            robot_radius: Some(0.05),
        };
        Costmap2d::global(&grid, 0.1, &global, RobotShape::Circle(0.05)).unwrap()
    }

    #[test]
    fn costs_map_as_navfn_maps_them() {
        let mut map = open_costmap(5, 5, &[]);
        map.costs[12] = 100;
        map.costs[13] = INSCRIBED_INFLATED_OBSTACLE;
        map.costs[7] = NO_INFORMATION;
        let costs = cost_array(&map, true);
        // 50 + 0.8 · 100 = 130; inscribed is an obstacle; unknown the dearest passable cost.
        assert_eq!(
            (costs[12], costs[13], costs[7], costs[6]),
            (130, 254, 253, 50)
        );
        assert_eq!(cost_array(&map, false)[7], COST_OBS);
        // The border is an obstacle.
        assert!((0..5).all(|i| costs[i] == COST_OBS && costs[i * 5] == COST_OBS));
    }

    #[test]
    fn the_wave_on_open_ground_follows_the_planar_update() {
        let map = open_costmap(9, 9, &[]);
        let costs = cost_array(&map, true);
        let (pot, _) = potential(&costs, 9, 4 * 9 + 4, 9 + 1, false);
        // One cell off along an axis: ta + hf with hf = 50, from the neighbour at 0 (its
        // other neighbours still unreached).
        assert_eq!(pot[4 * 9 + 5], 50.0);
        // Diagonal: both lowest neighbours at 50, dc = 0: 50 + 50 · 0.7040.
        assert!((pot[5 * 9 + 5] - (50.0 + 50.0 * 0.7040)).abs() < 1e-4);
        assert_eq!(pot[0], POT_HIGH, "the border is never reached");
    }

    #[test]
    fn the_path_goes_around_a_wall_and_ends_on_the_goal() {
        // A wall across the middle column, open at the top five rows. (NavFn spreads the
        // wave for at most max(cells / 20, width + height) cycles: a map of a few cells is
        // too small for it.)
        let walls: Vec<_> = (5..60).map(|r| (r, 30)).collect();
        let map = open_costmap(60, 60, &walls);
        let start = [0.55, 0.55];
        let goal = [5.45, 0.55];
        let path = plan(&map, start, goal, &params()).unwrap();
        assert_eq!(path.points[0], start);
        assert_eq!(*path.points.last().unwrap(), goal);
        // It crosses the wall's column only above the wall (rows 0 to 4 are y ≥ 5.5 m).
        for w in path.points.windows(2) {
            let crosses = (w[0][0] - 3.05) * (w[1][0] - 3.05) <= 0.0;
            assert!(!crosses || w[0][1] >= 5.45, "crossed at {w:?}");
        }
        // Steps of at most a cell.
        assert!(
            path.points.windows(2).all(|w| {
                (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) <= 0.1 * 2f64.sqrt() + 1e-9
            })
        );
        let astar = plan(
            &map,
            start,
            goal,
            &NavfnParams {
                use_astar: true,
                ..params()
            },
        )
        .unwrap();
        assert!(astar.updated < path.updated, "A* updates fewer cells");
    }

    #[test]
    fn a_goal_in_a_wall_moves_within_the_tolerance() {
        let map = open_costmap(10, 10, &[(5, 8), (5, 9)]);
        let goal = [0.85, 0.45];
        let e = plan(
            &map,
            [0.15, 0.15],
            goal,
            &NavfnParams {
                tolerance: 0.0,
                ..params()
            },
        )
        .unwrap_err();
        assert_eq!(e, NavfnError::Unreachable { tolerance_m: 0.0 });
        let path = plan(&map, [0.15, 0.15], goal, &params()).unwrap();
        let end = *path.points.last().unwrap();
        assert!(
            (end[0] - goal[0]).hypot(end[1] - goal[1]) <= 0.1 + 1e-9,
            "{end:?}"
        );
        assert_eq!(
            plan(&map, [-1.0, 0.15], goal, &params()).unwrap_err(),
            NavfnError::OffMap("start")
        );
    }
}
