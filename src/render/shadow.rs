//! Shadows of the sun on the ground of the chase views. One directional light and two shadow
//! maps seen from it: the walls', drawn once, and the robots', drawn every frame around where
//! the robots are. The ground is shaded by "shade" patches: flat squares laid over the ground
//! (above its lines: mud, the path, traces) only where a shadow can fall, each multiplying what
//! is under it by the light that reaches the ground there, found in each map by a filtered
//! comparison of its four nearest texels (so an edge fades over a texel). Where no shadow can fall nothing is sampled, which keeps shadows cheap on a CPU
//! adapter (there, a sample every pixel of the view would cost more than the whole frame). The
//! squares are cells of one grid, so none covers another and nothing is darkened twice.

use std::collections::BTreeSet;

use rapier3d::glamx::glam::camera::rh::{proj::directx, view::look_at_mat4};
use rapier3d::glamx::glam::{Mat4, Vec2, Vec3};

use super::geometry::{MeshBuilder, Vertex, tagged};
use super::pipeline::{ScenePipeline, UNIFORM_STRIDE, vertex_buffer};
use crate::plan::{Cell, Plan};

/// The shadow maps' format.
pub(super) const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Towards the sun (normalised where used): 45° above the horizon, so that a robot's and a
/// wall's shadow reach about their height across the ground.
pub(super) const TOWARDS_SUN: [f32; 3] = [-0.5, 0.35, 0.62];
/// How much of the sun a full shadow takes away.
pub(super) const SHADOW_STRENGTH: f32 = 0.85;
/// The walls' map: a texel is about this wide on the ground (m), within the side limits.
const WALL_TEXEL_M: f32 = 0.025;
const MIN_SIDE: u32 = 256;
const MAX_SIDE: u32 = 2048;
/// The robots' map: this many texels a side, over the robots' box of the frame, but texels no
/// smaller than [`ROBOT_TEXEL_M`].
const ROBOTS_SIDE: u32 = 512;
const ROBOT_TEXEL_M: f32 = 0.016;
/// The shade patches' grid (m).
const PATCH_M: f32 = 0.25;
/// How far a shadow's soft edge may reach past the caster's outline (m).
const PENUMBRA_M: f32 = 0.1;

pub(super) fn towards_sun() -> Vec3 {
    Vec3::from_array(TOWARDS_SUN).normalize()
}

/// The sun's view of a box: fixed for a comparison, so that a map fitted to part of it keeps
/// its texels on one grid from frame to frame.
#[derive(Debug, Clone, Copy)]
struct SunView {
    view: Mat4,
    near: f32,
    far: f32,
}

impl SunView {
    fn new((min, max): (Vec3, Vec3)) -> Self {
        let centre = (min + max) / 2.0;
        let reach = (max - min).length().max(1.0);
        let view = look_at_mat4(centre + towards_sun() * reach, centre, Vec3::Z);
        let (low, high) = corners_in(view, min, max);
        SunView {
            view,
            near: -high.z - 0.1,
            far: -low.z + 0.1,
        }
    }

    /// The square of the sun's view centred at (`cx`, `cy`) of side `side` (m), as a matrix.
    fn square(&self, (cx, cy): (f32, f32), side: f32) -> Mat4 {
        let h = side / 2.0;
        directx::orthographic(cx - h, cx + h, cy - h, cy + h, self.near, self.far) * self.view
    }

    /// The smallest square of the sun's view holding the box: its centre and side.
    fn fit(&self, min: Vec3, max: Vec3) -> ((f32, f32), f32) {
        let (low, high) = corners_in(self.view, min, max);
        let side = (high.x - low.x).max(high.y - low.y).max(1e-3);
        (((low.x + high.x) / 2.0, (low.y + high.y) / 2.0), side)
    }
}

/// The lowest and highest corner of the box `min`..`max` in `view`'s coordinates.
fn corners_in(view: Mat4, min: Vec3, max: Vec3) -> (Vec3, Vec3) {
    let (mut low, mut high) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for i in 0..8 {
        let corner = Vec3::new(
            if i & 1 == 0 { min.x } else { max.x },
            if i & 2 == 0 { min.y } else { max.y },
            if i & 4 == 0 { min.z } else { max.z },
        );
        let p = view.transform_point3(corner);
        (low, high) = (low.min(p), high.max(p));
    }
    (low, high)
}

