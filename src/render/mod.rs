//! Headless rendering of the comparison frame: two chase cameras and a top-down map.
//!
//! The renderer draws [`Trace`]s; it never calls a controller. Build a [`Comparison`] (the plan,
//! the runs and their traces), open a [`ComparisonRenderer`] on it, then ask for the frame at any
//! sim time. Frames depend only on the scenario and the time, so the same scenario renders the
//! same bytes on the same machine and backend.

pub(crate) mod camera;
pub mod fxaa;
pub(crate) mod geometry;
pub mod gpu;
pub mod layout;
pub(crate) mod plot;
pub(crate) mod text;

use std::time::{Duration, Instant};

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::{Pose, Rotation, Vector};
use wgpu::util::DeviceExt;

use crate::error::{Error, Result};
use crate::model::RobotModel;
use crate::plan::Plan;
use crate::planar::{Point, distance_to_polyline};
use crate::run::Record;
use crate::scenario::Mode;
use crate::trace::{LinkPose, Trace};
use camera::{ChaseSettings, ChaseTrack};
use geometry::{
    LinkPart, MAP_LINE_PX, MeshBuilder, Vertex, layer, palette, pose_robot, robot_parts,
    static_world,
};
pub use gpu::{AdapterChoice, Gpu};
pub use layout::{Layout, MAX_CHASE_PANELS, Panel, PanelKind, PlotKind};

/// The frame's colour format: the shader writes linear colour, the texture stores sRGB bytes.
pub const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The depth buffer's format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The backdrop is used where the map panels cover at least 1 / this of the frame.
const BACKDROP_MIN_SHARE: u64 = 3;
/// Walls are this tall (m).
pub const WALL_HEIGHT_M: f32 = 0.5;

const SHADER: &str = include_str!("../../shaders/scene.wgsl");
const UNIFORM_STRIDE: u64 = 256;
/// The most runs a comparison draws (each with its trace on the map).
pub const MAX_RUNS: usize = 16;
/// Trace points closer than this to the simplified polyline are dropped (m).
const TRACE_TOLERANCE_M: f64 = 0.01;
/// A trace's width in the chase views (m).
const TRACE_WIDTH_M: f32 = 0.16;
/// The run-coloured arrow under each robot (m long); on the map at least `MAP_ROBOT_PX`.
const RUN_ARROW_M: f32 = 1.4;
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

    /// The map's width over its height.
    pub fn map_aspect(&self) -> f64 {
        let [w, h] = self.plan.extent_m();
        w / h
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

/// A run's trace as a ribbon on the ground, drawn up to the current time.
struct TraceRibbon {
    buffer: wgpu::Buffer,
    /// End time of each ribbon piece (six vertices each).
    piece_end_s: Vec<f64>,
    /// The simplified trace: (time, position) of each kept point.
    kept: Vec<(f64, Point)>,
    colour: [f32; 4],
    z: f32,
    width_m: f32,
}

impl TraceRibbon {
    /// The piece from the last kept point at or before `t_s` to the robot's position now, which
    /// the static ribbon does not have yet.
    fn tail(&self, trace: &Trace, t_s: f64, out: &mut Vec<Vertex>) {
        if trace.in_gap(t_s) {
            return;
        }
        let i = self.kept.partition_point(|&(t, _)| t <= t_s);
        if let Some(&(_, from)) = self.kept.get(i.saturating_sub(1)) {
            let mut b = geometry::MeshBuilder::default();
            b.ribbon_piece(
                from,
                trace.pose_at(t_s).position(),
                self.width_m,
                self.z,
                self.colour,
            );
            out.extend(b.vertices);
        }
    }
}

struct RunDrawing {
    parts: Vec<LinkPart>,
    /// The model's links at rest, for placing robots simulated without links.
    rest_poses: Vec<Pose>,
    chase: ChaseTrack,
    /// The run's colour, unlit, for its arrow and end mark.
    colour: [f32; 4],
    /// Its robot's footprint (length, width) for the outline of where it believes it is.
    footprint: [f32; 2],
}

/// A map panel: its fixed top-down camera and the world drawn at its scale, so that lines keep
/// a width in pixels at any map and frame size.
struct MapDrawing {
    view_proj: Mat4,
    m_per_px: f32,
    /// Grid darkness for the shader: 1 (no lines) where cells are too small to see.
    grid_darkness: f32,
    world_buffer: wgpu::Buffer,
    world_vertices: u32,
    ribbons: Vec<TraceRibbon>,
    /// Every run's pose fixes as faded dots, in time order: the buffer and each dot's time.
    fixes: (wgpu::Buffer, Vec<f64>),
}

impl MapDrawing {
    fn new(device: &wgpu::Device, comparison: &Comparison, [w, h]: [u32; 2]) -> Self {
        let [x0, y0, x1, y1] = comparison.plan.bounds_m().map(|v| v as f32);
        let aspect = w as f32 / h as f32;
        let margin = 0.4_f32.max((x1 - x0).max(y1 - y0) * 0.015);
        let (view_proj, half_h) = camera::top_down_scaled(
            [x0 - margin, y0 - margin],
            [x1 + margin, y1 + margin],
            aspect,
        );
        let m_per_px = 2.0 * half_h / h as f32;
        let cell_px = grid_spacing_m(comparison.plan.cell_size_m) / m_per_px;
        // Grid lines fade out between 8 and 4 pixels a cell.
        let visible = ((cell_px - 4.0) / 4.0).clamp(0.0, 1.0);
        let mut world = geometry::map_world(&comparison.plan, WALL_HEIGHT_M, m_per_px);
        let lift = geometry::map_lift(WALL_HEIGHT_M);
        let mut drawn: Vec<&[Point]> = vec![&comparison.plan.waypoints];
        for run in &comparison.runs {
            let waypoints = run.record.plan.waypoints.as_slice();
            if !drawn.contains(&waypoints) {
                drawn.push(waypoints);
                let mut b = MeshBuilder::default();
                b.ribbon(
                    waypoints,
                    (MAP_LINE_PX * m_per_px).max(0.12),
                    lift + layer::PATH,
                    geometry::tagged(palette::PATH, geometry::UNLIT),
                );
                world.extend(b.vertices);
            }
        }
        let width = (MAP_LINE_PX * m_per_px).max(TRACE_WIDTH_M);
        let ribbons = comparison
            .runs
            .iter()
            .enumerate()
            .map(|(i, run)| {
                let z = lift + trace_height(i);
                trace_ribbon(device, &run.record.trace, run.record.colour, z, width)
            })
            .collect();
        // The fixes: small squares in a paler shade of the run's colour, under the traces.
        let mut dots = Vec::new();
        for run in &comparison.runs {
            let pale = run
                .record
                .colour
                .map(|c| ((u16::from(c) + 2 * 236) / 3) as u8);
            for sample in &run.record.trace.samples {
                if let Some(fix) = sample.fix {
                    dots.push((sample.t_s, fix.position(), pale));
                }
            }
        }
        dots.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut b = MeshBuilder::default();
        let side = (3.0 * m_per_px).max(0.08);
        for &(_, [x, y], pale) in &dots {
            let (x, y, h) = (x as f32, y as f32, side / 2.0);
            b.ground_rect(
                [x - h, y - h],
                [x + h, y + h],
                lift + layer::MARKER + 0.001,
                geometry::tagged(pale, geometry::UNLIT),
            );
        }
        let fixes = (
            vertex_buffer(device, "fixes", &b.vertices),
            dots.iter().map(|d| d.0).collect(),
        );
        reverse_triangles(&mut world);
        MapDrawing {
            fixes,
            view_proj,
            m_per_px,
            grid_darkness: 1.0 - 0.1 * visible,
            world_buffer: vertex_buffer(device, "map", &world),
            world_vertices: world.len() as u32,
            ribbons,
        }
    }
}

/// What is made once per device: the shader, the pipeline and the per-panel camera uniforms.
struct ScenePipeline {
    /// For what is drawn in order: a fragment passes where it is as near as what is there.
    pipeline: wgpu::RenderPipeline,
    /// For drawing front to back: what is drawn in the reverse of the order it stands for,
    /// a fragment passing only where it is strictly nearer. That keeps what is seen (the
    /// nearest, and at a tie the later in the original order), while the ground, drawn last,
    /// is not shaded where walls, mud, the path or a trace cover it.
    reversed_pipeline: wgpu::RenderPipeline,
    /// The same with back faces culled, for the worlds: closed, outward-wound shapes whose
    /// triangles are stored in reverse order (see [`reverse_triangles`]).
    world_pipeline: wgpu::RenderPipeline,
    camera_buffer: wgpu::Buffer,
    camera_bind_group: wgpu::BindGroup,
}

impl ScenePipeline {
    fn new(device: &wgpu::Device, samples: u32, panels: usize) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<CameraUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&camera_layout)],
            immediate_size: 0,
        });
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
        };
        let pipeline = |cull_mode, depth_compare| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("scene"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout.clone())],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOUR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(depth_compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::CompareFunction::{Less, LessEqual};
        let back = Some(wgpu::Face::Back);
        let reversed_pipeline = pipeline(None, Less);
        let world_pipeline = pipeline(back, Less);
        let pipeline = pipeline(None, LessEqual);

        let camera_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cameras"),
            size: UNIFORM_STRIDE * panels.max(1) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let camera_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cameras"),
            layout: &camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &camera_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                }),
            }],
        });

        ScenePipeline {
            pipeline,
            reversed_pipeline,
            world_pipeline,
            camera_buffer,
            camera_bind_group,
        }
    }
}

