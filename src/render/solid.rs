//! Whether a triangle soup is a closed solid seen from outside: then its back faces are always
//! hidden behind its front faces, and the adapter may skip them (on a CPU adapter, half of a
//! robot's triangles). Meshes as their makers publish them are often open or wound either way;
//! those keep both sides.

use std::collections::HashMap;

use super::geometry::Vertex;

/// True when every triangle's edges are matched, each by an edge running the other way (the
/// surface is closed and consistently wound), and every connected piece encloses a positive
/// volume by its winding (counter-clockwise seen from outside). Corners are the same point only
/// where their coordinates are the same numbers.
pub(super) fn is_closed_solid(vertices: &[Vertex]) -> bool {
    if vertices.is_empty() || !vertices.len().is_multiple_of(3) {
        return false;
    }
    let mut ids: HashMap<[u32; 3], usize> = HashMap::new();
    let corners: Vec<usize> = vertices
        .iter()
        .map(|v| {
            let next = ids.len();
            // −0 and +0 are one point.
            *ids.entry(v.position.map(|c| (c + 0.0).to_bits()))
                .or_insert(next)
        })
        .collect();
    // Directed edges: +1 one way, −1 the other; a closed, consistently wound surface sums to 0
    // on every pair of corners.
    let mut edges: HashMap<(usize, usize), i32> = HashMap::new();
    let mut pieces = Pieces::new(ids.len());
    for t in corners.chunks_exact(3) {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if a == b {
                continue;
            }
            let (key, sign) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
            *edges.entry(key).or_insert(0) += sign;
        }
        pieces.join(t[0], t[1]);
        pieces.join(t[1], t[2]);
    }
    if edges.values().any(|&n| n != 0) {
        return false;
    }
    let mut volumes: HashMap<usize, f64> = HashMap::new();
    for (t, corners) in vertices.chunks_exact(3).zip(corners.chunks_exact(3)) {
        let [a, b, c] = [0, 1, 2].map(|i| t[i].position.map(f64::from));
        let triple = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        *volumes.entry(pieces.root(corners[0])).or_insert(0.0) += triple / 6.0;
    }
    volumes.values().all(|&v| v > 0.0)
}

/// Which corners are joined by triangles (a union–find).
struct Pieces {
    parent: Vec<usize>,
}

impl Pieces {
    fn new(n: usize) -> Self {
        Pieces {
            parent: (0..n).collect(),
        }
    }

    fn root(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    fn join(&mut self, a: usize, b: usize) {
        let (a, b) = (self.root(a), self.root(b));
        self.parent[a] = b;
    }
}

#[cfg(test)]
mod tests {
    use rapier3d::math::{Pose, Vector};

    use super::*;
    use crate::render::geometry::MeshBuilder;

    fn flipped(vertices: &[Vertex]) -> Vec<Vertex> {
        vertices
            .chunks_exact(3)
            .flat_map(|t| [t[0], t[2], t[1]])
            .collect()
    }

    #[test]
    fn the_builders_primitives_are_closed_solids() {
        let mut b = MeshBuilder::default();
        b.cuboid(&Pose::IDENTITY, [1.0, 2.0, 3.0], [1.0; 4]);
        assert!(is_closed_solid(&b.vertices));
        let mut c = MeshBuilder::default();
        c.cylinder(&Pose::IDENTITY, 0.5, 1.0, [1.0; 4]);
        assert!(is_closed_solid(&c.vertices));
        let mut d = MeshBuilder::default();
        let turned = Pose::from_parts(
            Vector::new(0.3, -1.2, 0.4),
            rapier3d::math::Rotation::from_rotation_x(0.7),
        );
        d.sphere(&turned, 0.25, 0.1, [1.0; 4]);
        d.cylinder(&turned, 0.1, 0.3, [1.0; 4]);
        assert!(is_closed_solid(&d.vertices));
        // Two apart, one of them turned inside out: not a solid seen from outside.
        let mut two = b.vertices.clone();
        let mut far = MeshBuilder::default();
        far.cuboid(
            &Pose::from_translation(Vector::new(5.0, 0.0, 0.0)),
            [1.0; 3],
            [1.0; 4],
        );
        two.extend(far.vertices.iter().copied());
        assert!(is_closed_solid(&two));
        b.vertices.extend(flipped(&far.vertices));
        assert!(!is_closed_solid(&b.vertices));
    }

    #[test]
    fn open_or_inside_out_surfaces_are_not() {
        let mut b = MeshBuilder::default();
        b.cuboid(&Pose::IDENTITY, [1.0; 3], [1.0; 4]);
        assert!(!is_closed_solid(&flipped(&b.vertices)));
        // A box without its last face.
        assert!(!is_closed_solid(&b.vertices[..30]));
        // One face wound the other way.
        let mut odd = b.vertices.clone();
        odd.swap(1, 2);
        assert!(!is_closed_solid(&odd));
        assert!(!is_closed_solid(&[]));
    }

    #[test]
    fn the_builtin_husky_is_solid_throughout() {
        let model = crate::model::RobotModel::builtin_husky().expect("builtin Husky");
        let (parts, warnings) = crate::render::geometry::robot_parts(&model);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert!(!parts.is_empty());
        for part in &parts {
            assert!(part.solid, "link {} is not a closed solid", part.link);
        }
    }
}
