//! The grid map: cells, their costs and where they stand in the world.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::planar::Point;

/// What a grid cell holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// Free ground.
    Free,
    /// A wall.
    Wall,
    /// Mud: passable at a higher cost.
    Mud,
}

/// A grid cell's (row, column); row 0 is the top row.
pub type CellIndex = (usize, usize);

/// The parsed map: cells row-major, plus the start and goal cells. Clones share the cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    rows: usize,
    cols: usize,
    cells: Arc<Vec<Cell>>,
    mud_weight: f64,
    /// The map frame position of the lower-left corner of the map (m): a ROS map's origin.
    origin_m: [f64; 2],
    /// Which cells a map file left unknown (neither free nor occupied), row-major; `None` where
    /// every cell is known. The cells themselves hold what `map.unknown` made of them.
    unknown: Option<Arc<Vec<bool>>>,
    /// The start cell.
    pub start: CellIndex,
    /// The goal cell.
    pub goal: CellIndex,
}

/// Start and goal candidates found while parsing ASCII rows.
pub(super) type Markers = (Vec<CellIndex>, Vec<CellIndex>);

impl Grid {
    /// The start or goal cell: the one at `metres` when given, else the one marker of the ASCII
    /// rows (`markers` is `None` for a map file, which has none).
    pub(super) fn endpoint(
        &self,
        key: &str,
        metres: Option<Point>,
        markers: Option<Vec<CellIndex>>,
        letter: char,
        cell_size_m: f64,
    ) -> Result<CellIndex> {
        let Some(p) = metres else {
            let what = if letter == 'S' { "start" } else { "goal" };
            return match markers {
                Some(markers) => one(markers, what, letter).map_err(|message| {
                    Error::scenario(
                        "`map.rows`",
                        format!("{message}, or give `{key} = [x, y]` in metres"),
                    )
                }),
                None => Err(Error::scenario(
                    format!("`{key}`"),
                    format!(
                        "a map file marks no {what}: give it in metres in the map frame, \
                         e.g. {key} = [2.0, 2.0]"
                    ),
                )),
            };
        };
        let inside = self.cell_at(p, cell_size_m);
        let blocked = |why: &str, cell: Option<CellIndex>| {
            let nearest = self.nearest(p, cell_size_m, |c| self.cell(c) != Cell::Wall);
            Error::scenario(
                format!("`{key}`"),
                self.describe_point(p, cell, why, nearest, cell_size_m),
            )
        };
        match inside {
            None => Err(blocked("is off the map", None)),
            Some(cell) if self.cell(cell) == Cell::Wall => {
                Err(blocked("is inside a wall", Some(cell)))
            }
            Some(cell) => Ok(cell),
        }
    }

    /// `[x, y] (cell row r, col c) why; the nearest free cell is …`: the message for a start or
    /// goal that cannot be used.
    pub fn describe_point(
        &self,
        p: Point,
        cell: Option<CellIndex>,
        why: &str,
        nearest: Option<CellIndex>,
        cell_size_m: f64,
    ) -> String {
        let at = cell.map_or(String::new(), |(r, c)| format!(" (cell row {r}, col {c})"));
        let hint = match nearest {
            Some(n) => {
                let [x, y] = self.cell_centre(n, cell_size_m);
                format!(
                    "; the nearest cell that can be used is row {}, col {}, centred at [{x:.3}, {y:.3}]",
                    n.0, n.1
                )
            }
            None => "; no cell of the map can be used".into(),
        };
        let [x0, y0, x1, y1] = self.bounds_m(cell_size_m);
        format!(
            "[{}, {}]{at} {why} (the map spans x {x0} to {x1}, y {y0} to {y1}){hint}",
            p[0], p[1]
        )
    }

    /// The cell whose square holds `p` (map frame, m); `None` off the map.
    pub fn cell_at(&self, p: Point, cell_size_m: f64) -> Option<CellIndex> {
        let col = ((p[0] - self.origin_m[0]) / cell_size_m).floor();
        let from_bottom = ((p[1] - self.origin_m[1]) / cell_size_m).floor();
        if !(col >= 0.0 && from_bottom >= 0.0) {
            return None;
        }
        let (col, from_bottom) = (col as usize, from_bottom as usize);
        (col < self.cols && from_bottom < self.rows).then(|| (self.rows - 1 - from_bottom, col))
    }

