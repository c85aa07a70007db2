//! `empc.Partition` and `empc.Region`: the critical regions of an mpQP
//! (Bemporad, Morari, Dua, Pistikopoulos 2002), each a polytope
//! `{ theta : A theta <= b }` with the affine law `z = K theta + k`,
//! `lambda_A = L theta + l`; point location and evaluation of the explicit
//! law; the empc-partition-v1 file; the picture (empc-plot).

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use empc::Tolerances;
use empc_plot::{
    path_from_trace, render_svg, ColorBy, LabelMode, PartitionScene, PlotOptions, SceneOptions,
    Slice, TraceOverlayOptions,
};
use empc_regions::{explore_file, Algorithm, ExploreOptions, Partition, Progress, RowOrigin};
use nalgebra::DVector;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{self, Dim};
use crate::errors;
use crate::interrupt;
use crate::online::PyTrace;
use crate::problem::{json_to_py, PyMpqp};

/// The critical regions of an mpQP: `len(partition)`, iteration and indexing
/// give `Region`s; `locate`, `evaluate` and `evaluate_many` evaluate the
/// explicit law; `save`/`load` use the empc-partition-v1 JSON file; `plot`
/// draws it (SVG), and Jupyter shows it.
#[pyclass(name = "Partition", module = "empc", frozen)]
pub struct PyPartition {
    pub inner: Arc<Partition>,
}

/// One full-dimensional critical region: `A theta <= b` (rows of unit norm,
/// facets only), `z = K theta + k`, `lambda = L theta + l` (multipliers
/// ordered like `active_set`).
#[pyclass(name = "Region", module = "empc", frozen)]
pub struct PyRegion {
    partition: Arc<Partition>,
    index: usize,
}

impl PyRegion {
    fn region(&self) -> &empc_regions::CriticalRegion {
        &self.partition.regions[self.index]
    }
}

#[pymethods]
impl PyRegion {
    /// Index of the region in its partition.
    #[getter]
    fn id(&self) -> usize {
        self.region().id
    }
    /// Rows of G active on the region (equality rows included), sorted.
    #[getter]
    fn active_set(&self) -> Vec<usize> {
        self.region().active_set.rows().to_vec()
    }
    /// Facet normals, shape (r, p): the region is `A theta <= b`.
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, &self.region().polytope.a)?.into_any())
    }
    /// Facet offsets, shape (r,).
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.region().polytope.b).into_any()
    }
    /// Gain of the law z = K theta + k, shape (n, p).
    #[getter(K)]
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, &self.region().law.gain)?.into_any())
    }
    /// Offset of the law z = K theta + k, shape (n,).
    #[getter]
    fn k<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.region().law.offset).into_any()
    }
    /// Gain of the multipliers lambda = L theta + l, shape (|active_set|, p).
    #[getter(L)]
    fn dual_gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::to_py_matrix(py, &self.region().law.dual_gain)?.into_any())
    }
    /// Offset of the multipliers, shape (|active_set|,).
    #[getter]
    fn l<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.region().law.dual_offset).into_any()
    }
    /// Center of the largest ball inside the region, shape (p,).
    #[getter]
    fn chebyshev_center<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        arrays::to_py_vector(py, &self.region().chebyshev_center).into_any()
    }
    /// Radius of that ball.
    #[getter]
    fn chebyshev_radius(&self) -> f64 {
        self.region().chebyshev_radius
    }
    /// Per facet row: the id of the region across it, None on the boundary of
    /// the feasible parameter set.
    #[getter]
    fn neighbors(&self) -> Vec<Option<usize>> {
        self.region().neighbors.clone()
    }
    /// Per facet row, where it comes from: ("primal", i) (row i of G becomes
    /// active beyond it), ("dual", i) (active row i leaves) or
    /// ("parameter_set", j) (row j of theta_A).
    #[getter]
    fn origins(&self) -> Vec<(&'static str, usize)> {
        self.region()
            .polytope
            .origins
            .iter()
            .map(|o| match *o {
                RowOrigin::Primal(i) => ("primal", i),
                RowOrigin::Dual(i) => ("dual", i),
                RowOrigin::ParamSet(j) => ("parameter_set", j),
            })
            .collect()
    }
    /// True when theta lies in the region (within the default tolerance).
    fn contains(&self, theta: &Bound<'_, PyAny>) -> PyResult<bool> {
        let theta = arrays::vector("theta", theta, Dim::Is(self.partition.problem.problem.p()))?;
        Ok(self
            .region()
            .polytope
            .contains(&theta, &Tolerances::default()))
    }
    /// The region's law at theta, K theta + k (also outside the region).
    fn law<'py>(&self, py: Python<'py>, theta: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let theta = arrays::vector("theta", theta, Dim::Is(self.partition.problem.problem.p()))?;
        Ok(arrays::to_py_vector(py, &self.region().primal(&theta)).into_any())
    }
    fn __repr__(&self) -> String {
        let r = self.region();
        format!(
            "Region(id={}, active_set={}, facets={}, chebyshev_radius={:.4e})",
            r.id,
            r.active_set,
            r.polytope.len(),
            r.chebyshev_radius
        )
    }
}

