//! `[map]`: the grid as ASCII rows or a map file, its scale, start and goal.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[map]`: the grid, as ASCII art or read from a map file, and its scale.
    MapParams, MapPatch, "map" {
        /// One string per row, top row first: `.` free, `#` wall, `~` mud, `S` start, `G` goal.
        /// Empty when the map is read from `file`.
        rows: Vec<String>,
        /// Side of one square cell (m). Default 1.5. A ROS map's YAML sets its own resolution.
        cell_size_m: f64,
        /// Cost multiplier for entering a mud cell. Default 3.0.
        mud_weight: f64,
        /// What a file map's unknown cells are: `wall` (the default) or `free`.
        unknown: UnknownCells,
        /// An image map: a pixel darker than this (0–255) is a wall. Default 128.
        wall_below: f64,
    } optional {
        /// A map file, relative to the scenario file: a ROS map_server YAML, a MovingAI `.map`
        /// or a PNG image. Absent (the default): the map is `rows`.
        file: String,
        /// The file's format; absent: from its extension (`.yaml`/`.yml`, `.map`, `.png`).
        format: MapFormat,
        /// Where the runs start, in the map frame (m): overrides the `S` cell.
        start: [f64; 2],
        /// The heading the runs start with (degrees, counter-clockwise from +x); absent:
        /// facing the first waypoint.
        start_yaw_deg: f64,
        /// The goal, in the map frame (m): overrides the `G` cell.
        goal: [f64; 2],
    }
}

/// The format of a map file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapFormat {
    /// A ROS map_server YAML beside its PGM or PNG image.
    Ros,
    /// A MovingAI benchmark `.map` (`type octile`).
    Movingai,
    /// A PNG: dark pixels are walls.
    Image,
}

/// What a file map's unknown cells (neither free nor occupied) become.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UnknownCells {
    /// Unknown cells are walls.
    Wall,
    /// Unknown cells are free.
    Free,
}

impl MapParams {
    /// The map file, resolved against `base_dir` (None for an ASCII map).
    pub fn file_path(&self, base_dir: &Path) -> Option<PathBuf> {
        self.file.as_ref().map(|f| base_dir.join(f))
    }
}
