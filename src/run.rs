//! Runs: one loop that drives any controller on any robot with any pose source, and the record
//! of each run that the table, the figures and the renderer read.
//!
//! [`drive`] is the loop; [`execute`] plans and drives one [`RunSpec`] into a [`Record`] (in two
//! steps, [`Prepared::new`] then [`Prepared::execute`], for a caller's own controller);
//! [`run_all`] does that for many specs on every core. [`load_scenario`] is the loader the
//! command line uses: the scenario, checked down to its map and every run's overrides.

use std::path::Path;
use std::sync::Arc;

use crate::control::{self, Controller, Hold};
use crate::error::{Error, Result};
use crate::model::RobotModel;
use crate::navigate::{Navigator, Replanner};
use crate::plan::{Costmap2d, Plan, RobotShape, global_shape, load_map};
use crate::planar::{Pose2, WheelSpeeds};
use crate::scenario::{
    BUILTIN_HUSKY_FOOTPRINT_M, BUILTIN_HUSKY_TREAD_M, BUILTIN_HUSKY_WHEEL_SEPARATION_MULTIPLIER,
    ControlParams, FollowerKind, Mode, PlannerAlgorithm, RunSpec, Scenario,
};
use crate::sensing::{self, Localizer};
use crate::sim::{Robot, build_robot_from};
use crate::trace::{Metrics, Prediction, Sample, SegmentEnd, Trace};

/// Loads the scenario (`path` on top of the embedded default, then `overrides`) and checks what
/// the scenario alone cannot: that its map and the map of every run parse into a grid.
pub fn load_scenario(path: Option<&Path>, overrides: &[String]) -> Result<Scenario> {
    let scenario = Scenario::load(path, overrides)?;
    let origin = path.map_or("scenario".to_string(), |p| p.display().to_string());
    load_map(&scenario.map, &scenario.base_dir).map_err(|e| in_origin(&origin, e))?;
    for spec in &scenario.runs {
        let run = spec.scenario(&scenario)?;
        // A run that keeps the scenario's map was checked above (a map file is read once).
        if run.map != scenario.map {
            load_map(&run.map, &run.base_dir)
                .map_err(|e| in_origin(&format!("{origin}: [[runs]] `{}`", spec.label), e))?;
        }
    }
    Ok(scenario)
}

/// The command-line overrides that a run's own `set` shadows, as warnings. Precedence: a run's
/// `set` overrides the scenario, a command-line `--set` overrides the scenario for every run but
/// not a run's own `set`.
pub fn shadowed_overrides(scenario: &Scenario, overrides: &[String]) -> Vec<String> {
    let key = |assignment: &str| {
        assignment
            .split('=')
            .next()
            .unwrap_or("")
            .trim()
            .to_string()
    };
    let mut warnings = Vec::new();
    for assignment in overrides {
        let wanted = key(assignment);
        for run in &scenario.runs {
            if let Some(own) = run.set.iter().find(|a| key(a) == wanted) {
                warnings.push(format!(
                    "--set {assignment} does not reach run `{}`: its own set {own:?} wins",
                    run.label
                ));
            }
        }
    }
    warnings
}

fn in_origin(origin: &str, error: Error) -> Error {
    match error {
        Error::Scenario(e) => Error::scenario(format!("{origin}: {}", e.origin), e.message),
        other => other,
    }
}

/// Drives `robot` along `plan` in `mode` (the mode's controller, with `scenario`'s `[control]`;
/// the truth, or dead reckoning for `odometry`) and records what happened. Fails only where a
/// Nav2 follower's costmap cannot be built. The tread is `control.tread_m`, or where that is
/// absent the builtin Husky's ([`ControlParams::tread`]): for another robot, set it (as
/// [`execute`] does from the robot's description).
pub fn run(robot: &mut dyn Robot, plan: &Plan, scenario: &Scenario, mode: Mode) -> Result<Trace> {
    let control = &scenario.control;
    let mut localizer = sensing::for_mode(mode, control.tread());
    let mut controller = controller_for(mode, plan, scenario)?;
    let mut trace = drive(
        robot,
        controller.as_mut(),
        localizer.as_mut(),
        plan,
        control,
        mode,
    );
    trace.planner = scenario.planner.algorithm().as_str().to_string();
    Ok(trace)
}