    /// The cell nearest `p` (centre to point) for which `usable` holds.
    pub fn nearest(
        &self,
        p: Point,
        cell_size_m: f64,
        usable: impl Fn(CellIndex) -> bool,
    ) -> Option<CellIndex> {
        let mut best: Option<(f64, CellIndex)> = None;
        for r in 0..self.rows {
            for c in 0..self.cols {
                if !usable((r, c)) {
                    continue;
                }
                let [x, y] = self.cell_centre((r, c), cell_size_m);
                let d = (x - p[0]).powi(2) + (y - p[1]).powi(2);
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, (r, c)));
                }
            }
        }
        best.map(|(_, cell)| cell)
    }

    /// A grid of `cells` (row-major, top row first) with its lower-left corner at `origin_m`, its
    /// start and goal both at (0, 0) until set.
    pub fn from_cells(
        rows: usize,
        cols: usize,
        cells: Vec<Cell>,
        mud_weight: f64,
        origin_m: [f64; 2],
    ) -> Self {
        assert_eq!(cells.len(), rows * cols, "a grid has rows × cols cells");
        Grid {
            rows,
            cols,
            cells: Arc::new(cells),
            mud_weight,
            origin_m,
            unknown: None,
            start: (0, 0),
            goal: (0, 0),
        }
    }

    /// This grid with the cells `unknown` marks (row-major) as a map file's unknown ones.
    pub fn with_unknown(mut self, unknown: Vec<bool>) -> Self {
        assert_eq!(unknown.len(), self.cells.len(), "one mark a cell");
        self.unknown = unknown.iter().any(|&u| u).then(|| Arc::new(unknown));
        self
    }

    /// Whether a map file left `cell` unknown.
    pub fn is_unknown(&self, (row, col): CellIndex) -> bool {
        self.unknown
            .as_ref()
            .is_some_and(|u| u[row * self.cols + col])
    }

    /// The smallest rectangle holding every known cell, in the map frame (min x, min y, max x,
    /// max y; m): the whole map where every cell is known, `None` where none is.
    pub fn known_bounds_m(&self, cell_size_m: f64) -> Option<[f64; 4]> {
        let Some(unknown) = &self.unknown else {
            return Some(self.bounds_m(cell_size_m));
        };
        let (mut r0, mut r1, mut c0, mut c1) = (usize::MAX, 0, usize::MAX, 0);
        for (i, _) in unknown.iter().enumerate().filter(|(_, u)| !**u) {
            let (r, c) = (i / self.cols, i % self.cols);
            (r0, r1, c0, c1) = (r0.min(r), r1.max(r), c0.min(c), c1.max(c));
        }
        (r0 <= r1).then(|| self.rect_extent([r0, r1, c0, c1], cell_size_m))
    }

    /// Parses ASCII-art rows (`.` free, `#` wall, `~` mud, `S` start, `G` goal; S and G are free).
    /// The error message names the row and column of the problem.
    pub fn parse(rows: &[String], mud_weight: f64) -> Result<Self, String> {
        let (mut grid, (starts, goals)) = Self::parse_rows(rows, mud_weight)?;
        grid.start = one(starts, "start", 'S')?;
        grid.goal = one(goals, "goal", 'G')?;
        Ok(grid)
    }

    /// The cells of ASCII-art rows, and the S and G cells found (any number of each).
    pub(super) fn parse_rows(rows: &[String], mud_weight: f64) -> Result<(Self, Markers), String> {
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
        let grid = Grid::from_cells(rows.len(), cols, cells, mud_weight, [0.0, 0.0]);
        Ok((grid, (starts, goals)))
    }

    /// The map frame position of the map's lower-left corner (m).
    pub fn origin_m(&self) -> [f64; 2] {
        self.origin_m
    }

    /// The map's rectangle in the map frame: min x, min y, max x, max y (m).
    pub fn bounds_m(&self, cell_size_m: f64) -> [f64; 4] {
        let [ox, oy] = self.origin_m;
        [
            ox,
            oy,
            ox + self.cols as f64 * cell_size_m,
            oy + self.rows as f64 * cell_size_m,
        ]
    }

    /// How many rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// How many columns.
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

    /// The cell at (row, column).
    pub fn cell(&self, (row, col): CellIndex) -> Cell {
        self.cells[row * self.cols + col]
    }

    /// Changes one cell (a wall added for a what-if, say).
    pub fn set(&mut self, (row, col): CellIndex, cell: Cell) {
        Arc::make_mut(&mut self.cells)[row * self.cols + col] = cell;
    }

    /// Every cell, row-major from the top row.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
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
        let [ox, oy] = self.origin_m;
        [
            ox + c0 as f64 * cell_size_m,
            oy + (self.rows - 1 - r1) as f64 * cell_size_m,
            ox + (c1 + 1) as f64 * cell_size_m,
            oy + (self.rows - r0) as f64 * cell_size_m,
        ]
    }

    /// The wall cells with each cell split `split` × `split`, row-major from the lower edge up
    /// (index `y * cols * split + x`, y growing with the map's y).
    pub fn walls_from_bottom(&self, split: usize) -> Vec<bool> {
        if split == 0 || self.cols == 0 {
            return Vec::new();
        }
        let mut fine = Vec::with_capacity(self.cols * split * self.rows * split);
        for row in self.cells.chunks_exact(self.cols).rev() {
            let start = fine.len();
            for &cell in row {
                fine.extend(std::iter::repeat_n(cell == Cell::Wall, split));
            }
            // The same fine row `split` times.
            for _ in 1..split {
                fine.extend_from_within(start..start + self.cols * split);
            }
        }
        fine
    }

    /// The centre of a cell in the map frame (m): +x right, +y up, row 0 at the top, the map's
    /// lower-left corner at its origin.
    pub fn cell_centre(&self, (row, col): CellIndex, cell_size_m: f64) -> [f64; 2] {
        let [ox, oy] = self.origin_m;
        [
            ox + (col as f64 + 0.5) * cell_size_m,
            oy + ((self.rows - 1 - row) as f64 + 0.5) * cell_size_m,
        ]
    }
}

/// The one marker cell of a kind, or a message saying how many there were.
fn one(found: Vec<CellIndex>, what: &str, letter: char) -> Result<CellIndex, String> {
    match found.as_slice() {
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
        let g = crate::plan::load_map(
            &crate::Scenario::article().unwrap().map,
            std::path::Path::new("."),
        )
        .unwrap()
        .0;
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
