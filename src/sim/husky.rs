//! A URDF robot (the Husky by default) as rapier3d rigid bodies on velocity-controlled wheels.
//!
//! Links joined by fixed joints become one body; every continuous or revolute joint becomes an
//! impulse joint between two bodies. Impulse joints, not multibody ones: multibody wheels turn a
//! fraction of what the Husky turns in reality. The wheels overlap the chassis box, so joint
//! contacts are off.

use rapier3d::prelude::*;

use super::{Contact, Robot};
use crate::error::{Error, Result};
use crate::model::{Collision, DriveWheels, Geometry, JointKind, Link, RobotModel};
use crate::plan::{Cell, Plan};
use crate::planar::{LinkPose, Pose2, WheelSpeeds, wrap};
use crate::scenario::{PhysicsParams, Scenario, WallBoxes};

/// Friction of the ground and of the robot's collision shapes.
const FRICTION: f32 = 1.0;
/// Motor factor ≥ 1e4 behaves like a rigid velocity constraint; lower is soft and drifts.
const MOTOR_FACTOR: f32 = 1.0e4;
/// Wheel motor torque limit (N·m).
const MOTOR_MAX_TORQUE: f32 = 500.0;
/// Height of the robot's root frame above the ground at spawn (m).
const SPAWN_HEIGHT_M: f32 = 0.1;
/// Wall boxes are this tall (m).
const WALL_HEIGHT_M: f32 = 0.5;
/// The robot's colliders: they meet the ground and the walls, never each other, so the broad
/// phase makes no pairs among the robot's own links.
const ROBOT_GROUPS: InteractionGroups = InteractionGroups::new(
    Group::GROUP_1,
    Group::ALL.difference(Group::GROUP_1),
    InteractionTestMode::And,
);

