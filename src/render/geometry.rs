//! Triangles on the CPU: the static world, trace ribbons and the robot's link meshes.

use std::f32::consts::TAU;

use rapier3d::glamx::glam::Vec2;
use rapier3d::math::{Pose, Vector};

use crate::model::{Geometry, RobotModel, mesh};
use crate::plan::{Cell, Plan};
use crate::planar::Point;

use super::simplify::{MAX_MESH_TRIANGLES, simplified};
use super::stroke::Pen;

/// One vertex as the shader reads it. The colour's alpha selects the material (see scene.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub colour: [f32; 4],
}

/// Lit by the light.
pub const LIT: f32 = 1.0;
/// Lit, with the ground grid.
pub const GROUND: f32 = 2.0;
/// Drawn in its exact colour.
pub const UNLIT: f32 = 0.0;

/// sRGB bytes → the linear colour the shader works in.
pub fn linear(rgb: [u8; 3]) -> [f32; 3] {
    rgb.map(|c| {
        let c = f32::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    })
}

/// The scene's palette, as sRGB bytes.
pub mod palette {
    pub const SKY: [u8; 3] = [214, 226, 238];
    pub const GROUND: [u8; 3] = [236, 236, 230];
    pub const WALL: [u8; 3] = [150, 150, 155];
    pub const MUD: [u8; 3] = [205, 170, 125];
    pub const PATH: [u8; 3] = [255, 140, 0];
    pub const GOAL: [u8; 3] = [220, 30, 30];
    pub const START: [u8; 3] = [40, 160, 70];
    /// The map panel's outline.
    pub const EDGE: [u8; 3] = [70, 70, 76];
    /// A robot on the map: the Husky's black chassis, yellow top plate, and its heading's wedge.
    pub const ROBOT_BODY: [u8; 3] = [20, 20, 24];
    pub const ROBOT_PLATE: [u8; 3] = [242, 200, 30];
    pub const ROBOT_HEADING: [u8; 3] = [255, 255, 255];
}

/// Collects triangles.
#[derive(Debug, Default, Clone)]
pub struct MeshBuilder {
    pub vertices: Vec<Vertex>,
}

impl MeshBuilder {
    pub fn triangle(&mut self, corners: [[f32; 3]; 3], normal: [f32; 3], colour: [f32; 4]) {
        for position in corners {
            self.vertices.push(Vertex {
                position,
                normal,
                colour,
            });
        }
    }

    /// A flat quad (corners counter-clockwise seen from the normal's side).
    pub fn quad(&mut self, c: [[f32; 3]; 4], normal: [f32; 3], colour: [f32; 4]) {
        self.triangle([c[0], c[1], c[2]], normal, colour);
        self.triangle([c[0], c[2], c[3]], normal, colour);
    }

    /// An axis-aligned rectangle on the plane z, from `min` to `max` in x and y.
    pub fn ground_rect(&mut self, min: [f32; 2], max: [f32; 2], z: f32, colour: [f32; 4]) {
        self.quad(
            [
                [min[0], min[1], z],
                [max[0], min[1], z],
                [max[0], max[1], z],
                [min[0], max[1], z],
            ],
            [0.0, 0.0, 1.0],
            colour,
        );
    }

    /// A box of full `size` placed by `pose`.
    pub fn cuboid(&mut self, pose: &Pose, size: [f32; 3], colour: [f32; 4]) {
        let h = Vector::from_array(size) * 0.5;
        let faces: [(Vector, Vector, Vector); 6] = [
            (Vector::X, Vector::Y, Vector::Z),
            (-Vector::X, Vector::Z, Vector::Y),
            (Vector::Y, Vector::Z, Vector::X),
            (-Vector::Y, Vector::X, Vector::Z),
            (Vector::Z, Vector::X, Vector::Y),
            (-Vector::Z, Vector::Y, Vector::X),
        ];
        for (n, u, v) in faces {
            let centre = n * h;
            let (du, dv) = (u * h, v * h);
            let corners = [
                centre - du - dv,
                centre + du - dv,
                centre + du + dv,
                centre - du + dv,
            ]
            .map(|c| (pose * c).to_array());
            self.quad(corners, (pose.rotation * n).to_array(), colour);
        }
    }

