//! `Partition.compare`: empc's partition against a PPOPT solution.
//!
//! A PPOPT critical region is `{ theta : E theta <= f }` (PPOPT's names; its
//! law is `x = A theta + b`). Each one's Chebyshev ball is computed here by
//! the region crate's LP; regions whose radius is below `min_radius` are not
//! full-dimensional and are left out, as the shared problems' `truth` counts
//! do. A PPOPT region is matched by the empc region holding its Chebyshev
//! center; an empc region is matched when some full-dimensional PPOPT
//! region holds its Chebyshev center. PPOPT often returns one polytope
//! several times under different active sets: those land on the same empc
//! region and count once in `ppopt_distinct`.

use std::collections::BTreeSet;

use empc::Tolerances;
use empc_regions::lp::chebyshev_ball;
use empc_regions::polytope::RADIUS_CAP;
use empc_regions::Partition;
use nalgebra::{DMatrix, DVector};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{self, Dim};

struct Foreign {
    index: usize,
    active_set: Vec<usize>,
    e: DMatrix<f64>,
    f: DVector<f64>,
    center: DVector<f64>,
    radius: f64,
}

fn contains(e: &DMatrix<f64>, f: &DVector<f64>, theta: &DVector<f64>, tol: &Tolerances) -> bool {
    let v = e * theta;
    (0..e.nrows()).all(|i| {
        let scale = Tolerances::row_scale(e.row(i).norm(), f[i]);
        !tol.is_violated(f[i] - v[i], scale)
    })
}

fn entry<'py>(
    py: Python<'py>,
    index: usize,
    active_set: &[usize],
    center: &DVector<f64>,
    radius: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", index)?;
    d.set_item("active_set", active_set.to_vec())?;
    d.set_item("chebyshev_center", arrays::to_py_vector(py, center))?;
    d.set_item("chebyshev_radius", radius)?;
    Ok(d)
}

pub fn compare<'py>(
    py: Python<'py>,
    partition: &Partition,
    solution: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let tol = Tolerances::default();
    let p = partition.problem.problem.p();
    let regions = solution.getattr("critical_regions")?;
    let numpy = py.import("numpy")?;
    // 1. PPOPT's regions with their Chebyshev balls.
    let mut foreign = Vec::new();
    let mut total = 0;
    for (index, region) in regions.try_iter()?.enumerate() {
        let region = region?;
        total += 1;
        let e = arrays::matrix("E", &region.getattr("E")?, Dim::Any("r"), Dim::Is(p))?;
        let f = numpy.call_method1("ravel", (region.getattr("f")?,))?;
        let f = arrays::vector("f", &f, Dim::Is(e.nrows()))?;
        let active_set: Vec<usize> = region
            .getattr("active_set")
            .and_then(|a| numpy.call_method1("ravel", (a,)))
            .and_then(|a| a.call_method0("tolist"))
            .and_then(|a| a.extract())
            .unwrap_or_default();
        let Some((center, radius)) = chebyshev_ball(&e, &f, RADIUS_CAP, tol.lp_feasibility) else {
            continue;
        };
        if !tol.is_full_dimensional(radius) {
            continue;
        }
        foreign.push(Foreign {
            index,
            active_set,
            e,
            f,
            center,
            radius,
        });
    }
    // 2. PPOPT's regions by the empc region at their centers.
    let only_ppopt = PyList::empty(py);
    let mut hit = BTreeSet::new();
    let mut unmatched = 0;
    for r in &foreign {
        match partition.locate_linear(&r.center, &Tolerances::default()) {
            Some(id) => {
                hit.insert(id);
            }
            None => {
                unmatched += 1;
                only_ppopt.append(entry(py, r.index, &r.active_set, &r.center, r.radius)?)?;
            }
        }
    }
    // 3. empc's regions that no PPOPT region holds.
    let only_empc = PyList::empty(py);
    for r in &partition.regions {
        if !foreign
            .iter()
            .any(|x| contains(&x.e, &x.f, &r.chebyshev_center, &tol))
        {
            only_empc.append(entry(
                py,
                r.id,
                r.active_set.rows(),
                &r.chebyshev_center,
                r.chebyshev_radius,
            )?)?;
        }
    }
    let d = PyDict::new(py);
    d.set_item("empc_regions", partition.regions.len())?;
    d.set_item("ppopt_regions", total)?;
    d.set_item("ppopt_full_dimensional", foreign.len())?;
    d.set_item("ppopt_distinct", hit.len() + unmatched)?;
    d.set_item("only_empc", only_empc)?;
    d.set_item("only_ppopt", only_ppopt)?;
    Ok(d)
}