/// The walls' boxes as their centres and half sides (m): one per wall cell, or one per
/// rectangle of wall cells, as `physics.walls` says.
pub fn wall_boxes(plan: &Plan, scenario: &Scenario) -> Vec<([f64; 2], [f64; 2])> {
    match scenario
        .physics
        .effective_walls(scenario.map.file.is_some())
    {
        WallBoxes::Cells => {
            let half = plan.cell_size_m / 2.0;
            plan.grid
                .cells_of(Cell::Wall)
                .map(|cell| (plan.grid.cell_centre(cell, plan.cell_size_m), [half, half]))
                .collect()
        }
        WallBoxes::Merged => plan
            .grid
            .rects_of(Cell::Wall)
            .into_iter()
            .map(|rect| {
                let [x0, y0, x1, y1] = plan.grid.rect_extent(rect, plan.cell_size_m);
                (
                    [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
                    [(x1 - x0) / 2.0, (y1 - y0) / 2.0],
                )
            })
            .collect(),
    }
}

/// The simulated robot in its own world.
pub struct HuskyRobot {
    world: PhysicsWorld,
    /// One rapier body per rigid group of links.
    bodies: Vec<RigidBodyHandle>,
    /// For each link: its body (index into `bodies`) and its pose in that body's frame.
    link_in_body: Vec<(usize, Pose)>,
    link_names: Vec<String>,
    root_body: usize,
    root_link: usize,
    robot_colliders: Vec<ColliderHandle>,
    walls: RigidBodyHandle,
    left: Vec<ImpulseJointHandle>,
    right: Vec<ImpulseJointHandle>,
    /// Per side, each wheel's parent and wheel bodies and its axis in the wheel's frame: what
    /// its encoder reads.
    encoders: [Vec<(RigidBodyHandle, RigidBodyHandle, Vector)>; 2],
    wheel_radius_m: f32,
    physics_dt_s: f64,
    wheels: WheelSpeeds,
}

impl HuskyRobot {
    /// Builds the world (ground, walls, robot) and lets the robot settle at `start`; one that
    /// tips over is built again at 8 substeps × 4 passes (at least) where
    /// `physics.steady_retry` says so.
    pub fn new(model: &RobotModel, plan: &Plan, scenario: &Scenario, start: Pose2) -> Result<Self> {
        let physics = &scenario.physics;
        let first = Self::settled(model, plan, scenario, start, physics);
        let steady = PhysicsParams {
            solver_iterations: physics.solver_iterations.max(STEADY_SUBSTEPS),
            pgs_iterations: physics.pgs_iterations.max(STEADY_PASSES),
            ..physics.clone()
        };
        match first {
            Err(Settling::Tipped(_)) if physics.steady_retry && steady != *physics => {
                Self::settled(model, plan, scenario, start, &steady).map_err(Settling::into_error)
            }
            other => other.map_err(Settling::into_error),
        }
    }

    /// Builds the world with the solver of `physics` and lets the robot settle.
    fn settled(
        model: &RobotModel,
        plan: &Plan,
        scenario: &Scenario,
        start: Pose2,
        physics: &PhysicsParams,
    ) -> std::result::Result<Self, Settling> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        let params = &mut world.integration_parameters;
        params.dt = (1.0 / physics.rate_hz) as f32;
        params.num_solver_iterations = physics.solver_iterations;
        params.num_internal_pgs_iterations = physics.pgs_iterations;
        // No continuous collision detection: a robot at a few m/s moves millimetres a step, and
        // the walls are half a metre thick.
        params.max_ccd_substeps = 0;

        // ── Ground ──────────────────────────────────────────────
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        world.insert_collider(
            ColliderBuilder::new(SharedShape::halfspace(Vector::Z)).friction(FRICTION),
            Some(ground),
        );

        // ── Walls: one fixed box per wall cell, or per rectangle of them ──
        let walls = world.insert_body(RigidBodyBuilder::fixed());
        let boxes = wall_boxes(plan, scenario);
        for ([x, y], [hx, hy]) in boxes {
            world.insert_collider(
                ColliderBuilder::cuboid(hx as f32, hy as f32, WALL_HEIGHT_M / 2.0)
                    .translation(Vector::new(x as f32, y as f32, WALL_HEIGHT_M / 2.0)),
                Some(walls),
            );
        }

        // ── Robot: bodies, colliders, wheel joints ───────────────
        let spawn = Pose::from_parts(
            Vector::new(start.x as f32, start.y as f32, SPAWN_HEIGHT_M),
            Rotation::from_rotation_z(start.yaw as f32),
        );
        let built = build_robot(&mut world, model, spawn)?;
        let wheels = model.drive_wheels_of(&scenario.robot)?;
        // `drive_wheels` only returns movable joints, and every movable joint got a handle.
        let joint_of = |j: usize| {
            built.joint_handles[j].ok_or_else(|| Error::Robot {
                path: model.source.clone(),
                message: format!(
                    "joint `{}` is not a continuous or revolute joint, so it cannot drive a wheel",
                    model.joints[j].name
                ),
            })
        };
        let left = wheels
            .left
            .iter()
            .map(|&j| joint_of(j))
            .collect::<Result<Vec<_>>>()?;
        let right = wheels
            .right
            .iter()
            .map(|&j| joint_of(j))
            .collect::<Result<Vec<_>>>()?;

        let encoder = |joints: &[usize]| -> Vec<(RigidBodyHandle, RigidBodyHandle, Vector)> {
            joints
                .iter()
                .map(|&j| {
                    let joint = &model.joints[j];
                    let body = |link: usize| built.bodies[built.link_in_body[link].0];
                    (body(joint.parent), body(joint.child), joint.axis)
                })
                .collect()
        };
        let encoders = [encoder(&wheels.left), encoder(&wheels.right)];
        let built_masses = SettleMasses {
            chassis_kg: built.masses[built.root_body],
            wheel_kg: wheels
                .left
                .iter()
                .chain(&wheels.right)
                .map(|&j| built.masses[built.link_in_body[model.joints[j].child].0])
                .fold(f32::INFINITY, f32::min),
        };
        let mut robot = HuskyRobot {
            world,
            bodies: built.bodies,
            link_in_body: built.link_in_body,
            link_names: model.links.iter().map(|l| l.name.clone()).collect(),
            root_body: built.root_body,
            root_link: model.root,
            robot_colliders: built.colliders,
            walls,
            left,
            right,
            encoders,
            wheel_radius_m: wheels.radius_m,
            physics_dt_s: 1.0 / physics.rate_hz,
            wheels: WheelSpeeds::STOP,
        };

        // ── Settle on the ground, wheels held still ──────────────
        robot.set_wheels(WheelSpeeds::STOP);
        let settle_steps = (physics.settle_s * physics.rate_hz).round() as usize;
        for _ in 0..settle_steps {
            robot.world.step();
        }
        robot.check_upright(|tilt_deg| tipped_over(tilt_deg, physics, &built_masses, &wheels))?;
        Ok(robot)
    }

    fn root(&self) -> &RigidBody {
        &self.world.bodies[self.bodies[self.root_body]]
    }

    /// The root link's world pose.
    fn root_pose(&self) -> Pose {
        let (_, offset) = self.link_in_body[self.root_link];
        *self.root().position() * offset
    }

    /// An error when the robot fell through the ground or tipped over while settling; a tip is
    /// `tipped(tilt in degrees)`.
    fn check_upright(
        &self,
        tipped: impl FnOnce(f32) -> Error,
    ) -> std::result::Result<(), Settling> {
        let pose = self.root_pose();
        if !pose.translation.is_finite() || pose.translation.z < -0.5 {
            return Err(Settling::Other(Error::Simulation(format!(
                "the robot fell through the ground while settling (root at z = {:.2} m)",
                pose.translation.z
            ))));
        }
        let up = pose.rotation * Vector::Z;
        if up.z < 0.7 {
            return Err(Settling::Tipped(tipped(
                up.z.clamp(-1.0, 1.0).acos().to_degrees(),
            )));
        }
        Ok(())
    }

    /// True when any robot collider has an active contact with a wall.
    fn touches_wall(&self) -> bool {
        self.robot_colliders.iter().any(|&collider| {
            self.world.contact_pairs_with(collider).any(|pair| {
                let other = if pair.collider1 == collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                self.world.colliders[other].parent() == Some(self.walls)
                    && pair.has_any_active_contact()
            })
        })
    }

    fn set_motor(&mut self, joint: ImpulseJointHandle, surface_speed: f64) {
        let target = (surface_speed as f32) / self.wheel_radius_m;
        if let Some(joint) = self.world.impulse_joints.get_mut(joint, true) {
            joint
                .data
                .set_motor_velocity(JointAxis::AngX, target, MOTOR_FACTOR)
                .set_motor_max_force(JointAxis::AngX, MOTOR_MAX_TORQUE);
        }
    }
}

