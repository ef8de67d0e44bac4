//! The grid map: cells, their costs and where they stand in the world.

use crate::error::{Error, Result};
use crate::scenario::MapParams;

/// What a grid cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    Free,
    Wall,
    Mud,
}

/// A grid cell's (row, column); row 0 is the top row.
pub type CellIndex = (usize, usize);

/// The parsed map: cells row-major, plus the start and goal markers.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    rows: usize,
    cols: usize,
    cells: Vec<Cell>,
    mud_weight: f64,
    pub start: CellIndex,
    pub goal: CellIndex,
}

impl Grid {
    /// The grid of a scenario's `[map]`; the error names the key and the cell at fault.
    pub fn from_map(map: &MapParams) -> Result<Self> {
        Self::parse(&map.rows, map.mud_weight)
            .map_err(|message| Error::scenario("`map.rows`", message))
    }

    /// Parses ASCII-art rows (`.` free, `#` wall, `~` mud, `S` start, `G` goal; S and G are free).
    /// The error message names the row and column of the problem.
    pub fn parse(rows: &[String], mud_weight: f64) -> Result<Self, String> {
        let Some(first) = rows.first() else {
            return Err("the map has no rows".into());
        };
        let cols = first.chars().count();
        if cols == 0 {
            return Err("row 0 is empty".into());
        }
        let mut cells = Vec::with_capacity(rows.len() * cols);
        let (mut starts, mut goals) = (Vec::new(), Vec::new());
        for (r, row) in rows.iter().enumerate() {
            let len = row.chars().count();
            if len != cols {
                return Err(format!(
                    "row {r} has {len} cells but row 0 has {cols}: every row must be as wide"
                ));
            }
            for (c, ch) in row.chars().enumerate() {
                cells.push(match ch {
                    '.' => Cell::Free,
                    '#' => Cell::Wall,
                    '~' => Cell::Mud,
                    'S' => {
                        starts.push((r, c));
                        Cell::Free
                    }
                    'G' => {
                        goals.push((r, c));
                        Cell::Free
                    }
                    other => {
                        return Err(format!(
                            "row {r}, column {c}: unknown character {other:?} \
                             (use . free, # wall, ~ mud, S start, G goal)"
                        ));
                    }
                });
            }
        }
        let one = |found: Vec<CellIndex>, what: &str, letter: char| match found.as_slice() {
            [cell] => Ok(*cell),
            [] => Err(format!("no {what}: mark one cell with {letter}")),
            many => Err(format!(
                "{} {what} cells ({}): mark exactly one with {letter}",
                many.len(),
                many.iter()
                    .map(|(r, c)| format!("row {r} col {c}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        };
        Ok(Grid {
            rows: rows.len(),
            cols,
            cells,
            mud_weight,
            start: one(starts, "start", 'S')?,
            goal: one(goals, "goal", 'G')?,
        })
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The cell at (row, col); `None` outside the map.
    pub fn get(&self, row: isize, col: isize) -> Option<Cell> {
        if row < 0 || col < 0 || row as usize >= self.rows || col as usize >= self.cols {
            return None;
        }
        Some(self.cells[row as usize * self.cols + col as usize])
    }

    pub fn cell(&self, (row, col): CellIndex) -> Cell {
        self.cells[row * self.cols + col]
    }

    /// Changes one cell (a wall added for a what-if, say).
    pub fn set(&mut self, (row, col): CellIndex, cell: Cell) {
        self.cells[row * self.cols + col] = cell;
    }

    /// The cost multiplier for entering `cell`: 1.0 free, the mud weight for mud.
    pub fn weight(&self, cell: Cell) -> f64 {
        match cell {
            Cell::Mud => self.mud_weight,
            _ => 1.0,
        }
    }

    /// Every cell of one kind, in row-major order.
    pub fn cells_of(&self, kind: Cell) -> impl Iterator<Item = CellIndex> + '_ {
        self.cells
            .iter()
            .enumerate()
            .filter(move |(_, c)| **c == kind)
            .map(|(i, _)| (i / self.cols, i % self.cols))
    }

    /// The cells of one kind covered by rectangles (first and last row, first and last column,
    /// inclusive), greedily: each runs as far right, then as far down, as the kind goes. Drawing
    /// these instead of cells keeps a large map's walls cheap.
    pub fn rects_of(&self, kind: Cell) -> Vec<[usize; 4]> {
        let mut covered = vec![false; self.cells.len()];
        let free = |covered: &[bool], r: usize, c: usize| {
            self.cells[r * self.cols + c] == kind && !covered[r * self.cols + c]
        };
        let mut rects = Vec::new();
        for r in 0..self.rows {
            for c in 0..self.cols {
                if !free(&covered, r, c) {
                    continue;
                }
                let mut c1 = c;
                while c1 + 1 < self.cols && free(&covered, r, c1 + 1) {
                    c1 += 1;
                }
                let mut r1 = r;
                while r1 + 1 < self.rows && (c..=c1).all(|cc| free(&covered, r1 + 1, cc)) {
                    r1 += 1;
                }
                for rr in r..=r1 {
                    for cc in c..=c1 {
                        covered[rr * self.cols + cc] = true;
                    }
                }
                rects.push([r, r1, c, c1]);
            }
        }
        rects
    }

    /// The world rectangle (min x, min y, max x, max y) of rows `r0..=r1`, columns `c0..=c1`.
    pub fn rect_extent(&self, [r0, r1, c0, c1]: [usize; 4], cell_size_m: f64) -> [f64; 4] {
        [
            c0 as f64 * cell_size_m,
            (self.rows - 1 - r1) as f64 * cell_size_m,
            (c1 + 1) as f64 * cell_size_m,
            (self.rows - r0) as f64 * cell_size_m,
        ]
    }

    /// The centre of a cell in world metres: +x right, +y up, row 0 at the top.
    pub fn cell_centre(&self, (row, col): CellIndex, cell_size_m: f64) -> [f64; 2] {
        [
            (col as f64 + 0.5) * cell_size_m,
            ((self.rows - 1 - row) as f64 + 0.5) * cell_size_m,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &[&str]) -> Vec<String> {
        text.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn parses_cells_and_markers() {
        let g = Grid::parse(&rows(&["S.#", "~.G"]), 3.0).unwrap();
        assert_eq!((g.rows(), g.cols()), (2, 3));
        assert_eq!(g.start, (0, 0));
        assert_eq!(g.goal, (1, 2));
        assert_eq!(g.cell((0, 2)), Cell::Wall);
        assert_eq!(g.cell((1, 0)), Cell::Mud);
        assert_eq!(g.weight(Cell::Mud), 3.0);
        assert_eq!(g.get(-1, 0), None);
        assert_eq!(g.get(0, 3), None);
    }

    #[test]
    fn cell_centres_follow_the_spec() {
        let g = Grid::parse(&rows(&["S.", "..", ".G"]), 3.0).unwrap();
        assert_eq!(g.cell_centre((2, 0), 1.5), [0.75, 0.75]);
        assert_eq!(g.cell_centre((0, 1), 1.5), [2.25, 3.75]);
    }

    #[test]
    fn wall_cells_merge_into_few_rectangles_covering_exactly_them() {
        let g = Grid::from_map(&crate::Scenario::article().unwrap().map).unwrap();
        let walls = g.rects_of(Cell::Wall);
        assert_eq!(
            walls,
            vec![[0, 7, 10, 10], [9, 19, 10, 10]],
            "the column, split by the gap"
        );
        assert_eq!(g.rects_of(Cell::Mud), vec![[3, 8, 12, 15]]);
        assert_eq!(g.rect_extent(walls[0], 1.5), [15.0, 18.0, 16.5, 30.0]);
        let g = Grid::parse(&rows(&["S#.#", "##.#", "..#G"]), 3.0).unwrap();
        let rects = g.rects_of(Cell::Wall);
        let covered: usize = rects
            .iter()
            .map(|[r0, r1, c0, c1]| (r1 - r0 + 1) * (c1 - c0 + 1))
            .sum();
        assert_eq!(covered, g.cells_of(Cell::Wall).count(), "{rects:?}");
        for &[r0, r1, c0, c1] in &rects {
            for r in r0..=r1 {
                for c in c0..=c1 {
                    assert_eq!(g.cell((r, c)), Cell::Wall);
                }
            }
        }
    }

    #[test]
    fn errors_name_the_place() {
        let e = Grid::parse(&rows(&["S..", "..", "..G"]), 3.0).unwrap_err();
        assert!(e.contains("row 1 has 2"), "{e}");
        let e = Grid::parse(&rows(&["S.x", "..G"]), 3.0).unwrap_err();
        assert!(e.contains("row 0, column 2") && e.contains("'x'"), "{e}");
        let e = Grid::parse(&rows(&["...", "..G"]), 3.0).unwrap_err();
        assert!(e.contains("no start"), "{e}");
        let e = Grid::parse(&rows(&["S.S", "..G"]), 3.0).unwrap_err();
        assert!(e.contains("2 start") && e.contains("row 0 col 2"), "{e}");
        let e = Grid::parse(&rows(&["S.G", "..G"]), 3.0).unwrap_err();
        assert!(e.contains("2 goal"), "{e}");
        assert!(Grid::parse(&[], 3.0).is_err());
    }
}