/// What is made once per frame size: the colour, multisample and depth targets and the
/// read-back buffer (rows padded to the copy alignment).
struct FrameTargets {
    msaa_view: Option<wgpu::TextureView>,
    resolve_texture: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth_texture: wgpu::Texture,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    /// With one sample a pixel, a map panel and an adapter that copies depth: what every frame
    /// starts from (sky, and each map panel's ground, walls, mud and path with their depths),
    /// drawn once and copied in.
    backdrop: Option<Backdrop>,
}

/// The frame's unchanging part: colour and depth as they stand after the map panels' world is
/// drawn on the cleared frame. Copying it in is the same as clearing and drawing that world.
struct Backdrop {
    colour: wgpu::Texture,
    depth: wgpu::Texture,
}

impl FrameTargets {
    fn new(device: &wgpu::Device, width: u32, height: u32, samples: u32, backdrop: bool) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, sample_count, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let backdrop = backdrop.then(|| {
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
            Backdrop {
                colour: texture("backdrop", COLOUR_FORMAT, 1, usage),
                depth: texture("backdrop depth", DEPTH_FORMAT, 1, usage),
            }
        });
        let resolve_texture = texture(
            "frame",
            COLOUR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
        );
        let msaa_view = (samples > 1).then(|| {
            texture(
                "frame msaa",
                COLOUR_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth_texture = texture(
            "depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST,
        );
        let depth_view = depth_texture.create_view(&Default::default());
        let resolve_view = resolve_texture.create_view(&Default::default());
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        FrameTargets {
            msaa_view,
            resolve_texture,
            resolve_view,
            depth_texture,
            depth_view,
            readback,
            padded_row,
            backdrop,
        }
    }
}

/// What is made once per comparison: the static world, each run's drawing (robot parts, chase
/// track, trace ribbon) and the buffer the posed robots are written to every frame.
struct SceneDrawing {
    world_buffer: wgpu::Buffer,
    world_vertices: u32,
    runs: Vec<RunDrawing>,
    /// Each run's trace at its width in the chase views.
    chase_ribbons: Vec<TraceRibbon>,
    robot_buffer: wgpu::Buffer,
    /// Vertices of every robot together, for sizing the per-frame scratch.
    robot_vertices: usize,
    /// Meshes that could not be read (drawn as placeholders).
    warnings: Vec<String>,
}

impl SceneDrawing {
    fn new(
        device: &wgpu::Device,
        comparison: &Comparison,
        chase: ChaseSettings,
        map_panels: usize,
    ) -> Self {
        let mut world = static_world(&comparison.plan, WALL_HEIGHT_M);
        // Runs planned on their own overrides may follow another path: draw each one.
        let mut drawn: Vec<&[Point]> = vec![&comparison.plan.waypoints];
        for run in &comparison.runs {
            let waypoints = run.record.plan.waypoints.as_slice();
            if !drawn.contains(&waypoints) {
                drawn.push(waypoints);
                world.extend(geometry::path_ribbon(waypoints));
            }
        }
        reverse_triangles(&mut world);
        let world_buffer = vertex_buffer(device, "world", &world);
        let mut warnings = Vec::new();
        let mut runs = Vec::new();
        let mut chase_ribbons = Vec::new();
        let mut robot_vertices = 0;
        for (index, run) in comparison.runs.iter().enumerate() {
            let (parts, part_warnings) = robot_parts(&run.model);
            warnings.extend(part_warnings);
            robot_vertices += parts.iter().map(|p| p.vertices.len()).sum::<usize>();
            runs.push(RunDrawing {
                parts,
                rest_poses: run.model.rest_poses(),
                chase: ChaseTrack::new(&run.record.trace, chase),
                colour: geometry::tagged(run.record.colour, geometry::UNLIT),
                footprint: run.record.scenario.robot.footprint_m.map(|v| v as f32),
            });
            chase_ribbons.push(trace_ribbon(
                device,
                &run.record.trace,
                run.record.colour,
                trace_height(index),
                TRACE_WIDTH_M,
            ));
        }
        // Each robot; per run its arrow (6 vertices), flag (72), its trace's growing tail (6)
        // and its belief's outline (24); and per map panel again an arrow, a tail, an end mark
        // (24) and an outline (24) per run.
        let per_run = 108 + map_panels * 48;
        let robot_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("robots"),
            size: ((robot_vertices + per_run * comparison.runs.len()).max(3)
                * std::mem::size_of::<Vertex>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        SceneDrawing {
            world_vertices: world.len() as u32,
            world_buffer,
            runs,
            chase_ribbons,
            robot_buffer,
            robot_vertices,
            warnings,
        }
    }
}

/// Where the per-frame vertices of one draw went in the robot buffer.
type Range = std::ops::Range<u32>;

/// Renders frames of one comparison.
pub struct ComparisonRenderer<'a> {
    gpu: Gpu,
    comparison: &'a Comparison,
    options: RenderOptions,
    samples: u32,
    pipeline: ScenePipeline,
    targets: FrameTargets,
    scene: SceneDrawing,
    /// One per map panel, in panel order.
    maps: Vec<MapDrawing>,
    plot: Option<plot::PlotData>,
    robot_scratch: Vec<Vertex>,
    /// Per run: its vertex range in the robot buffer and its bounding sphere (centre, radius m).
    robot_ranges: Vec<(Range, Vector, f32)>,
    /// The chase views' run arrows and trace tails.
    chase_range: Range,
    /// Per map panel: its arrows, tails and end marks.
    map_ranges: Vec<Range>,
    /// Per panel: its view-projection matrix for the current frame.
    view_projs: Vec<Mat4>,
    panels: Vec<(PanelKind, [u32; 4])>,
}

impl<'a> ComparisonRenderer<'a> {
    /// Opens the adapter and uploads the comparison's static geometry.
    pub fn new(comparison: &'a Comparison, options: RenderOptions) -> Result<Self> {
        if options.width == 0 || options.height == 0 {
            return Err(Error::Usage(format!(
                "frame size {}×{}: both sides must be at least 1 pixel",
                options.width, options.height
            )));
        }
        let rows = comparison.rows(&options.layout);
        let wanted = Layout::chase_panels(&rows);
        if wanted > comparison.chase {
            return Err(Error::Usage(format!(
                "the layout has {wanted} chase panels but {} of the runs have one (--chase picks \
                 them; at most {MAX_CHASE_PANELS})",
                comparison.chase
            )));
        }
        let panels = layout::place(
            &rows,
            options.width,
            options.height,
            layout::map_weight(comparison.map_aspect()),
        );
        let gpu = Gpu::new(options.adapter)?;
        let max = gpu.device.limits().max_texture_dimension_2d;
        if options.width > max || options.height > max {
            return Err(Error::Usage(format!(
                "frame size {}×{} is beyond this adapter's texture limit of {max} pixels a side",
                options.width, options.height
            )));
        }
        let samples = match options.antialias {
            Antialias::Msaa => gpu.sample_count(COLOUR_FORMAT, 4),
            Antialias::Fxaa | Antialias::Off => 1,
        };
        let maps: Vec<MapDrawing> = panels
            .iter()
            .filter(|(kind, _)| *kind == PanelKind::Map)
            .map(|&(_, [_, _, w, h])| MapDrawing::new(&gpu.device, comparison, [w, h]))
            .collect();
        let plot = panels
            .iter()
            .any(|(kind, _)| matches!(kind, PanelKind::Plot(_)))
            .then(|| plot::PlotData::new(comparison));
        let pipeline = ScenePipeline::new(&gpu.device, samples, panels.len());
        // The backdrop, with one sample a pixel only (multisampled copies are left alone). It
        // costs two copies of the whole frame and pays where the map panels are a good share of
        // it (lavapipe, measured: 2 runs at 1440 × 480, the map a third of the frame, 1.5 ms a
        // frame less; 4 runs at 1440 × 960, a sixth, 3 ms more). The GL backend copies textures
        // through a colour framebuffer, so it cannot copy a depth texture: there every frame
        // draws its maps' world itself (a draw writing the backdrop's colour and depth into the
        // map panels instead was measured no faster on llvmpipe: 27.9 against 27.8 ms).
        let map_area: u64 = panels
            .iter()
            .filter(|(kind, _)| *kind == PanelKind::Map)
            .map(|&(_, [_, _, w, h])| u64::from(w) * u64::from(h))
            .sum();
        let frame_area = u64::from(options.width) * u64::from(options.height);
        let backdrop = options.backdrop
            && samples == 1
            && map_area * BACKDROP_MIN_SHARE >= frame_area
            && gpu.info.backend != wgpu::Backend::Gl;
        let targets = FrameTargets::new(
            &gpu.device,
            options.width,
            options.height,
            samples,
            backdrop,
        );
        let scene = SceneDrawing::new(&gpu.device, comparison, options.chase, maps.len());
        for warning in &scene.warnings {
            eprintln!("warning: {warning}");
        }
        let mut renderer = ComparisonRenderer {
            robot_scratch: Vec::with_capacity(scene.robot_vertices),
            panels,
            gpu,
            comparison,
            samples,
            pipeline,
            targets,
            scene,
            maps,
            plot,
            robot_ranges: Vec::new(),
            chase_range: 0..0,
            map_ranges: Vec::new(),
            view_projs: Vec::new(),
            options,
        };
        renderer.draw_backdrop()?;
        Ok(renderer)
    }

    /// The panels of this renderer's frames: what each shows and where (x, y, w, h).
    pub fn panels(&self) -> &[(PanelKind, [u32; 4])] {
        &self.panels
    }

    /// Meshes that could not be read (drawn as placeholders).
    pub fn warnings(&self) -> &[String] {
        &self.scene.warnings
    }

    /// The adapter in use.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.gpu.info
    }

    /// MSAA samples in use.
    pub fn sample_count(&self) -> u32 {
        self.samples
    }

    /// Whether frames start from the backdrop ([`RenderOptions::backdrop`], where it is used).
    pub fn uses_backdrop(&self) -> bool {
        self.targets.backdrop.is_some()
    }

    /// The frame at sim time `t_s`.
    pub fn render(&mut self, t_s: f64) -> Result<Frame> {
        self.render_timed(t_s).map(|(frame, _)| frame)
    }

    /// The frame at sim time `t_s`, with where the time went.
    pub fn render_timed(&mut self, t_s: f64) -> Result<(Frame, FrameTiming)> {
        let (pending, mut timing) = self.render_pending_timed(t_s)?;
        let started = Instant::now();
        let frame = pending.finish();
        timing.finish = started.elapsed();
        Ok((frame, timing))
    }

    /// The adapter's part of the frame at `t_s`; [`PendingFrame::finish`] (smoothing and labels,
    /// on the CPU) may run on another thread while the next frame renders.
    pub fn render_pending(&mut self, t_s: f64) -> Result<PendingFrame> {
        self.render_pending_timed(t_s).map(|(pending, _)| pending)
    }

    fn render_pending_timed(&mut self, t_s: f64) -> Result<(PendingFrame, FrameTiming)> {
        let started = Instant::now();
        self.upload(t_s);
        let device = &self.gpu.device;
        let mut encoder = device.create_command_encoder(&Default::default());
        let backdrop = self.targets.backdrop.as_ref();
        if let Some(backdrop) = backdrop {
            let size = backdrop.colour.size();
            encoder.copy_texture_to_texture(
                backdrop.colour.as_image_copy(),
                self.targets.resolve_texture.as_image_copy(),
                size,
            );
            encoder.copy_texture_to_texture(
                backdrop.depth.as_image_copy(),
                self.targets.depth_texture.as_image_copy(),
                size,
            );
        }
        {
            let (view, resolve_target) = match &self.targets.msaa_view {
                Some(msaa) => (msaa, Some(&self.targets.resolve_view)),
                None => (&self.targets.resolve_view, None),
            };
            let kind = match backdrop {
                Some(_) => PassKind::OnBackdrop,
                None => PassKind::Cleared,
            };
            let mut pass = scene_pass(
                &mut encoder,
                (view, resolve_target),
                &self.targets.depth_view,
                kind,
            );
            pass.set_pipeline(&self.pipeline.pipeline);
            let mut map_index = 0;
            for (i, &(kind, [x, y, w, h])) in self.panels.iter().enumerate() {
                if matches!(kind, PanelKind::Plot(_)) {
                    continue;
                }
                pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
                pass.set_scissor_rect(x, y, w, h);
                pass.set_bind_group(
                    0,
                    &self.pipeline.camera_bind_group,
                    &[(i as u64 * UNIFORM_STRIDE) as u32],
                );
                let (world, world_vertices, ribbons, moving) = match kind {
                    PanelKind::Map => {
                        let map = &self.maps[map_index];
                        let range = self.map_ranges[map_index].clone();
                        map_index += 1;
                        (&map.world_buffer, map.world_vertices, &map.ribbons, range)
                    }
                    _ => (
                        &self.scene.world_buffer,
                        self.scene.world_vertices,
                        &self.scene.chase_ribbons,
                        self.chase_range.clone(),
                    ),
                };
                if kind == PanelKind::Map {
                    // A map panel's world is in the backdrop, where there is one.
                    if backdrop.is_none() {
                        pass.set_pipeline(&self.pipeline.world_pipeline);
                        pass.set_vertex_buffer(0, world.slice(..));
                        pass.draw(0..world_vertices, 0..1);
                        pass.set_pipeline(&self.pipeline.pipeline);
                    }
                    let (buffer, times) = &self.maps[map_index - 1].fixes;
                    let shown = times.partition_point(|&t| t <= t_s) as u32;
                    if shown > 0 {
                        pass.set_vertex_buffer(0, buffer.slice(..));
                        pass.draw(0..shown * 6, 0..1);
                    }
                    for ribbon in ribbons {
                        draw_ribbon(&mut pass, ribbon, t_s);
                    }
                } else {
                    // Front to back: the traces, last run first, then the world (its buffer
                    // is in reverse order), each passing only where strictly nearer.
                    pass.set_pipeline(&self.pipeline.reversed_pipeline);
                    for ribbon in ribbons.iter().rev() {
                        draw_ribbon(&mut pass, ribbon, t_s);
                    }
                    pass.set_pipeline(&self.pipeline.world_pipeline);
                    pass.set_vertex_buffer(0, world.slice(..));
                    pass.draw(0..world_vertices, 0..1);
                    pass.set_pipeline(&self.pipeline.pipeline);
                }
                pass.set_vertex_buffer(0, self.scene.robot_buffer.slice(..));
                for (range, centre, radius) in &self.robot_ranges {
                    if !range.is_empty() && sphere_visible(&self.view_projs[i], *centre, *radius) {
                        pass.draw(range.clone(), 0..1);
                    }
                }
                if !moving.is_empty() {
                    pass.draw(moving, 0..1);
                }
            }
        }
        // The copy to the read-back buffer rides in the same submission: one wait per frame.
        self.encode_copy(&mut encoder);
        let index = self.gpu.queue.submit([encoder.finish()]);
        let slice = self.targets.readback.slice(..);
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |result| {
            let _ = sender.send(result);
        });
        self.wait(index)?;
        receiver
            .recv()
            .map_err(|_| Error::Render("the frame read-back was dropped".into()))?
            .map_err(|e| Error::Render(format!("reading the frame back: {e}")))?;
        let render = started.elapsed();

        let started = Instant::now();
        let rgba = self.unpad_mapped()?;
        let readback = started.elapsed();
        let pending = PendingFrame {
            frame: Frame {
                width: self.options.width,
                height: self.options.height,
                rgba,
            },
            fxaa: self.options.antialias == Antialias::Fxaa,
            labels: self.labels(t_s),
            plots: self.plots(t_s),
        };
        Ok((
            pending,
            FrameTiming {
                render,
                readback,
                finish: Duration::ZERO,
            },
        ))
    }

