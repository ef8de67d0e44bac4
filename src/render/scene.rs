//! What a comparison draws, built once: each run's robot parts and chase track, each map
//! panel's camera, world and trace ribbons, the chase views' world; and the geometry helpers
//! that place a run's robot and trace at a time.

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::{Pose, Rotation, Vector};

use crate::planar::{Point, distance_to_polyline};
use crate::trace::{LinkPose, Trace};

use super::camera::{ChaseSettings, ChaseTrack};
use super::geometry::{
    self, LinkPart, MAP_LINE_PX, MeshBuilder, PATH_WIDTH_M, STROKE_TOLERANCE_M, Vertex, layer,
    palette, robot_parts, static_world, to_vec2,
};
use super::labels::map_title_strip_px;
use super::pipeline::vertex_buffer;
use super::stroke::Pen;
use super::*;

/// A run's trace as a stroke on the ground, drawn up to the current time.
pub(super) struct TraceRibbon {
    pub(super) buffer: wgpu::Buffer,
    /// Per piece of the stroke, in time order: when it ends, and how many of the buffer's
    /// vertices are drawn once it is complete (its own and every piece's before it).
    pub(super) pieces: Vec<(f64, u32)>,
    /// The simplified trace: (time, position) of each kept point.
    pub(super) kept: Vec<(f64, Point)>,
    pub(super) colour: [f32; 4],
    pub(super) z: f32,
    pub(super) pen: Pen,
}

impl TraceRibbon {
    /// The buffer's vertices drawn at `t_s`: every piece complete by then.
    pub(super) fn vertices_at(&self, t_s: f64) -> u32 {
        let complete = self.pieces.partition_point(|&(end, _)| end <= t_s);
        complete.checked_sub(1).map_or(0, |i| self.pieces[i].1)
    }

    /// The piece from the last kept point at or before `t_s` to the robot's position now, which
    /// the static stroke does not have yet, with round ends (where it joins the stroke, and
    /// where the robot is).
    pub(super) fn tail(&self, trace: &Trace, t_s: f64, out: &mut Vec<Vertex>) {
        if trace.in_gap(t_s) {
            return;
        }
        let i = self.kept.partition_point(|&(t, _)| t <= t_s);
        if let Some(&(_, from)) = self.kept.get(i.saturating_sub(1)) {
            let (from, now) = (to_vec2(from), to_vec2(trace.pose_at(t_s).position()));
            let mut triangles = Vec::new();
            self.pen.piece(None, from, now, None, &mut triangles);
            if triangles.is_empty() {
                self.pen.dot(from, &mut triangles);
            }
            let mut b = geometry::MeshBuilder::default();
            b.flat(&triangles, self.z, self.colour);
            out.extend(b.vertices);
        }
    }
}

pub(super) struct RunDrawing {
    /// The closed solids first ([`geometry::robot_parts`]).
    pub(super) parts: Vec<LinkPart>,
    /// How many of the posed parts' vertices are the solids'.
    pub(super) solid_vertices: u32,
    /// The model's links at rest, for placing robots simulated without links.
    pub(super) rest_poses: Vec<Pose>,
    pub(super) chase: ChaseTrack,
    /// The run's colour, unlit, for its flag, its ring on the map and its end mark.
    pub(super) colour: [f32; 4],
    /// Its robot's footprint (length, width) for the outline of where it believes it is.
    pub(super) footprint: [f32; 2],
    /// Its scanner, to draw its returns, where it ran on AMCL.
    pub(super) scanner: Option<crate::sensing::lidar::Scanner>,
}

/// A map panel: its fixed top-down camera and the world drawn at its scale, so that lines keep
/// a width in pixels at any map and frame size.
pub(super) struct MapDrawing {
    pub(super) view_proj: Mat4,
    pub(super) m_per_px: f32,
    /// Grid darkness for the shader: 1 (no lines) where cells are too small to see.
    pub(super) grid_darkness: f32,
    pub(super) world_buffer: wgpu::Buffer,
    pub(super) world_vertices: u32,
    pub(super) ribbons: Vec<TraceRibbon>,
    /// Every run's pose fixes as faded dots, in time order: the buffer and each dot's time.
    pub(super) fixes: (wgpu::Buffer, Vec<f64>),
}

