//! Headless rendering of the comparison frame: two chase cameras and a top-down map.
//!
//! The renderer draws [`Trace`](crate::trace::Trace)s; it never calls a controller. Build a
//! [`Comparison`] (the plan, the runs and their traces), open a [`ComparisonRenderer`] on it, then
//! ask for the frame at any sim time. Frames depend only on the scenario and the time, so the same
//! scenario renders the same bytes on the same machine and backend.
//!
//! This file holds what a caller builds and gets back (the options, the [`Comparison`], the
//! [`Frame`]); [`ComparisonRenderer`] is in `renderer` (the frame loop), over `scene` (what is
//! drawn, built once), `pipeline` (shaders, targets, the scene pass) and `labels` (the panels'
//! text and plots). `camera`, `geometry`, `layout`, `text`, `plot`, `fxaa` and `gpu` are the
//! pieces those use.

pub(crate) mod camera;
pub mod fxaa;
pub(crate) mod geometry;
pub mod gpu;
mod labels;
pub mod layout;
mod localisation;
mod pipeline;
pub(crate) mod plot;
mod renderer;
mod scene;
mod shadow;
mod simplify;
mod solid;
pub(crate) mod stroke;
pub(crate) mod text;

use std::path::Path;
use std::time::Duration;

use rapier3d::glamx::glam::Vec3;

use crate::error::{Error, Result};
use crate::model::{BUILTIN_HUSKY, RobotModel};
use crate::plan::Plan;
use crate::run::Record;
use crate::scenario::{MapRegion, RegionName, Scenario};
use camera::ChaseSettings;
pub use gpu::{AdapterChoice, Gpu};
pub use labels::PanelLabel;
pub use layout::{Layout, MAX_CHASE_PANELS, Panel, PanelKind, PlotKind};
pub use renderer::{ComparisonRenderer, PendingFrame};
pub(crate) use scene::{link_poses_at, simplify};

/// The frame's colour format: the shader writes linear colour, the texture stores sRGB bytes.
pub const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The depth buffer's format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The backdrop is used where the map panels cover at least 1 / this of the frame.
const BACKDROP_MIN_SHARE: u64 = 3;
/// Walls are this tall (m).
pub const WALL_HEIGHT_M: f32 = 0.5;

/// The most runs a comparison draws (each with its trace on the map).
pub const MAX_RUNS: usize = 16;
/// Trace points closer than this to the simplified polyline are dropped (m).
const TRACE_TOLERANCE_M: f64 = 0.01;
/// A trace's width in the chase views (m).
const TRACE_WIDTH_M: f32 = 0.16;
/// The builtin Husky's width over its wheels (m): its wheel joints 2 × 0.2854 m apart and a
/// wheel's diameter, 2 × 0.17775 m. What [`Comparison::robot_scale`] measures robots against.
pub const HUSKY_WHEEL_SPAN_M: f32 = 2.0 * 0.2854 + 2.0 * 0.17775;
/// The cross where a run ended on the map is 1.2 × this across (m), at least 1.2 ×
/// `MAP_ROBOT_PX` pixels.
const RUN_MARK_M: f32 = 1.4;
/// A robot on the map is drawn at true scale, but at least this long (pixels).
const MAP_ROBOT_PX: f32 = 14.0;

/// How edges are smoothed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Antialias {
    /// FXAA on the read-back frame: smooth edges for a fraction of multisampling's cost on a CPU
    /// adapter.
    #[default]
    Fxaa,
    /// 4× multisampling (where the adapter supports it): the best edges, about twice as slow on
    /// lavapipe.
    Msaa,
    /// None.
    Off,
}

