//! `pathreel._pathreel`: the Python binding of the pathreel crate. The Python package
//! (`python/pathreel/__init__.py`) wraps these classes with NumPy frames that show themselves
//! in notebooks; everything that runs, plans and renders is the core crate's.

use std::path::PathBuf;

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray3};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};

use pathreel::control::{Command, Controller, limit};
use pathreel::planar::{Pose2, WheelSpeeds};
use pathreel::render::{Comparison as Compared, ComparisonRenderer, Layout, RenderOptions};
use pathreel::{FailureKind, Mode, Record, RobotKind, RunSpec};

/// A pathreel error as the Python exception a caller expects: bad input is a ValueError with
/// the command line's message, a file that cannot be read or written an OSError, any other
/// failure while working a RuntimeError.
fn to_py(error: pathreel::Error) -> PyErr {
    match (&error, error.kind()) {
        (pathreel::Error::Io { .. }, _) => PyOSError::new_err(error.to_string()),
        (_, FailureKind::BadInput) => PyValueError::new_err(error.to_string()),
        (_, FailureKind::Working) => PyRuntimeError::new_err(error.to_string()),
    }
}

/// A Python value as a TOML literal for `Scenario.set`.
fn toml_literal(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if value.is_instance_of::<PyBool>() {
        return Ok(if value.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(value.extract::<i64>()?.to_string());
    }
    if value.is_instance_of::<PyFloat>() {
        let v: f64 = value.extract()?;
        return Ok(if v.is_finite() {
            format!("{v:?}")
        } else if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        });
    }
    if value.is_instance_of::<PyString>() {
        let text: String = value.extract()?;
        return Ok(serde_json::to_string(&text).unwrap_or_default());
    }
    if let Ok(table) = value.cast::<PyDict>() {
        let parts = table
            .iter()
            .map(|(key, item)| {
                let key: String = key.extract()?;
                let key = serde_json::to_string(&key).unwrap_or_default();
                Ok(format!("{key} = {}", toml_literal(&item)?))
            })
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(format!("{{ {} }}", parts.join(", ")));
    }
    if let Ok(items) = value.try_iter() {
        let parts = items
            .map(|item| toml_literal(&item?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(format!("[{}]", parts.join(", ")));
    }
    // NumPy scalars and anything else that is a number.
    if let Ok(v) = value.extract::<f64>() {
        return Ok(format!("{v:?}"));
    }
    Err(PyTypeError::new_err(format!(
        "a scenario value is a number, a string, a bool, or a list or dict of them, not {}",
        value.get_type().name()?
    )))
}

fn robot_kind(name: &str) -> PyResult<RobotKind> {
    match name {
        "husky" => Ok(RobotKind::Husky),
        "ideal" => Ok(RobotKind::Ideal),
        other => Err(PyValueError::new_err(format!(
            "robot {other:?}: \"husky\" or \"ideal\" (a URDF: set robot.urdf)"
        ))),
    }
}

fn mode_of(name: &str) -> PyResult<Mode> {
    match name {
        "open" => Ok(Mode::Open),
        "closed" => Ok(Mode::Closed),
        "odometry" => Ok(Mode::Odometry),
        other => Err(PyValueError::new_err(format!(
            "mode {other:?}: \"open\", \"closed\" or \"odometry\" (a log: a [[runs]] table with \
             mode = \"log\")"
        ))),
    }
}

/// One experiment: the map, planner, controller, physics, sensing and robot, and its runs.
#[pyclass(module = "pathreel._pathreel")]
#[derive(Clone)]
struct Scenario {
    inner: pathreel::Scenario,
}

#[pymethods]
impl Scenario {
    /// The article's experiment, compiled in.
    #[staticmethod]
    fn article() -> PyResult<Self> {
        Ok(Scenario {
            inner: pathreel::Scenario::article().map_err(|e| to_py(e.into()))?,
        })
    }

    /// A scenario file read on top of the article (keys it leaves out keep their default),
    /// checked down to its map files.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Scenario {
            inner: pathreel::run::load_scenario(Some(&path), &[]).map_err(to_py)?,
        })
    }

    /// Sets one key (`"control.k_omega"`) to a number, string, bool or list; returns the
    /// scenario, so calls chain. A bad key or value raises ValueError.
    fn set<'py>(
        mut slf: PyRefMut<'py, Self>,
        key: &str,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let assignment = format!("{key}={}", toml_literal(value)?);
        let origin = format!("set({key:?})");
        slf.inner
            .set_from(&origin, &assignment)
            .map_err(|e| to_py(e.into()))?;
        Ok(slf)
    }

    /// The effective scenario as TOML.
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The tread (m) its runs drive with: `control.tread_m` where set, else the robot's own (the
    /// distance between its left and right drive wheels; the article's 0.555 m for
    /// `builtin:husky`). A bad robot description raises as a run would.
    #[getter]
    fn tread_m(&self) -> PyResult<f64> {
        pathreel::run::robot_tread_m(&self.inner).map_err(to_py)
    }

    /// The footprint (length, width in m) its runs work with: `robot.footprint_m` where set,
    /// else the robot's own (the box centred on its frame that holds its collision shapes; the
    /// article's (1.0, 0.69) for `builtin:husky`).
    #[getter]
    fn footprint_m(&self) -> PyResult<(f64, f64)> {
        let [length, width] = pathreel::run::robot_footprint_m(&self.inner).map_err(to_py)?;
        Ok((length, width))
    }

    /// Plans the map with A*.
    fn plan(&self) -> PyResult<Plan> {
        Ok(Plan {
            inner: pathreel::Plan::from_scenario(&self.inner).map_err(to_py)?,
        })
    }

    /// Drives one run: `robot` "husky" or "ideal", `mode` "open", "closed" or "odometry",
    /// `set` a dict or list of "KEY=VALUE" overrides for this run, `controller` a Python
    /// controller (a callable `controller(t, pose, plan)` or an object with `step`), `label`
    /// its name.
    #[pyo3(signature = (robot = "husky", mode = "closed", set = None, controller = None, label = None))]
    fn run(
        &self,
        py: Python<'_>,
        robot: &str,
        mode: &str,
        set: Option<&Bound<'_, PyAny>>,
        controller: Option<Py<PyAny>>,
        label: Option<String>,
    ) -> PyResult<Run> {
        let (kind, mode) = (robot_kind(robot)?, mode_of(mode)?);
        let overrides = overrides_of(set)?;
        let label = label.unwrap_or_else(|| {
            let by = if controller.is_some() {
                "python"
            } else {
                mode.as_str()
            };
            format!("{robot} {by}")
        });
        let overrides: Vec<&str> = overrides.iter().map(String::as_str).collect();
        let spec = RunSpec::new(&label, kind, mode, &overrides);
        let record = match controller {
            None => pathreel::run::execute(&spec, &self.inner).map_err(to_py)?,
            Some(controller) => {
                if mode == Mode::Open {
                    return Err(PyValueError::new_err(
                        "a Python controller drives a closed-loop run: use mode \"closed\" (or \
                         \"odometry\")",
                    ));
                }
                drive_python(py, &spec, &self.inner, controller)?
            }
        };
        Ok(Run { record })
    }

    /// The scenario's `[[runs]]`, each run (on every core).
    fn runs(&self, py: Python<'_>) -> PyResult<Vec<Run>> {
        let scenario = self.inner.clone();
        let records = py
            .detach(move || pathreel::run::run_all(&scenario, &scenario.runs))
            .map_err(to_py)?;
        Ok(records.into_iter().map(|record| Run { record }).collect())
    }

    fn __repr__(&self) -> String {
        let source = self
            .inner
            .source
            .as_ref()
            .map_or("the article".to_string(), |p| p.display().to_string());
        format!(
            "<pathreel.Scenario from {source}, {} runs>",
            self.inner.runs.len()
        )
    }
}

