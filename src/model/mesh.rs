//! Triangle meshes from OBJ, STL and COLLADA files (all three read by mesh-loader), and the
//! shipped Husky's meshes.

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
    /// The file's own colour of each vertex (linear RGB; a COLLADA material's diffuse colour),
    /// or empty where the file gives none and the URDF's colour paints it.
    pub colours: Vec<[f32; 3]>,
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

    /// A loaded mesh's triangles, each position through `place`; its own normals through
    /// `turn` where one is given and the mesh has one per vertex, else each face's.
    fn of(
        part: &mesh_loader::Mesh,
        place: impl Fn([f32; 3]) -> [f32; 3],
        turn: Option<fn([f32; 3]) -> [f32; 3]>,
    ) -> Self {
        let positions: Vec<[f32; 3]> = part.vertices.iter().map(|&v| place(v)).collect();
        if let Some(turn) = turn.filter(|_| part.normals.len() == part.vertices.len()) {
            TriMesh {
                positions,
                normals: part.normals.iter().map(|&n| turn(n)).collect(),
                indices: part.faces.iter().flatten().copied().collect(),
                colours: Vec::new(),
            }
        } else {
            TriMesh::flat(&positions, part.faces.iter().map(|f| f.map(|i| i as usize)))
        }
    }

    /// Adds `other`'s triangles after this mesh's.
    fn append(&mut self, other: TriMesh) {
        let offset = self.positions.len() as u32;
        self.positions.extend(other.positions);
        self.normals.extend(other.normals);
        self.colours.extend(other.colours);
        self.indices
            .extend(other.indices.iter().map(|i| i + offset));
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
        return obj_from_bytes(text.as_bytes()).map_err(error);
    }
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let bytes = std::fs::read(path).map_err(|e| error(format!("cannot read the mesh: {e}")))?;
    match extension.as_str() {
        "obj" => obj_from_bytes(&bytes).map_err(error),
        "stl" => stl_from_bytes(&bytes).map_err(error),
        "dae" => dae_from_bytes(&bytes).map_err(error),
        other => Err(error(format!(
            "mesh format `.{other}` is not supported (use OBJ, STL or COLLADA .dae)"
        ))),
    }
}

/// An OBJ file's objects as one mesh, with the file's normals where it gives one per vertex,
/// else each face's. Its materials (`mtllib`) are not read: the URDF's colour paints it.
fn obj_from_bytes(bytes: &[u8]) -> Result<TriMesh, String> {
    let no_materials =
        |_: &Path| -> std::io::Result<Vec<u8>> { Err(std::io::ErrorKind::NotFound.into()) };
    let scene = mesh_loader::obj::from_slice(bytes, None, no_materials)
        .map_err(|e| format!("not a readable OBJ file: {e}"))?;
    let mut mesh = TriMesh::default();
    for part in &scene.meshes {
        mesh.append(TriMesh::of(part, |v| v, Some(|n| n)));
    }
    if mesh.indices.is_empty() {
        return Err("the OBJ file has no faces".into());
    }
    Ok(mesh)
}

/// An STL file's triangles, each with its face's normal (worked out, not the file's).
fn stl_from_bytes(bytes: &[u8]) -> Result<TriMesh, String> {
    let scene =
        mesh_loader::stl::from_slice(bytes).map_err(|e| format!("not a readable STL file: {e}"))?;
    let mut mesh = TriMesh::default();
    for part in &scene.meshes {
        mesh.append(TriMesh::of(part, |v| v, None));
    }
    if mesh.indices.is_empty() {
        return Err("the STL file has no faces".into());
    }
    Ok(mesh)
}

/// A COLLADA file's meshes as one, in metres (its `<unit>`), each placed by its nodes'
/// transforms (mesh-loader's), Z up (a `Y_UP` file turned), each vertex in its material's
/// diffuse colour. mesh-loader scales by the unit before a node's own translation, so the unit is
/// taken out of the text and applied here, to the placed vertices.
fn dae_from_bytes(bytes: &[u8]) -> Result<TriMesh, String> {
    let text = String::from_utf8_lossy(bytes);
    let (text, unit) = without_unit(&text)?;
    let scene = mesh_loader::collada::from_str(&text)
        .map_err(|e| format!("not a readable COLLADA file: {e}"))?;
    let y_up = text.contains("<up_axis>Y_UP</up_axis>");
    let mut mesh = TriMesh::default();
    let up = |v: [f32; 3]| if y_up { [v[0], -v[2], v[1]] } else { v };
    let turn: fn([f32; 3]) -> [f32; 3] = if y_up {
        |n| normalise([n[0], -n[2], n[1]])
    } else {
        normalise
    };
    for (i, part) in scene.meshes.iter().enumerate() {
        let colour = scene
            .materials
            .get(i)
            .and_then(|m| m.color.diffuse)
            .map_or([0.7, 0.7, 0.7], |[r, g, b, _]| [r, g, b]);
        let mut piece = TriMesh::of(part, |v| up(v.map(|c| c * unit)), Some(turn));
        piece.colours = vec![colour; piece.positions.len()];
        mesh.append(piece);
    }
    if mesh.indices.is_empty() {
        return Err("the COLLADA file has no triangles".into());
    }
    if scene.materials.iter().all(|m| m.color.diffuse.is_none()) {
        mesh.colours.clear();
    }
    Ok(mesh)
}