/// Why a robot could not be built and settled: it tipped over (and may stand with a steadier
/// solver), or anything else.
enum Settling {
    Tipped(Error),
    Other(Error),
}

impl From<Error> for Settling {
    fn from(e: Error) -> Self {
        Settling::Other(e)
    }
}

impl Settling {
    fn into_error(self) -> Error {
        match self {
            Settling::Tipped(e) | Settling::Other(e) => e,
        }
    }
}

/// What [`build_robot`] put in the world.
struct BuiltRobot {
    bodies: Vec<RigidBodyHandle>,
    link_in_body: Vec<(usize, Pose)>,
    root_body: usize,
    colliders: Vec<ColliderHandle>,
    /// Per model joint: the impulse joint, for movable joints.
    joint_handles: Vec<Option<ImpulseJointHandle>>,
    /// Per body: its mass (kg).
    masses: Vec<f32>,
}

/// The chassis' mass and the lightest drive wheel's, for the settling error.
struct SettleMasses {
    chassis_kg: f32,
    wheel_kg: f32,
}

/// The solver the settling error suggests: eight substeps of four passes hold a TurtleBot3's
/// 28.5 g wheels under its 0.94 kg chassis after the spawn's drop (docs/robots.md).
const STEADY_SUBSTEPS: usize = 8;
const STEADY_PASSES: usize = 4;

