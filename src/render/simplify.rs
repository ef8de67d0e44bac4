//! A robot's meshes at the detail its chase views show: a mesh with more triangles than a budget
//! is simplified by vertex clustering (vertices in one cell of a grid over the mesh merge into
//! their mean; triangles that collapse are dropped), the grid coarsened until the mesh fits.
//! Makers publish meshes of tens of thousands of triangles per part (a TurtleBot3 tire has
//! 21,670) that a 480-pixel panel draws a few hundred pixels across, and a CPU adapter pays for
//! every one of them in every view and the shadow map. Deterministic: the same mesh always gives
//! the same triangles.

use std::collections::HashMap;

use crate::model::mesh::TriMesh;

/// The most triangles one visual mesh is drawn with: a few hundred pixels across, a part shows
/// no more (the builtin Husky's largest part, its wheel, has 256 faces, so its frames are
/// untouched).
pub const MAX_MESH_TRIANGLES: usize = 800;

/// `mesh` with at most `budget` triangles, or as it is where it has no more. The grid starts
/// at 1/256 of the mesh's largest side and halves its resolution until the mesh fits (at 1/4 it
/// stops, whatever is left).
pub fn simplified(mesh: TriMesh, budget: usize) -> TriMesh {
    if mesh.triangle_count() <= budget || mesh.positions.is_empty() {
        return mesh;
    }
    let (mut low, mut high) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in &mesh.positions {
        for k in 0..3 {
            low[k] = low[k].min(p[k]);
            high[k] = high[k].max(p[k]);
        }
    }
    let extent = (0..3).map(|k| high[k] - low[k]).fold(0.0f32, f32::max);
    let mut divisions = 256u32;
    loop {
        let clustered = cluster(&mesh, low, extent / divisions as f32);
        if clustered.triangle_count() <= budget || divisions <= 4 {
            return clustered;
        }
        divisions /= 2;
    }
}

/// A cell's sums of positions, normals and colours, and how many vertices it holds.
type Sums = ([f32; 3], [f32; 3], [f32; 3], f32);

/// The mesh with its vertices merged per cell of side `cell` from `origin`.
fn cluster(mesh: &TriMesh, origin: [f32; 3], cell: f32) -> TriMesh {
    let key = |p: [f32; 3]| {
        let q = |k: usize| ((p[k] - origin[k]) / cell).floor() as i32;
        (q(0), q(1), q(2))
    };
    // Each cell's new index, in order of first appearance, and its sums.
    let mut index: HashMap<(i32, i32, i32), u32> = HashMap::new();
    let mut sums: Vec<Sums> = Vec::new();
    let coloured = mesh.colours.len() == mesh.positions.len();
    let remap: Vec<u32> = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let next = sums.len() as u32;
            let id = *index.entry(key(p)).or_insert(next);
            if id == next {
                sums.push(([0.0; 3], [0.0; 3], [0.0; 3], 0.0));
            }
            let s = &mut sums[id as usize];
            let n = mesh.normals.get(i).copied().unwrap_or([0.0, 0.0, 1.0]);
            let c = if coloured { mesh.colours[i] } else { [0.0; 3] };
            for k in 0..3 {
                s.0[k] += p[k];
                s.1[k] += n[k];
                s.2[k] += c[k];
            }
            s.3 += 1.0;
            id
        })
        .collect();
    let mut indices = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| remap[t[k] as usize]);
        if a == b || b == c || a == c {
            continue;
        }
        // One triangle per oriented set of corners.
        let start = if a < b && a < c {
            [a, b, c]
        } else if b < c {
            [b, c, a]
        } else {
            [c, a, b]
        };
        if seen.insert(start) {
            indices.extend_from_slice(&[a, b, c]);
        }
    }
    let mean = |v: [f32; 3], n: f32| v.map(|x| x / n);
    let normal = |v: [f32; 3]| {
        let length = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if length > 0.0 {
            v.map(|x| x / length)
        } else {
            [0.0, 0.0, 1.0]
        }
    };
    TriMesh {
        positions: sums.iter().map(|s| mean(s.0, s.3)).collect(),
        normals: sums.iter().map(|s| normal(s.1)).collect(),
        colours: if coloured {
            sums.iter().map(|s| mean(s.2, s.3)).collect()
        } else {
            Vec::new()
        },
        indices,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit sphere of `rings` × `segments` quads, each two triangles.
    fn sphere(rings: usize, segments: usize) -> TriMesh {
        let mut positions = Vec::new();
        for r in 0..=rings {
            let phi = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..segments {
                let theta = std::f32::consts::TAU * s as f32 / segments as f32;
                positions.push([phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos()]);
            }
        }
        let mut indices = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let i = |r: usize, s: usize| (r * segments + s % segments) as u32;
                indices.extend([i(r, s), i(r + 1, s), i(r + 1, s + 1)]);
                indices.extend([i(r, s), i(r + 1, s + 1), i(r, s + 1)]);
            }
        }
        TriMesh {
            normals: positions.clone(),
            positions,
            indices,
            colours: Vec::new(),
        }
    }

    #[test]
    fn a_mesh_within_the_budget_is_untouched() {
        let mesh = sphere(10, 20);
        assert_eq!(simplified(mesh.clone(), 400), mesh);
    }

    #[test]
    fn a_dense_mesh_fits_the_budget_and_keeps_its_shape() {
        let mesh = sphere(200, 200);
        assert_eq!(mesh.triangle_count(), 80_000);
        let small = simplified(mesh, 2000);
        assert!(
            small.triangle_count() <= 2000 && small.triangle_count() > 200,
            "{}",
            small.triangle_count()
        );
        // Every vertex stays near the unit sphere, and the normals are unit vectors.
        for (p, n) in small.positions.iter().zip(&small.normals) {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((0.9..=1.0001).contains(&r), "{r}");
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((l - 1.0).abs() < 1e-4);
        }
        assert!(
            small
                .indices
                .iter()
                .all(|&i| (i as usize) < small.positions.len())
        );
        // The same mesh, the same result.
        assert_eq!(simplified(sphere(200, 200), 2000), small);
    }
}