impl PyPartition {
    fn p(&self) -> usize {
        self.inner.problem.problem.p()
    }

    fn region_at(&self, index: isize) -> PyResult<PyRegion> {
        let len = self.inner.regions.len() as isize;
        let i = if index < 0 { index + len } else { index };
        if i < 0 || i >= len {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "region index {index} out of range ({len} regions)"
            )));
        }
        Ok(PyRegion {
            partition: self.inner.clone(),
            index: i as usize,
        })
    }
}

/// z at theta by the explicit law: the region holding theta (the search
/// tree when the partition has one, else a walk over the adjacency graph),
/// then its law. None outside.
fn evaluate_one(partition: &Partition, theta: &DVector<f64>) -> Option<DVector<f64>> {
    partition
        .evaluate(theta, &Tolerances::default())
        .map(|e| e.z)
}

#[pymethods]
impl PyPartition {
    fn __len__(&self) -> usize {
        self.inner.regions.len()
    }

    fn __getitem__(&self, index: isize) -> PyResult<PyRegion> {
        self.region_at(index)
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let list = PyList::new(
            py,
            (0..self.inner.regions.len()).map(|index| PyRegion {
                partition: self.inner.clone(),
                index,
            }),
        )?;
        list.try_iter().map(|it| it.into_any())
    }

    /// The problem the partition belongs to.
    #[getter]
    fn problem(&self) -> PyMpqp {
        PyMpqp {
            file: self.inner.problem.clone(),
        }
    }