/// Rendering options. Every field's default is in its doc comment.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Frame width in pixels. Default 1440 (three 480-pixel panels).
    pub width: u32,
    /// Frame height in pixels. Default 480.
    pub height: u32,
    /// Panel layout. Default [`Layout::Auto`]: by the number of chase panels.
    pub layout: Layout,
    /// Adapter. Default software.
    pub adapter: AdapterChoice,
    /// Edge smoothing. Default FXAA.
    pub antialias: Antialias,
    /// Chase camera placement. Default 3.5 m behind, 2 m above.
    pub chase: ChaseSettings,
    /// Draw the map panels' unchanging world (ground, walls, mud, path) once and start every
    /// frame from a copy of it, where the adapter allows: the same pixels, less work. Default
    /// true.
    pub backdrop: bool,
    /// The sun's shadows of robots and walls in the chase views (scenario key
    /// `render.shadows`). Default true.
    pub shadows: bool,
    /// The chase views' scale (scenario key `render.scale`): camera distances, trace and path
    /// widths and flags are the Husky's times this. Default `None`: the first run's robot's
    /// ([`Comparison::robot_scale`]).
    pub scale: Option<f32>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 1440,
            height: 480,
            layout: Layout::Auto,
            adapter: AdapterChoice::Software,
            antialias: Antialias::Fxaa,
            chase: ChaseSettings::default(),
            backdrop: true,
            shadows: true,
            scale: None,
        }
    }
}

impl RenderOptions {
    /// The defaults, with what the scenario's `[render]` section says.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        RenderOptions {
            shadows: scenario.render.shadows,
            scale: scenario.render.scale.map(|s| s as f32),
            ..Default::default()
        }
    }
}

/// One compared run: its record, and the robot model it is drawn with.
pub struct ComparedRun {
    /// What the run did.
    pub record: Record,
    /// The robot drawn for it.
    pub model: RobotModel,
}

/// The runs a comparison shows, on the map of the first; the first `chase` of them have chase
/// panels.
pub struct Comparison {
    /// The plan every run followed.
    pub plan: Plan,
    /// The runs, in `[[runs]]` order.
    pub runs: Vec<ComparedRun>,
    /// How many runs, from the first, get a chase panel.
    pub chase: usize,
}

impl Comparison {
    /// The comparison of already simulated runs, each with a chase panel (at most
    /// [`MAX_CHASE_PANELS`]); see [`Comparison::with_chase`].
    pub fn new(records: Vec<Record>) -> Result<Self> {
        let chase = records.len().min(MAX_CHASE_PANELS);
        Self::with_chase(records, chase)
    }

    /// The comparison of already simulated runs (at most [`MAX_RUNS`]), the first `chase` with
    /// chase panels: each is drawn with the robot of its own scenario, whose links must be the
    /// ones its trace recorded.
    pub fn with_chase(records: Vec<Record>, chase: usize) -> Result<Self> {
        if records.len() > MAX_RUNS {
            return Err(Error::Usage(format!(
                "{} runs: a comparison draws at most {MAX_RUNS}",
                records.len()
            )));
        }
        if chase > MAX_CHASE_PANELS || chase > records.len() {
            return Err(Error::Usage(format!(
                "{chase} chase panels for {} runs: at most {MAX_CHASE_PANELS}, and no more than \
                 there are runs",
                records.len()
            )));
        }
        let plan = records
            .first()
            .map(|r| r.plan.clone())
            .ok_or_else(|| Error::Usage("a comparison needs at least one run".into()))?;
        let mut runs = Vec::new();
        for record in records {
            let model = RobotModel::for_scenario(&record.scenario)?;
            let names: Vec<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
            let recorded = &record.trace.link_names;
            if !recorded.is_empty()
                && recorded
                    .iter()
                    .map(String::as_str)
                    .ne(names.iter().copied())
            {
                return Err(Error::Usage(format!(
                    "run `{}`: its trace recorded the links [{}] but its robot `{}` has [{}]: \
                     render it with the robot it was simulated with",
                    record.label(),
                    recorded.join(", "),
                    model.source.display(),
                    names.join(", ")
                )));
            }
            runs.push(ComparedRun { record, model });
        }
        Ok(Comparison { plan, runs, chase })
    }