    /// A cylinder along the local z axis (URDF's convention), placed by `pose`.
    pub fn cylinder(&mut self, pose: &Pose, radius: f32, length: f32, colour: [f32; 4]) {
        let segments = 24;
        // The last segment ends where the first begins, exactly: the surface is closed.
        let ring = |i: usize| {
            let a = (i % segments) as f32 / segments as f32 * TAU;
            Vector::new(a.cos(), a.sin(), 0.0)
        };
        let half = length / 2.0;
        for i in 0..segments {
            let (a, b) = (ring(i), ring(i + 1));
            let p = |d: Vector, z: f32| (pose * (d * radius + Vector::Z * z)).to_array();
            let n = |d: Vector| (pose.rotation * d).to_array();
            self.triangle(
                [p(a, -half), p(b, -half), p(b, half)],
                n((a + b) * 0.5),
                colour,
            );
            self.triangle(
                [p(a, -half), p(b, half), p(a, half)],
                n((a + b) * 0.5),
                colour,
            );
            let top = (pose * (Vector::Z * half)).to_array();
            let bottom = (pose * (-Vector::Z * half)).to_array();
            self.triangle([top, p(a, half), p(b, half)], n(Vector::Z), colour);
            self.triangle([bottom, p(b, -half), p(a, -half)], n(-Vector::Z), colour);
        }
    }

    /// A sphere (latitude-longitude), placed by `pose`, its centre offset `z` along local z.
    pub fn sphere(&mut self, pose: &Pose, radius: f32, z: f32, colour: [f32; 4]) {
        let (rings, segments) = (8, 16);
        // The last segment ends where the first begins and the poles are points, exactly: the
        // surface is closed.
        let point = |i: usize, j: usize| {
            if i == rings {
                return -Vector::Z;
            }
            let theta = i as f32 / rings as f32 * std::f32::consts::PI;
            let phi = (j % segments) as f32 / segments as f32 * TAU;
            Vector::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            )
        };
        for i in 0..rings {
            for j in 0..segments {
                let d = [
                    point(i, j),
                    point(i + 1, j),
                    point(i + 1, j + 1),
                    point(i, j + 1),
                ];
                let p = d.map(|d| (pose * (d * radius + Vector::Z * z)).to_array());
                let n = (pose.rotation * (d[0] + d[2]).normalize_or_zero()).to_array();
                self.quad(p, n, colour);
            }
        }
    }

    /// A polyline drawn on the plane z as a stroke of `pen` (see [`stroke`]).
    pub fn stroke(&mut self, points: &[Point], pen: &Pen, z: f32, colour: [f32; 4]) {
        let points: Vec<Vec2> = points.iter().map(|&p| to_vec2(p)).collect();
        let mut triangles = Vec::new();
        pen.polyline(&points, &mut triangles);
        self.flat(&triangles, z, colour);
    }

    /// Triangles of the ground plane laid at height z, facing up.
    pub fn flat(&mut self, triangles: &[[Vec2; 3]], z: f32, colour: [f32; 4]) {
        for t in triangles {
            self.triangle(t.map(|p| [p.x, p.y, z]), [0.0, 0.0, 1.0], colour);
        }
    }

    /// A straight bar on the plane z from `a` to `b`, `width` wide, reaching half a width past
    /// both ends: the sides of outlines and marks, whose corners it closes square.
    pub fn bar(&mut self, a: Point, b: Point, width: f32, z: f32, colour: [f32; 4]) {
        let (a, b) = ([a[0] as f32, a[1] as f32], [b[0] as f32, b[1] as f32]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = dx.hypot(dy);
        if length < 1e-6 {
            return;
        }
        let h = width / 2.0;
        let (ux, uy) = (dx / length * h, dy / length * h);
        let (nx, ny) = (-uy, ux);
        self.quad(
            [
                [a[0] - ux - nx, a[1] - uy - ny, z],
                [b[0] + ux - nx, b[1] + uy - ny, z],
                [b[0] + ux + nx, b[1] + uy + ny, z],
                [a[0] - ux + nx, a[1] - uy + ny, z],
            ],
            [0.0, 0.0, 1.0],
            colour,
        );
    }

    /// A triangle mesh placed by `pose`, in `colour` where the mesh has no colours of its own.
    pub fn mesh(&mut self, pose: &Pose, mesh: &mesh::TriMesh, colour: [f32; 4]) {
        for t in mesh.indices.chunks_exact(3) {
            for &i in t {
                let i = i as usize;
                let colour = mesh
                    .colours
                    .get(i)
                    .map_or(colour, |&[r, g, b]| [r, g, b, colour[3]]);
                self.vertices.push(Vertex {
                    position: (pose * Vector::from_array(mesh.positions[i])).to_array(),
                    normal: (pose.rotation * Vector::from_array(mesh.normals[i])).to_array(),
                    colour,
                });
            }
        }
    }
}