    /// Draws the backdrop, where the frame has one: the sky, and each map panel's world.
    fn draw_backdrop(&mut self) -> Result<()> {
        let Some(backdrop) = self.targets.backdrop.take() else {
            return Ok(());
        };
        // The map panels' cameras do not change with time; any frame's upload sets them.
        self.upload(0.0);
        let device = &self.gpu.device;
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let colour = backdrop.colour.create_view(&Default::default());
            let depth = backdrop.depth.create_view(&Default::default());
            let mut pass = scene_pass(&mut encoder, (&colour, None), &depth, PassKind::Backdrop);
            pass.set_pipeline(&self.pipeline.world_pipeline);
            let maps = self
                .panels
                .iter()
                .enumerate()
                .filter(|(_, (kind, _))| *kind == PanelKind::Map);
            for ((i, &(_, [x, y, w, h])), map) in maps.zip(&self.maps) {
                pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
                pass.set_scissor_rect(x, y, w, h);
                pass.set_bind_group(
                    0,
                    &self.pipeline.camera_bind_group,
                    &[(i as u64 * UNIFORM_STRIDE) as u32],
                );
                pass.set_vertex_buffer(0, map.world_buffer.slice(..));
                pass.draw(0..map.world_vertices, 0..1);
            }
        }
        let index = self.gpu.queue.submit([encoder.finish()]);
        self.targets.backdrop = Some(backdrop);
        self.wait(index)
    }

    fn wait(&self, index: wgpu::SubmissionIndex) -> Result<()> {
        self.gpu
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| Error::Render(format!("waiting for the adapter: {e}")))
    }

    /// Poses both robots and writes the cameras for time `t_s`.
    fn upload(&mut self, t_s: f64) {
        self.robot_scratch.clear();
        self.robot_ranges.clear();
        for (run, drawing) in self.comparison.runs.iter().zip(&self.scene.runs) {
            let poses = link_poses_at(run, &drawing.rest_poses, t_s);
            let start = self.robot_scratch.len() as u32;
            pose_robot(&drawing.parts, &poses, &mut self.robot_scratch);
            let end = self.robot_scratch.len() as u32;
            let centre = poses
                .get(run.model.root)
                .map_or(Vector::ZERO, |p| p.translation);
            let radius = self.robot_scratch[start as usize..end as usize]
                .iter()
                .map(|v| Vector::from_array(v.position).distance(centre))
                .fold(0.0, f32::max);
            self.robot_ranges.push((start..end, centre, radius));
        }
        // The chase views' run arrows under the robots and the traces' growing tails.
        let start = self.robot_scratch.len() as u32;
        let mut b = MeshBuilder::default();
        for ((run, drawing), ribbon) in self
            .comparison
            .runs
            .iter()
            .zip(&self.scene.runs)
            .zip(&self.scene.chase_ribbons)
        {
            let pose = run.record.trace.pose_at(t_s);
            let at = [pose.x as f32, pose.y as f32, pose.yaw as f32];
            geometry::arrow(&mut b, at, RUN_ARROW_M, layer::RUN_MARKER, drawing.colour);
            geometry::flag(&mut b, at, drawing.colour);
            ribbon.tail(&run.record.trace, t_s, &mut b.vertices);
            if let Some(belief) = believed_pose(&run.record.trace, t_s) {
                let z = layer::RUN_MARKER + 0.01;
                geometry::outline(&mut b, belief, drawing.footprint, 0.06, z, drawing.colour);
            }
        }
        self.robot_scratch.append(&mut b.vertices);
        self.chase_range = start..self.robot_scratch.len() as u32;
        // Each map panel: arrows of a least size, tails at its line width, end marks.
        self.map_ranges.clear();
        for map in &self.maps {
            let start = self.robot_scratch.len() as u32;
            let mut b = MeshBuilder::default();
            for ((run, drawing), ribbon) in self
                .comparison
                .runs
                .iter()
                .zip(&self.scene.runs)
                .zip(&map.ribbons)
            {
                let trace = &run.record.trace;
                let pose = trace.pose_at(t_s);
                let at = [pose.x as f32, pose.y as f32, pose.yaw as f32];
                let length = RUN_ARROW_M.max(MAP_ROBOT_PX * map.m_per_px);
                let lift = geometry::map_lift(WALL_HEIGHT_M);
                // Marks lie under the traces, so a trace stays one line through them.
                geometry::arrow(&mut b, at, length, lift + 0.014, drawing.colour);
                ribbon.tail(trace, t_s, &mut b.vertices);
                if let Some(belief) = believed_pose(trace, t_s) {
                    let width = (2.0 * map.m_per_px).max(0.06);
                    let size = drawing
                        .footprint
                        .map(|v| v.max(MAP_ROBOT_PX * map.m_per_px * 0.7));
                    let z = lift + 0.02 + 0.004 * MAX_RUNS as f32;
                    geometry::outline(&mut b, belief, size, width, z, drawing.colour);
                }
                if t_s >= trace.duration_s() {
                    let size = (1.2 * RUN_ARROW_M).max(1.2 * MAP_ROBOT_PX * map.m_per_px);
                    let width = (MAP_LINE_PX * map.m_per_px).max(TRACE_WIDTH_M);
                    let z = lift + 0.0125;
                    let dark = geometry::tagged(palette::EDGE, geometry::UNLIT);
                    geometry::cross(&mut b, pose.position(), size, width * 1.8, z, dark);
                    geometry::cross(
                        &mut b,
                        pose.position(),
                        size,
                        width,
                        z + 0.0003,
                        drawing.colour,
                    );
                }
            }
            self.robot_scratch.append(&mut b.vertices);
            self.map_ranges.push(start..self.robot_scratch.len() as u32);
        }
        if !self.robot_scratch.is_empty() {
            self.gpu.queue.write_buffer(
                &self.scene.robot_buffer,
                0,
                bytemuck::cast_slice(&self.robot_scratch),
            );
        }
        let mut uniforms = vec![0u8; UNIFORM_STRIDE as usize * self.panels.len().max(1)];
        self.view_projs.clear();
        let mut maps = self.maps.iter();
        for (i, &(kind, [_, _, w, h])) in self.panels.iter().enumerate() {
            let aspect = w as f32 / h as f32;
            let cell = grid_spacing_m(self.comparison.plan.cell_size_m);
            let [ox, oy] = self.comparison.plan.grid.origin_m().map(|v| v as f32);
            let (view_proj, ambient, grid) = match kind {
                PanelKind::Chase(run) => (
                    self.scene.runs[run].chase.view_proj(t_s, aspect),
                    0.45,
                    [cell, 0.03, 0.9, 0.0],
                ),
                PanelKind::Map => match maps.next() {
                    Some(map) => (map.view_proj, 0.75, [cell, 0.03, map.grid_darkness, 0.0]),
                    None => (Mat4::IDENTITY, 0.75, [cell, 0.03, 1.0, 0.0]),
                },
                PanelKind::Plot(_) => (Mat4::IDENTITY, 1.0, [cell, 0.0, 1.0, 0.0]),
            };
            self.view_projs.push(view_proj);
            let light = Vector::new(0.35, 0.25, 1.0).normalize();
            let uniform = CameraUniform {
                view_proj: view_proj.to_cols_array_2d(),
                light: [light.x, light.y, light.z, ambient],
                grid,
                grid_origin: [ox, oy, 0.0, 0.0],
            };
            let offset = i * UNIFORM_STRIDE as usize;
            uniforms[offset..offset + std::mem::size_of::<CameraUniform>()]
                .copy_from_slice(bytemuck::bytes_of(&uniform));
        }
        self.gpu
            .queue
            .write_buffer(&self.pipeline.camera_buffer, 0, &uniforms);
    }

    /// Records the copy of the finished frame into the read-back buffer.
    fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        let (width, height) = (self.options.width, self.options.height);
        encoder.copy_texture_to_buffer(
            self.targets.resolve_texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.targets.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.targets.padded_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// The mapped read-back buffer without its row padding; unmaps it.
    fn unpad_mapped(&self) -> Result<Vec<u8>> {
        let width = self.options.width;
        let mut rgba = Vec::with_capacity((width * self.options.height * 4) as usize);
        {
            let mapped = self
                .targets
                .readback
                .slice(..)
                .get_mapped_range()
                .map_err(|e| Error::Render(format!("reading the frame back: {e}")))?;
            for row in mapped.chunks_exact(self.targets.padded_row as usize) {
                rgba.extend_from_slice(&row[..(width * 4) as usize]);
            }
        }
        self.targets.readback.unmap();
        Ok(rgba)
    }

    /// What each panel's label says at `t_s`, and where it goes.
    fn labels(&self, t_s: f64) -> Vec<PanelLabel> {
        let clock = format!("t = {:5.1} s", t_s.min(self.comparison.duration_s()));
        let white = [240, 240, 240];
        let font = text::font();
        let mut maps = self.maps.iter();
        let mut labels = Vec::new();
        for &(kind, [x, y, w, h]) in &self.panels {
            let size = (h.min(w) as f32 * 0.042).clamp(7.0, 28.0);
            let margin = (size * 0.5).round();
            let (lines, corner) = match kind {
                PanelKind::Chase(run) => {
                    let record = &self.comparison.runs[run].record;
                    let sample = record.trace.sample_at(t_s);
                    let mut lines = vec![
                        (run_title(record), brighten(record.colour)),
                        (clock.clone(), white),
                        (
                            format!(
                                "wall contact: {:.1} s ({} steps)",
                                sample.contact_s, sample.contact_steps
                            ),
                            white,
                        ),
                    ];
                    if t_s >= record.trace.duration_s() {
                        lines.push((run_outcome(record), white));
                    }
                    (lines, [x as f32 + margin, y as f32 + margin])
                }
                PanelKind::Map => {
                    let lines = vec![("map".to_string(), white), (clock.clone(), white)];
                    let (lw, lh) = text::Canvas::label_size(&font, &lines, size);
                    let corner = match maps.next() {
                        Some(map) => {
                            let avoid = [
                                self.comparison.plan.waypoints[0],
                                self.comparison.plan.goal(),
                            ];
                            label_corner(&map.view_proj, [x, y, w, h], (lw, lh), margin, &avoid)
                        }
                        None => [x as f32 + margin, y as f32 + margin],
                    };
                    (lines, corner)
                }
                PanelKind::Plot(_) => continue,
            };
            labels.push(PanelLabel {
                lines,
                x: corner[0],
                y: corner[1],
                size_px: size,
            });
        }
        labels
    }

    /// The plot panels' pictures at `t_s`: (x, y, w, h) and RGB pixels.
    fn plots(&self, t_s: f64) -> Vec<([u32; 4], Vec<u8>)> {
        let Some(data) = &self.plot else {
            return Vec::new();
        };
        self.panels
            .iter()
            .filter_map(|&(kind, rect)| match kind {
                PanelKind::Plot(plot) => Some((rect, data.draw(rect[2], rect[3], t_s, plot))),
                _ => None,
            })
            .collect()
    }
}

