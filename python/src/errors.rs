//! The Rust errors as Python exceptions: bad input is a `ValueError` (the
//! message names the field), a file that cannot be read or written an
//! `OSError`, a solver that cannot finish a `RuntimeError`.

use empc::oass::OassError;
use empc::ProblemError;
use empc_plot::PlotError;
use empc_regions::RegionsError;
use empc_verify::VerifyError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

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
