//! [`ComparisonRenderer`]: opens the GPU on a [`Comparison`], then renders the frame at any sim
//! time: uploads the time's poses and ribbons, encodes the passes, reads the frame back; the
//! [`PendingFrame`] is finished (FXAA, labels, plots) on the CPU.

use std::time::{Duration, Instant};

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::Vector;

use crate::error::{Error, Result};

use super::geometry::{self, MAP_LINE_PX, MeshBuilder, Vertex, layer, palette, pose_robot};
use super::labels::believed_pose;
use super::localisation;
use super::pipeline::{
    CameraUniform, FrameTargets, PassKind, SHADOW_SLOTS, ScenePipeline, UNIFORM_STRIDE,
    draw_ribbon, scene_pass, sphere_visible,
};
use super::scene::{
    MapDrawing, SceneDrawing, grid_spacing_m, link_poses_at, robot_buffer, trace_height,
};
use super::shadow::{Shadows, towards_sun};
use super::stroke::Pen;
use super::*;

/// The chase views' ambient share of the light.
const CHASE_AMBIENT: f32 = 0.45;

/// How wide MPPI's sampled trajectories are drawn in the chase views (m); the optimal one, 3×.
const SAMPLE_WIDTH_M: f32 = 0.03;

/// Where the per-frame vertices of one draw went in the robot buffer.
pub(super) type Range = std::ops::Range<u32>;

/// A run's robot posed for the frame: where its vertices went in the robot buffer (its closed
/// solids, drawn without back faces, then the rest) and its bounding sphere.
pub(super) struct PosedRobot {
    pub(super) solid: Range,
    pub(super) open: Range,
    pub(super) centre: Vector,
    /// m
    pub(super) radius: f32,
}

impl PosedRobot {
    /// Its draws: each range with whether its back faces may be skipped.
    pub(super) fn draws(&self) -> impl Iterator<Item = (Range, bool)> {
        [(self.solid.clone(), true), (self.open.clone(), false)]
            .into_iter()
            .filter(|(range, _)| !range.is_empty())
    }
}