/// The top-left corner for a `size` label in the map panel `rect`: the first of the panel's
/// corners (top left, top right, bottom left, bottom right) whose label box covers none of the
/// `avoid` points (start and goal), else the top left.
fn label_corner(
    view_proj: &Mat4,
    [x, y, w, h]: [u32; 4],
    (lw, lh): (f32, f32),
    margin: f32,
    avoid: &[Point],
) -> [f32; 2] {
    let (x, y, w, h) = (x as f32, y as f32, w as f32, h as f32);
    let corners = [
        [x + margin, y + margin],
        [x + w - margin - lw, y + margin],
        [x + margin, y + h - margin - lh],
        [x + w - margin - lw, y + h - margin - lh],
    ];
    // Each point to avoid, in pixels, with room for its marker.
    let pad = geometry::MAP_MARKER_PX;
    let points: Vec<[f32; 2]> = avoid
        .iter()
        .map(|p| {
            let clip = view_proj.project_point3(Vector::new(p[0] as f32, p[1] as f32, 0.0));
            [x + (clip.x + 1.0) / 2.0 * w, y + (1.0 - clip.y) / 2.0 * h]
        })
        .collect();
    corners
        .into_iter()
        .find(|&[cx, cy]| {
            points.iter().all(|&[px, py]| {
                px < cx - pad || px > cx + lw + pad || py < cy - pad || py > cy + lh + pad
            })
        })
        .unwrap_or(corners[0])
}