/// The error of a robot that tipped over (`tilt_deg`) while settling, with what to do: a chassis
/// many times its wheels' mass, dropped from the spawn height, is more than a solver of few
/// substeps and passes holds up (rapier's impulse joints converge slowly when the masses they
/// join differ a lot); more of both settle it.
fn tipped_over(
    tilt_deg: f32,
    physics: &PhysicsParams,
    masses: &SettleMasses,
    wheels: &DriveWheels,
) -> Error {
    let message = format!("the robot tipped over while settling (tilted {tilt_deg:.0}°)");
    if physics.solver_iterations >= STEADY_SUBSTEPS && physics.pgs_iterations >= STEADY_PASSES {
        return Error::Simulation(format!(
            "{message}, even at {} × {} (physics.solver_iterations × physics.pgs_iterations)",
            physics.solver_iterations, physics.pgs_iterations
        ));
    }
    Error::Simulation(format!(
        "{message}: its chassis ({:.3} kg) is {:.0}× its lightest wheel ({:.1} g), and it fell \
         {SPAWN_HEIGHT_M} m ({:.1} wheel radii) onto the ground; the solver's {} × {} \
         (physics.solver_iterations × physics.pgs_iterations) does not hold that up: set them \
         to {STEADY_SUBSTEPS} and {STEADY_PASSES}, or leave physics.steady_retry on \
         (docs/robots.md)",
        masses.chassis_kg,
        masses.chassis_kg / masses.wheel_kg,
        masses.wheel_kg * 1000.0,
        SPAWN_HEIGHT_M / wheels.radius_m,
        physics.solver_iterations,
        physics.pgs_iterations,
    ))
}