    /// The chase views' scale for this comparison's robot: the first run's robot's width over
    /// its wheels (its tread and a wheel's diameter) against the builtin Husky's
    /// [`HUSKY_WHEEL_SPAN_M`]. 1 for the builtin Husky, and for a robot without drive wheels.
    pub fn robot_scale(&self) -> f32 {
        let Some(run) = self.runs.first() else {
            return 1.0;
        };
        if run.model.source == Path::new(BUILTIN_HUSKY) {
            return 1.0;
        }
        match run.model.drive_wheels_of(&run.record.scenario.robot) {
            Ok(wheels) => (wheels.tread_m + 2.0 * wheels.radius_m) / HUSKY_WHEEL_SPAN_M,
            Err(_) => 1.0,
        }
    }

    /// The planned paths of runs planned on their own overrides, each once, where they are not
    /// the comparison's plan's: the paths drawn beside it.
    pub(crate) fn other_paths(&self) -> Vec<&[crate::planar::Point]> {
        let mut drawn: Vec<&[crate::planar::Point]> = vec![&self.plan.waypoints];
        for run in &self.runs {
            let waypoints = run.record.plan.waypoints.as_slice();
            if !drawn.contains(&waypoints) {
                drawn.push(waypoints);
            }
        }
        drawn.split_off(1)
    }

    /// The map panel's width over its height: its region's ([`Comparison::map_region_m`]).
    pub fn map_aspect(&self) -> f64 {
        let [x0, y0, x1, y1] = self.map_region_m();
        (x1 - x0) / (y1 - y0)
    }

    /// What the map panel frames (min x, min y, max x, max y; m), as the first run's
    /// `render.map_region` says: `auto` the map's known cells and every run's path, trace,
    /// start and goal, each grown by a margin and kept on the map (the whole map where all of
    /// it is known and what the runs use lies inside it); `all` the whole map; or a rectangle.
    pub fn map_region_m(&self) -> [f64; 4] {
        let map = self.plan.bounds_m();
        let region = self
            .runs
            .first()
            .map_or(MapRegion::Named(RegionName::All), |r| {
                r.record.scenario.render.map_region
            });
        match region {
            MapRegion::Rect(rect) => rect,
            MapRegion::Named(RegionName::All) => map,
            MapRegion::Named(RegionName::Auto) => {
                let cell = self.plan.cell_size_m;
                let known = self.plan.grid.known_bounds_m(cell).unwrap_or(map);
                let margin = (1.0 * f64::from(self.robot_scale())).max(2.0 * cell);
                let mut used = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
                let mut take = |[x, y]: [f64; 2]| {
                    used = [
                        used[0].min(x - margin),
                        used[1].min(y - margin),
                        used[2].max(x + margin),
                        used[3].max(y + margin),
                    ];
                };
                for run in &self.runs {
                    run.record.plan.waypoints.iter().for_each(|&p| take(p));
                    for sample in &run.record.trace.samples {
                        take(sample.pose.position());
                    }
                }
                let grown = [
                    known[0].min(used[0]),
                    known[1].min(used[1]),
                    known[2].max(used[2]),
                    known[3].max(used[3]),
                ];
                [
                    grown[0].max(map[0]),
                    grown[1].max(map[1]),
                    grown[2].min(map[2]),
                    grown[3].min(map[3]),
                ]
            }
        }
    }

    /// The box the world's walls stand in (m): the map, up to `wall_height_m`.
    pub(crate) fn world_box(&self, wall_height_m: f32) -> (Vec3, Vec3) {
        let [x0, y0, x1, y1] = self.plan.bounds_m().map(|v| v as f32);
        (Vec3::new(x0, y0, 0.0), Vec3::new(x1, y1, wall_height_m))
    }

    /// The box every run's robot stays in (m): around every point of the traces by the largest
    /// robot's reach, up to its height.
    pub(crate) fn robots_box(&self) -> (Vec3, Vec3) {
        let (mut low, mut high) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        let mut reach: f32 = 0.5;
        for run in &self.runs {
            let [l, w] = run.record.scenario.robot.footprint().map(|v| v as f32);
            reach = reach.max(l.hypot(w) / 2.0 + 0.2);
            for sample in &run.record.trace.samples {
                let [x, y] = sample.pose.position().map(|v| v as f32);
                low = low.min(Vec3::new(x, y, 0.0));
                high = high.max(Vec3::new(x, y, 0.0));
            }
        }
        if low.x > high.x {
            return (Vec3::ZERO, Vec3::ONE);
        }
        let grow = Vec3::new(reach, reach, 0.0);
        (low - grow, high + grow + Vec3::Z * (2.0 * reach).max(1.0))
    }