/// The COLLADA text with its `<unit meter="…">` set to 1, and that unit (1 where none is given).
fn without_unit(text: &str) -> Result<(std::borrow::Cow<'_, str>, f32), String> {
    let Some(at) = text.find("<unit ") else {
        return Ok((text.into(), 1.0));
    };
    let tag_end = text[at..].find('>').map_or(text.len(), |e| at + e);
    let Some(attr) = text[at..tag_end]
        .find("meter=")
        .map(|a| at + a + "meter=".len())
    else {
        return Ok((text.into(), 1.0));
    };
    let quote = text[attr..].chars().next().unwrap_or('"');
    let value_end = text[attr + 1..tag_end]
        .find(quote)
        .map(|e| attr + 1 + e)
        .ok_or("its <unit> element's meter attribute is not closed")?;
    let value = &text[attr + 1..value_end];
    let unit: f32 = value
        .trim()
        .parse()
        .ok()
        .filter(|u: &f32| u.is_finite() && *u > 0.0)
        .ok_or_else(|| format!("its <unit meter=\"{value}\"> is not a positive number"))?;
    let replaced = format!("{}1{}", &text[..attr + 1], &text[value_end..]);
    Ok((replaced.into(), unit))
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
        let ply = dir.path().join("m.ply");
        std::fs::write(&ply, "ply").unwrap();
        let e = load_mesh(&ply).unwrap_err().to_string();
        assert!(e.contains(".ply") && e.contains("COLLADA"), "{e}");
        let dae = dir.path().join("m.dae");
        std::fs::write(&dae, "<COLLADA/>").unwrap();
        let e = load_mesh(&dae).unwrap_err().to_string();
        assert!(e.contains("m.dae") && e.contains("COLLADA"), "{e}");
    }

    #[test]
    fn scaling_scales_positions() {
        let mesh = load_mesh(Path::new("builtin:husky/meshes/bumper.obj")).unwrap();
        let scaled = mesh.clone().scaled([2.0, 1.0, 1.0]);
        assert_eq!(scaled.positions[0][0], mesh.positions[0][0] * 2.0);
    }

    #[test]
    fn a_collada_mesh_comes_in_metres_placed_by_its_node_in_its_colour() {
        let fixture = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/robots/dae_bot/meshes/body.dae"
        );
        let mesh = load_mesh(Path::new(fixture)).unwrap();
        assert_eq!(mesh.triangle_count(), 12);
        let (mut low, mut high) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &mesh.positions {
            for k in 0..3 {
                (low[k], high[k]) = (low[k].min(p[k]), high[k].max(p[k]));
            }
        }
        // 20 × 10 × 4 cm, moved 30 cm along x.
        for (got, want) in low
            .iter()
            .zip([0.2, -0.05, -0.02])
            .chain(high.iter().zip([0.4, 0.05, 0.02]))
        {
            assert!((got - want).abs() < 1e-6, "{low:?} {high:?}");
        }
        assert_eq!(mesh.colours.len(), mesh.positions.len());
        assert!(mesh.colours.iter().all(|&c| c == [0.8, 0.1, 0.1]));
        // The same file with Y up lies with its 4 cm along y.
        let text = std::fs::read_to_string(fixture)
            .unwrap()
            .replace("Z_UP", "Y_UP");
        let turned = dae_from_bytes(text.as_bytes()).unwrap();
        let span_y = turned
            .positions
            .iter()
            .map(|p| p[1])
            .fold(f32::MIN, f32::max)
            - turned
                .positions
                .iter()
                .map(|p| p[1])
                .fold(f32::MAX, f32::min);
        assert!((span_y - 0.04).abs() < 1e-6, "{span_y}");
    }
}