    /// Work counts and wall seconds of the enumeration (dict).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = serde_json::to_value(&self.inner.stats)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_to_py(py, &value)
    }

    /// The adjacency graph as a list of (i, j) edges, i < j.
    fn adjacency(&self) -> Vec<(usize, usize)> {
        self.inner.adjacency_edges()
    }

    /// The id of the region holding theta (shape (p,)), None outside the
    /// partition.
    fn locate(&self, theta: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
        let theta = arrays::vector("theta", theta, Dim::Is(self.p()))?;
        Ok(self.inner.locate(&theta, &Tolerances::default()))
    }

    /// z at theta (shape (p,)) by the explicit law, shape (n,); None where
    /// theta lies outside the partition (QP infeasible or outside the
    /// parameter set).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let theta = arrays::vector("theta", theta, Dim::Is(self.p()))?;
        Ok(evaluate_one(&self.inner, &theta).map(|z| arrays::to_py_vector(py, &z)))
    }

    /// z at each row of thetas (shape (k, p)), shape (k, n); rows where theta
    /// lies outside the partition are NaN. Runs without the GIL.
    fn evaluate_many<'py>(
        &self,
        py: Python<'py>,
        thetas: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let p = self.p();
        let n = self.inner.problem.problem.n();
        let points = arrays::matrix("thetas", thetas, Dim::Any("k"), Dim::Is(p))?;
        let count = points.nrows();
        let partition = &self.inner;
        let out = py.detach(|| {
            let mut out = vec![f64::NAN; count * n];
            let mut theta = DVector::zeros(p);
            for (i, row) in out.chunks_exact_mut(n.max(1)).enumerate().take(count) {
                for j in 0..p {
                    theta[j] = points[(i, j)];
                }
                if let Some(z) = evaluate_one(partition, &theta) {
                    row.copy_from_slice(z.as_slice());
                }
            }
            out
        });
        Ok(PyArray1::from_vec(py, out).reshape([count, n])?.into_any())
    }

    /// For the benchmark (python/benches/evaluate.py): wall seconds per point
    /// of the Rust evaluation loop alone (locate, then the law) over the rows
    /// of thetas (shape (k, p)), `repeats` passes, no Python in the loop.
    #[pyo3(signature = (thetas, repeats=1))]
    fn _rust_evaluate_seconds(
        &self,
        py: Python<'_>,
        thetas: &Bound<'_, PyAny>,
        repeats: usize,
    ) -> PyResult<f64> {
        let p = self.p();
        let points = arrays::matrix("thetas", thetas, Dim::Any("k"), Dim::Is(p))?;
        let rows: Vec<DVector<f64>> = (0..points.nrows())
            .map(|i| points.row(i).transpose())
            .collect();
        if rows.is_empty() || repeats == 0 {
            return Err(PyValueError::new_err(
                "thetas, repeats: need at least one point and one repeat",
            ));
        }
        let partition = &self.inner;
        let seconds = py.detach(|| {
            let start = std::time::Instant::now();
            let mut found = 0usize;
            for _ in 0..repeats {
                for theta in &rows {
                    found +=
                        usize::from(std::hint::black_box(evaluate_one(partition, theta)).is_some());
                }
            }
            std::hint::black_box(found);
            start.elapsed().as_secs_f64()
        });
        Ok(seconds / (rows.len() * repeats) as f64)
    }

    /// Writes the partition as an empc-partition-v1 JSON file.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.write(&path).map_err(errors::regions)
    }

    /// Reads an empc-partition-v1 JSON file. OSError when it cannot be read,
    /// ValueError when it is malformed.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let partition = Partition::read(&path).map_err(errors::regions)?;
        Ok(Self {
            inner: Arc::new(partition),
        })
    }

    /// The partition picture as an SVG string (the renderer of `empc plot`):
    /// regions filled and labelled (`label`: "id", "active_set" or "none"),
    /// coloured by `color` ("region", "cost", "u0" or "active_count"), the
    /// infeasible part hatched, and `traces` (Trace objects, one homotopy
    /// each) drawn over it. For p > 2 pass `slice=(i, j)` and `at` (shape
    /// (p,)): the plane through `at` spanned by coordinates i and j.
    #[pyo3(signature = (label="id", color="region", traces=None, slice=None, at=None, width=1200, height=900, title=None, legend=true))]
    #[allow(clippy::too_many_arguments)]
    fn plot(
        &self,
        py: Python<'_>,
        label: &str,
        color: &str,
        traces: Option<Vec<PyRef<'_, PyTrace>>>,
        slice: Option<(usize, usize)>,
        at: Option<&Bound<'_, PyAny>>,
        width: u32,
        height: u32,
        title: Option<String>,
        legend: bool,
    ) -> PyResult<String> {
        let label = match label {
            "id" => LabelMode::Id,
            "active_set" => LabelMode::ActiveSet,
            "none" => LabelMode::None,
            other => {
                return Err(PyValueError::new_err(format!(
                    "label: {other:?} is not one of \"id\", \"active_set\", \"none\""
                )))
            }
        };
        let color = match color {
            "region" => ColorBy::Region,
            "cost" => ColorBy::Cost,
            "u0" => ColorBy::Input(0),
            "active_count" => ColorBy::ActiveCount,
            other => {
                return Err(PyValueError::new_err(format!(
                    "color: {other:?} is not one of \"region\", \"cost\", \"u0\", \"active_count\""
                )))
            }
        };
        if !(200..=10_000).contains(&width) || !(150..=10_000).contains(&height) {
            return Err(PyValueError::new_err(format!(
                "width, height: {width}x{height} is outside 200x150 .. 10000x10000"
            )));
        }
        let slice = match (slice, at) {
            (None, None) => None,
            (Some(axes), Some(at)) => Some(Slice {
                axes,
                at: arrays::vector("at", at, Dim::Is(self.p()))?,
            }),
            _ => return Err(PyValueError::new_err("slice, at: pass both or neither")),
        };
        let axes = slice.as_ref().map_or((0, 1), |s| s.axes);
        let options = SceneOptions {
            label,
            color,
            slice,
            title,
        };
        let mut scene =
            PartitionScene::from_partition(&self.inner, &options).map_err(errors::plot)?;
        let traces = traces.unwrap_or_default();
        let count = traces.len();
        for (k, trace) in traces.iter().enumerate() {
            let overlay = TraceOverlayOptions {
                axes,
                name: "OASS homotopy".into(),
                start_label: Some(format!("x({})", k + 1)),
                end_label: (k + 1 == count).then(|| format!("x({})", k + 2)),
                ..Default::default()
            };
            trace
                .inner
                .validate(self.inner.problem.problem.n(), self.p())
                .map_err(errors::problem)?;
            scene
                .paths
                .push(path_from_trace(&trace.inner, &overlay).map_err(errors::plot)?);
        }
        let plot = PlotOptions {
            color: options.color_mode(&self.inner.problem),
            width,
            height,
            legend,
            ..Default::default()
        };
        py.detach(|| render_svg(&scene, &plot))
            .map_err(errors::plot)
    }

    /// Jupyter's rich display: the default picture (p = 2 only).
    fn _repr_svg_(&self, py: Python<'_>) -> PyResult<Option<String>> {
        if self.p() != 2 {
            return Ok(None);
        }
        self.plot(py, "id", "region", None, None, None, 800, 600, None, true)
            .map(Some)
    }

    /// Compares with a PPOPT solution (`ppopt.solution.Solution`): which
    /// full-dimensional regions one found and the other did not. Returns a
    /// dict with `empc_regions`, `ppopt_regions`, `ppopt_full_dimensional`,
    /// `ppopt_distinct` (PPOPT regions after merging those whose Chebyshev
    /// center lies in one empc region), `only_empc` and `only_ppopt` (lists of
    /// dicts with `index`, `active_set`, `chebyshev_center`,
    /// `chebyshev_radius`).
    fn compare<'py>(
        &self,
        py: Python<'py>,
        ppopt_solution: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        crate::ppopt::compare(py, &self.inner, ppopt_solution)
    }

    fn __repr__(&self) -> String {
        format!(
            "Partition({}{} regions, {:.3} s)",
            if self.inner.problem.name.is_empty() {
                String::new()
            } else {
                format!("{}: ", self.inner.problem.name)
            },
            self.inner.regions.len(),
            self.inner.stats.seconds
        )
    }
}

