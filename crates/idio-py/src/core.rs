//! Bindings of idio-core: the controllers on their own and the pure network iteration.

use idio_core::controller::{DEFAULT_INTERVAL, DEFAULT_STALL_EPSILON};
use idio_core::network::{self, NetworkParams};
use idio_core::rl::{DEFAULT_ETA, RlParams, RlScheme};
use idio_core::{ControllerConfig, N, Selection, System};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert;
use crate::errors::{Error, guard};

/// The learning and selection settings shared by `Controller` and `RunSpec`.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    pub b: f64,
    pub k1: f64,
    pub k2: f64,
    pub eta: f64,
    pub rl_magnitude: Option<f64>,
    pub mu_stall: Option<f64>,
    pub mu_free: Option<f64>,
}

impl Settings {
    /// The controller configuration; the paratope defaults to D1.
    pub fn config(
        &self,
        system: &str,
        paratope: Option<&Bound<'_, PyAny>>,
        interval: f64,
        stall_epsilon: f64,
    ) -> PyResult<ControllerConfig> {
        let system: System = system.parse().map_err(Error::from)?;
        let paratope = match paratope {
            Some(p) => convert::paratope(p)?,
            None => idio_core::Paratope::builtin("D1").map_err(Error::from)?,
        };
        let mut cfg = ControllerConfig::new(system, paratope);
        cfg.network = NetworkParams { b: self.b, k1: self.k1, k2: self.k2 };
        cfg.rl = RlParams {
            scheme: match self.rl_magnitude {
                Some(magnitude) => RlScheme::Fixed { magnitude },
                None => RlScheme::Bounded { eta: self.eta },
            },
            ..RlParams::default()
        };
        if self.rl_magnitude.is_some() {
            Python::attach(|py| {
                let message = std::ffi::CString::new(idio_core::rl::FIXED_SCHEME_WARNING).unwrap_or_default();
                PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 2)
            })?;
        }
        cfg.interval = interval;
        cfg.stall_epsilon = stall_epsilon;
        cfg.selection = match (self.mu_stall, self.mu_free) {
            (None, None) => None,
            (stall, free) => {
                let Some(Selection::Stall { stalled, otherwise }) = system.table4() else {
                    return Err(Error::config(format!(
                        "mu_stall and mu_free apply to R7, R8 and R9 only, not to {system}"
                    ))
                    .into());
                };
                let stall = stall.unwrap_or(stalled.mu());
                let free = free.unwrap_or(otherwise.mu());
                Some(Selection::stall_with_mu(stall, free).map_err(Error::from)?)
            }
        };
        cfg.validate().map_err(Error::from)?;
        Ok(cfg)
    }
}

/// A controller on its own, stepped on sensor summaries (dicts), without the simulator.
#[pyclass(module = "idiorust._core")]
#[derive(Debug)]
pub struct Controller {
    inner: idio_core::Controller,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (system, paratope = None, seed = 0, *, b = NetworkParams::PAPER.b, k1 = NetworkParams::PAPER.k1,
        k2 = NetworkParams::PAPER.k2, eta = DEFAULT_ETA, rl_magnitude = None, interval = DEFAULT_INTERVAL,
        stall_epsilon = DEFAULT_STALL_EPSILON, mu_stall = None, mu_free = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        system: &str,
        paratope: Option<&Bound<'_, PyAny>>,
        seed: u64,
        b: f64,
        k1: f64,
        k2: f64,
        eta: f64,
        rl_magnitude: Option<f64>,
        interval: f64,
        stall_epsilon: f64,
        mu_stall: Option<f64>,
        mu_free: Option<f64>,
    ) -> PyResult<Self> {
        guard(|| {
            let settings = Settings { b, k1, k2, eta, rl_magnitude, mu_stall, mu_free };
            let cfg = settings.config(system, paratope, interval, stall_epsilon)?;
            Ok(Controller { inner: idio_core::Controller::new(cfg, seed).map_err(Error::from)? })
        })
    }

    /// One control iteration on a sensor summary; returns the iteration record (its
    /// "command" is the (linear, angular) motor command).
    fn step<'py>(&mut self, py: Python<'py>, summary: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let s = convert::sensor_summary(summary)?;
            let (_, record) = self.inner.step(&s).map_err(Error::from)?;
            convert::record_dict(py, &record)
        })
    }

    #[getter]
    fn system(&self) -> &'static str {
        self.inner.system().name()
    }

    /// The paratope as learnt so far (16 x 8).
    #[getter]
    fn paratope<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::paratope_array(py, self.inner.paratope())
    }

    #[getter]
    fn concentrations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.concentrations())
    }

    fn __repr__(&self) -> String {
        format!("Controller(system={:?}, paratope={:?})", self.inner.system().name(), self.inner.paratope().name())
    }
}

