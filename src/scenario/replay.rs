//! `[replay]`: the interactive replay page (`pathreel replay`, and the report's player).

use serde::{Deserialize, Serialize};

use super::{Result, ScenarioError};

section! {
    /// `[replay]`: what the replay page carries.
    ReplayParams, ReplayPatch, "replay" {
        /// Put the clip's MP4 beside the 3D view, kept in step with the slider (the page grows
        /// by the MP4's size; `pathreel render` makes it first). Default false.
        video: bool,
        /// The most the page may weigh (MB): a replay that would be larger is not written, and
        /// the error says by how much. Default 20.
        max_mb: f64,
    }
}