/// The controller a run of `mode` on `plan` uses: the mode's ([`control::for_mode`]), with
/// Nav2's navigator above a follower where [`navigates`] says so.
pub fn controller_for(mode: Mode, plan: &Plan, scenario: &Scenario) -> Result<Box<dyn Controller>> {
    let shape = control::costmap_shape(scenario);
    let mut controller = control::for_mode(mode, plan, &scenario.control, shape.clone())?;
    if mode != Mode::Open && navigates(scenario) {
        controller = Box::new(navigator(controller, plan, scenario, shape)?);
    }
    controller.keep_samples(scenario.render.mppi_samples as usize);
    Ok(controller)
}

/// Whether a closed-loop run of `scenario` has Nav2's navigator above its follower:
/// `nav2.recoveries`, else for Nav2's followers.
pub fn navigates(scenario: &Scenario) -> bool {
    scenario.nav2.recoveries.unwrap_or(matches!(
        scenario.control.follower,
        FollowerKind::RegulatedPurePursuit | FollowerKind::Mppi
    ))
}

/// `follower` with Nav2's navigator above it: replanning with NavFn where the scenario plans
/// with it, the behaviours' motions checked on the followers' costmap of a robot of `shape`.
fn navigator(
    follower: Box<dyn Controller>,
    plan: &Plan,
    scenario: &Scenario,
    shape: RobotShape,
) -> Result<Navigator> {
    let control = &scenario.control;
    let local = Costmap2d::new(&plan.grid, plan.cell_size_m, &control.costmap, shape)
        .map_err(|why| Error::scenario("`control.costmap.resolution`", why))?;
    let replanner = match scenario.planner.algorithm() {
        PlannerAlgorithm::Astar => None,
        PlannerAlgorithm::Navfn => Some(Replanner {
            costmap: Arc::new(
                Costmap2d::global(
                    &plan.grid,
                    plan.cell_size_m,
                    &scenario.planner.global_costmap,
                    global_shape(scenario),
                )
                .map_err(|why| Error::scenario("`planner.global_costmap.resolution`", why))?,
            ),
            navfn: scenario.planner.navfn.clone(),
        }),
    };
    Ok(Navigator::new(
        follower,
        &plan.waypoints,
        replanner,
        Arc::new(local),
        &scenario.nav2,
        control,
    ))
}

