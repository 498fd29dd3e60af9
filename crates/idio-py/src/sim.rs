//! Bindings of idio-sim: mazes, run specs, runs and batches, and the step-wise simulation.

use std::sync::Arc;

use idio_sim::maze::{SolidKind, SolidShape};
use idio_sim::{Maze as SimMaze, RobotPose, RunOutput, SimParams};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use idio_core::NetworkParams;
use idio_core::rl::DEFAULT_ETA;

use crate::convert;
use crate::core::Settings;
use crate::errors::{Error, guard};

/// The simulator's defaults, for the signatures below.
const D: SimParams = SimParams::DEFAULT;

/// A validated maze world.
#[pyclass(module = "idiorust._core", frozen)]
#[derive(Debug, Clone)]
pub struct Maze {
    pub inner: Arc<SimMaze>,
}

#[pymethods]
impl Maze {
    /// A built-in maze by name (`builtin_mazes()`) or a path to a maze file.
    #[staticmethod]
    fn load(py: Python<'_>, name_or_path: std::path::PathBuf) -> PyResult<Maze> {
        guard(|| {
            let maze = py.detach(|| idio_sim::builtin::load(&name_or_path)).map_err(Error::from)?;
            Ok(Maze { inner: Arc::new(maze) })
        })
    }

    /// A maze from TOML text; `name` stands for the file in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_string(text: &str, name: &str) -> PyResult<Maze> {
        guard(|| Ok(Maze { inner: Arc::new(SimMaze::from_toml_str(text, name).map_err(Error::from)?) }))
    }

    /// Proves the course completable (a path for the robot through every door in order,
    /// each passed door closed); raises `MazeError` naming the door that cannot be reached or
    /// passed. A maze without doors is an open world and passes. Returns `doors`,
    /// `open_world`, `free_area_fraction` and a one-line `summary`.
    fn check_course<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let course = py.detach(|| self.inner.check_course()).map_err(Error::from)?;
            let d = PyDict::new(py);
            d.set_item("doors", course.doors)?;
            d.set_item("open_world", course.open_world())?;
            d.set_item("free_area_fraction", course.free_area_fraction)?;
            d.set_item("summary", course.describe())?;
            Ok(d)
        })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    #[getter]
    fn doors(&self) -> usize {
        self.inner.doors.len()
    }

    #[getter]
    fn obstacles(&self) -> usize {
        self.inner.obstacle_count()
    }

    /// The geometry for plotting: bounds, walls, obstacles, doors, start. Every wall and
    /// door-closing wall also comes as its outline (`wall_corners`, `closing_corners`): the
    /// four corners of the rectangle the simulator builds, square ends included. Numbers are
    /// rounded to the nanometre (no `-3e-16` for a zero).
    fn geometry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.inner;
        let d = PyDict::new(py);
        let b = m.bounds;
        d.set_item("bounds", clean_all([b.min[0], b.min[1], b.max[0], b.max[1]]))?;
        d.set_item("start", clean_all([m.start.x, m.start.y, m.start.theta]))?;
        let walls = PyList::empty(py);
        let wall_corners = PyList::empty(py);
        let obstacles = PyList::empty(py);
        for solid in &m.solids {
            let o = PyDict::new(py);
            match (&solid.shape, solid.kind) {
                (SolidShape::Rect { centre, half, heading }, SolidKind::Wall) => {
                    walls.append(clean_all(rect_as_segment(*centre, *half, *heading)))?;
                    wall_corners.append(corners(&solid.shape))?;
                    continue;
                }
                (SolidShape::Rect { centre, half, heading }, _) => {
                    o.set_item("kind", "box")?;
                    o.set_item("centre", clean_all(*centre))?;
                    o.set_item("size", clean_all([2.0 * half[0], 2.0 * half[1]]))?;
                    o.set_item("heading", clean(*heading))?;
                    o.set_item("corners", corners(&solid.shape))?;
                }
                (SolidShape::Polygon { points }, _) => {
                    o.set_item("kind", "polygon")?;
                    o.set_item("points", points.iter().map(|p| clean_all(*p)).collect::<Vec<_>>())?;
                }
                (SolidShape::Disc { centre, radius }, _) => {
                    o.set_item("kind", "disc")?;
                    o.set_item("centre", clean_all(*centre))?;
                    o.set_item("radius", clean(*radius))?;
                }
            }
            obstacles.append(o)?;
        }
        d.set_item("walls", walls)?;
        d.set_item("wall_corners", wall_corners)?;
        d.set_item("obstacles", obstacles)?;
        let doors = PyList::empty(py);
        for door in &m.doors {
            let o = PyDict::new(py);
            let [a, b] = door.opening;
            o.set_item("opening", clean_all([a[0], a[1], b[0], b[1]]))?;
            o.set_item("marker", clean_all([door.marker_centre[0], door.marker_centre[1], door.marker_size]))?;
            if let SolidShape::Rect { centre, half, heading } = door.closing {
                o.set_item("closing", clean_all(rect_as_segment(centre, half, heading)))?;
                o.set_item("closing_corners", corners(&door.closing))?;
            }
            doors.append(o)?;
        }
        d.set_item("doors", doors)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Maze(name={:?}, doors={}, obstacles={})",
            self.inner.name,
            self.inner.doors.len(),
            self.inner.obstacle_count()
        )
    }
}

