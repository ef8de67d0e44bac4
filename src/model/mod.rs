//! Robot descriptions: a URDF read into links, joints, shapes and colours.
//!
//! Loading is layered: read a file → expand xacro (`xacro`: a `.xacro` file or one that still
//! holds xacro, by the `xacro-rs` crate; else only the `$(optenv …)` / `$(env …)` leftovers of
//! generated URDFs) → parse (urdf-rs) → a pure conversion (`RobotModel::from_urdf`) that is
//! testable without files. Mesh files and packages are resolved to paths at conversion and read
//! only when drawn ([`mesh::load_mesh`]).
//!
//! # Limitations
//! - xacro is what `xacro-rs` implements: properties, arguments, macros with blocks, includes,
//!   conditionals, expressions, `$(find)`, `$(arg)`, `$(env)`, `$(optenv)`; not `xacro:element`
//!   or `xacro:attribute`. XML comments are not looked in, so a URDF as xacro writes it (the
//!   source's comments kept, `$(find …)` in them) loads as it is.
//! - Joints: fixed, continuous and revolute. Prismatic, floating, planar and spherical joints are
//!   treated as fixed, with a warning; joint limits, dynamics and mimic joints are ignored.
//! - Collision shapes: boxes, cylinders, spheres and capsules exactly; OBJ and STL collision
//!   meshes become their convex hulls. Meshes may be OBJ, STL or COLLADA (`.dae`).
//! - Textures are ignored; a visual's colour is its material's `rgba`, or a COLLADA mesh's own.

pub mod gazebo;
pub mod mesh;
mod urdf;
mod xacro;

use std::path::{Path, PathBuf};

use rapier3d::math::{Pose, Rotation, Vector};

use crate::error::{Error, Result};
use crate::scenario::Scenario;

pub use urdf::expand_xacro_leftovers;

/// The shipped Husky's URDF, compiled in.
pub const BUILTIN_HUSKY_URDF: &str = include_str!("../../assets/husky/husky.urdf");

/// The name under which the shipped Husky's files are found.
pub const BUILTIN_HUSKY: &str = "builtin:husky";

/// A shape, in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Full side lengths (m).
    Box {
        /// Side lengths (m).
        size: [f32; 3],
    },
    /// Along the local z axis, as URDF defines it.
    Cylinder {
        /// Radius (m).
        radius: f32,
        /// Length along the local z axis (m).
        length: f32,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f32,
    },
    /// Along the local z axis; `length` is the distance between the cap centres.
    Capsule {
        /// Radius (m).
        radius: f32,
        /// Length of the cylinder between the caps, along the local z axis (m).
        length: f32,
    },
    /// A mesh file, already resolved to a path (or a `builtin:` name).
    Mesh {
        /// The mesh file, resolved.
        path: PathBuf,
        /// Scale per axis.
        scale: [f32; 3],
    },
}

/// Something drawn: a shape, where it sits on its link, and its colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    /// Pose in the link's frame.
    pub origin: Pose,
    /// The shape.
    pub geometry: Geometry,
    /// Linear RGBA.
    pub colour: [f32; 4],
}

/// Something that collides.
#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    /// Pose in the link's frame.
    pub origin: Pose,
    /// The shape.
    pub geometry: Geometry,
}

/// Mass properties of a link, in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Inertial {
    /// The centre of mass and the inertia's principal frame.
    pub origin: Pose,
    /// Mass (kg).
    pub mass_kg: f32,
    /// ixx, ixy, ixz, iyy, iyz, izz (kg m²).
    pub inertia: [f32; 6],
}

/// One URDF link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Its name.
    pub name: String,
    /// Its mass properties, if it has any.
    pub inertial: Option<Inertial>,
    /// What is drawn.
    pub visuals: Vec<Visual>,
    /// What collides.
    pub collisions: Vec<Collision>,
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Does not move: the two links are one rigid body.
    Fixed,
    /// Revolute without limits.
    Continuous,
    /// Turns about its axis within limits.
    Revolute,
}