fn depth_texture(device: &wgpu::Device, label: &str, side: u32) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: side,
                height: side,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHADOW_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

/// What the shade patches' shader reads of the shadows.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct ShadowUniform {
    pub(super) walls_light: [[f32; 4]; 4],
    pub(super) robots_light: [[f32; 4]; 4],
    /// x: what the ground keeps of its colour in full shadow; y, z, w: unused.
    pub(super) params: [f32; 4],
}

/// The shadow maps, what casts into them, the shade patches and the bind group that reads them.
pub(super) struct Shadows {
    sun: SunView,
    walls_light: Mat4,
    walls_view: wgpu::TextureView,
    robots_view: wgpu::TextureView,
    /// The robots' map's light this frame (see [`Shadows::fit_robots`]).
    robots_light: Mat4,
    uniform: wgpu::Buffer,
    pub(super) bind_group: wgpu::BindGroup,
    walls_buffer: wgpu::Buffer,
    walls_vertices: u32,
    /// The walls' shade patches (static) and the cells they cover.
    pub(super) wall_patches: (wgpu::Buffer, u32),
    wall_cells: BTreeSet<(i32, i32)>,
    /// The height the patches lie at: just above every line on the ground.
    patch_z: f32,
}

impl Shadows {
    /// Shadows for `plan`'s walls (`wall_height_m` tall) and for robots that stay in `robots`
    /// (a box), with patches at `patch_z`.
    pub(super) fn new(
        device: &wgpu::Device,
        pipeline: &ScenePipeline,
        plan: &Plan,
        (world, wall_height_m): ((Vec3, Vec3), f32),
        robots: (Vec3, Vec3),
        patch_z: f32,
    ) -> Self {
        let everything = (world.0.min(robots.0), world.1.max(robots.1));
        let sun = SunView::new(everything);
        let (centre, side) = sun.fit(world.0, world.1);
        let walls_side = ((side / WALL_TEXEL_M).ceil() as u32)
            .clamp(MIN_SIDE, MAX_SIDE)
            .min(device.limits().max_texture_dimension_2d);
        let walls_view = depth_texture(device, "walls' shadow", walls_side);
        let robots_view = depth_texture(device, "robots' shadow", ROBOTS_SIDE);
        let casters = super::geometry::wall_casters(plan, wall_height_m);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow"),
            size: std::mem::size_of::<ShadowUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadows"),
            layout: &pipeline.shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&walls_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&robots_view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: uniform.as_entire_binding(),
                },
            ],
        });
        let wall_cells = wall_shadow_cells(plan, wall_height_m);
        let mut b = MeshBuilder::default();
        for &(start, end, j) in &runs_of(&wall_cells) {
            patch(&mut b, (start, end, j), patch_z);
        }
        Shadows {
            walls_light: sun.square(centre, side),
            sun,
            walls_view,
            robots_view,
            robots_light: Mat4::IDENTITY,
            uniform,
            bind_group,
            walls_buffer: vertex_buffer(device, "walls' casters", &casters),
            walls_vertices: casters.len() as u32,
            wall_patches: (
                vertex_buffer(device, "walls' shade", &b.vertices),
                b.vertices.len() as u32,
            ),
            wall_cells,
            patch_z,
        }
    }

    /// The walls' light, for the camera slot their map is drawn with.
    pub(super) fn walls_light(&self) -> Mat4 {
        self.walls_light
    }

    /// The robots' light this frame, for the camera slot their map is drawn with.
    pub(super) fn robots_light(&self) -> Mat4 {
        self.robots_light
    }

    /// Fits the robots' map to the robots of this frame (bounding spheres: centre, radius m):
    /// the square around them, its side a whole number of quarter-octaves and its centre on
    /// the map's texel grid, so that from frame to frame the texels stay put.
    pub(super) fn fit_robots(&mut self, spheres: &[(Vec3, f32)]) {
        let (mut min, mut max) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for &(c, r) in spheres {
            min = min.min(c - Vec3::splat(r));
            max = max.max(c + Vec3::splat(r));
        }
        if spheres.is_empty() {
            (min, max) = (Vec3::ZERO, Vec3::ONE);
        }
        let (centre, side) = self.sun.fit(min.with_z(0.0), max);
        let smallest = ROBOT_TEXEL_M * ROBOTS_SIDE as f32;
        let steps = (4.0 * (side / smallest).max(1.0).log2()).ceil();
        let side = smallest * (steps / 4.0).exp2();
        let texel = side / ROBOTS_SIDE as f32;
        let snap = |v: f32| (v / texel).round() * texel;
        self.robots_light = self.sun.square((snap(centre.0), snap(centre.1)), side);
    }

    /// The shade patches' uniform for chase views of ambient light `ambient`.
    pub(super) fn write_uniform(&self, queue: &wgpu::Queue, ambient: f32) {
        let sun = towards_sun();
        // What the ground keeps of its light in full shadow.
        let ground = |strength: f32| ambient + (1.0 - ambient) * sun.z * (1.0 - strength);
        let uniform = ShadowUniform {
            walls_light: self.walls_light.to_cols_array_2d(),
            robots_light: self.robots_light.to_cols_array_2d(),
            params: [ground(SHADOW_STRENGTH) / ground(0.0), 0.0, 0.0, 0.0],
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
    }

    /// The robots' shade patches of this frame, into `out`: the cells their shadows can fall
    /// on that the walls' patches do not already cover.
    pub(super) fn robot_patches(&self, spheres: &[(Vec3, f32)], out: &mut Vec<Vertex>) {
        let mut cells = BTreeSet::new();
        for &(c, r) in spheres {
            let reach = shadow_reach(c.z + r);
            let disc = |at: Vec2| (at - Vec2::splat(r), at + Vec2::splat(r));
            let (low_a, high_a) = disc(c.truncate());
            let (low_b, high_b) = disc(c.truncate() + reach);
            add_cells(&mut cells, low_a.min(low_b), high_a.max(high_b));
        }
        let cells: BTreeSet<_> = cells.difference(&self.wall_cells).copied().collect();
        let mut b = MeshBuilder::default();
        for run in runs_of(&cells) {
            patch(&mut b, run, self.patch_z);
        }
        out.append(&mut b.vertices);
    }

    /// Draws the walls' shadow map (once: walls do not move). The camera slot `slot` must hold
    /// [`Shadows::walls_light`].
    pub(super) fn cast_walls(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &ScenePipeline,
        slot: usize,
    ) {
        let mut pass = shadow_pass(encoder, &self.walls_view);
        if self.walls_vertices > 0 {
            pass.set_pipeline(&pipeline.shadow_pipeline);
            pass.set_bind_group(0, &pipeline.camera_bind_group, &[slot_offset(slot)]);
            pass.set_vertex_buffer(0, self.walls_buffer.slice(..));
            pass.draw(0..self.walls_vertices, 0..1);
        }
    }

    /// Draws the robots' shadow map from `buffer`'s `ranges` (the posed robots: each range of
    /// vertices with whether it is closed solids, whose faces turned from the sun are skipped);
    /// the camera slot `slot` must hold this frame's [`Shadows::robots_light`].
    pub(super) fn cast_robots(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &ScenePipeline,
        slot: usize,
        (buffer, ranges): (
            &wgpu::Buffer,
            impl Iterator<Item = (std::ops::Range<u32>, bool)>,
        ),
    ) {
        let mut pass = shadow_pass(encoder, &self.robots_view);
        pass.set_bind_group(0, &pipeline.camera_bind_group, &[slot_offset(slot)]);
        pass.set_vertex_buffer(0, buffer.slice(..));
        for (range, solid) in ranges {
            pass.set_pipeline(if solid {
                &pipeline.solid_shadow_pipeline
            } else {
                &pipeline.shadow_pipeline
            });
            pass.draw(range, 0..1);
        }
    }
}

