//! `[physics]`: the rigid-body simulation's rate, settling and solver.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[physics]`: the rigid-body simulation of the Husky.
    PhysicsParams, PhysicsPatch, "physics" {
        /// Physics steps per second (Hz). Default 240.
        rate_hz: f64,
        /// Settling time on the ground before a run (s). Default 1.0.
        settle_s: f64,
        /// Solver substeps per physics step, each a velocity solve of the joints and contacts.
        /// Default 1.
        solver_iterations: usize,
        /// Gauss–Seidel passes over the joints and contacts in each substep's velocity solve.
        /// Default 2.
        pgs_iterations: usize,
        /// A robot that tips over while settling is settled again, and run, at 8 substeps of 4
        /// passes (at least): a light-wheeled robot as published (a TurtleBot3) stands without
        /// a key. False: it is an error that says what to set. Default true.
        steady_retry: bool,
    } optional {
        /// `cells` (one box per wall cell, the article's world) or `merged` (one box per
        /// rectangle of wall cells). Absent: `cells` for `map.rows`, `merged` for a map file.
        walls: WallBoxes,
    }
}

/// How the walls become rigid boxes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallBoxes {
    /// One box per wall cell: a robot scraping a wall catches on the seams between boxes, as
    /// in the article's PyBullet world.
    Cells,
    /// One box per rectangle of wall cells: thousands of cells become a few boxes, and a wall
    /// has no seams.
    Merged,
}

impl PhysicsParams {
    /// The wall boxes in force: the key, else by the kind of map.
    pub fn effective_walls(&self, from_file: bool) -> WallBoxes {
        self.walls.unwrap_or(if from_file {
            WallBoxes::Merged
        } else {
            WallBoxes::Cells
        })
    }
}