/// Colour with a material tag.
pub fn tagged(rgb: [u8; 3], material: f32) -> [f32; 4] {
    let [r, g, b] = linear(rgb);
    [r, g, b, material]
}

/// Heights of the flat layers on the ground, low to high, so none fights another.
pub mod layer {
    pub const MUD: f32 = 0.004;
    pub const PATH: f32 = 0.008;
    pub const MARKER: f32 = 0.012;
    pub const TRACE: f32 = 0.016;
    /// Run markers on the map, above every trace.
    pub const RUN_MARKER: f32 = 0.1;
    /// The goal on the map, above every robot (which lie below 0.2).
    pub const MAP_GOAL: f32 = 0.25;
}

/// How wide the planned path is drawn in the chase views (m).
pub const PATH_WIDTH_M: f32 = 0.12;
/// How far the round parts of a stroke in the chase views may stand out past its width (m).
pub const STROKE_TOLERANCE_M: f32 = 0.004;

/// A pen for lines on a map panel at `m_per_px`: round parts within a quarter of a pixel.
pub fn map_pen(width_m: f32, m_per_px: f32) -> Pen {
    Pen::new(width_m, 0.25 * m_per_px)
}

/// How opaque MPPI's sampled trajectories are drawn, and its optimal one.
pub const SAMPLE_OPACITY: [f32; 2] = [0.4, 0.9];

/// MPPI's trajectories of one tick as translucent strokes: the samples with `pens[0]`, the
/// optimal one with `pens[1]` (their vertices for the translucent pipeline: the normal's x
/// is the opacity).
pub fn mppi_samples(
    b: &mut MeshBuilder,
    samples: &crate::control::MppiSamples,
    pens: [&Pen; 2],
    z: f32,
    colour: [f32; 4],
) {
    let as_points = |line: &[[f32; 2]]| -> Vec<Point> {
        line.iter()
            .map(|p| [f64::from(p[0]), f64::from(p[1])])
            .collect()
    };
    let lines = samples
        .sampled
        .chunks(samples.steps.max(1))
        .map(|line| (line, 0))
        .chain([(&samples.optimal[..], 1)]);
    for (line, kind) in lines {
        let start = b.vertices.len();
        b.stroke(
            &as_points(line),
            pens[kind],
            z + 0.001 * kind as f32,
            colour,
        );
        for v in &mut b.vertices[start..] {
            v.normal = [SAMPLE_OPACITY[kind], 0.0, 1.0];
        }
    }
}

/// A planar point as the renderer's f32 vector.
pub fn to_vec2(p: Point) -> Vec2 {
    Vec2::new(p[0] as f32, p[1] as f32)
}

/// A planned path as the orange stroke on the ground, at the chase views' `scale`.
pub fn path_ribbon(waypoints: &[Point], scale: f32) -> Vec<Vertex> {
    let mut b = MeshBuilder::default();
    let pen = Pen::new(PATH_WIDTH_M * scale, STROKE_TOLERANCE_M * scale);
    b.stroke(waypoints, &pen, layer::PATH, tagged(palette::PATH, UNLIT));
    b.vertices
}

