//! pathreel: plan a path with A* on a grid map, drive a simulated Clearpath Husky along it open
//! loop and closed loop, and render the comparison headlessly.
//!
//! Data flows one way, and no module imports one above it:
//!
//! ```text
//! scenario, planar      input types (a leaf) and planar geometry (a leaf)
//!   → plan              grid, A*, waypoints, the start pose
//!   → control, sensing  controllers (open loop, heading, pure pursuit, Stanley); pose sources
//!                       (truth, odometry, encoders, noisy fixes, an EKF fusing them)
//!   → model → sim       URDF robots; the ideal robot and the rapier Husky
//!   → trace             what a run produced, and the metrics computed from it
//!   → logs              a real robot's poses (CSV, ROS 2 bags) replayed as a trace
//!   → run               the one run loop, run records, the scenario loader
//!   → experiments | sweep | figures | render → video     tables, sweeps, plots, clips
//!   → export            every run out as MCAP (ROS 2 messages) for Foxglove
//!   → report            the HTML page of all of it
//! ```
//!
//! The controllers see poses, never robots; the renderer draws [`run::Record`]s, never runs a
//! simulation.
//!
//! The whole flow, from a scenario to a frame of the comparison:
//!
//! ```
//! use pathreel::render::{Comparison, ComparisonRenderer, RenderOptions};
//!
//! // The scenario: the article's, with one key changed as `--set` would.
//! let mut scenario = pathreel::Scenario::article()?;
//! scenario.set("control.k_omega=2.5")?;
//! // Plan: A* on the map, then waypoints where the path turns.
//! let plan = pathreel::Plan::from_scenario(&scenario)?;
//! assert_eq!((plan.path.cells.len(), plan.path.expanded), (25, 142));
//! // Control ⇄ sim: the ideal robot driven closed loop, one run into a trace.
//! let mut robot = pathreel::sim::build_robot(pathreel::RobotKind::Ideal, &scenario, &plan)?;
//! let trace = pathreel::run(robot.as_mut(), &plan, &scenario, pathreel::Mode::Closed)?;
//! assert!(trace.metrics.reached && trace.metrics.wall_contact_steps == 0);
//! // Every run of the scenario's `[[runs]]` (the Husky open and closed loop) as records …
//! let records = pathreel::run::run_all(&scenario, &scenario.runs)?;
//! assert!(!records[0].trace.metrics.reached && records[1].trace.metrics.reached);
//! // … drawn: the renderer draws records, it never simulates.
//! let comparison = Comparison::new(records)?;
//! let options = RenderOptions { width: 192, height: 64, ..Default::default() };
//! let frame = ComparisonRenderer::new(&comparison, options)?.render(25.0)?;
//! assert_eq!(frame.rgba.len(), 192 * 64 * 4);
//! # Ok::<(), pathreel::Error>(())
//! ```

#![warn(missing_docs)]

pub mod control;
mod error;
pub mod experiments;
pub mod export;
pub mod figures;
pub mod logs;
pub mod model;
pub mod navigate;
pub mod output;
pub mod plan;
pub mod planar;
pub mod render;
pub mod replay;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sensing;
pub mod sim;
pub mod snapshot;
pub mod sweep;
pub mod trace;
pub mod video;

pub use error::{Error, FailureKind, Result, ScenarioError};
pub use plan::Plan;
pub use run::{Record, run};
pub use scenario::{Mode, RobotKind, RunSpec, Scenario};
pub use trace::Trace;
