//! What entering each cell costs: the terrain's weight, raised near walls and infinite where
//! the robot may not go. The model is Nav2's inflation layer: a forbidden zone around every
//! wall and an exponentially decaying cost beyond it, so that paths keep to the middle of an
//! aisle.

use super::grid::{Cell, CellIndex, Grid};
use crate::scenario::{PlannerParams, Smoothing};

/// The clearance a plan keeps from walls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Cells whose centre is nearer a wall cell's centre than this are forbidden (m).
    pub inflation_radius_m: f64,
    /// Within this distance of a wall the cost rises toward it (m).
    pub cost_radius_m: f64,
    /// Decay of the extra cost with distance (1/m), as Nav2's `cost_scaling_factor`.
    pub cost_scaling: f64,
    /// Extra cost factor at the forbidden zone's edge.
    pub cost_weight: f64,
}

impl Clearance {
    /// No clearance: every free cell costs its terrain's weight (the article's planner).
    pub const NONE: Clearance = Clearance {
        inflation_radius_m: 0.0,
        cost_radius_m: 0.0,
        cost_scaling: 0.0,
        cost_weight: 0.0,
    };

    /// The clearance and smoothing `planner` plans with, on a map file (`from_file`) or on
    /// ASCII rows (see [`PlannerParams::effective`]).
    pub fn of(planner: &PlannerParams, from_file: bool) -> (Clearance, Smoothing) {
        let (inflation_radius_m, cost_radius_m, smoothing) = planner.effective(from_file);
        let clearance = Clearance {
            inflation_radius_m,
            cost_radius_m,
            cost_scaling: planner.cost_scaling,
            cost_weight: planner.cost_weight,
        };
        (clearance, smoothing)
    }

    fn is_none(&self) -> bool {
        self.inflation_radius_m <= 0.0 && self.cost_radius_m <= 0.0
    }

    /// The factor on a free cell's weight at `d` metres from the nearest wall; infinite inside
    /// the forbidden zone.
    pub fn factor(&self, d: f64) -> f64 {
        if d < self.inflation_radius_m {
            f64::INFINITY
        } else if d < self.cost_radius_m {
            1.0 + self.cost_weight * (-self.cost_scaling * (d - self.inflation_radius_m)).exp()
        } else {
            1.0
        }
    }
}

/// The cost of entering every cell, row-major: infinite for walls and forbidden cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Costmap {
    /// Rows of the grid.
    pub rows: usize,
    /// Columns of the grid.
    pub cols: usize,
    /// Cost weight of entering each cell, row-major; infinite where forbidden.
    pub weights: Vec<f64>,
}

impl Costmap {
    /// The costs of `grid` with `clearance` around its walls, on cells of `cell_size_m`.
    pub fn new(grid: &Grid, cell_size_m: f64, clearance: &Clearance) -> Self {
        let terrain = |cell: Cell| match cell {
            Cell::Wall => f64::INFINITY,
            other => grid.weight(other),
        };
        let mut weights: Vec<f64> = grid.cells().iter().map(|&c| terrain(c)).collect();
        if !clearance.is_none() {
            let reach = clearance.inflation_radius_m.max(clearance.cost_radius_m);
            let reach_cells = (reach / cell_size_m).ceil() as u64 + 1;
            let walls: Vec<bool> = grid.cells().iter().map(|&c| c == Cell::Wall).collect();
            let squared = squared_distance_to_walls(
                &walls,
                grid.rows(),
                grid.cols(),
                reach_cells * reach_cells,
            );
            for (w, d2) in weights.iter_mut().zip(&squared) {
                if w.is_finite() {
                    *w *= clearance.factor((*d2 as f64).sqrt() * cell_size_m);
                }
            }
        }
        Costmap {
            rows: grid.rows(),
            cols: grid.cols(),
            weights,
        }
    }

    /// The cost of entering `(row, col)`.
    pub fn weight(&self, (row, col): CellIndex) -> f64 {
        self.weights[row * self.cols + col]
    }

    /// Whether the robot may stand on `(row, col)`.
    pub fn passable(&self, cell: CellIndex) -> bool {
        self.weight(cell).is_finite()
    }
}