/// One URDF joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// The parent link (index into `links`).
    pub parent: usize,
    /// The child link (index into `links`).
    pub child: usize,
    /// The child link's frame in the parent link's frame at zero joint angle.
    pub origin: Pose,
    /// Unit axis in the child (= joint) frame.
    pub axis: Vector,
}

/// A robot: links in file order, joints connecting them into a tree.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// The robot's name.
    pub name: String,
    /// Its links.
    pub links: Vec<Link>,
    /// Its joints.
    pub joints: Vec<Joint>,
    /// Index of the root link (no parent joint).
    pub root: usize,
    /// Where the description came from (a path, or `builtin:husky`).
    pub source: PathBuf,
    /// The Gazebo ray sensors it carries (URDF `<gazebo>` extensions).
    pub ray_sensors: Vec<gazebo::RaySensor>,
}

/// The driven wheels of a differential-drive robot.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveWheels {
    /// Joint indices of the wheels on the left (+y) side.
    pub left: Vec<usize>,
    /// Joint indices of the wheels on the right (−y) side.
    pub right: Vec<usize>,
    /// Rolling radius (m), from the wheels' collision shapes.
    pub radius_m: f32,
    /// How far apart the two sides' wheels stand (m): the mean y of the left wheels' joints less
    /// the right wheels', in the root link's frame at rest.
    pub tread_m: f32,
}

/// Options for reading a URDF. Every field's default is given in its doc comment.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Folders searched for `package://NAME/…` meshes, after the URDF's folder and its parents.
    /// Default: none (plus `ROS_PACKAGE_PATH` when set).
    pub package_search_path: Vec<PathBuf>,
    /// The arguments a xacro file is expanded with (`robot.xacro_args`). Default: none.
    pub xacro_args: Vec<(String, String)>,
}

impl RobotModel {
    /// The Husky shipped with pathreel.
    pub fn builtin_husky() -> Result<Self> {
        Self::from_str(
            BUILTIN_HUSKY_URDF,
            Path::new(BUILTIN_HUSKY),
            &LoadOptions::default(),
        )
    }

    /// Loads `builtin:husky` or a URDF file.
    pub fn load(name: &str, path: Option<&Path>) -> Result<Self> {
        match path {
            None if name == BUILTIN_HUSKY => Self::builtin_husky(),
            None => Err(Error::Robot {
                path: name.into(),
                message: format!("unknown built-in robot (the one built in is `{BUILTIN_HUSKY}`)"),
            }),
            Some(path) => Self::from_file(path, &LoadOptions::default()),
        }
    }

    /// The robot a scenario names in `robot.urdf` (a built-in, or a path from its folder), its
    /// packages looked for in `robot.package_path` first.
    pub fn for_scenario(scenario: &Scenario) -> Result<Self> {
        match scenario.urdf_path() {
            None => Self::load(&scenario.robot.urdf, None),
            Some(path) => {
                let options = LoadOptions {
                    package_search_path: scenario
                        .robot
                        .package_path
                        .iter()
                        .map(|p| scenario.base_dir.join(p))
                        .collect(),
                    xacro_args: scenario
                        .robot
                        .xacro_args
                        .iter()
                        .map(|(k, v)| (k.clone(), v.clone()))
                        .collect(),
                };
                Self::from_file(&path, &options)
            }
        }
    }

