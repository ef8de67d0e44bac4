//! The planner's benchmark: our A* against the `pathfinding` crate's `astar` on the same grid
//! with the same costs, timed in the same go (`pathreel bench plan`).

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::astar::{Path, search};
use super::costmap::Costmap;
use super::grid::{Cell, CellIndex, Grid};

/// A `side` × `side` map with `wall_fraction` of its cells walls, drawn by a seeded ChaCha8 (the
/// same map on every machine), start in the top-left corner and goal in the bottom-right, both
/// with their neighbours kept free.
pub fn random_grid(side: usize, wall_fraction: f64, seed: u64) -> Grid {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rows: Vec<String> = (0..side)
        .map(|r| {
            (0..side)
                .map(|c| {
                    // Drawn for every cell, so the map does not depend on the corners kept free.
                    let wall = rng.random::<f64>() < wall_fraction;
                    let near = |(a, b): (usize, usize)| r.abs_diff(a) <= 1 && c.abs_diff(b) <= 1;
                    match (r, c) {
                        (0, 0) => 'S',
                        _ if (r, c) == (side - 1, side - 1) => 'G',
                        _ if near((0, 0)) || near((side - 1, side - 1)) => '.',
                        _ if wall => '#',
                        _ => '.',
                    }
                })
                .collect()
        })
        .collect();
    // Only S, G, '.' and '#' in rectangular rows: this parses.
    Grid::parse(&rows, 1.0).unwrap_or_else(|e| unreachable!("{e}"))
}

/// One map's timings: ours and the reference's, the best of `repeat` runs each, interleaved.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PlanTiming {
    /// The map, in words.
    pub map: String,
    /// Cells of the map.
    pub cells: usize,
    /// Cells of the path found.
    pub path_cells: usize,
    /// Cells pathreel's A* expanded.
    pub expanded: usize,
    /// The path's cost.
    pub cost: f64,
    /// pathreel's time (ms).
    pub pathreel_ms: f64,
    /// `None` when built without the `reference-planner` feature.
    pub reference_ms: Option<f64>,
    /// The reference's cost; `None` without the feature.
    pub reference_cost: Option<f64>,
    /// The reference's time over ours.
    pub ratio: Option<f64>,
    /// Whether both found the same cost (to 1e-9, relative).
    pub same_cost: Option<bool>,
}

/// Times [`search`] and the reference on `costmap` from `start` to `goal`, `repeat` times each,
/// alternating; `None` when there is no path.
pub fn time_plan(
    map: &str,
    costmap: &Costmap,
    start: CellIndex,
    goal: CellIndex,
    cut_corners: bool,
    repeat: usize,
) -> Option<PlanTiming> {
    let mut ours = Vec::new();
    let mut theirs = Vec::new();
    let mut found: Option<Path> = None;
    let mut reference_cost = None;
    for _ in 0..repeat.max(1) {
        let started = Instant::now();
        let path = search(costmap, start, goal, cut_corners)?;
        ours.push(started.elapsed().as_secs_f64() * 1e3);
        found = Some(path);
        if let Some((ms, cost)) = reference(costmap, start, goal, cut_corners) {
            theirs.push(ms);
            reference_cost = Some(cost);
        }
    }
    let path = found?;
    let best = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let pathreel_ms = best(&ours);
    let reference_ms = (!theirs.is_empty()).then(|| best(&theirs));
    Some(PlanTiming {
        map: map.to_string(),
        cells: costmap.rows * costmap.cols,
        path_cells: path.cells.len(),
        expanded: path.expanded,
        cost: path.cost,
        pathreel_ms,
        reference_ms,
        reference_cost,
        ratio: reference_ms.map(|r| r / pathreel_ms),
        same_cost: reference_cost.map(|c| (c - path.cost).abs() <= 1e-9 * path.cost.max(1.0)),
    })
}

/// The `pathfinding` crate's A* on the same moves and costs: (milliseconds, cost).
#[cfg(feature = "reference-planner")]
pub fn reference(
    costmap: &Costmap,
    start: CellIndex,
    goal: CellIndex,
    cut_corners: bool,
) -> Option<(f64, f64)> {
    use ordered_float::OrderedFloat;
    use std::f64::consts::SQRT_2;
    let (rows, cols) = (costmap.rows as isize, costmap.cols as isize);
    let weights = &costmap.weights;
    let at = |r: isize, c: isize| weights[(r * cols + c) as usize];
    let successors = |&(r, c): &(isize, isize)| {
        let mut next = Vec::with_capacity(8);
        for (dr, dc) in super::astar::NEIGHBOURS {
            let (nr, nc) = (r + dr, c + dc);
            if nr < 0 || nc < 0 || nr >= rows || nc >= cols || at(nr, nc).is_infinite() {
                continue;
            }
            let diagonal = dr != 0 && dc != 0;
            if diagonal && !cut_corners && (at(nr, c).is_infinite() || at(r, nc).is_infinite()) {
                continue;
            }
            let step = if diagonal { SQRT_2 } else { 1.0 };
            next.push(((nr, nc), OrderedFloat(step * at(nr, nc))));
        }
        next
    };
    let goal = (goal.0 as isize, goal.1 as isize);
    let heuristic = |&(r, c): &(isize, isize)| {
        OrderedFloat(super::octile(
            (r as usize, c as usize),
            (goal.0 as usize, goal.1 as usize),
        ))
    };
    let started = Instant::now();
    let (_, cost) = pathfinding::directed::astar::astar(
        &(start.0 as isize, start.1 as isize),
        successors,
        heuristic,
        |&p| p == goal,
    )?;
    Some((started.elapsed().as_secs_f64() * 1e3, cost.0))
}

