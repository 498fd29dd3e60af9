//! Bindings of idio-sim's agent environments (`idio_sim::vector`): robots stepped by an
//! agent's actions, writing into numpy arrays this object owns. `idiorust.gym` builds the
//! Gymnasium classes on it.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use idio_sim::parameters::Reader;
use idio_sim::vector::{INFO_FIELDS, InfoKind, VectorOut, command_limits};
use idio_sim::{Actions, EnvConfig, Reward};

use crate::args::{self, Given};
use crate::errors::{Error, guard};
use crate::sim::Maze;

/// Robots in one maze stepped together by an agent's actions (one is a single environment).
/// `step` and `reset` write the observations into this object's arrays (`floats`: rows of
/// laser | sonars | blobs | pose, see `layout`; `antigens`; `stall`) with the rewards, the
/// flags and the info rows, and allocate no arrays.
#[pyclass(module = "idiorust._core")]
#[derive(Debug)]
pub struct VectorEnv {
    inner: idio_sim::VectorEnv,
    commands: bool,
    floats: Py<PyArray2<f32>>,
    antigens: Py<PyArray2<i8>>,
    stall: Py<PyArray1<i64>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    info: Py<PyArray2<f64>>,
}

fn seeds(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<u64>> {
    let items = value.try_iter().map_err(|_| Error::config(format!("argument `{name}`: expected a list of seeds")))?;
    items.enumerate().map(|(i, item)| args::seed(&item?, &format!("{name}[{i}]"))).collect()
}

#[pymethods]
impl VectorEnv {
    #[new]
    #[pyo3(signature = (maze, seeds, *, action = "antibody", reward = "verdict", door_bonus = None, blob_slots = None,
        pose = None, threads = None, **params))]
    #[allow(clippy::too_many_arguments)]
    fn new<'py>(
        py: Python<'py>,
        maze: &Bound<'py, PyAny>,
        seeds: &Bound<'py, PyAny>,
        action: &str,
        reward: &str,
        door_bonus: Option<Bound<'py, PyAny>>,
        blob_slots: Option<Bound<'py, PyAny>>,
        pose: Option<Bound<'py, PyAny>>,
        threads: Option<Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            // The simulator's parameters only: the agent is the controller.
            if let Some(params) = params {
                for key in params.keys() {
                    let key: String = key.extract()?;
                    let simulator =
                        idio_sim::parameters::find(&key).is_some_and(|i| idio_sim::RUN_PARAMETERS[i].reads.simulator());
                    if !simulator {
                        return Err(Error::config(format!(
                            "unknown parameter `{key}`: an environment takes the simulator's {}",
                            args::names_read_by(Reader::simulator).join(", ")
                        ))
                        .into());
                    }
                }
            }
            let (given, _) = Given::from_kwargs(params, &[])?;
            let commands = match action {
                "antibody" => false,
                "command" => true,
                other => {
                    return Err(Error::config(format!(
                        "argument `action`: expected \"antibody\" or \"command\", got {other:?}"
                    ))
                    .into());
                }
            };
            let reward = match reward {
                "verdict" => Reward::Verdict,
                "progress" => Reward::Progress {
                    door_bonus: args::float_or(
                        door_bonus.as_ref(),
                        "door_bonus",
                        idio_sim::vector::DEFAULT_DOOR_BONUS,
                    )?,
                },
                other => {
                    return Err(Error::config(format!(
                        "argument `reward`: expected \"verdict\" or \"progress\", got {other:?}"
                    ))
                    .into());
                }
            };
            if matches!(reward, Reward::Verdict) && door_bonus.as_ref().is_some_and(|b| !b.is_none()) {
                return Err(Error::config("argument `door_bonus`: only the \"progress\" reward takes it").into());
            }
            let blob_slots = match blob_slots.as_ref().filter(|b| !b.is_none()) {
                Some(b) => {
                    args::integer(b, "blob_slots", 1, idio_sim::vector::MAX_BLOB_SLOTS as u64, "[1, 64]")? as usize
                }
                None => idio_sim::vector::DEFAULT_BLOB_SLOTS,
            };
            let config =
                EnvConfig { sim: given.sim()?, reward, blob_slots, pose: args::flag(pose.as_ref(), "pose", false)? };
            config.validate().map_err(Error::from)?;
            let threads = match threads.as_ref() {
                Some(t) if !t.is_none() => args::threads(Some(t))?,
                _ => 1,
            };
            let seeds = self::seeds(seeds, "seeds")?;
            if seeds.is_empty() {
                return Err(Error::config("argument `seeds`: give at least one seed (one per environment)").into());
            }
            let maze = args::native::<Maze>(maze, "maze", "Maze")?;
            let arc = maze.inner.clone();
            let inner = py.detach(|| idio_sim::VectorEnv::new(arc, config, &seeds, threads)).map_err(Error::from)?;
            let n = inner.len();
            let width = config.layout().width();
            let env = VectorEnv {
                inner,
                commands,
                floats: PyArray2::zeros(py, [n, width], false).unbind(),
                antigens: PyArray2::zeros(py, [n, idio_core::L], false).unbind(),
                stall: PyArray1::zeros(py, n, false).unbind(),
                reward: PyArray1::zeros(py, n, false).unbind(),
                terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
                truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
                info: PyArray2::zeros(py, [n, INFO_FIELDS.len()], false).unbind(),
            };
            Ok(env)
        })
    }

    /// Resets robot i with `seeds[i]` and writes the first observations.
    fn reset(&mut self, py: Python<'_>, seeds: &Bound<'_, PyAny>) -> PyResult<()> {
        guard(|| {
            let seeds = self::seeds(seeds, "seeds")?;
            if seeds.len() != self.inner.len() {
                return Err(Error::config(format!(
                    "argument `seeds`: expected {} seeds (one per environment), got {}",
                    self.inner.len(),
                    seeds.len()
                ))
                .into());
            }
            let Self { inner, floats, antigens, stall, reward, terminated, truncated, info, .. } = self;
            let (floats, antigens, stall) = (floats.bind(py), antigens.bind(py), stall.bind(py));
            let (reward, terminated, truncated, info) =
                (reward.bind(py), terminated.bind(py), truncated.bind(py), info.bind(py));
            let (mut f, mut a, mut s) = (floats.readwrite(), antigens.readwrite(), stall.readwrite());
            let (mut r, mut te, mut tr, mut i) =
                (reward.readwrite(), terminated.readwrite(), truncated.readwrite(), info.readwrite());
            let out = VectorOut {
                floats: f.as_slice_mut()?,
                antigens: a.as_slice_mut()?,
                stall: s.as_slice_mut()?,
                reward: r.as_slice_mut()?,
                terminated: te.as_slice_mut()?,
                truncated: tr.as_slice_mut()?,
                info: i.as_slice_mut()?,
            };
            py.detach(|| inner.reset(&seeds, out)).map_err(Error::from)?;
            Ok(())
        })
    }

    /// One control interval of every robot: `actions` an int64 array of antibodies (or a
    /// float32 array of (linear, angular) rows with `action="command"`), `next_seeds` a
    /// uint64 array of the seeds a robot whose episode ended at the last step is reset with
    /// (its action is then ignored). The GIL is released while the robots step. Returns how
    /// many robots' episodes ended at this step (terminated or truncated), so a caller with
    /// none to prepare an autoreset for need not look at the flags.
    fn step(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        next_seeds: PyReadonlyArray1<'_, u64>,
    ) -> PyResult<usize> {
        guard(|| {
            let n = self.inner.len();
            let next = next_seeds.as_slice().map_err(|e| Error::config(format!("next_seeds: {e}")))?;
            if next.len() != n {
                return Err(Error::config(format!("next_seeds: expected {n} seeds, got {}", next.len())).into());
            }
            let (ints, cmds): (Option<PyReadonlyArray1<'_, i64>>, Option<PyReadonlyArray2<'_, f32>>) = if self.commands
            {
                let c = actions
                    .extract::<PyReadonlyArray2<'_, f32>>()
                    .map_err(|_| Error::config("actions: expected a float32 array of (linear, angular) rows"))?;
                (None, Some(c))
            } else {
                let a = actions
                    .extract::<PyReadonlyArray1<'_, i64>>()
                    .map_err(|_| Error::config("actions: expected an int64 array of antibody indices"))?;
                (Some(a), None)
            };
            let actions = match (&ints, &cmds) {
                (Some(a), _) => Actions::Antibodies(a.as_slice().map_err(|e| Error::config(format!("actions: {e}")))?),
                (_, Some(c)) => Actions::Commands(c.as_slice().map_err(|e| Error::config(format!("actions: {e}")))?),
                (None, None) => unreachable!("one of the two was extracted"),
            };
            let rows = match actions {
                Actions::Antibodies(a) => a.len(),
                Actions::Commands(c) => c.len() / 2,
            };
            if rows != n || matches!(actions, Actions::Commands(c) if c.len() != 2 * n) {
                return Err(Error::config(format!("actions: expected one action per environment ({n})")).into());
            }
            // Every antibody is checked, a reset robot's too (its action is ignored, but an
            // index out of range is the caller's mistake all the same), with the error
            // `MazeVectorEnv.step` would give: here it costs nothing beside the step.
            if let Actions::Antibodies(a) = actions
                && let Some(i) = a.iter().position(|k| !(0..idio_core::N as i64).contains(k))
            {
                return Err(Error::config(format!(
                    "step: actions[{i}] = {}: an antibody index must be 0-{}",
                    a[i],
                    idio_core::N - 1
                ))
                .into());
            }
            let Self { inner, floats, antigens, stall, reward, terminated, truncated, info, .. } = self;
            let (floats, antigens, stall) = (floats.bind(py), antigens.bind(py), stall.bind(py));
            let (reward, terminated, truncated, info) =
                (reward.bind(py), terminated.bind(py), truncated.bind(py), info.bind(py));
            let (mut f, mut a, mut s) = (floats.readwrite(), antigens.readwrite(), stall.readwrite());
            let (mut r, mut te, mut tr, mut i) =
                (reward.readwrite(), terminated.readwrite(), truncated.readwrite(), info.readwrite());
            let out = VectorOut {
                floats: f.as_slice_mut()?,
                antigens: a.as_slice_mut()?,
                stall: s.as_slice_mut()?,
                reward: r.as_slice_mut()?,
                terminated: te.as_slice_mut()?,
                truncated: tr.as_slice_mut()?,
                info: i.as_slice_mut()?,
            };
            py.detach(|| inner.step(actions, next, out)).map_err(Error::from)?;
            Ok(te.as_slice()?.iter().zip(tr.as_slice()?).filter(|(a, b)| **a || **b).count())
        })
    }

    /// Robot i's info so far as a dict of Python values (`info_fields` says each kind).
    fn info_dict<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let row = self.row(i)?;
        let info = self.info.bind(py).readonly();
        let values = &info.as_slice()?[row * INFO_FIELDS.len()..(row + 1) * INFO_FIELDS.len()];
        let d = PyDict::new(py);
        for ((name, kind), v) in INFO_FIELDS.iter().zip(values) {
            match kind {
                InfoKind::Bool => d.set_item(name, *v != 0.0)?,
                InfoKind::Int => d.set_item(name, *v as i64)?,
                InfoKind::Float => d.set_item(name, *v)?,
            }
        }
        Ok(d)
    }

    /// Robot i's pose (x, y, theta) and the doors closed behind it.
    fn state(&self, i: usize) -> PyResult<(f64, f64, f64, u32)> {
        let sim = self.inner.env(self.row(i)?).simulation();
        let p = sim.pose();
        Ok((p.x, p.y, p.theta, sim.doors_passed()))
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }

    #[getter]
    fn floats<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.floats.bind(py).clone()
    }

    #[getter]
    fn antigens<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i8>> {
        self.antigens.bind(py).clone()
    }

    #[getter]
    fn stall<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.stall.bind(py).clone()
    }

    #[getter]
    fn reward<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.reward.bind(py).clone()
    }

    #[getter]
    fn terminated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.terminated.bind(py).clone()
    }

    #[getter]
    fn truncated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.truncated.bind(py).clone()
    }

    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.info.bind(py).clone()
    }

    /// The info rows' columns: (name, kind) with kind "bool", "int" or "float".
    #[getter]
    fn info_fields<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, INFO_FIELDS.iter().map(|(n, k)| (*n, k.name())))
    }

    /// The float row's parts in order: (name, length) of laser, sonar, blobs, pose (0 when
    /// the pose is not observed).
    #[getter]
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = self.inner.config().layout();
        PyList::new(py, [("laser", l.laser), ("sonar", l.sonar), ("blobs", l.blobs), ("pose", l.pose)])
    }

    /// The numbers the spaces are made of: sensor ranges, the camera's field of view, the
    /// blob slots and columns, the maze's bounds and the command box.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("laser_range", c.sim.laser.range)?;
        d.set_item("laser_samples", c.sim.laser.samples)?;
        d.set_item("sonar_range", idio_sim::sonar::SONAR_RANGE)?;
        d.set_item("camera_fov", c.sim.camera.fov)?;
        d.set_item("camera_range", c.sim.camera.range)?;
        d.set_item("blob_slots", c.blob_slots)?;
        d.set_item("blob_columns", idio_sim::vector::BLOB_COLUMNS)?;
        d.set_item("pose", c.pose)?;
        let b = self.inner.env(0).simulation().maze().bounds;
        d.set_item("bounds", (b.min[0], b.min[1], b.max[0], b.max[1]))?;
        let (lo, hi) = command_limits();
        d.set_item("command_low", (lo[0], lo[1]))?;
        d.set_item("command_high", (hi[0], hi[1]))?;
        d.set_item("interval", c.sim.interval)?;
        d.set_item("t_max", c.sim.t_max)?;
        d.set_item("doors", self.inner.env(0).simulation().doors_total())?;
        Ok(d)
    }
}

impl VectorEnv {
    fn row(&self, i: usize) -> PyResult<usize> {
        if i >= self.inner.len() {
            return Err(Error::config(format!("environment {i} out of range (0..{})", self.inner.len())).into());
        }
        Ok(i)
    }
}