/// A wall rectangle as its centre line [x0, y0, x1, y1, thickness] (square ends).
fn rect_as_segment(centre: [f64; 2], half: [f64; 2], heading: f64) -> [f64; 5] {
    let along = (half[0] - half[1]).max(0.0);
    let (c, s) = (heading.cos(), heading.sin());
    [centre[0] - along * c, centre[1] - along * s, centre[0] + along * c, centre[1] + along * s, 2.0 * half[1]]
}

/// A length or angle rounded to 1e-9 (a nanometre): drawings and `mazes show` print `0`, not
/// `-3.06e-16`, and `0.3`, not `0.30000000000000004`.
fn clean(v: f64) -> f64 {
    // `+ 0.0` turns a rounded -0.0 into 0.0.
    if v.is_finite() && v.abs() < 1e9 { (v * 1e9).round() / 1e9 + 0.0 } else { v }
}

fn clean_all<const N: usize>(v: [f64; N]) -> [f64; N] {
    v.map(clean)
}

/// The outline of a rectangular solid as the simulator builds it, corners as [x, y].
fn corners(shape: &SolidShape) -> Vec<[f64; 2]> {
    shape.rect_corners().map(|c| c.iter().map(|p| clean_all(*p)).collect()).unwrap_or_default()
}

/// The built-in maze names.
#[pyfunction]
pub fn builtin_mazes() -> Vec<&'static str> {
    idio_sim::builtin::builtin_names().collect()
}

#[allow(clippy::too_many_arguments)]
fn sim_params(
    interval: f64,
    substep: f64,
    t_max: f64,
    laser_noise: f64,
    sonar_noise: f64,
    pose_jitter_xy: f64,
    pose_jitter_theta: f64,
    stall_epsilon: f64,
) -> PyResult<SimParams> {
    let p = SimParams {
        interval,
        substep,
        t_max,
        laser_noise,
        sonar_noise,
        pose_jitter_xy,
        pose_jitter_theta,
        stall_epsilon,
        ..SimParams::default()
    };
    p.validate().map_err(Error::from)?;
    Ok(p)
}

/// Everything one run is a function of. Validated when built.
#[pyclass(module = "idiorust._core", frozen)]
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub inner: idio_sim::RunSpec,
    key: String,
}

#[pymethods]
impl RunSpec {
    #[new]
    #[pyo3(signature = (maze, system, paratope = None, seed = 0, *, b = NetworkParams::PAPER.b,
        k1 = NetworkParams::PAPER.k1, k2 = NetworkParams::PAPER.k2, eta = DEFAULT_ETA, rl_magnitude = None,
        mu_stall = None, mu_free = None, interval = D.interval, substep = D.substep, t_max = D.t_max,
        laser_noise = D.laser_noise, sonar_noise = D.sonar_noise, pose_jitter_xy = D.pose_jitter_xy,
        pose_jitter_theta = D.pose_jitter_theta, stall_epsilon = D.stall_epsilon, log = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        maze: &Maze,
        system: &str,
        paratope: Option<&Bound<'_, PyAny>>,
        seed: u64,
        b: f64,
        k1: f64,
        k2: f64,
        eta: f64,
        rl_magnitude: Option<f64>,
        mu_stall: Option<f64>,
        mu_free: Option<f64>,
        interval: f64,
        substep: f64,
        t_max: f64,
        laser_noise: f64,
        sonar_noise: f64,
        pose_jitter_xy: f64,
        pose_jitter_theta: f64,
        stall_epsilon: f64,
        log: bool,
    ) -> PyResult<Self> {
        guard(|| {
            let settings = Settings { b, k1, k2, eta, rl_magnitude, mu_stall, mu_free };
            let cfg = settings.config(system, paratope, interval, stall_epsilon)?;
            let sim = sim_params(
                interval,
                substep,
                t_max,
                laser_noise,
                sonar_noise,
                pose_jitter_xy,
                pose_jitter_theta,
                stall_epsilon,
            )?;
            let mut inner = idio_sim::RunSpec::new(maze.inner.clone(), cfg.system, cfg.paratope, seed);
            inner.network = cfg.network;
            inner.rl = cfg.rl;
            inner.selection = cfg.selection;
            inner.sim = sim;
            inner.log = log;
            let key = idio_sim::spec_key(&inner);
            Ok(RunSpec { inner, key })
        })
    }

    /// A canonical JSON text of the full spec (maze content and paratope values included):
    /// equal keys, equal runs.
    fn key(&self) -> String {
        self.key.clone()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    #[getter]
    fn system(&self) -> &'static str {
        self.inner.system.name()
    }

    fn __repr__(&self) -> String {
        format!(
            "RunSpec(maze={:?}, system={:?}, paratope={:?}, seed={})",
            self.inner.maze.name,
            self.inner.system.name(),
            self.inner.paratope.name(),
            self.inner.seed
        )
    }
}