/// How far across the ground the shadow of a point `height_m` up falls from below it.
fn shadow_reach(height_m: f32) -> Vec2 {
    let sun = towards_sun();
    -sun.truncate() / sun.z * height_m.max(0.0)
}

/// The patch cells the walls' shadows can fall on: each wall box's footprint and its shadow's,
/// with the soft edge.
fn wall_shadow_cells(plan: &Plan, wall_height_m: f32) -> BTreeSet<(i32, i32)> {
    let mut cells = BTreeSet::new();
    let reach = shadow_reach(wall_height_m);
    for rect in plan.grid.rects_of(Cell::Wall) {
        let [x0, y0, x1, y1] = plan
            .grid
            .rect_extent(rect, plan.cell_size_m)
            .map(|v| v as f32);
        let (low, high) = (Vec2::new(x0, y0), Vec2::new(x1, y1));
        add_cells(&mut cells, low.min(low + reach), high.max(high + reach));
    }
    cells
}

/// Every patch cell the rectangle `low`..`high` (grown by the soft edge) touches.
fn add_cells(cells: &mut BTreeSet<(i32, i32)>, low: Vec2, high: Vec2) {
    let cell = |v: f32| (v / PATCH_M).floor() as i32;
    let (low, high) = (
        low - Vec2::splat(PENUMBRA_M),
        high + Vec2::splat(PENUMBRA_M),
    );
    for j in cell(low.y)..=cell(high.y) {
        for i in cell(low.x)..=cell(high.x) {
            cells.insert((j, i));
        }
    }
}

