//! Controllers written in Python: `idio_core::Selector` implemented by calling a Python
//! object. The episode loop stays in Rust; the GIL is held only for each callback (building
//! the observation, `select`, `learn`). Names, parameters and the protocol check are
//! `idiorust.controllers`' (`_for_native`): this file only calls what it returns.

use std::sync::Arc;

use idio_core::Selector;
use idio_core::selector::{Cause, Failure, Observation};
use idio_sim::{ExternalController, SelectorFactory, SimError};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyTuple};

use crate::convert;
use crate::errors::Error;

/// Makes one Python controller per run: `make(seed)` (from `idiorust.controllers`) builds
/// the instance with its parameters and calls its `reset(seed)`.
struct Factory {
    name: String,
    make: Py<PyAny>,
}

impl SelectorFactory for Factory {
    fn make(&self, seed: u64) -> Result<Box<dyn Selector>, SimError> {
        Python::attach(|py| {
            let failed = |what: &str, e: PyErr| -> SimError {
                let message = format!("{what} raised {}", described(py, &e));
                idio_core::Error::Selector {
                    controller: self.name.clone(),
                    iteration: 0,
                    message,
                    cause: Some(Cause(Arc::new(e))),
                }
                .into()
            };
            let instance = self.make.call1(py, (seed,)).map_err(|e| failed("building it or its reset(seed)", e))?;
            let select = instance.getattr(py, "select").map_err(|e| failed("looking up select", e))?;
            let learn = match instance.getattr(py, "learn") {
                Ok(learn) if !learn.is_none(py) => Some(learn),
                _ => None,
            };
            Ok(Box::new(PySelector { name: self.name.clone(), select, learn }) as Box<dyn Selector>)
        })
    }
}

/// One run's Python controller: its bound `select` and, if it has one, `learn`.
struct PySelector {
    name: String,
    select: Py<PyAny>,
    learn: Option<Py<PyAny>>,
}

/// `TypeName: message` of a Python exception.
fn described(py: Python<'_>, e: &PyErr) -> String {
    let kind = e.get_type(py).name().map(|n| n.to_string()).unwrap_or_else(|_| "exception".into());
    format!("{kind}: {}", e.value(py))
}

fn raised(py: Python<'_>, what: &str, e: PyErr) -> Failure {
    Failure { message: format!("{what} raised {}", described(py, &e)), cause: Some(Cause(Arc::new(e))) }
}

/// The observation of the protocol (`idiorust.controllers.Observation`).
fn observation<'py>(py: Python<'py>, o: &Observation<'_>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("presenting", PyTuple::new(py, o.presenting.iter().collect::<Vec<u8>>())?)?;
    d.set_item("dominant", o.dominant)?;
    d.set_item("alpha", o.alpha)?;
    d.set_item("ranking", PyArray1::from_slice(py, o.ranking))?;
    d.set_item("s1", PyArray1::from_slice(py, o.s1))?;
    d.set_item("paratope", convert::paratope_array(py, o.paratope)?)?;
    d.set_item("stalled", o.stalled)?;
    d.set_item("stall_condition", o.stall_condition)?;
    d.set_item("previous_success", o.previous_success)?;
    d.set_item("sensors", convert::summary_dict(py, o.summary)?)?;
    d.set_item("laser_ranges", PyArray1::from_slice(py, o.scans.laser_ranges))?;
    d.set_item("laser_bearings", PyArray1::from_slice(py, o.scans.laser_bearings))?;
    d.set_item("sonar_ranges", PyArray1::from_slice(py, o.scans.sonar_ranges))?;
    Ok(d)
}

/// The protocol's verdict: +1 success, -1 failure, 0 none (the first iteration).
fn verdict(v: Option<bool>) -> i64 {
    match v {
        Some(true) => 1,
        Some(false) => -1,
        None => 0,
    }
}

/// An antibody index from `select`'s answer: an int (or numpy integer), not a bool.
fn antibody(answer: &Bound<'_, PyAny>) -> Result<i64, String> {
    let wrong = || {
        let repr = answer.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
        let kind = answer.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        format!("select returned {repr} ({kind}), expected an antibody index (an int in 0..15)")
    };
    if answer.is_instance_of::<PyBool>() {
        return Err(wrong());
    }
    let index = if answer.is_instance_of::<PyInt>() {
        answer.clone()
    } else {
        // numpy integers: anything with __index__ (a float has none).
        answer.call_method0("__index__").map_err(|_| wrong())?
    };
    // An int too large for i64 is out of range all the same.
    Ok(index.extract::<i64>().unwrap_or(i64::MAX))
}

