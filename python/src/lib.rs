//! # empc-python: the Python package `empc`
//!
//! pyo3 bindings over the Rust crates: [`problem`] (`Mpqp`, `example`),
//! [`partition`] (`Partition`, `Region`, enumeration), [`online`]
//! (`OnlineSolver`, `Solution`, `Trace`), [`verify`] (`verify`, `Report`),
//! [`html`] (`html`, the teaching page),
//! [`ppopt`] (`Partition.compare`). numpy arrays in and out ([`arrays`]);
//! Rust errors become Python exceptions ([`errors`]); long calls release the
//! GIL and stop on Ctrl-C ([`interrupt`]). The pure-Python part
//! (`python/empc/__init__.py`) adds the PPOPT conversions.
//!
//! Notation as in the core crate: `minimize 1/2 z'Hz + (f + F theta)'z`
//! subject to `G z <= w + S theta`, `theta_A theta <= theta_b`.

use pyo3::prelude::*;

mod arrays;
mod errors;
mod html;
mod interrupt;
mod online;
mod partition;
mod ppopt;
mod problem;
mod verify;

/// The compiled core of the `empc` package (import `empc`, not this).
#[pymodule]
fn _empc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<problem::PyMpqp>()?;
    m.add_class::<partition::PyPartition>()?;
    m.add_class::<partition::PyRegion>()?;
    m.add_class::<online::PyOnlineSolver>()?;
    m.add_class::<online::PySolution>()?;
    m.add_class::<online::PyTrace>()?;
    m.add_class::<verify::PyReport>()?;
    m.add_function(wrap_pyfunction!(problem::example, m)?)?;
    m.add_function(wrap_pyfunction!(verify::verify, m)?)?;
    m.add_function(wrap_pyfunction!(html::html, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