/// Every cell's squared distance, in cells and centre to centre, to the nearest wall cell
/// (`walls`, row-major, `rows` × `cols`), capped at `cap` (cells further away, or with no wall
/// at all, get `cap`). Exact: Felzenszwalb and Huttenlocher's two passes of the lower envelope
/// of parabolas.
pub fn squared_distance_to_walls(walls: &[bool], rows: usize, cols: usize, cap: u64) -> Vec<u64> {
    // Pass 1, down each column: squared distance to the nearest wall in that column (the
    // nearest above, then the nearest below, every column at once row by row).
    let mut columns = vec![cap; rows * cols];
    let mut nearest = |order: &mut dyn Iterator<Item = usize>| {
        let mut last = vec![usize::MAX; cols];
        for r in order {
            let row = r * cols;
            for c in 0..cols {
                if walls[row + c] {
                    last[c] = r;
                }
                if last[c] != usize::MAX {
                    let d = r.abs_diff(last[c]) as u64;
                    columns[row + c] = columns[row + c].min(d * d);
                }
            }
        }
    };
    nearest(&mut (0..rows));
    nearest(&mut (0..rows).rev());
    let mut out = vec![0u64; cols];
    let mut scratch = Envelope::new(cols);
    // Pass 2, along each row over the column distances.
    let mut result = vec![cap; rows * cols];
    for (row, distances) in columns
        .chunks_exact(cols)
        .zip(result.chunks_exact_mut(cols))
    {
        scratch.transform(row, &mut out[..cols]);
        for (d, &o) in distances.iter_mut().zip(&out[..cols]) {
            *d = o.min(cap);
        }
    }
    result
}

/// Working space of the one-dimensional squared-distance transform.
struct Envelope {
    /// Positions of the parabolas in the lower envelope.
    v: Vec<usize>,
    /// Boundaries between them, as exact fractions (numerator, denominator > 0).
    z: Vec<(i64, i64)>,
}

impl Envelope {
    fn new(n: usize) -> Self {
        Envelope {
            v: vec![0; n],
            z: vec![(0, 1); n + 1],
        }
    }

    /// out[q] = min over p of (q − p)² + f[p], in integers.
    fn transform(&mut self, f: &[u64], out: &mut [u64]) {
        let n = f.len();
        if n == 0 {
            return;
        }
        let fi = |p: usize| f[p] as i64;
        // Where the parabolas from p and q (q > p) meet: s = ((f[q] + q²) − (f[p] + p²)) / 2(q − p).
        let meet = |q: usize, p: usize| -> (i64, i64) {
            let (q_, p_) = (q as i64, p as i64);
            ((fi(q) + q_ * q_) - (fi(p) + p_ * p_), 2 * (q_ - p_))
        };
        let less_eq = |a: (i64, i64), b: (i64, i64)| a.0 * b.1 <= b.0 * a.1;
        // Beyond any meeting point of a 4096-cell line, yet far from overflowing the products.
        const NEG: (i64, i64) = (-(1 << 40), 1);
        const POS: (i64, i64) = (1 << 40, 1);
        let mut k = 0;
        self.v[0] = 0;
        self.z[0] = NEG;
        self.z[1] = POS;
        for q in 1..n {
            let mut s = meet(q, self.v[k]);
            while k > 0 && less_eq(s, self.z[k]) {
                k -= 1;
                s = meet(q, self.v[k]);
            }
            k += 1;
            self.v[k] = q;
            self.z[k] = s;
            self.z[k + 1] = POS;
        }
        let mut k = 0;
        for (q, o) in out.iter_mut().enumerate().take(n) {
            let qq = (q as i64, 1);
            while !less_eq(qq, self.z[k + 1]) {
                k += 1;
            }
            let p = self.v[k];
            let d = q.abs_diff(p) as u64;
            *o = d * d + f[p];
        }
    }
}

/// The cells a straight segment between two cell centres passes through, corners included:
/// where it crosses a grid corner exactly, both cells beside the corner count. Stops early and
/// returns false as soon as `visit` does.
pub fn supercover(a: CellIndex, b: CellIndex, mut visit: impl FnMut(CellIndex) -> bool) -> bool {
    let (r0, c0) = (a.0 as i64, a.1 as i64);
    let (r1, c1) = (b.0 as i64, b.1 as i64);
    let (nr, nc) = ((r1 - r0).abs(), (c1 - c0).abs());
    let (sr, sc) = ((r1 - r0).signum(), (c1 - c0).signum());
    let (mut r, mut c) = (r0, c0);
    let cell = |r: i64, c: i64| (r as usize, c as usize);
    if !visit(cell(r, c)) {
        return false;
    }
    let (mut ir, mut ic) = (0, 0);
    while ir < nr || ic < nc {
        // Which grid line the segment meets next: compare (0.5 + ic) / nc with (0.5 + ir) / nr.
        let decision = (1 + 2 * ic) * nr - (1 + 2 * ir) * nc;
        if decision == 0 {
            if !visit(cell(r + sr, c)) || !visit(cell(r, c + sc)) {
                return false;
            }
            r += sr;
            c += sc;
            ir += 1;
            ic += 1;
        } else if decision < 0 {
            c += sc;
            ic += 1;
        } else {
            r += sr;
            ir += 1;
        }
        if !visit(cell(r, c)) {
            return false;
        }
    }
    true
}