/// The world the chase cameras see: ground, walls (merged into boxes), mud, the planned path,
/// start and goal markers, and a flag over the goal; what is not the world's own (the path's
/// width, the markers, the flag) at the chase views' `scale`.
pub fn static_world(plan: &Plan, wall_height_m: f32, scale: f32) -> Vec<Vertex> {
    let mut b = MeshBuilder::default();
    let [x0, y0, x1, y1] = plan.bounds_m().map(|v| v as f32);
    let margin = 60.0;
    b.ground_rect(
        [x0 - margin, y0 - margin],
        [x1 + margin, y1 + margin],
        0.0,
        tagged(palette::GROUND, GROUND),
    );
    cells(&mut b, plan, wall_height_m, 0.0);
    b.vertices.extend(path_ribbon(&plan.waypoints, scale));
    markers(&mut b, plan, (0.6 * scale, 1.0 * scale), (0.0, 0.0));
    // A pole with a flag over the goal, so the chase cameras see it from afar.
    let [gx, gy] = plan.goal().map(|v| v as f32);
    let s = scale;
    let pole = Pose::from_translation(Vector::new(gx, gy, 0.75 * s));
    b.cuboid(
        &pole,
        [0.06 * s, 0.06 * s, 1.5 * s],
        tagged(palette::WALL, LIT),
    );
    let flag = Pose::from_translation(Vector::new(gx + 0.25 * s, gy, 1.32 * s));
    b.cuboid(
        &flag,
        [0.5 * s, 0.02 * s, 0.32 * s],
        tagged(palette::GOAL, LIT),
    );
    b.vertices
}

/// What casts the walls' shadows: the walls' boxes alone.
pub fn wall_casters(plan: &Plan, wall_height_m: f32) -> Vec<Vertex> {
    let mut b = MeshBuilder::default();
    walls(&mut b, plan, wall_height_m, 0.0);
    b.vertices
}

/// Walls as boxes and mud as patches, adjacent cells merged; every wall at least `min_side_m`
/// wide and deep (on the map panel, a pixel: so one-cell walls of a fine map stay visible).
fn cells(b: &mut MeshBuilder, plan: &Plan, wall_height_m: f32, min_side_m: f32) {
    walls(b, plan, wall_height_m, min_side_m);
    for rect in plan.grid.rects_of(Cell::Mud) {
        let [x0, y0, x1, y1] = plan
            .grid
            .rect_extent(rect, plan.cell_size_m)
            .map(|v| v as f32);
        b.ground_rect([x0, y0], [x1, y1], layer::MUD, tagged(palette::MUD, LIT));
    }
}

/// The walls as boxes, adjacent cells merged, each at least `min_side_m` wide and deep.
fn walls(b: &mut MeshBuilder, plan: &Plan, wall_height_m: f32, min_side_m: f32) {
    let extent = |rect| {
        plan.grid
            .rect_extent(rect, plan.cell_size_m)
            .map(|v| v as f32)
    };
    let widen = |low: f32, high: f32| {
        let grow = ((min_side_m - (high - low)) / 2.0).max(0.0);
        (low - grow, high + grow)
    };
    for rect in plan.grid.rects_of(Cell::Wall) {
        let [x0, y0, x1, y1] = extent(rect);
        let ((x0, x1), (y0, y1)) = (widen(x0, x1), widen(y0, y1));
        let centre = Vector::new((x0 + x1) / 2.0, (y0 + y1) / 2.0, wall_height_m / 2.0);
        b.cuboid(
            &Pose::from_translation(centre),
            [x1 - x0, y1 - y0, wall_height_m],
            tagged(palette::WALL, LIT),
        );
    }
}

/// The start (a green square `start_m` wide) and the goal (a red square `goal_m` wide), `lift`
/// above their usual layer.
fn markers(
    b: &mut MeshBuilder,
    plan: &Plan,
    (start_m, goal_m): (f32, f32),
    (start_lift, goal_lift): (f32, f32),
) {
    let square = |b: &mut MeshBuilder, p: Point, side: f32, lift: f32, colour| {
        let (x, y, s) = (p[0] as f32, p[1] as f32, side / 2.0);
        b.ground_rect([x - s, y - s], [x + s, y + s], lift + layer::MARKER, colour);
    };
    square(
        b,
        plan.waypoints[0],
        start_m,
        start_lift,
        tagged(palette::START, UNLIT),
    );
    square(
        b,
        plan.goal(),
        goal_m,
        goal_lift,
        tagged(palette::GOAL, UNLIT),
    );
}

/// Lines on the map panel are at least this many pixels wide.
pub const MAP_LINE_PX: f32 = 3.0;
/// The start and goal markers on the map panel are at least this many pixels wide.
pub const MAP_MARKER_PX: f32 = 9.0;

/// How far above its usual layer the map panel draws what lies on the ground (m): above the
/// walls, so that a line wider in pixels than the gap beside a wall is never hidden by it.
pub fn map_lift(wall_height_m: f32) -> f32 {
    wall_height_m + 0.01
}

