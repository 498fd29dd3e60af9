//! The one place where Rust errors become Python exceptions.
//!
//! The classes live in `idiorust.errors` (so `MazeError` and `ConfigError` can subclass both
//! `IdiorustError` and `ValueError`); [`Kind`] is the one list of them on this side, and
//! every Rust error variant maps to one kind by an exhaustive match (a new variant does not
//! compile until it is given its class). The Rust message is kept whole; a maze error also
//! carries its `kind`, `file`, `line` and `field` as attributes. Every entry point runs under
//! [`guard`], so a Rust panic arrives as `InternalError`, never as a panic.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The Python exception classes of `idiorust.errors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Config,
    Maze,
    Simulation,
    Controller,
    Internal,
}

impl Kind {
    /// Every kind, for the check that `idiorust.errors` defines each class.
    pub const ALL: [Kind; 5] = [Kind::Config, Kind::Maze, Kind::Simulation, Kind::Controller, Kind::Internal];

    pub fn class_name(self) -> &'static str {
        match self {
            Kind::Config => "ConfigError",
            Kind::Maze => "MazeError",
            Kind::Simulation => "SimulationError",
            Kind::Controller => "ControllerError",
            Kind::Internal => "InternalError",
        }
    }
}

/// A maze error's fields, set as attributes of the Python `MazeError`.
#[derive(Debug, Clone)]
pub struct MazeInfo {
    pub kind: &'static str,
    pub file: String,
    pub line: Option<usize>,
    pub field: Option<String>,
}

/// A controller error's fields, set as attributes of the Python `ControllerError`; the
/// Python exception that caused it becomes its `__cause__`.
#[derive(Debug, Clone)]
pub struct ControllerInfo {
    pub controller: String,
    pub iteration: usize,
    pub cause: Option<idio_core::selector::Cause>,
}

/// An error on its way to Python.
#[derive(Debug)]
pub struct Error {
    pub kind: Kind,
    pub message: String,
    pub maze: Option<MazeInfo>,
    pub controller: Option<ControllerInfo>,
}

impl Error {
    pub fn new(kind: Kind, message: impl Into<String>) -> Self {
        Error { kind, message: message.into(), maze: None, controller: None }
    }

    pub fn config(message: impl Into<String>) -> Self {
        Error::new(Kind::Config, message)
    }
}

/// The class of each idio-core error: all are bad input (parameters, names, paratopes,
/// sensor values).
fn core_kind(e: &idio_core::Error) -> Kind {
    use idio_core::Error as E;
    match e {
        E::Shape { .. }
        | E::ParatopeValue { .. }
        | E::Parse { .. }
        | E::Io { .. }
        | E::UnknownParatope { .. }
        | E::UnknownSystem { .. }
        | E::InvalidParameter { .. }
        | E::InvalidVariant { .. }
        | E::InvalidConcentration { .. }
        | E::InvalidSensor { .. }
        | E::InvalidAntigen { .. }
        | E::NoAntigen
        | E::NotApplicable { .. }
        | E::InvalidSeed { .. }
        | E::Overflow { .. } => Kind::Config,
        E::Selector { .. } => Kind::Controller,
        E::NoSelector(_) => Kind::Internal,
    }
}

impl From<idio_core::Error> for Error {
    fn from(e: idio_core::Error) -> Self {
        let mut out = Error::new(core_kind(&e), e.to_string());
        if let idio_core::Error::Selector { controller, iteration, cause, .. } = e {
            out.controller = Some(ControllerInfo { controller, iteration, cause });
        }
        out
    }
}

impl From<idio_sim::MazeError> for Error {
    fn from(e: idio_sim::MazeError) -> Self {
        let info = MazeInfo { kind: e.kind.name(), file: e.file.clone(), line: e.line, field: e.field.clone() };
        Error { kind: Kind::Maze, message: e.to_string(), maze: Some(info), controller: None }
    }
}

impl From<idio_sim::SimError> for Error {
    fn from(e: idio_sim::SimError) -> Self {
        use idio_sim::SimError as S;
        let kind = match e {
            S::Maze(maze) => return maze.into(),
            S::Core(core) => return core.into(),
            S::InvalidParam { .. }
            | S::InvalidAntibody(_)
            | S::TooManyIterations { .. }
            | S::TooManySubsteps { .. }
            | S::TooManyRobots { .. }
            | S::InvalidQuery(_) => Kind::Config,
            S::PoseBlocked { .. } | S::PoseOutside { .. } | S::OutOfTime { .. } => Kind::Simulation,
        };
        Error::new(kind, e.to_string())
    }
}

fn module(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    static MODULE: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    Ok(MODULE.get_or_try_init(py, || py.import("idiorust.errors").map(Bound::unbind))?.bind(py))
}

fn class<'py>(py: Python<'py>, kind: Kind) -> PyResult<Bound<'py, PyType>> {
    Ok(module(py)?.getattr(kind.class_name())?.cast_into::<PyType>()?)
}

/// Checks that `idiorust.errors` defines a class for every [`Kind`] (at import).
pub fn check_classes(py: Python<'_>) -> PyResult<()> {
    for kind in Kind::ALL {
        class(py, kind)?;
    }
    Ok(())
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        Python::attach(|py| {
            let cls = match class(py, e.kind) {
                Ok(cls) => cls,
                Err(import_error) => return import_error,
            };
            let err = PyErr::from_type(cls, e.message);
            if let Some(info) = e.controller {
                let cause = info.cause.and_then(|c| c.0.downcast_ref::<PyErr>().map(|c| c.clone_ref(py)));
                // Ctrl-C inside a callback stays an interrupt, not a controller's failure.
                if let Some(c) = cause.as_ref().filter(|c| {
                    c.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py)
                        || c.is_instance_of::<pyo3::exceptions::PySystemExit>(py)
                }) {
                    return c.clone_ref(py);
                }
                let value = err.value(py);
                let set = (|| -> PyResult<()> {
                    value.setattr("controller", info.controller)?;
                    value.setattr("iteration", info.iteration)
                })();
                if let Err(attr_error) = set {
                    return attr_error;
                }
                err.set_cause(py, cause);
                return err;
            }
            if let Some(info) = e.maze {
                let value = err.value(py);
                let set = (|| -> PyResult<()> {
                    value.setattr("kind", info.kind)?;
                    value.setattr("file", info.file)?;
                    value.setattr("line", info.line)?;
                    value.setattr("field", info.field)
                })();
                if let Err(attr_error) = set {
                    return attr_error;
                }
            }
            err
        })
    }
}

/// Runs `f`, turning a Rust panic into `InternalError`.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(Error::new(Kind::Internal, format!("internal error (a bug in idiorust): {what}")).into())
        }
    }
}
