//! `empc.html`: the teaching page of `empc html` as a string (the renderer
//! in `empc_plot::html`): the 2D partition, point queries, straight
//! homotopy paths with their facet crossings, saved traces with the
//! verifier's verdict, and the real-time variant's sample intervals. The
//! page is self-contained (no network) and opens from disk or in an
//! IPython `HTML` display.

use empc::Tolerances;
use empc_plot::html::{self as page, PageError, PageOptions, View, MAX_NS};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays::{self, Dim};
use crate::partition::PyPartition;
use crate::verify::trace_of;

/// The teaching page of a partition as an HTML string. `traces`: Trace
/// objects or empc-trace-v1 paths, each drawn and checked by the verifier
/// (a trace that fails shows its verdict on the page; no exception); `ns`:
/// the sample intervals of the real-time variant the page starts with (1 to
/// 1000); for p > 2, `slice=(i, j)` and `at` (shape (p,)) choose the plane
/// through `at` spanned by coordinates i and j; `title` defaults to the
/// problem's name. Runs without the GIL.
#[pyfunction]
#[pyo3(signature = (partition, traces=None, ns=1, slice=None, at=None, title=None))]
pub fn html(
    py: Python<'_>,
    partition: &PyPartition,
    traces: Option<Vec<Bound<'_, PyAny>>>,
    ns: usize,
    slice: Option<(usize, usize)>,
    at: Option<&Bound<'_, PyAny>>,
    title: Option<String>,
) -> PyResult<String> {
    if !(1..=MAX_NS).contains(&ns) {
        return Err(PyValueError::new_err(format!(
            "ns: expected 1 to {MAX_NS} sample intervals, got {ns}"
        )));
    }
    let p = partition.inner.problem.problem.p();
    let view = match (slice, at) {
        (None, None) => None,
        (Some((i, j)), Some(at)) => Some(View {
            axes: [i, j],
            at: Some(
                arrays::vector("at", at, Dim::Is(p))?
                    .iter()
                    .copied()
                    .collect(),
            ),
        }),
        _ => return Err(PyValueError::new_err("slice, at: pass both or neither")),
    };
    let traces = traces
        .unwrap_or_default()
        .iter()
        .enumerate()
        .map(|(k, t)| trace_of(t, k))
        .collect::<PyResult<Vec<_>>>()?;
    let options = PageOptions {
        title,
        ns,
        view,
        tolerances: Tolerances::default(),
    };
    let inner = partition.inner.clone();
    let page = py
        .detach(|| page::build_page(&inner, traces, &options).map(|data| page::render(&data)))
        .map_err(page_error)?;
    Ok(page)
}

fn page_error(e: PageError) -> PyErr {
    if e.is_bad_input() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}