/// The run loop. At each decision the localizer gives the controller a pose, the controller a
/// command; a tick command is held one control period, a segment for its duration (sampled at
/// every control tick on the way). The decision on which the controller reports done still
/// holds its command before the loop ends; a run stops at the timeout.
pub fn drive(
    robot: &mut dyn Robot,
    controller: &mut dyn Controller,
    localizer: &mut dyn Localizer,
    plan: &Plan,
    control: &ControlParams,
    mode: Mode,
) -> Trace {
    let period = 1.0 / control.rate_hz;
    let max_ticks = (control.timeout_s * control.rate_hz).round() as usize;
    let mut recorder = Recorder::new(robot, mode, controller.name(), localizer.name());
    let mut t = 0.0;
    // The index of the next control tick to reach (tick k is at k × period).
    let mut tick = 1usize;
    while !controller.done() && tick - 1 < max_ticks {
        let measured = localizer.estimate(t, robot.pose());
        recorder.fix = localizer.take_new_fix().or(recorder.fix);
        controller.set_position_sigma(localizer.position_sigma_m());
        if let Some(state) = localizer.filter_state() {
            let filter = recorder.trace.filter.get_or_insert_with(Default::default);
            filter.note(
                t,
                (state.particles, state.converged),
                state.scan,
                state.update,
            );
            if state.update.is_some() {
                filter.clouds.push((t, localizer.particle_positions()));
            }
        }
        let command = controller.step(t, measured);
        if let Some(samples) = controller.samples() {
            recorder.trace.predictions.push(Prediction {
                t_s: t,
                samples: samples.clone(),
            });
        }
        let estimate = (!localizer.is_truth()).then_some(measured);
        recorder.sample(robot, t, command.wheels, estimate);
        robot.set_wheels(command.wheels);
        match command.hold {
            Hold::Tick => {
                recorder.advance(robot, localizer, command.wheels, period);
                t = tick as f64 * period;
                tick += 1;
            }
            Hold::Segment {
                index,
                kind,
                duration_s,
            } => {
                // A segment never outlasts the run's timeout.
                let max_t = max_ticks as f64 * period;
                let end = (t + robot.hold_duration(duration_s)).min(max_t.max(t));
                loop {
                    let next_tick = tick as f64 * period;
                    if next_tick >= end - 1e-9 {
                        break;
                    }
                    recorder.advance(robot, localizer, command.wheels, next_tick - t);
                    t = next_tick;
                    tick += 1;
                    let estimate = estimate_of(localizer, t, robot.pose());
                    recorder.sample(robot, t, command.wheels, estimate);
                }
                recorder.advance(robot, localizer, command.wheels, end - t);
                t = end;
                while (tick as f64 * period) <= t + 1e-9 {
                    tick += 1;
                }
                recorder.trace.segment_ends.push(SegmentEnd {
                    index,
                    kind,
                    commanded_s: duration_s,
                    t_s: t,
                    pose: robot.pose(),
                    contact_steps: recorder.contact_steps,
                });
            }
        }
    }
    robot.set_wheels(WheelSpeeds::STOP);
    let estimate = estimate_of(localizer, t, robot.pose());
    recorder.sample(robot, t, WheelSpeeds::STOP, estimate);
    let mut trace = recorder.trace;
    trace.finished = controller.done();
    if let Some(navigation) = controller.navigation() {
        trace.navigation = navigation.clone();
        // A navigator that gave up stopped without arriving, in its own belief too.
        trace.finished &= navigation.failure.is_none();
    }
    trace.metrics = Metrics::from_trace(&trace, plan, control);
    if !controller.done_means_arrived() {
        // Its being done says it stopped, not that it arrived: judged by where the robot ends.
        trace.metrics.reached = trace.metrics.goal_error_m < control.goal_tolerance_m;
    }
    trace
}

fn estimate_of(localizer: &mut dyn Localizer, t_s: f64, truth: Pose2) -> Option<Pose2> {
    (!localizer.is_truth()).then(|| localizer.estimate(t_s, truth))
}

/// Collects samples and contact totals as a run goes.
struct Recorder {
    trace: Trace,
    contact_steps: usize,
    contact_s: f64,
    /// A fix that arrived since the last sample.
    fix: Option<Pose2>,
}

impl Recorder {
    fn new(robot: &dyn Robot, mode: Mode, controller: &str, sensing: &str) -> Self {
        Recorder {
            trace: Trace {
                robot: robot.name().to_string(),
                mode,
                controller: controller.into(),
                sensing: sensing.into(),
                finished: false,
                link_names: robot.link_names(),
                samples: Vec::new(),
                segment_ends: Vec::new(),
                breaks: Vec::new(),
                predictions: Vec::new(),
                filter: None,
                metrics: Metrics::default(),
                planner: String::new(),
                navigation: Default::default(),
            },
            contact_steps: 0,
            contact_s: 0.0,
            fix: None,
        }
    }

    fn sample(
        &mut self,
        robot: &dyn Robot,
        t_s: f64,
        wheels: WheelSpeeds,
        estimate: Option<Pose2>,
    ) {
        self.trace.samples.push(Sample {
            t_s,
            pose: robot.pose(),
            wheels,
            contact_steps: self.contact_steps,
            contact_s: self.contact_s,
            estimate,
            fix: self.fix.take(),
            links: robot.link_poses(),
        });
    }

    fn advance(
        &mut self,
        robot: &mut dyn Robot,
        localizer: &mut dyn Localizer,
        wheels: WheelSpeeds,
        dt_s: f64,
    ) {
        let contact = robot.advance(dt_s);
        self.contact_steps += contact.steps;
        self.contact_s += contact.seconds;
        localizer.advanced(wheels, robot.measured_wheels(), dt_s);
    }
}