    /// The panel rows `layout` gives this comparison.
    pub fn rows(&self, layout: &Layout) -> Vec<Vec<Panel>> {
        layout.rows(self.chase)
    }

    /// The default frame size for `layout` (see [`Layout::default_size`]).
    pub fn default_size(&self, layout: &Layout) -> (u32, u32) {
        Layout::default_size(&self.rows(layout), layout::map_weight(self.map_aspect()))
    }

    /// The frame size for `layout` when the width, the height or neither is given: the missing
    /// side keeps the default size's aspect.
    pub fn size_for(&self, layout: &Layout, width: Option<u32>, height: Option<u32>) -> (u32, u32) {
        let scaled = |value: u32, numerator: u32, denominator: u32| {
            (u64::from(value) * u64::from(numerator) / u64::from(denominator.max(1))).max(1) as u32
        };
        let (default_w, default_h) = self.default_size(layout);
        match (width, height) {
            (Some(w), Some(h)) => (w, h),
            (Some(w), None) => (w, scaled(w, default_h, default_w)),
            (None, Some(h)) => (scaled(h, default_w, default_h), h),
            (None, None) => (default_w, default_h),
        }
    }

    /// The longer run's duration (s).
    pub fn duration_s(&self) -> f64 {
        self.runs
            .iter()
            .map(|r| r.record.trace.duration_s())
            .fold(0.0, f64::max)
    }
}

/// A rendered frame: RGBA8, rows top to bottom, no padding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// RGBA8 pixels, row-major, top row first.
    pub rgba: Vec<u8>,
}

/// Where the time of one frame went.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameTiming {
    /// Posing, uploading, drawing and copying to the read-back buffer, until the adapter is done.
    pub render: Duration,
    /// Taking the frame out of the mapped buffer without its row padding.
    pub readback: Duration,
    /// FXAA and labels, on the CPU.
    pub finish: Duration,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A short closed-loop run of the ideal robot on the article's map.
    fn ideal_record(timeout: &str) -> Record {
        let scenario = crate::Scenario::article().unwrap();
        let set = format!("control.timeout_s={timeout}");
        let spec = crate::RunSpec::new(
            "ideal",
            crate::RobotKind::Ideal,
            crate::Mode::Closed,
            &[&set],
        );
        crate::run::execute(&spec, &scenario).unwrap()
    }

    #[test]
    fn run_and_chase_limits_are_refused() {
        let record = ideal_record("0.5");
        let many = vec![record.clone(); MAX_RUNS + 1];
        let e = Comparison::new(many).err().unwrap().to_string();
        assert!(e.contains("at most 16"), "{e}");
        let seven = vec![record.clone(); 7];
        assert_eq!(
            Comparison::new(seven.clone()).unwrap().chase,
            MAX_CHASE_PANELS
        );
        let e = Comparison::with_chase(seven, 7).err().unwrap().to_string();
        assert!(e.contains("at most 6"), "{e}");
        assert!(Comparison::with_chase(vec![record], 2).is_err());
    }

    #[test]
    fn a_trace_recorded_with_other_links_is_refused() {
        let record = ideal_record("1");
        assert!(
            Comparison::new(vec![record.clone()]).is_ok(),
            "no links: drawn at rest"
        );
        let mut wrong = record;
        wrong.trace.link_names = vec!["base_link".into(), "arm".into()];
        let e = Comparison::new(vec![wrong]).err().unwrap().to_string();
        assert!(e.contains("`ideal`") && e.contains("arm"), "{e}");
        assert!(Comparison::new(Vec::new()).is_err());
    }
}
