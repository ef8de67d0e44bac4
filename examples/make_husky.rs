//! Writes the visual meshes of pathreel's own Husky model (`assets/husky/meshes/*.obj`).
//!
//! Run with `cargo run --example make_husky`; the output is committed, so this is only needed after
//! changing the shapes. Each mesh is in its URDF link's frame (metres, x forward, y left, z up) and
//! carries flat normals.

use std::f32::consts::TAU;
use std::fmt::Write as _;
use std::path::Path;

type V3 = [f32; 3];

/// A triangle soup with one normal per face.
#[derive(Default)]
struct Mesh {
    triangles: Vec<[V3; 3]>,
}

impl Mesh {
    fn quad(&mut self, a: V3, b: V3, c: V3, d: V3) {
        self.triangles.push([a, b, c]);
        self.triangles.push([a, c, d]);
    }

    /// An axis-aligned box from `min` to `max`.
    fn cuboid(&mut self, min: V3, max: V3) {
        let [x0, y0, z0] = min;
        let [x1, y1, z1] = max;
        let p = |x, y, z| [x, y, z];
        self.quad(p(x1, y0, z0), p(x1, y1, z0), p(x1, y1, z1), p(x1, y0, z1)); // +x
        self.quad(p(x0, y1, z0), p(x0, y0, z0), p(x0, y0, z1), p(x0, y1, z1)); // -x
        self.quad(p(x1, y1, z0), p(x0, y1, z0), p(x0, y1, z1), p(x1, y1, z1)); // +y
        self.quad(p(x0, y0, z0), p(x1, y0, z0), p(x1, y0, z1), p(x0, y0, z1)); // -y
        self.quad(p(x0, y0, z1), p(x1, y0, z1), p(x1, y1, z1), p(x0, y1, z1)); // +z
        self.quad(p(x0, y1, z0), p(x1, y1, z0), p(x1, y0, z0), p(x0, y0, z0)); // -z
    }

    /// A prism along y whose cross-section in the x-z plane is the closed polygon `outline`
    /// (either way round), from y0 to y1, its faces wound counter-clockwise seen from outside.
    fn prism_y(&mut self, outline: &[[f32; 2]], y0: f32, y1: f32) {
        let (y0, y1) = (y0.min(y1), y0.max(y1));
        // Twice the outline's signed area in the x-z plane (positive: counter-clockwise seen
        // from -y, as x runs right and z up): the sides and caps below are wound for that way.
        let n = outline.len();
        let area: f32 = (0..n)
            .map(|i| {
                let ([ax, az], [bx, bz]) = (outline[i], outline[(i + 1) % n]);
                ax * bz - bx * az
            })
            .sum();
        let reversed: Vec<[f32; 2]>;
        let outline = if area < 0.0 {
            reversed = outline.iter().rev().copied().collect();
            &reversed[..]
        } else {
            outline
        };
        let centre = outline
            .iter()
            .fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
        let centre = [centre[0] / n as f32, centre[1] / n as f32];
        for i in 0..n {
            let [ax, az] = outline[i];
            let [bx, bz] = outline[(i + 1) % n];
            // Side wall.
            self.quad([ax, y1, az], [bx, y1, bz], [bx, y0, bz], [ax, y0, az]);
            // Caps (fans from the centre).
            self.triangles
                .push([[centre[0], y1, centre[1]], [bx, y1, bz], [ax, y1, az]]);
            self.triangles
                .push([[centre[0], y0, centre[1]], [ax, y0, az], [bx, y0, bz]]);
        }
    }

    fn to_obj(&self, name: &str) -> String {
        let mut obj = format!("# pathreel Husky: {name}\no {name}\n");
        for (i, [a, b, c]) in self.triangles.iter().enumerate() {
            let u = sub(*b, *a);
            let v = sub(*c, *a);
            let n = normalise([
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]);
            for p in [a, b, c] {
                let _ = writeln!(obj, "v {:.5} {:.5} {:.5}", p[0], p[1], p[2]);
            }
            let _ = writeln!(obj, "vn {:.5} {:.5} {:.5}", n[0], n[1], n[2]);
            let (k, m) = (3 * i + 1, i + 1);
            let _ = writeln!(obj, "f {k}//{m} {}//{m} {}//{m}", k + 1, k + 2);
        }
        obj
    }
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn normalise(v: V3) -> V3 {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-12);
    [v[0] / l, v[1] / l, v[2] / l]
}