/// One run, as every consumer reads it: what was asked, the scenario and plan it ran on, and
/// what it did.
#[derive(Debug, Clone)]
pub struct Record {
    /// The run as the scenario gave it.
    pub spec: RunSpec,
    /// The run's own scenario: the base with its `set` overrides applied.
    pub scenario: Scenario,
    /// The plan it followed.
    pub plan: Plan,
    /// What it did.
    pub trace: Trace,
    /// The run's colour (sRGB bytes).
    pub colour: [u8; 3],
}

impl Record {
    /// The run's label.
    pub fn label(&self) -> &str {
        &self.spec.label
    }

    /// The run's scanner, where it took scans (AMCL): to read any of them again.
    pub fn scanner(&self) -> Option<crate::sensing::lidar::Scanner> {
        let filter = self.trace.filter.as_ref()?;
        (!filter.scans.is_empty()).then(|| {
            crate::sensing::lidar::Scanner::new(
                &self.scenario.sensing,
                &self.plan.grid,
                self.plan.cell_size_m,
            )
        })
    }
}

/// A run made ready to drive: its own scenario (the base with the run's `set` applied), the plan
/// it follows and its colour. [`Prepared::execute`] drives it with the controller its mode names
/// or with a caller's; [`execute`] does both steps.
#[derive(Debug, Clone)]
pub struct Prepared {
    spec: RunSpec,
    scenario: Scenario,
    plan: Plan,
    colour: [u8; 3],
    /// The robot's description, when preparing read it (for the robot's own geometry): the run
    /// builds its robot from it instead of reading it again.
    model: Option<Arc<RobotModel>>,
}

impl Prepared {
    /// Applies the run's overrides to `base` and plans.
    pub fn new(spec: &RunSpec, base: &Scenario) -> Result<Prepared> {
        let (mut scenario, model) = with_robot_geometry(spec.scenario(base)?)?;
        scenario.control.wheel_separation_multiplier.get_or_insert(
            if builtin_husky(&scenario) && spec.robot == crate::scenario::RobotKind::Husky {
                BUILTIN_HUSKY_WHEEL_SEPARATION_MULTIPLIER
            } else {
                1.0
            },
        );
        let model = place_scanner(&mut scenario, model)?;
        let plan = Plan::from_scenario(&scenario)?;
        Ok(Prepared {
            colour: base.colour_of(spec)?,
            spec: spec.clone(),
            scenario,
            plan,
            model,
        })
    }

    /// The run's own scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The plan the run follows.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Drives the run into its record: a logged run is replayed; any other is driven by
    /// `controller`, or without one by the controller of its mode, with the pose source the
    /// scenario's `[sensing]` names.
    pub fn execute(self, controller: Option<&mut dyn Controller>) -> Result<Record> {
        let Prepared {
            spec,
            scenario,
            plan,
            colour,
            model,
        } = self;
        let trace = if spec.mode == Mode::Log {
            if controller.is_some() {
                return Err(Error::Usage(format!(
                    "run `{}` replays a log: a logged run has no controller to give",
                    spec.label
                )));
            }
            crate::logs::replay(&spec, &scenario, &plan)?
        } else {
            let mut robot = build_robot_from(spec.robot, model.as_deref(), &scenario, &plan)?;
            let mut localizer =
                sensing::for_run(spec.mode, &scenario.sensing, &scenario.control, &plan);
            let mut own;
            let controller = match controller {
                Some(given) => given,
                None => {
                    own = controller_for(spec.mode, &plan, &scenario)?;
                    own.as_mut()
                }
            };
            let mut trace = drive(
                robot.as_mut(),
                controller,
                localizer.as_mut(),
                &plan,
                &scenario.control,
                spec.mode,
            );
            trace.planner = scenario.planner.algorithm().as_str().to_string();
            trace.measure_footprint_contact(&scenario, &plan);
            trace
        };
        Ok(Record {
            spec,
            scenario,
            plan,
            trace,
            colour,
        })
    }
}