/// Where a run's controller believed the robot was at `t_s` (x, y, yaw), where it was given an
/// estimate rather than the truth.
fn believed_pose(trace: &Trace, t_s: f64) -> Option<[f32; 3]> {
    let estimate = trace.sample_at(t_s).estimate?;
    Some([estimate.x as f32, estimate.y as f32, estimate.yaw as f32])
}

/// How a finished run ended, for its panel.
fn run_outcome(record: &Record) -> String {
    let m = &record.trace.metrics;
    if m.reached {
        format!("reached in {:.1} s", m.time_s)
    } else {
        format!("stopped {:.1} m from the goal", m.goal_error_m)
    }
}

/// A chase panel's title: the run's label, and the follower that drove it unless the label
/// already says so (open-loop runs have none).
fn run_title(record: &Record) -> String {
    let label = &record.spec.label;
    let follower = record.trace.controller.replace('_', " ");
    if record.spec.mode == Mode::Open || label.replace('_', " ").contains(&follower) {
        label.clone()
    } else {
        format!("{label} · {follower}")
    }
}

/// One panel's label: lines of coloured text at a place and size.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelLabel {
    /// The lines, each with its colour.
    pub lines: Vec<(String, [u8; 3])>,
    /// Left edge (pixels).
    pub x: f32,
    /// Top edge (pixels).
    pub y: f32,
    /// Text height (pixels).
    pub size_px: f32,
}