/// The cost of the straight segment between two cell centres: each cell's weight times the
/// length of the segment inside it (m in cells). A cell it only touches at a corner adds
/// nothing; the caller checks passability with [`supercover`].
fn segment_cost(a: CellIndex, b: CellIndex, costmap: &Costmap) -> f64 {
    let (dr, dc) = (b.0 as f64 - a.0 as f64, b.1 as f64 - a.1 as f64);
    let length = dr.hypot(dc);
    if length == 0.0 {
        return 0.0;
    }
    let (sr, sc) = (dr.signum() as isize, dc.signum() as isize);
    // The segment's parameter where it crosses its k-th row or column line: (k + ½) / |d|.
    let crossing = |k: usize, d: f64| {
        if d == 0.0 {
            f64::INFINITY
        } else {
            (k as f64 + 0.5) / d.abs()
        }
    };
    let (mut kr, mut kc) = (0, 0);
    let (mut r, mut c) = (a.0 as isize, a.1 as isize);
    let (mut t, mut sum) = (0.0, 0.0);
    loop {
        let (next_r, next_c) = (crossing(kr, dr), crossing(kc, dc));
        let exit = next_r.min(next_c).min(1.0);
        sum += costmap.weight((r as usize, c as usize)) * (exit - t);
        if exit >= 1.0 {
            break;
        }
        if next_r <= next_c {
            r += sr;
            kr += 1;
        }
        if next_c <= next_r {
            c += sc;
            kc += 1;
        }
        t = exit;
    }
    sum * length
}

