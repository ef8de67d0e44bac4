//! The scene as one glTF 2.0 binary (`.glb`) for Blender, three.js and any glTF viewer.
//!
//! - A root node `pathreel` turns the map's Z-up frame into glTF's Y-up (the map's x stays x,
//!   its y becomes −z, up becomes y); everything under it is in metres in the map frame.
//! - `world`: the ground, walls, mud, planned paths, start and goal, and the goal's flag.
//! - One node per run, named by its label, with its label, robot, mode, follower and figures in
//!   `extras`; under it its trace (a ribbon mesh on the ground, which shows in a renderer unlike
//!   a line) and a node tree that mirrors its robot's links: the root link moves (translation and
//!   rotation keys), every moving joint's child turns (rotation keys), fixed joints hold. Link
//!   nodes are named as the robot's links are (so each run's tree has the same names).
//! - One animation for every run, on one time base (seconds, `fps` keys a second, linear),
//!   rotations as unit quaternions kept on one hemisphere from key to key. A run that ends early
//!   holds its last pose.
//!
//! Meshes are written once per robot (runs with the same robot share them), with vertex
//! colours (linear, as glTF wants them, in bytes) and one matte material; rotation keys are
//! quantised to normalised 16-bit integers (core glTF allows them), translations stay floats.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use gltf::json;
use json::validation::{Checked::Valid, USize64};
use rapier3d::math::Rotation;
use serde_json::{Value, json as value};

use super::Scene;
use crate::error::{Error, Result};
use crate::render::geometry::Vertex;

/// Z-up to Y-up: −90° about x.
const Z_UP_TO_Y_UP: [f32; 4] = [
    -std::f32::consts::FRAC_1_SQRT_2,
    0.0,
    0.0,
    std::f32::consts::FRAC_1_SQRT_2,
];

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    /// The file's size.
    pub bytes: u64,
    /// Key frames per animated property.
    pub keys: usize,
    /// Animation channels (one per animated node property).
    pub channels: usize,
    /// Triangles in the file.
    pub triangles: usize,
}

/// The binary buffer and the JSON that points into it.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    /// A buffer view over `bytes` (aligned to 4), for vertex data where `vertices`.
    fn view(&mut self, bytes: &[u8], vertices: bool) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: vertices.then_some(Valid(json::buffer::Target::ArrayBuffer)),
            extensions: None,
            extras: None,
        })
    }

    /// Float data of `kind` (`components` floats each), with its bounds where glTF needs them.
    fn floats(
        &mut self,
        data: &[f32],
        kind: json::accessor::Type,
        components: usize,
        bounds: bool,
        vertices: bool,
    ) -> json::Index<json::Accessor> {
        let view = self.view(bytemuck::cast_slice(data), vertices);
        let (min, max) = if bounds {
            let mut low = vec![f32::MAX; components];
            let mut high = vec![f32::MIN; components];
            for chunk in data.chunks_exact(components) {
                for (i, &v) in chunk.iter().enumerate() {
                    low[i] = low[i].min(v);
                    high[i] = high[i].max(v);
                }
            }
            (Some(value!(low)), Some(value!(high)))
        } else {
            (None, None)
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64((data.len() / components) as u64),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: None,
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// Rotation keys as normalised 16-bit integers (glTF's quantised rotations): a 30-
    /// thousandth of the unit quaternion's components, half the floats' size.
    fn rotations(&mut self, quaternions: &[f32]) -> json::Index<json::Accessor> {
        let shorts: Vec<i16> = quaternions
            .iter()
            .map(|&v| (v.clamp(-1.0, 1.0) * 32767.0).round() as i16)
            .collect();
        let view = self.view(bytemuck::cast_slice(&shorts), false);
        self.integers(
            view,
            shorts.len() / 4,
            json::accessor::ComponentType::I16,
            json::accessor::Type::Vec4,
        )
    }

    /// Normalised integers of `kind` in `view`.
    fn integers(
        &mut self,
        view: json::Index<json::buffer::View>,
        count: usize,
        component: json::accessor::ComponentType,
        kind: json::accessor::Type,
    ) -> json::Index<json::Accessor> {
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(kind),
            min: None,
            max: None,
            name: None,
            normalized: true,
            sparse: None,
        })
    }

    /// A mesh of `vertices` (triangles), or none where there are none.
    fn mesh(
        &mut self,
        name: &str,
        vertices: &[Vertex],
        material: json::Index<json::Material>,
    ) -> Option<json::Index<json::Mesh>> {
        if vertices.is_empty() {
            return None;
        }
        let positions: Vec<f32> = vertices.iter().flat_map(|v| v.position).collect();
        let normals: Vec<f32> = vertices.iter().flat_map(|v| unit(v.normal)).collect();
        // Linear colours as normalised bytes, opaque.
        let colours: Vec<u8> = vertices
            .iter()
            .flat_map(|v| {
                let byte = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
                [byte(v.colour[0]), byte(v.colour[1]), byte(v.colour[2]), 255]
            })
            .collect();
        use json::accessor::Type::Vec3;
        let position = self.floats(&positions, Vec3, 3, true, true);
        let normal = self.floats(&normals, Vec3, 3, false, true);
        let colour_view = self.view(&colours, true);
        let colour = self.integers(
            colour_view,
            vertices.len(),
            json::accessor::ComponentType::U8,
            json::accessor::Type::Vec4,
        );
        let attributes = BTreeMap::from([
            (Valid(json::mesh::Semantic::Positions), position),
            (Valid(json::mesh::Semantic::Normals), normal),
            (Valid(json::mesh::Semantic::Colors(0)), colour),
        ]);
        Some(self.root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some(name.to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: None,
                indices: None,
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        }))
    }

    fn node(&mut self, node: json::Node) -> json::Index<json::Node> {
        self.root.push(node)
    }
}