/// `set=` as KEY=VALUE strings: a dict of keys and values, or a list of "KEY=VALUE".
fn overrides_of(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    if let Ok(dict) = set.cast::<PyDict>() {
        return dict
            .iter()
            .map(|(k, v)| Ok(format!("{}={}", k.extract::<String>()?, toml_literal(&v)?)))
            .collect();
    }
    set.extract::<Vec<String>>().map_err(|_| {
        PyTypeError::new_err("set= is a dict {key: value} or a list of \"KEY=VALUE\" strings")
    })
}

/// The planned path.
#[pyclass(module = "pathreel._pathreel", frozen)]
struct Plan {
    inner: pathreel::Plan,
}

#[pymethods]
impl Plan {
    /// Cells on the A* path.
    #[getter]
    fn cells(&self) -> usize {
        self.inner.path.cells.len()
    }

    /// The path's cost.
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.path.cost
    }

    /// Cells A* expanded.
    #[getter]
    fn expanded(&self) -> usize {
        self.inner.path.expanded
    }

    /// The path's cells as (row, col), row 0 the top row.
    #[getter]
    fn path(&self) -> Vec<(usize, usize)> {
        self.inner.path.cells.clone()
    }

    /// The waypoints (N × 2, metres).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.inner.waypoints.iter().map(|p| p.to_vec()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "<pathreel.Plan: {} cells, cost {:.2}, {} expanded, {} waypoints>",
            self.cells(),
            self.cost(),
            self.expanded(),
            self.inner.waypoints.len()
        )
    }
}

