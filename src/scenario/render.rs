//! `[render]`: how the comparison clip looks, where the scenario rather than the command line
//! says so.

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[render]`: the look of the comparison clip and its frames.
    RenderParams, RenderPatch, "render" {
        /// The sun's shadows of the robots and walls on the ground of the chase views. Default
        /// true.
        shadows: bool,
        /// MPPI runs: draw this many of the trajectories sampled at each control tick, and the
        /// optimal one, thin and translucent in the chase and map views (0: none). Default 0.
        mppi_samples: u32,
    } optional {
        /// The chase views' scale: their cameras' distances, the trace's and path's widths and
        /// the flags are the Husky's times this (the map panel's lines take it too). Absent: by
        /// the first run's robot, its width over the wheels against the builtin Husky's (1 for
        /// the builtin Husky, about 0.24 for a TurtleBot3).
        scale: f64,
    }
}