/// `sensing.lidar.link` as the scanner's mount: the link's pose at rest in the robot's frame
/// (x, y and the heading of its x axis; upside down where its z axis points down), the
/// description read for it where it was not already. A link the description lacks is exit 2.
fn place_scanner(
    scenario: &mut Scenario,
    model: Option<Arc<RobotModel>>,
) -> Result<Option<Arc<RobotModel>>> {
    let from_description = scenario.sensing.lidar.model == crate::scenario::LidarModel::Description;
    if scenario.sensing.lidar.link.is_none() && !from_description {
        return Ok(model);
    }
    let model = match model {
        Some(model) => model,
        None => Arc::new(RobotModel::for_scenario(scenario)?),
    };
    if from_description {
        take_ray_sensor(scenario, &model)?;
    }
    let Some(link) = scenario.sensing.lidar.link.clone() else {
        return Ok(Some(model));
    };
    let index = model.link_index(&link).ok_or_else(|| {
        let names: Vec<&str> = model.links.iter().map(|l| l.name.as_str()).collect();
        Error::scenario(
            "`sensing.lidar.link`",
            format!(
                "the robot's description has no link {link:?} (its links: {})",
                names.join(", ")
            ),
        )
    })?;
    let pose = model.rest_poses()[index];
    let forward = pose.rotation * rapier3d::math::Vector::X;
    let up = pose.rotation * rapier3d::math::Vector::Z;
    let lidar = &mut scenario.sensing.lidar;
    lidar.mount = Some([
        f64::from(pose.translation.x),
        f64::from(pose.translation.y),
        f64::from(forward.y.atan2(forward.x)),
    ]);
    lidar.upside_down = Some(up.z < 0.0);
    Ok(Some(model))
}

/// `sensing.lidar.model = "description"`: the figures the scenario leaves out, and the link
/// where it names none, from the description's Gazebo ray sensor (on `sensing.lidar.link`
/// where given, else its first). None there is exit 2.
fn take_ray_sensor(scenario: &mut Scenario, model: &RobotModel) -> Result<()> {
    let lidar = &mut scenario.sensing.lidar;
    let sensor = model
        .ray_sensors
        .iter()
        .find(|s| lidar.link.as_ref().is_none_or(|l| *l == s.link))
        .ok_or_else(|| {
            let on = lidar
                .link
                .as_ref()
                .map_or(String::new(), |l| format!(" on link {l:?}"));
            Error::scenario(
                "`sensing.lidar.model`",
                format!(
                    "\"description\" reads the robot description's Gazebo ray sensor, and {} has \
                     none{on} (a <gazebo reference=\"LINK\"><sensor type=\"ray\"> block); give a \
                     model (\"lms1xx\", \"lds-01\") instead",
                    model.source.display()
                ),
            )
        })?;
    lidar.link.get_or_insert_with(|| sensor.link.clone());
    lidar.samples = lidar.samples.or(sensor.samples);
    lidar.angle_min = lidar.angle_min.or(sensor.angle_min);
    lidar.angle_max = lidar.angle_max.or(sensor.angle_max);
    lidar.range_min = lidar.range_min.or(sensor.range_min);
    lidar.range_max = lidar.range_max.or(sensor.range_max);
    lidar.rate_hz = lidar.rate_hz.or(sensor.rate_hz);
    lidar.noise_sigma_m = lidar.noise_sigma_m.or(sensor.noise_sigma_m);
    lidar.check().map_err(|why| {
        Error::scenario(
            format!(
                "{}'s ray sensor on {:?}",
                model.source.display(),
                sensor.link
            ),
            why,
        )
    })
}

/// The tread (m) a run of `scenario` works with: `control.tread_m` where it is set, else for
/// `builtin:husky` the article's [`BUILTIN_HUSKY_TREAD_M`], for a description the distance
/// between its left and right drive wheels ([`crate::model::DriveWheels::tread_m`]).
pub fn robot_tread_m(scenario: &Scenario) -> Result<f64> {
    Ok(with_robot_geometry(scenario.clone())?.0.control.tread())
}