impl Selector for PySelector {
    fn name(&self) -> &str {
        &self.name
    }

    fn select(&mut self, o: &Observation<'_>) -> Result<i64, Failure> {
        Python::attach(|py| {
            let built = observation(py, o).and_then(|obs| {
                let info = PyDict::new(py);
                info.set_item("iteration", o.iteration)?;
                info.set_item("t", o.scans.time)?;
                info.set_item("verdict", verdict(o.verdict))?;
                Ok((obs, info))
            });
            let (obs, info) = built.map_err(|e| raised(py, "building the observation", e))?;
            let answer = self.select.bind(py).call1((obs, info)).map_err(|e| raised(py, "select", e))?;
            antibody(&answer).map_err(Failure::new)
        })
    }

    fn learn(&mut self, success: bool) -> Result<(), Failure> {
        let Some(learn) = &self.learn else { return Ok(()) };
        Python::attach(|py| {
            learn.bind(py).call1((if success { 1 } else { -1 },)).map_err(|e| raised(py, "learn", e))?;
            Ok(())
        })
    }
}

/// A controller written in Python, from a name (`module:Class`, with parameters) or a class:
/// `idiorust.controllers._for_native` resolves it (an import, the protocol check) and gives
/// its canonical name, its parameters as JSON, its version and its maker.
pub fn resolve(value: &Bound<'_, PyAny>) -> PyResult<ExternalController> {
    let py = value.py();
    let found = py.import("idiorust.controllers")?.call_method1("_for_native", (value,))?;
    let (name, params, version, make): (String, String, Option<String>, Py<PyAny>) = found.extract()?;
    let params: serde_json::Value = serde_json::from_str(&params)
        .map_err(|e| Error::config(format!("controller {name}: its parameters are not JSON ({e})")))?;
    let factory = Arc::new(Factory { name: name.clone(), make });
    Ok(ExternalController { name, params, version, factory })
}

/// Whether a `system` argument names a controller written in Python rather than a built-in
/// system: a class, or a string with a `:` (module:Class).
pub fn is_external(value: &Bound<'_, PyAny>) -> bool {
    match value.extract::<String>() {
        Ok(text) => text.contains(':'),
        Err(_) => value.is_instance_of::<pyo3::types::PyType>(),
    }
}

/// Table 4 (`idio_core::TABLE4`, the one home of its numbers) as Python data: per system
/// R1-R9, its condition ("always", "previous_success" or "stall") and its regimes, each with
/// alpha's share (percent), the alternative ("uniform", "rl_weighted" or "ranked") and, for
/// "ranked", the shares of the 2nd, 3rd and 4th best.
pub fn table4(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    use idio_core::{Alternative, Regime, Selection};
    let regime = |r: &Regime| -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("alpha", r.alpha)?;
        let (kind, shares) = match r.alternative {
            Alternative::Uniform => ("uniform", None),
            Alternative::RlWeighted => ("rl_weighted", None),
            Alternative::Ranked(s) => ("ranked", Some(s.to_vec())),
            Alternative::Memory => ("memory", None),
        };
        d.set_item("alternative", kind)?;
        d.set_item("ranked", shares)?;
        Ok(d)
    };
    let out = PyDict::new(py);
    for system in idio_core::PAPER_SYSTEMS.iter().filter(|s| s.is_probabilistic()) {
        let Some(rule) = system.table4() else { continue };
        let regimes = PyDict::new(py);
        let condition = match &rule {
            Selection::Always(r) => {
                regimes.set_item("always", regime(r)?)?;
                "always"
            }
            Selection::PreviousSuccess { unsuccessful, successful } => {
                regimes.set_item("unsuccessful", regime(unsuccessful)?)?;
                regimes.set_item("successful", regime(successful)?)?;
                "previous_success"
            }
            Selection::Stall { stalled, otherwise } => {
                regimes.set_item("stalled", regime(stalled)?)?;
                regimes.set_item("otherwise", regime(otherwise)?)?;
                "stall"
            }
            Selection::Memory(_) => continue,
        };
        let d = PyDict::new(py);
        d.set_item("condition", condition)?;
        d.set_item("regimes", regimes)?;
        out.set_item(system.name(), d)?;
    }
    Ok(out)
}