/// Adds the robot's bodies, colliders and joints at `spawn` (the root link's world pose).
fn build_robot(world: &mut PhysicsWorld, model: &RobotModel, spawn: Pose) -> Result<BuiltRobot> {
    let rest = model.rest_poses();
    let error = |message: String| Error::Robot {
        path: model.source.clone(),
        message,
    };

    // Which link heads each link's rigid group: the root, or the child of a movable joint.
    let mut head = vec![model.root; model.links.len()];
    let mut changed = true;
    while changed {
        changed = false;
        for joint in &model.joints {
            let wanted = if joint.kind == JointKind::Fixed {
                head[joint.parent]
            } else {
                joint.child
            };
            if head[joint.child] != wanted {
                head[joint.child] = wanted;
                changed = true;
            }
        }
    }
    let mut heads: Vec<usize> = head.clone();
    heads.sort_unstable();
    heads.dedup();
    // The root's group first, so body 0 is the chassis.
    heads.sort_by_key(|&h| h != model.root);

    let mut bodies = Vec::new();
    let mut masses = Vec::new();
    let mut colliders = Vec::new();
    let mut link_in_body = vec![(0, Pose::IDENTITY); model.links.len()];
    for (body_index, &group_head) in heads.iter().enumerate() {
        let members: Vec<usize> = (0..model.links.len())
            .filter(|&l| head[l] == group_head)
            .collect();
        let head_inverse = rest[group_head].inverse();
        let mut mass = MassProperties::default();
        for &link in &members {
            let offset = head_inverse * rest[link];
            link_in_body[link] = (body_index, offset);
            if let Some(inertial) = &model.links[link].inertial {
                let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
                let tensor = rapier3d::glamx::glam::Mat3::from_cols_array(&[
                    ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz,
                ]);
                let local =
                    MassProperties::with_inertia_matrix(Vector::ZERO, inertial.mass_kg, tensor);
                mass += local.transform_by(&(offset * inertial.origin));
            }
        }
        if mass.mass() <= 0.0 || mass.mass().is_nan() {
            let names: Vec<&str> = members
                .iter()
                .map(|&l| model.links[l].name.as_str())
                .collect();
            return Err(error(format!(
                "links {} have no mass: give them an <inertial> with a mass greater than 0",
                names.join(", ")
            )));
        }
        masses.push(mass.mass());
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(spawn * rest[group_head])
                .additional_mass_properties(mass)
                .can_sleep(false),
        );
        for &link in &members {
            let offset = link_in_body[link].1;
            for collision in &model.links[link].collisions {
                let (shape, pose) = link_collider(model, &model.links[link], collision, offset)?;
                let handle = world.insert_collider(
                    ColliderBuilder::new(shape)
                        .position(pose)
                        .density(0.0)
                        .collision_groups(ROBOT_GROUPS)
                        .friction(FRICTION),
                    Some(body),
                );
                colliders.push(handle);
            }
        }
        bodies.push(body);
    }

    let body_of_link = |link: usize| link_in_body[link].0;
    let mut joint_handles = vec![None; model.joints.len()];
    for (j, joint) in model.joints.iter().enumerate() {
        if joint.kind == JointKind::Fixed {
            continue;
        }
        let (parent_body, parent_offset) = link_in_body[joint.parent];
        // The joint frame in the parent body's frame.
        let frame = parent_offset * joint.origin;
        let generic = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_anchor1(frame.translation)
            .local_anchor2(Vector::ZERO)
            .local_axis1(frame.rotation * joint.axis)
            .local_axis2(joint.axis)
            .contacts_enabled(false)
            .motor_velocity(JointAxis::AngX, 0.0, MOTOR_FACTOR)
            .motor_max_force(JointAxis::AngX, MOTOR_MAX_TORQUE)
            .build();
        joint_handles[j] = Some(world.insert_impulse_joint(
            bodies[parent_body],
            bodies[body_of_link(joint.child)],
            generic,
        ));
    }
    if colliders.is_empty() {
        return Err(error("the robot has no collision shapes".into()));
    }
    Ok(BuiltRobot {
        bodies,
        link_in_body,
        root_body: 0,
        colliders,
        joint_handles,
        masses,
    })
}

/// The robot's own footprint (m): the length and width of the smallest box centred on its root
/// frame that holds every collision shape at rest.
pub fn collision_footprint_m(model: &RobotModel) -> Result<[f64; 2]> {
    let rest = model.rest_poses();
    let mut half = [0.0_f32; 2];
    for (link, pose) in model.links.iter().zip(&rest) {
        for collision in &link.collisions {
            let (shape, at) = link_collider(model, link, collision, *pose)?;
            let aabb = shape.compute_aabb(&at);
            for (axis, reach) in half.iter_mut().enumerate() {
                *reach = reach.max(aabb.mins[axis].abs()).max(aabb.maxs[axis].abs());
            }
        }
    }
    if half[0] <= 0.0 || half[1] <= 0.0 {
        return Err(Error::Robot {
            path: model.source.clone(),
            message: "the robot's collision shapes have no extent: set robot.footprint_m".into(),
        });
    }
    Ok(half.map(|h| f64::from(2.0 * h)))
}

/// One of `link`'s collisions as a parry shape and the shape's pose, the link standing at
/// `link_pose`; a shape that cannot be made is an error naming the link.
fn link_collider(
    model: &RobotModel,
    link: &Link,
    collision: &Collision,
    link_pose: Pose,
) -> Result<(SharedShape, Pose)> {
    let shape = collider_shape(&collision.geometry).map_err(|m| Error::Robot {
        path: model.source.clone(),
        message: format!("link `{}`: {m}", link.name),
    })?;
    Ok((
        shape,
        link_pose * collision.origin * shape_frame(&collision.geometry),
    ))
}