/// One run: what was asked, and what it did.
#[pyclass(module = "pathreel._pathreel", frozen)]
struct Run {
    record: Record,
}

#[pymethods]
impl Run {
    #[getter]
    fn label(&self) -> &str {
        self.record.label()
    }

    #[getter]
    fn robot(&self) -> &str {
        &self.record.trace.robot
    }

    #[getter]
    fn mode(&self) -> &str {
        self.record.spec.mode.as_str()
    }

    /// The run's metrics: the keys of `pathreel run --json`.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = serde_json::to_string(&self.record.trace.report())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// Every sample: `t`, `x`, `y`, `yaw`, `v_left`, `v_right`, `contact_steps`, `contact_s`,
    /// `est_x`, `est_y`, `est_yaw` (the estimate repeats the truth where the follower was given
    /// the truth), each a float64 array.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let samples = &self.record.trace.samples;
        let column = |f: &dyn Fn(&pathreel::trace::Sample) -> f64| -> Bound<'py, PyArray1<f64>> {
            samples.iter().map(f).collect::<Vec<f64>>().into_pyarray(py)
        };
        let estimate = |s: &pathreel::trace::Sample| s.estimate.unwrap_or(s.pose);
        let dict = PyDict::new(py);
        dict.set_item("t", column(&|s| s.t_s))?;
        dict.set_item("x", column(&|s| s.pose.x))?;
        dict.set_item("y", column(&|s| s.pose.y))?;
        dict.set_item("yaw", column(&|s| s.pose.yaw))?;
        dict.set_item("v_left", column(&|s| s.wheels.left))?;
        dict.set_item("v_right", column(&|s| s.wheels.right))?;
        dict.set_item("contact_steps", column(&|s| s.contact_steps as f64))?;
        dict.set_item("contact_s", column(&|s| s.contact_s))?;
        dict.set_item("est_x", column(&|s| estimate(s).x))?;
        dict.set_item("est_y", column(&|s| estimate(s).y))?;
        dict.set_item("est_yaw", column(&|s| estimate(s).yaw))?;
        Ok(dict)
    }

    /// The trace as the CSV `pathreel run --trace` writes.
    fn to_csv(&self) -> String {
        self.record.trace.to_csv()
    }

    /// The plan the run followed.
    #[getter]
    fn plan(&self) -> Plan {
        Plan {
            inner: self.record.plan.clone(),
        }
    }

    fn __repr__(&self) -> String {
        let m = &self.record.trace.metrics;
        format!(
            "<pathreel.Run `{}`: {} {}, {} in {:.2} s, goal error {:.3} m>",
            self.label(),
            self.robot(),
            self.mode(),
            if m.reached { "reached" } else { "not reached" },
            m.time_s,
            m.goal_error_m
        )
    }
}

/// A Python controller in the run loop: asked at every control tick, its wheel speeds limited
/// as any follower's; it is done when it returns None, and an exception it raises ends the run
/// and is kept to re-raise.
struct PythonController {
    target: Py<PyAny>,
    plan: Py<Plan>,
    /// Whether `target` is an object with `step` (else a callable).
    has_step: bool,
    v_max: f64,
    done: bool,
    raised: Option<(f64, PyErr)>,
}