/// The footprint (m) a run of `scenario` works with: `robot.footprint_m` where it is set, else
/// for `builtin:husky` the article's [`BUILTIN_HUSKY_FOOTPRINT_M`], for a description the box
/// that holds its collision shapes ([`crate::sim::collision_footprint_m`]).
pub fn robot_footprint_m(scenario: &Scenario) -> Result<[f64; 2]> {
    Ok(with_robot_geometry(scenario.clone())?.0.robot.footprint())
}

/// Whether `scenario`'s robot is the shipped `builtin:husky`.
fn builtin_husky(scenario: &Scenario) -> bool {
    scenario.urdf_path().is_none() && scenario.robot.urdf == crate::model::BUILTIN_HUSKY
}

/// `scenario` with what it leaves out of its robot's geometry filled in with the robot's own:
/// `control.tread_m` ([`robot_tread_m`]) and `robot.footprint_m` ([`robot_footprint_m`]); and
/// the robot's description when it was read for that.
fn with_robot_geometry(mut scenario: Scenario) -> Result<(Scenario, Option<Arc<RobotModel>>)> {
    if scenario.control.tread_m.is_some() && scenario.robot.footprint_m.is_some() {
        return Ok((scenario, None));
    }
    if builtin_husky(&scenario) {
        scenario
            .control
            .tread_m
            .get_or_insert(BUILTIN_HUSKY_TREAD_M);
        scenario
            .robot
            .footprint_m
            .get_or_insert(BUILTIN_HUSKY_FOOTPRINT_M);
        return Ok((scenario, None));
    }
    let model = RobotModel::for_scenario(&scenario)?;
    if scenario.control.tread_m.is_none() {
        let tread = model.drive_wheels_of(&scenario.robot)?.tread_m;
        scenario.control.tread_m = Some(f64::from(tread));
    }
    if scenario.robot.footprint_m.is_none() {
        scenario.robot.footprint_m = Some(crate::sim::collision_footprint_m(&model)?);
    }
    Ok((scenario, Some(Arc::new(model))))
}

/// Plans and drives one run on `base` with the run's overrides applied, by the controller of its
/// mode.
pub fn execute(spec: &RunSpec, base: &Scenario) -> Result<Record> {
    Prepared::new(spec, base)?.execute(None)
}

/// Runs every spec, spread over the available cores; results keep the specs' order and do not
/// depend on the thread count (each run has its own world). A run that panics is reported as an
/// error naming its label.
pub fn run_all(base: &Scenario, specs: &[RunSpec]) -> Result<Vec<Record>> {
    run_all_with(specs, 0, |spec| execute(spec, base))
}

/// [`run_all`] on at most `jobs` threads (0: one per core).
pub fn run_all_on(base: &Scenario, specs: &[RunSpec], jobs: usize) -> Result<Vec<Record>> {
    run_all_with(specs, jobs, |spec| execute(spec, base))
}