/// Shortcuts a cell path: from each kept cell, the furthest later cell of the path that a
/// straight segment reaches crossing no impassable cell (corners included) and costing no more
/// than the stretch of path it replaces, both measured as weight times length through each
/// cell. A shortcut therefore neither enters mud nor hugs a wall that the path kept away from.
/// Returns the kept cells, first and last included.
pub fn line_of_sight(cells: &[CellIndex], costmap: &Costmap) -> Vec<CellIndex> {
    let Some(&first) = cells.first() else {
        return Vec::new();
    };
    // The path's cost up to each cell, on the same measure as a shortcut: half of each step
    // in the cell it leaves, half in the cell it enters.
    let mut cost_to = Vec::with_capacity(cells.len());
    let mut total = 0.0;
    cost_to.push(0.0);
    for pair in cells.windows(2) {
        let diagonal = pair[0].0 != pair[1].0 && pair[0].1 != pair[1].1;
        let step = if diagonal {
            std::f64::consts::SQRT_2
        } else {
            1.0
        };
        total += step * (costmap.weight(pair[0]) + costmap.weight(pair[1])) / 2.0;
        cost_to.push(total);
    }
    let shortcut_fits = |from: usize, to: usize| {
        supercover(cells[from], cells[to], |cell| costmap.passable(cell))
            // A little slack so that a float's last digit never splits a straight run.
            && segment_cost(cells[from], cells[to], costmap)
                <= (cost_to[to] - cost_to[from]) * (1.0 + 1e-9)
    };
    let mut kept = vec![first];
    let last = cells.len() - 1;
    let mut anchor = 0;
    while anchor < last {
        let mut reach = anchor + 1;
        while reach < last && shortcut_fits(anchor, reach + 1) {
            reach += 1;
        }
        kept.push(cells[reach]);
        anchor = reach;
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distances_are_the_brute_force_minimum() {
        let mut s = 99u64;
        for case in 0..60usize {
            let (rows, cols) = (1 + case % 17, 1 + (case * 7) % 23);
            let walls: Vec<bool> = (0..rows * cols)
                .map(|_| {
                    s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                    (s >> 60) < case as u64 % 5
                })
                .collect();
            let cap = [4u64, 30, 1000][case % 3];
            let got = squared_distance_to_walls(&walls, rows, cols, cap);
            for (i, &d) in got.iter().enumerate() {
                let (r, c) = (i / cols, i % cols);
                let brute = (0..rows * cols)
                    .filter(|&j| walls[j])
                    .map(|j| ((j / cols).abs_diff(r).pow(2) + (j % cols).abs_diff(c).pow(2)) as u64)
                    .fold(cap, u64::min);
                assert_eq!(d, brute, "case {case}, cell ({r}, {c})");
            }
        }
    }

    fn of_grid(grid: &Grid, cap: u64) -> Vec<u64> {
        let walls: Vec<bool> = grid.cells().iter().map(|&c| c == Cell::Wall).collect();
        squared_distance_to_walls(&walls, grid.rows(), grid.cols(), cap)
    }

    fn grid(rows: &[&str]) -> Grid {
        let rows: Vec<String> = rows.iter().map(|s| s.to_string()).collect();
        Grid::parse(&rows, 3.0).unwrap()
    }

    #[test]
    fn distances_are_exact_against_brute_force() {
        let g = grid(&[
            "S.....#....",
            "...........",
            "..#........",
            "...........",
            "........#..",
            "#.........G",
        ]);
        let d = of_grid(&g, 1000);
        let walls: Vec<CellIndex> = g.cells_of(Cell::Wall).collect();
        for r in 0..g.rows() {
            for c in 0..g.cols() {
                let brute = walls
                    .iter()
                    .map(|&(wr, wc)| {
                        let (dr, dc) = (r.abs_diff(wr) as u64, c.abs_diff(wc) as u64);
                        dr * dr + dc * dc
                    })
                    .min()
                    .unwrap();
                assert_eq!(d[r * g.cols() + c], brute, "({r}, {c})");
            }
        }
        let capped = of_grid(&g, 4);
        assert!(capped.iter().all(|&v| v <= 4));
        let empty = grid(&["S..", "..G"]);
        assert!(of_grid(&empty, 9).iter().all(|&v| v == 9));
    }

    #[test]
    fn clearance_forbids_near_walls_and_costs_decay() {
        let g = grid(&["S.........", "#.........", ".........G"]);
        let clearance = Clearance {
            inflation_radius_m: 1.5,
            cost_radius_m: 3.5,
            cost_scaling: 1.0,
            cost_weight: 4.0,
        };
        let map = Costmap::new(&g, 1.0, &clearance);
        assert!(!map.passable((1, 0)), "the wall");
        assert!(
            !map.passable((0, 0)) && !map.passable((1, 1)),
            "within 1.5 m"
        );
        assert!(map.passable((0, 2)), "√5 m away");
        let at = |c| map.weight((1, c));
        assert_eq!(at(2), 1.0 + 4.0 * (-(2.0 - 1.5_f64)).exp());
        assert!(at(2) > at(3) && at(3) > 1.0);
        assert_eq!(at(4), 1.0, "beyond the cost radius");
        let plain = Costmap::new(&g, 1.0, &Clearance::NONE);
        assert_eq!(plain.weight((0, 0)), 1.0);
        assert!(!plain.passable((1, 0)));
    }

    #[test]
    fn supercover_takes_both_cells_at_a_corner() {
        let mut seen = Vec::new();
        supercover((0, 0), (2, 2), |c| {
            seen.push(c);
            true
        });
        assert_eq!(
            seen,
            [(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (1, 2), (2, 2)]
        );
        seen.clear();
        supercover((0, 0), (1, 3), |c| {
            seen.push(c);
            true
        });
        assert_eq!(seen, [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (1, 3)]);
        seen.clear();
        supercover((3, 0), (3, 0), |c| {
            seen.push(c);
            true
        });
        assert_eq!(seen, [(3, 0)]);
    }

    #[test]
    fn line_of_sight_cuts_corners_but_not_walls() {
        let g = grid(&["S.....", "......", "..#...", ".....G"]);
        let map = Costmap::new(&g, 1.0, &Clearance::NONE);
        let path = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 4), (2, 5), (3, 5)];
        let kept = line_of_sight(&path, &map);
        assert_eq!(kept.first(), Some(&(0, 0)));
        assert_eq!(kept.last(), Some(&(3, 5)));
        assert!(kept.len() < path.len(), "{kept:?}");
        for pair in kept.windows(2) {
            assert!(supercover(pair[0], pair[1], |c| map.passable(c)));
        }
        // The wall at (2, 2) blocks the straight line from the start to the goal.
        assert!(!supercover((0, 0), (3, 5), |c| map.passable(c)));
    }

    #[test]
    fn segment_cost_weighs_the_length_in_each_cell() {
        let g = grid(&["S...", ".~~.", "...G"]);
        let map = Costmap::new(&g, 1.0, &Clearance::NONE);
        assert_eq!(segment_cost((0, 0), (0, 3), &map), 3.0);
        // Half of the diagonal from (0, 0) to (2, 2) lies in the mud cell (1, 1); the cells it
        // passes at a corner add nothing.
        assert_eq!(segment_cost((0, 0), (2, 2), &map), 8.0_f64.sqrt() * 2.0);
        // Half a cell in each end cell, a whole one in each mud cell.
        assert_eq!(segment_cost((1, 0), (1, 3), &map), 0.5 + 3.0 + 3.0 + 0.5);
    }

    #[test]
    fn line_of_sight_does_not_shortcut_through_mud() {
        let g = grid(&["S...", ".~~.", "...G"]);
        let map = Costmap::new(&g, 1.0, &Clearance::NONE);
        let path = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3)];
        let kept = line_of_sight(&path, &map);
        assert_eq!(kept, [(0, 0), (0, 3), (2, 3)]);
    }
}