/// A frame read back from the adapter that still needs its CPU steps: FXAA, then the labels.
#[derive(Debug, Clone)]
pub struct PendingFrame {
    frame: Frame,
    fxaa: bool,
    labels: Vec<PanelLabel>,
    /// Plot panels drawn on the CPU: (x, y, w, h) and their RGB pixels.
    plots: Vec<([u32; 4], Vec<u8>)>,
}

impl PendingFrame {
    /// Smooths edges (when FXAA was asked for) and draws the labels.
    pub fn finish(mut self) -> Frame {
        let Frame { width, height, .. } = self.frame;
        if self.fxaa {
            fxaa::fxaa(&mut self.frame.rgba, width, height);
        }
        for ([x, y, w, h], rgb) in &self.plots {
            for row in 0..*h {
                let from = (row * w * 3) as usize;
                let to = (((y + row) * width + x) * 4) as usize;
                let pixels = self.frame.rgba[to..to + (*w * 4) as usize].chunks_exact_mut(4);
                for (pixel, src) in pixels.zip(rgb[from..from + (*w * 3) as usize].chunks_exact(3))
                {
                    pixel[..3].copy_from_slice(src);
                }
            }
        }
        let font = text::font();
        let mut canvas = text::Canvas {
            pixels: &mut self.frame.rgba,
            width,
            height,
        };
        for label in &self.labels {
            canvas.label(&font, &label.lines, label.x, label.y, label.size_px);
        }
        self.frame
    }
}

