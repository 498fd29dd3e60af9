//! Bindings of idio-core: the controllers on their own, the pure network iteration, the
//! names and defaults, and the one parameter check.

use idio_core::network;
use idio_core::{N, System};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use idio_sim::RUN_PARAMETERS;
use idio_sim::parameters::{DefaultValue, Kind, Reader};

use crate::args::{self, Given, Seed};
use crate::convert;
use crate::errors::{Error, guard};

/// A controller on its own, stepped on sensor summaries (dicts), without the simulator.
#[pyclass(module = "idiorust._core")]
#[derive(Debug)]
pub struct Controller {
    inner: idio_core::Controller,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (system, paratope = None, seed = Seed(0), **params))]
    fn new<'py>(
        py: Python<'py>,
        system: &Bound<'py, PyAny>,
        paratope: Option<&Bound<'py, PyAny>>,
        seed: Seed,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Self> {
        guard(|| {
            let given = args::given_only(params, Reader::controller, "a Controller")?;
            let cfg = given.controller(args::system(system)?, paratope)?;
            if given.fixed_rl_score() {
                args::warn_fixed_rl_score(py)?;
            }
            Ok(Controller { inner: idio_core::Controller::new(cfg, seed.0).map_err(Error::from)? })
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

/// One iteration of the idiotypic network (Eqs. 6-13) on explicit inputs, under the network's
/// parameters and variants (`seed` keys the draws of `ties="random"`).
#[pyfunction]
#[pyo3(signature = (paratope, concentrations, presenting, *, seed = Seed(0), **params))]
pub fn network_step<'py>(
    py: Python<'py>,
    paratope: &Bound<'py, PyAny>,
    concentrations: &Bound<'py, PyAny>,
    presenting: &Bound<'py, PyAny>,
    seed: Seed,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(|| {
        let given = args::given_only(params, Reader::network, "network_step")?;
        let network_params = given.network()?;
        let variants = given.variants()?;
        let p = convert::paratope(paratope)?;
        let (c, _) = convert::float_array(concentrations, "concentrations", &[Some(N)])?;
        let c: [f64; N] = c.try_into().map_err(|_| Error::config("concentrations: expected 16 values"))?;
        let set = convert::antigen_set(presenting)?;
        let step = network::network_step_with(&p, &c, set, &network_params, &variants, seed.0).map_err(Error::from)?;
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

/// Table 4 of the paper (`idio_core::TABLE4`), per system R1-R9: its condition and its
/// regimes (alpha's share and the alternatives', percent).
#[pyfunction]
pub fn table4(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    crate::external::table4(py)
}

/// The systems' names: ID, R1..R9, RL, then the extension RM.
#[pyfunction]
pub fn systems() -> Vec<&'static str> {
    idio_core::SYSTEMS.map(idio_core::System::name).to_vec()
}

/// The canonical name of a system (accepts the alias I_D and any case).
#[pyfunction]
pub fn system_name(name: &Bound<'_, PyAny>) -> PyResult<&'static str> {
    guard(|| Ok(args::system(name)?.name()))
}

/// Checks run parameters without a maze, by every rule the native `RunSpec` applies, and
/// raises `ConfigError` naming the first bad one. Takes the keyword arguments of `RunSpec`
/// (each may be None: its default), plus `paratope` (a name, path or array), `seed`,
/// `threads` and `log`; an unknown name is an error too.
#[pyfunction]
#[pyo3(signature = (system = None, /, **params))]
pub fn check_params(system: Option<&Bound<'_, PyAny>>, params: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    guard(|| {
        let (given, extra) = Given::from_kwargs(params, &["paratope", "seed", "threads", "log"])?;
        let [paratope, seed, threads, log] = <[_; 4]>::try_from(extra).unwrap_or_else(|_| [None, None, None, None]);
        if let Some(s) = seed.as_ref().filter(|s| !s.is_none()) {
            args::seed(s, "seed")?;
        }
        if threads.as_ref().is_some_and(|t| !t.is_none()) {
            args::threads(threads.as_ref())?;
        }
        args::flag(log.as_ref(), "log", false)?;
        let system = system.filter(|s| !s.is_none()).map(args::run_system).transpose()?;
        match system {
            Some((system, external)) => {
                given.controller(system, paratope.as_ref()).map_err(|e| args::in_context(e, external.as_ref()))?;
            }
            None => {
                // Every rule that does not need the system: the controller's configuration of
                // any system, and the mu rates' own ranges.
                given.controller_with(System::Id, paratope.as_ref(), None)?;
                given.selection(None)?;
            }
        }
        given.sim()?;
        Ok(())
    })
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
                idio_core::antibody::Turn::TowardZmax
                | idio_core::antibody::Turn::AwayFromZmin
                | idio_core::antibody::Turn::TowardMarker => d.set_item("angular_deg_s", py.None())?,
            }
            d.set_item("linear_m_s", a.speed.metres_per_second())?;
            Ok(d)
        })
        .collect()
}

/// The default of every numeric parameter of `RunSpec` that has one value for every system
/// (`idio_sim::RUN_PARAMETERS`' numbers; each value is defined once, in the Rust crates).
#[pyfunction]
pub fn defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for p in RUN_PARAMETERS.iter().filter(|p| p.systems.is_empty()) {
        if let DefaultValue::Number(v) = p.default {
            d.set_item(p.name, v)?;
        }
    }
    Ok(d)
}