    /// Reads a URDF file.
    pub fn from_file(path: &Path, options: &LoadOptions) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Robot {
            path: path.into(),
            message: format!("cannot read the URDF: {e}"),
        })?;
        Self::parse(&text, path, true, options)
    }

    /// Parses URDF text; `path` is where it came from (meshes are resolved against its folder).
    pub fn from_str(text: &str, path: &Path, options: &LoadOptions) -> Result<Self> {
        Self::parse(text, path, false, options)
    }

    /// Parses URDF or xacro text from `path` (read from there again by xacro when `on_disk`, so
    /// that its relative includes resolve).
    fn parse(text: &str, path: &Path, on_disk: bool, options: &LoadOptions) -> Result<Self> {
        let robot_error = |message: String| Error::Robot {
            path: path.into(),
            message,
        };
        let expanded = if xacro::needed(text, path) {
            xacro::expand(text, path, on_disk, options).map_err(robot_error)?
        } else {
            expand_xacro_leftovers(text).map_err(robot_error)?
        };
        let parsed = urdf_rs::read_from_string(&expanded).map_err(|e| {
            let at = xml_error_position(&expanded).map_or(String::new(), |(line, column, what)| {
                format!(" at line {line}, column {column} ({what})")
            });
            robot_error(format!("not a valid URDF{at}: {e}"))
        })?;
        let resolver = urdf::MeshResolver::new(path, options);
        Self::from_urdf(&parsed, &resolver).map(|mut model| {
            model.source = path.into();
            model.ray_sensors = gazebo::ray_sensors(&expanded);
            model
        })
    }

    /// The pure conversion from a parsed URDF.
    fn from_urdf(robot: &urdf_rs::Robot, resolver: &urdf::MeshResolver) -> Result<Self> {
        urdf::convert(robot, resolver)
    }

    /// A warning for each visual mesh that is not there (drawn as a placeholder).
    pub fn missing_visual_meshes(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        for link in &self.links {
            for visual in &link.visuals {
                if let Geometry::Mesh { path, .. } = &visual.geometry
                    && !mesh::exists(path)
                {
                    warnings.push(format!(
                        "{}: link `{}`: visual mesh {} is missing; it is drawn as a placeholder \
                         of the link's collision size",
                        self.source.display(),
                        link.name,
                        path.display()
                    ));
                }
            }
        }
        warnings
    }

    /// The index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Each link's pose in the root frame with every joint at zero.
    pub fn rest_poses(&self) -> Vec<Pose> {
        self.poses_with(&[])
    }

    /// Each link's pose in the root frame with the joints of `angles` (joint index, radians
    /// about its axis) turned and every other joint at zero.
    pub fn poses_with(&self, angles: &[(usize, f32)]) -> Vec<Pose> {
        let mut poses = vec![None; self.links.len()];
        poses[self.root] = Some(Pose::IDENTITY);
        // Joints may come in any order: sweep until every reachable link is placed.
        let mut changed = true;
        while changed {
            changed = false;
            for (j, joint) in self.joints.iter().enumerate() {
                if let (Some(parent), None) = (poses[joint.parent], poses[joint.child]) {
                    let at_rest = parent * joint.origin;
                    poses[joint.child] = Some(match angles.iter().find(|(i, _)| *i == j) {
                        Some(&(_, angle)) => {
                            at_rest
                                * Pose::from_rotation(Rotation::from_axis_angle(joint.axis, angle))
                        }
                        None => at_rest,
                    });
                    changed = true;
                }
            }
        }
        poses
            .into_iter()
            .map(|p| p.unwrap_or(Pose::IDENTITY))
            .collect()
    }

    /// The drive wheels `robot` names (`robot.left_wheels` / `robot.right_wheels`), or, when it
    /// names none, those found by [`RobotModel::drive_wheels`].
    pub fn drive_wheels_of(&self, robot: &crate::scenario::RobotParams) -> Result<DriveWheels> {
        if robot.left_wheels.is_empty() != robot.right_wheels.is_empty() {
            return Err(Error::scenario(
                "scenario",
                "`robot.left_wheels` and `robot.right_wheels`: name the wheels of both sides, or \
                 neither",
            ));
        }
        let names = (!robot.left_wheels.is_empty())
            .then_some((robot.left_wheels.as_slice(), robot.right_wheels.as_slice()));
        self.drive_wheels(names)
    }

    /// The continuous joints, split into left and right by the sign of their y in the root frame;
    /// `names`, when given, picks the (left, right) joints by name instead (continuous or
    /// revolute). Every wheel must roll on the same radius.
    pub fn drive_wheels(&self, names: Option<(&[String], &[String])>) -> Result<DriveWheels> {
        let error = |message: String| Error::Robot {
            path: self.source.clone(),
            message,
        };
        let rest = self.rest_poses();
        let (left, right): (Vec<usize>, Vec<usize>) = match names {
            Some((left, right)) => {
                let find = |name: &String| {
                    let j = self
                        .joints
                        .iter()
                        .position(|j| &j.name == name)
                        .ok_or_else(|| error(format!("no joint named `{name}`")))?;
                    if self.joints[j].kind == JointKind::Fixed {
                        return Err(error(format!(
                            "joint `{name}` is fixed: a drive wheel must be a continuous or \
                             revolute joint (check robot.left_wheels / robot.right_wheels)"
                        )));
                    }
                    Ok(j)
                };
                (
                    left.iter().map(find).collect::<Result<_>>()?,
                    right.iter().map(find).collect::<Result<_>>()?,
                )
            }
            None => {
                let wheels: Vec<usize> = (0..self.joints.len())
                    .filter(|&j| self.joints[j].kind == JointKind::Continuous)
                    .collect();
                wheels
                    .iter()
                    .partition(|&&j| rest[self.joints[j].child].translation.y > 0.0)
            }
        };
        if left.is_empty() || right.is_empty() {
            let movable: Vec<&str> = self
                .joints
                .iter()
                .filter(|j| j.kind != JointKind::Fixed)
                .map(|j| j.name.as_str())
                .collect();
            return Err(error(format!(
                "no drive wheels found: a differential drive needs wheels on both sides (found \
                 {} left, {} right among the continuous joints); name them with \
                 robot.left_wheels and robot.right_wheels (movable joints here: {})",
                left.len(),
                right.len(),
                if movable.is_empty() {
                    "none".to_string()
                } else {
                    movable.join(", ")
                }
            )));
        }
        let radius_of = |j: usize| {
            self.wheel_radius(j).ok_or_else(|| {
                error(format!(
                    "wheel link `{}` (joint `{}`) has no cylinder or sphere collision shape to \
                     roll on",
                    self.links[self.joints[j].child].name, self.joints[j].name
                ))
            })
        };
        let radius_m = radius_of(left[0])?;
        for &j in left.iter().chain(&right) {
            let r = radius_of(j)?;
            if (r - radius_m).abs() > 1e-6 {
                return Err(error(format!(
                    "wheels of different radii: joint `{}` rolls on {r} m but joint `{}` on \
                     {radius_m} m; one wheel speed per side needs one radius",
                    self.joints[j].name, self.joints[left[0]].name
                )));
            }
        }
        let mean_y = |side: &[usize]| {
            side.iter()
                .map(|&j| rest[self.joints[j].child].translation.y)
                .sum::<f32>()
                / side.len() as f32
        };
        let tread_m = mean_y(&left) - mean_y(&right);
        if tread_m.is_nan() || tread_m <= 0.0 {
            return Err(error(format!(
                "the left wheels stand {:.4} m from the right ones: the left (+y) side's wheels must \
                 be left of the right side's (check robot.left_wheels / robot.right_wheels)",
                tread_m
            )));
        }
        Ok(DriveWheels {
            left,
            right,
            radius_m,
            tread_m,
        })
    }

    fn wheel_radius(&self, joint: usize) -> Option<f32> {
        let link = &self.links[self.joints[joint].child];
        link.collisions.iter().find_map(|c| match c.geometry {
            Geometry::Cylinder { radius, .. } | Geometry::Sphere { radius } => Some(radius),
            _ => None,
        })
    }
}

