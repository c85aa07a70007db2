//! Test-only partitions for the plot tests, computed by brute force while
//! the real enumeration is written elsewhere: sample a grid of the parameter
//! set, find the optimal active set at each feasible sample by trying the
//! sets already found and then every subset of at most n rows (KKT residuals
//! decide), and draw each set's critical region exactly as the polygon of
//! its affine law's conditions (primal feasibility of the inactive rows,
//! dual feasibility of the active ones, the parameter set). Also a trace
//! along a straight line with its breakpoints found by bisection, standing
//! in for the OASS solver.

#![allow(dead_code)] // each test file uses a part

use std::path::PathBuf;

use empc::kkt::{affine_law, kkt_residuals, AffineLaw, HessianFactor};
use empc::trace::{Trace, TraceEvent, TracePoint, TraceStep, TRACE_FORMAT};
use empc::{ActiveSet, Mpqp, MpqpFile, RowKind, Tolerances};
use empc_plot::geometry::{self, Point};
use empc_plot::{PartitionScene, SceneBuilder};
use nalgebra::DVector;

/// KKT residual accepted as optimal in the brute force.
const KKT_OK: f64 = 1e-7;

pub fn read_problem(name: &str) -> MpqpFile {
    empc_testkit::read_shared("problems", name)
}

/// A region found by brute force.
pub struct BruteRegion {
    pub active_set: ActiveSet,
    pub law: AffineLaw,
    pub polygon: Vec<Point>,
}

pub struct BruteForce<'a> {
    pub qp: &'a Mpqp,
    hf: HessianFactor,
    tol: Tolerances,
    pub regions: Vec<BruteRegion>,
}

impl<'a> BruteForce<'a> {
    pub fn new(qp: &'a Mpqp) -> Self {
        assert_eq!(qp.p(), 2, "the brute force draws 2D partitions");
        Self {
            qp,
            hf: HessianFactor::new(qp),
            tol: Tolerances::default(),
            regions: Vec::new(),
        }
    }

    /// The parameter set's bounding box (from its vertices).
    pub fn theta_polygon(&self) -> Vec<Point> {
        let rows: Vec<([f64; 2], f64)> = (0..self.qp.q())
            .map(|i| {
                (
                    [self.qp.theta_a()[(i, 0)], self.qp.theta_a()[(i, 1)]],
                    self.qp.theta_b()[i],
                )
            })
            .collect();
        geometry::halfplane_polygon(&rows, [-1e6, -1e6, 1e6, 1e6])
    }

    fn optimal_with(&self, set: &ActiveSet, theta: &DVector<f64>) -> Option<AffineLaw> {
        let law = affine_law(self.qp, &self.hf, set, &self.tol).ok()?;
        let (z, lambda) = (law.primal(theta), law.dual(theta));
        (kkt_residuals(self.qp, theta, &z, set, &lambda).max() < KKT_OK).then_some(law)
    }

    /// The optimal active set at theta (None where the QP is infeasible),
    /// adding its region when it is new.
    pub fn locate(&mut self, theta: [f64; 2]) -> Option<usize> {
        let t = DVector::from_vec(theta.to_vec());
        if let Some(k) = self
            .regions
            .iter()
            .position(|r| self.optimal_with(&r.active_set, &t).is_some())
        {
            return Some(k);
        }
        if !self.qp.is_qp_feasible(&t, &self.tol) {
            return None;
        }
        let rows: Vec<usize> = self.qp.qp_rows().collect();
        let equalities: Vec<usize> = self.qp.equality_rows().collect();
        for size in 0..=self.qp.n().min(rows.len()) {
            let mut found = None;
            for_each_subset(&rows, size, &mut |subset| {
                if found.is_some() || !equalities.iter().all(|e| subset.contains(e)) {
                    return;
                }
                let set = ActiveSet::from_rows(subset.iter().copied());
                if let Some(law) = self.optimal_with(&set, &t) {
                    found = Some((set, law));
                }
            });
            if let Some((active_set, law)) = found {
                let polygon = self.region_polygon(&active_set, &law);
                self.regions.push(BruteRegion {
                    active_set,
                    law,
                    polygon,
                });
                return Some(self.regions.len() - 1);
            }
        }
        None
    }

    /// The critical region of a law as a polygon.
    fn region_polygon(&self, set: &ActiveSet, law: &AffineLaw) -> Vec<Point> {
        let qp = self.qp;
        let mut rows = Vec::new();
        for i in 0..qp.m() {
            if set.contains(i) || qp.row_kind(i) == RowKind::AlwaysTrue {
                continue;
            }
            // G_i (K theta + k) <= w_i + S_i theta.
            let gk = qp.g().row(i) * &law.gain;
            let a = [gk[0] - qp.s_theta()[(i, 0)], gk[1] - qp.s_theta()[(i, 1)]];
            rows.push((a, qp.w()[i] - (qp.g().row(i) * &law.offset)[0]));
        }
        for (k, &row) in set.rows().iter().enumerate() {
            if qp.row_kind(row) != RowKind::Equality {
                // -(L_k theta + l_k) <= 0.
                rows.push((
                    [-law.dual_gain[(k, 0)], -law.dual_gain[(k, 1)]],
                    law.dual_offset[k],
                ));
            }
        }
        for i in 0..qp.q() {
            rows.push((
                [qp.theta_a()[(i, 0)], qp.theta_a()[(i, 1)]],
                qp.theta_b()[i],
            ));
        }
        let b = geometry::bbox(&self.theta_polygon()).expect("bounded parameter set");
        geometry::halfplane_polygon(&rows, b)
    }