/// One iteration of the idiotypic network (Eqs. 6-13) on explicit inputs.
#[pyfunction]
#[pyo3(signature = (paratope, concentrations, presenting, *, b = NetworkParams::PAPER.b, k1 = NetworkParams::PAPER.k1,
    k2 = NetworkParams::PAPER.k2))]
pub fn network_step<'py>(
    py: Python<'py>,
    paratope: &Bound<'py, PyAny>,
    concentrations: &Bound<'py, PyAny>,
    presenting: &Bound<'py, PyAny>,
    b: f64,
    k1: f64,
    k2: f64,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let p = convert::paratope(paratope)?;
        let (c, _) = convert::float_array(concentrations, "concentrations", &[Some(N)])?;
        let c: [f64; N] = c.try_into().map_err(|_| Error::config("concentrations: expected 16 values"))?;
        let set = convert::antigen_set(presenting)?;
        let step = network::network_step(&p, &c, set, &NetworkParams { b, k1, k2 }).map_err(Error::from)?;
        let d = PyDict::new(py);
        d.set_item("dominant", step.dominant)?;
        d.set_item("alpha", step.alpha)?;
        d.set_item("beta", step.beta)?;
        d.set_item("S1", PyArray1::from_slice(py, &step.s1))?;
        d.set_item("S2", PyArray1::from_slice(py, &step.s2))?;
        d.set_item("S3", PyArray1::from_slice(py, &step.s3))?;
        d.set_item("Sg", PyArray1::from_slice(py, &step.sg))?;
        d.set_item("concentrations", PyArray1::from_slice(py, &step.concentrations))?;
        Ok(d)
    })
}

/// The systems' names: ID, R1..R9, RL.
#[pyfunction]
pub fn systems() -> Vec<&'static str> {
    idio_core::SYSTEMS.iter().map(|s| s.name()).collect()
}

/// The canonical name of a system (accepts the alias I_D and any case).
#[pyfunction]
pub fn system_name(name: &str) -> PyResult<&'static str> {
    guard(|| Ok(name.parse::<System>().map_err(Error::from)?.name()))
}

/// A paratope (built-in name D1-D3 or a path) as a 16 x 8 array.
#[pyfunction]
pub fn load_paratope<'py>(py: Python<'py>, name_or_path: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| convert::paratope_array(py, &convert::paratope(name_or_path)?))
}

/// Table 1 (antigens) as a list of dicts.
#[pyfunction]
pub fn antigens<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    idio_core::ANTIGENS
        .iter()
        .map(|a| {
            let d = PyDict::new(py);
            d.set_item("index", a.index)?;
            d.set_item("name", a.name)?;
            d.set_item("priority", a.priority)?;
            d.set_item("condition", a.condition)?;
            Ok(d)
        })
        .collect()
}

/// Table 2 (antibodies) as a list of dicts; variable turns have angular speed None.
#[pyfunction]
pub fn antibodies<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    idio_core::ANTIBODIES
        .iter()
        .map(|a| {
            let d = PyDict::new(py);
            d.set_item("index", a.index)?;
            d.set_item("name", a.name)?;
            match a.turn {
                idio_core::antibody::Turn::Fixed(deg) => d.set_item("angular_deg_s", deg)?,
                _ => d.set_item("angular_deg_s", py.None())?,
            }
            d.set_item("linear_m_s", a.speed.metres_per_second())?;
            Ok(d)
        })
        .collect()
}

/// The default of every numeric parameter of `RunSpec`, from the Rust crates (the paper's
/// values and the project's; each is defined once, there).
#[pyfunction]
pub fn defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let sim = idio_sim::SimParams::default();
    let d = PyDict::new(py);
    d.set_item("b", NetworkParams::PAPER.b)?;
    d.set_item("k1", NetworkParams::PAPER.k1)?;
    d.set_item("k2", NetworkParams::PAPER.k2)?;
    d.set_item("eta", DEFAULT_ETA)?;
    d.set_item("interval", sim.interval)?;
    d.set_item("substep", sim.substep)?;
    d.set_item("t_max", sim.t_max)?;
    d.set_item("laser_noise", sim.laser_noise)?;
    d.set_item("sonar_noise", sim.sonar_noise)?;
    d.set_item("pose_jitter_xy", sim.pose_jitter_xy)?;
    d.set_item("pose_jitter_theta", sim.pose_jitter_theta)?;
    d.set_item("stall_epsilon", sim.stall_epsilon)?;
    Ok(d)
}

/// Panics inside the guard, so the tests can see a Rust panic arrive as `InternalError`.
#[pyfunction(name = "_panic_for_tests")]
pub fn panic_for_tests() -> PyResult<()> {
    guard(|| -> PyResult<()> { panic!("a deliberate panic, for the tests") })
}