/// A polygon around the origin in the x-z plane, counter-clockwise seen from +y.
fn ring(radius: impl Fn(usize) -> f32, count: usize) -> Vec<[f32; 2]> {
    (0..count)
        .map(|i| {
            // Seen from +y, counter-clockwise runs from +z towards +x.
            let a = i as f32 / count as f32 * TAU;
            [radius(i) * a.sin(), radius(i) * a.cos()]
        })
        .collect()
}

/// Black chassis tub with bevelled front and rear, under the top plate.
fn chassis() -> Mesh {
    let mut m = Mesh::default();
    let outline = [
        [-0.40, 0.03],
        [-0.34, -0.003],
        [0.34, -0.003],
        [0.40, 0.03],
        [0.40, 0.19],
        [-0.40, 0.19],
    ];
    m.prism_y(&outline, -0.215, 0.215);
    // Wheel arches above each wheel pair, reaching out to the wheel centre line.
    for side in [-1.0f32, 1.0] {
        let (y0, y1) = if side > 0.0 {
            (0.215, 0.2855)
        } else {
            (-0.2855, -0.215)
        };
        m.cuboid([-0.404, y0, 0.165], [0.404, y1, 0.19]);
    }
    m
}

/// Yellow top plate with a raised centre panel.
fn top_plate() -> Mesh {
    let mut m = Mesh::default();
    let outline = [[-0.406, 0.19], [0.406, 0.19], [0.39, 0.215], [-0.39, 0.215]];
    m.prism_y(&outline, -0.207, 0.207);
    m.cuboid([-0.30, -0.17, 0.215], [0.30, 0.17, 0.2243]);
    m
}

/// Dark-grey user rail: two side bars on posts, joined by cross bars (link frame at the front).
fn user_rail() -> Mesh {
    let mut m = Mesh::default();
    let t = 0.012;
    for y in [-0.2, 0.2] {
        m.cuboid([-0.5465, y - t, -t], [0.0025, y + t, 0.001]);
        for x in [-0.53, -0.27, -0.01] {
            m.cuboid([x - t, y - t, -0.054], [x + t, y + t, 0.0]);
        }
    }
    for x in [-0.5465 + t, -t] {
        m.cuboid([x - t, -0.21, -t], [x + t, 0.21, 0.001]);
    }
    m
}

/// Dark-grey bumper bar (link frame at the bumper's mounting face).
fn bumper() -> Mesh {
    let mut m = Mesh::default();
    m.cuboid([-0.075, -0.2667, -0.0129], [0.0133, 0.2667, 0.0129]);
    for y in [-0.2, 0.2] {
        m.cuboid([-0.09, y - 0.02, -0.03], [-0.06, y + 0.02, 0.03]);
    }
    m
}

/// Dark-grey treaded tyre: 16 lugs on a 0.1777 m radius, 0.1143 m wide along y.
fn wheel() -> Mesh {
    let mut m = Mesh::default();
    let lugs = 16;
    let outline = ring(|i| if (i / 2) % 2 == 0 { 0.1777 } else { 0.166 }, lugs * 4);
    m.prism_y(&outline, -0.0572, 0.0572);
    m
}

/// Light-grey hub with five spokes on both faces, so a turning wheel is visible.
fn hub() -> Mesh {
    let mut m = Mesh::default();
    for (y0, y1) in [(0.0572, 0.062), (-0.062, -0.0572)] {
        m.prism_y(&ring(|_| 0.07, 10), y0, y1);
        for k in 0..5 {
            let a = k as f32 / 5.0 * TAU;
            let (s, c) = a.sin_cos();
            let spoke = [
                [-0.012 * c, 0.012 * s],
                [0.125 * s - 0.012 * c, 0.125 * c + 0.012 * s],
                [0.125 * s + 0.012 * c, 0.125 * c - 0.012 * s],
                [0.012 * c, -0.012 * s],
            ];
            m.prism_y(&spoke, y0, y1 + 0.002f32.copysign(y1));
        }
    }
    m
}

fn main() -> std::io::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/husky/meshes");
    std::fs::create_dir_all(&dir)?;
    let meshes = [
        ("chassis", chassis()),
        ("top_plate", top_plate()),
        ("user_rail", user_rail()),
        ("bumper", bumper()),
        ("wheel", wheel()),
        ("hub", hub()),
    ];
    for (name, mesh) in meshes {
        let path = dir.join(format!("{name}.obj"));
        std::fs::write(&path, mesh.to_obj(name))?;
        println!("{} ({} triangles)", path.display(), mesh.triangles.len());
    }
    Ok(())
}