impl PythonController {
    fn ask(&self, py: Python<'_>, t_s: f64, pose: Pose2) -> PyResult<Option<WheelSpeeds>> {
        let target = self.target.bind(py);
        let args = (t_s, (pose.x, pose.y, pose.yaw), self.plan.clone_ref(py));
        let answer = if self.has_step {
            target.call_method1("step", args)?
        } else {
            target.call1(args)?
        };
        if answer.is_none() {
            return Ok(None);
        }
        let (left, right): (f64, f64) = answer.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "a controller returns (v_left, v_right) in m/s, or None when it is done; it \
                 returned {}",
                answer.repr().map_or("?".into(), |r| r.to_string())
            ))
        })?;
        if !(left.is_finite() && right.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "a controller returned wheel speeds ({left}, {right}): they must be finite"
            )));
        }
        Ok(Some(WheelSpeeds { left, right }))
    }
}

impl Controller for PythonController {
    fn name(&self) -> &'static str {
        "python"
    }

    fn step(&mut self, t_s: f64, pose: Pose2) -> Command {
        if self.done {
            return Command::tick(WheelSpeeds::STOP);
        }
        match Python::attach(|py| self.ask(py, t_s, pose)) {
            Ok(Some(wheels)) => Command::tick(limit(wheels, self.v_max)),
            Ok(None) => {
                self.done = true;
                Command::tick(WheelSpeeds::STOP)
            }
            Err(error) => {
                self.raised = Some((t_s, error));
                self.done = true;
                Command::tick(WheelSpeeds::STOP)
            }
        }
    }

    fn done(&self) -> bool {
        self.done
    }

    /// Its None says it is done, not that it arrived.
    fn done_means_arrived(&self) -> bool {
        false
    }
}

/// A closed-loop run driven by a Python controller, by the library's run loop (the one every
/// built-in follower runs in), and its record.
fn drive_python(
    py: Python<'_>,
    spec: &RunSpec,
    base: &pathreel::Scenario,
    controller: Py<PyAny>,
) -> PyResult<Record> {
    let prepared = pathreel::run::Prepared::new(spec, base).map_err(to_py)?;
    let plan_object = Py::new(
        py,
        Plan {
            inner: prepared.plan().clone(),
        },
    )?;
    let target = controller.bind(py);
    let has_step = target.hasattr("step")?;
    if !has_step && !target.is_callable() {
        return Err(PyTypeError::new_err(
            "controller= is a callable controller(t, pose, plan) -> (v_left, v_right) | None, \
             or an object with step(t, pose, plan) (and optionally reset(plan))",
        ));
    }
    if target.hasattr("reset")? {
        target.call_method1("reset", (plan_object.clone_ref(py),))?;
    }
    let mut python = PythonController {
        target: controller,
        plan: plan_object,
        has_step,
        v_max: prepared.scenario().control.v_max,
        done: false,
        raised: None,
    };
    let record = prepared.execute(Some(&mut python)).map_err(to_py)?;
    if let Some((t_s, error)) = python.raised.take() {
        let note = format!(
            "in the controller of run `{}` at t = {t_s:.2} s",
            spec.label
        );
        // Python 3.11 and later show notes under the traceback.
        let _ = error.value(py).call_method1("add_note", (note,));
        return Err(error);
    }
    Ok(record)
}

/// Runs side by side: chase panels, the map, the plot, as `pathreel render` draws them.
#[pyclass(module = "pathreel._pathreel", frozen, subclass)]
struct Comparison {
    comparison: Compared,
    options: RenderOptions,
}

