//! Python bindings of auv: the native module `auv._auv`.
//!
//! This crate converts types and releases the GIL; nothing else. Simulation, sweeps and fits are
//! the Rust crates' (`auv-core`, `auv-ident`); the Pythonic API (DataFrames, plots, Dask) is the
//! Python package's (`python/auv/`).
#![warn(missing_docs)]

use pyo3::prelude::*;

mod errors;
mod ident;
mod linear;
mod log;
mod scenario;
mod shipped;
mod sweep;
mod vehicle;

/// The native module `auv._auv`.
#[pymodule]
fn _auv(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_function(wrap_pyfunction!(shipped::shipped_vehicles, m)?)?;
    m.add_class::<vehicle::PyVehicle>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<ident::PyExperiment>()?;
    m.add_function(wrap_pyfunction!(ident::identify_model, m)?)?;
    m.add_function(wrap_pyfunction!(ident::diagnose_model, m)?)?;
    m.add_function(wrap_pyfunction!(linear::linearize_vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(log::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(log::inspect_log, m)?)?;
    Ok(())
}