/// A normal of unit length (glTF requires it), straight up where it has none.
fn unit([x, y, z]: [f32; 3]) -> [f32; 3] {
    let n = (x * x + y * y + z * z).sqrt();
    if n > 1e-6 {
        [x / n, y / n, z / n]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// A rotation as glTF's unit quaternion `[x, y, z, w]`.
fn quaternion(r: Rotation) -> [f32; 4] {
    let r = r.normalize();
    [r.x, r.y, r.z, r.w]
}

/// Rotation keys, each on the hemisphere of the one before.
fn hemisphere(keys: impl Iterator<Item = Rotation>) -> Vec<f32> {
    let mut out: Vec<f32> = Vec::new();
    let mut last: Option<[f32; 4]> = None;
    for r in keys {
        let mut q = quaternion(r);
        if let Some(p) = last
            && p.iter().zip(&q).map(|(a, b)| a * b).sum::<f32>() < 0.0
        {
            q = q.map(|v| -v);
        }
        out.extend(q);
        last = Some(q);
    }
    out
}

fn extras(v: Value) -> json::Extras {
    serde_json::value::to_raw_value(&v).ok()
}

fn named(name: String) -> json::Node {
    json::Node {
        name: Some(name),
        ..Default::default()
    }
}

/// The scene as the bytes of a `.glb`.
pub fn glb(scene: &Scene) -> Result<(Vec<u8>, Written)> {
    let mut b = Builder {
        root: json::Root {
            asset: json::Asset {
                generator: Some(format!("pathreel {}", env!("CARGO_PKG_VERSION"))),
                ..Default::default()
            },
            ..Default::default()
        },
        bin: Vec::new(),
    };
    let material = b.root.push(json::Material {
        name: Some("matte".into()),
        double_sided: true,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.9),
            ..Default::default()
        },
        ..Default::default()
    });
    let mut triangles = scene.world.len() / 3;
    let world_mesh = b.mesh("world", &scene.world, material);
    let world = b.node(json::Node {
        mesh: world_mesh,
        ..named("world".into())
    });
    let times: Vec<f32> = scene.times.iter().map(|&t| t as f32).collect();
    let input = b.floats(&times, json::accessor::Type::Scalar, 1, true, false);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    // A property's keys: rotations quantised, translations as floats.
    let mut animate = |b: &mut Builder, node, path, data: &[f32]| {
        let output = match path {
            json::animation::Property::Rotation => b.rotations(data),
            _ => b.floats(data, json::accessor::Type::Vec3, 3, false, false),
        };
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: None,
            input,
            interpolation: Valid(json::animation::Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler: json::Index::new(samplers.len() as u32 - 1),
            target: json::animation::Target {
                extensions: None,
                extras: None,
                node,
                path: Valid(path),
            },
            extensions: None,
            extras: None,
        });
    };
    // Meshes once per robot: (the model, each link's mesh).
    let mut robots: Vec<(usize, Vec<Option<json::Index<json::Mesh>>>)> = Vec::new();
    let mut run_nodes = Vec::new();
    for (r, (compared, run)) in scene.comparison.runs.iter().zip(&scene.runs).enumerate() {
        let record = &compared.record;
        let model = &compared.model;
        let label = record.label();
        let shared = robots
            .iter()
            .find(|(other, _)| scene.comparison.runs[*other].model == *model)
            .map(|(_, meshes)| meshes.clone());
        let meshes = match shared {
            Some(meshes) => meshes,
            None => {
                let mut meshes = vec![None; model.links.len()];
                for part in &run.parts {
                    triangles += part.vertices.len() / 3;
                    let name = format!("{}/{}", model.name, model.links[part.link].name);
                    meshes[part.link] = b.mesh(&name, &part.vertices, material);
                }
                robots.push((r, meshes.clone()));
                meshes
            }
        };
        // The link tree: each link's parent joint.
        let parent_joint: Vec<Option<usize>> = (0..model.links.len())
            .map(|link| model.joints.iter().position(|j| j.child == link))
            .collect();
        let link_nodes: Vec<json::Index<json::Node>> = (0..model.links.len())
            .map(|link| {
                b.node(json::Node {
                    mesh: meshes[link],
                    ..named(model.links[link].name.clone())
                })
            })
            .collect();
        let at = |k: usize, link: usize| run.poses[k][link];
        let keys = scene.times.len();
        let mut top = Vec::new();
        for link in 0..model.links.len() {
            let node = link_nodes[link];
            match parent_joint[link] {
                Some(j) => {
                    let joint = &model.joints[j];
                    let parent = joint.parent;
                    let n = &mut b.root.nodes[node.value()];
                    n.translation = Some(joint.origin.translation.to_array());
                    n.rotation = Some(json::scene::UnitQuaternion(quaternion(
                        joint.origin.rotation,
                    )));
                    b.root.nodes[link_nodes[parent].value()]
                        .children
                        .get_or_insert_with(Vec::new)
                        .push(node);
                    if joint.kind != crate::model::JointKind::Fixed {
                        let local = |k| (at(k, parent).inverse() * at(k, link)).rotation;
                        let data = hemisphere((0..keys).map(local));
                        animate(&mut b, node, json::animation::Property::Rotation, &data);
                    }
                }
                None => {
                    // The root link (and any link no joint reaches) moves in the map frame.
                    top.push(node);
                    let translation: Vec<f32> = (0..keys)
                        .flat_map(|k| at(k, link).translation.to_array())
                        .collect();
                    let rotation = hemisphere((0..keys).map(|k| at(k, link).rotation));
                    let first = at(0, link);
                    let n = &mut b.root.nodes[node.value()];
                    n.translation = Some(first.translation.to_array());
                    n.rotation = Some(json::scene::UnitQuaternion(quaternion(first.rotation)));
                    animate(
                        &mut b,
                        node,
                        json::animation::Property::Translation,
                        &translation,
                    );
                    animate(&mut b, node, json::animation::Property::Rotation, &rotation);
                }
            }
        }
        triangles += run.ribbon.len() / 3;
        let ribbon_mesh = b.mesh(&format!("{label} trace"), &run.ribbon, material);
        if ribbon_mesh.is_some() {
            let ribbon = b.node(json::Node {
                mesh: ribbon_mesh,
                extras: extras(value!({ "kind": "trace" })),
                ..named(format!("{label} trace"))
            });
            top.insert(0, ribbon);
        }
        let trace = &record.trace;
        let run_node = b.node(json::Node {
            children: Some(top),
            extras: extras(value!({
                "label": label,
                "robot": trace.robot,
                "mode": trace.mode,
                "follower": trace.controller,
                "planner": trace.planner,
                "sensing": trace.sensing,
                "colour": record.colour,
                "figures": trace.metrics,
            })),
            ..named(label.to_string())
        });
        run_nodes.push(run_node);
    }
    let channel_count = channels.len();
    b.root.push(json::Animation {
        extensions: None,
        extras: None,
        channels,
        name: Some("runs".into()),
        samplers,
    });
    let mut children = vec![world];
    children.extend(run_nodes);
    let top = b.node(json::Node {
        children: Some(children),
        rotation: Some(json::scene::UnitQuaternion(Z_UP_TO_Y_UP)),
        extras: extras(value!({
            "frame": "the map's frame, z up (turned to glTF's y up by this node)",
            "fps": scene.fps,
            "duration_s": scene.times.last().copied().unwrap_or(0.0),
        })),
        ..named("pathreel".into())
    });
    let scene_index = b.root.push(json::Scene {
        extensions: None,
        extras: None,
        name: Some("pathreel".into()),
        nodes: vec![top],
    });
    b.root.scene = Some(scene_index);
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    b.root.buffers.push(json::Buffer {
        byte_length: USize64(b.bin.len() as u64),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    let json_bytes = b
        .root
        .to_vec()
        .map_err(|e| Error::Export(format!("glTF JSON: {e}")))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: Cow::Owned(json_bytes),
        bin: Some(Cow::Owned(b.bin)),
    };
    let bytes = glb
        .to_vec()
        .map_err(|e| Error::Export(format!("glTF binary: {e}")))?;
    let written = Written {
        bytes: bytes.len() as u64,
        keys: scene.times.len(),
        channels: channel_count,
        triangles,
    };
    Ok((bytes, written))
}

/// Writes the scene to `path` as a `.glb` (replaced whole; never half-written).
pub fn write(scene: &Scene, path: &Path) -> Result<Written> {
    let (bytes, written) = glb(scene)?;
    crate::output::write_atomic(path, &bytes)?;
    Ok(written)
}
