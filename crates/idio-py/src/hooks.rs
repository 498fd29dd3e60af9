//! Hooks that let the tests act at a known point instead of after a guessed delay. They exist
//! only in builds with the `test-hooks` feature (`make test-python` turns it on); without it
//! they compile to nothing.

/// A stream waited its poll interval and nothing finished (called with the GIL, before the
/// next look at Ctrl-C): with the `test-hooks` feature, calls the hook the tests set.
#[cfg(not(feature = "test-hooks"))]
pub fn waited(_py: pyo3::Python<'_>) -> pyo3::PyResult<()> {
    Ok(())
}

#[cfg(feature = "test-hooks")]
pub use with_hooks::*;

#[cfg(feature = "test-hooks")]
mod with_hooks {
    use std::sync::{Mutex, PoisonError};

    use pyo3::prelude::*;

    /// What a waiting stream calls, and how many times it was called; only set and read with
    /// the GIL held.
    static ON_STREAM_WAIT: Mutex<(Option<Py<PyAny>>, usize)> = Mutex::new((None, 0));

    /// A stream waited its poll interval and nothing finished: calls the hook, if one is
    /// set (an exception it raises ends the wait).
    pub fn waited(py: Python<'_>) -> PyResult<()> {
        let hook = {
            let mut hook = ON_STREAM_WAIT.lock().unwrap_or_else(PoisonError::into_inner);
            hook.1 += 1;
            hook.0.as_ref().map(|h| h.clone_ref(py))
        };
        match hook {
            Some(hook) => hook.call0(py).map(drop),
            None => Ok(()),
        }
    }

    /// Sets (or with None, clears) the function a stream calls, with no arguments, each time
    /// it has waited its poll interval and nothing finished, before it next looks at Ctrl-C.
    /// Returns how many times streams waited since the hook it replaces was set.
    #[pyfunction(name = "_on_stream_wait_for_tests")]
    pub fn on_stream_wait_for_tests(hook: Option<Py<PyAny>>) -> usize {
        let (old, waits) =
            std::mem::replace(&mut *ON_STREAM_WAIT.lock().unwrap_or_else(PoisonError::into_inner), (hook, 0));
        drop(old); // with the GIL, outside the lock
        waits
    }
}
