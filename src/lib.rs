//! pathreel: plan a path with A* on a grid map, drive a simulated Clearpath Husky along it open
//! loop and closed loop, and render the comparison headlessly.
//!
//! Data flows one way: [`scenario`] → [`plan`] → [`control`] → [`sim`] → [`trace`] → rendering and
//! figures. The controllers see poses, never robots; the renderer draws traces, never controllers.
//!
//! ```
//! // Plan the article's map and drive the ideal robot along it, closed loop.
//! let scenario = pathreel::Scenario::article()?;
//! let plan = pathreel::Plan::from_scenario(&scenario)?;
//! assert_eq!((plan.path.cells.len(), plan.path.expanded), (25, 142));
//! assert_eq!(plan.waypoints.len(), 8);
//! let mut robot = pathreel::sim::build_robot(pathreel::sim::RobotKind::Ideal, &scenario, &plan)?;
//! let trace = pathreel::run(robot.as_mut(), &plan, &scenario.control, pathreel::Mode::Closed);
//! assert!(trace.metrics.reached && trace.metrics.wall_contact_steps == 0);
//! # Ok::<(), pathreel::Error>(())
//! ```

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