impl MapDrawing {
    /// The map panel of `w` × `h` pixels, its lines at least as wide as the chase views draw
    /// them at `scale`.
    pub(super) fn new(
        device: &wgpu::Device,
        comparison: &Comparison,
        [w, h]: [u32; 2],
        scale: f32,
    ) -> Self {
        let [x0, y0, x1, y1] = comparison.map_region_m().map(|v| v as f32);
        let aspect = w as f32 / h as f32;
        let margin = 0.4_f32.max((x1 - x0).max(y1 - y0) * 0.015);
        // The map below the panel's title strip, which its label has to itself.
        let (view_proj, half_h) = camera::top_down_below_strip(
            [x0 - margin, y0 - margin],
            [x1 + margin, y1 + margin],
            aspect,
            map_title_strip_px(w, h) / h as f32,
        );
        let m_per_px = 2.0 * half_h / h as f32;
        let cell_px = grid_spacing_m(comparison.plan.cell_size_m) / m_per_px;
        // Grid lines fade out between 8 and 4 pixels a cell.
        let visible = ((cell_px - 4.0) / 4.0).clamp(0.0, 1.0);
        let mut world = geometry::map_world(&comparison.plan, WALL_HEIGHT_M, m_per_px, scale);
        let lift = geometry::map_lift(WALL_HEIGHT_M);
        for waypoints in comparison.other_paths() {
            let mut b = MeshBuilder::default();
            b.stroke(
                waypoints,
                &geometry::map_pen((MAP_LINE_PX * m_per_px).max(PATH_WIDTH_M * scale), m_per_px),
                lift + layer::PATH,
                geometry::tagged(palette::PATH, geometry::UNLIT),
            );
            world.extend(b.vertices);
        }
        let width = (MAP_LINE_PX * m_per_px).max(TRACE_WIDTH_M * scale);
        let ribbons = comparison
            .runs
            .iter()
            .enumerate()
            .map(|(i, run)| {
                let z = lift + trace_height(i);
                let pen = geometry::map_pen(width, m_per_px);
                // Simplified to what the map can show: half a pixel.
                let tolerance = TRACE_TOLERANCE_M.max(0.5 * f64::from(m_per_px));
                trace_ribbon(
                    device,
                    &run.record.trace,
                    run.record.colour,
                    z,
                    pen,
                    tolerance,
                )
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

/// What is made once per comparison: the static world, each run's drawing (robot parts, chase
/// track, trace ribbon) and the buffer the posed robots are written to every frame.
pub(super) struct SceneDrawing {
    /// The chase views' world: its tiles (each in reverse order), then the ground.
    pub(super) world_buffer: wgpu::Buffer,
    /// Each tile's vertices in the buffer and its bounding sphere (centre, radius m), so that a
    /// chase view draws only the tiles it can see.
    pub(super) world_tiles: Vec<Tile>,
    pub(super) ground_range: std::ops::Range<u32>,
    pub(super) runs: Vec<RunDrawing>,
    /// Each run's trace at its width in the chase views.
    pub(super) chase_ribbons: Vec<TraceRibbon>,
    pub(super) robot_buffer: wgpu::Buffer,
    /// Vertices of every robot together, for sizing the per-frame scratch.
    pub(super) robot_vertices: usize,
    /// Meshes that could not be read (drawn as placeholders).
    pub(super) warnings: Vec<String>,
    /// The chase views' scale ([`super::RenderOptions::scale`]).
    pub(super) scale: f32,
}

impl SceneDrawing {
    /// The chase views' drawing: the world, and per run its robot, camera and trace, at
    /// `scale` ([`super::RenderOptions::scale`]).
    pub(super) fn new(
        device: &wgpu::Device,
        comparison: &Comparison,
        chase: ChaseSettings,
        map_panels: usize,
        scale: f32,
    ) -> Self {
        // Scaled down, the camera stays above the walls (the simulation's, which do not scale),
        // so that it sees over them as the Husky's does.
        let mut chase = chase.scaled(scale);
        chase.above_m = chase.above_m.max(CAMERA_OVER_WALLS * WALL_HEIGHT_M);
        let mut world = static_world(&comparison.plan, WALL_HEIGHT_M, scale);
        // The ground is the world's first quad: drawn on its own, last.
        let mut ground: Vec<Vertex> = world.drain(..6).collect();
        // Runs planned on their own overrides may follow another path: draw each one.
        for waypoints in comparison.other_paths() {
            world.extend(geometry::path_ribbon(waypoints, scale));
        }
        let (mut world, world_tiles) = tiles(&world);
        reverse_triangles(&mut ground);
        let ground_range = world.len() as u32..(world.len() + ground.len()) as u32;
        world.append(&mut ground);
        let world_buffer = vertex_buffer(device, "world", &world);
        let mut warnings = Vec::new();
        let mut runs = Vec::new();
        let mut chase_ribbons = Vec::new();
        let mut robot_vertices = 0;
        for (index, run) in comparison.runs.iter().enumerate() {
            let (parts, part_warnings) = robot_parts(&run.model);
            warnings.extend(part_warnings);
            robot_vertices += parts.iter().map(|p| p.vertices.len()).sum::<usize>();
            let solid_vertices = parts
                .iter()
                .filter(|p| p.solid)
                .map(|p| p.vertices.len() as u32)
                .sum();
            runs.push(RunDrawing {
                parts,
                solid_vertices,
                rest_poses: run.model.rest_poses(),
                chase: ChaseTrack::new(&run.record.trace, chase),
                colour: geometry::tagged(run.record.colour, geometry::UNLIT),
                footprint: run.record.scenario.robot.footprint().map(|v| v as f32),
                scanner: super::localisation::scanner(&run.record),
            });
            chase_ribbons.push(trace_ribbon(
                device,
                &run.record.trace,
                run.record.colour,
                trace_height(index),
                Pen::new(TRACE_WIDTH_M * scale, STROKE_TOLERANCE_M * scale),
                TRACE_TOLERANCE_M * f64::from(scale),
            ));
        }
        // Each robot; per run about: its flag (72 vertices), its trace's growing tail (a piece
        // with round ends, 48) and its belief's outline (24); and per map panel per run its
        // robot (ring 24, body and plate 12, heading 3), a tail (48), an end mark (24) and a
        // belief's outline (24). A frame that needs more grows the buffer.
        let per_run = 144 + map_panels * 135;
        let robot_buffer = robot_buffer(device, robot_vertices + per_run * comparison.runs.len());
        SceneDrawing {
            world_tiles,
            ground_range,
            world_buffer,
            runs,
            chase_ribbons,
            robot_buffer,
            robot_vertices,
            warnings,
            scale,
        }
    }
}

/// A scaled chase camera is at least this many wall heights above the ground.
const CAMERA_OVER_WALLS: f32 = 1.6;

/// A tile of the world: its vertices in the buffer and its bounding sphere (centre, radius m).
pub(super) type Tile = (std::ops::Range<u32>, Vector, f32);

/// A chase view's world is cut into squares this wide (m), each drawn only where a camera can
/// see it.
const TILE_M: f32 = 8.0;

/// The triangles of `world` gathered into tiles of [`TILE_M`] by where their centres lie, each
/// tile's in reverse order (see [`reverse_triangles`]): the vertices, and each tile's range and
/// bounding sphere.
pub(super) fn tiles(world: &[Vertex]) -> (Vec<Vertex>, Vec<Tile>) {
    let mut by_tile: std::collections::BTreeMap<(i32, i32), Vec<Vertex>> = Default::default();
    for triangle in world.chunks_exact(3) {
        let centre = triangle
            .iter()
            .map(|v| Vector::from_array(v.position))
            .sum::<Vector>()
            / 3.0;
        let key = (
            (centre.x / TILE_M).floor() as i32,
            (centre.y / TILE_M).floor() as i32,
        );
        by_tile.entry(key).or_default().extend_from_slice(triangle);
    }
    let mut vertices = Vec::with_capacity(world.len());
    let mut ranges = Vec::new();
    for (_, mut tile) in by_tile {
        reverse_triangles(&mut tile);
        let (low, high) = tile.iter().fold(
            (Vector::splat(f32::MAX), Vector::splat(f32::MIN)),
            |(low, high), v| {
                let p = Vector::from_array(v.position);
                (low.min(p), high.max(p))
            },
        );
        let start = vertices.len() as u32;
        vertices.append(&mut tile);
        ranges.push((
            start..vertices.len() as u32,
            (low + high) / 2.0,
            (high - low).length() / 2.0,
        ));
    }
    (vertices, ranges)
}

/// The buffer the posed robots and the frame's other moving things are written to.
pub(super) fn robot_buffer(device: &wgpu::Device, vertices: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("robots"),
        size: (vertices.max(3) * std::mem::size_of::<Vertex>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A trace colour made readable on a dark label box.
pub(super) fn brighten(rgb: [u8; 3]) -> [u8; 3] {
    rgb.map(|c| (u16::from(c) + (255 - u16::from(c)) * 2 / 5) as u8)
}

/// The ground grid's spacing (m): the cell, or on a fine map the whole number of cells nearest
/// above a metre, so that the grid stays a grid of cells without turning the ground grey.
pub(super) fn grid_spacing_m(cell_size_m: f64) -> f32 {
    if cell_size_m >= 0.5 {
        cell_size_m as f32
    } else {
        (cell_size_m * (1.0 / cell_size_m).ceil()) as f32
    }
}

/// The triangles in reverse order, each one's corners as they were: a world is drawn so,
/// front to back, with [`ScenePipeline::world_pipeline`].
pub(super) fn reverse_triangles(vertices: &mut [Vertex]) {
    vertices.reverse();
    for triangle in vertices.chunks_exact_mut(3) {
        triangle.reverse();
    }
}

/// The `index`-th run's trace on the ground as a stroke of `pen`, simplified to the points
/// that stand out by more than `tolerance_m`; each run at its own height so overlapping traces
/// do not fight. Each stretch between a logged run's gaps is a stroke of its own.
pub(super) fn trace_ribbon(
    device: &wgpu::Device,
    trace: &Trace,
    colour: [u8; 3],
    z: f32,
    pen: Pen,
    tolerance_m: f64,
) -> TraceRibbon {
    let points: Vec<Point> = trace.samples.iter().map(|s| s.pose.position()).collect();
    let mut builder = geometry::MeshBuilder::default();
    let mut pieces = Vec::new();
    let mut kept_all = Vec::new();
    let colour = geometry::tagged(colour, geometry::UNLIT);
    let mut triangles = Vec::new();
    for stretch in trace.stretches() {
        let start = stretch.start;
        let mut kept: Vec<usize> = simplify(&points[stretch], tolerance_m)
            .into_iter()
            .map(|i| i + start)
            .collect();
        kept.dedup_by(|b, a| to_vec2(points[*a]) == to_vec2(points[*b]));
        kept_all.extend(kept.iter().copied());
        let at = |k: usize| to_vec2(points[kept[k]]);
        for k in 0..kept.len().saturating_sub(1) {
            triangles.clear();
            let previous = k.checked_sub(1).map(at);
            let next = (k + 2 < kept.len()).then(|| at(k + 2));
            pen.piece(previous, at(k), at(k + 1), next, &mut triangles);
            builder.flat(&triangles, z, colour);
            pieces.push((
                trace.samples[kept[k + 1]].t_s,
                builder.vertices.len() as u32,
            ));
        }
    }
    TraceRibbon {
        buffer: vertex_buffer(device, "trace", &builder.vertices),
        pieces,
        kept: kept_all
            .iter()
            .map(|&i| (trace.samples[i].t_s, points[i]))
            .collect(),
        colour,
        z,
        pen,
    }
}

pub(super) fn trace_height(index: usize) -> f32 {
    layer::TRACE + 0.004 * index as f32
}

/// Douglas–Peucker: indices of the points that keep the polyline within `tolerance` (the first
/// and last always kept).
pub(crate) fn simplify(points: &[Point], tolerance: f64) -> Vec<usize> {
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
pub(crate) fn link_poses_at(run: &ComparedRun, rest_poses: &[Pose], t_s: f64) -> Vec<Pose> {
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
}