/// The world the map panel shows at `m_per_px` metres a pixel: as [`static_world`] seen from
/// above, but with the path at least [`MAP_LINE_PX`] wide, the markers at least
/// [`MAP_MARKER_PX`], both above the walls, the map's boundary outlined, and no flag (at least
/// as wide as the chase views draw them at `scale`).
pub fn map_world(plan: &Plan, wall_height_m: f32, m_per_px: f32, scale: f32) -> Vec<Vertex> {
    let mut b = MeshBuilder::default();
    let [x0, y0, x1, y1] = plan.bounds_m().map(|v| v as f32);
    let margin = (x1 - x0).max(y1 - y0);
    b.ground_rect(
        [x0 - margin, y0 - margin],
        [x1 + margin, y1 + margin],
        0.0,
        tagged(palette::GROUND, GROUND),
    );
    cells(&mut b, plan, wall_height_m, m_per_px);
    let lift = map_lift(wall_height_m);
    let line = MAP_LINE_PX * m_per_px;
    b.stroke(
        &plan.waypoints,
        &map_pen(line.max(PATH_WIDTH_M * scale), m_per_px),
        lift + layer::PATH,
        tagged(palette::PATH, UNLIT),
    );
    let marker = MAP_MARKER_PX * m_per_px;
    // The start above the end crosses and under the traces; the goal above every robot too, so
    // it stays in sight when a robot ends on it.
    markers(
        &mut b,
        plan,
        (marker.max(0.6 * scale), marker.max(1.0 * scale)),
        (lift + 0.003, lift + layer::MAP_GOAL),
    );
    // The boundary, drawn just outside the map so it covers none of it.
    let edge = (2.0 * m_per_px).max(0.05);
    let d = edge / 2.0;
    let outline = [
        [x0 - d, y0 - d],
        [x1 + d, y0 - d],
        [x1 + d, y1 + d],
        [x0 - d, y1 + d],
        [x0 - d, y0 - d],
    ];
    let outline: Vec<Point> = outline
        .iter()
        .map(|p| [f64::from(p[0]), f64::from(p[1])])
        .collect();
    for pair in outline.windows(2) {
        b.bar(
            pair[0],
            pair[1],
            edge,
            layer::MARKER,
            tagged(palette::EDGE, UNLIT),
        );
    }
    b.vertices
}

/// A robot on the map at `pose` (x, y, yaw), flat, at `z` above every trace: its footprint
/// (`size`: length, width) in the Husky's black with its yellow top plate, a white wedge at the
/// front for its heading, and around it a ring in its run's `colour`, `ring` ring widths out, so
/// that runs standing on one spot show as nested rings.
pub fn map_robot(
    b: &mut MeshBuilder,
    pose: [f32; 3],
    size: [f32; 2],
    ring_width: f32,
    ring: usize,
    z: f32,
    colour: [f32; 4],
) {
    let [x, y, yaw] = pose;
    let (sin, cos) = yaw.sin_cos();
    let at = |f: f32, s: f32, z: f32| [x + f * cos - s * sin, y + f * sin + s * cos, z];
    let up = [0.0, 0.0, 1.0];
    let rect = |b: &mut MeshBuilder, (l, w): (f32, f32), z: f32, colour: [f32; 4]| {
        b.quad(
            [at(l, w, z), at(-l, w, z), at(-l, -w, z), at(l, -w, z)],
            up,
            colour,
        );
    };
    let (l, w) = (size[0] / 2.0, size[1] / 2.0);
    // The first ring hugs the body; each further one stands a width further out.
    let out = ring_width * (2.0 * ring as f32 + 0.5);
    outline(
        b,
        pose,
        [size[0] + 2.0 * out, size[1] + 2.0 * out],
        ring_width,
        z,
        colour,
    );
    rect(b, (l, w), z + 0.001, tagged(palette::ROBOT_BODY, UNLIT));
    rect(
        b,
        (l * 0.6, w * 0.75),
        z + 0.002,
        tagged(palette::ROBOT_PLATE, UNLIT),
    );
    let heading = tagged(palette::ROBOT_HEADING, UNLIT);
    b.triangle(
        [
            at(l, 0.0, z + 0.003),
            at(l * 0.35, w * 0.5, z + 0.003),
            at(l * 0.35, -w * 0.5, z + 0.003),
        ],
        up,
        heading,
    );
}

