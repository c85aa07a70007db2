//! Field checks of MPC specs: shapes and finiteness, each error naming the
//! field (`system.a`, `inputs.rows[2].coefficients`, ...).

use nalgebra::{DMatrix, DVector};

use super::LinearRow;
use crate::error::ProblemError;

pub(super) fn dense(
    field: &str,
    rows: &[Vec<f64>],
    nrows: usize,
    ncols: usize,
) -> Result<DMatrix<f64>, ProblemError> {
    if rows.len() != nrows {
        return Err(ProblemError::DimensionMismatch {
            field: field.into(),
            expected: format!("{nrows} rows"),
            got: format!("{} rows", rows.len()),
        });
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != ncols {
            return Err(ProblemError::DimensionMismatch {
                field: format!("{field}[{i}]"),
                expected: format!("{ncols} entries"),
                got: format!("{} entries", r.len()),
            });
        }
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            return Err(ProblemError::NonFinite {
                field: field.into(),
                index: format!("({i}, {j})"),
                value: r[j],
            });
        }
    }
    Ok(DMatrix::from_fn(nrows, ncols, |i, j| rows[i][j]))
}

pub(super) fn vector(field: &str, v: &[f64], len: usize) -> Result<DVector<f64>, ProblemError> {
    if v.len() != len {
        return Err(ProblemError::DimensionMismatch {
            field: field.into(),
            expected: format!("{len} entries"),
            got: format!("{} entries", v.len()),
        });
    }
    if let Some(j) = v.iter().position(|x| !x.is_finite()) {
        return Err(ProblemError::NonFinite {
            field: field.into(),
            index: j.to_string(),
            value: v[j],
        });
    }
    Ok(DVector::from_column_slice(v))
}

pub(super) fn check_constraints(
    prefix: &str,
    lower: &Option<Vec<f64>>,
    upper: &Option<Vec<f64>>,
    rows: &[LinearRow],
    dim: usize,
) -> Result<(), ProblemError> {
    let lo = lower
        .as_ref()
        .map(|v| vector(&format!("{prefix}.lower"), v, dim))
        .transpose()?;
    let hi = upper
        .as_ref()
        .map(|v| vector(&format!("{prefix}.upper"), v, dim))
        .transpose()?;
    if let (Some(lo), Some(hi)) = (&lo, &hi) {
        if let Some(i) = (0..dim).find(|&i| lo[i] > hi[i]) {
            return Err(ProblemError::invalid(
                format!("{prefix}.lower[{i}]"),
                format!("{} exceeds {prefix}.upper[{i}] = {}", lo[i], hi[i]),
            ));
        }
    }
    for (j, r) in rows.iter().enumerate() {
        vector(
            &format!("{prefix}.rows[{j}].coefficients"),
            &r.coefficients,
            dim,
        )?;
        if !r.bound.is_finite() {
            return Err(ProblemError::NonFinite {
                field: format!("{prefix}.rows[{j}].bound"),
                index: "0".into(),
                value: r.bound,
            });
        }
    }
    Ok(())
}
