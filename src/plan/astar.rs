//! A* on the 8-connected grid, with the exact expansion order of the specification.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::SQRT_2;

use super::costmap::Costmap;
use super::grid::{CellIndex, Grid};
use crate::error::{Error, Result};

/// Neighbour order; it decides which of two equal-cost paths is found.
pub(super) const NEIGHBOURS: [(isize, isize); 8] = [
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (-1, 1),
    (1, -1),
    (1, 1),
];

/// What A* found.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Cells from start to goal, both included.
    pub cells: Vec<CellIndex>,
    /// Sum of step length × weight of the entered cell.
    pub cost: f64,
    /// Cells closed before the goal was popped, the goal included.
    pub expanded: usize,
}

/// Octile distance: the exact cost between two cells on an empty free grid.
pub fn octile(a: CellIndex, b: CellIndex) -> f64 {
    let dr = a.0.abs_diff(b.0) as f64;
    let dc = a.1.abs_diff(b.1) as f64;
    SQRT_2 * dr.min(dc) + (dr - dc).abs()
}

/// An open-list entry, ordered by (f, g, row, col): a row-major index orders as (row, col), and
/// for the non-negative costs of a search a float's bits order as the float does (as
/// `f64::total_cmp` orders them), so the derived order is the specification's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry {
    f_bits: u64,
    g_bits: u64,
    index: u32,
}

impl Entry {
    fn new(f: f64, g: f64, index: usize) -> Self {
        Entry {
            f_bits: f.to_bits(),
            g_bits: g.to_bits(),
            index: index as u32,
        }
    }
}

/// The top bit of a cell's parent word: the cell is closed.
const CLOSED: u32 = 1 << 31;
/// A parent word with no parent.
const NO_PARENT: u32 = CLOSED - 1;

/// Plans from the grid's start to its goal on `costmap`. `cut_corners = false` forbids a
/// diagonal step when either orthogonal cell it passes is impassable (a wall, or a cell the
/// clearance forbids).
pub fn astar(grid: &Grid, costmap: &Costmap, cut_corners: bool) -> Result<Path> {
    let (start, goal) = (grid.start, grid.goal);
    search(costmap, start, goal, cut_corners).ok_or(Error::NoPath { start, goal })
}

/// A* between any two cells of `costmap`; `None` when no path joins them. The cost of a step is
/// its length (1 straight, √2 diagonal) times the weight of the cell it enters.
pub fn search(
    costmap: &Costmap,
    start: CellIndex,
    goal: CellIndex,
    cut_corners: bool,
) -> Option<Path> {
    let (rows, cols) = (costmap.rows, costmap.cols);
    let weights = &costmap.weights;
    let index = |(r, c): CellIndex| r * cols + c;
    let n = rows * cols;
    if start.0 >= rows || start.1 >= cols || goal.0 >= rows || goal.1 >= cols {
        return None;
    }
    let mut best_g = vec![f64::INFINITY; n];
    // Each cell's parent index, with the CLOSED bit once it is expanded (16.7 M cells fit).
    let mut parent = vec![NO_PARENT; n];
    let mut open = BinaryHeap::new();
    let mut expanded = 0;

    best_g[index(start)] = 0.0;
    open.push(Reverse(Entry::new(octile(start, goal), 0.0, index(start))));

    while let Some(Reverse(entry)) = open.pop() {
        let i = entry.index as usize;
        if parent[i] & CLOSED != 0 {
            continue;
        }
        parent[i] |= CLOSED;
        expanded += 1;
        let g = f64::from_bits(entry.g_bits);
        let cell = (i / cols, i % cols);
        if cell == goal {
            return Some(Path {
                cells: walk_back(&parent, i, cols),
                cost: g,
                expanded,
            });
        }
        let (r, c) = (cell.0 as isize, cell.1 as isize);
        for (dr, dc) in NEIGHBOURS {
            let (nr, nc) = (r + dr, c + dc);
            if nr < 0 || nc < 0 || nr as usize >= rows || nc as usize >= cols {
                continue;
            }
            let next = (nr as usize, nc as usize);
            let j = index(next);
            let weight = weights[j];
            if weight == f64::INFINITY {
                continue;
            }
            let diagonal = dr != 0 && dc != 0;
            if diagonal
                && !cut_corners
                && (weights[index((nr as usize, cell.1))] == f64::INFINITY
                    || weights[index((cell.0, nc as usize))] == f64::INFINITY)
            {
                continue;
            }
            let step = if diagonal { SQRT_2 } else { 1.0 };
            let next_g = g + step * weight;
            if next_g < best_g[j] {
                best_g[j] = next_g;
                parent[j] = (parent[j] & CLOSED) | i as u32;
                open.push(Reverse(Entry::new(next_g + octile(next, goal), next_g, j)));
            }
        }
    }
    None
}

