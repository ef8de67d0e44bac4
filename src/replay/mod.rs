//! Runs as a scene to explore outside the clip: the world, every run's robot with the clip's
//! meshes and colours, each link posed on one time base, and the traces; written out as one
//! animated glTF binary ([`gltf`]).
//!
//! Like the renderer, this draws records of runs and never runs a simulation: the scene is
//! built from [`Record`]s, with the meshes the clip draws ([`crate::render`]'s geometry) and the
//! link poses the clip places at each time.

pub mod gltf;
pub mod page;

use rapier3d::math::Pose;

use crate::error::{Error, Result};
use crate::planar::Point;
use crate::render::geometry::{self, LinkPart, MeshBuilder, STROKE_TOLERANCE_M, Vertex, layer};
use crate::render::stroke::Pen;
use crate::render::{Comparison, WALL_HEIGHT_M, link_poses_at, simplify};
use crate::run::Record;

/// Key frames a second unless asked otherwise.
pub const DEFAULT_FPS: f64 = 30.0;
/// The most key frames a second.
pub const MAX_FPS: f64 = 240.0;
/// A trace's ribbon is this wide (m, at the builtin Husky's scale).
const TRACE_WIDTH_M: f32 = 0.16;
/// Trace points closer than this to the simplified ribbon are dropped (m).
const TRACE_TOLERANCE_M: f64 = 0.01;

/// `fps` as key frames a second, 1 to [`MAX_FPS`] (the command line checks it before any run
/// is simulated).
pub fn check_fps(fps: f64) -> Result<()> {
    if (1.0..=MAX_FPS).contains(&fps) {
        Ok(())
    } else {
        Err(Error::Usage(format!(
            "--fps {fps}: key frames a second must be from 1 to {MAX_FPS}"
        )))
    }
}

/// One run in the scene.
pub struct RunScene {
    /// Its robot's visuals, each in its link's frame (the closed solids first).
    pub(crate) parts: Vec<LinkPart>,
    /// Each link's world pose (map frame, z up) at each of the scene's times: `[time][link]`.
    pub poses: Vec<Vec<Pose>>,
    /// Its whole trace as a flat ribbon on the ground, in its colour.
    pub(crate) ribbon: Vec<Vertex>,
}

/// The world and every run, sampled on one time base.
pub struct Scene {
    /// The runs and their robots.
    pub comparison: Comparison,
    /// Key frames a second.
    pub fps: f64,
    /// The time base (s): 0, 1 / fps, … up to the last run's end.
    pub times: Vec<f64>,
    /// The world as the chase views see it: ground, walls, mud, paths, markers and the goal's
    /// flag, as triangles in the map frame.
    pub(crate) world: Vec<Vertex>,
    /// Per run, in `[[runs]]` order.
    pub runs: Vec<RunScene>,
    /// Meshes that could not be read (drawn as placeholders).
    pub warnings: Vec<String>,
}

impl Scene {
    /// The scene of `records` with `fps` key frames a second (1 to [`MAX_FPS`]).
    pub fn new(records: Vec<Record>, fps: f64) -> Result<Scene> {
        let chase = records.len().min(crate::render::MAX_CHASE_PANELS);
        Self::from_comparison(Comparison::with_chase(records, chase)?, fps)
    }

    /// The scene of a comparison's runs with `fps` key frames a second (1 to [`MAX_FPS`]).
    pub fn from_comparison(comparison: Comparison, fps: f64) -> Result<Scene> {
        check_fps(fps)?;
        let scale = comparison.robot_scale();
        let end = comparison
            .runs
            .iter()
            .filter_map(|r| r.record.trace.samples.last())
            .map(|s| s.t_s)
            .fold(0.0, f64::max);
        let keys = (end * fps).ceil() as usize + 1;
        let times: Vec<f64> = (0..keys).map(|k| (k as f64 / fps).min(end)).collect();
        let mut world = geometry::static_world(&comparison.plan, WALL_HEIGHT_M, scale);
        for waypoints in comparison.other_paths() {
            world.extend(geometry::path_ribbon(waypoints, scale));
        }
        let mut warnings = Vec::new();
        let mut runs: Vec<RunScene> = Vec::new();
        for (index, run) in comparison.runs.iter().enumerate() {
            // A robot's meshes are read once, however many runs it drives.
            let same = comparison.runs[..index]
                .iter()
                .position(|other| other.model == run.model);
            let parts = match same {
                Some(other) => runs[other].parts.clone(),
                None => {
                    let (parts, part_warnings) = geometry::robot_parts(&run.model);
                    warnings.extend(part_warnings);
                    parts
                }
            };
            let rest = run.model.rest_poses();
            let poses = times
                .iter()
                .map(|&t| link_poses_at(run, &rest, t))
                .collect();
            let points: Vec<Point> = run
                .record
                .trace
                .samples
                .iter()
                .map(|s| s.pose.position())
                .collect();
            let kept: Vec<Point> = simplify(&points, TRACE_TOLERANCE_M * f64::from(scale))
                .into_iter()
                .map(|i| points[i])
                .collect();
            let mut b = MeshBuilder::default();
            let pen = Pen::new(TRACE_WIDTH_M * scale, STROKE_TOLERANCE_M * scale);
            let z = layer::TRACE + 0.004 * index as f32;
            let colour = geometry::tagged(run.record.colour, geometry::UNLIT);
            b.stroke(&kept, &pen, z, colour);
            runs.push(RunScene {
                parts,
                poses,
                ribbon: b.vertices,
            });
        }
        Ok(Scene {
            comparison,
            fps,
            times,
            world,
            runs,
            warnings,
        })
    }

    /// The records of the runs, in order.
    pub fn records(&self) -> impl Iterator<Item = &Record> {
        self.comparison.runs.iter().map(|r| &r.record)
    }
}
