//! What a comparison draws, built once: each run's robot parts and chase track, each map
//! panel's camera, world and trace ribbons, the chase views' world; and the geometry helpers
//! that place a run's robot and trace at a time.

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::{Pose, Rotation, Vector};

use crate::planar::{Point, distance_to_polyline};
use crate::trace::{LinkPose, Trace};

use super::camera::{ChaseSettings, ChaseTrack};
use super::geometry::{
    self, LinkPart, MAP_LINE_PX, MeshBuilder, Vertex, layer, palette, robot_parts, static_world,
};
use super::labels::map_title_strip_px;
use super::pipeline::vertex_buffer;
use super::*;

/// A run's trace as a ribbon on the ground, drawn up to the current time.
pub(super) struct TraceRibbon {
    pub(super) buffer: wgpu::Buffer,
    /// End time of each ribbon piece (six vertices each).
    pub(super) piece_end_s: Vec<f64>,
    /// The simplified trace: (time, position) of each kept point.
    pub(super) kept: Vec<(f64, Point)>,
    pub(super) colour: [f32; 4],
    pub(super) z: f32,
    pub(super) width_m: f32,
}

impl TraceRibbon {
    /// The piece from the last kept point at or before `t_s` to the robot's position now, which
    /// the static ribbon does not have yet.
    pub(super) fn tail(&self, trace: &Trace, t_s: f64, out: &mut Vec<Vertex>) {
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

pub(super) struct RunDrawing {
    pub(super) parts: Vec<LinkPart>,
    /// The model's links at rest, for placing robots simulated without links.
    pub(super) rest_poses: Vec<Pose>,
    pub(super) chase: ChaseTrack,
    /// The run's colour, unlit, for its flag, its ring on the map and its end mark.
    pub(super) colour: [f32; 4],
    /// Its robot's footprint (length, width) for the outline of where it believes it is.
    pub(super) footprint: [f32; 2],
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
    pub(super) fn new(device: &wgpu::Device, comparison: &Comparison, [w, h]: [u32; 2]) -> Self {
        let [x0, y0, x1, y1] = comparison.plan.bounds_m().map(|v| v as f32);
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

/// What is made once per comparison: the static world, each run's drawing (robot parts, chase
/// track, trace ribbon) and the buffer the posed robots are written to every frame.
pub(super) struct SceneDrawing {
    pub(super) world_buffer: wgpu::Buffer,
    pub(super) world_vertices: u32,
    pub(super) runs: Vec<RunDrawing>,
    /// Each run's trace at its width in the chase views.
    pub(super) chase_ribbons: Vec<TraceRibbon>,
    pub(super) robot_buffer: wgpu::Buffer,
    /// Vertices of every robot together, for sizing the per-frame scratch.
    pub(super) robot_vertices: usize,
    /// Meshes that could not be read (drawn as placeholders).
    pub(super) warnings: Vec<String>,
}

impl SceneDrawing {
    pub(super) fn new(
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
        // Each robot; per run its flag (72 vertices), its trace's growing tail (6) and its
        // belief's outline (24); and per map panel per run its robot (ring 24, body and plate
        // 12, heading 3), a tail (6), an end mark (24) and a belief's outline (24).
        let per_run = 102 + map_panels * 93;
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

/// The `index`-th run's trace on the ground, simplified to the points that matter; each run at
/// its own height so overlapping traces do not fight.
pub(super) fn trace_ribbon(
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

pub(super) fn trace_height(index: usize) -> f32 {
    layer::TRACE + 0.004 * index as f32
}

/// Douglas–Peucker: indices of the points that keep the polyline within `tolerance` (the first
/// and last always kept).
pub(super) fn simplify(points: &[Point], tolerance: f64) -> Vec<usize> {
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
pub(super) fn link_poses_at(run: &ComparedRun, rest_poses: &[Pose], t_s: f64) -> Vec<Pose> {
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