#[pymethods]
impl Comparison {
    /// `runs` (Run objects, at most 16; up to 6 get chase panels; those without a colour of
    /// their own take the palette's in this order), the panel layout (as
    /// `--layout`: "auto", "chase,map,chase", …) and the frame size (missing sides keep the
    /// default size's aspect).
    #[new]
    #[pyo3(signature = (runs, layout = None, width = None, height = None))]
    fn new(
        runs: Vec<PyRef<'_, Run>>,
        layout: Option<&str>,
        width: Option<u32>,
        height: Option<u32>,
    ) -> PyResult<Self> {
        let layout = match layout {
            Some(text) => Layout::parse(text).map_err(PyValueError::new_err)?,
            None => Layout::Auto,
        };
        let records = with_palette(runs.iter().map(|r| r.record.clone()).collect());
        let comparison = Compared::new(records).map_err(to_py)?;
        let (width, height) = comparison.size_for(&layout, width, height);
        if width == 0 || height == 0 {
            return Err(PyValueError::new_err(
                "width and height are at least 1 pixel",
            ));
        }
        // The first run's scenario says how the clip looks (its `[render]`).
        let options = RenderOptions {
            width,
            height,
            layout,
            ..RenderOptions::for_scenario(&comparison.runs[0].record.scenario)
        };
        Ok(Comparison {
            comparison,
            options,
        })
    }

    /// The frame at sim time `t` (s) as an H × W × 4 uint8 array (RGBA).
    fn frame<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(t.is_finite() && t >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "t = {t}: a sim time is 0 or more"
            )));
        }
        let frame = py
            .detach(|| ComparisonRenderer::new(&self.comparison, self.options.clone())?.render(t));
        let frame = frame.map_err(to_py)?;
        let (w, h) = (frame.width as usize, frame.height as usize);
        let array = Array3::from_shape_vec((h, w, 4), frame.rgba)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    /// Renders the whole clip into `out`: PNG frames, a GIF and an MP4, as
    /// `pathreel render`; returns what was written.
    #[pyo3(signature = (out, fps = 30.0, speed = 5.0, mp4 = "auto", gif = true, frames = true))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments, one each.
    fn render<'py>(
        &self,
        py: Python<'py>,
        out: PathBuf,
        fps: f64,
        speed: f64,
        mp4: &str,
        gif: bool,
        frames: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mp4 = match mp4 {
            "auto" => pathreel::video::Mp4::Auto,
            "on" => pathreel::video::Mp4::On,
            "off" => pathreel::video::Mp4::Off,
            other => {
                return Err(PyValueError::new_err(format!(
                    "mp4 = {other:?}: \"auto\", \"on\" or \"off\""
                )));
            }
        };
        let clip = pathreel::video::ClipOptions {
            fps,
            speed,
            out_dir: out,
            mp4,
            gif,
            png_frames: frames,
            ..Default::default()
        };
        let summary = py
            .detach(|| {
                pathreel::video::render_clip(
                    &self.comparison,
                    self.options.clone(),
                    &clip,
                    |_, _| {},
                )
            })
            .map_err(to_py)?;
        let dict = PyDict::new(py);
        dict.set_item("frames", summary.frames)?;
        dict.set_item("seconds", summary.seconds)?;
        dict.set_item("frames_dir", summary.frames_dir)?;
        dict.set_item("gif", summary.gif)?;
        dict.set_item("mp4", summary.mp4)?;
        dict.set_item("adapter", summary.adapter)?;
        Ok(dict)
    }

    /// Duration of the longest run (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.comparison.duration_s()
    }

    /// The frame size (width, height).
    #[getter]
    fn size(&self) -> (u32, u32) {
        (self.options.width, self.options.height)
    }
}

/// An image from a path or an H × W × 4 (RGBA) or H × W × 3 (RGB) uint8 array.
fn image_of(value: &Bound<'_, PyAny>) -> PyResult<pathreel::snapshot::Image> {
    if let Ok(array) = value.extract::<PyReadonlyArray3<'_, u8>>() {
        let view = array.as_array();
        let (h, w, c) = view.dim();
        if c != 3 && c != 4 {
            return Err(PyValueError::new_err(format!(
                "an image array is H × W × 4 (RGBA) or H × W × 3 (RGB), not {h} × {w} × {c}"
            )));
        }
        let mut rgba = Vec::with_capacity(h * w * 4);
        for pixel in view
            .as_standard_layout()
            .as_slice()
            .unwrap_or(&[])
            .chunks(c)
        {
            rgba.extend_from_slice(&pixel[..3]);
            rgba.push(if c == 4 { pixel[3] } else { 255 });
        }
        return Ok(pathreel::snapshot::Image {
            width: w as u32,
            height: h as u32,
            rgba,
        });
    }
    let path: PathBuf = value.extract().map_err(|_| {
        PyTypeError::new_err("an image is a path or an H × W × 4 / H × W × 3 uint8 array")
    })?;
    pathreel::snapshot::Image::read(&path).map_err(to_py)
}

