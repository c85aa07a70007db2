//! The Rust errors as Python exceptions: bad input is a `ValueError` (the
//! message names the field), a file that cannot be read or written an
//! `OSError`, a solver that cannot finish a `RuntimeError`; unknown keys of
//! a file are `UserWarning`s.

use empc::oass::OassError;
use empc::ProblemError;
use empc_plot::PlotError;
use empc_regions::RegionsError;
use empc_verify::VerifyError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;

pub fn problem(e: ProblemError) -> PyErr {
    match e {
        ProblemError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

pub fn regions(e: RegionsError) -> PyErr {
    match e {
        RegionsError::Problem(p) => problem(p),
        RegionsError::Io { .. } => PyOSError::new_err(e.to_string()),
        RegionsError::EmptyFeasibleSet
        | RegionsError::BadOption { .. }
        | RegionsError::Format { .. }
        | RegionsError::TooManyCandidates { .. }
        | RegionsError::TooManyRegions { .. } => PyValueError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

pub fn oass(e: OassError) -> PyErr {
    match e {
        OassError::Problem(p) => problem(p),
        OassError::DependentEqualities { .. } => PyValueError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

pub fn verify(e: VerifyError) -> PyErr {
    match e {
        VerifyError::Problem(p) => problem(p),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

pub fn plot(e: PlotError) -> PyErr {
    match e {
        PlotError::InvalidScene { .. } => PyValueError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Issues the reader's warnings about a file (unknown keys) as Python
/// `UserWarning`s, `FILE: warning`, as the CLI prints them.
pub fn warn_file(py: Python<'_>, path: &std::path::Path, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<PyUserWarning>();
    for w in warnings {
        let text = std::ffi::CString::new(format!("{}: {w}", path.display()))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        PyErr::warn(py, &category, &text, 1)?;
    }
    Ok(())
}