/// The parry shape of a URDF collision geometry.
fn collider_shape(geometry: &Geometry) -> Result<SharedShape, String> {
    Ok(match *geometry {
        Geometry::Box { size } => SharedShape::cuboid(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0),
        Geometry::Cylinder { radius, length } => SharedShape::cylinder(length / 2.0, radius),
        Geometry::Capsule { radius, length } => SharedShape::capsule_y(length / 2.0, radius),
        Geometry::Sphere { radius } => SharedShape::ball(radius),
        Geometry::Mesh { ref path, scale } => {
            let mesh = crate::model::mesh::load_mesh(path)
                .map_err(|e| e.to_string())?
                .scaled(scale);
            let points: Vec<Vector> = mesh
                .positions
                .iter()
                .map(|p| Vector::from_array(*p))
                .collect();
            SharedShape::convex_hull(&points)
                .ok_or_else(|| format!("collision mesh {} has no volume", path.display()))?
        }
    })
}

/// URDF cylinders and capsules lie along z, parry's along y: this turns parry's y onto z.
fn shape_frame(geometry: &Geometry) -> Pose {
    match geometry {
        Geometry::Cylinder { .. } | Geometry::Capsule { .. } => {
            Pose::from_rotation(Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2))
        }
        _ => Pose::IDENTITY,
    }
}

impl Robot for HuskyRobot {
    fn name(&self) -> &str {
        "husky"
    }

    fn pose(&self) -> Pose2 {
        let pose = self.root_pose();
        let forward = pose.rotation * Vector::X;
        Pose2 {
            x: f64::from(pose.translation.x),
            y: f64::from(pose.translation.y),
            yaw: wrap(f64::from(forward.y).atan2(f64::from(forward.x))),
        }
    }

    fn set_wheels(&mut self, wheels: WheelSpeeds) {
        self.wheels = wheels;
        for joint in self.left.clone() {
            self.set_motor(joint, wheels.left);
        }
        for joint in self.right.clone() {
            self.set_motor(joint, wheels.right);
        }
    }

    fn advance(&mut self, dt_s: f64) -> Contact {
        let steps = (dt_s / self.physics_dt_s).round() as usize;
        let mut touching = 0;
        for _ in 0..steps {
            self.world.step();
            touching += usize::from(self.touches_wall());
        }
        Contact {
            steps: touching,
            seconds: touching as f64 * self.physics_dt_s,
        }
    }

    /// The wheels' spin relative to their parent bodies, as surface speed, averaged per side.
    fn measured_wheels(&self) -> Option<WheelSpeeds> {
        let side = |wheels: &[(RigidBodyHandle, RigidBodyHandle, Vector)]| {
            let speeds = wheels.iter().map(|&(parent, wheel, axis)| {
                let (parent, wheel) = (&self.world.bodies[parent], &self.world.bodies[wheel]);
                let spin = wheel.angvel() - parent.angvel();
                f64::from(spin.dot(wheel.rotation() * axis) * self.wheel_radius_m)
            });
            speeds.sum::<f64>() / wheels.len().max(1) as f64
        };
        Some(WheelSpeeds {
            left: side(&self.encoders[0]),
            right: side(&self.encoders[1]),
        })
    }

    fn hold_duration(&self, duration_s: f64) -> f64 {
        (duration_s / self.physics_dt_s).round() * self.physics_dt_s
    }

    fn link_poses(&self) -> Vec<LinkPose> {
        self.link_in_body
            .iter()
            .map(|&(body, offset)| {
                let pose = *self.world.bodies[self.bodies[body]].position() * offset;
                LinkPose {
                    translation: pose.translation.to_array(),
                    rotation: pose.rotation.to_array(),
                }
            })
            .collect()
    }

    fn link_names(&self) -> Vec<String> {
        self.link_names.clone()
    }
}