/// How a scene pass starts and what it keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PassKind {
    /// A frame drawn from scratch: cleared to the sky and the far plane.
    Cleared,
    /// A frame going on from the backdrop copied into it.
    OnBackdrop,
    /// The backdrop itself: cleared, and its depth kept.
    Backdrop,
}

/// The scene's render pass on `colour` (and its resolve target) and `depth`.
fn scene_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    (view, resolve_target): (&wgpu::TextureView, Option<&wgpu::TextureView>),
    depth: &wgpu::TextureView,
    kind: PassKind,
) -> wgpu::RenderPass<'e> {
    let sky = geometry::linear(palette::SKY);
    let (colour_load, depth_load) = if kind != PassKind::OnBackdrop {
        let sky = wgpu::Color {
            r: f64::from(sky[0]),
            g: f64::from(sky[1]),
            b: f64::from(sky[2]),
            a: 1.0,
        };
        (wgpu::LoadOp::Clear(sky), wgpu::LoadOp::Clear(1.0))
    } else {
        (wgpu::LoadOp::Load, wgpu::LoadOp::Load)
    };
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(if kind == PassKind::Backdrop {
            "backdrop"
        } else {
            "frame"
        }),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target,
            ops: wgpu::Operations {
                load: colour_load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: depth_load,
                // The backdrop's depth is kept; a frame's is not needed after its pass.
                store: if kind == PassKind::Backdrop {
                    wgpu::StoreOp::Store
                } else {
                    wgpu::StoreOp::Discard
                },
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Whether a sphere can show in the view of `view_proj` (planes taken from the matrix rows).
fn sphere_visible(view_proj: &Mat4, centre: Vector, radius: f32) -> bool {
    let m = view_proj.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    // Left, right, bottom, top, near (z ≥ 0), far.
    let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2];
    let p = centre.extend(1.0);
    planes.iter().all(|plane| {
        let length = plane.truncate().length().max(1e-12);
        plane.dot(p) / length >= -radius
    })
}

/// A trace colour made readable on a dark label box.
fn brighten(rgb: [u8; 3]) -> [u8; 3] {
    rgb.map(|c| (u16::from(c) + (255 - u16::from(c)) * 2 / 5) as u8)
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    view_proj: [[f32; 4]; 4],
    light: [f32; 4],
    grid: [f32; 4],
    /// xy: where the ground grid's lines cross (the map's lower-left corner, m).
    grid_origin: [f32; 4],
}

/// The ground grid's spacing (m): the cell, or on a fine map the whole number of cells nearest
/// above a metre, so that the grid stays a grid of cells without turning the ground grey.
fn grid_spacing_m(cell_size_m: f64) -> f32 {
    if cell_size_m >= 0.5 {
        cell_size_m as f32
    } else {
        (cell_size_m * (1.0 / cell_size_m).ceil()) as f32
    }
}

fn vertex_buffer(device: &wgpu::Device, label: &str, vertices: &[Vertex]) -> wgpu::Buffer {
    let placeholder = [Vertex {
        position: [0.0; 3],
        normal: [0.0; 3],
        colour: [0.0; 4],
    }; 3];
    let contents: &[Vertex] = if vertices.is_empty() {
        &placeholder
    } else {
        vertices
    };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: wgpu::BufferUsages::VERTEX,
    })
}

/// The triangles in reverse order, each one's corners as they were: a world is drawn so,
/// front to back, with [`ScenePipeline::world_pipeline`].
fn reverse_triangles(vertices: &mut [Vertex]) {
    vertices.reverse();
    for triangle in vertices.chunks_exact_mut(3) {
        triangle.reverse();
    }
}