/// Renders frames of one comparison.
pub struct ComparisonRenderer<'a> {
    pub(super) gpu: Gpu,
    pub(super) comparison: &'a Comparison,
    pub(super) options: RenderOptions,
    pub(super) samples: u32,
    pub(super) pipeline: ScenePipeline,
    pub(super) targets: FrameTargets,
    pub(super) scene: SceneDrawing,
    /// The sun's shadows, where they are on ([`RenderOptions::shadows`]).
    pub(super) shadows: Option<Shadows>,
    /// One per map panel, in panel order.
    pub(super) maps: Vec<MapDrawing>,
    pub(super) plot: Option<plot::PlotData>,
    pub(super) robot_scratch: Vec<Vertex>,
    /// Per run: its robot as posed for the frame.
    pub(super) robots: Vec<PosedRobot>,
    /// The chase views' run flags, trace tails and beliefs' outlines.
    pub(super) chase_range: Range,
    /// The robots' shade patches of this frame (where there are shadows).
    pub(super) shade_range: Range,
    /// Per map panel: its robots, tails and end marks.
    pub(super) map_ranges: Vec<Range>,
    /// MPPI's trajectories of the frame's tick in the chase views, and per map panel.
    pub(super) chase_samples: Range,
    pub(super) map_samples: Vec<Range>,
    /// Per panel: its view-projection matrix for the current frame.
    pub(super) view_projs: Vec<Mat4>,
    pub(super) panels: Vec<(PanelKind, [u32; 4])>,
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
        let scale = options.scale.unwrap_or_else(|| comparison.robot_scale());
        let maps: Vec<MapDrawing> = panels
            .iter()
            .filter(|(kind, _)| *kind == PanelKind::Map)
            .map(|&(_, [_, _, w, h])| MapDrawing::new(&gpu.device, comparison, [w, h], scale))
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
        // through a colour framebuffer, so it cannot copy a depth texture: there the colour is
        // copied and the maps' world drawn again to depth alone (the same bytes; GL llvmpipe,
        // nav2_bringup's sandbox: 14.1–15.0 against 15.2 ms a frame drawing it in full).
        let map_area: u64 = panels
            .iter()
            .filter(|(kind, _)| *kind == PanelKind::Map)
            .map(|&(_, [_, _, w, h])| u64::from(w) * u64::from(h))
            .sum();
        let frame_area = u64::from(options.width) * u64::from(options.height);
        let backdrop =
            options.backdrop && samples == 1 && map_area * BACKDROP_MIN_SHARE >= frame_area;
        let targets = FrameTargets::new(
            &gpu.device,
            options.width,
            options.height,
            samples,
            backdrop,
        );
        let scene = SceneDrawing::new(&gpu.device, comparison, options.chase, maps.len(), scale);
        for warning in &scene.warnings {
            eprintln!("warning: {warning}");
        }
        let shadows = options.shadows.then(|| {
            Shadows::new(
                &gpu.device,
                &pipeline,
                &comparison.plan,
                (comparison.world_box(WALL_HEIGHT_M), WALL_HEIGHT_M),
                comparison.robots_box(),
                trace_height(comparison.runs.len()),
            )
        });
        let mut renderer = ComparisonRenderer {
            shadows,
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
            robots: Vec::new(),
            chase_range: 0..0,
            chase_samples: 0..0,
            map_samples: Vec::new(),
            shade_range: 0..0,
            map_ranges: Vec::new(),
            view_projs: Vec::new(),
            options,
        };
        renderer.cast_walls()?;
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
        if let Some(shadows) = &self.shadows {
            shadows.cast_robots(
                &mut encoder,
                &self.pipeline,
                self.panels.len() + 1,
                (
                    &self.scene.robot_buffer,
                    self.robots.iter().flat_map(PosedRobot::draws),
                ),
            );
        }
        let backdrop = self.targets.backdrop.as_ref();
        // GL copies textures through a colour framebuffer: there the depth is not copied, and
        // the map panels' world is drawn again to depth alone.
        let copies_depth = self.gpu.info.backend != wgpu::Backend::Gl;
        if let Some(backdrop) = backdrop {
            let size = backdrop.colour.size();
            let mut copy = |from: &wgpu::Texture, to: &wgpu::Texture| {
                encoder.copy_texture_to_texture(from.as_image_copy(), to.as_image_copy(), size)
            };
            copy(&backdrop.colour, &self.targets.resolve_texture);
            if copies_depth {
                copy(&backdrop.depth, &self.targets.depth_texture);
            }
        }
        {
            let (view, resolve_target) = match &self.targets.msaa_view {
                Some(msaa) => (msaa, Some(&self.targets.resolve_view)),
                None => (&self.targets.resolve_view, None),
            };
            let kind = match (backdrop, copies_depth) {
                (Some(_), true) => PassKind::OnBackdrop,
                (Some(_), false) => PassKind::OnBackdropColour,
                (None, _) => PassKind::Cleared,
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
                let (ribbons, moving) = match kind {
                    PanelKind::Map => {
                        let range = self.map_ranges[map_index].clone();
                        map_index += 1;
                        (&self.maps[map_index - 1].ribbons, range)
                    }
                    _ => (&self.scene.chase_ribbons, self.chase_range.clone()),
                };
                if kind == PanelKind::Map {
                    // A map panel's world is in the backdrop, where there is one (its depth
                    // too, where the adapter copies it).
                    if backdrop.is_none() || !copies_depth {
                        let map = &self.maps[map_index - 1];
                        pass.set_pipeline(match backdrop {
                            Some(_) => &self.pipeline.world_depth_pipeline,
                            None => &self.pipeline.world_pipeline,
                        });
                        pass.set_vertex_buffer(0, map.world_buffer.slice(..));
                        pass.draw(0..map.world_vertices, 0..1);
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
                    // Front to back. First the robots' meshes, nearest the camera: what they
                    // hide is then not shaded, and as they are drawn passing where as near as
                    // what is there and all after them only where strictly nearer, they still
                    // win a tie, as drawn last would.
                    pass.set_vertex_buffer(0, self.scene.robot_buffer.slice(..));
                    for robot in &self.robots {
                        if sphere_visible(&self.view_projs[i], robot.centre, robot.radius) {
                            for (range, solid) in robot.draws() {
                                pass.set_pipeline(if solid {
                                    &self.pipeline.solid_pipeline
                                } else {
                                    &self.pipeline.pipeline
                                });
                                pass.draw(range, 0..1);
                            }
                        }
                    }
                    // The traces, last run first, then the world (its buffer is in reverse
                    // order), each passing only where strictly nearer.
                    pass.set_pipeline(&self.pipeline.reversed_pipeline);
                    for ribbon in ribbons.iter().rev() {
                        draw_ribbon(&mut pass, ribbon, t_s);
                    }
                    // The tiles the camera can see, then the ground.
                    pass.set_pipeline(&self.pipeline.tiles_pipeline);
                    pass.set_vertex_buffer(0, self.scene.world_buffer.slice(..));
                    for (range, centre, radius) in &self.scene.world_tiles {
                        if sphere_visible(&self.view_projs[i], *centre, *radius) {
                            pass.draw(range.clone(), 0..1);
                        }
                    }
                    pass.set_pipeline(&self.pipeline.world_pipeline);
                    pass.draw(self.scene.ground_range.clone(), 0..1);
                }
                // Then what moves: flags, tails, beliefs (and a map's robots, flat, above all).
                pass.set_vertex_buffer(0, self.scene.robot_buffer.slice(..));
                pass.set_pipeline(&self.pipeline.pipeline);
                if !moving.is_empty() {
                    pass.draw(moving, 0..1);
                }
                // MPPI's samples, blended over what is drawn.
                let samples = if kind == PanelKind::Map {
                    self.map_samples[map_index - 1].clone()
                } else {
                    self.chase_samples.clone()
                };
                if !samples.is_empty() {
                    pass.set_pipeline(&self.pipeline.translucent_pipeline);
                    pass.draw(samples, 0..1);
                    pass.set_pipeline(&self.pipeline.pipeline);
                }
                // Last, the shadows on the ground of a chase view: over what is drawn there.
                if let (Some(shadows), PanelKind::Chase(_)) = (&self.shadows, kind) {
                    pass.set_pipeline(&self.pipeline.shade_pipeline);
                    pass.set_bind_group(1, &shadows.bind_group, &[]);
                    let (walls, vertices) = &shadows.wall_patches;
                    if *vertices > 0 {
                        pass.set_vertex_buffer(0, walls.slice(..));
                        pass.draw(0..*vertices, 0..1);
                    }
                    if !self.shade_range.is_empty() {
                        pass.set_vertex_buffer(0, self.scene.robot_buffer.slice(..));
                        pass.draw(self.shade_range.clone(), 0..1);
                    }
                    pass.set_pipeline(&self.pipeline.pipeline);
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
        self.gpu.wait(index)?;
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
        self.gpu.wait(index)
    }

    /// Draws the walls' shadow map, where there are shadows: once, as walls do not move.
    fn cast_walls(&mut self) -> Result<()> {
        if self.shadows.is_some() {
            // Any frame's upload sets the walls' light, which does not change with time.
            self.upload(0.0);
        }
        let Some(shadows) = &self.shadows else {
            return Ok(());
        };
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        shadows.cast_walls(&mut encoder, &self.pipeline, self.panels.len());
        let index = self.gpu.queue.submit([encoder.finish()]);
        self.gpu.wait(index)
    }

    /// Every MPPI run's trajectories of its last tick at or before `t_s`, and every AMCL run's
    /// scan returns and particles (squares as wide as two of `pens[0]`), appended to the
    /// frame's moving vertices: their range.
    fn samples_at(&mut self, t_s: f64, pens: [&Pen; 2], z: f32) -> Range {
        let start = self.robot_scratch.len() as u32;
        let mut b = MeshBuilder::default();
        for (run, drawing) in self.comparison.runs.iter().zip(&self.scene.runs) {
            let predictions = &run.record.trace.predictions;
            let shown = predictions.partition_point(|p| p.t_s <= t_s);
            if let Some(prediction) = shown.checked_sub(1).map(|i| &predictions[i]) {
                geometry::mppi_samples(&mut b, &prediction.samples, pens, z, drawing.colour);
            }
            let run = (&run.record, drawing.scanner.as_ref());
            localisation::dots(&mut b, run, t_s, 2.0 * pens[0].width(), z, drawing.colour);
        }
        self.robot_scratch.append(&mut b.vertices);
        start..self.robot_scratch.len() as u32
    }

    fn upload(&mut self, t_s: f64) {
        self.robot_scratch.clear();
        self.robots.clear();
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
            let split = start + drawing.solid_vertices;
            self.robots.push(PosedRobot {
                solid: start..split,
                open: split..end,
                centre,
                radius,
            });
        }
        // The chase views' flags over the robots and the traces' growing tails: nothing of a
        // run's colour reaches out from under a robot wider than its trace.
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
            geometry::flag(&mut b, at, drawing.colour, self.scene.scale);
            ribbon.tail(&run.record.trace, t_s, &mut b.vertices);
            if let Some(belief) = believed_pose(&run.record.trace, t_s) {
                let z = layer::RUN_MARKER + 0.01;
                let width = 0.06 * self.scene.scale;
                geometry::outline(&mut b, belief, drawing.footprint, width, z, drawing.colour);
            }
        }
        self.robot_scratch.append(&mut b.vertices);
        self.chase_range = start..self.robot_scratch.len() as u32;
        // MPPI's trajectories of the tick, thin and translucent above every trace.
        let pens = [
            Pen::new(
                SAMPLE_WIDTH_M * self.scene.scale,
                geometry::STROKE_TOLERANCE_M,
            ),
            Pen::new(
                2.5 * SAMPLE_WIDTH_M * self.scene.scale,
                geometry::STROKE_TOLERANCE_M,
            ),
        ];
        let z = trace_height(MAX_RUNS);
        self.chase_samples = self.samples_at(t_s, [&pens[0], &pens[1]], z);
        // The robots' shadow map fitted to where they are, and their shade patches.
        let start = self.robot_scratch.len() as u32;
        if let Some(shadows) = &mut self.shadows {
            let spheres: Vec<(Vector, f32)> =
                self.robots.iter().map(|r| (r.centre, r.radius)).collect();
            shadows.fit_robots(&spheres);
            shadows.write_uniform(&self.gpu.queue, CHASE_AMBIENT);
            shadows.robot_patches(&spheres, &mut self.robot_scratch);
        }
        self.shade_range = start..self.robot_scratch.len() as u32;
        // Each map panel: the robots above everything (true scale, at least `MAP_ROBOT_PX`
        // long), tails at its line width, end marks.
        self.map_ranges.clear();
        self.map_samples.clear();
        for map in &self.maps {
            let start = self.robot_scratch.len() as u32;
            let mut b = MeshBuilder::default();
            for (i, ((run, drawing), ribbon)) in self
                .comparison
                .runs
                .iter()
                .zip(&self.scene.runs)
                .zip(&map.ribbons)
                .enumerate()
            {
                let trace = &run.record.trace;
                let pose = trace.pose_at(t_s);
                let at = [pose.x as f32, pose.y as f32, pose.yaw as f32];
                let lift = geometry::map_lift(WALL_HEIGHT_M);
                let scale = (MAP_ROBOT_PX * map.m_per_px / drawing.footprint[0]).max(1.0);
                let ring_width = (2.0 * map.m_per_px).max(0.05);
                let z = lift + 0.03 + 0.004 * MAX_RUNS as f32 + 0.004 * i as f32;
                geometry::map_robot(
                    &mut b,
                    at,
                    drawing.footprint.map(|v| v * scale),
                    ring_width,
                    i,
                    z,
                    drawing.colour,
                );
                ribbon.tail(trace, t_s, &mut b.vertices);
                if let Some(belief) = believed_pose(trace, t_s) {
                    let width = (2.0 * map.m_per_px).max(0.06 * self.scene.scale);
                    let size = drawing
                        .footprint
                        .map(|v| v.max(MAP_ROBOT_PX * map.m_per_px * 0.7));
                    let z = lift + 0.02 + 0.004 * MAX_RUNS as f32;
                    geometry::outline(&mut b, belief, size, width, z, drawing.colour);
                }
                if t_s >= trace.duration_s() {
                    let size = (1.2 * RUN_MARK_M * self.scene.scale)
                        .max(1.2 * MAP_ROBOT_PX * map.m_per_px);
                    let width = (MAP_LINE_PX * map.m_per_px).max(TRACE_WIDTH_M * self.scene.scale);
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
        // The maps' MPPI samples, after all else of theirs, 1.5 px thin (the optimal one 3 px).
        let z = geometry::map_lift(WALL_HEIGHT_M) + trace_height(MAX_RUNS);
        for i in 0..self.maps.len() {
            let m_per_px = self.maps[i].m_per_px;
            let pens = [1.5, 3.0].map(|px| geometry::map_pen(px * m_per_px, m_per_px));
            let range = self.samples_at(t_s, [&pens[0], &pens[1]], z);
            self.map_samples.push(range);
        }
        let needed = std::mem::size_of_val(self.robot_scratch.as_slice()) as u64;
        if needed > self.scene.robot_buffer.size() {
            let vertices = self.robot_scratch.len().next_power_of_two();
            self.scene.robot_buffer = robot_buffer(&self.gpu.device, vertices);
        }
        if !self.robot_scratch.is_empty() {
            self.gpu.queue.write_buffer(
                &self.scene.robot_buffer,
                0,
                bytemuck::cast_slice(&self.robot_scratch),
            );
        }
        let slots = self.panels.len() + SHADOW_SLOTS;
        let mut uniforms = vec![0u8; UNIFORM_STRIDE as usize * slots];
        self.view_projs.clear();
        let mut maps = self.maps.iter();
        let sun = towards_sun();
        let cell = grid_spacing_m(self.comparison.plan.cell_size_m);
        let [ox, oy] = self.comparison.plan.grid.origin_m().map(|v| v as f32);
        let mut write = |slot: usize, view_proj: Mat4, ambient: f32, grid, eye: Vector| {
            let uniform = CameraUniform {
                view_proj: view_proj.to_cols_array_2d(),
                light: [sun.x, sun.y, sun.z, ambient],
                grid,
                grid_origin: [ox, oy, 0.0, 0.0],
                eye: [eye.x, eye.y, eye.z, 1.0],
            };
            let offset = slot * UNIFORM_STRIDE as usize;
            uniforms[offset..offset + std::mem::size_of::<CameraUniform>()]
                .copy_from_slice(bytemuck::bytes_of(&uniform));
        };
        for (i, &(kind, [_, _, w, h])) in self.panels.iter().enumerate() {
            let aspect = w as f32 / h as f32;
            let (view_proj, ambient, grid, eye) = match kind {
                PanelKind::Chase(run) => {
                    let chase = &self.scene.runs[run].chase;
                    (
                        chase.view_proj(t_s, aspect),
                        CHASE_AMBIENT,
                        [cell, 0.03, 0.9, 0.0],
                        chase.eye(t_s),
                    )
                }
                PanelKind::Map => match maps.next() {
                    Some(map) => (
                        map.view_proj,
                        0.75,
                        [cell, 0.03, map.grid_darkness, 0.0],
                        Vector::Z,
                    ),
                    None => (Mat4::IDENTITY, 0.75, [cell, 0.03, 1.0, 0.0], Vector::Z),
                },
                PanelKind::Plot(_) => (Mat4::IDENTITY, 1.0, [cell, 0.0, 1.0, 0.0], Vector::Z),
            };
            self.view_projs.push(view_proj);
            write(i, view_proj, ambient, grid, eye);
        }
        if let Some(shadows) = &self.shadows {
            let panels = self.panels.len();
            write(panels, shadows.walls_light(), 1.0, [0.0; 4], Vector::Z);
            write(panels + 1, shadows.robots_light(), 1.0, [0.0; 4], Vector::Z);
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
