//! URDF specifics: xacro leftovers, mesh paths, and the conversion from urdf-rs types.

use std::path::{Path, PathBuf};

use rapier3d::math::Vector;

use super::{
    BUILTIN_HUSKY, Collision, Geometry, Inertial, Joint, JointKind, Link, LoadOptions, RobotModel,
    Visual, urdf_pose,
};
use crate::error::{Error, Result};

/// Expands `$(optenv NAME default…)` (the environment's value, else the default) and `$(env NAME)`,
/// which generated URDFs such as PyBullet's Husky still carry. Any other `$(…)` is an error.
/// XML comments are copied as they are: ROS's xacro keeps the source's comments, so an expanded
/// URDF often holds `<!-- <xacro:include filename="$(find …)"/> -->`, which is no leftover.
pub fn expand_xacro_leftovers(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("$(") {
        if let Some(open) = rest.find("<!--").filter(|&c| c < start) {
            // The comment whole (to its end, or to the end of the text if it has none).
            let end = rest[open..]
                .find("-->")
                .map_or(rest.len(), |close| open + close + 3);
            out.push_str(&rest[..end]);
            rest = &rest[end..];
            continue;
        }
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let end = after
            .find(')')
            .ok_or_else(|| format!("unclosed `$(` near `{}`", preview(&rest[start..])))?;
        let mut words = after[..end].split_whitespace();
        let command = words.next().unwrap_or("");
        let name = words.next().unwrap_or("");
        let default: Vec<&str> = words.collect();
        let value = match command {
            "optenv" if !name.is_empty() => {
                std::env::var(name).unwrap_or_else(|_| default.join(" "))
            }
            "env" if !name.is_empty() => std::env::var(name).map_err(|_| {
                format!("`$(env {name})`: the environment variable {name} is not set")
            })?,
            _ => {
                return Err(format!(
                    "`$({})` is xacro, not URDF: expand the file with ROS's xacro first",
                    &after[..end]
                ));
            }
        };
        out.push_str(&value);
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

fn preview(text: &str) -> String {
    text.chars().take(40).collect()
}

/// Finds mesh files named in a URDF: relative, absolute, `file://` and `package://` paths. A
/// package is looked for as ROS does: a folder of its name holding a `package.xml` in the
/// folders given (`robot.package_path`) and in `ROS_PACKAGE_PATH`'s (searched a few levels
/// down, as a workspace's `src/REPO/PACKAGE`), then `share/NAME` under each of
/// `AMENT_PREFIX_PATH`'s prefixes, then the URDF's own folder and those above it.
#[derive(Debug, Clone)]
pub(super) struct MeshResolver {
    /// The URDF itself, which errors name.
    urdf: PathBuf,
    /// The URDF's folder (`builtin:husky` for the shipped robot).
    base: PathBuf,
    search: Vec<PathBuf>,
    ament: Vec<PathBuf>,
}

/// How many folders down a package search looks (a workspace's `src/REPO/PACKAGE` is 3).
const PACKAGE_DEPTH: usize = 4;

/// The folder of package `name` under `dir`: `dir/name` or one further down, holding a
/// `package.xml`.
fn find_package(dir: &Path, name: &str, depth: usize) -> Option<PathBuf> {
    let here = dir.join(name);
    if here.join("package.xml").is_file() {
        return Some(here);
    }
    if dir.file_name().is_some_and(|n| n == name) && dir.join("package.xml").is_file() {
        return Some(dir.to_path_buf());
    }
    if depth == 0 {
        return None;
    }
    let mut children: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    // The same answer on every machine, whatever order the folder lists in.
    children.sort();
    children
        .iter()
        .find_map(|child| find_package(child, name, depth - 1))
}

impl MeshResolver {
    pub(super) fn new(urdf_path: &Path, options: &LoadOptions) -> Self {
        let base = if urdf_path == Path::new(BUILTIN_HUSKY) {
            urdf_path.to_path_buf()
        } else {
            urdf_path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."))
        };
        let mut search = options.package_search_path.clone();
        let from_env = |name: &str| {
            std::env::var_os(name)
                .map(|v| std::env::split_paths(&v).collect::<Vec<_>>())
                .unwrap_or_default()
        };
        search.extend(from_env("ROS_PACKAGE_PATH"));
        MeshResolver {
            urdf: urdf_path.to_path_buf(),
            base,
            search,
            ament: from_env("AMENT_PREFIX_PATH"),
        }
    }

    /// The file a URDF `filename` refers to; `Err` names a `package://` package found nowhere and
    /// where it was looked for.
    pub(super) fn resolve(&self, filename: &str) -> Result<PathBuf, String> {
        if self.base == Path::new(BUILTIN_HUSKY) {
            return Ok(PathBuf::from(format!("{BUILTIN_HUSKY}/{filename}")));
        }
        if let Some(path) = filename.strip_prefix("file://") {
            return Ok(self.base.join(path));
        }
        let Some(package_path) = filename.strip_prefix("package://") else {
            return Ok(self.base.join(filename));
        };
        let (package, inner) = package_path.split_once('/').unwrap_or((package_path, ""));
        if let Some(root) = self.package(package) {
            return Ok(root.join(inner));
        }
        let not_found = self.package_root(package).unwrap_err();
        // No package.xml anywhere: a file laid out under the package's name, or beside the URDF.
        let mut candidates = vec![self.base.join(inner)];
        for ancestor in self.base.ancestors() {
            candidates.push(ancestor.join(package).join(inner));
            if ancestor.file_name().is_some_and(|n| n == package) {
                candidates.push(ancestor.join(inner));
            }
        }
        for dir in &self.search {
            candidates.push(dir.join(package).join(inner));
        }
        if let Some(found) = candidates.iter().find(|c| c.is_file()) {
            return Ok(found.clone());
        }
        Err(format!("`{filename}`: {not_found}"))
    }

    /// The folder of package `name`; `Err` says where it was looked for.
    pub(super) fn package_root(&self, name: &str) -> Result<PathBuf, String> {
        if let Some(root) = self.package(name) {
            return Ok(root);
        }
        let shown = |dirs: &[PathBuf]| {
            if dirs.is_empty() {
                "none".to_string()
            } else {
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        Err(format!(
            "package `{name}` was not found: no folder `{name}` holding a \
             package.xml in robot.package_path and ROS_PACKAGE_PATH ({}), under \
             AMENT_PREFIX_PATH's share/ ({}), or above the URDF ({}); point `robot.package_path` \
             at the folder that holds it",
            shown(&self.search),
            shown(&self.ament),
            self.base.display()
        ))
    }

    /// The folder of package `name`, as ROS finds it.
    fn package(&self, name: &str) -> Option<PathBuf> {
        self.search
            .iter()
            .find_map(|dir| find_package(dir, name, PACKAGE_DEPTH))
            .or_else(|| {
                self.ament
                    .iter()
                    .map(|prefix| prefix.join("share").join(name))
                    .find(|share| share.join("package.xml").is_file())
            })
            .or_else(|| {
                self.base.ancestors().find_map(|a| {
                    let named = a.file_name().is_some_and(|n| n == name);
                    (named && a.join("package.xml").is_file()).then(|| a.to_path_buf())
                })
            })
    }
}

/// A shape's parsed geometry, its sizes checked: finite, greater than 0, and within f32.
fn geometry(g: &urdf_rs::Geometry, resolver: &MeshResolver) -> Result<Geometry, String> {
    let size = |what: &str, v: f64| {
        let v32 = v as f32;
        if v32.is_finite() && v32 > 0.0 {
            Ok(v32)
        } else {
            Err(format!("{what} {v} must be a finite number greater than 0"))
        }
    };
    Ok(match g {
        urdf_rs::Geometry::Box { size: s } => Geometry::Box {
            size: [
                size("box size", s.0[0])?,
                size("box size", s.0[1])?,
                size("box size", s.0[2])?,
            ],
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
            radius: size("cylinder radius", *radius)?,
            length: size("cylinder length", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: size("capsule radius", *radius)?,
            length: size("capsule length", *length)?,
        },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
            radius: size("sphere radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0.map(|v| v as f32));
            if scale.iter().any(|v| !v.is_finite() || *v == 0.0) {
                return Err(format!(
                    "mesh {filename} has scale {scale:?}: every factor must be finite and not 0"
                ));
            }
            Geometry::Mesh {
                path: resolver.resolve(filename)?,
                scale,
            }
        }
    })
}

/// An `<origin>` as a pose, its numbers checked to be finite.
fn origin(o: &urdf_rs::Pose, what: &str) -> Result<rapier3d::math::Pose, String> {
    let numbers = o.xyz.0.iter().chain(o.rpy.0.iter());
    if numbers.clone().any(|v| !(*v as f32).is_finite()) {
        return Err(format!(
            "{what} has origin xyz {:?} rpy {:?}: every number must be finite",
            o.xyz.0, o.rpy.0
        ));
    }
    Ok(urdf_pose(o.xyz.0, o.rpy.0))
}

/// Converts a parsed URDF into a [`RobotModel`], resolving materials, meshes and the link tree.
pub(super) fn convert(robot: &urdf_rs::Robot, resolver: &MeshResolver) -> Result<RobotModel> {
    let source = resolver.urdf.clone();
    let error = |message: String| Error::Robot {
        path: source.clone(),
        message,
    };
    let named_colour = |name: &str| {
        robot
            .materials
            .iter()
            .find(|m| m.name == name)
            .and_then(|m| m.color.as_ref())
            .map(|c| c.rgba.0.map(|v| v as f32))
    };
    let mut links = Vec::with_capacity(robot.links.len());
    for link in &robot.links {
        let inertial = if link.inertial.mass.value == 0.0 && link.inertial.inertia.ixx == 0.0 {
            None
        } else {
            let i = &link.inertial;
            if !(i.mass.value > 0.0 && (i.mass.value as f32).is_finite()) {
                return Err(error(format!(
                    "link `{}` has mass {}: a mass must be a finite number greater than 0",
                    link.name, i.mass.value
                )));
            }
            let t = &i.inertia;
            let inertia = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
            if inertia.iter().any(|v| !(*v as f32).is_finite()) {
                return Err(error(format!(
                    "link `{}` has inertia {inertia:?}: every entry must be finite",
                    link.name
                )));
            }
            Some(Inertial {
                origin: origin(&i.origin, &format!("link `{}`'s inertial", link.name))
                    .map_err(&error)?,
                mass_kg: i.mass.value as f32,
                inertia: [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz].map(|v| v as f32),
            })
        };
        let in_link = |e: String| error(format!("link `{}`: {e}", link.name));
        let visuals = link
            .visual
            .iter()
            .map(|v| {
                Ok(Visual {
                    origin: origin(&v.origin, "a visual").map_err(in_link)?,
                    geometry: geometry(&v.geometry, resolver).map_err(in_link)?,
                    colour: v
                        .material
                        .as_ref()
                        .and_then(|m| {
                            m.color
                                .as_ref()
                                .map(|c| c.rgba.0.map(|v| v as f32))
                                .or_else(|| named_colour(&m.name))
                        })
                        .unwrap_or([0.7, 0.7, 0.7, 1.0]),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut collisions = Vec::new();
        for c in &link.collision {
            let geometry = geometry(&c.geometry, resolver).map_err(in_link)?;
            if let Geometry::Mesh { path, .. } = &geometry
                && !super::mesh::exists(path)
            {
                return Err(error(format!(
                    "link `{}`: collision mesh {} not found",
                    link.name,
                    path.display()
                )));
            }
            collisions.push(Collision {
                origin: origin(&c.origin, "a collision").map_err(in_link)?,
                geometry,
            });
        }
        links.push(Link {
            name: link.name.clone(),
            inertial,
            visuals,
            collisions,
        });
    }
    let index = |name: &str, joint: &str| {
        links
            .iter()
            .position(|l: &Link| l.name == name)
            .ok_or_else(|| {
                error(format!(
                    "joint `{joint}` names link `{name}`, which is not defined"
                ))
            })
    };
    let mut joints = Vec::with_capacity(robot.joints.len());
    for j in &robot.joints {
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            ref other => {
                eprintln!(
                    "warning: {}: joint `{}` is {other:?}, which pathreel treats as fixed",
                    source.display(),
                    j.name
                );
                JointKind::Fixed
            }
        };
        let axis = Vector::from_array(j.axis.xyz.0.map(|v| v as f32));
        if !axis.is_finite() {
            return Err(error(format!(
                "joint `{}` has axis {:?}: every number must be finite",
                j.name, j.axis.xyz.0
            )));
        }
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent: index(&j.parent.link, &j.name)?,
            child: index(&j.child.link, &j.name)?,
            origin: origin(&j.origin, &format!("joint `{}`", j.name)).map_err(&error)?,
            axis: axis.try_normalize().unwrap_or(Vector::X),
        });
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| !joints.iter().any(|j| j.child == l))
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] => return Err(error("the links form a loop: no root link".into())),
        many => {
            return Err(error(format!(
                "{} links have no parent joint ({}): a robot must be one tree",
                many.len(),
                many.iter()
                    .map(|&l| links[l].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    };
    Ok(RobotModel {
        name: robot.name.clone(),
        links,
        joints,
        root,
        source,
        ray_sensors: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn optenv_takes_the_default_or_the_environment() {
        let text = r#"<origin xyz="$(optenv PATHREEL_TEST_UNSET_XYZ 0.19 0 0.149)"/>"#;
        assert_eq!(
            expand_xacro_leftovers(text).unwrap(),
            r#"<origin xyz="0.19 0 0.149"/>"#
        );
        let path = std::env::var("PATH").unwrap();
        assert_eq!(
            expand_xacro_leftovers("a $(env PATH) b").unwrap(),
            format!("a {path} b")
        );
        let e = expand_xacro_leftovers("$(env PATHREEL_TEST_UNSET_VAR)").unwrap_err();
        assert!(e.contains("PATHREEL_TEST_UNSET_VAR"), "{e}");
        let e = expand_xacro_leftovers("$(find husky_description)/x").unwrap_err();
        assert!(e.contains("xacro"), "{e}");
        assert!(expand_xacro_leftovers("$(optenv X").is_err());
        assert_eq!(
            expand_xacro_leftovers("no leftovers").unwrap(),
            "no leftovers"
        );
    }

    #[test]
    fn comments_are_not_looked_in() {
        // As ROS's xacro writes an expanded URDF: the source's comments kept.
        let text = "<robot>\n  <!-- <xacro:include filename=\"$(find turtlebot3_description)/urdf/common_properties.urdf\"/> -->\n  <link name=\"base\"/> <!-- $(arg namespace) -->\n</robot>";
        assert_eq!(expand_xacro_leftovers(text).unwrap(), text);
        // Outside a comment it is still refused, after one.
        let e = expand_xacro_leftovers("<!-- ok --> $(find x)").unwrap_err();
        assert!(e.contains("$(find x)"), "{e}");
        // And leftovers after a comment are still expanded.
        assert_eq!(
            expand_xacro_leftovers(
                "<!-- $(find y) --><a x=\"$(optenv PATHREEL_TEST_UNSET_Q 1)\"/>"
            )
            .unwrap(),
            "<!-- $(find y) --><a x=\"1\"/>"
        );
        // A comment left open runs to the end.
        assert_eq!(
            expand_xacro_leftovers("<!-- $(find z)").unwrap(),
            "<!-- $(find z)"
        );
    }

    #[test]
    fn package_paths_are_searched() {
        let dir = tempfile::tempdir().unwrap();
        let package = dir.path().join("my_robot");
        std::fs::create_dir_all(package.join("urdf")).unwrap();
        std::fs::create_dir_all(package.join("meshes")).unwrap();
        std::fs::write(package.join("meshes/a.stl"), b"").unwrap();
        let resolver = MeshResolver::new(&package.join("urdf/r.urdf"), &LoadOptions::default());
        assert_eq!(
            resolver.resolve("package://my_robot/meshes/a.stl"),
            Ok(package.join("meshes/a.stl"))
        );
        assert_eq!(
            resolver.resolve("../meshes/a.stl"),
            Ok(package.join("urdf/../meshes/a.stl"))
        );
        let elsewhere = tempfile::tempdir().unwrap();
        let options = LoadOptions {
            package_search_path: vec![dir.path().to_path_buf()],
            ..Default::default()
        };
        let resolver = MeshResolver::new(&elsewhere.path().join("r.urdf"), &options);
        assert_eq!(
            resolver.resolve("package://my_robot/meshes/a.stl"),
            Ok(package.join("meshes/a.stl"))
        );
        // A package.xml marks a package wherever it lies below a search folder; none anywhere
        // is an error naming the package and the folders.
        let workspace = tempfile::tempdir().unwrap();
        let deep = workspace.path().join("src/robots_repo/deep_bot");
        std::fs::create_dir_all(&deep).unwrap();
        std::fs::write(deep.join("package.xml"), "<package/>").unwrap();
        let options = LoadOptions {
            package_search_path: vec![workspace.path().to_path_buf()],
            ..Default::default()
        };
        let resolver = MeshResolver::new(&elsewhere.path().join("r.urdf"), &options);
        assert_eq!(
            resolver.resolve("package://deep_bot/meshes/m.dae"),
            Ok(deep.join("meshes/m.dae"))
        );
        let e = resolver.resolve("package://no_bot/m.stl").unwrap_err();
        assert!(
            e.contains("`no_bot`") && e.contains("robot.package_path"),
            "{e}"
        );
        assert!(e.contains(&workspace.path().display().to_string()), "{e}");
    }
}