/// A run's trace ribbon as far as it has grown by `t_s`.
fn draw_ribbon(pass: &mut wgpu::RenderPass<'_>, ribbon: &TraceRibbon, t_s: f64) {
    let pieces = ribbon.piece_end_s.partition_point(|&end| end <= t_s) as u32;
    if pieces > 0 {
        pass.set_vertex_buffer(0, ribbon.buffer.slice(..));
        pass.draw(0..pieces * 6, 0..1);
    }
}

/// The `index`-th run's trace on the ground, simplified to the points that matter; each run at
/// its own height so overlapping traces do not fight.
fn trace_ribbon(
    device: &wgpu::Device,
    trace: &Trace,
    colour: [u8; 3],
    z: f32,
    width_m: f32,
) -> TraceRibbon {
    let points: Vec<Point> = trace.samples.iter().map(|s| s.pose.position()).collect();
    // Each stretch between a logged run's gaps on its own, so both ends of a gap are kept.
    let kept: Vec<usize> = trace
        .stretches()
        .into_iter()
        .flat_map(|stretch| {
            let start = stretch.start;
            simplify(&points[stretch], TRACE_TOLERANCE_M)
                .into_iter()
                .map(move |i| i + start)
        })
        .collect();
    let mut builder = geometry::MeshBuilder::default();
    let mut piece_end_s = Vec::new();
    let mut piece_start = Vec::new();
    let colour = geometry::tagged(colour, geometry::UNLIT);
    for pair in kept.windows(2) {
        if trace.breaks.binary_search(&pair[1]).is_ok() {
            // A gap: no ribbon across it.
            continue;
        }
        let before = builder.vertices.len();
        builder.ribbon_piece(points[pair[0]], points[pair[1]], width_m, z, colour);
        if builder.vertices.len() > before {
            piece_end_s.push(trace.samples[pair[1]].t_s);
            piece_start.push(pair[0]);
        }
    }
    TraceRibbon {
        buffer: vertex_buffer(device, "trace", &builder.vertices),
        piece_end_s,
        kept: kept
            .iter()
            .map(|&i| (trace.samples[i].t_s, points[i]))
            .collect(),
        colour,
        z,
        width_m,
    }
}

fn trace_height(index: usize) -> f32 {
    layer::TRACE + 0.004 * index as f32
}

/// Douglas–Peucker: indices of the points that keep the polyline within `tolerance` (the first
/// and last always kept).
fn simplify(points: &[Point], tolerance: f64) -> Vec<usize> {
    if points.len() < 3 {
        return (0..points.len()).collect();
    }
    let mut keep = vec![false; points.len()];
    keep[0] = true;
    keep[points.len() - 1] = true;
    let mut stack = vec![(0, points.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (mut worst, mut worst_distance) = (a, 0.0);
        for i in a + 1..b {
            let d = distance_to_polyline(points[i], &[points[a], points[b]]);
            if d > worst_distance {
                (worst, worst_distance) = (i, d);
            }
        }
        if worst_distance > tolerance {
            keep[worst] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
    (0..points.len()).filter(|&i| keep[i]).collect()
}

/// Each link's world pose at `t_s`: interpolated from the trace's link poses, or, for robots
/// simulated without links (the ideal robot), the model at rest on the trace's planar pose.
fn link_poses_at(run: &ComparedRun, rest_poses: &[Pose], t_s: f64) -> Vec<Pose> {
    let trace = &run.record.trace;
    let samples = &trace.samples;
    let i = samples.partition_point(|s| s.t_s <= t_s);
    let a = &samples[i.saturating_sub(1)];
    if a.links.is_empty() {
        let p = trace.pose_at(t_s);
        let base = Pose::from_parts(
            Vector::new(p.x as f32, p.y as f32, 0.0),
            Rotation::from_rotation_z(p.yaw as f32),
        );
        return rest_poses.iter().map(|rest| base * *rest).collect();
    }
    let to_pose = |l: &LinkPose| {
        Pose::from_parts(
            Vector::from_array(l.translation),
            Rotation::from_array(l.rotation),
        )
    };
    match samples.get(i) {
        Some(b) if i > 0 && b.links.len() == a.links.len() => {
            let f = ((t_s - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0) as f32;
            a.links
                .iter()
                .zip(&b.links)
                .map(|(la, lb)| {
                    let (pa, pb) = (to_pose(la), to_pose(lb));
                    Pose::from_parts(
                        pa.translation.lerp(pb.translation, f),
                        pa.rotation.slerp(pb.rotation, f),
                    )
                })
                .collect()
        }
        _ => a.links.iter().map(to_pose).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::camera::top_down;
    use super::*;

    #[test]
    fn simplify_keeps_corners_and_drops_straight_runs() {
        let points: Vec<Point> = (0..=10)
            .map(|i| [i as f64, 0.0])
            .chain((1..=10).map(|i| [10.0, i as f64]))
            .collect();
        assert_eq!(simplify(&points, 0.01), vec![0, 10, 20]);
        assert_eq!(simplify(&points[..2], 0.01), vec![0, 1]);
    }

    #[test]
    fn culling_keeps_what_the_camera_sees() {
        let m = top_down([0.0, 0.0], [30.0, 30.0], 1.0);
        assert!(sphere_visible(&m, Vector::new(15.0, 15.0, 0.0), 0.5));
        assert!(
            sphere_visible(&m, Vector::new(30.3, 15.0, 0.0), 0.5),
            "overlapping the edge"
        );
        assert!(!sphere_visible(&m, Vector::new(40.0, 15.0, 0.0), 0.5));
    }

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
    fn the_map_label_moves_off_the_start_and_goal() {
        let view = top_down([0.0, 0.0], [30.0, 30.0], 1.0);
        // Start at the top left (near (0, 30)), goal at the bottom right: the label goes top
        // right.
        let corner = label_corner(
            &view,
            [0, 0, 300, 300],
            (60.0, 30.0),
            5.0,
            &[[1.0, 29.0], [29.0, 1.0]],
        );
        assert_eq!(corner, [235.0, 5.0]);
        // Nothing in the way: top left.
        let corner = label_corner(&view, [0, 0, 300, 300], (60.0, 30.0), 5.0, &[[15.0, 15.0]]);
        assert_eq!(corner, [5.0, 5.0]);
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