/// Where XML text stops being well-formed: (line, column, what), both from 1. None for
/// well-formed XML (whose URDF is wrong in another way).
fn xml_error_position(text: &str) -> Option<(u64, u64, String)> {
    use xml::common::Position;
    let reader = xml::reader::EventReader::new(text.as_bytes());
    for event in reader {
        if let Err(e) = event {
            let position = e.position();
            return Some((position.row + 1, position.column + 1, e.msg().to_string()));
        }
    }
    None
}

/// URDF `rpy` (fixed-axis roll about x, then pitch about y, then yaw about z) and `xyz`.
pub fn urdf_pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    let rotation = Rotation::from_euler(
        rapier3d::glamx::glam::EulerRot::ZYX,
        rpy[2] as f32,
        rpy[1] as f32,
        rpy[0] as f32,
    );
    Pose::from_parts(
        Vector::new(xyz[0] as f32, xyz[1] as f32, xyz[2] as f32),
        rotation,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_husky_has_the_reference_dimensions() {
        let husky = RobotModel::builtin_husky().unwrap();
        let base = &husky.links[husky.link_index("base_link").unwrap()];
        let inertial = base.inertial.as_ref().unwrap();
        assert_eq!(inertial.mass_kg, 33.455);
        assert_eq!(inertial.inertia[0], 0.6022);
        assert_eq!(inertial.inertia[5], 2.0296);
        assert_eq!(
            base.collisions[0].geometry,
            Geometry::Box {
                size: [1.0074, 0.5709, 0.2675]
            }
        );
        assert!((base.collisions[0].origin.translation.z - 0.12498).abs() < 1e-6);
        let rest = husky.rest_poses();
        assert!(
            (rest[husky.link_index("base_link").unwrap()].translation.z - 0.14493).abs() < 1e-6
        );
        let wheels = husky.drive_wheels(None).unwrap();
        assert_eq!(wheels.radius_m, 0.17775);
        assert_eq!((wheels.left.len(), wheels.right.len()), (2, 2));
        for &j in &wheels.left {
            assert!(husky.joints[j].name.contains("left"));
        }
        let fl = &rest[husky.link_index("front_left_wheel_link").unwrap()];
        assert!((fl.translation - Vector::new(0.256, 0.2854, 0.14493 + 0.03282)).length() < 1e-6);
        assert!(
            base.visuals.iter().all(|v| v.colour[0] < 0.1),
            "black chassis"
        );
    }

    #[test]
    fn rpy_follows_the_urdf_convention() {
        // Yaw 90°: x → y.
        let p = urdf_pose([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!((p.rotation * Vector::X - Vector::Y).length() < 1e-6);
        // Roll 90° then yaw 90°: z → -y (roll) → x (yaw).
        let p = urdf_pose(
            [0.0; 3],
            [
                std::f64::consts::FRAC_PI_2,
                0.0,
                std::f64::consts::FRAC_PI_2,
            ],
        );
        assert!((p.rotation * Vector::Z - Vector::X).length() < 1e-6);
    }

    #[test]
    fn drive_wheels_by_name_and_errors() {
        let husky = RobotModel::builtin_husky().unwrap();
        let left = vec!["rear_left_wheel".to_string()];
        let right = vec!["rear_right_wheel".to_string()];
        let wheels = husky.drive_wheels(Some((&left, &right))).unwrap();
        assert_eq!(wheels.left.len(), 1);
        let wrong = vec!["nope".to_string()];
        let e = husky.drive_wheels(Some((&wrong, &right))).unwrap_err();
        assert!(e.to_string().contains("nope"), "{e}");
    }

    #[test]
    fn malformed_xml_names_its_line() {
        let text = "<robot name=\"r\">\n<link name=\"a\">\n<visual>\n</link>\n</robot>\n";
        let e = RobotModel::from_str(text, Path::new("bad.urdf"), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.urdf") && e.contains("line 4"), "{e}");
    }

    #[test]
    fn a_fixed_joint_named_as_a_wheel_is_an_input_error() {
        let husky = RobotModel::builtin_husky().unwrap();
        let fixed = husky
            .joints
            .iter()
            .find(|j| j.kind == JointKind::Fixed)
            .unwrap()
            .name
            .clone();
        let left = vec!["rear_left_wheel".to_string()];
        let e = husky
            .drive_wheels(Some((&left, std::slice::from_ref(&fixed))))
            .unwrap_err();
        assert!(matches!(e, Error::Robot { .. }));
        assert!(
            e.to_string().contains(&fixed) && e.to_string().contains("fixed"),
            "{e}"
        );
    }

    #[test]
    fn wheels_of_different_radii_are_refused() {
        let mut husky = RobotModel::builtin_husky().unwrap();
        let j = husky
            .joints
            .iter()
            .position(|j| j.name == "rear_right_wheel")
            .unwrap();
        let link = husky.joints[j].child;
        for c in &mut husky.links[link].collisions {
            if let Geometry::Cylinder { radius, .. } = &mut c.geometry {
                *radius = 0.2;
            }
        }
        let e = husky.drive_wheels(None).unwrap_err().to_string();
        assert!(
            e.contains("different radii") && e.contains("rear_right_wheel"),
            "{e}"
        );
    }
}