/// One run parameter of `idio_sim::RUN_PARAMETERS` (the one list), as Python reads it.
#[pyclass(module = "idiorust._core", frozen, get_all)]
#[derive(Debug)]
pub struct RunParameter {
    name: &'static str,
    /// "number", "flag" or "choice".
    kind: &'static str,
    /// The value when it is not given; None when no one value is (`depends` says why).
    default: Py<PyAny>,
    depends: &'static str,
    unit: &'static str,
    range: String,
    low: Option<f64>,
    low_open: bool,
    high: Option<f64>,
    high_open: bool,
    integer: bool,
    choices: Py<PyTuple>,
    /// "network", "controller", "both" or "simulator".
    reads: &'static str,
    systems: Py<PyTuple>,
    doc: &'static str,
}

#[pymethods]
impl RunParameter {
    fn __repr__(&self) -> String {
        format!("RunParameter({:?}: {}, {})", self.name, self.kind, self.range)
    }
}

/// The run parameters as a tuple of `RunParameter`, in the order `RunSpec` takes them
/// (`_core.RUN_PARAMETERS`).
pub fn run_parameters<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
    let items = RUN_PARAMETERS
        .iter()
        .map(|p| {
            let (kind, low, high, integer, choices): (_, _, _, _, &[&str]) = match p.kind {
                Kind::Number { low, high, integer } => ("number", Some(low), Some(high), integer, &[]),
                Kind::Flag => ("flag", None, None, false, &[]),
                Kind::Choice(names) => ("choice", None, None, false, names),
            };
            let (default, depends) = match p.default {
                DefaultValue::Number(v) => (v.into_pyobject(py)?.into_any(), ""),
                DefaultValue::Flag(v) => (v.into_pyobject(py)?.to_owned().into_any(), ""),
                DefaultValue::Choice(v) => (v.into_pyobject(py)?.into_any(), ""),
                DefaultValue::Depends(why) => (py.None().into_bound(py), why),
            };
            let param = RunParameter {
                name: p.name,
                kind,
                default: default.unbind(),
                depends,
                unit: p.unit,
                range: p.range_text(),
                low: low.map(|e| e.value()),
                low_open: low.is_some_and(|e| e.is_open()),
                high: high.map(|e| e.value()),
                high_open: high.is_some_and(|e| e.is_open()),
                integer,
                choices: PyTuple::new(py, choices)?.unbind(),
                reads: p.reads.name(),
                systems: PyTuple::new(py, p.systems.iter().map(|s| s.name()))?.unbind(),
                doc: p.doc,
            };
            Bound::new(py, param)
        })
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, items)
}

/// The model's variants (`idio_core::variant::VARIANTS`, the one list), each a dict: name,
/// values (the accepted names, the default first; empty for a number), default, changes
/// and alternatives (a list of (alternative, why it is plausible)).
#[pyfunction]
pub fn variants<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    idio_core::VARIANTS
        .iter()
        .map(|v| {
            let d = PyDict::new(py);
            d.set_item("name", v.name)?;
            d.set_item("values", PyTuple::new(py, v.values)?)?;
            d.set_item("default", v.default)?;
            d.set_item("changes", v.changes)?;
            d.set_item("alternatives", v.alternatives.to_vec())?;
            Ok(d)
        })
        .collect()
}

/// The network ablations as (name, setting, what it removes).
#[pyfunction]
pub fn ablations() -> Vec<(&'static str, &'static str, &'static str)> {
    idio_core::variant::ABLATIONS.to_vec()
}

/// The canonical names of `systems` as a tuple: `_core.SYSTEMS` (every system, the paper's
/// then the extension RM) and `_core.PAPER_SYSTEMS` (the paper's), as in `idio_core`.
pub fn system_names<'py>(py: Python<'py>, systems: &[idio_core::System]) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, systems.iter().map(|s| s.name()))
}

/// The names of the systems `keep` selects, in the order of `_core.SYSTEMS`, as a tuple
/// (`_core.PROBABILISTIC_SYSTEMS`, `_core.BASELINE_SYSTEMS`, `_core.EXTENSION_SYSTEMS`).
pub fn system_names_where<'py>(py: Python<'py>, keep: fn(idio_core::System) -> bool) -> PyResult<Bound<'py, PyTuple>> {
    let names: Vec<&str> = idio_core::SYSTEMS.iter().filter(|s| keep(**s)).map(|s| s.name()).collect();
    PyTuple::new(py, names)
}

/// The built-in paratope names as a tuple (`_core.PARATOPES`).
pub fn paratope_names<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, idio_core::paratope::BUILTIN_PARATOPES.map(|(name, _)| name))
}

/// Panics inside the guard, so the tests can see a Rust panic arrive as `InternalError`.
/// Built only with the `test-hooks` feature (`make test-python` turns it on).
#[cfg(feature = "test-hooks")]
#[pyfunction(name = "_panic_for_tests")]
pub fn panic_for_tests() -> PyResult<()> {
    guard(|| -> PyResult<()> { panic!("a deliberate panic, for the tests") })
}