/// `Mpqp.regions`: enumerates the partition without the GIL; Ctrl-C stops it
/// after the current layer of regions.
pub fn explore(
    py: Python<'_>,
    mpqp: &PyMpqp,
    threads: usize,
    progress: Option<&Bound<'_, PyAny>>,
    algorithm: &str,
    min_radius: Option<f64>,
) -> PyResult<PyPartition> {
    let algorithm = match algorithm {
        "graph" => Algorithm::Graph,
        "combinatorial" => Algorithm::Combinatorial,
        other => {
            return Err(PyValueError::new_err(format!(
                "algorithm: {other:?} is not \"graph\" or \"combinatorial\""
            )))
        }
    };
    let mut tolerances = Tolerances::default();
    if let Some(r) = min_radius {
        tolerances.min_radius = r;
        tolerances
            .validate()
            .map_err(|e| PyValueError::new_err(format!("min_radius: {e}")))?;
    }
    let options = ExploreOptions {
        algorithm,
        threads,
        tolerances,
        ..ExploreOptions::default()
    };
    // progress: a callable (regions, frontier, seconds), True for a line on
    // sys.stderr per layer, False/None for nothing.
    let reporter: Option<Py<PyAny>> = match progress {
        Some(p) if p.is_callable() => Some(p.clone().unbind()),
        Some(p) if !p.is_none() && p.is_truthy()? => Some(
            py.import("sys")?
                .getattr("stderr")?
                .getattr("write")?
                .unbind(),
        ),
        _ => None,
    };
    let to_stderr = progress.is_some_and(|p| !p.is_callable());
    let file = &mpqp.file;
    // An exception raised by the progress callback, kept outside the work
    // (which unwinds to stop).
    let failure: Mutex<Option<PyErr>> = Mutex::new(None);
    let result = interrupt::run(py, |cancel| {
        let mut report = |p: Progress| {
            if let Some(callback) = &reporter {
                let called = Python::attach(|py| {
                    if to_stderr {
                        let line = format!(
                            "empc: {} regions, frontier {}, {:.2} s\n",
                            p.regions, p.frontier, p.seconds
                        );
                        callback.call1(py, (line,))
                    } else {
                        callback.call1(py, (p.regions, p.frontier, p.seconds))
                    }
                });
                if let Err(e) = called {
                    if let Ok(mut slot) = failure.lock() {
                        *slot = Some(e);
                    }
                    std::panic::resume_unwind(Box::new(interrupt::Cancelled));
                }
            }
            cancel.checkpoint();
        };
        explore_file(file, &options, &mut report)
    });
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    Ok(PyPartition {
        inner: Arc::new(result?.map_err(errors::regions)?),
    })
}