/// The outcome of one run: its summary and, when asked for, its per-iteration log.
#[pyclass(module = "idiorust._core")]
#[derive(Debug)]
pub struct RunResult {
    summary: Py<PyDict>,
    log: Option<Py<PyDict>>,
}

#[pymethods]
impl RunResult {
    #[getter]
    fn summary(&self, py: Python<'_>) -> Py<PyDict> {
        self.summary.clone_ref(py)
    }

    #[getter]
    fn log(&self, py: Python<'_>) -> Option<Py<PyDict>> {
        self.log.as_ref().map(|l| l.clone_ref(py))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("RunResult(summary={})", self.summary.bind(py).repr().map(|r| r.to_string()).unwrap_or_default())
    }
}

fn result(py: Python<'_>, out: RunOutput) -> PyResult<RunResult> {
    let summary = PyDict::new(py);
    let value = serde_json::to_value(out.summary).map_err(|e| Error::config(e.to_string()))?;
    if let serde_json::Value::Object(map) = value {
        for (k, v) in map {
            match v {
                serde_json::Value::Bool(b) => summary.set_item(k, b)?,
                serde_json::Value::Number(n) if n.is_u64() => summary.set_item(k, n.as_u64())?,
                serde_json::Value::Number(n) => summary.set_item(k, n.as_f64())?,
                // Rates without a sample serialise as null; Python gets NaN.
                _ => summary.set_item(k, f64::NAN)?,
            }
        }
    }
    let log = match out.log {
        None => None,
        Some(l) => {
            let d = PyDict::new(py);
            let n = l.len();
            d.set_item("t", PyArray1::from_vec(py, l.time))?;
            d.set_item("x", PyArray1::from_vec(py, l.x))?;
            d.set_item("y", PyArray1::from_vec(py, l.y))?;
            d.set_item("theta", PyArray1::from_vec(py, l.theta))?;
            d.set_item("presenting", PyArray1::from_vec(py, l.presenting))?;
            d.set_item("dominant", PyArray1::from_vec(py, l.dominant))?;
            d.set_item("alpha", PyArray1::from_vec(py, l.alpha))?;
            d.set_item("executed", PyArray1::from_vec(py, l.executed))?;
            d.set_item("tau", PyArray1::from_vec(py, l.tau))?;
            let c = l.concentrations;
            if c.len() == n * idio_core::N && n > 0 {
                d.set_item("concentrations", PyArray1::from_vec(py, c).reshape([n, idio_core::N])?)?;
            } else {
                d.set_item("concentrations", py.None())?;
            }
            Some(d.unbind())
        }
    };
    Ok(RunResult { summary: summary.unbind(), log })
}

/// One run.
#[pyfunction]
pub fn run(py: Python<'_>, spec: &RunSpec) -> PyResult<RunResult> {
    guard(|| {
        let inner = spec.inner.clone();
        let out = py.detach(move || idio_sim::run(&inner)).map_err(Error::from)?;
        result(py, out)
    })
}