/// A flag on a mast behind a robot at `pose` (x, y, yaw): the run's colour, high enough to be
/// seen over any robot in a chase view (at the chase views' `scale`).
pub fn flag(b: &mut MeshBuilder, pose: [f32; 3], colour: [f32; 4], scale: f32) {
    let [x, y, yaw] = pose;
    let s = scale;
    let (sin, cos) = yaw.sin_cos();
    let (mx, my) = (x - 0.3 * s * cos, y - 0.3 * s * sin);
    let rotation = rapier3d::math::Rotation::from_rotation_z(yaw);
    let mast = Pose::from_parts(Vector::new(mx, my, 0.55 * s), rotation);
    b.cuboid(
        &mast,
        [0.03 * s, 0.03 * s, 1.1 * s],
        tagged(palette::EDGE, LIT),
    );
    let cloth = Pose::from_parts(
        Vector::new(mx - 0.2 * s * cos, my - 0.2 * s * sin, 0.98 * s),
        rotation,
    );
    b.cuboid(&cloth, [0.4 * s, 0.03 * s, 0.24 * s], colour);
}

/// The outline of a `footprint` (length, width) box at `pose` (x, y, yaw), lines `width` wide:
/// where a run believes its robot is.
pub fn outline(
    b: &mut MeshBuilder,
    pose: [f32; 3],
    footprint: [f32; 2],
    width: f32,
    z: f32,
    colour: [f32; 4],
) {
    let [x, y, yaw] = pose;
    let (sin, cos) = yaw.sin_cos();
    let (l, w) = (footprint[0] / 2.0, footprint[1] / 2.0);
    let at = |f: f32, s: f32| {
        [
            f64::from(x + f * cos - s * sin),
            f64::from(y + f * sin + s * cos),
        ]
    };
    let corners = [at(l, w), at(-l, w), at(-l, -w), at(l, -w), at(l, w)];
    for pair in corners.windows(2) {
        b.bar(pair[0], pair[1], width, z, colour);
    }
}

/// An X on the ground centred on `p`, `size` across, lines `width` wide.
pub fn cross(b: &mut MeshBuilder, p: Point, size: f32, width: f32, z: f32, colour: [f32; 4]) {
    let h = f64::from(size / 2.0);
    b.bar([p[0] - h, p[1] - h], [p[0] + h, p[1] + h], width, z, colour);
    b.bar([p[0] - h, p[1] + h], [p[0] + h, p[1] - h], width, z, colour);
}

/// One visual of one link, ready to be posed.
#[derive(Debug, Clone)]
pub struct LinkPart {
    pub link: usize,
    /// Vertices in the link frame.
    pub vertices: Vec<Vertex>,
    /// A closed solid seen from outside ([`super::solid::is_closed_solid`]): its back faces
    /// need not be drawn.
    pub solid: bool,
}

/// The robot's visuals as meshes in their link frames, the closed solids first (in link order
/// within each kind); a mesh of more than [`MAX_MESH_TRIANGLES`] is drawn simplified to that
/// many. A mesh that cannot be read becomes a small magenta box, and a warning names it.
pub fn robot_parts(model: &RobotModel) -> (Vec<LinkPart>, Vec<String>) {
    let mut parts = Vec::new();
    let mut warnings = Vec::new();
    for (link_index, link) in model.links.iter().enumerate() {
        let mut b = MeshBuilder::default();
        for visual in &link.visuals {
            let [r, g, bl, _] = visual.colour;
            let colour = [r, g, bl, LIT];
            let pose = &visual.origin;
            match &visual.geometry {
                Geometry::Box { size } => b.cuboid(pose, *size, colour),
                Geometry::Cylinder { radius, length } => b.cylinder(pose, *radius, *length, colour),
                Geometry::Sphere { radius } => b.sphere(pose, *radius, 0.0, colour),
                Geometry::Capsule { radius, length } => {
                    b.cylinder(pose, *radius, *length, colour);
                    b.sphere(pose, *radius, length / 2.0, colour);
                    b.sphere(pose, *radius, -length / 2.0, colour);
                }
                Geometry::Mesh { path, scale } => match mesh::load_mesh(path) {
                    Ok(m) => {
                        let m = simplified(m.scaled(*scale), MAX_MESH_TRIANGLES);
                        b.mesh(pose, &m, colour)
                    }
                    Err(e) => {
                        warnings.push(format!(
                            "link `{}`: {e}; drawn as a magenta placeholder of its collision size",
                            link.name
                        ));
                        placeholder(&mut b, link, pose);
                    }
                },
            }
        }
        if !b.vertices.is_empty() {
            parts.push(LinkPart {
                link: link_index,
                solid: super::solid::is_closed_solid(&b.vertices),
                vertices: b.vertices,
            });
        }
    }
    parts.sort_by_key(|part| !part.solid);
    (parts, warnings)
}

