//! pathreel: plan a path with A* on a grid map, drive a simulated Clearpath Husky along it open
//! loop and closed loop, and render the comparison headlessly.
//!
//! Data flows one way: [`scenario`] → [`plan`] → [`control`] → [`sim`] → [`trace`] → rendering and
//! figures. The controllers see poses, never robots; the renderer draws traces, never controllers.

pub mod control;
mod error;
pub mod experiments;
pub mod figures;
pub mod model;
pub mod output;
pub mod plan;
pub mod render;
pub mod run;
pub mod scenario;
pub mod sim;
pub mod snapshot;
pub mod trace;
pub mod video;

pub use error::{Error, Result};
pub use plan::Plan;
pub use run::{run, start_pose};
pub use scenario::Scenario;
pub use trace::{Mode, Trace};