/// Runs of cells along a row: (first column, last column, row).
fn runs_of(cells: &BTreeSet<(i32, i32)>) -> Vec<(i32, i32, i32)> {
    let mut runs: Vec<(i32, i32, i32)> = Vec::new();
    for &(j, i) in cells {
        match runs.last_mut() {
            Some(run) if run.2 == j && run.1 + 1 == i => run.1 = i,
            _ => runs.push((i, i, j)),
        }
    }
    runs
}

/// A shade patch over the cells of a run, at `z`, facing up.
fn patch(b: &mut MeshBuilder, (start, end, j): (i32, i32, i32), z: f32) {
    let at = |i: i32| i as f32 * PATCH_M;
    b.ground_rect(
        [at(start), at(j)],
        [at(end + 1), at(j + 1)],
        z,
        tagged([255, 255, 255], 0.0),
    );
}

fn slot_offset(slot: usize) -> u32 {
    (slot as u64 * UNIFORM_STRIDE) as u32
}

fn shadow_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("shadow"),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_suns_view_holds_the_whole_box() {
        let (min, max) = (Vec3::new(-2.0, 1.0, 0.0), Vec3::new(10.0, 7.0, 0.5));
        let sun = SunView::new((min, max));
        let (centre, side) = sun.fit(min, max);
        let light = sun.square(centre, side);
        assert!(side > 6.0 && side < 20.0, "{side}");
        for corner in [
            min,
            max,
            Vec3::new(min.x, max.y, 0.0),
            Vec3::new(max.x, min.y, 0.5),
        ] {
            let c = light.project_point3(corner);
            assert!(
                c.x.abs() <= 1.0 + 1e-5 && c.y.abs() <= 1.0 + 1e-5,
                "{corner} → {c}"
            );
            assert!((0.0..=1.0).contains(&c.z), "{corner} → {c}");
        }
        // What stands higher is nearer the sun.
        let low = light.project_point3(Vec3::new(4.0, 4.0, 0.0));
        let high = light.project_point3(Vec3::new(4.0, 4.0, 0.5));
        assert!(high.z < low.z);
    }

    #[test]
    fn patch_runs_cover_each_cell_once() {
        let mut cells = BTreeSet::new();
        add_cells(&mut cells, Vec2::new(0.2, 0.2), Vec2::new(1.7, 0.4));
        add_cells(&mut cells, Vec2::new(1.0, 0.3), Vec2::new(2.6, 0.3));
        let runs = runs_of(&cells);
        let covered: usize = runs.iter().map(|r| (r.1 - r.0 + 1) as usize).sum();
        assert_eq!(covered, cells.len());
        for pair in runs.windows(2) {
            assert!(pair[0].2 < pair[1].2 || pair[0].1 < pair[1].0, "{runs:?}");
        }
    }

    #[test]
    fn a_shadow_falls_away_from_the_sun() {
        let reach = shadow_reach(1.0);
        let sun = towards_sun();
        assert!(reach.dot(sun.truncate()) < 0.0);
        // 45° up: a shadow about as long as its caster is tall.
        assert!((reach.length() - 1.0).abs() < 0.15, "{reach}");
    }
}
