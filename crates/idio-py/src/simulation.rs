//! The step-wise simulation: one robot in one maze, stepped by hand from Python.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use idio_sim::parameters::Reader;

use crate::args::{self, Seed};
use crate::convert;
use crate::errors::{Error, guard};
use crate::sim::Maze;

/// A robot in a maze, stepped by hand: reset, read the sensors, step with an antibody or a
/// motor command. The keywords are the simulator's run parameters (`interval`, `t_max`, the
/// noise levels, `exact`, ...: those `idio_sim::RUN_PARAMETERS` says the simulator reads);
/// any other name raises `ConfigError`.
#[pyclass(module = "idiorust._core")]
#[derive(Debug)]
pub struct Simulation {
    inner: idio_sim::Simulation,
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (maze, seed = Seed(0), *, pose = None, **params))]
    fn new<'py>(
        maze: &Bound<'py, PyAny>,
        seed: Seed,
        pose: Option<Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            let given = args::given_only(params, Reader::simulator, "a Simulation")?;
            let maze = args::native::<Maze>(maze, "maze", "Maze")?;
            let params = given.sim()?;
            let pose = args::pose(pose.as_ref())?;
            let mut inner = idio_sim::Simulation::new(maze.inner.clone(), params, seed.0).map_err(Error::from)?;
            if pose.is_some() {
                inner.reset(seed.0, pose).map_err(Error::from)?;
            }
            Ok(Simulation { inner })
        })
    }

    /// Back to the start (jittered by `seed`), or to `pose` (x, y, theta) exactly.
    #[pyo3(signature = (seed = Seed(0), pose = None))]
    fn reset(&mut self, seed: Seed, pose: Option<Bound<'_, PyAny>>) -> PyResult<()> {
        guard(|| {
            let pose = args::pose(pose.as_ref())?;
            Ok(self.inner.reset(seed.0, pose).map_err(Error::from)?)
        })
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
    /// (linear m/s, angular rad/s); exactly one of the two. Once the course is completed a
    /// step does nothing; once `t_max` is used up it raises `SimulationError` (see `done`).
    #[pyo3(signature = (antibody = None, command = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        antibody: Option<Bound<'py, PyAny>>,
        command: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let antibody = antibody.filter(|a| !a.is_none());
            let command = command.filter(|c| !c.is_none());
            let outcome = match (antibody, command) {
                (Some(a), None) => self.inner.step_antibody(args::antibody(&a)?).map_err(Error::from)?,
                (None, Some(c)) => self.inner.step(args::command(&c)?).map_err(Error::from)?,
                (Some(_), Some(_)) | (None, None) => {
                    return Err(Error::config("step takes exactly one of antibody= or command=").into());
                }
            };
            let d = PyDict::new(py);
            d.set_item("blocked", outcome.blocked)?;
            d.set_item("distance", outcome.distance)?;
            d.set_item("forward", outcome.forward)?;
            d.set_item("stalled", outcome.stalled)?;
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

    /// Control intervals stepped since the reset.
    #[getter]
    fn iterations(&self) -> u64 {
        self.inner.iterations()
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

    /// Whether the run is over: the course is completed or `t_max` is used up.
    #[getter]
    fn done(&self) -> bool {
        self.inner.done()
    }
}