/// Compares two images with the FLIP perceptual metric, as `pathreel compare`.
#[pyfunction]
#[pyo3(signature = (expected, actual, mean = None, percentile = None, percentile_max = None))]
fn compare<'py>(
    py: Python<'py>,
    expected: &Bound<'py, PyAny>,
    actual: &Bound<'py, PyAny>,
    mean: Option<f32>,
    percentile: Option<f32>,
    percentile_max: Option<f32>,
) -> PyResult<Bound<'py, PyDict>> {
    let defaults = pathreel::snapshot::Tolerance::default();
    let tolerance = pathreel::snapshot::Tolerance {
        mean: mean.unwrap_or(defaults.mean),
        percentile: percentile.unwrap_or(defaults.percentile),
        percentile_max: percentile_max.unwrap_or(defaults.percentile_max),
    };
    tolerance.validate().map_err(to_py)?;
    let (expected, actual) = (image_of(expected)?, image_of(actual)?);
    let difference = pathreel::snapshot::compare(&expected, &actual, &tolerance).map_err(to_py)?;
    let dict = PyDict::new(py);
    dict.set_item("matches", difference.pass)?;
    dict.set_item("mean", difference.mean)?;
    dict.set_item("at_percentile", difference.at_percentile)?;
    dict.set_item("max", difference.max)?;
    dict.set_item("differing_pixels", difference.differing_pixels)?;
    let (w, h) = (actual.width as usize, actual.height as usize);
    let diff = Array3::from_shape_vec((h, w, 3), difference.diff_rgb)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    dict.set_item("diff", diff.into_pyarray(py))?;
    Ok(dict)
}

/// Runs (at most 16) as the replay page's HTML, as `pathreel replay` writes it: `fps` key frames
/// a second, at most `max_mb` megabytes (else a ValueError that says by how much).
#[pyfunction]
#[pyo3(signature = (runs, fps = pathreel::replay::DEFAULT_FPS, max_mb = 20.0))]
fn replay_html(runs: Vec<PyRef<'_, Run>>, fps: f64, max_mb: f64) -> PyResult<String> {
    let records = with_palette(runs.iter().map(|r| r.record.clone()).collect());
    let scene = pathreel::replay::Scene::new(records, fps).map_err(to_py)?;
    let options = pathreel::replay::page::PageOptions {
        video: None,
        max_bytes: (max_mb * 1e6) as u64,
    };
    let (page, _) = pathreel::replay::page::html(&scene, &options).map_err(to_py)?;
    Ok(page)
}

/// Records whose runs name no colour, given the palette's in order, as a scenario's [[runs]]
/// take them.
fn with_palette(mut records: Vec<Record>) -> Vec<Record> {
    let palette = &pathreel::scenario::RUN_PALETTE;
    for (n, record) in records
        .iter_mut()
        .filter(|r| r.spec.colour.is_none())
        .enumerate()
    {
        record.colour = palette[n % palette.len()];
    }
    records
}

/// An H × W × 4 uint8 (RGBA) array as PNG bytes, encoded as `pathreel frame` writes them.
#[pyfunction]
fn encode_png<'py>(
    py: Python<'py>,
    rgba: PyReadonlyArray3<'py, u8>,
) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
    let view = rgba.as_array();
    let (h, w, c) = view.dim();
    if c != 4 {
        return Err(PyValueError::new_err(format!(
            "a frame is H × W × 4 (RGBA), not {h} × {w} × {c}"
        )));
    }
    let frame = pathreel::render::Frame {
        width: w as u32,
        height: h as u32,
        rgba: view.as_standard_layout().iter().copied().collect(),
    };
    let png = pathreel::video::encode_png(&frame).map_err(to_py)?;
    Ok(pyo3::types::PyBytes::new(py, &png))
}

#[pymodule]
fn _pathreel(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add_class::<Plan>()?;
    m.add_class::<Run>()?;
    m.add_class::<Comparison>()?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(encode_png, m)?)?;
    m.add_function(wrap_pyfunction!(replay_html, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
