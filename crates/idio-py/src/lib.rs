//! `idiorust._core`: thin bindings of idio-core and idio-sim. Convert, release the GIL,
//! call the Rust crates, convert back; no logic lives here.

mod convert;
mod core;
mod errors;
mod sim;

use pyo3::prelude::*;

#[pymodule(name = "_core", gil_used = false)]
mod _core {
    #[pymodule_export]
    use crate::core::{
        Controller, antibodies, antigens, defaults, load_paratope, network_step, panic_for_tests, system_name, systems,
    };
    #[pymodule_export]
    use crate::sim::{Maze, RunResult, RunSpec, Simulation, builtin_mazes, run, run_batch};

    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        Ok(())
    }
}