/// A magenta stand-in for a visual that could not be read: the link's collision shapes (a box,
/// cylinder or sphere as they are; a collision mesh as a 0.2 m box), or a 0.2 m box where the
/// link has none.
fn placeholder(b: &mut MeshBuilder, link: &crate::model::Link, visual_pose: &Pose) {
    const MAGENTA: [f32; 4] = [1.0, 0.0, 1.0, LIT];
    if link.collisions.is_empty() {
        b.cuboid(visual_pose, [0.2; 3], MAGENTA);
    }
    for collision in &link.collisions {
        let pose = &collision.origin;
        match collision.geometry {
            Geometry::Box { size } => b.cuboid(pose, size, MAGENTA),
            Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                b.cylinder(pose, radius, length, MAGENTA)
            }
            Geometry::Sphere { radius } => b.sphere(pose, radius, 0.0, MAGENTA),
            Geometry::Mesh { .. } => b.cuboid(pose, [0.2; 3], MAGENTA),
        }
    }
}

/// Appends the robot's parts, each link placed by `link_poses`, to `out`.
pub fn pose_robot(parts: &[LinkPart], link_poses: &[Pose], out: &mut Vec<Vertex>) {
    for part in parts {
        let pose = link_poses.get(part.link).copied().unwrap_or(Pose::IDENTITY);
        out.extend(part.vertices.iter().map(|v| Vertex {
            position: (pose * Vector::from_array(v.position)).to_array(),
            normal: (pose.rotation * Vector::from_array(v.normal)).to_array(),
            colour: v.colour,
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_through_linear() {
        for c in [0u8, 10, 128, 200, 255] {
            let l = linear([c, c, c])[0];
            let back = if l <= 0.0031308 {
                l * 12.92
            } else {
                1.055 * l.powf(1.0 / 2.4) - 0.055
            };
            assert_eq!((back * 255.0).round() as u8, c);
        }
    }

    #[test]
    fn primitives_make_closed_triangle_lists() {
        let mut b = MeshBuilder::default();
        b.cuboid(&Pose::IDENTITY, [1.0, 2.0, 3.0], [1.0; 4]);
        assert_eq!(b.vertices.len(), 36);
        let max_z = b
            .vertices
            .iter()
            .map(|v| v.position[2])
            .fold(f32::MIN, f32::max);
        assert_eq!(max_z, 1.5);
        b.cylinder(&Pose::IDENTITY, 0.5, 1.0, [1.0; 4]);
        assert_eq!(b.vertices.len() % 3, 0);
    }

    #[test]
    fn the_worlds_face_the_way_their_normals_point() {
        // The worlds are drawn with back faces culled: every triangle must be counter-clockwise
        // seen from its normal's side, or it would vanish.
        let scenario = crate::scenario::Scenario::article().unwrap();
        let plan = Plan::from_scenario(&scenario).unwrap();
        for (name, world) in [
            ("chase", static_world(&plan, 1.0, 1.0)),
            ("map", map_world(&plan, 1.0, 0.05, 1.0)),
        ] {
            assert!(!world.is_empty());
            for t in world.chunks_exact(3) {
                let [a, b, c] = [0, 1, 2].map(|i| Vector::from_array(t[i].position));
                let facing = (b - a).cross(c - a).dot(Vector::from_array(t[0].normal));
                assert!(facing > 0.0, "{name}: a triangle faces away: {t:?}");
            }
        }
    }

    #[test]
    fn husky_parts_load_without_warnings() {
        let model = RobotModel::builtin_husky().unwrap();
        let (parts, warnings) = robot_parts(&model);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert!(
            parts.len() >= 8,
            "chassis, plate, rail, bumpers, four wheels"
        );
    }
}
