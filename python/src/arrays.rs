//! numpy arrays in and out: float64, C or F order (or anything
//! `numpy.asarray(x, dtype=float64)` accepts), copied once into nalgebra's
//! column-major storage. A wrong number of dimensions or a wrong shape is a
//! `ValueError` naming the argument and the shape it must have.

use nalgebra::{DMatrix, DVector};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// What a shape must be: a number, or a name for a size still to be learnt.
#[derive(Clone, Copy)]
pub enum Dim {
    Is(usize),
    Any(&'static str),
}

impl Dim {
    fn text(self) -> String {
        match self {
            Dim::Is(k) => k.to_string(),
            Dim::Any(name) => name.to_string(),
        }
    }

    fn accepts(self, k: usize) -> bool {
        match self {
            Dim::Is(want) => want == k,
            Dim::Any(_) => true,
        }
    }
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [k] => format!("({k},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

fn as_array<'py>(
    name: &str,
    obj: &Bound<'py, PyAny>,
    expected: &str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    obj.extract::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>()
        .map_err(|_| {
            PyValueError::new_err(format!(
                "{name}: expected an array of float64 of shape {expected}, got an object of type {} \
                 that numpy cannot convert to float64",
                obj.get_type()
                    .name()
                    .map_or_else(|_| "?".to_string(), |n| n.to_string())
            ))
        })
}

/// A 2-D array of shape (rows, cols).
pub fn matrix(name: &str, obj: &Bound<'_, PyAny>, rows: Dim, cols: Dim) -> PyResult<DMatrix<f64>> {
    let expected = format!("({}, {})", rows.text(), cols.text());
    let array = as_array(name, obj, &expected)?;
    let view = array.as_array();
    let shape = view.shape();
    if shape.len() != 2 || !rows.accepts(shape[0]) || !cols.accepts(shape[1]) {
        return Err(PyValueError::new_err(format!(
            "{name}: expected a 2-D array of shape {expected}, got shape {}",
            shape_text(shape)
        )));
    }
    Ok(DMatrix::from_fn(shape[0], shape[1], |i, j| view[[i, j]]))
}

/// A 1-D array of length `len`.
pub fn vector(name: &str, obj: &Bound<'_, PyAny>, len: Dim) -> PyResult<DVector<f64>> {
    let expected = format!("({},)", len.text());
    // The fast path for the per-call functions (evaluate, solve): a
    // contiguous float64 array is copied as it is, without numpy's
    // conversion and borrow bookkeeping.
    if let Ok(array) = obj.cast::<PyArray1<f64>>() {
        if let Ok(data) = array.to_vec() {
            if !len.accepts(data.len()) {
                return Err(PyValueError::new_err(format!(
                    "{name}: expected a 1-D array of shape {expected}, got shape ({},)",
                    data.len()
                )));
            }
            return Ok(DVector::from_vec(data));
        }
    }
    let array = as_array(name, obj, &expected)?;
    let view = array.as_array();
    let shape = view.shape();
    if shape.len() != 1 || !len.accepts(shape[0]) {
        return Err(PyValueError::new_err(format!(
            "{name}: expected a 1-D array of shape {expected}, got shape {}",
            shape_text(shape)
        )));
    }
    Ok(DVector::from_iterator(shape[0], view.iter().copied()))
}

/// Row indices: a sequence of non-negative integers.
pub fn indices(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
    match obj {
        None => Ok(Vec::new()),
        Some(o) if o.is_none() => Ok(Vec::new()),
        Some(o) => o.extract::<Vec<usize>>().map_err(|_| {
            PyValueError::new_err(format!(
                "{name}: expected a sequence of non-negative row indices"
            ))
        }),
    }
}

/// A numpy 1-D array copy of a vector.
pub fn to_py_vector<'py>(py: Python<'py>, v: &DVector<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A numpy 2-D array (C order) copy of a matrix.
pub fn to_py_matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (rows, cols) = m.shape();
    // nalgebra is column-major: its transpose's storage is m in row order.
    let data: Vec<f64> = m.transpose().as_slice().to_vec();
    PyArray1::from_vec(py, data).reshape([rows, cols])
}