    /// Samples an `nx` x `ny` grid of the parameter set's box.
    pub fn sample(&mut self, nx: usize, ny: usize) {
        let b = geometry::bbox(&self.theta_polygon()).expect("bounded parameter set");
        let theta = self.theta_polygon();
        for i in 0..nx {
            for j in 0..ny {
                let p = [
                    b[0] + (b[2] - b[0]) * (i as f64 + 0.5) / nx as f64,
                    b[1] + (b[3] - b[1]) * (j as f64 + 0.5) / ny as f64,
                ];
                if geometry::contains(&theta, p) {
                    self.locate(p);
                }
            }
        }
    }

    /// The full-dimensional regions as a scene, labelled by index, valued
    /// by the number of active rows.
    pub fn scene(&self, title: &str) -> PartitionScene {
        let theta = self.theta_polygon();
        let b = geometry::bbox(&theta).unwrap();
        let mut builder = SceneBuilder::new(b)
            .title(title)
            .axes(
                "x\u{2081}: queue on link 1 [veh]",
                "x\u{2082}: queue on link 2 [veh]",
            )
            .outline(theta)
            .infeasible_outside_cells();
        let scale = (b[2] - b[0]) * (b[3] - b[1]);
        for (k, r) in self.regions.iter().enumerate() {
            if r.polygon.len() >= 3 && geometry::area(&r.polygon) > 1e-9 * scale {
                builder = builder.cell(
                    k,
                    r.polygon.clone(),
                    k.to_string(),
                    Some(r.active_set.len() as f64),
                );
            }
        }
        builder.build()
    }

    /// A trace from `from` to `to` whose breakpoints are found by sampling
    /// the line and bisecting each change of region; z and lambda come from
    /// the region laws.
    pub fn trace(&mut self, from: [f64; 2], to: [f64; 2], samples: usize) -> Trace {
        let at = |tau: f64| {
            [
                from[0] + tau * (to[0] - from[0]),
                from[1] + tau * (to[1] - from[1]),
            ]
        };
        let point = |bf: &Self, k: usize, tau: f64| {
            let r = &bf.regions[k];
            let t = DVector::from_vec(at(tau).to_vec());
            (r.law.primal(&t), r.law.dual(&t))
        };
        let start = self.locate(at(0.0)).expect("feasible start");
        let (z0, l0) = point(self, start, 0.0);
        let mut steps = Vec::new();
        let (mut current, mut tau_from) = (start, 0.0);
        for s in 1..=samples {
            let tau = s as f64 / samples as f64;
            let Some(next) = self.locate(at(tau)) else {
                break;
            };
            if next == current {
                continue;
            }
            // Bisect the change between the previous sample and this one.
            let (mut lo, mut hi) = ((s - 1) as f64 / samples as f64, tau);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                match self.locate(at(mid)) {
                    Some(k) if k == current => lo = mid,
                    _ => hi = mid,
                }
            }
            let (a, b) = (
                self.regions[current].active_set.clone(),
                self.regions[next].active_set.clone(),
            );
            let (z, lambda) = point(self, current, lo);
            let changes = a.symmetric_difference(&b);
            for (c, row) in changes.iter().enumerate() {
                let event = if b.contains(*row) {
                    TraceEvent::Added { row: *row }
                } else {
                    TraceEvent::Removed { row: *row }
                };
                steps.push(TraceStep {
                    tau_from: if c == 0 { tau_from } else { lo },
                    tau_to: lo,
                    active_set: a.clone(),
                    z: z.clone(),
                    lambda: lambda.clone(),
                    event,
                });
            }
            current = next;
            tau_from = lo;
        }
        let (z, lambda) = point(self, current, 1.0);
        steps.push(TraceStep {
            tau_from,
            tau_to: 1.0,
            active_set: self.regions[current].active_set.clone(),
            z,
            lambda,
            event: TraceEvent::Reached,
        });
        Trace {
            format: TRACE_FORMAT.into(),
            solver: "plot-test brute force".into(),
            problem: String::new(),
            theta_from: DVector::from_vec(from.to_vec()),
            theta_to: DVector::from_vec(to.to_vec()),
            initial: TracePoint {
                active_set: self.regions[start].active_set.clone(),
                z: z0,
                lambda: l0,
            },
            steps,
        }
    }
}

/// Calls `f` with every `size`-subset of `items` in lexicographic order.
fn for_each_subset(items: &[usize], size: usize, f: &mut dyn FnMut(&[usize])) {
    fn go(
        items: &[usize],
        size: usize,
        start: usize,
        chosen: &mut Vec<usize>,
        f: &mut dyn FnMut(&[usize]),
    ) {
        if chosen.len() == size {
            f(chosen);
            return;
        }
        for i in start..items.len() {
            if items.len() - i < size - chosen.len() {
                break;
            }
            chosen.push(items[i]);
            go(items, size, i + 1, chosen, f);
            chosen.pop();
        }
    }
    go(items, size, 0, &mut Vec::with_capacity(size), f);
}

/// Where the test pictures go, for looking at them.
pub fn out_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("plots");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
