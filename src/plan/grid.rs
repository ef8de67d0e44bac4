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