/// Many runs in parallel (rayon, GIL released); results in input order, identical to
/// running them one by one. Ctrl-C is honoured between chunks.
#[pyfunction]
#[pyo3(signature = (specs, threads = None))]
pub fn run_batch(py: Python<'_>, specs: Vec<PyRef<'_, RunSpec>>, threads: Option<usize>) -> PyResult<Vec<RunResult>> {
    guard(|| {
        let threads = match threads {
            Some(0) => return Err(Error::config("threads must be at least 1").into()),
            Some(t) => t,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let specs: Vec<idio_sim::RunSpec> = specs.iter().map(|s| s.inner.clone()).collect();
        let mut out = Vec::with_capacity(specs.len());
        for chunk in specs.chunks((threads * 16).max(32)) {
            let outputs = py.detach(|| idio_sim::run_batch(chunk, threads));
            for o in outputs {
                out.push(result(py, o.map_err(Error::from)?)?);
            }
            py.check_signals()?;
        }
        Ok(out)
    })
}

/// A robot in a maze, stepped by hand: reset, read the sensors, step with an antibody or a
/// motor command.
#[pyclass(module = "idiorust._core")]
#[derive(Debug)]
pub struct Simulation {
    inner: idio_sim::Simulation,
}

fn pose_of(pose: Option<(f64, f64, f64)>) -> Option<RobotPose> {
    pose.map(|(x, y, theta)| RobotPose { x, y, theta })
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (maze, seed = 0, *, pose = None, interval = D.interval, substep = D.substep, t_max = D.t_max,
        laser_noise = D.laser_noise, sonar_noise = D.sonar_noise, pose_jitter_xy = D.pose_jitter_xy,
        pose_jitter_theta = D.pose_jitter_theta, stall_epsilon = D.stall_epsilon))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        maze: &Maze,
        seed: u64,
        pose: Option<(f64, f64, f64)>,
        interval: f64,
        substep: f64,
        t_max: f64,
        laser_noise: f64,
        sonar_noise: f64,
        pose_jitter_xy: f64,
        pose_jitter_theta: f64,
        stall_epsilon: f64,
    ) -> PyResult<Self> {
        guard(|| {
            let params = sim_params(
                interval,
                substep,
                t_max,
                laser_noise,
                sonar_noise,
                pose_jitter_xy,
                pose_jitter_theta,
                stall_epsilon,
            )?;
            let mut inner = idio_sim::Simulation::new(maze.inner.clone(), params, seed).map_err(Error::from)?;
            if pose.is_some() {
                inner.reset(seed, pose_of(pose)).map_err(Error::from)?;
            }
            Ok(Simulation { inner })
        })
    }

    /// Back to the start (jittered by `seed`), or to `pose` (x, y, theta) exactly.
    #[pyo3(signature = (seed = 0, pose = None))]
    fn reset(&mut self, seed: u64, pose: Option<(f64, f64, f64)>) -> PyResult<()> {
        guard(|| Ok(self.inner.reset(seed, pose_of(pose)).map_err(Error::from)?))
    }

    /// The sensors at the current pose, without stepping: laser ranges and bearings,
    /// rear sonar ranges, markers (rows of bearing, width, range) and the summary.
    fn sense<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let summary = self.inner.sense().map_err(Error::from)?.clone();
            let d = PyDict::new(py);
            d.set_item("laser_ranges", PyArray1::from_slice(py, self.inner.laser().ranges()))?;
            d.set_item("laser_bearings", PyArray1::from_slice(py, self.inner.laser().bearings()))?;
            d.set_item("sonar_ranges", PyArray1::from_slice(py, self.inner.sonars().ranges()))?;
            let s = convert::summary_dict(py, &summary)?;
            d.set_item("markers", s.get_item("markers")?)?;
            d.set_item("summary", s)?;
            Ok(d)
        })
    }

    /// One control interval with antibody `antibody` (0-15) or a motor `command`
    /// (linear m/s, angular rad/s); exactly one of the two.
    #[pyo3(signature = (antibody = None, command = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        antibody: Option<i64>,
        command: Option<(f64, f64)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let outcome = match (antibody, command) {
                (Some(a), None) => {
                    let index = usize::try_from(a)
                        .map_err(|_| Error::config(format!("antibody index {a} is out of range (0..16)")))?;
                    self.inner.step_antibody(index).map_err(Error::from)?
                }
                (None, Some((linear, angular))) => {
                    if !linear.is_finite() || !angular.is_finite() {
                        return Err(Error::config(format!("command ({linear}, {angular}) must be finite")).into());
                    }
                    self.inner.step(idio_core::MotorCommand { linear, angular }).map_err(Error::from)?
                }
                _ => return Err(Error::config("step takes exactly one of antibody= or command=").into()),
            };
            let d = PyDict::new(py);
            d.set_item("blocked", outcome.blocked)?;
            d.set_item("distance", outcome.distance)?;
            d.set_item("forward", outcome.forward)?;
            d.set_item("doors_closed", outcome.doors_closed)?;
            d.set_item("completed", outcome.completed)?;
            d.set_item("duration", outcome.duration)?;
            Ok(d)
        })
    }

    /// (x, y, theta) of the centre of rotation.
    #[getter]
    fn pose(&self) -> (f64, f64, f64) {
        let p = self.inner.pose();
        (p.x, p.y, p.theta)
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    #[getter]
    fn doors_passed(&self) -> u32 {
        self.inner.doors_passed()
    }

    #[getter]
    fn doors_total(&self) -> u32 {
        self.inner.doors_total()
    }

    #[getter]
    fn completed(&self) -> bool {
        self.inner.completed()
    }
}
