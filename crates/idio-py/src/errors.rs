//! The one place where Rust errors become Python exceptions.
//!
//! The classes live in `idiorust.errors` (so `MazeError` and `ConfigError` can subclass both
//! `IdiorustError` and `ValueError`); each Rust error variant maps to one of them, with the
//! Rust message kept whole. Every entry point runs under [`guard`], so a Rust panic arrives
//! as `InternalError`, never as a panic.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The Python exception classes of `idiorust.errors`.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    Config,
    Maze,
    Simulation,
    Internal,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Kind::Config => "ConfigError",
            Kind::Maze => "MazeError",
            Kind::Simulation => "SimulationError",
            Kind::Internal => "InternalError",
        }
    }
}

/// An error on its way to Python.
#[derive(Debug)]
pub struct Error {
    pub kind: Kind,
    pub message: String,
}

impl Error {
    pub fn config(message: impl Into<String>) -> Self {
        Error { kind: Kind::Config, message: message.into() }
    }
}

impl From<idio_core::Error> for Error {
    fn from(e: idio_core::Error) -> Self {
        Error { kind: Kind::Config, message: e.to_string() }
    }
}

impl From<idio_sim::MazeError> for Error {
    fn from(e: idio_sim::MazeError) -> Self {
        Error { kind: Kind::Maze, message: e.to_string() }
    }
}

impl From<idio_sim::SimError> for Error {
    fn from(e: idio_sim::SimError) -> Self {
        use idio_sim::SimError as S;
        let kind = match &e {
            S::Maze(_) => Kind::Maze,
            S::Core(_) | S::InvalidParam { .. } | S::InvalidAntibody(_) => Kind::Config,
            _ => Kind::Simulation,
        };
        Error { kind, message: e.to_string() }
    }
}

fn class<'py>(py: Python<'py>, kind: Kind) -> PyResult<Bound<'py, PyType>> {
    static MODULE: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    let module = MODULE.get_or_try_init(py, || py.import("idiorust.errors").map(Bound::unbind))?;
    Ok(module.bind(py).getattr(kind.class_name())?.cast_into::<PyType>()?)
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        Python::attach(|py| match class(py, e.kind) {
            Ok(cls) => PyErr::from_type(cls, e.message),
            Err(import_error) => import_error,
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
            Err(Error { kind: Kind::Internal, message: format!("internal error (a bug in idiorust): {what}") }.into())
        }
    }
}
