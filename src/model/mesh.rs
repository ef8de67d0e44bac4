//! Triangle meshes from OBJ (tobj) and STL (stl_io) files, and the shipped Husky's meshes.

use std::io::Cursor;
use std::path::Path;

use crate::error::{Error, Result};

/// The shipped Husky's meshes, compiled in, by the name its URDF resolves to.
const BUILTIN_MESHES: [(&str, &str); 6] = [
    (
        "builtin:husky/meshes/chassis.obj",
        include_str!("../../assets/husky/meshes/chassis.obj"),
    ),
    (
        "builtin:husky/meshes/top_plate.obj",
        include_str!("../../assets/husky/meshes/top_plate.obj"),
    ),
    (
        "builtin:husky/meshes/user_rail.obj",
        include_str!("../../assets/husky/meshes/user_rail.obj"),
    ),
    (
        "builtin:husky/meshes/bumper.obj",
        include_str!("../../assets/husky/meshes/bumper.obj"),
    ),
    (
        "builtin:husky/meshes/wheel.obj",
        include_str!("../../assets/husky/meshes/wheel.obj"),
    ),
    (
        "builtin:husky/meshes/hub.obj",
        include_str!("../../assets/husky/meshes/hub.obj"),
    ),
];

/// An indexed triangle mesh with per-vertex normals.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals, one per position.
    pub normals: Vec<[f32; 3]>,
    /// Triangles, three indices each.
    pub indices: Vec<u32>,
}

impl TriMesh {
    /// How many triangles the mesh has.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Scales positions per axis (normals are re-derived for non-uniform scales).
    pub fn scaled(mut self, scale: [f32; 3]) -> Self {
        if scale == [1.0; 3] {
            return self;
        }
        for p in &mut self.positions {
            *p = [p[0] * scale[0], p[1] * scale[1], p[2] * scale[2]];
        }
        for n in &mut self.normals {
            *n = normalise([n[0] / scale[0], n[1] / scale[1], n[2] / scale[2]]);
        }
        self
    }

    /// One vertex per triangle corner, with the face's normal: used where a file has no normals.
    fn flat(positions: &[[f32; 3]], triangles: impl Iterator<Item = [usize; 3]>) -> Self {
        let mut mesh = TriMesh::default();
        for [a, b, c] in triangles {
            let (pa, pb, pc) = (positions[a], positions[b], positions[c]);
            let n = face_normal(pa, pb, pc);
            for p in [pa, pb, pc] {
                mesh.indices.push(mesh.positions.len() as u32);
                mesh.positions.push(p);
                mesh.normals.push(n);
            }
        }
        mesh
    }
}

fn face_normal(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> [f32; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    normalise([
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ])
}

fn normalise(v: [f32; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > 0.0 {
        [v[0] / l, v[1] / l, v[2] / l]
    } else {
        [0.0, 0.0, 1.0]
    }
}

fn builtin(path: &Path) -> Option<&'static str> {
    let name = path.to_str()?;
    BUILTIN_MESHES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// Whether a mesh path names a file (or a built-in mesh).
pub fn exists(path: &Path) -> bool {
    builtin(path).is_some() || path.is_file()
}

/// Reads an OBJ or STL mesh (by extension); the error names the file and the reason.
pub fn load_mesh(path: &Path) -> Result<TriMesh> {
    let error = |message: String| Error::Robot {
        path: path.into(),
        message,
    };
    if let Some(text) = builtin(path) {
        return obj_from_reader(&mut Cursor::new(text)).map_err(error);
    }
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let bytes = std::fs::read(path).map_err(|e| error(format!("cannot read the mesh: {e}")))?;
    match extension.as_str() {
        "obj" => obj_from_reader(&mut Cursor::new(bytes)).map_err(error),
        "stl" => stl_from_bytes(&bytes).map_err(error),
        other => Err(error(format!(
            "mesh format `.{other}` is not supported (use OBJ or STL)"
        ))),
    }
}

fn obj_from_reader(reader: &mut impl std::io::BufRead) -> Result<TriMesh, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) =
        tobj::load_obj_buf(reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| format!("not a readable OBJ file: {e}"))?;
    let mut mesh = TriMesh::default();
    for model in models {
        let m = &model.mesh;
        let positions: Vec<[f32; 3]> = m
            .positions
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        let part = if m.normals.len() == m.positions.len() {
            TriMesh {
                normals: m
                    .normals
                    .chunks_exact(3)
                    .map(|n| [n[0], n[1], n[2]])
                    .collect(),
                positions,
                indices: m.indices.clone(),
            }
        } else {
            let triangles = m
                .indices
                .chunks_exact(3)
                .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize]);
            TriMesh::flat(&positions, triangles)
        };
        let offset = mesh.positions.len() as u32;
        mesh.positions.extend(part.positions);
        mesh.normals.extend(part.normals);
        mesh.indices.extend(part.indices.iter().map(|i| i + offset));
    }
    if mesh.indices.is_empty() {
        return Err("the OBJ file has no faces".into());
    }
    Ok(mesh)
}

fn stl_from_bytes(bytes: &[u8]) -> Result<TriMesh, String> {
    let stl = stl_io::read_stl(&mut Cursor::new(bytes))
        .map_err(|e| format!("not a readable STL file: {e}"))?;
    let positions: Vec<[f32; 3]> = stl.vertices.iter().map(|v| [v[0], v[1], v[2]]).collect();
    if stl.faces.is_empty() {
        return Err("the STL file has no faces".into());
    }
    Ok(TriMesh::flat(
        &positions,
        stl.faces.iter().map(|f| f.vertices),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_meshes_load() {
        for (name, _) in BUILTIN_MESHES {
            let mesh = load_mesh(Path::new(name)).unwrap();
            assert!(mesh.triangle_count() >= 12, "{name}");
            assert_eq!(mesh.positions.len(), mesh.normals.len());
        }
        let wheel = load_mesh(Path::new("builtin:husky/meshes/wheel.obj")).unwrap();
        let reach = wheel
            .positions
            .iter()
            .map(|p| p[0].hypot(p[2]))
            .fold(0.0f32, f32::max);
        assert!((reach - 0.1777).abs() < 1e-3, "tyre radius {reach}");
    }

    #[test]
    fn unknown_format_and_missing_file_are_named() {
        let e = load_mesh(Path::new("no/such/mesh.stl"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no/such/mesh.stl"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let dae = dir.path().join("m.dae");
        std::fs::write(&dae, "<COLLADA/>").unwrap();
        let e = load_mesh(&dae).unwrap_err().to_string();
        assert!(e.contains(".dae") && e.contains("OBJ or STL"), "{e}");
    }

    #[test]
    fn scaling_scales_positions() {
        let mesh = load_mesh(Path::new("builtin:husky/meshes/bumper.obj")).unwrap();
        let scaled = mesh.clone().scaled([2.0, 1.0, 1.0]);
        assert_eq!(scaled.positions[0][0], mesh.positions[0][0] * 2.0);
    }
}