/// Runs `job` for every spec on at most `jobs` threads (0: one per core), results in order.
pub fn run_all_with<T: Send>(
    specs: &[RunSpec],
    jobs: usize,
    job: impl Fn(&RunSpec) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = if jobs == 0 { cores } else { jobs }.min(specs.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut finished: Vec<(usize, Result<T>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(spec) = specs.get(i) else { break };
                        let result =
                            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(spec)))
                                .unwrap_or_else(|payload| {
                                    Err(Error::from_panic(
                                        format!("run `{}`", spec.label),
                                        payload.as_ref(),
                                    ))
                                });
                        done.push((i, result));
                    }
                    done
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|worker| worker.join().unwrap_or_default())
            .collect()
    });
    if finished.len() != specs.len() {
        return Err(Error::Panic {
            task: "a run worker".into(),
            message: "it stopped before reporting its runs".into(),
        });
    }
    finished.sort_by_key(|(i, _)| *i);
    finished.into_iter().map(|(_, result)| result).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::IdealRobot;

    fn setup(overrides: &[&str]) -> (Scenario, Plan, IdealRobot) {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scenario = Scenario::load(None, &overrides).unwrap();
        let plan = Plan::from_scenario(&scenario).unwrap();
        let robot = IdealRobot::new(
            plan.start_pose(),
            scenario.control.tread(),
            scenario.robot.footprint(),
            &plan,
        );
        (scenario, plan, robot)
    }

    #[test]
    fn ideal_open_loop_ends_on_the_goal() {
        let (scenario, plan, mut robot) = setup(&[]);
        let trace = run(&mut robot, &plan, &scenario, Mode::Open).unwrap();
        assert!(trace.metrics.goal_error_m < 1e-6, "{:?}", trace.metrics);
        assert!(trace.metrics.reached);
        assert_eq!(trace.segment_ends.len(), 13);
        assert!((trace.metrics.time_s - 59.05).abs() < 0.005);
        assert_eq!(trace.metrics.wall_contact_steps, 0);
        assert!(trace.metrics.max_deviation_m < 1e-6);
        let first = trace.metrics.first_turn_deg.unwrap();
        assert!((first - 45.0).abs() < 1e-9, "{first}");
        assert_eq!(trace.controller, "open_loop");
    }

    #[test]
    fn ideal_closed_loop_reaches_the_goal() {
        let (scenario, plan, mut robot) = setup(&[]);
        let trace = run(&mut robot, &plan, &scenario, Mode::Closed).unwrap();
        let m = &trace.metrics;
        assert!(m.reached);
        assert!(m.goal_error_m < 0.1);
        assert_eq!(m.wall_contact_steps, 0);
        assert!(m.time_s < 75.0);
        assert_eq!(trace.samples.len(), m.control_steps + 1);
        assert_eq!(m.time_s, m.control_steps as f64 / 20.0);
        assert_eq!(
            (m.control_steps, format!("{:.3}", m.max_deviation_m)),
            (1057, "0.331".into())
        );
    }

    #[test]
    fn odometry_on_the_ideal_robot_believes_the_truth() {
        let (scenario, plan, mut robot) = setup(&[]);
        let trace = run(&mut robot, &plan, &scenario, Mode::Odometry).unwrap();
        let m = &trace.metrics;
        assert_eq!(m.believed_reached, Some(true));
        assert!(m.reached);
        assert!((m.believed_goal_error_m.unwrap() - m.goal_error_m).abs() < 1e-9);
        assert_eq!(trace.sensing, "odometry");
        assert!(trace.samples.iter().all(|s| s.estimate.is_some()));
    }

    #[test]
    fn timeout_stops_the_run() {
        let (scenario, plan, mut robot) = setup(&["control.timeout_s=10"]);
        let trace = run(&mut robot, &plan, &scenario, Mode::Closed).unwrap();
        assert!(!trace.metrics.reached);
        assert_eq!(trace.metrics.control_steps, 200);
    }

    #[test]
    fn runs_are_deterministic() {
        let (scenario, plan, robot) = setup(&[]);
        for mode in [Mode::Open, Mode::Closed, Mode::Odometry] {
            let a = run(&mut robot.clone(), &plan, &scenario, mode).unwrap();
            let b = run(&mut robot.clone(), &plan, &scenario, mode).unwrap();
            assert_eq!(a.to_csv(), b.to_csv());
            assert_eq!(a, b);
        }
    }

    #[test]
    fn metrics_recompute_from_the_trace_alone() {
        let (scenario, plan, mut robot) = setup(&[]);
        for mode in [Mode::Open, Mode::Closed, Mode::Odometry] {
            let trace = run(&mut robot.clone(), &plan, &scenario, mode).unwrap();
            let again = Metrics::from_trace(&trace, &plan, &scenario.control);
            assert_eq!(again, trace.metrics, "{mode:?}");
        }
        let _ = &mut robot;
    }

    #[test]
    fn contact_seconds_agree_between_robots_in_kind() {
        // The narrow gap: the ideal robot touches, and its seconds in contact are sampled at the
        // physics step like the Husky's.
        let scenario = Scenario::load(None, &["map.cell_size_m=1.09".into()]).unwrap();
        let spec = RunSpec::new(
            "ideal",
            crate::scenario::RobotKind::Ideal,
            Mode::Closed,
            &[],
        );
        let record = execute(&spec, &scenario).unwrap();
        let m = &record.trace.metrics;
        assert!(m.wall_contact_steps > 0, "{m:?}");
        assert!(m.wall_contact_s > 0.0);
        // A control tick is 0.05 s; contact seconds are whole physics steps (1/240 s).
        let steps = m.wall_contact_s * 240.0;
        assert!((steps - steps.round()).abs() < 1e-6, "{steps}");
        assert!(m.wall_contact_s <= m.wall_contact_steps as f64 * 0.05 + 1e-9);
    }

    #[test]
    fn nav2_twists_take_the_robots_own_base_controller() {
        use crate::scenario::RobotKind::{Husky, Ideal};
        let article = Scenario::article().unwrap();
        let multiplier = |robot, set: &[&str]| {
            let spec = RunSpec::new("r", robot, Mode::Closed, set);
            let prepared = Prepared::new(&spec, &article).unwrap();
            let c = &prepared.scenario().control;
            (c.wheel_separation_multiplier, c.twist_tread())
        };
        let husky = multiplier(Husky, &[]);
        assert_eq!(husky.0, Some(BUILTIN_HUSKY_WHEEL_SEPARATION_MULTIPLIER));
        assert!((husky.1 - 0.555 * 1.875).abs() < 1e-12);
        assert_eq!(multiplier(Ideal, &[]), (Some(1.0), 0.555));
        let set = ["control.wheel_separation_multiplier=1.5"];
        assert_eq!(multiplier(Husky, &set).0, Some(1.5));
        // The article's followers drive over the tread itself.
        assert_eq!(article.control.tread(), 0.555);
    }

    #[test]
    fn a_panicking_run_is_reported_with_its_label() {
        let specs = [
            RunSpec::new("fine", crate::scenario::RobotKind::Ideal, Mode::Open, &[]),
            RunSpec::new("broken", crate::scenario::RobotKind::Ideal, Mode::Open, &[]),
        ];
        let result = run_all_with(&specs, 0, |spec| {
            if spec.label == "broken" {
                panic!("the follower divided by zero");
            }
            Ok(spec.label.clone())
        });
        let e = result.unwrap_err().to_string();
        assert!(
            e.contains("run `broken`") && e.contains("divided by zero"),
            "{e}"
        );
    }

    #[test]
    fn a_runs_own_set_shadows_the_command_line() {
        let mut scenario = Scenario::article().unwrap();
        scenario.runs = vec![RunSpec::new(
            "stiff",
            crate::scenario::RobotKind::Ideal,
            Mode::Closed,
            &["control.k_omega=5"],
        )];
        let warnings = shadowed_overrides(
            &scenario,
            &["control.k_omega=3".into(), "control.v_cruise=0.5".into()],
        );
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("`stiff`") && warnings[0].contains("k_omega=5"));
        // And the run does see its own value.
        let s = Scenario::load(None, &["control.k_omega=3".into()]).unwrap();
        assert_eq!(scenario.runs[0].scenario(&s).unwrap().control.k_omega, 5.0);
    }

    #[test]
    fn the_loader_checks_the_map_and_every_run() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("m.toml");
        std::fs::write(&file, "[map]\nrows = [\"S..\", \"..\", \"..G\"]\n").unwrap();
        let e = load_scenario(Some(&file), &[]).unwrap_err().to_string();
        assert!(e.contains("m.toml") && e.contains("row 1 has 2"), "{e}");
        std::fs::write(
            &file,
            "[[runs]]\nlabel = \"typo\"\nrobot = \"ideal\"\nmode = \"closed\"\nset = [\"control.k_omga=1\"]\n",
        )
        .unwrap();
        let e = load_scenario(Some(&file), &[]).unwrap_err().to_string();
        assert!(
            e.contains("m.toml") && e.contains("`typo`") && e.contains("k_omga"),
            "{e}"
        );
    }
}
