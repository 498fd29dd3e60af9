//! `idiorust._core`: thin bindings of idio-core and idio-sim. Convert, release the GIL,
//! call the Rust crates, convert back; no logic lives here.

mod args;
mod convert;
mod core;
mod errors;
mod external;
mod hooks;
mod replay;
mod sim;
mod simulation;
mod vector;

use pyo3::prelude::*;

#[pymodule(name = "_core", gil_used = false)]
mod _core {
    #[pymodule_export]
    use crate::core::{
        Controller, RunParameter, ablations, antibodies, antigens, check_params, defaults, load_paratope, network_step,
        system_name, systems, table4, variants,
    };
    #[pymodule_export]
    use crate::replay::{
        query_camera, query_doors_closed, query_footprints, query_laser, query_laser_fan, query_sonar, sensor_models,
    };
    #[pymodule_export]
    use crate::sim::{
        Maze, RunResult, RunSpec, RunStream, build_info, builtin_mazes, key_versions, run, run_batch, run_stream,
    };
    #[pymodule_export]
    use crate::simulation::Simulation;
    #[pymodule_export]
    use crate::vector::VectorEnv;

    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        // Every error kind has its class in `idiorust.errors`, or the import fails here.
        crate::errors::check_classes(m.py())?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        m.add("SYSTEMS", crate::core::system_names(m.py(), &idio_core::SYSTEMS)?)?;
        m.add("PAPER_SYSTEMS", crate::core::system_names(m.py(), &idio_core::PAPER_SYSTEMS)?)?;
        m.add("PROBABILISTIC_SYSTEMS", crate::core::system_names_where(m.py(), idio_core::System::is_probabilistic)?)?;
        m.add("BASELINE_SYSTEMS", crate::core::system_names_where(m.py(), idio_core::System::is_baseline)?)?;
        m.add("EXTENSION_SYSTEMS", crate::core::system_names_where(m.py(), idio_core::System::is_extension)?)?;
        m.add("PARATOPES", crate::core::paratope_names(m.py())?)?;
        m.add("MAX_SEED", idio_core::rng::MAX_SEED)?;
        m.add("MAX_THREADS", crate::args::MAX_THREADS)?;
        m.add("MAX_QUERY_POSES", idio_sim::query::MAX_POSES)?;
        m.add("RUN_PARAMETERS", crate::core::run_parameters(m.py())?)?;
        crate::sim::add_constants(m)?;
        // The test hooks exist only in builds with the `test-hooks` feature, and stay out of
        // `__all__` (and so out of the stub).
        #[cfg(feature = "test-hooks")]
        {
            m.setattr("_panic_for_tests", pyo3::wrap_pyfunction!(crate::core::panic_for_tests, m)?)?;
            m.setattr("_on_stream_wait_for_tests", pyo3::wrap_pyfunction!(crate::hooks::on_stream_wait_for_tests, m)?)?;
        }
        Ok(())
    }
}