fn walk_back(parent: &[u32], goal: usize, cols: usize) -> Vec<CellIndex> {
    let mut cells = vec![(goal / cols, goal % cols)];
    let mut at = goal;
    while parent[at] & NO_PARENT != NO_PARENT {
        at = (parent[at] & NO_PARENT) as usize;
        cells.push((at / cols, at % cols));
    }
    cells.reverse();
    cells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Cell;
    use crate::plan::costmap::Clearance;
    use crate::scenario::Scenario;

    fn article_grid() -> Grid {
        let scenario = Scenario::article().unwrap();
        crate::plan::load_map(&scenario.map, &scenario.base_dir)
            .unwrap()
            .0
    }

    fn astar(grid: &Grid, cut_corners: bool) -> Result<Path> {
        super::astar(
            grid,
            &Costmap::new(grid, 1.5, &Clearance::NONE),
            cut_corners,
        )
    }

    #[test]
    fn article_without_corner_cutting() {
        let path = astar(&article_grid(), false).unwrap();
        assert_eq!(path.cells.len(), 25);
        assert_eq!(format!("{:.2}", path.cost), "28.14");
        assert_eq!(path.expanded, 142);
        assert_eq!(path.cells.first(), Some(&(18, 1)));
        assert_eq!(path.cells.last(), Some(&(1, 18)));
        assert!(path.cells.contains(&(8, 10)), "passes the gap");
    }

    #[test]
    fn article_with_corner_cutting() {
        let path = astar(&article_grid(), true).unwrap();
        assert_eq!(path.cells.len(), 23);
        assert_eq!(format!("{:.2}", path.cost), "26.97");
        assert_eq!(path.expanded, 113);
    }

    #[test]
    fn octile_distance() {
        assert_eq!(octile((0, 0), (3, 3)), 3.0 * SQRT_2);
        assert_eq!(octile((0, 0), (1, 4)), SQRT_2 + 3.0);
        assert_eq!(octile((5, 2), (5, 2)), 0.0);
    }

    #[test]
    fn path_cost_is_sum_of_its_steps() {
        let grid = article_grid();
        let path = astar(&grid, false).unwrap();
        let sum: f64 = path
            .cells
            .windows(2)
            .map(|w| {
                let diagonal = w[0].0 != w[1].0 && w[0].1 != w[1].1;
                let step = if diagonal { SQRT_2 } else { 1.0 };
                step * grid.weight(grid.cell(w[1]))
            })
            .sum();
        assert!((sum - path.cost).abs() < 1e-12);
    }

    #[test]
    fn closing_the_gap_names_both_cells() {
        let mut grid = article_grid();
        grid.set((8, 10), Cell::Wall);
        let e = astar(&grid, false).unwrap_err().to_string();
        assert!(
            e.contains("row 18, col 1") && e.contains("row 1, col 18"),
            "{e}"
        );
    }

    #[test]
    fn mud_is_avoided_when_cheaper() {
        let rows: Vec<String> = ["S~G", "..."].iter().map(|s| s.to_string()).collect();
        let grid = Grid::parse(&rows, 3.0).unwrap();
        let path = astar(&grid, true).unwrap();
        assert!(!path.cells.contains(&(0, 1)));
        assert_eq!(path.cost, 2.0 * SQRT_2);
    }
}