/// Without the `reference-planner` feature there is no reference.
#[cfg(not(feature = "reference-planner"))]
pub fn reference(_: &Costmap, _: CellIndex, _: CellIndex, _: bool) -> Option<(f64, f64)> {
    None
}

/// Every wall cell of `grid` counted, for reporting a map's density.
pub fn wall_share(grid: &Grid) -> f64 {
    let walls = grid.cells().iter().filter(|&&c| c == Cell::Wall).count();
    walls as f64 / grid.cells().len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Clearance;

    #[test]
    fn the_random_map_is_seeded_and_solvable() {
        let a = random_grid(64, 0.2, 1);
        assert_eq!(a, random_grid(64, 0.2, 1));
        assert_ne!(a, random_grid(64, 0.2, 2));
        let share = wall_share(&a);
        assert!((0.15..0.25).contains(&share), "{share}");
        let costmap = Costmap::new(&a, 1.0, &Clearance::NONE);
        let timing = time_plan("random", &costmap, a.start, a.goal, false, 1).unwrap();
        assert!(timing.cost >= super::super::octile(a.start, a.goal));
    }

    #[cfg(feature = "reference-planner")]
    #[test]
    fn ours_and_the_reference_find_the_same_costs() {
        for seed in 1..=20 {
            let grid = random_grid(48, 0.3, seed);
            for cut_corners in [false, true] {
                let costmap = Costmap::new(&grid, 1.0, &Clearance::NONE);
                let ours = search(&costmap, grid.start, grid.goal, cut_corners);
                let theirs = reference(&costmap, grid.start, grid.goal, cut_corners);
                match (ours, theirs) {
                    (Some(p), Some((_, cost))) => {
                        assert!(
                            (p.cost - cost).abs() < 1e-9,
                            "seed {seed}: {} vs {cost}",
                            p.cost
                        )
                    }
                    (None, None) => {}
                    (a, b) => panic!("seed {seed}: one found a path: {a:?} {b:?}"),
                }
            }
        }
    }
}

/// One planner's plan of a scenario's map: how long it took (best of the runs), how long the
/// path is and how near it comes to a wall.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PlannerRow {
    /// `astar` or `navfn`.
    pub planner: &'static str,
    /// The best time of the runs (ms), the map read beforehand.
    pub ms: f64,
    /// The path's length (m).
    pub length_m: f64,
    /// The least distance from the path (sampled every 5 cm) to a wall cell's centre (m).
    pub clearance_m: f64,
}

/// A* and NavFn on `scenario`'s map from its start to its goal, each the best of `repeat` runs on
/// one core; a planner that finds no path is left out.
pub fn compare_planners(
    scenario: &crate::scenario::Scenario,
    repeat: usize,
) -> crate::error::Result<Vec<PlannerRow>> {
    use crate::scenario::PlannerAlgorithm;
    let (grid, cell_size_m) = super::load_map(&scenario.map, &scenario.base_dir)?;
    let distance = wall_distance(&grid);
    let mut rows = Vec::new();
    for algorithm in [PlannerAlgorithm::Astar, PlannerAlgorithm::Navfn] {
        let mut best = f64::INFINITY;
        let mut plan = None;
        for _ in 0..repeat.max(1) {
            let mut s = scenario.clone();
            s.planner.algorithm = Some(algorithm);
            let started = Instant::now();
            let result = match algorithm {
                PlannerAlgorithm::Astar => super::Plan::new(&s.map, &s.planner, &s.base_dir),
                PlannerAlgorithm::Navfn => super::Plan::navfn(grid.clone(), cell_size_m, &s),
            };
            best = best.min(started.elapsed().as_secs_f64() * 1e3);
            plan = result.ok();
        }
        let Some(plan) = plan else { continue };
        let points = &plan.waypoints;
        let length_m = crate::planar::polyline_length(points);
        let mut clearance_m = f64::INFINITY;
        for w in points.windows(2) {
            let steps = ((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) / 0.05)
                .ceil()
                .max(1.0);
            for i in 0..=steps as usize {
                let t = i as f64 / steps;
                let p = [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ];
                if let Some((r, c)) = grid.cell_at(p, cell_size_m) {
                    let d2 = distance[r * grid.cols() + c];
                    clearance_m = clearance_m.min((d2 as f64).sqrt() * cell_size_m);
                }
            }
        }
        rows.push(PlannerRow {
            planner: algorithm.as_str(),
            ms: best,
            length_m,
            clearance_m,
        });
    }
    Ok(rows)
}

/// Every cell's squared distance to the nearest wall cell (in cells²).
fn wall_distance(grid: &Grid) -> Vec<u64> {
    let walls: Vec<bool> = grid.cells().iter().map(|&c| c == Cell::Wall).collect();
    let cap = (grid.rows().max(grid.cols()) as u64 + 1).pow(2);
    super::costmap::squared_distance_to_walls(&walls, grid.rows(), grid.cols(), cap)
}
